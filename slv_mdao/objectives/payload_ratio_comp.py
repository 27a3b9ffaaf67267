"""Example plug-in objective: gross lift-off mass per kilogram of payload.

Registered under this package's own entry-point group ``slv_mdao.objectives`` as
``gross_mass_per_payload``, to show how a third-party package adds an objective: a case
names it (``[objective] name = "gross_mass_per_payload"``) and the model adds the component
as ``user_objective``, promoting its inputs by the model's quantity names.
"""

from __future__ import annotations

from slv_mdao.adapter import LeanExplicitComponent


class GrossMassPerPayloadComp(LeanExplicitComponent):
    """objective = m_LV / m_PAY (kg of launcher per kg of payload). Partials analytic."""

    def setup(self) -> None:
        """Declare the inputs, outputs and partials."""
        self.add_input("gross_mass", val=2.0e4, units="kg", desc="gross lift-off mass")
        self.add_input("payload_mass", val=100.0, units="kg", desc="payload mass")
        self.add_output(
            "objective", val=200.0, units=None, desc="gross lift-off mass per payload mass"
        )
        self.declare_partials("objective", ["gross_mass", "payload_mass"])
        # check against central differences with steps relative to the inputs (~1e4 kg)
        self.set_check_partial_options(
            wrt="*", method="fd", form="central", step=1e-6, step_calc="rel_avg"
        )

    def compute(self, inputs, outputs):
        """Compute the outputs from the inputs."""
        outputs["objective"] = inputs["gross_mass"] / inputs["payload_mass"]

    def compute_partials(self, inputs, partials):
        """Analytic partials of the outputs with respect to the inputs."""
        m, p = inputs["gross_mass"], inputs["payload_mass"]
        partials["objective", "gross_mass"] = 1.0 / p
        partials["objective", "payload_mass"] = -m / p**2
