"""The fast build-up reproduces the numpy build-up (the reference) bit for bit."""

import warnings

import numpy as np
import openmdao.api as om
import pytest

from slv_mdao.aerodynamics.aero_tables_comp import AeroTablesComp
from slv_mdao.aerodynamics.body_buildup import launcher_aero_tables
from slv_mdao.aerodynamics.buildup_kernel import (
    PARAMETERS,
    aero_tables,
    aero_tables_batch,
    grid_terms,
)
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


def _parameter_rows(rng, n):
    """``n`` random geometries' parameter rows (every third with tied diameters), (n, 18)."""
    rows = [_parameters(_random_geometry(rng, equal_lower_stages=k % 3 == 0)) for k in range(n)]
    return np.array(rows).reshape(n, len(PARAMETERS))


@pytest.mark.parametrize("n", [1, 2, 7, 100])
@pytest.mark.parametrize(
    "mach, alpha_deg",
    [(DEFAULT_MACH, DEFAULT_ALPHA_DEG), (np.array([0.0, 0.95, 1.0, 1.05, 7.5]), np.array([-3.0]))],
    ids=["default-grids", "custom-grids"],
)
def test_batch_rows_are_the_one_design_kernel_bit_for_bit(n, mach, alpha_deg):
    """Each row of ``aero_tables_batch`` is ``aero_tables`` of that row, every entry equal.

    Equal, not close: the population model must give each design the tables the
    single-design model gives it (the search's path depends on the last bit).
    """
    rng = np.random.default_rng(20261224 + n)
    grid = grid_terms(mach, alpha_deg)
    P = _parameter_rows(rng, n)
    batch = aero_tables_batch(P, grid)
    n_m, n_a = len(mach), len(alpha_deg)
    shapes = [(n, 3, 2, n_m, n_a), (n, 3, n_m, n_a), (n, 3)]
    for got, shape in zip(batch, shapes, strict=True):
        assert got.shape == shape
    for i in range(n):
        for got, ref in zip(batch, aero_tables(P[i], grid), strict=True):
            assert np.array_equal(got[i], ref)


@pytest.mark.parametrize("k", range(len(PARAMETERS)), ids=list(PARAMETERS))
def test_batch_row_with_a_nan_parameter_stays_in_its_row(k):
    """A NaN parameter gives NaN tables in its row only (the one-design kernel's NaNs), and
    a row of NaNs all-NaN tables; no exception, no floating-point warning."""
    rng = np.random.default_rng(1224)
    grid = grid_terms(DEFAULT_MACH, DEFAULT_ALPHA_DEG)
    P = _parameter_rows(rng, 7)
    clean = aero_tables_batch(P, grid)
    P[2] = np.nan
    P[4, k] = np.nan
    with warnings.catch_warnings(), np.errstate(all="raise"):
        warnings.simplefilter("error")
        batch = aero_tables_batch(P, grid)
    assert np.isnan(batch[0][4]).any()  # every parameter enters some drag
    for got, ref in zip(batch, aero_tables(P[4], grid), strict=True):
        assert np.array_equal(got[4], ref, equal_nan=True)
    for got, before in zip(batch, clean, strict=True):
        assert np.isnan(got[2]).all()
        others = [0, 1, 3, 5, 6]
        assert np.all(np.isfinite(got[others]))
        assert np.array_equal(got[others], before[others])


@pytest.mark.parametrize("value", [0.0, -1.0, np.inf, 1e-300, 1e300])
def test_batch_at_extreme_parameters_is_the_one_design_kernel(value):
    """Each parameter at an extreme value: the row that ``aero_tables`` builds (``inf`` and
    NaN included, a zero roughness among them) is built alike; the batch raises only where
    ``aero_tables`` raises (a zero diameter or angle)."""
    grid = grid_terms(DEFAULT_MACH, DEFAULT_ALPHA_DEG)
    base = _parameter_rows(np.random.default_rng(5), 1)[0]
    built = []
    for k in range(len(PARAMETERS)):
        p = base.copy()
        p[k] = value
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            try:
                single = aero_tables(p, grid)
            except ZeroDivisionError:
                with pytest.raises(ZeroDivisionError):
                    aero_tables_batch(p[None], grid)
                continue
        built.append((p, single))
    assert len(built) >= len(PARAMETERS) - 3
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        batch = aero_tables_batch(np.array([p for p, _ in built]), grid)
    for i, (_, single) in enumerate(built):
        for got, ref in zip(batch, single, strict=True):
            assert np.array_equal(got[i], ref, equal_nan=True)


def test_batch_of_no_design_and_wrong_inputs():
    grid = grid_terms(DEFAULT_MACH, DEFAULT_ALPHA_DEG)
    cd, cl, s_ref = aero_tables_batch(np.empty((0, len(PARAMETERS))), grid)
    assert cd.shape == (0, 3, 2, len(DEFAULT_MACH), len(DEFAULT_ALPHA_DEG))
    assert cl.shape == (0, 3, len(DEFAULT_MACH), len(DEFAULT_ALPHA_DEG))
    assert s_ref.shape == (0, 3)
    P = _parameter_rows(np.random.default_rng(3), 2)
    with pytest.raises(TypeError, match="real"):
        aero_tables_batch(P.astype(complex), grid)
    with pytest.raises(ValueError, match="18"):
        aero_tables_batch(P[:, :-1], grid)
