"""The run folder's lifecycle: a default name, a lock, the settings, how a run stops.

A run folder (``slv-mdao optimize``) or certificate folder (``slv-mdao enumerate``) is
claimed by one process at a time:

- :func:`default_run_dir` names a new folder after every setting that changes the result
  (case, algorithm, objective, population, generations, seed and a short hash of the
  overrides), so two different runs never share a default folder;
- :func:`claim_folder` takes the folder's lock (:data:`~slv_mdao.names.LOCK_FILE`, created
  with ``O_EXCL`` and holding the owner's pid; a lock whose process is dead is stale and
  taken over) and refuses a folder that already holds a run unless the caller overwrites
  it (the run's own files are removed, nothing else) or resumes it;
- :func:`write_settings` writes ``run.json`` at the start: the effective settings that the
  report and :func:`slv_mdao.post.history.load_run` read, never the case file's defaults;
- :class:`RunInterrupted` is how a requested stop ends the run
  (:class:`slv_mdao.optimization.signals.StopOnSignal` raises it);
- :class:`RecorderFault` is raised as soon as the recorder (or the disk under it) fails.

Both stop exceptions derive from ``BaseException``: pymoo's evaluation wrapper in
``om.pymooDriver`` catches every ``Exception`` of an evaluation and re-raises it only after
the whole run, and these must stop the run at once.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import socket
import sqlite3
import stat
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

try:
    import fcntl
except ImportError:  # not POSIX: stale locks are taken over without the flock
    fcntl = None

from slv_mdao import safe_files
from slv_mdao.errors import InputError
from slv_mdao.names import (
    CASE_FILE,
    CASES_CSV,
    CERTIFICATE_FIGURE,
    CERTIFICATE_FILE,
    CERTIFICATE_REPORT,
    DISPERSIONS_DIR,
    DISPERSIONS_FILE,
    FIGURES_DIR,
    LOCK_FILE,
    PAIRS_DIR,
    PARETO_ENDS_DIR,
    PARETO_FIGURE,
    PARETO_FILE,
    RECORDER_FILE,
    REPLAY_LOG_FILE,
    REPLAY_SOURCE_FILE,
    REPORT_FILE,
    RESULT_FILE,
    RESUME_LOG_FILE,
    RUN_FILE,
)
from slv_mdao.storage.json_files import read_folder_json
from slv_mdao.storage.recording import RecorderError, open_recorder

#: Exit codes of ``slv-mdao`` (documented in ``docs/runs.md``).
EXIT_OK = 0
EXIT_NO_FEASIBLE = 1
EXIT_INPUT_ERROR = 2
EXIT_RECORDER_FAULT = 3
EXIT_RESUME_MISMATCH = 4
EXIT_INTERRUPTED = 130

#: Files and folders a run or certificate writes; ``--overwrite`` removes these only.
RUN_FOLDER_ENTRIES = (
    # a multi-objective run's front and end runs, a dispersion analysis of the run's design
    PARETO_FILE,
    PARETO_FIGURE,
    PARETO_ENDS_DIR,
    DISPERSIONS_FILE,
    DISPERSIONS_DIR,
    RECORDER_FILE,
    RECORDER_FILE + "-wal",
    RECORDER_FILE + "-shm",
    REPLAY_SOURCE_FILE,
    RESUME_LOG_FILE,
    RESUME_LOG_FILE + "-wal",
    RESUME_LOG_FILE + "-shm",
    REPLAY_LOG_FILE,
    RESULT_FILE,
    RUN_FILE,
    CASE_FILE,
    REPORT_FILE,
    FIGURES_DIR,
    CASES_CSV,
    CERTIFICATE_FILE,
    CERTIFICATE_REPORT,
    CERTIFICATE_FIGURE,
    PAIRS_DIR,
)


class RunStopped(BaseException):  # noqa: N818 - a stop, not an error of the program
    """A run stopped before its end (base of :class:`RunInterrupted`, :class:`RecorderFault`).

    A ``BaseException``: pymoo's evaluation wrapper swallows every ``Exception`` until the
    end of the run; this one passes through it at once.
    """

    exit_code = EXIT_INTERRUPTED


class RunInterrupted(RunStopped):
    """Ctrl-C (SIGINT) or SIGTERM stopped the run; what was recorded is kept."""

    exit_code = EXIT_INTERRUPTED


class RecorderFault(RunStopped):
    """The recorder (or the disk under it) failed: the run stops, the recorded cases stay."""

    exit_code = EXIT_RECORDER_FAULT


class ResumeMismatch(RunStopped):
    """A resumed run asked for another design than the one recorded: it cannot be resumed."""

    exit_code = EXIT_RESUME_MISMATCH


def overrides_hash(overrides: tuple[str, ...] | list[str]) -> str:
    """A 6-character hash of ``--set`` overrides (empty when there are none)."""
    if not overrides:
        return ""
    text = "\n".join(sorted(overrides))
    return hashlib.sha1(text.encode()).hexdigest()[:6]


def default_run_dir(case: Any, root: str | Path = "runs") -> Path:
    """The default run folder of a resolved case: every setting that changes the result.

    ``runs/<case stem>-<algorithm>-<objective>-p<pop>-g<gen>-s<seed>[-o<hash>]``, where the
    hash covers the ``--set`` overrides (the optimizer flags are in the name already).

    Parameters
    ----------
    case : Case
        The resolved case (:meth:`slv_mdao.case.Case.with_settings` applied).
    root : str or Path
        Parent folder.
    """
    opt = case.optimizer
    sets = [o for o in case.overrides if not o.startswith("--")]
    objective = re.sub(r"[^A-Za-z0-9_]+", "_", case.objective)
    name = (
        f"{Path(case.source).stem}-{opt.algorithm}-{objective}"
        f"-p{opt.pop_size}-g{opt.generations}-s{opt.seed}"
    )
    h = overrides_hash(sets)
    return Path(root) / (name + (f"-o{h}" if h else ""))


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, owned by someone else
        return True
    except OverflowError:  # not a pid of this system
        return False
    return True


#: Bytes of a lock file that are read: its JSON takes about 150; a longer file is garbage.
LOCK_MAX_B = 4096
#: The files of Linux's ``/proc`` that identify a process beyond its pid.
_PROC_STAT = "/proc/{pid}/stat"
_BOOT_ID = "/proc/sys/kernel/random/boot_id"


def process_start(pid: int) -> int | None:
    """When process ``pid`` started, in clock ticks since boot (``None`` where unknown).

    Field 22 of ``/proc/<pid>/stat`` (Linux); a pid that a later process reuses has another
    start time. ``None`` on systems without ``/proc`` or for a process that is gone.
    """
    try:
        with open(_PROC_STAT.format(pid=int(pid)), "rb") as fh:
            text = fh.read(4096)
        # the command name (field 2) is in parentheses and may hold spaces or ')'
        return int(text[text.rindex(b")") + 2 :].split()[19])
    except (OSError, ValueError, IndexError, OverflowError):
        return None


def boot_id() -> str | None:
    """The id of the machine's current boot (``/proc/sys/kernel/random/boot_id``, or ``None``)."""
    try:
        with open(_BOOT_ID) as fh:
            return fh.read(64).strip() or None
    except OSError:
        return None


