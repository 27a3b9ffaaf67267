"""The one place where slv_mdao touches private OpenMDAO and pymoo API.

Everything here is an extension point the frameworks use internally but do not document as
public: an underscore method that a subclass overrides, or an underscore attribute that no
public call exposes. Each use says why it is needed, and ``tests/test_adapter.py`` has a
test per use that fails loudly (naming the hook) when an upstream release renames or
changes what it does (behaviour, never upstream source text). ``pyproject.toml`` allows
OpenMDAO 3 from 3.45 and pymoo 0.6; CI installs the newest releases the registry serves.

The classes below turn each private hook into a public, documented method that the
package's own classes implement (``docs/upstream.md`` writes up the ones that belong in the
frameworks as proposed changes):

=====================================  ==========================================
upstream hook (private)                public method of ours
=====================================  ==========================================
``Driver._run_solve_nonlinear``        ``GuardedDriverBase.run_evaluation``
``Driver._get_recorder_metadata``      ``GuardedDriverBase.evaluation_metadata``
``Driver._declare_options``            ``GuardedDriverBase.declare_extra_options``
``Driver._get_name``                   ``GuardedDriverBase.driver_name``
``System._clear_iprint``               :func:`clear_solver_print_stack`
``Driver._problem`` (weak reference)   :func:`problem_of`
``Component._no_check_partials``       :func:`exclude_from_check_partials`
``SqliteRecorder._initialize_database``  ``ConfiguredSqliteRecorder.configure_connection``
``SqliteRecorder.connection`` (commits)  ``ConfiguredSqliteRecorder.flush`` (batched commits)
``SqliteRecorder._abs2prom``, the case's  ``ConfiguredSqliteRecorder.promoted_outputs``,
``_iteration_coordinate``                 ``ConfiguredSqliteRecorder.case_iteration``
``Driver._rec_mgr`` (its recorders)    :func:`recorders_of`
``Survival._do`` (pymoo)               ``SurvivalBase.survive``
``Sampling._do`` (pymoo)               ``SamplingBase.sample``
``Evaluator._eval`` (pymoo)            ``BatchEvaluatorBase.evaluate_batch``
``pymooDriver._problem_comm``          :func:`population_comm`
SqliteRecorder's per-rank files        :func:`merge_rank_recordings`
pymooDriver's ``name__i`` variables    :func:`pymoo_variable_name`
SqliteRecorder's table layout          :func:`read_driver_cases`
``pymooDriver._setup_driver`` checks   :class:`MixedMultiObjectiveMixin`
the ``_auto_ivc.`` source prefix       :func:`is_automatic_ivc_output`
``ElementwiseDuplicateElimination._do``  :class:`HashedMixedDuplicateElimination`
=====================================  ==========================================
"""

from __future__ import annotations

import json
import os
import re
import sqlite3
import time
import zlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import openmdao.api as om
from openmdao.core.driver import Driver
from openmdao.utils.record_util import create_local_meta
from pymoo.core.evaluator import Evaluator
from pymoo.core.mixed import MixedVariableDuplicateElimination
from pymoo.core.sampling import Sampling
from pymoo.core.survival import Survival


def pymoo_variable_name(name: str, index: int = 0) -> str:
    """The key of design variable ``name``'s entry ``index`` in a pymoo mixed-variable design.

    ``pymooDriver`` names MixedVariableGA's variables ``f"{name}__{index}"`` (its
    ``x_info``); the format is not documented, and the search reads the motor pair from it.
    """
    return f"{name}__{index}"


def is_automatic_ivc_output(source: str) -> bool:
    """Whether ``source`` is an output of OpenMDAO's automatic ``IndepVarComp``.

    ``source`` is ``System.get_source`` of a promoted input; the input is then a free
    parameter.

    The automatic IVC is the subsystem ``_auto_ivc``; no public call says whether an input
    is connected to it before ``final_setup`` (``Problem.list_indep_vars`` needs it).
    """
    return source.startswith("_auto_ivc.")


#: ``SqliteRecorder`` file formats whose tables :func:`read_driver_cases` knows.
KNOWN_RECORDER_FORMATS = (14,)


def driver_case_iteration(coordinate: str) -> int | None:
    """The iteration number of a recorded driver case from its name, ``None`` if another form.

    A driver case is named ``rank<r>:<driver name>|<iteration>`` (its
    ``iteration_coordinate``); the driver of ``optimize`` numbers its evaluations from 0
    (the initial point), so the number says which evaluation a case was, also when the
    recorder holds only some of them (``--record``).
    """
    m = _DRIVER_COORD.match(coordinate or "")
    return int(m.group(3)) if m else None


