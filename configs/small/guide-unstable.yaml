# A loop that cannot work: omega_n = 8 rad/s sampled at 2 Hz (omega_n T = 4) is unstable
# under sample and hold; the angle of attack saturates and the flight must fail (exit 1).
name: guide-unstable
description: Composite q guidance with an 8 rad/s loop sampled at 2 Hz (unstable, must end saturated).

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
  final_mach: 6

controls:
  alpha_limits: [0 deg, 12 deg]

guidance:
  law: composite
  output: dynamic_pressure
  manifold_order: 1
  altitude: {omega_n: 8.0 rad/s, zeta: 0.78}
  dynamic_pressure: {omega_n: 8.0 rad/s, zeta: 0.78}
  heating: {omega_n: 8.0 rad/s, zeta: 0.78}
  axial_load: {omega_n: 8.0 rad/s, zeta: 0.78}
  update_rate: 2 Hz
  saturation_timeout: 5 s

numerics:
  transcription: hermite-simpson
  mesh_nodes: 20
  tolerance: 1.0e-3
  max_iterations: 500
  max_refinements: 1
