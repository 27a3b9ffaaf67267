"""SORA cycles of ``optimize --reliability P``: the points, the indices, the verdict."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from slv_mdao.case import load_case, parse_case
from slv_mdao.data.dispersions import DISPERSIONS, default_sigmas
from slv_mdao.data.reliability import FAILURE_MODES, VERIFICATION_SEED
from slv_mdao.errors import InputError
from slv_mdao.names import RELIABILITY_FILE
from slv_mdao.optimization.dispersions import wilson_interval
from slv_mdao.optimization.reliability import (
    fit_modes,
    format_reliability,
    initial_beta,
    mode_failures,
    optimize_reliable,
    shifted_points,
    update_betas,
)

CASES = Path(__file__).resolve().parents[2] / "cases"
H = 600e3
BAND = {"insertion_apse": 20e3, "other_apse": 50e3, "inclination": 0.2, "safe_perigee": 200e3}


def _table(u: np.ndarray, ins: np.ndarray, other: np.ndarray, status=None) -> dict:
    """A samples table whose injection is at the insertion apse ``ins``."""
    sig = default_sigmas()
    table = {d.input: d.nominal + sig[d.key] * u[:, j] for j, d in enumerate(DISPERSIONS)}
    table["final_altitude"] = ins
    table["perigee_altitude"] = np.minimum(ins, other)
    table["apogee_altitude"] = np.maximum(ins, other)
    table["status"] = np.zeros(len(ins)) if status is None else status
    return table


def test_initial_index_is_the_union_bound_share():
    # (1 - 0.997) / 4 = 7.5e-4 per mode; normal tables: Phi(3.17) = 0.99924, Phi(3.18) = 0.99926
    assert initial_beta(0.997) == pytest.approx(3.1747, abs=2e-4)
    assert initial_beta(0.9, 1) == pytest.approx(1.2816, abs=1e-4)


def test_linear_fit_and_its_inverse_most_probable_points():
    rng = np.random.default_rng(4)
    u = rng.standard_normal((400, len(DISPERSIONS)))
    keys = [d.key for d in DISPERSIONS]
    i, j = keys.index("stage1_thrust"), keys.index("stage3_isp")
    ins = H + 3e3 * u[:, i]
    other = H + 40e3 * u[:, j] - 30e3 * u[:, i]  # |c| = 50 km per sigma
    fits = fit_modes(_table(u, ins, other), default_sigmas())
    assert fits["other"]["gradient"]["stage3_isp"] == pytest.approx(40e3, rel=1e-9)
    assert fits["other"]["r2"] == pytest.approx(1.0)
    betas = dict.fromkeys((m.name for m in FAILURE_MODES), 3.0)
    points = shifted_points(fits, betas)
    # u* = side beta c / |c|: along (40, -30)/50 for the other apse, +-3 sigma away
    assert points["other_apse_low"]["stage3_isp"] == pytest.approx(-3.0 * 0.8, abs=1e-9)
    assert points["other_apse_low"]["stage1_thrust"] == pytest.approx(3.0 * 0.6, abs=1e-9)
    assert points["other_apse_high"]["stage3_isp"] == pytest.approx(3.0 * 0.8, abs=1e-9)
    assert points["insertion_apse_high"]["stage1_thrust"] == pytest.approx(3.0, abs=1e-9)
    assert math.hypot(*points["other_apse_low"].values()) == pytest.approx(3.0)


def test_the_other_apse_of_a_guided_flight_is_placed_on_the_kick_s_reserves():
    """A guided flight's other apse is a hockey stick of the reserves: on the target until
    the short reserve (here 100 + 40 u_isp3 - 30 u_thrust1 m/s) runs out, then falling;
    its linear fit is poor, the reserve's exact, and the other_apse_low point lies along
    the reserve's fall, beta sigma away, where the reserve is 100 - 3 * 50 m/s."""
    rng = np.random.default_rng(5)
    u = rng.standard_normal((400, len(DISPERSIONS)))
    keys = [d.key for d in DISPERSIONS]
    i, j = keys.index("stage1_thrust"), keys.index("stage3_isp")
    short = 100.0 + 40.0 * u[:, j] - 30.0 * u[:, i]
    excess = 100.0 - 40.0 * u[:, j] + 30.0 * u[:, i]
    other = H + 4.0 * 50e3 / 13.5 * np.minimum(short + 13.5, 0.0)  # 13.5 m/s per 50 km
    table = _table(u, np.full(400, H), other)
    table["kick_short_reserve"], table["kick_excess_reserve"] = short, excess
    fits = fit_modes(table, default_sigmas())
    assert fits["other"]["r2"] < 0.5 and fits["short_reserve"]["r2"] == pytest.approx(1.0)
    points = shifted_points(fits, dict.fromkeys((m.name for m in FAILURE_MODES), 3.0))
    low = points["other_apse_low"]
    assert low["stage3_isp"] == pytest.approx(-3.0 * 0.8, abs=1e-9)
    assert low["stage1_thrust"] == pytest.approx(3.0 * 0.6, abs=1e-9)
    at_point = 100.0 + 40.0 * low["stage3_isp"] - 30.0 * low["stage1_thrust"]
    assert at_point == pytest.approx(100.0 - 3.0 * 50.0)
    high = points["other_apse_high"]  # along the excess reserve's fall: the other way
    assert high["stage3_isp"] == pytest.approx(3.0 * 0.8, abs=1e-9)
    assert set(points["insertion_apse_low"]) <= set(keys)  # the insertion apse's own fit


