"""The performance chart of a fixed vehicle: payload against circular altitude."""

import csv
import json

import pytest

from slv_mdao.case import load_case
from slv_mdao.cli.main import main
from slv_mdao.names import CAPABILITY_CSV, CAPABILITY_FIGURE, CAPABILITY_JSON, MOTOR_SLOTS
from slv_mdao.optimization.capability import STAGE3_VARIABLES, fixed_vehicle
from slv_mdao.optimization.run import optimize
from slv_mdao.testing import PAPER_CASE


@pytest.fixture(scope="module")
def converged_run(tmp_path_factory):
    """A run of the paper's pair near its optimum: 4,000 evaluations, four SLSQP polishes.

    The payload at the run's orbit equals the run's payload only for a run at its optimum
    (a vehicle with a third stage larger than needed carries more), hence the budget. The
    search alone (no per-pair stage): the stage's SLSQP ends on the pair's exact optimum,
    whose active limits pin the fixed vehicle's payload; from there SLSQP found no payload
    at 550 km from any start tried (warm, the run's ascent, Latin-hypercube points), which
    these tests of the chart's mechanics do not ask about.
    """
    tmp = tmp_path_factory.mktemp("capability")
    text = PAPER_CASE.read_text().replace(
        "stage1_candidates = [11, 12, 13, 14]", "stage1_candidates = [12]"
    )
    text = text.replace(
        "stage2_candidates = [21, 22, 23, 24, 25, 26, 27]", "stage2_candidates = [22]"
    )
    case_file = tmp / "pair.toml"
    case_file.write_text(text)
    out = tmp / "run"
    res = optimize(
        load_case(case_file).with_settings(evidence="none"),
        pop_size=10,
        generations=400,
        seed=2,
        out_dir=out,
        progress=False,
    )
    assert res["best"] is not None
    return out, res


def test_fixed_vehicle_pins_the_motors_and_the_third_stage(paper_case):
    design = {n: v.initial for n, v in paper_case.variables.items()}
    design.update(stage1_motor=13, stage2_motor=23, motor_length=1.1)
    c = fixed_vehicle(paper_case, design)
    assert [m.id for m in c.candidates["stage1_motor"]] == [13]
    assert [m.id for m in c.candidates["stage2_motor"]] == [23]
    for n in STAGE3_VARIABLES:
        v = c.variables[n]
        assert v.lower == v.upper == v.initial == design[n]
    for n in ("coast2_time", "alpha_max"):
        assert c.variables[n].lower < c.variables[n].upper  # the ascent stays free


@pytest.mark.slow
def test_payload_falls_with_altitude_and_matches_the_run(converged_run, capsys):
    run_dir, res = converged_run
    argv = ["capability", str(run_dir), "--vary=orbit_altitude=550e3,600e3", "--workers=2"]
    assert main([*argv, "--quiet"]) == 0
    out = run_dir / "capability"
    table = json.loads((out / CAPABILITY_JSON).read_text())
    rows = {r["orbit_altitude"]: r for r in table["rows"]}
    assert rows[550e3]["feasible"] and rows[600e3]["feasible"]
    # a lower orbit takes less energy: the same vehicle carries more
    assert rows[550e3]["payload_mass_kg"] > rows[600e3]["payload_mass_kg"] + 1.0
    # at the run's own orbit the run's payload, within 1 %
    assert rows[600e3]["payload_mass_kg"] == pytest.approx(100.0, rel=0.01)
    # each orbit within 1 % of the orbit solved alone (no continuation: the run's ascent and
    # the Latin-hypercube starts), the vehicle fixed
    from slv_mdao.optimization.capability import (
        best_of_starts,
        case_limits,
        orbit_case,
        payload_upper,
    )
    from slv_mdao.optimization.study import parse_vary

    case = load_case(run_dir / "case.toml")
    vehicle, given = case_limits(
        fixed_vehicle(case, res["best"]["design"]), [parse_vary("orbit_altitude=550e3,600e3")]
    )
    for h in (550e3, 600e3):
        alone = best_of_starts(
            orbit_case(vehicle, {"orbit_altitude": h}, given), payload_upper(res["best"]), 100, 7
        )
        assert alone["feasible"] and alone["starts"] == 3
        assert rows[h]["payload_mass_kg"] == pytest.approx(alone["payload_mass_kg"], rel=0.01)
    assert table["motors"] == [12, 22]
    assert table["stage3"] == {n: res["best"]["design"][n] for n in STAGE3_VARIABLES}
    with (out / CAPABILITY_CSV).open() as fh:
        assert len(list(csv.DictReader(fh))) == 2
    assert (out / CAPABILITY_FIGURE).stat().st_size > 10_000
    assert "payload" in capsys.readouterr().out


