"""Many SLSQP problems in lockstep: the answers of one at a time, each round one batch."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from slv_mdao.optimization.lockstep import minimize_lockstep


def _model(j: int, x: np.ndarray) -> tuple[float, np.ndarray]:
    """Problem j in the box [0, 1]^2 mapped to [-2, 2]^2.

    Minimize (z0 - a)^2 + (z1 - b)^2 with a = 1 + j/10, b = 1, subject to
    z0^2 + z1^2 <= 1 (g = z0^2 + z1^2 - 1 <= 0). The optimum is the unit circle's point
    nearest (a, b): z* = (a, b) / |(a, b)|, f* = (|(a, b)| - 1)^2 (by hand).
    """
    z = 4.0 * x - 2.0
    a, b = 1.0 + j / 10.0, 1.0
    return (z[0] - a) ** 2 + (z[1] - b) ** 2, np.array([z[0] ** 2 + z[1] ** 2 - 1.0])


def _evaluate(log):
    def evaluate(points):
        log.append([(j, x.copy()) for j, x in points])
        return [_model(j, x) for j, x in points]

    return evaluate


STARTS = [np.array([0.1 + 0.08 * j, 0.9 - 0.05 * j]) for j in range(8)]


def test_each_problem_reaches_its_hand_optimum():
    res = minimize_lockstep(_evaluate([]), STARTS, maxiter=100, ftol=1e-12, step=1e-7, tol=1e-9)
    for j, r in enumerate(res):
        a = 1.0 + j / 10.0
        norm = math.hypot(a, 1.0)
        assert r.feasible
        assert r.f == pytest.approx((norm - 1.0) ** 2, abs=1e-6)
        assert 4.0 * r.x - 2.0 == pytest.approx(np.array([a, 1.0]) / norm, abs=1e-3)


def test_lockstep_equals_one_at_a_time():
    together = minimize_lockstep(_evaluate([]), STARTS, maxiter=50)
    for j, start in enumerate(STARTS):
        alone = minimize_lockstep(
            lambda pts, j=j: [_model(j, x) for _, x in pts], [start], maxiter=50
        )[0]
        assert np.array_equal(alone.x, together[j].x)
        assert alone.f == together[j].f
        assert alone.evaluations == together[j].evaluations


def _scipy_slsqp(j: int, start: np.ndarray, fd):
    """SciPy's own SLSQP on problem ``j`` with the gradients ``fd(v) -> (jf, jg)``."""
    return minimize(
        lambda v: _model(j, v)[0],
        start,
        jac=lambda v: fd(v)[0],
        bounds=[(0.0, 1.0)] * 2,
        method="SLSQP",
        constraints=[
            {"type": "ineq", "fun": lambda v: -_model(j, v)[1], "jac": lambda v: -fd(v)[1]}
        ],
        options={"maxiter": 60, "ftol": 1e-9},
    )


def test_equals_scipy_slsqp_with_the_same_differences():
    # SciPy's own SLSQP with the same forward differences ends at the same point
    step = 1e-6
    j, start = 3, STARTS[3]

    def fd(v):
        f0, g0 = _model(j, v)
        jf, jg = np.empty(2), np.empty((1, 2))
        for i in range(2):
            e = v.copy()
            e[i] = e[i] + step if e[i] + step <= 1.0 else e[i] - step
            f, g = _model(j, e)
            jf[i], jg[:, i] = (f - f0) / (e[i] - v[i]), (g - g0) / (e[i] - v[i])
        return jf, jg

    ref = _scipy_slsqp(j, start, fd)
    mine = minimize_lockstep(
        lambda pts: [_model(j, x) for _, x in pts], [start], maxiter=60, step=step, restarts=0
    )[0]
    assert mine.f == pytest.approx(ref.fun, rel=1e-12)
    assert mine.x == pytest.approx(ref.x, abs=1e-12)


def test_rounds_are_batches_and_the_order_is_reproducible():
    log1, log2 = [], []
    minimize_lockstep(_evaluate(log1), STARTS, maxiter=50)
    minimize_lockstep(_evaluate(log2), STARTS, maxiter=50)
    assert len(log1) == len(log2)
    for a, b in zip(log1, log2, strict=True):
        assert [j for j, _ in a] == [j for j, _ in b]
        assert all(np.array_equal(x, y) for (_, x), (_, y) in zip(a, b, strict=True))
    # the first round holds every problem's first point; a gradient round its n neighbours
    assert [j for j, _ in log1[0]] == list(range(len(STARTS)))
    assert max(len(r) for r in log1) >= len(STARTS) * 2


