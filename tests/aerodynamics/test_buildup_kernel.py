"""The fast build-up reproduces the numpy build-up (the reference) bit for bit."""

import numpy as np
import openmdao.api as om
import pytest

from slv_mdao.aerodynamics.aero_tables_comp import AeroTablesComp
from slv_mdao.aerodynamics.body_buildup import launcher_aero_tables
from slv_mdao.aerodynamics.buildup_kernel import PARAMETERS, aero_tables, grid_terms
from slv_mdao.aerodynamics.grids import DEFAULT_ALPHA_DEG, DEFAULT_MACH


def _random_geometry(rng, equal_lower_stages):
    g = {
        "nose_length": rng.uniform(0.8, 4.0),
        "fairing_diameter": rng.uniform(0.6, 2.5),
        "fairing_cylinder_length": rng.uniform(0.3, 3.0),
        "stage3_diameter": rng.uniform(0.6, 2.5),
        "stage3_section_length": rng.uniform(1.0, 4.0),
        "stage2_diameter": rng.uniform(0.6, 2.5),
        "stage2_section_length": rng.uniform(1.0, 7.0),
        "stage1_diameter": rng.uniform(0.6, 2.5),
        "stage1_section_length": rng.uniform(2.0, 12.0),
        "payload_section_length": rng.uniform(0.4, 2.0),
        "transition_half_angle": rng.uniform(0.05, 0.45),
        "nose_bluntness_ratio": rng.uniform(0.0, 0.5),
        "nozzle_exit_area_ratio": rng.uniform(0.1, 0.9, 3),
        "surface_roughness": 10.0 ** rng.uniform(-6.5, -3.5),
        "ascent_altitude_per_mach": rng.uniform(4000.0, 12000.0),
        "density_scale_height": rng.uniform(6000.0, 8500.0),
    }
    if equal_lower_stages:  # a common case: the smooth |dr| at a tie
        g["stage2_diameter"] = g["stage1_diameter"] = g["stage3_diameter"]
    return g


def _parameters(g):
    p = [g[n] for n in PARAMETERS[:12]] + list(g["nozzle_exit_area_ratio"])
    return np.array(p + [g[n] for n in PARAMETERS[15:]])


@pytest.mark.parametrize(
    "mach, alpha_deg",
    [(DEFAULT_MACH, DEFAULT_ALPHA_DEG), (np.array([0.0, 0.95, 1.0, 1.05, 7.5]), np.array([-3.0]))],
    ids=["default-grids", "custom-grids"],
)
def test_kernel_agrees_with_numpy_build_up(mach, alpha_deg):
    """Random geometries (ties of diameters included): every table entry, bit for bit.

    Equal, not close: an ulp moved in the tables moves the gradient polish of a search and
    with it the run's result.
    """
    rng = np.random.default_rng(20261215)
    grid = grid_terms(mach, alpha_deg)
    for k in range(60):
        g = _random_geometry(rng, equal_lower_stages=k % 3 == 0)
        reference = launcher_aero_tables(mach, alpha_deg, **g)
        fast = aero_tables(_parameters(g), grid)
        for ref, got in zip(reference, fast, strict=True):
            assert got.shape == ref.shape
            np.testing.assert_array_equal(got, ref)


def test_component_uses_the_kernel_and_matches_the_reference():
    """The component's tables (fast path) equal the numpy build-up of its inputs."""
    rng = np.random.default_rng(7)
    g = _random_geometry(rng, equal_lower_stages=False)
    prob = om.Problem(reports=False)
    prob.model.add_subsystem("aero", AeroTablesComp(), promotes=["*"])
    prob.setup()
    for name, value in g.items():
        if name == "transition_half_angle":
            prob.set_val(name, value, units="rad")
        else:
            prob.set_val(name, value)
    prob.run_model()
    assert prob.model.aero._index is not None  # the compiled path ran
    g["transition_half_angle"] = prob.get_val("transition_half_angle", units="deg")[0] * (
        np.pi / 180.0
    )
    cd, cl, s_ref = launcher_aero_tables(DEFAULT_MACH, DEFAULT_ALPHA_DEG, **g)
    np.testing.assert_array_equal(prob.get_val("CD"), cd)
    np.testing.assert_array_equal(prob.get_val("CL"), cl)
    np.testing.assert_array_equal(prob.get_val("reference_area"), s_ref)
