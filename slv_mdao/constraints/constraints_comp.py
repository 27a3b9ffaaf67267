"""The paper's 14 design constraints (Table 4) as normalized margins, g <= 0 when satisfied."""

from __future__ import annotations

import openmdao.api as om

#: Constraint outputs: name -> (paper id, description, kind). All dimensionless, g <= 0 feasible.
CONSTRAINTS = {
    "c01_final_velocity": ("C1", "(V_min - V_f) / V_min"),
    "c02_final_altitude": ("C2", "(h_min - h_f) / h_min"),
    "c03_axial_load": ("C3", "n_x,max / n_x,lim - 1"),
    "c04_normal_load": ("C4", "n_y,max / n_y,lim - 1"),
    "c05_dynamic_pressure": ("C5", "q_max / q_lim - 1"),
    "c06_pitchover_mach": ("C6", "M(t_m) / M_lim - 1  (alpha = 0 from Mach 0.8 on)"),
    "c07_flight_path_angle": ("C7", "(gamma_f / gamma_tol)**2 - 1"),
    "c08_diameter": ("C8", "(D_2 - D_1) / D_1"),
    "c09_motor_mass": ("C9", "(m_SRM2 - m_SRM1) / m_SRM1"),
    "c10_vehicle_length": ("C10", "L_LV / L_max - 1"),
    "c11_grain_fineness": ("C11", "lambda_gn3 / lambda_max - 1"),
    "c12_stage3_thrust_to_weight": ("C12", "1 - nu_3 / nu_min"),
    "c13_exit_diameter": ("C13", "d_e3 / (r D_m3) - 1"),
    "c14_burn_time": ("C14", "t_b3 / t_b,max - 1"),
}

#: Quantities the constraints read: name -> (default, units, description).
QUANTITIES = {
    "final_velocity": (7600.0, "m/s", "velocity at orbit insertion"),
    "final_altitude": (600e3, "m", "altitude at orbit insertion"),
    "max_axial_load_factor": (8.0, None, "largest axial load factor in flight"),
    "max_normal_load_factor": (0.5, None, "largest |normal load factor| in flight"),
    "max_dynamic_pressure": (5e4, "Pa", "largest dynamic pressure in flight"),
    "pitchover_end_mach": (0.6, None, "Mach number at the end of the pitch-over"),
    "final_flight_path_angle": (0.0, "deg", "flight-path angle at insertion"),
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
}

#: Limits (inputs, set from the case file): name -> (default, units, description).
LIMITS = {
    "min_final_velocity": (7560.0, "m/s", "C1 limit: final velocity >="),
    "min_final_altitude": (600e3, "m", "C2 limit: final altitude >="),
    "max_axial_load_factor_limit": (14.0, None, "C3 limit: axial load factor <="),
    "max_normal_load_factor_limit": (2.0, None, "C4 limit: normal load factor <="),
    "max_dynamic_pressure_limit": (85e3, "Pa", "C5 limit: dynamic pressure <="),
    "max_pitchover_end_mach": (0.8, None, "C6 limit: Mach at the end of the pitch-over <="),
    "max_flight_path_angle": (0.2, "deg", "C7 limit: |final flight-path angle| <="),
    "max_vehicle_length": (18.0, "m", "C10 limit: vehicle length <="),
    "max_grain_fineness": (2.0, None, "C11 limit: grain fineness <"),
    "min_stage3_thrust_to_weight": (1.8, None, "C12 limit: third-stage thrust/weight >="),
    "max_exit_diameter_ratio": (0.9, None, "C13 limit: exit diameter / D_m3 <="),
    "max_burn_time": (65.0, "s", "C14 limit: third-stage burn time <="),
}

#: Case-file constraint key -> limit input name (where they differ).
CASE_LIMIT_INPUTS = {
    "max_axial_load_factor": "max_axial_load_factor_limit",
    "max_normal_load_factor": "max_normal_load_factor_limit",
    "max_dynamic_pressure": "max_dynamic_pressure_limit",
}


def constraint_margins(q: dict, lim: dict) -> dict:
    """Normalized constraint values g (feasible when g <= 0); complex-step safe."""
    return {
        "c01_final_velocity": (lim["min_final_velocity"] - q["final_velocity"])
        / lim["min_final_velocity"],
        "c02_final_altitude": (lim["min_final_altitude"] - q["final_altitude"])
        / lim["min_final_altitude"],
        "c03_axial_load": q["max_axial_load_factor"] / lim["max_axial_load_factor_limit"] - 1.0,
        "c04_normal_load": q["max_normal_load_factor"] / lim["max_normal_load_factor_limit"] - 1.0,
        "c05_dynamic_pressure": q["max_dynamic_pressure"] / lim["max_dynamic_pressure_limit"]
        - 1.0,
        "c06_pitchover_mach": q["pitchover_end_mach"] / lim["max_pitchover_end_mach"] - 1.0,
        "c07_flight_path_angle": (q["final_flight_path_angle"] / lim["max_flight_path_angle"]) ** 2
        - 1.0,
        "c08_diameter": (q["stage2_diameter"] - q["stage1_diameter"]) / q["stage1_diameter"],
        "c09_motor_mass": (q["stage2_motor_mass"] - q["stage1_motor_mass"])
        / q["stage1_motor_mass"],
        "c10_vehicle_length": q["vehicle_length"] / lim["max_vehicle_length"] - 1.0,
        "c11_grain_fineness": q["grain_fineness"] / lim["max_grain_fineness"] - 1.0,
        "c12_stage3_thrust_to_weight": 1.0 - q["stage3_thrust_to_weight"]
        / lim["min_stage3_thrust_to_weight"],
        "c13_exit_diameter": q["exit_diameter"] / (lim["max_exit_diameter_ratio"]
                                                    * q["motor_diameter"]) - 1.0,
        "c14_burn_time": q["burn_time"] / lim["max_burn_time"] - 1.0,
    }


class ConstraintsComp(om.ExplicitComponent):
    """All 14 constraints of Table 4 as dimensionless margins, ``g <= 0`` when satisfied.

    Each is scaled by its limit so that all are of order one for the optimizer (a margin
    of -0.1 means 10 % of the limit to spare). C7's two-sided ``|gamma_f| <= tol`` is the
    smooth ``(gamma_f / tol)**2 - 1 <= 0``. C6 (alpha = 0 for 0.8 <= M <= 1.3) is enforced as
    "the pitch-over ends before Mach 0.8": the sin^2 program is zero after ``t_m`` and the
    other phases fly at zero angle of attack, so the Mach number at ``t_m`` decides it
    (reading notes). Limits are inputs. Partials by complex step (``method='cs'``).
    """

    def setup(self) -> None:
        for name, (val, units, desc) in {**QUANTITIES, **LIMITS}.items():
            self.add_input(name, val=val, units=units, desc=desc)
        for name, (cid, desc) in CONSTRAINTS.items():
            self.add_output(name, val=0.0, units=None, desc=f"{cid}: {desc}, <= 0 feasible")
        self.declare_partials("*", "*", method="cs")

    def compute(self, inputs, outputs):
        q = {k: inputs[k] for k in QUANTITIES}
        lim = {k: inputs[k] for k in LIMITS}
        for name, val in constraint_margins(q, lim).items():
            outputs[name] = val
