"""Propulsion: the ramjet/scramjet cycle, the smooth engine tables, Eq. (2), decks, vehicle file.

Sources of the expected values: the first-order quick check of the one-dimensional cycle in
the design data (vehicle-model.md: specific thrust and Isp on q = 2000 lbf/ft^2 with
cp_c 1090 J/kg/K, gamma_c 1.362, cp_b 1510 J/kg/K, gamma_b 1.238, all efficiencies 0.9,
h_PR 119.954 MJ/kg, f_st 0.0291, ramjet T4 <= 2600 K, scramjet M3 = 2, T3 <= 1500 K); paper
Eq. (2a) (errata item 2) and Eq. (2b); the mode rule of the paper's constraint tracker ("the
switch between the two modes occurs when their thrust levels are equal").
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import yaml
from pydantic import ValidationError
from scipy.optimize import brentq

from ssto_cli.io.vehicle_config import VehicleConfig, VehicleFileError, load_vehicle_file
from ssto_cli.model import constants as C
from ssto_cli.model.atmosphere import altitude_for_dynamic_pressure, standard_atmosphere, us76
from ssto_cli.model.vehicle import AirBreathingEngine
from ssto_cli.model.vehicle.decks import DeckError, EngineDeck, read_engine_deck, write_engine_deck
from ssto_cli.model.vehicle.propulsion import (
    CaptureAreaSchedule,
    GasModel,
    RamScramCycle,
    TabulatedEngine,
    combined_specific_impulse,
    propellant_mass_flow,
    total_thrust,
    water_dissociation,
)

ROOT = Path(__file__).resolve().parents[1]
VEHICLE_FILE = ROOT / "configs" / "vehicles" / "winged-cone.yaml"
DECK_FILE = ROOT / "tests" / "data" / "engine-deck.csv"
Q_LINE = 2000.0 * C.PSF
FT2 = C.FT**2


def _altitude_on_q_line_exact(mach: float) -> float:
    """Altitude where q = gamma p M^2 / 2 = 2000 lbf/ft^2 in the exact US 1976 (gamma 1.4)."""
    return brentq(lambda z: 0.7 * float(us76(z).pressure) * mach**2 - Q_LINE, 0.0, 60e3, xtol=1e-6)


def _quick_check_cycle() -> RamScramCycle:
    return RamScramCycle(
        fuel_heating_value=119.954e6,
        stoichiometric_fuel_air_ratio=0.0291,
        equivalence_ratio=1.0,
        compression_gas=GasModel(1090.0, 1.362),
        combustion_gas=GasModel(1510.0, 1.238),
        compression_efficiency=0.9,
        burner_efficiency=0.9,
        expansion_efficiency=0.9,
        ramjet_entry_mach=0.45,
        ramjet_exit_temperature_max=2600.0,
        scramjet_entry_mach=2.0,
        scramjet_entry_temperature_max=1500.0,
        capture_area=CaptureAreaSchedule((3.0,), (100.0,)),
        cap_smoothing=0.0,
    )


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle_file(VEHICLE_FILE).to_domain(VEHICLE_FILE.parent)


# --- the cycle ------------------------------------------------------------------------------
# vehicle-model.md quick check: specific thrust m/s and Isp s at M 3, 4, 5, 6 on q = 2000 psf
QUICK_CHECK = {
    "ramjet": ((873, 857, 694, 478), (3061, 3004, 2433, 1676)),
    "scramjet": ((560, 699, 719, 687), (1964, 2449, 2520, 2408)),
}


@pytest.mark.parametrize("mode", ["ramjet", "scramjet"])
def test_cycle_reproduces_quick_check(mode):
    # Tolerance 1.5 %: the quick check does not state its ramjet combustor-entry Mach (0.45
    # reproduces it to 0.3 %); the scramjet values differ by up to 1.1 % at M 6, a detail of
    # that calculation not given (docs/models.md).
    cycle = _quick_check_cycle()
    machs = np.array([3.0, 4.0, 5.0, 6.0])
    h = np.array([_altitude_on_q_line_exact(m) for m in machs])
    st = cycle.at_altitude(machs, h, mode)
    fs_ref, isp_ref = QUICK_CHECK[mode]
    np.testing.assert_allclose(st.specific_thrust, fs_ref, rtol=0.015)
    np.testing.assert_allclose(st.specific_impulse, isp_ref, rtol=0.015)
    # Isp = (F/mdot0)/(g0 f) exactly
    np.testing.assert_allclose(st.specific_impulse, st.specific_thrust / (C.G0 * 0.0291))


def test_cycle_caps_and_mode_physics():
    cycle = _quick_check_cycle()
    machs = np.array([3.0, 6.0, 10.0, 20.0])
    h = np.array([_altitude_on_q_line_exact(m) for m in machs])
    ram = cycle.at_altitude(machs, h, "ramjet")
    scram = cycle.at_altitude(machs, h, "scramjet")
    assert np.all(ram.exit_temperature_combustor <= 2600.0 + 1e-9)
    assert np.all(scram.entry_temperature <= 1500.0 + 1e-9)
    # the ramjet diffuses to subsonic speed, the scramjet stays supersonic in the combustor
    a3_ram = np.sqrt(1.362 * GasModel(1090.0, 1.362).gas_constant * ram.entry_temperature)
    np.testing.assert_allclose(ram.entry_speed / a3_ram, 0.45, rtol=1e-9)
    a3 = np.sqrt(1.362 * GasModel(1090.0, 1.362).gas_constant * scram.entry_temperature)
    assert np.all(scram.entry_speed / a3 >= 2.0 - 1e-9)
    # only the scramjet produces thrust at high Mach (vehicle-model.md)
    assert ram.specific_thrust[2] < 0.0 < scram.specific_thrust[3]
    # energy: the cycle adds no more than the heat released
    ke_gain = 0.5 * ((1 + 0.0291) * scram.nozzle_exit_speed**2 - scram.freestream_speed**2)
    assert np.all(ke_gain < 0.9 * 0.0291 * 119.954e6)


def test_capture_area_is_log_linear_in_log_mach():
    sched = CaptureAreaSchedule((3.0, 10.0, 20.0), (142.0, 618.0, 1444.0))
    np.testing.assert_allclose(sched(np.array([3.0, 10.0, 20.0])), [142.0, 618.0, 1444.0])
    # a power law between nodes: the geometric mean of the node areas at the geometric mean
    np.testing.assert_allclose(sched(np.sqrt(30.0)), np.sqrt(142.0 * 618.0))
    # end segments continued when the schedule says so
    linear = CaptureAreaSchedule((3.0, 10.0, 20.0), (142.0, 618.0, 1444.0), "linear")
    k = np.log(1444.0 / 618.0) / np.log(2.0)
    np.testing.assert_allclose(linear(25.0), 1444.0 * 1.25**k)
    k0 = np.log(618.0 / 142.0) / np.log(10.0 / 3.0)
    np.testing.assert_allclose(linear(2.5), 142.0 * (2.5 / 3.0) ** k0)


def test_capture_area_is_held_past_its_end_nodes_by_default():
    sched = CaptureAreaSchedule((3.0, 10.0, 20.0), (142.0, 618.0, 1444.0))
    assert sched.extrapolation == "hold"
    np.testing.assert_allclose(sched(np.array([2.5, 3.0, 20.0, 24.0, 26.0])),
                               [142.0, 142.0, 1444.0, 1444.0, 1444.0])
    with pytest.raises(ValueError, match="extrapolation"):
        CaptureAreaSchedule((3.0, 10.0), (1.0, 2.0), "quadratic")


def test_vehicle_file_chooses_the_capture_area_extrapolation(tmp_path):
    text = VEHICLE_FILE.read_text()
    assert "extrapolation: hold" in text  # the file says what it does past M 20
    extended = tmp_path / "linear.yaml"
    extended.write_text(text.replace("extrapolation: hold", "extrapolation: linear"))
    unsaid = tmp_path / "unsaid.yaml"
    unsaid.write_text(text.replace("extrapolation: hold", ""))
    linear = load_vehicle_file(extended).engine.cycle.to_cycle()
    for path in (VEHICLE_FILE, unsaid):
        cycle = load_vehicle_file(path).engine.cycle.to_cycle()
        assert cycle.capture_area(24.0) == pytest.approx(1444.0 * FT2)
        assert cycle.capture_area(15.0) == pytest.approx(linear.capture_area(15.0))
    assert linear.capture_area(24.0) > 1.2 * 1444.0 * FT2


# --- heat release limited by dissociation -----------------------------------------------------
def test_water_dissociation_against_a_hand_computed_point():
    # by hand: Delta_f G(3000 K) = -251,890 + 58.34 x 3000 = -76,870 J/mol,
    # K_p = exp(-76,870 / (8.31446 x 3000)) = 0.04587; at phi = 1 and 1 bar,
    # a/(1 - a) sqrt(a/(5.76 + a)) = 0.04587 gives a = 0.2002 (0.25031 x 0.18327)
    assert float(water_dissociation(3000.0, 1.0e5, 1.0)) == pytest.approx(0.2002, abs=5e-4)
    # Le Chatelier: more pressure, less dissociation; hotter, more; lean (spare O2), less
    assert water_dissociation(3000.0, 1.0e6, 1.0) < 0.2002 < water_dissociation(3000.0, 1e4, 1.0)
    assert water_dissociation(2000.0, 1.0e5, 1.0) < 0.01
    assert water_dissociation(3500.0, 1.0e5, 1.0) > 0.4
    assert water_dissociation(3000.0, 1.0e5, 0.5) < 0.2002


def test_dissociation_limits_the_scramjet_at_high_mach_only():
    limited = load_vehicle_file(VEHICLE_FILE).engine.cycle.to_cycle()
    assert limited.scramjet_dissociation  # the vehicle file turns the limit on
    cycle = dataclasses.replace(limited, scramjet_dissociation=False)
    atm = standard_atmosphere()
    machs = np.array([4.0, 10.0, 20.0])
    h = np.array([altitude_for_dynamic_pressure(Q_LINE, m) for m in machs])
    free = cycle.at_altitude(machs, h, "scramjet", atm)
    lim = limited.at_altitude(machs, h, "scramjet", atm)
    # the recovered fraction is consistent with the equilibrium at the exit state
    p3 = atm.pressure(h) * lim.pressure_ratio
    np.testing.assert_allclose(lim.recovered_fraction,
                               1.0 - water_dissociation(lim.exit_temperature_combustor, p3, 1.0),
                               atol=1e-9)
    loss = 1.0 - lim.specific_impulse / free.specific_impulse
    assert loss[0] < 0.04 and loss[1] > 0.1 and loss[2] > loss[1]
    assert np.all(lim.exit_temperature_combustor < 3050.0)
    assert np.all(free.exit_temperature_combustor[1:] > 3100.0)
    # the ramjet keeps its own temperature cap
    np.testing.assert_array_equal(limited.at_altitude(machs, h, "ramjet", atm).specific_thrust,
                                  cycle.at_altitude(machs, h, "ramjet", atm).specific_thrust)
    with pytest.raises(ValueError, match="pressure"):
        limited.stations(10.0, 230.0, 300.0, "scramjet")


# --- the smooth engine ----------------------------------------------------------------------
def test_engine_satisfies_protocol_and_tracks_the_cycle(vehicle):
    eng = vehicle.engine
    assert isinstance(eng, AirBreathingEngine)
    assert eng.modes == ("ramjet", "scramjet")
    config = load_vehicle_file(VEHICLE_FILE)
    cycle = config.engine.cycle.to_cycle()
    atm = standard_atmosphere()
    # between grid nodes on the q = 2000 psf line the splines follow the cycle closely
    machs = np.array([3.125, 4.375, 6.625, 9.875, 14.125, 20.375])
    h = np.array([_altitude_on_q_line_exact(m) for m in machs])
    for k in (0, 1):
        ct = cycle.thrust_coefficient(machs, h, k, vehicle.reference_area, atm)
        isp = cycle.at_altitude(machs, h, k, atm).specific_impulse
        working = ct > 0.01
        np.testing.assert_allclose(
            eng.thrust_coefficient(machs, h, k)[working], ct[working], rtol=0.01
        )
        np.testing.assert_allclose(
            eng.specific_impulse(machs, h, k)[working], isp[working], rtol=0.01
        )
    # T = C_T q S_ref with q from the smooth atmosphere
    q = atm.dynamic_pressure(h, machs)
    np.testing.assert_allclose(
        eng.max_thrust(machs, h, 1),
        eng.thrust_coefficient(machs, h, 1) * q * vehicle.reference_area,
    )


def test_numpy_and_casadi_agree(vehicle):
    eng = vehicle.engine
    m, h = ca.SX.sym("m"), ca.SX.sym("h")
    points = [(3.0, 13e3), (4.8, 20e3), (7.3, 25e3), (15.0, 35e3), (23.0, 60e3), (1.5, 120e3)]
    for k in (0, 1):
        f = ca.Function("f", [m, h], [eng.max_thrust(m, h, k), eng.specific_impulse(m, h, k)])
        for mach, alt in points:
            t_sym, isp_sym = (float(v) for v in f(mach, alt))
            assert t_sym == pytest.approx(float(eng.max_thrust(mach, alt, k)), rel=1e-10, abs=1e-6)
            assert isp_sym == pytest.approx(float(eng.specific_impulse(mach, alt, k)), rel=1e-10)


def test_thrust_is_smooth_and_never_negative(vehicle):
    eng = vehicle.engine
    # beyond the grid (M 1-30, -2..150 km) and across the ramjet's collapse
    mm, hh = np.meshgrid(np.linspace(1.0, 30.0, 117), np.linspace(-2e3, 150e3, 77), indexing="ij")
    for k in (0, 1):
        t = eng.max_thrust(mm, hh, k)
        assert np.all(np.isfinite(t)) and np.all(t >= 0.0)
        assert np.all(eng.specific_impulse(mm, hh, k) >= eng.isp_floor)
    # above the atmosphere the thrust fades with q: at 110 km under 1e-4 of its 30 km value
    assert eng.max_thrust(15.0, 110e3, 1) < 1e-4 * eng.max_thrust(15.0, 30e3, 1)
    # a dead ramjet gives ~0 thrust (the width of the positive part), not a negative one
    dead = eng.max_thrust(12.0, 32e3, 0)
    assert 0.0 < dead < 1e-2 * eng.max_thrust(12.0, 32e3, 1)
    # finite second derivatives from CasADi, including near the caps and the collapse
    x = ca.SX.sym("x", 2)
    for k in (0, 1):
        t = eng.max_thrust(x[0], x[1], k)
        hess = ca.Function("H", [x], [ca.hessian(t, x)[0]])
        for point in [(3.9, 17e3), (4.8, 20e3), (7.6, 25e3), (9.8, 29e3), (20.0, 39e3)]:
            assert np.all(np.isfinite(np.array(hess(point))))
    # and a bounded curvature along Mach: C_T is 0.01-0.04; the largest C_T'' (about 0.12)
    # is the knee of the positive part where the ramjet dies near M 7.7, and a slope jump of
    # 0.01 per Mach (a kink) would show as 0.01/dM = 0.4 here
    machs = np.linspace(3.0, 21.0, 721)
    ct = np.array([eng.thrust_coefficient(machs, np.full_like(machs, 25e3), k) for k in (0, 1)])
    d2 = np.diff(ct, 2, axis=1) / (machs[1] - machs[0]) ** 2
    assert np.max(np.abs(d2)) < 0.2


def test_operability_fades_thrust_with_dynamic_pressure(vehicle):
    """Full tabulated thrust above q_full, none below q_off, C2 smoothstep between."""
    from ssto_cli.model.atmosphere import standard_atmosphere

    eng = vehicle.engine
    q_off, q_full = eng.operability
    atm = standard_atmosphere()
    mach = 15.0
    h = np.linspace(20e3, 90e3, 400)
    q = 0.5 * atm.density(h) * (mach * atm.speed_of_sound(h)) ** 2
    full = eng.thrust_coefficient(mach, h, 1) * q * eng.reference_area
    t = eng.max_thrust(mach, h, 1)
    np.testing.assert_allclose(t[q >= q_full], full[q >= q_full], rtol=1e-12)
    assert np.all(t[q <= q_off] == 0.0)
    mid = (q > q_off) & (q < q_full)
    assert mid.any() and np.all((t[mid] > 0) & (t[mid] < full[mid]))


def test_deck_values_of_all_modes_at_once_are_max_thrust_and_isp(vehicle):
    """One evaluation of all decks gives each mode's T_max_ab and Isp_ab (down to rounding)."""
    eng = vehicle.engine
    rng = np.random.default_rng(3)
    mach = rng.uniform(2.0, 26.0, 500)
    h = rng.uniform(-1e3, 110e3, 500)
    atm = eng.atmosphere
    for air in ((), (atm.density(h), atm.speed_of_sound(h))):
        thrust, isp = eng.deck_values(mach, h, *air)
        assert thrust.shape == isp.shape == (len(eng.modes), 500)
        for k in range(len(eng.modes)):
            ref = eng.max_thrust(mach, h, k)  # rounding of C_T near 0 times q: absolute
            np.testing.assert_allclose(thrust[k], ref, rtol=1e-13,
                                       atol=1e-13 * float(np.max(np.abs(ref))))
            np.testing.assert_allclose(isp[k], eng.specific_impulse(mach, h, k), rtol=1e-13)


