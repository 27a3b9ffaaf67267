"""What the machine can do in parallel right now: the ceiling of any speed-up measured here.

The project's machine is shared (other jobs, a VM's vCPUs), so a 2-rank or 2-worker
speed-up is bounded by what two processes get done at once, not by 2.
"""

from __future__ import annotations

import time


def _cpu_job(n: int) -> float:
    """A fixed CPU-bound job (pure Python arithmetic); its own wall time in seconds."""
    t0 = time.perf_counter()
    x = 0.0
    for i in range(n):
        x += (i % 7) * 0.5
    return time.perf_counter() - t0


def parallel_capacity(n: int = 6_000_000) -> float:
    """How much two processes get done at once, relative to one: 2 t_alone / t_pair.

    2.0 on two free cores; less when the cores are shared (other jobs, a VM's vCPUs on
    one physical core). The MPI speed-up cannot exceed it.
    """
    import multiprocessing as mp

    alone = min(_cpu_job(n) for _ in range(2))
    with mp.get_context("spawn").Pool(2) as pool:
        t0 = time.perf_counter()
        pool.map(_cpu_job, [n, n])
        pair = time.perf_counter() - t0
    return 2.0 * alone / pair
