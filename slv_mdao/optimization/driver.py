"""``RobustPymooDriver``: OpenMDAO's pymooDriver where a failed evaluation is just infeasible.

Stock ``om.pymooDriver`` (3.44-3.45) catches an exception raised in one evaluation, sets
that case's F/G/H to NaN, stores the exception and re-raises it after the whole run, so a
single bad design point loses the optimization's result. Here the failure is handled at
the driver's model-run level, the one place every evaluation passes through
(``Driver._run_solve_nonlinear``, called inside the driver's recording context):

- an ``om.AnalysisError`` (or any other ``Exception``, counted separately and reported) or
  a non-finite objective/constraint marks the evaluation *failed*;
- the objective and constraint values that pymoo then reads are finite penalties (every
  ``G`` row at ``failure_violation``, ``F`` at ``failure_objective``), so the point ranks
  below every evaluated design in pymoo's feasibility-first survival and the run goes on;
- the case is still recorded, with ``success = 0`` and the error in ``msg``, so
  ``om.CaseReader`` lists every evaluated case and tells the failed ones apart.

It also keeps the *incumbent*: the best design evaluated during the search by the one
feasibility rule (:func:`slv_mdao.feasibility.better`: feasible first, then the
objective; else the smallest violation). The driver's initial evaluation (the case's
initial design, before pymoo starts) is never counted, so ``result.json``, the summary and
the report (which applies the same rule to the recorded cases) name the same design.
"""

from __future__ import annotations

import copy
import traceback

import numpy as np
import openmdao.api as om

from slv_mdao.adapter import (
    FlatAutoscaler,
    GuardedDriverBase,
    clear_solver_print_stack,
    problem_of,
    recorders_of,
)
from slv_mdao.feasibility import better
from slv_mdao.optimization.runfolder import RecorderFault, ResumeMismatch, StopOnSignal

#: ``msg`` of an evaluation whose objective or a constraint is not finite.
NON_FINITE_MSG = "non-finite objective or constraint"


