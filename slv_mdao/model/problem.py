"""Build the OpenMDAO problem of a case.

The MDF model, its design variables, objective and constraints, and the parameter values
of the case.
"""

from __future__ import annotations

from typing import Any

import openmdao.api as om
from openmdao.utils.mpi import MPI

from slv_mdao.adapter import is_automatic_ivc_output
from slv_mdao.case import CONTINUOUS_VARIABLES, Case
from slv_mdao.data.constraints import BY_LIMIT
from slv_mdao.data.materials import material_inputs, propellant_inputs
from slv_mdao.data.trim import TRIM_MASS_INPUTS
from slv_mdao.errors import InputError
from slv_mdao.feasibility import FEASIBILITY_TOL
from slv_mdao.model.mdf import LaunchVehicleMDF
from slv_mdao.names import (
    BUILTIN_OBJECTIVE_OUTPUTS,
    MOTOR_SLOTS,
    PLUGIN_OBJECTIVE_OUTPUT,
    motor_index_name,
)
from slv_mdao.trajectory.shifted_flights_comp import shifted_values

#: Reference values that scale the objectives to order one for the optimizer.
OBJECTIVE_REF = {
    "gross_mass": 2.0e4,
    "total_cost": 300.0,
    "development_time": 36.0,
    "objective": 1.0,
}


def objective_output(case: Case, objective: str | None = None) -> str:
    """Promoted output name minimized for ``objective`` (default: the case's)."""
    name = objective or case.objective
    return BUILTIN_OBJECTIVE_OUTPUTS.get(name, PLUGIN_OBJECTIVE_OUTPUT)


def case_input_values(case: Case) -> dict[str, float]:
    """Values of the model's parameters from the case.

    The mission, the limits, the materials and propellant, then ``[parameters]`` (which
    override the rest).
    """
    m = case.model
    values: dict[str, float] = {
        "payload_mass": case.mission["payload_mass"],
        "instrument_module_mass": case.mission["instrument_module_mass"],
        "deployment_module_mass": case.mission["deployment_module_mass"],
        "fairing_mass": case.mission["fairing_mass"],
        **material_inputs(m["case_material"], m["insulation_material"], m["nozzle_material"]),
        **propellant_inputs(m["propellant"]),
    }
    for key, val in case.constraints.items():
        values[BY_LIMIT[key].limit_name] = val
    if case.reliability_modes():  # the shifted flights of a reliability-based design
        values["shifted_dispersions"] = shifted_values(case.reliability["points"], case.dispersions)
        values["target_altitude"] = case.mission["orbit_altitude"]
    for name, key in TRIM_MASS_INPUTS.items() if case.trim else ():
        values[name] = case.trim[key]
    if case.trim and case.reliability_modes():  # the shifted flights are trimmed
        values["trim_aim"] = case.trim["aim"]
        values["trim_perigee_floor"] = case.trim["perigee_floor"]
        values["accuracy_insertion_apse"] = case.accuracy["insertion_apse"]
        values["accuracy_other_apse"] = case.accuracy["other_apse"]
    values.update(case.parameters)
    return values


