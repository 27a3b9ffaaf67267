"""``optimize`` and ``enumerate`` under ``mpiexec -n 2``: the same result as without MPI.

Each test runs ``slv-mdao`` on 2 ranks (``--allow-run-as-root`` when root) and compares
with a serial run (``optimize``) or a process pool (``enumerate``) of the same seed: the
same best design, the same recorded cases (each once, in the serial order), the same
certificate. Also: the lock refuses a second run on every rank (exit 2, one line), and a
stopped MPI run resumes to the uninterrupted result. Needs the ``mpi`` extra.
"""

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from slv_mdao.names import LOCK_FILE, RECORDER_FILE, RESULT_FILE
from slv_mdao.storage.recording import read_driver_cases
from slv_mdao.testing import PAPER_CASE

try:
    import mpi4py  # noqa: F401
    import petsc4py  # noqa: F401
except ImportError:
    pytest.skip("mpi4py/petsc4py not installed: pip install -e '.[mpi]'", allow_module_level=True)

BIN = Path(sys.executable).parent
MPIEXEC = shutil.which("mpiexec", path=str(BIN)) or shutil.which("mpiexec")
if MPIEXEC is None:
    pytest.skip("mpiexec not found: pip install -e '.[mpi]'", allow_module_level=True)
EXE = str(BIN / "slv-mdao")
#: the seed of every run here: PairNichingGA 10 x 80 finds a feasible design with it
SEED = 4
#: result.json fields that depend on the clock, the command line or the folder
VOLATILE = {"wall_time_s", "time_per_evaluation_ms", "recorder", "command", "stopped_by"}


def mpi(n: int = 2) -> list[str]:
    cmd = [MPIEXEC, "-n", str(n), "--oversubscribe"]
    if os.geteuid() == 0:
        cmd.insert(1, "--allow-run-as-root")
    return cmd


def env():
    return dict(os.environ, OPENMDAO_REPORTS="0", MPLBACKEND="Agg")


def run(cmd, timeout=600):
    return subprocess.run(cmd, capture_output=True, text=True, env=env(), timeout=timeout)


def our_lines(stderr: str) -> list[str]:
    """The lines slv-mdao printed (mpiexec adds its own block about a non-zero exit)."""
    return [ln for ln in stderr.splitlines() if ln.startswith("slv-mdao")]


def optimize_cmd(out: Path, algorithm: str, pop: int, gen: int) -> list[str]:
    return [
        EXE,
        "optimize",
        str(PAPER_CASE),
        "--pop",
        str(pop),
        "--gen",
        str(gen),
        "--seed",
        str(SEED),
        "--algorithm",
        algorithm,
        "--out",
        str(out),
        "--quiet",
        "--no-report",
    ]


def result(folder: Path) -> dict:
    res = json.loads((folder / RESULT_FILE).read_text())
    res["history"] = [{k: v for k, v in row.items() if k != "wall_s"} for row in res["history"]]
    return {k: v for k, v in res.items() if k not in VOLATILE}


def recorded(folder: Path) -> list[tuple]:
    """Each recorded case: its name and everything recorded but the clock."""
    conn = sqlite3.connect(str(folder / RECORDER_FILE))
    try:
        names = [r[0] for r in conn.execute("SELECT iteration_coordinate FROM driver_iterations")]
    finally:
        conn.close()
    cases = read_driver_cases(folder / RECORDER_FILE)
    return [
        (name, c["success"], c["msg"], json.dumps(c["outputs"], sort_keys=True))
        for name, c in zip(names, cases, strict=True)
    ]


@pytest.fixture(scope="module")
def serial_runs(tmp_path_factory):
    """Serial reference runs (in this process), one per algorithm setting."""
    from slv_mdao.case import load_case
    from slv_mdao.optimization.run import optimize

    case = load_case(PAPER_CASE)
    out = {}
    for algorithm, pop, gen in (("MixedVariableGA", 10, 3), ("PairNichingGA", 10, 80)):
        folder = tmp_path_factory.mktemp(f"serial-{algorithm}")
        optimize(
            case,
            pop_size=pop,
            generations=gen,
            seed=SEED,
            algorithm=algorithm,
            out_dir=folder,
            progress=False,
            command=" ".join(optimize_cmd(folder, algorithm, pop, gen)),
            overwrite=True,
        )
        out[algorithm] = folder
    return out


