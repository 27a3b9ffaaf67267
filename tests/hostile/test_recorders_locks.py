"""A stranger's recorder and a stranger's lock: bounded reads, and a lock that can be cleared.

Recorders: a run folder may come from anyone. Its ``cases.sqlite`` is refused in one line
(exit 2), in bounded time and memory, when its compressed metadata inflates past
``MAX_INFLATED_METADATA_B`` (a zlib bomb: 1 MB that inflates to 256 MB here), when a blob
is not zlib data, when a table is a view, when a table holds too many rows, when a value
is too long, or when the file is a link; by ``report`` and by ``optimize --resume``.

Locks: a lock of another host, of another boot, or whose pid now belongs to another
process is stale and taken over; so is a lock file whose content is not a lock. A lock
held by a live process of this host names ``--break-lock`` and the file to delete; a lock
path that is a folder, a link or a FIFO is refused in one line, never removed.
"""

import json
import os
import shutil
import socket
import sqlite3
import subprocess
import sys
import time
import tracemalloc
import zlib
from pathlib import Path

import pytest

from slv_mdao.cli.main import main
from slv_mdao.errors import InputError
from slv_mdao.names import LOCK_FILE, RECORDER_FILE, REPLAY_SOURCE_FILE, RESULT_FILE
from slv_mdao.storage import folder as runfolder
from slv_mdao.storage import recording
from slv_mdao.storage.folder import FolderLock, lock_is_live, lock_owner, process_start

#: Inflated size of the bomb: four times the cap (the file holds about 1.2 MB of it).
BOMB_B = 4 * recording.MAX_INFLATED_METADATA_B
#: A refusal may take at most this long and this much new memory (the bomb is 256 MB).
REFUSAL_S = 10.0
REFUSAL_MEMORY_B = 100e6


@pytest.fixture(scope="module")
def base_run(paper_case_path, tmp_path_factory):
    """A small finished run (10 x 3, seed 7), made once; tests copy it."""
    out = tmp_path_factory.mktemp("hostile") / "base"
    argv = ["optimize", paper_case_path, "--pop", "10", "--gen", "3", "--seed", "7"]
    assert main([*map(str, argv), "--out", str(out), "--quiet", "--no-report"]) in (0, 1)
    return out