def test_max_live_queues_problems_and_gives_the_same_answers():
    all_live = minimize_lockstep(_evaluate([]), STARTS, maxiter=50)
    log = []
    two = minimize_lockstep(_evaluate(log), STARTS, maxiter=50, max_live=2)
    assert all(len({j for j, _ in r}) <= 2 for r in log)
    for a, b in zip(all_live, two, strict=True):
        assert np.array_equal(a.x, b.x)


def test_budget_caps_a_problem_and_keeps_its_best_point():
    res = minimize_lockstep(_evaluate([]), STARTS[:2], maxiter=100, max_points=7)
    for r in res:
        assert r.evaluations <= 7
        assert r.message == "evaluation budget spent"
        assert math.isfinite(r.f)


def test_a_failed_point_is_infeasible_not_a_crash():
    def evaluate(points):
        out = []
        for j, x in points:
            f, g = _model(j, x)
            if x[0] > 0.8:  # the model cannot evaluate this region
                f, g = math.nan, np.array([math.nan])
            out.append((f, g))
        return out

    res = minimize_lockstep(evaluate, [np.array([0.95, 0.5]), np.array([0.3, 0.6])], maxiter=50)
    assert res[1].feasible
    assert np.isfinite(res[0].f) or not res[0].feasible


def test_an_exception_in_evaluate_stops_every_problem_and_is_raised():
    calls = []

    def evaluate(points):
        calls.append(len(points))
        if len(calls) == 3:
            raise KeyboardInterrupt
        return [_model(j, x) for j, x in points]

    with pytest.raises(KeyboardInterrupt):
        minimize_lockstep(evaluate, STARTS, maxiter=50)
    assert len(calls) == 3


def test_central_differences_equal_scipy_slsqp_with_central_differences():
    # SciPy's SLSQP given the same central differences (one-sided at a face) ends at the
    # same point, and the problem asks for 2 n neighbours of each gradient's point
    step = 1e-6
    j, start = 5, np.array([1.0, 0.4])  # on the upper face of x0: a one-sided difference

    def fd(v):
        f0, g0 = _model(j, v)
        jf, jg = np.empty(2), np.empty((1, 2))
        for i in range(2):
            hi, lo = v.copy(), v.copy()
            if v[i] + step <= 1.0:
                hi[i] += step
            if v[i] - step >= 0.0:
                lo[i] -= step
            (fh, gh), (fl, gl) = _model(j, hi), _model(j, lo)
            jf[i], jg[:, i] = (fh - fl) / (hi[i] - lo[i]), (gh - gl) / (hi[i] - lo[i])
        return jf, jg

    ref = _scipy_slsqp(j, start, fd)
    sizes = []

    def evaluate(pts):
        sizes.append(len(pts))
        return [_model(j, x) for _, x in pts]

    mine = minimize_lockstep(
        evaluate, [start], maxiter=60, step=step, central=True, restarts=0, tol=1e-9
    )[0]  # SLSQP ends on the active constraint within rounding: feasible within 1e-9
    assert mine.f == pytest.approx(ref.fun, rel=1e-12)
    assert mine.x == pytest.approx(ref.x, abs=1e-12)
    assert sizes[0] == 1  # the start alone, then its gradient: one neighbour at the face
    assert sizes[1] == 3
    assert max(sizes) == 4  # an interior point's both neighbours in each of 2 variables


def test_an_exception_outside_evaluate_stops_every_problem_and_is_raised():
    # a signal's exception can reach the coordinator between two batches (here: from the
    # progress callback); the problem threads, waiting for values, must end, not hang
    import threading

    rounds = []

    def on_round(points, live):
        rounds.append(points)
        if len(rounds) == 2:
            raise KeyboardInterrupt

    raised = []

    def run():
        try:
            minimize_lockstep(_evaluate([]), STARTS, maxiter=50, on_round=on_round)
        except KeyboardInterrupt:
            raised.append(True)

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(timeout=30)
    assert not t.is_alive() and raised == [True]
    assert len(rounds) == 2
