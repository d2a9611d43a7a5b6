# Bad input: a dimensional value without a unit (heating limit 400).
name: bare_number
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf
  flight_path_angle: 0 deg
constraints:
  heating: {limit: 400, enabled: true}
