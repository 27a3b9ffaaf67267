"""The 3-D kernel over the rotating Earth against physics: inertial invariants of free
flight, the lift-off speed of the rotating pad, the plane of a due-east launch, the 2-D
kernel as the non-rotating equatorial limit, and the rotation's speed gain."""

import numpy as np
import pytest

from slv_mdao.data.earth import MU_EARTH, OMEGA_EARTH, R_EARTH
from slv_mdao.data.guidance import GUIDANCE_DEFAULTS
from slv_mdao.testing import table6_inputs
from slv_mdao.trajectory.kernel import GRAVITY_CODES, simulate
from slv_mdao.trajectory.kernel3d import OUTPUT_NAMES_3D, coast, simulate3d
from slv_mdao.trajectory.orbit import orbit_plane


def _inertial_cartesian(states, times, omega):
    """Inertial position and velocity (m, m/s) of kernel states (rows V, gamma, h, sigma, m,
    phi, lambda, A), the inertial frame being the Earth-fixed one at t = 0."""
    v, gam, h, _s, _m, lat, lon, az = states.T
    r = R_EARTH + h
    lon_i = lon + omega * times
    up = np.stack([np.cos(lat) * np.cos(lon_i), np.cos(lat) * np.sin(lon_i), np.sin(lat)], 1)
    east = np.stack([-np.sin(lon_i), np.cos(lon_i), np.zeros_like(lat)], 1)
    north = np.stack([-np.sin(lat) * np.cos(lon_i), -np.sin(lat) * np.sin(lon_i), np.cos(lat)], 1)
    vu = v * np.sin(gam)
    ve = v * np.cos(gam) * np.sin(az) + omega * r * np.cos(lat)
    vn = v * np.cos(gam) * np.cos(az)
    pos = r[:, None] * up
    vel = vu[:, None] * up + ve[:, None] * east + vn[:, None] * north
    return pos, vel


def _x0(v=3000.0, gam=30.0, h=200e3, lat=30.0, lon=20.0, az=40.0):
    return np.array(
        [v, np.radians(gam), h, 0.0, 1000.0, np.radians(lat), np.radians(lon), np.radians(az)]
    )


@pytest.mark.parametrize("omega", [0.0, OMEGA_EARTH])
def test_free_flight_without_gravity_is_a_straight_line(omega):
    # no gravity, thrust or air: the inertial path is r0 + v0 t, whatever the frame's rotation
    duration, n = 300.0, 3000
    states = coast(_x0(), duration, n, omega, GRAVITY_CODES["none"], False)
    t = np.linspace(0.0, duration, n + 1)
    pos, vel = _inertial_cartesian(states, t, omega)
    line = pos[0] + np.outer(t, vel[0])
    dev = np.linalg.norm(pos - line, axis=1).max()
    assert dev / np.linalg.norm(pos[0]) < 1e-9
    assert np.abs(vel - vel[0]).max() / np.linalg.norm(vel[0]) < 1e-9


@pytest.mark.parametrize("omega", [0.0, OMEGA_EARTH])
def test_inverse_square_coast_keeps_energy_and_angular_momentum(omega):
    # vacuum Kepler coast: specific energy and the angular-momentum vector are invariants
    duration, n = 1500.0, 15000
    states = coast(
        _x0(v=7000.0, gam=5.0), duration, n, omega, GRAVITY_CODES["inverse_square"], False
    )
    t = np.linspace(0.0, duration, n + 1)
    pos, vel = _inertial_cartesian(states, t, omega)
    energy = 0.5 * np.sum(vel**2, 1) - MU_EARTH / np.linalg.norm(pos, axis=1)
    hvec = np.cross(pos, vel)
    assert np.abs(energy / energy[0] - 1.0).max() < 1e-9
    assert np.linalg.norm(hvec - hvec[0], axis=1).max() / np.linalg.norm(hvec[0]) < 1e-9


