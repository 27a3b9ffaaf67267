"""Reliability-based design: the failure modes of the accuracy band and their shifted points.

``slv-mdao optimize CASE --reliability P`` (:mod:`slv_mdao.optimization.reliability`,
``docs/uncertainty.md`` "Reliability-based design") looks for the lightest vehicle whose
guided flight lands in the ``[mission.accuracy]`` band with probability ``P``. It follows
the sequential optimization and reliability assessment (SORA) of X. Du and W. Chen,
"Sequential optimization and reliability assessment method for efficient probabilistic
design", *Journal of Mechanical Design* 126 (2), 2004, pp. 225-233: a deterministic
optimization in which each probabilistic constraint is evaluated at its own *shifted
point* of the random inputs (the inverse most probable point at the constraint's target
reliability index ``beta``), then a reliability assessment of the optimum, which moves
the points, until the assessment meets the target.

The band fails in four ways, its four *modes*: the insertion apse above or below the
target altitude by more than ``insertion_apse``, the other apse above or below by more
than ``other_apse``. Each mode that a case's ``[reliability.points]`` table lists adds one
constraint (B1-B4 of :mod:`slv_mdao.data.constraints`): the flight at that mode's point
(the dispersion inputs at ``nominal + sigma u``, ``u`` in standard deviations of each
``[dispersions]`` key) must keep that apse within the band. The points are what the
assessment writes; a user may write them too (``docs/case-files.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

from slv_mdao.data.ranges import Range


@dataclass(frozen=True)
class FailureMode:
    """One way of leaving the accuracy band.

    Attributes
    ----------
    name : str
        Key of the mode's point in ``[reliability.points]``.
    apse : {'insertion', 'other'}
        The apse that leaves the band.
    side : {+1, -1}
        Above (+1) or below (-1) the target altitude.
    quantity : str
        Output of :class:`~slv_mdao.trajectory.shifted_flights_comp.ShiftedFlightsComp`:
        that apse's altitude in the flight at the mode's point (m).
    """

    name: str
    apse: str
    side: int
    quantity: str

    @property
    def band_key(self) -> str:
        """The ``[mission.accuracy]`` half-width that bounds this apse."""
        return f"{self.apse}_apse"


#: The band's failure modes, in the order of the constraints B1-B4.
FAILURE_MODES: tuple[FailureMode, ...] = (
    FailureMode("insertion_apse_high", "insertion", +1, "shifted_insertion_apse_high"),
    FailureMode("insertion_apse_low", "insertion", -1, "shifted_insertion_apse_low"),
    FailureMode("other_apse_high", "other", +1, "shifted_other_apse_high"),
    FailureMode("other_apse_low", "other", -1, "shifted_other_apse_low"),
)
MODES_BY_NAME: dict[str, FailureMode] = {m.name: m for m in FAILURE_MODES}

#: ``[reliability] probability``: the required probability of landing in the band.
PROBABILITY_RANGE = Range(
    0.5,
    1.0,
    None,
    "probability of landing in the accuracy band: above one half (a design aim, not a "
    "coin toss), below one (no finite sample proves certainty)",
    lo_open=True,
    hi_open=True,
)
#: A coordinate of a shifted point, in standard deviations of its ``[dispersions]`` key.
POINT_RANGE = Range(
    -10.0,
    10.0,
    None,
    "coordinate of a shifted point in standard deviations: within 10 sigma (a normal "
    "variable lies beyond 10 sigma with probability 2e-23)",
    slips=(),
)

#: Samples of each reliability assessment that moves the points (seeded, ``calibration
#: seed``): the linear fits of the apses need tens of samples per dispersed input, and a
#: mode's failure fraction at 1e-3 needs about a thousand.
CALIBRATION_SAMPLES = 1000
#: Seed of the calibration samples (never the verification's).
CALIBRATION_SEED = 101
#: Samples of the independent verification of an answer and their seed, another than the
#: calibration's: 2,000 samples resolve a Wilson lower bound of 0.997 (at most one failure).
VERIFICATION_SAMPLES = 2000
VERIFICATION_SEED = 202
#: Most assessment-and-optimization cycles before the run reports that it did not reach
#: the target.
MAX_CYCLES = 8
#: Continuation of the points' reliability indices: the fraction of each index added a
#: cycle (three cycles to the full indices), and the smallest step back after a cycle
#: without a feasible design before the run stops.
LEVEL_STEP = 1.0 / 3.0
MIN_LEVEL_STEP = 0.05
#: Largest reliability index of one mode (a point beyond 6 sigma says the fit, not the
#: design, is wrong).
MAX_BETA = 6.0