def lock_record() -> dict[str, Any]:
    """What a lock file holds: pid, host, time, and the process's start time and boot id.

    The host, the start time (:func:`process_start`) and the boot id (:func:`boot_id`) tell
    a lock whose process still runs from one whose pid now belongs to another process.
    """
    pid = os.getpid()
    return {
        "pid": pid,
        "host": socket.gethostname(),
        "t": time.time(),
        "start": process_start(pid),
        "boot": boot_id(),
    }


def _read_lock(path: Path, flag: str) -> tuple[Any, tuple[int, int] | None]:
    """The JSON of a lock file (``None``: garbage) and its (device, inode).

    ``(None, None)`` when there is no lock file.

    Raises
    ------
    InputError
        The lock's path is a folder, a link, a FIFO or another file that is not regular:
        never slv-mdao's, never removed, one line naming it.
    """
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | os.O_NONBLOCK)
    except FileNotFoundError:
        return None, None
    except OSError:  # a symbolic link (O_NOFOLLOW), or unreadable
        fd = None
    try:
        st = os.fstat(fd) if fd is not None else os.lstat(path)
        if not stat.S_ISREG(st.st_mode) or fd is None:
            kind = (
                "a folder"
                if stat.S_ISDIR(st.st_mode)
                else "a symbolic link"
                if stat.S_ISLNK(st.st_mode)
                else "not a regular file"
                if not stat.S_ISREG(st.st_mode)
                else "unreadable"
            )
            raise InputError(
                "command line",
                flag,
                str(path.parent),
                f"its lock {path} is {kind}, not a lock file of slv-mdao; remove it to use "
                "the folder",
            )
        data = os.read(fd, LOCK_MAX_B + 1)
    except FileNotFoundError:
        return None, None
    finally:
        if fd is not None:
            os.close(fd)
    ident = (st.st_dev, st.st_ino)
    if len(data) > LOCK_MAX_B:
        return None, ident
    try:
        return json.loads(data.decode("utf-8")), ident
    except (ValueError, RecursionError):
        return None, ident


