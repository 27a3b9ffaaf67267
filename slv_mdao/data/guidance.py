"""Guidance choices and the injection-accuracy band: defaults, ranges and their sources.

``[guidance]`` chooses how the ascent is steered (``docs/trajectory.md``, "Closed-loop
guidance"):

* ``mode = "open_loop"`` (default): the paper's programme, a pitch-over, gravity turns,
  a fixed coast before stage 3 and a kick that holds the flight-path angle.
* ``mode = "closed_loop"``: stage-2 apogee targeting, stage-3 ignition at the predicted
  apogee and stage-3 linear-tangent steering with energy management
  (:mod:`slv_mdao.trajectory.guidance`).

``[mission.accuracy]`` is the 3-sigma injection-accuracy band of the mission, judged on the
two apses of the injection orbit: the *insertion apse* (the apse nearer the injection
radius) within ``insertion_apse`` of the target altitude, the *other apse* within
``other_apse``, and the inclination (3-D flights) within ``inclination``. Defaults of the
order the small solid launchers publish as their 3-sigma injection accuracy to low Earth
orbit (``docs/uncertainty.md``, "Injection accuracy"): Pegasus XL without a fourth stage,
Pegasus User's Guide, Orbital Sciences, Release 7.0 (2010), section 3 "Performance",
"Injection accuracy": about +-10 nmi (18.5 km) at the insertion apse, several tens of nmi
at the non-insertion apse, about 0.1 deg in inclination; Minotaur I User's Guide, Orbital
Sciences, Release 3.0 (2015), section 3 "Performance", "Injection accuracy", of the same
order. The defaults round these: 20 km, 50 km, 0.2 deg. The guides' figures are quoted
approximately (their tables vary with orbit and configuration): a mission sets its own.

``safe_perigee`` is not part of the band: it is the perigee altitude at and above which an
injection orbit counts as a *safe orbit* (``dispersions`` reports P(safe orbit) beside
P(within the band)): the payload is in orbit, if not in the one it asked for. Its default,
200 km, is this project's choice: below about 200 km a small satellite's orbit decays within
days (orbit lifetime against altitude, as tabulated e.g. in J. R. Wertz and W. J. Larson,
*Space Mission Analysis and Design*, 3rd ed., 1999).
"""

from __future__ import annotations

from slv_mdao.data.ranges import Range

#: Guidance modes of ``[guidance] mode``.
GUIDANCE_MODES = ("open_loop", "closed_loop")
#: The ``--set`` names of ``[guidance]``: the prefix (``--set guidance.energy_reserve=80``)
#: and the one that flies a case open or closed loop (``--set guidance.mode=closed_loop``).
GUIDANCE_PREFIX = "guidance."
GUIDANCE_MODE_OVERRIDE = GUIDANCE_PREFIX + "mode"

#: Numeric ``[guidance]`` fields: default and valid range.
GUIDANCE_FIELDS: dict[str, tuple[float, Range]] = {
    "stage2_alpha_limit": (
        20.0,
        Range(
            0.0,
            20.0,
            "deg",
            "largest |angle of attack| of the stage-2 steering (also held, at each "
            "instant, within kick_normal_load; at burnout the normal load factor of this "
            "class of vehicle is about 12 sin(alpha))",
            lo_open=True,
        ),
    ),
    "ignition_lead": (
        0.0,
        Range(
            0.0,
            1.0,
            None,
            "stage-3 ignition before the predicted apogee, a fraction of the stage-3 burn "
            "time (0 at the apogee, 0.5 the burn centred on it)",
        ),
    ),
    # 1 % under the paper's C4 limit (n_y <= 2): the laws hold the thrust's normal load
    # T sin(alpha) / (m g0) of the flown motor at every instant, and all that C4 adds to it
    # late in the stage-2 burn is the lift of the thin upper atmosphere (a few millionths of
    # the limit at stage-2 burnout, 148 km). The margin the limit had first (1.8) bought
    # nothing in vacuum and cost the kick a sixth of the excess impulse it can spend (the
    # steering loss at the limit grows about as its square: (1.8 / 1.98)^2 = 0.83;
    # docs/trajectory.md, "Closed-loop guidance").
    "kick_normal_load": (
        1.98,
        Range(
            0.0,
            20.0,
            None,
            "largest normal load factor T sin(alpha) / (m g0) the stage-3 steering may "
            "command (the paper's C4 limit is 2)",
            lo_open=True,
        ),
    ),
    # the project's choice (docs/trajectory.md, "Energy reserves"): a round value of about
    # two and a half standard deviations of what the kick must make up or spend under the
    # default dispersions (the flights' own reserves at ignition spread by about 44 m/s,
    # 1 sd, at the paper's guided optimum, docs/uncertainty.md "Energy reserves"); with
    # the band's slack at the other apse (50 km, about 13 m/s) each tail is then near 2.6
    # sd, P(within the band) about 0.99. Reliability-based design (optimize
    # --reliability) sets what a required probability needs
    "energy_reserve": (
        100.0,
        Range(
            0.0,
            2000.0,
            "m/s",
            "speed the guided kick must be able both to make up (a motor short of impulse) "
            "and to spend (a motor with impulse to spare), predicted at stage-3 ignition "
            "(the constraints G1, G2; 0: none)",
        ),
    ),
    "update_steps": (
        5,
        Range(1, 1000, None, "RK4 steps between two guidance solutions (an integer)"),
    ),
    "prediction_steps": (
        10,
        Range(
            1,
            1000,
            None,
            "RK4 steps of a guidance prediction of the rest of a burn, at most (the "
            "flight's own steps when fewer remain; an integer)",
        ),
    ),
}
#: ``[guidance]`` fields that are integers.
GUIDANCE_INTEGER_FIELDS: tuple[str, ...] = ("update_steps", "prediction_steps")

#: ``[guidance]`` as a case without the table has it.
GUIDANCE_DEFAULTS: dict[str, object] = {
    "mode": "open_loop",
    **{k: v[0] for k, v in GUIDANCE_FIELDS.items()},
}

#: ``[mission.accuracy]`` fields (3-sigma half-widths of the band): default and range.
ACCURACY_FIELDS: dict[str, tuple[float, Range]] = {
    "insertion_apse": (
        20.0e3,
        Range(0.0, 500.0e3, "m", "3-sigma half-width at the insertion apse", lo_open=True),
    ),
    "other_apse": (
        50.0e3,
        Range(0.0, 2000.0e3, "m", "3-sigma half-width at the other apse", lo_open=True),
    ),
    "inclination": (
        0.2,
        Range(0.0, 10.0, "deg", "3-sigma half-width of the inclination", lo_open=True),
    ),
    "safe_perigee": (
        200.0e3,
        Range(
            0.0,
            2000.0e3,
            "m",
            "perigee altitude from which an injection orbit counts as safe (P(safe orbit))",
        ),
    ),
}

#: ``[mission.accuracy]`` as a case without the table has it.
ACCURACY_DEFAULTS: dict[str, float] = {k: v[0] for k, v in ACCURACY_FIELDS.items()}
