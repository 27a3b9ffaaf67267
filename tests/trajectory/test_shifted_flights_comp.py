"""``ShiftedFlightsComp``: the flights of a reliability-based design at its shifted points.

Checked against the independent path of the dispersion analysis (``FlightSampler``, which
flies the model's own trajectory component with one sample's dispersion inputs), so that
a shifted flight is the dispersed flight of the same inputs, and against the population
rule (row ``i`` of N designs is the one-design model at design ``i``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from slv_mdao.case import load_case
from slv_mdao.data.dispersions import DISPERSIONS
from slv_mdao.data.reliability import FAILURE_MODES
from slv_mdao.model.problem import build_problem
from slv_mdao.names import MOTOR_SLOTS, motor_index_name
from slv_mdao.optimization.dispersions import FlightSampler, problem_at
from slv_mdao.trajectory.guidance import insertion_apses
from slv_mdao.trajectory.shifted_flights_comp import FAILED_APSE, shifted_values

CASES = Path(__file__).resolve().parents[2] / "cases"
GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "certified_optimum.json"
#: one point per mode, each a different mix of dispersions (standard deviations)
POINTS = {
    "insertion_apse_high": {"stage1_thrust": 2.0, "vertical_time": -1.0},
    "insertion_apse_low": {"stage1_thrust": -1.5, "density": 1.0},
    "other_apse_high": {"stage3_isp": 2.5, "stage3_inert_mass": -1.0},
    "other_apse_low": {"stage3_isp": -2.5, "stage2_burn_time": 0.5},
}


@pytest.fixture(scope="module")
def guided():
    case = load_case(CASES / "paper_guided_600km.toml")
    design = json.loads(GOLDEN.read_text())["design"]
    return case, design


def test_each_shifted_flight_is_the_dispersed_flight_at_its_point(guided):
    case, design = guided
    robust = case.with_reliability(0.997, POINTS)
    prob = problem_at(robust, design)
    sampler = FlightSampler(problem_at(case, design), case)
    rows = shifted_values(POINTS, case.dispersions)
    for mode, row in zip(FAILURE_MODES, rows, strict=True):
        flown = sampler.fly(row)
        ins, other = insertion_apses(
            flown["final_altitude"], flown["perigee_altitude"], flown["apogee_altitude"]
        )
        expect = float(ins if mode.apse == "insertion" else other)
        assert float(prob.get_val(mode.quantity)[0]) == pytest.approx(expect, rel=1e-12)
    # the points are nominal + sigma u, input by input
    sig = case.dispersions
    j = [d.key for d in DISPERSIONS].index("stage1_thrust")
    assert rows[0, j] == 1.0 + 2.0 * sig["stage1_thrust"]
    assert rows[2, j] == 1.0  # a key a point does not give stays nominal


@pytest.mark.parametrize(
    "case_file, j2",
    [("alcantara_600km_equatorial.toml", False), ("sso_600km_midlatitude.toml", True)],
)
def test_over_the_rotating_earth_each_shifted_flight_is_the_dispersed_flight(case_file, j2):
    """The 3-D flight, guided from its site: due east from Alcantara (two-body apses) and
    to a sun-synchronous orbit over the oblate Earth (``[model] j2``: the azimuth aimed at
    the inclination on each flight, the mean apses the model judges), at the case's
    initial design."""
    from slv_mdao.case import parse_case

    base = load_case(CASES / case_file)
    if j2:
        doc = {**base.document, "model": {**base.document["model"], "j2": True}}
        base = parse_case(doc, base.source)
    case = base.with_overrides({"guidance.mode": "closed_loop"})
    robust = case.with_reliability(0.997, POINTS)
    prob = problem_at(robust, {})
    sampler = FlightSampler(problem_at(case, {}), case)
    assert sampler.mean_elements == j2
    for mode, row in zip(FAILURE_MODES, shifted_values(POINTS, case.dispersions), strict=True):
        flown = sampler.fly(row)
        assert flown["error"] == "" and flown["status"] == 0
        ins, other = insertion_apses(
            flown["final_altitude"], flown["perigee_altitude"], flown["apogee_altitude"]
        )
        expect = float(ins if mode.apse == "insertion" else other)
        assert float(prob.get_val(mode.quantity)[0]) == pytest.approx(expect, rel=1e-12), mode


def test_a_nominal_point_flies_the_nominal_flight(guided):
    case, design = guided
    prob = problem_at(case.with_reliability(None, {"other_apse_low": {}}), design)
    ins, other = insertion_apses(
        prob.get_val("final_altitude"),
        prob.get_val("perigee_altitude"),
        prob.get_val("apogee_altitude"),
    )
    assert prob.get_val("shifted_other_apse_low")[0] == other[0]


def test_the_constraints_hold_the_band_at_each_point(guided):
    case, design = guided
    prob = problem_at(case.with_reliability(0.997, POINTS), design)
    h, acc = case.mission["orbit_altitude"], case.accuracy
    for i, mode in enumerate(FAILURE_MODES, start=1):
        q = float(prob.get_val(mode.quantity)[0])
        edge = h + mode.side * acc[mode.band_key]
        g = float(prob.get_val(f"b{i}_{mode.name}")[0])
        # normalized like O1/O2: (q - L)/L above the band's top, (L - q)/L below its floor
        assert g == pytest.approx(mode.side * (q - edge) / edge, rel=1e-12)


def test_a_flight_that_cannot_fly_violates_its_mode(guided):
    case, design = guided
    prob = problem_at(case.with_reliability(None, POINTS), design)
    shifted = np.array(prob.get_val("shifted_dispersions"))
    j = [d.input for d in DISPERSIONS].index("stage1_thrust_factor")
    shifted[:, j] = 0.2  # a fifth of the thrust: no lift-off
    prob.set_val("shifted_dispersions", shifted)
    prob.run_model()
    h = case.mission["orbit_altitude"]
    for mode in FAILURE_MODES:
        assert prob.get_val(mode.quantity)[0] == h + mode.side * FAILED_APSE
    assert np.all(prob.get_val("b1_insertion_apse_high") > 0)
    assert np.all(prob.get_val("b4_other_apse_low") > 0)


def test_population_rows_are_the_one_design_model(guided):
    case, design = guided
    robust = case.with_reliability(0.997, POINTS)
    single = problem_at(robust, design)
    prob = build_problem(robust, n_designs=3)
    for name, value in design.items():
        if name in robust.variables:
            prob.set_val(name, np.full(3, float(value)))
    for slot in MOTOR_SLOTS:
        index = robust.motor_index(slot, int(design[slot]))
        prob.set_val(motor_index_name(slot), np.full(3, index, dtype=int))
    prob.set_val("motor_length", [design["motor_length"], 0.95, design["motor_length"]])
    prob.run_model()
    for mode in FAILURE_MODES:
        rows = prob.get_val(mode.quantity)
        assert rows[0] == single.get_val(mode.quantity)[0]  # bit for bit
        assert rows[2] == rows[0]
        assert rows[1] != rows[0]  # a longer third stage flies another flight


def test_the_group_differentiates_the_shifted_flights(guided):
    """compute_totals of a B constraint: the TrajectoryGroup's finite differences cover it."""
    case, design = guided
    prob = problem_at(case.with_reliability(0.997, POINTS), design)
    totals = prob.compute_totals(
        of=["b4_other_apse_low", "b1_insertion_apse_high"], wrt=["motor_length", "vertical_time"]
    )
    for of in ("b4_other_apse_low", "b1_insertion_apse_high"):
        for wrt, h in (("motor_length", 1e-4), ("vertical_time", 1e-3)):
            x0 = float(prob.get_val(wrt)[0])
            vals = []
            for x in (x0 - h, x0 + h):
                prob.set_val(wrt, x)
                prob.run_model()
                vals.append(float(prob.get_val(of)[0]))
            prob.set_val(wrt, x0)
            prob.run_model()
            central = (vals[1] - vals[0]) / (2 * h)  # model units, as compute_totals
            assert float(totals[of, wrt][0, 0]) == pytest.approx(central, rel=2e-3, abs=1e-6)