def test_bad_capability_input_is_refused(refused, converged_run, tmp_path):
    run_dir, _ = converged_run
    out = tmp_path / "cap"
    refused(
        ["capability", run_dir, "--vary", "payload_mass=50,60", "--out", out],
        "--vary",
        "varies the orbit only",
        absent=[out],
    )
    refused(
        ["capability", run_dir, "--vary", "orbit_altitude=1e3", "--out", out],
        "--vary",
        "orbit_altitude = 1000",
        absent=[out],
    )
    refused(["capability", tmp_path, "--vary", "orbit_altitude=6e5"], "run_dir", "holds no run")
    refused(["capability", run_dir, "--vary", "orbit_altitude=6e5", "--maxiter", "0"], "--maxiter")


@pytest.mark.slow
def test_an_ascent_variable_held_by_its_bound_is_flagged(converged_run, tmp_path, capsys):
    """A window of coast2_time 20-21 s past the run's optimum: the payload's optimum sits on
    the window's lower end, which the chart flags (a bound, not a constraint, holds it).
    (30 s past it the kick no longer reaches the flight-path window with any payload.)"""
    run_dir, res = converged_run
    x = res["best"]["design"]["coast2_time"]
    out = tmp_path / "chart"
    argv = ["capability", str(run_dir), "--vary=orbit_altitude=600e3", "--workers=1"]
    argv += [f"--bounds=coast2_time={x + 20.0}:{x + 21.0}", "--out", str(out)]
    assert main(argv) == 0
    (row,) = json.loads((out / CAPABILITY_JSON).read_text())["rows"]
    assert row["feasible"], row["reason"]
    assert "coast2_time<" in row["at_bounds"]
    with (out / CAPABILITY_CSV).open() as fh:
        (written,) = list(csv.DictReader(fh))
    assert "coast2_time<" in written["at_bounds"].split()
    assert "at a bound: " in capsys.readouterr().out


def test_an_interior_optimum_is_not_flagged(paper_case):
    from slv_mdao.optimization.study import at_bounds

    design = {n: 0.5 * (v.lower + v.upper) for n, v in paper_case.variables.items()}
    assert at_bounds(paper_case, design) == []
    name, var = next(iter(paper_case.variables.items()))
    assert at_bounds(paper_case, {**design, name: var.upper}) == [f"{name}>"]


def _row(h, payload, feasible=True, inclination=None):
    r = {"orbit_altitude": h, "payload_mass_kg": payload, "feasible": feasible}
    if inclination is not None:
        r["inclination"] = inclination
    return dict(r, evaluations=10)


def test_a_trapped_lower_orbit_is_solved_again_from_the_higher_one():
    """Before: 82.5, 91.4, 100.3, 90.3 kg at 400-700 km were printed as they came."""
    from slv_mdao.optimization.capability import falling_with_altitude

    rows = [_row(400e3, 82.5), _row(500e3, 91.4), _row(600e3, 100.3), _row(700e3, 90.3)]
    seen = []

    def resolve(low, high):
        seen.append((low["orbit_altitude"], high["orbit_altitude"]))
        return {"feasible": True, "payload_mass_kg": high["payload_mass_kg"] + 10.0,
                "evaluations": 5}  # fmt: skip

    falling_with_altitude(rows, resolve)
    by_h = {r["orbit_altitude"]: r for r in rows}
    assert (500e3, 600e3) in seen and by_h[500e3]["payload_mass_kg"] == pytest.approx(110.3)
    assert by_h[500e3]["resolved"] and by_h[500e3]["evaluations"] == 15
    assert all(r["monotonic"] for r in rows)
    assert [r["payload_mass_kg"] for r in sorted(rows, key=lambda r: r["orbit_altitude"])] == (
        sorted((r["payload_mass_kg"] for r in rows), reverse=True)
    )


