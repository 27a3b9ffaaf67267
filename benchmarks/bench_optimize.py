"""Time per evaluation in the GA loop, split into parts, and the paper-size run.

One run prints, side by side:

1. the parts of one evaluation, measured inside a GA run (PairNichingGA, recording on,
   design by design: the driver's ``batch_mode = 'off'``, one ``run_model`` per design):
   each discipline's ``compute`` (mean per evaluation), the whole model solve (disciplines
   plus OpenMDAO's group/transfer overhead), the recording (driver ``record_iteration``
   with the ``RunRecorder`` write), the driver's desvar/response handling and pymoo;
2. the GA-loop time per evaluation, recording on and off: the median over generations of
   (generation wall time / its evaluations), without instrumentation, then the median of
   ``--repeats`` runs of each, each in a fresh process as a user's run is (alternating; the
   host's speed drifts by tens of per cent within minutes, so one run says little); wall
   and CPU time;
   then the GA loop with a generation evaluated in one ``run_model`` of the population
   model against one ``run_model`` per design, side by side (alternating fresh processes);
   with ``--against REV``, also the GA loop of this code and of commit ``REV`` side by
   side (alternating fresh processes, medians and their ratio);
3. unless ``--quick``: the paper-size run (PairNichingGA 100 x 200, seed 1) through the
   CLI, serially and under ``mpiexec -n 2`` (when ``mpi4py`` and ``petsc4py`` import and
   ``mpiexec`` is on PATH; otherwise the reason it is skipped), side by side: the whole
   command's wall time, the run's own, evaluations, best design, the speed-up and whether
   both runs give the same result; then the machine's parallel capacity (what two
   processes of a fixed CPU-bound job get done at once relative to one), the ceiling of
   any 2-rank speed-up on this machine at this moment;
4. the ratio to the 0.23 ms physics floor (a compact numba model of the same physics);
5. the GA loop on one core in parts (a fresh process, ``NUMBA_NUM_THREADS=1``, CPU per
   evaluation of the generation of median CPU): the kernels, pymoo (and pymoo alone on a
   null problem of the same variables), OpenMDAO's recording, the model around the
   kernels and the rest of the driver; the sum of the parts this project cannot remove
   (kernels, pymoo, recording) against the one-core target, and the same with the kernels
   and the recording split over two cores against the two-core target.

The machine is shared: CPU times (``time.process_time``) are printed next to wall times,
since they do not count the time other jobs take the core.

Usage:
``python benchmarks/bench_optimize.py [--quick] [--loop-pop 50] [--loop-gen 40] [--repeats 5]
[--against REV]``
"""

from __future__ import annotations

import argparse
import datetime
import gc
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import parallel_capacity  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "paper_100kg_600km.toml"
#: Compact numba model of the same physics (seven phases, same step counts), ms.
PHYSICS_FLOOR_MS = 0.23
#: Targets of the GA-loop median per evaluation, recording on: one core, two cores (ms).
TARGET_MS = 0.50
TARGET_2CORE_MS = 0.30


class GenerationClock:
    """pymoo callback: wall and CPU time and evaluation count at each generation."""

    def __init__(self):
        from pymoo.core.callback import Callback

        clock = self

        class _Cb(Callback):
            def notify(self, algorithm):
                clock.marks.append(
                    (time.perf_counter(), time.process_time(), algorithm.evaluator.n_eval)
                )

        self.callback = _Cb()
        self.marks: list[tuple[float, float, int]] = []

    def per_evaluation_ms(self) -> tuple[float, float, float]:
        """(median wall, median CPU, mean wall) ms per evaluation over the generations."""
        wall, cpu = [], []
        for (w0, c0, n0), (w1, c1, n1) in zip(self.marks, self.marks[1:], strict=False):
            if n1 > n0:
                wall.append(1e3 * (w1 - w0) / (n1 - n0))
                cpu.append(1e3 * (c1 - c0) / (n1 - n0))
        (w0, _, n0), (w1, _, n1) = self.marks[0], self.marks[-1]
        return statistics.median(wall), statistics.median(cpu), 1e3 * (w1 - w0) / (n1 - n0)