def test_j2_coast_keeps_energy_and_polar_angular_momentum():
    # J2 is a conservative, axially symmetric field: energy (with the J2 potential) and the
    # polar component of the angular momentum are invariants; the node regresses
    duration, n = 1500.0, 15000
    states = coast(_x0(v=7000.0, gam=5.0), duration, n, OMEGA_EARTH, 0, True)
    t = np.linspace(0.0, duration, n + 1)
    pos, vel = _inertial_cartesian(states, t, OMEGA_EARTH)
    from slv_mdao.data.earth import J2_EARTH, R_EQUATOR

    r = np.linalg.norm(pos, axis=1)
    s = pos[:, 2] / r
    pot = -MU_EARTH / r * (1.0 - J2_EARTH * (R_EQUATOR / r) ** 2 * (3.0 * s * s - 1.0) / 2.0)
    energy = 0.5 * np.sum(vel**2, 1) + pot
    hz = np.cross(pos, vel)[:, 2]
    assert np.abs(energy / energy[0] - 1.0).max() < 1e-9
    assert np.abs(hz / hz[0] - 1.0).max() < 1e-9


@pytest.mark.parametrize("lat", [0.0, -2.3, 34.7])
def test_liftoff_inertial_speed_is_that_of_the_rotating_pad(lat):
    out, ts = simulate3d(table6_inputs(), latitude=lat, azimuth=90.0, record=True)
    expect = OMEGA_EARTH * R_EARTH * np.cos(np.radians(lat))
    assert out["liftoff_inertial_velocity"] == pytest.approx(expect, rel=1e-9)
    assert ts["inertial_velocity"][0] == pytest.approx(expect, rel=1e-9)
    assert ts["inertial_azimuth"][0] == pytest.approx(90.0, abs=1e-9)


@pytest.mark.parametrize("lat", [-2.3, 28.5, 51.6])
def test_due_east_launch_reaches_the_site_latitude_as_inclination(lat):
    # the inertial velocity of a due-east launch points east at the site: the orbit's
    # highest latitude is the site's, i = |phi| (thrust kept in the launch plane)
    out, _ = simulate3d(table6_inputs(), latitude=lat, longitude=-44.4, azimuth=90.0)
    assert out["status"] == 0
    inc = orbit_plane(
        out["final_latitude"], out["final_inertial_azimuth"], out["final_inertial_longitude"]
    )["inclination"]
    assert abs(inc - abs(lat)) < 0.01


#: closed-loop guidance of the upper stages, aimed at 600 km
CLOSED = {"mode": "closed_loop", "target_altitude": 600.0e3}


@pytest.mark.parametrize(
    "kick, guidance, rtol, atol",
    [("level", None, 1e-9, 1e-9), ("zero_alpha", None, 1e-9, 1e-9), ("level", CLOSED, 1e-7, 1e-6)],
)
def test_non_rotating_equatorial_in_plane_flight_is_the_2d_kernel(kick, guidance, rtol, atol):
    # guided too: with omega = 0 the inertial state is the relative one, so the guided
    # laws, the event of the stage-3 ignition and the flight are those of the 2-D kernel
    # (to the rounding of the inertial speed and flight-path angle they are computed from)
    inp = table6_inputs()
    out2, ts2 = simulate(inp, kick_steering=kick, record=True, guidance=guidance)
    out3, ts3 = simulate3d(
        inp, latitude=0.0, longitude=0.0, azimuth=90.0, rotation=False, kick_steering=kick,
        record=True, guidance=guidance,
    )  # fmt: skip
    for name, val in out2.items():
        assert out3[name] == pytest.approx(val, rel=rtol, abs=atol), name
    for name, col in ts2.items():
        np.testing.assert_allclose(ts3[name], col, rtol=rtol, atol=atol, err_msg=name)
    assert abs(out3["final_latitude"]) < 1e-9
    if guidance is not None:  # the guidance acts
        open2, _ = simulate(inp)
        assert abs(out2["final_altitude"] - open2["final_altitude"]) > 1e3


