# Bad input: an absurd resource request (ten million IPOPT iterations).
name: absurd_iterations
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf
  flight_path_angle: 0 deg
numerics:
  max_iterations: 10000000