def ga_run(
    case,
    pop,
    gen,
    record: bool,
    out: Path,
    instrument=None,
    batch_mode=None,
    algorithm="PairNichingGA",
):
    """One PairNichingGA run through the driver; the generation clock and the driver.

    ``batch_mode``: the driver's (``'population'``, the default: a generation in one
    ``run_model`` of the population model; ``'off'``: one ``run_model`` per design).
    """
    from slv_mdao.model.problem import build_problem
    from slv_mdao.optimization.run import make_driver
    from slv_mdao.storage.recorder import RunRecorder

    gc.collect()  # the previous runs' objects would make the collector's passes slower
    clock = GenerationClock()
    drv = make_driver(case, pop, gen, 1, algorithm, clock.callback)
    if batch_mode is not None and hasattr(drv, "batch_mode"):
        drv.batch_mode = batch_mode
    if record:
        drv.add_recorder(RunRecorder(str(out)))
    prob = build_problem(case, driver=drv)
    prob.final_setup()
    if instrument is not None:
        instrument(prob)
    prob.run_driver()
    prob.cleanup()
    return clock, drv


def parts_of_an_evaluation(case, pop, gen, tmp: Path) -> dict[str, float]:
    """Mean CPU ms per evaluation of each part, from an instrumented GA run."""
    from openmdao.core.explicitcomponent import ExplicitComponent

    from slv_mdao.optimization.driver import RobustPymooDriver
    from slv_mdao.storage.recorder import RunRecorder

    acc: dict[str, float] = defaultdict(float)
    clock = time.process_time

    def timed(fn, label):
        def wrapper(*args, **kwargs):
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                acc[label] += clock() - t0

        return wrapper

    def instrument(prob):
        for comp in prob.model.system_iter(recurse=True, typ=ExplicitComponent):
            if comp.pathname != "design":
                comp.compute = timed(comp.compute, "compute " + comp.pathname)
        model = prob.model
        model.run_solve_nonlinear = timed(model.run_solve_nonlinear, "model solve")

    saved = (RobustPymooDriver.record_iteration, RunRecorder.record_iteration_driver)
    RobustPymooDriver.record_iteration = timed(saved[0], "recording (driver)")
    RunRecorder.record_iteration_driver = timed(saved[1], "recording (SQLite write)")
    try:
        t0 = clock()
        # design by design, so that each discipline's compute is one evaluation's
        clk, drv = ga_run(case, pop, gen, True, tmp / "parts.sqlite", instrument, "off")
        total = clock() - t0
    finally:
        RobustPymooDriver.record_iteration, RunRecorder.record_iteration_driver = saved
    n = drv.iter_count
    parts = {k: 1e3 * v / n for k, v in acc.items()}
    parts["whole loop"] = 1e3 * total / n
    return parts


#: Run in a fresh process with a code tree on ``sys.path``: one GA loop (recording on or
#: off); prints the (median wall, median CPU, mean wall) ms per evaluation as JSON.
_LOOP_SCRIPT = """
import json, sys, tempfile
from pathlib import Path
tree, pop, gen, record = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4] == "1"
mode = sys.argv[5] if len(sys.argv) > 5 else None
sys.path[:0] = [tree, tree + "/benchmarks"]
import bench_optimize as b
from slv_mdao.case import load_case
case = load_case(b.CASE)
kw = {} if mode is None else {"batch_mode": mode}
with tempfile.TemporaryDirectory() as d:
    b.ga_run(case, 10, 2, True, Path(d) / "warm.sqlite", **kw)
    clk, drv = b.ga_run(case, pop, gen, record, Path(d) / "run.sqlite", **kw)
batch = getattr(drv, "batch", None)
print(json.dumps([*clk.per_evaluation_ms(), bool(batch and batch.population_model)]))
"""


def loop_in_process(
    tree: Path, pop: int, gen: int, record: bool = True, batch_mode: str | None = None
) -> tuple[float, float, float]:
    """One GA loop of the code in ``tree``, in its own process (as a user's run is).

    (median wall, median CPU, mean wall) ms per evaluation; with ``batch_mode`` also
    whether the run evaluated on a population model (a fourth entry).
    """
    import json

    env = {**os.environ, "OPENMDAO_REPORTS": "0", "PYTHONPATH": str(tree)}
    cmd = [sys.executable, "-c", _LOOP_SCRIPT, str(tree), str(pop), str(gen), str(int(record))]
    if batch_mode is not None:
        cmd.append(batch_mode)
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"{tree}: {(proc.stderr.strip().splitlines() or ['-'])[-1]}")
    values = json.loads(proc.stdout.strip().splitlines()[-1])
    return tuple(values if batch_mode is not None else values[:3])


