"""Wall time of the certificate (``slv-mdao enumerate``): serial, a 2-process pool, 2 MPI ranks.

Runs the same certificate three ways, each as its own ``slv-mdao`` command (so each pays
the same start-up): one worker, ``--workers 2``, and ``mpiexec -n 2`` (skipped when
``mpi4py`` or ``mpiexec`` is missing). Prints the wall times (medians over ``--repeat``
runs) and the speed-ups side by side, and checks that the three certificates are the
same (timings aside).

The paper's full certificate (21 pairs, 6 starts each, GA screening of 2,000 evaluations)
takes about 20 minutes serially on one core; ``--starts``, ``--ga-budget``, ``--maxiter``
and ``--stage2`` reduce it for a quick comparison.

Usage: ``python benchmarks/bench_enumerate.py [--starts 6] [--ga-budget 2000]
[--maxiter 200] [--stage2 22,23,24] [--repeat 1]``
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import parallel_capacity  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "paper_100kg_600km.toml"
BIN = Path(sys.executable).parent
#: certificate fields that depend on the clock, the command line or the folder
VOLATILE = {"wall_time_s", "command", "out_dir"}


def mpiexec() -> list[str] | None:
    """The mpiexec command for 2 ranks, or None without mpi4py/mpiexec."""
    try:
        import mpi4py  # noqa: F401
    except ImportError:
        return None
    exe = shutil.which("mpiexec", path=str(BIN)) or shutil.which("mpiexec")
    if exe is None:
        return None
    cmd = [exe, "-n", "2", "--oversubscribe"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.insert(1, "--allow-run-as-root")
    return cmd


def normalized(path: Path) -> dict:
    cert = json.loads(path.read_text())
    for k in VOLATILE:
        cert.pop(k, None)
    for e in cert["pairs"]:
        e.pop("wall_time_s", None)
    if cert.get("best"):
        cert["best"].pop("wall_time_s", None)
    return cert


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--starts", type=int, default=6)
    ap.add_argument("--ga-budget", type=int, default=2000)
    ap.add_argument("--maxiter", type=int, default=200)
    ap.add_argument("--stage2", default=None, help="stage-2 candidates, e.g. 22,23,24")
    ap.add_argument("--repeat", type=int, default=1)
    a = ap.parse_args()
    env = dict(os.environ, OPENMDAO_REPORTS="0", MPLBACKEND="Agg")
    tmp = Path(tempfile.mkdtemp(prefix="bench_enumerate_"))
    case = CASE
    if a.stage2:
        text = CASE.read_text().replace(
            "stage2_candidates = [21, 22, 23, 24, 25, 26, 27]",
            f"stage2_candidates = [{a.stage2}]",
        )
        case = tmp / CASE.name
        case.write_text(text)
    flags = [
        "--starts",
        str(a.starts),
        "--ga-budget",
        str(a.ga_budget),
        "--maxiter",
        str(a.maxiter),
        "--quiet",
    ]
    cli = [str(BIN / "slv-mdao"), "enumerate", str(case)]
    modes = {
        "serial (1 worker)": ([], ["--workers", "1"]),
        "pool (2 workers)": ([], ["--workers", "2"]),
    }
    mpi = mpiexec()
    if mpi is not None:
        modes["mpiexec -n 2"] = (mpi, ["--workers", "1"])
    times: dict[str, list[float]] = {m: [] for m in modes}
    certs = {}
    for r in range(a.repeat):
        for mode, (prefix, extra) in modes.items():
            out = tmp / f"{len(certs)}-{r}"
            cmd = prefix + cli + ["--out", str(out)] + flags + extra
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
            times[mode].append(time.perf_counter() - t0)
            certs.setdefault(mode, normalized(out / "certificate.json"))
            print(f"  {mode:18s} run {r + 1}: {times[mode][-1]:7.1f} s", flush=True)
    ref = certs["serial (1 worker)"]
    pairs = len(ref["pairs"])
    print(
        f"\ncertificate of {case.name}: {pairs} pairs, {a.starts} starts, GA {a.ga_budget}, "
        f"maxiter {a.maxiter}; {ref['evaluations']:,} evaluations; median of {a.repeat}; "
        f"{os.cpu_count()} cores"
    )
    print(f"{'mode':20s} {'wall s':>9s} {'speed-up':>9s}  same certificate")
    t_ref = statistics.median(times["serial (1 worker)"])
    for mode, ts in times.items():
        t = statistics.median(ts)
        same = "yes" if certs[mode] == ref else "NO"
        print(f"{mode:20s} {t:9.1f} {t_ref / t:9.2f}  {same}")
    print(f"machine's parallel capacity now: {parallel_capacity():.2f} (2.00 = two free cores)")
    shutil.rmtree(tmp, ignore_errors=True)
    if any(c != ref for c in certs.values()):
        sys.exit("the certificates differ between the modes")


if __name__ == "__main__":
    main()
