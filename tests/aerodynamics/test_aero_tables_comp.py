"""Tests of AeroTablesComp: interface contract, partials and physical sense of the tables."""

import numpy as np
import openmdao.api as om
import pytest

from slv_mdao.aerodynamics.aero_tables_comp import AeroTablesComp
from slv_mdao.aerodynamics.grids import DEFAULT_ALPHA_DEG, DEFAULT_MACH

#: A vehicle with a larger fairing (boattail), a flare to stage 2 and equal stages 1-2.
STEPPED = {
    "nose_length": 2.2,
    "fairing_diameter": 1.5,
    "fairing_cylinder_length": 1.4,
    "stage3_diameter": 1.1,
    "stage3_section_length": 2.4,
    "stage2_diameter": 1.39,
    "stage2_section_length": 3.6,
    "stage1_diameter": 1.39,
    "stage1_section_length": 6.5,
    "payload_section_length": 1.0,
}


def _problem(values=None, **options):
    prob = om.Problem(reports=False)
    prob.model.add_subsystem("aero", AeroTablesComp(**options), promotes=["*"])
    prob.setup(force_alloc_complex=True)
    for name, val in (values or {}).items():
        prob.set_val(name, val)
    prob.run_model()
    return prob


@pytest.fixture(scope="module")
def stepped():
    return _problem(STEPPED)


def test_shapes_and_reference_areas(stepped):
    n_m, n_a = len(DEFAULT_MACH), len(DEFAULT_ALPHA_DEG)
    assert stepped.get_val("CD").shape == (3, 2, n_m, n_a)
    assert stepped.get_val("CL").shape == (3, n_m, n_a)
    s_ref = stepped.get_val("reference_area", units="m**2")
    # largest section: fairing (1.5 m) for configurations 0 and 1, stage 3 (1.1 m) for 2
    # (smooth maximum of the diameters: below the true maximum by < 0.15 mm)
    assert s_ref == pytest.approx(np.pi / 4 * np.array([1.5, 1.5, 1.1]) ** 2, rel=1e-4)
    assert np.all(np.isfinite(stepped.get_val("CD")))
    assert np.all(np.isfinite(stepped.get_val("CL")))


def test_custom_grids():
    mach = np.array([0.5, 1.2, 3.0])
    alpha = np.array([-5.0, 0.0])
    prob = _problem(mach=mach, alpha_deg=alpha)
    assert prob.get_val("CD").shape == (3, 2, 3, 2)
    assert prob.get_val("CL").shape == (3, 3, 2)


#: The scalar inputs of AeroTablesComp.
SCALAR_INPUTS = list(STEPPED) + [
    "transition_half_angle",
    "nose_bluntness_ratio",
    "surface_roughness",
    "ascent_altitude_per_mach",
    "density_scale_height",
]


#: Relative finite-difference steps other than 1e-5 (see test_build_up_is_complex_step_safe).
FD_STEP = {"surface_roughness": 1e-3}


@pytest.mark.parametrize("values", [STEPPED, None], ids=["stepped", "defaults"])
def test_build_up_is_complex_step_safe(values):
    """Complex-step totals of a group around the component agree with central differences.

    The component declares no partials (the launcher model differentiates it together with
    the trajectory, docs/derivatives.md); a group around it with
    ``approx_totals(method='cs')`` differentiates it exactly, which needs every kernel of
    the build-up to be complex-step safe.
    """
    # Central differences carry a round-off error of about eps * |CD| / h. For the inputs of
    # order one a relative step of 1e-5 keeps it near 1e-10; the roughness (6.34e-6 m) at
    # that relative step has h = 6e-11 m, and the round-off (eps * 3 / 6e-11 = 1e-5) would
    # exceed the tolerance on any machine whose floating-point path differs in the last bit.
    # Its step is 1e-3 relative: round-off 1e-7, truncation (h/k)^2 = 1e-6 of the slope.
    # (One problem per step: a group's approximated totals are set up for the first wrt set.)
    steps = {name: FD_STEP.get(name, 1e-5) for name in SCALAR_INPUTS + ["nozzle_exit_area_ratio"]}
    for step in sorted(set(steps.values())):
        prob = om.Problem(reports=False)
        group = prob.model.add_subsystem("tables", om.Group(), promotes=["*"])
        group.add_subsystem("aero", AeroTablesComp(mach=DEFAULT_MACH[::4]), promotes=["*"])
        group.approx_totals(method="cs")
        prob.setup(force_alloc_complex=True)
        for name, val in (values or {}).items():
            prob.set_val(name, val)
        prob.run_model()
        data = prob.check_totals(
            of=["CD", "CL", "reference_area"],
            wrt=[name for name, s in steps.items() if s == step],
            method="fd",
            form="central",
            step=step,
            step_calc="rel_element",
            out_stream=None,
        )
        for key, d in data.items():
            np.testing.assert_allclose(
                d["J_fwd"], d["J_fd"], rtol=2e-5, atol=2e-6, err_msg=str(key)
            )


def test_no_partials_declared():
    """Nothing declared, so check_partials skips the component (nothing to compare)."""
    prob = _problem()
    assert prob.check_partials(out_stream=None) == {}


def test_tables_are_reused_for_unchanged_inputs():
    """A second compute with the same inputs reuses the tables; a changed input rebuilds."""
    prob = _problem(STEPPED)
    comp = prob.model.aero
    cached = comp._last
    prob.run_model()
    assert comp._last is cached
    prob.set_val("nose_length", 2.3)
    prob.run_model()
    assert comp._last is not cached
    fresh = _problem({**STEPPED, "nose_length": 2.3})
    np.testing.assert_array_equal(prob.get_val("CD"), fresh.get_val("CD"))


def test_lift_sign_and_symmetry(stepped):
    """CL = 0 at alpha = 0, negative for negative alpha, growing with |alpha|."""
    cl = stepped.get_val("CL")
    a = DEFAULT_ALPHA_DEG
    i0 = int(np.argmin(np.abs(a)))
    assert cl[:, :, i0] == pytest.approx(0.0, abs=1e-12)
    assert np.all(cl[:, :, a < 0] < 0.0)
    assert np.all(cl[:, :, a > 0] > 0.0)
    assert np.all(np.diff(cl, axis=2) > 0.0)  # monotone in alpha
    # odd-ish: CL(+1) vs -CL(-1) within 5 % (axial-force term makes it exactly odd too)
    ip, im = int(np.argmin(np.abs(a - 1))), int(np.argmin(np.abs(a + 1)))
    assert cl[:, :, ip] == pytest.approx(-cl[:, :, im], rel=0.05)


def test_drag_minimum_at_zero_alpha_and_power_effect(stepped):
    cd = stepped.get_val("CD")
    i0 = int(np.argmin(np.abs(DEFAULT_ALPHA_DEG)))
    assert np.all(cd.argmin(axis=3) == i0)
    assert np.all(cd[:, 1] < cd[:, 0])  # motor firing fills part of the base
    assert np.all(cd > 0.0)


def test_mach_shape_of_zero_lift_drag(stepped):
    """Slender configurations: transonic peak in M 1.0-1.3, smooth, decay above M 1.5."""
    cd0 = stepped.get_val("CD")[:, :, :, int(np.argmin(np.abs(DEFAULT_ALPHA_DEG)))]
    m = DEFAULT_MACH
    for c in range(2):
        for p in range(2):
            curve = cd0[c, p]
            assert 1.0 <= m[np.argmax(curve)] <= 1.3
            assert curve.max() > 1.5 * curve[m <= 0.5].mean()
            step = np.abs(np.diff(curve)) / np.diff(m)
            assert step.max() < 8.0 * curve.max()  # steepest rise spread over > 0.1 Mach
            dec = (m > 1.5) & (m < 5.0)
            assert np.all(np.diff(curve[dec]) < 0.0)