def _losses(ts, lat0=0.0, az0=90.0, omega=OMEGA_EARTH):
    """Inertial speed balance of a flight from its time series (trapezoid rule per phase).

    ``d|V_I|/dt = (T d.v_I - D v_R.v_I) / m - g sin(gamma_I)``, with ``d`` the thrust
    direction and ``v_R``, ``v_I`` the unit relative and inertial velocities. ``d`` is the
    relative velocity turned by alpha in its vertical plane, projected (after the
    pitch-over) on the launch plane of a site at (``lat0``, longitude 0) and azimuth
    ``az0``, built here independently of the kernel. Returns (ideal = int T/m dt,
    losses = int [T (1 - d.v_I) + D v_R.v_I] / m + g sin(gamma_I) dt).
    """
    deg = np.pi / 180.0
    gam, az, alpha = ts["gamma"] * deg, ts["azimuth"] * deg, ts["alpha"] * deg
    gi, ai = ts["inertial_flight_path_angle"] * deg, ts["inertial_azimuth"] * deg
    vr = np.stack([np.sin(gam), np.cos(gam) * np.sin(az), np.cos(gam) * np.cos(az)], 1)
    ng = np.stack([np.cos(gam), -np.sin(gam) * np.sin(az), -np.sin(gam) * np.cos(az)], 1)
    vi = np.stack([np.sin(gi), np.cos(gi) * np.sin(ai), np.cos(gi) * np.cos(ai)], 1)
    d = np.cos(alpha)[:, None] * vr + np.sin(alpha)[:, None] * ng
    # the launch plane's inertial normal: r_site x (horizontal unit vector of az0)
    la, a0 = np.radians(lat0), np.radians(az0)
    up0 = np.array([np.cos(la), 0.0, np.sin(la)])
    u0 = np.sin(a0) * np.array([0.0, 1.0, 0.0]) + np.cos(a0) * np.array(
        [-np.sin(la), 0.0, np.cos(la)]
    )
    n = np.cross(up0, u0)
    n /= np.linalg.norm(n)
    lat = ts["latitude"] * deg
    lon = ts["longitude"] * deg + omega * ts["t"]
    up = np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], 1)
    east = np.stack([-np.sin(lon), np.cos(lon), np.zeros_like(lon)], 1)
    north = np.cross(up, east)
    nl = np.stack([up @ n, east @ n, north @ n], 1)
    dp = d - np.sum(d * nl, 1)[:, None] * nl
    dp /= np.linalg.norm(dp, axis=1)[:, None]
    d = np.where((ts["phase"] <= 1)[:, None], d, dp)  # heading held through the pitch-over
    g = MU_EARTH / (R_EARTH + ts["h"]) ** 2
    m = ts["mass"]
    ideal_rate = ts["thrust"] / m
    loss_rate = (
        ts["thrust"] * (1.0 - np.sum(d * vi, 1)) + ts["drag"] * np.sum(vr * vi, 1)
    ) / m + g * np.sin(gi)
    ideal = loss = 0.0
    for ph in range(7):
        sel = ts["phase"] == ph
        ideal += np.trapezoid(ideal_rate[sel], ts["t"][sel])
        loss += np.trapezoid(loss_rate[sel], ts["t"][sel])
    return ideal, loss


FINE = (60, 400, 600, 40, 600, 400, 400)  # fine steps: the quadrature of the balance


@pytest.mark.parametrize("lat, az", [(0.0, 90.0), (34.7, 191.53), (5.2, 356.5), (-2.3, 45.0)])
def test_inertial_speed_follows_the_inertial_balance(lat, az):
    # the kernel integrates relative-frame equations; the inertial speed it reports must
    # obey the inertial-frame balance of thrust, drag and gravity
    out, ts = simulate3d(table6_inputs(), latitude=lat, azimuth=az, steps=FINE, record=True)
    ideal, loss = _losses(ts, lat, az)
    gain = out["final_velocity"] - ts["inertial_velocity"][0]
    assert gain == pytest.approx(ideal - loss, abs=1.0)