#: The most that the zlib-compressed metadata of one recorder file may inflate to, all its
#: values together (bytes). ``SqliteRecorder`` compresses ``abs2prom``, ``prom2abs``,
#: ``abs2meta``, ``var_settings`` and ``conns`` (table ``metadata``) and the system and
#: solver options (``system_metadata``, ``solver_metadata``): the paper model's inflate to
#: 0.33 MB in all (``abs2meta``, the largest, to 0.18 MB), so a model a hundred times larger
#: fits. A crafted file whose 1 MB of metadata inflates to 1 GB is refused once 64 MB are
#: inflated, in chunks of 1 MB that are not kept.
MAX_INFLATED_METADATA_B = 64 * 2**20
#: The longest value (text or blob) a recorder row may hold, bytes: SQLite's
#: ``SQLITE_LIMIT_LENGTH`` on the connection, so that no single value costs more memory.
#: The paper model's longest is the driver's ``model_viewer_data``, 0.18 MB; a recorded
#: case's outputs take 1.5 kB.
MAX_RECORDER_VALUE_B = 16 * 2**20
#: The most driver cases a recorder file may hold: ten times the 1.2 million evaluations of
#: the largest run whose resources ``optimize`` estimates in ``docs/runs.md``.
MAX_RECORDER_CASES = 12_000_000
#: The most rows of each metadata table (the paper model's ``system_metadata`` has 32,
#: ``solver_metadata`` 8; ``metadata`` holds one).
MAX_METADATA_ROWS = 10_000
#: The largest recorder file read, bytes: :data:`MAX_RECORDER_CASES` cases at ten times the
#: 2.2 kB a case of the paper model. A larger file is refused before SQLite opens it.
MAX_RECORDER_FILE_B = MAX_RECORDER_CASES * 22_000
#: The zlib-compressed columns of each ``SqliteRecorder`` metadata table (format 14).
COMPRESSED_METADATA = {
    "metadata": ("abs2prom", "prom2abs", "abs2meta", "var_settings", "conns"),
    "system_metadata": ("scaling_factors", "component_metadata"),
    "solver_metadata": ("solver_options",),
}
#: The tables of a recorder file that the package reads or checks.
_RECORDER_TABLES = ("metadata", "driver_iterations", "driver_metadata", *COMPRESSED_METADATA)
#: Bytes inflated at a time by :func:`inflate_bounded`.
_INFLATE_CHUNK_B = 2**20


class RecorderError(ValueError):
    """A recorder file that this package does not read: another format, or past a bound."""


class _InflatedTooFarError(RecorderError):
    """Compressed data that inflates past the bound."""


def _inflate_chunks(blob: bytes, limit: int):
    """The inflated chunks of ``blob``; :class:`RecorderError` past ``limit`` bytes."""
    d = zlib.decompressobj()
    data, size = bytes(blob), 0
    try:
        while data:
            chunk = d.decompress(data, min(_INFLATE_CHUNK_B, limit - size + 1))
            size += len(chunk)
            if size > limit:
                raise _InflatedTooFarError(f"inflates past {limit:,} bytes")
            yield chunk
            data = d.unconsumed_tail
            if d.eof:
                break
    except zlib.error as exc:
        raise RecorderError(f"not zlib-compressed data ({exc})") from None
    if not d.eof:
        raise RecorderError("zlib data cut short")


def inflate_bounded(blob: bytes, limit: int | None = None) -> bytes:
    """``zlib.decompress(blob)``, refusing to inflate past ``limit`` bytes.

    ``limit`` defaults to :data:`MAX_INFLATED_METADATA_B`.

    Inflates in chunks of at most 1 MB (``zlib.decompressobj`` with ``max_length``): a zlib
    bomb costs at most ``limit`` bytes of work and memory before it is refused.

    Raises
    ------
    RecorderError
        The data inflates past ``limit``, is not zlib data, or is cut short.
    """
    limit = MAX_INFLATED_METADATA_B if limit is None else limit
    return b"".join(_inflate_chunks(blob, limit))


def inflated_size(blob: bytes, limit: int | None = None) -> int:
    """The inflated size of zlib data, counted in chunks of 1 MB that are not kept.

    ``limit`` defaults to :data:`MAX_INFLATED_METADATA_B`.

    Raises
    ------
    RecorderError
        As :func:`inflate_bounded`.
    """
    limit = MAX_INFLATED_METADATA_B if limit is None else limit
    return sum(len(c) for c in _inflate_chunks(blob, limit))


