"""Case files: the whole design problem in one TOML file, validated field by field.

A case names the mission, the motor catalog and the candidate motors of stages 1 and 2,
the continuous design variables with their bounds, the constraint limits (paper Table 4),
the objective, model options, physical parameters and optimizer settings. ``load_case``
returns a frozen :class:`Case` or raises :class:`~slv_mdao.errors.InputError` naming the
field and the value; nothing half-loaded is ever returned. See ``docs/case-files.md``.

Every number is checked against its physical range, from one table per kind of input
(:mod:`slv_mdao.data.parameters` for the mission, the variables, the parameters and the
published reference; the constraint table for the limits), and a value outside that
looks like a unit slip says so (:mod:`slv_mdao.data.ranges`). The file is read as UTF-8
text by :func:`slv_mdao.data.textfile.read_text`, the same reader as the catalog's.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

try:  # Python 3.11+
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

from slv_mdao.data.catalog import MotorCatalog, MotorRecord, load_catalog, order_candidates
from slv_mdao.data.constraints import (
    BY_LIMIT,
    TARGET_MODES,
    active_constraints,
    mission_limits,
)
from slv_mdao.data.dispersions import BY_KEY as DISPERSION_BY_KEY
from slv_mdao.data.dispersions import default_sigmas, sigma_range
from slv_mdao.data.earth import (
    LAUNCH_DIRECTIONS,
    circular_speed,
    inertial_launch_azimuth,
    launch_azimuth,
    reachable,
)
from slv_mdao.data.guidance import (
    ACCURACY_DEFAULTS,
    ACCURACY_FIELDS,
    GUIDANCE_DEFAULTS,
    GUIDANCE_FIELDS,
    GUIDANCE_INTEGER_FIELDS,
    GUIDANCE_MODE_OVERRIDE,
    GUIDANCE_MODES,
    GUIDANCE_PREFIX,
)
from slv_mdao.data.materials import (
    DEFAULT_MATERIALS,
    DEFAULT_PROPELLANT,
    load_materials,
    load_propellants,
)
from slv_mdao.data.parameters import (
    MISSION_RANGES,
    PARAMETER_RANGES,
    REFERENCE_RANGES,
    SET_ELSEWHERE,
    SITE_RANGES,
    VARIABLE_RANGES,
)
from slv_mdao.data.ranges import Range
from slv_mdao.data.reliability import MODES_BY_NAME, POINT_RANGE, PROBABILITY_RANGE
from slv_mdao.data.textfile import read_text
from slv_mdao.data.trim import TRIM_FIELDS
from slv_mdao.errors import InputError
from slv_mdao.names import (
    ALGORITHMS,
    BUILTIN_OBJECTIVES,
    EVIDENCE_MODES,
    MOTOR_SLOTS,
    registered_objectives,
)

_STAGE3_DESCRIPTIONS = {
    "motor_length": "third-stage case cylindrical length L_m3",
    "motor_diameter": "third-stage motor diameter D_m3",
    "chamber_pressure": "third-stage chamber pressure p_c3",
    "exit_pressure": "third-stage nozzle exit pressure p_e3",
    "grain_shape_coeff": "third-stage grain shape coefficient k_s3",
    "burn_rate": "third-stage propellant burning rate u_3",
    "grain_density": "third-stage propellant density rho_gn3",
}
_ASCENT_DESCRIPTIONS = {
    "vertical_time": "end of the vertical rise t_v",
    "pitchover_end_time": "end of the pitch-over t_m",
    "coast1_time": "coast between stage-1 burnout and stage-2 ignition t_c1",
    "coast2_time": "coast between stage-2 burnout and stage-3 ignition t_c2",
    "alpha_max": "largest |angle of attack| of the pitch-over",
    "maneuver_param": "pitch-over maneuver parameter a_m",
}
_VARIABLE_DESCRIPTIONS = {**_STAGE3_DESCRIPTIONS, **_ASCENT_DESCRIPTIONS}
#: The third-stage motor's design variables (the vehicle, with the two catalog motors).
STAGE3_VARIABLES: tuple[str, ...] = tuple(_STAGE3_DESCRIPTIONS)
#: The ascent's design variables (the trajectory).
ASCENT_VARIABLES: tuple[str, ...] = tuple(_ASCENT_DESCRIPTIONS)
#: The continuous design variables (paper Table 3, X3-X15): name -> (units, description);
#: the units are those of the variable's range (slv_mdao.data.parameters.VARIABLE_RANGES).
CONTINUOUS_VARIABLES: dict[str, tuple[str | None, str]] = {
    name: (VARIABLE_RANGES[name].units, desc) for name, desc in _VARIABLE_DESCRIPTIONS.items()
}

#: The integer design variables: name -> (stage, description).
MOTOR_VARIABLES = dict(
    zip(
        MOTOR_SLOTS,
        (
            (1, "first-stage catalog motor (paper X1)"),
            (2, "second-stage catalog motor (paper X2)"),
        ),
        strict=True,
    )
)

#: Constraint limits of ``[constraints]``: key -> (units, description, physical lower,
#: upper); derived from the one constraint table (slv_mdao.data.constraints).
CONSTRAINT_LIMITS: dict[str, tuple[str | None, str, float, float]] = {
    c.limit: (c.limit_units, f"{c.id} {c.label} {c.relation}", *c.limit_range)
    for c in BY_LIMIT.values()
}

#: Defaults of the numeric ``[mission]`` fields (``...``: required; None: optional).
MISSION_DEFAULTS: dict[str, Any] = {
    "payload_mass": ...,
    "instrument_module_mass": ...,
    "deployment_module_mass": ...,
    "fairing_mass": ...,
    "orbit_altitude": ...,
    # orbit mode: perigee >= h - tol, apogee <= h + tol (a chosen default, not a standard)
    "altitude_tolerance": 20.0e3,
    # paper mode: C7 |gamma_f| <= tol (Table 4: 0.2 deg)
    "flight_path_angle_tolerance": 0.2,
    # orbit mode, optional: O3 eccentricity <= limit
    "max_eccentricity": None,
    # optional target inclination (deg; needs a [site], model.earth = 'rotating-3d')
    "inclination": None,
    # I1 |i - i_target| <= tol (deg); default INCLINATION_TOLERANCE when inclination is set
    "inclination_tolerance": None,
}
#: Default ``[mission] inclination_tolerance`` (deg): the ascent flies open loop in the
#: plane of the launch azimuth computed before flight (no yaw guidance), which reaches the
#: target to a few tenths of a degree (docs/trajectory.md); 0.5 deg is then a plane change
#: of 66 m/s in orbit (2 V sin(di/2) at 7.56 km/s), within what a small satellite's own
#: propulsion corrects.
INCLINATION_TOLERANCE = BY_LIMIT["max_inclination_error"].default

#: Earth models of ``[model] earth``: the paper's 2-D flight over a non-rotating Earth, or
#: the 3-D flight over the rotating Earth from a ``[site]``.
EARTH_MODELS = ("nonrotating-2d", "rotating-3d")
#: Numeric ``[mission]`` fields: name -> (units, default or ... if required, lower, upper);
#: the ranges are those of slv_mdao.data.parameters.MISSION_RANGES.
MISSION_FIELDS: dict[str, tuple[str | None, Any, float, float]] = {
    k: (MISSION_RANGES[k].units, default, MISSION_RANGES[k].lo, MISSION_RANGES[k].hi)
    for k, default in MISSION_DEFAULTS.items()
}

#: The keys of ``[paper_reference]``: the two motors, the continuous variables and the
#: published results that the summaries and reports compare with.
PAPER_REFERENCE_KEYS: tuple[str, ...] = (
    *MOTOR_SLOTS,
    *_VARIABLE_DESCRIPTIONS,
    *REFERENCE_RANGES,
)

#: An explicit C1/C2 limit may differ from the mission's by this fraction at most (the
#: paper's C1 of 7,560 m/s is 0.023 % below the circular speed at 600 km).
MISSION_LIMIT_RTOL = 1.0e-3

#: Model options (structure and model choices): name -> allowed values (None: bool).
MODEL_OPTIONS: dict[str, tuple | None] = {
    "atmosphere": ("us1976", "exponential", "vacuum"),
    "gravity": ("inverse_square", "constant", "none"),
    "aerodynamics": None,
    "kick_steering": ("level", "zero_alpha"),
    "fairing_jettison": ("stage1_separation", "stage2_separation", "stage3_ignition"),
    "case_material": None,  # checked against materials.toml
    "insulation_material": None,  # checked against materials.toml
    "nozzle_material": None,  # checked against materials.toml
    "propellant": None,  # checked against propellants.toml
    "earth": EARTH_MODELS,
    "j2": None,
}
#: Why a ``module:Class`` objective is refused without ``--allow-import``.
IMPORT_REFUSED = (
    "names a Python module to import, whose code would run; pass --allow-import "
    "(allow_import=True in Python) if you trust that module"
)

MODEL_DEFAULTS = {
    "atmosphere": "us1976",
    "gravity": "inverse_square",
    "aerodynamics": True,
    "kick_steering": "level",
    "fairing_jettison": "stage2_separation",
    "case_material": DEFAULT_MATERIALS["case"],
    "insulation_material": DEFAULT_MATERIALS["insulation"],
    "nozzle_material": DEFAULT_MATERIALS["nozzle"],
    "propellant": DEFAULT_PROPELLANT,
    "earth": None,  # 'rotating-3d' with a [site], else 'nonrotating-2d' (_parse_site)
    "j2": False,
}


@dataclass(frozen=True)
class Variable:
    """A continuous design variable: bounds and initial value in the units of the case."""

    name: str
    lower: float
    upper: float
    initial: float
    units: str | None
    desc: str


#: The smallest value of each ``[optimizer]`` setting (and of its flag ``--pop``, ``--gen``,
#: ``--seed``; ``enumerate --seed`` too): a GA mates two parents, so a population has two
#: members at least; a run spends one generation at least (for ``PairNichingGA`` too,
#: whose budget of ``pop_size * generations`` evaluations then covers the initial
#: population); a seed is a non-negative integer (numpy's generators refuse others).
OPTIMIZER_MINIMUMS: dict[str, int] = {"pop_size": 2, "generations": 1, "seed": 0}


@dataclass(frozen=True)
class OptimizerSettings:
    """GA settings (paper Table 5: population 100, 200 generations)."""

    algorithm: str = "MixedVariableGA"
    pop_size: int = 100
    generations: int = 200
    seed: int = 1
    #: PairNichingGA's per-pair stage after the search (:data:`~slv_mdao.names.EVIDENCE_MODES`)
    evidence: str = "pairs"


@dataclass(frozen=True)
class Case:
    """A validated design problem. Build one with :func:`load_case`."""

    source: str
    title: str
    mission: dict[str, float]
    catalog: MotorCatalog
    candidates: dict[str, list[MotorRecord]]
    candidate_order: str
    initial_motors: dict[str, int]
    variables: dict[str, Variable]
    constraints: dict[str, float]
    objective: str
    model: dict[str, Any]
    parameters: dict[str, float]
    optimizer: OptimizerSettings
    paper_reference: dict[str, Any] = field(default_factory=dict)
    #: parameter names set with ``--set`` (their errors name the command line)
    cli_parameters: frozenset[str] = frozenset()
    #: target mode of the flight constraints: ``'paper'`` or ``'orbit'``
    targets: str = "paper"
    #: ``[constraints]`` key -> where its limit came from: 'mission', 'case file' or
    #: 'command line'
    limit_sources: dict[str, str] = field(default_factory=dict)
    #: output names of the constraints that apply, in the order of g everywhere
    constraint_names: tuple[str, ...] = ()
    #: the validated TOML document (catalog path absolute, overrides applied): what
    #: :meth:`to_toml` writes and what overrides edit
    document: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)
    #: overrides applied to the case file, in order (``NAME=VALUE``), for the record
    overrides: tuple[str, ...] = ()
    #: whether a ``module:Class`` objective may be imported (``--allow-import``): the
    #: user's decision, never read from a file; every copy (``with_*``, the workers of
    #: ``enumerate``, ``build_problem``) keeps it (``docs/security.md``)
    allow_import: bool = False
    #: the launch site of a 3-D flight (empty for the 2-D model): ``latitude``,
    #: ``longitude`` (deg), ``altitude`` (m), ``launch_azimuth`` (deg, relative to the
    #: ground: the case file's, or the formula's for the target inclination, which the
    #: flight then corrects), ``inertial_azimuth`` (deg or None), ``direction``,
    #: ``azimuth_source`` ('inclination' or 'case file'); with 'inclination' also
    #: ``inclination`` (deg, the target) and ``orbit_speed`` (m/s, the target's circular
    #: speed the formula assumes)
    site: dict[str, Any] = field(default_factory=dict)
    #: 1-sigma of every dispersed quantity (``[dispersions]`` over the defaults of
    #: :mod:`slv_mdao.data.dispersions`), read by ``slv-mdao dispersions``
    dispersions: dict[str, float] = field(default_factory=default_sigmas)
    #: the range corridor of the impacts (``[range]``, a case with a ``[site]``; empty:
    #: none): ``azimuth_band`` ((lo, hi) deg from north toward east, clockwise, or None),
    #: ``keepout`` (list of ``{"name": str, "polygon": [(lat, lon), ...]}`` in deg),
    #: ``clearance`` (m); constraints R1 and R2 (:mod:`slv_mdao.data.constraints`)
    range: dict[str, Any] = field(default_factory=dict)
    #: ``[guidance]``: ``mode`` ('open_loop', the paper's programme, or 'closed_loop') and
    #: the closed-loop settings (:data:`slv_mdao.data.guidance.GUIDANCE_DEFAULTS`)
    guidance: dict[str, Any] = field(default_factory=lambda: dict(GUIDANCE_DEFAULTS))
    #: ``[mission.accuracy]``: the 3-sigma injection-accuracy band (m, m, deg;
    #: :data:`slv_mdao.data.guidance.ACCURACY_DEFAULTS`)
    accuracy: dict[str, float] = field(default_factory=lambda: dict(ACCURACY_DEFAULTS))
    #: ``[reliability]``: ``probability`` (the required probability of landing in the
    #: band, or None) and ``points`` (failure mode -> ``[dispersions]`` key -> coordinate
    #: in standard deviations; :mod:`slv_mdao.data.reliability`); empty: a deterministic
    #: design
    reliability: dict[str, Any] = field(default_factory=dict)
    #: ``[trim]``: the trim stage (``delta_v``, ``dry_mass``, ``specific_impulse``, ``aim``,
    #: ``perigee_floor``; :mod:`slv_mdao.data.trim`); empty: none
    trim: dict[str, float] = field(default_factory=dict)

    def reliability_modes(self) -> tuple[str, ...]:
        """The failure modes whose shifted points the case gives, in the order of B1-B4."""
        points = self.reliability.get("points", {})
        return tuple(m for m in MODES_BY_NAME if m in points)

    def guidance_options(self) -> dict[str, Any] | None:
        """The flight's ``guidance`` option: None in open loop, else the settings and target."""
        if self.guidance["mode"] == "open_loop":
            return None
        return {**self.guidance, "target_altitude": float(self.mission["orbit_altitude"])}

    def motor_index(self, slot: str, motor_id: int) -> int:
        """0-based index of catalog ``motor_id`` in the ordered candidates of ``slot``."""
        ids = [m.id for m in self.candidates[slot]]
        if motor_id not in ids:
            raise InputError(
                self.source, f"design.{slot}", motor_id, f"not among the candidates {sorted(ids)}"
            )
        return ids.index(motor_id)

    def with_overrides(self, overrides: dict[str, str]) -> Case:
        """A copy with values overridden (``--set NAME=VALUE``), validated.

        ``NAME`` is a design variable (its initial value, within its bounds),
        ``stage1_motor``/``stage2_motor`` (a candidate's catalog id), a ``[mission]`` field
        (``orbit_altitude``: the mission's targets follow; ``targets``), ``guidance.mode``
        (:data:`GUIDANCE_MODE_OVERRIDE`: the case flown open or closed loop), a numeric
        ``[guidance]`` field (``guidance.energy_reserve``, ``guidance.kick_normal_load``), a
        ``[constraints]`` limit, or
        any parameter of the model (a free input such as ``safety_factor``, checked against
        its valid range as in ``[parameters]``; unknown names are reported when the problem
        is built). The override is written into the case's
        document, which is validated again as a whole, so that the resolved case is what
        every path (workers, run folders, reports) sees.
        """
        case = self
        for name, text in overrides.items():
            case = case._with_override(name, text)
        return case

    def _with_override(self, name: str, text: str) -> Case:
        fld = f"--set {name}"
        doc = copy.deepcopy(self.document)
        cli_params = set(self.cli_parameters)
        if name in MOTOR_VARIABLES:
            try:
                mid = int(text)
            except ValueError:
                raise InputError("command line", fld, text, "not an integer id") from None
            ids = sorted(m.id for m in self.candidates[name])
            if mid not in ids:
                raise InputError("command line", fld, text, f"not among the candidates {ids}")
            doc.setdefault("design", {})[name] = mid
        elif name == "targets":
            if text not in TARGET_MODES:
                raise InputError("command line", fld, text, f"must be one of {TARGET_MODES}")
            doc["mission"]["targets"] = text
        elif name == GUIDANCE_MODE_OVERRIDE:
            if text not in GUIDANCE_MODES:
                raise InputError("command line", fld, text, f"must be one of {GUIDANCE_MODES}")
            doc.setdefault("guidance", {})["mode"] = text
        elif name.removeprefix(GUIDANCE_PREFIX) in GUIDANCE_FIELDS and name.startswith(
            GUIDANCE_PREFIX
        ):
            key = name.removeprefix(GUIDANCE_PREFIX)
            try:
                val = int(text) if key in GUIDANCE_INTEGER_FIELDS else float(text)
            except ValueError:
                what = "an integer" if key in GUIDANCE_INTEGER_FIELDS else "a number"
                raise InputError("command line", fld, text, f"not {what}") from None
            doc.setdefault("guidance", {})[key] = val
        else:
            try:
                val = float(text)
            except ValueError:
                raise InputError("command line", fld, text, "not a number") from None
            if not math.isfinite(val):
                raise InputError("command line", fld, text, "must be finite")
            if name in self.variables:
                v = self.variables[name]
                if not v.lower <= val <= v.upper:
                    raise InputError(
                        "command line", fld, text, f"outside the bounds [{v.lower}, {v.upper}]"
                    )
                doc["variables"][name]["initial"] = val
            elif name in MISSION_FIELDS:
                doc["mission"][name] = val
            elif name in CONSTRAINT_LIMITS:
                doc.setdefault("constraints", {})[name] = val
            else:  # a parameter: its range (parse_case); a name not known here: build_problem
                doc.setdefault("parameters", {})[name] = val
                cli_params.add(name)
        try:
            case = parse_case(doc, self.source, allow_import=self.allow_import)
        except InputError as exc:
            raise InputError("command line", fld, text, f"{exc.field}: {exc.reason}") from None
        sources = dict(case.limit_sources)
        if name in CONSTRAINT_LIMITS:
            sources[name] = "command line"
        for key, src in self.limit_sources.items():
            if src == "command line" and sources.get(key) == "case file":
                sources[key] = src
        return replace(
            case,
            cli_parameters=frozenset(cli_params),
            limit_sources=sources,
            overrides=self.overrides + (f"{name}={text}",),
        )

    def with_candidates(self, **ids: list[int]) -> Case:
        """A copy whose candidate motors of a slot are only ``ids`` (e.g. one pair).

        Parameters
        ----------
        **ids
            ``stage1_motor=[12]``, ``stage2_motor=[23]``: catalog ids, each among the
            slot's candidates; the initial motor becomes the first of them.
        """
        doc = copy.deepcopy(self.document)
        for slot, mids in ids.items():
            stage = MOTOR_VARIABLES[slot][0]
            doc["catalog"][f"stage{stage}_candidates"] = [int(m) for m in mids]
            doc["design"][slot] = int(mids[0])
        case = parse_case(doc, self.source, allow_import=self.allow_import)
        return replace(
            case,
            cli_parameters=self.cli_parameters,
            limit_sources=self.limit_sources,
            overrides=self.overrides,
        )

    def with_reliability(
        self, probability: float | None, points: dict[str, dict[str, float]]
    ) -> Case:
        """A copy whose ``[reliability]`` is ``probability`` and these shifted ``points``.

        Parameters
        ----------
        probability : float or None
            The required probability of landing in the band (None: not recorded).
        points : dict
            Failure mode -> ``[dispersions]`` key -> coordinate in standard deviations
            (an empty dict: the deterministic design).
        """
        doc = copy.deepcopy(self.document)
        table: dict[str, Any] = {}
        if probability is not None:
            table["probability"] = float(probability)
        if points:
            table["points"] = {m: {k: float(u) for k, u in p.items()} for m, p in points.items()}
        doc.pop("reliability", None)
        if table:
            doc["reliability"] = table
        case = parse_case(doc, self.source, allow_import=self.allow_import)
        # the limits both know keep where they came from (a command line's stays so)
        sources = {k: self.limit_sources.get(k, v) for k, v in case.limit_sources.items()}
        return replace(
            case,
            cli_parameters=self.cli_parameters,
            limit_sources=sources,
            overrides=self.overrides,
        )

    def with_settings(self, objective: str | None = None, **optimizer: Any) -> Case:
        """A copy with another objective and/or ``[optimizer]`` settings, validated.

        Parameters
        ----------
        objective : str or None
            Objective name (``--objective``).
        **optimizer
            ``algorithm``, ``pop_size``, ``generations``, ``seed``, ``evidence`` (``None``
            values are ignored; ``--algorithm``, ``--pop``, ``--gen``, ``--seed``,
            ``--evidence``).
        """
        flags = {
            "objective": "--objective",
            "algorithm": "--algorithm",
            "pop_size": "--pop",
            "generations": "--gen",
            "seed": "--seed",
            "evidence": "--evidence",
        }
        case = self
        for key, val in (("objective", objective), *optimizer.items()):
            if val is None:
                continue
            if key not in flags:
                raise TypeError(f"unknown setting {key!r}")
            doc = copy.deepcopy(case.document)
            if key == "objective":
                doc.setdefault("objective", {})["name"] = val
            else:
                doc.setdefault("optimizer", {})[key] = val
            try:
                new = parse_case(doc, case.source, allow_import=case.allow_import)
            except InputError as exc:
                raise InputError("command line", flags[key], val, exc.reason) from None
            case = replace(
                new,
                cli_parameters=case.cli_parameters,
                limit_sources=case.limit_sources,
                overrides=case.overrides + (f"{flags[key]} {val}",),
            )
        return case

    def to_toml(self, command: str | None = None) -> str:
        """The resolved case as a TOML document that :func:`load_case` reads back equal.

        Parameters
        ----------
        command : str or None
            The command line that made it, recorded in a header comment.
        """
        head = [f"# effective case: {self.source}"]
        if self.overrides:
            head.append("# overrides: " + " ".join(self.overrides))
        if command:
            head.append("# command: " + command.replace("\n", " "))
        return "\n".join(head) + "\n" + _dump_toml(self.document)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return (
            repr(v)
            if math.isfinite(v)
            else ("nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
        )
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):  # an inline table (the zones of [[range.keepout]])
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _dump_toml(doc: dict[str, Any], prefix: str = "") -> str:
    """A minimal TOML writer for case documents (scalars, lists and nested tables)."""
    lines, tables = [], []
    for k, v in doc.items():
        if isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
    out = "\n".join(lines) + ("\n" if lines else "")
    for k, v in tables:
        name = f"{prefix}.{_toml_key(k)}" if prefix else _toml_key(k)
        if any(not isinstance(x, dict) for x in v.values()) or not v:
            out += f"\n[{name}]\n"
        out += _dump_toml(v, name)
    return out


