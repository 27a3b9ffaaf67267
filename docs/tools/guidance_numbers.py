"""Regenerate the closed-loop guidance numbers of docs/trajectory.md and docs/uncertainty.md.

The certified open-loop optimum (``tests/golden/certified_optimum.json``) of
``cases/paper_100kg_600km.toml`` is flown

* open loop, as the paper's case has it (``[guidance] mode = "open_loop"``), and
* closed loop, as ``cases/paper_guided_600km.toml`` has it (``mode = "closed_loop"``, the
  defaults of ``slv_mdao/data/guidance.py``, judged on its orbit, ``targets = "orbit"``:
  the paper-mode C1 of 7,560 m/s at 600 km or above is not met by a circular orbit above
  600 km),

first with single known errors (zero dispersions; +-1 % stage-1 thrust; +0.4 % stage-3
specific impulse), then with the case's default 1-sigma dispersions (``--samples``, default
2,000, seed ``--seed``, default 1), each sample flown by the model's own trajectory
component (:class:`slv_mdao.optimization.dispersions.FlightSampler`). Printed as Markdown:
the orbit of each known error, and P(within the default accuracy band), P(safe orbit) with
their 95 % Wilson intervals, P(the case's injection targets met), the 2.5/50/97.5 %
percentiles of both apses, and the fraction of samples whose stage-3 excess impulse was
beyond what the load-limited steering spends (the other apse above the band while the
insertion apse is in it); the same with the kick's normal-load limit raised
(``--normal-loads``, default 3).

Usage: ``python docs/tools/guidance_numbers.py [--samples N] [--seed S]`` (about 20 s per
1,000 closed-loop samples on one core).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "cases" / "paper_100kg_600km.toml"
GUIDED = ROOT / "cases" / "paper_guided_600km.toml"
GOLDEN = ROOT / "tests" / "golden" / "certified_optimum.json"


def closed_loop_case(folder: Path, normal_load: float | None = None):
    """``cases/paper_guided_600km.toml``, with another ``kick_normal_load`` if given."""
    from slv_mdao.case import load_case

    if normal_load is None:
        return load_case(GUIDED)
    mode = 'mode = "closed_loop"'
    text = GUIDED.read_text()
    if mode not in text:
        raise SystemExit(f"{GUIDED} has no '{mode}' line to add kick_normal_load after")
    text = text.replace(mode, f"{mode}\nkick_normal_load = {normal_load!r}", 1)
    path = folder / f"guided_{normal_load}.toml"
    path.write_text(text)
    return load_case(path)


def fly_table(sampler, rows: np.ndarray) -> dict[str, np.ndarray]:
    """Fly every row of dispersion inputs; the columns of the samples."""
    out: dict[str, list] = {c: [] for c in sampler.columns}
    for row in rows:
        res = sampler.fly(row)
        for c in sampler.columns:
            out[c].append(res[c])
    return {k: np.asarray(v) for k, v in out.items()}


def main() -> None:
    from slv_mdao.case import load_case
    from slv_mdao.data.dispersions import DISPERSIONS
    from slv_mdao.optimization.dispersions import (
        FlightSampler,
        accuracy_band_hits,
        problem_at,
        safe_orbit_hits,
        sample_inputs,
        wilson_interval,
    )
    from slv_mdao.trajectory.guidance import insertion_apses

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument(
        "--normal-loads",
        default="3.0",
        help="comma-separated kick_normal_load values also flown with dispersions "
        "(a what-if: above the paper's C4 limit of 2)",
    )
    args = ap.parse_args()
    loads = [float(v) for v in args.normal_loads.split(",") if v.strip()]

    design = json.loads(GOLDEN.read_text())["design"]
    with tempfile.TemporaryDirectory() as tmp:
        cases = {"open loop": load_case(CASE), "closed loop": closed_loop_case(Path(tmp))}
        for load in loads:
            cases[f"closed loop, kick_normal_load {load:g}"] = closed_loop_case(Path(tmp), load)
        samplers = {k: FlightSampler(problem_at(c, design), c) for k, c in cases.items()}
    index = {d.input: j for j, d in enumerate(DISPERSIONS)}
    nominal = np.array([d.nominal for d in DISPERSIONS])
    errors = {
        "none": {},
        "+1 % stage-1 thrust": {"stage1_thrust_factor": 1.01},
        "-1 % stage-1 thrust": {"stage1_thrust_factor": 0.99},
        "+0.4 % stage-3 Isp": {"stage3_isp_factor": 1.004},
    }
    case0 = cases["open loop"]
    h_t = case0.mission["orbit_altitude"]
    acc = case0.accuracy
    print(
        f"Accuracy band (defaults): target {h_t / 1e3:.0f} km, insertion apse "
        f"+-{acc['insertion_apse'] / 1e3:.0f} km, other apse +-{acc['other_apse'] / 1e3:.0f} km\n"
    )
    print("| known error | guidance | orbit (km) | max n_y | in band |")
    print("|---|---|---|---|---|")
    for label, factors in errors.items():
        row = nominal.copy()
        for name, value in factors.items():
            row[index[name]] = value
        for mode, sampler in list(samplers.items())[:2]:
            r = sampler.fly(row)
            table = {k: np.array([r[k]]) for k in sampler.columns if k != "error"}
            band = bool(accuracy_band_hits(cases[mode], table)[0])
            print(
                f"| {label} | {mode} | {r['perigee_altitude'] / 1e3:.1f} x "
                f"{r['apogee_altitude'] / 1e3:.1f} | {r['max_normal_load_factor']:.2f} | "
                f"{'yes' if band else 'no'} |"
            )

    print(f"\nDefault 1-sigma dispersions, {args.samples} samples, seed {args.seed}:\n")
    print(
        "| guidance | P(within band) (95 %) | P(safe orbit) (95 %) | P(injection targets met) "
        "| insertion apse 2.5/50/97.5 % (km) | other apse 2.5/50/97.5 % (km) | other apse "
        "above band, insertion apse in | mean time per flight (ms) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for mode, sampler in samplers.items():
        case = cases[mode]
        rows = sample_inputs(case.dispersions, args.samples, args.seed)
        t0 = time.perf_counter()
        table = fly_table(sampler, rows)
        per_flight = (time.perf_counter() - t0) / args.samples * 1e3
        n = args.samples
        reached = int(np.sum(table["orbit"]))
        band = accuracy_band_hits(case, table)
        safe = safe_orbit_hits(case, table)
        slo, shi = wilson_interval(int(np.sum(safe)), n)
        blo, bhi = wilson_interval(int(np.sum(band)), n)
        ins, other = insertion_apses(
            table["final_altitude"], table["perigee_altitude"], table["apogee_altitude"]
        )
        ok = np.isfinite(ins) & np.isfinite(other)
        pi = np.percentile(ins[ok], [2.5, 50, 97.5]) / 1e3
        po = np.percentile(other[ok], [2.5, 50, 97.5]) / 1e3
        ins_in = np.abs(ins - h_t) <= acc["insertion_apse"]
        high = np.mean(ins_in & (other - h_t > acc["other_apse"]))
        print(
            f"| {mode} | {np.mean(band):.3f} ({blo:.3f}-{bhi:.3f}) | {np.mean(safe):.3f} "
            f"({slo:.3f}-{shi:.3f}) | {reached / n:.3f} | "
            f"{pi[0]:.0f} / {pi[1]:.0f} / {pi[2]:.0f} | "
            f"{po[0]:.0f} / {po[1]:.0f} / {po[2]:.0f} | {high:.3f} | {per_flight:.1f} |"
        )


if __name__ == "__main__":
    main()
