"""OpenMDAO component around the compiled ascent-trajectory kernel.

Flies the vehicle from lift-off to the end of the third-stage burn (paper Eqs. 17-26) with
:func:`slv_mdao.trajectory.kernel.simulate_kernel` and exposes what the constraints of
Table 4 need (final altitude, velocity and flight-path angle, dynamic pressure, load
factors, Mach at the end of the pitch-over, angle of attack in the transonic range,
thrust-to-weight ratios). Equations, assumptions and sources: the kernel's docstring and
``docs/trajectory.md``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import openmdao.api as om

from slv_mdao.adapter import exclude_from_check_partials
from slv_mdao.aerodynamics.grids import DEFAULT_ALPHA_DEG, DEFAULT_MACH
from slv_mdao.population import declare_n_designs, design_shape
from slv_mdao.trajectory.atmosphere import MODEL_CODES
from slv_mdao.trajectory.guidance import is_guided
from slv_mdao.trajectory.impact import (
    GEOMETRY_INPUTS,
    corridor_measures,
    impact_points,
    impact_points_batch,
)
from slv_mdao.trajectory.kernel import (
    DEFAULT_STEPS,
    FAIRING_CODES,
    GRAVITY_CODES,
    KICK_CODES,
    SCALAR_INPUTS,
    series_of,
    simulate,
    simulate_batch,
    write_timeseries_csv,
)
from slv_mdao.trajectory.kernel3d import (
    TIMESERIES_NAMES_3D,
    simulate3d,
    simulate3d_batch,
    simulate3d_to_inclination,
    simulate3d_to_inclination_batch,
)

#: Earth models: the paper's 2-D flight (:mod:`~slv_mdao.trajectory.kernel`) or the 3-D
#: flight over the rotating Earth (:mod:`~slv_mdao.trajectory.kernel3d`).
EARTH_MODELS = ("nonrotating-2d", "rotating-3d")

__all__ = ["TrajectoryComp", "simulate", "write_timeseries_csv"]


#: The inputs the kernels read, in their order: the scalars, then the aero tables.
_INPUT_NAMES = (*SCALAR_INPUTS, "CD", "CL", "reference_area")

_OUTPUTS: dict[str, tuple[str | None, str]] = {
    "final_altitude": ("m", "altitude at the end of the kick (stage-3 burnout)"),
    "final_velocity": ("m/s", "inertial (= relative, non-rotating Earth) speed at the end"),
    "final_flight_path_angle": ("deg", "flight-path angle at the end"),
    "final_range": ("m", "ground range along the surface (R_e * range angle)"),
    "max_dynamic_pressure": ("Pa", "largest dynamic pressure of the flight"),
    "max_axial_load_factor": (None, "largest n_x = (T + L sin a - D cos a)/(m g0)"),
    "max_normal_load_factor": (None, "largest |n_y| = |T sin a + L|/(m g0)"),
    "pitchover_end_mach": (None, "Mach number at the end of the pitch-over t_m"),
    "transonic_alpha_max": ("deg", "largest |alpha| while 0.8 <= Mach <= 1.3"),
    "liftoff_thrust_to_weight": (None, "stage-1 sea-level thrust / (lift-off mass g0)"),
    "stage3_thrust_to_weight": (None, "stage-3 thrust / (mass at stage-3 ignition g0)"),
    "final_mass": ("kg", "mass at the end (upper mass + stage-3 inert [+ fairing])"),
    "status": (None, "kernel status bit field (0 ok), as a float"),
}

#: Outputs of a closed-loop flight only (``guidance`` mode 'closed_loop'): the kick's
#: energy reserves at its ignition (:func:`~slv_mdao.trajectory.guidance.kick_reserves`).
_OUTPUTS_GUIDED: dict[str, tuple[str | None, str]] = {
    "kick_short_reserve": (
        "m/s",
        "speed the stage 3 could lack and the guided kick still reach the target's energy "
        "(predicted at ignition; negative: short of it)",
    ),
    "kick_excess_reserve": (
        "m/s",
        "speed the stage 3 could have too much and the kick still spend it within its load "
        "limit (predicted at ignition; negative: beyond it)",
    ),
}

#: Outputs of the 3-D flight only (``earth='rotating-3d'``).
_OUTPUTS_3D: dict[str, tuple[str | None, str]] = {
    "final_relative_velocity": ("m/s", "speed relative to the rotating Earth at the end"),
    "final_relative_flight_path_angle": ("deg", "flight-path angle of the relative velocity"),
    "final_latitude": ("deg", "geocentric latitude at the end"),
    "final_longitude": ("deg", "longitude (Earth-fixed) at the end"),
    "final_azimuth": ("deg", "heading of the relative velocity at the end (from north)"),
    "final_inertial_azimuth": ("deg", "heading of the inertial velocity at the end"),
    "final_inertial_longitude": (
        "deg",
        "longitude in the inertial frame that is the Earth-fixed one at lift-off",
    ),
    "liftoff_inertial_velocity": ("m/s", "inertial speed on the pad, omega r cos(latitude)"),
    "launch_azimuth": (
        "deg",
        "launch heading flown, relative to the ground (the case file's, or the target "
        "inclination's corrected on the flight)",
    ),
}


#: Options of the flight: the aerodynamic grids and the model choices (structure, not
#: physical numbers); TrajectoryGroup declares the same and passes them on.
#: The options both kernels' wrappers take (``simulate`` and ``simulate3d``).
KERNEL_OPTIONS = (
    "mach",
    "alpha_deg",
    "atmosphere",
    "gravity",
    "aerodynamics",
    "kick_steering",
    "fairing_jettison",
    "steps",
)
FLIGHT_OPTIONS = (*KERNEL_OPTIONS, "earth", "site", "j2", "corridor", "guidance")

#: Outputs of the range corridor (option ``corridor``): the quantities of constraints R1
#: and R2 (:mod:`slv_mdao.data.constraints`), from the impact points of the dropped bodies.
_OUTPUTS_CORRIDOR: dict[str, tuple[str | None, str]] = {
    "impact_azimuth_deviation": (
        "deg",
        "largest bearing of an impact from the pad, measured from the allowed band's centre",
    ),
    "impact_keepout_clearance": (
        "m",
        "smallest signed distance of an impact from a keep-out zone (negative inside)",
    ),
}


def declare_flight_options(options) -> None:
    """Declare :data:`FLIGHT_OPTIONS` on an options dictionary (component or group).

    Parameters
    ----------
    options : OptionsDictionary
        ``self.options`` of the component or group.
    """
    options.declare("mach", default=DEFAULT_MACH, desc="Mach grid of the aero tables (-)")
    options.declare(
        "alpha_deg", default=DEFAULT_ALPHA_DEG, desc="angle-of-attack grid of the tables (deg)"
    )
    options.declare(
        "atmosphere", default="us1976", values=sorted(MODEL_CODES), desc="atmosphere model"
    )
    options.declare(
        "gravity", default="inverse_square", values=sorted(GRAVITY_CODES), desc="gravity model"
    )
    options.declare("aerodynamics", default=True, types=bool, desc="aerodynamic forces on/off")
    options.declare(
        "kick_steering",
        default="level",
        values=sorted(KICK_CODES),
        desc="attitude law of the stage-3 burn",
    )
    options.declare(
        "fairing_jettison",
        default="stage2_separation",
        values=sorted(FAIRING_CODES),
        desc="event of the fairing jettison",
    )
    options.declare("steps", default=DEFAULT_STEPS, desc="RK4 steps per phase (7 integers)")
    options.declare(
        "earth", default="nonrotating-2d", values=EARTH_MODELS, desc="Earth model of the flight"
    )
    options.declare(
        "site",
        default=None,
        allow_none=True,
        types=dict,
        desc="launch site of the 3-D flight: latitude, longitude (deg), altitude (m), "
        "launch_azimuth (deg from north, relative to the ground), azimuth_source ('case "
        "file': flown as given; 'inclination': aimed at inclination (deg) with the "
        "circular orbit_speed (m/s) and direction, corrected on the flight)",
    )
    options.declare("j2", default=False, types=bool, desc="J2 gravity term (3-D flight)")
    options.declare(
        "corridor",
        default=None,
        allow_none=True,
        types=dict,
        desc="range corridor of the impacts (the case's [range]: azimuth_band, keepout, "
        "clearance); adds the body geometry inputs and the outputs of constraints R1, R2",
    )
    options.declare(
        "guidance",
        default=None,
        allow_none=True,
        types=dict,
        desc="ascent guidance (2-D and 3-D flights): None or mode 'open_loop' (the paper's "
        "programme), or mode 'closed_loop' with target_altitude (m) and the [guidance] "
        "settings (slv_mdao.trajectory.guidance)",
    )


def flight_input_shapes(n_mach: int, n_alpha: int) -> dict[str, tuple[int, ...]]:
    """Each input of the flight and its shape for one design (scalars ``()``, the tables)."""
    shapes: dict[str, tuple[int, ...]] = {k: () for k in SCALAR_INPUTS}
    shapes.update({"CD": (3, 2, n_mach, n_alpha), "CL": (3, n_mach, n_alpha)})
    shapes["reference_area"] = (3,)
    return shapes


def add_flight_inputs(comp: om.ExplicitComponent, n: int, n_mach: int, n_alpha: int) -> None:
    """Declare the flight's inputs on ``comp`` for ``n`` designs (the kernels' scalars, tables).

    Shared by :class:`TrajectoryComp` and the shifted flights of a reliability-based design
    (:class:`~slv_mdao.trajectory.shifted_flights_comp.ShiftedFlightsComp`), which read the
    same promoted inputs.
    """
    scalar = design_shape(n)
    for name, (default, units, desc) in SCALAR_INPUTS.items():
        comp.add_input(name, val=default, shape=scalar, units=units, desc=desc)
    comp.add_input(
        "CD",
        val=np.zeros(design_shape(n, (3, 2, n_mach, n_alpha))),
        units=None,
        desc="drag coefficient [configuration, power off/on, Mach, alpha]",
    )
    comp.add_input(
        "CL",
        val=np.zeros(design_shape(n, (3, n_mach, n_alpha))),
        units=None,
        desc="lift coefficient [configuration, Mach, alpha]",
    )
    comp.add_input(
        "reference_area",
        val=np.full(design_shape(n, 3), np.pi * 1.39**2 / 4.0),
        units="m**2",
        desc="aerodynamic reference area per configuration",
    )


def site_arguments(options: Mapping[str, Any], record: bool) -> dict[str, Any]:
    """The 3-D kernels' site arguments of flight ``options`` (latitude, ..., J2, guidance)."""
    site = options["site"]
    return {
        "latitude": site["latitude"],
        "longitude": site["longitude"],
        "site_altitude": site.get("altitude", 0.0),
        "j2": options["j2"],
        "record": record,
        "guidance": options["guidance"],
    }


