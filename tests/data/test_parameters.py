"""The range tables: complete for the model, consistent with it and the data files."""

import math

import numpy as np
import pytest

from slv_mdao.data.catalog import COLUMN_RANGES, COLUMNS, load_catalog
from slv_mdao.data.constraints import CONSTRAINT_TABLE
from slv_mdao.data.materials import load_materials, load_propellants
from slv_mdao.data.parameters import (
    MATERIAL_RANGES,
    MISSION_RANGES,
    PARAMETER_RANGES,
    PROPELLANT_RANGES,
    REFERENCE_RANGES,
    SET_ELSEWHERE,
    VARIABLE_RANGES,
)
from slv_mdao.data.ranges import Range, clip, unit_slip
from slv_mdao.testing import PAPER_CASE

ALL_RANGES = {
    **{f"parameter {k}": r for k, r in PARAMETER_RANGES.items()},
    **{f"mission {k}": r for k, r in MISSION_RANGES.items()},
    **{f"variable {k}": r for k, r in VARIABLE_RANGES.items()},
    **{f"reference {k}": r for k, r in REFERENCE_RANGES.items()},
    **{f"column {k}": r for k, r in COLUMN_RANGES.items()},
    **{f"limit {c.id}": c.limit_valid for c in CONSTRAINT_TABLE if c.limit},
}


@pytest.fixture(scope="module")
def paper_problem():
    from slv_mdao.case import load_case
    from slv_mdao.model.problem import build_problem

    return build_problem(load_case(PAPER_CASE))


def _free(prob):
    from slv_mdao.model.problem import free_inputs

    return free_inputs(prob)


def test_every_free_input_has_a_range(paper_problem):
    """A new input of the model without a range (or a table that sets it) fails here."""
    from slv_mdao.case import load_case
    from slv_mdao.model.problem import build_problem

    # the orbit targets with the optional O3 (eccentricity) among them
    orbit = build_problem(
        load_case(PAPER_CASE.parent / "mission_50kg_800km.toml").with_overrides(
            {"max_eccentricity": "0.01"}
        )
    )
    # the 3-D flight with a target inclination: constraint I1 (and its margin input)
    plane = build_problem(load_case(PAPER_CASE.parent / "sso_600km_midlatitude.toml"))
    # a range corridor: constraints R1, R2 (and their margin inputs)
    corridor = build_problem(load_case(PAPER_CASE.parent / "alcantara_corridor.toml"))
    # a reliability-based design: constraints B1-B4 (their margins), the shifted flights
    modes = ("insertion_apse_high", "insertion_apse_low", "other_apse_high", "other_apse_low")
    robust = build_problem(
        load_case(PAPER_CASE.parent / "paper_guided_600km.toml").with_reliability(
            0.997, {m: {"stage3_isp": 1.0} for m in modes}
        )
    )
    every: set[str] = set()
    for prob in (paper_problem, orbit, plane, corridor, robust):
        free = set(_free(prob))
        every |= free
        missing = free - set(PARAMETER_RANGES) - set(SET_ELSEWHERE)
        assert not missing, f"free inputs without a range: {sorted(missing)}"
        assert not set(PARAMETER_RANGES) & set(SET_ELSEWHERE)
    assert set(PARAMETER_RANGES) <= every, "a range for no input"


def test_ranges_are_in_the_model_units_and_hold_the_defaults(paper_problem):
    from slv_mdao.model.problem import case_input_values

    free = _free(paper_problem)
    for name, rng in PARAMETER_RANGES.items():
        if name not in free:  # the margin of an orbit-mode or 3-D constraint (inputs there)
            assert name.endswith("_margin") and rng.units is None, name
            continue
        value, units, _ = free[name]
        assert rng.units == units, name
        for v in np.atleast_1d(value):
            assert float(v) in rng, (name, v)
    from slv_mdao.case import load_case

    for name, val in case_input_values(load_case(PAPER_CASE)).items():
        if name in PARAMETER_RANGES:
            assert val in PARAMETER_RANGES[name], name


def test_every_range_states_its_reason_and_is_an_interval():
    for name, rng in ALL_RANGES.items():
        assert rng.reason.strip(), f"{name}: no physical reason"
        assert rng.lo < rng.hi, name
        assert not math.isnan(rng.lo) and not math.isnan(rng.hi), name


def test_catalog_columns_all_ranged_in_their_units():
    numeric = {k for k, (_, _, typ) in COLUMNS.items() if typ is float}
    assert set(COLUMN_RANGES) == numeric
    for name, rng in COLUMN_RANGES.items():
        assert rng.units == COLUMNS[name][1], name
    for m in load_catalog().motors.values():
        for name, rng in COLUMN_RANGES.items():
            assert getattr(m, COLUMNS[name][0]) in rng, (m.id, name)


