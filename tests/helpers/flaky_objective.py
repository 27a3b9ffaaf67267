"""A user objective plug-in for the tests: gross mass, but some designs raise AnalysisError."""

import openmdao.api as om


class FlakyGrossMass(om.ExplicitComponent):
    """objective = gross_mass; raises ``om.AnalysisError`` when motor_length > 1.0 m."""

    def setup(self):
        self.add_input("gross_mass", 2e4, units="kg", desc="gross lift-off mass")
        self.add_input("motor_length", 0.9, units="m", desc="third-stage case length")
        self.add_output("objective", 1.0, units="kg", desc="objective (gross mass)")
        self.declare_partials("objective", "gross_mass", val=1.0)

    def compute(self, inputs, outputs):
        if inputs["motor_length"][0] > 1.0:
            raise om.AnalysisError("injected failure: motor_length > 1.0 m")
        outputs["objective"] = inputs["gross_mass"]
