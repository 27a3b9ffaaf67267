"""Figures of a dispersion analysis (``slv-mdao dispersions``): orbit, loads, perigee-apogee.

* :func:`plot_injection_histograms`: histograms of the perigee and apogee altitudes at
  injection (and of the inclination after a 3-D flight), with their 2.5/50/97.5 %
  percentiles and the accuracy band;
* :func:`plot_load_histograms`: histograms of the peak dynamic pressure and axial and
  normal load factors, with their limits;
* :func:`plot_perigee_apogee`: the samples in the perigee-apogee plane with the
  accuracy band, the samples inside it in green;
* :func:`plot_impact_footprints`: every sample's impact points of the dropped bodies on
  the nominal ground track, with each body's 3-sigma footprint (over the non-rotating
  Earth of the 2-D flight: the downrange on the ground below the altitude profile).

Each reads the columns of ``dispersions/samples.csv``
(:func:`~slv_mdao.optimization.dispersions.read_samples`) and the summary
``dispersions.json``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from slv_mdao import safe_files
from slv_mdao.names import DISPERSION_SAMPLES_FILE, DISPERSIONS_DIR, DISPERSIONS_FILE
from slv_mdao.optimization.dispersions import band_hits, read_samples
from slv_mdao.storage.json_files import read_folder_json

#: Figure files written in the analysis folder, name -> what.
FIGURES = {
    "injection_histograms.png": "perigee, apogee (and inclination) at injection",
    "load_histograms.png": "peak dynamic pressure and load factors",
    "perigee_apogee.png": "perigee against apogee with the accuracy band",
    "impact_footprints.png": "impact points of the dropped bodies and their 3-sigma footprints",
}

#: Peak loads drawn: column -> (label, scale, unit, limit input of the constraint).
_LOADS = {
    "max_dynamic_pressure": ("peak dynamic pressure", 1e-3, "kPa", "max_dynamic_pressure_limit"),
    "max_axial_load_factor": ("peak axial load factor", 1.0, "-", "max_axial_load_factor_limit"),
    "max_normal_load_factor": (
        "peak normal load factor",
        1.0,
        "-",
        "max_normal_load_factor_limit",
    ),
}


def _finite(v: np.ndarray) -> np.ndarray:
    return v[np.isfinite(v)]


#: Percentiles marked on the histograms (%): the central 95 % and the median, which a
#: skewed sample's mean +- 3 sigma would misplace.
PERCENTILES = (2.5, 50.0, 97.5)


def _mark_percentiles(ax, v: np.ndarray) -> None:
    """Vertical lines at the :data:`PERCENTILES` of ``v`` (the median solid)."""
    for p, q in zip(PERCENTILES, np.percentile(v, PERCENTILES), strict=True):
        solid = p == 50.0
        ax.axvline(
            float(q),
            color="k",
            lw=1.0 if solid else 0.8,
            ls="-" if solid else "--",
            label="median" if solid else ("2.5 / 97.5 %" if p < 50.0 else None),
        )


def _band(summary: Mapping) -> tuple[float, float, float] | None:
    """(target altitude, insertion-apse and other-apse half-widths), km, or None."""
    band = summary.get("accuracy_band")
    if not band:
        return None
    return (
        band["target_altitude_m"] * 1e-3,
        band["insertion_apse"] * 1e-3,
        band["other_apse"] * 1e-3,
    )


def plot_injection_histograms(samples: Mapping[str, np.ndarray], summary: Mapping) -> Figure:
    """Histograms of perigee and apogee altitude (km) [and inclination], with the band.

    Each marks its 2.5, 50 and 97.5 % percentiles, and the altitude panels the accuracy
    band about the target altitude: the insertion apse's half-width (darker) inside the
    other apse's.
    """
    panels = [("perigee_altitude", "perigee altitude"), ("apogee_altitude", "apogee altitude")]
    if "inclination" in samples:
        panels.append(("inclination", "inclination"))
    band = _band(summary)
    fig = Figure(figsize=(4.2 * len(panels), 3.6), layout="constrained")
    for k, (col, label) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), k + 1)
        if col == "inclination":
            v = _finite(samples[col])
            ax.set_xlabel("inclination (deg)")
        else:
            v = _finite(samples[col]) * 1e-3
            if band is not None:
                h, ins, oth = band
                ax.axvspan(h - oth, h + oth, color="tab:green", alpha=0.10, label="other apse")
                ax.axvspan(h - ins, h + ins, color="tab:green", alpha=0.25, label="insertion apse")
            ax.set_xlabel(f"{label} (km)")
        if v.size:
            ax.hist(v, bins=40, color="tab:blue", alpha=0.8)
            _mark_percentiles(ax, v)
        ax.set_ylabel("samples")
        ax.set_title(label)
        ax.grid(True, alpha=0.3)
        if k == 0:
            ax.legend(fontsize=7)
    fig.suptitle(
        f"injection orbit, {summary['samples']} samples (dashed: 2.5 and 97.5 %); "
        f"P(within the accuracy band) = {summary['probability_within_accuracy_band']:.3f}"
    )
    return fig


def plot_load_histograms(samples: Mapping[str, np.ndarray], summary: Mapping) -> Figure:
    """Histograms of the peak loads, each with its constraint limit (red)."""
    limits = summary.get("limits", {})
    fig = Figure(figsize=(12.6, 3.6), layout="constrained")
    for k, (col, (label, scale, unit, limit)) in enumerate(_LOADS.items()):
        ax = fig.add_subplot(1, len(_LOADS), k + 1)
        v = _finite(samples[col]) * scale
        if v.size:
            ax.hist(v, bins=40, color="tab:blue", alpha=0.8)
        if limit in limits:
            ax.axvline(limits[limit] * scale, color="tab:red", lw=1.5, label="limit")
            ax.legend(fontsize=7)
        ax.set_xlabel(f"{label} ({unit})")
        ax.set_ylabel("samples")
        ax.set_title(label)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"peak loads, {summary['samples']} samples")
    return fig


def plot_perigee_apogee(samples: Mapping[str, np.ndarray], summary: Mapping) -> Figure:
    """Perigee against apogee altitude (km) of every sample, with the accuracy band.

    The band is where the insertion apse is within its half-width of the target and the
    other apse within its own: two rectangles (the perigee or the apogee the insertion apse)
    below the diagonal ``perigee <= apogee``. The samples inside it are green. With a trim
    stage the points are the injection orbits and their colour says whether the trim's
    burns brought them into the band.
    """
    fig = Figure(figsize=(6.4, 5.4), layout="constrained")
    ax = fig.add_subplot()
    rp = samples["perigee_altitude"] * 1e-3
    ra = samples["apogee_altitude"] * 1e-3
    band_m = summary["accuracy_band"]
    ok = band_hits(samples, band_m, band_m["target_altitude_m"])
    trim = summary.get("trim")
    after = f" after the {trim['delta_v']:g} m/s trim" if trim else ""
    ax.scatter(ra[~ok], rp[~ok], s=4, color="tab:red", alpha=0.5, label=f"outside the band{after}")
    ax.scatter(ra[ok], rp[ok], s=4, color="tab:green", alpha=0.8, label=f"within the band{after}")
    band = _band(summary)
    if band is not None:
        from matplotlib.patches import Rectangle

        h, ins, oth = band
        for k, (x0, y0, w, hgt) in enumerate(
            (
                (h - oth, h - ins, 2 * oth, 2 * ins),  # the perigee is the insertion apse
                (h - ins, h - oth, 2 * ins, 2 * oth),  # the apogee is
            )
        ):
            ax.add_patch(
                Rectangle(
                    (x0, y0),
                    w,
                    hgt,
                    fill=True,
                    fc="tab:green",
                    alpha=0.15,
                    ec="k",
                    lw=1.0,
                    label=f"accuracy band ({h:.0f} km +- {ins:g} / {oth:g} km)" if k == 0 else None,
                )
            )
    safe = (summary.get("accuracy_band") or {}).get("safe_perigee")
    if safe is not None:
        ax.axhline(safe * 1e-3, color="tab:gray", ls=":", lw=1.0, label="safe perigee")
    nom = summary.get("nominal", {})
    if nom.get("apogee_altitude") is not None:
        ax.plot(
            nom["apogee_altitude"] * 1e-3,
            nom["perigee_altitude"] * 1e-3,
            "k*",
            ms=12,
            label="nominal"
            + ("" if summary.get("nominal_within_accuracy_band", True) else " (outside the band)"),
        )
    ax.set_xlabel("apogee altitude (km)")
    ax.set_ylabel("perigee altitude (km)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title(
        f"P(within the band) = {summary['probability_within_accuracy_band']:.3f}, "
        f"P(safe orbit) = {summary['probability_safe_orbit']:.3f}"
    )
    return fig


def plot_impact_footprints(samples: Mapping[str, np.ndarray], summary: Mapping) -> Figure:
    """The samples' impact points and each body's 3-sigma footprint on the ground track.

    Stage 1, stage 2 and the fairing; the upper stage of a design that misses its orbit
    comes down anywhere along thousands of km of its orbit's track, so its footprint is in
    ``dispersions.json`` only.
    """
    from slv_mdao.post.plots.flight import FOOTPRINT_GID, IMPACT_STYLE, footprint_outline

    track = summary.get("nominal_track") or {}
    feet = summary.get("footprints") or {}
    fig = Figure(figsize=(7.5, 5.5), layout="constrained")
    ax = fig.add_subplot()
    three_d = "latitude_deg" in track
    if three_d:
        lon = np.degrees(np.unwrap(np.radians(np.asarray(track["longitude_deg"], dtype=float))))
        ax.plot(lon, track["latitude_deg"], color="tab:blue", lw=1.2, label="nominal track")
        ax.plot(lon[0], track["latitude_deg"][0], "k^", ms=8, label="launch site")
    elif track:
        ax.plot(track["downrange_km"], track["altitude_km"], color="tab:blue", lw=1.2,
                label="nominal flight")  # fmt: skip
    for body, (marker, color, label) in IMPACT_STYLE.items():
        fp = feet.get(body)
        if not fp or body == "stage3":
            continue
        if three_d:
            x = samples.get(f"{body}_impact_longitude_deg")
            y = samples.get(f"{body}_impact_latitude_deg")
            if x is None or y is None:
                continue
            x = x + 360.0 * np.round((lon[0] - x) / 360.0)
            ax.scatter(x, y, s=3, color=color, alpha=0.4)
            ex, ey = footprint_outline(fp)
            ex = ex + 360.0 * round((lon[0] - float(np.mean(ex))) / 360.0)
            ax.plot(ex, ey, color=color, lw=1.2, ls="--", gid=FOOTPRINT_GID,
                    label=f"{label}: 3-sigma {fp['semi_major_km']:.1f} x "
                    f"{fp['semi_minor_km']:.1f} km")  # fmt: skip
        else:
            x = samples.get(f"{body}_impact_downrange_km")
            if x is None:
                continue
            ax.scatter(x, np.zeros_like(x), s=6, color=color, alpha=0.4, marker=marker)
            m, s3 = fp["downrange_km"]["mean"], fp["semi_major_km"]
            ax.errorbar([m], [0.0], xerr=[s3], color=color, capsize=4, gid=FOOTPRINT_GID,
                        label=f"{label}: {m:,.0f} +- {s3:.1f} km (3 sigma)")  # fmt: skip
    if three_d:
        ax.set_xlabel("longitude (deg, east positive)")
        ax.set_ylabel("latitude (deg)")
    else:
        ax.set_xlabel("ground range (km)")
        ax.set_ylabel("altitude (km)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"impact points of the dropped bodies, {summary['samples']} samples")
    return fig


def dispersion_figures(
    samples: Mapping[str, np.ndarray], summary: Mapping[str, Any], dpi: int = 110
) -> dict[str, Figure]:
    """The figures of an analysis, by file name (:data:`FIGURES`), at ``dpi``."""
    out = {}
    for name, fn in zip(
        FIGURES,
        (
            plot_injection_histograms,
            plot_load_histograms,
            plot_perigee_apogee,
            plot_impact_footprints,
        ),
        strict=True,
    ):
        fig = fn(samples, summary)
        fig.set_dpi(dpi)
        out[name] = fig
    return out


def write_dispersion_figures(run_dir: str | Path, dpi: int = 110) -> list[Path]:
    """Write the three figures of a run folder's analysis into its ``dispersions/``.

    Each through a temporary file renamed into place, never through a link
    (:class:`slv_mdao.safe_files.Batch`).
    """
    run_dir = Path(run_dir)
    summary: dict[str, Any] = read_folder_json(run_dir / DISPERSIONS_FILE)
    samples = read_samples(run_dir / DISPERSIONS_DIR / DISPERSION_SAMPLES_FILE)
    out = []
    with safe_files.Batch(run_dir) as batch:
        for name, fig in dispersion_figures(samples, summary, dpi).items():
            out.append(batch.savefig(run_dir / DISPERSIONS_DIR / name, fig))
    return out
