"""``slv-mdao enumerate``: the certificate. Optimize the continuous design of every motor pair.

For each admissible pair of catalog motors (pairs that break the catalog-only constraints
C8 ``D_1 >= D_2`` or C9 ``m_1 >= m_2`` are skipped and listed as such), the 13 continuous
variables are optimized by a multi-start local method:

1. starts: the case's initial design, ``n_starts - 1`` points of a scrambled Latin
   hypercube over the variable bounds (seeded), and the best design of a short global
   screening of the pair by the stock GA (``ga_budget`` evaluations, recorded in
   ``pairs/<m1>-<m2>/ga/``);
2. from each start, SLSQP with central finite differences of the whole model, all the
   starts in lockstep (:class:`~slv_mdao.optimization.local_driver.LockstepSLSQPDriver`):
   each round's points of every start, the gradients' ``2 x 13`` neighbours included, are
   evaluated as one batch of the population model and recorded, every one, in
   ``pairs/<m1>-<m2>/starts.sqlite``; a start whose SLSQP stops short (line-search failure,
   or a violation above the tolerance) is resumed once from its best point;
3. the pair's optimum is the best feasible point over the starts (feasible: every
   ``g <= feasibility_tol``).

The trajectory integrates a fixed number of steps per phase, so the model is smooth in
the continuous variables and SLSQP converges tightly; the restarts guard against local
optima (e.g. a coast that ends on the far side of apogee). Pairs are independent and
seeded, so they run in parallel (:func:`slv_mdao.optimization.parallel.map_items`):
across the MPI ranks under ``mpiexec -n N slv-mdao enumerate`` (rank 0 writes the
certificate), else across a local pool of ``--workers`` processes; the certificate is the
same either way.

The certificate folder has the run folder's lifecycle (:mod:`slv_mdao.storage.folder`):
a lock, ``run.json`` with the settings, each pair's result in ``pairs/<m1>-<m2>/pair.json``
as soon as it is done, a partial ``certificate.json`` after an interrupt, and
``enumerate --resume DIR`` to finish it.
"""

from __future__ import annotations

import contextlib
import errno
import io
import math
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from slv_mdao import safe_files
from slv_mdao.case import OPTIMIZER_MINIMUMS, Case
from slv_mdao.errors import InputError
from slv_mdao.feasibility import FEASIBILITY_TOL, is_feasible, max_violation
from slv_mdao.names import (
    CASE_FILE,
    CERTIFICATE_FILE,
    MOTOR_SLOTS,
    PAIR_RESULT_FILE,
    PAIR_STARTS_RECORDING,
    PAIRS_DIR,
    RUN_FILE,
)
from slv_mdao.optimization import parallel
from slv_mdao.optimization.run import (
    EVALUATION_TIME_S,
    PROCESS_MEMORY_B,
    RECORDED_CASE_B,
    SQLITE_SIDE_FILES,
    ResourceEstimate,
    check_objective,
    check_resources,
    format_duration,
)
from slv_mdao.storage.folder import (
    RunInterrupted,
    RunStopped,
    claim_folder,
    read_settings,
    update_status,
    write_json_atomic,
    write_settings,
)
from slv_mdao.storage.json_files import check_design, read_folder_json

#: The smallest value of each setting of ``enumerate``: argument -> (flag, minimum). A pair
#: runs in one process; SLSQP needs one start (the case's initial design is the first) and
#: one iteration; a GA screening of 0 evaluations is none; the seed is the GA's.
ENUMERATE_MINIMUMS: dict[str, tuple[str, int]] = {
    "seed": ("--seed", OPTIMIZER_MINIMUMS["seed"]),
    "workers": ("--workers", 1),
    "n_starts": ("--starts", 1),
    "maxiter": ("--maxiter", 1),
    "ga_budget": ("--ga-budget", 0),
}
#: Evaluations of one SLSQP start of a pair to convergence with central finite-difference
#: totals (measured on the paper case: about 3,000); a start of few iterations spends at
#: most ``2 * maxiter`` iterations (it is resumed once) of ``2 * 13 + 2`` evaluations.
SLSQP_START_EVALUATIONS = 3000
#: The default settings of ``enumerate`` (``--starts``, ``--maxiter``, ``--ga-budget``):
#: those of the certificates in ``docs/optimization.md``; a run below any of them is a
#: screening (:func:`screening_reasons`).
ENUMERATE_DEFAULTS: dict[str, int] = {"n_starts": 6, "maxiter": 200, "ga_budget": 2000}


