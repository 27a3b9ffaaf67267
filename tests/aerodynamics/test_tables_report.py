"""Tests of the text/plot summaries of the aerodynamic tables."""

import numpy as np
import pytest

from slv_mdao.aerodynamics.body_buildup import launcher_aero_tables
from slv_mdao.aerodynamics.grids import CONFIGURATIONS, DEFAULT_ALPHA_DEG, DEFAULT_MACH
from slv_mdao.aerodynamics.tables_report import format_tables, plot_tables

GEOMETRY = {
    "nose_length": 2.0,
    "fairing_diameter": 1.4,
    "fairing_cylinder_length": 1.5,
    "stage3_diameter": 1.4,
    "stage3_section_length": 2.5,
    "stage2_diameter": 1.39,
    "stage2_section_length": 3.5,
    "stage1_diameter": 1.39,
    "stage1_section_length": 6.0,
    "payload_section_length": 1.2,
}


@pytest.fixture(scope="module")
def tables():
    cd, cl, s_ref = launcher_aero_tables(DEFAULT_MACH, DEFAULT_ALPHA_DEG, **GEOMETRY)
    return DEFAULT_MACH, DEFAULT_ALPHA_DEG, cd, cl, s_ref


def test_format_tables_reads_back_the_table(tables):
    mach, alpha, cd, cl, s_ref = tables
    text = format_tables(*tables)
    for name in CONFIGURATIONS:
        assert name in text
    # the M = 2.00 row of configuration 0 carries CD0 off/on and CL(-4), CL(-8) of the grid
    i_m = int(np.argmin(np.abs(mach - 2.0)))
    i0, i4, i8 = (int(np.argmin(np.abs(alpha - a))) for a in (0.0, -4.0, -8.0))
    block = text.split("configuration 1")[0]
    row = next(ln for ln in block.splitlines() if ln.strip().startswith("2.00"))
    values = [float(v) for v in row.split()[1:]]
    expected = [cd[0, 0, i_m, i0], cd[0, 1, i_m, i0], cl[0, i_m, i4], cl[0, i_m, i8]]
    assert values == pytest.approx(expected, abs=1e-4)
    assert f"{s_ref[2]:.4f}" in text


def test_plot_tables_has_drag_and_lift_panels(tables):
    fig = plot_tables(*tables)
    ax_d, ax_l = fig.axes
    assert len(ax_d.lines) == 2 * len(CONFIGURATIONS)  # power off and on
    assert len(ax_l.lines) == 3 * len(CONFIGURATIONS)  # three alphas
    assert np.all(ax_l.lines[0].get_ydata() < 0.0)  # negative alpha, negative lift
