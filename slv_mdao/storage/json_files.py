"""One reader for every JSON file a command reads from a run, study or certificate folder.

A folder may come from someone else (a colleague's run, an archive, a download), so its
JSON files are data of unknown origin. :func:`read_folder_json` is the only function that
parses them (``result.json``, ``run.json``, ``study.json``, ``point.json``, ``pair.json``,
``certificate.json``, ``dispersions.json``). Before a command uses a value it:

- refuses anything but a regular file (a FIFO, a device, a folder), opened without
  blocking, and a file larger than its bound (:data:`MAX_BYTES`), read at most one byte
  past the bound;
- refuses a nesting deeper than :data:`MAX_DEPTH`, counted on the raw text before the
  parser runs (a ``[[[[...`` of 10**5 levels never reaches Python's recursion limit);
- refuses the literals ``NaN``, ``Infinity`` and ``-Infinity`` and numbers that overflow
  to infinity (``1e999``): the package writes non-finite values as ``null``;
- checks the document against the file's declared schema (:data:`SCHEMAS`): the type of
  every field a command uses, numbers finite and within their ranges, names among the
  known ones. The schemas require what every writer of the package always wrote and
  check the type of the rest where present, so an older folder still reads.

A run's best design is checked further against the run's own case by
:func:`check_design` (every variable present, finite, within the case's bounds; motor
ids among the case's candidates), where the case is known.

Anything else is an :class:`~slv_mdao.errors.InputError` naming the file and the field
(one line, exit code 2 at the command line).
"""

from __future__ import annotations

import math
import os
import re
import stat
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from slv_mdao.case import CONTINUOUS_VARIABLES, MISSION_FIELDS
from slv_mdao.errors import InputError
from slv_mdao.feasibility import FEASIBILITY_TOL
from slv_mdao.names import (
    BUILTIN_OBJECTIVES,
    CERTIFICATE_FILE,
    DISPERSIONS_FILE,
    EVIDENCE_STATUSES,
    MOTOR_SLOTS,
    PAIR_RESULT_FILE,
    POINT_RESULT_FILE,
    RECORD_MODES,
    RESULT_FILE,
    RUN_FILE,
    STUDY_JSON,
)

MiB = 2**20
#: The largest file of each kind that is read. The bounds are ten times the largest file
#: the package writes, or more: ``result.json`` holds a history row per generation (about
#: 200 bytes: 10**5 generations are 20 MB) and a polish row per SLSQP polish;
#: ``study.json`` a row per point (about 1.5 kB with its pairs: 10,000 points, the most a
#: study has, are 15 MB); ``certificate.json`` an entry per motor pair (about 2 kB); the
#: settings, a point's and a pair's row and the dispersion summary are a few kB. A file
#: of the bound parses into at most about ten times its size of memory.
MAX_BYTES: dict[str, int] = {
    RESULT_FILE: 64 * MiB,
    STUDY_JSON: 64 * MiB,
    CERTIFICATE_FILE: 16 * MiB,
    RUN_FILE: 4 * MiB,
    POINT_RESULT_FILE: 1 * MiB,
    PAIR_RESULT_FILE: 1 * MiB,
    DISPERSIONS_FILE: 4 * MiB,
}
#: The deepest nesting of arrays and objects read. The package's files nest five levels
#: at most (``result.json``: ``best.stage3.structure_breakdown_kg``); Python's parser
#: recurses once per level and stops at the interpreter's recursion limit (1,000).
MAX_DEPTH = 32
#: The longest string a field holds (a command line, a path, a reason).
MAX_STRING = 100_000

#: Statuses a run, study or certificate folder records (``run.json``, ``result.json``).
STATUS_MAX = 200


class _NonFinite:
    """A ``NaN``/``Infinity`` literal or an overflowing number, found while parsing."""

    __slots__ = ("text",)

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text


class SchemaError(Exception):
    """A value that does not match its schema: the dotted field, the value, the reason."""

    def __init__(self, field: str, value: Any, reason: str) -> None:
        super().__init__(field, value, reason)
        self.field, self.value, self.reason = field, value, reason


def shown(value: Any) -> Any:
    """A value short enough for a one-line message (containers by their kind and size).

    Parameters
    ----------
    value : Any
        A parsed JSON value.
    """
    if isinstance(value, dict):
        return f"<object of {len(value)} fields>"
    if isinstance(value, list):
        return f"<array of {len(value)}>"
    if isinstance(value, str) and len(value) > 60:
        return value[:57] + "..."
    return value


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


