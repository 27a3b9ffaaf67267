"""Trade studies: grid specs, bad input, the physics over a 3 x 3 grid, kill and resume."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from slv_mdao.case import load_case
from slv_mdao.cli.main import main
from slv_mdao.feasibility import is_feasible
from slv_mdao.names import (
    CASE_FILE,
    POINT_RESULT_FILE,
    STUDY_CSV,
    STUDY_JSON,
    STUDY_POINTS_DIR,
    STUDY_REPORT,
)
from slv_mdao.optimization.study import grid, parse_vary
from slv_mdao.testing import PAPER_CASE

EXE = str(Path(sys.executable).with_name("slv-mdao"))


def env():
    return dict(os.environ, OPENMDAO_REPORTS="0", MPLBACKEND="Agg")


def one_pair_case(tmp_path: Path) -> Path:
    """The paper's case with the paper's pair 12+22 as the only candidates."""
    text = PAPER_CASE.read_text().replace(
        "stage1_candidates = [11, 12, 13, 14]", "stage1_candidates = [12]"
    )
    text = text.replace(
        "stage2_candidates = [21, 22, 23, 24, 25, 26, 27]", "stage2_candidates = [22]"
    )
    f = tmp_path / "pair.toml"
    f.write_text(text)
    return f


def test_grid_specs():
    ax = parse_vary("payload_mass=50:250:5")
    assert ax.name == "payload_mass" and ax.values == (50.0, 100.0, 150.0, 200.0, 250.0)
    alt = parse_vary("orbit_altitude=400e3,600e3,800e3")
    assert alt.values == (4e5, 6e5, 8e5)
    pts = grid([ax, alt])
    assert len(pts) == 15 and pts[0] == {"payload_mass": 50.0, "orbit_altitude": 4e5}
    assert pts[1] == {"payload_mass": 50.0, "orbit_altitude": 6e5}  # the last axis fastest


@pytest.mark.parametrize(
    "spec, needle",
    [
        ("payload_mass=50:250", "a:b:n"),
        ("payload_mass", "NAME="),
        ("stage1_motor=11,12", "not a [mission] field"),
        ("safety_factor=1.2,1.5", "not a [mission] field"),
        ("payload_mass=50:250:x", "not an integer"),
        ("payload_mass=50:250:0", "n = 0"),
        ("payload_mass=50,abc", "not a number"),
        ("payload_mass=50,nan", "not finite"),
        ("payload_mass=50,50", "twice"),
        ("payload_mass=-5,50", "payload_mass = -5"),  # the range --set uses
        ("orbit_altitude=600e3,5e9", "orbit_altitude = 5e+09"),
        ("inclination=10,20", "needs a [site]"),  # a 2-D case has no inclination
    ],
)
def test_bad_vary_is_refused_in_one_line(refused, tmp_path, spec, needle):
    out = tmp_path / "study"
    refused(["study", PAPER_CASE, "--vary", spec, "--out", out], "--vary", needle, absent=[out])


def test_other_bad_study_input_is_refused(refused, tmp_path):
    out = tmp_path / "study"
    refused(["study", PAPER_CASE, "--out", out], "--vary", absent=[out])
    refused(
        [
            "study",
            PAPER_CASE,
            "--vary",
            "payload_mass=1,2",
            "--vary",
            "payload_mass=3",
            "--out",
            out,
        ],
        "--vary",
        "twice",
        absent=[out],
    )
    refused(
        ["study", PAPER_CASE, "--vary", "payload_mass=1,2", "--bounds", "coast2_time=900:800"],
        "--bounds",
        "coast2_time=900:800",
    )
    refused(
        ["study", PAPER_CASE, "--vary", "payload_mass=1,2", "--bounds", "gross_mass=1:2"],
        "--bounds",
        "not a continuous design variable",
    )
    refused(["study", PAPER_CASE, "--vary", "payload_mass=1,2", "--workers", "0"], "--workers")
    full = tmp_path / "full"
    full.mkdir()
    (full / "notes.txt").write_text("mine")
    refused(
        ["study", PAPER_CASE, "--vary", "payload_mass=1,2", "--out", full],
        "--out",
        "not empty",
        untouched=[full],
    )
    refused(["study", "--resume", full], "--resume", "holds no study", untouched=[full])


@pytest.fixture(scope="module")
def physics_study(tmp_path_factory):
    """A 3 x 3 study of the paper's pair, each point certified (SLSQP to convergence)."""
    tmp = tmp_path_factory.mktemp("physics")
    case = one_pair_case(tmp)
    out = tmp / "study"
    argv = [
        "study",
        str(case),
        "--vary=payload_mass=60:140:3",
        "--vary=orbit_altitude=550e3:650e3:3",
        "--bounds=coast2_time=200:800",
        "--pop=10",
        "--gen=2",
        "--certify",
        "--workers=2",
        "--quiet",
        f"--out={out}",
    ]
    assert main(argv) == 0
    return out