class RobustPymooDriver(GuardedDriverBase):
    """``om.pymooDriver`` that turns a failed evaluation into an infeasible point.

    Options (beyond pymooDriver's)
    -------------------------------
    failure_violation : float
        Scaled constraint value reported for every constraint of a failed evaluation.
    failure_objective : float
        Scaled objective value reported for a failed evaluation.
    catch : {'all', 'analysis_error'}
        Which exceptions are turned into infeasible points; with ``'analysis_error'`` any
        other exception propagates (useful when debugging a model).

    Attributes
    ----------
    failure_counts : dict
        ``{'analysis_error': n, 'other_exception': n, 'non_finite': n}`` for the last run.
    incumbent : dict or None
        Best evaluation of the last run by the one feasibility rule: ``iteration``,
        ``objective`` (driver-scaled), ``constraints`` (g by name), ``design`` (design
        variable values by promoted name, in model units: ``prob.set_val(name, value)``).
    """

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # the stock scaling, applied to whole vectors (the same values, 50 us less a case)
        self.autoscaler = FlatAutoscaler()
        self.failure_counts = {"analysis_error": 0, "other_exception": 0, "non_finite": 0}
        self._eval_meta = {"success": 1, "msg": ""}
        self._response_cache: dict = {}
        self.incumbent: dict | None = None
        self._incumbent_g: np.ndarray | None = None  # the incumbent's g, flat
        self._tracking = False
        self._con_meta: dict = {}
        #: set by ``optimize``: SIGINT/SIGTERM requests, honoured after each recorded case
        self.stop: StopOnSignal | None = None
        #: set by ``resume``: recorded cases served in order instead of evaluating the model
        self.replay: list[dict] | None = None
        self.replayed = 0
        self._serving = False
        self.on_replay_done = None

    def declare_extra_options(self, options) -> None:
        """The failure penalties and which exceptions are caught."""
        options.declare(
            "failure_violation",
            default=1.0e3,
            types=float,
            desc="scaled constraint value of a failed evaluation",
        )
        options.declare(
            "failure_objective",
            default=1.0e6,
            types=float,
            desc="scaled objective value of a failed evaluation",
        )
        options.declare(
            "catch",
            default="all",
            values=("all", "analysis_error"),
            desc="exceptions turned into infeasible points",
        )

    def driver_name(self) -> str:
        """``RobustPymooDriver_<algorithm>`` in recorded case names."""
        return "RobustPymooDriver_" + self.options["optimizer"]

    def run(self):
        """Run the optimization; failed evaluations count as infeasible, never abort."""
        self.failure_counts = {"analysis_error": 0, "other_exception": 0, "non_finite": 0}
        self.incumbent = None
        self._desvar_names = list(self.get_design_var_values())
        self._con_meta = problem_of(self).model.get_constraints()
        self._tracking = True
        try:
            return super().run()
        finally:  # values read after the run come from the model, never from a stale cache
            self._response_cache = {}
            self._tracking = False
            self.flush_recorders()

    def flush_recorders(self) -> None:
        """Commit the cases a batching recorder still holds (every way a run can end).

        Raises
        ------
        RecorderFault
            If a recorder cannot commit them.
        """
        for rec in recorders_of(self):
            flush = getattr(rec, "flush", None)
            if flush is None:
                continue
            try:
                flush()
            except Exception as exc:
                raise RecorderFault(
                    f"the recorder failed to commit the last cases: {type(exc).__name__}: {exc}"
                ) from exc

    def run_evaluation(self, run_model) -> None:
        """Run one model evaluation; a failure makes it infeasible, never stops the run."""
        if self.replay is not None and self.replayed < len(self.replay):
            return self._replay_evaluation()
        if self._serving and self.on_replay_done is not None:
            self.on_replay_done(self.replayed)
        self._serving = False
        self._eval_meta = {"success": 1, "msg": ""}
        self._response_cache = {}
        try:
            run_model()
        except om.AnalysisError:
            self.failure_counts["analysis_error"] += 1
            self._eval_meta = {"success": 0, "msg": traceback.format_exc(limit=4)}
            clear_solver_print_stack(problem_of(self).model)
            return
        except Exception:
            if self.options["catch"] != "all":
                raise
            self.failure_counts["other_exception"] += 1
            self._eval_meta = {"success": 0, "msg": traceback.format_exc(limit=6)}
            clear_solver_print_stack(problem_of(self).model)
            return
        # pymoo reads exactly these two dicts next: compute them once, check, and serve them
        objs = super().get_objective_values()
        cons = super().get_constraint_values()
        self._response_cache = {"obj": objs, "con": cons}
        vals = np.concatenate([np.ravel(v) for v in (*objs.values(), *cons.values())])
        if not np.isfinite(vals).all():
            self.failure_counts["non_finite"] += 1
            self._eval_meta = {"success": 0, "msg": NON_FINITE_MSG}
            return
        # iter_count is 0 during the initial evaluation only (pymooDriver.run)
        if self._tracking and self.iter_count > 0:
            self._track(objs, cons)

    def _replay_evaluation(self) -> None:
        """Serve the next recorded case: its responses, success flag and message.

        The design pymoo asks for must be the recorded one, bit for bit (same seed, same
        responses so far); otherwise the run cannot be resumed and
        :class:`~slv_mdao.optimization.runfolder.ResumeMismatch` stops it. The recorded
        values are set on the model's outputs, so the responses pymoo reads and the case
        the recorder writes again are the recorded ones.
        """
        k = self.replayed
        rec = self.replay[k]
        self.replayed += 1
        self._serving = True
        prob = problem_of(self)
        outputs = rec["outputs"]
        for name in self._desvar_names:
            asked = np.asarray(prob.get_val(name), dtype=float).ravel()
            recorded = np.asarray(outputs.get(name, []), dtype=float).ravel()
            if not np.array_equal(asked, recorded):
                raise ResumeMismatch(
                    f"recorded case {k} has {name} = {recorded.tolist()}, the replayed GA asks "
                    f"for {asked.tolist()}: the run cannot be reproduced (another version?)"
                )
        desvars = set(self._desvar_names)
        for name, val in outputs.items():
            if name not in desvars:
                prob.set_val(name, np.asarray(val, dtype=float))
        self._response_cache = {}
        self._eval_meta = {"success": int(rec["success"]), "msg": rec["msg"]}
        if not rec["success"]:
            if rec["msg"] == NON_FINITE_MSG:
                self.failure_counts["non_finite"] += 1
            elif "AnalysisError" in rec["msg"]:
                self.failure_counts["analysis_error"] += 1
            else:
                self.failure_counts["other_exception"] += 1
            return
        objs = super().get_objective_values()
        cons = super().get_constraint_values()
        self._response_cache = {"obj": objs, "con": cons}
        if self._tracking and self.iter_count > 0:
            self._track(objs, cons)

    def _track(self, objs: dict, cons: dict) -> None:
        """Keep the evaluation if it beats the incumbent (ties keep the earlier one)."""
        obj = float(np.sum([np.sum(v) for v in objs.values()]))
        g_arr = np.array([np.ravel(v)[0] for v in cons.values()], dtype=float)
        inc = self.incumbent
        if inc is None or better(obj, g_arr, inc["objective"], self._incumbent_g):
            g = dict(zip(cons, g_arr.tolist(), strict=True))
            self._incumbent_g = g_arr
            prob = problem_of(self)
            # model values in model units: set back with prob.set_val, they reproduce the
            # evaluation bit for bit (no unit or scaling round trip)
            design = {k: copy.deepcopy(prob.get_val(k)) for k in self._desvar_names}
            self.incumbent = {
                "iteration": int(self.iter_count),
                "objective": obj,
                "constraints": g,
                "design": design,
            }

    def record_iteration(self) -> None:
        """Record the current case; stop at once if the recorder fails or a stop was asked.

        A recorder exception (full disk, I/O error, a locked database) raises
        :class:`~slv_mdao.optimization.runfolder.RecorderFault`, which pymooDriver does not
        swallow: the run stops with every case recorded so far kept. After a recorded case,
        a pending SIGINT/SIGTERM raises
        :class:`~slv_mdao.optimization.runfolder.RunInterrupted`.
        """
        try:
            super().record_iteration()
        except Exception as exc:
            raise RecorderFault(
                f"the recorder failed at evaluation {self.iter_count}: {type(exc).__name__}: {exc}"
            ) from exc
        if self.stop is not None and not self._serving:  # a replay is never cut short
            self.stop.check()

    @property
    def last_evaluation_failed(self) -> bool:
        """True when the latest model evaluation failed."""
        return not self._eval_meta["success"]

    def get_objective_values(self, driver_scaling=True):
        """Objective values; the failure penalty after a failed evaluation."""
        cached = self._response_cache.get("obj") if driver_scaling else None
        vals = (
            cached
            if cached is not None
            else super().get_objective_values(driver_scaling=driver_scaling)
        )
        if self.last_evaluation_failed:
            return {
                k: np.full_like(np.asarray(v, dtype=float), self.options["failure_objective"])
                for k, v in vals.items()
            }
        return vals

    def get_constraint_values(self, ctype="all", lintype="all", driver_scaling=True, viol=False):
        """Constraint values; after a failed evaluation, beyond every bound by the penalty."""
        default = ctype == "all" and lintype == "all" and driver_scaling and not viol
        cached = self._response_cache.get("con") if default else None
        vals = (
            cached
            if cached is not None
            else super().get_constraint_values(
                ctype=ctype, lintype=lintype, driver_scaling=driver_scaling, viol=viol
            )
        )
        if not self.last_evaluation_failed:
            return vals
        out = {}
        pen = self.options["failure_violation"]
        for name, v in vals.items():
            meta = self._con_meta[name]
            v = np.asarray(v, dtype=float)
            upper = meta["upper"] if meta["upper"] is not None else np.inf
            lower = meta["lower"] if meta["lower"] is not None else -np.inf
            if meta["equals"] is not None:
                out[name] = np.asarray(meta["equals"]) + pen + np.zeros_like(v)
            elif np.all(np.isfinite(upper)):
                out[name] = np.asarray(upper) + pen + np.zeros_like(v)
            else:
                out[name] = np.asarray(lower) - pen + np.zeros_like(v)
        return out

    def evaluation_metadata(self) -> dict:
        """``success`` (0 for a failed evaluation) and ``msg`` (its traceback)."""
        return dict(self._eval_meta)
