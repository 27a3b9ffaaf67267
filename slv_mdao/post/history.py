"""Read a run folder written by ``slv-mdao optimize``: every evaluated case, per generation.

A run folder holds ``cases.sqlite`` (an OpenMDAO ``SqliteRecorder`` on the driver, written
case by case), ``run.json`` (the run's effective settings, written when it started),
``case.toml`` (the effective case) and, once the run has finished or was stopped cleanly,
``result.json`` (``"status": "finished"`` or ``"interrupted"``). :func:`load_run` reads
them all; a run that was killed has no ``result.json`` and its recorder simply ends early:
:class:`RunHistory` then reports what it holds and maps each case to its generation with
the run's own population size (``run.json``), never the case file's default.

The recorder is read in bulk (:func:`slv_mdao.storage.recording.read_driver_cases`): a 20,000-case
run reads in well under 2 s (``benchmarks/bench_read_run.py``).

Conventions
-----------
- Case 0 of the recorder is the driver's initial evaluation (generation 0), cases
  1..N are the GA's evaluations in order; a finished run with a feasible best has one more
  case, the re-evaluation of the optimum (``role == 'reevaluation'``, generation ``None``).
  A case's number is the evaluation's, from its recorded name: a run of another record
  mode than ``all`` (``optimize --record``, in ``run.json``) holds only some evaluations
  (:attr:`RunHistory.record_mode`), each under its own number.
- Feasibility and violation follow the one rule of
  :mod:`slv_mdao.feasibility` (``g <= FEASIBILITY_TOL``; a failed evaluation,
  ``success == 0``, or one with a non-finite objective or constraint has violation ``inf``
  and is infeasible).
- "Best" is the same as in ``result.json``: the initial evaluation (case 0, the case's
  initial design) is never counted; among the other cases, the feasible one of smallest
  objective (the first on ties), else the one of smallest violation.
"""

from __future__ import annotations

import bisect
import csv
import math
import os
from collections import Counter
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from slv_mdao.case import CONTINUOUS_VARIABLES, Case, load_case
from slv_mdao.errors import InputError
from slv_mdao.feasibility import is_feasible, violation
from slv_mdao.names import (
    CASE_FILE,
    MOTOR_SLOTS,
    OBJECTIVE_OUTPUTS,
    RECORD_MODES,
    RECORDER_FILE,
    REPLAY_SOURCE_FILE,
    RESULT_FILE,
    motor_index_name,
)
from slv_mdao.storage.folder import check_recorder, read_settings
from slv_mdao.storage.json_files import check_design, read_folder_json
from slv_mdao.storage.recording import read_driver_cases


@dataclass(frozen=True)
class EvaluatedCase:
    """One evaluation recorded by the driver.

    Attributes
    ----------
    index : int
        The evaluation's number (0 = the driver's initial evaluation): its position in a
        recorder of every case.
    generation : int or None
        GA generation (0 for the initial evaluation, ``None`` for the final re-evaluation).
    role : str
        ``'initial'``, ``'ga'`` or ``'reevaluation'``.
    success : bool
        False for a failed evaluation (exception in the model).
    msg : str
        The driver's message for a failed evaluation.
    design : dict
        ``stage1_motor``/``stage2_motor`` as catalog ids, then the 13 continuous variables
        in the case's units.
    objective : float
        Objective value in model units (``nan`` if failed).
    constraints : dict
        The 14 normalized constraint values ``g`` (feasible when ``g <= 0``).
    """

    index: int
    generation: int | None
    role: str
    success: bool
    msg: str
    design: dict[str, Any]
    objective: float
    constraints: dict[str, float]

    @cached_property  # a report asks a case several times; the case does not change
    def g_values(self) -> np.ndarray:
        """The constraint values as one array (the one rule's two questions read it)."""
        return np.fromiter(self.constraints.values(), dtype=float, count=len(self.constraints))

    @cached_property
    def violation(self) -> float:
        """Total violation by the one rule; ``inf`` for a failed evaluation."""
        if not self.success or not math.isfinite(self.objective):
            return math.inf
        return violation(self.g_values)

    @cached_property
    def feasible(self) -> bool:
        """True when the evaluation succeeded and every constraint is satisfied (one rule)."""
        return self.success and math.isfinite(self.objective) and is_feasible(self.g_values)

    @property
    def motor_pair(self) -> tuple[int, int]:
        """(stage-1 catalog id, stage-2 catalog id)."""
        return int(self.design["stage1_motor"]), int(self.design["stage2_motor"])