# --- Eq. (2) --------------------------------------------------------------------------------
def test_total_thrust_is_eq_2a_with_rocket_term():
    assert total_thrust(0.5, 1000.0, 0.25, 4000.0) == pytest.approx(1500.0)
    x = ca.SX.sym("x", 4)
    f = ca.Function("f", [x], [total_thrust(x[0], x[1], x[2], x[3])])
    assert float(f([0.5, 1000.0, 0.25, 4000.0])) == pytest.approx(1500.0)


def test_combined_specific_impulse_limits_and_harmonic_value():
    t_ab, isp_ab, t_r, isp_r = 1.0e6, 2000.0, 9.0e5, 450.0
    assert combined_specific_impulse(1.0, t_ab, isp_ab, 0.0, t_r, isp_r) == pytest.approx(isp_ab)
    assert combined_specific_impulse(0.0, t_ab, isp_ab, 1.0, t_r, isp_r) == pytest.approx(isp_r)
    # thrust-weighted harmonic mean: (T_ab + T_r) / (T_ab/Isp_ab + T_r/Isp_r)
    both = combined_specific_impulse(0.5, t_ab, isp_ab, 1.0, t_r, isp_r)
    assert both == pytest.approx((0.5 * t_ab + t_r) / (0.5 * t_ab / isp_ab + t_r / isp_r))
    # T / (g0 Isp) is the summed propellant flow (Eq. 1d)
    mdot = propellant_mass_flow(0.5, t_ab, isp_ab, 1.0, t_r, isp_r)
    assert mdot == pytest.approx((0.5 * t_ab + t_r) / (C.G0 * both))
    # zero throttle: no 0/0, zero flow, a finite Isp (numpy and CasADi)
    with np.errstate(all="raise"):
        assert propellant_mass_flow(0.0, t_ab, isp_ab, 0.0, t_r, isp_r) == 0.0
        assert np.isfinite(combined_specific_impulse(0.0, t_ab, isp_ab, 0.0, t_r, isp_r))
    e = ca.SX.sym("e", 2)
    f = ca.Function(
        "f",
        [e],
        [
            combined_specific_impulse(e[0], t_ab, isp_ab, e[1], t_r, isp_r),
            propellant_mass_flow(e[0], t_ab, isp_ab, e[1], t_r, isp_r),
        ],
    )
    isp0, mdot0 = f([0.0, 0.0])
    assert np.isfinite(float(isp0)) and float(mdot0) == 0.0
    assert float(f([0.5, 1.0])[0]) == pytest.approx(both)


