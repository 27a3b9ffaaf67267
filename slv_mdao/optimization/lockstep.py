"""Many SLSQP problems at once, their evaluations in one batch per round.

A population model evaluates a hundred designs in about the time of a few (the designs
are columns of one ``run_model``). A local optimizer asks for one point, or for one point
and its finite-difference neighbours, at a time. Running many local problems *in
lockstep* gives the model its batch back: each problem runs SciPy's ``minimize(method=
"SLSQP")`` in its own thread; whenever it needs values it posts its points and waits; the
coordinator (the calling thread) waits until every live problem has posted (or finished),
evaluates all the posted points as one batch, hands each problem its values, and goes on.

- **The same answer as one at a time.** A problem's sequence of requests depends only on
  the values it gets back, and a design's values do not depend on the batch it is in, so
  each problem ends where a sequential SLSQP from the same start ends. The rounds are
  synchronized and the points of a round are ordered by problem, so the order of the
  evaluations, and therefore a recorded run, is the same on every run.
- **One evaluating thread.** Only the coordinator evaluates (the model, the recorder, a
  signal handler of the main thread); the problem threads only run SLSQP's own iteration.
  SciPy's SLSQP keeps its state in the call (``scipy.optimize._slsqp_py``: a state
  dictionary passed to the compiled routine), so concurrent problems do not share it.
- **Gradients**: forward differences in the problem's scaled box ``[0, 1]^n`` (the step
  ``step``; a point at the upper face steps back), or central ones (``central``: both
  neighbours, one-sided at a face), all the neighbours of a point in the round that asks
  for them; the base point's value is reused.
- **Budgets**: a problem that has spent ``max_points`` evaluations stops; its best point
  is kept. A problem whose SLSQP stops short (not converged, or its end point infeasible)
  starts again once from its best point (``restarts``).

The result of each problem is its best point by the one feasibility rule (feasible, every
``g <= tol``, before infeasible, then the objective; else the smallest total violation),
which is not always SLSQP's last iterate.

SLSQP: D. Kraft, *A software package for sequential quadratic programming*, DFVLR-FB
88-28, 1988 (SciPy's implementation).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

#: ``evaluate(points)``: ``points`` is a list of ``(problem index, x)`` with ``x`` in the
#: problem's scaled box; returns, in the same order, ``(f, g)``: the scaled objective and
#: the scaled constraints (feasible when every ``g <= 0``), non-finite for a failed design.
Evaluate = Callable[[list[tuple[int, np.ndarray]]], list[tuple[float, np.ndarray]]]


class _StopError(Exception):
    """Raised inside a problem's SLSQP callbacks to end it (budget, or the run stops)."""


@dataclass
class LocalResult:
    """The outcome of one local problem.

    Attributes
    ----------
    x, f, g : the best point seen (scaled box), its objective and constraints.
    feasible : every ``g <= 0`` at the best point.
    evaluations : model evaluations the problem spent (differences included).
    iterations : SLSQP iterations over its attempts.
    converged : SLSQP reported success on its last attempt.
    message : SLSQP's last message, or why the problem stopped.
    """

    x: np.ndarray
    f: float
    g: np.ndarray
    feasible: bool
    evaluations: int = 0
    iterations: int = 0
    converged: bool = False
    message: str = ""


def _key(f: float, g: np.ndarray, tol: float) -> tuple[float, float]:
    """Feasible (every ``g <= tol``) first, then the objective; else the total violation."""
    if not (np.isfinite(f) and np.all(np.isfinite(g))):
        return (np.inf, np.inf)
    viol = float(np.sum(np.maximum(g - tol, 0.0)))
    return (viol, f) if viol > 0.0 else (0.0, f)


def _clean(value: tuple, opts: dict) -> tuple[float, np.ndarray]:
    """A point's value with a failed design's non-finite entries replaced (SLSQP's view)."""
    f, g = value
    f = float(f) if np.isfinite(f) else opts["failed_f"]
    return f, np.where(np.isfinite(g), g, opts["failed_g"])


