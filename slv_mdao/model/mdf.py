"""``LaunchVehicleMDF``: the multidisciplinary-feasible model of the launcher, in one pass.

Data flow (no feedback, so no solver is needed; see ``docs/architecture.md``)::

    design (IVC) -> stage1/stage2 (catalog) -> stage3 (motor sizing) -> structure -> mass
                 -> geometry -> trajectory [aero (CD/CL tables) -> flight
                 [-> shifted (the flights at a reliability design's shifted points)]] -> orbit
                 (two-body elements at injection; mean elements with J2) [-> orbit_plane
                 (inclination, RAAN; 3-D flight)] -> constraints, objective

Naming rule: a promoted input name is a physical quantity with one meaning in the whole
model (``burn_time`` is the third stage's, ``stage1_diameter`` the first stage's), so that
every discipline reading it sees the same value. Inputs fed by nothing are *parameters*:
their values come from the case file (``[mission]``, ``[constraints]``, ``[parameters]``,
the case material) and each can be promoted to a design variable.

Derivatives (``docs/derivatives.md``): every component has analytic partials except the
aerodynamic tables and the flight, which ``trajectory`` (a
:class:`~slv_mdao.trajectory.trajectory_group.TrajectoryGroup`) differentiates together by
semi-total finite differences over its scalar inputs; ``prob.compute_totals()`` needs no
``approx_totals``.
"""

from __future__ import annotations

import numpy as np
import openmdao.api as om

from slv_mdao.case import Case
from slv_mdao.constraints.constraints_comp import ConstraintsComp
from slv_mdao.mass.motor_structure_comp import MotorStructureComp
from slv_mdao.mass.trim_stage_comp import TrimStageComp
from slv_mdao.mass.vehicle_length_comp import VehicleLengthComp
from slv_mdao.mass.vehicle_mass_comp import VehicleMassComp
from slv_mdao.names import MOTOR_SLOTS, motor_index_name
from slv_mdao.objectives import (
    BUILTIN_OBJECTIVE_OUTPUTS,
    check_objective_outputs,
    load_objective_class,
    objective_component,
)
from slv_mdao.objectives.cost_comp import CostComp
from slv_mdao.objectives.development_time_comp import DevelopmentTimeComp
from slv_mdao.population import declare_n_designs, design_shape
from slv_mdao.propulsion.catalog_motor_comp import CatalogMotorComp
from slv_mdao.propulsion.solid_motor_comp import SolidMotorComp
from slv_mdao.trajectory.orbit_comp import MeanOrbitComp, OrbitComp, OrbitPlaneComp
from slv_mdao.trajectory.trajectory_group import TrajectoryGroup

#: Catalog motor output -> promoted input names fed by it (per stage prefix).
_CATALOG_LINKS = {
    "motor_mass": ("{s}_motor_mass", "{s}_gross_mass"),
    "grain_mass": ("{s}_propellant_mass",),
    "thrust": ("{s}_thrust",),
    "burn_time": ("{s}_burn_time",),
    "diameter": ("{s}_diameter",),
    "length": ("{s}_length",),
    "unit_cost": ("{s}_unit_cost",),
    "lead_time": ("{s}_lead_time",),
}