def check_enumerate_settings(**settings: Any) -> None:
    """Refuse a setting of ``enumerate`` below its minimum (:data:`ENUMERATE_MINIMUMS`).

    Raises
    ------
    InputError
        Naming the flag and the value.
    """
    for key, val in settings.items():
        flag, lo = ENUMERATE_MINIMUMS[key]
        if not isinstance(val, int) or isinstance(val, bool):
            raise InputError("command line", flag, val, "must be an integer")
        if val < lo:
            raise InputError("command line", flag, val, f"must be >= {lo}")


def estimate_certificate(
    case: Case, workers: int, n_starts: int, maxiter: int, ga_budget: int, pairs: int | None = None
) -> ResourceEstimate:
    """The resources of a certificate (constants of :mod:`slv_mdao.optimization.run`).

    Every admissible pair runs ``n_starts`` SLSQP starts (one more after a GA screening),
    each at most :data:`SLSQP_START_EVALUATIONS` evaluations, plus ``ga_budget``; the
    pairs share ``min(workers, pairs, cores)`` cores; each worker is one more process.
    """
    if pairs is None:
        pairs = len(admissible_pairs(case)[0])
    n_vars = len(case.variables)
    per_start = min(SLSQP_START_EVALUATIONS, 2 * maxiter * (2 * n_vars + 2))
    ga = max(ga_budget, 40) + 1 if ga_budget > 0 else 0  # the screening's population is 40
    per_pair = (n_starts + (1 if ga_budget > 0 else 0)) * per_start + ga
    n = pairs * per_pair
    procs = min(workers, max(pairs, 1))
    cores = min(procs, os.cpu_count() or 1)
    memory = (1 + (procs if procs > 1 else 0)) * PROCESS_MEMORY_B
    return ResourceEstimate(
        n, memory, n * EVALUATION_TIME_S / max(cores, 1), pairs * ga * RECORDED_CASE_B
    )


def admissible_pairs(case: Case) -> tuple[list[tuple[int, int]], list[dict[str, Any]]]:
    """Pairs to optimize and pairs proven infeasible without a trajectory.

    A pair is proven infeasible by the first bound of
    :class:`~slv_mdao.optimization.pair_bounds.PairBounds` it fails: a catalog-only
    constraint of the table (C8, C9), its largest ideal Delta-v below the zero-loss need,
    or a lift-off thrust-to-weight <= 1. Each such entry carries ``status`` ("proven
    infeasible"), the ``bound`` (name, value, limit, units) and ``skipped`` (one line).
    """
    return _classify(case)[:2]


def _classify(
    case: Case,
) -> tuple[list[tuple[int, int]], list[dict[str, Any]], dict[tuple[int, int], float | None]]:
    """:func:`admissible_pairs` and the gross-mass floor (kg) of each admissible pair."""
    from slv_mdao.optimization.pair_bounds import PairBounds

    bounds = PairBounds(case)
    ok, skipped, floors = [], [], {}
    for m1 in case.candidates["stage1_motor"]:
        for m2 in case.candidates["stage2_motor"]:
            res = bounds.of(m1, m2)
            b = res["proven_infeasible"]
            if b is not None:
                skipped.append(
                    {
                        "motors": [m1.id, m2.id],
                        "skipped": b["text"],
                        "status": PROVEN_INFEASIBLE,
                        "bound": {k: b[k] for k in ("name", "value", "limit", "units")},
                    }
                )
            else:
                ok.append((m1.id, m2.id))
                floors[(m1.id, m2.id)] = res["gross_mass_floor_kg"]
    return ok, skipped, floors


