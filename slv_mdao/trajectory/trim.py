"""The trim stage's correction of the injection orbit: two tangential burns at the apses.

After stage-3 burnout the injection orbit has an insertion apse (radius ``r_i``, the apse
nearer the injection point) and another apse (``r_o``). A trim stage with a velocity budget
``B`` (``[trim] delta_v``, :mod:`slv_mdao.data.trim`) brings them into the accuracy band
with at most two impulsive, tangential burns at the apses, the two halves of a Hohmann
transfer (Curtis, *Orbital Mechanics for Engineering Students*, 3rd ed., 2014,
Section 6.2; Vallado, *Fundamentals of Astrodynamics and Applications*, 4th ed., 2013,
Section 6.3).

A tangential burn at an apse of radius ``r`` keeps it an apse and moves only the other one.
The speed at an apse ``r`` of the orbit whose other apse is ``r'`` (vis-viva with
``a = (r + r') / 2``), and its inverse::

    v(r; r') = sqrt(2 mu r' / (r (r + r')))
    r'(r, v) = v^2 r^2 / (2 mu - v^2 r)        (an escape if v^2 >= 2 mu / r)

The aim points are the apses clipped into the band shrunk by ``aim``:
``r_i* = clip(r_i, r_T -+ aim w_i)`` and ``r_o* = clip(r_o, r_T -+ aim w_o)`` with
``r_T = R_e + h_T`` and the band's half-widths ``w_i`` and ``w_o`` (``[mission.accuracy]``);
an apse already inside is left alone. Two orders reach them:

- A: at ``r_i`` move the other apse to ``r_o*`` (``|v(r_i; r_o*) - v(r_i; r_o)|``), then at
  ``r_o*`` move the insertion apse to ``r_i*`` (``|v(r_o*; r_i*) - v(r_o*; r_i)|``);
- B: at ``r_o`` move the insertion apse to ``r_i*``, then at ``r_i*`` the other to ``r_o*``.

The vehicle is at the insertion apse after burnout, so order A's first burn is made at
once; order B's waits half an orbit for the other apse, which it may only do if that apse
is at least ``perigee_floor`` high (a lower one would re-enter first). The cheaper of the
orders allowed is flown: order A, which raises a low perigee from the apogee where the
vehicle is, makes up a third stage's shortfall. When the budget is short, the first burn
spends what it needs or all there is (its speed change toward the aim limited to ``B``)
and the second the rest: the orbit moves as far toward the band as the propellant allows.
No correction is made when the budget is zero, an apse is not finite (an escape, a failed
flight) or the insertion apse itself is below ``perigee_floor``. The burns are impulsive
(a trim stage's burn of a few tens of seconds spans a degree or two of orbit) and
coplanar; the trim stage does not correct the inclination.

Units SI (m, m/s); the same ``mu`` and ``R_e`` as the orbit (:mod:`slv_mdao.data.earth`).
Verified in ``tests/trajectory/test_trim.py`` against the textbook Hohmann transfer and
vis-viva.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike

from slv_mdao.data.earth import MU_EARTH, R_EARTH


def apse_speed(r_at: ArrayLike, r_other: ArrayLike, mu: float = MU_EARTH) -> np.ndarray:
    """Speed (m/s) at the apse of radius ``r_at`` of the orbit whose other apse is ``r_other``."""
    r_at = np.asarray(r_at, dtype=float)
    r_other = np.asarray(r_other, dtype=float)
    return np.sqrt(2.0 * mu * r_other / (r_at * (r_at + r_other)))


def other_apse_radius(r_at: ArrayLike, speed: ArrayLike, mu: float = MU_EARTH) -> np.ndarray:
    """Radius (m) of the other apse of the orbit of tangential ``speed`` at the apse ``r_at``.

    ``inf`` where the speed is at least the escape speed ``sqrt(2 mu / r_at)``.
    """
    r_at = np.asarray(r_at, dtype=float)
    v2 = np.asarray(speed, dtype=float) ** 2
    den = 2.0 * mu - v2 * r_at
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0.0, v2 * r_at * r_at / np.where(den > 0.0, den, 1.0), np.inf)


def _burn(r_at, r_other, r_goal, budget, mu):
    """One tangential burn at ``r_at`` moving the other apse toward ``r_goal`` within ``budget``."""
    v0 = apse_speed(r_at, r_other, mu)
    v1 = apse_speed(r_at, r_goal, mu)
    need = np.abs(v1 - v0)
    full = need <= budget
    partial = other_apse_radius(r_at, v0 + np.sign(v1 - v0) * budget, mu)
    return np.where(full, r_goal, partial), np.minimum(need, budget)


def trim_correction(
    insertion_altitude: ArrayLike,
    other_altitude: ArrayLike,
    target_altitude: float,
    accuracy: Mapping[str, float],
    delta_v: ArrayLike,
    aim: float,
    perigee_floor: float,
    mu: float = MU_EARTH,
    radius: float = R_EARTH,
) -> dict[str, np.ndarray]:
    """The injection orbit after the trim stage's burns, and the budget they used.

    Parameters
    ----------
    insertion_altitude, other_altitude : array_like
        Altitudes (m) of the insertion apse and of the other apse before the trim.
    target_altitude : float
        Target orbit altitude ``h_T`` (m).
    accuracy : Mapping
        ``[mission.accuracy]``: the half-widths ``insertion_apse`` and ``other_apse`` (m).
    delta_v : array_like
        The trim stage's velocity budget ``B`` (m/s), one for all or one per orbit.
    aim : float
        Fraction of the half-widths the burns aim at.
    perigee_floor : float
        Lowest altitude (m) of the apse of a burn: the insertion apse of an orbit that is
        trimmed, the other apse of one whose first burn is made there (order B).
    mu, radius : float
        Gravitational parameter (m^3/s^2) and the radius altitudes are measured from (m).

    Returns
    -------
    dict
        ``insertion_altitude`` and ``other_altitude`` (m) after the trim (unchanged where
        no correction is made), ``delta_v_used`` (m/s, at most ``delta_v``).
    """
    ri = radius + np.asarray(insertion_altitude, dtype=float)
    ro = radius + np.asarray(other_altitude, dtype=float)
    ri, ro, budget = np.broadcast_arrays(ri, ro, np.asarray(delta_v, dtype=float))
    rt = radius + float(target_altitude)
    wi = aim * float(accuracy["insertion_apse"])
    wo = aim * float(accuracy["other_apse"])
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(ri) & np.isfinite(ro) & (ri - radius >= perigee_floor) & (budget > 0.0)
        # order B waits half an orbit for the other apse: it must not re-enter first
        b_allowed = ro - radius >= perigee_floor
    # where no correction is made, work on a harmless circular orbit and keep the input
    si, so = np.where(ok, ri, rt), np.where(ok, ro, rt)
    gi, go = np.clip(si, rt - wi, rt + wi), np.clip(so, rt - wo, rt + wo)
    with np.errstate(invalid="ignore", divide="ignore"):
        cost_a = np.abs(apse_speed(si, go, mu) - apse_speed(si, so, mu)) + np.abs(
            apse_speed(go, gi, mu) - apse_speed(go, si, mu)
        )
        cost_b = np.abs(apse_speed(so, gi, mu) - apse_speed(so, si, mu)) + np.abs(
            apse_speed(gi, go, mu) - apse_speed(gi, so, mu)
        )
        # order A: the other apse first (burn at the insertion apse), then the insertion apse
        o_a, d1_a = _burn(si, so, go, budget, mu)
        i_a, d2_a = _burn(o_a, si, gi, budget - d1_a, mu)
        # order B: the insertion apse first (burn at the other apse), then the other apse
        i_b, d1_b = _burn(so, si, gi, budget, mu)
        o_b, d2_b = _burn(i_b, so, go, budget - d1_b, mu)
    first_a = (cost_a <= cost_b) | ~b_allowed
    new_i = np.where(first_a, i_a, i_b)
    new_o = np.where(first_a, o_a, o_b)
    used = np.where(first_a, d1_a + d2_a, d1_b + d2_b)
    return {
        "insertion_altitude": np.where(ok, new_i, ri) - radius,
        "other_altitude": np.where(ok, new_o, ro) - radius,
        "delta_v_used": np.where(ok, used, 0.0),
    }