#: Run in a fresh process (``NUMBA_NUM_THREADS`` set by the caller): one GA loop of the
#: stock MixedVariableGA machinery (its mating and survival, the hashed duplicate check),
#: a generation in one ``run_model``, recording on, every part timed in CPU; prints JSON.
_FLOORS_SCRIPT = """
import json, sys, tempfile, time
from pathlib import Path
tree, pop, gen, ALG = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
sys.path[:0] = [tree, tree + "/benchmarks"]
import bench_optimize as b
from bench_population import KernelClock
from slv_mdao.case import load_case
from slv_mdao.model.batch import BatchEvaluator
from slv_mdao.optimization.driver import RobustPymooDriver
from slv_mdao.storage.recorder import RunRecorder
case = load_case(b.CASE)
acc = {"evaluation": 0.0, "model": 0.0, "recording": 0.0}
def timed(fn, label):
    def wrapper(*args, **kwargs):
        t0 = time.process_time()
        try:
            return fn(*args, **kwargs)
        finally:
            acc[label] += time.process_time() - t0
    return wrapper
saved = (RobustPymooDriver.evaluate_generation, BatchEvaluator.evaluate,
         RunRecorder.record_iteration_driver)
kc = KernelClock()
snaps = []  # at each generation's end: CPU, the parts so far, evaluations
class Clock(b.GenerationClock):
    def __init__(self):
        super().__init__()
        from pymoo.core.callback import Callback
        class Snap(Callback):
            def notify(self, algorithm):
                snaps.append((time.process_time(), dict(acc), kc.cpu,
                              algorithm.evaluator.n_eval))
        self.callback = Snap()
with tempfile.TemporaryDirectory() as d:
    b.ga_run(case, 10, 2, True, Path(d) / "warm.sqlite", algorithm="MixedVariableGA")
    RobustPymooDriver.evaluate_generation = timed(saved[0], "evaluation")
    BatchEvaluator.evaluate = timed(saved[1], "model")
    RunRecorder.record_iteration_driver = timed(saved[2], "recording")
    b.GenerationClock = Clock
    with kc:
        b.ga_run(case, pop, gen, True, Path(d) / "run.sqlite", algorithm=ALG)
# per generation (the set-up before the first generation's end left out), then the
# generation of median CPU per evaluation: the GA-loop figure of section 2, in parts
gens = []
for (c0, a0, k0, n0), (c1, a1, k1, n1) in zip(snaps, snaps[1:]):
    if n1 > n0:
        g = {k: 1e3 * (a1[k] - a0[k]) / (n1 - n0) for k in acc}
        g.update(total=1e3 * (c1 - c0) / (n1 - n0), kernels=1e3 * (k1 - k0) / (n1 - n0))
        gens.append(g)
gens.sort(key=lambda g: g["total"])
ms = dict(gens[len(gens) // 2])
# pymoo alone: the same machinery on a null problem of the case's variables
import numpy as np
from pymoo.core.mixed import MixedVariableGA
from pymoo.core.problem import Problem
from pymoo.core.variable import Integer, Real
from pymoo.optimize import minimize
from slv_mdao.adapter import hashed_duplicate_settings
n_g = len(case.constraint_names)
variables = {k: Real(bounds=(v.lower, v.upper)) for k, v in case.variables.items()}
variables.update({k: Integer(bounds=(0, len(c) - 1)) for k, c in case.candidates.items()})
class Null(Problem):
    def __init__(self):
        super().__init__(vars=variables, n_obj=1, n_ieq_constr=n_g)
        self.rng = np.random.default_rng(1)
    def _evaluate(self, X, out, *args, **kwargs):
        out["F"] = self.rng.random(len(X))
        out["G"] = self.rng.random((len(X), n_g)) - 0.9
t0 = time.process_time()
res = minimize(Null(), MixedVariableGA(pop_size=pop, **hashed_duplicate_settings()),
               ("n_gen", gen), seed=1)
ms["pymoo_null"] = 1e3 * (time.process_time() - t0) / res.algorithm.evaluator.n_eval
print(json.dumps(ms))
"""


