"""The energy-reserve table of docs/uncertainty.md, "Energy reserves".

For each reserve (``--reserves``, m/s; 0: no G1, G2), runs the guided paper case's own
search (``slv-mdao optimize cases/paper_guided_600km.toml --set
guidance.energy_reserve=R``) and ``slv-mdao dispersions`` of its optimum (2,000 flights,
seed 202, the verification seed of a reliability-based design), and prints one Markdown
row per reserve: motors, gross mass, the optimum's two reserves (G1's and G2's
quantities, m/s), the standard deviation over the dispersed flights of the same two
quantities (each flight's own, predicted at its stage-3 ignition: the spread of the speed
the kick must make up or spend, which a reserve is sized against), P(within the band)
with its 95 % Wilson interval, and the flights that left the band below it and above it
(their other apse, which is where the guided kick's energy shows: short of the target's
energy, or with an excess its load limit could not spend).

Usage: ``python docs/tools/reserve_numbers.py [--reserves 0,60,100] [--out DIR]`` (about
2-4 minutes a reserve on two cores; a run folder already finished is reused).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from slv_mdao.cli.main import run_command

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "paper_guided_600km.toml"
SAMPLES, SEED = 2000, 202


def run_reserve(reserve: float, out: Path) -> dict:
    """Optimize and disperse the guided paper case with ``energy_reserve`` (m/s)."""
    from slv_mdao.case import load_case
    from slv_mdao.optimization.dispersions import judged_apses, read_samples

    out.mkdir(parents=True, exist_ok=True)
    run = out / f"run-{reserve:g}"
    setting = f"guidance.energy_reserve={reserve!r}"
    if not (run / "result.json").is_file():
        run_command(
            "optimize", CASE, "--set", setting, "--out", run, "--no-report", "--quiet",
            "--overwrite",
        )  # fmt: skip
    if not (run / "dispersions.json").is_file():
        run_command("dispersions", run, "--samples", SAMPLES, "--seed", SEED, "--overwrite")
    best = json.loads((run / "result.json").read_text())["best"]
    disp = json.loads((run / "dispersions.json").read_text())
    table = read_samples(run / "dispersions" / "samples.csv")
    case = load_case(run / "case.toml")
    ins, other = judged_apses(table)
    h, band = case.mission["orbit_altitude"], case.accuracy
    ok = np.asarray(table["status"]) == 0.0
    return {
        "reserve": reserve,
        "best": best,
        "dispersions": disp,
        "below": float(np.mean(ok & (other < h - band["other_apse"]))),
        "above": float(np.mean(ok & (other > h + band["other_apse"]))),
        "spread": tuple(
            float(np.std(np.asarray(table[k], dtype=float)[ok]))
            for k in ("kick_short_reserve", "kick_excess_reserve")
        ),
    }


def row(res: dict) -> str:
    """One Markdown row."""
    best, d = res["best"], res["dispersions"]
    motors = f"{best['design']['stage1_motor']} + {best['design']['stage2_motor']}"
    traj = best["trajectory"]
    lo, hi = d["probability_within_accuracy_band_95ci"]
    return (
        f"| {res['reserve']:g} | {motors} | {best['gross_mass_kg']:,.1f} | "
        f"{traj['kick_short_reserve_m_s']:.1f} / {traj['kick_excess_reserve_m_s']:.1f} | "
        f"{res['spread'][0]:.1f} / {res['spread'][1]:.1f} | "
        f"{d['probability_within_accuracy_band']:.4f} ({lo:.4f}-{hi:.4f}) | "
        f"{res['below']:.4f} | {res['above']:.4f} |"
    )


def main() -> None:  # pragma: no cover - documentation helper
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reserves", default="0,60,100", help="energy_reserve values (m/s), commas")
    ap.add_argument("--out", default="runs/reserve-numbers")
    args = ap.parse_args()
    rows = [run_reserve(float(r), Path(args.out)) for r in args.reserves.split(",")]
    print(
        "| energy reserve (m/s) | motors | gross mass (kg) | reserves at the optimum, "
        "short / excess (m/s) | their spread over the flights, 1 sd (m/s) | "
        f"P(within band), {SAMPLES:,} flights, seed {SEED} (95 %) | "
        "other apse below the band | above it |"
    )
    print("|---:|---|---:|---|---|---|---:|---:|")
    for res in rows:
        print(row(res))


if __name__ == "__main__":
    main()
