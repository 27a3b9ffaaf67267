"""Zero-lift drag of the build-up against the two published whole-vehicle Cd(M) curves.

Prints, for Mach 0.5 to 5, the published and modelled CD of the ISAS M-V and of the V-2,
the deviation (model/published - 1) and each vehicle's worst deviation, the numbers that
docs/aerodynamics.md quotes, then both bodies through a second published method (McCoy's
MC DRAG, ``docs/tools/mc_drag.py``) beside the build-up; ``--figure`` also writes
``docs/figures/aero_validation.png``.
``tests/aerodynamics/test_validation.py`` runs the same functions.

Published data (copied with their sources into ``tests/aerodynamics/data``):

* M-V: the table of ``aerodynamics/cd_Rocket.m`` of MatRockSim (GitHub ina111/MatRockSim),
  given there as that of a paper on the M-V's aerodynamic characteristics; compared at its
  tabulated Mach numbers 0.6 to 5.0.
* V-2: Sutton and Biblarz, *Rocket Propulsion Elements*, 7th ed. (2001), Fig. 4-2, as
  digitised piecewise-linearly in public trajectory scripts (0.15 to M 0.8, 0.40 at M 1.2,
  0.25 at M 1.8, 0.15 at M 5); compared every 0.1 in Mach from 0.5 to 5.

Geometry (docs/aerodynamics.md says which numbers are published and which assumed):

* M-V: 30.7 m, 2.5 m, no fins (ISAS), full base; fairing assumed a tangent ogive of 2.0
  calibers with a spherical cap of 0.3 of the diameter. Modelled as the launcher's
  full-stack configuration at uniform diameter (``launcher_aero_tables``).
* V-2: 14.0 m, 1.651 m, fin span 3.566 m tip to tip (NASM catalogue A19600342000);
  ogive nose 4.6 m (2.8 calibers), conical boattail of 3.0 m to a 1.24 m base (0.75 of
  the diameter), four fins of 2.8 m root chord, 1.0 m tip chord, 6 % thickness, exposed
  semispan (3.566 - 1.651)/2 = 0.958 m: assumed (``tailed_body_zero_lift_drag``).

Usage: ``python docs/tools/aero_validation.py [--figure]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from slv_mdao.aerodynamics.body_buildup import launcher_aero_tables, tailed_body_zero_lift_drag
from slv_mdao.aerodynamics.grids import DEFAULT_MACH

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "aerodynamics" / "data"
#: the Mach range of the comparison
MACH_RANGE = (0.5, 5.0)

#: V-2: published (NASM) length of the body, diameter and fin span (m)
V2_LENGTH, V2_DIAMETER, V2_FIN_SPAN = 14.0, 1.651, 3.566
#: V-2: assumed nose, boattail and fin geometry (m, -)
V2_GEOMETRY = {
    "length": V2_LENGTH,
    "diameter": V2_DIAMETER,
    "nose_length": 4.6,
    "nose_bluntness_ratio": 0.0,
    "base_diameter": 1.24,
    "boattail_length": 3.0,
    "fins": {
        "n_fins": 4,
        "root_chord": 2.8,
        "tip_chord": 1.0,
        "semispan": 0.5 * (V2_FIN_SPAN - V2_DIAMETER),
        "thickness_ratio": 0.06,
    },
}
#: M-V: published length and diameter, assumed blunted-ogive fairing (m, -)
M_V_GEOMETRY = {"length": 30.7, "diameter": 2.5, "nose_calibers": 2.0, "bluntness": 0.3}


def published(name: str) -> tuple[np.ndarray, np.ndarray]:
    """The published curve's own points: Mach and CD (``m_v_cd.csv`` / ``v2_cd.csv``)."""
    path = DATA / {"M-V": "m_v_cd.csv", "V-2": "v2_cd.csv"}[name]
    rows = [ln for ln in path.read_text().splitlines() if ln and ln[0] != "#"]
    assert rows[0] == "mach,cd", path
    values = np.array([[float(v) for v in row.split(",")] for row in rows[1:]])
    return values[:, 0], values[:, 1]