def _toml_key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() and k.isascii() else json.dumps(k)


# ----------------------------------------------------------------------------- validation
class _Reader:
    """Typed access to one TOML table with field-named errors and unknown-key detection."""

    def __init__(self, source: str, table: Any, prefix: str) -> None:
        self.source = source
        self.prefix = prefix
        if not isinstance(table, dict):
            raise InputError(source, prefix, table, "must be a table")
        self.table = table
        self.used: set[str] = set()

    def name(self, key: str) -> str:
        return f"{self.prefix}.{key}" if self.prefix else key

    def get(self, key: str, default: Any = ..., types: tuple = (), what: str = "") -> Any:
        self.used.add(key)
        if key not in self.table:
            if default is ...:
                raise InputError(self.source, self.name(key), None, "missing required field")
            return default
        val = self.table[key]
        if types and (not isinstance(val, types) or isinstance(val, bool) and bool not in types):
            raise InputError(self.source, self.name(key), val, f"must be {what}")
        return val

    def number(
        self,
        key: str,
        default: Any = ...,
        positive: bool = True,
        lo: float = -math.inf,
        hi: float = math.inf,
        rng: Range | None = None,
    ) -> float:
        """A finite number (positive if ``positive``), in ``rng`` or in ``[lo, hi]``."""
        val = self.get(key, default, (int, float), "a number")
        val = float(val)
        if not math.isfinite(val):
            raise InputError(self.source, self.name(key), val, "must be finite")
        if positive and val <= 0.0:
            raise InputError(self.source, self.name(key), val, "must be positive")
        if rng is not None:
            reason = rng.problem(val)
            if reason:
                raise InputError(self.source, self.name(key), val, reason)
        elif not lo <= val <= hi:
            raise InputError(
                self.source,
                self.name(key),
                val,
                f"is not physical: expected between {lo:g} and {hi:g}",
            )
        return val

    def integer(self, key: str, default: Any = ..., lo: int = 0) -> int:
        val = self.get(key, default, (int,), "an integer")
        if val < lo:
            raise InputError(self.source, self.name(key), val, f"must be >= {lo}")
        return int(val)

    def check_known(self, known: set[str]) -> None:
        """Report an unknown key before any missing one (a typo names itself)."""
        import difflib

        for key in self.table:
            if key not in known:
                close = difflib.get_close_matches(key, sorted(known), n=1)
                hint = f"; did you mean '{close[0]}'?" if close else ""
                raise InputError(self.source, self.name(key), self.table[key], f"unknown key{hint}")

    def finish(self) -> None:
        unknown = sorted(set(self.table) - self.used)
        if unknown:
            raise InputError(
                self.source, self.name(unknown[0]), self.table[unknown[0]], "unknown key"
            )


