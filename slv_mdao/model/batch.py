"""``BatchEvaluator``: many designs of one problem evaluated together, rows out.

A GA evaluates a generation of independent designs. This evaluator takes them as a list
and returns, for each design, the output vector the single-design problem (the driver's,
``n_designs = 1``) would hold after ``run_model`` at that design, or the exception that
run raised. How:

* **A population model** (``factory(n)`` builds the case's problem with ``n_designs = n``,
  the model's leading design dimension, :mod:`slv_mdao.population`): the designs are set as
  columns (a continuous variable's column written into its slice of the output vector,
  a discrete one by ``set_val``), the model runs once (``run_model``), and
  each design's row is gathered from the batch's output vector by index arrays found once
  from the two vectors' public ``ranges()``. A design's row does not depend on the batch it
  is in (every discipline computes design by design), so a chunk of a few designs, even
  one, runs on a small population model: a design evaluated alone (the polish's base
  point, one rank's share under MPI) gets the numbers it gets in a whole generation. A
  design whose row holds a non-finite value (the model writes NaN for a design it cannot
  evaluate, and goes on with the others) is evaluated again alone, so that its outcome,
  exception included, is the single-design problem's.
* **Design by design** when the model cannot take a population (a user objective without
  ``n_designs``, or ``factory(n)`` refusing it): one ``run_model`` per design of a second
  single-design problem. The answers are the same, only slower.

Parameters the caller set on the driver's problem after it was built (``prob.set_val`` of
a mission input, a limit) are copied into the evaluator's problems before each batch: every
output the reference problem holds (its independent variables included) is written into
each row, then the designs are set on top and the model computes the rest.

Everything here is OpenMDAO's public API (``System.get_nonlinear_vectors``, ``Vector.ranges``,
``Vector.asarray``, ``Problem.set_val``, ``System.run_solve_nonlinear``: the model's run
without ``Problem.run_model``'s ``final_setup``, which re-sets the driver up each call).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import openmdao.api as om

#: Largest population model built (a generation larger than this runs in chunks).
MAX_BATCH = 256

Design = Mapping[str, Any]
Outcome = tuple[np.ndarray | None, BaseException | None]


def _outputs(prob: om.Problem):
    return prob.model.get_nonlinear_vectors()[1]


def _column(designs: list[Design], name: str) -> np.ndarray:
    """Variable ``name``'s first entry of every design, as one array (a population column).

    The designs' values (ints, floats or one-entry arrays) stacked in one call; entries of
    different shapes one by one.
    """
    try:
        stacked = np.array([d[name] for d in designs])
    except ValueError:  # entries of different shapes
        stacked = None
    if stacked is not None and stacked.dtype != object and stacked.shape[:1] == (len(designs),):
        return stacked.reshape(len(designs), -1)[:, 0] if stacked.ndim != 1 else stacked
    return np.array([np.ravel(d[name])[0] for d in designs])


class _Layout:
    """Where a population model's rows sit.

    ``rows[i]``: the positions of design ``i``'s outputs in the model's output vector, in
    the reference's order; ``own``: the reference's positions of its independent variables;
    ``columns``: design-variable name -> the slice of the model's output vector that holds
    its ``n`` values (a continuous variable of one entry per design, written there directly
    as a design evaluated alone is written into the single-design problem).
    """

    def __init__(
        self, n: int, rows: np.ndarray, own: np.ndarray, columns: dict[str, slice] | None = None
    ) -> None:
        self.n, self.rows, self.own = n, rows, own
        self.columns = columns or {}


class BatchEvaluator:
    """Evaluate designs of ``reference``'s problem in batches; rows of its output vector.

    Parameters
    ----------
    reference : om.Problem
        The single-design problem whose output layout the rows have (set up, run once).
    factory : callable
        ``factory(n)`` returns a new, set-up problem of the same case and formulation whose
        model has ``n_designs = n`` (``n = 1``: a second single-design problem).
    size : int
        Designs per population model (the GA's population size); at most ``MAX_BATCH``.
        1: design by design (a second single-design problem), never a population model.
    """

    def __init__(
        self,
        reference: om.Problem,
        factory: Callable[[int], om.Problem],
        size: int,
    ) -> None:
        self.reference = reference
        self.factory = factory
        self.size = max(1, min(int(size), MAX_BATCH))
        self._single: om.Problem | None = None
        self._single_slices: dict[str, slice] = {}
        self._batch: om.Problem | None = None  # the largest population model (``size``)
        self._batch_refused: str | None = None
        self._gather: _Layout | None = None
        # smaller population models for smaller batches (a polish's few designs): n -> (
        # problem, gather index)
        self._smaller: dict[int, tuple[om.Problem, _Layout]] = {}
        self.model_runs = 0  # run_model calls of the evaluator's problems (a diagnostic)

    # -- the problems -------------------------------------------------------------------
    @property
    def population_model(self) -> bool:
        """Whether the evaluator runs a population model (False: design by design)."""
        self._ensure_batch()
        return self._batch is not None

    @property
    def refused(self) -> str | None:
        """Why the model cannot take a population (None when it can, or not yet tried)."""
        return self._batch_refused

    def _ensure_single(self) -> om.Problem:
        if self._single is None:
            self._single = prob = self.factory(1)
            prob.final_setup()
            # continuous design variables are written straight into the output vector
            ranges = {name: slice(a, b) for name, a, b in _outputs(prob).ranges()}
            self._single_slices = {
                name: ranges[meta["source"]]
                for name, meta in prob.model.get_design_vars().items()
                if meta["size"] > 0 and meta["source"] in ranges and not meta.get("indices")
            }
        return self._single

    def _build(self, n: int) -> tuple[om.Problem, _Layout]:
        """A population model of ``n`` designs and the index arrays of its rows.

        Raises
        ------
        ValueError
            If its output vector is not ``n`` rows of the reference's (another layout).
        """
        prob = self.factory(n)
        prob.final_setup()
        batch_ranges = {name: (start, stop) for name, start, stop in _outputs(prob).ranges()}
        base, stride, positions = [], [], []
        indep = self._independent_outputs()
        for name, start, stop in _outputs(self.reference).ranges():
            size = stop - start
            if name not in batch_ranges:
                raise ValueError(f"the population model has no output {name}")
            b0, b1 = batch_ranges[name]
            if b1 - b0 != n * size:
                raise ValueError(
                    f"output {name}: {b1 - b0} values in the population model, "
                    f"expected {n} x {size}"
                )
            base.append(np.arange(b0, b0 + size))
            stride.append(np.full(size, size))
            if name in indep:
                positions.append(np.arange(start, stop))
        base_all, stride_all = np.concatenate(base), np.concatenate(stride)
        rows = base_all[None, :] + np.arange(n)[:, None] * stride_all[None, :]
        own = np.concatenate(positions) if positions else np.zeros(0, dtype=int)
        columns = {}
        for name, meta in prob.model.get_design_vars().items():
            span = batch_ranges.get(meta["source"])
            if span is not None and not meta.get("indices") and span[1] - span[0] == n:
                columns[name] = slice(*span)
        return prob, _Layout(n, rows, own, columns)

    def _independent_outputs(self) -> set[str]:
        """The reference's independent variables (the design and the parameters).

        What a population model takes from the reference; it computes every other output.
        """
        meta = self.reference.model.get_io_metadata(
            iotypes="output", tags=["openmdao:indep_var"], return_rel_names=False
        )
        return set(meta)

    def _ensure_batch(self) -> None:
        if self._batch is not None or self._batch_refused is not None or self.size < 2:
            return
        try:
            self._batch, self._gather = self._build(self.size)
        except Exception as exc:  # any model that cannot be built with n designs
            self._batch_refused = f"{type(exc).__name__}: {exc}"

    def _model_for(self, m: int) -> tuple[om.Problem, _Layout]:
        """The population model for a chunk of ``m`` designs.

        The smallest power of two that holds the chunk when it is below the full model's
        size, else the full one: a polish's rounds (a line search's few designs, a
        gradient's tens) do not pay for a whole generation's rows. Each row is flown alone,
        so the model's size never changes a row's outputs; a spare row costs a whole
        flight, and a power of two wastes fewer than half of its rows.
        """
        n = max(2, 1 << (m - 1).bit_length())
        if n >= self.size:
            return self._batch, self._gather
        if n not in self._smaller:
            self._smaller[n] = self._build(n)
        return self._smaller[n]

    # -- evaluation ---------------------------------------------------------------------
    def evaluate(self, designs: Sequence[Design]) -> list[Outcome]:
        """Each design's output vector (a copy, the reference's layout) or its exception.

        Parameters
        ----------
        designs : sequence of mapping
            Per design, design-variable promoted name -> value in model units (discrete
            ones as ints).
        """
        designs = list(designs)
        if not designs:
            return []
        self._ensure_batch()
        if self._batch is None:
            return [self._one(d) for d in designs]
        outcomes: list[Outcome] = []
        for start in range(0, len(designs), self.size):
            outcomes += self._chunk(designs[start : start + self.size])
        return outcomes

    def _one(self, design: Design) -> Outcome:
        prob = self._ensure_single()
        arr = _outputs(prob).asarray()
        arr[:] = _outputs(self.reference).asarray()
        try:
            for name, value in design.items():
                sl = self._single_slices.get(name)
                if sl is not None and not isinstance(value, (int, np.integer)):
                    arr[sl] = value
                else:
                    prob.set_val(name, value)
            self.model_runs += 1
            prob.model.run_solve_nonlinear()
        except Exception as exc:  # the caller applies its failure policy to it
            return None, exc
        return _outputs(prob).asarray().copy(), None

    def _chunk(self, designs: list[Design]) -> list[Outcome]:
        m = len(designs)
        prob, lay = self._model_for(m)
        n, index = lay.n, lay.rows
        arr = _outputs(prob).asarray()
        # the reference's parameters into every row (the model computes the rest)
        arr[index[:, lay.own]] = _outputs(self.reference).asarray()[lay.own][None, :]
        padded = designs + [designs[0]] * (n - m)  # a full model: the spare rows repeat one
        try:
            for name in designs[0]:
                column = _column(padded, name)
                sl = lay.columns.get(name)
                if sl is not None and column.dtype.kind == "f":
                    arr[sl] = column
                else:
                    prob.set_val(name, column if column.dtype.kind != "f" else column.astype(float))
            self.model_runs += 1
            prob.model.run_solve_nonlinear()
        except Exception:  # the batch as a whole failed: find each design's outcome alone
            return [self._one(d) for d in designs]
        rows = arr[index[:m]]
        out: list[Outcome] = []
        for design, row in zip(designs, rows, strict=True):
            out.append((row, None) if np.isfinite(row).all() else self._one(design))
        return out
