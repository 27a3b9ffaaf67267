"""Fast form of the launcher aerodynamic build-up, for real inputs: the same numbers, bit for bit.

:func:`~slv_mdao.aerodynamics.body_buildup.launcher_aero_tables` is the reference: its
numpy kernels state each term with its physical source, are tested term by term against
independent physics and stay complex-step safe. One evaluation of it is some 300 small
numpy operations on arrays of ~60 Mach numbers, so its cost is numpy's per-call overhead,
not the arithmetic. :func:`aero_tables` computes the same tables with about a dozen numpy
calls and two compiled (numba) loops:

* every transcendental function of a design-dependent quantity (``arcsin``, ``arctan``,
  ``log``, ``log10``, ``exp``, powers) is evaluated by the same numpy call on the same
  operand type as in the reference, gathered over the three configurations: numpy's
  vectorised implementations (SIMD on this hardware) round differently from the C library
  that compiled code calls, so computing them in numba would move the tables by an ulp and,
  through the gradient polish of the search, change an optimization's path;
* the terms of the (fixed) grids are the reference's own cached values;
* everything else (the geometry, the sums and products of the build-up, the normal force
  and the wind axes) is IEEE arithmetic and ``sqrt``, correctly rounded in numpy and in
  numba alike, in the reference's order of operations, in two compiled loops.

The tests hold :func:`aero_tables` equal to the reference, bit for bit, on random
geometries. Complex-stepped inputs go through the reference.

:func:`aero_tables_batch` computes the tables of N designs (a population model's rows) in
one call, each row bit for bit :func:`aero_tables` of that design: the same numpy calls on
the designs' stacked operands, contiguous arrays of (N,) for the reference's scalar operands
and (N, 3), (N, 3, n_mach) for its arrays (numpy's loops give an element the same bits
whatever the array's length and the element's place in it; checked element by element on
this machine for every function involved, whose array ufuncs there even gave the C
library's bits, unlike numpy's ``tanh``), then the same two compiled loops, design by
design. The one scalar power of the reference, ``(length / roughness) ** 1.053`` on numpy
float64 scalars, is the C library's ``pow`` there; the batch computes it in its compiled
geometry loop, which calls the same ``pow``, rather than with the array ufunc ``power``,
which numpy may vectorise (SIMD) on other hardware. The tests hold every row equal to
:func:`aero_tables` on random geometries.
"""

from __future__ import annotations

import numba
import numpy as np

from slv_mdao.aerodynamics import body_buildup as bb

#: Order of the entries of the parameter vector of :func:`aero_tables` (SI, angles in rad).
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

#: Columns of the per-configuration geometry of :func:`_geometry`.
_LENGTH, _D_MAX, _S_REF, _WETTED, _PLANFORM, _BASE, _NOSE_AREA, _NOSE_FINENESS = range(8)

_PI = np.pi
_EPS = bb.DIAMETER_STEP_EPS


@numba.njit(cache=True, inline="always")
def _smooth_abs(x, eps):
    return x * x / np.sqrt(x * x + eps * eps)


@numba.njit(cache=True, inline="always")
def _smooth_max(a, b, eps):
    return 0.5 * (a + b + _smooth_abs(a - b, eps))


@numba.njit(cache=True)
def _geometry(p, ogive_wetted, ogive_planform, tan_t, sin_t):
    """``stack_geometry`` of the three configurations (the ogive's own terms given).

    Returns the (3, 8) scalars (columns ``_LENGTH`` ...), the (3, 3) annulus areas of the
    transitions and their number per configuration.
    """
    geo = np.empty((3, 8))
    annuli = np.zeros((3, 3))
    n_annuli = np.zeros(3, dtype=np.int64)
    _fill_geometry(p, ogive_wetted, ogive_planform, tan_t, sin_t, geo, annuli, n_annuli)
    return geo, annuli, n_annuli


