"""The model's results as JSON-ready dicts: one evaluation, its orbit, limits and time series.

``results_of(prob, case)`` is what ``slv-mdao evaluate --json`` prints and what
``result.json`` stores under ``best``; ``evaluate(case)`` builds the problem, runs it once
and returns both.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import openmdao.api as om

from slv_mdao.case import Case
from slv_mdao.data.constraints import BY_LIMIT
from slv_mdao.feasibility import is_feasible, max_violation
from slv_mdao.model.problem import build_problem, objective_output
from slv_mdao.names import MOTOR_SLOTS, motor_index_name
from slv_mdao.trajectory.impact import GEOMETRY_INPUTS


def json_safe(obj: Any) -> Any:
    """A copy of a results structure with non-finite floats as ``None`` (valid JSON)."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def _f(prob: om.Problem, name: str, units: str | None = None) -> float:
    val = float(np.asarray(prob.get_val(name, units=units)).ravel()[0])
    return val if math.isfinite(val) else float("nan")


def design_of(prob: om.Problem, case: Case) -> dict[str, Any]:
    """Current design: motor catalog ids and the continuous variables (case units)."""
    design: dict[str, Any] = {}
    for slot in MOTOR_SLOTS:
        idx = int(prob.get_val(motor_index_name(slot)))
        design[slot] = case.candidates[slot][idx].id
    for name, var in case.variables.items():
        design[name] = _f(prob, name, var.units)
    return design


def orbit_of(prob: om.Problem) -> dict[str, float]:
    """The two-body orbit at injection (``OrbitComp``), JSON keys with units.

    After a 3-D flight also its plane (``OrbitPlaneComp``): ``inclination_deg`` and
    ``raan_deg`` (from the Greenwich meridian at lift-off). With J2 (``MeanOrbitComp``) the
    elements are the mean ones, ``elements`` says so, and the osculating two-body elements
    follow as ``osculating_semi_major_axis_m``, ``osculating_eccentricity``,
    ``osculating_perigee_altitude_m`` and ``osculating_apogee_altitude_m``.
    """
    plane = {}
    if hasattr(prob.model, "orbit_plane"):
        plane = {
            "inclination_deg": _f(prob, "inclination", "deg"),
            "raan_deg": _f(prob, "raan", "deg"),
        }
    if getattr(prob.model.orbit, "MEAN_ELEMENTS", False):
        # J2: the elements above are mean (short-period terms removed); the osculating
        # two-body elements of the final state beside them, labelled
        plane["elements"] = "mean (J2 short-period terms removed)"
        plane["osculating_semi_major_axis_m"] = _f(prob, "osculating_semi_major_axis", "m")
        plane["osculating_eccentricity"] = _f(prob, "osculating_eccentricity")
        plane["osculating_perigee_altitude_m"] = _f(prob, "osculating_perigee_altitude", "m")
        plane["osculating_apogee_altitude_m"] = (
            _f(prob, "osculating_apogee_altitude", "m")
            if np.isfinite(prob.get_val("osculating_apogee_altitude")).all()
            else float("inf")
        )
    return {
        "semi_major_axis_m": _f(prob, "semi_major_axis", "m"),
        "eccentricity": _f(prob, "eccentricity"),
        "perigee_altitude_m": _f(prob, "perigee_altitude", "m"),
        "apogee_altitude_m": _f(prob, "apogee_altitude", "m")
        if np.isfinite(prob.get_val("apogee_altitude")).all()
        else float("inf"),
        **plane,
    }


def _trajectory_3d(prob: om.Problem, case: Case) -> dict[str, Any]:
    """The 3-D flight's extra results: site, azimuth, relative speed, final position."""
    if case.model["earth"] != "rotating-3d":
        return {}
    f = lambda n, u=None: _f(prob, n, u)  # noqa: E731
    return {
        "earth": case.model["earth"],
        "site": dict(case.site),
        "final_relative_velocity_m_s": f("final_relative_velocity", "m/s"),
        "final_relative_flight_path_angle_deg": f("final_relative_flight_path_angle", "deg"),
        "final_latitude_deg": f("final_latitude", "deg"),
        "final_longitude_deg": f("final_longitude", "deg"),
        "liftoff_inertial_velocity_m_s": f("liftoff_inertial_velocity", "m/s"),
        "launch_azimuth_deg": f("launch_azimuth", "deg"),
    }


def _kick_reserves(prob: om.Problem, case: Case) -> dict[str, float]:
    """The guided kick's energy reserves at its ignition (a closed-loop case), m/s."""
    if case.guidance_options() is None:
        return {}
    return {
        "kick_short_reserve_m_s": _f(prob, "kick_short_reserve", "m/s"),
        "kick_excess_reserve_m_s": _f(prob, "kick_excess_reserve", "m/s"),
    }


def limits_of(case: Case) -> dict[str, dict[str, Any]]:
    """The limits in force: ``[constraints]`` key -> value, units, source, constraint id."""
    out = {}
    for key, val in case.constraints.items():
        spec = BY_LIMIT[key]
        out[key] = {
            "value": val,
            "units": spec.limit_units,
            "source": case.limit_sources[key],
            "constraint": spec.id,
        }
    return out


