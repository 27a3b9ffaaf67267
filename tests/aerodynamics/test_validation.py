"""Validation of the zero-lift, power-off drag against published whole-vehicle curves.

The comparison is that of ``docs/tools/aero_validation.py`` (which prints the numbers of
docs/aerodynamics.md): the ISAS M-V (MatRockSim's table citing a paper on the M-V's
aerodynamics; the body-alone launcher stack: ISAS states that the M-V has no fins) at its
tabulated Mach numbers 0.6-5, and the V-2 (Sutton and Biblarz, Fig. 4-2, body + 4 fins, as
digitised piecewise-linearly) every 0.1 from Mach 0.5 to 5, modelled with its boattail and
fins (``tailed_body_zero_lift_drag``). The geometry, which of it is published and which
assumed, is in the script and in docs/aerodynamics.md.

The goal, every point within 15 % of both curves, is not met yet: the test of it is a
strict xfail (it fails as soon as the model meets it, so that the docs are brought up to
date). What holds is asserted with the tolerances of docs/aerodynamics.md.
"""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import pytest

from slv_mdao.aerodynamics.grids import DEFAULT_MACH

TOOL = runpy.run_path(
    str(Path(__file__).resolve().parents[2] / "docs" / "tools" / "aero_validation.py")
)
deviations, worst, published, model_cd0 = (
    TOOL[k] for k in ("deviations", "worst", "published", "model_cd0")
)


def _in(name, lo, hi):
    m, _, _, err = deviations(name)
    sel = (m >= lo - 1e-9) & (m <= hi + 1e-9)
    assert sel.any()
    return m[sel], err[sel]


@pytest.mark.xfail(
    strict=True,
    reason="M-V reads up to 22 % low (M 0.8-2.5), V-2 up to 27 % high (M 1.0-1.1, 1.8, 5)",
)
def test_goal_every_point_within_15_percent_of_both_curves():
    for name in ("M-V", "V-2"):
        mach, err = worst(name)
        assert abs(err) <= 0.15, (name, mach, err)


def test_worst_deviation_bounds_over_mach_half_to_five():
    """Today's worst deviations (docs/aerodynamics.md): M-V within 25 %, V-2 within 30 %."""
    assert abs(worst("M-V")[1]) <= 0.25
    assert abs(worst("V-2")[1]) <= 0.30


# ------------------------------------------------------------------------------ M-V
def test_m_v_supersonic_points_within_25_percent():
    m, err = _in("M-V", 1.2, 5.0)
    assert np.all(np.abs(err) <= 0.25), dict(zip(m, err.round(3), strict=True))


def test_m_v_high_supersonic_within_15_percent():
    """M 3-5, where the fairing's wave drag and friction dominate: within 15 %."""
    m, err = _in("M-V", 3.0, 5.0)
    assert np.all(np.abs(err) <= 0.15), dict(zip(m, err.round(3), strict=True))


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
def test_v2_subsonic_within_15_percent():
    """M 0.5-0.8, fins and boattail modelled: within 15 % (the body alone read +47..+79 %)."""
    m, err = _in("V-2", 0.5, 0.8)
    assert np.all(np.abs(err) <= 0.15), dict(zip(m, err.round(3), strict=True))


def test_v2_supersonic_within_25_percent():
    m, err = _in("V-2", 1.2, 5.0)
    assert np.all(np.abs(err) <= 0.25), dict(zip(m, err.round(3), strict=True))


def test_v2_transonic_peak():
    m, cd = published("V-2")
    model = model_cd0("V-2")
    assert abs(DEFAULT_MACH[np.argmax(model)] - m[np.argmax(cd)]) <= 0.15
    assert model.max() == pytest.approx(cd.max(), rel=0.25)


def test_tail_features_bring_the_v2_subsonic_level_down():
    """The same V-2 without boattail and fins reads far higher subsonically (full base)."""
    from slv_mdao.aerodynamics.body_buildup import tailed_body_zero_lift_drag

    g = dict(TOOL["V2_GEOMETRY"])
    g.pop("fins")
    g.pop("base_diameter")
    mach = np.array([0.5, 0.6, 0.7, 0.8])
    body_alone = tailed_body_zero_lift_drag(mach, **g)[0]
    pub = np.interp(mach, *published("V-2"))
    assert np.all(body_alone / pub - 1 > 0.4)
    assert np.all(np.abs(model_cd0("V-2", mach) / pub - 1) <= 0.15)