@dataclass
class RunHistory:
    """All cases of one run folder, with the run's metadata.

    Build it with :func:`load_run`.

    Attributes
    ----------
    run_dir : Path
        The run folder.
    case : Case
        The run's case (from ``case.toml``).
    result : dict or None
        Content of ``result.json``; ``None`` for a killed run.
    objective_name : str
        Recorded objective output (``gross_mass``, ``total_cost``, ...).
    cases : list of EvaluatedCase
        Every recorded evaluation, in order.
    generation_source : str
        How the generation of each case was found: ``'result.json history'`` or
        ``'inferred from ... pop_size ...'`` (interrupted run).
    inferred_pop_size : int
        Population size used for the mapping.
    settings : dict or None
        Content of ``run.json`` (the settings the run started with), if any.
    status : str
        ``finished``, ``interrupted``, ``recorder-fault``, ``killed`` or ``running``.
    record_mode : str
        Which evaluations the recorder holds (``run.json``'s ``record``, ``all`` for a
        folder that does not say): :data:`~slv_mdao.names.RECORD_MODES`.
    """

    run_dir: Path
    case: Case
    result: dict[str, Any] | None
    objective_name: str
    cases: list[EvaluatedCase] = field(default_factory=list)
    generation_source: str = "unknown"
    inferred_pop_size: int = 0
    settings: dict[str, Any] | None = None
    status: str = "finished"
    record_mode: str = "all"

    @property
    def recorded(self) -> str:
        """What the recorder holds, e.g. ``only the feasible cases (--record feasible)``."""
        what = RECORD_MODES.get(self.record_mode, self.record_mode)
        return what if self.record_mode == "all" else f"{what} (--record {self.record_mode})"

    @property
    def complete(self) -> bool:
        """True if the run finished (``result.json`` written with ``"status": "finished"``)."""
        return self.result is not None and self.status == "finished"

    @property
    def pop_size(self) -> int:
        """Population size: the run's settings (``result.json``, ``run.json``), else inferred."""
        if self.result is not None:
            return int(self.result["pop_size"])
        if self.settings is not None and self.settings.get("pop_size"):
            return int(self.settings["pop_size"])
        return self.inferred_pop_size or int(self.case.optimizer.pop_size)

    @property
    def n_failed(self) -> int:
        """Number of failed evaluations."""
        return sum(not c.success for c in self.cases)

    @property
    def n_feasible(self) -> int:
        """Number of feasible evaluations."""
        return sum(c.feasible for c in self.cases)

    def ga_cases(self) -> list[EvaluatedCase]:
        """The cases evaluated by the GA (no initial point, no re-evaluation)."""
        return [c for c in self.cases if c.role == "ga"]

    def feasible_cases(self) -> list[EvaluatedCase]:
        """The feasible cases, in recorder order."""
        return [c for c in self.cases if c.feasible]

    def candidates_for_best(self) -> list[EvaluatedCase]:
        """The cases that may be "best": every case but the initial evaluation."""
        return [c for c in self.cases if c.role != "initial"]

    def best_feasible(self) -> EvaluatedCase | None:
        """The feasible case of smallest objective (first one on ties), or ``None``.

        The initial evaluation is never counted.
        """
        feas = [c for c in self.candidates_for_best() if c.feasible]
        return min(feas, key=lambda c: c.objective) if feas else None

    def least_infeasible(self) -> EvaluatedCase | None:
        """The successful case of smallest violation (smallest objective on ties).

        The initial evaluation is never counted.
        """
        ok = [c for c in self.candidates_for_best() if math.isfinite(c.violation)]
        return min(ok, key=lambda c: (c.violation, c.objective)) if ok else None

    def best(self) -> tuple[EvaluatedCase | None, bool]:
        """The case to report and whether it is feasible.

        The best feasible case if there is one, else the least infeasible one: the same
        design as ``result.json``'s ``best`` (or ``final_point`` when no design is
        feasible).
        """
        b = self.best_feasible()
        return (b, True) if b is not None else (self.least_infeasible(), False)

    def motor_pair_counts(self) -> dict[tuple[int, int], tuple[int, int]]:
        """(stage-1 id, stage-2 id) -> (evaluations, feasible evaluations), GA cases only."""
        tried = Counter(c.motor_pair for c in self.ga_cases())
        feas = Counter(c.motor_pair for c in self.ga_cases() if c.feasible)
        return {pair: (n, feas.get(pair, 0)) for pair, n in sorted(tried.items())}

    def generations(self) -> list[dict[str, float]]:
        """Per-generation statistics of the evaluated cases (GA cases, generation >= 1).

        Returns
        -------
        list of dict
            One row per generation: ``generation``, ``evaluations`` (cumulative, the
            initial evaluation excluded), ``n_evaluated``, ``n_failed``, ``n_feasible``,
            ``best_feasible`` (smallest feasible objective of the generation's evaluations,
            ``nan`` if none), ``best_feasible_so_far``, ``mean_objective`` (mean over the
            successful evaluations), ``mean_feasible`` (mean over the feasible ones, ``nan``
            if none), ``min_violation`` and ``min_violation_so_far``.
        """
        rows: list[dict[str, float]] = []
        by_gen: dict[int, list[EvaluatedCase]] = {}
        for c in self.ga_cases():
            if c.generation is not None:
                by_gen.setdefault(c.generation, []).append(c)
        total = 0
        best_so_far = math.inf
        viol_so_far = math.inf
        least: EvaluatedCase | None = None
        for gen in sorted(by_gen):
            cs = by_gen[gen]
            total += len(cs)
            feas = [c.objective for c in cs if c.feasible]
            ok = [c.objective for c in cs if c.success and math.isfinite(c.objective)]
            viol = min(c.violation for c in cs)
            best = min(feas) if feas else math.nan
            if feas:
                best_so_far = min(best_so_far, best)
            viol_so_far = min(viol_so_far, viol)
            for c in cs:
                if math.isfinite(c.violation) and (
                    least is None or (c.violation, c.objective) < (least.violation, least.objective)
                ):
                    least = c
            rows.append(
                {
                    "generation": gen,
                    "evaluations": total,
                    "n_evaluated": len(cs),
                    "n_failed": sum(not c.success for c in cs),
                    "n_feasible": len(feas),
                    "best_feasible": best,
                    "best_feasible_so_far": best_so_far if math.isfinite(best_so_far) else math.nan,
                    "mean_objective": float(np.mean(ok)) if ok else math.nan,
                    "mean_feasible": float(np.mean(feas)) if feas else math.nan,
                    "min_violation": viol,
                    "min_violation_so_far": viol_so_far,
                    "least_infeasible_objective": least.objective if least else math.nan,
                }
            )
        return rows

    def to_csv(self, path: str | Path) -> Path:
        """Write every recorded case as one CSV row (motor ids, variables, objective, ...).

        ``index`` is the evaluation's number; the last column, ``record_mode``, says which
        evaluations the rows are (:attr:`record_mode`: ``all`` for every one).

        Parameters
        ----------
        path : str or Path
            Output file.

        Returns
        -------
        Path
            The written file (through a temporary file and a rename, never followed:
            :func:`slv_mdao.safe_files.open_atomic`).
        """
        from slv_mdao import safe_files

        path = Path(path)
        with safe_files.open_atomic(path.parent, path, newline="") as fh:
            self.write_csv(fh)
        return path

    def write_csv(self, fh: Any) -> None:
        """Write the rows of :meth:`to_csv` to the text file object ``fh``."""
        var_names = [n for n in CONTINUOUS_VARIABLES if n in self.case.variables]
        header = [
            "index",
            "generation",
            "role",
            "success",
            "feasible",
            "violation",
            self.objective_name,
            *MOTOR_SLOTS,
            *var_names,
            *self.case.constraint_names,
            "msg",
            "record_mode",
        ]
        w = csv.writer(fh)
        w.writerow(header)
        cons = self.case.constraint_names
        # the csv module writes a float as str(), which is repr() for a Python float: the
        # shortest text that reads back to the same float
        w.writerows(
            [
                c.index,
                "" if c.generation is None else c.generation,
                c.role,
                int(c.success),
                int(c.feasible),
                float(c.violation),
                float(c.objective),
                *(c.design[k] for k in MOTOR_SLOTS),
                *(float(c.design[k]) for k in var_names),
                *(float(c.constraints[k]) for k in cons),
                c.msg.strip().splitlines()[-1] if c.msg.strip() else "",
                self.record_mode,
            ]
            for c in self.cases
        )

    def summary(self) -> str:
        """A few lines saying what the run folder holds."""
        n_ga = len(self.ga_cases())
        gens = sorted({c.generation for c in self.ga_cases() if c.generation is not None})
        status = {
            "finished": "finished",
            "interrupted": "interrupted (result.json holds the best design so far)",
            "recorder-fault": "stopped by a recorder fault",
            "running": "running (another process is writing it)",
        }.get(self.status, "interrupted (killed: no result.json)")
        if self.status.startswith("failed: "):  # a disk fault: failed: disk full, ...
            status = f"stopped: {self.status.removeprefix('failed: ')}"
        lines = [
            f"run {self.run_dir}: {status}",
            f"recorded cases: {len(self.cases)} (GA evaluations: {n_ga}, "
            f"failed: {self.n_failed}, feasible: {self.n_feasible}); recorded: {self.recorded}",
        ]
        if gens:
            last_full = sum(1 for r in self.generations() if r["n_evaluated"] >= self.pop_size)
            lines.append(
                f"generations: {gens[0]}..{gens[-1]} ({last_full} complete, "
                f"population {self.pop_size}; mapping {self.generation_source})"
            )
        else:
            lines.append(f"generations: none recorded (mapping {self.generation_source})")
        best, feasible = self.best()
        if best is None:
            lines.append("no successful evaluation")
        else:
            kind = "best feasible" if feasible else "least infeasible"
            lines.append(
                f"{kind}: case {best.index}, {self.objective_name} = "
                f"{best.objective:.6g}, motors {best.motor_pair}, "
                f"violation {best.violation:.4g}"
            )
        return "\n".join(lines)


