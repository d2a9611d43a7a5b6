# Bad input: a zero limit.
name: zero_limit
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf
  flight_path_angle: 0 deg
constraints:
  dynamic_pressure: {limit: 0 lbf/ft**2, enabled: true}
