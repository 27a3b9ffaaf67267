"""Closed-loop guidance (:mod:`slv_mdao.trajectory.guidance`), mostly of the 2-D flight.

The two-body predictions are checked against an independent integration of the
two-body problem in Cartesian coordinates; the guided flight against the mission: the
certified open-loop optimum flown closed loop reaches the target orbit at least as
closely as open loop, and a known error (+1 % stage-1 thrust) that takes the open loop
out of the accuracy band is recovered into it.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from slv_mdao.case import load_case
from slv_mdao.data.earth import MU_EARTH, R_EARTH
from slv_mdao.data.guidance import ACCURACY_DEFAULTS, GUIDANCE_DEFAULTS
from slv_mdao.model.results import trajectory_inputs
from slv_mdao.optimization.dispersions import problem_at
from slv_mdao.testing import PAPER_CASE
from slv_mdao.trajectory.guidance import (
    OPEN_LOOP,
    apoapsis_radius,
    guidance_vector,
    insertion_apses,
    predict_burn,
    time_to_apoapsis,
    within_accuracy_band,
)
from slv_mdao.trajectory.kernel import KICK_CODES, simulate
from slv_mdao.trajectory.orbit import injection_orbit
from slv_mdao.trajectory.trajectory_comp import KERNEL_OPTIONS

GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "certified_optimum.json"
TARGET = 600.0e3
CLOSED = {"mode": "closed_loop", "target_altitude": TARGET}


def _state(a, e, theta):
    """(r, V, gamma) on the orbit (a, e) at true anomaly theta (orbit equation, vis-viva)."""
    p = a * (1 - e * e)
    r = p / (1 + e * math.cos(theta))
    v = math.sqrt(MU_EARTH * (2 / r - 1 / a))
    gam = math.atan2(e * math.sin(theta), 1 + e * math.cos(theta))
    return r, v, gam


def _numerical_time_to_apoapsis(r, v, gam):
    """Integrate the two-body problem (Cartesian) until the radial speed turns negative."""

    def rhs(_t, y):
        rr = math.hypot(y[0], y[1])
        return [y[2], y[3], -MU_EARTH * y[0] / rr**3, -MU_EARTH * y[1] / rr**3]

    def radial(_t, y):
        return y[0] * y[2] + y[1] * y[3]

    radial.terminal, radial.direction = True, -1
    y0 = [r, 0.0, v * math.sin(gam), v * math.cos(gam)]
    sol = solve_ivp(rhs, (0, 2e4), y0, events=radial, rtol=1e-11, atol=1e-6)
    return sol.t_events[0][0]


@pytest.mark.parametrize("e", [0.01, 0.1, 0.3])
@pytest.mark.parametrize("theta_deg", [-150.0, -60.0, 5.0, 90.0, 170.0])
def test_time_to_apoapsis_matches_a_two_body_integration(e, theta_deg):
    r, v, gam = _state(R_EARTH + 400e3, e, math.radians(theta_deg))
    assert time_to_apoapsis(r, v, gam) == pytest.approx(
        _numerical_time_to_apoapsis(r, v, gam), abs=1e-3
    )


@pytest.mark.parametrize("e", [0.001, 0.05, 0.3])
def test_apoapsis_radius_of_a_state_on_a_known_orbit(e):
    a = R_EARTH + 500e3
    for theta in np.radians([0.0, 45.0, 135.0, -100.0]):
        assert apoapsis_radius(*_state(a, e, theta)) == pytest.approx(a * (1 + e), rel=1e-12)


def test_escape_and_circular_states():
    r = R_EARTH + 600e3
    vc = math.sqrt(MU_EARTH / r)
    assert math.isinf(apoapsis_radius(r, 1.5 * vc, 0.0))
    assert math.isnan(time_to_apoapsis(r, 1.5 * vc, 0.0))
    assert time_to_apoapsis(r, vc, 0.0) == 0.0


def test_open_loop_vector_and_bad_mode():
    assert guidance_vector(None) is OPEN_LOOP
    assert guidance_vector({"mode": "open_loop"}) is OPEN_LOOP
    with pytest.raises(ValueError, match="guidance mode"):
        guidance_vector({"mode": "sideways", "target_altitude": TARGET})


def test_insertion_apse_is_the_one_nearer_the_injection():
    ins, other = insertion_apses([600e3, 600e3], [600e3, 480e3], [680e3, 600e3])
    assert ins.tolist() == [600e3, 600e3] and other.tolist() == [680e3, 480e3]
    band = within_accuracy_band(
        [600e3, 600e3, 615e3, 600e3],
        [600e3, 590e3, 615e3, np.nan],
        [640e3, 600e3, 682e3, np.nan],
        TARGET,
        ACCURACY_DEFAULTS,
    )
    # 50 km band at the other apse: 640 in, 682 out; a lost flight is outside
    assert band.tolist() == [True, True, False, False]


#: A stage-3-like burn in vacuum from a 2-D state above the atmosphere: V, gamma, r, m,
#: thrust, mass flow, burn time (about the paper optimum's stage 3 at its ignition).
BURN = (6500.0, 0.02, R_EARTH + 560e3, 2600.0, 60.0e3, 21.0, 61.0)


def _predicted(steps, law=0, p=(0.05, 0.0, 0.0), thrust=BURN[4], mdot=BURN[5]):
    v, gam, r, m, _, _, tb = BURN
    return np.array(predict_burn(v, gam, r, m, thrust, mdot, steps, tb / steps, law, *p, tb, 1.8))


@pytest.mark.parametrize("law,p", [(0, (0.05, 0.0, 0.0)), (1, (0.6, -1.2, 0.3))])
def test_a_coarse_prediction_converges_at_fourth_order(law, p):
    """The guidance predicts the rest of a burn in at most ``prediction_steps`` (default
    10) RK4 steps instead of the flight's own: the error of that prediction against a
    4,000-step one falls as h^4 (RK4), and at the default is millimetres per second."""
    ref = _predicted(4000, law, p)
    err = {n: np.abs(_predicted(n, law, p) - ref) for n in (10, 20, 40)}
    assert GUIDANCE_DEFAULTS["prediction_steps"] == 10
    # [V (m/s), gamma (rad), r (m)] at burnout
    assert err[10][0] < 2e-3 and err[10][1] < 1e-7 and err[10][2] < 0.1, err[10]
    for coarse, fine in ((10, 20), (20, 40)):
        ratio = err[coarse][0] / err[fine][0]
        assert 12.0 < ratio < 20.0, (coarse, ratio)  # 2^4 = 16


def test_a_coarse_prediction_through_the_load_limit_stays_within_metres():
    """With less thrust the kick's attitude limit (``kick_normal_load``) saturates part of
    the burn: the law has a kink there, RK4 loses its order, and the 10-step prediction
    is still within 0.1 m/s and 10 m of the 4,000-step one (the flight's own 40 steps:
    0.01 m/s, 1 m)."""
    p = (0.6, -1.2, 0.3)
    low = {"thrust": 40.0e3, "mdot": 14.0}
    err = np.abs(_predicted(10, 1, p, **low) - _predicted(4000, 1, p, **low))
    assert err[0] < 0.1 and err[2] < 10.0, err


@pytest.fixture(scope="module")
def optimum():
    """The certified open-loop optimum: its trajectory inputs and flight options."""
    design = json.loads(GOLDEN.read_text())["design"]
    prob = problem_at(load_case(PAPER_CASE), design)
    comp = prob.model.trajectory.flight
    return trajectory_inputs(prob), {k: comp.options[k] for k in KERNEL_OPTIONS}


def _fly(optimum, guidance, **factors):
    inputs, options = optimum
    inputs = {**inputs, **{k: np.array([v]) for k, v in factors.items()}}
    out, ts = simulate(inputs, guidance=guidance, record=True, **options)
    orbit = injection_orbit(
        np.array([out["final_altitude"]]),
        np.array([out["final_velocity"]]),
        np.array([out["final_flight_path_angle"]]),
    )
    hp, ha = float(orbit["perigee_altitude"][0]), float(orbit["apogee_altitude"][0])
    band = bool(within_accuracy_band(out["final_altitude"], hp, ha, TARGET, ACCURACY_DEFAULTS))
    return out, ts, hp, ha, band


def test_guided_flight_reaches_the_target_orbit_more_closely_than_open_loop(optimum):
    out_ol, _, hp_ol, ha_ol, _ = _fly(optimum, None)
    out_cl, ts, hp, ha, band = _fly(optimum, CLOSED)
    assert out_ol["status"] == 0 and out_cl["status"] == 0
    miss_ol = abs(hp_ol - TARGET) + abs(ha_ol - TARGET)
    miss_cl = abs(hp - TARGET) + abs(ha - TARGET)
    assert miss_cl < 0.2 * miss_ol  # open loop: about 615 x 682 km
    assert band
    # the kick ends level (an apse), at the target's energy (semi-major axis), within a
    # few km of the target altitude, and within the normal-load limit of its steering
    assert abs(out_cl["final_flight_path_angle"]) < 1e-3
    assert abs(0.5 * (hp + ha) - TARGET) < 100.0
    assert abs(out_cl["final_altitude"] - TARGET) < 10e3
    assert out_cl["max_normal_load_factor"] <= GUIDANCE_DEFAULTS["kick_normal_load"] + 1e-9
    # the stage-3 ignition is an event of the flown state: not the design's coast time
    t, ph = ts["t"], ts["phase"]
    coast2 = t[ph == 6][0] - t[ph == 5][0]
    assert abs(coast2 - optimum[0]["coast2_time"][0]) > 1.0


def test_coarse_predictions_fly_the_orbit_of_the_flight_s_own_step(optimum):
    """The default predictions (at most 10 steps) against predictions at the flight's own
    step (``prediction_steps`` above every phase's steps): the same orbit within 1 km,
    nominal and with +1 % stage-1 thrust."""
    exact = {**CLOSED, "prediction_steps": 1000}
    for factors in ({}, {"stage1_thrust_factor": 1.01}):
        _, _, hp, ha, band = _fly(optimum, CLOSED, **factors)
        _, _, hp_x, ha_x, band_x = _fly(optimum, exact, **factors)
        assert band and band_x
        assert abs(hp - hp_x) < 1e3 and abs(ha - ha_x) < 1e3, (hp, hp_x, ha, ha_x)


def test_plus_one_percent_stage1_thrust_is_recovered_into_the_band(optimum):
    *_, band_ol_nominal = _fly(optimum, None)
    _, _, hp_ol, ha_ol, band_ol = _fly(optimum, None, stage1_thrust_factor=1.01)
    _, _, hp_cl, ha_cl, band_cl = _fly(optimum, CLOSED, stage1_thrust_factor=1.01)
    assert not band_ol, (hp_ol, ha_ol)
    assert band_cl, (hp_cl, ha_cl)
    assert not band_ol_nominal  # the open-loop optimum itself is outside (682 km apogee)


def test_energy_management_spends_an_excess_impulse(optimum):
    """+0.4 % stage-3 specific impulse (thrust at the same mass flow, 1 sigma): more
    impulse, the same orbit."""
    out_ol, _, _, ha_ol, _ = _fly(optimum, None, stage3_isp_factor=1.004)
    out, _, hp, ha, band = _fly(optimum, CLOSED, stage3_isp_factor=1.004)
    assert band and abs(0.5 * (hp + ha) - TARGET) < 100.0  # the target's energy
    assert out["max_normal_load_factor"] <= GUIDANCE_DEFAULTS["kick_normal_load"] + 1e-9
    assert ha_ol - TARGET > 100e3  # open loop flies the excess into the apogee


def test_an_excess_beyond_the_steering_limit_goes_into_the_other_apse(optimum):
    """+3 % stage-3 specific impulse: more than the load-limited steering can spend; the
    kick wastes what it can at the load limit, still ends level, and the rest of the
    excess raises the other apse (less than open loop)."""
    _, _, _, ha_ol, _ = _fly(optimum, None, stage3_isp_factor=1.03)
    out, _, hp, ha, band = _fly(optimum, CLOSED, stage3_isp_factor=1.03)
    assert out["status"] == 0 and abs(out["final_flight_path_angle"]) < 1e-3
    assert out["max_normal_load_factor"] <= GUIDANCE_DEFAULTS["kick_normal_load"] + 1e-9
    assert abs(hp - TARGET) < ACCURACY_DEFAULTS["insertion_apse"]
    assert TARGET + ACCURACY_DEFAULTS["other_apse"] < ha < ha_ol and not band


def test_the_default_load_limit_spends_what_a_ten_percent_margin_could_not(optimum):
    """+2 % stage-3 specific impulse (5 sigma): beyond what the kick spends under a normal
    load of 1.8 (the other apse above the band), within what it spends 1 % under C4 (the
    default, 1.98), without the normal load passing the default or C4's 2."""
    *_, band_18 = _fly(optimum, {**CLOSED, "kick_normal_load": 1.8}, stage3_isp_factor=1.02)
    out, _, hp, ha, band = _fly(optimum, CLOSED, stage3_isp_factor=1.02)
    assert not band_18
    assert band, (hp, ha)
    assert GUIDANCE_DEFAULTS["kick_normal_load"] == 1.98
    assert out["max_normal_load_factor"] <= GUIDANCE_DEFAULTS["kick_normal_load"] + 1e-9 < 2.0


def test_the_energy_reserves_are_the_impulse_the_kick_can_make_up_and_spend(optimum):
    """The reserves predicted at ignition against flown flights: a stage-3 specific impulse
    lower by 0.9 of the short reserve (as a speed of the stage's ideal burn,
    ``Isp ln(m_ignition / m_final)``) still reaches the target's energy, 1.1 of it does
    not; higher by 0.9 of the excess reserve is still spent, 1.3 of it is not (the flown
    law, re-solved through the burn, wastes a little more than the predicted most-waste
    law: the excess reserve errs on the safe side)."""
    out, ts, hp, ha, _ = _fly(optimum, CLOSED)
    short, excess = out["kick_short_reserve"], out["kick_excess_reserve"]
    assert short > 10.0 and excess > 10.0, (short, excess)
    inputs = optimum[0]
    isp = inputs["stage3_thrust"][0] * inputs["stage3_burn_time"][0]
    isp /= inputs["stage3_propellant_mass"][0]
    dv3 = isp * math.log(ts["mass"][ts["phase"] == 6][0] / out["final_mass"])
    a_t = R_EARTH + TARGET

    def sma_miss(isp_factor):
        _, _, hp, ha, _ = _fly(optimum, CLOSED, stage3_isp_factor=isp_factor)
        return R_EARTH + 0.5 * (hp + ha) - a_t

    assert abs(sma_miss(1.0 - 0.9 * short / dv3)) < 100.0
    assert sma_miss(1.0 - 1.1 * short / dv3) < -1.0e3
    assert abs(sma_miss(1.0 + 0.9 * excess / dv3)) < 100.0
    assert sma_miss(1.0 + 1.3 * excess / dv3) > 1.0e3


def test_an_open_loop_flight_has_no_energy_reserves(optimum):
    out, *_ = _fly(optimum, None)
    assert out["kick_short_reserve"] == 0.0 and out["kick_excess_reserve"] == 0.0


def test_a_motor_short_of_the_target_s_energy_flies_the_most_energy(optimum):
    """-3 % stage-3 Isp: short of the target's energy; the kick flies 'level' (the most
    energy, at zero flight-path angle), not the most waste: a safe orbit of about
    400 x 600 km at a small normal load (the most-waste law, taken when Newton's method
    failed, flew it into a 17 x 610 km orbit at the load limit)."""
    out, _, hp, ha, band = _fly(optimum, CLOSED, stage3_isp_factor=0.97)
    assert out["status"] == 0 and not band
    assert hp > 300e3 and abs(ha - TARGET) < 5e3, (hp, ha)
    assert out["max_normal_load_factor"] < 0.5 * GUIDANCE_DEFAULTS["kick_normal_load"]


def test_the_stage2_steering_stays_within_the_normal_load_limit(optimum):
    """+2 % stage-1 thrust and +1 % stage-1 Isp: the stage-2 law steers about -5.5 deg to
    lower the apogee (a normal load factor of about 0.3 at burnout). With the widest
    attitude limit (20 deg) and a normal-load limit of 0.2, the attitude is held at the
    load limit of each instant through the stage-2 burn: the thrust's normal load
    ``T sin(alpha) / (m g0)`` is 0.2 from ignition to burnout, so ``|alpha|`` falls as the
    mass does (the limit of the burnout mass alone would leave the early burn at a
    third of it). Lift adds a little at ignition (q about 1.9 kPa at 49 km)."""
    from slv_mdao.data.earth import G0

    tight = {**CLOSED, "stage2_alpha_limit": 20.0, "kick_normal_load": 0.2}
    high = {"stage1_thrust_factor": 1.02, "stage1_isp_factor": 1.01}
    out, ts, *_ = _fly(optimum, tight, **high)
    assert out["status"] == 0
    s2 = ts["phase"] == 4
    alpha = np.radians(ts["alpha"][s2])
    thrust_load = np.abs(ts["thrust"][s2] * np.sin(alpha) / (ts["mass"][s2] * G0))
    assert np.all(thrust_load <= 0.2 + 1e-9), thrust_load.max()
    assert np.all(thrust_load > 0.199), thrust_load.min()  # at the limit all the burn
    assert np.all(np.diff(np.abs(alpha)) <= 1e-12)  # |alpha| falls with the mass
    assert abs(alpha[0]) > 2.5 * abs(alpha[-1])
    total = np.abs(ts["n_y"][s2])
    assert total.max() <= 0.2 * 1.05 and total[-1] <= 0.2 + 1e-6, total


def test_the_stage2_cap_leaves_the_load_limit_to_hold_down_an_over_performing_first_stage():
    """A guided design whose stage-2 steering works near 10 deg (a reliability-based
    design's, ``data/guided_sora_design.json``) with +3 % stage-1 thrust (3 sigma): the
    steering must pitch down past 10 deg to hold the apogee. With the default cap
    (20 deg) it does, within the normal-load limit, and the orbit lands in the band; with
    the earlier default of 10 deg the cap, not the load, binds and the orbit misses it
    (about 534 x 666 km)."""
    from slv_mdao.data.earth import G0
    from slv_mdao.testing import CASES_DIR

    data = json.loads((Path(__file__).parent / "data" / "guided_sora_design.json").read_text())
    prob = problem_at(load_case(CASES_DIR / "paper_guided_600km.toml"), data["design"])
    comp = prob.model.trajectory.flight
    design = (trajectory_inputs(prob), {k: comp.options[k] for k in KERNEL_OPTIONS})
    assert GUIDANCE_DEFAULTS["stage2_alpha_limit"] == 20.0
    out, ts, hp, ha, band = _fly(design, CLOSED, stage1_thrust_factor=1.03)
    s2 = ts["phase"] == 4
    assert band, (hp, ha)
    alpha = np.radians(ts["alpha"][s2])
    assert np.degrees(np.abs(alpha).max()) > 10.5
    thrust_load = np.abs(ts["thrust"][s2] * np.sin(alpha) / (ts["mass"][s2] * G0))
    assert thrust_load.max() <= GUIDANCE_DEFAULTS["kick_normal_load"] + 1e-9
    assert out["max_normal_load_factor"] < 2.0  # C4, lift included
    capped = {**CLOSED, "stage2_alpha_limit": 10.0}
    out10, ts10, hp10, ha10, band10 = _fly(design, capped, stage1_thrust_factor=1.03)
    assert not band10 and ha10 > TARGET + ACCURACY_DEFAULTS["other_apse"], (hp10, ha10)
    assert np.abs(ts10["alpha"][ts10["phase"] == 4]).max() == pytest.approx(10.0, abs=1e-6)


def test_a_motor_short_of_the_target_falls_back_and_never_crashes(optimum):
    """-5 % stage-3 Isp: the energy cannot be reached; the kick flies 'level', no crash."""
    out, _, hp, ha, band = _fly(optimum, CLOSED, stage3_isp_factor=0.95)
    assert out["status"] == 0
    assert hp < TARGET - 20e3 and not band
    assert KICK_CODES["level"] == 0  # the fallback law


def test_the_component_flies_closed_loop_on_the_3d_flight():
    """The component's 3-D flight takes the guidance (once refused): the guided kick ends
    at an apse, the open-loop one does not."""
    import openmdao.api as om

    from slv_mdao.trajectory.trajectory_comp import TrajectoryComp

    site = {"latitude": -2.3, "longitude": -44.4, "launch_azimuth": 90.0}
    fpa = {}
    for name, guidance in (("open", None), ("closed", dict(CLOSED))):
        comp = TrajectoryComp(earth="rotating-3d", site=site, guidance=guidance)
        prob = om.Problem(reports=False)
        prob.model.add_subsystem("flight", comp)
        prob.setup()
        prob.run_model()
        fpa[name] = float(prob.get_val("flight.final_flight_path_angle", units="deg")[0])
    assert abs(fpa["closed"]) < 1e-3 < abs(fpa["open"])


def test_far_off_flights_stay_finite_and_never_raise(optimum):
    """+-30 % thrust, impulse and drag errors: the guided flight may miss, never crash."""
    rng = np.random.default_rng(0)
    names = (
        "stage1_thrust_factor",
        "stage2_thrust_factor",
        "stage3_thrust_factor",
        "stage2_isp_factor",
        "stage3_isp_factor",
        "drag_coefficient_factor",
    )
    statuses = set()
    for _ in range(25):
        out, *_ = _fly(optimum, CLOSED, **{k: rng.uniform(0.7, 1.3) for k in names})
        assert all(math.isfinite(v) for v in out.values()), out
        statuses.add(out["status"])
    assert statuses <= {0.0, 2.0, 4.0, 64.0}  # a lost flight is a status, not an exception


# --- the guided flight over the rotating Earth: Alcantara and a sun-synchronous orbit ------

SITE_OPTIMA = Path(__file__).resolve().parent / "data" / "site_open_loop_optima.json"
SITE_CASES = ["alcantara_600km_equatorial.toml", "sso_600km_midlatitude.toml"]


@pytest.fixture(scope="module", params=SITE_CASES)
def site_optimum(request):
    """A rotating-Earth case's open-loop optimum: samplers of its flight open and closed loop.

    Due east from Alcantara (580.0 x 596.3 km open loop, on its O1 bound) and to a
    sun-synchronous orbit from Vandenberg (580.0 x 620.0 km: a retrograde orbit, the
    azimuth aimed at the inclination on each flight).
    """
    from slv_mdao.optimization.dispersions import FlightSampler
    from slv_mdao.testing import CASES_DIR

    stored = json.loads(SITE_OPTIMA.read_text())["optima"][request.param]
    case = load_case(CASES_DIR / request.param)
    samplers = {}
    for mode in ("open_loop", "closed_loop"):
        flown = case.with_overrides({"guidance.mode": mode})
        samplers[mode] = (FlightSampler(problem_at(flown, stored["design"]), flown), flown)
    return samplers


def _fly_site(site_optimum, mode, **factors):
    from slv_mdao.data.dispersions import DISPERSIONS

    sampler, case = site_optimum[mode]
    row = np.array([factors.get(d.input, d.nominal) for d in DISPERSIONS])
    res = sampler.fly(row)
    assert res["error"] == "" and res["status"] == 0, res["error"]
    band = bool(
        within_accuracy_band(
            res["final_altitude"],
            res["perigee_altitude"],
            res["apogee_altitude"],
            case.mission["orbit_altitude"],
            case.accuracy,
            res["inclination_error"],
        )
    )
    miss = abs(res["perigee_altitude"] - TARGET) + abs(res["apogee_altitude"] - TARGET)
    return res, band, miss


def test_guided_flight_over_the_rotating_earth_keeps_or_improves_the_open_loop_orbit(
    site_optimum,
):
    """Zero dispersions: the open-loop optimum flown closed loop injects nearly level (the
    guided kick of the retrograde sun-synchronous case ends 0.02 deg off), its insertion
    apse near the target altitude, in the band (as the open loop's or better: the
    sun-synchronous optimum's own orbit is on its band's edge), at the same inclination,
    within C4."""
    ol, band_ol, miss_ol = _fly_site(site_optimum, "open_loop")
    cl, band_cl, miss_cl = _fly_site(site_optimum, "closed_loop")
    assert band_cl and (band_ol or miss_cl < 0.7 * miss_ol), (miss_ol, miss_cl)
    assert abs(cl["final_flight_path_angle"]) < 0.05
    ins = min(
        cl["perigee_altitude"], cl["apogee_altitude"], key=lambda h: abs(h - cl["final_altitude"])
    )
    assert abs(ins - TARGET) < 12e3  # the insertion apse near the target
    assert abs(cl["inclination"] - ol["inclination"]) < 0.01
    assert cl["max_normal_load_factor"] <= 2.0  # C4


def test_plus_one_percent_stage1_thrust_over_the_rotating_earth_is_recovered_into_the_band(
    site_optimum,
):
    """Open loop: about 290 x 697 km (Alcantara), 250 x 750 km (sun-synchronous)."""
    ol, band_ol, _ = _fly_site(site_optimum, "open_loop", stage1_thrust_factor=1.01)
    cl, band_cl, _ = _fly_site(site_optimum, "closed_loop", stage1_thrust_factor=1.01)
    assert not band_ol, (ol["perigee_altitude"], ol["apogee_altitude"])
    assert band_cl, (cl["perigee_altitude"], cl["apogee_altitude"])


# --- navigation errors: the guidance sees the state plus a bias ---------------------------


def test_navigation_errors_move_the_guided_orbit_as_the_guidance_sees_it(optimum):
    """A speed, flight-path-angle or altitude bias of the navigation: the guidance steers
    the navigated state onto the target, so the true orbit is off by the bias. A speed read
    10 m/s high leaves the orbit's energy low, ``da = -2 a^2 V dV / mu`` (vis-viva); a
    flight-path angle read 0.1 deg high leaves the true one 0.1 deg low at injection; an
    altitude read 2 km high injects 2 km low. Open loop, the biases change nothing."""
    out0, _, hp0, ha0, band0 = _fly(optimum, CLOSED)
    a0 = R_EARTH + 0.5 * (hp0 + ha0)
    out, _, hp, ha, _ = _fly(optimum, CLOSED, navigation_velocity_error=10.0)
    da = (R_EARTH + 0.5 * (hp + ha)) - a0
    expect = -2.0 * a0**2 * out0["final_velocity"] * 10.0 / MU_EARTH
    assert da == pytest.approx(expect, rel=0.15), (da, expect)
    out, *_ = _fly(optimum, CLOSED, navigation_flight_path_angle_error=0.1)
    assert out["final_flight_path_angle"] - out0["final_flight_path_angle"] == pytest.approx(
        -0.1, abs=0.02
    )
    out, *_ = _fly(optimum, CLOSED, navigation_altitude_error=2000.0)
    assert out["final_altitude"] - out0["final_altitude"] == pytest.approx(-2000.0, abs=400.0)
    # open loop flies no guidance: the same flight, bit for bit
    ol, *_ = _fly(optimum, None)
    biased = {
        "navigation_velocity_error": 10.0,
        "navigation_flight_path_angle_error": 0.1,
        "navigation_altitude_error": 2000.0,
    }
    assert _fly(optimum, None, **biased)[0] == ol