# --- mode rule ------------------------------------------------------------------------------
def test_preferred_mode_is_the_larger_thrust_and_switches_at_equal_thrust(vehicle):
    eng = vehicle.engine
    machs = np.linspace(3.0, 21.0, 73)
    h = np.array([_altitude_on_q_line_exact(m) for m in machs])
    thrusts = np.stack([eng.max_thrust(machs, h, k) for k in (0, 1)])
    mode = eng.preferred_mode(machs, h)
    np.testing.assert_array_equal(mode, np.argmax(thrusts, axis=0))
    assert mode[0] == 0 and np.all(mode[machs >= 6.0] == 1)
    # one switch, where the thrusts cross; the calibration puts it near M 4.7-5 (M 5.1 since
    # the high-Mach recalibration, eta_c 0.95, strengthened the ramjet)
    assert np.count_nonzero(np.diff(mode)) == 1

    def diff(m: float) -> float:
        z = _altitude_on_q_line_exact(m)
        return float(eng.max_thrust(m, z, 0) - eng.max_thrust(m, z, 1))

    m_switch = brentq(diff, 4.0, 6.0)
    assert 4.6 < m_switch < 5.2
    assert int(eng.preferred_mode(m_switch - 0.01, _altitude_on_q_line_exact(m_switch))) == 0
    assert int(eng.preferred_mode(m_switch + 0.01, _altitude_on_q_line_exact(m_switch))) == 1


