# Bad input: a negative limit.
name: negative_limit
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf
  flight_path_angle: 0 deg
constraints:
  axial_load: {limit: -1 g0, enabled: true}
