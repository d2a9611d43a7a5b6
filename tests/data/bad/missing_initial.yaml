# Bad input: no initial section.
name: missing_initial
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
target:
  orbit_altitude: 100 nmi
  atmosphere_edge: 354000 ft
  final_mach: 21
