"""Atmosphere models of the trajectory: US Standard Atmosphere 1976, exponential, vacuum.

All functions take the *geometric* altitude ``z`` in metres and return SI values:
density (kg/m**3), pressure (Pa), temperature (K) and speed of sound (m/s).

Models
------
``us1976``
    U.S. Standard Atmosphere, 1976 (NOAA/NASA/USAF, Washington D.C., 1976; NOAA-S/T 76-1562).

    * 0 to 86 km: the seven layers of the document (its Table 4), computed from its
      equations: geopotential altitude ``H = r0 z / (r0 + z)`` with ``r0 = 6356.766 km``,
      molecular-scale temperature ``T_M = T_b + L_b (H - H_b)``, hydrostatic pressure
      ``p = p_b [T_b / T_M]^(g0' M0 / (R* L_b))`` (``L_b != 0``) or
      ``p = p_b exp(-g0' M0 (H - H_b) / (R* T_b))`` (``L_b = 0``), density
      ``rho = p M0 / (R* T_M)``, speed of sound ``a = sqrt(gamma R* T_M / M0)``.
      Constants from the document: ``g0' = 9.80665 m/s**2``, ``M0 = 28.9644 kg/kmol``,
      ``R* = 8314.32 J/(kmol K)``, ``gamma = 1.4``. The kinetic temperature equals
      ``T_M`` below 80 km; between 80 and 86 km it is ``T_M M/M0`` with the document's
      ratio ``M/M0`` (Table 8), interpolated linearly (it differs from 1 by at most
      4.2e-4, so density and pressure, which depend on ``T_M`` only, are exact).
    * 86 to 1000 km: density and pressure interpolated in ``ln`` by a natural cubic
      spline through the document's published Table I values (geometric altitude):
      86, 90, 95, 100, 110, 120, 130, 150, 175, 200, 250, 300, 400, 500, 600, 700, 800,
      900 and 1000 km. The temperature above 86 km is the document's kinetic-temperature
      profile (isothermal 186.8673 K to 91 km, elliptical arc to 110 km, +12 K/km to
      120 km, then ``T_inf - (T_inf - T_10) exp(-lambda xi)`` with ``T_inf = 1000 K``,
      ``T_10 = 360 K``, ``lambda = 0.01875 /km``, ``xi = (z - 120)(r0 + 120)/(r0 + z)``).
      The document defines the speed of sound only below 86 km; above, it is held at its
      86 km value (274.10 m/s). Above 1000 km the logs are extrapolated linearly
      (the natural spline's end slope); below -5 km the altitude is clamped to -5 km.

``exponential``
    Paper Eq. 21, ``rho = rho0 exp(-z / beta)`` with ``rho0 = 1.225 kg/m**3`` and scale
    height ``beta = 7200 m`` (the paper gives no value; a least-squares fit of
    ``ln(rho / 1.225)`` of US 1976 over 0 to 86 km gives 7.20 km, over 0 to 60 km
    7.14 km). Isothermal: ``p = p0 exp(-z / beta)`` with ``p0 = 101325 Pa``, so
    ``T = p0 / (rho0 R) = 288.15 K`` and ``a = 340.29 m/s`` everywhere.

``vacuum``
    ``rho = p = 0``; temperature and speed of sound held at the sea-level standard values
    (288.15 K, 340.29 m/s) so that a Mach number stays defined.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.interpolate import CubicSpline

#: Model codes used by the compiled kernel.
MODEL_CODES = {"us1976": 0, "exponential": 1, "vacuum": 2}

# --- US 1976 constants --------------------------------------------------------------
G0 = 9.80665
R_STAR = 8314.32
M0 = 28.9644
R0_GEOPOT = 6356766.0
GAMMA_AIR = 1.4
R_AIR = R_STAR / M0
T_SL = 288.15
P_SL = 101325.0
RHO_SL = P_SL / (R_AIR * T_SL)
A_SL = np.sqrt(GAMMA_AIR * R_AIR * T_SL)

_H_BASE = np.array([0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, 84852.0])
_LAPSE = np.array([-0.0065, 0.0, 0.001, 0.0028, 0.0, -0.0028, -0.002])


def _layer_bases() -> tuple[np.ndarray, np.ndarray]:
    t_b = np.empty(8)
    p_b = np.empty(8)
    t_b[0] = T_SL
    p_b[0] = P_SL
    c = G0 * M0 / R_STAR
    for i in range(7):
        dh = _H_BASE[i + 1] - _H_BASE[i]
        t_b[i + 1] = t_b[i] + _LAPSE[i] * dh
        if _LAPSE[i] == 0.0:
            p_b[i + 1] = p_b[i] * np.exp(-c * dh / t_b[i])
        else:
            p_b[i + 1] = p_b[i] * (t_b[i] / t_b[i + 1]) ** (c / _LAPSE[i])
    return t_b, p_b


_T_BASE, _P_BASE = _layer_bases()

#: Speed of sound at 86 km (m/s), held constant above.
A_86KM = float(np.sqrt(GAMMA_AIR * R_AIR * _T_BASE[7]))

# Molecular-weight ratio M/M0 between 80 and 86 km (US 1976, Table 8), every 500 m.
_MRATIO_Z = np.arange(80000.0, 86000.0 + 1.0, 500.0)
_MRATIO = np.array(
    [
        1.0,
        0.999996,
        0.999989,
        0.999971,
        0.999941,
        0.999909,
        0.999870,
        0.999829,
        0.999786,
        0.999741,
        0.999694,
        0.999641,
        0.999579,
    ]
)

# US 1976 Table I, geometric altitude (m), pressure (Pa), density (kg/m**3).
UPPER_TABLE_Z = np.array(
    [
        86e3,
        90e3,
        95e3,
        100e3,
        110e3,
        120e3,
        130e3,
        150e3,
        175e3,
        200e3,
        250e3,
        300e3,
        400e3,
        500e3,
        600e3,
        700e3,
        800e3,
        900e3,
        1000e3,
    ]
)
UPPER_TABLE_P = np.array(
    [
        3.7338e-1,
        1.8359e-1,
        7.5966e-2,
        3.2011e-2,
        7.1042e-3,
        2.5382e-3,
        1.2505e-3,
        4.5422e-4,
        1.7936e-4,
        8.4736e-5,
        2.4767e-5,
        8.7704e-6,
        1.4518e-6,
        3.0236e-7,
        8.2130e-8,
        3.1908e-8,
        1.7036e-8,
        1.0873e-8,
        7.5138e-9,
    ]
)
UPPER_TABLE_RHO = np.array(
    [
        6.958e-6,
        3.416e-6,
        1.393e-6,
        5.604e-7,
        9.708e-8,
        2.222e-8,
        8.152e-9,
        2.076e-9,
        6.339e-10,
        2.541e-10,
        6.073e-11,
        1.916e-11,
        2.803e-12,
        5.215e-13,
        1.137e-13,
        3.070e-14,
        1.136e-14,
        5.759e-15,
        3.561e-15,
    ]
)


def _spline_coefficients(z: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Coefficients (4, n-1) of the natural cubic spline of ``y(z)`` (scipy layout)."""
    return np.ascontiguousarray(CubicSpline(z, y, bc_type="natural").c)