def test_calibrated_behaviour_on_the_q_line(vehicle):
    """vehicle-model.md: (T-D)/W > 1 over part of the low-mid Mach range, thrust to M 21."""
    eng, aero, s = vehicle.engine, vehicle.aero, vehicle.reference_area
    atm = standard_atmosphere()
    mass = 280_000.0 * C.LBF / C.G0
    machs = np.linspace(3.0, 21.0, 37)
    h = np.array([_altitude_on_q_line_exact(m) for m in machs])
    v = machs * atm.speed_of_sound(h)
    q = atm.dynamic_pressure(h, machs)
    r = C.R_EARTH + h
    lift = mass * (C.MU_EARTH / r**2 - v**2 / r)
    alpha = aero.alpha_from_lift_coefficient(machs, lift / (q * s))
    drag = aero.drag_coefficient(machs, alpha) * q * s
    mode = eng.preferred_mode(machs, h)
    thrust = np.choose(mode, [eng.max_thrust(machs, h, k) for k in (0, 1)])
    tdw = (thrust - drag) / (mass * C.G0)
    assert np.all(tdw > 0.0)  # no air-breather thrust problem up to M 21
    low_mid = (machs >= 4.0) & (machs <= 10.0)
    assert np.max(tdw[low_mid]) > 1.0
    assert tdw[0] < 1.0  # the paper's order: q alone at M 3