@pytest.mark.parametrize(
    "algorithm, pop, gen", [("MixedVariableGA", 10, 3), ("PairNichingGA", 10, 80)]
)
def test_optimize_on_two_ranks_equals_the_serial_run(serial_runs, tmp_path, algorithm, pop, gen):
    out = tmp_path / "mpi"
    p = run(mpi() + optimize_cmd(out, algorithm, pop, gen))
    assert p.returncode in (0, 1), p.stderr
    ref = serial_runs[algorithm]
    got, want = result(out), result(ref)
    if algorithm == "PairNichingGA":  # a feasible best found mid-run, polish included
        assert want["best"] is not None and want["polish"]
    assert got["best"] == want["best"] and got["best_iteration"] == want["best_iteration"]
    assert got == want
    cases, ref_cases = recorded(out), recorded(ref)
    assert len(cases) == got["evaluations"]  # each case once: the initial point, the
    assert len({c[0] for c in cases}) == len(cases)  # populations, the final point
    assert cases == ref_cases  # the same cases, in the serial order, under the same names
    # the ranks' own files are merged away; the folder is released
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in ref.iterdir())
    run_json = json.loads((out / "run.json").read_text())
    assert run_json["mpi_ranks"] == 2 and run_json["status"] == "finished"
    assert not (out / LOCK_FILE).exists()


def test_the_lock_refuses_a_second_run_on_every_rank(tmp_path):
    out = tmp_path / "busy"
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(300)"])
    try:
        (out / LOCK_FILE).write_text(json.dumps({"pid": holder.pid}))
        before = sorted(os.listdir(out))
        p = run(mpi() + optimize_cmd(out, "MixedVariableGA", 10, 3), timeout=300)
    finally:
        holder.kill()
        holder.wait()
    lines = our_lines(p.stderr)
    assert p.returncode == 2, p.stderr
    assert len(lines) == 1 and "in use by another slv-mdao process" in lines[0], p.stderr
    assert f"pid {holder.pid}" in lines[0] and "Traceback" not in p.stderr + p.stdout
    assert sorted(os.listdir(out)) == before


def test_a_bad_flag_stops_every_rank_with_one_line(tmp_path):
    """Every rank refuses (exit 2), rank 0 alone prints the line: none waits for another."""
    p = run(mpi() + optimize_cmd(tmp_path / "x", "MixedVariableGA", 1, 3), timeout=300)
    lines = our_lines(p.stderr)
    assert p.returncode == 2 and len(lines) == 1 and "--pop" in lines[0], p.stderr
    assert "Traceback" not in p.stderr + p.stdout
    assert not (tmp_path / "x").exists()


def count_cases(folder: Path) -> int:
    n = 0
    for part in folder.glob(RECORDER_FILE + "_[0-9]"):
        try:
            conn = sqlite3.connect(str(part), timeout=0.1)
            try:
                n += conn.execute("SELECT COUNT(*) FROM driver_iterations").fetchone()[0]
            finally:
                conn.close()
        except sqlite3.Error:
            pass
    return n


