"""Figures of a 3-D flight: the ground track and the inertial speed beside the relative one."""

import numpy as np
import pytest

from slv_mdao.case import load_case
from slv_mdao.data.earth import OMEGA_EARTH, R_EARTH
from slv_mdao.model.results import evaluate, timeseries_of
from slv_mdao.post.plots.flight import DATA_GID, plot_flight, plot_ground_track
from slv_mdao.testing import CASES_DIR


@pytest.fixture(scope="module")
def polar_flight():
    case = load_case(CASES_DIR / "polar_600km.toml")
    prob, _ = evaluate(case)
    return case, timeseries_of(prob)


def test_ground_track_follows_the_flight(polar_flight, tmp_path):
    case, ts = polar_flight
    fig = plot_ground_track(ts, title="polar")
    ax = fig.axes[0]
    track = [ln for ln in ax.get_lines() if ln.get_gid() == DATA_GID][0]
    np.testing.assert_allclose(track.get_ydata(), ts["latitude"])
    site = [ln for ln in ax.get_lines() if ln.get_gid() == "site"][0]
    assert site.get_ydata()[0] == pytest.approx(case.site["latitude"])
    assert site.get_xdata()[0] == pytest.approx(case.site["longitude"])
    # a northward polar launch: the latitude grows along the track
    assert ts["latitude"][-1] > case.site["latitude"] + 5.0
    fig.savefig(tmp_path / "track.png")
    assert (tmp_path / "track.png").stat().st_size > 1000


def test_velocity_panel_shows_inertial_and_relative_speed(polar_flight):
    case, ts = polar_flight
    fig = plot_flight(ts, case.constraints)
    ax = fig.axes[1]
    labels = {ln.get_label(): ln for ln in ax.get_lines() if ln.get_gid() == DATA_GID}
    assert set(labels) >= {"relative V", "inertial V_I"}
    vi = labels["inertial V_I"].get_ydata()
    assert vi[0] == pytest.approx(OMEGA_EARTH * R_EARTH * np.cos(np.radians(5.2)), rel=1e-9)
    np.testing.assert_allclose(labels["relative V"].get_ydata(), ts["V"])
