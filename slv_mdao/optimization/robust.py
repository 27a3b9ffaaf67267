"""Robust design: knock-down factors on named constraints, sized from a dispersion analysis.

Every constraint of the model has a required-margin input ``<constraint>_margin``
(:attr:`~slv_mdao.data.constraints.ConstraintSpec.margin_name`, default 0): the optimizer
then keeps ``g + m <= 0``, the limit knocked down by ``m`` (a fraction of the limit). A
case sets them in ``[parameters]`` or on the command line::

    slv-mdao optimize CASE --set c01_final_velocity_margin=0.024
                           --set c05_dynamic_pressure_margin=0.07

The feasibility rule, the driver's best design, ``result.json`` and the report all see
the knocked-down ``g``; a dispersion analysis of the robust design
(``slv-mdao dispersions``) judges its flights by the real limits.

:func:`knockdowns_from_dispersions` sizes the margins from a dispersion analysis of the
nominal optimum: ``m_i = k sigma(g_i)``, ``k`` standard deviations of the constraint over
the samples (first order: a constraint whose dispersion is normal and unchanged by the
redesign is then exceeded with probability ``1 - Phi(k)``; 16 % for ``k = 1``, 2.3 % for
``k = 2``). ``docs/uncertainty.md`` compares the robust optimum's mass and probability of
orbit with the nominal one's.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from slv_mdao.data.constraints import BY_OUTPUT, CONSTRAINT_TABLE
from slv_mdao.data.parameters import PARAMETER_RANGES
from slv_mdao.errors import InputError
from slv_mdao.names import DISPERSION_SAMPLES_FILE, DISPERSIONS_DIR
from slv_mdao.optimization.dispersions import read_samples

#: Constraint id (``C1``) or output (``c01_final_velocity``) -> output.
_BY_ID = {c.id: c.output for c in CONSTRAINT_TABLE}


def constraint_output(name: str) -> str:
    """The output name of a constraint given by id (``C5``) or by output name."""
    if name in BY_OUTPUT:
        return name
    if name.upper() in _BY_ID:
        return _BY_ID[name.upper()]
    raise InputError(
        "command line", "constraint", name, f"unknown constraint; known: {', '.join(_BY_ID)}"
    )


def margin_overrides(margins: Mapping[str, float]) -> dict[str, str]:
    """``--set`` overrides of the required margins: ``{constraint: m}`` -> ``{input: text}``.

    Raises
    ------
    InputError
        An unknown constraint, or a margin outside its valid range.
    """
    out = {}
    for name, m in margins.items():
        spec = BY_OUTPUT[constraint_output(name)]
        rng = PARAMETER_RANGES[spec.margin_name]
        reason = rng.problem(float(m))
        if reason:
            raise InputError("command line", spec.margin_name, m, reason)
        out[spec.margin_name] = repr(float(m))
    return out


def knockdowns_from_dispersions(
    run_dir: str | Path, constraints: Iterable[str], k: float = 1.0
) -> dict[str, float]:
    """Required margins ``k sigma(g)`` of named constraints from a run's dispersion analysis.

    Parameters
    ----------
    run_dir : str or Path
        A run folder analysed by ``slv-mdao dispersions`` (its ``dispersions/samples.csv``).
    constraints : iterable of str
        Constraint ids or output names.
    k : float
        Number of standard deviations.

    Returns
    -------
    dict
        Constraint output -> margin (the sample standard deviation of its ``g`` over the
        flights that ended normally, times ``k``).
    """
    samples = read_samples(Path(run_dir) / DISPERSIONS_DIR / DISPERSION_SAMPLES_FILE)
    ok = samples["status"] == 0.0
    out = {}
    for name in constraints:
        col = constraint_output(name)
        g = samples[col][ok]
        g = g[np.isfinite(g)]
        out[col] = float(k * np.std(g, ddof=1))
    return out
