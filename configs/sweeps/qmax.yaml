# The dynamic-pressure limit swept from 1500 to 2500 lbf/ft^2 on the paper's case (all limits
# on), the initial state on the limit: the q_max column of the grid in docs/results.md.
# Run: make sweep-qmax (ssto sweep configs/sweeps/qmax.yaml --jobs 2 --out runs/sweep-qmax)
name: qmax
description: Minimum-fuel ascent for q_max = 1500 ... 2500 lbf/ft^2, initial q = q_max.
base: ../paper.yaml
command: optimize
parameters:
  constraints.dynamic_pressure.limit: {from: "1500 lbf/ft**2", to: "2500 lbf/ft**2", step: "250 lbf/ft**2"}
tie:
  initial.dynamic_pressure: constraints.dynamic_pressure.limit
continuation: true        # each case starts from the nearest case already solved