class LaunchVehicleMDF(om.Group):
    """Three-stage solid launcher: design variables to objective and constraints.

    Options
    -------
    case : Case
        The validated case (candidate motors and model choices are structure).
    objective : str or None
        Objective name overriding ``case.objective``.
    n_designs : int
        Number of independent designs evaluated in one ``run_model`` (a population,
        :mod:`slv_mdao.population`): every subsystem gets it, each design variable becomes
        an ``(N,)`` vector and each motor index an int array of shape ``(N,)``; row ``i`` of
        every output is design ``i``'s. 1 (the default) is the single-design model. A
        user objective must declare the option to take part (else a ``ValueError``).
    """

    def initialize(self) -> None:
        """Declare the options."""
        self.options.declare("case", types=Case, desc="validated design problem")
        self.options.declare(
            "objective", default=None, allow_none=True, desc="objective name overriding the case's"
        )
        declare_n_designs(self.options)

    def setup(self) -> None:
        """Declare the inputs, outputs and partials."""
        case: Case = self.options["case"]
        model = case.model
        n = self.options["n_designs"]

        design = self.add_subsystem("design", om.IndepVarComp(), promotes=["*"])
        for name, var in case.variables.items():
            design.add_output(
                name,
                val=var.initial if n == 1 else np.full(design_shape(n), float(var.initial)),
                units=var.units,
                desc=var.desc,
            )
        for slot in MOTOR_SLOTS:
            index = case.motor_index(slot, case.initial_motors[slot])
            design.add_discrete_output(
                motor_index_name(slot),
                val=index if n == 1 else np.full(n, index, dtype=int),
                desc=f"0-based index into the ordered {slot} candidates"
                + ("" if n == 1 else " (one per design)"),
            )

        for s, slot in zip(("stage1", "stage2"), MOTOR_SLOTS, strict=True):
            self.add_subsystem(s, CatalogMotorComp(candidates=case.candidates[slot], n_designs=n))
            self.connect(motor_index_name(slot), f"{s}.motor_index")

        self.add_subsystem("stage3", SolidMotorComp(n_designs=n), promotes=["*"])
        self.add_subsystem("structure", MotorStructureComp(n_designs=n), promotes=["*"])
        if case.trim:  # its mass rides on the third stage
            self.add_subsystem("trim", TrimStageComp(n_designs=n), promotes=["*"])
        self.add_subsystem("mass", VehicleMassComp(n_designs=n), promotes=["*"])
        self.add_subsystem("geometry", VehicleLengthComp(n_designs=n), promotes=["*"])
        self.add_subsystem(
            "trajectory",
            TrajectoryGroup(
                n_designs=n,
                atmosphere=model["atmosphere"],
                gravity=model["gravity"],
                aerodynamics=model["aerodynamics"],
                kick_steering=model["kick_steering"],
                fairing_jettison=model["fairing_jettison"],
                earth=model["earth"],
                site=dict(case.site) or None,
                j2=model["j2"],
                corridor=dict(case.range) or None,
                guidance=case.guidance_options(),
                shifted_modes=case.reliability_modes(),
                trim=bool(case.trim),
            ),
            promotes=["*"],
        )
        # over an oblate Earth the orbit box is judged on the mean elements
        orbit = MeanOrbitComp if model["j2"] else OrbitComp
        self.add_subsystem("orbit", orbit(n_designs=n), promotes=["*"])
        if model["earth"] == "rotating-3d":
            self.add_subsystem(
                "orbit_plane",
                OrbitPlaneComp(
                    target_inclination=float(case.mission.get("inclination", 0.0)), n_designs=n
                ),
                promotes=["*"],
            )
        self.add_subsystem(
            "constraints",
            ConstraintsComp(names=case.constraint_names, n_designs=n),
            promotes=["*"],
        )
        self.add_subsystem("cost", CostComp(n_designs=n), promotes=["*"])
        self.add_subsystem("schedule", DevelopmentTimeComp(n_designs=n), promotes=["*"])
        objective = self.options["objective"] or case.objective
        #: the objective this model minimizes (results read it from here)
        self.objective_name = objective
        if objective not in BUILTIN_OBJECTIVE_OUTPUTS:
            # imported only if the case allows it (the case parser refused it otherwise)
            cls = load_objective_class(objective, case.allow_import, case.source)
            self.add_subsystem("user_objective", objective_component(cls, n), promotes=["*"])

        for s in ("stage1", "stage2"):
            for out, targets in _CATALOG_LINKS.items():
                for tgt in targets:
                    self.connect(f"{s}.{out}", tgt.format(s=s))
        self.connect("grain_mass", ["stage3_grain_mass", "stage3_propellant_mass"])
        self.connect("structural_mass", "stage3_structural_mass")
        self.connect("stage3_mass", "stage3_gross_mass")
        self.connect("thrust_vac", "stage3_thrust")
        self.connect("burn_time", "stage3_burn_time")
        self.connect("exit_area", "stage3_exit_area")
        self.connect("outer_diameter", "stage3_outer_diameter")

    def configure(self) -> None:
        """Check that a user objective component has the ``objective`` output."""
        if self.objective_name not in BUILTIN_OBJECTIVE_OUTPUTS:
            check_objective_outputs(
                self.user_objective, self.objective_name, self.options["case"].source
            )