class Spec:
    """A schema node: :meth:`check` raises :class:`SchemaError` for a bad value."""

    what = "a value"

    def check(self, value: Any, field: str) -> None:
        """Check ``value`` (at the dotted ``field``); raise :class:`SchemaError`."""
        raise NotImplementedError

    def fail(self, value: Any, field: str, reason: str | None = None) -> None:
        """Raise the error of a value that is not :attr:`what`."""
        if isinstance(value, _NonFinite):
            raise SchemaError(field, value, "not a finite number (NaN and Infinity are refused)")
        raise SchemaError(field, shown(value), reason or f"{_kind(value)}, expected {self.what}")


class Anything(Spec):
    """Any JSON value (non-finite numbers are refused anyway, after the schema)."""

    def check(self, value: Any, field: str) -> None:  # noqa: D102
        return None


class Num(Spec):
    """A finite number (not a boolean) within ``[lo, hi]``; ``integer``: an integer.

    ``positive``: also larger than zero.
    """

    def __init__(
        self,
        lo: float = -math.inf,
        hi: float = math.inf,
        integer: bool = False,
        positive: bool = False,
    ) -> None:
        self.lo, self.hi, self.integer, self.positive = lo, hi, integer, positive
        self.what = "an integer" if integer else "a finite number"

    def check(self, value: Any, field: str) -> None:  # noqa: D102
        ok = int if self.integer else (int, float)
        if isinstance(value, bool) or not isinstance(value, ok):
            self.fail(value, field)
        if self.positive and not value > 0:
            self.fail(value, field, "must be > 0")
        if not self.lo <= value <= self.hi:
            self.fail(value, field, f"outside [{self.lo:g}, {self.hi:g}]")


class Str(Spec):
    """A string of at most ``max_len`` characters, one of ``choices`` if given."""

    what = "a string"

    def __init__(self, choices: tuple[str, ...] | None = None, max_len: int = MAX_STRING) -> None:
        self.choices, self.max_len = choices, max_len

    def check(self, value: Any, field: str) -> None:  # noqa: D102
        if not isinstance(value, str):
            self.fail(value, field)
        if len(value) > self.max_len:
            self.fail(value, field, f"longer than {self.max_len} characters")
        if self.choices is not None and value not in self.choices:
            self.fail(value, field, f"not one of {', '.join(self.choices)}")


class Bool(Spec):
    """``true`` or ``false``."""

    what = "true or false"

    def check(self, value: Any, field: str) -> None:  # noqa: D102
        if not isinstance(value, bool):
            self.fail(value, field)


class Const(Spec):
    """Exactly ``value`` (``best.feasible`` is ``true``)."""

    def __init__(self, value: Any) -> None:
        self.value = value
        self.what = repr(value).lower() if isinstance(value, bool) else repr(value)

    def check(self, value: Any, field: str) -> None:  # noqa: D102
        if type(value) is not type(self.value) or value != self.value:
            self.fail(value, field, f"must be {self.what}")


class Maybe(Spec):
    """``null`` or a value of ``spec``."""

    def __init__(self, spec: Spec) -> None:
        self.spec = spec
        self.what = f"{spec.what} or null"

    def check(self, value: Any, field: str) -> None:  # noqa: D102
        if value is not None:
            self.spec.check(value, field)


class OneOf(Spec):
    """A value of one of ``specs`` (the first one's error when none matches)."""

    def __init__(self, *specs: Spec) -> None:
        self.specs = specs
        self.what = " or ".join(s.what for s in specs)

    def check(self, value: Any, field: str) -> None:  # noqa: D102
        first: SchemaError | None = None
        for s in self.specs:
            try:
                s.check(value, field)
                return
            except SchemaError as exc:
                first = first or exc
        assert first is not None
        raise first


