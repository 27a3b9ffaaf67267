r"""Compiled 3-DOF ascent over a rotating spherical Earth (no OpenMDAO).

State (Earth-fixed, rotating frame; velocity *relative* to the rotating Earth): speed
``V``, flight-path angle ``gamma`` above the local horizontal, altitude ``h`` (radius
``r = R_e + h``), the along-track range angle ``sigma``, mass ``m``, geocentric latitude
``phi``, longitude ``lambda`` (east positive) and heading ``A`` (azimuth of the horizontal
velocity, from north toward east). Equations of motion of a point mass over a spherical
Earth rotating at the constant rate ``omega`` about its polar axis, written in the rotating
frame (Vinh, Busemann & Culp, *Hypersonic and Planetary Entry Flight Mechanics*, 1980,
Chapter 2, with their heading ``psi`` from east turned into the azimuth
``A = 90 deg - psi``; the same in Tewari, *Atmospheric and Space Flight Dynamics*, 2007)::

    dh/dt     = V sin(gamma)
    dphi/dt   = V cos(gamma) cos(A) / r
    dlam/dt   = V cos(gamma) sin(A) / (r cos(phi))
    dsigma/dt = V cos(gamma) / r
    dV/dt     = (T_t - D) / m + g_T
                + omega^2 r cos(phi) (sin(gamma) cos(phi) - cos(gamma) sin(phi) cos(A))
    dgamma/dt = (T_n + L) / (m V) + g_N / V + V cos(gamma) / r
                + 2 omega cos(phi) sin(A)
                + omega^2 r cos(phi) (cos(gamma) cos(phi) + sin(gamma) sin(phi) cos(A)) / V
    dA/dt     = (T_l / m + g_L) / (V cos(gamma)) + V cos(gamma) sin(A) tan(phi) / r
                - 2 omega (tan(gamma) cos(phi) cos(A) - sin(phi))
                + omega^2 r sin(phi) cos(phi) sin(A) / (V cos(gamma))
    dm/dt     = -mdot

The ``2 omega`` terms are the Coriolis acceleration ``-2 omega x V``, the ``omega^2`` terms
the centripetal (transport) acceleration ``-omega x (omega x r)``; both are kept (no
small-``omega`` approximation). ``g_T``, ``g_N``, ``g_L`` are the components of gravity
along the velocity, normal to it in the vertical plane and lateral: inverse square
``mu / r^2`` radially (or constant ``g0``, or none, as the 2-D kernel), plus, with ``J2``,
the zonal term of the potential ``-mu/r [1 - J2 (a_e/r)^2 P2(sin phi)]``: radial
``mu/r^2 [1 - 3/2 J2 (a_e/r)^2 (3 sin^2 phi - 1)]`` inward and ``-3 mu J2 a_e^2 sin(phi)
cos(phi) / r^4`` northward (Vallado, *Fundamentals of Astrodynamics and Applications*,
4th ed., zonal harmonics; ``a_e`` the WGS 84 equatorial radius the EGM2008 ``J2`` is
referred to).

Aerodynamics act on the air-relative velocity; the atmosphere rotates with the Earth, so
that is ``V`` itself (no wind): ``q = rho V^2 / 2``, ``Mach = V / a``; lift lies in the
vertical plane of the velocity (no bank). The pitch plane is the launch azimuth's plane:
the plane through the Earth's centre, the site and the launch azimuth at lift-off, fixed
in inertial space (as the pitch axis of a launcher's attitude reference). The thrust is
the velocity turned by ``alpha`` in its vertical plane (the 2-D law), projected on that
plane (:func:`thrust_components`); its components along, normal to and across the
velocity are ``T_t``, ``T_n``, ``T_l`` above (``T cos(alpha)``, ``T sin(alpha)``, 0 when
the velocity lies in the plane). Phases, pitch program, kick laws, staging, propulsion,
status bits and penalties are those of :mod:`slv_mdao.trajectory.kernel` (its helpers,
constants, step counts and output vector are imported; :func:`phase_plan` restates its
timing rules, because the 2-D kernel's code path is kept as it is), with three 3-D rules:

* During the vertical rise (phase 0) ``gamma = 90 deg`` and ``A`` = the launch azimuth are
  held (the launcher leaves the pad vertically in the Earth-fixed frame).
* During the pitch-over (phase 1) the heading is held at the launch azimuth: the heading
  equation is singular at ``gamma = 90 deg`` (``tan(gamma)``, ``1/cos(gamma)``) and a
  real pitch-over is flown in the launch plane by the attitude control; the lateral
  acceleration this implies is that of the Coriolis and centripetal terms, below
  ``2 omega V`` (< 0.1 m/s^2 at the end of a pitch-over at 300 m/s). From stage-1's
  gravity turn on, the heading is free.
* A flight that comes within :data:`POLE_MARGIN_DEG` of a pole is lost (status bit
  :data:`ST_POLE`): the state is singular at the poles.

The 'level' kick holds the relative flight-path angle (``dgamma/dt = 0`` with every term
above), solving its angle of attack for the thrust as projected on the pitch plane
(:func:`level_alpha`), so that the hold is exact off the plane too. The lift-off state is
the site: ``h = h_site``, ``V = 0``, inertial speed ``omega r cos(phi)`` eastward. With
``omega = 0``, ``phi = 0`` and ``A = 90 deg`` the equations are the 2-D kernel's
(``sigma`` is its range angle).

Outputs: the 2-D kernel's :data:`~slv_mdao.trajectory.kernel.KERNEL_OUTPUT_NAMES`, with
``final_velocity`` and ``final_flight_path_angle`` the *inertial* speed and flight-path
angle (what the orbit needs; they equal the relative ones when ``omega = 0``), then
:data:`EXTRA_OUTPUT_NAMES`. The inertial velocity is ``V + omega x r``: in local
(up, east, north) components ``(V sin(gamma), V cos(gamma) sin(A) + omega r cos(phi),
V cos(gamma) cos(A))``. The inertial longitude is ``lambda + omega t`` (the inertial frame
coincides with the Earth-fixed frame at lift-off).

A population of designs: :func:`simulate_kernel3d_batch` (a ``numba.prange`` loop over
the designs around :func:`simulate_kernel3d`, one launch azimuth and pitch plane per
design), :func:`simulate3d_batch` and :func:`simulate3d_to_inclination_batch`; each row
is the single-design flight bit for bit.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numba
import numpy as np

from slv_mdao.aerodynamics.grids import DEFAULT_ALPHA_DEG, DEFAULT_MACH
from slv_mdao.data.earth import (
    G0,
    J2_EARTH,
    MU_EARTH,
    OMEGA_EARTH,
    R_EARTH,
    R_EQUATOR,
    launch_azimuth,
)
from slv_mdao.trajectory.atmosphere import properties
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
from slv_mdao.trajectory.kernel import (
    DEFAULT_STEPS,
    EXCESS_RESERVE_INDEX,
    H_DIVERGED,
    KERNEL_OUTPUT_NAMES,
    N_OUTPUTS,
    PENALTY,
    SHORT_RESERVE_INDEX,
    ST_DIVERGED,
    ST_GROUND,
    ST_LIFTOFF,
    ST_MASS,
    ST_NAN,
    ST_STALL,
    STATUS_INDEX,
    TIMESERIES_NAMES,
    V_DIVERGED,
    _bilinear,
    _gravity,
    _locate,
    batch_density_factor,
    batch_kernel_arguments,
    dispersed_outputs,
    kernel_arguments,
    phase_plan,
    select_designs,
    series_of,
    threaded,
)
from slv_mdao.trajectory.orbit import orbit_plane
from slv_mdao.trajectory.pitch_program import pitch_program

#: Outputs after the 2-D kernel's (angles in degrees, speeds m/s).
EXTRA_OUTPUT_NAMES = (
    "final_relative_velocity",
    "final_relative_flight_path_angle",
    "final_latitude",
    "final_longitude",
    "final_azimuth",
    "final_inertial_azimuth",
    "final_inertial_longitude",
    "liftoff_inertial_velocity",
)
OUTPUT_NAMES_3D = KERNEL_OUTPUT_NAMES + EXTRA_OUTPUT_NAMES

#: Columns of the recorded time series: the 2-D kernel's, then these.
EXTRA_TIMESERIES_NAMES = (
    "latitude",
    "longitude",
    "azimuth",
    "inertial_velocity",
    "inertial_flight_path_angle",
    "inertial_azimuth",
)
TIMESERIES_NAMES_3D = TIMESERIES_NAMES + EXTRA_TIMESERIES_NAMES

#: Number of state variables: V, gamma, h, sigma, m, phi, lambda, A.
NSTATE = 8
_NOUT = len(OUTPUT_NAMES_3D)
_NTS = len(TIMESERIES_NAMES_3D)
_NOPLANE = np.zeros(3)

#: Status bit of the 3-D kernel (after the 2-D kernel's): the flight came within
#: :data:`POLE_MARGIN_DEG` of a pole. The state (latitude, longitude, heading) is singular
#: there (``1/cos(phi)`` in the longitude rate, ``tan(phi)`` in the heading rate): the
#: fixed-step RK4 loses its accuracy as the path nears the pole and, across it, the
#: latitude leaves [-90, 90] deg. Such a flight is lost (frozen on the ground, infeasible),
#: as a crash is; it is not an ascent this state can fly.
ST_POLE = 128

#: Closest approach to a pole a flight may make (deg of arc, 56 km). Measured on the Table 6
#: design flown due north from 50-88 deg N (default steps against 20 times as many): a
#: path passing 0.73 deg from the pole reaches its inclination to 5e-7 deg, 0.45 deg to
#: 6e-4 deg, 0.23 deg to 0.015 deg, 0.13 deg to 0.15 deg, and from 88 deg N the latitude
#: leaves [-90, 90] deg (docs/trajectory.md, "Poles").
POLE_MARGIN_DEG = 0.5
_POLE_COS = float(np.sin(np.radians(POLE_MARGIN_DEG)))


@numba.njit(cache=True)
def gravity_components(r: float, lat: float, model: int, j2: bool) -> tuple[float, float]:
    """Inward radial and northward gravity accelerations (m/s^2) at radius ``r``, latitude.

    ``model`` is a code of :data:`~slv_mdao.trajectory.kernel.GRAVITY_CODES`; the ``J2``
    terms are added to the inverse-square model only.
    """
    g_r = _gravity(r, model)
    g_n = 0.0
    if j2 and model == 0:
        s = np.sin(lat)
        k = J2_EARTH * (R_EQUATOR / r) ** 2
        g_r *= 1.0 - 1.5 * k * (3.0 * s * s - 1.0)
        g_n = -3.0 * MU_EARTH / (r * r) * k * s * np.cos(lat)
    return g_r, g_n


@numba.njit(cache=True)
def equations_of_motion(
    x: np.ndarray,
    thrust: float,
    drag: float,
    lift: float,
    alpha: float,
    mdot: float,
    omega: float,
    grav_model: int,
    j2: bool,
    hold_gamma: bool,
    hold_heading: bool,
    plane: np.ndarray,
    t: float,
    deriv: np.ndarray,
) -> None:
    """State derivatives (module docstring) for given forces; writes ``deriv`` (8).

    ``x`` = (V, gamma, h, sigma, m, phi, lambda, A), SI and radians; forces in N,
    ``alpha`` in rad. The thrust direction is the velocity turned by ``alpha`` in its
    vertical plane, projected on the pitch plane of inertial unit normal ``plane``
    (:func:`plane_normal_local`; zeros: no projection) at time ``t``.
    Denominators use ``max(V, 1 m/s)`` and ``|cos(gamma)| >= 1e-9``.
    """
    v = x[0]
    gam = x[1]
    m = max(x[4], 1e-6)
    lat = x[5]
    az = x[7]
    r = max(R_EARTH + x[2], 0.5 * R_EARTH)
    veff = max(v, 1.0)
    cg = np.cos(gam)
    sg = np.sin(gam)
    cl = np.cos(lat)
    sl = np.sin(lat)
    ca = np.cos(az)
    sa = np.sin(az)
    g_r, g_n = gravity_components(r, lat, grav_model, j2)
    w2r = omega * omega * r * cl
    t_t, t_n, t_l = thrust, 0.0, 0.0
    if thrust != 0.0:
        nu, ne, nn = plane_normal_local(x, t, omega, plane)
        t_t, t_n, t_l = thrust_components(thrust, alpha, gam, az, nu, ne, nn)
    deriv[0] = (t_t - drag) / m - g_r * sg + g_n * cg * ca + w2r * (sg * cl - cg * sl * ca)
    if hold_gamma:
        deriv[1] = 0.0
    else:
        deriv[1] = (
            (t_n + lift) / (m * veff)
            - (g_r * cg + g_n * sg * ca) / veff
            + v * cg / r
            + 2.0 * omega * cl * sa
            + w2r * (cg * cl + sg * sl * ca) / veff
        )
    deriv[2] = v * sg
    deriv[3] = v * cg / r
    deriv[4] = -mdot
    deriv[5] = v * cg * ca / r
    deriv[6] = v * cg * sa / (r * cl)
    if hold_heading:
        deriv[7] = 0.0
    else:
        cge = cg if abs(cg) > 1e-9 else (1e-9 if cg >= 0.0 else -1e-9)
        deriv[7] = (
            (t_l / m - g_n * sa) / (veff * cge)
            + v * cg * sa * sl / (cl * r)
            - 2.0 * omega * (sg / cge * cl * ca - sl)
            + w2r * sl * sa / (veff * cge)
        )


@numba.njit(cache=True)
def plane_normal_local(x: np.ndarray, t: float, omega: float, plane: np.ndarray):
    """Local (up, east, north) unit normal of the pitch plane at state ``x``, time ``t``.

    ``plane`` is the inertial unit normal of the fixed pitch plane (zeros: none, the
    result is zeros); the vehicle's inertial longitude is ``lambda + omega t``.
    """
    lat = x[5]
    clat = np.cos(lat)
    slat = np.sin(lat)
    if plane[0] == 0.0 and plane[1] == 0.0 and plane[2] == 0.0:
        return 0.0, 0.0, 0.0
    lon_i = x[6] + omega * t
    clon = np.cos(lon_i)
    slon = np.sin(lon_i)
    nu = clat * clon * plane[0] + clat * slon * plane[1] + slat * plane[2]
    ne = -slon * plane[0] + clon * plane[1]
    nn = -slat * clon * plane[0] - slat * slon * plane[1] + clat * plane[2]
    return nu, ne, nn


@numba.njit(cache=True)
def thrust_components(
    thrust: float, alpha: float, gam: float, az: float, nu: float, ne: float, nn: float
) -> tuple[float, float, float]:
    """Thrust along the velocity, normal to it (vertical plane, up) and lateral (toward +A).

    The commanded direction ``d = cos(alpha) v + sin(alpha) n_gamma`` (``v`` the unit
    relative velocity, ``n_gamma`` its upward normal in the vertical plane) is projected on
    the pitch plane of local unit normal ``(nu, ne, nn)`` (up, east, north) and
    renormalized. A zero normal (or a command normal to the plane) leaves ``d`` as it is:
    ``(T cos(alpha), T sin(alpha), 0)``.
    """
    ca = np.cos(alpha)
    sal = np.sin(alpha)
    if nu == 0.0 and ne == 0.0 and nn == 0.0:
        return thrust * ca, thrust * sal, 0.0
    cg = np.cos(gam)
    sg = np.sin(gam)
    cz = np.cos(az)
    sz = np.sin(az)
    du = ca * sg + sal * cg
    de = (ca * cg - sal * sg) * sz
    dn = (ca * cg - sal * sg) * cz
    dot = du * nu + de * ne + dn * nn
    pu = du - dot * nu
    pe = de - dot * ne
    pn = dn - dot * nn
    norm = np.sqrt(pu * pu + pe * pe + pn * pn)
    if not norm > 1e-9:
        return thrust * ca, thrust * sal, 0.0
    pu /= norm
    pe /= norm
    pn /= norm
    along = pu * sg + (pe * sz + pn * cz) * cg
    normal = pu * cg - (pe * sz + pn * cz) * sg
    lateral = pe * cz - pn * sz
    return thrust * along, thrust * normal, thrust * lateral


@numba.njit(cache=True)
def level_alpha(
    s: float, gam: float, az: float, nu: float, ne: float, nn: float
) -> tuple[float, float]:
    """Angle of attack whose thrust, projected on the pitch plane, has normal part ``s T``.

    The 'level' kick needs ``T_n = s T`` (``s = (need - L) / T``), with ``T_n`` the normal
    component of :func:`thrust_components`: the command ``d = cos(alpha) v + sin(alpha)
    n_gamma`` projected on the pitch plane of unit normal ``N`` and renormalized. In the
    velocity frame (``v``, ``n_gamma``, ``l`` = along, normal, lateral) write
    ``N = (N_v, N_g, N_l)``. The unit vectors ``u`` of the pitch plane with ``u . n_gamma = s``
    are ``u = s / sqrt(k) e1 + c e2``, ``c = +-sqrt(1 - s^2 / k)``, ``k = 1 - N_g^2``, with
    the in-plane basis ``e1 = (n_gamma - N_g N) / sqrt(k)``, ``e2 = N x e1
    = (-N_l, 0, N_v) / sqrt(k)``; ``|s| <= sqrt(k)`` is the largest normal part the plane
    allows (``s`` is clipped to it). The command in the vertical plane (``d . l = 0``)
    whose projection is along ``u`` is ``d = N_l u - u_l N`` (it lies in the plane spanned
    by ``u`` and ``N``), and ``alpha = atan2(d . n_gamma, d . v)``; of the two roots ``c``
    the one thrusting forward (larger ``d . v / |d|``) is taken. Then
    ``thrust_components(T, alpha, ...)`` gives ``T_n = s T`` to rounding: the relative
    flight-path angle is held exactly, with the lateral part ``T_l`` (which turns the
    heading, not ``gamma``) whatever the plane requires.

    A zero normal (no pitch plane), or a plane for which the projection is degenerate
    (``k`` or ``|N_l|`` below 1e-12: the vertical plane of the velocity normal to the
    pitch plane), gives the unprojected law ``alpha = arcsin(s)`` (``s`` clipped to
    [-1, 1]).

    Returns
    -------
    alpha : float
        Angle of attack (rad).
    s_used : float
        The normal fraction ``T_n / T`` achieved (``s`` unless clipped).
    """
    if nu == 0.0 and ne == 0.0 and nn == 0.0:
        sc = min(max(s, -1.0), 1.0)
        return np.arcsin(sc), sc
    n_v, n_g, n_l = velocity_frame_components(gam, az, nu, ne, nn)
    return _level_alpha_frame(s, n_v, n_g, n_l)


@numba.njit(cache=True)
def velocity_frame_components(
    gam: float, az: float, nu: float, ne: float, nn: float
) -> tuple[float, float, float]:
    """Components along, normal to (up) and across the velocity of a local (u, e, n) vector."""
    cg = np.cos(gam)
    sg = np.sin(gam)
    cz = np.cos(az)
    sz = np.sin(az)
    horiz = ne * sz + nn * cz
    return nu * sg + horiz * cg, nu * cg - horiz * sg, ne * cz - nn * sz


@numba.njit(cache=True)
def _level_alpha_frame(s: float, n_v: float, n_g: float, n_l: float) -> tuple[float, float]:
    """:func:`level_alpha` from the plane normal's velocity-frame components."""
    k = 1.0 - n_g * n_g
    if k < 1e-12 or abs(n_l) < 1e-12:
        sc = min(max(s, -1.0), 1.0)
        return np.arcsin(sc), sc
    rk = np.sqrt(k)
    sc = min(max(s, -rk), rk)
    w = sc / rk
    c0 = np.sqrt(max(1.0 - w * w, 0.0))
    sgn = 1.0 if n_l > 0.0 else -1.0
    # u = w e1 + c e2 (c = +-c0) in (v, n_gamma, l) components, d = sgn (N_l u - u_l N)
    u_g = w * k / rk
    best_v = 0.0
    best_g = 0.0
    best_cos = -2.0
    for c in (c0, -c0):
        u_v = (-w * n_g * n_v - c * n_l) / rk
        u_l = (-w * n_g * n_l + c * n_v) / rk
        d_v = sgn * (n_l * u_v - u_l * n_v)
        d_g = sgn * (n_l * u_g - u_l * n_g)
        norm = np.sqrt(d_v * d_v + d_g * d_g)
        cos_a = d_v / norm if norm > 0.0 else -2.0
        if cos_a > best_cos:
            best_cos = cos_a
            best_v = d_v
            best_g = d_g
    return np.arctan2(best_g, best_v), sc


