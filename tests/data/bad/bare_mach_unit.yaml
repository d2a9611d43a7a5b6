# Bad input: a unit where a bare number is wanted (the Mach number).
name: bare_mach_unit
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3 m/s
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf
