"""Trajectory kernel against closed-form physics (Tsiolkovsky, Kepler invariants, vertical
flight with constant mass flow) and robustness on designs that cannot fly."""

import numpy as np
import pytest

from slv_mdao.aerodynamics.grids import DEFAULT_ALPHA_DEG, DEFAULT_MACH
from slv_mdao.testing import table6_inputs
from slv_mdao.trajectory.atmosphere import us1976
from slv_mdao.trajectory.kernel import (
    DEFAULT_STEPS,
    G0,
    KERNEL_OUTPUT_NAMES,
    MU_EARTH,
    OUTPUT_NAMES,
    PENALTY,
    PER_DESIGN_ARGUMENTS,
    R_EARTH,
    SCALAR_INPUTS,
    ST_DIVERGED,
    ST_GROUND,
    ST_LIFTOFF,
    ST_MASS,
    ST_NAN,
    ST_STALL,
    ST_TIMING,
    batch_kernel_arguments,
    kernel_arguments,
    series_of,
    simulate,
    simulate_batch,
)

LOST = ST_GROUND | ST_STALL | ST_DIVERGED
FAIRINGS = ("stage1_separation", "stage2_separation", "stage3_ignition")


def _stage(inp, i, field):
    return inp[f"stage{i}_{field}"]


def _ideal_burnouts(inp, fairing):
    """(ignition mass, burnout mass) of each stage from the mass bookkeeping by hand."""
    m = sum(_stage(inp, i, "gross_mass") for i in (1, 2, 3)) + inp["upper_mass"]
    m += inp["fairing_mass"]
    pairs = []
    for i in (1, 2, 3):
        if i == 2:
            m -= _stage(inp, 1, "gross_mass") - _stage(inp, 1, "propellant_mass")
            if fairing == "stage1_separation":
                m -= inp["fairing_mass"]
        if i == 3:
            m -= _stage(inp, 2, "gross_mass") - _stage(inp, 2, "propellant_mass")
            if fairing in ("stage2_separation", "stage3_ignition"):
                m -= inp["fairing_mass"]
        pairs.append((m, m - _stage(inp, i, "propellant_mass")))
        m -= _stage(inp, i, "propellant_mass")
    return pairs


@pytest.mark.parametrize("fairing", FAIRINGS)
def test_vacuum_no_gravity_burnout_speed_is_tsiolkovsky(fairing):
    # thrust deliberately not equal to Isp * mdot: the effective exhaust speed is T / mdot
    inp = table6_inputs(alpha_max=0.0, stage2_thrust=2.0e5, stage1_exit_area=0.3)
    out, _ = simulate(
        inp,
        atmosphere="vacuum",
        gravity="none",
        kick_steering="zero_alpha",
        fairing_jettison=fairing,
    )
    dv = 0.0
    for i, (m_ign, m_bo) in enumerate(_ideal_burnouts(inp, fairing), start=1):
        c = (
            _stage(inp, i, "thrust")
            * _stage(inp, i, "burn_time")
            / _stage(inp, i, "propellant_mass")
        )
        dv += c * np.log(m_ign / m_bo)
    assert out["final_velocity"] == pytest.approx(dv, rel=1e-3)
    assert out["final_velocity"] == pytest.approx(dv, rel=1e-7)
    assert out["final_mass"] == pytest.approx(_ideal_burnouts(inp, fairing)[2][1], rel=1e-12)
    assert out["status"] == 0.0


def test_dispersed_motors_keep_their_specific_impulse():
    # Every stage dispersion but the specific impulse's (thrust level, burn time, flown
    # propellant and inert mass) leaves the delivered I_sp = T / (mdot g0) as it is: in
    # vacuum without gravity each stage adds c ln(m_ign / m_bo) with the nominal exhaust
    # speed c = T t_b / m_p times f_isp, over the flown masses (Tsiolkovsky).
    rng = np.random.default_rng(7)
    inp = table6_inputs(alpha_max=0.0)
    factors = {}
    for i in (1, 2, 3):
        for name in ("thrust", "burn_time", "propellant_mass", "inert_mass", "isp"):
            factors[f"stage{i}_{name}_factor"] = 1.0 + rng.uniform(-0.03, 0.03)
    out, _ = simulate(
        {**inp, **factors},
        atmosphere="vacuum",
        gravity="none",
        kick_steering="zero_alpha",
        fairing_jettison="stage2_separation",
    )
    flown = dict(inp)
    for i in (1, 2, 3):
        f_i, f_mp = (
            factors[f"stage{i}_inert_mass_factor"],
            factors[f"stage{i}_propellant_mass_factor"],
        )
        m_g, m_p = _stage(inp, i, "gross_mass"), _stage(inp, i, "propellant_mass")
        flown[f"stage{i}_gross_mass"] = m_g + (f_i - 1.0) * (m_g - m_p) + (f_mp - 1.0) * m_p
        flown[f"stage{i}_propellant_mass"] = m_p * f_mp
    dv = 0.0
    for i, (m_ign, m_bo) in enumerate(_ideal_burnouts(flown, "stage2_separation"), start=1):
        c = (
            _stage(inp, i, "thrust")
            * _stage(inp, i, "burn_time")
            / _stage(inp, i, "propellant_mass")
        )
        dv += c * factors[f"stage{i}_isp_factor"] * np.log(m_ign / m_bo)
    assert out["final_velocity"] == pytest.approx(dv, rel=1e-7)
    # a burn-time factor at constant total impulse is the reciprocal thrust-level factor
    a, _ = simulate(table6_inputs(stage3_burn_time_factor=1.02))
    b, _ = simulate(table6_inputs(stage3_thrust_factor=1.0 / 1.02))
    assert a["final_velocity"] == pytest.approx(b["final_velocity"], rel=1e-12)
    assert a["final_altitude"] == pytest.approx(b["final_altitude"], rel=1e-12)


def test_coast_phases_conserve_energy_and_angular_momentum():
    _, ts = simulate(table6_inputs(), atmosphere="vacuum", gravity="inverse_square", record=True)
    for phase in (3, 5):
        sel = ts["phase"] == phase
        r = R_EARTH + ts["h"][sel]
        v = ts["V"][sel]
        gam = np.radians(ts["gamma"][sel])
        energy = 0.5 * v**2 - MU_EARTH / r
        ang = r * v * np.cos(gam)
        assert np.ptp(energy) / abs(energy.mean()) < 1e-6
        assert np.ptp(ang) / abs(ang.mean()) < 1e-6
        assert np.all(ts["thrust"][sel] == 0.0)


def test_vertical_flight_matches_closed_form():
    inp = table6_inputs(vertical_time=74.0, pitchover_end_time=74.0, alpha_max=0.0)
    _, ts = simulate(
        inp, atmosphere="vacuum", gravity="constant", steps=(200, 1, 1, 1, 10, 10, 10), record=True
    )
    sel = ts["phase"] == 0
    t = ts["t"][sel]
    m0 = sum(_stage(inp, i, "gross_mass") for i in (1, 2, 3)) + inp["upper_mass"] + 50.0
    mdot = inp["stage1_propellant_mass"] / inp["stage1_burn_time"]
    c = inp["stage1_thrust"] / mdot
    k = mdot / m0
    v_ref = -c * np.log(1.0 - k * t) - G0 * t
    h_ref = c * t + (c / k) * (1.0 - k * t) * np.log(1.0 - k * t) - 0.5 * G0 * t**2
    assert t[-1] == pytest.approx(74.0)
    np.testing.assert_allclose(ts["V"][sel], v_ref, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(ts["h"][sel], h_ref, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(ts["gamma"][sel], 90.0, rtol=0, atol=1e-12)


def test_load_factors_and_thrust_to_weight_without_aero():
    inp = table6_inputs()
    out, _ = simulate(inp, atmosphere="vacuum", aerodynamics=False, kick_steering="zero_alpha")
    pairs = _ideal_burnouts(inp, "stage2_separation")
    nx_bo = [_stage(inp, i, "thrust") / (pairs[i - 1][1] * G0) for i in (1, 2, 3)]
    assert out["max_axial_load_factor"] == pytest.approx(max(nx_bo), rel=1e-9)
    assert out["stage3_thrust_to_weight"] == pytest.approx(
        inp["stage3_thrust"] / (pairs[2][0] * G0), rel=1e-12
    )
    # |n_y| = T sin(alpha_max) / (m g0) at t_a, mass m0 - mdot t_a (peak of Eq. 24)
    t_a = (0.319 * 21.57 + 3.01) / 1.319
    m_ta = pairs[0][0] - inp["stage1_propellant_mass"] / 74.0 * t_a
    ny_ref = inp["stage1_thrust"] * np.sin(np.radians(inp["alpha_max"])) / (m_ta * G0)
    assert out["max_normal_load_factor"] == pytest.approx(ny_ref, rel=2e-3)


def test_exit_area_thrust_and_liftoff_thrust_to_weight():
    inp = table6_inputs(stage1_exit_area=0.5)
    out, ts = simulate(inp, record=True)
    p0 = us1976(0.0)[1]
    m0 = ts["mass"][0]
    assert ts["thrust"][0] == pytest.approx(469054.0 - p0 * 0.5, rel=1e-12)
    assert out["liftoff_thrust_to_weight"] == pytest.approx(
        (469054.0 - p0 * 0.5) / (m0 * G0), rel=1e-12
    )
    assert m0 == pytest.approx(16779.0 + 5607.0 + 893.6 + 200.0 + 50.0, rel=1e-12)


def test_level_kick_holds_flight_path_angle():
    _, ts = simulate(table6_inputs(), kick_steering="level", record=True)
    kick = ts["phase"] == 6
    assert np.ptp(ts["gamma"][kick]) < 1e-6
    assert np.all(np.abs(ts["alpha"][kick]) > 0.0)
    _, ts0 = simulate(table6_inputs(), kick_steering="zero_alpha", record=True)
    kick0 = ts0["phase"] == 6
    assert np.all(ts0["alpha"][kick0] == 0.0)
    assert np.ptp(ts0["gamma"][kick0]) > 0.1


def test_configuration_and_power_state_select_tables():
    inp = table6_inputs()
    sref = inp["reference_area"].copy()
    # configuration 1 (after stage-1 separation, before fairing jettison) has no area
    _, ts = simulate(
        table6_inputs(reference_area=np.array([sref[0], 0.0, sref[2]])),
        fairing_jettison="stage2_separation",
        record=True,
    )
    ph = ts["phase"]
    assert np.all(ts["drag"][(ph == 3) | (ph == 4)] == 0.0)
    assert np.all(ts["drag"][ph == 5] > 0.0)
    assert np.all(ts["drag"][(ph >= 1) & (ph <= 2)] > 0.0)
    _, ts = simulate(
        table6_inputs(reference_area=np.array([sref[0], 0.0, sref[2]])),
        fairing_jettison="stage1_separation",
        record=True,
    )
    assert np.all(ts["drag"][ts["phase"] == 3] > 0.0)
    # power-off drag zero: no drag in coasts, drag while firing
    cd = inp["CD"].copy()
    cd[:, 0] = 0.0
    _, ts = simulate(table6_inputs(CD=cd), record=True)
    ph = ts["phase"]
    assert np.all(ts["drag"][(ph == 3) | (ph == 5)] == 0.0)
    assert np.all(ts["drag"][ph == 4] > 0.0)


def test_timeseries_layout_and_final_values():
    out, ts = simulate(table6_inputs(), record=True)
    assert ts["t"].size == sum(DEFAULT_STEPS) + 7
    assert np.all(np.diff(ts["t"]) >= 0.0)
    assert ts["h"][-1] == out["final_altitude"]
    assert ts["V"][-1] == out["final_velocity"]
    assert ts["t"][-1] == pytest.approx(74.0 + 4.46 + 64.0 + 372.61 + 60.9, rel=1e-12)
    assert out["final_range"] == pytest.approx(R_EARTH * np.radians(ts["range_angle"][-1]))


def test_outputs_smooth_in_phase_durations():
    # fixed step counts: a central difference converges (no jumps from step changes)
    inp = table6_inputs()
    derivs = []
    for h in (1e-2, 1e-3):
        hi, _ = simulate(table6_inputs(vertical_time=3.01 + h))
        lo, _ = simulate(table6_inputs(vertical_time=3.01 - h))
        derivs.append((hi["final_velocity"] - lo["final_velocity"]) / (2 * h))
    assert derivs[0] == pytest.approx(derivs[1], rel=1e-3)
    assert inp["vertical_time"] == 3.01


def _assert_finite(out):
    for name in OUTPUT_NAMES:
        assert np.isfinite(out[name]), name


def test_cannot_lift_off():
    out, _ = simulate(table6_inputs(stage1_thrust=1.0e5))
    _assert_finite(out)
    status = int(out["status"])
    assert status & ST_LIFTOFF and status & ST_GROUND
    assert out["liftoff_thrust_to_weight"] < 1.0
    # frozen on the ground: violates C1 (V_f >= 7560 m/s) and C2 (h_f >= 600 km)
    assert out["final_altitude"] == 0.0 and out["final_velocity"] == 0.0


@pytest.mark.parametrize("coast2", [800.0, 2000.0])
def test_suborbital_vehicle_that_falls_back(coast2):
    # after stage-2 burnout the vehicle is suborbital; a long coast 2 brings it back into
    # the atmosphere (re-entry with 20-50 s steps) and down: the flight is declared lost
    out, ts = simulate(table6_inputs(coast2_time=coast2), record=True)
    _assert_finite(out)
    assert int(out["status"]) & LOST
    assert not int(out["status"]) & ST_LIFTOFF
    assert out["final_altitude"] == 0.0 and out["final_velocity"] == 0.0
    assert ts["h"].max() > 1.0e5


def test_nan_input_gives_penalty_outputs():
    out, _ = simulate(table6_inputs(stage2_thrust=np.nan))
    _assert_finite(out)
    assert int(out["status"]) & ST_NAN
    assert out["final_altitude"] == PENALTY[0]


def test_bad_timing_and_masses_are_flagged():
    out, _ = simulate(table6_inputs(vertical_time=-1.0, pitchover_end_time=90.0))
    _assert_finite(out)
    assert int(out["status"]) & ST_TIMING
    out, _ = simulate(table6_inputs(stage2_propellant_mass=6000.0))
    _assert_finite(out)
    assert int(out["status"]) & ST_MASS


def test_random_designs_never_raise():
    rng = np.random.default_rng(4)
    for _ in range(40):
        over = {
            "stage1_thrust": rng.uniform(-1e5, 1e6),
            "stage3_burn_time": rng.uniform(-5.0, 100.0),
            "vertical_time": rng.uniform(-5.0, 30.0),
            "pitchover_end_time": rng.uniform(-5.0, 100.0),
            "coast2_time": rng.uniform(-10.0, 2000.0),
            "alpha_max": rng.uniform(-10.0, 60.0),
            "maneuver_param": rng.uniform(-1.0, 5.0),
            "upper_mass": rng.uniform(-100.0, 5000.0),
        }
        out, _ = simulate(table6_inputs(**over))
        _assert_finite(out)
        assert out["status"] >= 0.0
        status = int(out["status"])
        if status & LOST and not status & ST_NAN:
            assert out["final_altitude"] == 0.0 and out["final_velocity"] == 0.0


# --- a population of designs in one batch call ------------------------------------------


def population(n: int = 7, seed: int = 3) -> tuple[dict[str, np.ndarray], list[dict]]:
    """``n`` random Table 6 neighbours as batch inputs and as the one-design dicts.

    Design 1 cannot lift off, design 2 has a negative coast (clipped), design 3 a NaN
    mass (a non-finite flight); the others fly with random dispersion factors and tables.
    """
    rng = np.random.default_rng(seed)
    base = table6_inputs()
    scalars = [k for k, v in base.items() if np.ndim(v) == 0]
    rows = []
    for i in range(n):
        row = {k: float(base[k]) * (1.0 + 0.01 * rng.standard_normal()) for k in scalars}
        row["CD"] = base["CD"] * (1.0 + 0.1 * rng.standard_normal())
        row["CL"] = base["CL"] * (1.0 + 0.1 * rng.standard_normal())
        row["reference_area"] = base["reference_area"] * (1.0 + 0.05 * rng.standard_normal(3))
        if i % 2 == 0:  # dispersed: factors and offsets away from nominal
            row["density_factor"] = 1.0 + 0.05 * rng.standard_normal()
            row["drag_coefficient_factor"] = 1.0 + 0.05 * rng.standard_normal()
            row["lift_slope_factor"] = 1.0 + 0.05 * rng.standard_normal()
            row["stage2_thrust_factor"] = 1.0 + 0.02 * rng.standard_normal()
            row["coast2_time_offset"] = 5.0 * rng.standard_normal()
        rows.append(row)
    rows[1]["stage1_thrust"] = 5.0e4
    rows[2]["coast2_time"] = -3.0
    rows[3]["stage2_gross_mass"] = float("nan")
    keys = set().union(*rows)
    default = {k: d[0] for k, d in SCALAR_INPUTS.items()}
    batch = {k: np.array([r.get(k, default.get(k)) for r in rows]) for k in keys}
    return batch, rows


@pytest.mark.parametrize("guidance", [None, {"mode": "closed_loop", "target_altitude": 600e3}])
@pytest.mark.parametrize("record", [False, True])
def test_a_batch_flies_each_design_as_the_single_kernel_bit_for_bit(guidance, record):
    batch, rows = population()
    out, ts = simulate_batch(batch, len(rows), record=record, guidance=guidance)
    assert ts.shape[0] == len(rows) and (ts.shape[1] > 0) == record
    for i, row in enumerate(rows):
        ref, series = simulate(row, record=record, guidance=guidance)
        got = {k: out[k][i] for k in KERNEL_OUTPUT_NAMES}
        assert got == ref, i  # every output, bit for bit (the kernel's outputs are finite)
        if record:
            mine = series_of(ts[i], row)
            assert list(mine) == list(series)
            for k in series:
                np.testing.assert_array_equal(mine[k], series[k], err_msg=f"{i} {k}")
    status = out["status"].astype(int)
    assert status[1] & ST_LIFTOFF and status[2] & ST_TIMING and status[3] & ST_NAN
    assert np.all(status[[0, 4, 5, 6]] == 0)  # the failures leave the other rows alone


def test_batch_arguments_are_the_single_arguments_row_by_row():
    batch, rows = population()
    options = (DEFAULT_MACH, DEFAULT_ALPHA_DEG, "us1976", "inverse_square", True, "level")
    options += ("stage2_separation", DEFAULT_STEPS)
    got = batch_kernel_arguments(batch, len(rows), *options)
    for i, row in enumerate(rows):
        ref = kernel_arguments(row, *options)
        for k, (a, b) in enumerate(zip(got, ref, strict=True)):
            if k in PER_DESIGN_ARGUMENTS:
                np.testing.assert_array_equal(a[i], b, err_msg=f"{i} argument {k}")
                assert a.flags.c_contiguous
            else:
                assert a is b or a == b


def test_a_forked_child_flies_a_population_after_its_parent_has():
    """The batch kernels' threading layer is fork-safe: the pools of ``enumerate`` and
    ``study`` fork after the warm-up (GNU OpenMP would terminate such a child)."""
    import multiprocessing

    batch, rows = population()
    parent = simulate_batch(batch, len(rows))[0]["final_velocity"]
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(
        target=lambda: queue.put(simulate_batch(batch, len(rows))[0]["final_velocity"].tolist())
    )
    child.start()
    child.join(120)
    assert child.exitcode == 0
    assert queue.get(timeout=10) == parent.tolist()


def test_a_small_population_flies_on_fewer_threads():
    import numba

    from slv_mdao.trajectory.kernel import MIN_DESIGNS_PER_THREAD, threads_for

    before = numba.get_num_threads()
    seen = {}
    for n in (1, MIN_DESIGNS_PER_THREAD - 1, MIN_DESIGNS_PER_THREAD, 10_000):
        with threads_for(n):
            seen[n] = numba.get_num_threads()
        assert numba.get_num_threads() == before  # restored
    assert seen[1] == seen[MIN_DESIGNS_PER_THREAD - 1] == 1
    assert seen[MIN_DESIGNS_PER_THREAD] == 1
    assert seen[10_000] == before