def test_eastward_equatorial_rotation_gain_is_omega_r_less_the_change_of_losses():
    inp = table6_inputs()
    res = {}
    for rot in (False, True):
        out, ts = simulate3d(inp, azimuth=90.0, rotation=rot, steps=FINE, record=True)
        ideal, loss = _losses(ts, omega=OMEGA_EARTH if rot else 0.0)
        gain = out["final_velocity"] - ts["inertial_velocity"][0]
        assert gain == pytest.approx(ideal - loss, abs=1.0)
        res[rot] = (out["final_velocity"], ideal, loss)
    dv = res[True][0] - res[False][0]
    predicted = (
        OMEGA_EARTH * R_EARTH + (res[True][1] - res[False][1]) - (res[True][2] - res[False][2])
    )
    assert dv == pytest.approx(predicted, abs=2.0)
    # the gain is well below omega R here: the same burn flown faster climbs higher
    assert dv < OMEGA_EARTH * R_EARTH


def test_outputs_finite_on_a_design_that_cannot_fly():
    out, _ = simulate3d(table6_inputs(stage1_thrust=1e5), latitude=34.7, azimuth=192.0)
    assert int(out["status"]) & 1
    assert all(np.isfinite(out[n]) for n in OUTPUT_NAMES_3D)


@pytest.mark.parametrize("lat, inc, direction", [(34.7, 97.76, "south"), (5.2, 90.0, "north")])
def test_without_rotation_the_inertial_azimuth_formula_reaches_the_inclination(lat, inc, direction):
    # non-rotating Earth: the launch plane is the orbit plane, sin(beta) = cos(i) / cos(phi)
    from slv_mdao.data.earth import inertial_launch_azimuth

    az = inertial_launch_azimuth(lat, inc, direction) % 360.0
    out, _ = simulate3d(table6_inputs(), latitude=lat, azimuth=az, rotation=False)
    got = orbit_plane(
        out["final_latitude"], out["final_inertial_azimuth"], out["final_inertial_longitude"]
    )["inclination"]
    assert abs(got - inc) < 0.01


def _inclination(out):
    return orbit_plane(
        out["final_latitude"], out["final_inertial_azimuth"], out["final_inertial_longitude"]
    )["inclination"]


@pytest.mark.parametrize("lat", [70.0, 75.0, 80.0, 85.0, 88.0, 89.0, -85.0])
def test_a_flight_near_a_pole_is_lost_or_accurate_never_wrong(lat):
    # toward the pole (north from the north, south from the south): the state (latitude,
    # longitude, heading) is singular there. Either the flight keeps its accuracy (the same
    # flight with 20 times the steps) or it is lost (ST_POLE, frozen on the ground); never
    # a latitude beyond 90 deg, a non-finite output or an exception.
    from slv_mdao.trajectory.kernel import DEFAULT_STEPS
    from slv_mdao.trajectory.kernel3d import POLE_MARGIN_DEG, ST_POLE

    az = 0.0 if lat > 0 else 180.0
    out, ts = simulate3d(table6_inputs(), latitude=lat, azimuth=az, record=True)
    assert all(np.isfinite(out[n]) for n in OUTPUT_NAMES_3D)
    assert np.all(np.abs(ts["latitude"]) <= 90.0)
    status = int(out["status"])
    if status & ST_POLE:
        assert out["final_altitude"] == 0.0 and out["final_relative_velocity"] == 0.0
        # lost at the first node past the margin, not before
        assert np.abs(ts["latitude"]).max() > 90.0 - POLE_MARGIN_DEG
    else:
        assert status == 0
        assert np.abs(ts["latitude"]).max() <= 90.0 - POLE_MARGIN_DEG
        fine, _ = simulate3d(
            table6_inputs(), latitude=lat, azimuth=az, steps=tuple(20 * s for s in DEFAULT_STEPS)
        )
        assert abs(_inclination(out) - _inclination(fine)) < 1e-3
        assert abs(out["final_velocity"] - fine["final_velocity"]) < 0.05


