"""McCoy's MC DRAG body-of-revolution drag estimate: an independent cross-check of the build-up.

R. L. McCoy, "MC DRAG - a computer program for estimating the drag coefficients of
projectiles", Technical Report ARBRL-TR-02293, US Army Ballistic Research Laboratory,
Aberdeen Proving Ground, 1981 (also R. L. McCoy, *Modern Exterior Ballistics*, Schiffer,
1999, ch. 3). A published semi-empirical method of another lineage than the build-up of
``slv_mdao.aerodynamics`` (Fleeman, Hoerner, Raymer): its head, boattail and base
correlations were fitted to range and wind-tunnel data of bodies of revolution, Mach
0.5-5, and McCoy applied it to a scale model of a Minuteman re-entry stage. It knows no
fins. ``docs/tools/aero_validation.py`` flies both published vehicles' bodies through it
to see whether a clean ogive-cylinder of their published size can reach their published
curves at all (docs/aerodynamics.md, "A second method").

Zero-lift drag on the body cross-section, all lengths in calibers (body diameters):

* skin friction, turbulent, on the wetted area of the nose and the cylinder,
  ``CD_f = (4/pi) Cf S_wet`` with ``Cf = 0.455 / (log10 Re)^2.58 (1 + 0.21 M^2)^-0.32`` and
  the sea-level Reynolds number on the body length;
* head (nose) wave drag: for M > 1 McCoy's Eq. (4),
  ``(C1 - C2 tau^2) / z^2 (tau z)^(C3 + C4 tau)`` with ``tau = (1 - d_meplat)/l_N``,
  ``z = sqrt(M^2 - 1)`` (held at the head's sonic value ``z(1 + 0.368 tau^1.85)`` below it)
  and the head-shape coefficients ``C1..C4`` of ``RT/R`` (0 tangent ogive, 1 cone); below
  M 1, zero up to the critical Mach number ``(1 + 0.552 tau^0.8)^-0.5`` and the transonic
  form ``0.368 tau^1.8 + 1.6 tau (M^2 - 1)/(2.4 M^2)`` above it; plus the flat meplat's
  stagnation drag;
* boattail drag: McCoy's transonic and supersonic (linear-theory) forms;
* base drag, ``CD_b = (2 / (gamma M^2)) (1 - p_b/p) d_b^2`` with the base-pressure ratio
  ``p_b/p = P2 P4``, ``P2 = 1/(1 + 0.1875 M^2 + 0.0531 M^4)`` subsonic and
  ``1/(1 + 0.2477 M^2 + 0.0345 M^4)`` supersonic, and
  ``P4 = (1 + 0.09 M^2 (1 - exp(l_N - l))) (1 + 0.25 M^2 (1 - d_b))`` (the boundary layer
  grown on the afterbody and the boattail raise the base pressure).

The program's rotating band is left out (a launcher has none).
"""

from __future__ import annotations

import numpy as np

#: ratio of specific heats of air
GAMMA = 1.4
#: sea-level Reynolds number per metre and per unit Mach, rho0 a0 / mu0 (1/m)
SEA_LEVEL_RE_PER_M_PER_MACH = 23296.3e3


def _head_drag(m: float, tau: float, rt_r: float) -> float:
    """Head wave drag of McCoy's Eq. (4) and his transonic form (on the body area)."""
    if m > 1.0:
        z = np.sqrt(m * m - 1.0)
        s4 = 1.0 + 0.368 * tau**1.85
        if m < s4:
            z = np.sqrt(s4 * s4 - 1.0)
        c1 = 0.7156 - 0.5313 * rt_r + 0.595 * rt_r * rt_r
        c2 = 0.0796 + 0.0779 * rt_r
        c3 = 1.587 + 0.049 * rt_r
        c4 = 0.1122 + 0.1658 * rt_r
        return (c1 - c2 * tau * tau) / (z * z) * (tau * z) ** (c3 + c4 * tau)
    if m <= (1.0 + 0.552 * tau**0.8) ** -0.5:
        return 0.0
    return 0.368 * tau**1.8 + 1.6 * tau * (m * m - 1.0) / (2.4 * m * m)


def _meplat_drag(m: float, meplat: float) -> float:
    """Stagnation drag of a flat meplat of diameter ``meplat`` calibers."""
    m2 = m * m
    if m > 1.0:
        p_ratio = (1.2 * m2) ** 3.5 * (6.0 / (7.0 * m2 - 1.0)) ** 2.5
    else:
        p_ratio = (1.0 + 0.2 * m2) ** 3.5
    c16 = (1.122 * (p_ratio - 1.0) * meplat * meplat) / m2
    if m <= 0.91:
        return 0.0
    if m >= 1.41:
        return 0.85 * c16
    return (0.254 + 2.88 * (m2 - 1.0) / (2.4 * m2)) * c16