class Arr(Spec):
    """An array of values of ``item``, of ``min_len`` to ``max_len`` entries."""

    def __init__(self, item: Spec, min_len: int = 0, max_len: int | None = None) -> None:
        self.item, self.min_len, self.max_len = item, min_len, max_len
        self.what = "an array"

    def check(self, value: Any, field: str) -> None:  # noqa: D102
        if not isinstance(value, list):
            self.fail(value, field)
        if len(value) < self.min_len:
            self.fail(value, field, f"fewer than {self.min_len} entries")
        if self.max_len is not None and len(value) > self.max_len:
            self.fail(value, field, f"more than {self.max_len} entries")
        for i, v in enumerate(value):
            self.item.check(v, f"{field}[{i}]")


class MapOf(Spec):
    """An object whose every value is of ``value`` (keys: ``keys`` if given)."""

    what = "an object"

    def __init__(self, value: Spec, keys: tuple[str, ...] | None = None) -> None:
        self.value, self.keys = value, keys

    def check(self, value: Any, field: str) -> None:  # noqa: D102
        if not isinstance(value, dict):
            self.fail(value, field)
        for k, v in value.items():
            if self.keys is not None and k not in self.keys:
                raise SchemaError(f"{field}.{k}", shown(v), "not a known field")
            self.value.check(v, f"{field}.{k}")


class Obj(Spec):
    """An object with ``required`` and ``optional`` fields (others are not checked).

    ``where``: a further check of the whole object, ``(obj, field) -> None``, raising
    :class:`SchemaError`.
    """

    what = "an object"

    def __init__(
        self,
        required: Mapping[str, Spec],
        optional: Mapping[str, Spec] | None = None,
        where: Callable[[dict[str, Any], str], None] | None = None,
    ) -> None:
        self.required, self.optional, self.where = dict(required), dict(optional or {}), where

    def check(self, value: Any, field: str) -> None:  # noqa: D102
        if not isinstance(value, dict):
            self.fail(value, field)
        pre = f"{field}." if field else ""
        for k, spec in self.required.items():
            if k not in value:
                raise SchemaError(f"{pre}{k}", None, "missing")
            spec.check(value[k], pre + k)
        for k, spec in self.optional.items():
            if k in value:
                spec.check(value[k], pre + k)
        if self.where is not None:
            self.where(value, field)


# --- the schemas of the package's files -------------------------------------------------

NUM = Num()
NONNEG = Num(0.0)
POSITIVE = Num(positive=True)
COUNT = Num(0, integer=True)
TEXT = Str()
SHORT = Str(max_len=STATUS_MAX)
TEXTS = Arr(TEXT)
MOTOR_ID = Num(0, 10**6, integer=True)
#: A motor pair, as ``[m1, m2]``.
PAIR = Arr(MOTOR_ID, 2, 2)

#: A design of ``result.json`` or ``pair.json``: the two motor ids and the continuous
#: variables (all finite; :func:`check_design` checks them against the case).
DESIGN = Obj(
    {slot: MOTOR_ID for slot in MOTOR_SLOTS},
    {name: NUM for name in CONTINUOUS_VARIABLES},
)


#: How far a gross-mass objective may differ from the gross mass beside it (relative).
SAME_VALUE_RTOL = 1.0e-9


def _same_mass(objective: Any, name: Any, mass: Any, field: str) -> None:
    """A gross-mass objective is the gross mass recorded beside it."""
    if name == "gross_mass" and objective is not None and mass is not None:
        if not math.isclose(objective, mass, rel_tol=SAME_VALUE_RTOL):
            raise SchemaError(field, objective, f"not the gross mass beside it ({mass:g} kg)")


def _feasible_best(best: dict[str, Any], field: str) -> None:
    """A best design is feasible (every ``g <= FEASIBILITY_TOL``), its objective its own."""
    for k, g in best["constraints"].items():
        if g > FEASIBILITY_TOL:
            raise SchemaError(
                f"{field}.constraints.{k}", g, f"violated (> {FEASIBILITY_TOL:g}) in a best design"
            )
    obj = best["objective"]
    _same_mass(obj["value"], obj.get("output"), best["gross_mass_kg"], f"{field}.objective.value")


