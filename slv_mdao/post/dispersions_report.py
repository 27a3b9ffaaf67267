"""What ``slv-mdao dispersions`` prints: the headline of a dispersion analysis.

The headline is the probability of an injection inside the mission's accuracy band
(``[mission.accuracy]``), then that of a *safe* orbit (a perigee at least ``safe_perigee``:
the payload is in orbit, if not in the one it asked for), then that of the case's injection
constraints met (in the paper's mode C1, C2 and C7: an injection *state*, which a far-off
ellipse can satisfy, so it is named as such and never called "orbit reached"). A nominal
design whose own flight lies outside its band is said so plainly.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def _p(summary: Mapping[str, Any], key: str) -> str:
    lo, hi = summary[f"{key}_95ci"]
    return f"{summary[key]:.4f} (95 %: {lo:.4f}-{hi:.4f})"


def nominal_band_note(summary: Mapping[str, Any]) -> str | None:
    """The plain statement that the nominal flight misses its own band, or None."""
    if summary.get("nominal_within_accuracy_band", True):
        return None
    nom = summary.get("nominal") or {}
    band = summary["accuracy_band"]
    h = band["target_altitude_m"] * 1e-3
    rp, ra = nom.get("perigee_altitude"), nom.get("apogee_altitude")
    orbit = f"{rp * 1e-3:,.1f} x {ra * 1e-3:,.1f} km" if rp is not None and ra is not None else "?"
    return (
        f"the NOMINAL design is outside its own accuracy band: {orbit} against "
        f"{h:,.0f} km +- {band['insertion_apse'] * 1e-3:g} km (insertion apse), "
        f"+- {band['other_apse'] * 1e-3:g} km (other apse)"
    )


def format_dispersions(summary: Mapping[str, Any]) -> str:
    """One paragraph: the samples, the three probabilities, the most exceeded constraint.

    Parameters
    ----------
    summary : mapping
        The content of ``dispersions.json``.
    """
    worst = max(summary["probability_of_exceedance"].items(), key=lambda kv: kv[1])
    targets = ", ".join(summary.get("orbit_constraints") or []) or "none"
    safe_km = summary["accuracy_band"]["safe_perigee"] * 1e-3
    parts = [
        f"{summary['samples']} samples (seed {summary['seed']}, {summary['guidance']}) in "
        f"{summary['wall_time_s']:.1f} s: "
        f"P(within the accuracy band) = {_p(summary, 'probability_within_accuracy_band')}",
        f"P(safe orbit, perigee >= {safe_km:g} km) = {_p(summary, 'probability_safe_orbit')}",
        f"P(injection constraints {targets} met) = {_p(summary, 'probability_injection_targets')}",
        f"most exceeded {worst[0]} ({worst[1]:.3f})",
    ]
    trim = summary.get("trim")
    if trim:  # the band and the safe orbit were judged after the trim stage's burns
        used = trim["delta_v_used_percentiles_m_s"]
        median = f"{used['50']:.1f}" if used.get("50") is not None else "?"
        parts.insert(
            1,
            f"after the trim stage's burns (budget {trim['delta_v']:g} m/s, median used "
            f"{median} m/s, all of it in {trim['probability_budget_spent']:.3f} of the flights)",
        )
    note = nominal_band_note(summary)
    if note is not None:
        parts.append(note)
    return "; ".join(parts)