#: Gross mass may fall by this much between neighbouring points before it counts as a
#: fall: the optimizer's convergence (SLSQP to 1e-8 on the scaled objective, about 0.2 kg).
#: It may stay flat: where C3 (axial load at stage-2 burnout) binds, the mass above stage
#: 2 is held at its minimum and a lighter payload only means a heavier third stage.
MASS_TOL_KG = 1.0


@pytest.mark.slow
def test_gross_mass_grows_with_payload_and_altitude(physics_study):
    study = json.loads((physics_study / STUDY_JSON).read_text())
    assert study["complete"] and study["points_done"] == 9
    rows = {(r["payload_mass"], r["orbit_altitude"]): r for r in study["rows"]}
    payloads = sorted({k[0] for k in rows})
    alts = sorted({k[1] for k in rows})
    feasible = {k: r["gross_mass_kg"] for k, r in rows.items() if r["feasible"]}
    assert len(feasible) >= 6, f"only {len(feasible)} feasible points"
    checked = 0
    for h in alts:
        for a, b in zip(payloads, payloads[1:], strict=False):
            if (a, h) in feasible and (b, h) in feasible:
                assert feasible[(b, h)] >= feasible[(a, h)] - MASS_TOL_KG, (a, b, h)
                checked += 1
    for m in payloads:
        for a, b in zip(alts, alts[1:], strict=False):
            if (m, a) in feasible and (m, b) in feasible:
                assert feasible[(m, b)] >= feasible[(m, a)] - MASS_TOL_KG, (m, a, b)
                checked += 1
    assert checked >= 6


@pytest.mark.slow
def test_best_pair_is_feasible_at_its_point(physics_study):
    from slv_mdao.model.results import evaluate

    study = json.loads((physics_study / STUDY_JSON).read_text())
    for r in study["rows"]:
        if not r["feasible"]:
            continue
        key = f"{r['stage1_motor']}-{r['stage2_motor']}"
        assert r["pairs"][key] is not None
        folder = physics_study / r["run_dir"]
        if r["source"] == "certificate":
            design = json.loads((folder / "certificate" / "certificate.json").read_text())["best"][
                "design"
            ]
        else:
            design = json.loads((folder / "result.json").read_text())["best"]["design"]
        case = load_case(folder / CASE_FILE)
        _, res = evaluate(case.with_overrides({k: repr(v) for k, v in design.items()}))
        assert is_feasible(res["constraints"]), r["index"]
        assert res["gross_mass_kg"] == pytest.approx(r["gross_mass_kg"], rel=1e-9)
        assert case.mission["payload_mass"] == r["payload_mass"]
        assert case.mission["orbit_altitude"] == r["orbit_altitude"]


@pytest.mark.slow
def test_study_files_and_report(physics_study, capsys):
    with (physics_study / STUDY_CSV).open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 9
    for col in ("payload_mass", "orbit_altitude", "stage1_motor", "stage2_motor"):
        assert col in rows[0]
    for col in ("gross_mass_kg", "feasible", "tightest", "evaluations", "wall_time_s", "run_dir"):
        assert col in rows[0]
    assert all((physics_study / r["run_dir"] / POINT_RESULT_FILE).is_file() for r in rows)
    assert main(["report", str(physics_study)]) == 0
    text = (physics_study / STUDY_REPORT).read_text()
    for fig in ("study_map", "study_edges", "study_mass"):
        assert (physics_study / "figures" / f"{fig}.png").stat().st_size > 10_000
        assert f"figures/{fig}.png" in text
    assert "Where each pair stops being feasible" in text