@numba.njit(cache=True)
def _fill_geometry(p, ogive_wetted, ogive_planform, tan_t, sin_t, geo, annuli, n_annuli):
    """:func:`_geometry` written into ``geo`` (3, 8), ``annuli`` (3, 3, zeroed), ``n_annuli``."""
    diameters = np.empty(4)
    lengths = np.empty(4)
    for c in range(3):
        if c < 2:
            n = 4 - c
            diameters[0], diameters[1], diameters[2], diameters[3] = p[1], p[3], p[5], p[7]
            lengths[0], lengths[1], lengths[2], lengths[3] = p[2], p[4], p[6], p[8]
            d0 = p[1]
            wetted = ogive_wetted
            planform = ogive_planform
            length = p[0]
            nose_fineness = p[0] / d0
        else:
            n = 2
            diameters[0], diameters[1] = p[3], p[3]
            lengths[0], lengths[1] = p[9], p[4]
            d0 = p[3]
            r = 0.5 * d0
            wetted = 2.0 * _PI * r * r - _PI * d0 * r
            planform = 0.5 * _PI * r * r - d0 * r
            length = 0.0 * d0
            nose_fineness = 0.5 + 0.0 * d0
        d_max = d0
        for i in range(n):
            d = diameters[i]
            ell = lengths[i]
            wetted = wetted + _PI * d * ell
            planform = planform + d * ell
            length = length + ell
            d_max = _smooth_max(d_max, d, _EPS)
            if i > 0:
                d_up = diameters[i - 1]
                dr = _smooth_abs(0.5 * (d - d_up), _EPS)
                l_t = dr / tan_t
                d_big = _smooth_max(d, d_up, _EPS)
                slant = dr / sin_t
                wetted = wetted + 0.5 * _PI * (d + d_up) * slant - _PI * d_big * l_t
                planform = planform + (0.5 * (d + d_up) - d_big) * l_t
                annuli[c, i - 1] = 0.25 * _PI * (d + d_up) * 2.0 * dr
        n_annuli[c] = n - 1
        d_base = diameters[n - 1]
        geo[c, _LENGTH] = length
        geo[c, _D_MAX] = d_max
        geo[c, _S_REF] = 0.25 * _PI * d_max * d_max
        geo[c, _WETTED] = wetted
        geo[c, _PLANFORM] = planform
        geo[c, _BASE] = 0.25 * _PI * d_base * d_base
        geo[c, _NOSE_AREA] = 0.25 * _PI * d0 * d0
        geo[c, _NOSE_FINENESS] = nose_fineness


@numba.njit(cache=True)
def _tables(
    p,
    geo,
    annuli,
    n_annuli,
    cf,
    ff_a,
    ff_b,
    log_fineness,
    nose_angle_169,
    theta_169,
    subsonic,
    mach_term,
    onset,
    hemi,
    coast,
    potential,
    viscous,
    cos_a,
    sin_a,
):
    """The build-up's sums and products, normal force and wind axes (IEEE arithmetic)."""
    n_m = cf.shape[1]
    n_a = cos_a.shape[0]
    cd_out = np.empty((3, 2, n_m, n_a))
    cl_out = np.empty((3, n_m, n_a))
    s_refs = np.empty(3)
    _fill_tables(
        p,
        geo,
        annuli,
        n_annuli,
        cf,
        ff_a,
        ff_b,
        log_fineness,
        nose_angle_169,
        theta_169,
        subsonic,
        mach_term,
        onset,
        hemi,
        coast,
        potential,
        viscous,
        cos_a,
        sin_a,
        cd_out,
        cl_out,
        s_refs,
    )
    return cd_out, cl_out, s_refs