def test_mode_failures_and_a_lost_flight():
    u = np.zeros((4, len(DISPERSIONS)))
    ins = np.array([H, H + 25e3, H, H])
    other = np.array([H - 60e3, H, H + 10e3, H])
    status = np.array([0.0, 0.0, 0.0, 4.0])
    fails = mode_failures(_table(u, ins, other, status), H, BAND)
    assert fails["other_apse_low"].tolist() == [True, False, False, True]
    assert fails["insertion_apse_high"].tolist() == [False, True, False, True]
    assert fails["insertion_apse_low"].tolist() == [False, False, False, True]


def test_indices_rise_only_for_modes_that_fail_beyond_their_share():
    betas = dict.fromkeys((m.name for m in FAILURE_MODES), 3.17)
    fails = dict.fromkeys(betas, 0)
    fails["other_apse_low"] = 20  # 1 % of 2,000 against a share of 7.5e-4
    new = update_betas(betas, fails, 2000, 0.997)
    assert new["insertion_apse_high"] == 3.17
    share = (1 - 0.997) / 4
    from statistics import NormalDist

    step = NormalDist().inv_cdf(1 - share) - NormalDist().inv_cdf(1 - 0.01)
    assert new["other_apse_low"] == pytest.approx(3.17 + step)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """Two robust cycles of a small search (40 x 25, no per-pair stage), 300 samples."""
    case = load_case(CASES / "paper_guided_600km.toml").with_settings(
        pop_size=40, generations=25, evidence="none"
    )
    out = tmp_path_factory.mktemp("rel") / "run"
    summary = optimize_reliable(
        case,
        0.9,
        out,
        max_cycles=2,
        calibration_samples=300,
        verification_samples=300,
        progress=False,
        check_budget=False,
    )
    return out, summary


def test_the_cycles_leave_their_evidence(small_run):
    out, summary = small_run
    assert json.loads((out / RELIABILITY_FILE).read_text()) == summary
    first = summary["cycles"][0]
    assert first["points"] == {} and first["run_dir"] == "cycle-0"
    # the verification is slv-mdao dispersions of the cycle's folder, with its own seed
    disp = json.loads((out / "cycle-0" / "dispersions.json").read_text())
    assert disp["seed"] == VERIFICATION_SEED != summary["calibration"]["seed"]
    v = first["verification"]
    assert v["within_band"] == round(disp["probability_within_accuracy_band"] * 300)
    assert v["wilson95"] == pytest.approx(list(wilson_interval(v["within_band"], 300)))
    assert v["accepted"] == (v["wilson95"][0] >= 0.9)
    for row in summary["cycles"][1:]:
        case = load_case(out / row["run_dir"] / "case.toml")
        assert case.reliability["points"] == row["points"]
        assert [n for n in case.constraint_names if n.startswith("b")]


def test_the_verdict_follows_the_last_verification(small_run):
    _, summary = small_run
    last = summary["robust"]
    verified = bool(last and last["verification"] and last["verification"]["accepted"])
    assert summary["accepted"] == verified
    text = format_reliability(summary)
    assert ("NOT accepted" in text) != summary["accepted"]
    assert "deterministic (cycle-0)" in text


def test_a_deterministic_optimum_that_verifies_is_the_answer(tmp_path):
    """The robust problem is the deterministic one with one more constraint: a cycle-0
    optimum whose verification reaches P ends the run there, at no mass penalty."""
    case = load_case(CASES / "paper_guided_600km.toml").with_settings(
        pop_size=40, generations=25, evidence="none"
    )
    summary = optimize_reliable(
        case,
        0.05,
        tmp_path / "run",
        max_cycles=2,
        calibration_samples=60,
        verification_samples=100,
        progress=False,
        check_budget=False,
    )
    det = summary["deterministic"]
    assert det["verification"]["wilson95"][0] >= 0.05
    assert summary["accepted"] and len(summary["cycles"]) == 1
    assert summary["robust"] == det and summary["mass_penalty"] == 0.0
    assert not (tmp_path / "run" / "cycle-1").exists()
    text = format_reliability(summary)
    assert "no robust cycle is needed" in text and "NOT accepted" not in text