def _scalar(val: Any) -> float:
    arr = np.asarray(val, dtype=float).ravel()
    return float(arr[0]) if arr.size else math.nan


def _generation_bounds(result: dict[str, Any] | None) -> list[int] | None:
    """Cumulative evaluation counts per generation from ``result.json``'s history."""
    if not result or not result.get("history"):
        return None
    return [int(row["evaluations"]) for row in result["history"]]


def _load_case_of_run(run_dir: Path, allow_import: bool = False) -> Case:
    """The folder's own ``case.toml``, never a file named inside the folder.

    ``result.json`` and ``run.json`` record the path of the case file the run started
    from; a shared folder may name any file there, so it is never followed.
    """
    path = run_dir / CASE_FILE
    if not path.is_file():
        raise InputError(
            str(run_dir),
            CASE_FILE,
            str(path),
            "missing: the run folder holds no case.toml, so motor indices cannot be mapped "
            "to catalog ids",
        )
    return load_case(path, allow_import=allow_import)


def load_run(
    run_dir: str | Path, pop_size: int | None = None, allow_import: bool = False
) -> RunHistory:
    """Read a run folder (finished, interrupted or killed).

    Parameters
    ----------
    run_dir : str or Path
        Folder written by ``slv-mdao optimize`` / :func:`slv_mdao.optimization.run.optimize`.
    pop_size : int or None
        Population size of a run that left neither ``result.json`` nor ``run.json``, used
        to map its cases to generations. By default the run's own settings are used:
        ``result.json``'s history, else ``run.json``'s ``pop_size`` (written when the run
        started), else the ``[optimizer] pop_size`` of the folder's ``case.toml``. Ignored
        when ``result.json`` has a history.
    allow_import : bool
        Accept a ``module:Class`` objective in the folder's ``case.toml``
        (:func:`slv_mdao.case.load_case`).

    Returns
    -------
    RunHistory
        The recorded cases, with motor catalog ids and generation numbers.

    Raises
    ------
    InputError
        If ``run_dir`` is not a folder, holds no ``cases.sqlite``, the recorder is of
        another format (refused unread: :func:`~slv_mdao.storage.folder.check_recorder`),
        cannot be read or holds no driver case (a run of another record mode than ``all``
        may record none), or ``case.toml`` is missing or invalid.

    Notes
    -----
    Only the folder's own files are read (``cases.sqlite``, ``result.json``, ``run.json``,
    ``case.toml``); a path written inside them is never followed.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InputError(str(run_dir), "run_dir", str(run_dir), "not a folder")
    rec = run_dir / RECORDER_FILE
    if not rec.is_file():
        why = (
            "not a regular file: not a recorder"
            if os.path.lexists(rec)
            else "missing: not a run folder of slv-mdao optimize"
        )
        raise InputError(str(run_dir), RECORDER_FILE, str(rec), why)
    result = read_folder_json(run_dir / RESULT_FILE, optional=True)
    settings = read_settings(run_dir)
    case = _load_case_of_run(run_dir, allow_import)
    if result is not None and result["best"] is not None:
        check_design(result["best"]["design"], case, str(run_dir / RESULT_FILE), "best.design")
    check_recorder(rec)  # before any reader opens it
    try:
        raw = read_driver_cases(rec)
    except Exception as exc:  # sqlite3.DatabaseError, OpenMDAO format errors
        raise InputError(
            str(rec), RECORDER_FILE, str(rec), f"cannot be read as an OpenMDAO recorder: {exc}"
        ) from exc
    replayed = run_dir / REPLAY_SOURCE_FILE  # a resume stopped during its replay
    if replayed.is_file():
        try:
            check_recorder(replayed)
            older = read_driver_cases(replayed)
        except Exception:  # noqa: BLE001 - the recorder's own cases are then all there is
            older = []
        if len(older) > len(raw):
            raw = older
    record_mode = str((settings or {}).get("record", "all"))
    if not raw and record_mode == "all":
        raise InputError(str(rec), RECORDER_FILE, str(rec), "holds no driver case")

    status = _status(result, settings)
    bounds = _generation_bounds(result)
    pop, source = _generation_mapping(bounds, pop_size, result, case, settings)
    first = raw[0]["outputs"] if raw else None
    obj_name = (result or {}).get("objective") or (settings or {}).get("objective")
    if obj_name is None and first is not None:
        obj_name = next((n for n in OBJECTIVE_OUTPUTS if n in first), None)
    if obj_name is None or (first is not None and obj_name not in first):
        raise InputError(str(rec), "objective", obj_name, "no objective output recorded")
    decoder = _CaseDecoder(case, obj_name, bounds, pop, finished=status == "finished")
    cases = [decoder(i, c) for i, c in enumerate(raw)]
    return RunHistory(
        run_dir=run_dir,
        case=case,
        result=result,
        objective_name=obj_name,
        cases=cases,
        generation_source=source,
        inferred_pop_size=pop,
        settings=settings,
        status=status,
        record_mode=record_mode,
    )


def _status(result: dict[str, Any] | None, settings: dict[str, Any] | None) -> str:
    """``finished``, ``interrupted``, ``recorder-fault``, ``killed`` or ``running``.

    A run whose process is alive (``run.json`` says running and the lock is held) is
    running, also a resumed run whose ``result.json`` is still the stopped run's.
    """
    if settings is not None and settings.get("status") == "running":  # its process is alive
        return "running"
    if result is not None:
        return str(result.get("status", "finished"))
    return "killed"


def _generation_mapping(
    bounds: list[int] | None,
    pop_size: int | None,
    result: dict[str, Any] | None,
    case: Case,
    settings: dict[str, Any] | None = None,
) -> tuple[int, str]:
    """Population size used to map cases to generations, and where it came from."""
    if pop_size is not None:
        if pop_size < 1:
            raise InputError("load_run", "pop_size", pop_size, "must be >= 1")
    if bounds is not None:
        pop = int((result or {}).get("pop_size") or (settings or {}).get("pop_size") or 0)
        return pop, "result.json history"
    if pop_size is not None:
        return int(pop_size), f"inferred from the given pop_size {pop_size}"
    if result is not None and result.get("pop_size"):
        return int(result["pop_size"]), "inferred from result.json pop_size"
    if settings is not None and settings.get("pop_size"):
        pop = int(settings["pop_size"])
        return pop, f"inferred from run.json pop_size {pop} (the run's settings)"
    pop = int(case.optimizer.pop_size)
    return pop, f"inferred from [optimizer] pop_size {pop} of case.toml"


def _first(val: Any) -> float:
    """The first entry of a recorded value (a JSON list or a scalar) as a float."""
    if type(val) is list and val and type(val[0]) is float:  # the recorder's [x]: no checks
        return val[0]
    if isinstance(val, list):
        if not val:
            return math.nan
        val = val[0]
        if isinstance(val, list):
            return _scalar(val)
    try:
        return float(val)
    except (TypeError, ValueError):
        return _scalar(val)


class _CaseDecoder:
    """Turns recorded driver case number ``i`` into an :class:`EvaluatedCase`."""

    def __init__(
        self, case: Case, obj_name: str, bounds: list[int] | None, pop: int, finished: bool
    ) -> None:
        self.obj_name = obj_name
        self.bounds = bounds
        self.pop = max(1, pop)
        self.finished = finished
        self.ids = {s: [m.id for m in case.candidates[s]] for s in MOTOR_SLOTS}
        self.vars = [n for n in CONTINUOUS_VARIABLES if n in case.variables]
        self.cons = list(case.constraint_names)
        self.n_ga_total = bounds[-1] if bounds else None

    def generation(self, i: int) -> tuple[int | None, str]:
        bounds, n_ga = self.bounds, self.n_ga_total
        if i == 0:
            return 0, "initial"
        if bounds is not None and n_ga is not None and i > n_ga:
            if self.finished:
                return None, "reevaluation"
            return len(bounds) + 1, "ga"  # the generation the run stopped in
        if bounds is not None:
            return bisect.bisect_left(bounds, i) + 1, "ga"
        return (i - 1) // self.pop + 1, "ga"

    def __call__(self, i: int, c: dict[str, Any]) -> EvaluatedCase:
        out = c["outputs"]
        design: dict[str, Any] = {}
        for slot in MOTOR_SLOTS:
            ids = self.ids[slot]
            idx = int(round(_first(out[motor_index_name(slot)])))
            design[slot] = ids[idx] if 0 <= idx < len(ids) else idx
        for name in self.vars:
            design[name] = _first(out[name])
        i = int(c.get("iteration", i))  # the evaluation's number (some only: --record)
        gen, role = self.generation(i)
        return EvaluatedCase(
            index=i,
            generation=gen,
            role=role,
            success=c["success"],
            msg=c["msg"],
            design=design,
            objective=_first(out[self.obj_name]),
            constraints={k: _first(out[k]) for k in self.cons},
        )


def model_at(case: Case, design: dict[str, Any]):
    """Build the case's problem at ``design`` and run the model once.

    Parameters
    ----------
    case : Case
        The run's case.
    design : dict
        Motor catalog ids and continuous variables (as in :attr:`EvaluatedCase.design`).

    Returns
    -------
    om.Problem
        The problem after ``run_model`` (use :func:`slv_mdao.model.results.results_of` and
        :func:`slv_mdao.model.results.timeseries_of` on it).
    """
    from slv_mdao.model.problem import build_problem

    overrides = {}
    for k, v in design.items():
        if k in MOTOR_SLOTS:
            overrides[k] = str(int(v))
        else:  # recorded values may sit a rounding error outside the bounds
            var = case.variables[k]
            overrides[k] = repr(min(max(float(v), var.lower), var.upper))
    prob = build_problem(case.with_overrides(overrides))
    prob.run_model()
    return prob
