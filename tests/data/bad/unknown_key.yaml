# Bad input: a misspelt key (limt for limit).
name: unknown_key
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf
  flight_path_angle: 0 deg
constraints:
  heating: {limt: 400 BTU/ft**2/s, enabled: true}
