# Bad input: an absurd resource request (a million mesh nodes).
name: absurd_mesh
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf
  flight_path_angle: 0 deg
numerics:
  mesh_nodes: 1000000