def test_a_point_that_stays_below_a_higher_orbit_is_flagged():
    from slv_mdao.optimization.capability import falling_with_altitude

    rows = [_row(400e3, 80.0), _row(600e3, 100.0), _row(400e3, 120.0, inclination=51.6)]
    falling_with_altitude(rows, lambda low, high: dict(low, payload_mass_kg=70.0))
    assert [r["monotonic"] for r in rows] == [False, True, True]  # other inclination: its own
    assert rows[0]["payload_mass_kg"] == 80.0  # a worse re-solve is not kept


def test_a_chart_that_falls_is_left_alone():
    from slv_mdao.optimization.capability import falling_with_altitude

    rows = [_row(400e3, 120.0), _row(600e3, 100.0), _row(800e3, 0.0, feasible=False)]
    falling_with_altitude(rows, lambda low, high: pytest.fail("nothing to re-solve"))
    assert all(r["monotonic"] for r in rows)


def _c3(case, design, payload):
    from slv_mdao.model.problem import build_problem

    c = case.with_overrides(
        {n: repr(float(design[n])) for n in case.variables if n not in MOTOR_SLOTS}
        | {"payload_mass": repr(payload)}
    )
    prob = build_problem(c, fixed_motors=True)
    prob.run_model()
    return float(prob.get_val("c03_axial_load")[0])


def test_the_axial_load_floors_the_payload_whatever_the_ascent(paper_case):
    """C3 is the payload's floor: g_C3 = 0 there, > 0 below, < 0 above, for any ascent.

    Before: a chart of the minimum-mass vehicle printed "none" above its own orbit with no
    reason (the tightest constraints of the last SLSQP point were C7, C2, C1).
    """
    from slv_mdao.optimization.capability import payload_floor

    design = {n: v.initial for n, v in paper_case.variables.items()}
    design.update(stage1_motor=12, stage2_motor=23, motor_length=0.95)
    floor = payload_floor(paper_case, design, upper=1000.0)
    assert floor["constraint"] == "C3" and floor["limit"] == 14.0
    m = floor["payload_kg"]
    assert 1.0 < m < 1000.0
    assert abs(_c3(paper_case, design, m)) < 1e-5
    assert _c3(paper_case, design, m - 1.0) > 0.0 > _c3(paper_case, design, m + 1.0)
    # another ascent (a longer vertical rise, a later pitch-over, other coasts): the same floor
    other = dict(design, vertical_time=5.5, pitchover_end_time=24.0, coast1_time=7.0)
    other.update(coast2_time=395.0, alpha_max=3.5, maneuver_param=0.4)
    again = payload_floor(paper_case, other, upper=1000.0)["payload_kg"]
    assert again == pytest.approx(m, abs=0.05)


def test_no_floor_when_the_lightest_payload_keeps_the_load(paper_case):
    from slv_mdao.optimization.capability import payload_floor

    design = {n: v.initial for n, v in paper_case.variables.items()}
    design.update(stage1_motor=12, stage2_motor=23)
    loose = paper_case.with_overrides({"max_axial_load_factor": "49"})
    assert payload_floor(loose, design, upper=1000.0) is None


def test_the_table_names_the_floor_and_the_bounds_of_an_unreached_orbit():
    from slv_mdao.post.study_report import format_capability

    table = {
        "axes": [{"name": "orbit_altitude"}],
        "motors": [12, 23],
        "run_dir": "RUN",
        "run_payload_kg": 100.0,
        "payload_floor": {"constraint": "C3", "payload_kg": 99.99, "limit": 14.0},
        "rows": [
            dict(_row(700e3, None, feasible=False), reason="no payload", at_bounds=["alpha_max<"]),
        ],
    }
    text = format_capability(table)
    assert "payload floor 99.99 kg: below it C3" in text and "limit 14" in text
    assert "at a bound: alpha_max<" in text