def parse_case(
    data: dict, source: str, base_dir: Path | None = None, allow_import: bool = False
) -> Case:
    """Validate a parsed TOML document into a :class:`Case`.

    Parameters
    ----------
    data : dict
        The parsed TOML.
    source : str
        Name for error messages (usually the file path).
    base_dir : Path or None
        Folder against which a relative catalog path is resolved.
    allow_import : bool
        Accept an ``[objective] name = "module:Class"``, whose module is imported (its code
        runs) when the model is built. Off by default: a case file is data, and only the
        user may decide to run code it names (``--allow-import``, ``docs/security.md``).

    Raises
    ------
    InputError
        Naming the first invalid field and its value.
    """
    top = _Reader(source, data, "")
    top.check_known(
        {
            "title",
            "mission",
            "catalog",
            "design",
            "variables",
            "constraints",
            "objective",
            "model",
            "parameters",
            "optimizer",
            "paper_reference",
            "site",
            "dispersions",
            "range",
            "guidance",
            "reliability",
            "trim",
        }
    )
    title = top.get("title", "untitled case", (str,), "a string")
    document = copy.deepcopy(data)
    accuracy = _parse_accuracy(source, top.get("mission"))
    targets, mission = _parse_mission(source, top.get("mission"))
    catalog, candidates, order = _parse_catalog(source, top.get("catalog"), base_dir, document)
    initial_motors = _parse_design(source, top.get("design"), candidates)
    variables = _parse_variables(source, top.get("variables"))
    corridor = _parse_range(source, top.get("range", None), "site" in data)
    reliability = _parse_reliability(source, top.get("reliability", None))
    guidance = _parse_guidance(source, top.get("guidance", {}))
    trim = _parse_trim(source, top.get("trim", None))
    constraints, limit_sources, active = _parse_constraints(
        source,
        top.get("constraints"),
        targets,
        mission,
        corridor,
        tuple(m for m in MODES_BY_NAME if m in reliability.get("points", {})),
        accuracy,
        kick_reserve(guidance, trim),
    )
    objective = _parse_objective(source, top.get("objective", {"name": "gross_mass"}), allow_import)
    model = _parse_model(source, top.get("model", {}))
    parameters = _parse_parameters(source, top.get("parameters", {}))
    optimizer = _parse_optimizer(source, top.get("optimizer", {}))
    paper = _parse_paper_reference(source, top.get("paper_reference", {}), catalog)
    site = _parse_site(source, top.get("site", None), mission, model, "site" in data)
    dispersions = _parse_dispersions(source, top.get("dispersions", {}))
    top.finish()
    return Case(
        source=source,
        title=title,
        mission=mission,
        catalog=catalog,
        candidates=candidates,
        candidate_order=order,
        initial_motors=initial_motors,
        variables=variables,
        constraints=constraints,
        objective=objective,
        model=model,
        parameters=parameters,
        optimizer=optimizer,
        paper_reference=paper,
        targets=targets,
        limit_sources=limit_sources,
        constraint_names=tuple(c.output for c in active),
        document=document,
        allow_import=allow_import,
        site=site,
        dispersions=dispersions,
        range=corridor,
        guidance=guidance,
        accuracy=accuracy,
        reliability=reliability,
        trim=trim,
    )


