"""The dispersed quantities of a Monte Carlo flight analysis: one table, read by everything.

Each :class:`Dispersion` row names a key of the case file's ``[dispersions]`` table (a
1-sigma value), the model input it perturbs (a multiplicative factor of nominal value 1 or
an additive offset of nominal value 0, so that the nominal model is unchanged), the
default 1-sigma and where that default comes from. The trajectory kernels
(:func:`slv_mdao.trajectory.kernel.kernel_arguments`) apply the factors and offsets, the
case parser validates the sigmas, ``slv-mdao dispersions`` samples them and
``docs/uncertainty.md`` shows the table.

How each input acts on the flight (per stage ``N`` of the three):

* ``stageN_isp_factor``: delivered specific impulse: the total impulse of the same
  propellant ``x f`` (thrust ``x f`` at the same mass flow).
* ``stageN_thrust_factor``: thrust level at constant total impulse, the signature of a
  burning-rate dispersion (grain temperature, propellant lot): thrust ``x f``, burn time
  ``/ f``.
* ``stageN_burn_time_factor``: burn time at constant total impulse (web, tail-off):
  burn time ``x f``, thrust ``/ f``. With a constant-thrust motor model this acts as a
  second, independent source of the thrust-level dispersion.
* ``stageN_propellant_mass_factor``: the flown propellant (cast-grain loading) at the
  same specific impulse and burn time: propellant, mass flow, thrust and total impulse
  ``x f``.
* ``stageN_inert_mass_factor``: the flown inert mass (the stage's gross mass follows).

Every one of them keeps the delivered specific impulse ``T / (mdot g0)`` at the nominal
one times ``f_isp``: the total impulse is always ``I_sp g0 m_p`` of the propellant flown
(the kernels burn the propellant at ``mdot = m_p / t_b``). The flown thrust is
``T f_isp f_mp f_T / f_tb``, the burn time ``t_b f_tb / f_T``, the propellant mass
``m_p f_mp`` and the gross mass ``m_g + (f_i - 1)(m_g - m_p) + (f_mp - 1) m_p``: every
factor at 1 gives back the nominal numbers bit for bit (``x * 1.0 == x / 1.0 == x``,
``x + 0.0 == x``). ``drag_coefficient_factor`` multiplies the drag tables,
``lift_slope_factor`` the lift tables (lift is linear in the angle of attack over the
tables' small angles, so this scales the lift slope) and ``density_factor`` the
atmospheric density (a bias over the whole ascent: the aerodynamic forces and the
dynamic pressure scale with it). The four ``*_offset`` inputs shift the events of the
ascent programme (seconds): the end of the vertical rise and of the pitch-over, and the
two coasts (ignition timing of stages 2 and 3).

The three ``navigation_*_error`` inputs (kind ``navigation``) are errors of the guidance's
knowledge of the state, not of the vehicle: the closed-loop guidance
(:mod:`slv_mdao.trajectory.guidance`) predicts, times the stage-3 ignition and points the
thrust from the speed, flight-path angle and altitude plus these biases (constant over a
flight, the error of an inertial navigation over a few minutes of ascent reduced to its
bias), while the vehicle flies the true state. They act on guided flights only, and their
default 1-sigma is 0 (navigation not dispersed): a case gives its navigation's accuracy
in ``[dispersions]``. They are sampled from a stream of their own (the seed's second
stream), so that the other columns of a seed's samples are the same with or without them.

The defaults are typical 1-sigma values of conceptual-design dispersion analyses of
small solid launchers, stated as assumptions (no single published source gives them for
this vehicle): solid-motor specific impulse 0.3-0.5 %, thrust and burn time 1-2 %,
masses 0.5-1 %, drag coefficient 5-10 %, atmospheric density 5-10 %, sequencer timing
0.1 s. A case sets its own in ``[dispersions]``.
"""

from __future__ import annotations

from dataclasses import dataclass

from slv_mdao.data.ranges import Range