def comparison_mach(name: str) -> np.ndarray:
    """Mach numbers of the comparison: the M-V's tabulated points, the V-2 every 0.1."""
    lo, hi = MACH_RANGE
    if name == "M-V":
        m, _ = published(name)
        return m[(m >= lo) & (m <= hi)]
    return np.round(np.arange(lo, hi + 1e-9, 0.1), 1)


def _m_v_uniform_stack() -> dict[str, float]:
    g = M_V_GEOMETRY
    d = g["diameter"]
    nose = g["nose_calibers"] * d
    rest = g["length"] - nose
    return {
        "nose_length": nose,
        "fairing_diameter": d,
        "fairing_cylinder_length": 0.1 * rest,
        "stage3_diameter": d,
        "stage3_section_length": 0.15 * rest,
        "stage2_diameter": d,
        "stage2_section_length": 0.25 * rest,
        "stage1_diameter": d,
        "stage1_section_length": 0.5 * rest,
        "payload_section_length": 1.0,
        "nose_bluntness_ratio": g["bluntness"],
    }


def model_cd0(name: str, mach: np.ndarray = DEFAULT_MACH) -> np.ndarray:
    """Zero-lift, power-off CD of the vehicle's model on its body cross-section."""
    mach = np.asarray(mach, dtype=float)
    if name == "M-V":
        cd, _, _ = launcher_aero_tables(mach, np.array([0.0]), **_m_v_uniform_stack())
        return cd[0, 0, :, 0]
    cd0, _ = tailed_body_zero_lift_drag(mach, **V2_GEOMETRY)
    return cd0


def model_parts(name: str, mach: np.ndarray) -> dict[str, np.ndarray]:
    """The V-2 model's build-up by part (the M-V's is that of the launcher's stacks)."""
    assert name == "V-2"
    return tailed_body_zero_lift_drag(np.asarray(mach, dtype=float), **V2_GEOMETRY)[1]


