"""Compiled (numba) form of the launcher aerodynamic build-up, for real inputs.

:func:`~slv_mdao.aerodynamics.body_buildup.launcher_aero_tables` is the reference: its
numpy kernels state each term with its physical source and are tested term by term against
independent physics, and they stay complex-step safe. One evaluation of it is some 300 small
numpy operations on arrays of ~60 Mach numbers, so its cost is the numpy call overhead, not
the arithmetic. :func:`aero_tables_kernel` computes the same tables, term for term and in the
same order of operations, in one compiled loop over the Mach grid; the tests hold the two to
1e-12 relative on random geometries. It takes real numbers only: the component falls back to
the numpy build-up under complex step.

The parameter vector of the kernel (one array, to keep the call cheap) is laid out as
:data:`PARAMETERS` names it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# the physical constants live in body_buildup; numba freezes them in at compile time
from slv_mdao.aerodynamics.body_buildup import (
    DIAMETER_STEP_EPS,
    GAMMA,
    RECOVERY_FACTOR,
    SEA_LEVEL_RE_PER_M_PER_MACH,
    TRANSONIC_ONSET_MACH,
    TRANSONIC_ONSET_WIDTH,
    VISCOSITY_EXPONENT,
)

#: Order of the entries of the kernel's parameter vector (SI units, angles in rad).
PARAMETERS = (
    "nose_length",
    "fairing_diameter",
    "fairing_cylinder_length",
    "stage3_diameter",
    "stage3_section_length",
    "stage2_diameter",
    "stage2_section_length",
    "stage1_diameter",
    "stage1_section_length",
    "payload_section_length",
    "transition_half_angle",
    "nose_bluntness_ratio",
    "nozzle_exit_area_ratio_0",
    "nozzle_exit_area_ratio_1",
    "nozzle_exit_area_ratio_2",
    "surface_roughness",
    "ascent_altitude_per_mach",
    "density_scale_height",
)

_PI = np.pi


@numba.njit(cache=True, inline="always")
def _smooth_abs(x, eps):
    return x * x / math.sqrt(x * x + eps * eps)


@numba.njit(cache=True, inline="always")
def _smooth_max(a, b, eps):
    return 0.5 * (a + b + _smooth_abs(a - b, eps))


@numba.njit(cache=True, inline="always")
def _soft_max(a, b, width):
    return 0.5 * (a + b + math.sqrt((a - b) ** 2 + width**2))


@numba.njit(cache=True, inline="always")
def _smooth_step(x, x0, width):
    return 0.5 * (1.0 + math.tanh((x - x0) / width))


@numba.njit(cache=True)
def _stagnation_pressure_coefficient(m):
    g = GAMMA
    m2 = m * m
    sub = 1.0 + m2 / 4.0 + (2.0 - g) * m2**2 / 24.0 + (2.0 - g) * (3.0 - 2.0 * g) * m2**3 / 192.0
    ms2 = _soft_max(m, 1.0, 0.01) ** 2
    p02 = ((g + 1.0) ** 2 * ms2 / (4.0 * g * ms2 - 2.0 * (g - 1.0))) ** (g / (g - 1.0)) * (
        (1.0 - g + 2.0 * g * ms2) / (g + 1.0)
    )
    sup = 2.0 * (p02 - 1.0) / (g * ms2)
    w = _smooth_step(m, 1.0, 0.05)
    return (1.0 - w) * sub + w * sup


@numba.njit(cache=True)
def _geometry(kind, nose_length, diameters, lengths, tan_t, sin_t):
    """Scalars of ``stack_geometry`` and the transitions' annulus areas (kind 0 ogive)."""
    d0 = diameters[0]
    if kind == 0:
        big_l = nose_length
        r = 0.5 * d0
        rho = (r * r + big_l * big_l) / (2.0 * r)
        phi0 = math.asin(big_l / rho)
        wetted = 2.0 * _PI * rho * (big_l + (r - rho) * phi0)
        planform = 2.0 * (
            0.5 * big_l * math.sqrt(rho * rho - big_l * big_l)
            + 0.5 * rho * rho * phi0
            + (r - rho) * big_l
        )
        length = nose_length
        nose_fineness = nose_length / d0
    else:
        r = 0.5 * d0
        wetted = 2.0 * _PI * r * r - _PI * d0 * r
        planform = 0.5 * _PI * r * r - d0 * r
        length = 0.0 * d0
        nose_fineness = 0.5 + 0.0 * d0
    d_max = d0
    n = diameters.shape[0]
    annuli = np.empty(max(n - 1, 0))
    for i in range(n):
        d = diameters[i]
        ell = lengths[i]
        wetted = wetted + _PI * d * ell
        planform = planform + d * ell
        length = length + ell
        d_max = _smooth_max(d_max, d, DIAMETER_STEP_EPS)
        if i > 0:
            d_up = diameters[i - 1]
            dr = _smooth_abs(0.5 * (d - d_up), DIAMETER_STEP_EPS)
            l_t = dr / tan_t
            d_big = _smooth_max(d, d_up, DIAMETER_STEP_EPS)
            slant = dr / sin_t
            wetted = wetted + 0.5 * _PI * (d + d_up) * slant - _PI * d_big * l_t
            planform = planform + (0.5 * (d + d_up) - d_big) * l_t
            annuli[i - 1] = 0.25 * _PI * (d + d_up) * 2.0 * dr
    d_base = diameters[n - 1]
    s_ref = 0.25 * _PI * d_max * d_max
    base_area = 0.25 * _PI * d_base * d_base
    nose_area = 0.25 * _PI * d0 * d0
    return length, d_max, s_ref, wetted, planform, base_area, nose_area, nose_fineness, annuli