def test_blunt_payload_configuration(stepped):
    """Configuration 2 (hemispherical payload top): smooth rise to the Newtonian plateau."""
    cd0 = stepped.get_val("CD")[2, 0, :, int(np.argmin(np.abs(DEFAULT_ALPHA_DEG)))]
    m = DEFAULT_MACH
    assert np.all(np.diff(cd0[(m > 0.7) & (m < 2.0)]) > 0.0)
    hyper = cd0[m >= 4.0]
    assert np.ptp(hyper) < 0.05 * hyper.mean()  # Mach-independence at hypersonic speeds
    # hemisphere Cp_max/2 = 0.92 plus friction and a little base drag
    assert 0.92 < hyper.mean() < 1.2


def test_configurations_see_only_their_own_sections():
    """Lengthening stage 1 changes configuration 0 only; the payload only configuration 2."""
    base = _problem(STEPPED).get_val("CD")
    longer = _problem({**STEPPED, "stage1_section_length": 9.0}).get_val("CD")
    assert np.all(longer[0] > base[0])  # more wetted area; base drag unchanged
    assert longer[1:] == pytest.approx(base[1:], rel=1e-12)
    bigger = _problem({**STEPPED, "payload_section_length": 2.0}).get_val("CD")
    assert bigger[:2] == pytest.approx(base[:2], rel=1e-12)
    assert np.all(bigger[2] > base[2])


def test_flare_adds_supersonic_drag():
    """A stage-3 section narrower than the fairing (boattail + flare) costs wave drag."""
    uniform = {**STEPPED, "fairing_diameter": 1.39, "stage3_diameter": 1.39}
    cd_u = _problem(uniform).get_val("CD")
    cd_s = _problem({**uniform, "stage3_diameter": 1.0}).get_val("CD")
    sup = DEFAULT_MACH > 1.2
    i0 = int(np.argmin(np.abs(DEFAULT_ALPHA_DEG)))
    assert np.all(cd_s[0, 0, sup, i0] > cd_u[0, 0, sup, i0] + 0.02)


# --- n_designs > 1 -------------------------------------------------------------------------