#: Default ``[range] clearance`` (m): the distance an impact must keep from a keep-out
#: zone. A chosen default (a buffer of the order of a spent stage's 3-sigma footprint
#: semi-minor axis), not a regulation: a range sets its own.
RANGE_CLEARANCE = BY_LIMIT["min_impact_clearance"].default


def _parse_range(source: str, table: Any, has_site: bool) -> dict[str, Any]:
    """``[range]``: the corridor the impacts of the dropped bodies must keep to.

    ``azimuth_band = [lo, hi]`` (deg from north toward east, clockwise from ``lo`` to
    ``hi``: the bearing of every impact from the pad), ``clearance`` (m, default
    :data:`RANGE_CLEARANCE`) and ``[[range.keepout]]`` zones, each a ``name`` and a
    ``polygon`` of at least three ``[latitude, longitude]`` vertices (deg), spanning less
    than 180 deg of longitude and holding no pole. It needs a ``[site]``: the 2-D flight
    has no position on the globe.
    """
    if table is None:
        return {}
    reader = _Reader(source, table, "range")
    reader.check_known({"azimuth_band", "keepout", "clearance"})
    if not has_site:
        raise InputError(
            source,
            "range",
            "[range]",
            "needs a [site]: the 2-D flight over a non-rotating Earth has no position on the globe",
        )
    band = reader.get("azimuth_band", None, (list,), "a list [lo, hi] in deg")
    corridor: dict[str, Any] = {"azimuth_band": None, "keepout": []}
    if band is not None:
        if len(band) != 2 or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in band
        ):
            raise InputError(source, "range.azimuth_band", band, "must be [lo, hi] in deg")
        lo, hi = (float(v) for v in band)
        if not (0.0 <= lo < 360.0 and 0.0 <= hi < 360.0) or lo == hi:
            raise InputError(
                source,
                "range.azimuth_band",
                band,
                "must be two different bearings in [0, 360) deg (clockwise from lo to hi)",
            )
        corridor["azimuth_band"] = (lo, hi)
    zones = reader.get("keepout", [], (list,), "an array of tables [[range.keepout]]")
    for k, zone in enumerate(zones):
        fld = f"range.keepout[{k}]"
        if not isinstance(zone, dict):
            raise InputError(source, fld, zone, "must be a table with name and polygon")
        unknown = sorted(set(zone) - {"name", "polygon"})
        if unknown:
            raise InputError(source, f"{fld}.{unknown[0]}", zone[unknown[0]], "unknown key")
        name = zone.get("name", f"zone {k + 1}")
        if not isinstance(name, str):
            raise InputError(source, f"{fld}.name", name, "must be a string")
        poly = zone.get("polygon")
        ok = isinstance(poly, list) and len(poly) >= 3
        ok = ok and all(
            isinstance(p, list)
            and len(p) == 2
            and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                for v in p
            )
            for p in poly
        )
        if not ok:
            raise InputError(
                source,
                f"{fld}.polygon",
                poly,
                "must be at least 3 [latitude, longitude] vertices in deg",
            )
        pts = [(float(a), float(b)) for a, b in poly]
        if any(not -90.0 < a < 90.0 or not -180.0 <= b <= 360.0 for a, b in pts):
            raise InputError(
                source,
                f"{fld}.polygon",
                poly,
                "latitudes must be in (-90, 90) and longitudes in [-180, 360] deg",
            )
        lons = [b for _, b in pts]
        ref = lons[0]
        span = [((b - ref + 180.0) % 360.0) - 180.0 for b in lons]
        if max(span) - min(span) >= 180.0:
            raise InputError(
                source, f"{fld}.polygon", poly, "must span less than 180 deg of longitude"
            )
        corridor["keepout"].append({"name": name, "polygon": pts})
    corridor["clearance"] = reader.number(
        "clearance", RANGE_CLEARANCE, rng=BY_LIMIT["min_impact_clearance"].limit_valid
    )
    reader.finish()
    if corridor["azimuth_band"] is None and not corridor["keepout"]:
        raise InputError(
            source, "range", "[range]", "declares neither an azimuth_band nor a keepout zone"
        )
    return corridor


