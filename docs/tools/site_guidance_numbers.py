"""The table of docs/uncertainty.md, "Guidance over the rotating Earth": open and closed loop.

For each rotating-Earth case (Alcântara due east, the sun-synchronous orbit from
Vandenberg) and each of :data:`RUNS` (open loop, closed loop, closed loop with a trim stage
of 150 m/s, the budget of docs/uncertainty.md "A trim stage"), runs the case's own search
(``slv-mdao optimize CASE --set guidance.mode=MODE``; with a trim stage, of a copy of the
case with ``[trim] delta_v``) and ``slv-mdao dispersions`` of its optimum (2,000 flights,
seed 2), then prints one Markdown row per run: motors, gross mass, the nominal injection
orbit, P(within the accuracy band) with its 95 % Wilson interval, P(safe orbit), and how
the flights outside the band left it (the insertion apse outside its band, the other apse
below or above its band, the inclination outside its band; a flight may count in several).

Usage: ``python docs/tools/site_guidance_numbers.py [--cases alcantara,sso] [--out DIR]
[--set NAME=VALUE ...]``
(about 3-5 minutes a run on two cores; a run folder already finished is reused).
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

from slv_mdao.cli.main import run_command

ROOT = Path(__file__).resolve().parents[2]
CASES = {
    "alcantara": ROOT / "cases" / "alcantara_600km_equatorial.toml",
    "sso": ROOT / "cases" / "sso_600km_midlatitude.toml",
}
#: (guidance mode, trim-stage budget in m/s, 0: none) of each run
RUNS = (("open_loop", 0.0), ("closed_loop", 0.0), ("closed_loop", 150.0))
SAMPLES, SEED = 2000, 2


def run(name: str, mode: str, trim: float, out: Path, sets: tuple[str, ...] = ()) -> dict:
    """Optimize and disperse case ``name`` flown with guidance ``mode`` and trim budget.

    ``sets``: more ``--set NAME=VALUE`` overrides of the search (``guidance.energy_reserve=0``).
    """
    folder = out / (f"{name}-{mode}" + (f"-trim{trim:g}" if trim else ""))
    case = CASES[name]
    if trim:  # the case with a [trim] table of that budget (the other fields' defaults)
        out.mkdir(parents=True, exist_ok=True)
        case = out / f"{case.stem}-trim{trim:g}.toml"
        case.write_text(CASES[name].read_text() + f"\n[trim]\ndelta_v = {float(trim)!r}\n")
    if not (folder / "result.json").is_file():
        run_command(
            "optimize", case, "--set", f"guidance.mode={mode}",
            *(a for kv in sets for a in ("--set", kv)), "--out", folder,
            "--no-report", "--quiet", "--overwrite",
        )  # fmt: skip
    if not (folder / "dispersions.json").is_file():
        run_command("dispersions", folder, "--samples", SAMPLES, "--seed", SEED, "--overwrite")
    result = json.loads((folder / "result.json").read_text())
    disp = json.loads((folder / "dispersions.json").read_text())
    with open(folder / "dispersions" / "samples.csv", newline="") as fh:
        samples = list(csv.DictReader(fh))
    return {
        "name": name,
        "mode": mode,
        "trim": trim,
        "result": result,
        "dispersions": disp,
        "samples": samples,
    }


def ways_out(res: dict) -> dict[str, float]:
    """Fractions of the flights with each apse (and the inclination) outside its band.

    The apses each flight is judged on (after the trim stage's burns, with one:
    :func:`~slv_mdao.optimization.dispersions.judged_apses`); a flight that did not end
    normally counts as outside at the insertion apse.
    """
    from slv_mdao.optimization.dispersions import judged_apses

    band = res["dispersions"]["accuracy_band"]
    h = band["target_altitude_m"]
    rows = res["samples"]
    table = {
        key: np.array([float(r[key]) if r[key] not in ("", "nan") else np.nan for r in rows])
        for key in rows[0]
        if key not in ("error",)
    }
    ins, other = judged_apses(table)
    lost = (table["status"] != 0.0) | ~np.isfinite(ins) | ~np.isfinite(other)
    return {
        "insertion": float(np.mean(lost | (np.abs(ins - h) > band["insertion_apse"]))),
        "below": float(np.mean(~lost & (other < h - band["other_apse"]))),
        "above": float(np.mean(~lost & (other > h + band["other_apse"]))),
        "inclination": float(np.mean(~(np.abs(table["inclination_error"]) <= band["inclination"]))),
    }


def row(res: dict) -> str:
    """One Markdown row."""
    best, d = res["result"]["best"], res["dispersions"]
    motors = f"{best['design']['stage1_motor']} + {best['design']['stage2_motor']}"
    orbit = best["orbit"]
    lo, hi = d["probability_within_accuracy_band_95ci"]
    w = ways_out(res)
    return (
        f"| {res['name']} | {res['mode'].replace('_', ' ')} | {res['trim']:g} | {motors} | "
        f"{best['gross_mass_kg']:,.1f} | {orbit['perigee_altitude_m'] / 1e3:.1f} x "
        f"{orbit['apogee_altitude_m'] / 1e3:.1f}, {orbit['inclination_deg']:.2f} deg | "
        f"{d['probability_within_accuracy_band']:.4f} ({lo:.4f}-{hi:.4f}) | "
        f"{d['probability_safe_orbit']:.4f} | {w['insertion']:.3f} / {w['below']:.3f} / "
        f"{w['above']:.3f} / {w['inclination']:.3f} |"
    )


def main() -> None:  # pragma: no cover - documentation helper
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES), help="case names, commas")
    ap.add_argument("--out", default="runs/site-guidance-numbers")
    ap.add_argument("--set", action="append", default=[], help="NAME=VALUE of the search")
    args = ap.parse_args()
    out, sets = Path(args.out), tuple(args.set)
    rows = [run(n, m, dv, out, sets) for n in args.cases.split(",") for m, dv in RUNS]
    print(
        "| case | guidance | trim (m/s) | motors | gross mass (kg) | nominal orbit (km, inc.) | "
        f"P(within band), {SAMPLES:,} flights, seed {SEED} (95 %) | P(safe orbit) | "
        "outside: insertion apse / other apse below / other apse above / inclination |"
    )
    print("|---|---|---:|---|---:|---|---|---:|---|")
    for res in rows:
        print(row(res))


if __name__ == "__main__":
    main()
