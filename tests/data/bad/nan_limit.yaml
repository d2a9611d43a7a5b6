# Bad input: a limit that is not a number (NaN).
name: nan_limit
vehicle:
  file: ../../../configs/vehicles/winged-cone.yaml
initial:
  mach: 3.0
  dynamic_pressure: 2000 lbf/ft**2
  weight: 280000 lbf
  flight_path_angle: 0 deg
constraints:
  heating: {limit: nan BTU/ft**2/s, enabled: true}