_LNP_C = _spline_coefficients(UPPER_TABLE_Z, np.log(UPPER_TABLE_P))
_LNRHO_C = _spline_coefficients(UPPER_TABLE_Z, np.log(UPPER_TABLE_RHO))


@numba.njit(cache=True)
def _spline_eval(z: float, zk: np.ndarray, c: np.ndarray) -> float:
    n = zk.shape[0]
    if z >= zk[n - 1]:
        # linear extrapolation with the end slope of the last piece
        dz = zk[n - 1] - zk[n - 2]
        slope = 3.0 * c[0, n - 2] * dz * dz + 2.0 * c[1, n - 2] * dz + c[2, n - 2]
        yend = c[0, n - 2] * dz**3 + c[1, n - 2] * dz**2 + c[2, n - 2] * dz + c[3, n - 2]
        return yend + slope * (z - zk[n - 1])
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if zk[mid] <= z:
            lo = mid
        else:
            hi = mid
    dz = z - zk[lo]
    return ((c[0, lo] * dz + c[1, lo]) * dz + c[2, lo]) * dz + c[3, lo]


@numba.njit(cache=True)
def _upper_temperature(z: float) -> float:
    """US 1976 kinetic temperature (K) above 86 km (geometric altitude z in m)."""
    if z < 91000.0:
        return 186.8673
    if z < 110000.0:
        x = (z - 91000.0) / -19942.9
        return 263.1905 - 76.3232 * np.sqrt(max(1.0 - x * x, 0.0))
    if z < 120000.0:
        return 240.0 + 0.012 * (z - 110000.0)
    xi = (z - 120000.0) * (R0_GEOPOT + 120000.0) / (R0_GEOPOT + z)
    return 1000.0 - 640.0 * np.exp(-0.01875e-3 * xi)


