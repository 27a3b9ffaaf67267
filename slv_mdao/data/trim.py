"""The trim stage: a small liquid stage that corrects the injection orbit (``[trim]``).

A case with a ``[trim]`` table carries, above the third stage, a monopropellant (hydrazine)
trim stage sized for a velocity budget ``delta_v``; after stage-3 burnout it separates
with the payload stack and makes up to two tangential burns at the apses that bring the
orbit into the mission's accuracy band (:mod:`slv_mdao.trajectory.trim`, equations and
sources there and in ``docs/uncertainty.md``, "A trim stage"). Its mass rides on the
third stage: ``dry_mass`` plus the propellant the rocket equation gives for ``delta_v``
with the payload stack, which the lift-off mass pays for (:mod:`slv_mdao.mass.trim_stage_comp`).

The nominal flight must still meet the case's own orbit constraints without the trim stage:
its budget is a reserve for the dispersions (what ``slv-mdao dispersions`` flies), as the
small launchers' liquid upper stages carry theirs (Pegasus XL's optional HAPS: Pegasus
User's Guide, Orbital Sciences, Release 7.0 (2010); Vega's AVUM: Vega User's Manual,
Arianespace, 4th issue, 2014).

Defaults, and what they rest on:

* ``specific_impulse`` 220 s: monopropellant hydrazine in vacuum, about 220-235 s for
  small thrusters (G. P. Sutton and O. Biblarz, *Rocket Propulsion Elements*, 9th ed.,
  Wiley, 2017, chapter 7, monopropellants); the low end, for the short pulses of a trim;
* ``dry_mass`` 15 kg: this project's assumption for the smallest useful system (a
  blowdown tank of a few kilograms, four 20 N class thrusters, valves, lines and a share of
  structure and avionics): a mission with a real trim module sets its own;
* ``delta_v`` 60 m/s: this project's choice, about what moving one apse of a 600 km orbit
  by 200 km costs (54 m/s: 0.27 m/s per km there), about the 3-sigma other-apse spread of
  the guided paper vehicle; ``slv-mdao dispersions`` reports the budget each flight used;
* ``aim`` 0.5: the burns aim at the band shrunk to this fraction of its half-widths (an
  apse already inside that is left alone), a margin for the trim's own execution errors;
* ``perigee_floor`` 100 km: the trim burns at once at the insertion apse, where the
  vehicle is; it waits half an orbit for the other apse only if that apse is at least this
  high (a lower perigee would re-enter first, about the Karman line's 100 km).
"""

from __future__ import annotations

from slv_mdao.data.ranges import Range

#: ``[trim]`` fields: default and valid range (SI units).
TRIM_FIELDS: dict[str, tuple[float, Range]] = {
    "delta_v": (
        60.0,
        Range(0.0, 1000.0, "m/s", "velocity budget of the trim stage (0: carried, never used)"),
    ),
    "dry_mass": (
        15.0,
        Range(0.0, 5000.0, "kg", "the trim stage's mass without its propellant"),
    ),
    "specific_impulse": (
        220.0,
        Range(
            50.0,
            350.0,
            "s",
            "vacuum specific impulse of the trim thrusters (hydrazine about 220-235 s, "
            "a storable bipropellant about 300-320 s)",
        ),
    ),
    "aim": (
        0.5,
        Range(
            0.0,
            1.0,
            None,
            "fraction of the band's half-widths the burns aim at (0: the target itself)",
        ),
    ),
    "perigee_floor": (
        100.0e3,
        Range(
            0.0,
            1000.0e3,
            "m",
            "lowest apse altitude the trim may wait half an orbit for before a burn",
        ),
    ),
}

#: ``[trim]`` as a case with the table but without any field has it.
TRIM_DEFAULTS: dict[str, float] = {k: v[0] for k, v in TRIM_FIELDS.items()}

#: The model inputs of the trim stage's mass and the ``[trim]`` field that sets each.
TRIM_MASS_INPUTS: dict[str, str] = {
    "trim_delta_v": "delta_v",
    "trim_dry_mass": "dry_mass",
    "trim_specific_impulse": "specific_impulse",
}

#: The inputs of the shifted flights' trim (a reliability-based design with a trim stage)
#: and the ``[trim]`` or ``[mission.accuracy]`` field that sets each.
TRIM_FLIGHT_INPUTS: dict[str, str] = {
    "trim_aim": "[trim] aim",
    "trim_perigee_floor": "[trim] perigee_floor",
    "accuracy_insertion_apse": "[mission.accuracy] insertion_apse",
    "accuracy_other_apse": "[mission.accuracy] other_apse",
}