#: Rows of the per-Mach grid terms of :func:`grid_terms`.
_M_F, _CUTOFF, _T_STAR, _RE_FACTOR, _SUBSONIC, _ONSET, _MACH_TERM, _HEMI, _COAST = range(9)


@numba.njit(cache=True)
def grid_terms(mach, alpha_rad):
    """Terms of the build-up that depend on the (fixed, real) grids only.

    Parameters
    ----------
    mach : numpy.ndarray
        Mach grid (-), (n_mach,).
    alpha_rad : numpy.ndarray
        Angle-of-attack grid (rad), (n_alpha,).

    Returns
    -------
    per_mach : numpy.ndarray
        (9, n_mach): floored Mach, roughness cut-off Mach factor, Eckert ``T*/T_e`` and
        ``(T*/T_e)^-(1+omega)``, subsonic weight of the form factor, transonic onset,
        ``1.59 + 1.83/M_s^2``, hemisphere forebody drag, coasting base drag.
    per_alpha : numpy.ndarray
        (3, n_alpha): ``cos a``, ``sin a``, ``sin(2a) cos(a/2)``.
    viscous : numpy.ndarray
        (n_mach, n_alpha): crossflow shape ``Cdc(M sin|a|) sin(a)|sin(a)|``.
    """
    n_m = mach.shape[0]
    n_a = alpha_rad.shape[0]
    per_mach = np.empty((9, n_m))
    per_alpha = np.empty((3, n_a))
    viscous = np.empty((n_m, n_a))
    for j in range(n_a):
        a = alpha_rad[j]
        per_alpha[0, j] = math.cos(a)
        per_alpha[1, j] = math.sin(a)
        per_alpha[2, j] = math.sin(2.0 * a) * math.cos(0.5 * a)
    for i in range(n_m):
        m = mach[i]
        per_mach[_M_F, i] = math.sqrt(m * m + 0.1**2)
        per_mach[_CUTOFF, i] = _soft_max(44.62 / 38.21 * m**1.16, 1.0, 0.05)
        m2 = m**2
        t_aw = 1.0 + RECOVERY_FACTOR * 0.5 * (GAMMA - 1.0) * m2
        t_star = 0.5 + 0.039 * m2 + 0.5 * t_aw
        per_mach[_T_STAR, i] = t_star
        per_mach[_RE_FACTOR, i] = t_star ** (-(1.0 + VISCOSITY_EXPONENT))
        per_mach[_SUBSONIC, i] = 1.0 - _smooth_step(m, 1.0, 0.1)
        m_s = _soft_max(m, 1.0, 0.05)
        onset = _smooth_step(m, TRANSONIC_ONSET_MACH, TRANSONIC_ONSET_WIDTH)
        per_mach[_ONSET, i] = onset
        per_mach[_MACH_TERM, i] = 1.59 + 1.83 / m_s**2
        per_mach[_HEMI, i] = 0.5 * _stagnation_pressure_coefficient(m_s) * onset
        w = _smooth_step(m, 1.0, 0.05)
        per_mach[_COAST, i] = (1.0 - w) * (0.12 + 0.13 * m * m) + w * 0.25 / m_s
        for j in range(n_a):
            sa = per_alpha[1, j]
            mc = m * abs(sa)
            wc = 0.35 if mc < 1.0 else 1.2
            cdc = 1.2 + 0.8 * math.exp(-(((mc - 1.0) / wc) ** 2))
            viscous[i, j] = cdc * sa * abs(sa)
    return per_mach, per_alpha, viscous


