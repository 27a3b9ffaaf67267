"""Reliability-based design: ``slv-mdao optimize CASE --reliability P``.

The lightest vehicle whose guided flight lands in the mission's accuracy band
(``[mission.accuracy]``) with probability ``P`` under the case's dispersions. Method:
sequential optimization and reliability assessment (SORA; X. Du and W. Chen,
"Sequential optimization and reliability assessment method for efficient probabilistic
design", *Journal of Mechanical Design* 126 (2), 2004, pp. 225-233), with the points
found by sampling instead of a most-probable-point search, and the reliability indices
calibrated on the samples (``docs/uncertainty.md``, "Reliability-based design"):

1. **Cycle 0** is the case's own search, deterministic (its run folder ``cycle-0``).
2. **Assessment** of a cycle's optimum: ``CALIBRATION_SAMPLES`` dispersed flights (seed
   ``CALIBRATION_SEED``, the same samples every cycle) and, for each failure mode of the
   band (:data:`~slv_mdao.data.reliability.FAILURE_MODES`), a linear least-squares fit of
   its apse on the standardized dispersions ``u``: ``h(u) ~ h_0 + c . u``. For a linear
   limit state the inverse most probable point at reliability index ``beta`` is
   ``u* = +- beta c / |c|`` (the sign of the mode's side): the shifted point. A guided
   flight's other apse is not linear in ``u``: the kick holds it on the target until one of
   its energy reserves (:func:`~slv_mdao.trajectory.guidance.kick_reserves`) runs out, and
   then it leaves along a straight line (a hockey stick, whose linear fit's R2 was 0.03-0.5).
   The reserves themselves, each flight's own at its ignition, are smooth in ``u``: for a
   closed-loop case the other apse's two modes are placed on them, ``u* = -beta c_r /
   |c_r|`` with ``c_r`` the gradient of the short reserve (the other apse below the band)
   or of the excess reserve (above it), the direction in which the reserve the mode
   spends falls fastest.
3. **Reliability indices.** Each mode starts at ``beta = Phi^-1(1 - (1 - P) / 4)`` (the
   four modes' failure probabilities add up to at most ``1 - P``, the union bound). After
   each cycle a mode whose failure fraction in the assessment exceeds its share gets
   ``beta += Phi^-1(1 - share) - Phi^-1(1 - fraction)``: the linear fit's error, mostly the
   guidance's saturation, is calibrated out on the samples.
4. **Continuation.** The first fit is that of the deterministic optimum, whose guidance
   runs at its limits: its apses are far more sensitive than those of a design with
   authority to spare, and points at the full indices from it can ask for more than any
   vehicle of the catalog holds. The points of cycle ``k`` therefore use the fraction
   ``level`` of each index, from ``LEVEL_STEP`` up by a step of ``LEVEL_STEP`` a cycle to 1,
   each from the fit of the last cycle's optimum; a cycle without a feasible design halves
   the step and goes back to the last level that had one plus that step, and the step stays
   halved for the cycles that follow (:func:`next_level`; the run stops when the step falls
   under ``MIN_LEVEL_STEP``). The indices are calibrated (step 3) at the full level only.
5. **Optimization** at the points: the case with ``[reliability.points]``, whose model
   flies one more flight per mode
   (:class:`~slv_mdao.trajectory.shifted_flights_comp.ShiftedFlightsComp`) and must
   keep each mode's apse within the band there (B1-B4 of :mod:`slv_mdao.data.constraints`),
   by the case's own search (``optimize --reliability``, :func:`search_by_optimize`) or by
   the certificate (``enumerate --reliability``, :func:`search_by_enumerate`: every
   admissible motor pair optimized from several starts at the same points): folder
   ``cycle-<k>``.
6. **Verification** of every cycle's optimum by ``VERIFICATION_SAMPLES`` flights of another
   seed (``VERIFICATION_SEED``), never used to place a point: ``slv-mdao dispersions`` of
   the cycle's folder. The answer is accepted when the lower end of the 95 % Wilson
   interval of P(within the band) is at least ``P``; else the next cycle, up to
   ``MAX_CYCLES``; a run that does not get there says so. Cycle 0 counts too: the robust
   problem is the deterministic one with one more constraint, so a deterministic optimum
   that verifies is the robust answer, at no mass penalty.

The summary, ``reliability.json`` in the output folder, holds every cycle (points, indices,
fit quality, gross mass, verification) and the deterministic and the accepted (or last)
design side by side: the mass penalty, the probability, the constraints that drove it.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from statistics import NormalDist
from typing import Any

import numpy as np

from slv_mdao import safe_files
from slv_mdao.case import Case
from slv_mdao.data.dispersions import DISPERSIONS
from slv_mdao.data.reliability import (
    CALIBRATION_SAMPLES,
    CALIBRATION_SEED,
    FAILURE_MODES,
    LEVEL_STEP,
    MAX_BETA,
    MAX_CYCLES,
    MIN_LEVEL_STEP,
    VERIFICATION_SAMPLES,
    VERIFICATION_SEED,
)
from slv_mdao.errors import InputError
from slv_mdao.model.results import json_safe
from slv_mdao.names import (
    CASE_FILE,
    RELIABILITY_CALIBRATION_FILE,
    RELIABILITY_CYCLE_DIR,
    RELIABILITY_FILE,
)
from slv_mdao.optimization.dispersions import (
    band_hits,
    fly_samples,
    judged_apses,
    read_best_design,
    run_dispersions,
)
from slv_mdao.storage.folder import lock_owner, write_json_atomic
from slv_mdao.trajectory.guidance import insertion_apses

_PHI = NormalDist()

#: Fits of the kick's energy reserves (fit name, column of the flights) of a closed-loop
#: case, and the reserve each mode of the other apse spends (:func:`shifted_points`).
RESERVE_FITS = (("short_reserve", "kick_short_reserve"), ("excess_reserve", "kick_excess_reserve"))
RESERVE_OF_MODE = {"other_apse_low": "short_reserve", "other_apse_high": "excess_reserve"}


def initial_beta(probability: float, n_modes: int = len(FAILURE_MODES)) -> float:
    """Each mode's first reliability index: its share ``(1 - P) / n`` of the failures."""
    return _PHI.inv_cdf(1.0 - (1.0 - probability) / n_modes)