def pitch_plane_normal(latitude: float, longitude: float, azimuth: float) -> np.ndarray:
    """Inertial unit normal of the plane through the Earth's centre, the site and ``azimuth``.

    The inertial frame is the Earth-fixed frame at lift-off (x through longitude 0 on the
    equator, z the polar axis). Angles in radians; the normal is ``r_site x u`` with ``u``
    the horizontal unit vector of the azimuth at the site.
    """
    cl, sl = np.cos(latitude), np.sin(latitude)
    co, so = np.cos(longitude), np.sin(longitude)
    up = np.array([cl * co, cl * so, sl])
    east = np.array([-so, co, 0.0])
    north = np.array([-sl * co, -sl * so, cl])
    u = np.sin(azimuth) * east + np.cos(azimuth) * north
    n = np.cross(up, u)
    return n / np.linalg.norm(n)


@numba.njit(cache=True)
def inertial_velocity(x: np.ndarray, omega: float) -> tuple[float, float, float]:
    """Inertial speed (m/s), flight-path angle and azimuth (rad) of state ``x``.

    ``V_I = V + omega x r``: local (up, east, north) components
    ``(V sin(gamma), V cos(gamma) sin(A) + omega r cos(phi), V cos(gamma) cos(A))``.
    """
    r = R_EARTH + x[2]
    vu = x[0] * np.sin(x[1])
    vh = x[0] * np.cos(x[1])
    ve = vh * np.sin(x[7]) + omega * r * np.cos(x[5])
    vn = vh * np.cos(x[7])
    vi = np.sqrt(vu * vu + ve * ve + vn * vn)
    horiz = np.sqrt(ve * ve + vn * vn)
    return vi, np.arctan2(vu, horiz), np.arctan2(ve, vn)


