"""Timing of the Monte Carlo dispersion analysis (``slv-mdao dispersions``).

Usage::

    python benchmarks/bench_dispersions.py [--samples 2000] [--full 200]

Writes a run folder of the certified optimum (``tests/golden/certified_optimum.json``) in a
temporary folder and times ``run_dispersions`` on it (the whole analysis: the problem's
build and first run, every flight, the CSV of the samples, the summary), then the flights
alone (:class:`~slv_mdao.optimization.dispersions.FlightSampler`), and, for comparison,
``--full`` samples evaluated as full model runs (``set_val`` + ``run_model``, which rebuild
the aerodynamic tables each time). Target: 2,000 samples in at most 10 s.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from slv_mdao.case import load_case
from slv_mdao.data.dispersions import DISPERSIONS
from slv_mdao.optimization.dispersions import (
    FlightSampler,
    problem_at,
    run_dispersions,
    sample_inputs,
)
from slv_mdao.testing import PAPER_CASE, write_run_of

GOLDEN = Path(__file__).resolve().parents[1] / "tests" / "golden" / "certified_optimum.json"


def main() -> None:
    """Run the benchmark and print the times."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--full", type=int, default=200, help="samples as full model runs")
    args = ap.parse_args()
    case = load_case(PAPER_CASE)
    design = json.loads(GOLDEN.read_text())["design"]
    with tempfile.TemporaryDirectory() as tmp:
        folder = write_run_of(Path(tmp), case, design)  # the model's own result, as checked
        problem_at(case, design)  # numba compile and caches out of the timing
        t0 = time.perf_counter()
        summary = run_dispersions(folder, samples=args.samples, seed=1)
        whole = time.perf_counter() - t0
    print(
        f"run_dispersions, {args.samples} samples: {whole:.2f} s "
        f"(P(within the accuracy band) = {summary['probability_within_accuracy_band']:.4f})"
    )
    prob = problem_at(case, design)
    sampler = FlightSampler(prob, case)
    values = sample_inputs(case.dispersions, args.samples, seed=1)
    t0 = time.perf_counter()
    for row in values:
        sampler.fly(row)
    flights = time.perf_counter() - t0
    print(f"flights alone: {flights:.2f} s, {1e3 * flights / args.samples:.3f} ms a sample")
    if args.full:
        t0 = time.perf_counter()
        for row in values[: args.full]:
            for d, v in zip(DISPERSIONS, row, strict=True):
                prob.set_val(d.input, v)
            prob.run_model()
        full = (time.perf_counter() - t0) / args.full
        print(
            f"full model runs: {1e3 * full:.3f} ms a sample "
            f"({args.samples} samples would take {full * args.samples:.1f} s)"
        )


if __name__ == "__main__":
    main()
