"""A population model's evaluation per design against its kernels' own time, side by side.

One run prints, for the paper case and a population of ``--n`` designs (default 100, the
designs of a GA generation near the certified optimum: each continuous variable moved by
up to +-2 % of its range, the motor pair varied over the catalog's neighbours):

1. the whole model's evaluation (``model.run_solve_nonlinear`` of the population model:
   every discipline, the tables, the flight, the transfers), per design;
2. the kernels' own time inside those same evaluations: the compiled flight kernel of the
   batch (``simulate_kernel_batch``) and the aerodynamic build-up (``aero_tables_batch``
   of the population's changed rows, and ``aero_tables`` should a one-design component
   run), timed by wrapping them for the run, per design, and the build-up's share;
3. their ratio (the model's overhead over its physics) and, beside them, the same design
   evaluated one at a time in the single-design model, per design;
4. numba's thread count and threading layer, the machine's cores and load average, and
   its parallel capacity (what two processes get done at once relative to one).

Medians of ``--repeats`` evaluations (default 7). The machine is shared: CPU times are
printed beside wall times.

Usage: ``python benchmarks/bench_population.py [--n 100] [--repeats 7]``
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import parallel_capacity  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "paper_100kg_600km.toml"
GOLDEN = ROOT / "tests" / "golden" / "certified_optimum.json"


def designs(case, n: int, seed: int = 1) -> list[dict]:
    """``n`` designs near the certified optimum (a late GA generation's spread)."""
    rng = np.random.default_rng(seed)
    best = json.loads(GOLDEN.read_text())["design"]
    out = []
    for _ in range(n):
        d = {}
        for name, var in case.variables.items():
            span = var.upper - var.lower
            d[name] = float(
                np.clip(best[name] + rng.uniform(-0.02, 0.02) * span, var.lower, var.upper)
            )
        for slot, key in (
            ("stage1_motor", "stage1_motor_index"),
            ("stage2_motor", "stage2_motor_index"),
        ):
            ids = [m.id for m in case.candidates[slot]]
            i = ids.index(best[slot]) + int(rng.integers(-1, 2))
            d[key] = int(np.clip(i, 0, len(ids) - 1))
        out.append(d)
    return out


class KernelClock:
    """Wall and CPU time spent in the flight and aerodynamic kernels while it is on.

    ``wall`` and ``cpu`` are both kernels' time, ``aero_wall`` and ``aero_cpu`` the
    aerodynamic build-up's share of it.
    """

    def __init__(self) -> None:
        from slv_mdao.aerodynamics import aero_tables_comp
        from slv_mdao.trajectory import kernel

        self.wall = 0.0
        self.cpu = 0.0
        self.aero_wall = 0.0
        self.aero_cpu = 0.0
        self._targets = [  # (module, kernel, whether it is the aerodynamic build-up)
            (kernel, "simulate_kernel_batch", False),
            (aero_tables_comp, "aero_tables", True),
            (aero_tables_comp, "aero_tables_batch", True),
        ]
        self._saved = []

    def __enter__(self):
        for module, name, aero in self._targets:
            real = getattr(module, name)
            self._saved.append((module, name, real))
            setattr(module, name, self._timed(real, aero))
        return self

    def __exit__(self, *exc) -> None:
        for module, name, real in self._saved:
            setattr(module, name, real)
        self._saved = []

    def _timed(self, real, aero: bool):
        def timed(*args, **kwargs):
            w0, c0 = time.perf_counter(), time.process_time()
            try:
                return real(*args, **kwargs)
            finally:
                wall, cpu = time.perf_counter() - w0, time.process_time() - c0
                self.wall += wall
                self.cpu += cpu
                if aero:
                    self.aero_wall += wall
                    self.aero_cpu += cpu

        return timed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100, help="designs in the population")
    ap.add_argument("--repeats", type=int, default=7, help="evaluations timed (median)")
    a = ap.parse_args()
    import numba

    from slv_mdao.case import load_case
    from slv_mdao.model.batch import BatchEvaluator
    from slv_mdao.model.problem import build_problem
    from slv_mdao.trajectory.warmup import compile_kernels

    compile_kernels()
    case = load_case(CASE)
    pop = designs(case, a.n)
    ref = build_problem(case)
    ref.final_setup()
    ev = BatchEvaluator(ref, lambda n: build_problem(case, n_designs=n), size=a.n)
    ev.evaluate(pop)  # build and warm
    assert ev.population_model, ev.refused
    model_w, model_c, kern_w, kern_c, aero_w, aero_c = [], [], [], [], [], []
    for _ in range(a.repeats):
        # a changed geometry each time, so that the tables are rebuilt as in a GA
        for d in pop:
            d["motor_length"] *= 1.0 + 1e-9
        with KernelClock() as clock:
            w0, c0 = time.perf_counter(), time.process_time()
            out = ev.evaluate(pop)
            model_w.append(time.perf_counter() - w0)
            model_c.append(time.process_time() - c0)
        kern_w.append(clock.wall)
        kern_c.append(clock.cpu)
        aero_w.append(clock.aero_wall)
        aero_c.append(clock.aero_cpu)
    failed = sum(exc is not None for _, exc in out)
    single_w = []
    one = BatchEvaluator(ref, lambda n: build_problem(case, n_designs=n), size=1)
    one.evaluate(pop[:2])
    for _ in range(max(1, a.repeats // 2)):
        w0 = time.perf_counter()
        one.evaluate(pop)
        single_w.append(time.perf_counter() - w0)

    def per(x):
        return 1e3 * statistics.median(x) / a.n

    print(f"bench_population {datetime.date.today().isoformat()}, case {CASE.name}, N = {a.n}")
    print(f"  designs that failed             : {failed} of {a.n}")
    print(f"1. model, per design              : {per(model_w):7.3f} ms wall, ", end="")
    print(f"{per(model_c):.3f} ms CPU")
    print(
        f"2. kernels' own time, per design  : {per(kern_w):7.3f} ms wall, {per(kern_c):.3f} ms CPU"
    )
    print(
        f"   of which aerodynamic tables    : {per(aero_w):7.3f} ms wall, {per(aero_c):.3f} ms CPU"
    )
    ratio_w = statistics.median(model_w) / statistics.median(kern_w)
    ratio_c = statistics.median(model_c) / statistics.median(kern_c)
    print(f"3. model / kernels                : {ratio_w:7.3f} wall, {ratio_c:.3f} CPU")
    print(f"   single-design model, per design: {per(single_w):7.3f} ms wall (design by design)")
    load = os.getloadavg()
    print(
        f"4. numba threads {numba.get_num_threads()} ({numba.threading_layer()}), "
        f"{os.cpu_count()} cores, load {load[0]:.2f}, parallel capacity {parallel_capacity():.2f}"
    )


if __name__ == "__main__":
    main()