def test_the_continuation_step_stays_halved_after_an_infeasible_cycle():
    from slv_mdao.data.reliability import LEVEL_STEP, MIN_LEVEL_STEP
    from slv_mdao.optimization.reliability import next_level

    level, last, step = LEVEL_STEP, 0.0, LEVEL_STEP
    level, last, step = next_level(level, last, step, True)  # up by a step
    assert (level, last, step) == pytest.approx((2 * LEVEL_STEP, LEVEL_STEP, LEVEL_STEP))
    level, last, step = next_level(level, last, step, False)  # half-way back
    assert (level, last, step) == pytest.approx((1.5 * LEVEL_STEP, LEVEL_STEP, LEVEL_STEP / 2))
    level, last, step = next_level(level, last, step, True)  # on by the halved step
    assert (level, last, step) == pytest.approx((2 * LEVEL_STEP, 1.5 * LEVEL_STEP, LEVEL_STEP / 2))
    assert next_level(0.99, 0.9, 0.2, True)[0] == 1.0  # never past the full indices
    while step >= MIN_LEVEL_STEP:  # infeasible over and over: it ends
        after = next_level(level, last, step, False)
        if after is None:
            break
        level, last, step = after
        assert last < level <= last + step + 1e-15
    assert after is None and step / 2 < MIN_LEVEL_STEP


def test_at_the_full_level_an_infeasible_cycle_goes_down_never_above_one():
    """The indices calibrated at the full level, the next cycle there infeasible: the
    points come down (bisecting towards the last feasible level), never above the full
    indices and never the same points again."""
    from slv_mdao.data.reliability import LEVEL_STEP
    from slv_mdao.optimization.reliability import next_level

    level, last, step = next_level(1.0, 1.0, LEVEL_STEP, False)  # calibrated, infeasible
    assert level == pytest.approx(1.0 - LEVEL_STEP / 2) and last == 1.0
    level, last, step = next_level(level, last, step, True)  # feasible below: up again
    assert (level, last) == pytest.approx((1.0, 1.0 - LEVEL_STEP / 2))
    level, last, step = next_level(level, last, step, False)  # half-way between the two
    assert level == pytest.approx(1.0 - LEVEL_STEP / 4) and level < 1.0
    for lv, lst in ((1.0, 1.0), (1.0, 0.9), (0.95, 0.9)):
        after = next_level(lv, lst, 0.2, False)
        assert after[0] <= 1.0 and after[0] != lv


def test_overwrite_removes_only_the_replaced_runs_idle_cycle_folders(tmp_path):
    import os

    from slv_mdao.names import LOCK_FILE
    from slv_mdao.optimization.reliability import remove_stale_cycles
    from slv_mdao.storage.folder import lock_record

    out = tmp_path / "rel"
    for name in (
        "cycle-0",
        "cycle-1",
        "cycle-2",
        "cycle-3",
        "cycle-10",
        "cycles",
        "notes",
        "cycle-\u00b2",
    ):
        (out / name).mkdir(parents=True)
        (out / name / "result.json").write_text("{}")
    (out / "cycle-4").write_text("a file, not a cycle folder")
    os.symlink(out / "cycle-0", out / "cycle-5")
    (out / "cycle-3" / LOCK_FILE).write_text(json.dumps(lock_record()))  # live: this process
    removed = remove_stale_cycles(out, 2)
    assert sorted(removed) == ["cycle-10", "cycle-2"]
    left = sorted(p.name for p in out.iterdir())
    assert left == [
        "cycle-0",
        "cycle-1",
        "cycle-3",
        "cycle-4",
        "cycle-5",
        "cycle-\u00b2",
        "cycles",
        "notes",
    ]
    assert (out / "cycle-0" / "result.json").exists()  # the link's target untouched


def _candidates(tmp_path, case_file, stage1, stage2, guided=False):
    """A shipped case with only these candidates (initial: the first stage-1, last stage-2)."""
    doc = load_case(CASES / case_file).document
    doc = {**doc, "catalog": {**doc["catalog"]}, "design": {**doc["design"]}}
    doc["catalog"]["stage1_candidates"], doc["catalog"]["stage2_candidates"] = stage1, stage2
    doc["design"]["stage1_motor"], doc["design"]["stage2_motor"] = stage1[0], stage2[-1]
    if guided:
        doc["guidance"] = {**doc.get("guidance", {}), "mode": "closed_loop"}
    return parse_case(doc, str(tmp_path / case_file))


