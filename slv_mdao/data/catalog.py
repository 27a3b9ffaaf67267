"""The solid rocket motor catalog: a CSV file with units in its header, loaded into typed records.

The built-in catalog (``motors.csv`` beside this module) is the paper's Table 2 with the
corrections of ``docs/paper-notes.md`` section 2; a case file may point at the user's own
file with the same columns.
Every row is checked on load: each number in its column's physical range
(:data:`COLUMN_RANGES`, with the unit it looks like when it is a unit slip, such as a
diameter in mm), grain lighter than the motor, and the catalog's own consistency relations
``mass_flow = grain_mass / burn_time`` and ``thrust = isp * mass_flow`` (to 1 %), so a typo
in a user's catalog is caught before it can steer an optimization.

The file is read by :func:`slv_mdao.data.textfile.read_text` (a regular UTF-8 text file of
at most 1 MB; a byte order mark is accepted). Its first line (after ``#`` comments) must be
the catalog's header; a file whose first line is not is refused as "not a motor catalog"
without showing any of its content, and only once the header is recognised do messages
echo cells of the file, cut to 40 characters.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from slv_mdao.data.ranges import ISP_SLIPS, Range, clip
from slv_mdao.data.textfile import read_text
from slv_mdao.errors import InputError

#: Column name -> (attribute, unit, type). The header must carry exactly these names and units.
COLUMNS: dict[str, tuple[str, str | None, type]] = {
    "id": ("id", None, int),
    "stage": ("stage", None, int),
    "name": ("name", None, str),
    "grain_mass": ("grain_mass", "kg", float),
    "motor_mass": ("motor_mass", "kg", float),
    "diameter": ("diameter", "m", float),
    "length": ("length", "m", float),
    "isp": ("isp", "m/s", float),
    "burn_time": ("burn_time", "s", float),
    "mass_flow": ("mass_flow", "kg/s", float),
    "thrust": ("thrust", "N", float),
    "unit_cost": ("unit_cost", "MUSD", float),
    "lead_time": ("lead_time", "month", float),
    "origin": ("origin", None, str),
}

#: Physical range of every numeric column (units of :data:`COLUMNS`): the motors a small
#: solid launcher buys for its first two stages, from sounding-rocket boosters to the
#: largest monolithic solid motors (P120C: 142 t of propellant, 3.4 m, 4.5 MN).
COLUMN_RANGES: dict[str, Range] = {
    "grain_mass": Range(1.0, 2e5, "kg", "propellant mass: kilograms to 200 t"),
    "motor_mass": Range(1.0, 2.5e5, "kg", "loaded motor mass: above its grain, to 250 t"),
    "diameter": Range(0.1, 5.0, "m", "motor diameter: 0.1 m to 5 m"),
    "length": Range(0.2, 30.0, "m", "motor length: 0.2 m to 30 m"),
    "isp": Range(
        1000.0,
        3500.0,
        "m/s",
        "vacuum specific impulse of a solid motor: 2,000-3,200 m/s (200-330 s)",
        slips=ISP_SLIPS,
    ),
    "burn_time": Range(1.0, 600.0, "s", "burn time: seconds to minutes"),
    "mass_flow": Range(0.1, 2e4, "kg/s", "mean propellant mass flow, grain_mass / burn_time"),
    "thrust": Range(1e3, 1e7, "N", "mean vacuum thrust: 1 kN to 10 MN"),
    "unit_cost": Range(0.0, 1e3, "MUSD", "price of one motor: > 0, millions", lo_open=True),
    "lead_time": Range(
        0.0, 240.0, "month", "delivery lead time: > 0, at most 20 years", lo_open=True
    ),
}

#: A first line naming fewer of the columns than this is not a catalog's header.
MIN_HEADER_COLUMNS = len(COLUMNS) // 2

#: Relative tolerance of the catalog's internal consistency checks.
CONSISTENCY_TOL = 0.01


@dataclass(frozen=True)
class MotorRecord:
    """One catalog motor. SI units (kg, m, m/s, s, kg/s, N); cost in MUSD, lead time in months."""

    id: int
    stage: int
    name: str
    grain_mass: float
    motor_mass: float
    diameter: float
    length: float
    isp: float
    burn_time: float
    mass_flow: float
    thrust: float
    unit_cost: float
    lead_time: float
    origin: str

    @property
    def inert_mass(self) -> float:
        """Motor mass less grain (kg)."""
        return self.motor_mass - self.grain_mass

    @property
    def total_impulse(self) -> float:
        """Total impulse isp * grain_mass (N s)."""
        return self.isp * self.grain_mass


@dataclass(frozen=True)
class MotorCatalog:
    """A validated catalog: records by id, plus the file it came from."""

    source: str
    motors: dict[int, MotorRecord]

    def __getitem__(self, motor_id: int) -> MotorRecord:
        return self.motors[motor_id]

    def __contains__(self, motor_id: object) -> bool:
        return motor_id in self.motors

    def ids(self, stage: int | None = None) -> list[int]:
        """Motor ids, ascending, optionally of one stage block only."""
        return sorted(i for i, m in self.motors.items() if stage is None or m.stage == stage)


def _column_name(col: str) -> str:
    col = col.strip()
    return col.split("[", 1)[0].strip() if "[" in col else col


def _parse_header(source: str, header: list[str]) -> list[str]:
    if len({_column_name(c) for c in header} & set(COLUMNS)) < MIN_HEADER_COLUMNS:
        # not a catalog: say so without echoing a line of what may be any file
        raise InputError(
            source,
            "catalog.file",
            source,
            "not a motor catalog: its first line is not a header with the columns "
            f"{', '.join(COLUMNS)} (content not shown)",
        )
    names = []
    for col in header:
        col = col.strip()
        if "[" in col:
            name, unit = col[:-1].split("[", 1) if col.endswith("]") else (col, "?")
        else:
            name, unit = col, None
        if name not in COLUMNS:
            raise InputError(
                source, "header", clip(col), f"unknown column; expected {list(COLUMNS)}"
            )
        expected = COLUMNS[name][1]
        if unit != expected:
            raise InputError(
                source,
                f"header.{name}",
                clip(col),
                f"unit must be [{expected}]" if expected else "takes no unit",
            )
        names.append(name)
    missing = [c for c in COLUMNS if c not in names]
    if missing:
        raise InputError(source, "header", clip(",".join(header)), f"missing columns {missing}")
    return names


def parse_catalog(text: str, source: str) -> MotorCatalog:
    """Parse and validate catalog CSV text.

    Parameters
    ----------
    text : str
        The CSV content (``#`` comment lines allowed).
    source : str
        Name used in error messages.

    Returns
    -------
    MotorCatalog
        The validated catalog.

    Raises
    ------
    InputError
        On any malformed row, naming row id, column and value.
    """
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError(source, "rows", "", "catalog is empty")
    try:
        rows = list(csv.reader(io.StringIO("\n".join(lines))))
    except csv.Error as exc:
        raise InputError(source, "rows", source, f"not a readable CSV file ({exc})") from None
    names = _parse_header(source, rows[0])
    motors: dict[int, MotorRecord] = {}
    for lineno, row in enumerate(rows[1:], start=2):
        if len(row) != len(names):
            raise InputError(
                source,
                f"row {lineno}",
                clip(",".join(row)),
                f"has {len(row)} cells, header has {len(names)}",
            )
        values = {}
        for name, cell in zip(names, row, strict=True):
            attr, _, typ = COLUMNS[name]
            field = f"motor[row {lineno}].{name}"
            cell = cell.strip()
            try:
                val = typ(cell)
            except ValueError:
                raise InputError(source, field, clip(cell), f"not a valid {typ.__name__}") from None
            values[attr] = val
        rec = MotorRecord(**values)
        tag = f"motor[{rec.id}]"
        for name, rng in COLUMN_RANGES.items():
            val = getattr(rec, COLUMNS[name][0])
            reason = rng.problem(val)
            if reason:
                raise InputError(source, f"{tag}.{name}", val, reason)
        if rec.id in motors:
            raise InputError(source, f"{tag}.id", rec.id, "duplicate motor id")
        if rec.stage not in (1, 2):
            raise InputError(source, f"{tag}.stage", rec.stage, "must be 1 or 2")
        if rec.grain_mass >= rec.motor_mass:
            raise InputError(
                source,
                f"{tag}.grain_mass",
                rec.grain_mass,
                f"must be below motor_mass {rec.motor_mass}",
            )
        flow = rec.grain_mass / rec.burn_time
        if abs(flow / rec.mass_flow - 1.0) > CONSISTENCY_TOL:
            raise InputError(
                source,
                f"{tag}.mass_flow",
                rec.mass_flow,
                f"differs from grain_mass/burn_time = {flow:.2f} by more than 1 %",
            )
        thrust = rec.isp * rec.mass_flow
        if abs(thrust / rec.thrust - 1.0) > CONSISTENCY_TOL:
            raise InputError(
                source,
                f"{tag}.thrust",
                rec.thrust,
                f"differs from isp*mass_flow = {thrust:.0f} by more than 1 %",
            )
        motors[rec.id] = rec
    return MotorCatalog(source=source, motors=motors)


def load_catalog(path: str | Path | None = None) -> MotorCatalog:
    """Load and validate a motor catalog.

    Parameters
    ----------
    path : str, Path or None
        A CSV file; ``None`` (or ``"builtin"``) loads the package's ``motors.csv``.

    Returns
    -------
    MotorCatalog
        The validated catalog.
    """
    if path is None or str(path) == "builtin":
        text = resources.files("slv_mdao.data").joinpath("motors.csv").read_text("utf-8")
        return parse_catalog(text, "builtin:motors.csv")
    p = Path(path)
    return parse_catalog(read_text(p, "catalog.file"), str(p))


def order_candidates(motors: list[MotorRecord], order: str) -> list[MotorRecord]:
    """Order candidate motors for the integer design variable.

    Parameters
    ----------
    motors : list of MotorRecord
        The candidate set.
    order : {'total_impulse', 'id'}
        ``'total_impulse'`` (default in the case files) sorts by ``isp * grain_mass`` ascending,
        so that neighbouring integers are physically similar motors and an integer mutation of
        +-1 is a small change of the vehicle; ``'id'`` keeps catalog-id order.

    Returns
    -------
    list of MotorRecord
    """
    if order == "total_impulse":
        return sorted(motors, key=lambda m: (m.total_impulse, m.id))
    if order == "id":
        return sorted(motors, key=lambda m: m.id)
    raise ValueError(f"candidate order must be 'total_impulse' or 'id', got {order!r}")