def mode_failures(
    table: dict[str, np.ndarray], target: float, accuracy: dict[str, float]
) -> dict[str, np.ndarray]:
    """Which samples fail each mode (a flight that did not end normally fails every one).

    Judged on the apses of :func:`~slv_mdao.optimization.dispersions.judged_apses` (after
    the trim stage's burns, for a case with one), as the verification judges them.
    """
    ins, other = judged_apses(table)
    lost = (np.asarray(table["status"]) != 0.0) | ~np.isfinite(ins) | ~np.isfinite(other)
    out = {}
    for m in FAILURE_MODES:
        apse = ins if m.apse == "insertion" else other
        with np.errstate(invalid="ignore"):
            beyond = m.side * (apse - target) > accuracy[m.band_key]
        out[m.name] = beyond | lost
    return out


def fit_modes(table: dict[str, np.ndarray], sigmas: dict[str, float]) -> dict[str, dict[str, Any]]:
    """Each apse's linear fit on the standardized dispersions of the samples that flew.

    Returns
    -------
    dict
        ``insertion`` and ``other``: ``intercept`` (m), ``gradient`` (``[dispersions]``
        key -> m per standard deviation, the keys with a non-zero sigma), ``r2`` and the
        residual standard deviation ``residual_m``; for the flights of a closed-loop case
        (columns :data:`RESERVE_FITS`) also ``short_reserve`` and ``excess_reserve``, the
        same fit of the kick's two energy reserves (m/s).
    """
    keys = [d for d in DISPERSIONS if float(sigmas[d.key]) > 0.0]
    ins, other = insertion_apses(
        table["final_altitude"], table["perigee_altitude"], table["apogee_altitude"]
    )
    ok = (np.asarray(table["status"]) == 0.0) & np.isfinite(ins) & np.isfinite(other)
    z = np.column_stack([(table[d.input][ok] - d.nominal) / float(sigmas[d.key]) for d in keys])
    design = np.column_stack([np.ones(int(ok.sum())), z])
    fits = {}
    fitted = [("insertion", ins[ok]), ("other", other[ok])]
    fitted += [(name, np.asarray(table[col])[ok]) for name, col in RESERVE_FITS if col in table]
    for name, apse in fitted:
        coef, *_ = np.linalg.lstsq(design, apse, rcond=None)
        resid = apse - design @ coef
        var = float(np.var(apse))
        fits[name] = {
            "intercept": float(coef[0]),
            "gradient": {d.key: float(c) for d, c in zip(keys, coef[1:], strict=True)},
            "r2": 1.0 - float(np.var(resid)) / var if var > 0 else 1.0,
            "residual_m": float(np.std(resid)),
        }
    return fits