def test_the_pole_guard_separates_the_measured_cases():
    # 70 deg N due north passes 0.73 deg from the pole (accurate), 75 deg N 0.45 deg (lost)
    from slv_mdao.trajectory.kernel3d import ST_POLE

    near = [simulate3d(table6_inputs(), latitude=lat, azimuth=0.0)[0] for lat in (70.0, 75.0)]
    assert int(near[0]["status"]) == 0
    assert int(near[1]["status"]) & ST_POLE


@pytest.mark.parametrize(
    "lat, inc, direction",
    [(34.7, 97.76, "south"), (5.2, 90.0, "north"), (28.5, 51.6, "north"), (60.0, 97.76, "north")],
)
def test_the_corrected_azimuth_reaches_the_target_inclination(lat, inc, direction):
    # the formula alone misses by up to 0.6 deg (open-loop ascent across 10-20 deg of
    # latitude); one correction on the flight brings the miss below 0.5 % of that
    from slv_mdao.data.earth import circular_speed, launch_azimuth
    from slv_mdao.trajectory.kernel3d import simulate3d_to_inclination

    v = circular_speed(600e3)
    az0 = launch_azimuth(lat, inc, v, direction)
    raw, _ = simulate3d(table6_inputs(), latitude=lat, azimuth=az0)
    miss = abs(_inclination(raw) - inc)
    out, _ = simulate3d_to_inclination(
        table6_inputs(), inclination=inc, orbit_speed=v, direction=direction, latitude=lat
    )
    assert miss > 0.1
    assert abs(_inclination(out) - inc) < 5e-3 * miss
    assert out["launch_azimuth"] != pytest.approx(az0, abs=0.05)
    # one correction is the default: the flight is a smooth function of the design
    again, _ = simulate3d(table6_inputs(), latitude=lat, azimuth=out["launch_azimuth"])
    assert again["final_velocity"] == out["final_velocity"]


def test_the_lowest_inclination_is_flown_due_east_uncorrected():
    # i = |latitude|: due east, the minimum of i over the azimuth; nothing to correct
    from slv_mdao.data.earth import circular_speed
    from slv_mdao.trajectory.kernel3d import simulate3d_to_inclination

    out, _ = simulate3d_to_inclination(
        table6_inputs(), inclination=2.3, orbit_speed=circular_speed(600e3), latitude=-2.3
    )
    assert out["launch_azimuth"] == pytest.approx(90.0, abs=1e-9)
    east, _ = simulate3d(table6_inputs(), latitude=-2.3, azimuth=90.0)
    assert out["final_velocity"] == east["final_velocity"]


def test_a_lost_flight_is_not_corrected():
    # lift-off T/W < 1: the vehicle sinks, its plane says nothing about the azimuth
    from slv_mdao.data.earth import circular_speed, launch_azimuth
    from slv_mdao.trajectory.kernel3d import simulate3d_to_inclination

    v = circular_speed(600e3)
    heavy = table6_inputs(stage1_thrust=1e5)
    out, _ = simulate3d_to_inclination(
        heavy, inclination=97.76, orbit_speed=v, direction="south", latitude=34.7
    )
    assert int(out["status"]) & 1
    assert out["launch_azimuth"] == launch_azimuth(34.7, 97.76, v, "south")