def open_recorder(path: str | Path, readonly: bool = False) -> sqlite3.Connection:
    """An SQLite connection to a recorder file from anywhere, once its bounds are checked.

    - the file is a regular file (not a link, a folder, a device or a FIFO) of at most
      :data:`MAX_RECORDER_FILE_B` bytes;
    - the connection refuses any value longer than :data:`MAX_RECORDER_VALUE_B` (Python
      3.11 and later);
    - the tables read are tables (a view could compute anything on a ``SELECT``);
    - the format is one of :data:`KNOWN_RECORDER_FORMATS` (the older ones hold pickles);
    - the driver cases number at most :data:`MAX_RECORDER_CASES`, each metadata table's
      rows :data:`MAX_METADATA_ROWS`;
    - every compressed metadata value (:data:`COMPRESSED_METADATA`) inflates to at most
      :data:`MAX_INFLATED_METADATA_B` bytes, all of them together (counted, not kept).

    ``om.CaseReader`` can then read the file without inflating past these bounds.

    Parameters
    ----------
    path : str or Path
        The recorder file.
    readonly : bool
        Open it read-only: nothing in the file or beside it changes (a file that a killed
        writer left with a hot journal then cannot be read).

    Returns
    -------
    sqlite3.Connection
        Open; the caller closes it.

    Raises
    ------
    RecorderError
        A bound or the format is not met (the message says which).
    sqlite3.Error
        Not an SQLite file, or without the tables of a recorder.
    """
    import stat

    path = Path(path)
    try:
        st = path.lstat()
    except OSError as exc:
        raise RecorderError(f"cannot be read ({exc.strerror})") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a symbolic link" if stat.S_ISLNK(st.st_mode) else "not a regular file"
        raise RecorderError(f"{kind}: not read")
    if st.st_size > MAX_RECORDER_FILE_B:
        raise RecorderError(f"{st.st_size:,} bytes, more than {MAX_RECORDER_FILE_B:,}")
    uri = f"{path.absolute().as_uri()}?mode={'ro' if readonly else 'rw'}"
    conn = sqlite3.connect(uri, uri=True)
    try:
        if hasattr(conn, "setlimit"):  # Python 3.11 and later
            conn.setlimit(sqlite3.SQLITE_LIMIT_LENGTH, MAX_RECORDER_VALUE_B)
        _check_recorder_tables(conn)
    except BaseException:
        conn.close()
        raise
    return conn


def _check_recorder_tables(conn: sqlite3.Connection) -> None:
    """The table checks of :func:`open_recorder`."""
    kinds: dict[str, tuple[str, str]] = {
        name: (kind, sql or "")
        for name, kind, sql in conn.execute("SELECT name, type, sql FROM sqlite_master")
    }
    for table in _RECORDER_TABLES:
        kind, sql = kinds.get(table, ("table", ""))
        if re.match(r"\s*CREATE\s+VIRTUAL", sql, re.IGNORECASE):
            kind = "virtual table"
        if kind != "table":
            raise RecorderError(f"{table} is a {kind}, not a table: refused unread")
    rows = conn.execute("SELECT format_version FROM metadata LIMIT 2").fetchall()
    fmt = rows[0][0] if rows else None
    if fmt not in KNOWN_RECORDER_FORMATS:
        raise RecorderError(
            f"recorder format_version {fmt!r} is not the one this package reads "
            f"{KNOWN_RECORDER_FORMATS}: format {fmt!r} is refused unread (older formats hold "
            "pickled data, which runs code when read)"
        )
    if len(rows) > 1:
        raise RecorderError("its metadata table holds more than one row")
    (n,) = conn.execute("SELECT COUNT(*) FROM driver_iterations").fetchone()
    if n > MAX_RECORDER_CASES:
        raise RecorderError(f"{n:,} driver cases, more than {MAX_RECORDER_CASES:,}")
    left = MAX_INFLATED_METADATA_B
    for table, columns in COMPRESSED_METADATA.items():
        if table not in kinds:
            continue
        (n,) = conn.execute(f"SELECT COUNT(*) FROM {table}").fetchone()  # noqa: S608
        if n > MAX_METADATA_ROWS:
            raise RecorderError(f"{table} holds {n:,} rows, more than {MAX_METADATA_ROWS:,}")
        for row in conn.execute(f"SELECT {', '.join(columns)} FROM {table}"):  # noqa: S608
            for column, blob in zip(columns, row, strict=True):
                if blob is None:
                    continue
                if not isinstance(blob, bytes):
                    raise RecorderError(f"{table}.{column} is not compressed data")
                try:
                    left -= inflated_size(blob, left)
                except RecorderError as exc:
                    why = (
                        f"its compressed metadata inflates past {MAX_INFLATED_METADATA_B:,} "
                        "bytes in all (a zlib bomb?)"
                        if isinstance(exc, _InflatedTooFarError)
                        else str(exc)
                    )
                    raise RecorderError(f"{table}.{column}: {why}: refused unread") from None


