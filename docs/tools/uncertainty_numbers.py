"""Regenerate the numbers and figures of ``docs/uncertainty.md``.

Every number comes from the commands themselves (``slv-mdao dispersions``, ``slv-mdao
optimize --objectives``, ``slv-mdao optimize --set <constraint>_margin=...``) run on
``cases/paper_100kg_600km.toml`` with its own settings (PairNichingGA, 100 x 200, seed 1):

1. the dispersion analysis (2,000 samples, seed 1) of the certified optimum
   (``tests/golden/certified_optimum.json``), from a run folder holding that design;
2. robust designs: knock-downs ``m = k sigma(g)`` of named constraints, sized from step
   1's samples (default: C1, C3 and C5 with ``k = 0.5``; C3 and C5 with ``k = 1``); the
   optimization with them; the dispersion analysis of each optimum (2,000 samples, seed 1);
3. the mass-cost Pareto front (``--objectives gross_mass,cost``).

The run folders go to ``--out`` (default ``runs/uncertainty``); the figures are copied to
``docs/figures/uncertainty_*.png``; the numbers are printed as Markdown. About 10 minutes
on 2 cores (steps 2 and 3 are three paper-size runs of about a minute each, and the
front's GA).

Usage: ``python docs/tools/uncertainty_numbers.py [--out DIR] [--robust IDS:K ...]
[--skip-front]``.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from slv_mdao.cli.main import run_command

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "paper_100kg_600km.toml"
GOLDEN = ROOT / "tests" / "golden" / "certified_optimum.json"
FIGURES = ROOT / "docs" / "figures"


def sensitivities(case, design) -> list[tuple[str, float, float, float, float]]:
    """One-at-a-time +1 sigma of each dispersion: change of V_f, gamma_f, perigee, q_max."""
    import numpy as np

    from slv_mdao.data.dispersions import DISPERSIONS
    from slv_mdao.optimization.dispersions import FlightSampler, problem_at

    sampler = FlightSampler(problem_at(case, design), case)
    nominal = np.array([d.nominal for d in DISPERSIONS])
    base = sampler.fly(nominal)
    rows = []
    for j, d in enumerate(DISPERSIONS):
        row = nominal.copy()
        row[j] += d.default_sigma
        o = sampler.fly(row)
        rows.append(
            (
                d.key,
                o["final_velocity"] - base["final_velocity"],
                o["final_flight_path_angle"] - base["final_flight_path_angle"],
                (o["perigee_altitude"] - base["perigee_altitude"]) / 1e3,
                (o["max_dynamic_pressure"] - base["max_dynamic_pressure"]) / 1e3,
            )
        )
    return sorted(rows, key=lambda r: -abs(r[3]))


def _certified_run(folder: Path) -> Path:
    """A run folder holding the certified optimum as its best design (the model's own result
    at it, as the folder readers require)."""
    from slv_mdao.case import load_case
    from slv_mdao.testing import write_run_of

    return write_run_of(folder, load_case(CASE), json.loads(GOLDEN.read_text())["design"])


def _p(d: dict, key: str) -> str:
    lo, hi = d[f"{key}_95ci"]
    return f"{d[key]:.3f} ({lo:.3f}-{hi:.3f})"


def _row(label: str, d: dict, mass: float) -> str:
    ex = d["probability_of_exceedance"]
    return (
        f"| {label} | {mass:,.1f} | {_p(d, 'probability_within_accuracy_band')} | "
        f"{d['probability_safe_orbit']:.3f} | {d['probability_injection_targets']:.3f} | "
        f"{d['probability_not_short']:.3f} | {ex['c01_final_velocity']:.3f} | "
        f"{ex['c03_axial_load']:.3f} | {ex['c05_dynamic_pressure']:.3f} | "
        f"{ex['c07_flight_path_angle']:.3f} |"
    )


def _robust(out: Path, nominal: Path, knock: tuple[str, ...], k: float, tag: str) -> dict:
    """One robust variant: knock-downs sized from ``nominal``, optimized, dispersed."""
    from slv_mdao.optimization.robust import knockdowns_from_dispersions, margin_overrides

    margins = knockdowns_from_dispersions(nominal, knock, k=k)
    robust = out / f"robust-{tag}"
    argv = ["optimize", CASE, "--out", robust, "--overwrite", "--quiet", "--no-report"]
    for name, v in margin_overrides(margins).items():
        argv += ["--set", f"{name}={v}"]
    try:
        run_command(*argv)
    except SystemExit as exc:
        print(f"robust optimization: {exc}")
    result = json.loads((robust / "result.json").read_text())
    disp = None
    if result["best"] is not None:
        run_command(
            "dispersions", robust, "--samples", "2000", "--seed", "1", "--overwrite", "--quiet"
        )
        disp = json.loads((robust / "dispersions.json").read_text())
        shutil.copy(
            robust / "dispersions" / "perigee_apogee.png",
            FIGURES / f"uncertainty_robust_{tag}_perigee_apogee.png",
        )
    return {"margins": margins, "result": result, "dispersions": disp, "knock": knock, "k": k}


def main() -> None:
    """Run the analyses and print the numbers."""
    from slv_mdao.case import load_case

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/uncertainty")
    ap.add_argument("--skip-front", action="store_true")
    ap.add_argument(
        "--robust",
        action="append",
        metavar="IDS:K",
        help="a robust variant: the constraints knocked down and k (default C1,C3,C5:0.5 "
        "and C3,C5:1)",
    )
    args = ap.parse_args()
    variants = args.robust or ["C1,C3,C5:0.5", "C3,C5:1"]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    FIGURES.mkdir(exist_ok=True)

    nominal = _certified_run(out / "certified")
    run_command(
        "dispersions", nominal, "--samples", "2000", "--seed", "1", "--overwrite", "--quiet"
    )
    d_nom = json.loads((nominal / "dispersions.json").read_text())
    for name in ("perigee_apogee", "injection_histograms", "load_histograms"):
        shutil.copy(nominal / "dispersions" / f"{name}.png", FIGURES / f"uncertainty_{name}.png")
    design = json.loads(GOLDEN.read_text())["design"]
    print("## One-at-a-time sensitivities (+1 sigma) of the certified optimum\n")
    print("| dispersion | dV_f (m/s) | dgamma_f (deg) | dperigee (km) | dq_max (kPa) |")
    print("|---|---:|---:|---:|---:|")
    for key, dv, dg, dp, dq in sensitivities(load_case(CASE), design):
        print(f"| `{key}` | {dv:+.1f} | {dg:+.3f} | {dp:+.1f} | {dq:+.2f} |")
    print()

    m_nom = json.loads(GOLDEN.read_text())["results"]["gross_mass_kg"]
    runs = []
    for i, v in enumerate(variants):
        ids, _, k = v.partition(":")
        knock = tuple(x.strip() for x in ids.split(",") if x.strip())
        runs.append(_robust(out, nominal, knock, float(k or 1.0), str(i + 1)))
    print("## Dispersions of the certified optimum and of the robust optima\n")
    print(
        "| design | gross mass (kg) | P(within the band) (95 %) | P(safe orbit) | "
        "P(C1, C2, C7 met) | P(not short) | P(C1 exceeded) | P(C3) | P(C5) | P(C7) |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    print(_row("certified optimum (nominal)", d_nom, m_nom))
    for r in runs:
        label = f"robust: {', '.join(r['knock'])} knocked down by {r['k']:g} sigma"
        if r["dispersions"] is None:
            print(f"| {label}: no feasible design | | | | | | | | | |")
        else:
            print(_row(label, r["dispersions"], r["result"]["best"]["gross_mass_kg"]))
    print()
    for r in runs:
        res = r["result"]
        print(f"knock-downs {json.dumps(r['margins'])}: {res['evaluations']} evaluations")
        if res["best"] is not None:
            best = res["best"]
            m = best["gross_mass_kg"]
            print(
                f"  optimum: motors {best['design']['stage1_motor']} + "
                f"{best['design']['stage2_motor']}, {m:,.1f} kg "
                f"({100 * (m - m_nom) / m_nom:+.2f} % against {m_nom:,.1f} kg)"
            )
    for label, d in [("certified", d_nom)] + [
        (f"robust {i + 1}", r["dispersions"]) for i, r in enumerate(runs) if r["dispersions"]
    ]:
        inj = d["injection"]

        def pct(key: str, scale: float = 1e-3, inj=inj) -> str:
            s = inj[key]
            return " / ".join(f"{s[p] * scale:,.1f}" for p in ("p2.5", "p50", "p97.5"))

        print(
            f"{label}: perigee 2.5/50/97.5 % {pct('perigee_altitude_m')} km, apogee "
            f"{pct('apogee_altitude_m')} km; nominal in its band: "
            f"{d['nominal_within_accuracy_band']}; "
            f"{d['samples']} samples in {d['wall_time_s']:.2f} s; failed {d['failed_flights']}"
        )
        loads = d["peak_loads"]
        print(
            "  peak loads 2.5/50/97.5 %: "
            + "; ".join(
                f"{k} " + " / ".join(f"{loads[k][p]:,.4g}" for p in ("p2.5", "p50", "p97.5"))
                for k in loads
            )
        )

    if args.skip_front:
        return
    front = out / "front"
    run_command(
        "optimize",
        CASE,
        "--objectives",
        "gross_mass,cost",
        "--out",
        front,
        "--overwrite",
        "--quiet",
    )
    res = json.loads((front / "result.json").read_text())
    shutil.copy(front / "pareto.png", FIGURES / "uncertainty_pareto.png")
    print("\n## Mass-cost front\n")
    print(
        f"{res['front_size']} designs, {res['evaluations']} evaluations of the front's GA, "
        f"{res['wall_time_s']:.0f} s in all"
    )
    print("| gross mass (kg) | total cost (MUSD) | motors |")
    print("|---:|---:|---|")
    for r in res["front"]:
        print(
            f"| {r['gross_mass']:,.1f} | {r['total_cost']:.2f} | "
            f"{r['stage1_motor']} + {r['stage2_motor']} |"
        )
    for name, e in res["ends"].items():
        print(
            f"end {name}: front {e['front_end']:.6g}, single-objective run "
            f"{e['single_objective']:.6g} ({100 * e['relative_difference']:+.4f} %)"
        )


if __name__ == "__main__":
    main()
