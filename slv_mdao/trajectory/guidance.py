r"""Closed-loop ascent guidance: plain numba functions (no OpenMDAO).

The open-loop flight (:mod:`slv_mdao.trajectory.kernel`) flies the paper's programme: a
gravity turn for stage 2, a fixed coast-2 time, and a kick that holds the flight-path
angle. Every dispersion of stages 1 and 2 then reaches orbit as it is. The closed-loop
mode (``[guidance] mode = "closed_loop"``, ``docs/trajectory.md`` "Closed-loop
guidance") does what the all-solid launchers do (Pegasus User's Guide, Orbital Sciences,
Release 7.0, 2010, section 2 "Pegasus description: avionics, guidance"; Minotaur I User's
Guide, Orbital Sciences, Release 3.0, 2015; Morita et al., "Epsilon launch vehicle",
the Epsilon User's Manual, JAXA, 2018): it guides the upper stages from the flown state,
with the state known exactly or with the navigation errors of the dispersions (constant
biases of the navigated speed, flight-path angle and radius, which the kernels add to the
state the laws see; :mod:`slv_mdao.data.dispersions`) and the flown motors known
(their thrust and mass flow, as a guidance that measures the sensed acceleration would
estimate them; an upper bound on what real guidance achieves).

Three laws, each re-solved in flight from the current state:

1. **Stage-2 apogee targeting** (predictor-corrector on the angle of attack). During the
   stage-2 burn the commanded angle of attack is a constant ``alpha_2`` over the rest of
   the burn, re-solved every ``update_steps`` RK4 steps so that the two-body apoapsis of
   the predicted burnout state is the target radius ``r_T``:

   .. math::  r_a(\alpha_2) = a (1 + e) = r_T, \qquad
              \alpha(t) = \operatorname{clip}(\alpha_2, \pm\alpha_{2,max}(t)),

   ``alpha_2,max(t)`` the smaller of ``stage2_alpha_limit`` and the attitude whose thrust
   normal to the velocity is ``kick_normal_load`` at the mass of that instant
   (:func:`stage2_alpha`; the mass falls through the burn, so the early burn steers
   harder than the burnout mass would allow, for the same load),

   the burnout state predicted by integrating the rest of the burn in vacuum with the
   flown thrust and mass flow (:func:`predict_burn`, the kernel's equations of motion
   without aerodynamics, RK4 in at most ``prediction_steps`` steps: the vacuum burn is
   smooth, so ten steps predict it to millimetres per second, a sixth of the steps of
   the flight's own 60), the root by Newton's method with a finite-difference
   slope.
2. **Event-based stage-3 ignition.** At stage-2 separation the coast is the two-body
   time to apoapsis of the flown state (:func:`time_to_apoapsis`, Kepler's equation)
   minus ``ignition_lead`` times the stage-3 burn time (0: ignition at the predicted
   apogee; 0.5: the burn centred on it), not the design's fixed coast time.
3. **Stage-3 steering with energy management** (predictor-corrector on the pitch
   attitude). A solid motor cannot be shut down, so the excess impulse is spent by
   steering the thrust off the velocity direction ("energy management", the Pegasus and
   Minotaur user's guides). The angle of attack (:func:`kick_alpha`) is

   .. math::  \alpha = L \tanh\left(\operatorname{artanh}(\alpha_{hold} / L)
              + p_0 + p_1 s + p_2 s^2\right), \quad s = (t - t_k) / t_{go},

   about the attitude that holds the flight-path angle in vacuum,
   ``sin(alpha_hold) = m (g - V^2 / r) cos(gamma) / T`` (the open loop's 'level' law),
   smoothly saturated at the attitude ``L`` whose thrust normal to the velocity is the
   load factor ``kick_normal_load`` (:func:`alpha_limit`). The parameters are re-solved
   at ``t_k`` every ``update_steps`` steps by Newton's method so that the predicted
   burnout has zero radial speed, the target's specific orbital energy and, if it can,
   the target radius:

   .. math::  V_f \sin\gamma_f = 0, \qquad \frac{V_f^2}{2} - \frac{\mu}{r_f}
              = -\frac{\mu}{2 a_T}, \qquad r_f = r_T.

   The linear tangent law of the minimum-time problem (Bryson & Ho, *Applied Optimal
   Control*, 1975, section 2.7, ``tan theta = tan theta_0 - c t``) is the classical
   steering of this kind; this law is built around the holding attitude so that the load
   limit is imposed smoothly. Fallbacks, in order: the radius let float (``p2 = 0``);
   that law bracketed (:func:`solve_kick_bracketed`), which also tells a motor short of
   the target's energy (it flies 'level', the most energy) from an excess beyond the
   load limit (the most the limit lets the motor waste: ``|p0|`` large, ``p1`` the
   switch from one side of the holding attitude to the other, ``gamma_f = 0`` alone). A
   later solution that fails keeps the last law.

4. **Energy reserves.** At the stage-3 ignition the kernels also predict the two ends of
   what the kick can reach, 'level' (the most energy) and the most-waste law, and return
   how far each is from the target's energy, as speeds (:func:`kick_reserves`): the
   impulse the stage may lack, and the impulse it may have too much, for the kick still
   to reach the target's energy. The constraints G1 and G2 (``[guidance]
   energy_reserve``, :mod:`slv_mdao.data.constraints`) keep both above a reserve in the
   deterministic design, the flight-performance reserve of a motor that burns to
   depletion.

Both kernels fly these laws through :func:`update_steering`: the 2-D kernel from its own
state, the 3-D kernel over the rotating Earth (:mod:`slv_mdao.trajectory.kernel3d`) from the
*inertial* speed and flight-path angle, which is what the vacuum two-body predictions need
(the prediction is planar: it steers in the launch plane, whose inclination the launch
azimuth sets, and neglects J2 over a burn and a coast).

Units SI, angles in radians. Every function is total: a non-finite or degenerate state
returns a flag the kernel falls back on, never an exception.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numba
import numpy as np
from numpy.typing import ArrayLike

from slv_mdao.data.earth import G0, MU_EARTH, R_EARTH
from slv_mdao.data.guidance import GUIDANCE_DEFAULTS, GUIDANCE_MODES

#: Layout of the guidance parameter vector the kernels take (index of each entry).
G_MODE = 0  # 0 open loop (the paper's programme), 1 closed loop
G_TARGET_RADIUS = 1  # r_T (m): the target orbit's insertion radius
G_TARGET_SMA = 2  # a_T (m): the target orbit's semi-major axis
G_ALPHA2_MAX = 3  # largest |alpha| of the stage-2 steering (rad)
G_UPDATE_STEPS = 4  # RK4 steps between two guidance solutions
G_IGNITION_LEAD = 5  # stage-3 ignition before the predicted apogee, fraction of its burn
G_NORMAL_LOAD = 6  # largest normal load factor the kick's steering may command (-)
G_PREDICTION_STEPS = 7  # most RK4 steps of one prediction of the rest of a burn
G_SIZE = 8

#: Start of the most-waste kick law: the saturating magnitude of ``p0`` (rad).
MOST_WASTE_P0 = 4.0
#: Newton iterations of one guidance solution (from the previous one).
NEWTON_ITERATIONS = 6
#: Newton iterations of the kick's first solution (from the holding attitude), for the
#: one-, two- and three-condition laws (the three-condition one, rarely within the load
#: limit, is given up sooner).
KICK_FIRST_ITERATIONS = (40, 40, 12)


@numba.njit(cache=True)
def apoapsis_radius(r: float, v: float, gam: float) -> float:
    """Two-body apoapsis radius of the state (radius m, speed m/s, flight-path angle rad).

    ``nu = r V^2 / mu``, ``a = r / (2 - nu)``,
    ``e^2 = (nu cos^2 gamma - 1)^2 + (nu sin gamma cos gamma)^2`` (Curtis, *Orbital
    Mechanics for Engineering Students*, 3rd ed., sections 2.5-2.9); ``r_a = a (1 + e)``,
    or ``inf`` for an escape state (``nu >= 2``).
    """
    nu = r * v * v / MU_EARTH
    if not nu < 2.0:
        return np.inf
    a = r / (2.0 - nu)
    cg = np.cos(gam)
    sg = np.sin(gam)
    e = np.sqrt((nu * cg * cg - 1.0) ** 2 + (nu * sg * cg) ** 2)
    return a * (1.0 + e)


@numba.njit(cache=True)
def time_to_apoapsis(r: float, v: float, gam: float) -> float:
    """Two-body time (s) from the state to its next apoapsis; ``nan`` if none (escape).

    True anomaly from ``tan theta = nu sin gamma cos gamma / (nu cos^2 gamma - 1)``,
    eccentric anomaly ``E = 2 atan(sqrt((1 - e)/(1 + e)) tan(theta / 2))``, mean anomaly
    ``M = E - e sin E`` (Kepler's equation), and the time ``(pi - M) / n`` with
    ``n = sqrt(mu / a^3)`` (Curtis, sections 3.4-3.5). A circular state (``e < 1e-9``)
    has its apoapsis everywhere: 0.
    """
    nu = r * v * v / MU_EARTH
    if not nu < 2.0:
        return np.nan
    a = r / (2.0 - nu)
    cg = np.cos(gam)
    sg = np.sin(gam)
    ex = nu * cg * cg - 1.0
    ey = nu * sg * cg
    e = np.sqrt(ex * ex + ey * ey)
    if e < 1e-9:
        return 0.0
    theta = np.arctan2(ey, ex)  # (-pi, pi]: positive while climbing
    ecc = 2.0 * np.arctan(np.sqrt((1.0 - e) / (1.0 + e)) * np.tan(0.5 * theta))
    mean = ecc - e * np.sin(ecc)
    n = np.sqrt(MU_EARTH / (a * a * a))
    return (np.pi - mean) / n


@numba.njit(cache=True)
def alpha_limit(thrust: float, m: float, ny_max: float) -> float:
    """Largest ``|alpha|`` (rad) whose thrust normal to the velocity stays within ``ny_max``.

    In vacuum the normal load factor of the kernel (paper Eq. 19) is
    ``n_y = T sin(alpha) / (m g0)``, so ``|alpha| <= asin(min(1, ny_max m g0 / T))``.
    """
    if not thrust > 0.0:
        return 0.5 * np.pi
    return np.arcsin(min(1.0, ny_max * max(m, 1e-6) * G0 / thrust))


@numba.njit(cache=True)
def kick_alpha(
    v: float,
    gam: float,
    r: float,
    m: float,
    thrust: float,
    s: float,
    p0: float,
    p1: float,
    p2: float,
    ny_max: float,
) -> float:
    """Angle of attack (rad) of the guided kick at burn fraction ``s`` of the solution.

    ``alpha = L tanh(artanh(alpha_hold / L) + p0 + p1 s + p2 s^2)``: about the attitude
    that holds the flight-path angle in vacuum,
    ``sin(alpha_hold) = m (g - V^2 / r) cos(gamma) / T`` (the 'level' law, all ``p = 0``),
    a steering and energy-wasting term, smoothly saturated at the limit ``L`` of
    :func:`alpha_limit` (``ny_max``), so that the commanded normal load never exceeds it.
    """
    g = MU_EARTH / (r * r)
    hold = 0.0
    if thrust > 0.0:
        hold = np.arcsin(min(max(m * (g - v * v / r) * np.cos(gam) / thrust, -1.0), 1.0))
    lim = alpha_limit(thrust, m, ny_max)
    z = np.arctanh(min(max(hold / lim, -0.999), 0.999)) + p0 + (p1 + p2 * s) * s
    return lim * np.tanh(z)


@numba.njit(cache=True)
def _rates(v, gam, r, m, thrust, mdot, alpha, out):
    """Vacuum equations of motion of the kernel (no lift, no drag), inverse-square gravity."""
    g = MU_EARTH / (r * r)
    veff = max(v, 1.0)
    mm = max(m, 1e-6)
    out[0] = thrust * np.cos(alpha) / mm - g * np.sin(gam)
    out[1] = thrust * np.sin(alpha) / (mm * veff) - g * np.cos(gam) / veff + v * np.cos(gam) / r
    out[2] = v * np.sin(gam)
    out[3] = -mdot


@numba.njit(cache=True)
def predict_burn(
    v: float,
    gam: float,
    r: float,
    m: float,
    thrust: float,
    mdot: float,
    n: int,
    dt: float,
    law: int,
    p0: float,
    p1: float,
    p2: float,
    t_go: float,
    ny_max: float,
) -> tuple[float, float, float]:
    """The burnout state (V, gamma, r) after ``n`` RK4 steps of ``dt`` in vacuum.

    ``law`` 0: constant angle of attack ``alpha = p0``; 1: the kick law
    :func:`kick_alpha` with ``s = tau / t_go`` (``tau`` from now).
    """
    x = np.array([v, gam, r, m])
    xs = np.empty(4)
    k = np.empty((4, 4))
    tau = 0.0
    for _ in range(n):
        for s in range(4):
            c = 0.0 if s == 0 else (1.0 if s == 3 else 0.5)
            for j in range(4):
                xs[j] = x[j] + c * dt * k[s - 1, j] if s > 0 else x[j]
            if law == 0:
                alpha = p0
            elif law == 2:
                lim = min(p1, alpha_limit(thrust, xs[3], ny_max))
                alpha = min(max(p0, -lim), lim)
            else:
                sn = (tau + c * dt) / t_go
                alpha = kick_alpha(xs[0], xs[1], xs[2], xs[3], thrust, sn, p0, p1, p2, ny_max)
            _rates(xs[0], xs[1], xs[2], xs[3], thrust, mdot, alpha, k[s])
        for j in range(4):
            x[j] += dt / 6.0 * (k[0, j] + 2.0 * k[1, j] + 2.0 * k[2, j] + k[3, j])
        tau += dt
    return x[0], x[1], x[2]


@numba.njit(cache=True)
def solve_stage2_alpha(
    v: float,
    gam: float,
    r: float,
    m: float,
    thrust: float,
    mdot: float,
    n: int,
    dt: float,
    alpha0: float,
    r_target: float,
    alpha_max: float,
    ny_max: float,
) -> float:
    """Commanded angle of attack (rad) for the rest of the stage-2 burn: apoapsis at ``r_T``.

    The flown attitude is the command clipped at each instant to the smaller of
    ``alpha_max`` and the normal-load limit :func:`alpha_limit` (``ny_max``) of the mass at
    that instant (:func:`stage2_alpha`). Newton's method on ``r_a(alpha) - r_T`` from
    ``alpha0`` with a central-difference slope, the command within the limit of the
    current mass (the widest of the rest of the burn, as the mass only falls); a
    non-finite prediction keeps ``alpha0``.
    """
    # the mass only falls, so the limit now is the widest of the rest of the burn: a
    # command beyond it flies as it does
    top = min(alpha_max, alpha_limit(thrust, m, ny_max))
    alpha = min(max(alpha0, -top), top)
    h = 1e-4
    for _ in range(NEWTON_ITERATIONS):
        vf, gf, rf = predict_burn(
            v, gam, r, m, thrust, mdot, n, dt, 2, alpha, alpha_max, 0.0, 1.0, ny_max
        )
        f = apoapsis_radius(rf, vf, gf) - r_target
        vp, gp, rp = predict_burn(
            v, gam, r, m, thrust, mdot, n, dt, 2, alpha + h, alpha_max, 0.0, 1.0, ny_max
        )
        vm, gm, rm = predict_burn(
            v, gam, r, m, thrust, mdot, n, dt, 2, alpha - h, alpha_max, 0.0, 1.0, ny_max
        )
        slope = (apoapsis_radius(rp, vp, gp) - apoapsis_radius(rm, vm, gm)) / (2.0 * h)
        if not (np.isfinite(f) and np.isfinite(slope)):
            return min(max(alpha0, -top), top)
        if slope == 0.0:  # the command at the load limit over the whole rest of the
            return alpha  # burn: the attitude is held at the limit
        step = -f / slope
        step = min(max(step, -0.05), 0.05)  # at most ~3 deg a Newton step
        new = min(max(alpha + step, -top), top)
        if abs(new - alpha) < 1e-9:
            return new
        alpha = new
    return alpha


@numba.njit(cache=True)
def stage2_alpha(command: float, alpha_max: float, thrust: float, m: float, ny_max: float) -> float:
    """The flown stage-2 attitude (rad): the command within ``alpha_max`` and the load limit."""
    lim = min(alpha_max, alpha_limit(thrust, m, ny_max))
    return min(max(command, -lim), lim)


@numba.njit(cache=True)
def _kick_residual(v, gam, r, m, thrust, mdot, n, dt, p, t_go, e_target, r_target, ny, out):
    vf, gf, rf = predict_burn(v, gam, r, m, thrust, mdot, n, dt, 1, p[0], p[1], p[2], t_go, ny)
    vref = max(v, 1.0)
    out[0] = vf * np.sin(gf) / vref
    out[1] = (0.5 * vf * vf - MU_EARTH / rf - e_target) / (vref * vref)
    out[2] = (rf - r_target) / (vref * t_go)


@numba.njit(cache=True)
def solve_kick(
    v: float,
    gam: float,
    r: float,
    m: float,
    thrust: float,
    mdot: float,
    n: int,
    dt: float,
    p_start: np.ndarray,
    a_target: float,
    r_target: float,
    nparam: int,
    iterations: int,
    ny_max: float,
) -> tuple[np.ndarray, bool]:
    """Tangent-law parameters ``p`` (3,) of the rest of the kick, and success.

    ``tan theta = p0 + p1 s + p2 s^2``, ``s = tau / t_go``. With ``nparam = 3`` the
    residuals are ``V_f sin(gamma_f) / V``, ``(E_f - E_T) / V^2`` and
    ``(r_f - r_T) / (V t_go)`` (``E_T = -mu / (2 a_T)``); with ``nparam = 2`` the first two
    and ``p2 = 0``; with ``nparam = 1`` the first alone, by ``p1`` with ``p0`` kept: from a
    large ``|p0|`` the attitude is saturated at the load limit, first on one side of the
    holding attitude and then on the other, and ``p1`` sets the switch (the most the
    limit lets the motor waste, for an excess beyond it). Newton's method with a forward-difference
    Jacobian from ``p_start``, at most ``iterations`` steps; success when every residual
    is below 1e-7 (about a millimetre per second of radial speed, 1e-7 of the energy, a
    few centimetres of radius), with bounded parameters.
    """
    t_go = n * dt
    e_target = -MU_EARTH / (2.0 * a_target)
    p = p_start.copy()
    if nparam == 2:
        p[2] = 0.0
    # unknowns: (p0, p1, p2), (p0, p1) or, for the most-waste law, the switch p1 alone
    first = 1 if nparam == 1 else 0
    f = np.zeros(3)
    fj = np.zeros(3)
    jac = np.zeros((nparam, nparam))
    h = 1e-6
    for _ in range(iterations + 1):
        _kick_residual(v, gam, r, m, thrust, mdot, n, dt, p, t_go, e_target, r_target, ny_max, f)
        if not (np.isfinite(f[0]) and np.isfinite(f[1]) and np.isfinite(f[2])):
            return p, False
        done = True
        for i in range(nparam):
            if abs(f[i]) >= 1e-7:
                done = False
        if done:
            return p, abs(p[0]) + abs(p[1]) + abs(p[2]) <= 20.0
        for j in range(nparam):
            p[first + j] += h
            _kick_residual(
                v, gam, r, m, thrust, mdot, n, dt, p, t_go, e_target, r_target, ny_max, fj
            )
            p[first + j] -= h
            for i in range(nparam):
                jac[i, j] = (fj[i] - f[i]) / h
        if not np.all(np.isfinite(jac)) or abs(np.linalg.det(jac)) < 1e-300:
            return p, False
        d = np.linalg.solve(jac, -f[:nparam])
        big = np.max(np.abs(d))
        if big > 0.3:  # damped: a step of at most 0.3 rad
            d *= 0.3 / big
        for j in range(nparam):
            p[first + j] += d[j]
        if abs(p[0]) + abs(p[1]) + abs(p[2]) > 50.0:
            return p, False
    return p, False


#: Iterations of the bracketed energy solve (:func:`solve_kick_bracketed`), and its
#: tolerance on the scaled energy residual before Newton's method polishes the solution.
BRACKET_ITERATIONS = 40
BRACKET_TOLERANCE = 1e-5
#: Outcomes of :func:`solve_kick_bracketed`.
KICK_SOLVED, KICK_SHORT, KICK_BEYOND, KICK_UNSOLVED = 0, 1, 2, 3


@numba.njit(cache=True)
def _switch_energy(v, gam, r, m, thrust, mdot, n, dt, p0, a_target, r_target, ny_max, f):
    """The kick law ``(p0, p1, 0)`` whose switch ``p1`` ends level, and its residuals."""
    start = np.array([p0, -2.0 * p0, 0.0])
    sol, ok = solve_kick(
        v, gam, r, m, thrust, mdot, n, dt, start, a_target, r_target, 1, 40, ny_max
    )
    t_go = n * dt
    _kick_residual(
        v,
        gam,
        r,
        m,
        thrust,
        mdot,
        n,
        dt,
        sol,
        t_go,
        -MU_EARTH / (2.0 * a_target),
        r_target,
        ny_max,
        f,
    )
    return sol, ok and np.isfinite(f[1])


@numba.njit(cache=True)
def solve_kick_bracketed(
    v: float,
    gam: float,
    r: float,
    m: float,
    thrust: float,
    mdot: float,
    n: int,
    dt: float,
    a_target: float,
    r_target: float,
    up: float,
    ny_max: float,
) -> tuple[np.ndarray, int]:
    """The two-condition kick law (level at burnout, the target's energy), bracketed.

    Newton's method on the two-condition law can fail from the holding attitude although
    a solution exists: the attitude saturates at the load limit and the Jacobian there is
    nearly singular. The energy at burnout of the one-parameter family ``p0`` (from 0,
    the least waste, to ``up * MOST_WASTE_P0``, the most the load limit lets the motor
    waste, pitching first toward the target radius), each member ending level by its
    switch ``p1`` (:func:`solve_kick` with ``nparam = 1``), brackets the target's energy
    whenever the least waste is above it and the most waste below: then the root is found
    by the Illinois variant of regula falsi (Dowell & Jarratt, BIT 11, 1971) and polished
    by Newton's method on both conditions.

    Returns
    -------
    p : ndarray (3,)
        The law, when the code is :data:`KICK_SOLVED`.
    code : int
        :data:`KICK_SOLVED`; :data:`KICK_SHORT` (even the least waste ends below the
        target's energy: fly the most energy, 'level'); :data:`KICK_BEYOND` (even the most
        waste ends above it); :data:`KICK_UNSOLVED` (a prediction or the polish failed).
    """
    f = np.zeros(3)
    lo, hi = 0.0, up * MOST_WASTE_P0
    p_lo, ok_lo = _switch_energy(
        v, gam, r, m, thrust, mdot, n, dt, lo, a_target, r_target, ny_max, f
    )
    f_lo = f[1]
    p_hi, ok_hi = _switch_energy(
        v, gam, r, m, thrust, mdot, n, dt, hi, a_target, r_target, ny_max, f
    )
    f_hi = f[1]
    if not (ok_lo and ok_hi):
        return p_lo, KICK_UNSOLVED
    if f_lo < 0.0:
        return p_lo, KICK_SHORT
    if f_hi > 0.0:
        return p_hi, KICK_BEYOND
    best = p_lo if abs(f_lo) < abs(f_hi) else p_hi
    side = 0
    for _ in range(BRACKET_ITERATIONS):
        mid = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        p_mid, ok_mid = _switch_energy(
            v, gam, r, m, thrust, mdot, n, dt, mid, a_target, r_target, ny_max, f
        )
        if not ok_mid:
            mid = 0.5 * (lo + hi)  # the switch failed: bisect instead
            p_mid, ok_mid = _switch_energy(
                v, gam, r, m, thrust, mdot, n, dt, mid, a_target, r_target, ny_max, f
            )
            if not ok_mid:
                return best, KICK_UNSOLVED
        f_mid = f[1]
        best = p_mid
        if abs(f_mid) < BRACKET_TOLERANCE:
            break
        if f_mid > 0.0:  # still above the target's energy: more waste
            lo, f_lo = mid, f_mid
            if side == 1:
                f_hi *= 0.5
            side = 1
        else:
            hi, f_hi = mid, f_mid
            if side == -1:
                f_lo *= 0.5
            side = -1
    return solve_kick(
        v,
        gam,
        r,
        m,
        thrust,
        mdot,
        n,
        dt,
        best,
        a_target,
        r_target,
        2,
        NEWTON_ITERATIONS,
        ny_max,
    )


#: The vector of an open-loop flight (the paper's programme).
OPEN_LOOP = np.zeros(G_SIZE)
#: Length of the steering array of :func:`steering_state`; where it holds the reserves.
STEER_SIZE = 11
STEER_SHORT_RESERVE = 9
STEER_EXCESS_RESERVE = 10
#: The reserves of a flight whose prediction is not finite (m/s): far short of any limit.
RESERVE_PENALTY = -1.0e4


@numba.njit(cache=True)
def kick_reserves(
    v: float,
    gam: float,
    r: float,
    m: float,
    thrust: float,
    mdot: float,
    n: int,
    dt: float,
    guidance: np.ndarray,
) -> tuple[float, float]:
    r"""The kick's energy reserves (m/s) at its ignition: how far its impulse may be off.

    A solid kick motor cannot be throttled or shut down; the guided kick reaches the
    target's energy by steering off the velocity (energy management, module docstring).
    Between two laws of :func:`kick_alpha` lies everything it can reach: 'level' (all
    ``p = 0``, the holding attitude: the most energy) and the most-waste law (``p0 = u P``,
    ``p1 = -2 u P``, ``p2 = 0``, ``P`` = :data:`MOST_WASTE_P0`, ``u`` = +1 below the target
    radius, -1 above: the attitude at the load limit, first toward the target radius and
    then away from it). Each is predicted to burnout from the state at ignition
    (:func:`predict_burn`, vacuum, the flown motor), and the reserves are the burnout
    energies' distances from the target's, as speeds at the target orbit:

    .. math::  \Delta V_{short} = rac{E_{level} - E_T}{V_T}, \qquad
               \Delta V_{excess} = rac{E_T - E_{waste}}{V_T}, \qquad
               E = rac{V_f^2}{2} - rac{\mu}{r_f}, \quad E_T = -rac{\mu}{2 a_T},
               \quad V_T = \sqrt{\mu / a_T}

    (``dE = V dV``: a burnout speed ``dV`` higher at the target orbit's speed ``V_T``
    carries ``V_T dV`` more energy). ``Delta V_short`` is the speed the stage could lack
    (a weak motor, a heavy stage, a low ignition state) and still be steered to the
    target's energy, ``Delta V_excess`` the speed it could have too much and still spend
    it within the load limit; a negative one is a target out of reach. They are the
    flight-performance reserve of a motor that burns to depletion: a deterministic design
    that keeps both above the dispersions' spread lands in the band (``docs/trajectory.md``,
    "Energy reserves"). A prediction that is not finite gives :data:`RESERVE_PENALTY`.
    """
    a_t = guidance[G_TARGET_SMA]
    e_t = -MU_EARTH / (2.0 * a_t)
    v_t = np.sqrt(MU_EARTH / a_t)
    t_go = n * dt
    ny = guidance[G_NORMAL_LOAD]
    up = 1.0 if r < guidance[G_TARGET_RADIUS] else -1.0
    vf, gf, rf = predict_burn(v, gam, r, m, thrust, mdot, n, dt, 1, 0.0, 0.0, 0.0, t_go, ny)
    short = (0.5 * vf * vf - MU_EARTH / rf - e_t) / v_t
    p0 = up * MOST_WASTE_P0
    vf, gf, rf = predict_burn(v, gam, r, m, thrust, mdot, n, dt, 1, p0, -2.0 * p0, 0.0, t_go, ny)
    excess = (e_t - (0.5 * vf * vf - MU_EARTH / rf)) / v_t
    if not np.isfinite(short):
        short = RESERVE_PENALTY
    if not np.isfinite(excess):
        excess = RESERVE_PENALTY
    return short, excess


@numba.njit(cache=True)
def steering_state(guidance: np.ndarray, nav: np.ndarray) -> tuple[bool, np.ndarray]:
    """Whether a flight is guided, and the steering array both kernels' laws read.

    ``steer``: 0-1 and 4 the law's parameters, 2 its start time, 3 its time to go, 5 the
    normal-load limit, 6-8 the navigation errors added to the speed, flight-path angle and
    radius the laws see (``nav``; zeros unless guided), 9-10 the kick's energy reserves
    at its ignition (:func:`kick_reserves`; zeros until then, and unless guided).
    """
    guided = guidance.shape[0] >= G_SIZE and guidance[G_MODE] == 1.0
    steer = np.zeros(STEER_SIZE)
    steer[3] = 1.0
    steer[5] = guidance[G_NORMAL_LOAD] if guided else 0.0
    if guided:  # what the guidance's navigation adds to the true state
        steer[6] = nav[0]
        steer[7] = nav[1]
        steer[8] = nav[2]
    return guided, steer


@numba.njit(cache=True)
def start_guided_phase(ph: int, amode: int, guidance: np.ndarray, steer: np.ndarray, law):
    """The attitude mode of guided phase ``ph`` (its laws reset); others keep ``amode``.

    Phase 4 (the stage-2 burn): the constant command (mode 4) from 0 within the attitude
    limit; phase 6 (the kick): the tangent law (mode 3) from the holding attitude.
    """
    if ph == 4:
        steer[0] = 0.0
        steer[1] = guidance[G_ALPHA2_MAX]
        return 4
    if ph == 6:
        law[0] = 0.0
        law[1] = 0.0
        law[2] = 0.0
        steer[0] = law[0]
        steer[1] = 0.0
        steer[4] = 0.0
        return 3
    return amode


@numba.njit(cache=True)
def ignition_coast(
    r: float,
    v: float,
    gam: float,
    guidance: np.ndarray,
    steer: np.ndarray,
    burn3: float,
    coast: float,
) -> float:
    """The coast before the stage-3 ignition: to the navigated state's predicted apogee.

    Less ``ignition_lead`` times the stage-3 burn time ``burn3``, at least 0; ``coast``
    (the design's) when the state has no apogee (an escape).
    """
    t_apo = time_to_apoapsis(r + steer[8], v + steer[6], gam + steer[7])
    if np.isfinite(t_apo):
        return max(t_apo - guidance[G_IGNITION_LEAD] * burn3, 0.0)
    return coast


@numba.njit(cache=True)
def update_steering(
    ph: int,
    k: int,
    n: int,
    dt: float,
    t: float,
    v: float,
    gam: float,
    r: float,
    m: float,
    thrust: float,
    mdot: float,
    guidance: np.ndarray,
    steer: np.ndarray,
    law: np.ndarray,
    nlaw: int,
    kick_level: bool,
) -> tuple[int, bool]:
    """Re-solve the guided law at step ``k`` of ``n`` (``dt``) of phase ``ph``, if due.

    The one guidance update both kernels fly (the 2-D kernel and, over the rotating Earth,
    :mod:`slv_mdao.trajectory.kernel3d`), from the planar state ``v``, ``gam``, ``r``,
    ``m`` (speed, flight-path angle, radius, mass: the 2-D kernel's own; the inertial ones
    in 3-D, which is what the vacuum two-body prediction needs) and the stage's vacuum
    ``thrust`` and ``mdot``. Due every ``update_steps`` steps of the stage-2 burn
    (``ph == 4``: :func:`solve_stage2_alpha` into ``steer[0]``) and of the kick
    (``ph == 6``, unless it has fallen back on 'level': :func:`solve_kick`, its fallbacks,
    the law into ``law`` and ``steer``). ``nlaw`` is the number of conditions the kick
    still holds (3, 2 or 1), ``kick_level`` whether it flies 'level'; both are returned,
    updated. The caller flies ``alpha_mode`` 2 ('level') once ``kick_level`` is set. At
    the kick's ignition (``k == 0``) the kick's energy reserves (:func:`kick_reserves`)
    go into ``steer[9:11]``.
    """
    upd = max(int(guidance[G_UPDATE_STEPS]), 1)
    if k >= n or k % upd != 0 or not (ph == 4 or (ph == 6 and not kick_level)):
        return nlaw, kick_level
    # the rest of the burn predicted in at most G_PREDICTION_STEPS steps
    npred = min(n - k, max(int(guidance[G_PREDICTION_STEPS]), 1))
    dtpred = (n - k) * dt / npred
    if ph == 4:
        steer[0] = solve_stage2_alpha(
            v,
            gam,
            r,
            m,
            thrust,
            mdot,
            npred,
            dtpred,
            steer[0],
            guidance[G_TARGET_RADIUS],
            # flown within the attitude limit and, at each instant, the normal-load limit
            guidance[G_ALPHA2_MAX],
            guidance[G_NORMAL_LOAD],
        )
        return nlaw, kick_level
    if k == 0:  # the kick's ignition: its energy reserves, over the whole burn
        steer[STEER_SHORT_RESERVE], steer[STEER_EXCESS_RESERVE] = kick_reserves(
            v, gam, r, m, thrust, mdot, npred, dtpred, guidance
        )
    if n - k < 2:
        return nlaw, kick_level
    while True:
        sol, ok = solve_kick(
            v,
            gam,
            r,
            m,
            thrust,
            mdot,
            npred,
            dtpred,
            law,
            guidance[G_TARGET_SMA],
            guidance[G_TARGET_RADIUS],
            nlaw,
            KICK_FIRST_ITERATIONS[nlaw - 1] if k == 0 else NEWTON_ITERATIONS,
            guidance[G_NORMAL_LOAD],
        )
        if ok or nlaw == 1 or k > 0:
            break
        nlaw -= 1  # the radius cannot be held as well: let it float
        if nlaw == 1:
            up = 1.0 if r < guidance[G_TARGET_RADIUS] else -1.0
            # Newton's method failed on the two conditions: bracket them
            sol, code = solve_kick_bracketed(
                v,
                gam,
                r,
                m,
                thrust,
                mdot,
                npred,
                dtpred,
                guidance[G_TARGET_SMA],
                guidance[G_TARGET_RADIUS],
                up,
                guidance[G_NORMAL_LOAD],
            )
            if code == KICK_SOLVED:
                ok = True
                nlaw = 2
                break
            if code == KICK_SHORT:  # below the target's energy: 'level'
                break
            # beyond the load-limited law's reach: waste the most it can, pitching
            # toward the target radius first
            law[0] = up * MOST_WASTE_P0
            law[1] = -2.0 * up * MOST_WASTE_P0
            law[2] = 0.0
    if ok:
        law[:] = sol
        steer[0] = law[0]
        steer[1] = law[1]
        steer[4] = law[2]
        steer[2] = t
        steer[3] = (n - k) * dt
    elif k == 0:  # no law from the start: the most energy, level
        kick_level = True
    # a later failure keeps the law of the last solution
    return nlaw, kick_level


def is_guided(guidance: Mapping[str, Any] | None) -> bool:
    """Whether a flight's ``guidance`` option flies the closed-loop laws."""
    return bool(guidance) and guidance.get("mode", "open_loop") != "open_loop"


def guidance_vector(guidance: Mapping[str, Any] | None) -> np.ndarray:
    """The kernel's guidance vector (layout ``G_*``) from a ``[guidance]`` mapping.

    Parameters
    ----------
    guidance : Mapping or None
        ``mode`` ('open_loop' or 'closed_loop'), ``target_altitude`` (m, the target
        circular orbit's altitude; required in closed loop), ``stage2_alpha_limit`` (deg),
        ``update_steps``, ``ignition_lead`` (defaults of
        :data:`slv_mdao.data.guidance.GUIDANCE_DEFAULTS`). None: open loop.

    Returns
    -------
    ndarray (G_SIZE,)
    """
    if not is_guided(guidance):
        return OPEN_LOOP
    mode = guidance["mode"]
    if mode not in GUIDANCE_MODES:
        raise ValueError(f"guidance mode={mode!r}: choose from {list(GUIDANCE_MODES)}")
    g = {**GUIDANCE_DEFAULTS, **guidance}
    vec = np.zeros(G_SIZE)
    vec[G_MODE] = 1.0
    vec[G_TARGET_RADIUS] = R_EARTH + float(g["target_altitude"])
    vec[G_TARGET_SMA] = vec[G_TARGET_RADIUS]  # a circular target
    vec[G_ALPHA2_MAX] = np.radians(float(g["stage2_alpha_limit"]))
    vec[G_UPDATE_STEPS] = float(int(g["update_steps"]))
    vec[G_IGNITION_LEAD] = float(g["ignition_lead"])
    vec[G_NORMAL_LOAD] = float(g["kick_normal_load"])
    vec[G_PREDICTION_STEPS] = float(int(g["prediction_steps"]))
    return vec


def insertion_apses(
    final_altitude: ArrayLike, perigee_altitude: ArrayLike, apogee_altitude: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """The insertion apse (the apse nearer the injection altitude) and the other one (m)."""
    h = np.asarray(final_altitude, dtype=float)
    hp = np.asarray(perigee_altitude, dtype=float)
    ha = np.asarray(apogee_altitude, dtype=float)
    at_perigee = np.abs(h - hp) <= np.abs(ha - h)
    return np.where(at_perigee, hp, ha), np.where(at_perigee, ha, hp)


def within_accuracy_band(
    final_altitude: ArrayLike,
    perigee_altitude: ArrayLike,
    apogee_altitude: ArrayLike,
    target_altitude: float,
    accuracy: Mapping[str, float],
    inclination_error: ArrayLike | None = None,
) -> np.ndarray:
    """Whether an injection orbit lies in the mission's 3-sigma accuracy band.

    ``|h_insertion - h_T| <= insertion_apse``, ``|h_other - h_T| <= other_apse`` and,
    when given, ``|i - i_T| <= inclination`` (``[mission.accuracy]``,
    :data:`slv_mdao.data.guidance.ACCURACY_DEFAULTS`); altitudes in m, angles in deg. A
    non-finite apse (a lost flight, an escape) is outside.
    """
    ins, other = insertion_apses(final_altitude, perigee_altitude, apogee_altitude)
    return apses_within_band(ins, other, target_altitude, accuracy, inclination_error)


def apses_within_band(
    insertion_altitude: ArrayLike,
    other_altitude: ArrayLike,
    target_altitude: float,
    accuracy: Mapping[str, float],
    inclination_error: ArrayLike | None = None,
) -> np.ndarray:
    """:func:`within_accuracy_band` of an orbit given by its insertion and other apse (m)."""
    ins = np.asarray(insertion_altitude, dtype=float)
    other = np.asarray(other_altitude, dtype=float)
    with np.errstate(invalid="ignore"):
        ok = (np.abs(ins - target_altitude) <= accuracy["insertion_apse"]) & (
            np.abs(other - target_altitude) <= accuracy["other_apse"]
        )
        if inclination_error is not None:
            ok &= np.abs(np.asarray(inclination_error, dtype=float)) <= accuracy["inclination"]
    return ok