def read_driver_cases(path: str | Path) -> list[dict[str, Any]]:
    """Every driver case of a ``SqliteRecorder`` file, in recording order, read in bulk.

    Returns one dict per case: ``success`` (bool), ``msg`` (str), ``outputs`` (promoted
    name -> list of floats, as recorded), ``iteration`` (the number in the case's name,
    :func:`driver_case_iteration`; its position in the file when the name has another form).

    ``om.CaseReader.get_case`` builds a ``Case`` object per call and costs about 2.5 ms a
    case (55 s for a 20,000-case run); the recorder's tables (``driver_iterations``, JSON
    outputs keyed by absolute names, and the zlib-compressed JSON ``abs2prom`` of
    ``metadata``) are not a public format, but reading them is 100 times faster. The file is
    opened by :func:`open_recorder` (its format, size and inflated metadata bounded:
    :class:`RecorderError`, a ``ValueError``); a file whose values are not those of a
    recorder raises ``ValueError`` (``tests/test_adapter.py`` compares this with
    ``CaseReader``).
    """
    conn = open_recorder(path)
    try:
        (blob,) = conn.execute("SELECT abs2prom FROM metadata").fetchone()
        abs2prom = _json_object(inflate_bounded(blob).decode("ascii"), "abs2prom") if blob else {}
        abs2prom = abs2prom.get("output", {})
        rows = conn.execute(
            "SELECT success, msg, outputs, iteration_coordinate FROM driver_iterations ORDER BY id"
        ).fetchall()
    except UnicodeDecodeError:
        raise ValueError("abs2prom is not ASCII JSON") from None
    finally:
        conn.close()
    if not isinstance(abs2prom, dict) or not all(isinstance(v, str) for v in abs2prom.values()):
        raise ValueError("abs2prom has no 'output' mapping of names")
    cases = []
    for i, (success, msg, outputs, coordinate) in enumerate(rows):
        raw = _json_object(outputs, f"case {i + 1}'s outputs") if outputs else {}
        n = driver_case_iteration(coordinate if isinstance(coordinate, str) else "")
        cases.append(
            {
                "success": bool(success) if success is not None else True,
                "msg": msg if isinstance(msg, str) else "",
                "outputs": {abs2prom.get(k, k): v for k, v in raw.items()},
                "iteration": i if n is None else n,
            }
        )
    return cases


def _json_object(text: Any, what: str) -> dict[str, Any]:
    """A JSON object of a recorder's column; ``ValueError`` for anything else."""
    try:
        value = json.loads(text)
    except (ValueError, TypeError, RecursionError) as exc:
        raise ValueError(f"{what} is not JSON ({type(exc).__name__})") from None
    if not isinstance(value, dict):
        raise ValueError(f"{what} is not a JSON object")
    return value


def exclude_from_check_partials(component: om.ExplicitComponent) -> None:
    """Tell ``check_partials`` to skip a component that declares no partials.

    ``Component._no_check_partials`` is the flag OpenMDAO's own components (e.g.
    ``ExecComp`` with no inputs) set; without it, a component whose derivatives come from an
    enclosing group's finite difference is reported with empty or zero partials.
    """
    component._no_check_partials = True


def problem_of(driver: om.Driver) -> om.Problem:
    """The problem a driver belongs to.

    OpenMDAO keeps it as the weak reference ``Driver._problem``; there is no public
    accessor, and the driver needs the model to read values and clear solver state.
    """
    return driver._problem()


def clear_solver_print_stack(model: om.Group) -> None:
    """Reset the solvers' iteration-print stack after an evaluation that raised.

    ``System._clear_iprint`` is what OpenMDAO's own drivers call after a failed evaluation
    (e.g. ``pymooDriver._handle_callback_exception``); without it the next evaluation's
    solver output is indented one level deeper for every failure.
    """
    model._clear_iprint()


class GuardedDriverBase(om.pymooDriver):
    """``om.pymooDriver`` with its private hooks routed to public methods.

    Subclasses implement :meth:`run_evaluation`, :meth:`evaluation_metadata`,
    :meth:`declare_extra_options` and :meth:`driver_name`.
    """

    # -- private hooks --------------------------------------------------------------------
    def _run_solve_nonlinear(self):
        # Driver._run_solve_nonlinear is the one call every model evaluation of
        # pymooDriver passes through (the initial point, each individual, the final
        # re-evaluation), inside the driver's recording context: failures handled here are
        # still recorded, with our metadata.
        return self.run_evaluation(super()._run_solve_nonlinear)

    def _get_recorder_metadata(self, case_name):
        # Driver._get_recorder_metadata builds the metadata (success flag, message) that
        # the recorder stores with each case; OpenMDAO offers no public way to set them.
        meta = create_local_meta(case_name)
        meta.update(self.evaluation_metadata())
        return meta

    def _declare_options(self):
        # Driver._declare_options is where a driver subclass declares its options (the
        # pattern of every OpenMDAO driver).
        super()._declare_options()
        self.declare_extra_options(self.options)

    def _get_name(self):
        # Driver._get_name is the driver's name in recorded case names and reports.
        return self.driver_name()

    # -- public methods to implement ------------------------------------------------------
    def run_evaluation(self, run_model: Callable[[], Any]) -> Any:
        """Run one model evaluation (``run_model()``); override to guard it."""
        return run_model()

    def evaluation_metadata(self) -> dict[str, Any]:
        """Metadata recorded with the current case (``success``, ``msg``)."""
        return {}

    def declare_extra_options(self, options) -> None:
        """Declare options beyond pymooDriver's."""

    def driver_name(self) -> str:
        """Name of the driver in recorded case names."""
        return super()._get_name()


