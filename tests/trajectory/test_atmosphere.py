"""Atmosphere models against the ambiance package (0-80 km) and published US 1976 values."""

import numpy as np
import pytest
from ambiance import Atmosphere

from slv_mdao.trajectory.atmosphere import atmosphere, exponential, properties, us1976, vacuum


def test_us1976_matches_ambiance_0_to_80_km():
    z = np.linspace(0.0, 80000.0, 321)
    ours = atmosphere(z, "us1976")
    ref = Atmosphere(z)
    for key, val in (
        ("density", ref.density),
        ("pressure", ref.pressure),
        ("temperature", ref.temperature),
        ("speed_of_sound", ref.speed_of_sound),
    ):
        np.testing.assert_allclose(ours[key], val, rtol=5e-3, err_msg=key)


# U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562), Table I, geometric altitude: values at
# altitudes that are NOT knots of the interpolation table of the module.
# (z m, pressure Pa, density kg/m**3, kinetic temperature K)
PUBLISHED_1976 = [
    (140e3, 7.2028e-4, 3.831e-9, 559.63),
    (160e3, 3.0395e-4, 1.233e-9, 696.29),
    (180e3, 1.5271e-4, 5.194e-10, 790.07),
]
PUBLISHED_1976_DENSITY = [(220e3, 1.367e-10), (350e3, 7.014e-12), (450e3, 1.184e-12)]


@pytest.mark.parametrize("z, p_ref, rho_ref, t_ref", PUBLISHED_1976)
def test_us1976_above_86_km_against_published_table(z, p_ref, rho_ref, t_ref):
    rho, p, t, _ = us1976(z)
    assert rho == pytest.approx(rho_ref, rel=5e-3)
    assert p == pytest.approx(p_ref, rel=5e-3)
    assert t == pytest.approx(t_ref, abs=0.05)


@pytest.mark.parametrize("z, rho_ref", PUBLISHED_1976_DENSITY)
def test_us1976_density_above_86_km_between_knots(z, rho_ref):
    assert us1976(z)[0] == pytest.approx(rho_ref, rel=5e-3)


def test_us1976_continuous_at_86_km_and_decreasing():
    below = us1976(86000.0 - 1e-3)
    above = us1976(86000.0 + 1e-3)
    assert above[0] == pytest.approx(below[0], rel=1e-3)
    assert above[1] == pytest.approx(below[1], rel=1e-3)
    assert above[2] == pytest.approx(below[2], abs=0.01)
    z = np.linspace(0.0, 1.2e6, 2000)
    out = atmosphere(z)
    assert np.all(np.diff(out["density"]) < 0.0)
    assert np.all(np.diff(out["pressure"]) < 0.0)
    assert np.all(np.isfinite(out["speed_of_sound"]))


def test_us1976_sea_level_standard():
    rho, p, t, a = us1976(0.0)
    assert p == pytest.approx(101325.0, rel=1e-12)
    assert t == pytest.approx(288.15, rel=1e-12)
    assert rho == pytest.approx(1.2250, rel=1e-4)
    assert a == pytest.approx(340.29, rel=1e-4)


def test_exponential_is_isothermal_eq21():
    z = 7200.0
    rho, p, t, a = exponential(z)
    assert rho == pytest.approx(1.225 / np.e, rel=1e-12)
    assert p == pytest.approx(101325.0 / np.e, rel=1e-12)
    rho0, p0, t0, a0 = exponential(0.0)
    assert p / rho == pytest.approx(p0 / rho0, rel=1e-12)
    assert (t, a) == (t0, a0)
    assert a == pytest.approx(np.sqrt(1.4 * p0 / rho0), rel=1e-12)


def test_vacuum_and_dispatch():
    rho, p, _, a = vacuum(1234.0)
    assert rho == 0.0 and p == 0.0 and a > 300.0
    for code, fn in enumerate((us1976, exponential, vacuum)):
        assert properties(5.0e4, code) == fn(5.0e4)
    vec = atmosphere(np.array([[1.0e3, 2.0e4], [9.0e4, 3.0e5]]), "exponential")
    assert vec["density"].shape == (2, 2)
    assert vec["density"][1, 0] == exponential(9.0e4)[0]


def test_unknown_model_raises():
    with pytest.raises(ValueError):
        atmosphere(0.0, "mars")
