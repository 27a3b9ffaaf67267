"""The MDF model as a whole: units and descriptions, parameters, paper-point regression."""

import dataclasses

import numpy as np
import pytest

from slv_mdao.model.problem import build_problem, free_inputs
from slv_mdao.model.results import evaluate


@pytest.fixture(scope="module")
def paper_eval(paper_case):
    return evaluate(paper_case)


def test_every_variable_has_units_and_desc(paper_eval):
    prob, _ = paper_eval
    meta = prob.model.get_io_metadata(iotypes=("input", "output"), metadata_keys=["units", "desc"])
    missing_desc = [n for n, m in meta.items() if not m["desc"] and "_auto_ivc" not in n]
    assert not missing_desc
    # dimensionless variables are the only ones without units; spot-check the physical ones
    for name in ("gross_mass", "burn_time", "final_velocity", "CD", "max_dynamic_pressure"):
        prom = [m for m in meta.values() if m["prom_name"] == name]
        assert prom, name
        assert (prom[0]["units"] is not None) == (name != "CD"), name


def test_every_variable_has_units_and_desc_over_the_rotating_earth():
    """The 3-D flight's extra outputs (site, headings, orbit plane) carry a desc too."""
    from slv_mdao.case import load_case
    from slv_mdao.testing import CASES_DIR

    prob = build_problem(load_case(CASES_DIR / "alcantara_600km_equatorial.toml"))
    prob.final_setup()
    meta = prob.model.get_io_metadata(iotypes=("input", "output"), metadata_keys=["units", "desc"])
    missing_desc = [n for n, m in meta.items() if not m["desc"] and "_auto_ivc" not in n]
    assert not missing_desc
    units = {m["prom_name"]: m["units"] for m in meta.values()}
    for name in ("inclination", "final_velocity", "final_flight_path_angle"):
        assert units.get(name) is not None, name


def test_parameters_are_free_inputs(paper_eval, paper_case):
    prob, _ = paper_eval
    free = free_inputs(prob)
    for key in paper_case.parameters:
        assert key in free
    for key in ("case_strength", "safety_factor", "nose_fineness", "min_final_velocity"):
        assert key in free
    assert "grain_mass" not in free and "motor_length" not in free


def test_paper_point_regression(paper_eval):
    """Table 7 and the gross mass at the Table 6 design, with the tolerances of
    docs/paper-comparison.md."""
    _, r = paper_eval
    s3 = r["stage3"]
    assert abs(s3["grain_mass_kg"] / 762.1 - 1) < 0.02
    assert abs(s3["thrust_vac_N"] / 33820 - 1) < 0.02
    assert abs(s3["isp_vac_m_s"] / 2702.8 - 1) < 0.02
    assert abs(s3["burn_time_s"] / 60.9 - 1) < 0.02
    assert abs(s3["total_mass_kg"] / 893.6 - 1) < 0.03
    assert abs(s3["structural_mass_kg"] / 131.2 - 1) < 0.10
    assert abs(r["gross_mass_kg"] / 23530 - 1) < 0.005
    assert abs(r["length_m"] / 16.12 - 1) < 0.05


def test_table6_flight_reaches_space(paper_eval):
    """The Table 6 design flies to orbital speed well above the atmosphere."""
    _, r = paper_eval
    tr = r["trajectory"]
    assert tr["status"] == 0
    assert tr["final_altitude_m"] > 300e3
    assert tr["final_velocity_m_s"] > 7000.0
    assert 0.0 < tr["max_dynamic_pressure_Pa"] < 2e5


def test_objective_choice(paper_case):
    for name, out in (("cost", "total_cost"), ("development_time", "development_time")):
        prob = build_problem(paper_case, objective=name)
        prob.run_model()
        objs = prob.driver.get_objective_values(driver_scaling=False)
        assert list(objs) == [out]
        assert objs[out][0] == pytest.approx(prob.get_val(out)[0])


def test_user_objective_by_import_path(paper_case):

    trusted = dataclasses.replace(paper_case, allow_import=True)  # a module: --allow-import
    prob = build_problem(trusted, objective="slv_mdao.testing:FlakyGrossMass")
    prob.run_model()
    assert prob.get_val("objective")[0] == pytest.approx(prob.get_val("gross_mass")[0])


def test_total_derivatives_of_the_model_by_fd(paper_case):
    """Totals of the objective and constraints w.r.t. the continuous variables exist (fd)."""
    prob = build_problem(paper_case, fixed_motors=True)
    prob.model.approx_totals(method="fd", step=1e-6, form="central")
    prob.run_model()
    tot = prob.compute_totals(
        of=["gross_mass", "c01_final_velocity"], wrt=["motor_diameter", "coast2_time"]
    )
    assert tot["gross_mass", "motor_diameter"][0, 0] > 0  # bigger third stage, heavier
    assert np.isfinite(tot["c01_final_velocity", "coast2_time"][0, 0])


def test_paper_vehicle_aero_tables(paper_eval):
    """Aero tables of the paper's own vehicle as the MDF model builds it: finite, one smooth
    transonic drag peak at M 1.0-1.3, lift of the sign of alpha."""
    prob, _ = paper_eval
    mach = prob.model.trajectory.aero.options["mach"]
    alpha = prob.model.trajectory.aero.options["alpha_deg"]
    cd, cl = prob.get_val("CD"), prob.get_val("CL")
    assert np.all(np.isfinite(cd)) and np.all(np.isfinite(cl)) and np.all(cd > 0)
    i0 = int(np.argmin(abs(alpha)))
    for config in (0, 1):  # the stacks that fly through the transonic range
        for power in (0, 1):
            c = cd[config, power, :, i0]
            assert 1.0 <= mach[np.argmax(c)] <= 1.3
            # no step: the steepest rise (M 0.95 -> 1.0, 0.05 apart) is under a quarter of
            # the peak, and between M 0.5 and 4 the curve rises to one maximum and decays
            assert np.max(np.abs(np.diff(c))) < 0.25 * c.max()
            band = np.diff(c[(mach >= 0.5) & (mach <= 4.0)])
            assert np.sum(np.diff(np.sign(band)) != 0) == 1
    assert np.all(cl[:, :, alpha < 0] < 0)


def test_propellant_sets_the_thermochemistry(paper_case):
    from dataclasses import replace

    base = build_problem(paper_case)
    other = build_problem(
        replace(paper_case, model={**paper_case.model, "propellant": "htpb_ap_nonmetal"})
    )
    assert base.get_val("gas_constant")[0] == 296.0
    assert other.get_val("chamber_temperature")[0] == 2900.0
    base.run_model()
    other.run_model()
    # a cooler gas expands less: lower characteristic velocity and Isp
    assert other.get_val("isp_vac")[0] < base.get_val("isp_vac")[0]