#: The status of a pair a bound excludes, in ``certificate.json``.
PROVEN_INFEASIBLE = "proven infeasible"
#: The status of an optimized pair whose gross-mass floor is above the best pair's mass.
BOUNDED_OUT = "bounded out"


def screening_reasons(n_starts: int, maxiter: int, ga_budget: int) -> list[str]:
    """The settings below their defaults (:data:`ENUMERATE_DEFAULTS`), one line each.

    A certificate run with any of them is a *screening*: fewer starts, iterations or GA
    evaluations than the defaults the certificate's evidence was measured with.
    """
    given = {"n_starts": n_starts, "maxiter": maxiter, "ga_budget": ga_budget}
    return [
        f"{ENUMERATE_MINIMUMS[k][0]} {given[k]} < default {v}"
        for k, v in ENUMERATE_DEFAULTS.items()
        if given[k] < v
    ]


def _starts(case: Case, n_starts: int, seed: int) -> list[dict[str, float]]:
    from scipy.stats import qmc

    names = list(case.variables)
    lo = np.array([case.variables[n].lower for n in names])
    hi = np.array([case.variables[n].upper for n in names])
    starts = [{n: case.variables[n].initial for n in names}]
    if n_starts > 1:
        sample = qmc.LatinHypercube(d=len(names), seed=seed).random(n_starts - 1)
        for row in qmc.scale(sample, lo, hi):
            starts.append(dict(zip(names, row, strict=True)))
    return starts


#: The folder of a pair's GA screening, in the pair's folder.
GA_SCREENING_DIR = "ga"


def _ga_start(
    base: Case, motors: tuple[int, int], pair_dir: Path, seed: int, ga_budget: int
) -> tuple[dict[str, float] | None, int]:
    """A global screening of one pair: the stock GA on its 13 continuous variables.

    Returns the GA's best feasible (else least infeasible) design as a start for SLSQP, and
    the evaluations spent. Every case is recorded in ``pair_dir/ga/cases.sqlite``.
    """
    from slv_mdao.optimization.run import optimize

    pop = 40
    try:
        res = _screen(optimize, base, motors, pair_dir, seed, ga_budget, pop)
    except RunStopped as exc:  # a full disk stops the certificate, named as such
        if not safe_files.is_disk_fault(exc):
            raise
        where = str(pair_dir / GA_SCREENING_DIR)
        raise safe_files.DiskFaultError(errno.ENOSPC, str(exc), where) from None
    point = (res["best"] or res["final_point"])["design"]
    return {n: point[n] for n in base.variables}, int(res["evaluations"])


