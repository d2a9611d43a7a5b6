# Bad input: an initial dynamic pressure no altitude of the atmosphere gives at Mach 3.
name: unmeetable_initial
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3.0
  dynamic_pressure: 1000000 lbf/ft**2
  weight: 280000 lbf
  flight_path_angle: 0 deg