def lock_is_live(info: Any) -> bool:
    """Whether the content of a lock file names a process that still holds it.

    Stale (``False``): not a lock of slv-mdao (not a JSON object with an integer pid); a
    lock of another host (slv-mdao cannot see its processes); one from another boot of this
    machine; a pid that is not alive; a pid alive with another start time than the
    lock's (the pid now belongs to another process). A lock without a host, start time or
    boot id (an older slv-mdao, or a system without ``/proc``) is judged by what it says.
    """
    if not isinstance(info, dict):
        return False
    pid = info.get("pid")
    if not isinstance(pid, int) or isinstance(pid, bool):
        return False
    host = info.get("host")
    if host is not None and host != socket.gethostname():
        return False
    boot, now_boot = info.get("boot"), boot_id()
    if boot is not None and now_boot is not None and boot != now_boot:
        return False
    if not _pid_alive(pid):
        return False
    start = info.get("start")
    now_start = process_start(pid)
    return not (start is not None and now_start is not None and start != now_start)


def lock_owner(folder: str | Path) -> int | None:
    """The pid holding the folder's lock if its process still holds it, else ``None``.

    :func:`lock_is_live` judges; a lock path that is not a regular file gives ``None`` too
    (:class:`FolderLock` refuses it).
    """
    try:
        info, _ = _read_lock(Path(folder) / LOCK_FILE, "run_dir")
    except InputError:
        return None
    return info["pid"] if lock_is_live(info) else None


#: Whether :class:`FolderLock` takes over live locks too (``--break-lock``).
_BREAK_LOCKS: list[bool] = [False]


@contextlib.contextmanager
def break_locks(enabled: bool = True):
    """While active (and ``enabled``), :class:`FolderLock` takes over a live lock too.

    ``--break-lock``: for a lock whose process runs on this host but is not slv-mdao
    working on the folder (a pid reused in another way than the checks see). A warning
    names the pid whose lock is broken.
    """
    before = _BREAK_LOCKS[0]
    _BREAK_LOCKS[0] = bool(enabled) or before
    try:
        yield
    finally:
        _BREAK_LOCKS[0] = before


def _describe_owner(info: dict[str, Any]) -> str:
    when = info.get("t")
    try:
        since = time.strftime(", since %Y-%m-%d %H:%M:%S", time.localtime(float(when)))
    except (TypeError, ValueError, OverflowError, OSError):
        since = ""
    return f"pid {info['pid']}{since}"


