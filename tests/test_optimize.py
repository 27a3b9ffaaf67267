"""End-to-end GA runs on the paper's case: recording, determinism, failure injection."""

import dataclasses
import json

import openmdao.api as om
import pytest

from slv_mdao.optimization.run import optimize


def run(case, tmp_path, name, **kw):
    args = dict(
        pop_size=12,
        generations=3,
        seed=7,
        out_dir=tmp_path / name,
        progress=False,
        algorithm="MixedVariableGA",
    )
    args.update(kw)
    return optimize(case, **args)


def test_every_case_recorded_and_result_written(paper_case, tmp_path):
    res = run(paper_case, tmp_path, "a")
    cr = om.CaseReader(res["recorder"])
    cases = cr.list_cases("driver", out_stream=None)
    assert len(cases) == res["evaluations"]
    saved = json.loads((tmp_path / "a" / "result.json").read_text())
    assert saved["evaluations"] == res["evaluations"]
    assert saved["history"][-1]["generation"] == 3
    c = cr.get_case(cases[-1])
    assert "gross_mass" in c.get_objectives()
    assert len(c.get_constraints()) == 14
    assert {"stage1_motor_index", "stage2_motor_index", "coast2_time"} <= set(
        n.split(".")[-1] for n in c.get_design_vars()
    )


def test_same_seed_same_result(paper_case, tmp_path):
    a = run(paper_case, tmp_path, "a")
    b = run(paper_case, tmp_path, "b")
    assert a["final_point"]["design"] == b["final_point"]["design"]
    assert a["history"][-1]["min_violation"] == b["history"][-1]["min_violation"]
    c = run(paper_case, tmp_path, "c", seed=8)
    assert c["final_point"]["design"] != a["final_point"]["design"]


def test_injected_failures_are_infeasible_and_run_completes(paper_case, tmp_path):
    trusted = dataclasses.replace(paper_case, allow_import=True)  # a module: --allow-import
    case = trusted.with_settings(objective="slv_mdao.testing:FlakyGrossMass")
    res = run(case, tmp_path, "f", pop_size=16, generations=3)
    assert res["failed_evaluations"]["analysis_error"] > 0
    cr = om.CaseReader(res["recorder"])
    cases = [cr.get_case(c) for c in cr.list_cases("driver", out_stream=None)]
    assert len(cases) == res["evaluations"]
    failed = [c for c in cases if not c.success]
    assert len(failed) == res["failed_evaluations"]["analysis_error"]
    assert all("injected failure" in c.msg for c in failed)
    assert all(c.get_val("motor_length")[0] > 1.0 for c in failed)
    # the final point is one that did not fail
    assert res["final_point"]["design"]["motor_length"] <= 1.0


def test_bad_budget_is_input_error(paper_case, tmp_path):
    from slv_mdao.errors import InputError

    with pytest.raises(InputError, match="--pop"):
        run(paper_case, tmp_path, "x", pop_size=1)
