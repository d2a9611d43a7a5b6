# The paper's Fig. 6: the constraint tracker. The active limit of the slow solution picks
# the controller (q, level axial load Eq. 32, heating Eq. 31), each with the limit as its
# reference; full air-breathing thrust; ramjet to scramjet where the thrusts are equal.
# Fuel to M 21 is compared with the full-order optimum of configs/paper-qaQ.yaml.
# Flown to orbit: from M 21 on, where a climb-out predicted from the state stops gaining mass in
# orbit (at the latest the end of the slow solution), the climb-out law (predictor-corrector
# zoom, docs/models.md section 9) takes the vehicle to the edge of the atmosphere on the
# transfer to the 100 n.mi. orbit; mass in orbit is compared with the optimum's.
name: paper-tracker-orbit
description: >
  The constraint tracker from M 3 on the paper's case (paper Fig. 6), with the limit throttle and the binding switch, until a predicted climb-out stops gaining mass in orbit, then the climb-out law to the edge of the atmosphere and the transfer to orbit.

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
  stop: orbit                         # fly on to the edge and the transfer to orbit

controls:
  # The paper gives no angle-of-attack limits; the aerodynamic fits hold for 0-12 deg.
  alpha_limits: [0 deg, 12 deg]

guidance:
  law: tracker
  manifold_order: 1                   # gamma_s = gamma_1 for the reference climb rate
  altitude: {omega_n: 0.103 rad/s, zeta: 0.78}
  dynamic_pressure: {omega_n: 0.103 rad/s, zeta: 0.78}
  heating: {omega_n: 0.103 rad/s, zeta: 0.78}
  axial_load: {omega_n: 0.103 rad/s, zeta: 0.78}
  update_rate: 10 Hz
  # Both additions to the paper's laws on (docs/models.md, section 9): on this vehicle the
  # paper's low-gain law goes 5.4 % over q and 8.6 % over the axial limit near the q to 1 g
  # corner (M 3.6) before any climb-out; with them the whole flight to orbit stays within
  # 0.8 % of every limit (docs/results.md). paper-tracker.yaml keeps the paper's law.
  limit_throttle: true                # throttle where lift alone cannot hold a limit
  binding_switch: true                # a later limit taken once it binds
  climbout:
    start: predicted                  # hand over where the predicted mass in orbit peaks
    flight_path_angles: [0.5 deg, 1 deg, 2 deg, 3 deg, 4 deg, 6 deg]   # candidates, refined
    pitch_time_constant: 10 s
    update_rate: 1 Hz                 # predictor-corrector cycles
    apogee_tolerance: 1 nmi

numerics:
  transcription: hermite-simpson
  mesh_nodes: 60
  tolerance: 1.0e-5                   # relative state error between nodes
  max_iterations: 3000
  max_refinements: 10