def test_level_alpha_gives_the_projected_normal_thrust_asked_for():
    # random velocity directions and pitch planes: the angle of attack of the 'level' kick,
    # put through the projection on the plane, gives T_n = s T (the flight-path angle is
    # held), with |alpha| < 90 deg (thrust forward)
    from slv_mdao.trajectory.kernel3d import level_alpha, thrust_components

    rng = np.random.default_rng(7)
    for _ in range(500):
        gam = rng.uniform(-0.5, 0.5)
        az = rng.uniform(0.0, 2 * np.pi)
        # planes within 30 deg of containing the velocity (a launch plane seen by an ascent)
        cg, sg, cz, sz = np.cos(gam), np.sin(gam), np.cos(az), np.sin(az)
        v = np.array([sg, cg * sz, cg * cz])
        n_gam = np.array([cg, -sg * sz, -sg * cz])
        lat = np.array([0.0, cz, -sz])
        tilt, spin = rng.uniform(-0.5, 0.5, 2)
        normal = np.cos(tilt) * lat + np.sin(tilt) * (np.cos(spin) * v + np.sin(spin) * n_gam)
        normal /= np.linalg.norm(normal)
        s = rng.uniform(-0.3, 0.3)
        alpha, s_used = level_alpha(s, gam, az, *normal)
        assert s_used == s
        assert abs(alpha) < 0.5 * np.pi
        t_t, t_n, t_l = thrust_components(1.0, alpha, gam, az, *normal)
        assert t_n == pytest.approx(s, abs=1e-12)
        assert t_t > 0.0 and t_t**2 + t_n**2 + t_l**2 == pytest.approx(1.0)
    # no plane: the unprojected law
    assert level_alpha(0.2, 0.1, 1.0, 0.0, 0.0, 0.0)[0] == pytest.approx(np.arcsin(0.2))


@pytest.mark.parametrize("lat, az", [(34.7, 191.5), (5.2, 356.6), (28.5, 42.4), (-2.3, 45.0)])
def test_level_kick_holds_the_relative_flight_path_angle_off_the_launch_plane(lat, az):
    # SSO, polar, 51.6 deg and a 45 deg azimuth from the equator: the heading leaves the
    # launch plane, the thrust is projected on it, and the kick still holds gamma
    out, ts = simulate3d(table6_inputs(), latitude=lat, azimuth=az, record=True)
    assert int(out["status"]) == 0
    kick = ts["phase"] == 6
    gamma = ts["gamma"][kick]
    assert np.max(np.abs(gamma - gamma[0])) <= 1e-4
    # the kick steers (alpha of several degrees at ignition), it is not a coast
    assert np.max(np.abs(ts["alpha"][kick])) > 1.0


# --- a population of designs in one batch call ------------------------------------------


def _population(n: int = 5, seed: int = 5) -> tuple[dict[str, np.ndarray], list[dict]]:
    """``n`` Table 6 neighbours (design 1 cannot lift off, design 3 has a NaN mass)."""
    rng = np.random.default_rng(seed)
    base = table6_inputs()
    rows = []
    for i in range(n):
        row = {k: float(v) * (1.0 + 0.01 * rng.standard_normal()) for k, v in base.items()
               if np.ndim(v) == 0}  # fmt: skip
        row.update({k: base[k] for k in ("CD", "CL", "reference_area")})
        if i % 2 == 0:
            row["density_factor"] = 1.0 + 0.05 * rng.standard_normal()
        rows.append(row)
    rows[1]["stage1_thrust"] = 1.0e5
    rows[3]["stage2_gross_mass"] = float("nan")
    keys = set().union(*rows)
    batch = {k: np.array([r.get(k, 1.0) for r in rows]) for k in keys}
    return batch, rows


def _assert_rows_equal(out, ts, rows, single, **kwargs):
    from slv_mdao.trajectory.kernel import series_of
    from slv_mdao.trajectory.kernel3d import TIMESERIES_NAMES_3D

    for i, row in enumerate(rows):
        ref, series = single(row, **kwargs)
        assert {k: out[k][i] for k in ref} == ref, i
        if series is not None:
            mine = series_of(ts[i], row, TIMESERIES_NAMES_3D)
            for k in series:
                np.testing.assert_array_equal(mine[k], series[k], err_msg=f"{i} {k}")


@pytest.mark.parametrize("j2", [False, True])
def test_a_batch_flies_each_design_as_the_single_kernel_bit_for_bit(j2):
    from slv_mdao.trajectory.kernel3d import simulate3d_batch

    batch, rows = _population()
    site = {"latitude": 34.7, "longitude": -120.6, "site_altitude": 100.0, "j2": j2}
    out, ts = simulate3d_batch(batch, len(rows), azimuth=191.5, record=True, **site)
    _assert_rows_equal(out, ts, rows, simulate3d, azimuth=191.5, record=True, **site)
    assert int(out["status"][1]) & 1 and int(out["status"][3]) & 32
    # one azimuth per design
    azimuths = np.linspace(150.0, 200.0, len(rows))
    out, _ = simulate3d_batch(batch, len(rows), azimuth=azimuths, **site)
    for i, row in enumerate(rows):
        ref, _ = simulate3d(row, azimuth=azimuths[i], **site)
        assert {k: out[k][i] for k in ref} == ref, i