def calibration_summary(
    case: Case, table: dict[str, np.ndarray]
) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """A cycle's calibration flights judged and fitted: the summary and the fits.

    The summary (``reliability.json``'s ``calibration`` of a cycle): each mode's failures
    (:func:`mode_failures`), the flights within the band, and each apse's fit quality
    (:func:`fit_modes`: R2, residual and the gradient's norm, m per standard deviation).
    """
    target = float(case.mission["orbit_altitude"])
    fails = mode_failures(table, target, case.accuracy)
    fits = fit_modes(table, case.dispersions)
    summary = {
        "mode_failures": {m: int(np.sum(f)) for m, f in fails.items()},
        "within_band": int(np.sum(band_hits(table, case.accuracy, target))),
        "fit_r2": {a: fits[a]["r2"] for a in fits},
        "fit_residual_m": {a: fits[a]["residual_m"] for a in fits},
        "fit_gradient_norm_m": {
            a: math.sqrt(sum(c * c for c in fits[a]["gradient"].values())) for a in fits
        },
    }
    return summary, fits


def shifted_points(
    fits: dict[str, dict[str, Any]], betas: dict[str, float]
) -> dict[str, dict[str, float]]:
    """Each mode's shifted point ``u* = side beta c / |c|`` (standard deviations).

    With the fits of the kick's reserves (a closed-loop case), the other apse's modes
    at ``u* = -beta c_r / |c_r|`` along the reserve each spends (:data:`RESERVE_OF_MODE`).
    """
    points = {}
    for m in FAILURE_MODES:
        fit, sign = fits[m.apse], m.side
        if RESERVE_OF_MODE.get(m.name) in fits:
            fit, sign = fits[RESERVE_OF_MODE[m.name]], -1
        grad = fit["gradient"]
        norm = math.sqrt(sum(c * c for c in grad.values()))
        if norm == 0.0:
            points[m.name] = {}
            continue
        points[m.name] = {k: sign * betas[m.name] * c / norm for k, c in grad.items()}
    return points


def update_betas(
    betas: dict[str, float], failures: dict[str, int], samples: int, probability: float
) -> dict[str, float]:
    """Raise the index of each mode that failed more often than its share of ``1 - P``."""
    share = (1.0 - probability) / len(FAILURE_MODES)
    out = {}
    for m in FAILURE_MODES:
        frac = max(failures[m.name], 0.5) / samples
        step = _PHI.inv_cdf(1.0 - share) - _PHI.inv_cdf(1.0 - min(frac, 0.5))
        out[m.name] = min(betas[m.name] + max(step, 0.0), MAX_BETA)
    return out


def _assess(
    case: Case, design: dict[str, Any], folder: Path, samples: int, seed: int
) -> dict[str, np.ndarray]:
    """The calibration samples of a cycle's optimum (``folder/calibration.csv``)."""
    with open(folder / RELIABILITY_CALIBRATION_FILE, "w", newline="") as fh:
        return fly_samples(case, design, samples, seed, fh)


def _cycle_row(
    k: int,
    folder: Path,
    result: dict[str, Any],
    verification: dict[str, Any],
    probability: float,
    points: dict[str, dict[str, float]],
    betas: dict[str, float] | None,
) -> dict[str, Any]:
    best = result.get("best")
    hits = round(verification["probability_within_accuracy_band"] * verification["samples"])
    lo, hi = verification["probability_within_accuracy_band_95ci"]
    cons = best["constraints"] if best else {}
    return {
        "cycle": k,
        "run_dir": folder.name,
        "points": points,
        "betas": betas,
        "motors": [best["design"]["stage1_motor"], best["design"]["stage2_motor"]]
        if best
        else None,
        "gross_mass_kg": best["gross_mass_kg"] if best else None,
        "certified": result.get("certified"),
        "verification": {
            "samples": verification["samples"],
            "seed": verification["seed"],
            "within_band": int(hits),
            "probability_within_band": verification["probability_within_accuracy_band"],
            "wilson95": [lo, hi],
            "accepted": lo >= probability,
        },
        # the constraints on their bounds (margin under 1e-4 of the limit)
        "active_constraints": sorted(k for k, g in cons.items() if g > -1e-4),
    }


