# Dispersion campaign of the high-gain constraint tracker (configs/paper-tracker-high.yaml):
# omega_n = 1.03 rad/s, the axial reference corrected by the low-passed flown-minus-level load.
name: montecarlo-paper-tracker-high
description: >
  The constraint tracker from M 3 to M 21 on the paper's case (paper Fig. 6): q, level axial load and heating controllers in turn, full thrust.

vehicle:
  file: ../vehicles/winged-cone.yaml     # relative to this file

initial:
  mach: 3.0
  dynamic_pressure: 1900 lbf/ft**2    # 5 % below the q limit: the hand-over's own 3-sigma q spread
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
  axial_load_correction: 2 s           # as configs/paper-tracker-high.yaml
  measured_outputs: true              # q and Q from air data, the paper's robustness argument
  limit_throttle: true                # throttle where lift alone cannot hold a limit
  binding_switch: true                # a later limit taken once it binds
  air_data_fusion: true               # q and Q estimated from every air-data source at hand
  limit_margin: 2                     # each limit held 2 sigma of its estimate's bias below it

numerics:
  transcription: hermite-simpson
  mesh_nodes: 60
  tolerance: 1.0e-5                   # relative state error between nodes
  max_iterations: 3000
  max_refinements: 10

# What a dispersion campaign (ssto montecarlo) draws; every magnitude is a 3-sigma value
# (docs/models.md, "Dispersion campaigns", says where each comes from).
dispersions:
  atmosphere:
    density:       # Earth-GRAM-like growth of the density spread with altitude
      three_sigma: [[0 km, 0.045], [10 km, 0.03], [30 km, 0.06], [50 km, 0.15], [70 km, 0.30], [90 km, 0.45]]
      correlation_length: 8 km
    temperature:
      three_sigma: [[0 km, 0.06], [30 km, 0.06], [70 km, 0.12]]
      correlation_length: 8 km
  aerodynamics:
    lift: {three_sigma: 0.05}
    drag: {three_sigma: 0.08}
  propulsion:
    ramjet: {thrust: {three_sigma: 0.05}, specific_impulse: {three_sigma: 0.03}}
    scramjet: {thrust: {three_sigma: 0.05}, specific_impulse: {three_sigma: 0.03}}
    rocket: {thrust: {three_sigma: 0.03}, specific_impulse: {three_sigma: 0.01}}
  initial:
    altitude: {three_sigma: 150 m}
    velocity: {three_sigma: 10 m/s}
    flight_path_angle: {three_sigma: 0.1 deg}
    weight: {three_sigma: 2800 lbf}
  measurement:
    dynamic_pressure: {bias: {three_sigma: 0.03}, noise: {three_sigma: 0.015}, correlation_time: 1 s}
    heating: {bias: {three_sigma: 0.05}, noise: {three_sigma: 0.02}, correlation_time: 1 s}
    axial_load: {bias: {three_sigma: 0.01}, noise: {three_sigma: 0.01}, correlation_time: 0.5 s}
    altitude: {bias: {three_sigma: 30 m}, noise: {three_sigma: 30 m}, correlation_time: 10 s}
    velocity: {bias: {three_sigma: 0.3 m/s}, noise: {three_sigma: 0.3 m/s}, correlation_time: 10 s}
    flight_path_angle: {bias: {three_sigma: 0.01 deg}, noise: {three_sigma: 0.01 deg}, correlation_time: 10 s}