# --- decks ----------------------------------------------------------------------------------
def test_example_deck_reads_and_builds_an_engine():
    deck = read_engine_deck(DECK_FILE)
    assert deck.modes == ("ramjet", "scramjet")
    np.testing.assert_array_equal(deck.mach, [3.0, 5.0, 8.0, 12.0])
    np.testing.assert_array_equal(deck.altitude, [10e3, 20e3, 30e3, 40e3])
    assert deck.thrust is None and deck.thrust_coefficient.shape == (2, 4, 4)
    eng = TabulatedEngine.from_deck(deck, 6000.0 * FT2, isp_floor=200.0)
    assert isinstance(eng, AirBreathingEngine)
    # the splines interpolate the deck; the dead ramjet (negative C_T) stays positive and ~0
    assert float(eng.thrust_coefficient(5.0, 20e3, 0)) == pytest.approx(0.03477, rel=1e-3)
    assert float(eng.specific_impulse(8.0, 30e3, 1)) == pytest.approx(
        float(deck.specific_impulse[1, 2, 2]), rel=1e-3
    )
    assert 0.0 < float(eng.thrust_coefficient(12.0, 20e3, 0)) < 1e-4


def test_deck_round_trip_in_newtons(tmp_path, vehicle):
    eng = vehicle.engine
    atm = standard_atmosphere()
    machs, alts = eng.mach[::10], eng.altitude[::8]
    mm, hh = np.meshgrid(machs, alts, indexing="ij")
    # the tabulated thrust before the operability fade (a deck carries no fade of its own)
    q = 0.5 * atm.density(hh) * (mm * atm.speed_of_sound(hh)) ** 2
    thrust = np.stack([eng.thrust_coefficient(mm, hh, k) * q * eng.reference_area for k in (0, 1)])
    isp = np.stack([eng.specific_impulse(mm, hh, k) for k in (0, 1)])
    deck = EngineDeck(("ramjet", "scramjet"), machs, alts, isp, thrust=thrust)
    path = tmp_path / "deck.csv"
    write_engine_deck(path, deck, comment="round trip\nsecond line")
    back = read_engine_deck(path)
    assert back.modes == deck.modes and back.thrust_coefficient is None
    np.testing.assert_array_equal(back.mach, machs)
    np.testing.assert_array_equal(back.altitude, alts)
    np.testing.assert_array_equal(back.thrust, thrust)
    np.testing.assert_array_equal(back.specific_impulse, isp)
    # an engine from a thrust deck reproduces the deck's thrust at its nodes
    rebuilt = TabulatedEngine.from_deck(
        back, vehicle.reference_area, atmosphere=atm, thrust_coefficient_smoothing=1e-6
    )
    for k in (0, 1):
        working = eng.thrust_coefficient(mm, hh, k) > 1e-3  # away from the positive part's knee
        np.testing.assert_allclose(
            rebuilt.max_thrust(mm, hh, k)[working], thrust[k][working], rtol=1e-6
        )