def descendants(pid: int) -> list[int]:
    """The processes started by ``pid`` (here: mpiexec's daemon and the ranks), from /proc."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


@pytest.mark.parametrize(
    "how",
    [
        "SIGUSR1",  # mpiexec passes SIGUSR1 on: every rank stops cleanly after the batch
        "SIGKILL",  # the ranks killed: their files are left, no result.json
        "SIGINT",  # Ctrl-C: mpiexec sends the ranks SIGTERM, then kills them: either of both
    ],
)
def test_a_stopped_mpi_run_resumes_to_the_serial_result(serial_runs, tmp_path, how):
    out = tmp_path / "stopped"
    proc = subprocess.Popen(
        mpi() + optimize_cmd(out, "PairNichingGA", 10, 80),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=env(),
    )
    ranks: list[int] = []
    try:
        t0 = time.time()
        while time.time() - t0 < 300 and proc.poll() is None:
            if count_cases(out) >= 300:
                ranks = descendants(proc.pid)
                if how == "SIGKILL":
                    for pid in ranks:
                        os.kill(pid, signal.SIGKILL)
                else:
                    proc.send_signal(getattr(signal, how))
                break
            time.sleep(0.05)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    # mpiexec can exit before a rank it signalled has: the stopped run is over only when
    # every rank is (a resume before that is refused as a folder in use, as it should be)
    t0 = time.time()
    while time.time() - t0 < 120 and any(Path(f"/proc/{pid}").exists() for pid in ranks):
        time.sleep(0.1)
    err = err.decode()
    ref = serial_runs["PairNichingGA"]
    total = result(ref)["evaluations"]
    if how == "SIGUSR1":
        assert proc.returncode == 130, err
        stopped = json.loads((out / RESULT_FILE).read_text())
        assert stopped["status"] == "interrupted", err
        assert 300 <= len(read_driver_cases(out / RECORDER_FILE)) < total
        assert [ln for ln in our_lines(err) if "interrupted" in ln], err
    elif how == "SIGKILL":  # no result.json, the ranks' files, a stale lock
        assert not (out / RESULT_FILE).exists() and not (out / RECORDER_FILE).exists()
        assert count_cases(out) >= 300
    else:  # stopped cleanly, or killed before, during or after rank 0's merge
        done = out / RESULT_FILE
        assert not done.exists() or json.loads(done.read_text())["status"] == "interrupted"
    p = run(mpi() + [EXE, "optimize", "--resume", str(out), "--quiet", "--no-report"])
    assert p.returncode in (0, 1), p.stderr
    got, want = result(out), result(ref)
    for k in ("best", "best_iteration", "evaluations", "failed_evaluations", "history"):
        assert got[k] == want[k], k
    assert got["status"] == "finished"
    assert recorded(out) == recorded(ref)
    assert not list(out.glob(RECORDER_FILE + "_*")) and not (out / LOCK_FILE).exists()


def test_enumerate_on_two_ranks_equals_the_pool(tmp_path):
    text = PAPER_CASE.read_text().replace(
        "stage1_candidates = [11, 12, 13, 14]", "stage1_candidates = [12]"
    )
    text = text.replace(
        "stage2_candidates = [21, 22, 23, 24, 25, 26, 27]", "stage2_candidates = [22, 23, 24]"
    )
    case = tmp_path / "small.toml"
    case.write_text(text)
    flags = ["--starts", "1", "--ga-budget", "80", "--maxiter", "5", "--quiet"]
    pool, ranks = tmp_path / "pool", tmp_path / "mpi"
    p = run([EXE, "enumerate", str(case), "--out", str(pool), "--workers", "2", *flags])
    assert p.returncode == 0, p.stderr
    p = run(mpi() + [EXE, "enumerate", str(case), "--out", str(ranks), *flags])
    assert p.returncode == 0, p.stderr
    assert p.stdout.count("certificate:") == 1  # rank 0 prints, once

    def cert(folder):
        c = json.loads((folder / "certificate.json").read_text())
        for k in ("wall_time_s", "command"):
            c.pop(k)
        for e in c["pairs"] + [c["best"] or {}]:
            e.pop("wall_time_s", None)
        return c

    got, want = cert(ranks), cert(pool)
    assert len(got["pairs"]) == 3 and got["complete"]
    assert got == want
    assert sorted(os.listdir(ranks / "pairs")) == sorted(os.listdir(pool / "pairs"))
    assert json.loads((ranks / "run.json").read_text())["mpi_ranks"] == 2


def test_study_on_two_ranks_equals_the_pool(tmp_path):
    """``study`` under mpiexec: the points split over the ranks, the rows of a pool run."""
    flags = ["--vary", "payload_mass=90,110", "--pop", "10", "--gen", "8", "--quiet"]
    pool, ranks = tmp_path / "pool", tmp_path / "mpi"
    p = run([EXE, "study", str(PAPER_CASE), "--out", str(pool), "--workers", "2", *flags])
    assert p.returncode in (0, 1), p.stderr
    p = run(mpi() + [EXE, "study", str(PAPER_CASE), "--out", str(ranks), *flags])
    assert p.returncode in (0, 1), p.stderr

    def rows(folder):
        study = json.loads((folder / "study.json").read_text())
        assert study["complete"]
        return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in study["rows"]]

    assert json.loads((ranks / "study.json").read_text())["mpi_ranks"] == 2
    got, want = rows(ranks), rows(pool)
    assert len(got) == 2 and got == want


def test_the_readme_commands_exit_with_their_reports_written(tmp_path):
    """``mpiexec -n 2 slv-mdao optimize`` and ``enumerate`` with their reports on exit by
    themselves.

    Bug: the run finished, then rank 0 built the report's problem on the world communicator
    and waited in its setup for rank 1, which waited in a barrier: neither ever exited.
    """
    from slv_mdao.names import CERTIFICATE_FIGURE, CERTIFICATE_REPORT, FIGURES_DIR, REPORT_FILE

    out = tmp_path / "run"
    cmd = optimize_cmd(out, "PairNichingGA", 10, 8)
    cmd.remove("--no-report")
    p = run(mpi() + cmd, timeout=300)  # a hang is a TimeoutExpired
    assert p.returncode in (0, 1), p.stderr
    assert (out / REPORT_FILE).is_file() and any((out / FIGURES_DIR).iterdir())

    text = PAPER_CASE.read_text().replace(
        "stage1_candidates = [11, 12, 13, 14]", "stage1_candidates = [12]"
    )
    text = text.replace(
        "stage2_candidates = [21, 22, 23, 24, 25, 26, 27]", "stage2_candidates = [22]"
    )
    case = tmp_path / "one_pair.toml"
    case.write_text(text)
    cert = tmp_path / "cert"
    flags = ["--starts", "1", "--ga-budget", "40", "--maxiter", "5", "--quiet"]
    p = run(mpi() + [EXE, "enumerate", str(case), "--out", str(cert), *flags], timeout=300)
    assert p.returncode == 0, p.stderr
    assert (cert / CERTIFICATE_REPORT).is_file() and (cert / CERTIFICATE_FIGURE).is_file()