#: What a mixed-variable multi-objective pymooDriver supports (``Driver.supports`` keys).
MIXED_MULTIOBJECTIVE_SUPPORTS: tuple[str, ...] = (
    "inequality_constraints",
    "two_sided_constraints",
    "equality_constraints",
    "linear_constraints",
    "multiple_objectives",
    "integer_design_vars",
)


class MixedMultiObjectiveMixin:
    """Lets a pymooDriver subclass run MixedVariableGA on more than one objective.

    ``pymooDriver._setup_driver`` (3.45) sets the driver's ``supports`` flags from the
    optimizer's *name* and refuses a second objective unless the name is one of its
    multi-objective algorithms (NSGA-II, ...), none of which takes integer variables, and
    refuses integer variables unless the name is ``MixedVariableGA``: a mixed-variable
    multi-objective problem is refused either way, although pymoo's ``MixedVariableGA``
    solves it when given a multi-objective survival (rank and crowding, through
    ``alg_settings``). Put first in the bases: ``class D(MixedMultiObjectiveMixin,
    SomePymooDriver)``.
    """

    def _setup_driver(self, problem):
        # Driver._setup_driver (the generic part: design variables, responses, scaling),
        # then what pymooDriver._setup_driver does after it (its flags, _model_ran and the
        # algorithm class), without the two refusals; tests/test_adapter.py compares the
        # result with the stock method on a one-objective problem and checks that the
        # stock method still ends with these statements.
        Driver._setup_driver(self, problem)
        self.supports._read_only = False
        for key in MIXED_MULTIOBJECTIVE_SUPPORTS:
            self.supports[key] = True
        self.supports._read_only = True
        self._model_ran = False
        self.alg_class = self.get_algorithm(self.options["optimizer"])


def recorders_of(driver: om.Driver) -> list:
    """The recorders attached to a driver (``driver.add_recorder``), in the order added.

    OpenMDAO keeps them in the driver's private recording manager (``Driver._rec_mgr``,
    a ``RecordingManager`` whose list is ``_recorders``); no public call lists them, and the
    driver must flush a batching recorder when its run ends.
    """
    return list(driver._rec_mgr._recorders)


class _BatchedCommits:
    """A SQLite connection whose ``with`` blocks (one per recorded case) commit in batches.

    ``SqliteRecorder`` writes each case inside ``with self.connection as c:``, which
    commits at the end of the block. This stand-in for the connection gives each block a
    savepoint instead (a case that fails half-written is rolled back alone, the cases before
    it stay) and commits when ``max_cases`` cases are pending or ``max_seconds`` have passed
    since the last commit; :meth:`commit` commits the rest. Everything else goes to the
    real connection.
    """

    def __init__(self, conn: sqlite3.Connection, max_cases: int, max_seconds: float) -> None:
        self.raw = conn
        self.max_cases = max_cases
        self.max_seconds = max_seconds
        self.pending = 0
        self._last_commit = time.monotonic()

    def __bool__(self) -> bool:
        return True

    def __getattr__(self, name):
        return getattr(self.raw, name)

    def __enter__(self) -> sqlite3.Connection:
        if not self.raw.in_transaction:
            self.raw.execute("BEGIN")
        self.raw.execute("SAVEPOINT slv_mdao_case")
        return self.raw

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is not None:
            try:  # drop the half-written case, keep (and commit) the ones before it
                self.raw.execute("ROLLBACK TO slv_mdao_case")
                self.raw.execute("RELEASE slv_mdao_case")
                self.commit()
            except sqlite3.Error:  # the error already ended the transaction
                pass
            return False
        self.raw.execute("RELEASE slv_mdao_case")
        self.pending += 1
        if (
            self.pending >= self.max_cases
            or time.monotonic() - self._last_commit >= self.max_seconds
        ):
            self.commit()
        return False

    def commit(self) -> None:
        """Commit every pending case."""
        if self.raw.in_transaction:
            self.raw.commit()
        self.pending = 0
        self._last_commit = time.monotonic()