def _deck_text(rows: list[str], header: str = "mode,mach,altitude_m,thrust_N,isp_s") -> str:
    return "# test deck\n" + header + "\n" + "\n".join(rows) + "\n"


GOOD_ROWS = [f"ramjet,{m},{h},{1000 + m + h / 1e3},3000" for m in (3, 4) for h in (0, 1000)]


@pytest.mark.parametrize(
    ("rows", "header", "line", "column", "words"),
    [
        (
            GOOD_ROWS[:2] + ["ramjet,4,0,lots,3000"] + GOOD_ROWS[3:],
            None,
            5,
            "thrust_n",
            "not a number",
        ),
        (GOOD_ROWS[:3], None, None, None, "not rectangular"),
        (GOOD_ROWS + ["ramjet,3,0,1,1"], None, 7, None, "repeats the point of line 3"),
        (GOOD_ROWS[:1] + ["ramjet,-4,0,1,3000"] + GOOD_ROWS[2:], None, 4, "mach", "positive"),
        (GOOD_ROWS, "mode,mach,altitude_m,thrust_N,isp_s,colour", 2, "colour", "unknown column"),
        (GOOD_ROWS, "mode,mach,altitude_m,thrust_N,thrust_lbf,isp_s", 2, None, "more than one"),
        (GOOD_ROWS[:1] + ["ramjet,4,0,1"] + GOOD_ROWS[2:], None, 4, None, "4 values for 5"),
    ],
)
def test_malformed_deck_names_file_line_and_column(tmp_path, rows, header, line, column, words):
    path = tmp_path / "bad.csv"
    if header is not None and "colour" in header:
        rows = [r + ",red" for r in rows]
    if header is not None and "thrust_lbf" in header:
        rows = [r.replace(",3000", ",1,3000") for r in rows]
    path.write_text(_deck_text(rows, header or "mode,mach,altitude_m,thrust_N,isp_s"))
    with pytest.raises(DeckError) as info:
        read_engine_deck(path)
    err = info.value
    assert isinstance(err, ValueError)
    assert str(path) in str(err) and words in str(err)
    assert err.line == line and err.column == column
    if line is not None:
        assert f"line {line}" in str(err)
    if column is not None:
        assert repr(column) in str(err)


