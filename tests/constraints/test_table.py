"""The constraint table: normalized forms, target modes, mission limits, catalog pre-screen."""

import math

import openmdao.api as om
import pytest
from openmdao.utils.assert_utils import assert_check_partials

from slv_mdao.constraints.constraints_comp import PAPER_CONSTRAINTS, ConstraintsComp
from slv_mdao.data.catalog import load_catalog
from slv_mdao.data.constraints import (
    BY_LIMIT,
    BY_OUTPUT,
    CONSTRAINT_TABLE,
    active_constraints,
    catalog_margins,
    margin,
    mission_limits,
)
from slv_mdao.data.earth import MU_EARTH, R_EARTH
from slv_mdao.trajectory.orbit import injection_orbit


def test_ids_and_outputs_unique():
    assert len({c.id for c in CONSTRAINT_TABLE}) == len(CONSTRAINT_TABLE)
    assert len(BY_OUTPUT) == len(CONSTRAINT_TABLE)
    assert all(c.limit_range[0] > 0 for c in CONSTRAINT_TABLE if c.limit)


def test_modes():
    paper = [c.id for c in active_constraints("paper", {})]
    assert paper == [f"C{i}" for i in range(1, 15)]
    orbit = [c.id for c in active_constraints("orbit", {})]
    assert orbit[:2] == ["O1", "O2"] and "O3" not in orbit
    assert not {"C1", "C2", "C7"} & set(orbit)
    assert "O3" in [c.id for c in active_constraints("orbit", {"max_eccentricity": 0.01})]
    with pytest.raises(ValueError):
        active_constraints("circular", {})


@pytest.mark.parametrize(
    "out, q, lim, ref, sign",
    [
        ("c01_final_velocity", 7500.0, 7560.0, None, +1),
        ("c01_final_velocity", 7600.0, 7560.0, None, -1),
        ("c07_flight_path_angle", -0.3, 0.2, None, +1),
        ("c07_flight_path_angle", 0.1, 0.2, None, -1),
        ("c08_diameter", 1.99, None, 1.39, +1),
        ("c13_exit_diameter", 0.8, 0.9, 0.83, +1),
        ("c13_exit_diameter", 0.7, 0.9, 0.83, -1),
        ("c12_stage3_thrust_to_weight", 1.5, 1.8, None, +1),
    ],
)
def test_signs(out, q, lim, ref, sign):
    assert sign * margin(BY_OUTPUT[out], q, lim, ref) > 0


def test_scaled_by_the_limit():
    assert margin(BY_OUTPUT["c01_final_velocity"], 0.9 * 7560.0, 7560.0) == pytest.approx(0.1)
    assert margin(BY_OUTPUT["c05_dynamic_pressure"], 93.5e3, 85e3) == pytest.approx(0.1)


def test_apogee_form():
    o2 = BY_OUTPUT["o2_apogee_altitude"]
    lim = 620e3
    for h_a in (600e3, 620e3, 650e3):
        a = R_EARTH + 0.5 * (590e3 + h_a)
        e = (h_a - 590e3) / (2 * a)
        p = a * (1 - e * e)
        g = margin(o2, e, lim, p)
        assert g == pytest.approx((1 - e) * (h_a - lim) / lim, rel=1e-12, abs=1e-15)
    # an unbound orbit violates it, and stays finite
    r = R_EARTH + 600e3
    hyp = injection_orbit(600e3, 1.2 * math.sqrt(2 * MU_EARTH / r), 0.0)
    g = margin(o2, float(hyp["eccentricity"]), lim, float(hyp["semi_latus_rectum"]))
    assert math.isfinite(g) and g > 0


def test_mission_limits():
    lim = mission_limits("paper", 600e3, 20e3, 0.2)
    assert lim["min_final_velocity"] == pytest.approx(7561.73, abs=0.01)
    assert lim["min_final_altitude"] == 600e3 and lim["max_flight_path_angle"] == 0.2
    lim = mission_limits("orbit", 500e3, 15e3, 0.2, 0.002)
    assert lim == {
        "min_perigee_altitude": 485e3,
        "max_apogee_altitude": 515e3,
        "max_eccentricity": 0.002,
    }
    assert all(k in BY_LIMIT for k in lim)


def test_catalog_prescreen():
    cat = load_catalog("builtin")
    g = catalog_margins(cat[12], cat[21])  # motor 21 is wider (1.99 m) than 12 (1.39 m)
    assert g["c08_diameter"] == pytest.approx(1.99 / 1.39 - 1) and g["c09_motor_mass"] < 0
    g = catalog_margins(cat[14], cat[25])  # the mass ratio, stage 2 over stage 1
    assert g["c09_motor_mass"] == pytest.approx(3650 / 5207 - 1)
    g = catalog_margins(cat[12], cat[23])
    assert g["c08_diameter"] == 0 and g["c09_motor_mass"] < 0


@pytest.mark.parametrize(
    "names",
    [
        PAPER_CONSTRAINTS,
        tuple(c.output for c in active_constraints("orbit", {"max_eccentricity": 0.01})),
        # a reliability-based design: B1-B4 on the shifted flights' apses
        tuple(
            c.output
            for c in active_constraints(
                "orbit", {c.limit: 1.0 for c in CONSTRAINT_TABLE if c.source == "reliability"}
            )
        ),
    ],
)
def test_component_partials(names):
    p = om.Problem(reports=False)
    p.model.add_subsystem("c", ConstraintsComp(names=names), promotes=["*"])
    p.setup(force_alloc_complex=True)
    ins = p.model.c.get_io_metadata(iotypes="input", return_rel_names=True)
    if "eccentricity" in ins:
        p.set_val("eccentricity", 0.003)
    p.run_model()
    outs = p.model.c.get_io_metadata(iotypes="output", return_rel_names=True)
    assert list(outs) == list(names)
    data = p.check_partials(method="fd", form="central", out_stream=None)
    assert_check_partials(data, atol=1e-6, rtol=1e-5)