@numba.njit(cache=True)
def us1976(z: float) -> tuple[float, float, float, float]:
    """US Standard Atmosphere 1976 at geometric altitude ``z`` (m).

    Returns
    -------
    (density kg/m**3, pressure Pa, temperature K, speed of sound m/s)
    """
    if z < 86000.0:
        z = max(z, -5000.0)
        h = R0_GEOPOT * z / (R0_GEOPOT + z)
        i = 0
        while i < 6 and h >= _H_BASE[i + 1]:
            i += 1
        lapse = _LAPSE[i]
        c = G0 * M0 / R_STAR
        tm = _T_BASE[i] + lapse * (h - _H_BASE[i])
        if lapse == 0.0:
            p = _P_BASE[i] * np.exp(-c * (h - _H_BASE[i]) / _T_BASE[i])
        else:
            p = _P_BASE[i] * (_T_BASE[i] / tm) ** (c / lapse)
        rho = p / (R_AIR * tm)
        a = np.sqrt(GAMMA_AIR * R_AIR * tm)
        t = tm
        if z > 80000.0:
            t = tm * np.interp(z, _MRATIO_Z, _MRATIO)
        return rho, p, t, a
    lnp = _spline_eval(z, UPPER_TABLE_Z, _LNP_C)
    lnrho = _spline_eval(z, UPPER_TABLE_Z, _LNRHO_C)
    return np.exp(lnrho), np.exp(lnp), _upper_temperature(z), A_86KM


#: Sea-level density and scale height of the exponential model (paper Eq. 21).
EXP_RHO0 = 1.225
EXP_SCALE_HEIGHT = 7200.0
EXP_P0 = P_SL
EXP_T = EXP_P0 / (EXP_RHO0 * R_AIR)
EXP_A = float(np.sqrt(GAMMA_AIR * EXP_P0 / EXP_RHO0))


@numba.njit(cache=True)
def exponential(z: float) -> tuple[float, float, float, float]:
    """Isothermal exponential atmosphere (paper Eq. 21), ``beta = 7200 m``.

    Returns
    -------
    (density kg/m**3, pressure Pa, temperature K, speed of sound m/s)
    """
    e = np.exp(-max(z, -5000.0) / EXP_SCALE_HEIGHT)
    return EXP_RHO0 * e, EXP_P0 * e, EXP_T, EXP_A


@numba.njit(cache=True)
def vacuum(z: float) -> tuple[float, float, float, float]:
    """No atmosphere: zero density and pressure, sea-level temperature and speed of sound."""
    return 0.0, 0.0, T_SL, A_SL


@numba.njit(cache=True)
def properties(z: float, model: int) -> tuple[float, float, float, float]:
    """Dispatch on the model code (0 us1976, 1 exponential, 2 vacuum), see ``MODEL_CODES``."""
    if model == 0:
        return us1976(z)
    if model == 1:
        return exponential(z)
    return vacuum(z)


@numba.njit(cache=True)
def _properties_array(z: np.ndarray, model: int) -> np.ndarray:
    out = np.empty((4, z.shape[0]))
    for k in range(z.shape[0]):
        rho, p, t, a = properties(z[k], model)
        out[0, k] = rho
        out[1, k] = p
        out[2, k] = t
        out[3, k] = a
    return out


def atmosphere(altitude: np.ndarray | float, model: str = "us1976") -> dict[str, np.ndarray]:
    """Vectorised atmosphere at geometric altitudes (m).

    Parameters
    ----------
    altitude
        Geometric altitude(s) above sea level, m.
    model
        ``'us1976'``, ``'exponential'`` or ``'vacuum'``.

    Returns
    -------
    dict with ``density`` (kg/m**3), ``pressure`` (Pa), ``temperature`` (K) and
    ``speed_of_sound`` (m/s), each shaped like ``altitude``.
    """
    if model not in MODEL_CODES:
        raise ValueError(f"unknown atmosphere model {model!r}; choose from {list(MODEL_CODES)}")
    z = np.asarray(altitude, dtype=float)
    out = _properties_array(np.ascontiguousarray(z.ravel()), MODEL_CODES[model])
    keys = ("density", "pressure", "temperature", "speed_of_sound")
    return {k: out[i].reshape(z.shape) for i, k in enumerate(keys)}