def _boattail_drag(
    m: float, tau: float, rt_r: float, length: float, nose: float, boattail: float, base: float
) -> float:
    """McCoy's boattail pressure drag (transonic and supersonic)."""
    if boattail <= 0.0 or m <= 0.85:
        return 0.0
    m2 = m * m
    c15 = (m2 - 1.0) / (2.4 * m2)
    t2 = (1.0 - base) / (2.0 * boattail)
    if m <= 1.1:
        t3 = 2.0 * t2 * t2 + t2**3
        e1 = np.exp(-2.0 * boattail)
        b4 = 1.0 - e1 + 2.0 * t2 * (e1 * (boattail + 0.5) - 0.5)
        factor = 1.0 / (0.564 + 1250.0 * c15 * c15) if m <= 1.0 else 1.774 - 9.3 * c15
        return 2.0 * t3 * b4 * factor
    b2 = m2 - 1.0
    b = np.sqrt(b2)
    b3 = 0.85 / b
    a12 = 5.0 * tau / (6.0 * b) + (0.5 * tau) ** 2 - (0.7435 / m2) * (tau * m) ** 1.6
    a11 = (1.0 - 0.6 * rt_r / m) * a12
    e2 = np.exp((-1.1952 / m) * (length - nose - boattail))
    x3 = ((2.4 * m2 * m2 - 4.0 * b2) * t2 * t2) / (2.0 * b2 * b2)
    a1 = a11 * e2 - x3 + 2.0 * t2 / b
    r5 = 1.0 / b3
    e3 = np.exp(-b3 * boattail)
    a2 = 1.0 - e3 + 2.0 * t2 * (e3 * (boattail + r5) - r5)
    return 4.0 * a1 * t2 * a2 * r5


def base_pressure_ratio(m: float, length: float, nose: float, base: float) -> float:
    """McCoy's base-pressure ratio ``p_b / p`` (calibers; 0 at most)."""
    m2 = m * m
    if m < 1.0:
        p2 = 1.0 / (1.0 + 0.1875 * m2 + 0.0531 * m2 * m2)
    else:
        p2 = 1.0 / (1.0 + 0.2477 * m2 + 0.0345 * m2 * m2)
    p4 = (1.0 + 0.09 * m2 * (1.0 - np.exp(nose - length))) * (1.0 + 0.25 * m2 * (1.0 - base))
    return max(p2 * p4, 0.0)


def mc_drag(
    mach: np.ndarray,
    *,
    diameter: float,
    length: float,
    nose_length: float,
    rt_r: float = 0.0,
    meplat: float = 0.0,
    boattail_length: float = 0.0,
    base_diameter: float = 1.0,
) -> dict[str, np.ndarray]:
    """MC DRAG zero-lift drag by part on the body cross-section, turbulent boundary layer.

    Parameters
    ----------
    mach : numpy.ndarray
        Mach numbers, 0.5-5 (the method's range).
    diameter : float
        Body diameter (m).
    length, nose_length, boattail_length : float
        Overall, nose (head) and boattail lengths (calibers).
    rt_r : float
        Head shape: the ogive's tangency ratio, 0 a tangent ogive, 1 a cone.
    meplat, base_diameter : float
        Flat meplat and base diameters (calibers).

    Returns
    -------
    dict
        ``head``, ``friction``, ``boattail``, ``base`` and ``total``, each like ``mach``.
    """
    tau = (1.0 - meplat) / nose_length
    d5 = 1.0 + (0.333 + 0.02 / nose_length**2) * rt_r
    wetted = 0.5 * np.pi * nose_length * d5 * (1.0 + 1.0 / (8.0 * nose_length**2))
    wetted += np.pi * (length - nose_length)
    out = {k: [] for k in ("head", "friction", "boattail", "base")}
    for m in np.asarray(mach, dtype=float):
        re = SEA_LEVEL_RE_PER_M_PER_MACH * m * length * diameter
        cf = 0.455 / np.log10(re) ** 2.58 * (1.0 + 0.21 * m * m) ** -0.32
        out["friction"].append(4.0 / np.pi * wetted * cf)
        out["head"].append(_head_drag(m, tau, rt_r) + _meplat_drag(m, meplat))
        out["boattail"].append(
            _boattail_drag(m, tau, rt_r, length, nose_length, boattail_length, base_diameter)
        )
        pb = base_pressure_ratio(m, length, nose_length, base_diameter)
        out["base"].append(2.0 / (GAMMA * m * m) * (1.0 - pb) * base_diameter**2)
    parts = {k: np.array(v) for k, v in out.items()}
    parts["total"] = sum(parts.values())
    return parts