def _create_lock(path: Path, info: str) -> bool:
    """Create the lock file ``path`` holding ``info``, whole or not at all.

    The record is written to a file of this process beside it, then hard-linked to
    ``path`` (a link fails if ``path`` exists): no other process ever reads an empty lock,
    which it would judge stale and take over. On a file system without hard links the lock
    is created with ``O_EXCL`` and written after.

    Returns
    -------
    bool
        ``False`` if ``path`` exists (held by someone, or stale).
    """
    fresh = path.with_name(f"{LOCK_FILE}.new-{os.getpid()}-{time.monotonic_ns()}")
    flags = os.O_CREAT | os.O_EXCL | os.O_WRONLY | getattr(os, "O_NOFOLLOW", 0)
    try:
        with os.fdopen(os.open(fresh, flags, 0o644), "w") as fh:
            fh.write(info)  # a full disk or a folder it may not write: OSError, raised
        try:
            os.link(fresh, path, follow_symlinks=False)
            return True
        except FileExistsError:
            return False
        except OSError:  # no hard links on this file system
            pass
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(fresh)
    try:
        fd = os.open(path, flags, 0o644)
    except FileExistsError:
        return False
    with os.fdopen(fd, "w") as fh:
        fh.write(info)
    return True


@contextlib.contextmanager
def _takeover_mutex(folder: Path):
    """Hold an exclusive ``flock`` on the folder itself while a stale lock is taken over.

    The kernel drops it when its process dies, so it is never stale and leaves no file.
    Where ``flock`` does not exist (not POSIX) or the file system refuses it on a folder
    (NFS), the take-over runs without it.
    """
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        yield
        return
    try:
        if fcntl is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # drops the flock


class FolderLock:
    """An exclusive lock on a folder: ``LOCK_FILE``, created whole (:func:`_create_lock`).

    The file holds :func:`lock_record`: the pid, the host, the time, the process's start
    time and the boot id. A lock that no process holds any more (:func:`lock_is_live`: a
    dead pid, another host, another boot, a pid reused by another process, or content that
    is not a lock of slv-mdao) is stale and taken over; one held by a live process of this
    host is refused in one line that says how to clear it. A lock path that is a folder, a
    link or another file that is not regular is refused, never removed.

    Taking over happens under an exclusive ``flock`` of the folder (:func:`_takeover_mutex`):
    the lock is read, judged and moved aside by one process at a time, and a second process
    that judged the same stale lock reads the winner's fresh lock once it gets the ``flock``
    and is refused. Without it, one process could move aside the fresh lock of another and a
    third create its own: two holders. The moved-aside file is checked to be the one judged
    (its inode) and put back otherwise (a lock released and taken between the reading and
    the move, possible only under :func:`break_locks`).

    Parameters
    ----------
    folder : str or Path
        The folder (created if missing).
    flag : str
        How the folder was given (``--out``, ``--resume``, ``run_dir``), for the messages.
    """

    def __init__(self, folder: str | Path, flag: str = "--out") -> None:
        self.folder = Path(folder)
        self.path = self.folder / LOCK_FILE
        self.flag = flag
        self.held = False

    def acquire(self) -> FolderLock:
        """Take the lock; a stale lock is taken over (a live one too under :func:`break_locks`).

        Raises
        ------
        InputError
            When a live process holds the lock, or the lock path is not a regular file.
        """
        if self.folder.exists() and not self.folder.is_dir():
            raise InputError("command line", self.flag, str(self.folder), "is a file, not a folder")
        self.folder.mkdir(parents=True, exist_ok=True)
        info = json.dumps(lock_record())
        for _ in range(5):
            try:
                created = _create_lock(self.path, info)
            except OSError as exc:
                raise InputError(
                    "command line",
                    self.flag,
                    str(self.folder),
                    f"cannot create its lock {self.path} ({exc.strerror})",
                ) from None
            if created:
                self.held = True
                return self
            self._take_over_stale()
        raise InputError("command line", self.flag, str(self.folder), "cannot take its lock")

    def _take_over_stale(self) -> None:
        """Remove the lock file if it is stale (or broken on purpose); refuse a live one."""
        with _takeover_mutex(self.folder):
            owner, ident = _read_lock(self.path, self.flag)
            if ident is None:  # gone meanwhile: try again
                return
            live = lock_is_live(owner) and owner["pid"] != os.getpid()
            if live and not _BREAK_LOCKS[0]:
                raise InputError(
                    "command line",
                    self.flag,
                    str(self.folder),
                    f"in use by another slv-mdao process ({_describe_owner(owner)}, on this "
                    "host); wait for it to end, or, if that process is not slv-mdao working "
                    f"on this folder, pass --break-lock (or delete {self.path})",
                )
            if live:
                print(
                    f"slv-mdao: warning: --break-lock: taking over the lock of "
                    f"{_describe_owner(owner)} on {self.folder}",
                    file=sys.stderr,
                    flush=True,
                )
            aside = self.path.with_name(f"{LOCK_FILE}.stale-{os.getpid()}-{time.monotonic_ns()}")
            try:
                os.rename(self.path, aside)
            except FileNotFoundError:  # released meanwhile
                return
            try:
                st = os.lstat(aside)
                if (st.st_dev, st.st_ino) != ident:  # released and taken meanwhile
                    with contextlib.suppress(OSError):
                        os.link(aside, self.path, follow_symlinks=False)
            finally:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(aside)

    def release(self) -> None:
        """Remove the lock file (if this process holds it)."""
        if self.held:
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()
            self.held = False

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


