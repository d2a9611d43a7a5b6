# The dynamic-pressure controller's natural frequency swept across the paper's two gains of
# Fig. 4 (0.103 and 1.03 rad/s) with the zeroth-order slow manifold and the +10 % initial q
# error: a sweep of guided flights (ssto guide). Compare the results with
#   ssto compare runs/sweep-gains/results/*.h5 --plot runs/sweep-gains/figures
# Run: ssto sweep configs/sweeps/gains.yaml --jobs 2 --out runs/sweep-gains
name: gains
description: Composite guidance, q controller at omega_n = 0.103 ... 1.03 rad/s.
base: ../paper-guide-zeroth-low.yaml
command: guide
parameters:
  guidance.dynamic_pressure.omega_n: ["0.103 rad/s", "0.33 rad/s", "1.03 rad/s"]