def kick_reserve(guidance: dict[str, Any], trim: dict[str, float]) -> float | None:
    """The limit of the kick's energy reserves G1 and G2 (m/s), or None: no G1, G2.

    ``[guidance] energy_reserve`` of a closed-loop case, less the ``[trim] delta_v`` of a
    trim stage, which counts toward both reserves: its burns at the apses make up, or
    spend, speed one for one (raising or lowering the other apse by ``dh`` takes
    ``dV = V dh / (4 a)``, which is the speed whose energy moves it so). None in open
    loop, and when the trim stage's budget covers the reserve.
    """
    if guidance["mode"] != "closed_loop":
        return None
    left = guidance["energy_reserve"] - (trim.get("delta_v", 0.0) if trim else 0.0)
    return left if left > 0.0 else None


def _parse_guidance(source: str, table: Any) -> dict[str, Any]:
    """``[guidance]``: the ascent guidance, ``mode`` and the closed-loop settings.

    ``mode`` is one of :data:`~slv_mdao.data.guidance.GUIDANCE_MODES`; the numbers are in
    the ranges of :data:`~slv_mdao.data.guidance.GUIDANCE_FIELDS` (those of
    :data:`~slv_mdao.data.guidance.GUIDANCE_INTEGER_FIELDS` integers). Closed loop flies
    the 2-D flight and, with a ``[site]``, the 3-D one.
    """
    reader = _Reader(source, table, "guidance")
    reader.check_known({"mode", *GUIDANCE_FIELDS})
    guidance: dict[str, Any] = dict(GUIDANCE_DEFAULTS)
    mode = reader.get("mode", "open_loop", (str,), "a string")
    if mode not in GUIDANCE_MODES:
        raise InputError(source, "guidance.mode", mode, f"must be one of {GUIDANCE_MODES}")
    guidance["mode"] = mode
    for key, (default, rng) in GUIDANCE_FIELDS.items():
        if key in GUIDANCE_INTEGER_FIELDS:
            val = reader.integer(key, default, lo=1)
            reason = rng.problem(float(val))
            if reason:
                raise InputError(source, f"guidance.{key}", val, reason)
            guidance[key] = val
        else:
            guidance[key] = reader.number(key, default, positive=False, rng=rng)
    reader.finish()
    return guidance


def _parse_trim(source: str, table: Any) -> dict[str, float]:
    """``[trim]``: the trim stage, each field in its :data:`~slv_mdao.data.trim.TRIM_FIELDS` range.

    Absent: no trim stage (an empty dict). Present, even empty: a trim stage with the
    defaults of the fields it does not give.
    """
    if table is None:
        return {}
    reader = _Reader(source, table, "trim")
    reader.check_known(set(TRIM_FIELDS))
    trim = {
        key: reader.number(key, default, positive=False, rng=rng)
        for key, (default, rng) in TRIM_FIELDS.items()
    }
    reader.finish()
    return trim


def _parse_accuracy(source: str, mission: Any) -> dict[str, float]:
    """``[mission.accuracy]``: the 3-sigma injection-accuracy band (defaults if absent).

    Removes the sub-table from the mission table (the rest is read by
    :func:`_parse_mission`); each half-width in its range of
    :data:`~slv_mdao.data.guidance.ACCURACY_FIELDS`.
    """
    if not isinstance(mission, dict) or "accuracy" not in mission:
        return dict(ACCURACY_DEFAULTS)
    mission = dict(mission)
    reader = _Reader(source, mission.pop("accuracy"), "mission.accuracy")
    reader.check_known(set(ACCURACY_FIELDS))
    accuracy = {
        key: reader.number(key, default, rng=rng) for key, (default, rng) in ACCURACY_FIELDS.items()
    }
    reader.finish()
    return accuracy


