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
[--set NAME=VALUE ...] [--out DIR] [--summary DIR/reliability.json] [--cycles DIR]``
(``--cycles``: the table of the cycles a run in ``DIR`` has finished, from their folders,
for a run still going or stopped) (the paper case:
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
        "(95 %) | calibration failures (B1/B2/B3/B4) | fit R2 (insertion, other; short, excess "
        "reserve) |",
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


def cycles_so_far(out: Path) -> dict:
    """The rows :func:`cycle_table` prints, from the cycle folders of a run in ``out``.

    For a run still going (or stopped) that has no ``reliability.json`` yet: each finished
    cycle's points (``[reliability.points]`` of its ``case.toml``; beta is each point's
    distance from the mean), optimum (``result.json``), verification
    (``dispersions.json``) and calibration (``calibration.csv``, judged and fitted as the
    run does). A cycle folder with a result but no verification had no feasible design;
    the last folder without a result, or with the result of a search stopped part-way
    (``"status": "interrupted"``), is the cycle still running or stopped, and is left out.
    """
    import math

    from slv_mdao.names import (
        CASE_FILE,
        DISPERSIONS_FILE,
        RELIABILITY_CALIBRATION_FILE,
        RELIABILITY_CYCLE_DIR,
        RESULT_FILE,
    )
    from slv_mdao.optimization.dispersions import read_samples
    from slv_mdao.optimization.reliability import calibration_summary

    rows, k, samples = [], 0, 0
    while (folder := out / RELIABILITY_CYCLE_DIR.format(k=k)).is_dir():
        if not (folder / RESULT_FILE).exists():
            break
        case = load_case(folder / CASE_FILE)
        pts = case.reliability.get("points")
        betas = (
            {m: math.sqrt(sum(v * v for v in p.values())) for m, p in pts.items()} if pts else None
        )
        row = {"cycle": k, "betas": betas, "verification": None}
        result = json.loads((folder / RESULT_FILE).read_text())
        if result.get("status") == "interrupted":
            break  # stopped in its search (Ctrl-C, a kill): not a cycle's answer
        best = result.get("best")
        disp = folder / DISPERSIONS_FILE
        cal = folder / RELIABILITY_CALIBRATION_FILE
        if best and best.get("feasible", True) and not cal.exists():
            break  # verified or being verified, not yet calibrated: still running
        if best and best.get("feasible", True) and disp.exists():
            d = json.loads(disp.read_text())
            table = read_samples(cal)
            samples = len(table["status"])
            row.update(
                motors=[best["design"]["stage1_motor"], best["design"]["stage2_motor"]],
                gross_mass_kg=best["gross_mass_kg"],
                verification={
                    "probability_within_band": d["probability_within_accuracy_band"],
                    "wilson95": d["probability_within_accuracy_band_95ci"],
                },
                calibration=calibration_summary(case, table)[0],
            )
        rows.append(row)
        k += 1
    return {"cycles": rows, "calibration": {"samples": samples}}


def main() -> None:  # pragma: no cover - documentation helper
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(CASE))
    ap.add_argument("--probability", type=float, default=0.997)
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--out", default="runs/reliability-numbers")
    ap.add_argument("--summary", help="a finished run's reliability.json: print it only")
    ap.add_argument(
        "--cycles", metavar="DIR", help="a run still going: the table of its finished cycles"
    )
    a = ap.parse_args()
    if a.cycles:
        print(cycle_table(cycles_so_far(Path(a.cycles))))
        return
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