#: One evaluation of the model (``results_of``: ``evaluate --json``), where any value may
#: be ``null`` (a non-finite result of a failed flight).
EVALUATION = Obj(
    {"design": DESIGN},
    {
        "case": TEXT,
        "targets": SHORT,
        "objective": Obj({"value": Maybe(NUM)}, {"name": TEXT, "output": TEXT}),
        "gross_mass_kg": Maybe(NUM),
        "length_m": Maybe(NUM),
        "total_cost_MUSD": Maybe(NUM),
        "development_time_month": Maybe(NUM),
        "stage3": MapOf(OneOf(Maybe(NUM), MapOf(Maybe(NUM)))),
        "trajectory": MapOf(Anything()),
        "orbit": MapOf(Maybe(NUM)),
        "limits": MapOf(Obj({"value": NUM}, {"constraint": TEXT, "source": TEXT})),
        "constraints": MapOf(Maybe(NUM)),
        "max_violation": Maybe(NUM),
        "feasible": Bool(),
    },
)
#: A feasible best design: every quantity the commands use is there and finite.
BEST = Obj(
    {
        "design": DESIGN,
        "objective": Obj({"value": NUM}, {"name": TEXT, "output": TEXT}),
        "gross_mass_kg": POSITIVE,
        "length_m": POSITIVE,
        "total_cost_MUSD": NUM,
        "development_time_month": NUM,
        "stage3": Obj({"total_mass_kg": POSITIVE}, {}),
        "orbit": MapOf(Maybe(NUM)),
        "constraints": MapOf(NUM),
        "feasible": Const(True),
    },
    dict(EVALUATION.optional, max_violation=NUM),
    where=_feasible_best,
)

_COMMON_SETTINGS = {
    "case": TEXT,
    "overrides": TEXTS,
    "command": Maybe(TEXT),
    "objective": TEXT,
    "algorithm": TEXT,
    "pop_size": Num(2, integer=True),
    "generations": Num(1, integer=True),
    "seed": COUNT,
    "record": Str(tuple(RECORD_MODES)),
    "evaluations": COUNT,
    "pid": Num(integer=True),
    "host": TEXT,
    "started": TEXT,
    "ended": TEXT,
    "versions": MapOf(TEXT),
    "mpi_ranks": Num(1, integer=True),
    "workers": Num(1, integer=True),
}
#: A study's axis (``run.json``, ``study.json``): a ``[mission]`` field and its values.
AXIS = Obj(
    {
        "name": Str(tuple(MISSION_FIELDS)),
        "values": Arr(NUM, 1),
        "spec": TEXT,
    }
)
#: ``run.json``: the settings a command started with and its status.
RUN_SCHEMA = Obj(
    {"command_kind": Str(("optimize", "enumerate", "study", "pareto"))},
    {
        "status": SHORT,
        **_COMMON_SETTINGS,
        "budget": COUNT,
        "resume_command": Maybe(TEXT),
        "resumed_from_cases": COUNT,
        # enumerate
        "starts_per_pair": Num(1, integer=True),
        "maxiter": Num(1, integer=True),
        "ga_budget": COUNT,
        "pairs": COUNT,
        "pairs_done": COUNT,
        # study
        "axes": Arr(AXIS, 1),
        "certify": Maybe(Obj({"starts": Num(1, integer=True), "maxiter": Num(1, integer=True)})),
        "limits_following_mission": TEXTS,
        "reliability": Maybe(Num(0.5, 1.0)),  # study --reliability P
        "points": COUNT,
        "points_done": COUNT,
        # pareto
        "objectives": Arr(Str(BUILTIN_OBJECTIVES), 2, 3),
        "ends_algorithm": TEXT,
    },
)


def _history_in_order(result: dict[str, Any], field: str) -> None:
    """The history's evaluation counts never fall (each generation's total so far)."""
    history = result.get("history") or []
    for i in range(1, len(history)):
        if history[i]["evaluations"] < history[i - 1]["evaluations"]:
            raise SchemaError(
                f"history[{i}].evaluations",
                history[i]["evaluations"],
                f"fewer than the generation before ({history[i - 1]['evaluations']})",
            )


#: A row of the per-pair stage (``result.json``'s ``evidence``): the pair, its status and
#: why, and what the report shows of it.
EVIDENCE_ROW = Obj(
    {"motors": PAIR, "status": Str(EVIDENCE_STATUSES), "reason": TEXT},
    {
        "gap": Maybe(NUM),
        "objective": Maybe(NUM),
        "evaluations": COUNT,
        "starts": COUNT,
        "gross_mass_floor_kg": Maybe(NUM),
        "bound": MapOf(OneOf(Maybe(NUM), TEXT)),
        "most_violated": Maybe(Arr(OneOf(NUM, TEXT), 2, 2)),
    },
)