@dataclass(frozen=True)
class Dispersion:
    """One dispersed quantity.

    Attributes
    ----------
    key : str
        Key of ``[dispersions]`` (its 1-sigma value).
    input : str
        Promoted model input perturbed (a factor or an offset).
    kind : {'factor', 'offset', 'navigation'}
        A factor (nominal 1, sample ``1 + sigma z``), an offset of an event time or a
        navigation error (nominal 0, sample ``sigma z``), ``z`` standard normal.
    default_sigma : float
        1-sigma used when the case does not give one.
    units : str or None
        Units of the sigma and of the offset (None: a relative factor, a fraction).
    desc : str
        What is perturbed and where the default comes from.
    """

    key: str
    input: str
    kind: str
    default_sigma: float
    units: str | None
    desc: str

    @property
    def nominal(self) -> float:
        """Value of the input in the nominal model (1 for a factor, 0 for an offset)."""
        return 1.0 if self.kind == "factor" else 0.0


_STAGE_FIELDS = (
    ("thrust", 0.01, "thrust level at constant total impulse (burn-rate dispersion), 1 %"),
    ("isp", 0.004, "delivered specific impulse, 0.4 % (solid motors: 0.3-0.5 %)"),
    ("burn_time", 0.01, "burn time at constant total impulse (web, tail-off), 1 %"),
    ("inert_mass", 0.01, "inert (structure, nozzle, insulation) mass, 1 %"),
    ("propellant_mass", 0.005, "propellant (grain) mass, 0.5 % (cast-grain loading)"),
)

#: Every dispersed quantity, in the order of the samples' columns.
DISPERSIONS: tuple[Dispersion, ...] = (
    *(
        Dispersion(
            f"stage{i}_{name}", f"stage{i}_{name}_factor", "factor", sigma, None, f"stage {i}: {d}"
        )
        for i in (1, 2, 3)
        for name, sigma, d in _STAGE_FIELDS
    ),
    Dispersion(
        "drag_coefficient",
        "drag_coefficient_factor",
        "factor",
        0.08,
        None,
        "drag coefficient of every configuration, 8 % (semi-empirical build-up: 5-10 %)",
    ),
    Dispersion(
        "lift_slope",
        "lift_slope_factor",
        "factor",
        0.08,
        None,
        "lift-curve slope of every configuration, 8 %",
    ),
    Dispersion(
        "density",
        "density_factor",
        "factor",
        0.07,
        None,
        "atmospheric density bias over the ascent, 7 % (reference atmospheres: 5-10 %)",
    ),
    Dispersion(
        "vertical_time",
        "vertical_time_offset",
        "offset",
        0.1,
        "s",
        "end of the vertical rise (sequencer timing), 0.1 s",
    ),
    Dispersion(
        "pitchover_end_time",
        "pitchover_end_time_offset",
        "offset",
        0.1,
        "s",
        "end of the pitch-over (sequencer timing), 0.1 s",
    ),
    Dispersion(
        "coast1_time",
        "coast1_time_offset",
        "offset",
        0.1,
        "s",
        "coast 1: stage-2 ignition timing, 0.1 s",
    ),
    Dispersion(
        "coast2_time",
        "coast2_time_offset",
        "offset",
        0.1,
        "s",
        "coast 2: stage-3 ignition timing, 0.1 s",
    ),
    Dispersion(
        "navigation_velocity",
        "navigation_velocity_error",
        "navigation",
        0.0,
        "m/s",
        "navigated speed minus the true one (guided flights), not dispersed by default",
    ),
    Dispersion(
        "navigation_flight_path_angle",
        "navigation_flight_path_angle_error",
        "navigation",
        0.0,
        "deg",
        "navigated flight-path angle minus the true one (guided flights), not dispersed by default",
    ),
    Dispersion(
        "navigation_altitude",
        "navigation_altitude_error",
        "navigation",
        0.0,
        "m",
        "navigated altitude minus the true one (guided flights), not dispersed by default",
    ),
)
#: The sampling stream of each kind (:func:`slv_mdao.optimization.dispersions.sample_inputs`):
#: the navigation errors have a stream of their own.
STREAM_OF_KIND = {"factor": 0, "offset": 0, "navigation": 1}

