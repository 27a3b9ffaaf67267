"""The orbit at injection: two-body elements from the final state of the ascent.

The kernel's flight ends at stage-3 burnout with radius ``r = R_e + h``, inertial speed
``V`` (the Earth does not rotate) and flight-path angle ``gamma`` (above the local
horizontal). From there the vehicle coasts on a Kepler orbit about a point mass
``mu`` (the same ``mu`` and ``R_e`` as the kernel, :mod:`slv_mdao.data.earth`). With the
dimensionless ``nu = r V^2 / mu`` (twice the ratio of kinetic to potential energy)::

    a   = r / (2 - nu)                                semi-major axis (vis-viva)
    p   = r nu cos^2(gamma)        = h^2 / mu         semi-latus rectum
    e^2 = (nu cos^2(gamma) - 1)^2 + nu^2 sin^2(gamma) cos^2(gamma)
    r_p = p / (1 + e)                                 perigee radius
    r_a = 2 a - r_p   (nu < 2)    = infinity (nu >= 2) apogee radius

Perigee and apogee altitudes are ``r_p - R_e`` and ``r_a - R_e``. ``e^2`` is written as a sum
of squares so that it is never negative (no clamp), and ``r_a`` as ``2 a - r_p`` so that the
degenerate orbit of a flight that is lost (frozen at rest, ``V = 0``: ``p = 0``, ``e = 1``)
still has a finite apogee (``r_a = r``). All operations are complex-step safe.

Source: Curtis, *Orbital Mechanics for Engineering Students*, 3rd ed., Sections 2.5-2.9
(vis-viva, orbit equation, flight-path angle); Vallado, *Fundamentals of Astrodynamics and
Applications*, 4th ed., Algorithm 9 (RV2COE). Verified in ``tests/trajectory/test_orbit.py``
against closed-form states built from given elements.
"""

from __future__ import annotations

import numpy as np

from slv_mdao.data.earth import MU_EARTH, R_EARTH


