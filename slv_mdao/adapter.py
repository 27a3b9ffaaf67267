"""The one place where slv_mdao touches private OpenMDAO and pymoo API.

Everything here is an extension point the frameworks use internally but do not document as
public: an underscore method that a subclass overrides, or an underscore attribute that no
public call exposes. Each use says why it is needed, and ``tests/test_adapter.py`` has a
test per use that fails loudly (naming the hook) when an upstream release renames or
re-signs it. ``pyproject.toml`` pins the versions these were tested with: OpenMDAO 3.45,
pymoo 0.6.

The classes below turn each private hook into a public, documented method that the
package's own classes implement:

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
``Survival._do`` (pymoo)               ``SurvivalBase.survive``
``Evaluator._eval`` (pymoo)            ``BatchEvaluatorBase.evaluate_batch``
``pymooDriver._problem_comm``          :func:`population_comm`
SqliteRecorder's per-rank files        :func:`merge_rank_recordings`
pymooDriver's ``name__i`` variables    :func:`pymoo_variable_name`
SqliteRecorder's table layout          :func:`read_driver_cases`
the ``_auto_ivc.`` source prefix       :func:`is_automatic_ivc_output`
=====================================  ==========================================
"""

from __future__ import annotations

import json
import os
import re
import sqlite3
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import openmdao.api as om
from openmdao.utils.record_util import create_local_meta
from pymoo.core.evaluator import Evaluator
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


def read_driver_cases(path: str | Path) -> list[dict[str, Any]]:
    """Every driver case of a ``SqliteRecorder`` file, in recording order, read in bulk.

    Returns one dict per case: ``success`` (bool), ``msg`` (str), ``outputs`` (promoted
    name -> list of floats, as recorded).

    ``om.CaseReader.get_case`` builds a ``Case`` object per call and costs about 2.5 ms a
    case (55 s for a 20,000-case run); the recorder's tables (``driver_iterations``, JSON
    outputs keyed by absolute names, and the zlib-compressed JSON ``abs2prom`` of
    ``metadata``) are not a public format, but reading them is 100 times faster. Only the
    format versions in :data:`KNOWN_RECORDER_FORMATS` are read; any other raises
    ``ValueError`` (``tests/test_adapter.py`` compares this with ``CaseReader``).
    """
    conn = sqlite3.connect(str(path))
    try:
        fmt, blob = conn.execute("SELECT format_version, abs2prom FROM metadata").fetchone()
        if fmt not in KNOWN_RECORDER_FORMATS:
            raise ValueError(f"recorder format {fmt} is not one of {KNOWN_RECORDER_FORMATS}")
        abs2prom = json.loads(zlib.decompress(blob).decode("ascii"))["output"] if blob else {}
        rows = conn.execute(
            "SELECT success, msg, outputs FROM driver_iterations ORDER BY id"
        ).fetchall()
    finally:
        conn.close()
    cases = []
    for success, msg, outputs in rows:
        raw = json.loads(outputs) if outputs else {}
        cases.append(
            {
                "success": bool(success) if success is not None else True,
                "msg": msg or "",
                "outputs": {abs2prom.get(k, k): v for k, v in raw.items()},
            }
        )
    return cases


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


class ConfiguredSqliteRecorder(om.SqliteRecorder):
    """``om.SqliteRecorder`` whose database connections can be configured when opened."""

    def _initialize_database(self, comm):
        # SqliteRecorder._initialize_database opens the connections (on the recording rank);
        # it is the only moment to set connection pragmas before the first case is written.
        super()._initialize_database(comm)
        for conn in self.connections():
            self.configure_connection(conn)

    def connections(self) -> list:
        """The open SQLite connections of this recorder (cases and metadata)."""
        conns = [self.connection, getattr(self, "metadata_connection", None)]
        return [c for i, c in enumerate(conns) if c is not None and c not in conns[:i]]

    def configure_connection(self, conn) -> None:
        """Configure one freshly opened connection (override)."""


class SurvivalBase(Survival):
    """pymoo ``Survival`` whose selection is the public method :meth:`survive`."""

    def _do(self, problem, pop, *args, n_survive=None, **kwargs):
        # Survival._do is pymoo's extension point for a survival strategy: Survival.do
        # calls it after filtering; there is no public alternative.
        return self.survive(problem, pop, n_survive)

    def survive(self, problem, pop, n_survive):
        """The surviving individuals of ``pop`` (``n_survive`` of them)."""
        raise NotImplementedError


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

        self.evaluate_batch(len(pop), run)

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
