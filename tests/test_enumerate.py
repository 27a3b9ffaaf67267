"""The certificate: admissible pairs and per-pair optimization."""

import json
from pathlib import Path

import pytest

from slv_mdao.case import load_case
from slv_mdao.optimization.certificate import admissible_pairs, enumerate_pairs
from slv_mdao.post.certificate_report import format_certificate
from slv_mdao.testing import PAPER_CASE

CASE = PAPER_CASE


def test_admissible_pairs(paper_case):
    ok, skipped = admissible_pairs(paper_case)
    assert len(ok) + len(skipped) == 4 * 7
    assert (12, 22) in ok and (11, 21) in ok
    skipped_pairs = {tuple(s["motors"]) for s in skipped}
    assert (12, 21) in skipped_pairs and (14, 22) in skipped_pairs
    assert all(s["status"] == "proven infeasible" for s in skipped)
    by_pair = {tuple(s["motors"]): s["bound"] for s in skipped}
    # the catalog-only constraints: the 7 pairs that break C8 or C9
    catalog = {p for p, b in by_pair.items() if b["name"].startswith(("C8", "C9"))}
    assert len(catalog) == 7
    # the ideal Delta-v below the zero-loss need: the smallest stacks
    assert {p for p, b in by_pair.items() if b["name"] == "ideal Delta-v"} == {
        (14, 27),
        (14, 26),
        (13, 27),
    }
    assert all(b["value"] < b["limit"] for p, b in by_pair.items() if p not in catalog)
    assert len(ok) == 18


@pytest.mark.slow
def test_two_pair_certificate(tmp_path):
    text = CASE.read_text().replace(
        "stage1_candidates = [11, 12, 13, 14]", "stage1_candidates = [12]"
    )
    text = text.replace(
        "stage2_candidates = [21, 22, 23, 24, 25, 26, 27]", "stage2_candidates = [21, 22]"
    )
    f = tmp_path / "small.toml"
    f.write_text(text)
    cert = enumerate_pairs(
        load_case(f),
        out_dir=tmp_path / "cert",
        seed=1,
        workers=1,
        n_starts=1,
        maxiter=200,
        ga_budget=400,
    )
    saved = json.loads((tmp_path / "cert" / "certificate.json").read_text())
    assert [p["motors"] for p in saved["pairs"]] == [[12, 22]]
    assert saved["skipped"][0]["motors"] == [12, 21]
    assert saved["skipped"][0]["status"] == "proven infeasible"
    entry = saved["pairs"][0]
    assert entry["feasible"] and entry["max_violation"] <= 1e-6
    # the paper's pair optimized from the paper's point: about the paper's gross mass
    assert abs(entry["objective"] / 23530 - 1) < 0.01
    assert saved["best"]["motors"] == [12, 22]
    # every start's every evaluation, recorded as a driver case
    import openmdao.api as om

    from slv_mdao.names import PAIR_STARTS_RECORDING

    cr = om.CaseReader(str(tmp_path / "cert" / "pairs" / "12-22" / PAIR_STARTS_RECORDING))
    cases = cr.list_cases("driver", out_stream=None)
    ga_evals = json.loads(
        (tmp_path / "cert" / "pairs" / "12-22" / "ga" / "result.json").read_text()
    )["evaluations"]
    assert len(cases) == entry["evaluations"] - ga_evals - entry["starts"]  # less the re-reads
    last = cr.get_case(cases[-1])
    assert set(last.get_design_vars()) >= {"motor_length", "coast2_time"}
    # the GA screening ran on the pair alone and seeded one more start
    assert entry["starts"] == 2
    ga_result = json.loads(
        (tmp_path / "cert" / "pairs" / "12-22" / "ga" / "result.json").read_text()
    )
    assert ga_result["evaluations"] >= 400
    assert entry["evaluations"] > ga_result["evaluations"]
    assert "12+22" in format_certificate(cert)
    # the default settings but n_starts and ga_budget: a screening, saying why
    assert saved["kind"] == "screening"
    assert any("--starts 1" in r for r in saved["screening_reasons"])


def _one_pair_case(tmp_path):
    text = CASE.read_text().replace(
        "stage1_candidates = [11, 12, 13, 14]", "stage1_candidates = [12]"
    )
    text = text.replace(
        "stage2_candidates = [21, 22, 23, 24, 25, 26, 27]", "stage2_candidates = [21, 23]"
    ).replace("stage2_motor = 22\n\n#", "stage2_motor = 23\n\n#", 1)
    f = tmp_path / "one.toml"
    f.write_text(text)
    return f