#: One cycle's search: ``search(case, folder, overwrite)`` optimizes ``case`` into the
#: folder and returns ``{"best": None or {"design", "gross_mass_kg", "constraints"},
#: "certified": bool or None}`` (``constraints``: at least those within 1e-4 of their
#: bound, as margins ``g``); the folder then holds the case and the best design that
#: :func:`~slv_mdao.optimization.dispersions.read_best_design` reads.
CycleSearch = Callable[[Case, Path, bool], dict[str, Any]]


def search_by_optimize(
    *, progress: bool = True, command: str | None = None, **optimize_kwargs: Any
) -> CycleSearch:
    """Each cycle by the case's own search (:func:`~slv_mdao.optimization.run.optimize`)."""

    def search(case: Case, folder: Path, overwrite: bool) -> dict[str, Any]:
        from slv_mdao.optimization.run import optimize

        return optimize(
            case,
            out_dir=folder,
            progress=progress,
            command=command,
            overwrite=overwrite,
            **optimize_kwargs,
        )

    return search


def search_by_enumerate(
    *,
    workers: int = 1,
    progress: bool = True,
    command: str | None = None,
    **enumerate_kwargs: Any,
) -> CycleSearch:
    """Each cycle by the certificate (:func:`~slv_mdao.optimization.certificate.enumerate_pairs`).

    Every admissible motor pair is optimized at the cycle's points (``seed``, ``n_starts``,
    ``maxiter``, ``ga_budget`` as ``enumerate``'s); the cycle's optimum is the best pair's
    design, certified when the certificate ran at its default settings (not a screening).
    """

    def search(case: Case, folder: Path, overwrite: bool) -> dict[str, Any]:
        from slv_mdao.optimization.certificate import enumerate_pairs

        cert = enumerate_pairs(
            case,
            out_dir=folder,
            workers=workers,
            command=command,
            overwrite=overwrite,
            progress=progress,
            **enumerate_kwargs,
        )
        best = cert["best"]
        return {
            "best": best
            and {
                "design": best["design"],
                "gross_mass_kg": best["gross_mass_kg"],
                "constraints": best["active_constraints"],
            },
            "certified": cert["complete"] and cert["kind"] == "certificate",
        }

    return search


def next_level(
    level: float, last_level: float, step: float, feasible: bool
) -> tuple[float, float, float] | None:
    """The continuation after a cycle at ``level``: ``(level, last_level, step)``, or None.

    A feasible cycle moves up by ``step`` (at most to 1); an infeasible one halves the step
    and goes back to ``last_level`` (the last level with a feasible design) plus the new
    step, which stays halved from then on; None (stop) when that step falls under
    ``MIN_LEVEL_STEP``. The new level stays below the failed one (at most half-way back
    from it, when the full level cut the last step short). At the full level, where the
    indices were calibrated after the last feasible cycle (so that its level is this
    one's), an infeasible cycle goes down by the new step instead: never above 1, never
    the same points again.
    """
    if feasible:
        return min(1.0, level + step), level, step
    step = 0.5 * step
    if step < MIN_LEVEL_STEP:
        return None
    if last_level >= level:  # at the top, the indices raised since the last feasible cycle
        return level - step, last_level, step
    # below the failed level (reached by a step the full level may have cut short)
    return last_level + min(step, 0.5 * (level - last_level)), last_level, step