@numba.njit(cache=True)
def aero_tables_kernel(p, mach, per_mach, per_alpha, viscous):
    """Drag and lift tables of the three configurations, as ``launcher_aero_tables``.

    Parameters
    ----------
    p : numpy.ndarray
        Parameters in the order of :data:`PARAMETERS`, (18,).
    mach : numpy.ndarray
        Mach grid (-), (n_mach,).
    per_mach, per_alpha, viscous : numpy.ndarray
        The grid terms of :func:`grid_terms`.

    Returns
    -------
    CD : numpy.ndarray
        (3, 2, n_mach, n_alpha).
    CL : numpy.ndarray
        (3, n_mach, n_alpha).
    reference_area : numpy.ndarray
        (3,).
    """
    n_m = per_mach.shape[1]
    n_a = per_alpha.shape[1]
    nose_length = p[0]
    theta = p[10]
    bluntness = p[11]
    roughness = p[15]
    k_h = p[16]
    scale_h = p[17]
    tan_t = math.tan(theta)
    sin_t = math.sin(theta)
    theta_169 = theta**1.69
    b2 = bluntness**2
    cd_out = np.empty((3, 2, n_m, n_a))
    cl_out = np.empty((3, n_m, n_a))
    s_refs = np.empty(3)
    for c in range(3):
        if c == 0:
            diameters = np.array([p[1], p[3], p[5], p[7]])
            lengths = np.array([p[2], p[4], p[6], p[8]])
            kind = 0
        elif c == 1:
            diameters = np.array([p[1], p[3], p[5]])
            lengths = np.array([p[2], p[4], p[6]])
            kind = 0
        else:
            diameters = np.array([p[3], p[3]])
            lengths = np.array([p[9], p[4]])
            kind = 1
        length, d_max, s_ref, wetted, planform, base_area, nose_area, nose_fineness, annuli = (
            _geometry(kind, nose_length, diameters, lengths, tan_t, sin_t)
        )
        s_refs[c] = s_ref
        exit_ratio = p[12 + c]
        # terms of the vehicle only
        length_over_k = (length / roughness) ** 1.053
        fineness = length / d_max
        ff = 1.0 + 1.5 * fineness**-1.5 + 7.0 * fineness**-3
        nose_angle_169 = math.atan(0.5 / nose_fineness) ** 1.69
        b_ratio = base_area / s_ref
        eta = 0.44 + 0.10 * math.log(length / d_max)
        crossflow = eta * (planform / s_ref)
        for i in range(n_m):
            m = mach[i]
            # friction
            rho_ratio = math.exp(-k_h * m / scale_h)
            re = SEA_LEVEL_RE_PER_M_PER_MACH * per_mach[_M_F, i] * rho_ratio * length
            re_cut = 38.21 * length_over_k * per_mach[_CUTOFF, i]
            re_eff = (re**-4.0 + re_cut**-4.0) ** (-1.0 / 4.0)
            re_star = re_eff * per_mach[_RE_FACTOR, i]
            cf = 0.455 / (math.log10(re_star) ** 2.58) / per_mach[_T_STAR, i]
            ff_m = 1.0 + (ff - 1.0) * per_mach[_SUBSONIC, i]
            friction = cf * ff_m * wetted / s_ref
            # wave drag of the nose and the transitions, blunt forebody
            onset = per_mach[_ONSET, i]
            mach_term = per_mach[_MACH_TERM, i]
            hemi = per_mach[_HEMI, i]
            if kind == 0:
                nose_cd = (1.0 - b2) * (mach_term * nose_angle_169 * onset) + b2 * hemi
                nose = nose_cd * nose_area / s_ref
            else:
                nose = hemi * nose_area / s_ref
            trans = 0.0 * friction
            cone = mach_term * theta_169 * onset
            for annulus in annuli:
                trans = trans + cone * annulus / s_ref
            # base, coasting and firing
            coast = per_mach[_COAST, i]
            base_coast = coast * (1.0 - 0.0) * b_ratio
            base_fire = coast * (1.0 - exit_ratio) * b_ratio
            common = friction + nose + trans
            ca_off = common + base_coast
            ca_on = common + base_fire
            # normal force, wind axes
            for j in range(n_a):
                sa = per_alpha[1, j]
                ca = per_alpha[0, j]
                cn = b_ratio * per_alpha[2, j] + crossflow * viscous[i, j]
                cl_out[c, i, j] = cn * ca - ca_off * sa
                cd_out[c, 0, i, j] = cn * sa + ca_off * ca
                cd_out[c, 1, i, j] = cn * sa + ca_on * ca
    return cd_out, cl_out, s_refs