#: ``result.json`` of ``optimize`` (and of ``optimize --objectives``: its front).
RESULT_SCHEMA = Obj(
    {"best": Maybe(BEST)},
    {
        **_COMMON_SETTINGS,
        "status": SHORT,
        "stopped_by": TEXT,
        "title": TEXT,
        "failed_evaluations": MapOf(COUNT),
        "wall_time_s": NONNEG,
        "time_per_evaluation_ms": NONNEG,
        "recorder": TEXT,
        "best_iteration": Maybe(COUNT),
        "final_point": Maybe(EVALUATION),
        "best_objective": Maybe(NUM),
        "margins": MapOf(NUM),
        "history": Arr(Obj({"evaluations": COUNT}, {"generation": COUNT})),
        "polish": Arr(MapOf(Anything())),
        "evidence": Arr(EVIDENCE_ROW),
        "evidence_headline": TEXT,
        "evidence_evaluations": COUNT,
        "evidence_start_evaluations": COUNT,
        "certified": Bool(),
        "paper_reference": MapOf(NUM),
        # a multi-objective run
        "kind": SHORT,
        "objectives": Arr(Str(BUILTIN_OBJECTIVES), 2, 3),
        "objective_outputs": Arr(TEXT, 2, 3),
        "front": Arr(MapOf(OneOf(Maybe(NUM), TEXT, Bool()))),
        "front_size": COUNT,
        "ends": MapOf(MapOf(OneOf(Maybe(NUM), TEXT))),
        "recorded_cases": COUNT,
    },
    where=_history_in_order,
)


def _pair_entry_consistent(e: dict[str, Any], field: str) -> None:
    """A feasible pair has a finite objective; ``max_violation`` agrees with ``feasible``."""
    pre = f"{field}." if field else ""
    if e["feasible"]:
        if e["objective"] is None:
            raise SchemaError(f"{pre}objective", None, "missing in a pair marked feasible")
        if e["max_violation"] is None or e["max_violation"] > FEASIBILITY_TOL:
            raise SchemaError(
                f"{pre}max_violation",
                e["max_violation"],
                f"not <= {FEASIBILITY_TOL:g} in a pair marked feasible",
            )
    _same_mass(e["objective"], e["objective_name"], e["gross_mass_kg"], f"{pre}objective")


#: A pair's entry of a certificate (``pair.json``, ``certificate.json``'s ``pairs``).
PAIR_ENTRY = Obj(
    {
        "motors": PAIR,
        "feasible": Bool(),
        "objective": Maybe(NUM),
        "objective_name": TEXT,
        "gross_mass_kg": POSITIVE,
        "design": DESIGN,
        "active_constraints": MapOf(NUM),
        "most_violated": TEXT,
        "max_violation": Maybe(NUM),
        "evaluations": COUNT,
    },
    {
        "starts": COUNT,
        "best_start": COUNT,
        "wall_time_s": NONNEG,
        # certificate.json: the pair's gross-mass floor (pair_bounds) and "bounded out"
        "gross_mass_floor_kg": Maybe(POSITIVE),
        "status": SHORT,
    },
    where=_pair_entry_consistent,
)


def _best_is_lightest(cert: dict[str, Any], field: str) -> None:
    """The certificate's best is a feasible entry of its pairs."""
    best = cert["best"]
    if best is not None and not best["feasible"]:
        raise SchemaError("best.feasible", False, "the certificate's best must be feasible")


#: ``certificate.json`` of ``enumerate``.
CERTIFICATE_SCHEMA = Obj(
    {
        "pairs": Arr(PAIR_ENTRY),
        "skipped": Arr(
            Obj(
                {"motors": PAIR, "skipped": TEXT},
                # proven infeasible by a bound (pair_bounds): its name, value and limit
                {
                    "status": SHORT,
                    "bound": Obj(
                        {"name": TEXT, "value": NUM, "limit": NUM},
                        {"units": Maybe(TEXT)},
                    ),
                },
            )
        ),
        "best": Maybe(PAIR_ENTRY),
        "method": TEXT,
        "seed": COUNT,
        "starts_per_pair": Num(1, integer=True),
        "evaluations": COUNT,
        "wall_time_s": NONNEG,
        "feasibility_tol": NONNEG,
    },
    {
        "case": TEXT,
        "overrides": TEXTS,
        "command": Maybe(TEXT),
        "paper_pair": Maybe(PAIR),
        "objective": Maybe(TEXT),
        "status": SHORT,
        "complete": Bool(),
        # "screening" when a setting is below its default (screening_reasons), else
        # "certificate"
        "kind": Str(("certificate", "screening")),
        "screening_reasons": TEXTS,
        "pairs_total": COUNT,
    },
    where=_best_is_lightest,
)