def floors(pop: int, gen: int, algorithm: str = "MixedVariableGA") -> None:
    """Section 5: the parts of the GA loop that are not the project's, on one core.

    A fresh process with ``NUMBA_NUM_THREADS=1`` runs the stock ``MixedVariableGA``
    machinery through the driver (a generation in one ``run_model``, recording on) and
    times, in CPU per evaluation: the flight and aerodynamic kernels, the model around them,
    the recording (OpenMDAO's ``record_iteration`` into the run's SQLite file), the rest of
    the driver's evaluation, and pymoo (everything outside the evaluation: mating,
    survival, duplicate elimination, its population bookkeeping), and beside it the same
    machinery alone on a null problem of the case's variables (random objective and
    constraints, a tenth of them satisfied). The kernels, pymoo and
    OpenMDAO's recording are each a floor no change of this project removes (the compiled
    physics; pymoo's machinery, which stays the search; each design recorded as its own
    driver case in OpenMDAO's format); their sum is the least one core can do.
    """
    import json

    env = {**os.environ, "OPENMDAO_REPORTS": "0", "PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1"}
    cmd = [sys.executable, "-c", _FLOORS_SCRIPT, str(ROOT), str(pop), str(gen), algorithm]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    if proc.returncode != 0:
        print(f"\n5. floors: failed ({(proc.stderr.strip().splitlines() or ['-'])[-1]})")
        return
    ms = json.loads(proc.stdout.strip().splitlines()[-1])
    pymoo = ms["total"] - ms["evaluation"]
    model_rest = ms["model"] - ms["kernels"]
    driver_rest = ms["evaluation"] - ms["model"] - ms["recording"]
    floor = ms["kernels"] + pymoo + ms["recording"]
    print(
        f"\n5. floors on one core ({algorithm} {pop} x {gen}, a generation in one "
        "run_model, recording on, NUMBA_NUM_THREADS=1, CPU ms per evaluation of the "
        "generation of median CPU)"
    )
    rows = (
        ("kernels (flight, aerodynamics)", ms["kernels"]),
        ("pymoo (outside the evaluation)", pymoo),
        ("  pymoo alone, null problem", ms["pymoo_null"]),
        ("recording (OpenMDAO + SQLite)", ms["recording"]),
        ("model around the kernels", model_rest),
        ("driver (the rest)", driver_rest),
        ("whole loop", ms["total"]),
    )
    for label, t in rows:
        print(f"  {label:<31} : {t:7.3f}")
    print(f"  whole loop / one-core target    : {ms['total'] / TARGET_MS:7.2f}")
    print(
        f"  kernels + pymoo + recording     : {floor:7.3f}  (one-core target "
        f"{TARGET_MS:.2f}: {'below' if floor <= TARGET_MS else 'ABOVE'} it)"
    )
    # two cores: the kernels split over both (prange or two ranks); pymoo runs whole on
    # every rank, each rank records its own half
    two = ms["kernels"] / 2 + pymoo + ms["recording"] / 2
    verdict = "below" if two <= TARGET_2CORE_MS else "ABOVE"
    print(
        f"  the same on two cores           : {two:7.3f}  (kernels and recording halved, pymoo "
        f"whole on each rank; two-core target {TARGET_2CORE_MS:.2f}: {verdict} it)"
    )


def batch_against_design_by_design(pop: int, gen: int, repeats: int) -> None:
    """Section 2c: the GA loop with a generation in one run_model against one per design.

    Alternating fresh processes, recording on; the medians and their ratio, and whether the
    model took a population (it falls back to design by design when it cannot).
    """
    runs: dict[str, list[tuple]] = {"population": [], "off": []}
    for _ in range(repeats):
        for mode in runs:
            runs[mode].append(loop_in_process(ROOT, pop, gen, True, mode))
    print(
        f"\n2c. a generation in one run_model ('population') against one run_model per "
        f"design ('off'): GA loop, recording on, ms per evaluation, {repeats} alternating "
        "runs each, fresh processes"
    )
    med = {}
    for mode, rs in runs.items():
        med[mode] = (statistics.median(r[0] for r in rs), statistics.median(r[1] for r in rs))
        used = "population model" if all(r[3] for r in rs) else "design by design"
        print(
            f"  {mode:<31} : {med[mode][0]:7.3f} wall, {med[mode][1]:.3f} CPU ({used}; "
            f"runs: {', '.join(f'{r[0]:.3f}' for r in rs)})"
        )
    print(
        f"  population / off                : {med['population'][0] / med['off'][0]:7.3f} "
        f"wall, {med['population'][1] / med['off'][1]:.3f} CPU"
    )


