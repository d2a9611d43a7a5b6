# Bad input: a key given twice in one mapping.
name: duplicate_key
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf
  flight_path_angle: 0 deg
constraints:
  heating: {limit: 400 BTU/ft**2/s, enabled: true}
  heating: {limit: 800 BTU/ft**2/s, enabled: true}