class ConfiguredSqliteRecorder(om.SqliteRecorder):
    """``om.SqliteRecorder`` whose connections are configured when opened, commits batched.

    Attributes
    ----------
    commit_every_cases : int
        Commit after this many recorded cases (1, the default: every case, as
        ``om.SqliteRecorder``).
    commit_every_seconds : float
        Commit at the first case recorded this long after the last commit (s).
    """

    commit_every_cases: int = 1
    commit_every_seconds: float = 0.0

    def _initialize_database(self, comm):
        # SqliteRecorder._initialize_database opens the connections (on the recording rank);
        # it is the only moment to set connection pragmas before the first case is written.
        super()._initialize_database(comm)
        for conn in self.connections():
            self.configure_connection(conn)
        # SqliteRecorder.connection is the connection every case is written through, as
        # ``with self.connection as c:`` (one commit per case); the stand-in batches those
        # commits. The metadata connection stays the real one (metadata commits at once).
        if self.connection is not None and self.commit_every_cases > 1:
            self.connection = _BatchedCommits(
                self.connection, self.commit_every_cases, self.commit_every_seconds
            )

    def _raw_connection(self):
        conn = getattr(self, "connection", None)
        return conn.raw if isinstance(conn, _BatchedCommits) else conn

    def connections(self) -> list:
        """The open SQLite connections of this recorder (cases and metadata)."""
        conns = [self._raw_connection(), getattr(self, "metadata_connection", None)]
        return [c for i, c in enumerate(conns) if c is not None and c not in conns[:i]]

    def pending_cases(self) -> int:
        """Cases recorded but not yet committed (0 when every commit is at once)."""
        conn = getattr(self, "connection", None)
        return conn.pending if isinstance(conn, _BatchedCommits) else 0

    def flush(self) -> None:
        """Commit every recorded case now (a no-op when nothing is pending).

        Raises
        ------
        sqlite3.Error
            If the commit fails (the cases since the last commit are then not in the file).
        """
        conn = getattr(self, "connection", None)
        if isinstance(conn, _BatchedCommits):
            conn.commit()

    def shutdown(self):
        """Commit the pending cases, then close as ``om.SqliteRecorder`` does."""
        self.flush()
        # SqliteRecorder.shutdown compares and closes ``connection``: give it the real one
        self.connection = self._raw_connection()
        super().shutdown()

    def configure_connection(self, conn) -> None:
        """Configure one freshly opened connection (override)."""

    def promoted_outputs(self, outputs: Mapping[str, Any]) -> dict[str, Any]:
        """A case's ``data["output"]`` keyed by promoted names, as the file's reader sees them.

        The recorder writes absolute names and keeps their promoted names in
        ``SqliteRecorder._abs2prom`` (stored in the file's metadata, which
        :func:`read_driver_cases` applies); no public call gives the mapping.
        """
        abs2prom = self._abs2prom["output"]
        return {abs2prom.get(k, k): v for k, v in outputs.items()}

    def case_iteration(self) -> int | None:
        """The iteration number of the case being recorded (:func:`driver_case_iteration`).

        ``CaseRecorder.record_iteration`` sets the case's name in the private
        ``_iteration_coordinate`` before it calls :meth:`record_iteration_driver`.
        """
        return driver_case_iteration(self._iteration_coordinate)


class SurvivalBase(Survival):
    """pymoo ``Survival`` whose selection is the public method :meth:`survive`."""

    def _do(self, problem, pop, *args, n_survive=None, **kwargs):
        # Survival._do is pymoo's extension point for a survival strategy: Survival.do
        # calls it after filtering; there is no public alternative.
        return self.survive(problem, pop, n_survive)

    def survive(self, problem, pop, n_survive):
        """The surviving individuals of ``pop`` (``n_survive`` of them)."""
        raise NotImplementedError


class SamplingBase(Sampling):
    """pymoo ``Sampling`` whose initial designs come from the public method :meth:`sample`."""

    def _do(self, problem, n_samples, *args, random_state=None, **kwargs):
        # Sampling._do is pymoo's extension point for an initial sampling: Sampling.do
        # calls it and wraps the designs into a Population; there is no public alternative.
        return self.sample(problem, n_samples, random_state)

    def sample(self, problem, n_samples: int, random_state) -> list:
        """``n_samples`` designs (for a mixed-variable problem: dicts keyed by variable)."""
        raise NotImplementedError


