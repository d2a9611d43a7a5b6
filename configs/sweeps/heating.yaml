# The heating-rate limit swept from 300 to 500 BTU/ft^2/s on the paper's case (all limits on):
# the Q_max row of the grid in docs/results.md at q_max = 2000 lbf/ft^2.
# Run: make sweep-heating (ssto sweep configs/sweeps/heating.yaml --jobs 2 --out runs/sweep-heating)
name: heating
description: Minimum-fuel ascent for Q_max = 300 ... 500 BTU/ft^2/s.
base: ../paper.yaml
command: optimize
parameters:
  constraints.heating.limit: {from: "300 BTU/ft**2/s", to: "500 BTU/ft**2/s", steps: 5}
continuation: true
