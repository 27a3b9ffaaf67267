"""Tests of ``write_report`` (figures + report.md of a run folder) and the OpenMDAO plugin."""

import json
import shutil

import openmdao.api as om
import pytest

from slv_mdao.cli.main import main
from slv_mdao.errors import InputError
from slv_mdao.model.results import results_of
from slv_mdao.post.history import load_run, model_at
from slv_mdao.post.report import FIGURES_DIR, write_report

FIGURES = ("vehicle", "flight", "margins", "convergence", "motor_pairs", "design_space")


@pytest.fixture(scope="module")
def report_run(small_run_dir, tmp_path_factory):
    """A copy of the shared small run folder (the report writes into it)."""
    out = tmp_path_factory.mktemp("report_run") / "run"
    shutil.copytree(small_run_dir, out)
    return out


def _table(md: str, heading: str) -> list[list[str]]:
    part = md.split(heading, 1)[1].split("\n## ", 1)[0]
    rows = [ln for ln in part.splitlines() if ln.startswith("| ")]
    return [[c.strip() for c in r.strip("|").split("|")] for r in rows[1:]]


def test_write_report(report_run, paper_case):
    path = write_report(report_run, svg=True)
    assert path == report_run / "report.md"
    for name in FIGURES:
        assert (report_run / FIGURES_DIR / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
        assert (report_run / FIGURES_DIR / f"{name}.svg").read_text().lstrip().startswith("<")
        assert f"(figures/{name}.png)" in path.read_text()
    md = path.read_text()
    run = load_run(report_run)
    best, feasible = run.best()
    res = results_of(model_at(run.case, best.design), run.case)
    assert ("Best feasible design" in md) == feasible
    assert (f"recorder case {best.index} ") in md

    cons = _table(md, "## Constraints")
    assert [r[0] for r in cons] == [f"C{i}" for i in range(1, 15)]
    for r, (name, g) in zip(cons, res["constraints"].items(), strict=True):
        assert float(r[4]) == pytest.approx(g, rel=1e-3, abs=1e-12), name
        assert r[6] == ("ok" if g <= 0 else "**violated**")

    sources = {r[0]: r[3] for r in cons}
    assert sources["C1"].endswith("(case file)") and sources["C2"].endswith("(mission)")
    assert sources["C2"].startswith(">= 600 ")
    orbit = {r[0]: r for r in _table(md, "## Orbit at injection")}
    assert float(orbit["eccentricity"][1]) == pytest.approx(res["orbit"]["eccentricity"], rel=1e-3)
    assert float(orbit["perigee altitude (km)"][1]) == pytest.approx(
        res["orbit"]["perigee_altitude_m"] / 1e3, rel=1e-5
    )

    t6 = {r[0]: r for r in _table(md, "## Design variables")}
    assert t6["stage1_motor"][3] == str(best.design["stage1_motor"])
    assert t6["stage1_motor"][4] == str(paper_case.paper_reference["stage1_motor"])
    assert float(t6["coast2_time (s)"][3]) == pytest.approx(best.design["coast2_time"], rel=1e-4)
    assert float(t6["gross lift-off mass (kg)"][3]) == pytest.approx(res["gross_mass_kg"], rel=1e-4)
    t7 = {r[0]: r for r in _table(md, "## Third stage")}
    assert float(t7["grain mass"][2]) == pytest.approx(res["stage3"]["grain_mass_kg"], rel=1e-4)
    assert float(t7["grain mass"][3]) == paper_case.paper_reference["stage3_grain_mass"]
    assert float(t7["vacuum thrust"][3]) == pytest.approx(
        paper_case.paper_reference["stage3_thrust"] / 1e3
    )

    result = json.loads((report_run / "result.json").read_text())
    stats = {r[0]: r[1] for r in _table(md, "## Run statistics")}
    assert stats["evaluations (driver)"] == str(result["evaluations"])
    assert stats["status"] == "finished"
    assert stats["recorded cases"] == str(len(run.cases))
    assert (report_run / "cases.csv").read_text().count("\n") == len(run.cases) + 1


def test_report_of_an_interrupted_run(report_run, tmp_path):
    run_dir = tmp_path / "killed"
    shutil.copytree(report_run, run_dir, ignore=shutil.ignore_patterns("figures", "*.md"))
    (run_dir / "result.json").unlink()
    md = write_report(run_dir).read_text()
    assert "interrupted" in md
    assert "unknown (killed run)" in md and "killed: no result.json" in md
    assert not (run_dir / FIGURES_DIR / "flight.svg").exists()
    assert (run_dir / FIGURES_DIR / "flight.png").exists()


def test_bad_input(tmp_path, capsys):
    with pytest.raises(InputError):
        write_report(tmp_path)
    assert main(["report", str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a folder" in err


def test_openmdao_report_plugin(paper_case, tmp_path, monkeypatch):
    from openmdao.utils import reports_system as rs

    from slv_mdao.model.problem import build_problem
    from slv_mdao.post.reports_plugin import REPORT_FILE, REPORT_NAME, register_slv_report

    monkeypatch.chdir(tmp_path)
    register_slv_report()
    register_slv_report()  # idempotent
    assert REPORT_NAME in rs._reports_registry
    assert rs._default_reports.count(REPORT_NAME) == 1
    prob = build_problem(paper_case, reports=[REPORT_NAME])
    prob.run_driver()
    page = (prob.get_reports_dir() / REPORT_FILE).read_text()
    res = results_of(prob, paper_case)
    assert f"{res['gross_mass_kg']:,.1f} kg" in page
    assert page.count("data:image/png;base64,") == 3
    assert page.count("<tr><td>C") == 14
    # another model: nothing written
    other = om.Problem(reports=[REPORT_NAME], name="not_a_launcher")
    other.model.add_subsystem("c", om.ExecComp("y = 2 * x"))
    other.setup()
    other.run_driver()
    assert not (other.get_reports_dir() / REPORT_FILE).exists()


def test_the_third_stage_table_lists_the_trim_stage_it_carries():
    from types import SimpleNamespace

    from slv_mdao.post import report
    from slv_mdao.post.report import TABLE7_ROWS

    run = SimpleNamespace(case=SimpleNamespace(paper_reference={}))
    res = {"stage3": {key: 1.0 for _, _, key, _, _ in TABLE7_ROWS}}
    plain = "\n".join(report._stage3_table(run, res))
    res["trim"] = {"module_mass_kg": 21.06, "propellant_mass_kg": 6.06, "delta_v_m_s": 60.0}
    text = "\n".join(report._stage3_table(run, res))
    assert "trim" not in plain
    assert "| trim stage mass, with its propellant | kg | 21.06 |" in text
    assert "| trim velocity budget | m/s | 60 |" in text
