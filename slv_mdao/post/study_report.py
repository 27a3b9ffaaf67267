"""The report of a trade study (``study.md``) and of a performance chart (``capability``).

``write_study_report`` reads ``study.json`` of a study folder and writes ``study.md`` with
the figures of :mod:`slv_mdao.post.plots.study`: the gross-mass map over the grid with the
best motor pair as regions, each pair's feasibility edge, and the gross mass against each
varied quantity, one curve per pair.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from slv_mdao.errors import InputError
from slv_mdao.names import (
    STUDY_JSON,
)

#: Units shown for the varied mission fields (SI inside; km for altitudes).
DISPLAY = {
    "payload_mass": ("payload mass", "kg", 1.0),
    "orbit_altitude": ("circular altitude", "km", 1e-3),
    "inclination": ("inclination", "deg", 1.0),
}


def label(name: str) -> tuple[str, str, float]:
    """``(label, unit, scale)`` of a varied field for tables and axes."""
    return DISPLAY.get(name, (name.replace("_", " "), "", 1.0))


def read_study(folder: Path) -> dict[str, Any]:
    """``study.json`` of a study folder.

    Raises
    ------
    InputError
        No readable ``study.json``.
    """
    try:
        return json.loads((Path(folder) / STUDY_JSON).read_text())
    except (OSError, ValueError) as exc:
        raise InputError(
            "command line", "run_dir", str(folder), f"no readable {STUDY_JSON}: {exc}"
        ) from None


def _pair(r: dict[str, Any]) -> str:
    return f"{r['stage1_motor']}+{r['stage2_motor']}" if r.get("feasible") else "-"


def format_study(study: dict[str, Any]) -> str:
    """A table of the study's rows, for the terminal."""
    names = [a["name"] for a in study["axes"]]
    head = [f"{label(n)[0]} [{label(n)[1]}]" for n in names]
    lines = [
        f"study: {study['points_done']}/{study['points']} points, "
        f"{sum(bool(r['feasible']) for r in study['rows'])} feasible, "
        f"{study['evaluations']:,} evaluations, {study['wall_time_s']:.1f} s"
        + (f" -> {study['out_dir']}" if "out_dir" in study else ""),
        "  ".join(f"{h:>22}" for h in head) + f"{'pair':>8}{'gross mass [kg]':>17}  tightest",
    ]
    for r in study["rows"]:
        vals = "  ".join(f"{r[n] * label(n)[2]:>22.6g}" for n in names)
        gm = f"{r['gross_mass_kg']:17,.1f}" if r["feasible"] else f"{'infeasible':>17}"
        tight = ", ".join(r.get("tightest") or {}) if r["feasible"] else r.get("reason", "")
        lines.append(f"{vals}{_pair(r):>8}{gm}  {tight}")
    return "\n".join(lines)