@numba.njit(cache=True)
def _fill_tables(
    p,
    geo,
    annuli,
    n_annuli,
    cf,
    ff_a,
    ff_b,
    log_fineness,
    nose_angle_169,
    theta_169,
    subsonic,
    mach_term,
    onset,
    hemi,
    coast,
    potential,
    viscous,
    cos_a,
    sin_a,
    cd_out,
    cl_out,
    s_refs,
):
    """:func:`_tables` written into ``cd_out`` (3, 2, n_mach, n_alpha), ``cl_out``, ``s_refs``."""
    n_m = cf.shape[1]
    n_a = cos_a.shape[0]
    b = p[11]
    b2 = b * b
    for c in range(3):
        s_ref = geo[c, _S_REF]
        s_refs[c] = s_ref
        wetted = geo[c, _WETTED]
        nose_area = geo[c, _NOSE_AREA]
        exit_ratio = p[12 + c]
        ff = 1.0 + 1.5 * ff_a[c] + 7.0 * ff_b[c]
        b_ratio = geo[c, _BASE] / s_ref
        crossflow = (0.44 + 0.10 * log_fineness[c]) * (geo[c, _PLANFORM] / s_ref)
        for i in range(n_m):
            ff_m = 1.0 + (ff - 1.0) * subsonic[i]
            friction = cf[c, i] * ff_m * wetted / s_ref
            if c < 2:
                nose_cd = (1.0 - b2) * (mach_term[i] * nose_angle_169[c] * onset[i])
                nose_cd = nose_cd + b2 * hemi[i]
                nose = nose_cd * nose_area / s_ref
            else:
                nose = hemi[i] * nose_area / s_ref
            trans = 0.0 * friction
            cone = mach_term[i] * theta_169 * onset[i]
            for k in range(n_annuli[c]):
                trans = trans + cone * annuli[c, k] / s_ref
            base_coast = coast[i] * (1.0 - 0.0) * b_ratio
            base_fire = coast[i] * (1.0 - exit_ratio) * b_ratio
            common = friction + nose + trans
            ca_off = common + base_coast
            ca_on = common + base_fire
            for j in range(n_a):
                cn = b_ratio * potential[j] + crossflow * viscous[i, j]
                sa = sin_a[j]
                ca = cos_a[j]
                cl_out[c, i, j] = cn * ca - ca_off * sa
                cd_out[c, 0, i, j] = cn * sa + ca_off * ca
                cd_out[c, 1, i, j] = cn * sa + ca_on * ca


@numba.njit(cache=True, error_model="numpy")
def _geometry_batch(P, ogive_wetted, ogive_planform, tan_t, sin_t):
    """:func:`_geometry` of each row of ``P`` (N, 18), and the roughness ratios' powers.

    Returns the (N, 3, 8) scalars, the (N, 3, 3) annulus areas, their (N, 3) numbers and
    the (N, 3) ``(length / roughness) ** 1.053`` of the configurations. That power is a
    float64 scalar ``**`` in :func:`aero_tables`, which numpy computes with the C library's
    ``pow``, as compiled code does (not with the ufunc ``power`` of arrays); its division
    is numpy's too (``error_model``: a zero roughness gives ``inf``, as there, not an
    exception; :func:`_fill_geometry` keeps its own, as in :func:`aero_tables`).
    """
    n = P.shape[0]
    geo = np.empty((n, 3, 8))
    annuli = np.zeros((n, 3, 3))
    n_annuli = np.zeros((n, 3), dtype=np.int64)
    length_ratio = np.empty((n, 3))
    for i in range(n):
        _fill_geometry(
            P[i],
            ogive_wetted[i],
            ogive_planform[i],
            tan_t[i],
            sin_t[i],
            geo[i],
            annuli[i],
            n_annuli[i],
        )
        roughness = P[i, 15]
        for c in range(3):
            length_ratio[i, c] = (geo[i, c, _LENGTH] / roughness) ** 1.053
    return geo, annuli, n_annuli, length_ratio


@numba.njit(cache=True)
def _tables_batch(
    P,
    geo,
    annuli,
    n_annuli,
    cf,
    ff_a,
    ff_b,
    log_fineness,
    nose_angle_169,
    theta_169,
    subsonic,
    mach_term,
    onset,
    hemi,
    coast,
    potential,
    viscous,
    cos_a,
    sin_a,
):
    """:func:`_tables` of each row of ``P`` (N, 18), the design-dependent terms stacked."""
    n = P.shape[0]
    n_m = cf.shape[2]
    n_a = cos_a.shape[0]
    cd_out = np.empty((n, 3, 2, n_m, n_a))
    cl_out = np.empty((n, 3, n_m, n_a))
    s_refs = np.empty((n, 3))
    for i in range(n):
        _fill_tables(
            P[i],
            geo[i],
            annuli[i],
            n_annuli[i],
            cf[i],
            ff_a[i],
            ff_b[i],
            log_fineness[i],
            nose_angle_169[i],
            theta_169[i],
            subsonic,
            mach_term,
            onset,
            hemi,
            coast,
            potential,
            viscous,
            cos_a,
            sin_a,
            cd_out[i],
            cl_out[i],
            s_refs[i],
        )
    return cd_out, cl_out, s_refs