def deviations(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mach, published CD, model CD and deviation (model/published - 1) of the comparison."""
    m = comparison_mach(name)
    pm, pcd = published(name)
    pub = np.interp(m, pm, pcd)
    model = model_cd0(name, m)
    return m, pub, model, model / pub - 1.0


def worst(name: str) -> tuple[float, float]:
    """(Mach, deviation) of the largest |deviation| of the comparison."""
    m, _, _, err = deviations(name)
    i = int(np.argmax(np.abs(err)))
    return float(m[i]), float(err[i])


#: markers of the generated block in docs/aerodynamics.md
BEGIN = "<!-- aero-validation: begin (generated by docs/tools/aero_validation.py) -->"
END = "<!-- aero-validation: end -->"
#: Mach numbers of the table (the worst deviations are over all compared points)
TABLE_MACH = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.4, 1.6, 1.8, 2.0, 2.5, 3.0, 3.5, 4.0)
TABLE_MACH += (4.5, 5.0)


def _mc_drag():
    """McCoy's MC DRAG (``docs/tools/mc_drag.py``), loaded beside this script."""
    import runpy

    return runpy.run_path(str(Path(__file__).with_name("mc_drag.py")))["mc_drag"]


def mc_drag_body(name: str, mach: np.ndarray) -> np.ndarray:
    """MC DRAG's zero-lift CD of the vehicle's body (no fins) on its cross-section.

    The M-V's spherical cap (0.3 d) enters as a flat meplat of that diameter, which gives
    it more drag than a cap; the V-2's body keeps its boattail.
    """
    mc_drag = _mc_drag()
    mach = np.asarray(mach, dtype=float)
    if name == "M-V":
        g = M_V_GEOMETRY
        d = g["diameter"]
        return mc_drag(
            mach,
            diameter=d,
            length=g["length"] / d,
            nose_length=g["nose_calibers"],
            meplat=g["bluntness"],
        )["total"]
    d = V2_DIAMETER
    return mc_drag(
        mach,
        diameter=d,
        length=V2_LENGTH / d,
        nose_length=V2_GEOMETRY["nose_length"] / d,
        boattail_length=V2_GEOMETRY["boattail_length"] / d,
        base_diameter=V2_GEOMETRY["base_diameter"] / d,
    )["total"]


def v2_body_and_fins(mach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The build-up's V-2 split into its body (with boattail) and its four fins."""
    _, parts = tailed_body_zero_lift_drag(np.asarray(mach, dtype=float), **V2_GEOMETRY)
    fins = parts["fin_friction"] + parts["fin_wave"]
    return sum(parts.values()) - fins, fins


#: Mach numbers of the second method's table
CROSS_MACH = (0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.5, 3.0, 4.0, 5.0)


def render_second_method() -> str:
    """Both bodies through the build-up and through MC DRAG, beside the published curves."""
    m = np.array(CROSS_MACH)
    pub_mv = np.interp(m, *published("M-V"))
    pub_v2 = np.interp(m, *published("V-2"))
    mv_b, mv_mc = model_cd0("M-V", m), mc_drag_body("M-V", m)
    v2_b, fins = v2_body_and_fins(m)
    v2_mc = mc_drag_body("V-2", m)
    lines = [
        "| Mach | M-V published | M-V build-up | M-V MC DRAG | V-2 published "
        "| V-2 body, build-up | V-2 body, MC DRAG | V-2 fins, build-up |",
        "|---|---|---|---|---|---|---|---|",
    ]
    dev_b, dev_mc = 100 * (mv_b / pub_mv - 1), 100 * (mv_mc / pub_mv - 1)
    for i, mach in enumerate(m):
        lines.append(
            f"| {mach:.1f} | {pub_mv[i]:.3f} | {mv_b[i]:.3f} ({dev_b[i]:+.0f} %)"
            f" | {mv_mc[i]:.3f} ({dev_mc[i]:+.0f} %) | {pub_v2[i]:.3f}"
            f" | {v2_b[i]:.3f} | {v2_mc[i]:.3f} | {fins[i]:.3f} |"
        )
    sup = m >= 1.2
    lines += [
        "",
        f"M 1.2-5, M-V: the build-up reads {100 * (mv_b / pub_mv - 1)[sup].min():+.0f} to "
        f"{100 * (mv_b / pub_mv - 1)[sup].max():+.0f} %, MC DRAG "
        f"{100 * (mv_mc / pub_mv - 1)[sup].min():+.0f} to "
        f"{100 * (mv_mc / pub_mv - 1)[sup].max():+.0f} % of the published curve; the two "
        f"methods' V-2 bodies differ by {100 * (v2_mc / v2_b - 1)[sup].min():+.0f} to "
        f"{100 * (v2_mc / v2_b - 1)[sup].max():+.0f} %.",
        "",
    ]
    return "\n".join(lines)


def render() -> str:
    """The comparison table and the worst deviations, as docs/aerodynamics.md gives them."""
    cols = {}
    for name in ("M-V", "V-2"):
        m, pub, model, err = deviations(name)
        cols[name] = {
            round(float(mi), 1): (p, mo, e) for mi, p, mo, e in zip(m, pub, model, err, strict=True)
        }
    lines = [
        "| Mach | M-V published | M-V model | M-V deviation "
        "| V-2 published | V-2 model | V-2 deviation |",
        "|---|---|---|---|---|---|---|",
    ]
    for mach in TABLE_MACH:
        row = [f"{mach:.1f}"]
        for name in ("M-V", "V-2"):
            if mach in cols[name]:
                p, mo, e = cols[name][mach]
                row += [f"{p:.3f}", f"{mo:.3f}", f"{100 * e:+.0f} %"]
            else:
                row += ["", "", ""]
        lines.append("| " + " | ".join(row) + " |")
    lines.append("")
    for name in ("M-V", "V-2"):
        wm, we = worst(name)
        n = len(comparison_mach(name))
        lines.append(
            f"Worst deviation, {name} ({n} points, Mach {MACH_RANGE[0]}-{MACH_RANGE[1]}): "
            f"**{100 * we:+.1f} % at M {wm:.1f}**."
        )
        lines.append("")
    lines.append("A second method on the same bodies (McCoy's MC DRAG, `docs/tools/mc_drag.py`):")
    lines.append("")
    lines.append(render_second_method())
    return "\n".join(lines) + "\n"


def sensitivity() -> str:
    """How the V-2's comparison moves with its assumed tail and nose (docs/aerodynamics.md)."""
    from copy import deepcopy

    sub = np.array([0.5, 0.6, 0.7, 0.8])
    trans = np.array([1.0, 1.1, 1.2])
    sup = np.array([1.8, 4.5, 4.8, 5.0])
    pm, pcd = published("V-2")
    _, parts = tailed_body_zero_lift_drag(sub, **V2_GEOMETRY)
    g = deepcopy(V2_GEOMETRY)
    g.pop("fins")
    g.pop("base_diameter")
    _, plain = tailed_body_zero_lift_drag(sub, **g)
    out = [
        f"V-2 M 0.5-0.8: fin friction {parts['fin_friction'].min():.3f}-"
        f"{parts['fin_friction'].max():.3f}; base {plain['base'].min():.3f}-"
        f"{plain['base'].max():.3f} full, {parts['base'].min():.3f}-{parts['base'].max():.3f} "
        "behind the boattail"
    ]

    def moved(mach, **change):
        g = deepcopy(V2_GEOMETRY)
        for k, v in change.items():
            if k in g["fins"]:
                g["fins"][k] = v
            else:
                g[k] = v
        return tailed_body_zero_lift_drag(mach, **g)[0] - model_cd0("V-2", mach)

    for ratio in (0.70, 0.80):
        dcd = moved(sub, base_diameter=ratio * V2_DIAMETER)
        out.append(
            f"base {ratio:.2f} d: M 0.5-0.8 CD {dcd.min():+.3f}..{dcd.max():+.3f} "
            f"({100 * (dcd / np.interp(sub, pm, pcd)).min():+.0f}.."
            f"{100 * (dcd / np.interp(sub, pm, pcd)).max():+.0f} % of published)"
        )
    for tc in (0.04, 0.08):
        dcd = moved(trans, thickness_ratio=tc)
        out.append(f"fins t/c {tc:.2f}: M 1.0-1.2 CD {dcd.min():+.3f}..{dcd.max():+.3f}")
    excess = model_cd0("V-2", sup) - np.interp(sup, pm, pcd)
    dcd = moved(sup, nose_length=3.2 * V2_DIAMETER)
    out.append(
        f"nose 3.2 calibers: M 1.8, 4.5-5 excess {excess.round(3).tolist()} -> "
        f"{(excess + dcd).round(3).tolist()}"
    )
    _, fins = tailed_body_zero_lift_drag(trans[:2], **V2_GEOMETRY)
    out.append(f"fin wave drag M 1.0, 1.1: {fins['fin_wave'].round(3).tolist()}")
    return "\n".join(out)


def figure(path: Path) -> None:  # pragma: no cover - documentation helper
    """Write the published and modelled curves of both vehicles to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    labels = {"M-V": "model, body alone", "V-2": "model, body + boattail + fins"}
    for ax, name in zip(axes, ("M-V", "V-2"), strict=True):
        m, cd = published(name)
        ax.plot(m, cd, "ko-", ms=4, label="published")
        ax.plot(DEFAULT_MACH, model_cd0(name), "C0-", label=labels[name])
        ax.fill_between(
            DEFAULT_MACH,
            0.85 * np.interp(DEFAULT_MACH, m, cd),
            1.15 * np.interp(DEFAULT_MACH, m, cd),
            color="0.85",
            label="published ±15 %",
        )
        ax.axvspan(0.0, MACH_RANGE[0], color="0.95")
        ax.set(xlabel="Mach", ylabel="CD (zero lift, power off)", title=name, xlim=(0, 6))
        ax.grid(True, alpha=0.3)
        ax.legend()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main() -> None:  # pragma: no cover - documentation helper
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure", action="store_true", help="write docs/figures/aero_validation.png")
    a = ap.parse_args()
    print(render())
    print(sensitivity())
    if a.figure:
        out = ROOT / "docs" / "figures" / "aero_validation.png"
        figure(out)
        print(f"wrote {out}")


if __name__ == "__main__":  # pragma: no cover
    main()