def _parse_reliability(source: str, table: Any) -> dict[str, Any]:
    """``[reliability]``: the required probability and the failure modes' shifted points.

    ``probability`` (optional) is what ``optimize --reliability`` aims at; each
    ``[reliability.points.<mode>]`` table (a mode of
    :data:`~slv_mdao.data.reliability.FAILURE_MODES`) gives the shifted point of that
    mode's constraint, ``<[dispersions] key> = u`` in standard deviations (keys not given:
    0, the nominal value). The shifted flights are the case's own (2-D, or 3-D from its
    ``[site]``).
    """
    if table is None:
        return {}
    reader = _Reader(source, table, "reliability")
    reader.check_known({"probability", "points"})
    out: dict[str, Any] = {"probability": None, "points": {}}
    if "probability" in reader.table:
        out["probability"] = reader.number("probability", rng=PROBABILITY_RANGE)
    points = reader.get("points", {}, (dict,), "a table of [reliability.points.<mode>] tables")
    modes = _Reader(source, points, "reliability.points")
    modes.check_known(set(MODES_BY_NAME))
    for mode in MODES_BY_NAME:
        if mode not in points:
            continue
        sub = modes.get(mode, types=(dict,), what="a table of <[dispersions] key> = sigmas")
        coords = _Reader(source, sub, f"reliability.points.{mode}")
        coords.check_known(set(DISPERSION_BY_KEY))
        out["points"][mode] = {
            key: coords.number(key, positive=False, rng=POINT_RANGE) for key in list(sub)
        }
        coords.finish()
    modes.finish()
    reader.finish()
    return out


def _parse_dispersions(source: str, table: Any) -> dict[str, float]:
    """``[dispersions]``: the 1-sigma of each dispersed quantity, in its valid range.

    Keys are those of :data:`~slv_mdao.data.dispersions.DISPERSIONS` (relative sigmas
    for the factors, seconds for the event times); a key not given keeps its documented
    default.
    """
    reader = _Reader(source, table, "dispersions")
    reader.check_known(set(DISPERSION_BY_KEY))
    sigmas = default_sigmas()
    for key in list(reader.table):
        sigmas[key] = reader.number(key, positive=False, rng=sigma_range(DISPERSION_BY_KEY[key]))
    reader.finish()
    return sigmas


def _parse_mission(source: str, table: Any) -> tuple[str, dict[str, float]]:
    """``[mission]``: the target mode and the numeric fields (with their defaults)."""
    if isinstance(table, dict) and "accuracy" in table:  # read by _parse_accuracy
        table = {k: v for k, v in table.items() if k != "accuracy"}
    mission_r = _Reader(source, table, "mission")
    mission_r.check_known(set(MISSION_FIELDS) | {"targets", "accuracy"})
    targets = mission_r.get("targets", "paper", (str,), "a string")
    if targets not in TARGET_MODES:
        raise InputError(source, "mission.targets", targets, f"must be one of {TARGET_MODES}")
    mission: dict[str, float] = {}
    for k, default in MISSION_DEFAULTS.items():
        if default is None and k not in mission_r.table:
            mission_r.used.add(k)
            continue
        rng = MISSION_RANGES[k]
        mission[k] = mission_r.number(k, default, positive=rng.lo > 0.0, rng=rng)
    mission_r.finish()
    if "inclination_tolerance" in mission and "inclination" not in mission:
        raise InputError(
            source,
            "mission.inclination_tolerance",
            mission["inclination_tolerance"],
            "applies with [mission] inclination only",
        )
    if "inclination" in mission:
        mission.setdefault("inclination_tolerance", INCLINATION_TOLERANCE)
    if targets == "paper" and "max_eccentricity" in mission:
        raise InputError(
            source,
            "mission.max_eccentricity",
            mission["max_eccentricity"],
            "applies with targets = 'orbit' only",
        )
    if mission["altitude_tolerance"] >= mission["orbit_altitude"] - 8.0e4:
        raise InputError(
            source,
            "mission.altitude_tolerance",
            mission["altitude_tolerance"],
            f"puts the perigee limit below 80 km (orbit_altitude {mission['orbit_altitude']:g} m)",
        )
    return targets, mission


def _parse_site(
    source: str, table: Any, mission: dict[str, float], model: dict[str, Any], given: bool
) -> dict[str, Any]:
    """``[site]``: the launch site and the launch azimuth of a 3-D flight.

    Sets ``model['earth']`` when the case leaves it out ('rotating-3d' with a site, else
    the paper's 'nonrotating-2d'). The launch azimuth is ``[site] launch_azimuth`` (deg
    from north toward east, relative to the ground, flown as given) or follows from
    ``[mission] inclination`` (:func:`slv_mdao.data.earth.launch_azimuth`, the circular
    speed of the target altitude as the injection speed, ``direction`` 'north' or
    'south'), corrected on each design's flight
    (:func:`slv_mdao.trajectory.kernel3d.simulate3d_to_inclination`).
    """
    if model["earth"] is None:
        model["earth"] = "rotating-3d" if given else "nonrotating-2d"
    if model["earth"] == "nonrotating-2d":
        if given:
            raise InputError(
                source, "site", "[site]", "applies with [model] earth = 'rotating-3d' only"
            )
        if "inclination" in mission:
            raise InputError(
                source,
                "mission.inclination",
                mission["inclination"],
                "needs a [site] and [model] earth = 'rotating-3d'",
            )
        if model["j2"]:
            raise InputError(
                source, "model.j2", True, "applies with [model] earth = 'rotating-3d' only"
            )
        return {}
    if not given:
        raise InputError(
            source, "model.earth", model["earth"], "needs a [site] table (latitude, longitude)"
        )
    site_r = _Reader(source, table, "site")
    site_r.check_known(set(SITE_RANGES) | {"direction"})
    site: dict[str, Any] = {}
    for key in ("latitude", "longitude"):
        site[key] = site_r.number(key, positive=False, rng=SITE_RANGES[key])
    site["altitude"] = site_r.number("altitude", 0.0, positive=False, rng=SITE_RANGES["altitude"])
    direction = site_r.get("direction", "north", (str,), "a string")
    if direction not in LAUNCH_DIRECTIONS:
        raise InputError(source, "site.direction", direction, f"must be one of {LAUNCH_DIRECTIONS}")
    site["direction"] = direction
    site["inertial_azimuth"] = None
    inc = mission.get("inclination")
    if inc is not None and not reachable(site["latitude"], inc):
        raise InputError(
            source,
            "mission.inclination",
            inc,
            f"cannot be reached directly from latitude {site['latitude']:g} deg (a direct "
            f"ascent needs |latitude| <= i <= 180 - |latitude|; lower inclinations need a "
            f"dog-leg or a plane change)",
        )
    if "launch_azimuth" in site_r.table:
        if "direction" in site_r.table:
            raise InputError(
                source,
                "site.direction",
                direction,
                "applies when the azimuth follows from [mission] inclination, not with "
                "site.launch_azimuth",
            )
        site["launch_azimuth"] = site_r.number(
            "launch_azimuth", positive=False, rng=SITE_RANGES["launch_azimuth"]
        )
        site["azimuth_source"] = "case file"
    elif inc is not None:
        site_r.used.add("launch_azimuth")
        site["inertial_azimuth"] = inertial_launch_azimuth(site["latitude"], inc, direction)
        site["orbit_speed"] = circular_speed(mission["orbit_altitude"])
        site["launch_azimuth"] = launch_azimuth(
            site["latitude"], inc, site["orbit_speed"], direction, site["altitude"]
        )
        site["inclination"] = inc
        site["azimuth_source"] = "inclination"
    else:
        raise InputError(
            source,
            "site.launch_azimuth",
            None,
            "missing: give [site] launch_azimuth or a [mission] inclination",
        )
    site_r.finish()
    return site