def simulate_population(
    values: Mapping[str, np.ndarray], n: int, options: Mapping[str, Any], record: bool = False
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Fly ``n`` designs (per-design arrays ``values``) as the flight ``options`` say.

    One batch kernel call: the 2-D flight (:func:`~slv_mdao.trajectory.kernel.simulate_batch`)
    or, with ``earth='rotating-3d'``, the 3-D one from the site, at its launch azimuth or
    aimed at the target inclination
    (:func:`~slv_mdao.trajectory.kernel3d.simulate3d_to_inclination_batch`). Returns the
    outputs by name (``(n,)`` each) and the raw time series.
    """
    common = {key: options[key] for key in KERNEL_OPTIONS}
    if options["earth"] == "rotating-3d":
        site = options["site"]
        where = site_arguments(options, record)
        if site.get("azimuth_source") == "inclination":
            return simulate3d_to_inclination_batch(
                values,
                n,
                inclination=site["inclination"],
                orbit_speed=site["orbit_speed"],
                direction=site["direction"],
                **where,
                **common,
            )
        res, ts = simulate3d_batch(values, n, azimuth=site["launch_azimuth"], **where, **common)
        res["launch_azimuth"] = np.full(n, float(site["launch_azimuth"]))
        return res, ts
    return simulate_batch(values, n, record=record, guidance=options["guidance"], **common)


class TrajectoryComp(om.ExplicitComponent):
    """Ascent trajectory of the three-stage solid launcher (paper Eqs. 17-26).

    2-D point mass over a spherical non-rotating Earth, seven phases (vertical rise,
    sin^2 pitch-over, stage-1 gravity turn, coast 1, stage-2 burn, coast 2, kick), fixed-step
    RK4 with a fixed number of steps per phase. Thrust ``T = T_vac - p_a A_e``, mass flow
    ``m_p / t_b``; inert masses dropped at each burnout; fairing at the event chosen by
    ``fairing_jettison``; aerodynamic forces from ``CD``/``CL`` tables in (Mach, alpha)
    per configuration (0 full stack, 1 after stage-1 separation, 2 after fairing jettison)
    and power state. Lift-off mass = sum of stage gross masses + upper mass + fairing.

    Partials: none declared. The kernel is compiled with numba (no complex step), and
    finite differences with respect to every entry of the ``CD``/``CL`` tables would cost
    one flight per entry (~5,500, about 1.5 s per gradient). In the launcher model
    this component sits in
    :class:`~slv_mdao.trajectory.trajectory_group.TrajectoryGroup`, which differentiates
    it together with the aerodynamic tables by semi-total finite differences over the
    group's scalar inputs (``docs/derivatives.md``). Used alone, put it in a group with
    ``approx_totals``.

    Options
    -------
    mach, alpha_deg : grids of the aerodynamic tables (Mach -, angle of attack deg).
    atmosphere : 'us1976' | 'exponential' | 'vacuum'.
    gravity : 'inverse_square' | 'constant' | 'none'.
    aerodynamics : aerodynamic forces on/off.
    kick_steering : 'level' (alpha such that gamma_dot = 0) | 'zero_alpha'.
    fairing_jettison : 'stage1_separation' | 'stage2_separation' | 'stage3_ignition'.
    steps : RK4 steps for each of the 7 phases.
    earth : 'nonrotating-2d' (the paper's model) | 'rotating-3d' (3-DOF over the rotating
        Earth, :mod:`~slv_mdao.trajectory.kernel3d`; ``final_velocity`` and
        ``final_flight_path_angle`` are then inertial, and the outputs of
        ``_OUTPUTS_3D`` are added).
    site : dict, the launch site of the 3-D flight.
    j2 : J2 gravity term of the 3-D flight.
    guidance : dict or None, the ascent guidance
        (:func:`~slv_mdao.trajectory.guidance.guidance_vector`): None or 'open_loop' the
        paper's programme; 'closed_loop' the guided upper stages (in 3-D from the
        inertial state, :mod:`~slv_mdao.trajectory.kernel3d`).
    n_designs : number of independent designs flown at once (:mod:`slv_mdao.population`).

    Population (``n_designs = N > 1``): every scalar input and output has shape ``(N,)``,
    ``CD`` ``(N, 3, 2, n_mach, n_alpha)``, ``CL`` ``(N, 3, n_mach, n_alpha)``,
    ``reference_area`` ``(N, 3)``. One ``compute`` flies the N designs in one call of the
    batch kernel (:func:`~slv_mdao.trajectory.kernel.simulate_kernel_batch`,
    :func:`~slv_mdao.trajectory.kernel3d.simulate_kernel3d_batch`: a ``numba.prange`` loop
    over the designs on every core, each design flown by the single-design kernel), so row
    ``i`` of every output is bit for bit the output of the one-design component at design
    ``i``. Aiming at a target inclination re-flies, together, the designs whose aim moves.
    The dropped bodies of the corridor fall together in one batch
    (:func:`~slv_mdao.trajectory.impact.impact_points_batch`); their corridor measures are
    taken design by design (a Python loop over the rows). A design that cannot fly is no
    exception at any N: the kernel flags it in its ``status`` row and writes its finite
    penalty outputs (the kernel's docstring), and the other rows are flown as usual.
    ``n_designs = 1`` is the single-design component: the same shapes, the same code path
    and numbers as ever.
    """

    def initialize(self) -> None:
        """Declare the structural / model-choice options."""
        #: flights computed by this component so far, finite-difference runs included (a
        #: diagnostic counter: OpenMDAO's iter_count does not count fd runs)
        self.flights = 0
        declare_flight_options(self.options)
        declare_n_designs(self.options)

    def setup(self) -> None:
        """Declare inputs and outputs (no partials: see the class docstring)."""
        nm = len(self.options["mach"])
        na = len(self.options["alpha_deg"])
        if nm < 2 or na < 2:
            raise ValueError("the Mach and alpha grids need at least 2 points each")
        if len(self.options["steps"]) != 7:
            raise ValueError("steps must hold 7 integers (one per phase)")
        n = self.options["n_designs"]
        scalar = design_shape(n)
        add_flight_inputs(self, n, nm, na)
        if self.options["earth"] == "rotating-3d" and not self.options["site"]:
            raise ValueError("earth='rotating-3d' needs a site")
        if self.options["corridor"] and self.options["earth"] != "rotating-3d":
            raise ValueError("a corridor needs earth='rotating-3d'")
        if self.options["corridor"]:
            for name, (default, units, desc) in GEOMETRY_INPUTS.items():
                self.add_input(name, val=default, shape=scalar, units=units, desc=desc)
        self._output_names = tuple(self._output_table())
        for name, (units, desc) in self._output_table().items():
            self.add_output(name, val=0.0, shape=scalar, units=units, desc=desc)
        # nothing declared, so nothing for check_partials to check
        exclude_from_check_partials(self)

    def _output_table(self) -> dict[str, tuple[str | None, str]]:
        table = dict(_OUTPUTS)
        if is_guided(self.options["guidance"]):
            table.update(_OUTPUTS_GUIDED)
        if self.options["earth"] == "rotating-3d":
            table.update(_OUTPUTS_3D)
        corridor = self.options["corridor"]
        if corridor:
            if corridor.get("azimuth_band") is not None:
                table["impact_azimuth_deviation"] = _OUTPUTS_CORRIDOR["impact_azimuth_deviation"]
            if corridor.get("keepout"):
                table["impact_keepout_clearance"] = _OUTPUTS_CORRIDOR["impact_keepout_clearance"]
        return table

    def _simulate(self, inputs: Any, record: bool):
        opt = self.options
        names = _INPUT_NAMES
        if isinstance(inputs, Mapping):  # a user's dict: the scalars it lacks take defaults
            values = {k: inputs[k] for k in names if k in inputs}
        else:  # a vector
            values = {k: inputs[k] for k in names}
        common = {key: opt[key] for key in KERNEL_OPTIONS}
        if opt["earth"] == "rotating-3d":
            site = opt["site"]
            where = self._site_arguments(record)
            if site.get("azimuth_source") == "inclination":
                return simulate3d_to_inclination(
                    values,
                    inclination=site["inclination"],
                    orbit_speed=site["orbit_speed"],
                    direction=site["direction"],
                    **where,
                    **common,
                )
            res, ts = simulate3d(values, azimuth=site["launch_azimuth"], **where, **common)
            res["launch_azimuth"] = site["launch_azimuth"]
            return res, ts
        return simulate(values, record=record, guidance=opt["guidance"], **common)

    def _site_arguments(self, record: bool) -> dict[str, Any]:
        """The 3-D kernels' site arguments (:func:`site_arguments`)."""
        return site_arguments(self.options, record)

    def _simulate_batch(self, values: Mapping[str, np.ndarray], record: bool):
        """Fly the N designs of ``values`` (per-design arrays) with one batch kernel call."""
        return simulate_population(values, self.options["n_designs"], self.options, record)

    def _per_design_values(self, inputs: Any) -> dict[str, np.ndarray]:
        """Every input of an N-design vector (or mapping) as ``(N,) + per-design shape``."""
        n = self.options["n_designs"]
        shapes = self._per_design_shapes()
        return {
            k: np.reshape(inputs[k], (n, *shapes[k]))
            for k in shapes
            if not isinstance(inputs, Mapping) or k in inputs
        }

    def _per_design_shapes(self) -> dict[str, tuple[int, ...]]:
        shapes = flight_input_shapes(len(self.options["mach"]), len(self.options["alpha_deg"]))
        if self.options["corridor"]:
            shapes.update({k: () for k in GEOMETRY_INPUTS})
        return shapes

    def _one_design(self, inputs: Any, design: int | None) -> Any:
        """The inputs of one design: ``inputs`` itself at N=1, row ``design`` at N>1."""
        if self.options["n_designs"] == 1:
            return inputs
        if design is None:
            raise ValueError(
                f"{self.msginfo}: n_designs={self.options['n_designs']}: name the design (design=i)"
            )
        return {k: v[design] for k, v in self._per_design_values(inputs).items()}

    def compute(self, inputs, outputs) -> None:
        """Fly the trajectory (every design's at N>1) and write the summary outputs."""
        if self.options["n_designs"] > 1:
            self._compute_batch(inputs, outputs)
            return
        self.flights += 1
        corridor = self.options["corridor"]
        if corridor:  # the flight with its time series, then its dropped bodies
            res, ts = self._simulate(inputs, record=True)
            values = {k: inputs[k] for k in (*SCALAR_INPUTS, *GEOMETRY_INPUTS)}
            res.update(corridor_measures(self._impact_points(ts, values), corridor))
        else:
            res, _ = self._simulate(inputs, record=False)
        for name in self._output_names:
            outputs[name] = res[name]

    def _compute_batch(self, inputs, outputs) -> None:
        """:meth:`compute` of N designs: one batch flight, the corridor design by design."""
        n = self.options["n_designs"]
        self.flights += n
        values = self._per_design_values(inputs)
        corridor = self.options["corridor"]
        res, ts = self._simulate_batch(values, record=bool(corridor))
        if corridor:  # each design's dropped bodies from its row of the time series
            rows = [{k: values[k][i] for k in (*SCALAR_INPUTS, *GEOMETRY_INPUTS)} for i in range(n)]
            series = [series_of(ts[i], row, TIMESERIES_NAMES_3D) for i, row in enumerate(rows)]
            opt = self.options
            impacts = impact_points_batch(
                series,
                rows,
                earth=opt["earth"],
                site=opt["site"],
                atmosphere=opt["atmosphere"],
                gravity=opt["gravity"],
                aerodynamics=opt["aerodynamics"],
                fairing_jettison=opt["fairing_jettison"],
                j2=opt["j2"],
            )
            measures: dict[str, np.ndarray] = {}
            for i, design_impacts in enumerate(impacts):
                for k, v in corridor_measures(design_impacts, corridor).items():
                    measures.setdefault(k, np.empty(n))[i] = v
            res.update(measures)
        for name in self._output_names:
            outputs[name] = res[name]

    def timeseries(self, inputs: Any, design: int | None = None) -> dict[str, np.ndarray]:
        """Time series of one flight with this component's options.

        Parameters
        ----------
        inputs
            Mapping of input name to value (SI, degrees), e.g. a dict or the component's
            own inputs vector; missing scalars take the defaults (Table 6 point). At
            ``n_designs > 1`` the values of every design (the component's shapes).
        design
            At ``n_designs > 1``, the design (row) to fly; unused at 1.

        Returns
        -------
        dict
            Arrays keyed by ``TIMESERIES_NAMES`` (angles in degrees).
        """
        inputs = self._one_design(inputs, design)
        _, ts = self._simulate(inputs, record=True)
        assert ts is not None
        return ts

    def impacts(
        self,
        inputs: Any,
        geometry: Mapping[str, Any] | None = None,
        design: int | None = None,
    ) -> dict[str, dict[str, Any]]:
        """Impact points of the bodies this flight drops (:mod:`~slv_mdao.trajectory.impact`).

        Parameters
        ----------
        inputs
            As :meth:`timeseries`.
        geometry
            The body geometry (:data:`~slv_mdao.trajectory.impact.GEOMETRY_INPUTS`, m) of
            this design; missing names take their defaults.
        design
            As :meth:`timeseries`.

        Returns
        -------
        dict
            Body -> impact (:func:`~slv_mdao.trajectory.impact.impact_points`).
        """
        inputs = self._one_design(inputs, design)
        _, ts = self._simulate(inputs, record=True)
        assert ts is not None
        if isinstance(inputs, Mapping):
            values = {**inputs, **(geometry or {})}
        else:
            values = {k: inputs[k] for k in SCALAR_INPUTS} | dict(geometry or {})
        return self._impact_points(ts, values)

    def _impact_points(self, ts, values) -> dict[str, dict[str, Any]]:
        opt = self.options
        return impact_points(
            ts,
            values,
            earth=opt["earth"],
            site=opt["site"],
            atmosphere=opt["atmosphere"],
            gravity=opt["gravity"],
            aerodynamics=opt["aerodynamics"],
            fairing_jettison=opt["fairing_jettison"],
            j2=opt["j2"],
        )