def _screen(optimize, base, motors, pair_dir, seed, ga_budget, pop) -> dict[str, Any]:
    """The GA screening run of :func:`_ga_start` (its ``result.json``)."""
    return optimize(
        base.with_candidates(stage1_motor=[motors[0]], stage2_motor=[motors[1]]),
        pop_size=pop,
        generations=max(1, ga_budget // pop),
        seed=seed,
        out_dir=pair_dir / GA_SCREENING_DIR,
        algorithm="MixedVariableGA",
        progress=False,
        overwrite=True,  # a pair started again (enumerate --resume) replaces its screening
        handle_signals=False,  # the parent process decides when a certificate stops
        check_budget=False,  # the certificate was estimated as a whole
    )


def optimize_pair(
    case: Case,
    motors: tuple[int, int],
    out_dir: str,
    seed: int,
    n_starts: int,
    maxiter: int,
    ga_budget: int = 2000,
) -> dict[str, Any]:
    """Global screening plus multi-start SLSQP of one motor pair; its certificate entry.

    ``case`` is the resolved case (overrides applied), not a path: a worker process sees
    exactly what the command line asked for.
    """
    with parallel.one_blas_thread():  # the same numbers serial, in a pool, under MPI
        return _optimize_pair(case, motors, out_dir, seed, n_starts, maxiter, ga_budget)


def _optimize_pair(
    case: Case,
    motors: tuple[int, int],
    out_dir: str,
    seed: int,
    n_starts: int,
    maxiter: int,
    ga_budget: int,
) -> dict[str, Any]:
    """:func:`optimize_pair` on one BLAS thread."""
    from slv_mdao.model.problem import build_problem
    from slv_mdao.model.results import results_of
    from slv_mdao.optimization.local_driver import LockstepSLSQPDriver
    from slv_mdao.storage.recorder import RunRecorder

    base = case.with_overrides({"stage1_motor": str(motors[0]), "stage2_motor": str(motors[1])})
    pair_dir = pair_folder(out_dir, motors)
    safe_files.make_dir(out_dir, pair_dir)  # a link at pairs/ or pairs/<m1>-<m2> is refused
    safe_files.check_dir(out_dir, pair_dir / GA_SCREENING_DIR)
    best: dict[str, Any] | None = None
    least: dict[str, Any] | None = None
    evaluations = 0
    t0 = time.perf_counter()
    starts = _starts(base, n_starts, seed)
    if ga_budget > 0:
        ga_point, ga_evals = _ga_start(base, motors, pair_dir, seed, ga_budget)
        evaluations += ga_evals
        starts.append(ga_point)
    # a GA or SLSQP point may sit a rounding error outside its bounds: the driver clips it
    drv = LockstepSLSQPDriver(starts=starts, maxiter=maxiter, ftol=1e-8, central=True)
    drv.recording_options["record_inputs"] = False
    rec = pair_dir / PAIR_STARTS_RECORDING
    for side in ("", *SQLITE_SIDE_FILES):  # SQLite would follow a link there
        safe_files.check_path(out_dir, f"{rec}{side}")
    drv.add_recorder(RunRecorder(str(rec)))
    prob = build_problem(base, fixed_motors=True, driver=drv, **parallel.problem_kwargs())
    with contextlib.redirect_stdout(io.StringIO()):
        prob.run_driver()
    evaluations += 1 + sum(r.evaluations for r in drv.results)  # the initial one, the starts'
    for k, point in enumerate(drv.points):
        for name, value in point.items():
            prob.set_val(name, value)
        prob.run_model()  # the start's best point, read as the single-design problem
        evaluations += 1
        res = results_of(prob, base)
        res["start"] = k
        worst = max_violation(res["constraints"])  # inf when any g is NaN or inf
        ok = is_feasible(res["constraints"]) and math.isfinite(res["objective"]["value"])
        if ok and (best is None or res["objective"]["value"] < best["objective"]["value"]):
            best = res
        if least is None or worst < least["max_violation"]:
            least = res
    prob.cleanup()
    chosen = best if best is not None else least
    cons = chosen["constraints"]
    active = sorted((k for k, v in cons.items() if not v <= -1e-4), key=lambda k: -cons[k])
    entry = {
        "motors": list(motors),
        "feasible": best is not None,
        "objective": chosen["objective"]["value"] if best is not None else None,
        "objective_name": chosen["objective"]["output"],
        "gross_mass_kg": chosen["gross_mass_kg"],
        "design": chosen["design"],
        "active_constraints": {k: cons[k] for k in active},
        "most_violated": max(cons, key=lambda k: cons[k] if math.isfinite(cons[k]) else math.inf),
        "max_violation": chosen["max_violation"],
        "evaluations": evaluations,
        "starts": len(starts),
        "best_start": chosen["start"],
        "wall_time_s": time.perf_counter() - t0,
    }
    from slv_mdao.model.results import json_safe

    # the pair's result, as soon as it is known: enumerate --resume skips the pair
    write_json_atomic(pair_dir / PAIR_RESULT_FILE, json_safe(entry), root=out_dir)
    return entry


def pair_folder(out_dir: str | Path, motors: tuple[int, int] | list[int]) -> Path:
    """``<out_dir>/pairs/<m1>-<m2>``: the recorders and the result of one pair."""
    return Path(out_dir) / PAIRS_DIR / f"{motors[0]}-{motors[1]}"


def default_certificate_dir(case: Case, seed: int) -> Path:
    """``runs/<case stem>-enumerate-s<seed>``: where ``enumerate`` writes by default."""
    return Path("runs") / f"{Path(case.source).stem}-enumerate-s{seed}"


def enumerate_pairs(
    case: Case,
    out_dir: str | Path | None = None,
    seed: int = 1,
    workers: int = 1,
    n_starts: int = ENUMERATE_DEFAULTS["n_starts"],
    maxiter: int = ENUMERATE_DEFAULTS["maxiter"],
    ga_budget: int = ENUMERATE_DEFAULTS["ga_budget"],
    command: str | None = None,
    overwrite: bool = False,
    resume: bool = False,
    progress: bool = False,
) -> dict[str, Any]:
    """Optimize every admissible motor pair; write ``certificate.json``.

    Each pair's entry is written to ``pairs/<m1>-<m2>/pair.json`` as soon as the pair is
    done, and ``certificate.json`` is rewritten after each pair (``"complete": false``
    until the last one). SIGINT/SIGTERM stop the workers and leave a partial certificate
    (``"status": "interrupted"``); ``resume=True`` continues it, skipping finished pairs.

    Parameters
    ----------
    case : Case
        The resolved case (overrides applied); each worker process receives it whole.
    out_dir : path or None
        Output folder (default ``runs/<case stem>-enumerate-s<seed>``); a folder holding
        files is refused unless ``overwrite`` or ``resume``.
    seed : int
        Seed of the Latin-hypercube starts.
    workers : int
        Processes (pairs run in parallel) when not under MPI. A worker exits when its
        parent process dies. Under ``mpiexec`` the pairs are spread over the ranks
        instead, one pair at a time per rank.
    n_starts : int
        SLSQP starts per pair (with the case's initial design as the first); the GA
        screening adds one more. Evaluations are not capped: each start runs SLSQP to
        convergence or ``maxiter`` (about 3,000 evaluations a start with fd totals).
    maxiter : int
        SLSQP iterations per start.
    ga_budget : int
        Evaluations of the stock GA that screens each pair first; its best design is one
        more SLSQP start (0: no screening).
    command : str or None
        The command line, recorded in ``case.toml``, ``run.json`` and ``certificate.json``.
    overwrite : bool
        Replace the certificate of a non-empty folder.
    resume : bool
        Continue the certificate of ``out_dir``: pairs whose ``pair.json`` exists are not
        optimized again. The settings must be those the certificate started with.
    progress : bool
        One line per finished pair on standard error: pairs done / total, evaluations,
        elapsed time and an ETA.

    Raises
    ------
    InputError
        A setting below its minimum (:data:`ENUMERATE_MINIMUMS`), an objective that cannot
        be loaded, a certificate too large for the machine, a folder in use, a non-empty
        folder without ``overwrite``/``resume``, settings that differ from those of the
        certificate being resumed.
    RunInterrupted
        SIGINT/SIGTERM; the partial certificate is written first (its ``result``).
    """
    check_enumerate_settings(
        seed=seed, workers=workers, n_starts=n_starts, maxiter=maxiter, ga_budget=ga_budget
    )
    out = Path(out_dir) if out_dir else default_certificate_dir(case, seed)
    if out.exists() and not out.is_dir():
        raise InputError("command line", "--out", str(out), "is a file, not a folder")
    check_objective(case)
    check_resources(
        estimate_certificate(case, workers, n_starts, maxiter, ga_budget),
        ("--workers", workers),
        ("--ga-budget", ga_budget),
        out,
    )
    settings = {
        "command_kind": "enumerate",
        "case": case.source,
        "overrides": list(case.overrides),
        "objective": case.objective,
        "seed": seed,
        "starts_per_pair": n_starts,
        "maxiter": maxiter,
        "ga_budget": ga_budget,
        "workers": workers,
        "mpi_ranks": parallel.size(),
        "command": command,
    }
    held = []  # the lock, on the root (rank 0) only; every rank raises its refusal
    parallel.root_decides(
        lambda: held.append(claim_folder(out, overwrite=overwrite, resume=resume))
    )
    try:
        if resume:  # the case and overrides the certificate started with
            settings.update(parallel.root_decides(_check_resumable, out, settings))
        with StopOnSignalNow():
            return _enumerate(case, out, settings, resume, progress and parallel.is_root())
    finally:
        for lock in held:
            lock.release()


#: Settings that must not change when a certificate is resumed.
RESUME_KEYS = ("objective", "seed", "starts_per_pair", "maxiter", "ga_budget")


def _check_resumable(out: Path, settings: dict[str, Any]) -> dict[str, Any]:
    """The original ``case`` and ``overrides``; refuses other settings than the original."""
    old = read_settings(out)
    if old is None or old.get("command_kind") != "enumerate":
        raise InputError("command line", "--resume", str(out), "holds no certificate to resume")
    for key in RESUME_KEYS:
        if key in old and old[key] != settings[key]:
            raise InputError(
                "command line",
                "--resume",
                str(out),
                f"the certificate was started with {key} = {old[key]!r}, not {settings[key]!r}",
            )
    return {k: old[k] for k in ("case", "overrides") if k in old}


class StopOnSignalNow:
    """SIGINT/SIGTERM raise :class:`RunInterrupted` at once in the (waiting) parent."""

    def __enter__(self):
        import threading

        self._old = {}
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._raise)
        return self

    @staticmethod
    def _raise(signum, frame):
        raise RunInterrupted(signal.Signals(signum).name)

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)