class HashedMixedDuplicateElimination(MixedVariableDuplicateElimination):
    """pymoo's ``MixedVariableDuplicateElimination``, deciding by hashing the designs.

    ``ElementwiseDuplicateElimination._do`` (pymoo 0.6) compares the designs pair by pair
    through ``is_equal`` (a Python call each: about 7,500 a generation of 50 offspring
    against a population of 100, a fiftieth of the GA loop). For designs that are dicts with
    the same keys and hashable values, none of them NaN, two designs are equal exactly when
    their value tuples are (``==`` per value, as ``is_equal``; equal numbers hash alike), so a
    set decides the same: in one population a design is a duplicate when an equal one comes
    *later* (the stock loop's ``j > i``), against another population when any is equal.
    Other designs go the stock way. ``tests/test_adapter.py`` compares both on populations
    with duplicates.
    """

    def _do(self, pop, other, is_duplicate):
        # ElementwiseDuplicateElimination._do: pymoo's extension point of the elimination
        pops = [pop] if other is None else [pop, other]
        names = None
        keyed = []
        for p in pops:
            rows = []
            for ind in p:
                x = ind.X
                if not isinstance(x, dict):
                    return super()._do(pop, other, is_duplicate)
                if names is None:
                    names = tuple(x)
                if len(x) != len(names):
                    return super()._do(pop, other, is_duplicate)
                try:
                    row = tuple(x[k] for k in names)
                    hash(row)
                except (KeyError, TypeError):
                    return super()._do(pop, other, is_duplicate)
                if any(v != v for v in row):  # NaN: never equal to itself in is_equal
                    return super()._do(pop, other, is_duplicate)
                rows.append(row)
            keyed.append(rows)
        if other is None:
            seen: set = set()
            for i in range(len(keyed[0]) - 1, -1, -1):
                if keyed[0][i] in seen:
                    is_duplicate[i] = True
                seen.add(keyed[0][i])
        else:
            theirs = set(keyed[1])
            for i, row in enumerate(keyed[0]):
                if row in theirs:
                    is_duplicate[i] = True
        return is_duplicate


def hashed_duplicate_settings() -> dict[str, Any]:
    """``alg_settings`` of a MixedVariableGA with :class:`HashedMixedDuplicateElimination`.

    The same mating as MixedVariableGA's default (``MixedVariableMating`` with its default
    selection, crossover and mutation), its duplicate elimination and the algorithm's own
    replaced by the hashed one: the same decisions, so the same run.
    """
    from pymoo.core.mixed import MixedVariableMating

    return {
        "mating": MixedVariableMating(eliminate_duplicates=HashedMixedDuplicateElimination()),
        "eliminate_duplicates": HashedMixedDuplicateElimination(),
    }


class BatchEvaluatorBase(Evaluator):
    """pymoo ``Evaluator`` that announces each batch of evaluations: :meth:`evaluate_batch`.

    ``Evaluator.eval`` drops the individuals already evaluated and passes the rest to
    ``Evaluator._eval`` in one call, which hands them to the problem's elementwise runner
    (under MPI, pymooDriver's runner splits that batch over the ranks). ``_eval`` is the
    one place that sees each batch exactly as the runner does; there is no public hook.
    """

    def _eval(self, problem, pop, evaluate_values_of, **kwargs):
        # Evaluator._eval: called once per batch with the individuals to evaluate.
        def run() -> None:
            super(BatchEvaluatorBase, self)._eval(problem, pop, evaluate_values_of, **kwargs)

        self.population = pop
        try:
            self.evaluate_batch(len(pop), run)
        finally:
            self.population = None

    #: the individuals of the batch being evaluated (pymoo ``Population``), else None
    population: Any = None

    def evaluate_batch(self, n: int, run: Callable[[], None]) -> None:
        """Evaluate a batch of ``n`` individuals (``run()``); override to wrap it."""
        run()


def population_comm(driver: om.pymooDriver) -> Any:
    """The communicator over which pymooDriver spreads each population, or ``None``.

    pymooDriver keeps the problem's full communicator as ``_problem_comm`` (set in
    ``_setup_comm`` before the model's setup; the model gets a split of it) and builds its
    MPI runner on it when it has more than one evaluation group; no public accessor.
    """
    comm = getattr(driver, "_problem_comm", None)
    if comm is None or getattr(comm, "size", 1) < 2:
        return None
    return comm


#: ``iteration_coordinate`` of a driver case: ``rank<r>:<driver name>|<iteration>``.
_DRIVER_COORD = re.compile(r"^rank(\d+):(.*)\|(\d+)$")


def rank_recording_files(path: str | Path) -> tuple[list[Path], Path]:
    """The per-rank case files and the metadata file of a ``SqliteRecorder`` under MPI.

    Recording on several ranks, ``SqliteRecorder(path)`` writes ``<path>_<rank>`` on each
    recording rank and the metadata to ``<path>_meta`` (lowest recording rank).
    """
    path = Path(path)
    parts = sorted(
        (p for p in path.parent.glob(path.name + "_*") if p.name[len(path.name) + 1 :].isdigit()),
        key=lambda p: int(p.name[len(path.name) + 1 :]),
    )
    return parts, Path(f"{path}_meta")