def against(rev: str, tmp: Path, pop: int, gen: int, repeats: int) -> None:
    """Section 2b: this code against the commit ``rev``, alternating fresh processes.

    The host's speed drifts by tens of per cent within minutes; alternating runs of the two
    code versions, each in a fresh process, put both under the same drift, and the ratio of
    their medians is the change. ``rev``'s tree is exported with ``git archive``; it must
    have ``benchmarks/bench_optimize.ga_run`` (every commit since the benchmark has it).
    """
    tree = tmp / f"rev-{rev}"
    tree.mkdir()
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", rev], capture_output=True, check=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(tree)], input=archive, check=True)
    trees = {"this code": ROOT, rev: tree}
    runs: dict[str, list[float]] = {label: [] for label in trees}
    for _ in range(repeats):
        for label, path in trees.items():
            runs[label].append(loop_in_process(path, pop, gen)[1])
    print(
        f"\n2b. against {rev} (GA loop, recording on, CPU ms per evaluation, {repeats} "
        "alternating runs each, fresh processes)"
    )
    med = {label: statistics.median(r) for label, r in runs.items()}
    for label, r in runs.items():
        print(f"  {label:<31} : {med[label]:7.3f} (runs: {', '.join(f'{x:.3f}' for x in r)})")
    print(f"  this code / {rev:<19} : {med['this code'] / med[rev]:7.3f}")


def mpi_missing() -> str | None:
    """Why the MPI leg cannot run here, or None."""
    missing = []
    for mod in ("mpi4py", "petsc4py"):
        try:
            __import__(mod)
        except ImportError:
            missing.append(mod)
    mpiexec = shutil.which("mpiexec")
    if missing or mpiexec is None:
        return ", ".join(
            [f"{m} does not import" for m in missing] + (["no mpiexec"] * (not mpiexec))
        )
    return None