def _enumerate(
    case: Case, out: Path, settings: dict[str, Any], resume: bool, progress: bool
) -> dict[str, Any]:
    from slv_mdao.model.results import json_safe

    pairs, skipped, floors = _classify(case)
    root = parallel.is_root()
    done = parallel.root_decides(_start_certificate, case, out, settings, pairs, resume)
    todo = [p for p in pairs if p not in done]
    t0 = time.perf_counter()
    entries = [done[p] for p in pairs if p in done]

    def write(status: str) -> dict[str, Any]:
        cert = _certificate(case, settings, entries, skipped, time.perf_counter() - t0, floors)
        cert.update(status=status, complete=status == "complete", pairs_total=len(pairs))
        if root:
            write_json_atomic(out / CERTIFICATE_FILE, json_safe(cert))
        return cert

    def report(index: int, entry: dict[str, Any]) -> None:
        entries.append(entry)
        write("running")
        if progress:
            n, total = len(entries), len(pairs)
            el = time.perf_counter() - t0
            ran = n - len(done)
            eta = format_duration(el / ran * (total - n)) if ran else "?"
            evals = sum(e["evaluations"] for e in entries)
            m = entry["motors"]
            print(
                f"pair {n}/{total} ({m[0]}+{m[1]}) done: "
                f"{'feasible' if entry['feasible'] else 'infeasible'}, "
                f"{entry['evaluations']:,} evaluations; total {evals:,}; "
                f"{format_duration(el)} elapsed, ETA {eta}",
                file=sys.stderr,
                flush=True,
            )

    if progress:
        print(
            f"enumerate: {len(todo)} pairs to optimize ({len(done)} already done, "
            f"{len(skipped)} proven infeasible), " + parallel.describe_workers(settings["workers"]),
            file=sys.stderr,
            flush=True,
        )
    args = [
        (case, p, str(out), settings["seed"], settings["starts_per_pair"], settings["maxiter"])
        + (settings["ga_budget"],)
        for p in todo
    ]
    try:
        results = parallel.map_items(
            optimize_pair, args, workers=settings["workers"], on_result=report
        )
    except RunInterrupted as exc:
        exc.result = write("interrupted")
        exc.result["out_dir"] = str(out)
        exc.resume_hint = f"slv-mdao enumerate --resume {out}"
        exc.kept = f"{CERTIFICATE_FILE}: the pairs done"
        if root:
            update_status(out, "interrupted", pairs_done=len(entries))
        raise
    except Exception as exc:
        if root and safe_files.is_disk_fault(exc):  # certificate.json: the pairs done before
            update_status(
                out, f"failed: {safe_files.disk_fault_reason(exc)}", pairs_done=len(entries)
            )
        raise
    if not root:  # the same certificate as the root's (report() runs on the root only)
        entries[:] = [done[p] for p in pairs if p in done] + list(results)
    cert = write("complete")
    if root:
        update_status(out, "finished", pairs_done=len(entries))
    cert["out_dir"] = str(out)
    return cert


