"""U.S. Standard Atmosphere 1976 (ssto_cli.model.atmosphere): exact form and smooth model.

Sources: U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562), Table I (geometric altitude):
the rows of tests/data/us76_reference.csv (a copy of shared/reference/us76_reference.csv, with
its header's tolerances), the printed density nodes above 86 km (the package's
data/us76_density_above_86km.csv) and a few further printed rows quoted below.
"""

from __future__ import annotations

import csv
import filecmp
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ssto_cli.model.atmosphere import (
    GAMMA,
    M0,
    R0,
    R_STAR,
    Z_MAX_EXACT,
    Z_MIN_EXACT,
    AtmosphereRangeError,
    altitude_for_density,
    altitude_for_dynamic_pressure,
    geopotential_altitude,
    smooth_model_error,
    standard_atmosphere,
    us76,
)
from ssto_cli.model.constants import G0, PSF

DATA = Path(__file__).parent / "data"
SHARED_REFERENCE = Path(__file__).parents[2] / "shared" / "reference"

# Layer bases of Table 4 (geopotential), as geometric altitudes, plus the 86-120 km joints.
LAYER_BOUNDARIES_M = [
    float(R0 * h / (R0 - h))
    for h in (11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0, 84_852.0)
] + [91_000.0, 110_000.0, 120_000.0]


def read_rows(text: str) -> list[dict[str, str]]:
    return list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))


REFERENCE = read_rows((DATA / "us76_reference.csv").read_text())
DENSITY_NODES = read_rows(
    resources.files("ssto_cli.model").joinpath("data", "us76_density_above_86km.csv").read_text()
)


@pytest.fixture(scope="module")
def atm():
    return standard_atmosphere()


# --- exact form against the printed tables -------------------------------------------------
@pytest.mark.parametrize("row", REFERENCE, ids=[r["z_m"] for r in REFERENCE])
def test_exact_form_matches_table_i(row):
    """Tolerances from the CSV header: below 86 km rtol 1e-4 (p, rho) and 0.01 K; above,
    1e-3 (four printed digits). Pressure above 86 km is hydrostatic, not the standard's
    species sum: 5e-3 there (documented in docs/models.md)."""
    z = float(row["z_m"])
    s = us76(z)
    closed_form = z <= 86_000.0
    if closed_form:
        assert float(s.temperature) == pytest.approx(float(row["T_K"]), abs=0.01)
        assert float(s.pressure) == pytest.approx(float(row["p_Pa"]), rel=1e-4)
        assert float(s.density) == pytest.approx(float(row["rho_kg_m3"]), rel=1e-4)
    else:
        assert float(s.temperature) == pytest.approx(float(row["T_K"]), rel=1e-3)
        assert float(s.pressure) == pytest.approx(float(row["p_Pa"]), rel=5e-3)
        assert float(s.density) == pytest.approx(float(row["rho_kg_m3"]), rel=1e-3)
    if row["a_m_s"]:
        # Printed to 0.01 m/s.
        assert float(s.speed_of_sound) == pytest.approx(float(row["a_m_s"]), abs=0.01)


def test_exact_form_reproduces_the_density_nodes():
    z = np.array([float(r["z_km"]) * 1e3 for r in DENSITY_NODES])
    rho = np.array([float(r["rho_kg_m3"]) for r in DENSITY_NODES])
    inside = z <= Z_MAX_EXACT
    got = us76(z[inside]).density
    # The 86 km node is the closed form's 6.95782e-6 (printed 6.958e-6); the others exactly.
    np.testing.assert_allclose(got[1:], rho[inside][1:], rtol=1e-12)
    assert got[0] == pytest.approx(rho[0], rel=5e-5)


# Table I rows between or beyond the nodes: z km -> (T K, p Pa, rho kg/m^3), as printed.
TABLE_I_UPPER = {
    95: (188.42, 7.5966e-2, 1.393e-6),
    130: (469.27, 1.2505e-3, 8.152e-9),
    140: (559.63, 7.2028e-4, 3.831e-9),
    150: (634.39, 4.5422e-4, 2.076e-9),
    200: (854.56, 8.4736e-5, 2.541e-10),
    300: (976.01, 8.7704e-6, 1.916e-11),
}


@pytest.mark.parametrize("z_km", sorted(TABLE_I_UPPER))
def test_upper_model_against_further_table_i_rows(z_km):
    """T from Eqs. (25)-(32) to the printed 0.01 K; p (hydrostatic) within 5e-3; rho at
    140 km, between the 130 and 150 km nodes, within 3e-3 (the interpolation error)."""
    t, p, rho = TABLE_I_UPPER[z_km]
    s = us76(z_km * 1e3)
    assert float(s.temperature) == pytest.approx(t, abs=0.005)
    assert float(s.pressure) == pytest.approx(p, rel=5e-3)
    assert float(s.density) == pytest.approx(rho, rel=3e-3)