def optimize_reliable(
    case: Case,
    probability: float,
    out_dir: str | Path,
    *,
    search: CycleSearch | None = None,
    max_cycles: int = MAX_CYCLES,
    calibration_samples: int = CALIBRATION_SAMPLES,
    verification_samples: int = VERIFICATION_SAMPLES,
    progress: bool = True,
    command: str | None = None,
    overwrite: bool = False,
    **optimize_kwargs: Any,
) -> dict[str, Any]:
    """SORA cycles of the case's search until the verified probability reaches ``P``.

    Parameters
    ----------
    case : Case
        The validated case (its search, guidance, dispersions and band; no
        ``[reliability.points]`` of its own).
    probability : float
        The required probability of landing in the band.
    out_dir : path
        Output folder: ``cycle-<k>/`` folders and ``reliability.json``.
    search : CycleSearch or None
        How each cycle is optimized: :func:`search_by_optimize` (default, with
        ``progress``, ``command`` and ``optimize_kwargs``) or :func:`search_by_enumerate`.
    max_cycles : int
        Robust cycles after the deterministic one.
    calibration_samples, verification_samples : int
        Samples of each assessment and of each verification.
    progress, command, overwrite
        As :func:`~slv_mdao.optimization.run.optimize`. With ``overwrite``, the cycle
        folders of the replaced run beyond this run's last cycle are removed at the end.
    **optimize_kwargs
        Passed to :func:`~slv_mdao.optimization.run.optimize` (``pop_size``, ``seed``, ...).

    Returns
    -------
    dict
        The content of ``reliability.json``.
    """
    if search is None:
        search = search_by_optimize(progress=progress, command=command, **optimize_kwargs)
    elif optimize_kwargs:
        raise TypeError(f"unexpected arguments with a search: {sorted(optimize_kwargs)}")
    if case.reliability.get("points"):
        raise InputError(
            case.source,
            "reliability.points",
            "[reliability.points]",
            "--reliability places the points itself: remove them from the case",
        )
    out = Path(out_dir)
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise InputError(
            "command line", "--out", str(out), "holds files; pass --overwrite to replace the run"
        )
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    target = float(case.mission["orbit_altitude"])
    betas = dict.fromkeys((m.name for m in FAILURE_MODES), initial_beta(probability))
    cycles: list[dict[str, Any]] = []
    summary: dict[str, Any] = {
        "case": case.source,
        "command": command,
        "probability": probability,
        "method": "SORA (Du and Chen 2004): shifted points from linear fits of the apses, "
        "reliability indices calibrated on the samples",
        "accuracy_band": {**case.accuracy, "target_altitude_m": target},
        "calibration": {"samples": calibration_samples, "seed": CALIBRATION_SEED},
        "cycles": cycles,
    }
    points: dict[str, dict[str, float]] = {}
    accepted_row: dict[str, Any] | None = None
    fits: dict[str, dict[str, Any]] | None = None
    # the continuation: the fraction of beta the points use, the last with a feasible
    # design, and the step between two cycles
    level, last_level, step = 0.0, 0.0, LEVEL_STEP
    for k in range(max_cycles + 1):
        folder = out / RELIABILITY_CYCLE_DIR.format(k=k)
        if k > 0:
            used = {m: level * b for m, b in betas.items()}
            points = shifted_points(fits, used)
        run_case = case.with_reliability(probability, points) if k > 0 else case
        if progress:
            what = "deterministic" if k == 0 else f"beta {_fmt(used)}"
            print(f"reliability: cycle {k} ({what})", flush=True)
        result = search(run_case, folder, overwrite)
        if result.get("best") is None:
            cycles.append(
                {
                    "cycle": k,
                    "run_dir": folder.name,
                    "points": points,
                    "betas": used if k > 0 else None,
                    "level": level,
                    "gross_mass_kg": None,
                    "verification": None,
                }
            )
            after = None if k == 0 else next_level(level, last_level, step, False)
            if after is None:
                break
            # no design holds the band at these points: back towards the last that did
            level, last_level, step = after
            continue
        verification = run_dispersions(
            folder, verification_samples, VERIFICATION_SEED, overwrite=overwrite
        )
        row = _cycle_row(
            k, folder, result, verification, probability, points, used if k > 0 else None
        )
        row["level"] = level
        if progress:
            v = row["verification"]
            print(
                f"reliability: cycle {k}: {row['gross_mass_kg']:,.1f} kg, P(band) "
                f"{v['probability_within_band']:.4f} (95 % from {v['wilson95'][0]:.4f})",
                flush=True,
            )
        _, design = read_best_design(folder)
        table = _assess(case, design, folder, calibration_samples, CALIBRATION_SEED)
        row["calibration"], fits = calibration_summary(case, table)
        counts = row["calibration"]["mode_failures"]
        cycles.append(row)
        # the deterministic optimum bounds the robust one from below (the same constraints
        # and one more): if it verifies, it is the answer
        if row["verification"]["accepted"]:
            accepted_row = row
            break
        if level >= 1.0:  # at the full indices: calibrate them on the samples
            betas = update_betas(betas, counts, calibration_samples, probability)
        level, last_level, step = next_level(level, last_level, step, True)
    summary["deterministic"] = cycles[0]
    feasible = [c for c in cycles[1:] if c.get("verification") is not None]
    final = accepted_row or (feasible[-1] if feasible else None)
    summary["accepted"] = accepted_row is not None
    summary["robust"] = final
    det_mass, rob_mass = cycles[0].get("gross_mass_kg"), final and final.get("gross_mass_kg")
    summary["mass_penalty"] = rob_mass / det_mass - 1.0 if det_mass and rob_mass else None
    summary["wall_time_s"] = time.perf_counter() - t0
    summary["case_file"] = f"{final['run_dir']}/{CASE_FILE}" if final else None
    summary = json_safe(summary)
    write_json_atomic(out / RELIABILITY_FILE, summary)
    if overwrite:
        remove_stale_cycles(out, len(cycles))
    return summary