class _Problem:
    """One SLSQP problem: its thread's side of the protocol."""

    def __init__(self, j: int, x0: np.ndarray, broker: _Broker, opts: dict) -> None:
        self.j, self.x0, self.broker, self.opts = j, np.clip(x0, 0.0, 1.0), broker, opts
        self.n = len(self.x0)
        self.best: tuple | None = None  # (key, x, f, g)
        self.evaluations = 0
        self.iterations = 0
        self.converged = False
        self.message = ""
        self.error: BaseException | None = None
        self._cache: dict[bytes, tuple] = {}

    def _ask(self, points: list[np.ndarray]) -> list[tuple[float, np.ndarray]]:
        cap = self.opts["max_points"]
        if cap is not None and self.evaluations + len(points) > cap:
            raise _StopError("evaluation budget spent")
        self.evaluations += len(points)
        out = self.broker.ask(self.j, points)
        for x, (f, g) in zip(points, out, strict=True):
            k = _key(f, g, self.opts["tol"])
            if self.best is None or k < self.best[0]:
                self.best = (k, x.copy(), float(f), np.array(g, dtype=float))
        return out

    def _fg(self, v: np.ndarray, grad: bool):
        v = np.clip(np.asarray(v, dtype=float), 0.0, 1.0)
        key = v.tobytes()
        known = self._cache.get(key)
        if known is not None and (not grad or known[2] is not None):
            return known
        h = self.opts["step"]
        base = [] if known is not None else [v]
        steps: list[tuple[int, np.ndarray | None, np.ndarray | None]] = []  # (i, x+h, x-h)
        if grad:
            for i in range(self.n):
                up, down = v[i] + h <= 1.0, v[i] - h >= 0.0
                both = self.opts["central"]
                hi = lo = None
                if up:
                    hi = v.copy()
                    hi[i] += h
                if down and (both or not up):  # forward differences step back at a face
                    lo = v.copy()
                    lo[i] -= h
                steps.append((i, hi, lo))
        pts = base + [x for _, hi, lo in steps for x in (hi, lo) if x is not None]
        vals = self._ask(pts)
        if known is None:
            f0, g0 = _clean(vals[0], self.opts)
            vals = vals[1:]
        else:
            f0, g0 = known[0], known[1]
        jac = None
        if grad:
            jf = np.empty(self.n)
            jg = np.empty((len(g0), self.n))
            k = 0
            opts = self.opts
            for i, hi, lo in steps:
                x_hi, (f_hi, g_hi) = (v, (f0, g0)) if hi is None else (hi, _clean(vals[k], opts))
                k += hi is not None
                x_lo, (f_lo, g_lo) = (v, (f0, g0)) if lo is None else (lo, _clean(vals[k], opts))
                k += lo is not None
                dx = x_hi[i] - x_lo[i]
                jf[i] = (f_hi - f_lo) / dx
                jg[:, i] = (g_hi - g_lo) / dx
            jac = (jf, jg)
        self._cache[key] = (f0, g0, jac)
        return self._cache[key]

    def run(self) -> None:
        from scipy.optimize import minimize

        x = self.x0
        try:
            for attempt in range(1 + self.opts["restarts"]):
                self._cache.clear()
                res = minimize(
                    lambda v: self._fg(v, False)[0],
                    x,
                    jac=lambda v: self._fg(v, True)[2][0],
                    bounds=[(0.0, 1.0)] * self.n,
                    method="SLSQP",
                    constraints=[
                        {
                            "type": "ineq",
                            "fun": lambda v: -self._fg(v, False)[1],
                            "jac": lambda v: -self._fg(v, True)[2][1],
                        }
                    ],
                    options={"maxiter": self.opts["maxiter"], "ftol": self.opts["ftol"]},
                )
                self.iterations += int(res.nit)
                self.converged = bool(res.success)
                self.message = str(res.message)
                if self.best is None:
                    break
                ok = self.best[0][0] == 0.0
                if (self.converged and ok) or attempt == self.opts["restarts"]:
                    break
                x = self.best[1]  # stopped short: once more from the best point
        except _StopError as exc:
            self.message = str(exc)
        except BaseException as exc:  # re-raised by the coordinator
            self.error = exc
        finally:
            self.broker.done(self.j)

    def result(self) -> LocalResult:
        if self.best is None:
            nan = np.full(0, np.nan)
            return LocalResult(self.x0, np.inf, nan, False, self.evaluations, message=self.message)
        (viol, _), x, f, g = self.best
        return LocalResult(
            x,
            f,
            g,
            viol == 0.0,
            self.evaluations,
            self.iterations,
            self.converged,
            self.message,
        )