def test_speed_of_sound_above_86_km_is_the_documented_continuation():
    z = np.array([90e3, 120e3, 200e3])
    s = us76(z)
    np.testing.assert_allclose(
        s.speed_of_sound, np.sqrt(GAMMA * R_STAR * s.temperature / M0), rtol=1e-15
    )


def test_86_km_joint_is_continuous_in_rho_and_p_with_the_standards_slopes():
    z86 = 86_000.0
    below, above = us76(z86), us76(z86 + 1e-6)  # closed form at 86 km; upper model above
    assert float(above.density) == pytest.approx(float(below.density), rel=1e-8)
    assert float(above.pressure) == pytest.approx(float(below.pressure), rel=1e-8)
    # d ln(rho)/dz = -(dH/dz) (g0 M0 / (R* T_M) + L / T_M): L = -2 K/km' below (Table 4),
    # isothermal above (T = T7 for 86-91 km, Eq. (25)). (Table 4's last base, 84.852 km', is
    # 5 cm below 86 km: the slope below is taken just under that sliver.)
    h = 1.0
    t_m = 186.946
    dhdz = (R0 / (R0 + z86)) ** 2
    slope_below = np.log(us76(z86 - h).density / us76(z86 - 2 * h).density) / h
    slope_above = np.log(us76(z86 + h).density / us76(z86).density) / h
    assert slope_below == pytest.approx(-dhdz * (G0 * M0 / (R_STAR * t_m) - 2e-3 / t_m), rel=1e-4)
    assert slope_above == pytest.approx(-dhdz * G0 * M0 / (R_STAR * t_m), rel=1e-4)
    # The printed nodes at 86 and 87 km agree with that slope.
    printed = np.log(5.824e-6 / 6.958e-6) / 1e3
    assert printed == pytest.approx(slope_above, rel=2e-3)


def test_exact_form_is_vectorized_and_checks_its_range():
    z = np.linspace(Z_MIN_EXACT, Z_MAX_EXACT, 12).reshape(3, 4)
    s = us76(z)
    assert s.density.shape == s.pressure.shape == (3, 4)
    assert np.all(np.diff(s.pressure.ravel()) < 0) and np.all(np.diff(s.density.ravel()) < 0)
    for bad in (Z_MIN_EXACT - 1.0, Z_MAX_EXACT + 1.0, np.nan):
        with pytest.raises(ValueError, match="outside"):
            us76(bad)
    with pytest.raises(ValueError):
        us76(np.array([0.0, 1e6]))


def test_geopotential_altitude_is_eq_18():
    assert float(geopotential_altitude(86_000.0)) == pytest.approx(84_852.05, abs=0.01)


def test_copies_of_the_shared_reference_are_unchanged():
    if not SHARED_REFERENCE.is_dir():
        pytest.skip(f"no shared reference folder at {SHARED_REFERENCE} to compare the copies to")
    assert filecmp.cmp(DATA / "us76_reference.csv", SHARED_REFERENCE / "us76_reference.csv")
    packaged = resources.files("ssto_cli.model").joinpath("data", "us76_density_above_86km.csv")
    assert packaged.read_text() == (SHARED_REFERENCE / "us76_density_above_86km.csv").read_text()


# --- smooth model --------------------------------------------------------------------------
def test_smooth_model_is_within_0p2_percent_of_the_exact_form(atm):
    errors = smooth_model_error(atm, spacing=20.0)
    for band, err in errors.items():
        assert err["density"] < 2e-3, band
        assert err["speed_of_sound"] < 2e-3, band
        assert err["temperature"] < 2e-3, band
        assert err["pressure"] < 2e-3, band


@pytest.mark.parametrize("sym", [ca.SX, ca.MX], ids=["SX", "MX"])
def test_smooth_model_numpy_and_casadi_agree(atm, sym):
    z = np.random.default_rng(86).uniform(-2e3, 200e3, 60)
    zs = sym.sym("z")
    names = [
        "density",
        "speed_of_sound",
        "temperature",
        "pressure",
        "inverse_scale_height",
        "d_inverse_scale_height",
    ]
    f = ca.Function("atm", [zs], [getattr(atm, n)(zs) for n in names])
    if sym is ca.MX:
        f = f.expand()  # the optimizer expands MX graphs to SX
    symbolic = np.array([[float(v) for v in f(p)] for p in z])
    for k, name in enumerate(names):
        np.testing.assert_allclose(symbolic[:, k], getattr(atm, name)(z), rtol=1e-12, err_msg=name)


def test_beta_is_minus_the_log_derivative_of_density(atm):
    # Off the knots (every 500 m below 130 km), where the spline pieces are polynomials.
    z = np.array([5e3, 15e3, 25e3, 40e3, 60e3, 75e3, 100e3, 115e3, 150e3, 190e3]) + 123.0
    h = 0.5
    fd_smooth = -(np.log(atm.density(z + h)) - np.log(atm.density(z - h))) / (2 * h)
    np.testing.assert_allclose(atm.inverse_scale_height(z), fd_smooth, rtol=1e-8)
    # Against the exact form, away from the layer joints, within the fit error.
    fd_exact = -(np.log(us76(z + h).density) - np.log(us76(z - h).density)) / (2 * h)
    np.testing.assert_allclose(atm.inverse_scale_height(z), fd_exact, rtol=1e-3)
    fd_beta = (atm.inverse_scale_height(z + h) - atm.inverse_scale_height(z - h)) / (2 * h)
    np.testing.assert_allclose(atm.d_inverse_scale_height(z), fd_beta, rtol=1e-6, atol=1e-9 * 1e-5)