def _row_consistent(row: dict[str, Any], field: str) -> None:
    """A feasible row names its pair and gross mass."""
    if row.get("feasible"):
        for k in ("stage1_motor", "stage2_motor", "gross_mass_kg"):
            if row.get(k) is None:
                raise SchemaError(f"{field}.{k}", None, "missing in a feasible row")


#: A study's row (``point.json``, ``study.json``'s ``rows``); the axis values are checked
#: by the study (:data:`STUDY_SCHEMA`: every row has every axis).
ROW = Obj(
    {
        "index": COUNT,
        "feasible": Bool(),
        "status": SHORT,
    },
    {
        "stage1_motor": Maybe(MOTOR_ID),
        "stage2_motor": Maybe(MOTOR_ID),
        "gross_mass_kg": Maybe(POSITIVE),
        "objective": Maybe(NUM),
        "tightest": MapOf(NUM),
        "at_bounds": TEXTS,
        "evaluations": COUNT,
        "wall_time_s": NONNEG,
        "run_dir": TEXT,
        "reason": TEXT,
        "pairs": MapOf(Maybe(NUM)),
        "source": Maybe(SHORT),
        # the headline of the point's per-pair stage (its table: the point's result.json)
        "evidence_headline": Maybe(TEXT),
        "certified": Maybe(Bool()),
        # a point of study --reliability: its verdict, verification and robust cycle
        "accepted": Bool(),
        "probability_within_band": Maybe(Num(0.0, 1.0)),
        "wilson95_low": Maybe(Num(0.0, 1.0)),
        "mass_penalty": Maybe(NUM),
        "reliability_cycle": Maybe(COUNT),
        **{name: NUM for name in MISSION_FIELDS},
    },
    where=_row_consistent,
)


def _rows_have_axes(study: dict[str, Any], field: str) -> None:
    names = [a["name"] for a in study["axes"]]
    for i, row in enumerate(study["rows"]):
        for n in names:
            if n not in row:
                raise SchemaError(f"rows[{i}].{n}", None, "missing (a varied field)")


#: ``study.json``.
STUDY_SCHEMA = Obj(
    {
        "axes": Arr(AXIS, 1),
        "rows": Arr(ROW),
        "points": COUNT,
        "points_done": COUNT,
        "evaluations": COUNT,
        "wall_time_s": NONNEG,
        "case": TEXT,
        "objective": TEXT,
        "algorithm": TEXT,
        "pop_size": Num(2, integer=True),
        "generations": Num(1, integer=True),
        "seed": COUNT,
    },
    {
        key: spec
        for key, spec in RUN_SCHEMA.optional.items()
        if key not in ("axes", "points", "points_done", "evaluations")
    }
    | {
        "status": SHORT,
        "complete": Bool(),
        # where the mass falls toward a harder neighbour (optimization.study.cross_checks)
        "cross_checks": Arr(
            Obj(
                {"easier": COUNT, "harder": COUNT},
                {
                    "missed": Maybe(Bool()),
                    "flies": Maybe(Bool()),
                    "gross_mass_kg": Maybe(NUM),
                    "most_violated": Arr(OneOf(NUM, TEXT), 2, 2),
                    "reason": TEXT,
                },
            )
        ),
    },
    where=_rows_have_axes,
)