def test_docs_validation_table_is_the_scripts_output():
    """docs/aerodynamics.md holds exactly what docs/tools/aero_validation.py prints."""
    doc = (Path(__file__).resolve().parents[2] / "docs" / "aerodynamics.md").read_text()
    begin, end = TOOL["BEGIN"], TOOL["END"]
    assert doc.count(begin) == 1 and doc.count(end) == 1
    block = doc[doc.index(begin) + len(begin) : doc.index(end)]
    assert block == "\n" + TOOL["render"](), "run docs/tools/aero_validation.py and paste it"


# ------------------------------------------------------------------ a second method
MC_DRAG = runpy.run_path(str(Path(__file__).resolve().parents[2] / "docs" / "tools" / "mc_drag.py"))


@pytest.mark.parametrize("theta_deg", [10.0, 15.0, 20.0])
@pytest.mark.parametrize("mach", [1.5, 2.0, 3.0, 4.0])
def test_mc_drag_cone_head_against_taylor_maccoll(theta_deg, mach):
    """McCoy's head drag of a sharp cone (RT/R = 1) against the exact cone solution."""
    from tests.aerodynamics.test_body_buildup import _taylor_maccoll_cone_cp

    exact = _taylor_maccoll_cone_cp(mach, np.deg2rad(theta_deg))
    tau = 2.0 * np.tan(np.deg2rad(theta_deg))
    assert MC_DRAG["_head_drag"](mach, tau, 1.0) == pytest.approx(exact, rel=0.17)


def test_mc_drag_base_drag_within_the_vacuum_limit():
    """0 < CD_base <= 2 / (gamma M^2) (base pressure between vacuum and ambient)."""
    mach = np.linspace(0.5, 5.0, 46)
    for base in (1.0, 0.75):
        cd = MC_DRAG["mc_drag"](
            mach,
            diameter=2.5,
            length=12.0,
            nose_length=2.0,
            boattail_length=1.0 if base < 1 else 0.0,
            base_diameter=base,
        )
        assert np.all(cd["base"] > 0.0)
        assert np.all(cd["base"] <= 2.0 / (1.4 * mach**2) * base**2)


def test_mc_drag_friction_against_the_build_up_at_sea_level():
    """Same Reynolds number: equal subsonically, MC DRAG's milder compressibility above.

    MC DRAG's ``(1 + 0.21 M^2)^-0.32`` lowers the turbulent friction less than the
    build-up's Eckert reference temperature, so its friction is the higher one
    supersonically: friction is not why it reads the M-V lower.
    """
    from slv_mdao.aerodynamics.body_buildup import turbulent_skin_friction

    def theirs(re, mach):
        return 0.455 / np.log10(re) ** 2.58 * (1.0 + 0.21 * mach**2) ** -0.32

    re = MC_DRAG["SEA_LEVEL_RE_PER_M_PER_MACH"] * 0.6 * 30.0
    assert theirs(re, 0.6) == pytest.approx(float(turbulent_skin_friction(re, 0.6)), rel=0.03)
    for mach in (2.0, 4.0):
        re = MC_DRAG["SEA_LEVEL_RE_PER_M_PER_MACH"] * mach * 30.0
        assert theirs(re, mach) > float(turbulent_skin_friction(re, mach))


def test_second_method_reads_the_m_v_body_low_as_well():
    """docs/aerodynamics.md, "A second method": a clean M-V body is far below its curve."""
    mach = np.array([1.2, 1.4, 1.6, 1.8, 2.0, 2.5])
    pub = np.interp(mach, *published("M-V"))
    assert np.all(TOOL["mc_drag_body"]("M-V", mach) / pub - 1 < -0.15)
    v2_body, _ = TOOL["v2_body_and_fins"](mach)
    assert np.all(np.abs(TOOL["mc_drag_body"]("V-2", mach) / v2_body - 1) <= 0.10)
