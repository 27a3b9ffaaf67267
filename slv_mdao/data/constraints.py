"""The constraints of the launcher: one declarative table, read by everything else.

Each :class:`ConstraintSpec` row says what is constrained (a promoted model output), in
which units, with which sense, where its limit comes from (the mission, the case file or
the catalog) and how it is normalized to a dimensionless ``g`` (``g <= 0`` satisfied, of
order one, so that a margin of ``-0.1`` is 10 % of the limit to spare). The constraint
component, the case validation, the report rows, the figures' limit lines, the
catalog-only pre-screen of motor pairs and the search's niches all read this table, so
adding a constraint touches this file only.

Target modes (``[mission] targets``)
------------------------------------
``paper``
    The paper's Table 4: C1 final speed >= the circular speed at the target altitude,
    C2 final altitude >= the target altitude, C7 ``|gamma_f|`` <= the flight-path tolerance.
``orbit``
    The injection orbit itself (two-body, :mod:`slv_mdao.trajectory.orbit`): O1 perigee
    altitude >= target - tolerance, O2 apogee altitude <= target + tolerance and, when the
    mission gives ``max_eccentricity``, O3 eccentricity <= that limit.

C3-C6 and C8-C14 apply in both modes, and so does I1 (``|i - i_target|`` <= the
inclination tolerance) when the mission sets a target ``inclination`` (3-D flight over
the rotating Earth, :mod:`slv_mdao.trajectory.kernel3d`).

Range corridor (``[range]`` of a case with a ``[site]``, both modes): R1 every impact of
a dropped body within the allowed azimuth band seen from the pad (``|bearing - centre|``
<= the half-width), R2 every impact at least ``clearance`` from every keep-out polygon
(the signed distance, negative inside; :mod:`slv_mdao.trajectory.impact`).

Reliability-based design (``[reliability.points]``, both modes,
:mod:`slv_mdao.data.reliability`): B1 the insertion apse at most ``h + insertion_apse``
in the flight at the ``insertion_apse_high`` point, B2 at least ``h - insertion_apse`` at
the ``insertion_apse_low`` point, B3 and B4 the other apse within ``h +- other_apse`` at
its two points (``h`` the target altitude, the half-widths of ``[mission.accuracy]``).

Energy reserves of the guided kick (``[guidance] mode = "closed_loop"`` with an
``energy_reserve`` above 0, both modes, :func:`slv_mdao.trajectory.guidance.kick_reserves`):
G1 the speed the stage 3 could lack and the kick still reach the target's energy, G2 the
speed it could have too much and the kick still spend it within its load limit, each at
least ``energy_reserve``, predicted at the stage-3 ignition of the nominal flight.

Normalized forms (``q`` the quantity, ``L`` the limit, ``R`` the reference quantity)::

    ">="        g = (L - q) / L            C1, C2, C12, O1, R2, B2, B4, G1, G2
    "<="        g = q / L - 1              C3-C6, C10, C11, C14, O3, B1, B3
    "|<=|"      g = (q / L)^2 - 1          C7, I1, R1 (two-sided, smooth)
    "<=ref"     g = (q - R) / R            C8 (D_2 <= D_1), C9 (m_2 <= m_1)
    "<=L*ref"   g = q / (L R) - 1          C13 (d_e3 <= r D_m3)
    "apogee<="  g = (p - (R_e + L)(1 - e)) / L      O2, q = e, R = p

O2's form is the apogee condition ``r_a = p / (1 - e) <= R_e + L`` multiplied by ``1 - e``:
finite for every state, also for an unbound orbit (``e >= 1``, then ``g > 0``), and equal
to ``(1 - e)(h_a - L) / L ~ (h_a - L) / L`` near a circular orbit.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from slv_mdao.data.earth import R_EARTH, circular_speed
from slv_mdao.data.ranges import Range
from slv_mdao.data.reliability import FAILURE_MODES

TARGET_MODES = ("paper", "orbit")

#: Admissible target altitude (m): C2's limit, O1's and O2's, and ``[mission]
#: orbit_altitude``.
ALTITUDE_RANGE = (8e4, 5e6)
ALTITUDE_REASON = (
    "above the 80 km edge of the sensible atmosphere (no orbit below), below 5,000 km "
    "(small launchers serve low orbits)"
)


@dataclass(frozen=True)
class ConstraintSpec:
    """One constraint of the launcher.

    Attributes
    ----------
    id : str
        Short id (``C1`` ... ``C14`` of the paper's Table 4, ``O1`` ... for orbit targets).
    output : str
        Output name of the normalized ``g`` (``ConstraintsComp``, recorder, ``result.json``).
    quantity : str
        Promoted model output constrained (an input of ``ConstraintsComp``).
    units : str or None
        Units of ``quantity`` and of the limit.
    sense : str
        Normalized form: ``'>='``, ``'<='``, ``'|<=|'``, ``'<=ref'``, ``'<=L*ref'``,
        ``'apogee<='`` (module docstring).
    label : str
        What is constrained, for tables and figures.
    limit : str or None
        Key of the limit in the case's ``[constraints]``; also the limit's input name of
        ``ConstraintsComp`` unless ``limit_input`` is given. None: no limit (C8, C9).
    source : str
        Where the limit comes from: ``'mission'`` (derived from ``[mission]``, an explicit
        ``[constraints]`` value overrides), ``'range'`` (derived from ``[range]``, the same
        way), ``'reliability'`` (derived from ``[reliability.points]`` and
        ``[mission.accuracy]``, the same way), ``'guidance'`` (derived from ``[guidance]
        energy_reserve`` of a closed-loop case, the same way), ``'case'`` (required in
        ``[constraints]``)
        or ``'catalog'`` (a comparison of the two catalog motors; no limit).
    modes : tuple of str
        Target modes in which the constraint applies.
    reference : str or None
        Second quantity of the ``'<=ref'``, ``'<=L*ref'`` and ``'apogee<='`` forms.
    limit_input : str or None
        ``ConstraintsComp`` input name of the limit when it differs from ``limit`` (a
        quantity of the same name exists).
    limit_range : tuple of float
        Physically admissible limit, both ends included (a value outside is a unit slip
        or a typo; the message names the unit it looks like, :mod:`slv_mdao.data.ranges`).
    limit_reason : str
        The physical reason for ``limit_range`` (shown in ``docs/case-files.md``).
    default : float
        Default of the limit input (the paper's value).
    display : tuple of (str, float)
        Unit and scale of the quantity in tables (e.g. ``('km', 1e-3)``).
    catalog_attr : str or None
        For catalog-only rows: the :class:`~slv_mdao.data.catalog.MotorRecord` attribute
        that is ``quantity`` for stage 2 and ``reference`` for stage 1.
    optional : bool
        Applies only when the case gives its limit (O3).
    panel : str or None
        Time-history panel of the flight figure on which the limit is drawn
        (``altitude``, ``velocity``, ``dynamic_pressure``, ``axial_load``, ``normal_load``).
    """

    id: str
    output: str
    quantity: str
    units: str | None
    sense: str
    label: str
    limit: str | None
    source: str
    modes: tuple[str, ...] = TARGET_MODES
    reference: str | None = None
    limit_input: str | None = None
    limit_range: tuple[float, float] = (0.0, float("inf"))
    limit_reason: str = ""
    default: float = 1.0
    display: tuple[str, float] = ("", 1.0)
    catalog_attr: str | None = None
    optional: bool = False
    panel: str | None = None

    @property
    def limit_name(self) -> str | None:
        """Input name of the limit in ``ConstraintsComp``."""
        return self.limit_input or self.limit

    @property
    def margin_name(self) -> str:
        """Input name of the constraint's required margin (knock-down) in ``ConstraintsComp``.

        The constraint becomes ``g + m <= 0``: a margin ``m`` (default 0) of the normalized
        ``g``, i.e. the limit knocked down by ``m`` (``q <= (1 - m) L`` for ``'<='``,
        ``q >= (1 + m) L`` for ``'>='``, ``|q| <= sqrt(1 - m) L`` for ``'|<=|'``); robust
        design, ``docs/uncertainty.md``.
        """
        return f"{self.output}_margin"

    @property
    def limit_valid(self) -> Range:
        """``limit_range`` as a :class:`~slv_mdao.data.ranges.Range` in ``limit_units``."""
        lo, hi = self.limit_range
        return Range(float(lo), float(hi), self.limit_units, self.limit_reason)

    @property
    def limit_units(self) -> str | None:
        """Units of the limit (an altitude for O2, a ratio for C13)."""
        return {"apogee<=": "m", "<=L*ref": None}.get(self.sense, self.units)

    @property
    def relation(self) -> str:
        """The relation as read in a table: ``>=``, ``<=``, ``|.| <=``."""
        return {
            ">=": ">=",
            "<=": "<=",
            "|<=|": "abs <=",
            "<=ref": "<=",
            "<=L*ref": "<=",
            "apogee<=": "<=",
        }[self.sense]

    @property
    def catalog_only(self) -> bool:
        """True when only the motor pair decides it (C8, C9)."""
        return self.catalog_attr is not None


#: Every constraint the model knows, in the order of ``g`` everywhere (recorder, pymoo's G).
CONSTRAINT_TABLE: tuple[ConstraintSpec, ...] = (
    ConstraintSpec(
        "C1",
        "c01_final_velocity",
        "final_velocity",
        "m/s",
        ">=",
        "final velocity",
        "min_final_velocity",
        "mission",
        ("paper",),
        limit_range=(1e3, 2e4),
        limit_reason=(
            "final speed: circular LEO speeds are 7-8 km/s and escape 11 km/s; a few "
            "km/s to 20 km/s"
        ),
        default=7560.0,
        display=("m/s", 1.0),
        panel="velocity",
    ),
    ConstraintSpec(
        "C2",
        "c02_final_altitude",
        "final_altitude",
        "m",
        ">=",
        "final altitude",
        "min_final_altitude",
        "mission",
        ("paper",),
        limit_range=ALTITUDE_RANGE,
        limit_reason=ALTITUDE_REASON,
        default=600e3,
        display=("km", 1e-3),
        panel="altitude",
    ),
    ConstraintSpec(
        "O1",
        "o1_perigee_altitude",
        "perigee_altitude",
        "m",
        ">=",
        "perigee altitude",
        "min_perigee_altitude",
        "mission",
        ("orbit",),
        limit_range=ALTITUDE_RANGE,
        limit_reason=ALTITUDE_REASON,
        default=590e3,
        display=("km", 1e-3),
        panel="altitude",
    ),
    ConstraintSpec(
        "O2",
        "o2_apogee_altitude",
        "eccentricity",
        None,
        "apogee<=",
        "apogee altitude",
        "max_apogee_altitude",
        "mission",
        ("orbit",),
        reference="semi_latus_rectum",
        limit_range=ALTITUDE_RANGE,
        limit_reason=ALTITUDE_REASON,
        default=610e3,
        display=("km", 1e-3),
        panel="altitude",
    ),
    ConstraintSpec(
        "C3",
        "c03_axial_load",
        "max_axial_load_factor",
        None,
        "<=",
        "max axial load factor",
        "max_axial_load_factor",
        "case",
        limit_input="max_axial_load_factor_limit",
        limit_range=(1.0, 50.0),
        limit_reason=(
            "axial load factor: >= 1 (the vehicle must lift its weight); solid launchers reach 5-20"
        ),
        default=14.0,
        panel="axial_load",
    ),
    ConstraintSpec(
        "C4",
        "c04_normal_load",
        "max_normal_load_factor",
        None,
        "<=",
        "max normal load factor",
        "max_normal_load_factor",
        "case",
        limit_input="max_normal_load_factor_limit",
        limit_range=(0.01, 20.0),
        limit_reason="lateral load factor: > 0 (0 forbids any turn); a few in practice",
        default=2.0,
        panel="normal_load",
    ),
    ConstraintSpec(
        "C5",
        "c05_dynamic_pressure",
        "max_dynamic_pressure",
        "Pa",
        "<=",
        "max dynamic pressure",
        "max_dynamic_pressure",
        "case",
        limit_input="max_dynamic_pressure_limit",
        limit_range=(5e3, 1e6),
        limit_reason=(
            "dynamic pressure: launchers are built for 20-100 kPa; 1 MPa is beyond any airframe"
        ),
        default=85e3,
        display=("kPa", 1e-3),
        panel="dynamic_pressure",
    ),
    ConstraintSpec(
        "C6",
        "c06_pitchover_mach",
        "pitchover_end_mach",
        None,
        "<=",
        "Mach at pitch-over end",
        "max_pitchover_end_mach",
        "case",
        limit_range=(0.05, 5.0),
        limit_reason="Mach number at the end of the pitch-over: > 0, subsonic to a few",
        default=0.8,
    ),
    ConstraintSpec(
        "C7",
        "c07_flight_path_angle",
        "final_flight_path_angle",
        "deg",
        "|<=|",
        "final flight-path angle",
        "max_flight_path_angle",
        "mission",
        ("paper",),
        limit_range=(1e-3, 90.0),
        limit_reason="tolerance on |flight-path angle|: > 0, at most 90 deg",
        default=0.2,
        display=("deg", 1.0),
    ),
    ConstraintSpec(
        "O3",
        "o3_eccentricity",
        "eccentricity",
        None,
        "<=",
        "eccentricity",
        "max_eccentricity",
        "mission",
        ("orbit",),
        limit_range=(1e-5, 0.99),
        limit_reason="eccentricity limit of a bound orbit: > 0 and below 1",
        default=0.01,
        optional=True,
    ),
    ConstraintSpec(
        "I1",
        "i1_inclination",
        "inclination_error",
        "deg",
        "|<=|",
        "inclination error",
        "max_inclination_error",
        "mission",
        limit_range=(1e-3, 10.0),
        limit_reason=(
            "tolerance on |i - i_target|: > 0; a plane change of 10 deg costs 1.3 km/s in "
            "orbit (2 V sin(di/2)), more than any small satellite carries"
        ),
        default=0.5,
        display=("deg", 1.0),
        optional=True,
    ),
    ConstraintSpec(
        "R1",
        "r1_impact_azimuth",
        "impact_azimuth_deviation",
        "deg",
        "|<=|",
        "impact bearing from the band centre",
        "max_impact_azimuth_deviation",
        "range",
        limit_range=(0.05, 180.0),
        limit_reason="half-width of the allowed azimuth band of the impacts: > 0, at most 180 deg",
        default=10.0,
        display=("deg", 1.0),
        optional=True,
    ),
    ConstraintSpec(
        "R2",
        "r2_keepout_clearance",
        "impact_keepout_clearance",
        "m",
        ">=",
        "impact distance from the keep-out zones",
        "min_impact_clearance",
        "range",
        limit_range=(100.0, 2.0e6),
        limit_reason=(
            "distance of the impacts from the keep-out zones: > 0 (the normalized form "
            "divides by it), 100 m to 2,000 km"
        ),
        default=10.0e3,
        display=("km", 1e-3),
        optional=True,
    ),
    *(
        ConstraintSpec(
            f"B{i}",
            f"b{i}_{mode.name}",
            mode.quantity,
            "m",
            "<=" if mode.side > 0 else ">=",
            f"{mode.apse} apse at the {mode.name.replace('_', ' ')} point",
            f"{'max' if mode.side > 0 else 'min'}_shifted_{mode.apse}_apse",
            "reliability",
            limit_range=ALTITUDE_RANGE,
            limit_reason=ALTITUDE_REASON,
            default=600e3 + mode.side * (20e3 if mode.apse == "insertion" else 50e3),
            display=("km", 1e-3),
            optional=True,
        )
        for i, mode in enumerate(FAILURE_MODES, start=1)
    ),
    *(
        ConstraintSpec(
            f"G{i}",
            f"g{i}_kick_{side}_reserve",
            f"kick_{side}_reserve",
            "m/s",
            ">=",
            f"kick's energy reserve ({what})",
            f"min_kick_{side}_reserve",
            "guidance",
            limit_range=(0.1, 2000.0),
            limit_reason=(
                "speed reserve of the guided kick: > 0 (the normalized form divides by it), "
                "below 2 km/s (a quarter of the orbital speed)"
            ),
            default=60.0,
            display=("m/s", 1.0),
            optional=True,
        )
        for i, (side, what) in enumerate(
            (("short", "a motor short of impulse"), ("excess", "a motor with impulse to spare")),
            start=1,
        )
    ),
    ConstraintSpec(
        "C8",
        "c08_diameter",
        "stage2_diameter",
        "m",
        "<=ref",
        "stage-2 diameter",
        None,
        "catalog",
        reference="stage1_diameter",
        catalog_attr="diameter",
        display=("m", 1.0),
    ),
    ConstraintSpec(
        "C9",
        "c09_motor_mass",
        "stage2_motor_mass",
        "kg",
        "<=ref",
        "stage-2 motor mass",
        None,
        "catalog",
        reference="stage1_motor_mass",
        catalog_attr="motor_mass",
        display=("kg", 1.0),
    ),
    ConstraintSpec(
        "C10",
        "c10_vehicle_length",
        "vehicle_length",
        "m",
        "<=",
        "vehicle length",
        "max_vehicle_length",
        "case",
        limit_range=(2.0, 120.0),
        limit_reason="vehicle length: small launchers are 10-30 m; no launcher exceeds 120 m",
        default=18.0,
        display=("m", 1.0),
    ),
    ConstraintSpec(
        "C11",
        "c11_grain_fineness",
        "grain_fineness",
        None,
        "<=",
        "stage-3 grain fineness",
        "max_grain_fineness",
        "case",
        limit_range=(0.1, 20.0),
        limit_reason="grain length / diameter: > 0, a few in practice",
        default=2.0,
    ),
    ConstraintSpec(
        "C12",
        "c12_stage3_thrust_to_weight",
        "stage3_thrust_to_weight",
        None,
        ">=",
        "stage-3 thrust/weight",
        "min_stage3_thrust_to_weight",
        "case",
        limit_range=(0.05, 50.0),
        limit_reason="stage-3 thrust / weight: > 0, of order one",
        default=1.8,
    ),
    ConstraintSpec(
        "C13",
        "c13_exit_diameter",
        "exit_diameter",
        "m",
        "<=L*ref",
        "stage-3 exit diameter / D_m3",
        "max_exit_diameter_ratio",
        "case",
        reference="motor_diameter",
        limit_range=(0.05, 2.0),
        limit_reason=(
            "nozzle exit / case diameter: > 0; an exit twice the stage diameter cannot be housed"
        ),
        default=0.9,
    ),
    ConstraintSpec(
        "C14",
        "c14_burn_time",
        "burn_time",
        "s",
        "<=",
        "stage-3 burn time",
        "max_burn_time",
        "case",
        limit_range=(1.0, 1000.0),
        limit_reason="stage-3 burn time: seconds to minutes; solid motors burn under 1,000 s",
        default=65.0,
        display=("s", 1.0),
    ),
)

BY_OUTPUT: dict[str, ConstraintSpec] = {c.output: c for c in CONSTRAINT_TABLE}
_MODE_OF_QUANTITY = {m.quantity: m for m in FAILURE_MODES}
BY_LIMIT: dict[str, ConstraintSpec] = {c.limit: c for c in CONSTRAINT_TABLE if c.limit}

#: Units and descriptions of the quantities the constraints read (inputs of ConstraintsComp).
QUANTITY_INFO: dict[str, tuple[float, str | None, str]] = {
    "final_velocity": (7600.0, "m/s", "velocity at orbit insertion"),
    "final_altitude": (600e3, "m", "altitude at orbit insertion"),
    "perigee_altitude": (600e3, "m", "perigee altitude of the injection orbit"),
    "eccentricity": (0.0, None, "eccentricity of the injection orbit"),
    "semi_latus_rectum": (R_EARTH + 600e3, "m", "semi-latus rectum of the injection orbit"),
    "max_axial_load_factor": (8.0, None, "largest axial load factor in flight"),
    "max_normal_load_factor": (0.5, None, "largest |normal load factor| in flight"),
    "max_dynamic_pressure": (5e4, "Pa", "largest dynamic pressure in flight"),
    "pitchover_end_mach": (0.6, None, "Mach number at the end of the pitch-over"),
    "final_flight_path_angle": (0.0, "deg", "flight-path angle at insertion"),
    "inclination_error": (0.0, "deg", "inclination of the injection orbit - target inclination"),
    "stage1_diameter": (1.39, "m", "first-stage motor diameter"),
    "stage2_diameter": (1.39, "m", "second-stage motor diameter"),
    "stage1_motor_mass": (16779.0, "kg", "first-stage motor mass"),
    "stage2_motor_mass": (5607.0, "kg", "second-stage motor mass"),
    "vehicle_length": (16.0, "m", "total vehicle length"),
    "grain_fineness": (1.4, None, "third-stage grain fineness ratio"),
    "stage3_thrust_to_weight": (3.0, None, "third-stage thrust / weight at ignition"),
    "exit_diameter": (0.38, "m", "third-stage nozzle exit diameter"),
    "motor_diameter": (0.83, "m", "third-stage motor diameter"),
    "burn_time": (61.0, "s", "third-stage burn time"),
    "kick_short_reserve": (
        100.0,
        "m/s",
        "speed the stage 3 could lack and the guided kick still reach the target's energy",
    ),
    "kick_excess_reserve": (
        100.0,
        "m/s",
        "speed the stage 3 could have too much and the guided kick still spend it",
    ),
    **{
        mode.quantity: (
            600e3,
            "m",
            f"{mode.apse} apse altitude of the flight at the {mode.name} shifted point",
        )
        for mode in FAILURE_MODES
    },
    "impact_azimuth_deviation": (
        0.0,
        "deg",
        "largest bearing of an impact from the pad, from the centre of the allowed band",
    ),
    "impact_keepout_clearance": (
        1.0e6,
        "m",
        "smallest signed distance of an impact from a keep-out zone (negative inside)",
    ),
}


def margin(spec: ConstraintSpec, q: Any, limit: Any = None, ref: Any = None) -> Any:
    """The normalized ``g`` of one constraint (``<= 0`` satisfied); complex-step safe.

    Parameters
    ----------
    spec : ConstraintSpec
        The constraint.
    q : float or array
        Value of ``spec.quantity`` (units ``spec.units``).
    limit : float or array or None
        The limit (units ``spec.units``; for ``'apogee<='`` an altitude in m).
    ref : float or array or None
        Value of ``spec.reference``.
    """
    s = spec.sense
    if s == ">=":
        return (limit - q) / limit
    if s == "<=":
        return q / limit - 1.0
    if s == "|<=|":
        return (q / limit) ** 2 - 1.0
    if s == "<=ref":
        return (q - ref) / ref
    if s == "<=L*ref":
        return q / (limit * ref) - 1.0
    if s == "apogee<=":
        return (ref - (R_EARTH + limit) * (1.0 - q)) / limit
    raise ValueError(f"unknown constraint sense {s!r}")


def margin_partials(
    spec: ConstraintSpec, q: Any, limit: Any = None, ref: Any = None
) -> dict[str, Any]:
    """Partial derivatives of :func:`margin` with respect to its arguments.

    Returns
    -------
    dict
        ``'quantity'``, ``'limit'`` (when the form has a limit) and ``'reference'`` (when it
        has a reference quantity) -> dg/d(argument), same units as the arguments.
    """
    s = spec.sense
    if s == ">=":
        return {"quantity": -1.0 / limit, "limit": q / limit**2}
    if s == "<=":
        return {"quantity": 1.0 / limit, "limit": -q / limit**2}
    if s == "|<=|":
        return {"quantity": 2.0 * q / limit**2, "limit": -2.0 * q**2 / limit**3}
    if s == "<=ref":
        return {"quantity": 1.0 / ref, "reference": -q / ref**2}
    if s == "<=L*ref":
        return {
            "quantity": 1.0 / (limit * ref),
            "limit": -q / (limit**2 * ref),
            "reference": -q / (limit * ref**2),
        }
    if s == "apogee<=":
        return {
            "quantity": (R_EARTH + limit) / limit,
            "reference": 1.0 / limit,
            "limit": (R_EARTH * (1.0 - q) - ref) / limit**2,
        }
    raise ValueError(f"unknown constraint sense {s!r}")


def active_constraints(mode: str, limits: Mapping[str, float]) -> tuple[ConstraintSpec, ...]:
    """The constraints that apply in target ``mode``, in table order.

    An optional row (O3) applies when ``limits`` holds its limit.
    """
    if mode not in TARGET_MODES:
        raise ValueError(f"unknown target mode {mode!r}; expected one of {TARGET_MODES}")
    return tuple(
        c for c in CONSTRAINT_TABLE if mode in c.modes and (not c.optional or c.limit in limits)
    )


def mission_limits(
    mode: str,
    orbit_altitude: float,
    altitude_tolerance: float,
    flight_path_angle_tolerance: float,
    max_eccentricity: float | None = None,
    inclination_tolerance: float | None = None,
    corridor: Mapping[str, Any] | None = None,
    reliability_modes: tuple[str, ...] = (),
    accuracy: Mapping[str, float] | None = None,
    energy_reserve: float | None = None,
) -> dict[str, float]:
    """The limits that a mission sets in target ``mode`` (``[constraints]`` may override).

    Parameters
    ----------
    mode : {'paper', 'orbit'}
        Target mode.
    orbit_altitude : float
        Target circular altitude (m).
    altitude_tolerance : float
        Half-width of the perigee/apogee box of the ``orbit`` mode (m).
    flight_path_angle_tolerance : float
        ``|gamma_f|`` tolerance of the ``paper`` mode's C7 (deg).
    max_eccentricity : float or None
        Eccentricity limit of the ``orbit`` mode (O3), if any.
    inclination_tolerance : float or None
        ``|i - i_target|`` tolerance (I1, deg, both modes) when the mission targets an
        inclination.
    corridor : mapping or None
        The case's ``[range]``: R1's half-width of its ``azimuth_band``, R2's
        ``clearance`` when it has ``keepout`` zones.
    reliability_modes : tuple of str
        The failure modes whose shifted points the case's ``[reliability.points]`` gives
        (:data:`slv_mdao.data.reliability.FAILURE_MODES`): B1-B4, the apse's band edge
        (``orbit_altitude`` plus or minus ``accuracy``'s half-width).
    accuracy : mapping or None
        ``[mission.accuracy]`` (needed with ``reliability_modes``).
    energy_reserve : float or None
        ``[guidance] energy_reserve`` (m/s) of a closed-loop case: G1's and G2's limit; None
        or 0: no G1, G2.

    Returns
    -------
    dict
        ``[constraints]`` key -> limit, e.g. ``min_final_velocity`` = circular speed.
    """
    if mode == "paper":
        out = {
            "min_final_velocity": circular_speed(orbit_altitude),
            "min_final_altitude": orbit_altitude,
            "max_flight_path_angle": flight_path_angle_tolerance,
        }
    else:
        out = {
            "min_perigee_altitude": orbit_altitude - altitude_tolerance,
            "max_apogee_altitude": orbit_altitude + altitude_tolerance,
        }
        if max_eccentricity is not None:
            out["max_eccentricity"] = max_eccentricity
    if inclination_tolerance is not None:
        out["max_inclination_error"] = inclination_tolerance
    if corridor:
        band = corridor.get("azimuth_band")
        if band is not None:
            out["max_impact_azimuth_deviation"] = 0.5 * ((band[1] - band[0]) % 360.0)
        if corridor.get("keepout"):
            out["min_impact_clearance"] = corridor["clearance"]
    for spec in CONSTRAINT_TABLE:
        if spec.source == "reliability" and spec.quantity in _MODE_OF_QUANTITY:
            m = _MODE_OF_QUANTITY[spec.quantity]
            if m.name in reliability_modes:
                out[spec.limit] = orbit_altitude + m.side * accuracy[m.band_key]
        if spec.source == "guidance" and energy_reserve:
            out[spec.limit] = float(energy_reserve)
    return out


def catalog_margins(stage1: Any, stage2: Any) -> dict[str, float]:
    """``g`` of the catalog-only constraints (C8, C9) of a motor pair (catalog records)."""
    return {
        c.output: float(
            margin(c, getattr(stage2, c.catalog_attr), None, getattr(stage1, c.catalog_attr))
        )
        for c in CONSTRAINT_TABLE
        if c.catalog_only
    }


def describe(spec: ConstraintSpec) -> str:
    """One line: id, quantity, relation, normalized form."""
    form = {
        ">=": "(L - q) / L",
        "<=": "q / L - 1",
        "|<=|": "(q / L)^2 - 1",
        "<=ref": "(q - R) / R",
        "<=L*ref": "q / (L R) - 1",
        "apogee<=": "(p - (R_e + L)(1 - e)) / L",
    }[spec.sense]
    what = spec.limit or spec.reference
    return f"{spec.id}: {spec.label} {spec.relation} {what}; g = {form}"
