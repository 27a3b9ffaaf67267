r"""Compiled ascent-trajectory integrator of the three-stage solid launcher (no OpenMDAO).

Equations of motion (paper Eq. 17): 2-D point mass over a spherical, non-rotating Earth,

.. math::

    \dot V = \frac{T\cos\alpha - D}{m} - g\sin\gamma, \quad
    \dot\gamma = \frac{T\sin\alpha + L}{mV} - \frac{g\cos\gamma}{V}
                 + \frac{V\cos\gamma}{r}, \quad
    \dot h = V\sin\gamma, \quad \dot\varphi = \frac{V\cos\gamma}{r}, \quad
    \dot m = -\dot m_i,

with ``r = R_e + h``, ``L = C_L q S_ref``, ``D = C_D q S_ref``, ``q = rho V^2 / 2``.

Phases (fixed-step RK4 with a fixed number of steps per phase, so that the outputs are
smooth functions of the phase durations, which are design variables):

===  =====================  =================  ===========================================
 #   phase                  duration           attitude
===  =====================  =================  ===========================================
 0   vertical rise          ``t_v``            ``gamma = 90 deg`` held, ``alpha = 0``
 1   pitch-over             ``t_m - t_v``      ``alpha = -alpha_max sin^2 f(t)`` (Eq. 24)
 2   rest of stage-1 burn   ``t_b1 - t_m``     ``alpha = 0`` (gravity turn)
 3   coast 1                ``t_c1``           ``alpha = 0``
 4   stage-2 burn           ``t_b2``           ``alpha = 0``
 5   coast 2                ``t_c2``           ``alpha = 0``
 6   kick (stage-3 burn)    ``t_b3``           'level' (``gamma_dot = 0``) or 'zero_alpha'
===  =====================  =================  ===========================================

Propulsion: constant vacuum thrust ``T_vac`` and constant mass flow
``mdot = m_propellant / t_b``; the delivered thrust is ``T = T_vac - p_a A_e`` (``A_e = 0``
for catalog motors, whose thrust is an effective figure). Staging: each motor's inert mass
``m_gross - m_propellant`` is dropped at its burnout (separation at the end of burn; the
stage-3 inert mass stays with the upper mass to insertion). The fairing is dropped at
stage-1 separation, stage-2 separation or stage-3 ignition. Aerodynamic configuration
0 (full stack) until stage-1 separation, 1 until fairing jettison, 2 afterwards; power
state 1 (motor firing) or 0 (coast). Coefficients are bilinear in (Mach, alpha) with both
clamped to the grid.

Gravity: inverse square ``g = mu / r^2`` with ``mu = 3.986004418e14 m^3/s^2`` and the
mean Earth radius ``R_e = 6371 km`` (WGS 84 / IERS and IUGG values, sources in
:mod:`slv_mdao.data.earth`; the circular speed at 600 km is then 7562 m/s, the figure of
constraint C1), or constant ``g0 = 9.80665 m/s^2``, or none. Load factors
(Eqs. 18-19) are referred to ``g0 = 9.80665 m/s^2``.

The kernel never raises. ``status`` is a bit field:
1 lift-off thrust-to-weight <= 1; 2 altitude below ground after lift-off; 4 speed below
1 m/s after the vertical rise; 64 diverged integration (``|gamma| > 180 deg``,
``h > 5e7 m`` or ``V > 2e4 m/s``, e.g. a re-entry through dense air with coast-length
steps); 32 a non-finite state. On 2, 4, 64 or 32 the flight is declared lost and the state
frozen at rest on the ground (``h = 0``, ``V = 0``, ``gamma = -90 deg``; only the mass
events go on), so the outputs violate the altitude and velocity constraints; on 32 all
outputs are replaced by finite penalty values (final altitude -1e6 m, final velocity 0,
...). Denominators use ``max(V, 1 m/s)``. 8 timing inputs clipped (``t_v < 0``,
``t_m < t_v``, ``t_m > t_b1``, negative coast, burn time <= 0, ``a_m <= 0``); 16
inconsistent masses (propellant > motor mass, non-positive vehicle mass).

A population of designs (``n_designs > 1``, :mod:`slv_mdao.population`):
:func:`simulate_kernel_batch` flies N designs in one call, a ``numba.prange`` loop
(``parallel=True``) whose body is :func:`simulate_kernel` itself, so that each row is the
single-design flight bit for bit; :func:`batch_kernel_arguments` builds its arguments
with the same IEEE operations as :func:`kernel_arguments`, element by element. A failed
design is flagged in its own row.
"""

from __future__ import annotations

import contextlib
import csv
import os
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numba
import numpy as np

from slv_mdao.aerodynamics.grids import DEFAULT_ALPHA_DEG, DEFAULT_MACH
from slv_mdao.data.dispersions import DISPERSIONS
from slv_mdao.data.earth import G0, MU_EARTH, R_EARTH
from slv_mdao.trajectory.atmosphere import MODEL_CODES, properties
from slv_mdao.trajectory.guidance import (
    STEER_EXCESS_RESERVE,
    STEER_SHORT_RESERVE,
    guidance_vector,
    ignition_coast,
    kick_alpha,
    stage2_alpha,
    start_guided_phase,
    steering_state,
    update_steering,
)
from slv_mdao.trajectory.pitch_program import pitch_program

#: numba's threading layer of the batch kernels (``parallel=True``) unless the user chose
#: one (``NUMBA_THREADING_LAYER``): 'workqueue', numba's own. It is fork-safe: the process
#: pools of ``enumerate`` and ``study`` fork their workers after the warm-up has loaded the
#: parallel kernels, and numba terminates a forked child of a process that has used GNU
#: OpenMP (its default here, 'omp') when the child runs a parallel kernel. On the shared
#: two-core machine it was also faster than GNU OpenMP's spinning threads
#: (``benchmarks/bench_trajectory.py``, docs/benchmarks.md). It is not thread-safe: a
#: process must not fly populations from several Python threads at once.
THREADING_LAYER = "workqueue"
if "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER = THREADING_LAYER

#: Designs per thread below which a population's flights stay on fewer threads: a thread
#: costs its start and the wait for the slowest one, which on a shared machine is a whole
#: scheduler time slice. Measured on the two-core machine under load (a 16-design model:
#: 6.6 ms on one thread, 10.5 ms on two; 100 designs: 51 ms on one, 39 ms on two).
MIN_DESIGNS_PER_THREAD = 24