#: Verification flights of :func:`_one_cycle`: too few for a Wilson lower bound of 0.9 (30
#: of 30 give 0.887), so that its deterministic cycle is never accepted and its robust one
#: always runs.
ONE_CYCLE_VERIFICATION = 30


def _one_cycle(case, out, maxiter):
    """``enumerate --reliability 0.9`` for one robust cycle (one start, 200 calibration
    flights, :data:`ONE_CYCLE_VERIFICATION` verification flights)."""
    from slv_mdao.optimization.reliability import search_by_enumerate

    assert wilson_interval(ONE_CYCLE_VERIFICATION, ONE_CYCLE_VERIFICATION)[0] < 0.9
    search = search_by_enumerate(
        workers=1, progress=False, seed=1, n_starts=1, maxiter=maxiter, ga_budget=0
    )
    return optimize_reliable(
        case,
        0.9,
        out,
        search=search,
        max_cycles=1,
        calibration_samples=200,
        verification_samples=ONE_CYCLE_VERIFICATION,
        progress=False,
    )


@pytest.mark.slow
def test_enumerate_reliability_cycles_certificates(tmp_path):
    """``enumerate --reliability``: each cycle is a certificate whose best pair is verified."""
    from slv_mdao.names import CERTIFICATE_FILE
    from slv_mdao.optimization.dispersions import read_best_design
    from slv_mdao.storage.json_files import read_folder_json

    out = tmp_path / "rel"
    summary = _one_cycle(_candidates(tmp_path, "paper_guided_600km.toml", [12], [21, 23]), out, 30)
    assert [c["run_dir"] for c in summary["cycles"]] == ["cycle-0", "cycle-1"]
    for row in summary["cycles"]:
        folder = out / row["run_dir"]
        cert = read_folder_json(folder / CERTIFICATE_FILE)
        assert [p["motors"] for p in cert["pairs"]] == [[12, 23]]
        assert cert["skipped"][0]["motors"] == [12, 21]  # proven infeasible, every cycle
        assert row["motors"] == cert["best"]["motors"]
        assert row["gross_mass_kg"] == cert["best"]["gross_mass_kg"]
        assert row["certified"] is False  # one start, no GA: a screening
        _, design = read_best_design(folder)  # what the verification dispersed
        assert design == cert["best"]["design"]
        disp = json.loads((folder / "dispersions.json").read_text())
        assert disp["samples"] == ONE_CYCLE_VERIFICATION and disp["seed"] == VERIFICATION_SEED
    robust = load_case(out / "cycle-1" / "case.toml")
    assert robust.reliability["points"] == summary["cycles"][1]["points"]
    assert [n for n in robust.constraint_names if n.startswith("b")]  # B1-B4 imposed
    assert summary["cycles"][1]["betas"] is not None
    # a certificate not complete is not dispersed
    cert_path = out / "cycle-1" / CERTIFICATE_FILE
    cert = json.loads(cert_path.read_text())
    cert.update(complete=False, status="interrupted")
    cert_path.write_text(json.dumps(cert))
    with pytest.raises(InputError, match="not complete"):
        read_best_design(out / "cycle-1")


@pytest.mark.slow
def test_reliability_cycles_over_the_rotating_earth(tmp_path):
    """A case with a ``[site]`` (Alcantara, guided): the cycles run on the 3-D flight, its
    shifted flights and its dispersions, and the robust cycle imposes B1-B4."""

    out = tmp_path / "rel"
    case = _candidates(tmp_path, "alcantara_600km_equatorial.toml", [13], [23], guided=True)
    summary = _one_cycle(case, out, 20)
    assert [c["run_dir"] for c in summary["cycles"]] == ["cycle-0", "cycle-1"]
    for row in summary["cycles"]:
        disp = json.loads((out / row["run_dir"] / "dispersions.json").read_text())
        assert disp["samples"] == ONE_CYCLE_VERIFICATION and disp["guidance"] == "closed_loop"
        assert "inclination_deg" in disp["injection"]  # a 3-D flight
        if row["motors"] is not None:
            assert row["motors"] == [13, 23]
    robust = load_case(out / "cycle-1" / "case.toml")
    assert robust.site and [n for n in robust.constraint_names if n.startswith("b")]
    assert summary["cycles"][1]["points"]