def test_data_files_lie_in_the_parameter_ranges():
    for group, mats in load_materials().items():
        for mat in mats.values():
            for key, rng in MATERIAL_RANGES[group].items():
                assert mat[key] in rng, (group, mat.name, key)
    for name, props in load_propellants().items():
        for key, rng in PROPELLANT_RANGES.items():
            assert props[key] in rng, (name, key)


def test_shipped_cases_lie_in_the_ranges():
    from slv_mdao.case import load_case

    for f in sorted(PAPER_CASE.parent.glob("*.toml")):
        case = load_case(f)
        for key, val in case.parameters.items():
            assert val in PARAMETER_RANGES[key], (f.name, key)


@pytest.mark.parametrize("name", sorted(PARAMETER_RANGES))
def test_model_is_finite_at_the_ends_of_each_range(paper_problem, name):
    """Every value a range admits evaluates to finite outputs (an open end: just inside)."""
    from slv_mdao.case import load_case

    prob = paper_problem
    outputs = ("gross_mass", "vehicle_length", "stage3_mass", "total_cost", "development_time")
    outputs += load_case(PAPER_CASE).constraint_names
    rng = PARAMETER_RANGES[name]
    if name.endswith("_margin") and name not in _free(prob):
        pytest.skip("the margin of a constraint the paper case does not apply")
    default = np.copy(prob.get_val(name))
    span = rng.hi - rng.lo
    try:
        for end, is_open, step in ((rng.lo, rng.lo_open, 1e-3), (rng.hi, rng.hi_open, -1e-3)):
            value = end + step * span if is_open else end
            prob.set_val(name, value)
            prob.run_model()
            for out in outputs:
                got = np.asarray(prob.get_val(out))
                assert np.all(np.isfinite(got)), (name, value, out, got)
    finally:
        prob.set_val(name, default)
        prob.run_model()


def test_limits_are_positive():
    for c in CONSTRAINT_TABLE:
        if c.limit:
            assert c.limit_range[0] > 0, c.id
            assert 0.0 not in c.limit_valid, c.id


@pytest.mark.parametrize(
    "value, rng, hint",
    [
        (1390.0, Range(0.1, 5.0, "m", "r"), "looks like mm (1390 mm = 1.39 m)"),
        (600.0, Range(8e4, 5e6, "m", "r"), "looks like km (600 km = 600000 m)"),
        (70.0, Range(1e5, 3e7, "Pa", "r"), "looks like bar (70 bar = 7e+06 Pa)"),
        (1520.0, Range(1e8, 5e9, "Pa", "r"), "looks like MPa"),
        (85.0, Range(5e3, 1e6, "Pa", "r"), "looks like kPa"),
        (450.0, Range(1e3, 1e7, "N", "r"), "looks like kN (450 kN = 450000 N)"),
        (93.5, Range(0.0, 1.0, None, "r", lo_open=True), "looks like a percentage"),
        (7.87, Range(500, 2e4, "kg/m**3", "r"), "looks like g/cm**3"),
        (2e6, Range(1.0, 10.0, "furlong", "r"), None),
        (2e3, Range(1.0, 10.0, "furlong", "r"), "looks like a factor of 1000 off"),
        (0.0, Range(0.1, 5.0, "m", "r"), None),
        (-1.39, Range(0.1, 5.0, "m", "r"), None),
        (2.0, Range(0.1, 5.0, "m", "r"), None),
    ],
)
def test_unit_slip(value, rng, hint):
    got = unit_slip(value, rng)
    assert (got is None) if hint is None else (hint in got), got


def test_isp_in_seconds():
    from slv_mdao.data.earth import G0

    got = unit_slip(283.1, COLUMN_RANGES["isp"])
    assert got.startswith("looks like s (283.1 s = ") and f"{283.1 * G0:g}" in got


def test_range_ends_and_words():
    k = PARAMETER_RANGES["specific_heat_ratio"]
    assert 1.0 not in k and 1.2 in k and 5.0 / 3.0 in k and math.nan not in k
    assert k.interval() == "(1, 1.66667]"
    assert Range(0, 1, None, "r", True, True).expected() == "strictly between 0 and 1"
    assert Range(0, 1, "m", "r").expected() == "between 0 and 1 m"
    assert Range(0, math.inf, "m", "r", lo_open=True).expected() == "above 0 m"
    assert "finite" in k.problem(math.inf)
    assert k.problem(1.2) is None


def test_clip():
    assert clip("abc") == "abc"
    cut = clip("x" * 100)
    assert len(cut) == 40 and cut.endswith("...")