@contextlib.contextmanager
def threads_for(n_designs: int) -> Iterator[None]:
    """Run numba's parallel kernels of a population of ``n_designs`` on fewer threads.

    At most one thread per :data:`MIN_DESIGNS_PER_THREAD` designs (at least one), never more
    than numba has; numba's count is restored after.
    """
    before = numba.get_num_threads()
    want = max(1, min(before, int(n_designs) // MIN_DESIGNS_PER_THREAD))
    if want == before:
        yield
        return
    numba.set_num_threads(want)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def threaded(n_designs: int, kernel):
    """``kernel``, called within :func:`threads_for` ``(n_designs)``."""

    def call(*args):
        with threads_for(n_designs):
            return kernel(*args)

    return call


GRAVITY_CODES = {"inverse_square": 0, "constant": 1, "none": 2}
KICK_CODES = {"level": 0, "zero_alpha": 1}
FAIRING_CODES = {"stage1_separation": 0, "stage2_separation": 1, "stage3_ignition": 2}

#: Default RK4 steps per phase (vertical, pitch-over, stage-1, coast 1, stage 2, coast 2,
#: kick), from the convergence study of docs/trajectory.md.
DEFAULT_STEPS = (6, 100, 60, 4, 60, 40, 40)

#: Names and order of the kernel's output vector.
OUTPUT_NAMES = (
    "final_altitude",
    "final_velocity",
    "final_flight_path_angle",
    "final_range",
    "max_dynamic_pressure",
    "max_axial_load_factor",
    "max_normal_load_factor",
    "pitchover_end_mach",
    "transonic_alpha_max",
    "liftoff_thrust_to_weight",
    "stage3_thrust_to_weight",
    "final_mass",
    "status",
)
#: Outputs of a guided flight only: the kick's energy reserves at its ignition
#: (:func:`~slv_mdao.trajectory.guidance.kick_reserves`; 0 in open loop, and in a flight
#: that does not reach the kick).
RESERVE_OUTPUT_NAMES = ("kick_short_reserve", "kick_excess_reserve")
#: Names and order of the kernel's output vector: the flight's, then the reserves.
KERNEL_OUTPUT_NAMES = OUTPUT_NAMES + RESERVE_OUTPUT_NAMES
N_OUTPUTS = len(KERNEL_OUTPUT_NAMES)
STATUS_INDEX = OUTPUT_NAMES.index("status")
SHORT_RESERVE_INDEX = KERNEL_OUTPUT_NAMES.index("kick_short_reserve")
EXCESS_RESERVE_INDEX = KERNEL_OUTPUT_NAMES.index("kick_excess_reserve")

#: Time-series columns that the kernels record in radians and the wrappers return in
#: degrees (the 2-D kernel's three, then the 3-D kernel's).
DEGREE_SERIES = (
    "gamma",
    "alpha",
    "range_angle",
    "latitude",
    "longitude",
    "azimuth",
    "inertial_flight_path_angle",
    "inertial_azimuth",
)

#: Columns of the recorded time series.
TIMESERIES_NAMES = (
    "t",
    "phase",
    "h",
    "V",
    "gamma",
    "range_angle",
    "mass",
    "alpha",
    "mach",
    "density",
    "q",
    "n_x",
    "n_y",
    "thrust",
    "drag",
)

ST_LIFTOFF = 1
ST_GROUND = 2
ST_STALL = 4
ST_TIMING = 8
ST_MASS = 16
ST_NAN = 32
ST_DIVERGED = 64

#: Bounds beyond which the integration is declared diverged (m, m/s).
H_DIVERGED = 5.0e7
V_DIVERGED = 2.0e4

#: Finite penalty outputs returned when the state becomes non-finite.
PENALTY = np.array([-1.0e6, 0.0, -90.0, 0.0, 1.0e7, 1.0e3, 1.0e3, 10.0, 90.0, 0.0, 0.0, 0.0, 0.0])


@numba.njit(cache=True)
def _locate(grid: np.ndarray, x: float) -> tuple[int, float]:
    """Lower index and weight of ``x`` in an increasing grid, ``x`` clamped to the grid."""
    n = grid.shape[0]
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if grid[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo, (x - grid[lo]) / (grid[lo + 1] - grid[lo])


@numba.njit(cache=True)
def _bilinear(tab: np.ndarray, i: int, wi: float, j: int, wj: float) -> float:
    return (1.0 - wi) * ((1.0 - wj) * tab[i, j] + wj * tab[i, j + 1]) + wi * (
        (1.0 - wj) * tab[i + 1, j] + wj * tab[i + 1, j + 1]
    )


@numba.njit(cache=True)
def _gravity(r: float, model: int) -> float:
    if model == 0:
        return MU_EARTH / (r * r)
    if model == 1:
        return G0
    return 0.0


@numba.njit(cache=True)
def _evaluate(
    t,
    x,
    thrust_vac,
    exit_area,
    mdot,
    alpha_mode,
    hold_gamma,
    config,
    power,
    t_v,
    t_m,
    alpha_max,
    a_m,
    mach_grid,
    alpha_grid,
    cd,
    cl,
    sref,
    atm_model,
    grav_model,
    aero_on,
    deriv,
    steer,
):
    """Forces and state derivatives at one instant.

    ``alpha_mode``: 0 zero, 1 pitch program, 2 level (``gamma_dot = 0``); closed-loop
    guidance (:mod:`slv_mdao.trajectory.guidance`): 3 tangent pitch law
    ``tan theta = steer[0] + steer[1] s + steer[4] s^2``, ``s = (t - steer[2]) / steer[3]``,
    ``alpha = theta - gamma``, ``|alpha|`` limited so that ``T sin(alpha) / (m g0)`` stays
    within ``steer[5]``; 4 the constant command ``steer[0]`` held within ``steer[1]`` and,
    at each instant, the normal-load limit ``steer[5]`` (:func:`stage2_alpha`). Both laws
    work from the navigated state (``steer[6:9]`` added to speed, flight-path angle and
    radius) and are flown about the true velocity (``+ steer[7]``).
    Writes ``deriv`` (5) and returns (alpha, mach, rho, q, n_x, n_y, thrust, drag).
    """
    v = x[0]
    gam = x[1]
    h = x[2]
    m = max(x[4], 1e-6)
    r = max(R_EARTH + h, 0.5 * R_EARTH)
    veff = max(v, 1.0)
    rho, p_a, _tk, a_snd = properties(h, atm_model)
    mach = abs(v) / a_snd
    q = 0.5 * rho * v * v
    g = _gravity(r, grav_model)
    thrust = 0.0
    if power == 1:
        thrust = max(thrust_vac - p_a * exit_area, 0.0)
    im, wm = _locate(mach_grid, mach)
    qs = q * sref[config] if aero_on else 0.0
    cg = np.cos(gam)
    sg = np.sin(gam)

    if alpha_mode == 1:
        alpha = pitch_program(t, t_v, t_m, alpha_max, a_m)
    elif alpha_mode == 2:
        alpha = 0.0
        if thrust > 0.0:
            need = m * (g - v * v / r) * cg
            for _ in range(3):
                ja, wa = _locate(alpha_grid, alpha)
                lift = qs * _bilinear(cl[config], im, wm, ja, wa)
                s = (need - lift) / thrust
                s = min(max(s, -1.0), 1.0)
                alpha = np.arcsin(s)
    elif alpha_mode == 3:
        # the law about the navigated velocity, flown about the true one
        sn = (t - steer[2]) / steer[3]
        alpha = (
            kick_alpha(
                v + steer[6], gam + steer[7], r + steer[8], m, thrust, sn, steer[0], steer[1],
                steer[4], steer[5],
            )
            + steer[7]
        )  # fmt: skip
    elif alpha_mode == 4:
        alpha = stage2_alpha(steer[0], steer[1], thrust, m, steer[5]) + steer[7]
    else:
        alpha = 0.0

    ja, wa = _locate(alpha_grid, alpha)
    lift = qs * _bilinear(cl[config], im, wm, ja, wa)
    drag = qs * _bilinear(cd[config, power], im, wm, ja, wa)
    sa = np.sin(alpha)
    ca = np.cos(alpha)

    deriv[0] = (thrust * ca - drag) / m - g * sg
    if hold_gamma:
        deriv[1] = 0.0
    else:
        deriv[1] = (thrust * sa + lift) / (m * veff) - g * cg / veff + v * cg / r
    deriv[2] = v * sg
    deriv[3] = v * cg / r
    deriv[4] = -mdot if power == 1 else 0.0

    n_x = (thrust + lift * sa - drag * ca) / (m * G0)
    n_y = (thrust * sa + lift) / (m * G0)
    return alpha, mach, rho, q, n_x, n_y, thrust, drag


@numba.njit(cache=True)
def phase_plan(burn: np.ndarray, prop: np.ndarray, gross: np.ndarray, t_v, t_m, t_c1, t_c2, a_m):
    """Clipped timing and per-stage mass flow of the seven phases (both kernels).

    Shared by :func:`simulate_kernel` and the 3-D kernel, so that both fly the same phases.

    Returns (durations (7), tb (3), mdot (3), inert (3), t_v, t_m, status bits).
    """
    status = 0
    tb = np.empty(3)
    mdot = np.empty(3)
    inert = np.empty(3)
    for i in range(3):
        tb[i] = burn[i]
        if not tb[i] > 1e-3:
            tb[i] = 1e-3
            status |= ST_TIMING
        mdot[i] = prop[i] / tb[i]
        inert[i] = gross[i] - prop[i]
        if inert[i] < 0.0 or prop[i] < 0.0:
            status |= ST_MASS
    tv = t_v
    tm = t_m
    if not tv >= 0.0:
        tv = 0.0
        status |= ST_TIMING
    if tv > tb[0]:
        tv = tb[0]
        status |= ST_TIMING
    if not tm >= tv:
        tm = tv
        status |= ST_TIMING
    if tm > tb[0] * (1.0 + 1e-12):
        status |= ST_TIMING
    tm = min(tm, tb[0])
    c1 = t_c1
    c2 = t_c2
    if not c1 >= 0.0:
        c1 = 0.0
        status |= ST_TIMING
    if not c2 >= 0.0:
        c2 = 0.0
        status |= ST_TIMING
    if not a_m > 0.0:
        status |= ST_TIMING
    durations = np.array([tv, tm - tv, tb[0] - tm, c1, tb[1], c2, tb[2]])
    return durations, tb, mdot, inert, tv, tm, status


@numba.njit(cache=True)
def simulate_kernel(
    gross: np.ndarray,
    prop: np.ndarray,
    thrust_vac: np.ndarray,
    burn: np.ndarray,
    exit_area: np.ndarray,
    upper_mass: float,
    fairing_mass: float,
    t_v: float,
    t_m: float,
    t_c1: float,
    t_c2: float,
    alpha_max: float,
    a_m: float,
    mach_grid: np.ndarray,
    alpha_grid: np.ndarray,
    cd: np.ndarray,
    cl: np.ndarray,
    sref: np.ndarray,
    atm_model: int,
    grav_model: int,
    aero_on: bool,
    kick_mode: int,
    fairing_event: int,
    steps: np.ndarray,
    nav: np.ndarray,
    record: bool,
    guidance: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Fly the seven phases and return the summary outputs and, optionally, the time series.

    Parameters
    ----------
    gross, prop, thrust_vac, burn, exit_area : ndarray (3,)
        Per stage: motor total mass (kg), propellant mass (kg), vacuum/effective thrust
        (N), burn time (s), nozzle exit area (m**2).
    upper_mass, fairing_mass : float
        Mass carried to orbit (payload + modules, kg) and fairing mass (kg).
    t_v, t_m, t_c1, t_c2 : float
        End of vertical rise, end of pitch-over (from lift-off), coast 1 and coast 2
        durations (s).
    alpha_max : float
        Largest |alpha| of the pitch-over (rad, positive).
    a_m : float
        Launch manoeuvre parameter (-).
    mach_grid, alpha_grid : ndarray
        Table grids, Mach (-) and angle of attack (rad), increasing, >= 2 points each.
    cd : ndarray (3, 2, n_mach, n_alpha)
        Drag coefficient per configuration and power state (0 coast, 1 firing).
    cl : ndarray (3, n_mach, n_alpha)
        Lift coefficient per configuration.
    sref : ndarray (3,)
        Reference area per configuration (m**2).
    atm_model, grav_model, kick_mode, fairing_event : int
        Codes of ``MODEL_CODES``, ``GRAVITY_CODES``, ``KICK_CODES``, ``FAIRING_CODES``.
    aero_on : bool
        Aerodynamic forces on/off.
    steps : ndarray (7,) of int
        RK4 steps per phase.
    nav : ndarray (3,)
        Navigation errors of the guidance (speed m/s, flight-path angle rad, altitude m):
        the guided laws work from the state plus these, the vehicle flies the true one
        (the attitude the guidance commands about its navigated velocity is flown about the
        true velocity, off by the flight-path angle error). Zeros: the true state.
    record : bool
        Return the time series (else an empty (0, 15) array).
    guidance : ndarray (G_SIZE,)
        Guidance parameters (layout ``G_*`` of :mod:`slv_mdao.trajectory.guidance`);
        ``guidance[G_MODE] == 0`` flies the paper's open-loop programme, bit for bit as
        without guidance; 1 the closed-loop stage-2 steering, stage-3 ignition at the
        predicted apogee and stage-3 linear-tangent steering with energy management.

    Returns
    -------
    out : ndarray (N_OUTPUTS,)
        Values in the order of ``KERNEL_OUTPUT_NAMES`` (SI, angles in degrees).
    ts : ndarray (n, 15)
        Time series at the start of every phase and after every step, columns
        ``TIMESERIES_NAMES`` (angles in radians).
    """
    status = 0
    nrow = 0
    for k in range(7):
        nrow += max(steps[k], 1) + 1
    ts = np.zeros((nrow if record else 0, 15))

    durations, tb, mdot, inert, tv, tm, plan_status = phase_plan(
        burn, prop, gross, t_v, t_m, t_c1, t_c2, a_m
    )
    status |= plan_status
    stage_of = np.array([0, 0, 0, -1, 1, -1, 2])
    mode_of = np.array([0, 1, 0, 0, 0, 0, 2 if kick_mode == 0 else 0])

    m0 = gross[0] + gross[1] + gross[2] + upper_mass + fairing_mass
    if not m0 > 0.0:
        status |= ST_MASS
    x = np.array([0.0, 0.5 * np.pi, 0.0, 0.0, m0])
    config = 0
    t = 0.0

    _rho0, p0, _t0, _a0 = properties(0.0, atm_model)
    grav0 = _gravity(R_EARTH, grav_model)
    t1_sl = max(thrust_vac[0] - p0 * exit_area[0], 0.0)
    liftoff_tw = t1_sl / (max(m0, 1e-6) * G0)
    if t1_sl <= max(m0, 1e-6) * grav0:
        status |= ST_LIFTOFF
    stage3_tw = 0.0

    qmax = 0.0
    nxmax = -1e300
    nymax = 0.0
    trans_alpha = 0.0
    po_mach = 0.0

    K = np.empty((4, 5))  # RK4 stage derivatives
    xs = np.empty(5)
    guided, steer = steering_state(guidance, nav)  # the guided laws' steering (_evaluate)
    law = np.zeros(3)  # tangent-law parameters of the kick
    nlaw = 3  # kick constraints: 3 (gamma, energy, radius), 2 (gamma, energy), 1 (gamma)
    kick_level = False  # closed-loop kick fallen back on the 'level' law
    row = 0
    crashed = False
    for ph in range(7):
        # --- events at the start of the phase -----------------------------------------
        if ph == 3:
            x[4] -= inert[0]
            config = 1
            if fairing_event == 0:
                x[4] -= fairing_mass
                config = 2
        elif ph == 5:
            x[4] -= inert[1]
            if fairing_event == 1:
                x[4] -= fairing_mass
                config = 2
        elif ph == 6 and fairing_event == 2:
            x[4] -= fairing_mass
            config = 2
        if ph >= 3 and not x[4] > 0.0:
            status |= ST_MASS

        st = stage_of[ph]
        power = 1 if st >= 0 else 0
        tvac = thrust_vac[st] if st >= 0 else 0.0
        ae = exit_area[st] if st >= 0 else 0.0
        md = mdot[st] if st >= 0 else 0.0
        amode = mode_of[ph]
        hold = ph == 0
        n = max(steps[ph], 1)
        if guided:
            amode = start_guided_phase(ph, amode, guidance, steer, law)
            if ph == 5 and not crashed:  # event-based ignition at the predicted apogee
                durations[5] = ignition_coast(
                    R_EARTH + x[2], x[0], x[1], guidance, steer, tb[2], durations[5]
                )
        dt = durations[ph] / n

        for k in range(n + 1):
            if guided and not crashed and (ph == 4 or ph == 6):
                nlaw, kick_level = update_steering(
                    ph, k, n, dt, t, x[0] + steer[6], x[1] + steer[7], R_EARTH + x[2] + steer[8],
                    x[4], tvac, md, guidance, steer, law, nlaw, kick_level,
                )  # fmt: skip
                if kick_level and ph == 6:
                    amode = 2
            alpha, mach, rho, q, n_x, n_y, thr, drag = _evaluate(
                t,
                x,
                tvac,
                ae,
                md,
                amode,
                hold,
                config,
                power,
                tv,
                tm,
                alpha_max,
                a_m,
                mach_grid,
                alpha_grid,
                cd,
                cl,
                sref,
                atm_model,
                grav_model,
                aero_on,
                K[0],
                steer,
            )
            # --- node bookkeeping ------------------------------------------------------
            if ph == 6 and k == 0:
                stage3_tw = thr / (max(x[4], 1e-6) * G0)
            if q > qmax:
                qmax = q
            if n_x > nxmax:
                nxmax = n_x
            if abs(n_y) > nymax:
                nymax = abs(n_y)
            if 0.8 <= mach <= 1.3 and abs(alpha) > trans_alpha:
                trans_alpha = abs(alpha)
            if t > 0.0 and not crashed:
                # a lost flight is frozen at rest on the ground (h = 0, V = 0, gamma = -90 deg)
                lost = True
                if not (np.isfinite(x[0]) and np.isfinite(x[1]) and np.isfinite(x[2])):
                    status |= ST_NAN
                elif x[2] < 0.0:
                    status |= ST_GROUND
                elif ph >= 1 and x[0] < 1.0:
                    status |= ST_STALL
                elif abs(x[1]) > np.pi or x[2] > H_DIVERGED or x[0] > V_DIVERGED:
                    status |= ST_DIVERGED
                else:
                    lost = False
                if lost:
                    crashed = True
                    x[0] = 0.0
                    x[1] = -0.5 * np.pi
                    x[2] = 0.0
            if record:
                ts[row, 0] = t
                ts[row, 1] = ph
                ts[row, 2] = x[2]
                ts[row, 3] = x[0]
                ts[row, 4] = x[1]
                ts[row, 5] = x[3]
                ts[row, 6] = x[4]
                ts[row, 7] = alpha
                ts[row, 8] = mach
                ts[row, 9] = rho
                ts[row, 10] = q
                ts[row, 11] = n_x
                ts[row, 12] = n_y
                ts[row, 13] = thr
                ts[row, 14] = drag
                row += 1
            if k == n:
                if ph == 1:
                    po_mach = mach
                break
            # --- RK4 step: stages 2 to 4 (stage 1 is the node evaluation above) --------
            for stage in range(1, 4):
                c = 1.0 if stage == 3 else 0.5
                for j in range(5):
                    xs[j] = x[j] + c * dt * K[stage - 1, j]
                _evaluate(
                    t + c * dt,
                    xs,
                    tvac,
                    ae,
                    md,
                    amode,
                    hold,
                    config,
                    power,
                    tv,
                    tm,
                    alpha_max,
                    a_m,
                    mach_grid,
                    alpha_grid,
                    cd,
                    cl,
                    sref,
                    atm_model,
                    grav_model,
                    aero_on,
                    K[stage],
                    steer,
                )
            if not crashed:
                for j in range(5):
                    x[j] += dt / 6.0 * (K[0, j] + 2.0 * K[1, j] + 2.0 * K[2, j] + K[3, j])
            t += dt

    out = np.empty(N_OUTPUTS)
    out[0] = x[2]
    out[1] = x[0]
    out[2] = np.degrees(x[1])
    out[3] = R_EARTH * x[3]
    out[4] = qmax
    out[5] = nxmax
    out[6] = nymax
    out[7] = po_mach
    out[8] = np.degrees(trans_alpha)
    out[9] = liftoff_tw
    out[10] = stage3_tw
    out[11] = x[4]
    finite = (status & ST_NAN) == 0
    for j in range(12):
        if not np.isfinite(out[j]):
            finite = False
    if not finite:
        status |= ST_NAN
        for j in range(12):
            out[j] = PENALTY[j]
    out[STATUS_INDEX] = status
    out[SHORT_RESERVE_INDEX] = steer[STEER_SHORT_RESERVE]
    out[EXCESS_RESERVE_INDEX] = steer[STEER_EXCESS_RESERVE]
    return out, ts


# Scalar inputs: name -> (default, units, desc). Defaults are the paper's Table 6 point.
_STAGE_DEFAULTS = {
    1: (16779.0, 15000.0, 469054.0, 74.0),
    2: (5607.0, 5080.0, 220345.0, 64.0),
    3: (893.6, 762.1, 33820.0, 60.9),
}
SCALAR_INPUTS: dict[str, tuple[float, str | None, str]] = {}
for _i, (_mg, _mp, _th, _tb) in _STAGE_DEFAULTS.items():
    SCALAR_INPUTS.update(
        {
            f"stage{_i}_gross_mass": (_mg, "kg", f"stage-{_i} motor total mass (grain + inert)"),
            f"stage{_i}_propellant_mass": (_mp, "kg", f"stage-{_i} propellant (grain) mass"),
            f"stage{_i}_thrust": (_th, "N", f"stage-{_i} vacuum (or catalog effective) thrust"),
            f"stage{_i}_burn_time": (_tb, "s", f"stage-{_i} burn time"),
            f"stage{_i}_exit_area": (
                0.0,
                "m**2",
                f"stage-{_i} nozzle exit area (thrust = vacuum thrust - p_a * exit area)",
            ),
        }
    )
SCALAR_INPUTS.update(
    {
        "upper_mass": (200.0, "kg", "payload + instrument + deployment modules, carried to orbit"),
        "fairing_mass": (50.0, "kg", "payload fairing mass"),
        "vertical_time": (3.01, "s", "end of the vertical rise t_v (from lift-off)"),
        "pitchover_end_time": (21.57, "s", "end of the pitch-over t_m (from lift-off)"),
        "coast1_time": (4.46, "s", "coast between stage-1 burnout and stage-2 ignition"),
        "coast2_time": (372.61, "s", "coast between stage-2 burnout and stage-3 ignition"),
        "alpha_max": (5.731, "deg", "largest |angle of attack| of the pitch-over (positive)"),
        "maneuver_param": (0.319, None, "launch manoeuvre parameter a_m (Eq. 26)"),
    }
)
# Dispersion inputs of a Monte Carlo analysis (slv_mdao.data.dispersions): factors of
# nominal value 1 and offsets of nominal value 0, which leave the nominal flight unchanged.
SCALAR_INPUTS.update(
    {d.input: (d.nominal, d.units, f"dispersion {d.kind}: {d.desc}") for d in DISPERSIONS}
)


def _check_choice(name: str, value: str, choices: Mapping[str, int]) -> int:
    if value not in choices:
        raise ValueError(f"{name}={value!r}: choose from {sorted(choices)}")
    return choices[value]


def _scalar(value: Any) -> float:
    """A scalar input as a Python float: a number, or the first entry of an array."""
    if type(value) is np.ndarray and value.size == 1:
        return float(value.item())  # an ndarray view of one entry: no array round trip
    if isinstance(value, (int, float)):
        return float(value)
    return float(np.asarray(value).ravel()[0])


#: The option-only arguments of the kernel, built once per distinct set of options.
_OPTION_ARGUMENTS: dict[tuple, tuple] = {}


def _option_arguments(
    mach: Sequence[float],
    alpha_deg: Sequence[float],
    atmosphere: str,
    gravity: str,
    aerodynamics: bool,
    kick_steering: str,
    fairing_jettison: str,
    steps: Sequence[int],
) -> tuple:
    """(Mach grid, alpha grid in rad, model codes, steps): what depends on options only."""
    key = (
        tuple(np.ravel(mach).tolist()),
        tuple(np.ravel(alpha_deg).tolist()),
        atmosphere,
        gravity,
        bool(aerodynamics),
        kick_steering,
        fairing_jettison,
        tuple(np.ravel(steps).tolist()),
    )
    known = _OPTION_ARGUMENTS.get(key)
    if known is not None:
        return known
    steps_arr = np.asarray(steps, dtype=np.int64)
    if steps_arr.shape != (7,):
        raise ValueError("steps must hold 7 integers (one per phase)")
    mach_grid = np.ascontiguousarray(mach, dtype=float)
    alpha_grid = np.radians(np.ascontiguousarray(alpha_deg, dtype=float))
    # shared by every call with these options (the kernels only read them); writeable, as
    # before, so that the compiled kernels keep their one signature
    known = (
        mach_grid,
        alpha_grid,
        _check_choice("atmosphere", atmosphere, MODEL_CODES),
        _check_choice("gravity", gravity, GRAVITY_CODES),
        bool(aerodynamics),
        _check_choice("kick_steering", kick_steering, KICK_CODES),
        _check_choice("fairing_jettison", fairing_jettison, FAIRING_CODES),
        steps_arr,
    )
    if len(_OPTION_ARGUMENTS) > 64:  # a study of many grids: keep the cache small
        _OPTION_ARGUMENTS.clear()
    _OPTION_ARGUMENTS[key] = known
    return known


def kernel_arguments(
    inputs: Mapping[str, Any],
    mach: Sequence[float],
    alpha_deg: Sequence[float],
    atmosphere: str,
    gravity: str,
    aerodynamics: bool,
    kick_steering: str,
    fairing_jettison: str,
    steps: Sequence[int],
) -> tuple:
    """The arguments of :func:`simulate_kernel` before ``record``, from named inputs.

    Shared by :func:`simulate` and the 3-D kernel's wrapper
    (:func:`slv_mdao.trajectory.kernel3d.simulate3d`), whose compiled kernel takes the same
    leading arguments. Parameters as :func:`simulate`.
    """
    get = inputs.get
    val = {k: _scalar(get(k, d[0])) for k, d in SCALAR_INPUTS.items()}
    mach_grid, alpha_grid, atm, grav, aero, kick, fairing, steps_arr = _option_arguments(
        mach, alpha_deg, atmosphere, gravity, aerodynamics, kick_steering, fairing_jettison, steps
    )
    nm, na = mach_grid.size, alpha_grid.size
    cd = np.ascontiguousarray(np.asarray(inputs["CD"], dtype=float).reshape(3, 2, nm, na))
    cl = np.ascontiguousarray(np.asarray(inputs["CL"], dtype=float).reshape(3, nm, na))
    sref = np.ascontiguousarray(np.asarray(inputs["reference_area"], dtype=float).reshape(3))

    gross, prop, thrust, burn = _dispersed_stages(val)
    if val["drag_coefficient_factor"] != 1.0:
        cd = cd * val["drag_coefficient_factor"]
    if val["lift_slope_factor"] != 1.0:
        cl = cl * val["lift_slope_factor"]
    if val["density_factor"] != 1.0:
        # the forces are q S C with q = rho V^2 / 2: a density bias f is the reference
        # area times f (the dynamic-pressure output is scaled back by dispersed_outputs)
        sref = sref * val["density_factor"]

    return (
        gross,
        prop,
        thrust,
        burn,
        np.array([val["stage1_exit_area"], val["stage2_exit_area"], val["stage3_exit_area"]]),
        val["upper_mass"],
        val["fairing_mass"],
        val["vertical_time"] + val["vertical_time_offset"],
        val["pitchover_end_time"] + val["pitchover_end_time_offset"],
        val["coast1_time"] + val["coast1_time_offset"],
        val["coast2_time"] + val["coast2_time_offset"],
        np.radians(val["alpha_max"]),
        val["maneuver_param"],
        mach_grid,
        alpha_grid,
        cd,
        cl,
        sref,
        atm,
        grav,
        aero,
        kick,
        fairing,
        steps_arr,
        _navigation(val),
    )


def _navigation(val: Mapping[str, Any]) -> np.ndarray:
    """The navigation errors the guidance sees (speed m/s, flight-path angle rad, altitude m).

    ``(3,)`` of one design's inputs, ``(n, 3)`` of a population's (columns); zeros give the
    guidance the true state bit for bit (``x + 0.0 == x``).
    """
    return np.ascontiguousarray(
        np.stack(
            [
                np.asarray(val["navigation_velocity_error"], dtype=float),
                np.radians(np.asarray(val["navigation_flight_path_angle_error"], dtype=float)),
                np.asarray(val["navigation_altitude_error"], dtype=float),
            ],
            -1,
        )
    )


def _dispersed_stages(val: Mapping[str, float]) -> tuple[np.ndarray, ...]:
    """Flown gross and propellant masses, thrust and burn time of the three stages.

    The dispersion factors of :mod:`slv_mdao.data.dispersions`: thrust
    ``T f_isp f_mp f_T / f_tb``, burn time ``t_b f_tb / f_T``, propellant ``m_p f_mp``,
    gross mass ``m_g + (f_i - 1)(m_g - m_p) + (f_mp - 1) m_p``. The kernels burn the
    propellant at ``m_p / t_b``, so the delivered specific impulse
    ``T t_b / (m_p g0)`` is the nominal one times ``f_isp`` whatever the other factors:
    the total impulse is ``I_sp g0 m_p`` of the flown propellant. All factors 1 give the
    nominal numbers bit for bit. Evaluated in Python floats (the same IEEE operations as numpy's),
    each result an array of the three stages.
    """
    gross, prop, thrust, burn = [], [], [], []
    for i in (1, 2, 3):
        s = f"stage{i}_"
        m_g, m_p = val[s + "gross_mass"], val[s + "propellant_mass"]
        f_t, f_mp = val[s + "thrust_factor"], val[s + "propellant_mass_factor"]
        f_tb = val[s + "burn_time_factor"]
        thrust.append(val[s + "thrust"] * val[s + "isp_factor"] * f_mp * f_t / f_tb)
        burn.append(val[s + "burn_time"] * f_tb / f_t)
        gross.append(m_g + (val[s + "inert_mass_factor"] - 1.0) * (m_g - m_p) + (f_mp - 1.0) * m_p)
        prop.append(m_p * f_mp)
    return np.array(gross), np.array(prop), np.array(thrust), np.array(burn)


def dispersed_outputs(outputs: dict[str, float], inputs: Mapping[str, Any]) -> dict[str, float]:
    """Scale the dynamic pressure of a flight by its density factor (both kernels).

    The kernels fly a density bias ``f`` as the reference area times ``f``
    (:func:`kernel_arguments`), which gives the forces exactly; the largest dynamic
    pressure is then ``f`` times the kernel's (``f`` is constant over the flight).
    """
    f = _scalar(inputs.get("density_factor", 1.0))
    if f != 1.0:
        outputs["max_dynamic_pressure"] *= f
    return outputs


def dispersed_series(series: dict[str, np.ndarray], inputs: Mapping[str, Any]) -> None:
    """Scale the density and dynamic-pressure columns of a time series by the density factor."""
    f = float(np.asarray(inputs.get("density_factor", 1.0)).ravel()[0])
    if f != 1.0:
        for name in ("density", "q"):
            if name in series:
                series[name] = series[name] * f


def simulate(
    inputs: Mapping[str, Any],
    *,
    mach: Sequence[float] = DEFAULT_MACH,
    alpha_deg: Sequence[float] = DEFAULT_ALPHA_DEG,
    atmosphere: str = "us1976",
    gravity: str = "inverse_square",
    aerodynamics: bool = True,
    kick_steering: str = "level",
    fairing_jettison: str = "stage2_separation",
    steps: Sequence[int] = DEFAULT_STEPS,
    record: bool = False,
    guidance: Mapping[str, Any] | None = None,
) -> tuple[dict[str, float], dict[str, np.ndarray] | None]:
    """Fly one trajectory from a mapping of the component's inputs (SI, degrees).

    Parameters
    ----------
    inputs
        Values keyed like the :class:`TrajectoryComp` inputs; scalar inputs that are
        missing take the component defaults (Table 6 point); ``CD``, ``CL`` and
        ``reference_area`` are required.
    mach, alpha_deg, atmosphere, gravity, aerodynamics, kick_steering, fairing_jettison, steps
        Model choices, as the component options.
    record
        Also return the time series.
    guidance
        ``[guidance]`` of the case with the target altitude
        (:func:`slv_mdao.trajectory.guidance.guidance_vector`); None or 'open_loop': the
        paper's programme.

    Returns
    -------
    outputs
        Dict keyed by the component's output names.
    timeseries
        ``None`` unless ``record``; else a dict of arrays keyed by ``TIMESERIES_NAMES``
        (``gamma``, ``alpha`` and ``range_angle`` in degrees, the rest SI).
    """
    out, ts = simulate_kernel(
        *kernel_arguments(
            inputs,
            mach,
            alpha_deg,
            atmosphere,
            gravity,
            aerodynamics,
            kick_steering,
            fairing_jettison,
            steps,
        ),
        bool(record),
        guidance_vector(guidance),
    )
    outputs = dispersed_outputs(dict(zip(KERNEL_OUTPUT_NAMES, out.tolist(), strict=True)), inputs)
    series = series_of(ts, inputs) if record else None
    return outputs, series


# --- a population of designs (n_designs > 1) -------------------------------------------

#: Positions, in :func:`kernel_arguments`'s tuple, of the arguments that are per design in
#: a batch (:func:`batch_kernel_arguments`: a leading design axis); the others (the grids,
#: the model codes and the steps) are shared by every design.
PER_DESIGN_ARGUMENTS = (*range(13), 15, 16, 17, 24)


def _column(inputs: Mapping[str, Any], name: str, n_designs: int) -> np.ndarray:
    """Input ``name`` of every design as a float array (n,), its default when missing."""
    if name not in inputs:
        return np.full(n_designs, SCALAR_INPUTS[name][0])
    return np.asarray(inputs[name], dtype=float).reshape(n_designs)


def batch_kernel_arguments(
    inputs: Mapping[str, Any],
    n_designs: int,
    mach: Sequence[float],
    alpha_deg: Sequence[float],
    atmosphere: str,
    gravity: str,
    aerodynamics: bool,
    kick_steering: str,
    fairing_jettison: str,
    steps: Sequence[int],
) -> tuple:
    """:func:`kernel_arguments` of ``n_designs`` designs at once (the batch kernels').

    Parameters
    ----------
    inputs
        Per-design values keyed like :func:`kernel_arguments`'s: a scalar input as
        ``(n,)``, ``CD`` as ``(n, 3, 2, n_mach, n_alpha)``, ``CL`` as
        ``(n, 3, n_mach, n_alpha)``, ``reference_area`` as ``(n, 3)`` (any shape of that
        size); missing scalars take their defaults.
    n_designs
        Number of designs ``n``.
    mach, alpha_deg, atmosphere, gravity, aerodynamics, kick_steering, fairing_jettison, steps
        As :func:`simulate`.

    Returns
    -------
    tuple
        The arguments of :func:`simulate_kernel_batch` before ``record``: those of
        :data:`PER_DESIGN_ARGUMENTS` with a leading design axis (C-contiguous), row ``i``
        equal bit for bit to :func:`kernel_arguments` of design ``i`` (the same IEEE
        operations, element by element), the others shared.
    """
    n = int(n_designs)
    val = {k: _column(inputs, k, n) for k in SCALAR_INPUTS}
    mach_grid, alpha_grid, atm, grav, aero, kick, fairing, steps_arr = _option_arguments(
        mach, alpha_deg, atmosphere, gravity, aerodynamics, kick_steering, fairing_jettison, steps
    )
    nm, na = mach_grid.size, alpha_grid.size
    cd = np.ascontiguousarray(np.asarray(inputs["CD"], dtype=float).reshape(n, 3, 2, nm, na))
    cl = np.ascontiguousarray(np.asarray(inputs["CL"], dtype=float).reshape(n, 3, nm, na))
    sref = np.ascontiguousarray(np.asarray(inputs["reference_area"], dtype=float).reshape(n, 3))
    # the factors scale every design's table (a factor of 1 leaves a row unchanged, exactly)
    f_cd, f_cl, f_rho = (
        val["drag_coefficient_factor"],
        val["lift_slope_factor"],
        val["density_factor"],
    )
    if np.any(f_cd != 1.0):
        cd = cd * f_cd[:, None, None, None, None]
    if np.any(f_cl != 1.0):
        cl = cl * f_cl[:, None, None, None]
    if np.any(f_rho != 1.0):
        sref = sref * f_rho[:, None]
    gross, prop, thrust, burn = _dispersed_stages(val)
    return (
        np.ascontiguousarray(gross.T),
        np.ascontiguousarray(prop.T),
        np.ascontiguousarray(thrust.T),
        np.ascontiguousarray(burn.T),
        np.ascontiguousarray(
            np.stack([val["stage1_exit_area"], val["stage2_exit_area"], val["stage3_exit_area"]], 1)
        ),
        val["upper_mass"],
        val["fairing_mass"],
        val["vertical_time"] + val["vertical_time_offset"],
        val["pitchover_end_time"] + val["pitchover_end_time_offset"],
        val["coast1_time"] + val["coast1_time_offset"],
        val["coast2_time"] + val["coast2_time_offset"],
        np.radians(val["alpha_max"]),
        val["maneuver_param"],
        mach_grid,
        alpha_grid,
        cd,
        cl,
        sref,
        atm,
        grav,
        aero,
        kick,
        fairing,
        steps_arr,
        _navigation(val),
    )


def select_designs(arguments: tuple, index: np.ndarray) -> tuple:
    """The batch arguments of the designs ``index`` only (the shared ones as they are)."""
    return tuple(
        np.ascontiguousarray(a[index]) if k in PER_DESIGN_ARGUMENTS else a
        for k, a in enumerate(arguments)
    )


@numba.njit(cache=True, parallel=True)
def simulate_kernel_batch(
    gross: np.ndarray,
    prop: np.ndarray,
    thrust_vac: np.ndarray,
    burn: np.ndarray,
    exit_area: np.ndarray,
    upper_mass: np.ndarray,
    fairing_mass: np.ndarray,
    t_v: np.ndarray,
    t_m: np.ndarray,
    t_c1: np.ndarray,
    t_c2: np.ndarray,
    alpha_max: np.ndarray,
    a_m: np.ndarray,
    mach_grid: np.ndarray,
    alpha_grid: np.ndarray,
    cd: np.ndarray,
    cl: np.ndarray,
    sref: np.ndarray,
    atm_model: int,
    grav_model: int,
    aero_on: bool,
    kick_mode: int,
    fairing_event: int,
    steps: np.ndarray,
    nav: np.ndarray,
    record: bool,
    guidance: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`simulate_kernel` of ``n`` independent designs, spread over the cores.

    A ``numba.prange`` loop over the designs, each flown by :func:`simulate_kernel` itself
    (the same compiled code and the same operations, so every row is bit for bit the
    single-design flight). The per-design arguments carry a leading axis of ``n``
    (``gross`` ``(n, 3)``, ``upper_mass`` ``(n,)``, ``cd`` ``(n, 3, 2, n_mach, n_alpha)``,
    ...); the grids, model codes, steps, ``record`` and the guidance vector are shared.
    A design that fails is flagged in its own row's status (the kernel never raises).

    Returns
    -------
    out : ndarray (n, N_OUTPUTS)
        Row ``i``: design ``i``'s outputs in the order of ``KERNEL_OUTPUT_NAMES``.
    ts : ndarray (n, rows, 15)
        Design ``i``'s time series (``rows = 0`` unless ``record``).
    """
    n = gross.shape[0]
    nrow = 0
    for k in range(7):
        nrow += max(steps[k], 1) + 1
    out = np.empty((n, N_OUTPUTS))
    ts = np.zeros((n, nrow if record else 0, 15))
    for i in numba.prange(n):
        o, s = simulate_kernel(
            gross[i], prop[i], thrust_vac[i], burn[i], exit_area[i], upper_mass[i],
            fairing_mass[i], t_v[i], t_m[i], t_c1[i], t_c2[i], alpha_max[i], a_m[i],
            mach_grid, alpha_grid, cd[i], cl[i], sref[i], atm_model, grav_model, aero_on,
            kick_mode, fairing_event, steps, nav[i], record, guidance,
        )  # fmt: skip
        out[i] = o
        if record:
            ts[i] = s
    return out, ts


def batch_density_factor(inputs: Mapping[str, Any], n_designs: int) -> np.ndarray:
    """Density factor of every design (n,): :func:`dispersed_outputs`' scale, per row.

    The batch multiplies every row by its factor (a factor of 1 leaves it unchanged,
    exactly, as :func:`dispersed_outputs` leaves it).
    """
    return _column(inputs, "density_factor", int(n_designs))


def simulate_batch(
    inputs: Mapping[str, Any],
    n_designs: int,
    *,
    mach: Sequence[float] = DEFAULT_MACH,
    alpha_deg: Sequence[float] = DEFAULT_ALPHA_DEG,
    atmosphere: str = "us1976",
    gravity: str = "inverse_square",
    aerodynamics: bool = True,
    kick_steering: str = "level",
    fairing_jettison: str = "stage2_separation",
    steps: Sequence[int] = DEFAULT_STEPS,
    record: bool = False,
    guidance: Mapping[str, Any] | None = None,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Fly ``n_designs`` trajectories at once (:func:`simulate_kernel_batch`).

    Parameters
    ----------
    inputs
        Per-design values (:func:`batch_kernel_arguments`).
    n_designs
        Number of designs ``n``.
    mach, alpha_deg, atmosphere, gravity, aerodynamics, kick_steering, fairing_jettison, steps,
    record, guidance
        As :func:`simulate` (shared by every design).

    Returns
    -------
    outputs
        Output name -> ``(n,)`` array; entry ``i`` is :func:`simulate` of design ``i``.
    ts
        The kernel's raw time series ``(n, rows, 15)`` (angles in radians; ``rows = 0``
        unless ``record``); :func:`series_of` turns design ``i``'s into :func:`simulate`'s
        dict.
    """
    out, ts = threaded(n_designs, simulate_kernel_batch)(
        *batch_kernel_arguments(
            inputs,
            n_designs,
            mach,
            alpha_deg,
            atmosphere,
            gravity,
            aerodynamics,
            kick_steering,
            fairing_jettison,
            steps,
        ),
        bool(record),
        guidance_vector(guidance),
    )
    out[:, OUTPUT_NAMES.index("max_dynamic_pressure")] *= batch_density_factor(inputs, n_designs)
    return {name: out[:, j].copy() for j, name in enumerate(KERNEL_OUTPUT_NAMES)}, ts


def series_of(
    ts: np.ndarray, inputs: Mapping[str, Any], names: Sequence[str] = TIMESERIES_NAMES
) -> dict[str, np.ndarray]:
    """A kernel's raw time series (rows, columns ``names``) as :func:`simulate`'s dict.

    The angles (every name in :data:`DEGREE_SERIES`) in degrees, the density and dynamic
    pressure scaled by the density factor of ``inputs`` (:func:`dispersed_series`).
    """
    series = {name: ts[:, j].copy() for j, name in enumerate(names)}
    for name in DEGREE_SERIES:
        if name in series:
            series[name] = np.degrees(series[name])
    dispersed_series(series, inputs)
    return series


def write_timeseries_csv(path: str, ts: Mapping[str, np.ndarray]) -> None:
    """Write a time series dict (from :func:`simulate` or ``timeseries``) as CSV."""
    names = list(ts)
    data = np.column_stack([np.asarray(ts[n], dtype=float) for n in names])
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(names)
        writer.writerows(data.tolist())
