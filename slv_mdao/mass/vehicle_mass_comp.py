"""Vehicle mass budget (paper Eqs. 12-14 plus the fairing)."""

from __future__ import annotations

from slv_mdao.function_comp import CheckedComponent, quiet_in_population

#: Inputs: name -> (default, description). All in kg.
INPUTS = {
    "stage1_motor_mass": (16779.0, "first-stage motor mass m_01 (catalog)"),
    "stage2_motor_mass": (5607.0, "second-stage motor mass m_02 (catalog)"),
    "stage3_grain_mass": (762.1, "third-stage grain mass m_gn"),
    "stage3_structural_mass": (131.2, "third-stage structural mass m_st"),
    "payload_mass": (100.0, "payload mass m_PAY"),
    "instrument_module_mass": (50.0, "instrument module mass m_IM"),
    "deployment_module_mass": (50.0, "payload deployment module mass m_PDM"),
    "fairing_mass": (50.0, "payload fairing mass, jettisoned in flight"),
    "trim_module_mass": (0.0, "trim stage with its propellant m_trim (0: no trim stage)"),
}


class VehicleMassComp(CheckedComponent):
    """Gross lift-off mass and the masses that the trajectory carries.

    Equations::

        m_03    = m_st + m_gn                         (Eq. 13)
        m_inert = m_IM + m_PDM + m_PAY + m_trim       (Eq. 14, the mass carried to orbit)
        m_LV    = m_01 + m_02 + m_03 + m_inert + m_fairing   (Eq. 12 plus the fairing)

    ``m_trim`` is the trim stage of a case with ``[trim]``
    (:class:`~slv_mdao.mass.trim_stage_comp.TrimStageComp`), zero otherwise: the paper's
    vehicle has none.

    The fairing term is what reproduces the paper's 23,530 kg (``docs/paper-notes.md``
    section 1.2). Interstage structures are taken as part of the catalog motors' inert masses.
    Partials analytic.
    """

    def setup(self) -> None:
        """Declare the inputs, outputs and partials."""
        for name, (val, desc) in INPUTS.items():
            self.add_input(name, val=val, units="kg", desc=desc)
        self.add_output("stage3_mass", val=893.6, units="kg", desc="third-stage mass m_03")
        self.add_output(
            "upper_mass",
            val=200.0,
            units="kg",
            desc="payload + instrument + deployment modules (+ trim stage), carried by stage 3",
        )
        self.add_output("gross_mass", val=23530.0, units="kg", desc="gross lift-off mass m_LV")
        self.add_output(
            "stage3_mass_fraction",
            val=0.85,
            units=None,
            desc="third-stage propellant mass fraction m_gn / m_03",
        )
        self.declare_design_partials(
            "stage3_mass", ["stage3_grain_mass", "stage3_structural_mass"], val=1.0
        )
        self.declare_design_partials(
            "upper_mass",
            [
                "payload_mass",
                "instrument_module_mass",
                "deployment_module_mass",
                "trim_module_mass",
            ],
            val=1.0,
        )
        self.declare_design_partials("gross_mass", list(INPUTS), val=1.0)
        self.declare_design_partials(
            "stage3_mass_fraction", ["stage3_grain_mass", "stage3_structural_mass"]
        )

    @quiet_in_population
    def compute(self, inputs, outputs):
        """Compute the outputs from the inputs."""
        m3 = inputs["stage3_grain_mass"] + inputs["stage3_structural_mass"]
        upper = (
            inputs["payload_mass"]
            + inputs["instrument_module_mass"]
            + inputs["deployment_module_mass"]
            + inputs["trim_module_mass"]
        )
        outputs["stage3_mass"] = m3
        outputs["upper_mass"] = upper
        outputs["gross_mass"] = (
            inputs["stage1_motor_mass"]
            + inputs["stage2_motor_mass"]
            + m3
            + upper
            + inputs["fairing_mass"]
        )
        outputs["stage3_mass_fraction"] = inputs["stage3_grain_mass"] / m3

    @quiet_in_population
    def compute_partials(self, inputs, partials):
        """Analytic partials of the outputs with respect to the inputs."""
        mg = inputs["stage3_grain_mass"]
        ms = inputs["stage3_structural_mass"]
        m3 = mg + ms
        partials["stage3_mass_fraction", "stage3_grain_mass"] = ms / m3**2
        partials["stage3_mass_fraction", "stage3_structural_mass"] = -mg / m3**2
