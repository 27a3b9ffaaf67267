"""``slv_mdao.optimization.parallel`` without MPI: this process, a process pool, the root.

The MPI paths run under ``mpiexec`` in ``tests/test_mpi.py``.
"""

import os

import numpy as np
import pytest

from slv_mdao.errors import InputError
from slv_mdao.optimization import parallel


def square_with_pid(x, offset=0):
    return x * x + offset, os.getpid()


def fails_on_three(x):
    if x == 3:
        raise ValueError("three")
    return x


def test_not_under_mpi_this_process_is_the_root():
    assert parallel.world() is None
    assert parallel.rank() == 0 and parallel.size() == 1 and parallel.is_root()
    assert parallel.broadcast({"a": 1}) == {"a": 1}
    assert parallel.allgather(5) == [5]
    parallel.barrier()
    parallel.require_petsc()  # a single process never needs PETSc


def test_map_items_here_in_order_with_progress():
    seen = []
    out = parallel.map_items(
        square_with_pid, [(i, 1) for i in range(5)], on_result=lambda i, r: seen.append(i)
    )
    assert [r for r, _ in out] == [1, 2, 5, 10, 17]
    assert {pid for _, pid in out} == {os.getpid()}
    assert seen == [0, 1, 2, 3, 4]


def test_map_items_pool_same_results_in_item_order():
    seen = {}
    items = [(i,) for i in range(6)]
    out = parallel.map_items(
        square_with_pid, items, workers=2, on_result=lambda i, r: seen.setdefault(i, r)
    )
    assert [r for r, _ in out] == [i * i for i in range(6)]
    assert os.getpid() not in {pid for _, pid in out}  # ran in the workers
    assert sorted(seen) == list(range(6)) and all(seen[i] == out[i] for i in seen)


def test_map_items_pool_raises_an_items_error():
    with pytest.raises(ValueError, match="three"):
        parallel.map_items(fails_on_three, [(i,) for i in range(5)], workers=2)


def test_map_items_one_item_or_one_worker_runs_here():
    assert parallel.map_items(square_with_pid, [(3,)], workers=4)[0][1] == os.getpid()
    assert parallel.map_items(square_with_pid, [(3,), (4,)], workers=1)[1][1] == os.getpid()


def test_root_decides_returns_or_raises_the_refusal():
    assert parallel.root_decides(lambda a, b=0: a + b, 2, b=3) == 5
    with pytest.raises(InputError, match="--out"):
        parallel.root_decides(lambda: (_ for _ in ()).throw(InputError("x", "--out", 1, "no")))


def test_serial_masks_the_world_and_nests():
    with parallel.serial():
        with parallel.serial():
            assert parallel.world() is None
        assert parallel.world() is None
    assert parallel.world() is None


def test_problem_kwargs_without_mpi_keep_openmdaos_default():
    from openmdao.utils.mpi import MPI

    kwargs = parallel.problem_kwargs()
    if MPI is None:
        assert kwargs == {}
    else:  # mpi4py imported by an earlier test under an MPI environment: a rank alone
        assert kwargs["comm"].size == 1


def test_one_blas_thread_limits_and_restores():
    threadpoolctl = pytest.importorskip("threadpoolctl")
    import scipy.linalg  # noqa: F401

    def blas_threads():
        return {
            i["filepath"]: i["num_threads"]
            for i in threadpoolctl.threadpool_info()
            if i["user_api"] == "blas"
        }

    before = blas_threads()
    assert before, "numpy/scipy load a BLAS"
    with parallel.one_blas_thread():
        assert set(blas_threads().values()) == {1}
        a = np.random.default_rng(0).normal(size=(50, 50))
        np.linalg.solve(a, np.ones(50))
    assert blas_threads() == before