def _parse_catalog(source: str, table: Any, base_dir: Path | None, document: dict):
    """``[catalog]``: the catalog and the ordered candidates of each slot.

    A relative catalog path is made absolute in ``document``.
    """
    cat_r = _Reader(source, table, "catalog")
    cat_file = cat_r.get("file", "builtin", (str,), "a string")
    if cat_file != "builtin" and base_dir is not None and not Path(cat_file).is_absolute():
        cat_file = str((base_dir / cat_file).resolve())
        document["catalog"]["file"] = cat_file
    catalog = load_catalog(cat_file)
    order = cat_r.get("order", "total_impulse", (str,), "a string")
    if order not in ("total_impulse", "id"):
        raise InputError(source, "catalog.order", order, "must be 'total_impulse' or 'id'")
    candidates: dict[str, list[MotorRecord]] = {}
    for slot, (stage, _) in MOTOR_VARIABLES.items():
        key = f"stage{stage}_candidates"
        ids = cat_r.get(key, types=(list,), what="a list of motor ids")
        if not ids:
            raise InputError(source, f"catalog.{key}", ids, "must not be empty")
        recs = []
        for i, mid in enumerate(ids):
            fld = f"catalog.{key}[{i}]"
            if not isinstance(mid, int) or isinstance(mid, bool):
                raise InputError(source, fld, mid, "must be an integer motor id")
            if mid not in catalog:
                raise InputError(
                    source,
                    fld,
                    mid,
                    f"unknown motor id; catalog {catalog.source} has {catalog.ids()}",
                )
            if catalog[mid].stage != stage:
                raise InputError(
                    source,
                    fld,
                    mid,
                    f"is a stage-{catalog[mid].stage} motor, listed for stage {stage}",
                )
            if mid in ids[:i]:
                raise InputError(source, fld, mid, "listed twice")
            recs.append(catalog[mid])
        candidates[slot] = order_candidates(recs, order)
    cat_r.finish()
    return catalog, candidates, order


def _parse_design(source: str, table: Any, candidates: dict) -> dict[str, int]:
    """``[design]``: the initial motors, among the candidates."""
    design_r = _Reader(source, table, "design")
    initial_motors = {}
    for slot in MOTOR_VARIABLES:
        mid = design_r.get(slot, types=(int,), what="an integer motor id")
        if mid not in [m.id for m in candidates[slot]]:
            raise InputError(
                source,
                f"design.{slot}",
                mid,
                f"not among the candidates {sorted(m.id for m in candidates[slot])}",
            )
        initial_motors[slot] = mid
    design_r.finish()
    return initial_motors


def _parse_variables(source: str, table: Any) -> dict[str, Variable]:
    """``[variables.NAME]``: bounds and initial values, in physically plausible ranges."""
    var_r = _Reader(source, table, "variables")
    var_r.check_known(set(CONTINUOUS_VARIABLES))
    variables = {}
    for name, (units, desc) in CONTINUOUS_VARIABLES.items():
        vr = _Reader(source, var_r.get(name), f"variables.{name}")
        rng = VARIABLE_RANGES[name]
        lower = vr.number("lower", positive=False, rng=rng)
        upper = vr.number("upper", positive=False, rng=rng)
        if lower > upper:
            raise InputError(
                source, f"variables.{name}.lower", lower, f"lower bound above upper bound {upper}"
            )
        initial = vr.number("initial", 0.5 * (lower + upper), positive=False, rng=rng)
        if not lower <= initial <= upper:
            raise InputError(
                source,
                f"variables.{name}.initial",
                initial,
                f"outside the bounds [{lower}, {upper}]",
            )
        vr.get("units", units, (str,), "a string")
        if vr.table.get("units", units) != units:
            raise InputError(
                source,
                f"variables.{name}.units",
                vr.table["units"],
                f"must be {units!r} (SI units inside)",
            )
        vr.finish()
        variables[name] = Variable(name, lower, upper, initial, units, desc)
    var_r.finish()
    tv, tm = variables["vertical_time"], variables["pitchover_end_time"]
    if tm.lower <= tv.upper:
        raise InputError(
            source,
            "variables.pitchover_end_time.lower",
            tm.lower,
            f"must exceed variables.vertical_time.upper = {tv.upper}",
        )
    return variables


def _parse_objective(source: str, table: Any, allow_import: bool = False) -> str:
    """``[objective] name``: a built-in, a registered plug-in or ``module:Class``.

    A ``module:Class`` is accepted only with ``allow_import``: importing a module runs its
    code, and a case file (or a run folder's ``case.toml``) may come from anyone. Built-in
    objectives and those registered under the ``slv_mdao.objectives`` entry point belong
    to installed packages, which the user trusts already. The import itself happens when
    the model is built (:func:`slv_mdao.objectives.load_objective_class`, which checks
    the decision again).
    """
    obj_r = _Reader(source, table, "objective")
    objective = obj_r.get("name", "gross_mass", (str,), "a string")
    if ":" in objective and not allow_import:
        raise InputError(source, "objective.name", objective, IMPORT_REFUSED)
    if objective not in BUILTIN_OBJECTIVES and ":" not in objective:
        if objective not in registered_objectives():
            raise InputError(
                source,
                "objective.name",
                objective,
                f"expected one of {BUILTIN_OBJECTIVES}, a registered objective "
                f"{sorted(registered_objectives())} or 'module:Class'",
            )
    obj_r.finish()
    return objective


def _parse_model(source: str, table: Any) -> dict[str, Any]:
    """``[model]``: model choices, the case material and the propellant."""
    model_r = _Reader(source, table, "model")
    model = {}
    for key, allowed in MODEL_OPTIONS.items():
        default = MODEL_DEFAULTS[key]
        if key == "earth" and key not in model_r.table:
            model_r.used.add(key)
            model[key] = None
        elif allowed is None and isinstance(default, bool):
            model[key] = model_r.get(key, default, (bool,), "true or false")
        else:
            val = model_r.get(key, default, (str,), "a string")
            if allowed is not None and val not in allowed:
                raise InputError(source, f"model.{key}", val, f"must be one of {allowed}")
            model[key] = val
    if model["case_material"] not in load_materials()["case"]:
        raise InputError(
            source,
            "model.case_material",
            model["case_material"],
            f"unknown; materials.toml has {sorted(load_materials()['case'])}",
        )
    if model["propellant"] not in load_propellants():
        raise InputError(
            source,
            "model.propellant",
            model["propellant"],
            f"unknown; propellants.toml has {sorted(load_propellants())}",
        )
    model_r.finish()
    return model