def grid_terms(mach: np.ndarray, alpha_deg: np.ndarray) -> tuple[np.ndarray, ...]:
    """The grid-only terms of the reference build-up (its own cached values).

    Parameters
    ----------
    mach : numpy.ndarray
        Mach grid (-), (n_mach,).
    alpha_deg : numpy.ndarray
        Angle-of-attack grid (deg), (n_alpha,).

    Returns
    -------
    tuple of numpy.ndarray
        Mach grid, floored Mach, cut-off Mach factor, ``T*/T_e``, ``(T*/T_e)^-(1+omega)``,
        subsonic weight, ``1.59 + 1.83/M_s^2``, transonic onset, hemisphere drag, coasting
        base drag, slender-body and crossflow shapes, ``cos a``, ``sin a``.
    """
    m = np.asarray(mach, dtype=float)
    a = np.deg2rad(np.asarray(alpha_deg, dtype=float))
    t_star, re_factor = bb._eckert_reference_temperature(m)
    mach_term, onset = bb._cone_wave_mach_terms(m)
    potential, viscous = bb._normal_force_shapes(a, m)
    cos_a, sin_a = bb._cos_sin(a)
    return (
        m,
        bb._floored_mach(m, 0.1),
        bb._cutoff_mach_factor(m),
        t_star,
        re_factor,
        bb._subsonic_weight(m),
        mach_term,
        onset,
        bb._hemisphere_forebody_drag(m),
        bb._coast_base_drag(m),
        np.ascontiguousarray(potential[0]),
        np.ascontiguousarray(viscous),
        cos_a,
        sin_a,
    )


def aero_tables(p: np.ndarray, grid: tuple[np.ndarray, ...]):
    """The tables of the reference ``launcher_aero_tables``, bit for bit (real inputs).

    Parameters
    ----------
    p : numpy.ndarray
        Parameters in the order of :data:`PARAMETERS`, (18,), float.
    grid : tuple of numpy.ndarray
        :func:`grid_terms` of the Mach and alpha grids.

    Returns
    -------
    CD : numpy.ndarray
        (3, 2, n_mach, n_alpha).
    CL : numpy.ndarray
        (3, n_mach, n_alpha).
    reference_area : numpy.ndarray
        (3,).
    """
    (m, m_f, cutoff, t_star, re_factor, subsonic, mach_term, onset, hemi, coast) = grid[:10]
    potential, viscous, cos_a, sin_a = grid[10:]
    # each transcendental below is the reference's numpy call on the same operand type
    # (0-d arrays and arrays give the same elements; numpy float64 scalars take the C
    # library's pow, as ``**`` on them does in the reference)
    ell = np.asarray(p[0])
    r = 0.5 * np.asarray(p[1])
    rho = (r * r + ell * ell) / (2.0 * r)
    phi0 = np.arcsin(ell / rho)
    ogive_wetted = 2.0 * np.pi * rho * (ell + (r - rho) * phi0)
    ogive_planform = 2.0 * (
        0.5 * ell * np.sqrt(rho * rho - ell * ell) + 0.5 * rho * rho * phi0 + (r - rho) * ell
    )
    theta = p[10]
    geo, annuli, n_annuli = _geometry(
        p, float(ogive_wetted), float(ogive_planform), float(np.tan(theta)), float(np.sin(theta))
    )
    length = geo[:, _LENGTH]
    fineness = length / geo[:, _D_MAX]
    roughness = p[15]
    length_ratio = np.array([(length[c] / roughness) ** 1.053 for c in range(3)])
    rho_ratio = np.exp(-p[16] * m / p[17])
    re = bb.SEA_LEVEL_RE_PER_M_PER_MACH * m_f * rho_ratio * length[:, None]
    re_cut = 38.21 * length_ratio[:, None] * cutoff
    re_eff = (re**-4.0 + re_cut**-4.0) ** (-1.0 / 4.0)
    cf = 0.455 / (np.log10(re_eff * re_factor) ** 2.58) / t_star
    nose_angle_169 = np.arctan(0.5 / geo[:, _NOSE_FINENESS]) ** 1.69
    return _tables(
        p,
        geo,
        annuli,
        n_annuli,
        cf,
        fineness**-1.5,
        fineness**-3,
        np.log(fineness),
        nose_angle_169,
        float(np.asarray(theta) ** 1.69),
        subsonic,
        mach_term,
        onset,
        hemi,
        coast,
        potential,
        viscous,
        cos_a,
        sin_a,
    )