# --- vehicle file ---------------------------------------------------------------------------
def _vehicle_dict() -> dict:
    return yaml.safe_load(VEHICLE_FILE.read_text())


def test_vehicle_file_parses_units():
    config = load_vehicle_file(VEHICLE_FILE)
    assert config.reference_area == pytest.approx(6000.0 * FT2)
    assert config.rocket.max_thrust == pytest.approx(200_000.0 * C.LBF)
    assert config.rocket.specific_impulse == 450.0
    cyc = config.engine.cycle
    assert cyc.fuel_heating_value == pytest.approx(119.954e6)
    assert cyc.ramjet.combustor_exit_temperature_max == 2600.0
    assert cyc.capture_area.area[1] == pytest.approx(618.0 * FT2)
    assert config.engine.table.altitude_grid()[0] == -2000.0


def test_vehicle_config_rejects_unknown_key():
    data = _vehicle_dict()
    data["engine"]["cycle"]["compression"]["eficiency"] = 0.9
    with pytest.raises(ValidationError) as info:
        VehicleConfig.model_validate(data)
    errors = info.value.errors()
    assert any(
        e["type"] == "extra_forbidden"
        and e["loc"] == ("engine", "cycle", "compression", "eficiency")
        for e in errors
    )


def test_vehicle_config_rejects_bare_number_for_dimensional_field():
    data = _vehicle_dict()
    data["reference_area"] = 6000
    data["engine"]["cycle"]["ramjet"]["combustor_exit_temperature_max"] = 2600
    with pytest.raises(ValidationError) as info:
        VehicleConfig.model_validate(data)
    by_field = {e["loc"]: e["msg"] for e in info.value.errors()}
    assert "area" in by_field[("reference_area",)]
    assert "6000 ft**2" in by_field[("reference_area",)]  # the example names the unit form
    assert (
        "temperature" in by_field[("engine", "cycle", "ramjet", "combustor_exit_temperature_max")]
    )