class _Broker:
    """The rendezvous of the problem threads and the coordinator."""

    def __init__(self) -> None:
        self.cv = threading.Condition()
        self.live: set[int] = set()
        self.requests: dict[int, list[np.ndarray]] = {}
        self.answers: dict[int, list | BaseException] = {}

    def ask(self, j: int, points: list[np.ndarray]) -> list[tuple[float, np.ndarray]]:
        with self.cv:
            self.requests[j] = points
            self.cv.notify_all()
            while j not in self.answers:
                self.cv.wait()
            out = self.answers.pop(j)
        if isinstance(out, BaseException):
            raise _StopError("the run stopped") from out
        return out

    def done(self, j: int) -> None:
        with self.cv:
            self.live.discard(j)
            self.cv.notify_all()

    def wait_round(self) -> list[tuple[int, list[np.ndarray]]]:
        """Block until every live problem has posted or finished; take the posted points."""
        with self.cv:
            while len(self.requests) < len(self.live):
                self.cv.wait()
            batch = sorted(self.requests.items())
            self.requests.clear()
            return batch

    def stop_all(self, exc: BaseException) -> None:
        """Answer every request with ``exc`` until no problem is live (each then ends)."""
        with self.cv:
            while self.live:
                for j in list(self.requests):
                    del self.requests[j]
                    self.answers[j] = exc
                self.cv.notify_all()
                if self.live:
                    self.cv.wait(0.1)

    def answer(self, answers: dict[int, list | BaseException]) -> None:
        with self.cv:
            self.answers.update(answers)
            self.cv.notify_all()


def minimize_lockstep(
    evaluate: Evaluate,
    starts: Sequence[np.ndarray],
    *,
    maxiter: int = 200,
    ftol: float = 1e-9,
    step: float = 1e-6,
    central: bool = False,
    max_points: int | None = None,
    restarts: int = 1,
    max_live: int = 256,
    failed_f: float = 1e3,
    failed_g: float = 1e3,
    tol: float = 0.0,
    on_round: Callable[[int, int], None] | None = None,
) -> list[LocalResult]:
    """SLSQP from every start, the evaluations of each round in one batch.

    Parameters
    ----------
    evaluate : callable
        :data:`Evaluate`: the batch of points of one round -> their scaled objective and
        constraints. It runs in the calling thread only.
    starts : sequence of array
        One start per problem, in its scaled box ``[0, 1]^n`` (clipped into it).
    maxiter, ftol : SLSQP's options, per attempt.
    step : float
        Finite-difference step in the scaled box.
    central : bool
        Central differences (``2 n`` neighbours a gradient, one-sided at a face of the box:
        error of order ``step**2``) instead of forward ones (``n`` neighbours).
    max_points : int or None
        Evaluations a problem may spend (None: no cap).
    restarts : int
        Times a problem that stops short starts again from its best point.
    max_live : int
        Problems running at once (the others wait for a free place, in order).
    failed_f, failed_g : float
        What SLSQP sees for a non-finite objective or constraint (a failed design).
    tol : float
        A point is feasible when every ``g <= tol`` (SLSQP ends on an active constraint
        within rounding of it, on either side).
    on_round : callable or None
        ``on_round(points, live)`` after each round (progress).

    Returns
    -------
    list of LocalResult
        In the order of ``starts``.

    Raises
    ------
    BaseException
        Whatever ``evaluate`` raised (after every problem thread has ended), or an
        exception raised inside a problem's SLSQP.
    """
    broker = _Broker()
    opts = {
        "maxiter": int(maxiter),
        "ftol": float(ftol),
        "step": float(step),
        "central": bool(central),
        "max_points": max_points,
        "restarts": int(restarts),
        "failed_f": float(failed_f),
        "failed_g": float(failed_g),
        "tol": float(tol),
    }
    problems = [_Problem(j, np.asarray(x, dtype=float), broker, opts) for j, x in enumerate(starts)]
    threads: list[threading.Thread] = []
    queue = list(range(len(problems)))
    failure: BaseException | None = None
    try:
        while queue or broker.live:
            if queue and len(broker.live) < max_live:
                with broker.cv:  # start problems while every live one waits (a round's edge)
                    while len(broker.requests) < len(broker.live):
                        broker.cv.wait()
                    while queue and len(broker.live) < max_live:
                        j = queue.pop(0)
                        broker.live.add(j)
                        t = threading.Thread(target=problems[j].run, daemon=True)
                        threads.append(t)
                        t.start()
            batch = broker.wait_round()
            if not batch:
                continue
            points = [(j, x) for j, pts in batch for x in pts]
            try:
                values = evaluate(points)
            except BaseException as exc:  # stop every problem, then raise it
                failure = exc
                broker.answer({j: exc for j, _ in batch})
                queue.clear()
                broker.stop_all(exc)
                break
            answers: dict[int, list] = {}
            k = 0
            for j, pts in batch:
                answers[j] = values[k : k + len(pts)]
                k += len(pts)
            broker.answer(answers)
            if on_round is not None:
                on_round(len(points), len(broker.live))
    except BaseException as exc:  # e.g. a signal's exception while the coordinator waits
        queue.clear()
        broker.stop_all(exc)
        raise
    finally:
        for t in threads:
            t.join()
    if failure is not None:
        raise failure
    for p in problems:
        if p.error is not None:
            raise p.error
    return [p.result() for p in problems]