@numba.njit(cache=True)
def _forces(
    t,
    x,
    thrust_vac,
    exit_area,
    alpha_mode,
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
    j2,
    omega,
    aero_on,
    plane,
    steer,
):
    """Angle of attack and forces at one instant (the 2-D kernel's laws, 3-D 'level' kick).

    ``t`` is the time (s) and ``plane`` the inertial unit normal of the pitch plane
    (zeros: none); the 'level' kick solves its angle of attack for the thrust as projected
    on that plane (:func:`level_alpha`). The guided modes (``alpha_mode`` 3, the kick's
    tangent law, and 4, the stage-2 command, with ``steer`` as in
    :func:`slv_mdao.trajectory.kernel._evaluate`) are laws of the attitude about the
    *inertial* velocity, which the vacuum two-body prediction of the guidance works in:
    the thrust's elevation above the local horizontal is ``gamma_I + alpha_I``, so the
    angle of attack about the relative velocity is ``alpha = alpha_I + gamma_I - gamma``.

    Returns (alpha, mach, rho, q, thrust, drag, lift).
    """
    v = x[0]
    m = max(x[4], 1e-6)
    rho, p_a, _tk, a_snd = properties(x[2], atm_model)
    mach = abs(v) / a_snd
    q = 0.5 * rho * v * v
    thrust = 0.0
    if power == 1:
        thrust = max(thrust_vac - p_a * exit_area, 0.0)
    im, wm = _locate(mach_grid, mach)
    qs = q * sref[config] if aero_on else 0.0
    if alpha_mode == 1:
        alpha = pitch_program(t, t_v, t_m, alpha_max, a_m)
    elif alpha_mode == 2:
        alpha = 0.0
        if thrust > 0.0:
            # T_n(alpha) + L = need makes dgamma/dt = 0 (every other term of the equation),
            # T_n the normal part of the thrust projected on the pitch plane
            r = max(R_EARTH + x[2], 0.5 * R_EARTH)
            veff = max(v, 1.0)
            gam = x[1]
            lat = x[5]
            cg = np.cos(gam)
            sg = np.sin(gam)
            clat = np.cos(lat)
            ca = np.cos(x[7])
            g_r, g_n = gravity_components(r, lat, grav_model, j2)
            free = (
                -(g_r * cg + g_n * sg * ca) / veff
                + v * cg / r
                + 2.0 * omega * clat * np.sin(x[7])
                + omega * omega * r * clat * (cg * clat + sg * np.sin(lat) * ca) / veff
            )
            need = -m * veff * free
            nu, ne, nn = plane_normal_local(x, t, omega, plane)
            planar = nu != 0.0 or ne != 0.0 or nn != 0.0
            n_v, n_g, n_l = velocity_frame_components(gam, x[7], nu, ne, nn)
            for _ in range(3):
                ja, wa = _locate(alpha_grid, alpha)
                lift = qs * _bilinear(cl[config], im, wm, ja, wa)
                s = (need - lift) / thrust
                if planar:
                    alpha, _s = _level_alpha_frame(s, n_v, n_g, n_l)
                else:
                    alpha = np.arcsin(min(max(s, -1.0), 1.0))
    elif alpha_mode == 3 or alpha_mode == 4:
        # the laws about the navigated inertial velocity (steer[6:9] its errors)
        vi, gi, _ai = inertial_velocity(x, omega)
        gi = gi + steer[7]
        if alpha_mode == 3:
            r = max(R_EARTH + x[2], 0.5 * R_EARTH) + steer[8]
            sn = (t - steer[2]) / steer[3]
            a_i = kick_alpha(
                vi + steer[6], gi, r, m, thrust, sn, steer[0], steer[1], steer[4], steer[5]
            )
        else:
            a_i = stage2_alpha(steer[0], steer[1], thrust, m, steer[5])
        alpha = a_i + gi - x[1]
    else:
        alpha = 0.0
    ja, wa = _locate(alpha_grid, alpha)
    lift = qs * _bilinear(cl[config], im, wm, ja, wa)
    drag = qs * _bilinear(cd[config, power], im, wm, ja, wa)
    return alpha, mach, rho, q, thrust, drag, lift