def remove_stale_cycles(out: Path, n_cycles: int) -> list[str]:
    """Remove the ``cycle-<k>`` folders, ``k >= n_cycles``, a replaced run left in ``out``.

    Only folders named as a cycle and not in use (no live lock) are removed; their names
    are returned. A folder in use is left, and named on standard error.
    """
    prefix = RELIABILITY_CYCLE_DIR.format(k="")  # "cycle-"
    removed = []
    for entry in sorted(out.iterdir()):
        k = entry.name[len(prefix) :]
        if not (entry.name.startswith(prefix) and k.isascii() and k.isdigit()) or int(k) < n_cycles:
            continue
        if entry.is_symlink() or not entry.is_dir():
            continue
        if lock_owner(entry) is not None:
            print(f"reliability: {entry} is in use; left as it is", file=sys.stderr)
            continue
        safe_files.remove(out, entry)
        removed.append(entry.name)
    return removed


def _fmt(betas: dict[str, float]) -> str:
    return ", ".join(f"{v:.2f}" for v in betas.values())


def format_reliability(summary: dict[str, Any]) -> str:
    """The deterministic and the robust design side by side, and the verdict."""
    p = summary["probability"]
    lines = [f"reliability-based design, P(within the band) >= {p}:"]
    for label, row in (("deterministic", summary["deterministic"]), ("robust", summary["robust"])):
        if not row or row.get("verification") is None:
            lines.append(f"  {label}: no feasible design")
            continue
        v = row["verification"]
        lines.append(
            f"  {label} ({row['run_dir']}): {row['motors'][0]} + {row['motors'][1]}, "
            f"{row['gross_mass_kg']:,.1f} kg, P(band) {v['probability_within_band']:.4f} "
            f"({v['within_band']}/{v['samples']}, seed {v['seed']}; 95 % "
            f"{v['wilson95'][0]:.4f}-{v['wilson95'][1]:.4f})"
        )
    if summary.get("mass_penalty") is not None:
        lines.append(f"  mass penalty {100 * summary['mass_penalty']:+.1f} %")
    rob = summary.get("robust")
    if summary["accepted"] and rob and rob.get("cycle") == 0:
        lines.append(
            "  the deterministic optimum itself lands in the band with P: no robust cycle "
            "is needed (it bounds the robust optimum's objective from below)"
        )
    if rob and rob.get("active_constraints"):
        lines.append("  on their bounds: " + ", ".join(rob["active_constraints"]))
    lines.append(
        "  accepted: the verification's 95 % lower bound reaches P"
        if summary["accepted"]
        else f"  NOT accepted: after {len(summary['cycles']) - 1} robust cycles the "
        "verification's 95 % lower bound is below P"
    )
    return "\n".join(lines)
