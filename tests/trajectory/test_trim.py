"""The trim stage's two apse burns, against the textbook Hohmann transfer and vis-viva."""

import math

import numpy as np
import pytest

from slv_mdao.data.earth import MU_EARTH as MU
from slv_mdao.data.earth import R_EARTH as RE
from slv_mdao.trajectory.trim import apse_speed, other_apse_radius, trim_correction

BAND = {"insertion_apse": 20.0e3, "other_apse": 50.0e3}
TARGET = 600.0e3


def hohmann(r1, r2):
    """Curtis, Orbital Mechanics for Engineering Students, Eq. (6.2)-(6.3): the two burns."""
    dv1 = math.sqrt(MU / r1) * (math.sqrt(2.0 * r2 / (r1 + r2)) - 1.0)
    dv2 = math.sqrt(MU / r2) * (1.0 - math.sqrt(2.0 * r1 / (r1 + r2)))
    return dv1, dv2


def test_a_circular_orbit_is_raised_by_a_hohmann_transfer():
    """300 km circular to 600 km circular, aim 0: the two Hohmann burns (168.1 m/s)."""
    dv1, dv2 = hohmann(RE + 300e3, RE + 600e3)
    out = trim_correction(300e3, 300e3, TARGET, BAND, 500.0, 0.0, 100e3)
    assert float(out["delta_v_used"]) == pytest.approx(dv1 + dv2, rel=1e-12)
    assert float(out["delta_v_used"]) == pytest.approx(168.14, abs=0.01)
    assert float(out["insertion_altitude"]) == pytest.approx(TARGET, abs=1e-6)
    assert float(out["other_altitude"]) == pytest.approx(TARGET, abs=1e-6)


def test_apse_speed_is_vis_viva_and_its_inverse():
    r, r2 = RE + 500e3, RE + 900e3
    a = 0.5 * (r + r2)
    assert apse_speed(r, r2) == pytest.approx(math.sqrt(MU * (2.0 / r - 1.0 / a)), rel=1e-14)
    assert apse_speed(r, r) == pytest.approx(math.sqrt(MU / r), rel=1e-14)
    assert other_apse_radius(r, apse_speed(r, r2)) == pytest.approx(r2, rel=1e-12)
    assert other_apse_radius(r, math.sqrt(2.0 * MU / r)) == math.inf  # escape


def test_a_short_budget_moves_the_orbit_as_far_as_it_goes():
    """10 m/s against a 450 km other apse: one burn of 10 m/s at the insertion apse, whose
    new orbit has the energy vis-viva gives for the apse speed plus 10 m/s."""
    out = trim_correction(590e3, 450e3, TARGET, BAND, 10.0, 0.5, 100e3)
    assert float(out["delta_v_used"]) == pytest.approx(10.0, rel=1e-12)
    r = RE + 590e3
    v = apse_speed(r, RE + 450e3) + 10.0
    a = 1.0 / (2.0 / r - v * v / MU)  # vis-viva
    assert RE + float(out["other_altitude"]) == pytest.approx(2.0 * a - r, rel=1e-10)
    assert float(out["insertion_altitude"]) == pytest.approx(590e3)  # not reached: untouched
    assert 450e3 < float(out["other_altitude"]) < TARGET - 25e3


def test_the_burns_aim_inside_the_band_and_leave_an_apse_alone_that_is_there():
    """aim 0.5: apses within half the band stay; outside, they end on its edge."""
    ins = np.array([600e3, 605e3, 650e3, 580e3])
    other = np.array([600e3, 640e3, 600e3, 500e3])
    out = trim_correction(ins, other, TARGET, BAND, 200.0, 0.5, 100e3)
    assert out["delta_v_used"][0] == 0.0 and out["other_altitude"][0] == 600e3
    np.testing.assert_allclose(out["insertion_altitude"], [600e3, 605e3, 610e3, 590e3], atol=1e-6)
    np.testing.assert_allclose(out["other_altitude"], [600e3, 625e3, 600e3, 575e3], atol=1e-6)


def test_the_cheaper_order_of_the_two_burns_is_flown():
    """650 x 520 km to 610 x 575 km (aim 0.5): both orders by vis-viva, the cheaper one."""

    def v(r, r_other):  # vis-viva at an apse: v^2 = mu (2 / r - 1 / a)
        return math.sqrt(MU * (2.0 / r - 2.0 / (r + r_other)))

    ri, ro, gi, go = (RE + h for h in (650e3, 520e3, 610e3, 575e3))
    order_a = abs(v(ri, go) - v(ri, ro)) + abs(v(go, gi) - v(go, ri))
    order_b = abs(v(ro, gi) - v(ro, ri)) + abs(v(gi, go) - v(gi, ro))
    assert abs(order_a - order_b) > 0.01  # the orders differ here
    out = trim_correction(650e3, 520e3, TARGET, BAND, 200.0, 0.5, 100e3)
    assert float(out["delta_v_used"]) == pytest.approx(min(order_a, order_b), rel=1e-10)
    assert float(out["insertion_altitude"]) == pytest.approx(610e3, abs=1e-3)
    assert float(out["other_altitude"]) == pytest.approx(575e3, abs=1e-3)


@pytest.mark.parametrize(
    ("ins", "other", "budget"),
    [
        (600e3, math.inf, 60.0),  # an escape
        (600e3, math.nan, 60.0),  # a failed flight
        (50e3, 600e3, 60.0),  # the vehicle itself below the floor
        (600e3, 450e3, 0.0),  # no budget
    ],
    ids=["escape", "nan", "insertion-below-floor", "no-budget"],
)
def test_no_correction(ins, other, budget):
    out = trim_correction(ins, other, TARGET, BAND, budget, 0.5, 100e3)
    assert float(out["delta_v_used"]) == 0.0
    assert float(out["insertion_altitude"]) == ins
    np.testing.assert_equal(float(out["other_altitude"]), other)


def test_a_low_perigee_is_raised_from_the_apogee_where_the_vehicle_is():
    """600 x 50 km (a third stage short of energy, injected at its apogee): the first burn
    is made at once at the insertion apse (order A), never half an orbit later at a perigee
    below the floor: the vis-viva speed change that puts the perigee on the band's aim."""

    def v(r, r_other):
        return math.sqrt(MU * (2.0 / r - 2.0 / (r + r_other)))

    out = trim_correction(600e3, 50e3, TARGET, BAND, 200.0, 0.5, 100e3)
    r, low, goal = RE + 600e3, RE + 50e3, RE + 575e3
    assert float(out["delta_v_used"]) == pytest.approx(v(r, goal) - v(r, low), rel=1e-10)
    assert float(out["other_altitude"]) == pytest.approx(575e3, abs=1e-3)
    assert float(out["insertion_altitude"]) == pytest.approx(600e3)
    # short of budget: as far as it goes, from the same apse
    short = trim_correction(600e3, 50e3, TARGET, BAND, 50.0, 0.5, 100e3)
    assert float(short["delta_v_used"]) == pytest.approx(50.0)
    a = 1.0 / (2.0 / r - (v(r, low) + 50.0) ** 2 / MU)
    assert RE + float(short["other_altitude"]) == pytest.approx(2.0 * a - r, rel=1e-10)