@numba.njit(cache=True)
def coast(
    x0: np.ndarray, duration: float, n: int, omega: float, grav_model: int, j2: bool
) -> np.ndarray:
    """RK4 coast without thrust or aerodynamic forces (for the physics checks).

    Returns the ``(n + 1, 8)`` states, row 0 the initial state ``x0`` (module docstring
    order; heading free).
    """
    out = np.empty((n + 1, NSTATE))
    x = x0.copy()
    out[0] = x
    dt = duration / n
    K = np.empty((4, NSTATE))
    xs = np.empty(NSTATE)
    for k in range(n):
        for stage in range(4):
            c = 0.0 if stage == 0 else (1.0 if stage == 3 else 0.5)
            for j in range(NSTATE):
                xs[j] = x[j] + c * dt * K[stage - 1, j] if stage > 0 else x[j]
            equations_of_motion(
                xs, 0.0, 0.0, 0.0, 0.0, 0.0, omega, grav_model, j2, False, False, _NOPLANE,
                0.0, K[stage],
            )  # fmt: skip
        for j in range(NSTATE):
            x[j] += dt / 6.0 * (K[0, j] + 2.0 * K[1, j] + 2.0 * K[2, j] + K[3, j])
        out[k + 1] = x
    return out


@numba.njit(cache=True)
def simulate_kernel3d(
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
    latitude: float,
    longitude: float,
    site_altitude: float,
    azimuth: float,
    omega: float,
    j2: bool,
    plane: np.ndarray,
    guidance: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Fly the seven phases over the rotating Earth; outputs and, optionally, the time series.

    Parameters
    ----------
    gross, prop, thrust_vac, burn, exit_area, upper_mass, fairing_mass, t_v, t_m, t_c1, t_c2,
    alpha_max, a_m, mach_grid, alpha_grid, cd, cl, sref, atm_model, grav_model, aero_on,
    kick_mode, fairing_event, steps, nav, record
        As :func:`slv_mdao.trajectory.kernel.simulate_kernel` (``nav``: the errors of the
        navigated inertial speed, flight-path angle and radius).
    latitude, longitude : float
        Geocentric latitude and longitude of the launch site (rad).
    site_altitude : float
        Altitude of the pad above the model sphere (m).
    azimuth : float
        Launch azimuth relative to the rotating Earth, from north toward east (rad): the
        heading held during the vertical rise and the pitch-over.
    omega : float
        Rotation rate of the Earth (rad/s; 0 for a non-rotating Earth).
    j2 : bool
        Add the J2 zonal term to the inverse-square gravity.
    plane : ndarray (3,)
        Inertial unit normal of the pitch plane (:func:`pitch_plane_normal`), or zeros:
        thrust in the vertical plane of the velocity.
    guidance : ndarray (G_SIZE,)
        As :func:`slv_mdao.trajectory.kernel.simulate_kernel`: ``guidance[G_MODE] == 1``
        flies the closed-loop laws (:func:`slv_mdao.trajectory.guidance.update_steering`)
        from the *inertial* speed and flight-path angle (:func:`inertial_velocity`), the
        attitude converted to the relative velocity's (:func:`_forces`); the stage-3
        ignition at the inertial state's predicted apogee. Otherwise the open-loop
        programme, bit for bit as without guidance.

    Returns
    -------
    out : ndarray (21,)
        Values in the order of :data:`OUTPUT_NAMES_3D` (SI, angles in degrees).
    ts : ndarray (n, 21)
        Time series, columns :data:`TIMESERIES_NAMES_3D` (angles in radians).
    """
    nrow = 0
    for k in range(7):
        nrow += max(steps[k], 1) + 1
    ts = np.zeros((nrow if record else 0, _NTS))
    durations, tb, mdot, inert, tv, tm, status = phase_plan(
        burn, prop, gross, t_v, t_m, t_c1, t_c2, a_m
    )
    stage_of = np.array([0, 0, 0, -1, 1, -1, 2])
    mode_of = np.array([0, 1, 0, 0, 0, 0, 2 if kick_mode == 0 else 0])

    m0 = gross[0] + gross[1] + gross[2] + upper_mass + fairing_mass
    if not m0 > 0.0:
        status |= ST_MASS
    x = np.array([0.0, 0.5 * np.pi, site_altitude, 0.0, m0, latitude, longitude, azimuth])
    config = 0
    t = 0.0

    _rho0, p0, _t0, _a0 = properties(site_altitude, atm_model)
    g_r0, _gn0 = gravity_components(R_EARTH + site_altitude, latitude, grav_model, j2)
    t1_sl = max(thrust_vac[0] - p0 * exit_area[0], 0.0)
    liftoff_tw = t1_sl / (max(m0, 1e-6) * G0)
    if t1_sl <= max(m0, 1e-6) * g_r0:
        status |= ST_LIFTOFF
    stage3_tw = 0.0
    liftoff_vi, _gi0, _ai0 = inertial_velocity(x, omega)

    qmax = 0.0
    nxmax = -1e300
    nymax = 0.0
    trans_alpha = 0.0
    po_mach = 0.0

    K = np.empty((4, NSTATE))
    xs = np.empty(NSTATE)
    guided, steer = steering_state(guidance, nav)  # the guided laws' steering (_forces)
    law = np.zeros(3)  # tangent-law parameters of the kick
    nlaw = 3  # kick constraints: 3 (gamma, energy, radius), 2 (gamma, energy), 1 (gamma)
    kick_level = False  # closed-loop kick fallen back on the 'level' law
    row = 0
    crashed = False
    for ph in range(7):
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
        hold_az = ph <= 1
        n = max(steps[ph], 1)
        if guided:
            amode = start_guided_phase(ph, amode, guidance, steer, law)
            if ph == 5 and not crashed:  # ignition at the inertial state's predicted apogee
                vi, gi, _ai = inertial_velocity(x, omega)
                durations[5] = ignition_coast(
                    R_EARTH + x[2], vi, gi, guidance, steer, tb[2], durations[5]
                )
        dt = durations[ph] / n

        for k in range(n + 1):
            if guided and not crashed and (ph == 4 or ph == 6):
                vi, gi, _ai = inertial_velocity(x, omega)
                nlaw, kick_level = update_steering(
                    ph, k, n, dt, t, vi + steer[6], gi + steer[7], R_EARTH + x[2] + steer[8],
                    x[4], tvac, md, guidance, steer, law, nlaw, kick_level,
                )  # fmt: skip
                if kick_level and ph == 6:
                    amode = 2
            alpha, mach, rho, q, thr, drag, lift = _forces(
                t, x, tvac, ae, amode, config, power, tv, tm, alpha_max, a_m,
                mach_grid, alpha_grid, cd, cl, sref, atm_model, grav_model, j2, omega, aero_on,
                plane, steer,
            )  # fmt: skip
            equations_of_motion(
                x, thr, drag, lift, alpha, md if power == 1 else 0.0, omega, grav_model, j2,
                hold, hold_az, plane, t, K[0],
            )  # fmt: skip
            m_now = max(x[4], 1e-6)
            sa = np.sin(alpha)
            n_x = (thr + lift * sa - drag * np.cos(alpha)) / (m_now * G0)
            n_y = (thr * sa + lift) / (m_now * G0)
            if ph == 6 and k == 0:
                stage3_tw = thr / (m_now * G0)
            if q > qmax:
                qmax = q
            if n_x > nxmax:
                nxmax = n_x
            if abs(n_y) > nymax:
                nymax = abs(n_y)
            if 0.8 <= mach <= 1.3 and abs(alpha) > trans_alpha:
                trans_alpha = abs(alpha)
            if t > 0.0 and not crashed:
                lost = True
                finite = True
                for j in range(NSTATE):
                    if not np.isfinite(x[j]):
                        finite = False
                if not finite:
                    status |= ST_NAN
                elif x[2] < 0.0:
                    status |= ST_GROUND
                elif ph >= 1 and x[0] < 1.0:
                    status |= ST_STALL
                elif abs(x[1]) > np.pi or x[2] > H_DIVERGED or x[0] > V_DIVERGED:
                    status |= ST_DIVERGED
                elif np.cos(x[5]) < _POLE_COS:
                    status |= ST_POLE
                else:
                    lost = False
                if lost:
                    crashed = True
                    x[0] = 0.0
                    x[1] = -0.5 * np.pi
                    x[2] = 0.0
            if record:
                vi, gi, ai = inertial_velocity(x, omega)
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
                ts[row, 15] = x[5]
                ts[row, 16] = x[6]
                ts[row, 17] = x[7]
                ts[row, 18] = vi
                ts[row, 19] = gi
                ts[row, 20] = ai
                row += 1
            if k == n:
                if ph == 1:
                    po_mach = mach
                break
            for stage in range(1, 4):
                c = 1.0 if stage == 3 else 0.5
                for j in range(NSTATE):
                    xs[j] = x[j] + c * dt * K[stage - 1, j]
                a2, _m2, _r2, _q2, thr2, drag2, lift2 = _forces(
                    t + c * dt, xs, tvac, ae, amode, config, power, tv, tm, alpha_max, a_m,
                    mach_grid, alpha_grid, cd, cl, sref, atm_model, grav_model, j2, omega,
                    aero_on, plane, steer,
                )  # fmt: skip
                equations_of_motion(
                    xs, thr2, drag2, lift2, a2, md if power == 1 else 0.0, omega, grav_model,
                    j2, hold, hold_az, plane, t + c * dt, K[stage],
                )  # fmt: skip
            if not crashed:
                for j in range(NSTATE):
                    x[j] += dt / 6.0 * (K[0, j] + 2.0 * K[1, j] + 2.0 * K[2, j] + K[3, j])
            t += dt

    vi, gi, ai = inertial_velocity(x, omega)
    out = np.empty(_NOUT)
    out[0] = x[2]
    out[1] = vi
    out[2] = np.degrees(gi)
    out[3] = R_EARTH * x[3]
    out[4] = qmax
    out[5] = nxmax
    out[6] = nymax
    out[7] = po_mach
    out[8] = np.degrees(trans_alpha)
    out[9] = liftoff_tw
    out[10] = stage3_tw
    out[11] = x[4]
    out[SHORT_RESERVE_INDEX] = steer[STEER_SHORT_RESERVE]
    out[EXCESS_RESERVE_INDEX] = steer[STEER_EXCESS_RESERVE]
    e = N_OUTPUTS  # the extra outputs, after the 2-D kernel's
    out[e] = x[0]
    out[e + 1] = np.degrees(x[1])
    out[e + 2] = np.degrees(x[5])
    out[e + 3] = np.degrees(x[6])
    out[e + 4] = np.degrees(x[7])
    out[e + 5] = np.degrees(ai)
    out[e + 6] = np.degrees(x[6] + omega * t)
    out[e + 7] = liftoff_vi
    finite = (status & ST_NAN) == 0
    for j in range(_NOUT):
        if j != STATUS_INDEX and not np.isfinite(out[j]):
            finite = False
    if not finite:
        status |= ST_NAN
        for j in range(12):
            out[j] = PENALTY[j]
        for j in range(e, _NOUT):
            out[j] = 0.0
    out[STATUS_INDEX] = status
    return out, ts


def simulate3d(
    inputs: Mapping[str, Any],
    *,
    latitude: float = 0.0,
    longitude: float = 0.0,
    site_altitude: float = 0.0,
    azimuth: float = 90.0,
    rotation: bool = True,
    j2: bool = False,
    in_plane: bool = True,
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
    """Fly one trajectory over the rotating Earth from a mapping of inputs (SI, degrees).

    Parameters
    ----------
    inputs
        As :func:`slv_mdao.trajectory.kernel.simulate`.
    latitude, longitude : float
        Launch site (deg, north and east positive).
    site_altitude : float
        Pad altitude (m).
    azimuth : float
        Launch azimuth relative to the ground, from north toward east (deg).
    rotation : bool
        Earth rotates at :data:`~slv_mdao.data.earth.OMEGA_EARTH` (else not at all).
    j2 : bool
        J2 term of the gravity (with ``gravity='inverse_square'``).
    in_plane : bool
        Thrust kept in the launch plane (the inertially fixed plane of the site and the
        launch azimuth at lift-off); else in the vertical plane of the velocity.
    mach, alpha_deg, atmosphere, gravity, aerodynamics, kick_steering, fairing_jettison, steps
        As :func:`slv_mdao.trajectory.kernel.simulate`.
    record
        Also return the time series.
    guidance
        As :func:`slv_mdao.trajectory.kernel.simulate`: None or 'open_loop' the paper's
        programme, 'closed_loop' the guided upper stages (from the inertial state).

    Returns
    -------
    outputs
        Dict keyed by :data:`OUTPUT_NAMES_3D`.
    timeseries
        ``None`` unless ``record``; else arrays keyed by :data:`TIMESERIES_NAMES_3D`
        (angles in degrees, the rest SI).
    """
    out, ts = simulate_kernel3d(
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
        float(np.radians(latitude)),
        float(np.radians(longitude)),
        float(site_altitude),
        float(np.radians(azimuth)),
        OMEGA_EARTH if rotation else 0.0,
        bool(j2),
        pitch_plane_normal(np.radians(latitude), np.radians(longitude), np.radians(azimuth))
        if in_plane
        else np.zeros(3),
        guidance_vector(guidance),
    )
    outputs = dispersed_outputs(dict(zip(OUTPUT_NAMES_3D, out.tolist(), strict=True)), inputs)
    series = series_of(ts, inputs, TIMESERIES_NAMES_3D) if record else None
    return outputs, series


#: Corrections of the launch azimuth aimed at a target inclination
#: (:func:`simulate3d_to_inclination`): one re-flight. A fixed count, so that the flight
#: stays a smooth function of the design (finite-difference gradients); one correction
#: leaves below 0.5 % of the open-loop miss (docs/trajectory.md, "Launch azimuth").
AIM_CORRECTIONS = 1


def simulate3d_to_inclination(
    inputs: Mapping[str, Any],
    *,
    inclination: float,
    orbit_speed: float,
    direction: str = "north",
    latitude: float = 0.0,
    longitude: float = 0.0,
    site_altitude: float = 0.0,
    corrections: int = AIM_CORRECTIONS,
    **kwargs: Any,
) -> tuple[dict[str, float], dict[str, np.ndarray] | None]:
    """Fly with the launch azimuth aimed at a target inclination, corrected on the flight.

    The azimuth of :func:`slv_mdao.data.earth.launch_azimuth` is the velocity triangle at
    the site; the open-loop ascent leaves that triangle (it crosses up to 20 deg of
    latitude in its fixed launch plane before injection) and misses the inclination by
    ``i_flown - i_target`` (0.6 deg for a sun-synchronous orbit from 34.7 deg N). Each
    correction re-aims the formula at ``i_aim <- i_aim + (i_target - i_flown)`` and flies
    again: the miss is a slowly varying function of the aimed inclination, so the
    fixed-point iteration contracts by a factor of about 250 per flight. ``i_aim`` is
    kept reachable (``|phi| <= i_aim <= 180 deg - |phi|``): at the bound (a due-east or
    due-west launch, the lowest or highest inclination the site reaches) the azimuth
    cannot move further and the flight is not repeated. A flight that is lost (crash,
    non-finite state) is not corrected: it is infeasible whatever its plane.

    Parameters
    ----------
    inputs
        As :func:`simulate3d`.
    inclination : float
        Target inclination (deg).
    orbit_speed : float
        Inertial speed at injection the formula assumes (m/s), the target's circular speed.
    direction : {'north', 'south'}
        Pass of the orbit the launch flies along.
    latitude, longitude, site_altitude
        Launch site (deg, deg, m).
    corrections : int
        Re-flights (:data:`AIM_CORRECTIONS`).
    **kwargs
        The other keywords of :func:`simulate3d` (not ``azimuth``).

    Returns
    -------
    outputs, timeseries
        As :func:`simulate3d`, the last flight's; ``outputs['launch_azimuth']`` is the
        ground-relative azimuth it flew (deg).
    """
    lo, hi = abs(latitude), 180.0 - abs(latitude)
    lost = ST_NAN | ST_GROUND | ST_STALL | ST_DIVERGED | ST_MASS | ST_LIFTOFF | ST_POLE
    aim = inclination
    for k in range(corrections + 1):
        azimuth = launch_azimuth(latitude, aim, orbit_speed, direction, site_altitude)
        out, series = simulate3d(
            inputs,
            latitude=latitude,
            longitude=longitude,
            site_altitude=site_altitude,
            azimuth=azimuth,
            **kwargs,
        )
        out["launch_azimuth"] = azimuth
        if k == corrections or int(out["status"]) & lost:
            break
        flown = float(
            orbit_plane(
                out["final_latitude"],
                out["final_inertial_azimuth"],
                out["final_inertial_longitude"],
            )["inclination"]
        )
        new_aim = min(max(aim + (inclination - flown), lo), hi)
        if new_aim == aim:
            break
        aim = new_aim
    return out, series


# --- a population of designs (n_designs > 1) -------------------------------------------


@numba.njit(cache=True, parallel=True)
def simulate_kernel3d_batch(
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
    latitude: float,
    longitude: float,
    site_altitude: float,
    azimuth: np.ndarray,
    omega: float,
    j2: bool,
    plane: np.ndarray,
    guidance: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`simulate_kernel3d` of ``n`` independent designs, spread over the cores.

    A ``numba.prange`` loop over the designs, each flown by :func:`simulate_kernel3d`
    itself (every row bit for bit the single-design flight). Per design, as
    :func:`slv_mdao.trajectory.kernel.simulate_kernel_batch`, plus the launch ``azimuth``
    ``(n,)`` (rad) and the pitch-plane normal ``plane`` ``(n, 3)``; the site, ``omega``,
    ``j2`` and the guidance vector are shared.

    Returns
    -------
    out : ndarray (n, 21)
        Row ``i``: design ``i``'s outputs in the order of :data:`OUTPUT_NAMES_3D`.
    ts : ndarray (n, rows, 21)
        Design ``i``'s time series (``rows = 0`` unless ``record``).
    """
    n = gross.shape[0]
    nrow = 0
    for k in range(7):
        nrow += max(steps[k], 1) + 1
    out = np.empty((n, _NOUT))
    ts = np.zeros((n, nrow if record else 0, _NTS))
    for i in numba.prange(n):
        o, s = simulate_kernel3d(
            gross[i], prop[i], thrust_vac[i], burn[i], exit_area[i], upper_mass[i],
            fairing_mass[i], t_v[i], t_m[i], t_c1[i], t_c2[i], alpha_max[i], a_m[i],
            mach_grid, alpha_grid, cd[i], cl[i], sref[i], atm_model, grav_model, aero_on,
            kick_mode, fairing_event, steps, nav[i], record, latitude, longitude, site_altitude,
            azimuth[i], omega, j2, plane[i], guidance,
        )  # fmt: skip
        out[i] = o
        if record:
            ts[i] = s
    return out, ts


def _fly3d_batch(
    arguments: tuple,
    azimuth: np.ndarray,
    *,
    latitude: float,
    longitude: float,
    site_altitude: float,
    rotation: bool,
    j2: bool,
    in_plane: bool,
    record: bool,
    guidance: Mapping[str, Any] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`simulate_kernel3d_batch` of batch ``arguments`` at launch azimuths (deg)."""
    lat, lon = np.radians(latitude), np.radians(longitude)
    az = [float(np.radians(a)) for a in azimuth]
    planes = np.zeros((len(az), 3))
    if in_plane:  # each design's plane as simulate3d builds it (the same scalar calls)
        for i, a in enumerate(azimuth):
            planes[i] = pitch_plane_normal(lat, lon, np.radians(a))
    return threaded(len(az), simulate_kernel3d_batch)(
        *arguments,
        bool(record),
        float(lat),
        float(lon),
        float(site_altitude),
        np.array(az),
        OMEGA_EARTH if rotation else 0.0,
        bool(j2),
        planes,
        guidance_vector(guidance),
    )


def _batch_arguments(inputs: Mapping[str, Any], n_designs: int, options: Mapping[str, Any]):
    """:func:`~slv_mdao.trajectory.kernel.batch_kernel_arguments` with the kernel options."""
    opt = {**_KERNEL_DEFAULTS, **options}
    return batch_kernel_arguments(inputs, n_designs, *(opt[k] for k in _KERNEL_DEFAULTS))


#: The kernel options of :func:`simulate3d` and their defaults, in
#: :func:`~slv_mdao.trajectory.kernel.kernel_arguments`' order.
_KERNEL_DEFAULTS = {
    "mach": DEFAULT_MACH,
    "alpha_deg": DEFAULT_ALPHA_DEG,
    "atmosphere": "us1976",
    "gravity": "inverse_square",
    "aerodynamics": True,
    "kick_steering": "level",
    "fairing_jettison": "stage2_separation",
    "steps": DEFAULT_STEPS,
}


def simulate3d_batch(
    inputs: Mapping[str, Any],
    n_designs: int,
    *,
    latitude: float = 0.0,
    longitude: float = 0.0,
    site_altitude: float = 0.0,
    azimuth: float | Sequence[float] = 90.0,
    rotation: bool = True,
    j2: bool = False,
    in_plane: bool = True,
    record: bool = False,
    guidance: Mapping[str, Any] | None = None,
    **options: Any,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Fly ``n_designs`` trajectories over the rotating Earth at once.

    Parameters
    ----------
    inputs, n_designs
        Per-design values (:func:`~slv_mdao.trajectory.kernel.batch_kernel_arguments`).
    azimuth
        Launch azimuth (deg): one for every design, or one per design.
    latitude, longitude, site_altitude, rotation, j2, in_plane, record, guidance
        As :func:`simulate3d` (shared by every design).
    **options
        The kernel options of :func:`simulate3d` (``mach``, ..., ``steps``).

    Returns
    -------
    outputs
        Output name -> ``(n,)``; entry ``i`` is :func:`simulate3d` of design ``i``.
    ts
        Raw time series ``(n, rows, 21)`` (radians); design ``i``'s as :func:`simulate3d`
        returns it: ``series_of(ts[i], inputs_i, TIMESERIES_NAMES_3D)``.
    """
    n = int(n_designs)
    az = np.broadcast_to(np.asarray(azimuth, dtype=float), (n,))
    out, ts = _fly3d_batch(
        _batch_arguments(inputs, n, options),
        az,
        latitude=latitude,
        longitude=longitude,
        site_altitude=site_altitude,
        rotation=rotation,
        j2=j2,
        in_plane=in_plane,
        record=record,
        guidance=guidance,
    )
    out[:, OUTPUT_NAMES_3D.index("max_dynamic_pressure")] *= batch_density_factor(inputs, n)
    return {name: out[:, j].copy() for j, name in enumerate(OUTPUT_NAMES_3D)}, ts


def simulate3d_to_inclination_batch(
    inputs: Mapping[str, Any],
    n_designs: int,
    *,
    inclination: float,
    orbit_speed: float,
    direction: str = "north",
    latitude: float = 0.0,
    longitude: float = 0.0,
    site_altitude: float = 0.0,
    corrections: int = AIM_CORRECTIONS,
    rotation: bool = True,
    j2: bool = False,
    in_plane: bool = True,
    record: bool = False,
    guidance: Mapping[str, Any] | None = None,
    **options: Any,
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """:func:`simulate3d_to_inclination` of ``n_designs`` designs at once.

    Every design starts from the same aimed inclination; after each batch of flights the
    designs whose flight is not lost and whose aim moves (the rules of
    :func:`simulate3d_to_inclination`, design by design, with the same scalar operations)
    are flown again, together, at their own corrected azimuths; the others keep their
    last flight. Row ``i`` is :func:`simulate3d_to_inclination` of design ``i``, bit for
    bit; ``outputs['launch_azimuth']`` the azimuth each design flew (deg).

    Parameters and returns as :func:`simulate3d_batch`, with ``inclination``,
    ``orbit_speed``, ``direction`` and ``corrections`` of
    :func:`simulate3d_to_inclination`.
    """
    n = int(n_designs)
    lo, hi = abs(latitude), 180.0 - abs(latitude)
    lost = ST_NAN | ST_GROUND | ST_STALL | ST_DIVERGED | ST_MASS | ST_LIFTOFF | ST_POLE
    arguments = _batch_arguments(inputs, n, options)
    aim = [inclination] * n
    flown_azimuth = np.empty(n)
    out = ts = None
    active = np.arange(n)
    status = OUTPUT_NAMES_3D.index("status")
    lat_j, az_j, lon_j = (
        OUTPUT_NAMES_3D.index(name)
        for name in ("final_latitude", "final_inertial_azimuth", "final_inertial_longitude")
    )
    for k in range(corrections + 1):
        azimuth = [launch_azimuth(latitude, aim[i], orbit_speed, direction, site_altitude)
                   for i in active]  # fmt: skip
        part = arguments if active.size == n else select_designs(arguments, active)
        out_k, ts_k = _fly3d_batch(
            part,
            np.array(azimuth),
            latitude=latitude,
            longitude=longitude,
            site_altitude=site_altitude,
            rotation=rotation,
            j2=j2,
            in_plane=in_plane,
            record=record,
            guidance=guidance,
        )
        if out is None:
            out, ts = out_k, ts_k
        else:
            out[active] = out_k
            if record:
                ts[active] = ts_k
        flown_azimuth[active] = azimuth
        if k == corrections:
            break
        again = []
        for j, i in enumerate(active.tolist()):
            row = out_k[j].tolist()
            if int(row[status]) & lost:
                continue
            flown = float(orbit_plane(row[lat_j], row[az_j], row[lon_j])["inclination"])
            new_aim = min(max(aim[i] + (inclination - flown), lo), hi)
            if new_aim == aim[i]:
                continue
            aim[i] = new_aim
            again.append(i)
        if not again:
            break
        active = np.array(again)
    out[:, OUTPUT_NAMES_3D.index("max_dynamic_pressure")] *= batch_density_factor(inputs, n)
    outputs = {name: out[:, j].copy() for j, name in enumerate(OUTPUT_NAMES_3D)}
    outputs["launch_azimuth"] = flown_azimuth
    return outputs, ts