def test_a_point_that_fails_is_a_row_and_never_stops_the_study(tmp_path, monkeypatch):
    import slv_mdao.optimization.run as run
    from slv_mdao.optimization.study import run_study

    def broken(case, **kwargs):
        if case.mission["payload_mass"] == 2.0:
            raise FloatingPointError("the model blew up")
        return real(case, **kwargs)

    real = run.optimize
    monkeypatch.setattr(run, "optimize", broken)
    case = load_case(PAPER_CASE).with_settings(pop_size=4, generations=1)
    study = run_study(case, [parse_vary("payload_mass=1,2")], out_dir=tmp_path / "s")
    bad = study["rows"][1]
    assert study["complete"] and len(study["rows"]) == 2
    assert bad["feasible"] is False and "FloatingPointError: the model blew up" in bad["reason"]
    assert study["rows"][0]["status"] == "finished"


def _resume(out):
    """``slv-mdao study --resume OUT --quiet --no-report``, its completed process."""
    return subprocess.run(
        [EXE, "study", "--resume", str(out), "--quiet", "--no-report"],
        env=env(),
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.mark.slow
def test_a_killed_study_resumes_point_by_point(tmp_path):
    out = tmp_path / "study"
    cmd = [EXE, "study", str(PAPER_CASE), "--vary=payload_mass=80:120:3", "--pop=10", "--gen=2"]
    cmd += ["--workers=1", "--quiet", "--no-report", f"--out={out}"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env())
    first = out / STUDY_POINTS_DIR / "0" / POINT_RESULT_FILE
    try:
        t0 = time.time()
        while time.time() - t0 < 300 and proc.poll() is None and not first.is_file():
            time.sleep(0.05)
        assert first.is_file(), proc.stderr.read().decode() if proc.poll() is not None else ""
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    partial = json.loads((out / STUDY_JSON).read_text())
    assert not partial["complete"] and 1 <= partial["points_done"] < 3
    kept = first.stat().st_mtime_ns
    r = _resume(out)
    assert r.returncode == 0, r.stderr
    study = json.loads((out / STUDY_JSON).read_text())
    assert study["complete"] and [row["index"] for row in study["rows"]] == [0, 1, 2]
    assert [row["payload_mass"] for row in study["rows"]] == [80.0, 100.0, 120.0]
    assert first.stat().st_mtime_ns == kept  # the finished point was not run again
    assert all(row["status"] == "finished" for row in study["rows"])
    # the wall time counts both sessions, and a finished study resumes to itself
    assert study["wall_time_s"] > partial["wall_time_s"]
    r = _resume(out)
    assert r.returncode == 0, r.stderr
    again = json.loads((out / STUDY_JSON).read_text())
    assert again["rows"] == study["rows"] and again["wall_time_s"] >= study["wall_time_s"]
    # another flag with --resume is refused
    r = subprocess.run(
        [EXE, "study", "--resume", str(out), "--vary", "payload_mass=1"],
        env=env(),
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "--vary" in r.stderr


def test_a_missed_optimum_is_flagged_in_the_report():
    from slv_mdao.post.study_report import monotonicity_breaks, study_markdown

    def row(i, m, h, mass):
        ok = mass is not None
        return {
            "index": i,
            "payload_mass": m,
            "orbit_altitude": h,
            "feasible": ok,
            "gross_mass_kg": mass,
            "stage1_motor": 12 if ok else None,
            "stage2_motor": 22 if ok else None,
            "pairs": {"12-22": mass},
            "tightest": {},
            "evaluations": 1,
            "reason": "" if ok else "no feasible design found by the search",
        }

    study = {
        "axes": [
            {"name": "payload_mass", "values": [50.0, 100.0], "spec": "payload_mass=50,100"},
            {"name": "orbit_altitude", "values": [4e5, 6e5], "spec": "orbit_altitude=4e5,6e5"},
        ],
        "rows": [
            row(0, 50.0, 4e5, 23000.0),
            row(1, 50.0, 6e5, 22000.0),  # lighter at a higher orbit: point 0 missed it
            row(2, 100.0, 4e5, None),  # infeasible, with a feasible harder neighbour
            row(3, 100.0, 6e5, 23100.0),
        ],
    }
    breaks = [(a["index"], b["index"]) for a, b in monotonicity_breaks(study)]
    assert sorted(breaks) == [(0, 1), (2, 3)]
    study.update(
        case="c.toml",
        objective="gross_mass",
        algorithm="PairNichingGA",
        pop_size=2,
        generations=1,
        seed=1,
        points=4,
        points_done=4,
        evaluations=4,
        wall_time_s=1.0,
    )
    text = "\n".join(study_markdown(study, {}))
    assert "missed a lighter design" in text and "#0 (50 kg, 400 km)" in text


def test_the_study_says_which_points_end_certified():
    """A point ends with its per-pair stage's headline; the table counts the certified ones.

    Before: a study's rows carried no evidence, so a point whose search missed a pair (2 of
    the worked study's 25, 2026-12-15) read like any other.
    """
    from slv_mdao.post.study_report import format_study, study_markdown

    axes = [{"name": "payload_mass", "values": [50.0, 100.0, 150.0]}]
    rows = [
        {"index": 0, "payload_mass": 50.0, "feasible": True, "certified": True},
        {"index": 1, "payload_mass": 100.0, "feasible": True, "certified": False},
        {"index": 2, "payload_mass": 150.0, "feasible": False, "source": "certificate"},
    ]
    for r in rows:
        r.update(stage1_motor=12, stage2_motor=23, gross_mass_kg=22491.0, reason="", evaluations=5)
    study = {"axes": axes, "rows": rows, "points": 3, "points_done": 3}
    study.update(evaluations=10, wall_time_s=1.0, case="c.toml", objective="gross_mass")
    study.update(algorithm="PairNichingGA", pop_size=10, generations=2, seed=1)
    text = format_study(study)
    assert (
        "evidence: 2 of 3 points certified among their motor pairs; not: payload mass [kg] 100"
        in text
    )
    assert any(line.startswith("Evidence: 2 of 3 points") for line in study_markdown(study, {}))


def test_a_lighter_higher_orbit_that_cannot_fly_the_lower_one_is_not_a_miss(paper_case, tmp_path):
    """The certified optimum at 600 km does not fly 100 kg to 400 km: C1 asks for more speed.

    Before: the worked study flagged 100 kg at 400 and 550 km as "missed a lighter design"
    (22,548 and 22,446 kg against 22,372 kg at 700 km), though each point was certified
    among its 28 pairs: the lighter design of the higher orbit does not reach the lower
    orbit's circular speed.
    """
    from slv_mdao.model.results import evaluate, json_safe
    from slv_mdao.optimization.study import (
        base_case,
        cross_checks,
        parse_vary,
        point_cases,
        point_folder,
    )
    from slv_mdao.post.study_report import study_markdown

    golden = json.loads((Path(__file__).parent / "golden" / "certified_optimum.json").read_text())
    design = golden["design"]
    axes = [parse_vary("orbit_altitude=400e3,600e3")]
    base, _ = base_case(paper_case, axes)
    # 400 km with the mission's limits; 600 km is the paper's case itself (its 7,560 m/s)
    cases = [point_cases(base, axes)[0], paper_case]
    _, res = evaluate(cases[1].with_overrides({k: repr(v) for k, v in design.items()}))
    assert is_feasible(res["constraints"])
    folder = point_folder(tmp_path, 1)
    folder.mkdir(parents=True)
    (folder / "result.json").write_text(json.dumps({"best": json_safe(res)}))

    def row(i, h, mass):
        return {"index": i, "orbit_altitude": h, "feasible": True, "gross_mass_kg": mass}

    study = {
        "axes": [{"name": "orbit_altitude", "values": [4e5, 6e5], "spec": "x"}],
        "rows": [row(0, 4e5, 23_000.0), row(1, 6e5, res["gross_mass_kg"])],
    }
    (check,) = cross_checks(tmp_path, study, cases)
    assert (check["easier"], check["harder"], check["missed"], check["flies"]) == (
        0,
        1,
        False,
        False,
    )
    assert check["most_violated"][0] == "c01_final_velocity" and check["most_violated"][1] > 0
    for r in study["rows"]:
        r.update(stage1_motor=12, stage2_motor=23, evaluations=1, reason="")
    study.update(case="c.toml", objective="gross_mass", algorithm="PairNichingGA", pop_size=2)
    study.update(generations=1, seed=1, points=2, points_done=2, evaluations=2, wall_time_s=1.0)
    study["cross_checks"] = [check]
    text = "\n".join(study_markdown(study, {}))
    assert "missed a lighter design" not in text
    assert "Where the mass falls toward a harder mission" in text
    assert "infeasible: c01_final_velocity" in text


def test_bad_study_reliability_input_is_refused(refused, tmp_path):
    out = tmp_path / "study"
    vary = ["--vary", "payload_mass=90,100", "--out", out]
    refused(["study", PAPER_CASE, *vary, "--reliability", "1.2"], "'--reliability' = 1.2")
    refused(
        ["study", PAPER_CASE, *vary, "--reliability", "0.9", "--certify"],
        "'--reliability' = 0.9",
        "not with --certify",
        absent=[out],
    )
    refused(["study", "--resume", tmp_path, "--reliability", "0.9"], "--reliability")


@pytest.mark.slow
def test_a_reliability_study_makes_each_point_a_reliability_based_design(tmp_path, monkeypatch):
    """``study --reliability P``: each point's SORA cycles, its row the robust design's."""
    import functools

    from slv_mdao.names import RELIABILITY_FILE
    from slv_mdao.optimization import reliability
    from slv_mdao.optimization.study import point_best_design, run_study

    # 30 verification flights cannot give a Wilson lower bound of 0.9 (30 of 30: 0.887), so
    # the deterministic cycle is never accepted and the robust one always runs
    small = functools.partial(
        reliability.optimize_reliable,
        max_cycles=1,
        calibration_samples=200,
        verification_samples=30,
    )
    monkeypatch.setattr(reliability, "optimize_reliable", small)
    guided = PAPER_CASE.parent / "paper_guided_600km.toml"
    case = load_case(guided).with_settings(pop_size=40, generations=25, evidence="none")
    out = tmp_path / "s"
    study = run_study(
        case, [parse_vary("payload_mass=100")], out_dir=out, reliability=0.9, record="improving"
    )
    assert study["complete"] and study["reliability"] == 0.9
    (row,) = study["rows"]
    summary = json.loads(
        (out / STUDY_POINTS_DIR / "0" / "reliability" / RELIABILITY_FILE).read_text()
    )
    assert [c["run_dir"] for c in summary["cycles"]] == ["cycle-0", "cycle-1"]
    robust = summary["robust"]
    assert row["source"] == "reliability" and row["feasible"] == (robust is not None)
    assert row["accepted"] == summary["accepted"]
    if robust is not None:
        assert row["reliability_cycle"] == robust["cycle"]
        assert row["gross_mass_kg"] == robust["gross_mass_kg"]
        assert [row["stage1_motor"], row["stage2_motor"]] == robust["motors"]
        v = robust["verification"]
        assert row["probability_within_band"] == v["probability_within_band"]
        assert row["wilson95_low"] == v["wilson95"][0]
        design = point_best_design(out, row)
        assert design["stage1_motor"] == row["stage1_motor"]
    with open(out / STUDY_CSV) as fh:
        header = next(csv.reader(fh))
    assert header[-5:] == [
        "accepted",
        "probability_within_band",
        "wilson95_low",
        "mass_penalty",
        "reliability_cycle",
    ]
    from slv_mdao.post.study_report import format_study

    text = format_study(study)
    assert ("P(band)" in text) == (robust is not None)