def build_problem(
    case: Case,
    objective: str | None = None,
    driver: om.Driver | None = None,
    reports: bool | str | None = False,
    fixed_motors: bool = False,
    constraint_upper: float = FEASIBILITY_TOL,
    maximize: tuple[str, float, float] | None = None,
    extra_objectives: tuple[str, ...] = (),
    n_designs: int = 1,
    **problem_kwargs: Any,
) -> om.Problem:
    """A set-up ``om.Problem`` of the case, with the initial design and parameters set.

    Design variables: the two motor indices (integers) and the 13 continuous variables with
    the case's bounds, scaled to [0, 1]; objective scaled to order one; the 14 constraints
    of the case's target mode (``case.constraint_names``) as ``g <= FEASIBILITY_TOL``, the one
    feasibility rule (:mod:`slv_mdao.feasibility`).

    Parameters
    ----------
    case : Case
        The validated case.
    objective : str or None
        Overrides ``case.objective``.
    driver : om.Driver or None
        Driver to attach before setup (``optimize`` passes a configured pymooDriver).
    reports : bool, str or None
        OpenMDAO reports (off by default).
    fixed_motors : bool
        If True the motor indices are not design variables: the motors stay those of
        ``case.initial_motors`` (per-pair optimization, ``slv-mdao enumerate``).
    constraint_upper : float
        Upper bound given to every constraint: ``FEASIBILITY_TOL`` (the GA, whose
        ``CV`` is then zero exactly when the one rule calls a design feasible), or 0.0 for a
        gradient optimizer, which then stops within its own tolerance of 0 and is judged by
        the one rule afterwards.
    maximize : (name, lower, upper) or None
        A parameter of the model (a free input, e.g. ``payload_mass``) that becomes a
        design variable within ``[lower, upper]`` and the objective, maximized, instead of
        the case's objective (``slv-mdao capability``: the payload of a fixed vehicle).
    extra_objectives : tuple of str
        Built-in objectives minimized beside ``objective`` (a multi-objective run,
        :mod:`slv_mdao.optimization.pareto`), each scaled like it.
    n_designs : int
        Number of designs the model evaluates in one ``run_model``
        (:class:`~slv_mdao.model.mdf.LaunchVehicleMDF`): each design variable, objective and
        constraint is then an ``(N,)`` vector with the case's bounds, reference values and
        parameters for every design. 1 (the default) is the single-design problem. A driver
        given here gets ``batch_factory``: ``n`` -> the same problem (formulation,
        parameters) with a population model of ``n`` designs, on this process alone, which
        the GA uses to evaluate a generation in one ``run_model``.
    **problem_kwargs
        Passed to ``om.Problem``. Under MPI ``comm`` defaults to ``MPI.COMM_SELF``: the
        problem is this rank's alone (pass the world communicator for a population split
        over the ranks, as ``optimize`` does).

    Raises
    ------
    InputError
        If a ``[parameters]`` name of the case is not a free input of the model.
    """
    if "comm" not in problem_kwargs and MPI is not None:
        # under mpiexec a problem belongs to the rank that builds it (a report, an evaluate,
        # a certificate's pair); on the world communicator its setup would wait for ranks
        # that never build it. The GA's problem asks for the world explicitly.
        problem_kwargs["comm"] = MPI.COMM_SELF
    prob = om.Problem(
        model=LaunchVehicleMDF(case=case, objective=objective, n_designs=n_designs),
        reports=reports,
        **problem_kwargs,
    )
    if driver is not None:
        prob.driver = driver
        if hasattr(driver, "batch_factory"):
            own = {k: v for k, v in problem_kwargs.items() if k != "comm"}
            if MPI is not None:
                own["comm"] = MPI.COMM_SELF

            def batch_factory(n: int) -> om.Problem:
                return build_problem(
                    case,
                    objective=objective,
                    fixed_motors=fixed_motors,
                    constraint_upper=constraint_upper,
                    maximize=maximize,
                    extra_objectives=extra_objectives,
                    n_designs=n,
                    **own,
                )

            driver.batch_factory = batch_factory
    for slot in MOTOR_SLOTS:
        if not fixed_motors:
            prob.model.add_design_var(
                motor_index_name(slot), lower=0, upper=len(case.candidates[slot]) - 1
            )
    for name, var in case.variables.items():
        span = var.upper - var.lower
        # no ``units=``: the design output is declared in var.units already, and a desvar
        # with units makes the driver convert every value at every evaluation (a no-op
        # conversion that costs ~10 microseconds a variable)
        prob.model.add_design_var(
            name,
            lower=var.lower,
            upper=var.upper,
            ref0=var.lower,
            ref=var.upper if span > 0 else var.lower + 1,
        )
    if maximize is None:
        out = objective_output(case, objective)
        prob.model.add_objective(out, ref=OBJECTIVE_REF.get(out, 1.0))
        for extra in extra_objectives:
            other = BUILTIN_OBJECTIVE_OUTPUTS[extra]
            prob.model.add_objective(other, ref=OBJECTIVE_REF.get(other, 1.0))
    else:  # scaled to [0, 1]; a negative reference makes the minimizer maximize it
        name, lo, hi = maximize
        prob.model.add_design_var(name, lower=lo, upper=hi, ref0=0.0, ref=hi)
        prob.model.add_objective(name, ref=-hi)
    # pymooDriver lists the inequality constraints in the order they are added: the order
    # of case.constraint_names (table order), which the search's niche logic relies on
    for name in case.constraint_names:
        prob.model.add_constraint(name, upper=constraint_upper)
    prob.setup()

    free = _free_inputs(prob)
    for key in case.parameters:
        if key not in free:
            reason = (
                "is computed by the model or is a design variable, not a parameter"
                if key in _all_promoted(prob) or key in CONTINUOUS_VARIABLES
                else "unknown parameter (not an input of the model)"
            )
            if key in case.cli_parameters:
                raise InputError(
                    "command line",
                    f"--set {key}",
                    case.parameters[key],
                    reason + "; expected a design variable, stage1_motor, "
                    "stage2_motor or a free input of the model",
                )
            raise InputError(case.source, f"parameters.{key}", case.parameters[key], reason)
    for key, val in case_input_values(case).items():
        prob.set_val(key, val)
    return prob


def _all_promoted(prob: om.Problem) -> set[str]:
    meta = prob.model.get_io_metadata(iotypes=("input", "output"), return_rel_names=False)
    return {m["prom_name"] for m in meta.values()}


def _free_inputs(prob: om.Problem) -> set[str]:
    """Promoted inputs fed by no output (OpenMDAO's automatic IVC): the model's parameters."""
    meta = prob.model.get_io_metadata(iotypes="input", return_rel_names=False)
    return {
        m["prom_name"]
        for m in meta.values()
        if is_automatic_ivc_output(prob.model.get_source(m["prom_name"]))
    }


def free_inputs(prob: om.Problem) -> dict[str, tuple[Any, str | None, str]]:
    """The model's parameters: promoted name -> (value, units, description)."""
    meta = prob.model.get_io_metadata(
        iotypes="input", metadata_keys=["units", "desc"], return_rel_names=False
    )
    free = _free_inputs(prob)
    out = {}
    for m in meta.values():
        prom = m["prom_name"]
        if prom in free and prom not in out:
            out[prom] = (prob.get_val(prom), m["units"], m["desc"])
    return out