def _start_certificate(
    case: Case,
    out: Path,
    settings: dict[str, Any],
    pairs: list[tuple[int, int]],
    resume: bool,
) -> dict[tuple[int, int], dict[str, Any]]:
    """The pairs already done (``resume``), ``case.toml`` and ``run.json`` (on the root).

    Every ``pair.json`` is read before any pair runs: one that is not the package's
    (:func:`~slv_mdao.storage.json_files.read_folder_json`), not of its pair, or
    whose design is not one of the case's refuses the resume in one line (delete the
    pair's folder to run the pair again).
    """
    done: dict[tuple[int, int], dict[str, Any]] = {}
    for p in pairs:  # a link at pairs/ or a pair's folder: refused before any pair runs
        safe_files.check_dir(out, pair_folder(out, p))
    for name in (CERTIFICATE_FILE, RUN_FILE, CASE_FILE):
        safe_files.check_path(out, out / name)
    if resume:
        for p in pairs:
            f = pair_folder(out, p) / PAIR_RESULT_FILE
            entry = read_folder_json(f, optional=True)
            if entry is None:
                continue
            design = entry["design"]
            motors = [design[s] for s in MOTOR_SLOTS]
            for field, value in (("motors", entry["motors"]), ("design", motors)):
                if value != list(p):
                    raise InputError(str(f), field, value, f"not the pair of its folder {list(p)}")
            check_design(design, case, str(f), "design")
            done[p] = entry
    else:
        safe_files.write_text(out, out / CASE_FILE, case.to_toml(command=settings["command"]))
    write_settings(out, {**settings, "pairs": len(pairs)})
    return done