def cli_run(tmp: Path, ranks: int) -> dict | str:
    """The paper-size run through the CLI, serial (ranks 1) or under ``mpiexec -n ranks``.

    Returns the run's ``result.json`` with ``process_wall_s`` (the whole command, start-up
    included), or the reason it failed.
    """
    import json

    exe = str(Path(sys.executable).with_name("slv-mdao"))
    cmd = []
    if ranks > 1:
        cmd = [shutil.which("mpiexec")]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            cmd.append("--allow-run-as-root")
        cmd += ["-n", str(ranks)]
    out = tmp / f"paper-{ranks}"
    cmd += [exe, "optimize", str(CASE), "--pop", "100", "--gen", "200", "--seed", "1"]
    cmd += ["--out", str(out), "--quiet", "--no-report"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        return f"exit {proc.returncode}: " + (proc.stderr.strip().splitlines() or ["-"])[-1]
    res = json.loads((out / "result.json").read_text())
    res["process_wall_s"] = wall
    return res


def paper_runs(tmp: Path) -> None:
    """Section 3: the paper-size run serial and on 2 ranks, side by side, and the ratios."""
    from slv_mdao.names import MOTOR_SLOTS

    why = mpi_missing()
    runs = {"serial": cli_run(tmp, 1)}
    runs["2 ranks"] = cli_run(tmp, 2) if why is None else f"skipped ({why})"
    print("\n3. paper-size run (PairNichingGA 100 x 200, seed 1, `slv-mdao optimize`)")
    for label, res in runs.items():
        if isinstance(res, str):
            print(f"  {label:<31} : {res}")
            continue
        design = (res.get("best") or {}).get("design", {})
        motors = " + ".join(str(design.get(slot, "?")) for slot in MOTOR_SLOTS)
        print(
            f"  {label:<31} : {res['process_wall_s']:7.1f} s wall (command), "
            f"{res['wall_time_s']:.1f} s in the run, {res['evaluations']} evaluations, "
            f"best {res.get('best_objective', float('nan')):.2f} kg, motors {motors}"
        )
    a, b = runs["serial"], runs["2 ranks"]
    if isinstance(a, dict) and isinstance(b, dict):
        same = a["best"] == b["best"] and a["evaluations"] == b["evaluations"]
        print(
            f"  speed-up on 2 ranks             : {a['process_wall_s'] / b['process_wall_s']:.2f}"
            f" (command), {a['wall_time_s'] / b['wall_time_s']:.2f} (in the run); "
            f"same result: {'yes' if same else 'NO'}"
        )
    print(f"  machine's parallel capacity     : {parallel_capacity():.2f} (2.00 = two free cores)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the paper-size and MPI runs")
    ap.add_argument("--loop-pop", type=int, default=50, help="population of the loop runs")
    ap.add_argument("--loop-gen", type=int, default=40, help="generations of the loop runs")
    ap.add_argument(
        "--repeats", type=int, default=5, help="GA-loop runs of each kind (median reported)"
    )
    ap.add_argument(
        "--against", metavar="REV", help="also time the GA loop of commit REV, alternating"
    )
    a = ap.parse_args()
    from slv_mdao.case import load_case

    case = load_case(CASE)
    print(f"bench_optimize {datetime.date.today().isoformat()}, case {CASE.name}")
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        ga_run(case, 10, 2, True, tmp / "warm.sqlite")  # compile and warm the caches

        parts = parts_of_an_evaluation(case, a.loop_pop, a.loop_gen, tmp)
        comps = {k[len("compute ") :]: v for k, v in parts.items() if k.startswith("compute ")}
        t_comps = sum(comps.values())
        print(
            f"\n1. parts of one evaluation (PairNichingGA {a.loop_pop} x {a.loop_gen}, "
            "recording on, CPU ms, mean per evaluation; design by design, batch_mode 'off')"
        )
        for name, t in sorted(comps.items(), key=lambda kv: -kv[1]):
            print(f"  {name:<31} : {t:7.3f}")
        print(f"  sum of the disciplines' compute : {t_comps:7.3f}")
        solve = parts["model solve"]
        rec = parts["recording (driver)"]
        print(f"  model solve (+ group overhead)  : {solve:7.3f}  ({solve - t_comps:.3f} overhead)")
        print(
            f"  recording                       : {rec:7.3f}  (SQLite write "
            f"{parts['recording (SQLite write)']:.3f})"
        )
        rest = parts["whole loop"] - solve - rec
        print(f"  driver + pymoo (the rest)       : {rest:7.3f}")
        print(f"  whole loop                      : {parts['whole loop']:7.3f}")

        runs: dict[str, list[tuple[float, float, float]]] = {
            "recording on": [],
            "recording off": [],
        }
        for _ in range(a.repeats):  # alternating, so that a slow spell of the host hits both
            for label, record in (("recording on", True), ("recording off", False)):
                runs[label].append(loop_in_process(ROOT, a.loop_pop, a.loop_gen, record))
        loop = {
            label: tuple(statistics.median(r[i] for r in rs) for i in range(3))
            for label, rs in runs.items()
        }
        print(
            f"\n2. GA loop per evaluation (median over generations, then the median of "
            f"{a.repeats} runs, each in a fresh process; no instrumentation)"
        )
        for label, (wall, cpu, _mean) in loop.items():
            spread = ", ".join(f"{r[0]:.3f}" for r in runs[label])
            print(f"  {label:<31} : {wall:7.3f} ms wall, {cpu:.3f} ms CPU (runs: {spread})")
        on_wall, on_cpu, _ = loop["recording on"]
        print(
            f"  recording costs                 : {on_wall - loop['recording off'][0]:7.3f} ms "
            "wall per evaluation"
        )
        print(
            f"  target {TARGET_MS:.2f} ms (recording on)    : ratio {on_wall / TARGET_MS:.2f} "
            f"wall, {on_cpu / TARGET_MS:.2f} CPU"
        )

        batch_against_design_by_design(a.loop_pop, a.loop_gen, a.repeats)
        if a.against:
            against(a.against, tmp, a.loop_pop, a.loop_gen, a.repeats)
        if a.quick:
            print("\n3. paper-size runs, serial and on 2 ranks: skipped (--quick)")
        else:
            paper_runs(tmp)
        print(
            f"\n4. physics floor {PHYSICS_FLOOR_MS} ms             : GA loop / floor "
            f"{on_wall / PHYSICS_FLOOR_MS:.1f} (wall), {on_cpu / PHYSICS_FLOOR_MS:.1f} (CPU)"
        )
        floors(a.loop_pop, a.loop_gen, "PairNichingGA")


if __name__ == "__main__":
    main()
