# A quick case for tests and CI: the paper's case on a coarse mesh with a loose tolerance.
# Same physics as configs/paper.yaml; only the numerics are cut down.
name: quick
description: The paper's case (all limits on) on a 20-node mesh with tolerance 1e-3.

vehicle:
  file: ../vehicles/winged-cone.yaml

initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf
  flight_path_angle: 0 deg

constraints:
  dynamic_pressure: {limit: 2000 lbf/ft**2, enabled: true}
  axial_load: {limit: 1 g0, enabled: true}
  normal_load: {limit: 3 g0, enabled: true}
  heating: {limit: 400 BTU/ft**2/s, enabled: true}

target:
  orbit_altitude: 100 nmi
  atmosphere_edge: 354000 ft
  final_mach: 21

controls:
  alpha_limits: [0 deg, 12 deg]

guidance:
  altitude: {omega_n: 0.103 rad/s, zeta: 0.78}
  dynamic_pressure: {omega_n: 0.103 rad/s, zeta: 0.78}
  heating: {omega_n: 0.103 rad/s, zeta: 0.78}
  axial_load: {omega_n: 0.103 rad/s, zeta: 0.78}
  update_rate: 2 Hz
  manifold_order: 1

numerics:
  transcription: hermite-simpson-separated
  mesh_nodes: 20
  tolerance: 1.0e-3
  max_iterations: 500
  max_refinements: 6                   # the rocket arc against the 1 g limit needs six passes on 20 nodes
