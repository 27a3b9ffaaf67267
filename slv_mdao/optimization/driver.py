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

Under MPI (``mpiexec -n N slv-mdao optimize``) pymooDriver spreads each population over
the ranks and all-gathers the results, so every rank runs the same GA; each rank records
the cases it evaluated (``cases.sqlite_<rank>``). The driver numbers every evaluation
*globally*, as a serial run would (the initial point 0, then each batch of the
population in order; the number is the case's iteration in its recorded name), through
:class:`PopulationEvaluator`, which sees each batch as pymooDriver's runner splits it.
So the per-rank files merge into the serial run's ``cases.sqlite``
(:func:`slv_mdao.storage.recording.merge_rank_recordings`), a resumed run serves recorded case ``k``
to the rank that evaluates it, and at the end the ranks pool their incumbents and failure
counts: the result equals the serial one. A stop (a signal, a recorder fault, a resume
mismatch) is agreed on by all ranks after each batch and raised on all of them at once,
so that no rank waits in the runner's all-gather for one that stopped.
"""

from __future__ import annotations

import copy
import traceback

import numpy as np
import openmdao.api as om
from openmdao.core.driver import RecordingDebugging

from slv_mdao.adapter import (
    BatchEvaluatorBase,
    GuardedDriverBase,
    clear_solver_print_stack,
    population_comm,
    problem_of,
    pymoo_variable_name,
    recorders_of,
)
from slv_mdao.feasibility import better, ranking_key, ranking_keys
from slv_mdao.model.batch import BatchEvaluator
from slv_mdao.optimization.signals import StopOnSignal
from slv_mdao.storage.folder import (
    RecorderFault,
    ResumeMismatch,
    RunInterrupted,
    RunStopped,
)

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
    evaluation_feasible, evaluation_improved : bool
        Of the evaluation being recorded: feasible by the one rule; it became the
        incumbent (what ``--record feasible|improving`` records).
    """

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.failure_counts = {"analysis_error": 0, "other_exception": 0, "non_finite": 0}
        self._eval_meta = {"success": 1, "msg": ""}
        self._response_cache: dict = {}
        self.incumbent: dict | None = None
        self._incumbent_key: tuple | None = None  # the incumbent's ranking_key
        self._eval_key: tuple | None = None  # the current evaluation's, None if it failed
        self._improved = False  # the current evaluation became the incumbent
        self._tracking = False
        self._con_meta: dict = {}
        #: set by ``optimize``: SIGINT/SIGTERM requests, honoured after each recorded case
        self.stop: StopOnSignal | None = None
        #: set by ``resume``: recorded cases served in order instead of evaluating the model
        self.replay: list[dict] | None = None
        self.replayed = 0
        self._serving = False
        self.on_replay_done = None
        # global numbering of the evaluations (see the module docstring)
        self._comm = None  # pymooDriver's population communicator under MPI, else None
        self._groups, self._color = 1, 0
        self._next = 0  # global number of the next evaluation outside a batch
        self._batch: list[int] | None = None  # [first number, size, evaluated here]
        self._failed: dict[int, str] = {}  # global number -> failure kind
        self._pending: RunStopped | None = None  # a stop to agree on after the batch
        #: set by ``build_problem``: ``batch_factory(n)`` builds the same problem with a
        #: population model of ``n`` designs (None: every design is its own run_model)
        self.batch_factory = None
        #: ``'population'`` (a population model when the model takes one, the default),
        #: ``'by_design'`` (the evaluator's own single-design problem, design by design:
        #: the same answers, for tests) or ``'off'`` (pymooDriver's own runs)
        self.batch_mode = "population"
        self.batch: BatchEvaluator | None = None
        self._dv_meta: dict = {}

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
        self._incumbent_key = None
        self._tracking = True
        self._comm = population_comm(self)
        ppm = self.options["procs_per_model"]
        if self._comm is not None:
            self._groups = self._comm.size // ppm
            self._color = self._comm.rank % self._groups
        self._next, self._batch, self._failed, self._pending = 0, None, {}, None
        self._start_batches()
        added = "evaluator" not in self.run_settings
        if added:
            self.run_settings["evaluator"] = PopulationEvaluator(self)
        agreed = False
        try:
            out = self.search()
            agreed = True
            return out
        except RunStopped:
            agreed = self._comm is None or self._batch is None  # raised on every rank
            raise
        finally:  # values read after the run come from the model, never from a stale cache
            self._response_cache = {}
            self._tracking = False
            if added:
                del self.run_settings["evaluator"]
            try:
                self.flush_recorders()
            finally:  # every rank reaches the pooling, whatever its recorder did
                if agreed and self._comm is not None:
                    self._pool_ranks()

    def search(self) -> bool:
        """The search over the driver's evaluations: pymooDriver's (the pymoo algorithm).

        A subclass runs another search through the same evaluations (recorded, numbered,
        under the failure policy, the incumbent kept): see
        :class:`~slv_mdao.optimization.local_driver.LockstepSLSQPDriver`. Returns the
        failure flag, as ``Driver.run`` does.
        """
        return super().run()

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

    # -- global numbering of the evaluations ------------------------------------------------
    def begin_batch(self, n: int) -> None:
        """A batch of ``n`` evaluations starts (called by :class:`PopulationEvaluator`)."""
        self._batch = [self._next, n, 0]
        if self._comm is not None:  # the recorded name of this rank's first one
            self.iter_count = self._next + self._color

    def end_batch(self) -> None:
        """The batch is evaluated (on every rank): agree on a stop, number on."""
        first, n, done = self._batch
        self._batch = None
        self._next = first + n
        if self._comm is None:
            return
        expected = len(range(self._color, n, self._groups))
        if done != expected:
            raise RuntimeError(
                f"rank {self._comm.rank} evaluated {done} of a batch of {n}, expected "
                f"{expected}: pymooDriver's MPI runner no longer splits batches round-robin"
            )
        self.iter_count = self._next
        self._agree_on_stop()

    def _agree_on_stop(self) -> None:
        """Raise the first rank's pending stop, or a requested signal, on every rank."""
        requested = self.stop.requested if self.stop is not None else None
        stops = self._comm.allgather((self._pending, requested))
        self._pending = None
        for pending, _ in stops:
            if pending is not None:
                raise pending
        for _, name in stops:
            if name is not None:
                raise RunInterrupted(name)

    def _evaluation_number(self) -> int:
        """The global number of the evaluation that starts now."""
        if self._batch is None:  # the initial point or the final one: every rank runs it
            k = self._next
            self._next += 1
            return k
        first, _, done = self._batch
        self._batch[2] += 1
        return first + self._color + done * self._groups

    # -- a generation evaluated at once ------------------------------------------------------
    def _start_batches(self) -> None:
        """The batch evaluator and the response layout of this run (no factory: none)."""
        self.batch = None
        if self.batch_factory is None or self.batch_mode == "off":
            return
        prob = problem_of(self)
        model = prob.model
        self._dv_meta = model.get_design_vars()
        size = int(self.alg_settings.get("pop_size", 100))
        if self._comm is not None:  # this rank's share of a generation
            size = -(-size // self._groups)
        if self.batch_mode == "by_design":
            size = 1
        self.batch = BatchEvaluator(prob, self.batch_factory, size)
        slices = {
            name: slice(start, stop)
            for name, start, stop in model.get_nonlinear_vectors()[1].ranges()
        }
        self._dv_slices = slices
        self._layout = _ResponseLayout(model, slices)

    def _model_designs(self, xs: list) -> list[dict]:
        """The pymoo designs (driver-scaled ``name__i`` entries) in model units, by name.

        ``x_model = x_optimizer / scaler - adder``, OpenMDAO's unscaling, one numpy
        operation per variable over all the designs; discrete variables as pymoo's integers.
        """
        out: list[dict] = [{} for _ in xs]
        for name, meta in self._dv_meta.items():
            if meta["size"] == 0:  # a discrete variable: pymoo's integer as it is
                key = pymoo_variable_name(name, 0)
                for design, x in zip(out, xs, strict=True):
                    design[name] = int(x[key])
                continue
            keys = [pymoo_variable_name(name, i) for i in range(meta["size"])]
            vals = np.array([[x[k] for k in keys] for x in xs], dtype=float)
            scaler, adder = meta.get("total_scaler"), meta.get("total_adder")
            if scaler is not None:
                vals = vals / scaler
            if adder is not None:
                vals = vals - adder
            for design, row in zip(out, vals, strict=True):
                design[name] = row
        return out

    def evaluate_generation(self, xs: list) -> dict[str, np.ndarray]:
        """Pymoo's ``F``, ``G``, ``H`` of a batch of designs, evaluated together.

        This rank's share of the batch (all of it on one process) goes to the
        :class:`~slv_mdao.model.batch.BatchEvaluator` at once (a recorded case of a resumed
        run is served instead). Then, design by design in the batch's order, the design's
        outputs are written into the model, the failure policy applied, the incumbent kept
        and the case recorded, under its global number, as one evaluation of pymooDriver
        would. Under MPI the ranks all-gather their rows, so that every rank's pymoo sees
        the whole batch.
        """
        first, n, _ = self._batch
        replayed = len(self.replay) if self.replay is not None else 0
        mine = list(range(self._color, n, self._groups))
        designs = dict(zip(mine, self._model_designs([xs[i] for i in mine]), strict=True))
        fresh = [i for i in mine if first + i >= replayed]
        outcomes = dict(zip(fresh, self.batch.evaluate([designs[i] for i in fresh]), strict=True))
        lay = self._layout
        scores = lay.score_outcomes(outcomes)
        rows = []
        for i in mine:
            k = self._evaluation_number()
            if self._comm is not None:
                self.iter_count = k
            with RecordingDebugging(self.driver_name(), self.iter_count, self):
                self.iter_count += 1
                rows.append((i, self._evaluate_row(k, designs[i], outcomes.get(i), scores.get(i))))
        if self._comm is not None:
            rows = [r for part in self._comm.allgather(rows) for r in part]
        out = {
            "F": np.empty((n, lay.n_f)),
            "G": np.empty((n, lay.n_g)),
            "H": np.empty((n, lay.n_h)),
        }
        for i, (f, g, h) in rows:
            out["F"][i], out["G"][i], out["H"][i] = f, g, h
        return out

    def _write_design(self, design: dict, row: np.ndarray | None) -> None:
        """The model holds the design: its evaluated outputs, or only its variables."""
        prob = problem_of(self)
        out = prob.model.get_nonlinear_vectors()[1].asarray()
        if row is not None:
            out[:] = row
        for name, meta in self._dv_meta.items():
            if meta["size"] == 0:
                prob.set_val(name, design[name])
            elif row is None:
                out[self._dv_slices[meta["source"]]] = design[name]

    def _evaluate_row(self, k: int, design: dict, outcome, score=None) -> tuple:
        """Evaluation ``k`` from its batch outcome (or the replay): pymoo's F, G, H.

        ``score``: the row's :meth:`_ResponseLayout.score`, when the batch was scored.
        """
        self._eval_key, self._improved = None, False
        self._response_cache = {}
        if outcome is None:  # a recorded case of the resumed run
            self._write_design(design, None)
            self._evaluate(k, None)  # evaluate_generation numbers the next case itself
            return self._layout.from_driver(self)
        row, exc = outcome
        self._write_design(design, row)
        if self._serving and self.on_replay_done is not None:
            self.on_replay_done(self.replayed)
        self._serving = False
        self._eval_meta = {"success": 1, "msg": ""}
        if exc is not None:
            kind = "analysis_error" if isinstance(exc, om.AnalysisError) else "other_exception"
            if kind == "other_exception" and self.options["catch"] != "all":
                raise exc
            self._failure(k, kind)
            limit = 4 if kind == "analysis_error" else 6
            text = "".join(traceback.format_exception(exc, limit=limit))
            self._eval_meta = {"success": 0, "msg": text}
            return self._layout.failed(self)
        lay = self._layout
        if score is None:  # a response with indices or units: the driver's own reading
            objs = super().get_objective_values()
            cons = super().get_constraint_values()
            vals = np.concatenate([np.ravel(v) for v in (*objs.values(), *cons.values())])
        if not (np.isfinite(vals).all() if score is None else score[0]):
            self._failure(k, "non_finite")
            self._eval_meta = {"success": 0, "msg": NON_FINITE_MSG}
            return lay.failed(self)
        if score is None:
            self._track(objs, cons, vals)
            return lay.from_driver(self)
        _, key, obj, g, big_f, big_g, big_h = score  # a plain layout: the batch scored it
        if self._counts(key):
            self._keep_incumbent(key, obj, dict(zip(lay.con_names, g.tolist(), strict=True)))
        return big_f, big_g, big_h

    def _failure(self, k: int, kind: str) -> None:
        self.failure_counts[kind] += 1
        self._failed[k] = kind

    def _pool_ranks(self) -> None:
        """After the run, every rank: the incumbent and failure counts of all ranks."""
        gathered = self._comm.allgather((self.incumbent, self._failed, self._pending))
        for _, _, pending in gathered:
            if pending is not None:
                self._pending = None
                raise pending
        incs = sorted(
            (inc for inc, _, _ in gathered if inc is not None), key=lambda i: i["iteration"]
        )
        best = None
        for inc in incs:  # in evaluation order, as a serial run meets them
            if best is None or better(
                inc["objective"], inc["constraints"], best["objective"], best["constraints"]
            ):
                best = inc
        self.incumbent = best
        failed = {k: v for _, f, _ in gathered for k, v in f.items()}
        self._failed = failed
        self.failure_counts = {
            kind: sum(1 for v in failed.values() if v == kind) for kind in self.failure_counts
        }

    def run_evaluation(self, run_model) -> None:
        """Run one model evaluation; a failure makes it infeasible, never stops the run."""
        k = self._evaluation_number()
        self._eval_key, self._improved = None, False
        try:
            self._evaluate(k, run_model)
        finally:
            if self._comm is not None and self._batch is not None:
                self.iter_count = k + self._groups  # the recorded name of the next one here

    def _evaluate(self, k: int, run_model) -> None:
        """Evaluation number ``k``: served from the replay, or the model run."""
        if self.replay is not None and k < len(self.replay):
            if self._comm is None:
                return self._replay_evaluation(k)
            try:
                return self._replay_evaluation(k)
            except ResumeMismatch as exc:  # stop on every rank after the batch
                self._pending = self._pending or exc
                self._eval_meta = {"success": 0, "msg": str(exc)}
                return
        if self._serving and self.on_replay_done is not None:
            self.on_replay_done(self.replayed)
        self._serving = False
        self._eval_meta = {"success": 1, "msg": ""}
        self._response_cache = {}
        try:
            run_model()
        except om.AnalysisError:
            self._failure(k, "analysis_error")
            self._eval_meta = {"success": 0, "msg": traceback.format_exc(limit=4)}
            clear_solver_print_stack(problem_of(self).model)
            return
        except Exception:
            if self.options["catch"] != "all":
                raise
            self._failure(k, "other_exception")
            self._eval_meta = {"success": 0, "msg": traceback.format_exc(limit=6)}
            clear_solver_print_stack(problem_of(self).model)
            return
        # pymoo reads the responses next: read them once, check, and serve them
        objs = super().get_objective_values()
        cons = super().get_constraint_values()
        self._response_cache = {"obj": objs, "con": cons}
        vals = np.concatenate([np.ravel(v) for v in (*objs.values(), *cons.values())])
        if not np.isfinite(vals).all():
            self._failure(k, "non_finite")
            self._eval_meta = {"success": 0, "msg": NON_FINITE_MSG}
            return
        self._track(objs, cons, vals)

    def _replay_evaluation(self, k: int) -> None:
        """Serve recorded case ``k``: its responses, success flag and message.

        The design pymoo asks for must be the recorded one, bit for bit (same seed, same
        responses so far); otherwise the run cannot be resumed and
        :class:`~slv_mdao.storage.folder.ResumeMismatch` stops it. The recorded
        values are set on the model's outputs, so the responses pymoo reads and the case
        the recorder writes again are the recorded ones.
        """
        rec = self.replay[k]
        self.replayed = max(self.replayed, k + 1)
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
                self._failure(k, "non_finite")
            elif "AnalysisError" in rec["msg"]:
                self._failure(k, "analysis_error")
            else:
                self._failure(k, "other_exception")
            return
        objs = super().get_objective_values()
        cons = super().get_constraint_values()
        self._response_cache = {"obj": objs, "con": cons}
        self._track(objs, cons)

    def _counts(self, key: tuple) -> bool:
        """Whether the evaluation of ``key`` becomes the incumbent (it is then recorded so).

        The driver's initial evaluation is never counted: ``iter_count`` is 0 during it
        only (pymooDriver.run).
        """
        self._eval_key = key
        return (
            self._tracking
            and self.iter_count > 0
            and (self.incumbent is None or key < self._incumbent_key)
        )

    @property
    def evaluation_feasible(self) -> bool:
        """The current evaluation succeeded and is feasible by the one rule.

        :func:`~slv_mdao.feasibility.ranking_key` is ``(0, 0, objective)`` exactly when
        :func:`~slv_mdao.feasibility.is_feasible` holds; a failed evaluation has no key.
        """
        return self._eval_key is not None and self._eval_key[0] == 0

    @property
    def evaluation_improved(self) -> bool:
        """The current evaluation became the incumbent (it beat the best design so far)."""
        return self._improved

    def _keep_incumbent(self, key: tuple, obj: float, g: dict) -> None:
        self._incumbent_key = key
        self._improved = True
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

    def _track(self, objs: dict, cons: dict, vals: np.ndarray | None = None) -> None:
        """Keep the evaluation if it beats the incumbent (ties keep the earlier one).

        ``vals`` is the flat array of the objective then the constraints, when the caller
        has it: with one objective entry and scalar constraints it holds the same numbers.
        """
        if vals is not None and len(objs) == 1 and vals.size == 1 + len(cons):
            obj, g_arr = float(vals[0]), vals[1:]
        else:
            obj = float(np.sum([np.sum(v) for v in objs.values()]))
            g_arr = np.array([np.ravel(v)[0] for v in cons.values()], dtype=float)
        key = ranking_key(obj, g_arr)
        if self._counts(key):
            self._keep_incumbent(key, obj, dict(zip(cons, g_arr.tolist(), strict=True)))

    def record_iteration(self) -> None:
        """Record the current case; stop at once if the recorder fails or a stop was asked.

        A recorder exception (full disk, I/O error, a locked database) raises
        :class:`~slv_mdao.storage.folder.RecorderFault`, which pymooDriver does not
        swallow: the run stops with every case recorded so far kept. After a recorded case,
        a pending SIGINT/SIGTERM raises
        :class:`~slv_mdao.storage.folder.RunInterrupted`. Under MPI both stops wait
        for the end of the batch, where every rank raises them together.
        """
        if self._comm is not None and self._pending is not None:
            return  # this rank stops after the batch: nothing more to record
        try:
            super().record_iteration()
        except Exception as exc:
            fault = RecorderFault(
                f"the recorder failed at evaluation {self.iter_count}: {type(exc).__name__}: {exc}"
            )
            if self._comm is None:
                raise fault from exc
            self._pending = fault
            return
        if self.stop is not None and not self._serving and self._comm is None:
            self.stop.check()  # a replay is never cut short; under MPI: after the batch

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


def _scaled(value, scaler, adder):
    """A response or bound in driver units, as OpenMDAO scales it: ``(x + adder) * scaler``.

    An adder of zero and a scaler of one are skipped (identities), so that an unscaled
    response is the model's value bit for bit.
    """
    value = np.asarray(value, dtype=float)
    if adder is not None and np.any(np.asarray(adder) != 0.0):
        value = value + adder
    if scaler is not None and np.any(np.asarray(scaler) != 1.0):
        value = value * scaler
    return value


class _ResponseLayout:
    """Where each objective and constraint sits in the model's output vector; pymoo's rows.

    Built once per run from the model's public ``get_objectives``/``get_constraints``
    metadata and the output vector's ``ranges()``. pymoo's ``F`` lists the objectives in
    order; ``G`` each constraint's upper bound (``value - upper``), then its lower bound
    (``lower - value``), in the constraints' order, as pymooDriver builds them; ``H`` the
    equality constraints (``equals - value``). ``plain`` is False when a response has
    ``indices``, ``units`` or is distributed: those are read by the driver's own methods.
    """

    def __init__(self, model: om.Group, slices: dict[str, slice]) -> None:
        objs, cons = model.get_objectives(), model.get_constraints()
        self.con_names = tuple(cons)
        self.con_meta = cons
        self.plain = True
        index, scalers, adders = [], [], []
        sizes = []
        for meta in (*objs.values(), *cons.values()):
            if meta.get("indices") is not None or meta.get("units") is not None:
                self.plain = False
            if meta.get("distributed"):
                self.plain = False
            sl = slices.get(meta["source"])
            if sl is None:  # a response that is not an output of this process
                self.plain = False
                sl = slice(0, 0)
            n = sl.stop - sl.start if meta.get("indices") is None else int(meta["size"])
            sizes.append(n)
            index.append(np.arange(sl.start, sl.stop))
            scalers.append(np.broadcast_to(meta.get("total_scaler") or 1.0, (sl.stop - sl.start,)))
            adders.append(np.broadcast_to(meta.get("total_adder") or 0.0, (sl.stop - sl.start,)))
        self.index = np.concatenate(index) if index else np.zeros(0, dtype=int)
        self.scaler = np.concatenate(scalers) if scalers else np.zeros(0)
        self.adder = np.concatenate(adders) if adders else np.zeros(0)
        self.n_f = int(sum(sizes[: len(objs)]))
        self.con_sizes = sizes[len(objs) :]
        g_rows, h_rows = [], []  # (position in the flat values, bound, upper?, name)
        pos = self.n_f
        for meta, size in zip(cons.values(), self.con_sizes, strict=True):
            sc, ad = meta.get("total_scaler"), meta.get("total_adder")
            positions = np.arange(pos, pos + size)
            if meta["equals"] is not None:
                h_rows.append((positions, _scaled(meta["equals"], sc, ad), meta["equals"]))
            else:
                up, lo = meta["upper"], meta["lower"]
                if up is not None and not np.all(np.isposinf(np.atleast_1d(up))):
                    g_rows.append((positions, _scaled(up, sc, ad), True, up))
                if lo is not None and not np.all(np.isneginf(np.atleast_1d(lo))):
                    g_rows.append((positions, _scaled(lo, sc, ad), False, lo))
            pos += size
        self.g_rows, self.h_rows = g_rows, h_rows
        self.n_g = int(sum(len(r[0]) for r in g_rows))
        self.n_h = int(sum(len(r[0]) for r in h_rows))

    def values(self, rows: np.ndarray) -> np.ndarray:
        """The objectives then the constraints of output-vector rows (last axis), scaled."""
        return _scaled(rows[..., self.index], self.scaler, self.adder)

    def score_outcomes(self, outcomes: dict) -> dict:
        """:meth:`score` of a batch's evaluated rows (``i -> (row, exc)``): ``i -> score``.

        Empty for a layout that is not plain (the driver reads those responses itself).
        """
        done = [i for i, (row, exc) in outcomes.items() if exc is None] if self.plain else []
        if not done:
            return {}
        scored = self.score(np.stack([outcomes[i][0] for i in done]))
        return dict(zip(done, scored, strict=True))

    def score(self, rows: np.ndarray) -> list[tuple]:
        """Per output-vector row (``rows`` (m, n)): ``(finite, key, obj, g, F, G, H)``.

        :meth:`values`, :meth:`objective_and_g`, :meth:`pymoo` and
        :func:`~slv_mdao.feasibility.ranking_keys` of the whole batch at once; ``key`` is
        None for a row with a non-finite value (the caller's failure).
        """
        vals = self.values(rows)
        finite = np.isfinite(vals).all(axis=-1)
        obj, g = self.objective_and_g(vals)
        keys = ranking_keys(obj, g)
        big_f, big_g, big_h = self.pymoo(vals)
        return [
            (bool(ok), key if ok else None, float(o), gi, fi, gg, hh)
            for ok, key, o, gi, fi, gg, hh in zip(
                finite, keys, obj, g, big_f, big_g, big_h, strict=True
            )
        ]

    def objective_and_g(self, vals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What the one feasibility rule ranks: the objective and each constraint's g.

        Along the last axis of :meth:`values`: one objective per row (the sum of its
        entries) and each constraint's first entry.
        """
        g = vals[..., self.n_f :]
        if self.n_f == 1 and g.shape[-1] == len(self.con_names):
            return vals[..., 0], g
        starts = np.cumsum([0, *self.con_sizes[:-1]]).astype(int)
        return np.sum(vals[..., : self.n_f], axis=-1), g[..., starts]

    def pymoo(self, vals: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pymoo's ``F``, ``G``, ``H`` from driver-scaled values (along the last axis)."""
        lead = vals.shape[:-1]
        g = [
            vals[..., pos] - bound if upper else bound - vals[..., pos]
            for pos, bound, upper, _ in self.g_rows
        ]
        h = [bound - vals[..., pos] for pos, bound, _ in self.h_rows]
        return (
            vals[..., : self.n_f].copy(),
            np.concatenate(g, axis=-1) if g else np.zeros((*lead, 0)),
            np.concatenate(h, axis=-1) if h else np.zeros((*lead, 0)),
        )

    def failed(self, driver: RobustPymooDriver) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The penalties of a failed evaluation (as ``RobustPymooDriver.get_*_values``).

        Every objective entry at ``failure_objective``; every constraint beyond its bound by
        ``failure_violation`` (``equals + p``, else ``upper + p``, else ``lower - p``), then
        pymoo's rows from those values, as pymooDriver's problem computes them.
        """
        pen = driver.options["failure_violation"]
        cons = []
        for name, size in zip(self.con_names, self.con_sizes, strict=True):
            meta = self.con_meta[name]
            upper = meta["upper"] if meta["upper"] is not None else np.inf
            lower = meta["lower"] if meta["lower"] is not None else -np.inf
            if meta["equals"] is not None:
                value = np.asarray(meta["equals"]) + pen
            elif np.all(np.isfinite(upper)):
                value = np.asarray(upper) + pen
            else:
                value = np.asarray(lower) - pen
            cons.append(value + np.zeros(size))
        flat = np.concatenate([np.full(self.n_f, driver.options["failure_objective"]), *cons])
        return self.pymoo(flat)

    def from_driver(self, driver: RobustPymooDriver) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pymoo's rows from the driver's own ``get_objective_values``/``..._constraint_...``."""
        objs = driver.get_objective_values()
        cons = driver.get_constraint_values()
        flat = np.concatenate(
            [np.ravel(v) for v in objs.values()] + [np.ravel(cons[n]) for n in self.con_names]
        )
        return self.pymoo(flat)


class PopulationEvaluator(BatchEvaluatorBase):
    """pymoo's evaluator, telling the driver where each batch of evaluations starts and ends.

    Parameters
    ----------
    driver : RobustPymooDriver
        The driver whose evaluations are numbered.
    """

    def __init__(self, driver: RobustPymooDriver) -> None:
        super().__init__()
        self.driver = driver

    def evaluate_batch(self, n: int, run) -> None:
        """Evaluate a batch: numbered globally, as one generation, stops agreed (MPI).

        With the driver's batch evaluator, the whole batch goes through
        :meth:`RobustPymooDriver.evaluate_generation` and pymoo's population gets its
        ``F``, ``G`` and ``H``; without it (``batch_mode = 'off'``) pymooDriver's problem
        evaluates one design at a time (``run()``).
        """
        self.driver.begin_batch(n)
        if self.driver.batch is None:
            run()
        else:
            out = self.driver.evaluate_generation([ind.X for ind in self.population])
            for key, val in out.items():
                self.population.set(key, val)
            self.population.apply(lambda ind: ind.evaluated.update(out))
        self.driver.end_batch()
