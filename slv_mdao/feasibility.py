"""The one feasibility rule: which evaluated designs count as feasible, and how infeasible.

A design is feasible when every normalized constraint ``g`` (``slv_mdao.data.constraints``)
is finite and at most :data:`FEASIBILITY_TOL`. ``g`` is a fraction of its limit, so the
tolerance is one millionth of each limit (0.6 m of a 600 km altitude, 0.008 m/s of the
circular speed): below what the fixed-step trajectory resolves, above the rounding error
of a design that an optimizer puts exactly on a bound. NaN or infinity is never feasible
(Python's ``max`` would skip a NaN; these functions do not).

The same rule is used by the GA (``build_problem`` gives every constraint the upper bound
``FEASIBILITY_TOL``, so pymoo's ``CV = sum(max(0, g - tol))`` is zero exactly when
:func:`is_feasible` is true), the driver's best-design tracking, ``evaluate``,
``result.json``, the run history and report, and the certificate of ``enumerate``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np

FEASIBILITY_TOL = 1.0e-6


def _values(g: Mapping[str, float] | Iterable[float]) -> np.ndarray:
    if isinstance(g, np.ndarray):  # the driver's flat array of g: no copy per entry
        return np.asarray(g, dtype=float).ravel()
    items = list(g.values()) if isinstance(g, Mapping) else list(np.ravel(g))
    if not items:
        return np.zeros(0)
    try:  # scalars (a recorded case's floats): one array, no copy per entry
        arr = np.array(items, dtype=float)
    except (TypeError, ValueError):  # entries of different sizes
        arr = None
    if arr is not None and arr.ndim == 1:
        return arr
    return np.concatenate([np.asarray(v, dtype=float).ravel() for v in items])


def violation(g: Mapping[str, float] | Iterable[float]) -> float:
    """Total violation ``sum(max(0, g_i - tol))``; ``inf`` if any ``g_i`` is not finite."""
    arr = _values(g)
    if not np.all(np.isfinite(arr)):
        return math.inf
    return float(np.sum(np.maximum(arr - FEASIBILITY_TOL, 0.0)))


def max_violation(g: Mapping[str, float] | Iterable[float]) -> float:
    """Largest ``g_i`` (``inf`` if any is not finite; ``-inf`` for no constraint)."""
    arr = _values(g)
    if not np.all(np.isfinite(arr)):
        return math.inf
    return float(np.max(arr)) if arr.size else -math.inf


def is_feasible(g: Mapping[str, float] | Iterable[float]) -> bool:
    """True when every ``g_i`` is finite and ``<= FEASIBILITY_TOL``."""
    return max_violation(g) <= FEASIBILITY_TOL


def ranking_key(objective: float, g) -> tuple[int, float, float]:
    """Sort key of a design: smaller is better, as :func:`better` compares designs.

    ``(0, 0, objective)`` for a feasible design, ``(1, violation, objective)`` for an
    infeasible one, a non-finite objective counted as ``inf``. Computed once per design, it
    lets the driver compare each new evaluation with its incumbent without re-checking the
    incumbent's constraints. One design of :func:`ranking_keys`.
    """
    return ranking_keys(np.array([objective], dtype=float), _values(g)[None, :])[0]


def ranking_keys(objectives: np.ndarray, g: np.ndarray) -> list[tuple[int, float, float]]:
    """:func:`ranking_key` of many designs: ``objectives`` (m,), ``g`` (m, n_g), one row each.

    The feasibility and the violation of every row in array operations (a generation's
    batch), then one key a row.
    """
    obj = np.asarray(objectives, dtype=float)
    g = np.asarray(g, dtype=float).reshape(len(obj), -1)
    finite = np.isfinite(g).all(axis=-1)
    if g.shape[1]:
        feasible = g.max(axis=-1) <= FEASIBILITY_TOL
        viol = np.maximum(g - FEASIBILITY_TOL, 0.0).sum(axis=-1)
    else:
        feasible = np.ones(len(obj), dtype=bool)
        viol = np.zeros(len(obj))
    keys = []
    rows = zip(obj.tolist(), finite.tolist(), feasible.tolist(), viol.tolist(), strict=True)
    for o, ok, fe, v in rows:
        o = o if math.isfinite(o) else math.inf
        if not ok:
            keys.append((1, math.inf, o))
        elif fe:
            keys.append((0, 0.0, o))
        else:
            keys.append((1, v, o))
    return keys


def better(objective: float, g, best_objective: float, best_g) -> bool:
    """Whether a design (objective, g) is better than the best so far.

    Feasible beats infeasible; between feasible designs the smaller objective wins, between
    infeasible ones the smaller :func:`violation` (then the smaller objective). Ties keep
    the earlier design. A non-finite objective never wins over a finite one. The order is
    that of :func:`ranking_key`.
    """
    return ranking_key(objective, g) < ranking_key(best_objective, best_g)