def injection_orbit(
    altitude, velocity, flight_path_angle_deg, mu: float = MU_EARTH, radius: float = R_EARTH
) -> dict[str, np.ndarray]:
    """Two-body elements of the orbit through a state (altitude, speed, flight-path angle).

    Parameters
    ----------
    altitude : array_like
        Altitude above the sphere of radius ``radius`` (m).
    velocity : array_like
        Inertial speed (m/s).
    flight_path_angle_deg : array_like
        Flight-path angle above the local horizontal (deg).
    mu : float
        Gravitational parameter (m^3/s^2).
    radius : float
        Radius of the sphere (m).

    Returns
    -------
    dict
        ``semi_major_axis`` (m; negative for a hyperbola, ``inf`` for a parabola),
        ``eccentricity`` (-), ``semi_latus_rectum`` (m), ``perigee_altitude`` (m) and
        ``apogee_altitude`` (m; ``inf`` for an unbound orbit).
    """
    r = radius + np.asarray(altitude)
    v = np.asarray(velocity)
    gam = np.asarray(flight_path_angle_deg) * (np.pi / 180.0)  # complex-step safe
    nu = r * v * v / mu
    cg, sg = np.cos(gam), np.sin(gam)
    p = r * nu * cg * cg
    e = np.sqrt((nu * cg * cg - 1.0) ** 2 + (nu * sg * cg) ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(np.real(nu) == 2.0, np.inf, r / (2.0 - nu))
    rp = p / (1.0 + e)
    bound = np.real(nu) < 2.0  # negative energy (e < 1, or the degenerate e = 1, p = 0)
    ra = np.where(bound, 2.0 * np.where(bound, a, 0.0) - rp, np.inf)
    return {
        "semi_major_axis": a,
        "eccentricity": e,
        "semi_latus_rectum": p,
        "perigee_altitude": rp - radius,
        "apogee_altitude": ra - radius,
    }


def injection_orbit_derivatives(
    altitude, velocity, flight_path_angle_deg, mu: float = MU_EARTH, radius: float = R_EARTH
) -> dict[tuple[str, str], np.ndarray]:
    """Analytic partial derivatives of :func:`injection_orbit`, the non-zero pairs only.

    With ``X = nu cos^2(gamma) - 1`` and ``Y = nu sin(gamma) cos(gamma)`` (``e^2 = X^2 + Y^2``)::

        dnu = (V^2 dh + 2 r V dV) / mu          de = (X dX + Y dY) / e
        dX  = cos^2(gamma) dnu - nu sin(2 gamma) dgamma
        dY  = sin(gamma) cos(gamma) dnu + nu cos(2 gamma) dgamma
        dp  = cos^2(gamma) (nu dh + r dnu) - r nu sin(2 gamma) dgamma
        da  = dh / (2 - nu) + r dnu / (2 - nu)^2 ;  dr_p = dp / (1 + e) - p de / (1 + e)^2

    and ``dr_a = 2 da - dr_p`` for a bound orbit (0 for an unbound one, whose apogee is the
    constant ``inf``). ``de`` is singular at ``e = 0`` exactly (a perfectly circular
    injection), as is ``e`` itself. Keys are ``(output, input)`` with the input names of
    :class:`~slv_mdao.trajectory.orbit_comp.OrbitComp`; angles per degree.
    """
    r = radius + np.asarray(altitude)
    v = np.asarray(velocity)
    deg = np.pi / 180.0
    gam = np.asarray(flight_path_angle_deg) * deg
    nu = r * v * v / mu
    cg, sg = np.cos(gam), np.sin(gam)
    el = injection_orbit(altitude, velocity, flight_path_angle_deg, mu, radius)
    p, e = el["semi_latus_rectum"], el["eccentricity"]
    h, vel, fpa = "final_altitude", "final_velocity", "final_flight_path_angle"
    dnu = {h: v * v / mu, vel: 2.0 * r * v / mu}
    x = nu * cg * cg - 1.0
    y = nu * sg * cg
    dx = {h: cg * cg * dnu[h], vel: cg * cg * dnu[vel], fpa: -nu * np.sin(2.0 * gam) * deg}
    dy = {h: sg * cg * dnu[h], vel: sg * cg * dnu[vel], fpa: nu * np.cos(2.0 * gam) * deg}
    de = {k: (x * dx[k] + y * dy[k]) / e for k in (h, vel, fpa)}
    dp = {
        h: cg * cg * (nu + r * dnu[h]),
        vel: r * cg * cg * dnu[vel],
        fpa: -r * nu * np.sin(2.0 * gam) * deg,
    }
    with np.errstate(divide="ignore", invalid="ignore"):
        da = {
            h: 1.0 / (2.0 - nu) + r * dnu[h] / (2.0 - nu) ** 2,
            vel: r * dnu[vel] / (2.0 - nu) ** 2,
        }
    drp = {k: dp[k] / (1.0 + e) - p * de[k] / (1.0 + e) ** 2 for k in (h, vel, fpa)}
    bound = nu < 2.0
    dra = {
        k: np.where(bound, 2.0 * np.where(bound, da.get(k, 0.0), 0.0) - drp[k], 0.0)
        for k in (h, vel, fpa)
    }
    out = {("semi_major_axis", k): val for k, val in da.items()}
    for name, grad in (
        ("eccentricity", de),
        ("semi_latus_rectum", dp),
        ("perigee_altitude", drp),
        ("apogee_altitude", dra),
    ):
        out.update({(name, k): val for k, val in grad.items()})
    return out


def _atan2(y, x):
    """``arctan2`` that also takes complex-step perturbed arguments.

    The real part is ``arctan2`` of the real parts; the imaginary part carries the
    derivative ``(x dy - y dx) / (x^2 + y^2)``.
    """
    if not (np.iscomplexobj(y) or np.iscomplexobj(x)):
        return np.arctan2(y, x)
    y = np.asarray(y, dtype=complex)
    x = np.asarray(x, dtype=complex)
    yr, xr = y.real, x.real
    return np.arctan2(yr, xr) + 1j * (xr * y.imag - yr * x.imag) / (xr * xr + yr * yr)


def orbit_plane(latitude_deg, inertial_azimuth_deg, inertial_longitude_deg) -> dict:
    """Inclination and right ascension of the ascending node through a point of the orbit.

    Napier's rules on the right spherical triangle (node, vehicle, foot of its meridian on
    the equator): ``cos(i) = cos(phi) sin(beta)`` and ``tan(dl) = sin(phi) tan(beta)``,
    with ``phi`` the latitude, ``beta`` the azimuth of the inertial velocity (from north
    toward east) and ``dl`` the longitude from the ascending node to the vehicle, so that
    ``RAAN = lambda_I - dl`` (Curtis, *Orbital Mechanics for Engineering Students*, 3rd ed.,
    ground tracks and orbital elements; Vallado, *Fundamentals of Astrodynamics and
    Applications*, 4th ed., RV2COE gives the same from the state vectors, checked in
    ``tests/trajectory/test_orbit3d.py``). ``dl = atan2(sin(phi) sin(beta), cos(beta))``
    picks the quadrant. The RAAN is measured from the inertial x axis of the 3-D kernel
    (the Greenwich meridian at lift-off; add the sidereal angle of the launch epoch for the
    RAAN from the vernal equinox) and lies in [0, 360) deg. Complex-step safe.

    Parameters
    ----------
    latitude_deg, inertial_azimuth_deg, inertial_longitude_deg : array_like
        Geocentric latitude, inertial-velocity azimuth and inertial longitude (deg).

    Returns
    -------
    dict
        ``inclination`` and ``raan`` (deg).
    """
    deg = np.pi / 180.0
    phi = np.asarray(latitude_deg) * deg
    beta = np.asarray(inertial_azimuth_deg) * deg
    ci = np.cos(phi) * np.sin(beta)
    si = np.sqrt(1.0 - ci * ci) if np.iscomplexobj(ci) else np.sqrt(np.maximum(1.0 - ci * ci, 0.0))
    inc = _atan2(si, ci) / deg
    dl = _atan2(np.sin(phi) * np.sin(beta), np.cos(beta)) / deg
    raan = np.asarray(inertial_longitude_deg) - dl
    raan = raan - 360.0 * np.floor(np.real(raan) / 360.0)
    return {"inclination": inc, "raan": raan}
