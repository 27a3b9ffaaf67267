"""The progress display of ``optimize``: the ETA and the polish lines an engineer reads."""

import json
import re
import shutil

import numpy as np
import pytest

from slv_mdao.model.problem import OBJECTIVE_REF
from slv_mdao.names import FIGURES_DIR, MOTOR_SLOTS, RESULT_FILE
from slv_mdao.optimization import run as run_module
from slv_mdao.optimization.run import ProgressCallback, optimize
from slv_mdao.post.report import (
    REPORT_FIGURE_S,
    estimate_report_time,
    report_figures,
    write_report,
)


class _Pop:
    def __init__(self, n):
        self.n = n

    def get(self, key):
        return np.ones((self.n, 1)) if key == "CV" else np.full((self.n, 1), 1.2)

    def __len__(self):
        return self.n


class _Algorithm:
    """What the callback reads of pymoo's algorithm: the population and the counters."""

    def __init__(self, pop_size):
        self.pop = _Pop(pop_size)
        self.n_gen = 0
        self.evaluator = type("E", (), {"n_eval": 0})()


def test_eta_leaves_out_the_start_up_and_includes_the_report(monkeypatch, capsys):
    clock = {"t": 0.0}
    monkeypatch.setattr(run_module.time, "perf_counter", lambda: clock["t"])
    import sys

    cb = ProgressCallback(stream=sys.stderr, budget=1000, after_s=12.0, objective_units="kg")
    alg = _Algorithm(100)
    # generation 1: 40 s, the start-up (setup, numba compilation) with 100 evaluations;
    # then 1 s per generation of 100 evaluations
    for gen, t in ((1, 40.0), (2, 41.0), (3, 42.0)):
        clock["t"] = t
        alg.n_gen, alg.evaluator.n_eval = gen, 100 * gen
        cb(alg)
    lines = capsys.readouterr().err.splitlines()
    assert "ETA" in lines[0] and not re.search(r"ETA \d", lines[0])  # no rate yet
    assert cb.eta() == pytest.approx(700 * 0.01 + 12.0)  # 7 s of run, 12 s of report
    assert lines[2].endswith("ETA 19s incl. report"), lines[2]
    # without a report the ETA is the run's alone
    cb.after_s = 0.0
    assert cb.eta() == pytest.approx(7.0)


def test_eta_bounds_the_per_pair_stage_apart(monkeypatch, capsys):
    clock = {"t": 0.0}
    monkeypatch.setattr(run_module.time, "perf_counter", lambda: clock["t"])
    import sys

    # at most 3,000 evaluations after the search, at the search's 10 ms each: 30 s
    cb = ProgressCallback(stream=sys.stderr, budget=1000, after_s=12.0, stage_evaluations=3000)
    alg = _Algorithm(100)
    for gen, t in ((1, 40.0), (2, 41.0)):
        clock["t"] = t
        alg.n_gen, alg.evaluator.n_eval = gen, 100 * gen
        cb(alg)
    line = capsys.readouterr().err.splitlines()[1]
    assert line.endswith("ETA 20s incl. report, then the per-pair stage (at most 30s)"), line


def test_report_figures_are_the_ones_written(small_run_dir, tmp_path, paper_case):
    run = tmp_path / "run"
    shutil.copytree(small_run_dir, run)
    write_report(run)
    written = {p.stem for p in (run / FIGURES_DIR).glob("*.png")}
    assert written == set(report_figures(paper_case))
    base = estimate_report_time(paper_case, cases=0)
    assert estimate_report_time(paper_case, cases=0, svg=True) == pytest.approx(
        base + len(written) * REPORT_FIGURE_S
    )


@pytest.fixture(scope="module")
def polished_run(paper_case, tmp_path_factory):
    """A PairNichingGA run whose budget (20 x 35) lets it polish pairs, with its stderr."""
    out = tmp_path_factory.mktemp("polish") / "run"
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        optimize(
            paper_case.with_settings(
                evidence="none"
            ),  # the polish lines (the stage's: test_search)
            pop_size=20,
            generations=35,
            out_dir=out,
            algorithm="PairNichingGA",
            progress=True,
            check_budget=False,
        )
    return out, err.getvalue()


def test_polish_lines_name_the_motors_and_the_objective_in_kg(paper_case, polished_run):
    out, err = polished_run
    rows = json.loads((out / RESULT_FILE).read_text())["polish"]
    lines = [ln for ln in err.splitlines() if ln.lstrip().startswith("polish")]
    assert rows and len(lines) == len(rows)
    assert "candidate indices" not in err
    ref = OBJECTIVE_REF["gross_mass"]
    for row, line in zip(rows, lines, strict=True):
        pair = zip(MOTOR_SLOTS, row["pair"], strict=True)
        ids = [paper_case.candidates[s][k].id for s, k in pair]
        assert row["motors"] == ids
        assert line.startswith(f"  polish motors {ids[0]} + {ids[1]}: "), line
        assert f"{row['start_F'] * ref:,.1f} kg" in line, line  # physical units, not F
        if row["start_CV"] > 0:
            worst = row["start_worst"]
            assert f"violation {row['start_CV']:.3g} (worst " in line, line
            assert f" g {worst[1]:+.3g})" in line
        else:
            assert line.split(" -> ")[0].endswith("kg, feasible")
    # the generation lines give the best feasible objective in kg (or none)
    gens = [ln for ln in err.splitlines() if ln.startswith("gen ")]
    assert all(re.search(r"best feasible +(none|[\d,.]+ kg)", ln) for ln in gens)
