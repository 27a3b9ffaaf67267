"""The reliability-based design tables of docs/uncertainty.md, "Reliability-based design".

Runs ``slv-mdao optimize CASE --reliability P``
(:func:`slv_mdao.optimization.reliability.optimize_reliable`, the case's own search in
every cycle) on ``cases/paper_guided_600km.toml`` or another
case, or reads the ``reliability.json`` of a finished run (``--summary``), and prints
every cycle (points' reliability indices, gross mass, the verification's P(within the
band) and its 95 % Wilson interval, the modes' failures in the calibration samples, the
fits' quality) and the deterministic and robust designs side by side (mass penalty, the
constraints on their bounds).

Usage: ``python docs/tools/reliability_numbers.py [--case CASE] [--probability P]
[--set NAME=VALUE ...] [--out DIR] [--summary DIR/reliability.json]`` (the paper case:
about 5-9 minutes a cycle on two cores).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from slv_mdao.case import load_case
from slv_mdao.optimization.reliability import format_reliability, optimize_reliable

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "paper_guided_600km.toml"


def cycle_table(summary: dict) -> str:
    """One row per cycle, Markdown."""
    lines = [
        "| cycle | points' beta (B1-B4) | motors | gross mass (kg) | P(within band), verification "
        "(95 %) | calibration failures (B1/B2/B3/B4) | fit R2 (insertion, other) |",
        "|---|---|---|---:|---|---|---|",
    ]
    for row in summary["cycles"]:
        betas = row.get("betas")
        beta = " / ".join(f"{b:.2f}" for b in betas.values()) if betas else "deterministic"
        if row.get("verification") is None:
            lines.append(f"| {row['cycle']} | {beta} | no feasible design | | | | |")
            continue
        v, cal = row["verification"], row["calibration"]
        fails = " / ".join(str(n) for n in cal["mode_failures"].values())
        r2 = ", ".join(f"{x:.2f}" for x in cal["fit_r2"].values())
        lines.append(
            f"| {row['cycle']} | {beta} | {row['motors'][0]} + {row['motors'][1]} | "
            f"{row['gross_mass_kg']:,.1f} | {v['probability_within_band']:.4f} "
            f"({v['wilson95'][0]:.4f}-{v['wilson95'][1]:.4f}) | {fails} of "
            f"{summary['calibration']['samples']} | {r2} |"
        )
    return "\n".join(lines)


def main() -> None:  # pragma: no cover - documentation helper
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(CASE))
    ap.add_argument("--probability", type=float, default=0.997)
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--out", default="runs/reliability-numbers")
    ap.add_argument("--summary", help="a finished run's reliability.json: print it only")
    a = ap.parse_args()
    if a.summary:
        summary = json.loads(Path(a.summary).read_text())
    else:
        case = load_case(a.case).with_overrides(dict(kv.split("=", 1) for kv in a.set))
        summary = optimize_reliable(case, a.probability, a.out, progress=True, overwrite=True)
    print(cycle_table(summary))
    print()
    print(format_reliability(summary))
    print(f"wall time {summary['wall_time_s']:.0f} s")


if __name__ == "__main__":  # pragma: no cover
    main()