@pytest.mark.parametrize(
    "lat, inc, direction", [(34.7, 97.76, "south"), (-2.3, 2.3, "north"), (5.2, 90.0, "north")]
)
def test_a_batch_aims_each_design_at_the_inclination_as_one_flight(lat, inc, direction):
    # the corrected designs fly again together; the lost one (1, 3) and, at the lowest
    # inclination, every design keep their first flight, as one at a time
    from slv_mdao.data.earth import circular_speed
    from slv_mdao.trajectory.kernel3d import (
        simulate3d_to_inclination,
        simulate3d_to_inclination_batch,
    )

    batch, rows = _population()
    aim = {"inclination": inc, "orbit_speed": circular_speed(600e3), "direction": direction}
    aim.update(latitude=lat, longitude=-10.0, j2=True)
    out, ts = simulate3d_to_inclination_batch(batch, len(rows), record=True, **aim)
    _assert_rows_equal(out, ts, rows, simulate3d_to_inclination, record=True, **aim)
    assert set(out) == set(OUTPUT_NAMES_3D) | {"launch_azimuth"}


# --- closed-loop guidance over the rotating Earth ----------------------------------------


def test_guided_ignition_is_at_the_inertial_apogee_over_the_rotating_earth():
    # from Alcantara due east: the coast ends at the apogee of the flown state (zero
    # radial speed, in either frame), not after the design's coast time, and the kick
    # ends level
    inp = table6_inputs()
    site = {"latitude": -2.3, "longitude": -44.4, "azimuth": 90.0}
    out, ts = simulate3d(inp, guidance=CLOSED, record=True, **site)
    assert out["status"] == 0
    t, ph = ts["t"], ts["phase"]
    first6 = np.flatnonzero(ph == 6)[0]
    assert abs(ts["inertial_flight_path_angle"][first6]) < 0.05  # deg: at the apogee
    assert abs((t[first6] - t[ph == 5][0]) - inp["coast2_time"]) > 1.0
    assert abs(out["final_flight_path_angle"]) < 1e-3  # inertial, deg
    # the Table 6 vehicle, sized for the non-rotating Earth, has about 460 m/s to spare
    # here: the kick spends what its load limit lets it and ends at an apse in the
    # insertion band, the rest of the excess in the other apse (far less than open loop)
    open_out, _ = simulate3d(inp, **site)
    assert abs(out["final_altitude"] - 600e3) < 20e3
    assert out["max_normal_load_factor"] <= GUIDANCE_DEFAULTS["kick_normal_load"] * 1.01 + 0.05
    apogee = _apogee(out)
    assert 700e3 < apogee < _apogee(open_out) - 500e3


def _apogee(out):
    from slv_mdao.trajectory.orbit import injection_orbit

    orbit = injection_orbit(
        np.array([out["final_altitude"]]),
        np.array([out["final_velocity"]]),
        np.array([out["final_flight_path_angle"]]),
    )
    return float(orbit["apogee_altitude"][0])


@pytest.mark.parametrize("j2", [False, True])
def test_a_guided_batch_flies_each_design_as_the_single_kernel_bit_for_bit(j2):
    from slv_mdao.trajectory.kernel3d import simulate3d_batch

    batch, rows = _population()
    site = {"latitude": 34.7, "longitude": -120.6, "site_altitude": 100.0, "j2": j2}
    site["guidance"] = CLOSED
    out, ts = simulate3d_batch(batch, len(rows), azimuth=191.5, record=True, **site)
    _assert_rows_equal(out, ts, rows, simulate3d, azimuth=191.5, record=True, **site)
