"""SORA cycles of ``optimize --reliability P``: the points, the indices, the verdict."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from slv_mdao.case import load_case
from slv_mdao.data.dispersions import DISPERSIONS, default_sigmas
from slv_mdao.data.reliability import FAILURE_MODES, VERIFICATION_SEED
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
    """Two robust cycles of a small search (30 x 20, no per-pair stage), 300 samples."""
    case = load_case(CASES / "paper_guided_600km.toml").with_settings(
        pop_size=30, generations=20, evidence="none"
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
