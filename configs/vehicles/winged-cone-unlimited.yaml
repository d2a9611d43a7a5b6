# The representative aerospace plane of the paper: winged-cone aerodynamics (NASA TM 102610)
# and a two-mode ramjet/scramjet hydrogen engine from a first-order one-dimensional cycle
# (Heiser and Pratt 1994, ch. 5). Every number, its source and the calibration rationale:
# docs/models.md. Units: any pint unit of the right dimension.
# This file: the vehicle of the earlier results, before the high-Mach limits (capture area
# extrapolated past its last node, no dissociation limit on the scramjet, eta_c 0.875), kept
# to reproduce them; its scramjet alone carries the vehicle above circular speed
# (docs/models.md, section 4). The default is winged-cone.yaml.
name: winged-cone-unlimited
description: >-
  Winged-cone SSTO aerospace plane, S_ref 6000 ft^2; ramjet/scramjet cycle calibrated so that
  the constraint-boundary ascent from M 3 to M 21 burns about the paper's fuel with the paper's
  order of active constraints (q, then 1 g, then heating).
reference_area: "6000 ft**2"          # paper, "Vehicle Modeling"
dry_weight: "100000 lbf"              # the paper says only "about 60 %" of 300,000 lbf is fuel (docs/models.md)

aero:
  model: winged-cone-tm-fit           # Keshmiri et al. 2005 fits, TM-fit above M 6-10
  alpha_range: ["0 deg", "12 deg"]    # range of the fits
  blend_mach: [6.0, 10.0]             # polynomial -> TM-fit blend
  convex_below: "1.8 deg"             # the published C_D fit is concave below ~1.6 deg: continue
                                      # it quadratically from 1.8 deg (docs/models.md, section 3)

engine:
  cycle:
    fuel_heating_value: "119.954 MJ/kg"     # hydrogen, Heiser and Pratt
    stoichiometric_fuel_air_ratio: 0.0291   # hydrogen-air
    equivalence_ratio: 1.0                  # paper: maximum thrust; TM 102610 deck at phi = 1
    compression:
      cp: "1090 J/kg/K"
      gamma: 1.362
      efficiency: 0.875                     # calibrated (vehicle-model.md starts from 0.8)
    combustion:
      cp: "1510 J/kg/K"
      gamma: 1.238
      efficiency: 0.9                       # burner efficiency eta_b
    expansion_efficiency: 0.9               # eta_e
    ramjet:
      combustor_entry_mach: 0.45            # reproduces the quick check of vehicle-model.md
      combustor_exit_temperature_max: "2600 K"   # dissociation
    scramjet:
      combustor_entry_mach: 2.0
      combustor_entry_temperature_max: "1500 K"
      dissociation: none                    # "equilibrium" limits the heat release by the
                                            # dissociation of water (docs/models.md, section 4)
    cap_smoothing: "50 K"                   # width of the smooth min of the temperature caps
    capture_area:                           # A_c(M), log-linear in ln M between nodes
      mach: [3.0, 10.0, 20.0]
      area: ["115 ft**2", "618 ft**2", "1444 ft**2"]
      extrapolation: linear                 # the end segments' power laws continued beyond
                                            # M 3 and M 20 (1,800 ft^2 at M 24); "hold" keeps
                                            # the end areas (docs/models.md, section 4)
  table:                                    # grid of the C_T and Isp splines
    mach: [2.5, 26.0]
    mach_step: 0.25
    altitude: ["-2 km", "110 km"]
    altitude_step: "2 km"
  smoothing:
    thrust_coefficient: 1.0e-3              # width of the positive part of C_T (on S_ref)
    isp_floor: "200 s"                      # Isp of a dead mode (keeps T/(g0 Isp) finite)
    isp_floor_width: "50 s"
  operability:                              # combustion sustainment: the air-breathing corridor
    full_thrust_above: "500 lbf/ft**2"      # lower edge of the air-breathing corridor
    no_thrust_below: "100 lbf/ft**2"        # (Heiser and Pratt 1994, ch. 1: q of 500-2000 psf)

rocket:                                     # LOX/LH2 (RS-25 vacuum Isp 452 s)
  max_thrust: "200000 lbf"
  specific_impulse: "450 s"
