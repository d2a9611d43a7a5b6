# The constraint tracker of configs/paper-tracker.yaml at ten times the gain (1.03 rad/s), as
# the paper suggests ("can be improved by increasing the feedback gains"), and with the axial
# controller's reference corrected by the measured axial load. The active limit of the slow
# solution picks the controller (q, level axial load Eq. 32, heating Eq. 31), each with the
# limit as its reference; full air-breathing thrust; ramjet to scramjet where the thrusts
# are equal.
# Fuel to M 21 is compared with the full-order optimum of configs/paper-qaQ.yaml.
name: paper-tracker-high
description: >
  The constraint tracker at high gain (1.03 rad/s) with the axial-load reference correction: q, level axial load and heating controllers in turn, full thrust.

vehicle:
  file: vehicles/winged-cone.yaml     # relative to this file

initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2    # on the q limit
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
  law: tracker
  manifold_order: 1                   # gamma_s = gamma_1 for the reference climb rate
  altitude: {omega_n: 1.03 rad/s, zeta: 0.78}
  dynamic_pressure: {omega_n: 1.03 rad/s, zeta: 0.78}
  heating: {omega_n: 1.03 rad/s, zeta: 0.78}
  axial_load: {omega_n: 1.03 rad/s, zeta: 0.78}
  update_rate: 10 Hz
  # the level axial load differs from the flown one off level flight (3 % at the q to 1 g
  # corner); its difference, low-passed over 2 s, corrects the axial controller's reference
  axial_load_correction: 2 s

numerics:
  transcription: hermite-simpson
  mesh_nodes: 60
  tolerance: 1.0e-5                   # relative state error between nodes
  max_iterations: 3000
  max_refinements: 10