#: The schema statements a per-rank recorder file may hold: tables and indexes.
_SCHEMA_STATEMENT = re.compile(r"\s*CREATE\s+(TABLE|(UNIQUE\s+)?INDEX)\s", re.IGNORECASE)


def merge_rank_recordings(path: str | Path) -> int:
    """Merge the per-rank files of a recorder into one file at ``path``, as a serial run's.

    The driver's cases are ordered by the iteration number of their
    ``iteration_coordinate`` (the driver numbers its evaluations globally across the
    ranks, see ``RobustPymooDriver``); a case recorded on several ranks (the initial point
    and the final re-evaluation, which every rank runs) is kept once, from the lowest
    rank; only the unbroken run of numbers from 0 is kept (a run killed under MPI leaves
    ranks that recorded further than others; the cases past the first gap are evaluated
    again by ``--resume``). Coordinates become ``rank0:<driver>|<n>``, ids and counters
    ``1..N``: the
    layout of a serial run's file, which ``om.CaseReader`` and :func:`read_driver_cases`
    read. The per-rank files, the metadata file and their SQLite side files are removed.
    Returns the number of cases.

    The table layout (``global_iterations``, ``driver_iterations``, the metadata tables)
    is SqliteRecorder's, not a public format: only :data:`KNOWN_RECORDER_FORMATS` are
    merged; another raises ``ValueError``. Only driver cases are merged: a part holding
    system, solver or problem cases raises ``ValueError``.
    """
    path = Path(path)
    parts, meta = rank_recording_files(path)
    if not parts or not meta.is_file():
        raise ValueError(f"no per-rank recorder files {path}_<rank> and {meta}")
    rows: dict[int, tuple] = {}
    schema: list[str] = []
    for part in parts:
        conn = sqlite3.connect(str(part))
        try:
            if not schema:
                schema = [
                    sql
                    for (sql,) in conn.execute(
                        "SELECT sql FROM sqlite_master WHERE sql IS NOT NULL ORDER BY rowid"
                    )
                ]
                # the statements are copied from a file of the run folder: tables and
                # indexes only (a trigger or view would act on the merged file)
                for sql in schema:
                    if not _SCHEMA_STATEMENT.match(sql):
                        raise ValueError(f"{part}: unexpected schema statement {sql[:60]!r}")
            for table in ("system_iterations", "solver_iterations", "problem_cases"):
                if conn.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0]:  # noqa: S608
                    raise ValueError(f"{part} holds {table}: only driver cases are merged")
            for coord, *rest in conn.execute(
                "SELECT iteration_coordinate, timestamp, success, msg, inputs, outputs, "
                "residuals FROM driver_iterations ORDER BY id"
            ):
                m = _DRIVER_COORD.match(coord)
                if m is None:
                    raise ValueError(f"{part}: unexpected case name {coord!r}")
                rows.setdefault(int(m.group(3)), (m.group(2), *rest))
        finally:
            conn.close()
    tmp = path.with_name(path.name + "_merging")  # --overwrite removes <recorder>_*
    tmp.unlink(missing_ok=True)
    conn = sqlite3.connect(str(tmp))
    try:
        src = sqlite3.connect(str(meta))  # through the write-ahead log a killed run left
        try:
            src.backup(conn)
        finally:
            src.close()
        _write_merged(conn, rows, schema)
    except BaseException:
        conn.close()
        tmp.unlink(missing_ok=True)
        raise
    conn.close()
    os.replace(tmp, path)
    for p in [*parts, meta]:
        for q in (p, Path(f"{p}-wal"), Path(f"{p}-shm"), Path(f"{p}-journal")):
            q.unlink(missing_ok=True)
    kept = 0
    while kept in rows:
        kept += 1
    return kept


def _write_merged(conn: sqlite3.Connection, rows: dict[int, tuple], schema: list[str]) -> None:
    """Fill a copy of the metadata file with the tables and the unbroken run of cases."""
    fmt = conn.execute("SELECT format_version FROM metadata").fetchone()[0]
    if fmt not in KNOWN_RECORDER_FORMATS:
        raise ValueError(f"recorder format {fmt} is not one of {KNOWN_RECORDER_FORMATS}")
    kept = 0
    while kept in rows:
        kept += 1
    with conn:
        for sql in schema:
            conn.execute(sql)
        for n, k in enumerate(range(kept), start=1):
            name, *rest = rows[k]
            conn.execute(
                "INSERT INTO driver_iterations(id, counter, iteration_coordinate, "
                "timestamp, success, msg, inputs, outputs, residuals) "
                "VALUES(?,?,?,?,?,?,?,?,?)",
                (n, n, f"rank0:{name}|{k}", *rest),
            )
            conn.execute(
                "INSERT INTO global_iterations(id, record_type, rowid, source) VALUES(?,?,?,?)",
                (n, "driver", n, name),
            )
