"""Wall time of a 5 x 5 trade study of the paper's case (``slv-mdao study``).

Runs ``slv-mdao study`` on the paper's case over payload 50 to 250 kg and circular
altitude 400 to 1,000 km (5 x 5 = 25 points, each a full search with the case's default
algorithm and budget: PairNichingGA, 100 x 200, with its polish), the points spread over
``--workers`` processes, with the coast to the third-stage ignition widened to 200-800 s
(the paper's 360-400 s reach 600 km only). Prints the wall time, the evaluations and the
time per evaluation, and the number of feasible points; the study folder is kept (it is
the worked study of ``docs/studies.md``) when ``--out`` is given.

Usage: ``python benchmarks/bench_study.py [--workers 2] [--out DIR] [--pop 100] [--gen 200]``
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "paper_100kg_600km.toml"
BIN = Path(sys.executable).parent
#: The grid of the worked study (docs/studies.md).
VARY = ("payload_mass=50:250:5", "orbit_altitude=400e3:1000e3:5")
BOUNDS = ("coast2_time=200:800",)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default=None, help="study folder (default: a temporary one)")
    ap.add_argument("--pop", type=int, default=None)
    ap.add_argument("--gen", type=int, default=None)
    a = ap.parse_args()
    out = Path(a.out) if a.out else Path(tempfile.mkdtemp(prefix="bench_study_")) / "study"
    cmd = [str(BIN / "slv-mdao"), "study", str(CASE), "--out", str(out)]
    cmd += [f"--vary={v}" for v in VARY] + [f"--bounds={b}" for b in BOUNDS]
    cmd += ["--workers", str(a.workers)]
    if a.pop:
        cmd += ["--pop", str(a.pop)]
    if a.gen:
        cmd += ["--gen", str(a.gen)]
    env = dict(os.environ, OPENMDAO_REPORTS="0", MPLBACKEND="Agg")
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env)
    wall = time.perf_counter() - t0
    study = json.loads((out / "study.json").read_text())
    rows = study["rows"]
    evals = sum(r["evaluations"] for r in rows)
    print(
        f"study {len(rows)} points ({sum(r['feasible'] for r in rows)} feasible), "
        f"{a.workers} workers: wall time {wall:.1f} s ({wall / 60:.1f} min), "
        f"{evals:,} evaluations, {1e3 * wall * a.workers / max(evals, 1):.2f} ms a "
        f"evaluation a worker; folder {out}"
    )


if __name__ == "__main__":
    main()