def _parse_optimizer(source: str, table: Any) -> OptimizerSettings:
    """``[optimizer]``: the algorithm and its budget, each at least its minimum.

    The minima are :data:`OPTIMIZER_MINIMUMS`, which the command-line flags share.
    """
    opt_r = _Reader(source, table, "optimizer")
    algorithm = opt_r.get("algorithm", "MixedVariableGA", (str,), "a string")
    if algorithm not in ALGORITHMS:
        raise InputError(source, "optimizer.algorithm", algorithm, f"must be one of {ALGORITHMS}")
    evidence = opt_r.get("evidence", OptimizerSettings.evidence, (str,), "a string")
    if evidence not in EVIDENCE_MODES:
        raise InputError(source, "optimizer.evidence", evidence, f"must be one of {EVIDENCE_MODES}")
    defaults = OptimizerSettings()
    optimizer = OptimizerSettings(
        algorithm=algorithm,
        evidence=evidence,
        **{
            key: opt_r.integer(key, getattr(defaults, key), lo=lo)
            for key, lo in OPTIMIZER_MINIMUMS.items()
        },
    )
    opt_r.finish()
    return optimizer


def _parse_parameters(source: str, table: Any) -> dict[str, float]:
    """``[parameters]``: physical inputs of the model, each in its physical range.

    A name of :data:`~slv_mdao.data.parameters.PARAMETER_RANGES` is checked against its
    range; a free input that another table sets (a mission mass, a constraint limit) is
    refused and named with that table, so that one value has one place. Any other name
    (perhaps an input of a plug-in objective) must be finite and >= 0 and is checked
    against the model when the problem is built.
    """
    par_r = _Reader(source, table, "parameters")
    parameters = {}
    for key in list(par_r.table):
        if key in SET_ELSEWHERE:
            raise InputError(
                source,
                par_r.name(key),
                par_r.table[key],
                f"is set by {SET_ELSEWHERE[key]}, not by [parameters]",
            )
        rng = PARAMETER_RANGES.get(key)
        if rng is None:
            parameters[key] = par_r.number(key, positive=False, lo=0.0)
        else:
            parameters[key] = par_r.number(key, positive=False, rng=rng)
    par_r.finish()
    return parameters


def _parse_paper_reference(source: str, table: Any, catalog: MotorCatalog) -> dict[str, Any]:
    """``[paper_reference]``: published values to compare with, validated like the rest.

    Known keys only (:data:`PAPER_REFERENCE_KEYS`); the motors are integer ids of the
    catalog, of their stage's block; the variables lie in their physical ranges (not
    necessarily within the case's bounds) and the results in theirs.
    """
    ref_r = _Reader(source, table, "paper_reference")
    ref_r.check_known(set(PAPER_REFERENCE_KEYS))
    paper: dict[str, Any] = {}
    for key in list(ref_r.table):
        if key in MOTOR_VARIABLES:
            stage = MOTOR_VARIABLES[key][0]
            mid = ref_r.get(key, types=(int,), what="an integer motor id")
            if mid not in catalog.ids(stage):
                raise InputError(
                    source,
                    ref_r.name(key),
                    mid,
                    f"not a stage-{stage} motor of catalog {catalog.source} {catalog.ids(stage)}",
                )
            paper[key] = mid
        else:
            rng = VARIABLE_RANGES.get(key) or REFERENCE_RANGES[key]
            paper[key] = ref_r.number(key, positive=False, rng=rng)
    ref_r.finish()
    return paper


def _parse_constraints(
    source: str,
    table: Any,
    targets: str,
    mission: dict[str, float],
    corridor: dict[str, Any] | None = None,
    reliability_modes: tuple[str, ...] = (),
    accuracy: dict[str, float] | None = None,
    energy_reserve: float | None = None,
):
    """Effective limits of the constraints that apply in the target mode.

    A limit of source 'mission' comes from ``[mission]`` unless ``[constraints]`` gives
    it; an explicit C1/C2 limit that differs from the mission's by more than
    ``MISSION_LIMIT_RTOL`` contradicts the mission, and an orbit box that excludes the
    target altitude does too. A limit of source 'range' comes from ``[range]`` the same
    way, and one of source 'guidance' from ``[guidance] energy_reserve`` (``energy_reserve``:
    that of a closed-loop case, else None). A limit of source 'case' is required.
    """
    con_r = _Reader(source, table, "constraints")
    con_r.check_known(set(CONSTRAINT_LIMITS))
    derived = mission_limits(
        targets,
        mission["orbit_altitude"],
        mission["altitude_tolerance"],
        mission["flight_path_angle_tolerance"],
        mission.get("max_eccentricity"),
        mission.get("inclination_tolerance"),
        corridor,
        reliability_modes,
        accuracy,
        energy_reserve,
    )
    for key in con_r.table:
        if targets not in BY_LIMIT[key].modes:
            raise InputError(
                source,
                f"constraints.{key}",
                con_r.table[key],
                f"applies with [mission] targets = "
                f"{' or '.join(repr(m) for m in BY_LIMIT[key].modes)} only "
                f"(this case: {targets!r})",
            )
    # a limit another table derives needs that table's part (the constraint applies then)
    needs = {
        "range": "applies with a [range] that declares it (azimuth_band for R1, keepout for R2)",
        "reliability": "applies with the [reliability.points] table of its failure mode",
        "guidance": (
            'applies with [guidance] mode = "closed_loop" and an energy_reserve above 0 '
            "(above the [trim] delta_v of a trim stage)"
        ),
    }
    for key in con_r.table:
        if BY_LIMIT[key].source in needs and key not in derived:
            raise InputError(
                source, f"constraints.{key}", con_r.table[key], needs[BY_LIMIT[key].source]
            )
    limits: dict[str, float] = {}
    sources: dict[str, str] = {}
    active = active_constraints(targets, {**derived, **con_r.table})
    for c in active:
        if c.limit is None:
            continue
        if c.limit in con_r.table:
            limits[c.limit] = con_r.number(c.limit, rng=c.limit_valid)
            sources[c.limit] = "case file"
        elif c.source in ("mission", "range", "reliability", "guidance"):
            limits[c.limit] = derived[c.limit]
            sources[c.limit] = c.source
            con_r.used.add(c.limit)
        else:
            con_r.number(c.limit, rng=c.limit_valid)  # raises: missing required field
    con_r.finish()
    h = mission["orbit_altitude"]
    for key in ("min_final_velocity", "min_final_altitude"):
        if (
            sources.get(key) == "case file"
            and abs(limits[key] / derived[key] - 1.0) > MISSION_LIMIT_RTOL
        ):
            raise InputError(
                source,
                f"constraints.{key}",
                limits[key],
                f"contradicts [mission] orbit_altitude = {h:g} m, which sets "
                f"{derived[key]:.6g}; change the mission or remove the limit",
            )
    if limits.get("min_perigee_altitude", -math.inf) > h:
        raise InputError(
            source,
            "constraints.min_perigee_altitude",
            limits["min_perigee_altitude"],
            f"above [mission] orbit_altitude = {h:g} m: the target is excluded",
        )
    if limits.get("max_apogee_altitude", math.inf) < h:
        raise InputError(
            source,
            "constraints.max_apogee_altitude",
            limits["max_apogee_altitude"],
            f"below [mission] orbit_altitude = {h:g} m: the target is excluded",
        )
    return limits, sources, active


def load_case(path: str | Path, allow_import: bool = False) -> Case:
    """Load and validate a TOML case file.

    The file must be a regular UTF-8 text file (a byte order mark is accepted) of at
    most 1 MB (:func:`slv_mdao.data.textfile.read_text`).

    Parameters
    ----------
    path : str or Path
        The case file.
    allow_import : bool
        Accept a ``module:Class`` objective (see :func:`parse_case`).

    Raises
    ------
    InputError
        For a file that cannot be read or parsed, or any invalid field.
    """
    p = Path(path)
    text = read_text(p, "file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(str(p), "toml", str(exc).split("\n")[0], "not valid TOML") from None
    return parse_case(data, str(p), p.parent, allow_import=allow_import)