#: ``dispersions.json`` (what its figures read).
DISPERSIONS_SCHEMA = Obj(
    {
        "samples": Num(1, integer=True),
        "seed": COUNT,
        "probability_within_accuracy_band": Num(0.0, 1.0),
        "probability_within_accuracy_band_95ci": Arr(Num(0.0, 1.0), 2, 2),
        "probability_safe_orbit": Num(0.0, 1.0),
        "probability_safe_orbit_95ci": Arr(Num(0.0, 1.0), 2, 2),
        "probability_injection_targets": Num(0.0, 1.0),
        "probability_injection_targets_95ci": Arr(Num(0.0, 1.0), 2, 2),
        "probability_of_exceedance": MapOf(Num(0.0, 1.0)),
        "wall_time_s": NONNEG,
        "design": DESIGN,
        "altitude_box_m": Arr(NUM, 2, 2),
        "probability_in_altitude_box": Num(0.0, 1.0),
        "limits": MapOf(NUM),
    },
    {
        "case": TEXT,
        "run_dir": TEXT,
        "sigmas": MapOf(NONNEG),
        "orbit_constraints": TEXTS,
        "failed_flights": COUNT,
        "probability_not_short": Num(0.0, 1.0),
        "injection": MapOf(Maybe(MapOf(Maybe(NUM)))),
        "peak_loads": MapOf(MapOf(Maybe(NUM))),
        "nominal": MapOf(OneOf(Maybe(NUM), TEXT)),
        "guidance": TEXT,
        "accuracy_band": MapOf(NUM),
        "nominal_within_accuracy_band": Bool(),
    },
)

#: The schema of each file name.
SCHEMAS: dict[str, Spec] = {
    RESULT_FILE: RESULT_SCHEMA,
    RUN_FILE: RUN_SCHEMA,
    STUDY_JSON: STUDY_SCHEMA,
    POINT_RESULT_FILE: ROW,
    PAIR_RESULT_FILE: PAIR_ENTRY,
    CERTIFICATE_FILE: CERTIFICATE_SCHEMA,
    DISPERSIONS_FILE: DISPERSIONS_SCHEMA,
}


# --- reading ------------------------------------------------------------------------

#: A JSON string (escapes included), to leave out of the depth count.
_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_STEP = np.zeros(256, dtype=np.int8)
_STEP[[ord("["), ord("{")]] = 1
_STEP[[ord("]"), ord("}")]] = -1


def nesting_depth(text: str) -> int:
    """The deepest nesting of arrays and objects of a JSON text (strings left out).

    Counted without recursion (a running sum over the brackets), so any depth is safe.
    """
    data = np.frombuffer(_STRING.sub("", text).encode("utf-8"), dtype=np.uint8)
    if data.size == 0:
        return 0
    return int(np.cumsum(_STEP[data], dtype=np.int64).max(initial=0))


class _UnreadableError(Exception):
    """A file that is not read: what it is, and why (the value and reason of the error)."""


def _read_bytes(path: Path, limit: int) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes (else :class:`_UnreadableError`)."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = "a folder" if stat.S_ISDIR(st.st_mode) else "a special file"
            raise _UnreadableError(kind, "not a regular file")
        if st.st_size > limit:
            raise _UnreadableError(f"{st.st_size:,} bytes", f"larger than the {limit:,} read")
        chunks, total = [], 0
        while total <= limit:
            chunk = os.read(fd, min(limit + 1 - total, MiB))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > limit:
            raise _UnreadableError(f"{total:,} bytes", f"larger than the {limit:,} read")
        return b"".join(chunks)
    finally:
        os.close(fd)


def _non_finite_in(value: Any, field: str) -> tuple[str, _NonFinite] | None:
    """The first non-finite number left in a parsed document (depth is bounded)."""
    if isinstance(value, _NonFinite):
        return field, value
    if isinstance(value, dict):
        items = value.items()
        pre = f"{field}." if field else ""
        for k, v in items:
            hit = _non_finite_in(v, pre + k)
            if hit:
                return hit
    elif isinstance(value, list):
        for i, v in enumerate(value):
            hit = _non_finite_in(v, f"{field}[{i}]")
            if hit:
                return hit
    return None