def _random_geometries(n, seed):
    """``n`` random vehicles around STEPPED (every input moved), the last with a NaN
    diameter (a stage that could not be sized upstream)."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        row = {k: v * (1.0 + 0.05 * rng.standard_normal()) for k, v in STEPPED.items()}
        row["transition_half_angle"] = 15.0 * (1.0 + 0.2 * rng.standard_normal())
        row["nose_bluntness_ratio"] = 0.2 * (1.0 + 0.2 * rng.standard_normal())
        row["nozzle_exit_area_ratio"] = 0.5 * (1.0 + 0.2 * rng.standard_normal(3))
        row["surface_roughness"] = 6.34e-6 * (1.0 + 0.2 * rng.standard_normal())
        rows.append(row)
    rows[-1]["stage2_diameter"] = np.nan
    return rows


def _batch(rows, **options):
    prob = om.Problem(reports=False)
    prob.model.add_subsystem("aero", AeroTablesComp(n_designs=len(rows), **options), promotes=["*"])
    prob.setup(force_alloc_complex=True)
    for name in rows[0]:
        prob.set_val(name, np.stack([np.asarray(r[name], dtype=float) for r in rows]))
    prob.run_model()
    return prob


def test_n_random_geometries_are_the_one_design_tables_bit_for_bit():
    rows = _random_geometries(5, seed=7)
    batch = _batch(rows)
    n_m, n_a = len(DEFAULT_MACH), len(DEFAULT_ALPHA_DEG)
    assert batch.get_val("CD").shape == (5, 3, 2, n_m, n_a)
    assert batch.get_val("CL").shape == (5, 3, n_m, n_a)
    assert batch.get_val("reference_area").shape == (5, 3)
    for i, row in enumerate(rows):
        single = _problem(row)
        for name in ("CD", "CL", "reference_area"):
            np.testing.assert_array_equal(batch.get_val(name)[i], single.get_val(name), name)
    assert np.all(np.isfinite(batch.get_val("CD")[:-1]))  # the NaN row stays in its row
    assert batch.check_partials(out_stream=None) == {}


def test_only_the_changed_rows_are_rebuilt(monkeypatch):
    rows = _random_geometries(4, seed=8)
    batch = _batch(rows)
    comp = batch.model.aero
    built = []
    real = comp._build_rows
    monkeypatch.setattr(comp, "_build_rows", lambda p: built.extend(p.copy()) or real(p))
    batch.run_model()
    # nothing changed: every row reused but the one holding a NaN (NaN != NaN, as at N = 1)
    assert len(built) == 1 and np.isnan(built[0]).any()
    built.clear()
    nose = batch.get_val("nose_length")
    nose[1] = 2.5
    batch.set_val("nose_length", nose)
    batch.run_model()
    assert len(built) == 2 and built[0][0] == 2.5  # design 1 (and the NaN row) only
    fresh = _problem({**rows[1], "nose_length": 2.5})
    for name in ("CD", "CL", "reference_area"):
        np.testing.assert_array_equal(batch.get_val(name)[1], fresh.get_val(name))
        np.testing.assert_array_equal(batch.get_val(name)[2], _problem(rows[2]).get_val(name))


def test_the_changed_rows_are_built_in_one_batch_call(monkeypatch):
    """Real rows: one call of the batch build-up per compute, none of the one-design one."""
    from slv_mdao.aerodynamics import aero_tables_comp

    rows = _random_geometries(6, seed=9)
    batch = _batch(rows)
    names = ("CD", "CL", "reference_area")
    expected = {name: batch.get_val(name).copy() for name in names}
    fresh = [_problem({**rows[i], "nose_length": 2.6}) for i in (1, 3)]
    calls = {"batch": [], "single": 0}
    real = aero_tables_comp.aero_tables_batch

    def counted(p, grid):
        calls["batch"].append(len(p))
        return real(p, grid)

    def single(*args):
        calls["single"] += 1
        raise AssertionError("the one-design kernel ran in a population model")

    monkeypatch.setattr(aero_tables_comp, "aero_tables_batch", counted)
    monkeypatch.setattr(aero_tables_comp, "aero_tables", single)
    comp = batch.model.aero
    comp._rows = None  # as at the first call: every row built
    batch.run_model()
    assert calls["batch"] == [6]
    for name, value in expected.items():
        np.testing.assert_array_equal(batch.get_val(name), value)
    for length in (2.5, 2.6):  # two designs changed (with the NaN row): one call of three rows
        nose = batch.get_val("nose_length")
        nose[[1, 3]] = length
        batch.set_val("nose_length", nose)
        batch.run_model()
    assert calls == {"batch": [6, 3, 3], "single": 0}
    for i, one in zip((1, 3), fresh, strict=True):
        for name in names:
            np.testing.assert_array_equal(batch.get_val(name)[i], one.get_val(name))


def test_complex_step_of_n_designs_is_each_design_s():
    """The tables stay complex-step safe at N > 1 (each row by the numpy build-up)."""
    rows = _random_geometries(3, seed=10)[:2]

    def totals(n, values):
        prob = om.Problem(reports=False)
        group = prob.model.add_subsystem("tables", om.Group(), promotes=["*"])
        mach = DEFAULT_MACH[::8]
        group.add_subsystem("aero", AeroTablesComp(mach=mach, n_designs=n), promotes=["*"])
        group.approx_totals(method="cs")
        prob.setup(force_alloc_complex=True)
        for name, val in values.items():
            prob.set_val(name, val)
        prob.run_model()
        return prob.compute_totals(of=["CD"], wrt=["nose_length", "stage1_section_length"])

    both = totals(2, {k: np.stack([np.asarray(r[k]) for r in rows]) for k in rows[0]})
    size = both["CD", "nose_length"].shape[0] // 2
    for i, row in enumerate(rows):
        one = totals(1, row)
        for key, block in both.items():
            np.testing.assert_array_equal(block[i * size : (i + 1) * size, i], one[key][:, 0])
            assert not np.any(block[i * size : (i + 1) * size, 1 - i])