def _certificate(
    case: Case,
    settings: dict[str, Any],
    entries: list[dict[str, Any]],
    skipped: list[dict[str, Any]],
    wall: float,
    floors: dict[tuple[int, int], float | None] | None = None,
) -> dict[str, Any]:
    """The content of ``certificate.json`` for the pairs done so far."""
    entries = sorted(
        entries,
        key=lambda e: (not e["feasible"], e["objective"] if e["feasible"] else e["max_violation"]),
    )
    feasible = [e for e in entries if e["feasible"]]
    best = feasible and min(feasible, key=lambda e: e["objective"]) or None
    floors = floors or {}
    by_mass = entries[0]["objective_name"] == "gross_mass" if entries else False
    rows = []
    for e in entries:
        floor = floors.get(tuple(e["motors"]))
        row = {**e, "gross_mass_floor_kg": floor}
        if by_mass and best is not None and floor is not None and floor > best["objective"]:
            row["status"] = BOUNDED_OUT  # its floor alone is above the best pair's mass
        rows.append(row)
    reasons = screening_reasons(
        settings["starts_per_pair"], settings["maxiter"], settings["ga_budget"]
    )
    return {
        "case": settings["case"],
        "overrides": settings["overrides"],
        "command": settings["command"],
        # the published pair of the case's [paper_reference], marked in the figure
        "paper_pair": [case.paper_reference[s] for s in MOTOR_SLOTS]
        if all(s in case.paper_reference for s in MOTOR_SLOTS)
        else None,
        "objective": entries[0]["objective_name"] if entries else None,
        "kind": "screening" if reasons else "certificate",
        "screening_reasons": reasons,
        "seed": settings["seed"],
        "starts_per_pair": settings["starts_per_pair"],
        "method": (
            "GA screening + multi-start SLSQP (initial design, Latin hypercube, GA best), fd totals"
        ),
        "feasibility_tol": FEASIBILITY_TOL,
        "pairs": rows,
        "skipped": skipped,
        "best": best and {**best, "gross_mass_floor_kg": floors.get(tuple(best["motors"]))},
        "wall_time_s": wall,
        "evaluations": sum(e["evaluations"] for e in entries),
    }
