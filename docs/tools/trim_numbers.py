"""The trim-stage table of docs/uncertainty.md, "A trim stage".

For each velocity budget (0: no ``[trim]`` table), writes the guided paper case
(``cases/paper_guided_600km.toml``) with a ``[trim]`` of that ``delta_v`` (the other
fields at their defaults, :mod:`slv_mdao.data.trim`), runs the case's own search
(``slv-mdao optimize``) and ``slv-mdao dispersions`` of its optimum (2,000 flights, seed
202, the verification seed of a reliability-based design), and prints one Markdown row
per budget: motors, gross mass, the trim stage's mass, P(within the band) with its 95 %
Wilson interval, P(safe orbit) and the budget the flights used.

Usage: ``python docs/tools/trim_numbers.py [--budgets 0,60,150] [--out DIR] [--set
NAME=VALUE]`` (about 2-4 minutes a budget on two cores).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from slv_mdao.cli.main import run_command

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "paper_guided_600km.toml"
SAMPLES, SEED = 2000, 202


def run_budget(delta_v: float, out: Path, sets: tuple[str, ...] = ()) -> dict:
    """Optimize and disperse the guided paper case with a trim stage of ``delta_v`` (m/s).

    ``sets``: ``--set NAME=VALUE`` overrides of the search (``guidance.energy_reserve=0``).
    """
    out.mkdir(parents=True, exist_ok=True)
    case = out / f"guided_trim_{delta_v:g}.toml"
    text = CASE.read_text()
    if delta_v > 0:
        text += f"\n[trim]\ndelta_v = {float(delta_v)!r}\n"
    case.write_text(text)
    run = out / f"run-{delta_v:g}"
    overrides = [a for kv in sets for a in ("--set", kv)]
    run_command("optimize", case, *overrides, "--out", run, "--no-report", "--quiet", "--overwrite")
    run_command("dispersions", run, "--samples", SAMPLES, "--seed", SEED, "--overwrite")
    best = json.loads((run / "result.json").read_text())["best"]
    disp = json.loads((run / "dispersions.json").read_text())
    return {"delta_v": delta_v, "best": best, "dispersions": disp}


def row(res: dict) -> str:
    """One Markdown row."""
    best, d = res["best"], res["dispersions"]
    motors = f"{best['design']['stage1_motor']} + {best['design']['stage2_motor']}"
    trim = best.get("trim") or {}
    lo, hi = d["probability_within_accuracy_band_95ci"]
    spent = d["trim"] or {}
    pct = spent.get("delta_v_used_percentiles_m_s") or {}
    used = (
        f"{pct['50']:.1f} / {pct['90']:.1f} | {spent['probability_budget_spent']:.3f}"
        if pct.get("50") is not None
        else "- | -"
    )
    return (
        f"| {res['delta_v']:g} | {motors} | {best['gross_mass_kg']:,.1f} | "
        f"{trim.get('module_mass_kg', 0.0):.1f} | {d['probability_within_accuracy_band']:.4f} "
        f"({lo:.4f}-{hi:.4f}) | {d['probability_safe_orbit']:.4f} | {used} |"
    )


def main() -> None:  # pragma: no cover - documentation helper
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budgets", default="0,60,150", help="delta_v values (m/s), commas")
    ap.add_argument("--out", default="runs/trim-numbers")
    ap.add_argument("--set", action="append", default=[], help="NAME=VALUE of the search")
    args = ap.parse_args()
    rows = [run_budget(float(b), Path(args.out), tuple(args.set)) for b in args.budgets.split(",")]
    print(
        "| trim budget (m/s) | motors | gross mass (kg) | trim stage (kg) | P(within band), "
        f"{SAMPLES:,} flights, seed {SEED} (95 %) | P(safe orbit) | budget used, median / "
        "90 % (m/s) | P(budget spent) |"
    )
    print("|---:|---|---:|---:|---|---:|---|---:|")
    for res in rows:
        print(row(res))


if __name__ == "__main__":
    main()