def test_vehicle_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    data = _vehicle_dict()
    data["rocket"]["specific_impulse"] = "450 m"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(ValidationError) as info:
        load_vehicle_file(bad)
    assert str(bad) in str(info.value)
    assert info.value.errors()[0]["loc"] == ("rocket", "specific_impulse")
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: [unclosed\n")
    with pytest.raises(VehicleFileError, match="broken.yaml.*line"):
        load_vehicle_file(broken)


def test_vehicle_file_with_engine_deck_relative_to_file(tmp_path):
    data = _vehicle_dict()
    del data["engine"]["cycle"], data["engine"]["table"]
    data["engine"]["deck"] = "decks/engine.csv"
    (tmp_path / "decks").mkdir()
    (tmp_path / "decks" / "engine.csv").write_text(DECK_FILE.read_text())
    path = tmp_path / "v.yaml"
    path.write_text(yaml.safe_dump(data))
    vehicle = load_vehicle_file(path).to_domain(tmp_path)
    assert float(vehicle.engine.thrust_coefficient(3.0, 10e3, 0)) == pytest.approx(
        0.03558, rel=1e-3
    )
    data["engine"]["cycle"] = _vehicle_dict()["engine"]["cycle"]
    with pytest.raises(ValidationError, match="exactly one of cycle"):
        VehicleConfig.model_validate(data)
    data = _vehicle_dict()
    data["aero"] = {"model": "winged-cone-linear"}
    with pytest.raises(ValidationError, match="unknown aero model"):
        VehicleConfig.model_validate(data)


def test_smoothing_of_caps_is_small():
    """The smooth caps (cap_smoothing 50 K) move the cycle by about 1 % at most."""
    config = load_vehicle_file(VEHICLE_FILE)
    smooth = config.engine.cycle.to_cycle()
    hard = dataclasses.replace(smooth, cap_smoothing=0.0)
    machs = np.linspace(3.0, 21.0, 73)
    h = np.array([_altitude_on_q_line_exact(m) for m in machs])
    for k in (0, 1):
        a = hard.at_altitude(machs, h, k).specific_thrust
        b = smooth.at_altitude(machs, h, k).specific_thrust
        working = a > 100.0
        np.testing.assert_allclose(b[working], a[working], rtol=0.015)


def test_aero_deck_in_a_vehicle_file(tmp_path):
    """A CSV aero deck (alpha in degrees) named in the vehicle file reproduces its nodes."""
    from ssto_cli.model.vehicle.aero import WingedConeAero

    ref = WingedConeAero(variant="polynomial")
    machs, alphas = [3.0, 6.0, 10.0, 15.0, 20.0], [0.0, 3.0, 6.0, 9.0, 12.0]
    lines = ["# aero deck", "mach,alpha_deg,cl,cd"]
    for m in machs:
        for a in alphas:
            cl = float(ref.lift_coefficient(m, np.radians(a)))
            cd = float(ref.drag_coefficient(m, np.radians(a)))
            lines.append(f"{m!r},{a!r},{cl!r},{cd!r}")
    (tmp_path / "aero.csv").write_text("\n".join(lines) + "\n")
    data = _vehicle_dict()
    data["aero"] = {"model": "aero.csv"}
    path = tmp_path / "v.yaml"
    path.write_text(yaml.safe_dump(data))
    vehicle = load_vehicle_file(path).to_domain(tmp_path)
    for m in machs:
        for a in alphas:
            assert float(vehicle.aero.drag_coefficient(m, np.radians(a))) == pytest.approx(
                float(ref.drag_coefficient(m, np.radians(a))), rel=1e-9, abs=1e-12
            )
    (tmp_path / "aero.csv").write_text("mach,alpha_deg,cl\n3,0,0.1\n")
    with pytest.raises(DeckError, match="aero.csv, line 1, column 'cd'"):
        load_vehicle_file(path).to_domain(tmp_path)


def test_deck_from_raw_is_the_same_arithmetic_in_numpy_and_casadi(vehicle):
    """The raw decks and :meth:`deck_from_raw` give :meth:`deck_values` bit for bit (numpy),
    and the CasADi form of the same arithmetic (compiled into the slow control) agrees."""
    eng = vehicle.engine
    rng = np.random.default_rng(4)
    mach = rng.uniform(2.0, 26.0, 300)
    h = rng.uniform(-1e3, 110e3, 300)
    atm = eng.atmosphere
    rho, a = atm.density(h), atm.speed_of_sound(h)
    n = len(eng.modes)
    raw = eng.raw_deck_values(mach, h)
    assert raw.shape == (2 * n, 300)
    thrust, isp = eng.deck_values(mach, h, rho, a)
    t2, i2 = eng.deck_from_raw(raw[:n], raw[n:], mach, rho, a)
    assert np.array_equal(thrust, t2) and np.array_equal(isp, i2)
    s = [ca.SX.sym(x) for x in ("ct", "isp", "M", "rho", "a")]
    fn = ca.Function("deck", s, list(eng.deck_from_raw(*s)))
    for k in range(n):
        t_ca, i_ca = fn(raw[k], raw[n + k], mach, rho, a)
        np.testing.assert_allclose(t_ca.full().ravel(), thrust[k], rtol=1e-14, atol=1e-9)
        np.testing.assert_allclose(i_ca.full().ravel(), isp[k], rtol=1e-14)
