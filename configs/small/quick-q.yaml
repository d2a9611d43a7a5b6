# A quick case for tests and CI: dynamic pressure (and normal load) only, coarse mesh, loose
# tolerance. Every section left out takes its default (see docs/cli.md).
name: quick-q
description: Dynamic-pressure and normal-load limits only, 20 nodes, tolerance 1e-3.

vehicle:
  file: ../vehicles/winged-cone.yaml

initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf

constraints:
  axial_load: {limit: 1 g0, enabled: false}
  heating: {limit: 400 BTU/ft**2/s, enabled: false}

guidance:
  update_rate: 2 Hz

numerics:
  mesh_nodes: 20
  tolerance: 1.0e-3
  max_iterations: 500
  max_refinements: 1
