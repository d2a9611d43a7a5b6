# Bad input: a limit with the wrong dimension (a length for a pressure).
name: wrong_dimension
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf
  flight_path_angle: 0 deg
constraints:
  dynamic_pressure: {limit: 2000 ft, enabled: true}