def folder_holds_run(folder: str | Path) -> list[str]:
    """The entries of a folder other than its lock file (empty list: a free folder)."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    return sorted(p.name for p in folder.iterdir() if not p.name.startswith(LOCK_FILE))


def claim_folder(
    folder: str | Path, overwrite: bool = False, resume: bool = False, flag: str = "--out"
) -> FolderLock:
    """Lock a run folder for a new run (or a resumed one); refuse to replace a run silently.

    Parameters
    ----------
    folder : str or Path
        The run folder.
    overwrite : bool
        Remove the run's files of a non-empty folder (other files are left alone).
    resume : bool
        The folder is expected to hold a run to continue: nothing is removed.
    flag : str
        How the folder was given, for the message.

    Returns
    -------
    FolderLock
        The held lock; release it when the run ends.

    Raises
    ------
    InputError
        When another process holds the folder, or it holds files and neither
        ``overwrite`` nor ``resume`` is given.
    """
    lock = FolderLock(folder, flag=flag).acquire()
    try:
        present = folder_holds_run(folder)
        if present and not (overwrite or resume):
            raise InputError(
                "command line",
                flag,
                str(folder),
                f"not empty ({', '.join(present[:4])}{', ...' if len(present) > 4 else ''}): "
                "pass --resume to continue a stopped run, --overwrite to replace it, or choose "
                "another folder",
            )
        if overwrite and not resume:  # a link among them is removed, never followed
            for name in RUN_FOLDER_ENTRIES:
                safe_files.remove(folder, Path(folder) / name)
            for p in Path(folder).glob(RECORDER_FILE + "_*"):  # an MPI run's rank files
                safe_files.remove(folder, p)
    except BaseException:
        lock.release()
        raise
    return lock


def package_versions() -> dict[str, str]:
    """Versions of slv_mdao, OpenMDAO, pymoo, numpy and Python."""
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for dist in ("slv_mdao", "openmdao", "pymoo", "numpy", "scipy"):
        try:
            out[dist] = version(dist)
        except PackageNotFoundError:
            out[dist] = "unknown"
    out["python"] = sys.version.split()[0]
    return out


def write_json_atomic(path: str | Path, data: Any, root: str | Path | None = None) -> None:
    """Write JSON to ``path`` through a fresh temporary file and a rename (never half a file).

    Through :func:`slv_mdao.safe_files.write_json`: a symbolic link or special file at
    ``path``, or a link on the way from ``root`` (default: ``path``'s folder), is refused;
    a full disk raises :class:`~slv_mdao.safe_files.DiskFaultError` and keeps the old file.
    """
    path = Path(path)
    safe_files.write_json(path.parent if root is None else root, path, data)


def write_settings(folder: str | Path, settings: dict[str, Any]) -> dict[str, Any]:
    """Write ``run.json``: the effective settings of the run, at its start.

    Parameters
    ----------
    folder : str or Path
        The run folder.
    settings : dict
        The command's settings (algorithm, population, generations, seed, budget, ...);
        the package versions, the pid, the host, the start time and ``"status":
        "running"`` are added.

    Returns
    -------
    dict
        What was written.
    """
    data = {
        "status": "running",
        **settings,
        "versions": package_versions(),
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    write_json_atomic(Path(folder) / RUN_FILE, data)
    return data


def update_status(folder: str | Path, status: str, **extra: Any) -> None:
    """Set ``status`` (``finished``, ``interrupted``, ``failed: disk full``, ...) in ``run.json``.

    On a full disk the atomic write may find no room for its temporary file: the status is
    then written over the file in place, within the blocks it already holds
    (:func:`slv_mdao.safe_files.rewrite_in_place`), so that ``run.json`` never keeps saying
    ``running`` after the run stopped.
    """
    path = Path(folder) / RUN_FILE
    try:
        data = read_folder_json(Path(folder) / RUN_FILE)
    except InputError:
        return
    if not isinstance(data, dict):
        return
    data.update(status=status, ended=time.strftime("%Y-%m-%dT%H:%M:%S%z"), **extra)
    try:
        write_json_atomic(path, data)
    except safe_files.DiskFaultError:
        with contextlib.suppress(OSError, InputError):
            safe_files.rewrite_in_place(folder, path, json.dumps(data).encode())
    except (OSError, InputError):
        pass


def check_recorder(path: str | Path, flag: str = "run_dir") -> None:
    """Refuse a recorder file that this package does not read, before any reader opens it.

    A run folder may come from someone else. OpenMDAO's ``CaseReader`` unpickles the
    metadata of older recorder formats, and unpickling runs code, so a crafted
    ``cases.sqlite`` with an old ``format_version`` could run anything once a reader opens
    it; and the format it reads stores zlib-compressed metadata, which a crafted file can
    make inflate to gigabytes. This opens the file read-only with
    :func:`slv_mdao.storage.recording.open_recorder` (no OpenMDAO reader, no pickle): a
    regular file of a bounded size, the known format, bounded row counts, and compressed
    metadata that inflates to at most
    :data:`~slv_mdao.storage.recording.MAX_INFLATED_METADATA_B` bytes, counted in chunks
    that are not kept. The package's own reader
    (:func:`slv_mdao.storage.recording.read_driver_cases`) then reads JSON only, under the
    same bounds.

    Parameters
    ----------
    path : str or Path
        The recorder file (``cases.sqlite``).
    flag : str
        How the folder was given (``run_dir``, ``--resume``), for the message.

    Raises
    ------
    InputError
        A file that is not an SQLite recorder, whose format is not in
        :data:`~slv_mdao.storage.recording.KNOWN_RECORDER_FORMATS`, or that exceeds a bound.
    """
    path = Path(path)
    try:
        open_recorder(path, readonly=True).close()
    except RecorderError as exc:
        raise InputError("command line", flag, str(path), str(exc)) from None
    except sqlite3.Error as exc:
        raise InputError(
            "command line", flag, str(path), f"cannot be read as an OpenMDAO recorder ({exc})"
        ) from None


def recorder_cases(path: str | Path) -> int:
    """The driver cases a recorder file holds, its bounds checked (:func:`open_recorder`).

    Raises
    ------
    ValueError, sqlite3.Error
        As :func:`slv_mdao.storage.recording.open_recorder`.
    """
    conn = open_recorder(path)
    try:
        return int(conn.execute("SELECT COUNT(*) FROM driver_iterations").fetchone()[0])
    finally:
        conn.close()


def half_created(path: str | Path, table: str) -> bool:
    """Whether a file is what a writer killed in its first milliseconds leaves.

    An empty file, or an SQLite file without ``table`` (the recorder's ``metadata``, the
    resume log's ``meta``) or with ``table`` empty. Opening it rolls back the hot journal a
    killed writer may leave. A link, or a file that is not SQLite, is not.
    """
    path = Path(path)
    try:
        st = path.lstat()
    except OSError:
        return False
    if not stat.S_ISREG(st.st_mode):
        return False
    if st.st_size == 0:
        return True
    try:
        conn = sqlite3.connect(f"{path.absolute().as_uri()}?mode=rw", uri=True)
        try:
            tables = {n for (n,) in conn.execute("SELECT name FROM sqlite_master")}
            if table not in tables:
                return True
            return conn.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0] == 0  # noqa: S608
        finally:
            conn.close()
    except sqlite3.Error:
        return False


def choose_recorded(live: Path, aside: Path, kind: str, flag: str = "--resume") -> Path | None:
    """Which of a stopped run's file and its set-aside copy holds the cases to continue from.

    A resume sets the stopped run's file ``live`` aside (``cases.sqlite`` to
    ``cases.replayed.sqlite``, ``cases.resume-log`` to ``cases.resume-log.replayed``) and
    records anew in ``live``; killed at any moment, it leaves both, either of which may be
    half-created (:func:`half_created`: empty, without tables, without cases, a hot
    journal beside it). The choice is made on their content: the one holding more cases
    (counted under the bounds of :func:`~slv_mdao.storage.recording.open_recorder`; the
    set-aside one on a tie); the other is to be discarded, whatever it holds. The chosen one must be
    readable or half-created, else the folder is refused.

    Parameters
    ----------
    live, aside : Path
        The two files (either may be missing).
    kind : str
        ``"recorder"`` or ``"resume-log"``.
    flag : str
        How the folder was given, for the message.

    Returns
    -------
    Path or None
        The file to continue from; ``None`` when neither holds a case (the run starts from
        its start).

    Raises
    ------
    InputError
        The chosen file cannot be read and is not half-created: a file of another format,
        past a bound, or not SQLite (one line naming it).
    """
    from slv_mdao.storage.recorder import resume_log_cases

    count, table = (
        (recorder_cases, "metadata") if kind == "recorder" else (resume_log_cases, "meta")
    )

    def held(path: Path) -> tuple[int, Exception | None]:
        if not os.path.lexists(path):
            return -1, None
        try:
            return count(path), None
        except (ValueError, sqlite3.Error, OSError) as exc:
            return 0, exc

    (n_live, e_live), (n_aside, e_aside) = held(live), held(aside)
    keep, n, exc = (live, n_live, e_live) if n_live > n_aside else (aside, n_aside, e_aside)
    if n < 0:
        return None
    if exc is not None and not half_created(keep, table):
        reason = (
            f"cannot be read as an OpenMDAO recorder ({exc})"
            if isinstance(exc, sqlite3.Error)
            else f"cannot be read ({exc})"
            if not isinstance(exc, RecorderError)
            else str(exc)
        )
        raise InputError("command line", flag, str(keep), reason)
    return keep if n > 0 else None


def check_writable_folder(folder: str | Path, flag: str) -> None:
    """Refuse a folder this process cannot create files in, before any work starts.

    Writes and removes a temporary file: that catches a read-only mount and an account
    that permissions do not stop (root) the same way as the file the command would write.

    Raises
    ------
    InputError
        Naming ``flag`` and the folder: missing, not a folder, or not writable.
    """
    folder = Path(folder)
    if not folder.exists():
        raise InputError("command line", flag, str(folder), "folder does not exist")
    if not folder.is_dir():
        raise InputError("command line", flag, str(folder), "is not a folder")
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".slv-mdao-write-check-")
    except OSError as exc:
        raise InputError(
            "command line", flag, str(folder), f"cannot be written ({exc.strerror})"
        ) from None
    os.close(fd)
    os.unlink(name)


def read_settings(folder: str | Path) -> dict[str, Any] | None:
    """The content of ``run.json`` (``None`` when the folder has none).

    A ``"running"`` status whose process is gone is reported as ``"killed"``.

    Raises
    ------
    InputError
        A ``run.json`` that is not the package's
        (:func:`~slv_mdao.storage.json_files.read_folder_json`).
    """
    data = read_folder_json(Path(folder) / RUN_FILE, optional=True)
    if data is None:
        return None
    if data.get("status") == "running" and lock_owner(folder) is None:
        data["status"] = "killed"
    return data