@pytest.mark.slow
def test_reduced_settings_are_labelled_a_screening(tmp_path, capsys):
    """``enumerate --starts 1 --ga-budget 200 --maxiter 10``: a screening, in the console
    output, certificate.json and the figure title."""
    from slv_mdao.cli.main import main

    f = _one_pair_case(tmp_path)
    out = tmp_path / "scr"
    args = ["enumerate", str(f), "--out", str(out), "--workers", "1", "--quiet"]
    main([*args, "--starts", "1", "--ga-budget", "200", "--maxiter", "10"])
    text = capsys.readouterr().out
    assert "SCREENING, not a certificate" in text and "--maxiter 10 < default 200" in text
    saved = json.loads((out / "certificate.json").read_text())
    assert saved["kind"] == "screening"
    assert saved["screening_reasons"] == [
        "--starts 1 < default 6",
        "--maxiter 10 < default 200",
        "--ga-budget 200 < default 2000",
    ]
    # the pair a bound proves infeasible, with its bound
    (skip,) = saved["skipped"]
    assert skip["motors"] == [12, 21] and skip["status"] == "proven infeasible"
    assert skip["bound"]["name"].startswith("C8")
    assert "Screening" in (out / "certificate.md").read_text()
    from slv_mdao.post.plots.certificate import plot_certificate

    fig = plot_certificate(saved)
    assert "SCREENING" in fig.axes[0].get_title()


def test_default_settings_are_a_certificate():
    from slv_mdao.optimization.certificate import ENUMERATE_DEFAULTS, screening_reasons

    assert screening_reasons(**ENUMERATE_DEFAULTS) == []
    assert screening_reasons(n_starts=6, maxiter=200, ga_budget=1999) == [
        "--ga-budget 1999 < default 2000"
    ]


def test_a_start_a_rounding_error_outside_its_bounds_is_clipped(tmp_path, monkeypatch):
    """A GA screening's best design may sit 3e-16 outside a bound: the start is clipped
    to the bounds instead of failing the certificate."""
    import slv_mdao.optimization.certificate as certificate
    from slv_mdao.optimization.certificate import optimize_pair

    case = load_case(CASE)
    real = certificate._starts

    def outside(case, n_starts, seed):
        starts = real(case, n_starts, seed)
        starts[0]["motor_length"] = case.variables["motor_length"].upper + 3e-16
        return starts

    monkeypatch.setattr(certificate, "_starts", outside)
    entry = optimize_pair(case, (12, 22), str(tmp_path), seed=1, n_starts=1, maxiter=1, ga_budget=0)
    assert entry["motors"] == [12, 22] and entry["starts"] == 1


def test_enumerate_reliability_runs_the_cycles_by_certificate(tmp_path, monkeypatch, capsys):
    """``enumerate --reliability P``: the SORA cycles with enumerate's own settings."""
    from slv_mdao.cli.main import main
    from slv_mdao.optimization import certificate, reliability

    seen = {}

    def fake_enumerate(case, **kwargs):
        seen["enumerate"] = kwargs
        return {"best": None, "complete": True, "kind": "screening"}

    def fake_reliable(case, probability, out, *, search, **kwargs):
        seen.update(probability=probability, out=out, kwargs=kwargs)
        seen["outcome"] = search(case, out / "cycle-0", kwargs["overwrite"])
        return {
            "probability": probability,
            "cycles": [{"run_dir": "cycle-0"}],
            "deterministic": None,
            "robust": None,
            "accepted": False,
        }

    monkeypatch.setattr(certificate, "enumerate_pairs", fake_enumerate)
    monkeypatch.setattr(reliability, "optimize_reliable", fake_reliable)
    monkeypatch.chdir(tmp_path)
    argv = ["enumerate", str(CASE), "--reliability", "0.95", "--seed", "3", "--starts", "2"]
    rc = main([*argv, "--maxiter", "7", "--ga-budget", "0", "--workers", "1", "--quiet"])
    assert rc == 1  # not accepted
    assert seen["probability"] == 0.95
    assert seen["out"] == Path("runs") / f"{CASE.stem}-enumerate-s3-reliability-0.95"
    assert seen["kwargs"]["overwrite"] is False and seen["kwargs"]["progress"] is False
    assert seen["enumerate"]["out_dir"] == seen["out"] / "cycle-0"
    settings = {k: seen["enumerate"][k] for k in ("seed", "n_starts", "maxiter", "ga_budget")}
    assert settings == {"seed": 3, "n_starts": 2, "maxiter": 7, "ga_budget": 0}
    assert seen["enumerate"]["workers"] == 1
    assert seen["outcome"] == {"best": None, "certified": False}
    assert "NOT accepted" in capsys.readouterr().out
