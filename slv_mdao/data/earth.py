"""The Earth of the model: one place for its constants.

=====================  ======================  =========================================
quantity               value                   source
=====================  ======================  =========================================
``MU_EARTH``           3.986004418e14 m^3/s^2  WGS 84 / IERS Conventions (2010)
``R_EARTH``            6,371.0 km              mean radius (IUGG mean radius 6,371.0088 km)
``G0``                 9.80665 m/s^2           standard gravity (CGPM 1901)
``OMEGA_EARTH``        7.2921150e-5 rad/s      IERS Conventions (2010), nominal mean
                                               angular velocity (sidereal day 86,164.1 s)
``J2_EARTH``           1.0826267e-3            EGM2008 (unnormalized C20 = -J2)
``R_EQUATOR``          6,378.137 km            WGS 84 equatorial radius (the radius J2 is
                                               referred to)
=====================  ======================  =========================================

Sources: *Department of Defense World Geodetic System 1984*, NIMA TR8350.2, 3rd ed., 2000
(WGS 84: ``GM`` and the equatorial radius 6,378.137 km); G. Petit and B. Luzum
(eds.), *IERS Conventions (2010)*, IERS Technical Note 36 (the same ``GM``); H. Moritz,
"Geodetic Reference System 1980", *Bulletin Geodesique* 54, 1980 (the IUGG mean radius
``R_1 = (2a + b) / 3``); 3rd CGPM, 1901 (standard gravity); N. K. Pavlis, S. A. Holmes,
S. C. Kenyon, J. K. Factor, "The development and evaluation of the Earth Gravitational
Model 2008 (EGM2008)", *J. Geophys. Res.* 117, B04406, 2012 (``J2``). Why a mean radius:
``docs/paper-notes.md`` section 4.4.

The trajectory kernel flies over a sphere of radius ``R_EARTH`` with ``g = MU_EARTH / r^2``;
the injection orbit (:mod:`slv_mdao.trajectory.orbit`) and the mission targets
(:mod:`slv_mdao.data.constraints`) use the same two numbers, so that a circular orbit of
the kernel is circular for the orbit outputs and the targets. The 3-D kernel
(:mod:`slv_mdao.trajectory.kernel3d`) flies over the same sphere, rotating at
``OMEGA_EARTH``; its optional ``J2`` term is referred to ``R_EQUATOR``.

Launch azimuth for a target inclination (:func:`launch_azimuth`): spherical trigonometry
of the orbit's great circle through the site, ``cos(i) = cos(phi) sin(beta_I)`` (Curtis,
*Orbital Mechanics for Engineering Students*, 3rd ed., the inclination of an orbit from the
latitude and azimuth of a point of its ground track; Vallado, *Fundamentals of
Astrodynamics and Applications*, 4th ed., launch azimuth and launch windows), then the
heading relative to the rotating ground, obtained by subtracting the site's eastward
speed ``omega R cos(phi)`` from the east component of the orbital velocity ``v_orb``:
``tan(beta_R) = (v_orb sin(beta_I) - omega R cos(phi)) / (v_orb cos(beta_I))`` (the same
books' velocity-triangle correction for the launch-site velocity).
"""

from __future__ import annotations

import math

MU_EARTH = 3.986004418e14
R_EARTH = 6371.0e3
G0 = 9.80665
OMEGA_EARTH = 7.2921150e-5
J2_EARTH = 1.0826267e-3
R_EQUATOR = 6378.137e3

#: Launch directions of :func:`launch_azimuth`: the ascending (northward) or the
#: descending (southward) pass of the orbit over the site.
LAUNCH_DIRECTIONS = ("north", "south")


def circular_speed(altitude: float) -> float:
    """Speed of a circular orbit at ``altitude`` (m) above the model's sphere (m/s)."""
    return math.sqrt(MU_EARTH / (R_EARTH + altitude))


def surface_speed(latitude_deg: float, altitude: float = 0.0) -> float:
    """Eastward speed of a point of the rotating sphere (m/s): ``omega (R + h) cos(phi)``."""
    return OMEGA_EARTH * (R_EARTH + altitude) * math.cos(math.radians(latitude_deg))


def reachable(latitude_deg: float, inclination_deg: float) -> bool:
    """Whether a direct ascent from ``latitude`` reaches ``inclination``.

    The orbit plane passes through the site, so the site's latitude cannot exceed the
    inclination (nor its supplement): ``|phi| <= i <= 180 deg - |phi|``, i.e.
    ``|cos(i)| <= cos(phi)``.
    """
    return abs(math.cos(math.radians(inclination_deg))) <= math.cos(math.radians(latitude_deg)) * (
        1.0 + 1e-12
    )


def inertial_launch_azimuth(
    latitude_deg: float, inclination_deg: float, direction: str = "north"
) -> float:
    """Inertial azimuth (deg from north toward east) of the orbit's ground track at the site.

    ``sin(beta_I) = cos(i) / cos(phi)``; ``direction`` 'north' takes the ascending pass
    (``|beta_I| <= 90 deg``), 'south' the descending one (``180 deg - beta_I``).
    Requires :func:`reachable`.
    """
    s = math.cos(math.radians(inclination_deg)) / math.cos(math.radians(latitude_deg))
    beta = math.degrees(math.asin(min(max(s, -1.0), 1.0)))
    return beta if direction == "north" else 180.0 - beta


def launch_azimuth(
    latitude_deg: float,
    inclination_deg: float,
    orbit_speed: float,
    direction: str = "north",
    altitude: float = 0.0,
) -> float:
    """Launch azimuth relative to the rotating ground (deg from north toward east, [0, 360)).

    ``tan(beta_R) = (v_orb sin(beta_I) - v_s) / (v_orb cos(beta_I))`` with ``v_s`` the
    site's eastward speed (:func:`surface_speed`) and ``beta_I``
    :func:`inertial_launch_azimuth`: the ground-relative velocity that, once the Earth's
    rotation is added, points along the orbit.

    Parameters
    ----------
    latitude_deg, inclination_deg : float
        Site latitude and target inclination (deg).
    orbit_speed : float
        Inertial speed at injection (m/s), e.g. the circular speed of the target orbit.
    direction : {'north', 'south'}
        Pass of the orbit the launch flies along.
    altitude : float
        Pad altitude (m).
    """
    beta = math.radians(inertial_launch_azimuth(latitude_deg, inclination_deg, direction))
    east = orbit_speed * math.sin(beta) - surface_speed(latitude_deg, altitude)
    north = orbit_speed * math.cos(beta)
    return math.degrees(math.atan2(east, north)) % 360.0
