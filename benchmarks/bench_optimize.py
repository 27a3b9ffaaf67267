"""Wall time of the paper-size GA run and the time per evaluation, split into parts.

Prints the medians of: one ``run_model`` of the MDF model (the model), each discipline's
``compute``, the driver loop without a recorder, and the driver loop with the
``SqliteRecorder`` (framework and recording), then the paper-size run (100 x 200) unless
``--quick``.

Usage: ``python benchmarks/bench_optimize.py [--quick] [--repeat 200]``
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "paper_100kg_600km.toml"


def median_ms(fn, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="skip the paper-size run")
    ap.add_argument("--repeat", type=int, default=200)
    a = ap.parse_args()
    from slv_mdao.case import load_case
    from slv_mdao.optimize import optimize
    from slv_mdao.problem import build_problem

    case = load_case(CASE)
    prob = build_problem(case)
    prob.run_model()
    rng = np.random.default_rng(0)

    def model():
        prob.set_val("coast2_time", 360 + 40 * rng.random())
        prob.run_model()

    t_model = median_ms(model, a.repeat)
    print(f"run_model (whole MDF model)      : {t_model:7.3f} ms median")
    for name in ("stage1", "stage3", "structure", "mass", "geometry", "aero", "trajectory",
                 "constraints", "cost", "schedule"):
        comp = getattr(prob.model, name)
        print(f"  {name:<30} : {median_ms(comp._solve_nonlinear, a.repeat):7.3f} ms")
    with tempfile.TemporaryDirectory() as d:
        for label, rec in (("driver loop, no recorder", False), ("driver loop + SqliteRecorder",
                                                                  True)):
            from slv_mdao.optimize import make_driver

            drv = make_driver(case, 50, 10, 1, "MixedVariableGA")
            if rec:
                import openmdao.api as om

                drv.add_recorder(om.SqliteRecorder(str(Path(d) / "b.sqlite")))
            p = build_problem(case, driver=drv)
            t0 = time.perf_counter()
            p.run_driver()
            per = 1e3 * (time.perf_counter() - t0) / drv.iter_count
            p.cleanup()
            print(f"{label:<33}: {per:7.3f} ms per evaluation "
                  f"(framework+recording share {100 * (1 - t_model / per):.0f} %)")
        if not a.quick:
            res = optimize(case, pop_size=100, generations=200, seed=1,
                           out_dir=Path(d) / "paper", progress=False)
            print(f"paper-size run 100 x 200          : {res['wall_time_s']:7.1f} s, "
                  f"{res['evaluations']} evaluations, {res['time_per_evaluation_ms']:.2f} ms each"
                  f" (target 60 s: ratio {res['wall_time_s'] / 60:.2f})")


if __name__ == "__main__":
    main()