@pytest.mark.parametrize("z_joint", LAYER_BOUNDARIES_M, ids=lambda z: f"{z / 1e3:.2f}km")
def test_smooth_model_is_c2_across_the_layer_joints(atm, z_joint):
    """The exact density slope jumps at the T_M layer bases; the model's d beta/dz does not."""
    eps = 1e-3
    below = atm.d_inverse_scale_height(z_joint - eps)
    above = atm.d_inverse_scale_height(z_joint + eps)
    assert np.isfinite(below) and np.isfinite(above)
    # Continuous: over 2 mm it changes by no more than 2 mm times its largest slope.
    assert abs(above - below) < 1e-12
    assert abs(below) < 1e-6  # bounded: beta changes by < 1e-6 1/m per metre


def test_exact_density_slope_jumps_where_the_smooth_model_rounds_it(atm):
    z11 = LAYER_BOUNDARIES_M[0]
    h = 1.0
    beta_below = -np.log(us76(z11).density / us76(z11 - h).density) / h
    beta_above = -np.log(us76(z11 + h).density / us76(z11).density) / h
    # beta = g M0 / (R* T_M) + (dT_M/dz) / T_M: as the T_M slope goes from -6.5 K/km' to 0,
    # beta rises by 6.5e-3 / T_M (dH/dz), about 3e-5 1/m, at the tropopause.
    assert beta_above - beta_below == pytest.approx(
        6.5e-3 / 216.65 * (R0 / (R0 + z11)) ** 2, rel=1e-2
    )
    smooth_jump = atm.inverse_scale_height(z11 - h) - atm.inverse_scale_height(z11 + h)
    assert abs(smooth_jump) < 0.1 * (beta_above - beta_below)


def test_smooth_model_clamps_outside_its_range(atm):
    assert atm.density(-10e3) == atm.density(atm.z_min)
    assert atm.density(500e3) == atm.density(atm.z_max)
    assert (atm.z_min, atm.z_max) == (-2e3, 200e3)
    assert standard_atmosphere() is atm


# --- altitude for a dynamic pressure --------------------------------------------------------
def test_altitude_for_the_papers_initial_point():
    """M 3 at q = 2000 lbf/ft^2 (paper, initial conditions) is near 13.55 km (44,470 ft).

    Independent check: below 86 km rho a^2 = gamma p, so q = gamma p M^2 / 2 fixes p; in the
    isothermal layer 11-20 km' the closed form inverts to H, then z = r0 H / (r0 - H).
    """
    q, mach = 2000.0 * PSF, 3.0
    assert q == pytest.approx(95_760.5, abs=0.1)
    z = altitude_for_dynamic_pressure(q, mach)
    p = 2.0 * q / (GAMMA * mach**2)
    h = 11_000.0 + np.log(22_632.06 / p) * R_STAR * 216.65 / (G0 * M0)
    assert z == pytest.approx(R0 * h / (R0 - h), abs=2.0)
    atm = standard_atmosphere()
    assert atm.dynamic_pressure(z, mach) == pytest.approx(q, rel=1e-10)
    exact = us76(z)
    assert 0.5 * exact.density * (mach * exact.speed_of_sound) ** 2 == pytest.approx(q, rel=1e-4)


def test_altitude_for_density_round_trip():
    atm = standard_atmosphere()
    for z in (0.0, 30e3, 80e3, 150e3):
        assert altitude_for_density(float(atm.density(z))) == pytest.approx(z, abs=1e-3)


@pytest.mark.parametrize("q", [5e6, 1e-5])  # above sea level's 5e5 Pa; below 200 km's 4e-4
def test_impossible_dynamic_pressure_is_a_range_error(q):
    with pytest.raises(AtmosphereRangeError, match="no altitude") as info:
        altitude_for_dynamic_pressure(q, 3.0)
    assert isinstance(info.value, ValueError)
    with pytest.raises(ValueError, match="positive"):
        altitude_for_dynamic_pressure(-1.0, 3.0)


def test_density_and_speed_of_sound_in_one_call_are_the_two_methods_to_rounding():
    atm = standard_atmosphere()
    z = np.concatenate([np.random.default_rng(5).uniform(-5e3, 210e3, 400),
                        atm.ln_density_spline.knots])
    rho, a = atm.density_and_speed_of_sound(z)
    # rho = exp(ln rho): an error of a few ULPs of |ln rho| (up to about 30) in relative terms
    np.testing.assert_allclose(rho, atm.density(z), rtol=1e-13, atol=0.0)
    np.testing.assert_allclose(a, atm.speed_of_sound(z), rtol=1e-14, atol=0.0)
