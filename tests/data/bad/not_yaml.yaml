# Bad input: YAML that does not parse (an unclosed flow mapping on line 8).
name: not_yaml
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3.0
constraints:
  heating: {limit: 400 BTU/ft**2/s, enabled: true
target:
  final_mach: 21
