# Bad input: the vehicle file does not exist.
name: missing_vehicle
vehicle:
  file: ../../../configs/vehicles/no-such-vehicle.yaml
initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf
  flight_path_angle: 0 deg