#: points far enough out (a specific impulse short in the upper stages) for the certified
#: design's guided flight to leave the band low, so that the trim stage has work to do
TRIM_POINTS = {
    "insertion_apse_low": {"stage2_isp": -2.0, "stage3_isp": -2.0, "stage1_thrust": -2.0},
    "other_apse_low": {"stage2_isp": -3.0, "stage3_isp": -3.0, "stage1_thrust": -3.0},
}


def test_with_a_trim_stage_each_shifted_flight_is_the_trimmed_dispersed_flight(guided, tmp_path):
    """A case with ``[trim]``: each mode's apse is the dispersed flight's after the trim's
    burns (the dispersion analysis's own columns, the same inputs); with no budget, the
    untrimmed apse of the same vehicle."""
    case, design = guided
    path = tmp_path / "trim.toml"
    path.write_text(case.to_toml() + "\n[trim]\ndelta_v = 40.0\ndry_mass = 0.0\n")
    trim_case = load_case(path)
    prob = problem_at(trim_case.with_reliability(0.997, TRIM_POINTS), design)
    sampler = FlightSampler(problem_at(trim_case, design), trim_case)
    moved = 0
    modes = [m for m in FAILURE_MODES if m.name in TRIM_POINTS]
    for mode, row in zip(modes, shifted_values(TRIM_POINTS, case.dispersions), strict=True):
        flown = sampler.fly(row)
        raw_ins, raw_other = insertion_apses(
            flown["final_altitude"], flown["perigee_altitude"], flown["apogee_altitude"]
        )
        key = "trimmed_insertion_altitude" if mode.apse == "insertion" else "trimmed_other_altitude"
        assert float(prob.get_val(mode.quantity)[0]) == pytest.approx(flown[key], rel=1e-12)
        raw = float(raw_ins if mode.apse == "insertion" else raw_other)
        moved += abs(flown[key] - raw) > 1e3
    assert moved >= 1  # the trim changed the other apse of the low point
    path.write_text(case.to_toml() + "\n[trim]\ndelta_v = 0.0\ndry_mass = 0.0\n")
    idle = load_case(path)  # a trim stage of no mass and no budget: the plain vehicle
    prob = problem_at(idle.with_reliability(0.997, TRIM_POINTS), design)
    plain = problem_at(case.with_reliability(0.997, TRIM_POINTS), design)
    for mode in modes:
        assert prob.get_val(mode.quantity)[0] == plain.get_val(mode.quantity)[0]