#: ``[dispersions]`` key -> row.
BY_KEY: dict[str, Dispersion] = {d.key: d for d in DISPERSIONS}
#: Model input -> row.
BY_INPUT: dict[str, Dispersion] = {d.input: d for d in DISPERSIONS}

#: Valid 1-sigma of a relative factor: >= 0 (0: not dispersed), at most 20 %: a factor
#: 5 sigma away would otherwise reach 0, a motor without thrust or a vehicle without mass.
FACTOR_SIGMA_RANGE = Range(
    0.0,
    0.2,
    None,
    "1-sigma of a relative dispersion: >= 0 (0: not dispersed), at most 20 % (five sigma "
    "must not reach a zero thrust, mass or drag)",
)
#: Valid 1-sigma of an event-time offset (seconds).
OFFSET_SIGMA_RANGE = Range(
    0.0,
    5.0,
    "s",
    "1-sigma of an event time: >= 0 (0: not dispersed), seconds at most (a sequencer "
    "error of 5 s is a failure, not a dispersion)",
)

#: Valid value of a factor input set through ``[parameters]`` or ``--set``.
FACTOR_VALUE_RANGE = Range(
    0.5,
    1.5,
    None,
    "a dispersion factor of the nominal value: positive, within +-50 % (beyond, a "
    "different motor or vehicle, not a dispersion)",
)
#: Valid value of an event-time offset input (seconds).
OFFSET_VALUE_RANGE = Range(
    -30.0,
    30.0,
    "s",
    "an event-time offset: seconds either way (the coasts and the rise are "
    "clipped at zero by the flight)",
)


#: Valid 1-sigma and value of each navigation error (its units): bounds far beyond an
#: inertial navigation's, below what the guidance's predictions are meaningful for.
NAVIGATION_RANGES: dict[str, tuple[Range, Range]] = {
    "navigation_velocity_error": (
        Range(0.0, 50.0, "m/s", "1-sigma of a navigated speed error: >= 0, at most 50 m/s"),
        Range(-250.0, 250.0, "m/s", "a navigated speed error: at most 250 m/s either way"),
    ),
    "navigation_flight_path_angle_error": (
        Range(0.0, 2.0, "deg", "1-sigma of a flight-path angle error: >= 0, at most 2 deg"),
        Range(-10.0, 10.0, "deg", "a flight-path angle error: at most 10 deg either way"),
    ),
    "navigation_altitude_error": (
        Range(0.0, 5000.0, "m", "1-sigma of a navigated altitude error: >= 0, at most 5 km"),
        Range(-25e3, 25e3, "m", "a navigated altitude error: at most 25 km either way"),
    ),
}


def sigma_range(d: Dispersion) -> Range:
    """Valid range of the 1-sigma of ``d``."""
    if d.kind == "navigation":
        return NAVIGATION_RANGES[d.input][0]
    return FACTOR_SIGMA_RANGE if d.kind == "factor" else OFFSET_SIGMA_RANGE


def value_range(d: Dispersion) -> Range:
    """Valid value of the input of ``d`` set through ``[parameters]`` or ``--set``."""
    if d.kind == "navigation":
        return NAVIGATION_RANGES[d.input][1]
    return FACTOR_VALUE_RANGE if d.kind == "factor" else OFFSET_VALUE_RANGE


def default_sigmas() -> dict[str, float]:
    """``[dispersions]`` key -> default 1-sigma."""
    return {d.key: d.default_sigma for d in DISPERSIONS}


#: Constraints that say the target orbit is reached (``slv_mdao.data.constraints`` ids),
#: those of the case's target mode that apply: the paper's C1 (speed), C2 (altitude) and
#: C7 (flight-path angle within its tolerance), the orbit mode's O1-O3 (perigee and apogee
#: within the altitude tolerance, eccentricity) and I1 (inclination within its tolerance).
#: A sample reaches orbit when its flight ends normally (kernel status 0) and all of these
#: hold; the other constraints (loads, dynamic pressure, Mach) are reported one by one.
ORBIT_CONSTRAINT_IDS: tuple[str, ...] = ("C1", "C2", "C7", "O1", "O2", "O3", "I1")
