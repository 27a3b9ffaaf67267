"""The printed summary of an optimization: best design beside the paper's Table 6."""

from __future__ import annotations

import math
from typing import Any

from slv_mdao.case import MOTOR_VARIABLES, Case, OptimizerSettings
from slv_mdao.data.constraints import BY_OUTPUT
from slv_mdao.post.formatting import format_margin, format_objective

#: Unit column of a motor slot: the value is the motor's id in the catalog.
MOTOR_UNIT = "catalog id"


def summary_rows(best: dict[str, Any], case: Case) -> list[tuple[str, str, float, str | None]]:
    """The summary's table: (quantity, unit, value of this run, key of the paper's value).

    Design variables in the order of the result, with the units of the case's design
    variable table (``case.variables``: one place; ``-`` for a dimensionless one), then the
    vehicle's gross mass, length and third-stage mass.
    """
    rows: list[tuple[str, str, float, str | None]] = []
    for name, val in best["design"].items():
        if name in MOTOR_VARIABLES:
            unit = MOTOR_UNIT
        else:
            var = case.variables.get(name)
            unit = (var.units if var is not None else None) or "-"
        rows.append((name, unit, val, name))
    rows += [
        ("gross mass", "kg", best["gross_mass_kg"], "gross_mass"),
        ("length", "m", best["length_m"], "vehicle_length"),
        ("stage-3 mass", "kg", best["stage3"]["total_mass_kg"], "stage3_total_mass"),
    ]
    return rows


def orbit_line(best: dict[str, Any], case: Case) -> str:
    """The injection orbit; after a flight over the rotating Earth its inclination too."""
    orb = best["orbit"]
    line = (
        f"orbit at injection: {orb['perigee_altitude_m'] / 1e3:.1f} x "
        f"{orb['apogee_altitude_m'] / 1e3:.1f} km, e = {orb['eccentricity']:.4f} "
        f"(target {case.mission['orbit_altitude'] / 1e3:g} km, targets = {case.targets!r})"
    )
    inc = orb.get("inclination_deg")
    if inc is not None and math.isfinite(inc):
        target = case.mission.get("inclination")
        tol = case.mission.get("inclination_tolerance")
        aim = ""
        if target is not None:
            aim = f" (target {target:g}" + (f" +- {tol:g}" if tol is not None else "") + " deg)"
        line += f"; inclination {inc:.2f} deg{aim}"
    return line


def no_feasible_line(result: dict[str, Any]) -> str:
    """One line for a run that found no feasible design: what blocked, and the budget.

    Names the most violated constraint of the run's final point (``result.json``'s
    ``final_point``: the model's last state, not necessarily the least violating design)
    and compares the run's budget with the default one the shipped cases are set up for
    (:class:`slv_mdao.case.OptimizerSettings`).
    """
    default = OptimizerSettings()
    budget = default.pop_size * default.generations
    line = f"no feasible design found in {result['evaluations']} evaluations"
    cons = (result.get("final_point") or {}).get("constraints") or {}
    finite = {k: v for k, v in cons.items() if isinstance(v, (int, float)) and math.isfinite(v)}
    if finite:
        k, g = max(finite.items(), key=lambda kv: kv[1])
        name = f"{BY_OUTPUT[k].id} {BY_OUTPUT[k].label}" if k in BY_OUTPUT else k
        line += f"; the final point misses {name} most (g = {g:+.3g})"
    if result.get("pop_size", 0) * result.get("generations", 0) < budget:
        line += (
            f"; the shipped cases are set up for --pop {default.pop_size} --gen "
            f"{default.generations} ({budget:,} evaluations)"
        )
    return line + "; the final point is in result.json"


def format_summary(result: dict[str, Any], case: Case) -> str:
    """Final summary: best design side by side with the paper's Table 6 / gross mass.

    Every value has its unit; the tightest constraints give their margin ``-g`` (``0``
    for a constraint on its bound); a rotating-Earth case gives the inclination reached.
    """
    paper = case.paper_reference
    lines = [
        f"{result['algorithm']}: {result['evaluations']} evaluations in "
        f"{result['wall_time_s']:.1f} s ({result['time_per_evaluation_ms']:.2f} ms each), "
        f"failed: {sum(result['failed_evaluations'].values())}",
        f"run folder: {result.get('out_dir', '')}",
    ]
    if result.get("evidence_headline"):
        lines.append(
            f"{result['evidence_headline']} ({result['evidence_evaluations']:,} of the "
            "evaluations in the per-pair stage)"
        )
    best = result["best"]
    if best is None:
        lines.append(no_feasible_line(result))
        return "\n".join(lines)
    obj = best["objective"]
    lines.append(f"objective: {obj['name']} = {format_objective(obj['value'], obj['output'])}")
    lines.append(f"{'':<22}{'unit':>11}{'this run':>14}" + (f"{'paper':>12}" if paper else ""))
    for label, unit, val, key in summary_rows(best, case):
        ref = f"{paper.get(key, float('nan')):12.6g}" if paper else ""
        lines.append(f"{label:<22}{unit:>11}{val:14.6g}{ref}")
    lines.append(orbit_line(best, case))
    tight = sorted(best["constraints"].items(), key=lambda kv: -kv[1])[:4]
    lines.append(
        "tightest constraints (margin -g, a fraction of the limit; 0: on its bound): "
        + ", ".join(
            f"{BY_OUTPUT[k].id} {BY_OUTPUT[k].label} {format_margin(v, '+.3g')}"
            if k in BY_OUTPUT
            else f"{k} {format_margin(v, '+.3g')}"
            for k, v in tight
        )
    )
    return "\n".join(lines)
