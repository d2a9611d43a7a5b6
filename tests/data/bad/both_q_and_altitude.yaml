# Bad input: both an initial dynamic pressure and an initial altitude.
name: both_q_and_altitude
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  altitude: 26 km
  weight: 280000 lbf
