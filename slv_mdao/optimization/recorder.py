"""``RunRecorder``: OpenMDAO's SqliteRecorder with a write-ahead log and batched commits.

A GA records tens of thousands of cases. With SQLite's default rollback journal every
commit waits for the disk (fsync), which on a shared machine costs 1 to 6 ms per case,
more than the model itself. In WAL mode with ``synchronous=NORMAL``
(https://www.sqlite.org/wal.html) a commit appends to the log without waiting for the disk:
a committed case survives the process being killed (the log is replayed when the file is
next opened, e.g. by ``om.CaseReader``); only an operating system crash or power loss can
lose the last cases. The file format is unchanged, so ``om.CaseReader`` reads it as any
recorder file.

Even without an fsync a commit per case costs about a tenth of a millisecond (the log
append and its index), a tenth of an evaluation; so the cases are committed in batches of
:data:`COMMIT_EVERY_CASES`, or at the first case :data:`COMMIT_EVERY_SECONDS` after the last
commit. No case is lost by a stop that Python sees: the driver commits the batch when its
run ends for any reason (normal end, Ctrl-C/SIGTERM, a recorder fault, any exception), and
so does :meth:`RunRecorder.shutdown`. A ``kill -9`` loses at most the last batch (a
quarter of a second of work): ``optimize --resume`` replays the committed cases and
evaluates the lost ones again, so the resumed run records every case exactly once and
ends as an uninterrupted one.
"""

from __future__ import annotations

from slv_mdao.adapter import ConfiguredSqliteRecorder

#: Cases per commit: the commit cost becomes ~1 microsecond a case.
COMMIT_EVERY_CASES = 100
#: Longest time between two commits while cases are recorded (s): what a kill -9 can lose,
#: and how late a reader (a progress poll) sees the count.
COMMIT_EVERY_SECONDS = 0.25


class RunRecorder(ConfiguredSqliteRecorder):
    """``om.SqliteRecorder`` in SQLite WAL mode (``synchronous=NORMAL``), batched commits."""

    commit_every_cases = COMMIT_EVERY_CASES
    commit_every_seconds = COMMIT_EVERY_SECONDS

    def configure_connection(self, conn) -> None:
        """Write-ahead log, no fsync per commit."""
        conn.execute("PRAGMA journal_mode=WAL")
        conn.execute("PRAGMA synchronous=NORMAL")

    def shutdown(self) -> None:
        """Commit the pending cases and close, folding the write-ahead log into the file."""
        self.flush()
        for conn in self.connections():
            try:
                conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
                conn.execute("PRAGMA journal_mode=DELETE")
            except Exception:  # noqa: BLE001 - closing must never fail a finished run
                pass
        super().shutdown()