def aero_tables_batch(
    P: np.ndarray, grid: tuple[np.ndarray, ...]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`aero_tables` of N designs in one call, row ``i`` that of ``P[i]`` bit for bit.

    The same steps as :func:`aero_tables`, over the designs at once: each transcendental
    function is the same numpy call on the designs' stacked operands (a contiguous array of
    the reference's operands, (N,) for its scalars, (N, 3) and (N, 3, n_mach) for its
    arrays: numpy's loops give each element the bits they give it alone), the roughness
    ratios' scalar powers are the C library's ``pow`` as in the reference, and the
    arithmetic runs in the two compiled loops of :func:`aero_tables`, design by design.
    Rows are independent: a row holding a NaN gives NaN tables in that row only.

    Parameters
    ----------
    P : numpy.ndarray
        Parameters of N designs, (N, 18), real, one row in the order of :data:`PARAMETERS`.
    grid : tuple of numpy.ndarray
        :func:`grid_terms` of the Mach and alpha grids.

    Returns
    -------
    CD : numpy.ndarray
        (N, 3, 2, n_mach, n_alpha).
    CL : numpy.ndarray
        (N, 3, n_mach, n_alpha).
    reference_area : numpy.ndarray
        (N, 3).

    Raises
    ------
    TypeError
        For complex parameters (complex steps go through the reference, design by design).
    ValueError
        If ``P`` is not (N, 18).
    """
    if np.iscomplexobj(P):
        raise TypeError("aero_tables_batch: real parameters only (complex: the reference)")
    P = np.ascontiguousarray(P, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != len(PARAMETERS):
        raise ValueError(f"aero_tables_batch: P must be (N, {len(PARAMETERS)}), not {P.shape}")
    (m, m_f, cutoff, t_star, re_factor, subsonic, mach_term, onset, hemi, coast) = grid[:10]
    potential, viscous, cos_a, sin_a = grid[10:]
    # the steps of aero_tables, each on the designs' stacked operands (contiguous arrays,
    # as the reference's 0-d and (3,), (3, n_mach) ones; element by element the same bits)
    ell = P[:, 0]
    r = 0.5 * P[:, 1]
    rho = (r * r + ell * ell) / (2.0 * r)
    phi0 = np.arcsin(ell / rho)
    ogive_wetted = 2.0 * np.pi * rho * (ell + (r - rho) * phi0)
    ogive_planform = 2.0 * (
        0.5 * ell * np.sqrt(rho * rho - ell * ell) + 0.5 * rho * rho * phi0 + (r - rho) * ell
    )
    theta = np.ascontiguousarray(P[:, 10])
    geo, annuli, n_annuli, length_ratio = _geometry_batch(
        P, ogive_wetted, ogive_planform, np.tan(theta), np.sin(theta)
    )
    length = geo[:, :, _LENGTH]
    fineness = length / geo[:, :, _D_MAX]
    rho_ratio = np.exp(-P[:, 16, None] * m / P[:, 17, None])
    re = bb.SEA_LEVEL_RE_PER_M_PER_MACH * m_f * rho_ratio[:, None, :] * length[:, :, None]
    re_cut = 38.21 * length_ratio[:, :, None] * cutoff
    re_eff = (re**-4.0 + re_cut**-4.0) ** (-1.0 / 4.0)
    cf = 0.455 / (np.log10(re_eff * re_factor) ** 2.58) / t_star
    nose_angle_169 = np.arctan(0.5 / geo[:, :, _NOSE_FINENESS]) ** 1.69
    return _tables_batch(
        P,
        geo,
        annuli,
        n_annuli,
        cf,
        fineness**-1.5,
        fineness**-3,
        np.log(fineness),
        nose_angle_169,
        theta**1.69,
        subsonic,
        mach_term,
        onset,
        hemi,
        coast,
        potential,
        viscous,
        cos_a,
        sin_a,
    )
