"""Validation of the zero-lift, power-off drag against published whole-vehicle curves.

Data (``tests/aerodynamics/data``, sources written beside the numbers):

* ISAS M-V (MatRockSim table citing a paper on the M-V's aerodynamics). ISAS: the M-V has
  no boosters and no tail fins, so the body-alone model applies. Geometry from general
  references: length 30.7 m, uniform 2.5 m diameter. The fairing shape is not published
  there; assumed: tangent ogive of 2.0 calibers (5.0 m) with a spherical cap of 0.3 of the
  diameter ("blunted ogive fairing").
* V-2 (Sutton and Biblarz, Fig. 4-2, body + 4 fins). Geometry: 14.0 m, 1.65 m; ogive nose
  assumed 2.8 calibers (4.6 m: the V-2's ogive reaches full diameter about a third of the
  way down the body). Modelled body alone with a full base (no fins, no boattail).

Tolerances (stated in docs/aerodynamics.md): supersonic points within 25 %, transonic peak
Mach within 0.15 of the published one, peak height within 25 %; M-V subsonic level within
25 %; the V-2 body-alone model reads high subsonically (Fleeman's full-base drag on a
boattailed body) and is checked against a band of 1.0 to 1.8 times the data there.

Run this file as a script to write ``docs/figures/aero_validation.png`` and print the error
table of the docs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slv_mdao.aerodynamics.body_buildup import launcher_aero_tables
from slv_mdao.aerodynamics.grids import DEFAULT_MACH

DATA = Path(__file__).parent / "data"


def _published(name: str) -> tuple[np.ndarray, np.ndarray]:
    rows = [ln for ln in (DATA / name).read_text().splitlines() if ln and ln[0] != "#"]
    assert rows[0] == "mach,cd"
    values = np.array([[float(v) for v in row.split(",")] for row in rows[1:]])
    return values[:, 0], values[:, 1]


def _uniform_vehicle(length, diameter, nose_calibers, bluntness):
    """Uniform-diameter vehicle as the full-stack configuration of the launcher model."""
    nose = nose_calibers * diameter
    rest = length - nose
    return {
        "nose_length": nose,
        "fairing_diameter": diameter,
        "fairing_cylinder_length": 0.1 * rest,
        "stage3_diameter": diameter,
        "stage3_section_length": 0.15 * rest,
        "stage2_diameter": diameter,
        "stage2_section_length": 0.25 * rest,
        "stage1_diameter": diameter,
        "stage1_section_length": 0.5 * rest,
        "payload_section_length": 1.0,
        "nose_bluntness_ratio": bluntness,
    }


VEHICLES = {
    "M-V": {
        "data": "m_v_cd.csv",
        "geometry": _uniform_vehicle(30.7, 2.5, 2.0, 0.3),
    },
    "V-2": {
        "data": "v2_cd.csv",
        "geometry": _uniform_vehicle(14.0, 1.65, 2.8, 0.0),
    },
}


def model_cd0(vehicle: str, mach: np.ndarray = DEFAULT_MACH) -> np.ndarray:
    """Zero-lift, power-off CD of the full-stack configuration on the vehicle's body area."""
    cd, _, s_ref = launcher_aero_tables(mach, np.array([0.0]), **VEHICLES[vehicle]["geometry"])
    d = VEHICLES[vehicle]["geometry"]["stage1_diameter"]
    assert s_ref[0] == pytest.approx(np.pi / 4 * d * d, rel=1e-4)
    return cd[0, 0, :, 0]


def published(vehicle: str, mach: np.ndarray | None = None):
    """Published curve, at its own points or linearly interpolated at ``mach``."""
    m, cd = _published(VEHICLES[vehicle]["data"])
    if mach is None:
        return m, cd
    return np.interp(mach, m, cd)


# ------------------------------------------------------------------------------ M-V
def test_m_v_supersonic_points_within_25_percent():
    m, cd = published("M-V")
    sup = m >= 1.2
    err = np.interp(m[sup], DEFAULT_MACH, model_cd0("M-V")) / cd[sup] - 1.0
    assert np.all(np.abs(err) <= 0.25), dict(zip(m[sup], err.round(3), strict=True))


def test_m_v_transonic_peak():
    m, cd = published("M-V")
    model = model_cd0("M-V")
    assert abs(DEFAULT_MACH[np.argmax(model)] - m[np.argmax(cd)]) <= 0.15
    assert model.max() == pytest.approx(cd.max(), rel=0.25)


def test_m_v_subsonic_level_and_supersonic_decay():
    m, cd = published("M-V")
    model = model_cd0("M-V")
    sub_model = model[DEFAULT_MACH <= 0.6].mean()
    assert sub_model == pytest.approx(cd[m <= 0.6].mean(), rel=0.25)
    # decay from the peak to M = 4: published ratio 0.355 / 0.69
    ratio_model = np.interp(4.0, DEFAULT_MACH, model) / model.max()
    assert ratio_model == pytest.approx(np.interp(4.0, m, cd) / cd.max(), rel=0.25)


# ------------------------------------------------------------------------------ V-2
def test_v2_supersonic_within_25_percent():
    mach = np.array([1.2, 1.4, 1.6, 1.8, 2.0, 2.5, 3.0, 4.0, 5.0])
    err = np.interp(mach, DEFAULT_MACH, model_cd0("V-2")) / published("V-2", mach) - 1.0
    assert np.all(np.abs(err) <= 0.25), dict(zip(mach, err.round(3), strict=True))


def test_v2_transonic_peak_mach():
    m, cd = published("V-2")
    model = model_cd0("V-2")
    assert abs(DEFAULT_MACH[np.argmax(model)] - m[np.argmax(cd)]) <= 0.15
    assert model.max() == pytest.approx(cd.max(), rel=0.25)


def test_v2_body_alone_reads_high_subsonically():
    """Full-base body alone vs the finned, boattailed V-2: 1.0x to 1.8x the data (M < 0.8)."""
    mach = np.array([0.0, 0.2, 0.4, 0.6])
    ratio = np.interp(mach, DEFAULT_MACH, model_cd0("V-2")) / published("V-2", mach)
    assert np.all((ratio >= 1.0) & (ratio <= 1.8)), ratio


# ------------------------------------------------------------------------------ report
def _error_table() -> str:
    lines = ["| vehicle | Mach | published | model | error |", "|---|---|---|---|---|"]
    for name in VEHICLES:
        m, cd = published(name)
        if name == "V-2":
            m = np.array([0.4, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.5, 3.0, 4.0, 5.0])
            cd = published(name, m)
        model = np.interp(m, DEFAULT_MACH, model_cd0(name))
        for mi, ci, mo in zip(m, cd, model, strict=True):
            lines.append(
                f"| {name} | {mi:.2f} | {ci:.3f} | {mo:.3f} | {100 * (mo / ci - 1):+.0f} % |"
            )
    return "\n".join(lines)


def main() -> None:  # pragma: no cover - documentation helper
    """Write docs/figures/aero_validation.png and print the error table."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    for ax, name in zip(axes, VEHICLES, strict=True):
        m, cd = published(name)
        ax.plot(m, cd, "ko-", ms=4, label="published")
        ax.plot(DEFAULT_MACH, model_cd0(name), "C0-", label="model, body alone")
        ax.set(xlabel="Mach", ylabel="CD (zero lift, power off)", title=name, xlim=(0, 6))
        ax.grid(True, alpha=0.3)
        ax.legend()
    out = Path(__file__).resolve().parents[2] / "docs" / "figures" / "aero_validation.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(out)
    print(_error_table())


if __name__ == "__main__":  # pragma: no cover
    main()
