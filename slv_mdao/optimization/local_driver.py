"""``LockstepSLSQPDriver``: SLSQP from several starts, each round of them one batch.

The certificate optimizes the continuous design of one motor pair from several starts
(``slv-mdao enumerate``). Run one at a time, each start asks the model for one point, or
for one point and its ``2 n`` central-difference neighbours, per call: a population model
would evaluate them all in about the time of a few. This driver runs the starts in
lockstep (:func:`~slv_mdao.optimization.lockstep.minimize_lockstep`): each round's points
of every live start, the gradients' neighbours included, go to the model as one batch.

It is :class:`~slv_mdao.optimization.driver.RobustPymooDriver` with another search: every
point passes through the same evaluation path as a GA's generation
(:meth:`~slv_mdao.optimization.driver.RobustPymooDriver.evaluate_generation`): one
``run_model`` of the population model per chunk, the failure policy row by row (a design
that cannot fly is infeasible, never a stop), each design recorded as its own driver case
(``om.CaseReader`` reads its design variables, objective and constraints), the incumbent
kept by the one feasibility rule. Like pymooDriver, the driver first evaluates the model as
it stands (recorded as iteration 0, never the incumbent).

The problem: the continuous design variables in their driver-scaled box (the motor indices,
if any, stay where the model holds them), one objective, and inequality constraints with an
upper bound ``FEASIBILITY_TOL`` (``build_problem``'s default): SLSQP aims at ``g <= 0``,
the one rule then judges the end point.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from openmdao.core.driver import RecordingDebugging

from slv_mdao.adapter import problem_of, pymoo_variable_name
from slv_mdao.feasibility import FEASIBILITY_TOL
from slv_mdao.model.batch import MAX_BATCH
from slv_mdao.optimization.driver import RobustPymooDriver, _scaled
from slv_mdao.optimization.lockstep import LocalResult, minimize_lockstep


def _to_driver(meta: Mapping[str, Any], value: Any) -> np.ndarray:
    """A design variable's model value in driver units: ``(x + adder) * scaler``."""
    v = np.atleast_1d(np.asarray(value, dtype=float))
    return np.atleast_1d(_scaled(v, meta.get("total_scaler"), meta.get("total_adder")))


def _box(dv_meta: Mapping[str, Mapping[str, Any]]):
    """Each continuous entry (name, index, pymoo key) and its driver-scaled bounds."""
    entries, lo, hi = [], [], []
    for name, meta in dv_meta.items():
        size = int(meta["size"])
        if size == 0:  # a discrete variable (a motor index) stays as the model holds it
            continue
        # the model's metadata holds the bounds in model units
        lower = np.broadcast_to(_to_driver(meta, meta["lower"]), (size,))
        upper = np.broadcast_to(_to_driver(meta, meta["upper"]), (size,))
        for i in range(size):
            entries.append((name, i, pymoo_variable_name(name, i)))
            lo.append(lower[i])
            hi.append(upper[i])
    return entries, np.array(lo), np.array(hi)


class LockstepSLSQPDriver(RobustPymooDriver):
    """SLSQP (SciPy's) from every start at once, through the driver's batched evaluations.

    Parameters
    ----------
    starts : sequence of mapping
        One start per local problem: continuous design-variable promoted name -> value in
        model units (missing names: the model's current value). Clipped into the bounds.
    maxiter, ftol, step, central, restarts, max_points
        :func:`~slv_mdao.optimization.lockstep.minimize_lockstep`'s settings (``step`` in
        the driver-scaled box mapped to ``[0, 1]``).

    Attributes
    ----------
    results : list of LocalResult
        After the run, each start's outcome, in the order of ``starts``.
    points : list of dict
        Each start's best point, continuous design variables in model units.
    """

    def __init__(
        self,
        starts: Sequence[Mapping[str, Any]] = (),
        maxiter: int = 200,
        ftol: float = 1e-9,
        step: float = 1e-6,
        central: bool = True,
        restarts: int = 1,
        max_points: int | None = None,
        **kwargs: Any,
    ) -> None:
        kwargs.setdefault("disp", False)
        super().__init__(optimizer="MixedVariableGA", **kwargs)
        self.starts = [dict(s) for s in starts]
        self.local = {
            "maxiter": int(maxiter),
            "ftol": float(ftol),
            "step": float(step),
            "central": bool(central),
            "restarts": int(restarts),
            "max_points": max_points,
        }
        # the population model's size: the chunk in which a round's points are evaluated
        self.alg_settings["pop_size"] = MAX_BATCH
        self.results: list[LocalResult] = []
        self.points: list[dict[str, np.ndarray]] = []

    def driver_name(self) -> str:
        """``LockstepSLSQPDriver`` in recorded case names."""
        return "LockstepSLSQPDriver"

    def search(self) -> bool:
        """The initial evaluation, then SLSQP from every start in lockstep.

        Returns the failure flag: True when no start ends feasible.
        """
        if self.batch is None:
            raise RuntimeError("LockstepSLSQPDriver needs the problem's batch_factory")
        prob = problem_of(self)
        self.iter_count = 0
        with RecordingDebugging(self.driver_name(), self.iter_count, self):
            self.run_evaluation(prob.model.run_solve_nonlinear)
            self.iter_count += 1
        dv_meta = prob.model.get_design_vars()  # model units, with the scaling
        entries, lo, hi = _box(dv_meta)
        span = np.where(hi > lo, hi - lo, 1.0)
        discrete = {
            pymoo_variable_name(n, 0): int(np.ravel(prob.get_val(n))[0])
            for n, m in dv_meta.items()
            if m["size"] == 0
        }
        current = {n: _to_driver(m, prob.get_val(n)) for n, m in dv_meta.items() if m["size"]}
        x0 = []
        for start in self.starts:
            scaled = {
                n: _to_driver(dv_meta[n], start[n]) if n in start else current[n] for n in current
            }
            x = np.array([scaled[n][i] for n, i, _ in entries])
            x0.append(np.clip((x - lo) / span, 0.0, 1.0))
        keys = [k for _, _, k in entries]

        def evaluate(points):
            xs = []
            for _, v in points:
                x = dict(discrete)
                x.update(zip(keys, np.clip(lo + span * v, lo, hi).tolist(), strict=True))
                xs.append(x)
            self.begin_batch(len(xs))
            out = self.evaluate_generation(xs)
            self.end_batch()
            # pymoo's G is g - upper (FEASIBILITY_TOL): g back, SLSQP aims at g <= 0
            return [(float(out["F"][i, 0]), out["G"][i] + FEASIBILITY_TOL) for i in range(len(xs))]

        self.results = minimize_lockstep(evaluate, x0, tol=FEASIBILITY_TOL, **self.local)
        self.points = []
        for r in self.results:
            x = np.clip(lo + span * r.x, lo, hi) if r.x.size == len(keys) else lo
            point: dict[str, np.ndarray] = {}
            for (name, i, _), v in zip(entries, x, strict=True):
                point.setdefault(name, np.zeros(int(dv_meta[name]["size"])))[i] = v
            for name, arr in point.items():  # back to model units
                meta = dv_meta[name]
                if meta.get("total_scaler") is not None:
                    arr /= meta["total_scaler"]
                if meta.get("total_adder") is not None:
                    arr -= meta["total_adder"]
            self.points.append(point)
        return not any(r.feasible for r in self.results)
