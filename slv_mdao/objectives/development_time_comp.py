"""Time to the first launch: the longest of motor procurement and third-stage development."""

from __future__ import annotations

import numpy as np
import openmdao.api as om


def smooth_max3(a, b, c, sharpness):
    """Log-sum-exp maximum of three numbers (complex-step safe), within ln(3)/sharpness."""
    m = np.real(np.maximum(np.maximum(np.real(a), np.real(b)), np.real(c)))
    return m + np.log(np.exp(sharpness * (a - m)) + np.exp(sharpness * (b - m))
                      + np.exp(sharpness * (c - m))) / sharpness


class DevelopmentTimeComp(om.ExplicitComponent):
    """Development time to the first launch (months).

    Equations::

        T_3   = T_0 + k (m_03 / 1000 kg)**b * (p_c / 7 MPa)**c    third-stage development
        T_dev = smax(L_1, L_2, T_3) + T_int                       parallel paths + integration

    The bought motors' lead times L_1, L_2 come from the catalog; the third stage is
    developed in parallel. The schedule estimating relationship is illustrative (a
    qualification programme of about 2-4 years for a sub-tonne motor, growing with size and
    chamber pressure); its coefficients are inputs to be calibrated against a programme's
    own history. ``smax`` is a log-sum-exp maximum so the output stays smooth.
    Partials by complex step.
    """

    def setup(self) -> None:
        self.add_input("stage1_lead_time", val=24.0, units="month", desc="stage-1 motor lead time")
        self.add_input("stage2_lead_time", val=24.0, units="month", desc="stage-2 motor lead time")
        self.add_input("stage3_mass", val=893.6, units="kg", desc="third-stage motor mass m_03")
        self.add_input("chamber_pressure", val=77.42e5, units="Pa",
                       desc="third-stage chamber pressure")
        self.add_input("dev_time_base", val=18.0, units="month",
                       desc="third-stage development time floor T_0")
        self.add_input("dev_time_coeff", val=14.0, units="month",
                       desc="third-stage development time per tonne**b, k")
        self.add_input("dev_time_mass_exponent", val=0.5, units=None, desc="mass exponent b")
        self.add_input("dev_time_pressure_exponent", val=0.5, units=None,
                       desc="chamber-pressure exponent c")
        self.add_input("integration_time", val=6.0, units="month",
                       desc="vehicle integration and launch campaign T_int")
        self.add_input("max_sharpness", val=2.0, units="1/month",
                       desc="sharpness of the smooth maximum")
        self.add_output("stage3_development_time", val=30.0, units="month",
                        desc="third-stage development time T_3")
        self.add_output("development_time", val=36.0, units="month",
                        desc="time to the first launch")
        self.declare_partials("*", "*", method="cs")

    def compute(self, inputs, outputs):
        t3 = inputs["dev_time_base"] + inputs["dev_time_coeff"] * (
            (inputs["stage3_mass"] / 1000.0) ** inputs["dev_time_mass_exponent"]
            * (inputs["chamber_pressure"] / 7.0e6) ** inputs["dev_time_pressure_exponent"])
        outputs["stage3_development_time"] = t3
        outputs["development_time"] = smooth_max3(
            inputs["stage1_lead_time"], inputs["stage2_lead_time"], t3,
            inputs["max_sharpness"]) + inputs["integration_time"]
