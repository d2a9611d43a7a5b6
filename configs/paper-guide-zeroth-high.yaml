# The paper's Fig. 4/5 scenario (b): as (a) with ten times the natural frequency.
name: paper-guide-zeroth-high
description: >
  Composite guidance, zeroth-order slow manifold, q controller at high gain, +10 % initial q error (paper Figs. 4b, 5b).

vehicle:
  file: vehicles/winged-cone.yaml     # relative to this file

initial:
  mach: 3.0
  dynamic_pressure: 2200 lbf/ft**2    # 10 % above the q limit: the initial error of Fig. 4
  weight: 280000 lbf                  # m = 8703 slug
  flight_path_angle: 0 deg

constraints:
  dynamic_pressure: {limit: 2000 lbf/ft**2, enabled: true}
  axial_load: {limit: 1 g0, enabled: true}          # |a| <= 1 g0, Eq. (6a)
  normal_load: {limit: 3 g0, enabled: true}         # |n| <= 3 g0, Eq. (6b)
  heating: {limit: 400 BTU/ft**2/s, enabled: true}  # Q <= 400, Eq. (7)

target:
  orbit_altitude: 100 nmi
  atmosphere_edge: 354000 ft          # edge of the sensible atmosphere, Eq. (3) applies here
  final_mach: 21                      # fuel counted to M 21 (paper: 133,921 lbf tracker)

controls:
  # The paper gives no angle-of-attack limits; the aerodynamic fits hold for 0-12 deg.
  alpha_limits: [0 deg, 12 deg]

guidance:
  law: composite
  output: dynamic_pressure
  manifold_order: 0
  altitude: {omega_n: 1.03 rad/s, zeta: 0.78}
  dynamic_pressure: {omega_n: 1.03 rad/s, zeta: 0.78}
  heating: {omega_n: 1.03 rad/s, zeta: 0.78}
  axial_load: {omega_n: 1.03 rad/s, zeta: 0.78}
  update_rate: 10 Hz

numerics:
  transcription: hermite-simpson
  mesh_nodes: 60
  tolerance: 1.0e-5                   # relative state error between nodes
  max_iterations: 3000
  max_refinements: 10