@pytest.fixture(scope="module")
def bomb():
    """zlib data of ``BOMB_B`` zero bytes, compressed as it streams (1 MB at a time)."""
    c = zlib.compressobj(1)
    chunk = bytes(2**20)
    return b"".join(c.compress(chunk) for _ in range(BOMB_B // 2**20)) + c.flush()


def copy_run(base: Path, tmp_path: Path, killed: bool = False) -> Path:
    run = tmp_path / "run"
    shutil.copytree(base, run)
    if killed:  # as if killed before result.json: optimize --resume continues it
        (run / RESULT_FILE).unlink()
    return run


def sql(path: Path, *statements, params=()) -> None:
    conn = sqlite3.connect(str(path))
    try:
        with conn:
            for i, s in enumerate(statements):
                conn.execute(s, params if i == 0 else ())
    finally:
        conn.close()


def run_refused(argv, capsys, needles=()):
    """``main(argv)`` is refused in one line, exit 2, in bounded time and memory."""
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        rc = main([str(a) for a in argv])
    finally:
        wall = time.perf_counter() - t0
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    out, err = capsys.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, err
    assert "Traceback" not in out + err
    assert len(lines) == 1, err
    for n in needles:
        assert n in lines[0], lines[0]
    assert wall < REFUSAL_S, f"{wall:.1f} s"
    assert peak < REFUSAL_MEMORY_B, f"{peak / 1e6:.0f} MB"
    return lines[0]


COMMANDS = {
    "report": lambda run: ["report", run],
    "resume": lambda run: ["optimize", "--resume", run, "--quiet", "--no-report"],
}
BOMBED = [
    ("metadata", "abs2prom"),
    ("metadata", "prom2abs"),
    ("metadata", "abs2meta"),
    ("metadata", "var_settings"),
    ("metadata", "conns"),
    ("system_metadata", "component_metadata"),
    ("solver_metadata", "solver_options"),
]


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("table, column", BOMBED, ids=lambda v: str(v))
def test_a_zlib_bomb_in_the_recorder_is_refused_in_bounded_time_and_memory(
    base_run, tmp_path, bomb, capsys, command, table, column
):
    """Bug: 1 MB of abs2prom inflating to 1 GiB took 2.3 GB and 11 s before a refusal."""
    run = copy_run(base_run, tmp_path, killed=command == "resume")
    row = "" if table == "metadata" else " WHERE rowid = 1"
    sql(run / RECORDER_FILE, f"UPDATE {table} SET {column} = ?{row}", params=(bomb,))  # noqa: S608
    before = (run / RECORDER_FILE).read_bytes()
    line = run_refused(COMMANDS[command](run), capsys, (f"{table}.{column}", "zlib bomb"))
    assert f"{recording.MAX_INFLATED_METADATA_B:,}" in line
    assert (run / RECORDER_FILE).read_bytes() == before  # refused unread, nothing changed


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize(
    "statements, params, needle",
    [
        (["UPDATE metadata SET abs2prom = ?"], (b"not zlib at all",), "not zlib-compressed"),
        (["UPDATE metadata SET conns = ?"], (zlib.compress(b"x" * 9000)[:-6],), "cut short"),
        (["UPDATE metadata SET var_settings = ?"], ("text",), "not compressed data"),
        (
            [
                "ALTER TABLE driver_iterations RENAME TO d2",
                "CREATE VIEW driver_iterations AS SELECT * FROM d2",
            ],
            (),
            "driver_iterations is a view",
        ),
        (["UPDATE metadata SET format_version = 3"], (), "format_version 3"),
        (["INSERT INTO metadata SELECT * FROM metadata"], (), "more than one row"),
    ],
    ids=["garbage", "cut-short", "text", "view", "old-format", "two-rows"],
)
def test_a_crafted_recorder_is_refused_in_one_line(
    base_run, tmp_path, capsys, command, statements, params, needle
):
    run = copy_run(base_run, tmp_path, killed=command == "resume")
    sql(run / RECORDER_FILE, *statements, params=params)
    run_refused(COMMANDS[command](run), capsys, (needle,))


@pytest.mark.parametrize(
    "bound, value, needle",
    [
        ("MAX_METADATA_ROWS", 10, "system_metadata holds 32 rows"),
        ("MAX_RECORDER_CASES", 5, "driver cases, more than 5"),
        ("MAX_RECORDER_FILE_B", 10_000, "bytes, more than 10,000"),
        ("MAX_INFLATED_METADATA_B", 100_000, "zlib bomb"),
    ],
)
def test_each_bound_of_a_recorder_refuses_the_file(
    base_run, tmp_path, capsys, monkeypatch, bound, value, needle
):
    """The bounds are constants of ``slv_mdao.storage.recording``: a smaller one refuses the run."""
    run = copy_run(base_run, tmp_path)
    monkeypatch.setattr(recording, bound, value)
    run_refused(["report", run], capsys, (needle,))


@pytest.mark.skipif(sys.version_info < (3, 11), reason="Connection.setlimit: Python 3.11")
def test_a_value_longer_than_the_bound_is_refused(base_run, tmp_path, capsys, monkeypatch):
    run = copy_run(base_run, tmp_path)
    monkeypatch.setattr(recording, "MAX_RECORDER_VALUE_B", 1000)  # a case's outputs: 1.5 kB
    run_refused(["report", run], capsys, ("too big",))


def test_a_recorder_that_is_a_link_is_not_followed(base_run, tmp_path, capsys):
    run = copy_run(base_run, tmp_path)
    real = tmp_path / "elsewhere.sqlite"
    (run / RECORDER_FILE).rename(real)
    (run / RECORDER_FILE).symlink_to(real)
    run_refused(["report", run], capsys, ("symbolic link",))


def test_the_paper_models_metadata_is_far_below_the_cap(base_run):
    """The cap's reason: the paper model's compressed metadata inflates to under 1 MB."""
    conn = sqlite3.connect(str(base_run / RECORDER_FILE))
    total = 0
    for table, columns in recording.COMPRESSED_METADATA.items():
        for row in conn.execute(f"SELECT {', '.join(columns)} FROM {table}"):  # noqa: S608
            total += sum(len(zlib.decompress(b)) for b in row if b is not None)
    conn.close()
    assert 0.1e6 < total < 1e6 < recording.MAX_INFLATED_METADATA_B / 50
    # read as before: the initial point, the search's and the per-pair stage's cases
    n = json.loads((base_run / RESULT_FILE).read_text())["evaluations"]
    assert len(recording.read_driver_cases(base_run / RECORDER_FILE)) == n > 21


def test_inflate_bounded_counts_in_chunks_without_keeping_them(bomb):
    tracemalloc.start()
    with pytest.raises(recording.RecorderError, match="inflates past"):
        recording.inflated_size(bomb, recording.MAX_INFLATED_METADATA_B)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert peak < 8 * 2**20
    assert recording.inflate_bounded(zlib.compress(b"abc" * 1000), 3000) == b"abc" * 1000
    with pytest.raises(recording.RecorderError):
        recording.inflate_bounded(zlib.compress(b"abc" * 1000), 2999)


# ---------------------------------------------------------------------------------------
# locks


def this_host_lock(pid: int, **extra) -> str:
    return json.dumps({"pid": pid, "host": socket.gethostname(), "t": 1.0, **extra})


@pytest.mark.parametrize(
    "content",
    [
        json.dumps({"pid": 1, "host": "otherhost", "t": 1}),  # the reproduction
        this_host_lock(1, start=-7),  # pid 1 is alive, but started at another time
        this_host_lock(1, boot="another-boot-id"),  # a lock from before a reboot
    ],
    ids=["other-host", "pid-reused", "other-boot"],
)
def test_a_lock_whose_pid_belongs_to_another_process_is_taken_over(base_run, tmp_path, content):
    """Bug: a lock naming a live pid (1) blocked the folder for good, whatever its host."""
    run = copy_run(base_run, tmp_path, killed=True)
    (run / LOCK_FILE).write_text(content)
    assert main(["optimize", "--resume", str(run), "--quiet", "--no-report"]) in (0, 1)
    assert json.loads((run / RESULT_FILE).read_text())["status"] == "finished"
    assert not (run / LOCK_FILE).exists()
    assert not [p for p in run.iterdir() if p.name.startswith(LOCK_FILE)]


@pytest.mark.parametrize(
    "content",
    [
        "",  # killed between creating the lock and writing it
        "not json",
        "[1, 2, 3]",
        json.dumps({"pid": "1"}),
        json.dumps({"pid": True}),
        json.dumps({"pid": 2**80}),
        "[" * 100_000,
        json.dumps({"pid": 1, "pad": "x" * runfolder.LOCK_MAX_B}),
    ],
    ids=["empty", "text", "array", "pid-text", "pid-bool", "pid-huge", "deep", "too-long"],
)
def test_a_lock_file_that_is_not_a_lock_is_stale(tmp_path, content):
    (tmp_path / LOCK_FILE).write_text(content)
    assert lock_owner(tmp_path) is None
    with FolderLock(tmp_path) as lock:
        assert json.loads(lock.path.read_text())["pid"] == os.getpid()
    assert not (tmp_path / LOCK_FILE).exists()


def test_a_lock_records_the_host_and_the_process_start():
    info = runfolder.lock_record()
    assert info["host"] == socket.gethostname() and info["pid"] == os.getpid()
    if Path("/proc/self/stat").exists():
        assert isinstance(info["start"], int) and info["start"] == process_start(os.getpid())
        assert info["boot"] == Path("/proc/sys/kernel/random/boot_id").read_text().strip()
        assert lock_is_live(info)
        assert not lock_is_live(dict(info, start=info["start"] + 1))
    assert not lock_is_live(dict(info, host=info["host"] + "-other"))


def test_a_dead_pid_or_a_machine_without_proc_is_judged_by_the_pid(tmp_path, monkeypatch):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    assert not lock_is_live({"pid": dead.pid, "host": socket.gethostname()})
    monkeypatch.setattr(runfolder, "_PROC_STAT", str(tmp_path / "no-proc-{pid}"))
    monkeypatch.setattr(runfolder, "_BOOT_ID", str(tmp_path / "no-boot-id"))
    assert process_start(os.getpid()) is None and runfolder.boot_id() is None
    assert lock_is_live({"pid": os.getppid(), "start": 12345, "boot": "x"})  # unknown here


def test_a_live_lock_says_how_to_clear_it_and_break_lock_takes_it(base_run, tmp_path, capsys):
    """Bug: the message never said how to recover a lock that blocks the folder."""
    run = copy_run(base_run, tmp_path, killed=True)
    parent = os.getppid()  # alive, on this host, its start time recorded
    (run / LOCK_FILE).write_text(this_host_lock(parent, start=process_start(parent)))
    lock = run / LOCK_FILE
    before = lock.read_text()
    line = run_refused(["optimize", "--resume", run, "--quiet", "--no-report"], capsys)
    assert f"pid {parent}" in line and "--break-lock" in line and str(lock) in line
    assert lock.read_text() == before  # not ours: left alone
    argv = ["optimize", "--resume", str(run), "--quiet", "--no-report", "--break-lock"]
    assert main(argv) in (0, 1)
    assert f"taking over the lock of pid {parent}" in capsys.readouterr().err
    assert json.loads((run / RESULT_FILE).read_text())["status"] == "finished"
    assert not lock.exists()


@pytest.mark.parametrize("command", ["optimize", "enumerate", "study", "capability", "dispersions"])
def test_every_command_that_takes_a_lock_accepts_break_lock(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    assert "--break-lock" in capsys.readouterr().out


def make_fifo(path: Path) -> None:
    os.mkfifo(path)


@pytest.mark.parametrize(
    "make, kind",
    [
        (lambda p: p.mkdir(), "a folder"),
        (lambda p: (p.mkdir(), (p / "x").write_text("keep")), "a folder"),
        (lambda p: p.symlink_to("/etc/passwd"), "a symbolic link"),
        (lambda p: p.symlink_to(p.with_name("missing")), "a symbolic link"),
        (make_fifo, "not a regular file"),
    ],
    ids=["folder", "folder-with-files", "link", "dangling-link", "fifo"],
)
def test_a_lock_path_that_is_not_a_file_is_refused_in_one_line(
    base_run, tmp_path, capsys, make, kind
):
    """Bug: a folder ``.slv-mdao.lock`` gave IsADirectoryError."""
    run = copy_run(base_run, tmp_path, killed=True)
    make(run / LOCK_FILE)
    for argv in (
        ["optimize", "--resume", run, "--quiet", "--no-report"],
        ["optimize", "--resume", run, "--quiet", "--no-report", "--break-lock"],
    ):
        run_refused(argv, capsys, (str(run / LOCK_FILE), kind, "remove it"))
    assert os.path.lexists(run / LOCK_FILE)  # never removed
    assert not (run / REPLAY_SOURCE_FILE).exists()


@pytest.mark.slow  # a whole report or two processes: in CI's slow selection
def test_two_processes_taking_over_one_stale_lock_one_wins(tmp_path):
    """Three processes find one stale lock at once: never two holders.

    Each process says whether it holds the lock, and a holder keeps it until every
    process has said so (its standard input closes).
    """
    code = (
        "import sys\n"
        "from slv_mdao.storage.folder import FolderLock\n"
        "from slv_mdao.errors import InputError\n"
        "try:\n"
        "    lock = FolderLock(sys.argv[1]).acquire()\n"
        "except InputError:\n"
        "    print('refused', flush=True); sys.exit(0)\n"
        "print('held', flush=True); sys.stdin.read(); lock.release()\n"
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    for _ in range(3):
        (tmp_path / LOCK_FILE).write_text(json.dumps({"pid": 1, "host": "otherhost"}))
        procs = [
            subprocess.Popen(
                [sys.executable, "-c", code, str(tmp_path)],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                env=env,
            )
            for _ in range(3)
        ]
        outs = sorted(p.stdout.readline().decode().strip() for p in procs)
        for p in procs:
            p.communicate(timeout=60)
        assert outs == ["held", "refused", "refused"], outs
        assert not (tmp_path / LOCK_FILE).exists()


#: A process of the interleaving test: ``os.rename`` waits ``before`` and ``after`` seconds
#: (the window in which another process acts), each round starts at a "go" line and ends at
#: a "release" line.
_SLOW_TAKER = """
import os, sys, time
from slv_mdao.storage.folder import FolderLock
from slv_mdao.errors import InputError
before, after = float(sys.argv[2]), float(sys.argv[3])
rename = os.rename
def slow_rename(src, dst):
    time.sleep(before); rename(src, dst); time.sleep(after)
os.rename = slow_rename
print("ready", flush=True)
for line in sys.stdin:
    if line.strip() != "go":
        continue
    try:
        lock = FolderLock(sys.argv[1]).acquire()
    except InputError:
        print("refused", flush=True); lock = None
    else:
        print("held", flush=True)
    sys.stdin.readline()  # release
    if lock is not None:
        lock.release()
    print("released", flush=True)
"""


@pytest.mark.slow  # three processes: in CI's slow selection
def test_a_taker_that_judged_the_stale_lock_never_moves_the_winners_lock(tmp_path):
    """The interleaving that once gave two holders, forced by slow renames.

    A and B both read the same stale lock. A moves it aside after 0.2 s and creates its
    own; B, slower (0.5 s), would move A's fresh lock aside and, finding it is not the
    stale one, put it back 0.5 s later; C, starting in that gap, would create its own: A
    and C both held. The take-over's ``flock`` makes B wait for A and read A's lock: one
    holder every round.
    """
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    roles = {"A": (0.2, 0.0), "B": (0.5, 0.5), "C": (0.0, 0.0)}
    procs = {
        name: subprocess.Popen(
            [sys.executable, "-c", _SLOW_TAKER, str(tmp_path), str(b), str(a)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env=env,
            text=True,
        )
        for name, (b, a) in roles.items()
    }
    try:
        assert all(p.stdout.readline().strip() == "ready" for p in procs.values())

        def send(name, line):
            procs[name].stdin.write(line + "\n")
            procs[name].stdin.flush()

        for _ in range(3):
            (tmp_path / LOCK_FILE).write_text(json.dumps({"pid": 1, "host": "otherhost"}))
            send("A", "go")
            send("B", "go")
            time.sleep(0.7)  # A holds; B (on the old take-over) has A's lock aside
            send("C", "go")
            outs = {name: p.stdout.readline().strip() for name, p in procs.items()}
            for name in procs:
                send(name, "release")
            assert all(p.stdout.readline().strip() == "released" for p in procs.values())
            assert sorted(outs.values()) == ["held", "refused", "refused"], outs
            assert not (tmp_path / LOCK_FILE).exists()
    finally:
        for p in procs.values():
            p.stdin.close()
            p.wait(timeout=60)


def test_lock_owner_is_none_for_a_folder_lock(tmp_path):
    (tmp_path / LOCK_FILE).mkdir()
    assert lock_owner(tmp_path) is None
    with pytest.raises(InputError, match="is a folder"):
        FolderLock(tmp_path).acquire()