def results_of(prob: om.Problem, case: Case) -> dict[str, Any]:
    """The evaluation's results as a JSON-ready dict (``docs/case-files.md``, outputs).

    The objective is the one the model minimizes (``prob.model.objective_name``), whatever
    the case file says; ``feasible`` follows the one feasibility rule.
    """
    f = lambda n, u=None: _f(prob, n, u)  # noqa: E731
    obj_name = getattr(prob.model, "objective_name", None) or case.objective
    obj_out = objective_output(case, obj_name)
    res: dict[str, Any] = {
        "case": case.source,
        "targets": case.targets,
        "objective": {"name": obj_name, "output": obj_out, "value": f(obj_out)},
        "gross_mass_kg": f("gross_mass", "kg"),
        "length_m": f("vehicle_length", "m"),
        "total_cost_MUSD": f("total_cost", "MUSD"),
        "development_time_month": f("development_time", "month"),
        "design": design_of(prob, case),
        "stage3": {
            "total_mass_kg": f("stage3_mass", "kg"),
            "grain_mass_kg": f("grain_mass", "kg"),
            "structural_mass_kg": f("structural_mass", "kg"),
            "mass_fraction": f("stage3_mass_fraction"),
            "thrust_vac_N": f("thrust_vac", "N"),
            "isp_vac_m_s": f("isp_vac", "m/s"),
            "burn_time_s": f("burn_time", "s"),
            "mass_flow_kg_s": f("mass_flow", "kg/s"),
            "expansion_ratio": f("expansion_ratio"),
            "throat_diameter_m": f("throat_diameter", "m"),
            "exit_diameter_m": f("exit_diameter", "m"),
            "grain_fineness": f("grain_fineness"),
            "case_wall_thickness_mm": f("case_wall_thickness", "mm"),
            "structure_breakdown_kg": {
                k: f(k, "kg")
                for k in (
                    "cylinder_mass",
                    "dome_mass",
                    "skirt_mass",
                    "insulation_mass",
                    "nozzle_mass",
                    "igniter_mass",
                )
            },
        },
        "trajectory": {
            "final_altitude_m": f("final_altitude", "m"),
            "final_velocity_m_s": f("final_velocity", "m/s"),
            "final_flight_path_angle_deg": f("final_flight_path_angle", "deg"),
            "range_km": f("final_range", "km"),
            "max_dynamic_pressure_Pa": f("max_dynamic_pressure", "Pa"),
            "max_axial_load_factor": f("max_axial_load_factor"),
            "max_normal_load_factor": f("max_normal_load_factor"),
            "pitchover_end_mach": f("pitchover_end_mach"),
            "transonic_alpha_max_deg": f("transonic_alpha_max", "deg"),
            "liftoff_thrust_to_weight": f("liftoff_thrust_to_weight"),
            "stage3_thrust_to_weight": f("stage3_thrust_to_weight"),
            "final_mass_kg": f("final_mass", "kg"),
            "status": int(f("status")),
            **_trajectory_3d(prob, case),
            **_kick_reserves(prob, case),
        },
        "orbit": orbit_of(prob),
        "limits": limits_of(case),
        "constraints": {name: f(name) for name in case.constraint_names},
        "impacts": impacts_of(prob),
    }
    if case.trim:  # the trim stage (a case with [trim]): its mass and budget
        res["trim"] = {
            "module_mass_kg": f("trim_module_mass", "kg"),
            "propellant_mass_kg": f("trim_propellant_mass", "kg"),
            "delta_v_m_s": f("trim_delta_v", "m/s"),
        }
    res["max_violation"] = max_violation(res["constraints"])
    res["feasible"] = is_feasible(res["constraints"])
    return res


def evaluate(case: Case, objective: str | None = None) -> tuple[om.Problem, dict[str, Any]]:
    """Run the model once at the case's initial design; return the problem and its results."""
    if objective is not None:
        case = case.with_settings(objective=objective)
    prob = build_problem(case)
    prob.run_model()
    return prob, results_of(prob, case)


def trajectory_inputs(prob: om.Problem) -> dict[str, np.ndarray]:
    """Current input values of the trajectory component (for re-flying it with a time series)."""
    comp = prob.model.trajectory.flight
    meta = comp.get_io_metadata(iotypes="input", return_rel_names=True)
    return {name: np.asarray(prob.get_val(f"{comp.pathname}.{name}")) for name in meta}


def impacts_of(prob: om.Problem) -> dict[str, dict[str, Any]]:
    """Impact points of the dropped bodies at the problem's current point (run the model first).

    The flight is flown again with its time series, and each body from its separation
    state to the ground (:mod:`slv_mdao.trajectory.impact`): latitude and longitude (None
    for the 2-D flight, which has no position on the globe), downrange from the pad (km),
    time from lift-off (s), and the body's mass, area and ballistic coefficient.
    """
    geometry = {name: prob.get_val(name, units=d[1]) for name, d in GEOMETRY_INPUTS.items()}
    return prob.model.trajectory.flight.impacts(trajectory_inputs(prob), geometry)


def timeseries_of(prob: om.Problem) -> dict[str, np.ndarray]:
    """Time series of the flight at the problem's current point (run the model first)."""
    return prob.model.trajectory.flight.timeseries(trajectory_inputs(prob))