def parse_json(text: str, source: str, max_depth: int = MAX_DEPTH) -> Any:
    """Parse a JSON text of a folder: depth first, then the parser, finite numbers only.

    Raises
    ------
    InputError
        Naming ``source``: too deep, not valid JSON, or a non-finite number.
    """
    depth = nesting_depth(text)
    if depth > max_depth:
        raise InputError(
            source, "(document)", f"depth {depth}", f"nested deeper than {max_depth} levels"
        )
    found: list[_NonFinite] = []

    def non_finite(s: str) -> _NonFinite:
        found.append(_NonFinite(s))
        return found[-1]

    def number(s: str) -> float | _NonFinite:
        v = float(s)
        return v if math.isfinite(v) else non_finite(s)

    import json

    try:
        data = json.loads(text, parse_constant=non_finite, parse_float=number)
    except RecursionError:  # not reached: the depth is checked first
        raise InputError(source, "(document)", None, "nested too deep") from None
    except json.JSONDecodeError as exc:
        raise InputError(
            source, "(document)", f"line {exc.lineno} column {exc.colno}", f"not JSON: {exc.msg}"
        ) from None
    except ValueError as exc:  # an integer of more digits than Python converts
        raise InputError(source, "(document)", None, f"not JSON: {exc}") from None
    if found:
        hit = _non_finite_in(data, "")
        field, value = hit if hit else ("(document)", found[0])
        why = "not a finite number (NaN and Infinity are refused)"
        raise InputError(source, field or "(document)", value, why)
    return data


def read_folder_json(
    path: str | Path,
    schema: Spec | None = None,
    optional: bool = False,
    max_bytes: int | None = None,
) -> Any:
    """Read one JSON file of a run, study or certificate folder, checked; its content.

    Parameters
    ----------
    path : str or Path
        The file; its name picks the schema (:data:`SCHEMAS`) and the size bound
        (:data:`MAX_BYTES`) unless given.
    schema : Spec or None
        The schema (default: that of the file's name).
    optional : bool
        A missing file gives ``None`` (else it is refused).
    max_bytes : int or None
        The size bound (default: that of the file's name, else 1 MiB).

    Returns
    -------
    Any
        The parsed document, which satisfies the schema.

    Raises
    ------
    InputError
        Naming the file and the field: missing (unless ``optional``), not a regular file,
        too large, unreadable, not UTF-8, nested too deep, not JSON, a non-finite number,
        or a value that does not match the schema.
    """
    path = Path(path)
    source = str(path)
    if schema is None:
        schema = SCHEMAS.get(path.name, Anything())
    limit = max_bytes if max_bytes is not None else MAX_BYTES.get(path.name, MiB)
    if not os.path.lexists(path):
        if optional:
            return None
        raise InputError(source, "(file)", None, "missing")
    try:
        raw = _read_bytes(path, limit)
    except _UnreadableError as exc:
        raise InputError(source, "(file)", exc.args[0], exc.args[1]) from None
    except OSError as exc:
        if optional and isinstance(exc, FileNotFoundError):  # removed meanwhile, or a
            return None  # dangling link
        raise InputError(source, "(file)", None, f"cannot be read ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(
            source, "(file)", f"byte {exc.start}", f"not UTF-8 text ({exc.reason})"
        ) from None
    data = parse_json(text, source)
    try:
        schema.check(data, "")
    except SchemaError as exc:
        raise InputError(source, exc.field or "(document)", exc.value, exc.reason) from None
    return data


def check_design(design: Mapping[str, Any], case: Any, source: str, field: str) -> None:
    """A recorded design against its run's case: every variable there, finite, in bounds.

    Parameters
    ----------
    design : Mapping
        ``best.design`` (motor ids and the continuous variables), already checked by
        :data:`DESIGN` for types.
    case : Case
        The run's own case (``case.toml`` of the folder).
    source, field : str
        The file and the field, for the message.

    Raises
    ------
    InputError
        A motor id that is not among the case's candidates, a variable missing, not a
        finite number, or outside the case's bounds by more than a rounding error (one
        millionth of the span: the polish of a run may end that close to a bound).
    """
    for slot in MOTOR_SLOTS:
        ids = sorted(m.id for m in case.candidates[slot])
        mid = design.get(slot)
        if isinstance(mid, bool) or not isinstance(mid, int) or mid not in ids:
            raise InputError(
                source, f"{field}.{slot}", shown(mid), f"not among the case's candidates {ids}"
            )
    for name, var in case.variables.items():
        v = design.get(name)
        if v is None:
            raise InputError(source, f"{field}.{name}", None, "missing")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(source, f"{field}.{name}", shown(v), "not a finite number")
        slack = 1e-6 * (var.upper - var.lower)
        if not var.lower - slack <= v <= var.upper + slack:
            raise InputError(
                source,
                f"{field}.{name}",
                v,
                f"outside the case's bounds [{var.lower:g}, {var.upper:g}]",
            )
