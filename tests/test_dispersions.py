"""Tests of the Monte Carlo dispersion analysis (``slv-mdao dispersions``)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from slv_mdao.data.dispersions import DISPERSIONS, default_sigmas
from slv_mdao.optimization.dispersions import (
    FlightSampler,
    accuracy_band_hits,
    problem_at,
    read_samples,
    run_dispersions,
    sample_inputs,
    wilson_interval,
)
from slv_mdao.post.plots.dispersions import FIGURES
from slv_mdao.testing import infeasible_run_of, write_run_of

GOLDEN = Path(__file__).parent / "golden" / "certified_optimum.json"
ZERO = dict.fromkeys(default_sigmas(), 0.0)


def _run_folder(folder: Path, case) -> Path:
    """A run folder of the certified optimum: its case.toml and a result.json."""
    return write_run_of(folder, case, json.loads(GOLDEN.read_text())["design"])


@pytest.fixture(scope="module")
def certified(paper_case):
    """The certified optimum's problem (run once) and its sampler."""
    design = json.loads(GOLDEN.read_text())["design"]
    prob = problem_at(paper_case, design)
    return prob, FlightSampler(prob, paper_case)


def test_zero_sigmas_reproduce_the_nominal_flight_exactly(paper_case, tmp_path, certified):
    prob, sampler = certified
    folder = _run_folder(tmp_path / "run", paper_case)
    summary = run_dispersions(folder, samples=6, seed=3, sigmas=ZERO)
    rows = read_samples(folder / "dispersions" / "samples.csv")
    assert len(rows["sample"]) == 6
    for d in DISPERSIONS:  # every input at its nominal value, exactly
        assert np.all(rows[d.input] == d.nominal)
    names = [*sampler.flight_outputs, "perigee_altitude", "apogee_altitude", "eccentricity"]
    names += list(paper_case.constraint_names)
    for name in names:
        nominal = float(np.ravel(prob.get_val(name))[0])
        assert np.all(rows[name] == nominal), name  # bit for bit, not approximately
        assert summary["nominal"][name] == nominal
    assert summary["probability_injection_targets"] == 1.0  # the nominal optimum is feasible
    # ... and its 615 x 682 km orbit is outside its own band (other apse 600 +- 50 km): said
    assert summary["nominal_within_accuracy_band"] is False
    assert summary["probability_within_accuracy_band"] == 0.0
    assert summary["probability_safe_orbit"] == 1.0  # a perigee above 200 km
    assert summary["injection"]["perigee_altitude_m"]["std"] == 0.0


def test_a_sample_is_the_full_model_with_the_same_inputs(paper_case, certified):
    """The sampler's flight, orbit and constraints equal a full model run (set_val)."""
    _, sampler = certified
    row = sample_inputs(default_sigmas(), 3, seed=11)[2]
    res = sampler.fly(row)
    prob = problem_at(paper_case, json.loads(GOLDEN.read_text())["design"])
    for d, v in zip(DISPERSIONS, row, strict=True):
        prob.set_val(d.input, v)
    prob.run_model()
    for name in [*sampler.flight_outputs, "perigee_altitude", "apogee_altitude"] + list(
        paper_case.constraint_names
    ):
        assert res[name] == pytest.approx(float(np.ravel(prob.get_val(name))[0]), rel=1e-12)
    assert (
        res["final_altitude"]
        != sampler.fly(np.array([d.nominal for d in DISPERSIONS]))["final_altitude"]
    )


def test_each_dispersion_moves_the_flight(certified):
    """No dispersion input is dead: one 3-sigma shift of each changes the flight."""
    _, sampler = certified
    nominal = np.array([d.nominal for d in DISPERSIONS])
    base = sampler.fly(nominal)
    for j, d in enumerate(DISPERSIONS):
        if d.kind == "navigation":  # guided flights only (tests/trajectory/test_guidance.py)
            continue
        row = nominal.copy()
        row[j] += 3 * d.default_sigma
        res = sampler.fly(row)
        moved = [
            k
            for k in ("final_altitude", "final_velocity", "max_dynamic_pressure")
            if res[k] != base[k]
        ]
        assert moved, d.input


def test_density_factor_scales_the_dynamic_pressure_and_the_forces(certified):
    """A density bias equals the same bias of CD and CL for the path, and scales q."""
    _, sampler = certified
    nominal = np.array([d.nominal for d in DISPERSIONS])
    col = {d.input: j for j, d in enumerate(DISPERSIONS)}
    a = nominal.copy()
    a[col["density_factor"]] = 1.1
    b = nominal.copy()
    b[col["drag_coefficient_factor"]] = 1.1
    b[col["lift_slope_factor"]] = 1.1
    ra, rb = sampler.fly(a), sampler.fly(b)
    assert ra["final_velocity"] == pytest.approx(rb["final_velocity"], rel=1e-12)
    assert ra["max_dynamic_pressure"] == pytest.approx(1.1 * rb["max_dynamic_pressure"], rel=1e-12)


def test_samples_are_seeded_and_nested():
    a = sample_inputs(default_sigmas(), 50, seed=4)
    assert np.array_equal(a, sample_inputs(default_sigmas(), 50, seed=4))
    assert not np.array_equal(a, sample_inputs(default_sigmas(), 50, seed=5))
    assert np.array_equal(a[:20], sample_inputs(default_sigmas(), 20, seed=4))
    # every column standard normal in its sigma (the navigation errors given a sigma here)
    sigmas = {**default_sigmas(), "navigation_velocity": 2.0, "navigation_altitude": 300.0}
    sigmas["navigation_flight_path_angle"] = 0.05
    sig = np.array([sigmas[d.key] for d in DISPERSIONS])
    z = (sample_inputs(sigmas, 20000, seed=1) - [d.nominal for d in DISPERSIONS]) / sig
    np.testing.assert_allclose(z.std(axis=0), 1.0, atol=0.02)
    np.testing.assert_allclose(z.mean(axis=0), 0.0, atol=0.03)
    # the navigation errors have a stream of their own: the other columns of a seed's
    # samples are the same with or without them, and theirs are nested too
    nav = [j for j, d in enumerate(DISPERSIONS) if d.kind == "navigation"]
    rest = [j for j in range(len(DISPERSIONS)) if j not in nav]
    with_nav = sample_inputs(sigmas, 50, seed=4)
    assert np.array_equal(with_nav[:, rest], a[:, rest]) and np.all(a[:, nav] == 0.0)
    assert np.array_equal(with_nav[:20], sample_inputs(sigmas, 20, seed=4))


def _normal_cdf(x: float) -> float:
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def test_probability_converges_like_one_over_sqrt_n():
    """A linear margin of one normal factor: P = Phi(a); the error shrinks as 1/sqrt(N)."""
    sigma = 0.01
    a = 0.7
    p = _normal_cdf(a)
    j = [d.key for d in DISPERSIONS].index("stage3_isp")
    sig = dict(ZERO, stage3_isp=sigma)
    rms = {}
    for n in (100, 1000, 10000):
        err = []
        for seed in range(60):
            f = sample_inputs(sig, n, seed)[:, j]
            hits = int(np.sum(f - 1.0 <= a * sigma))  # margin linear in the factor
            lo, hi = wilson_interval(hits, n, z=3.89)  # 99.99 %
            assert lo <= p <= hi, (n, seed)
            err.append(hits / n - p)
        rms[n] = float(np.sqrt(np.mean(np.square(err))))
        # the binomial standard error sqrt(p (1 - p) / N), within the spread of 60 seeds
        assert rms[n] == pytest.approx(math.sqrt(p * (1 - p) / n), rel=0.3)
    assert rms[100] / rms[10000] == pytest.approx(10.0, rel=0.4)


def test_flown_probability_matches_the_analytic_one(certified):
    """Through the flights: only stage 1's Isp dispersed, the lift-off T/W is linear in it,
    so P(T/W >= c) is a normal CDF, which the flown estimate meets within its interval."""
    _, sampler = certified
    sigma = 0.01
    j = [d.key for d in DISPERSIONS].index("stage1_isp")
    nominal_tw = sampler.fly(np.array([d.nominal for d in DISPERSIONS]))["liftoff_thrust_to_weight"]
    values = sample_inputs(dict(ZERO, stage1_isp=sigma), 400, seed=2)
    tw = np.array([sampler.fly(r)["liftoff_thrust_to_weight"] for r in values])
    # T/W = (T f - p0 A_e) / (m0 g0): linear in f; its slope from two exact flights
    f1 = np.array([d.nominal for d in DISPERSIONS])
    f1[j] = 1.01
    slope = (sampler.fly(f1)["liftoff_thrust_to_weight"] - nominal_tw) / 0.01
    np.testing.assert_allclose(tw, nominal_tw + slope * (values[:, j] - 1.0), rtol=1e-12)
    c = nominal_tw + 0.5 * sigma * slope  # half a sigma above nominal
    p = 1.0 - _normal_cdf(0.5)
    hits = int(np.sum(tw >= c))
    lo, hi = wilson_interval(hits, len(tw), z=3.29)
    assert lo <= p <= hi


def test_a_failed_flight_is_a_sample_not_a_crash(certified, monkeypatch):
    _, sampler = certified

    def boom(inputs, outputs):
        raise FloatingPointError("kernel blew up")

    monkeypatch.setattr(sampler.flight, "compute", boom)
    res = sampler.fly(np.array([d.nominal for d in DISPERSIONS]))
    assert res["orbit"] == 0
    assert "kernel blew up" in res["error"]
    assert math.isnan(res["final_altitude"])


def test_cli_writes_summary_samples_and_figures(paper_case, tmp_path, capsys):
    from slv_mdao.cli.main import main

    folder = _run_folder(tmp_path / "run", paper_case)
    assert main(["dispersions", str(folder), "--samples", "40", "--seed", "7", "--quiet"]) == 0
    out = capsys.readouterr().out
    summary = json.loads((folder / "dispersions.json").read_text())
    band = summary["probability_within_accuracy_band"]
    assert f"P(within the accuracy band) = {band:.4f}" in out
    assert f"P(safe orbit, perigee >= 200 km) = {summary['probability_safe_orbit']:.4f}" in out
    assert "P(orbit)" not in out  # no "orbit" that counts a far-off ellipse as reached
    assert "the NOMINAL design is outside its own accuracy band" in out
    assert summary["samples"] == 40 and summary["seed"] == 7
    rows = read_samples(folder / "dispersions" / "samples.csv")
    assert len(rows["sample"]) == 40
    assert summary["probability_injection_targets"] == pytest.approx(np.mean(rows["orbit"]))
    safe = (rows["status"] == 0) & (rows["perigee_altitude"] >= 200e3)
    assert summary["probability_safe_orbit"] == pytest.approx(np.mean(safe))
    for name, p in summary["probability_of_exceedance"].items():
        assert p == pytest.approx(np.mean(~(rows[name] <= 1e-6)))
    assert summary["injection"]["apogee_altitude_m"]["three_sigma"] == pytest.approx(
        3 * np.std(rows["apogee_altitude"], ddof=1)
    )
    for name in FIGURES:
        assert (folder / "dispersions" / name).stat().st_size > 1000
    # the same seed gives the same samples (reproducible), and they are kept on --overwrite
    first = (folder / "dispersions" / "samples.csv").read_text()
    assert (
        main(
            ["dispersions", str(folder), "--samples", "40", "--seed", "7", "--quiet", "--overwrite"]
        )
        == 0
    )
    assert (folder / "dispersions" / "samples.csv").read_text() == first


def test_bad_input_is_refused(paper_case, tmp_path, refused):
    folder = _run_folder(tmp_path / "run", paper_case)
    refused(["dispersions", str(tmp_path / "nope")], "run_dir", "no such path")
    refused(
        ["dispersions", str(folder), "--samples", "0"],
        "--samples",
        "0",
        absent=[folder / "dispersions.json"],
    )
    refused(["dispersions", str(folder), "--samples", "x"], "--samples", "'x'")
    refused(
        ["dispersions", str(folder), "--seed", "-1"],
        "--seed",
        "-1",
        absent=[folder / "dispersions.json", folder / "dispersions"],
    )
    (folder / "result.json").write_text(json.dumps({"best": None}))
    refused(
        ["dispersions", str(folder)], "best", "no feasible design", absent=[folder / "dispersions"]
    )
    empty = tmp_path / "empty"
    empty.mkdir()
    refused(["dispersions", str(empty)], "run_dir", "holds no case.toml")


def test_an_earlier_analysis_is_not_replaced_silently(paper_case, tmp_path, refused):
    folder = _run_folder(tmp_path / "run", paper_case)
    run_dispersions(folder, samples=3, seed=1)
    refused(
        ["dispersions", str(folder), "--samples", "3"], "run_dir", "--overwrite", untouched=[folder]
    )


@pytest.mark.parametrize(
    ("table", "needles"),
    [
        ("density = -0.1", ("dispersions.density", "-0.1")),
        ("density = 0.5", ("dispersions.density", "0.5")),
        ("coast2_time = 9.0", ("dispersions.coast2_time", "9.0")),
        ("dnesity = 0.1", ("dispersions.dnesity", "did you mean 'density'")),
        ('stage1_isp = "1 %"', ("dispersions.stage1_isp", "number")),
    ],
)
def test_bad_dispersions_table_is_refused(paper_case_path, tmp_path, refused, table, needles):
    case = tmp_path / "case.toml"
    case.write_text(Path(paper_case_path).read_text() + f"\n[dispersions]\n{table}\n")
    refused(["evaluate", str(case)], *needles)


def test_dispersions_table_sets_the_sigmas(paper_case_path, tmp_path):
    from slv_mdao.case import load_case

    case = tmp_path / "case.toml"
    case.write_text(Path(paper_case_path).read_text() + "\n[dispersions]\ndensity = 0.1\n")
    c = load_case(case)
    assert c.dispersions["density"] == 0.1
    assert c.dispersions["stage1_isp"] == default_sigmas()["stage1_isp"]
    # the effective case of a run folder keeps the table
    assert load_case_from_text(c.to_toml(), tmp_path).dispersions == c.dispersions


def load_case_from_text(text: str, folder: Path):
    from slv_mdao.case import load_case

    path = folder / "again.toml"
    path.write_text(text)
    return load_case(path)


def test_a_3d_flight_reports_the_inclination(tmp_path, monkeypatch):
    """Over the rotating Earth the orbit plane is dispersed too; zero sigmas: the nominal."""
    from slv_mdao.case import load_case
    from slv_mdao.testing import PAPER_CASE

    case = load_case(PAPER_CASE.parent / "sso_600km_midlatitude.toml")
    design = {slot: case.initial_motors[slot] for slot in ("stage1_motor", "stage2_motor")}
    design.update({name: var.initial for name, var in case.variables.items()})
    folder = infeasible_run_of(tmp_path / "run", case, design, monkeypatch)  # the initial design
    zero = run_dispersions(folder, samples=3, seed=1, sigmas=ZERO)
    prob = problem_at(case, design)
    for name in ("inclination", "raan", "final_latitude", "i1_inclination"):
        assert zero["nominal"][name] == float(np.ravel(prob.get_val(name))[0]), name
    assert zero["injection"]["inclination_deg"]["std"] == 0.0
    summary = run_dispersions(folder, samples=30, seed=1, overwrite=True)
    inc = summary["injection"]["inclination_deg"]
    assert inc["n"] == 30 and inc["std"] > 0.0
    assert inc["three_sigma"] == pytest.approx(3 * inc["std"])
    assert "i1_inclination" in summary["probability_of_exceedance"]
    assert "i1_inclination" in summary["orbit_constraints"]
    # each body's footprint: zero sigmas, a point at the nominal impact; dispersed, an ellipse
    for body in ("stage1", "stage2", "fairing"):
        fp0 = zero["footprints"][body]
        assert fp0["semi_major_km"] < 1e-9 and fp0["semi_minor_km"] < 1e-9  # km: rounding
        lat0 = zero["nominal"][f"{body}_impact_latitude_deg"]
        assert fp0["mean_latitude_deg"] == pytest.approx(lat0, abs=1e-9)
        fp = summary["footprints"][body]
        assert fp["samples"] == 30
        assert fp["semi_major_km"] >= fp["semi_minor_km"] > 0.0
        assert 0.0 <= fp["orientation_deg"] < 180.0
        pct = list(fp["miss_distance_km_percentiles"].values())
        assert pct == sorted(pct)
    from slv_mdao.post.plots.dispersions import plot_impact_footprints
    from slv_mdao.post.plots.flight import FOOTPRINT_GID

    fig = plot_impact_footprints(read_samples(folder / "dispersions" / "samples.csv"), summary)
    rings = [ln for ln in fig.axes[0].get_lines() if ln.get_gid() == FOOTPRINT_GID]
    assert len(rings) >= 3


def _tangent_impacts(n, sigma_major, sigma_minor, bearing, lat0, lon0, seed=7):
    """Impact columns of n samples normal on the plane tangent at (lat0, lon0) (km)."""
    from slv_mdao.data.earth import R_EARTH

    rng = np.random.default_rng(seed)
    a, b = rng.standard_normal(n) * sigma_major, rng.standard_normal(n) * sigma_minor
    th = math.radians(bearing)
    east = a * math.sin(th) + b * math.cos(th)
    north = a * math.cos(th) - b * math.sin(th)
    r = R_EARTH / 1e3
    lat = lat0 + np.degrees(north / r)
    lon = lon0 + np.degrees(east / (r * math.cos(math.radians(lat0))))
    return {"lat": lat, "lon": lon, "dr": 1000.0 + north, "t": np.full(n, 500.0)}


def test_footprint_of_normal_impacts():
    from slv_mdao.optimization.dispersions import footprint

    cols = {"latitude_deg": "lat", "longitude_deg": "lon", "downrange_km": "dr", "time_s": "t"}
    table = _tangent_impacts(20000, 10.0, 3.0, 60.0, -2.0, -20.0)
    fp = footprint(table, cols, three_d=True)
    assert fp["semi_major_km"] == pytest.approx(30.0, rel=0.03)
    assert fp["semi_minor_km"] == pytest.approx(9.0, rel=0.03)
    assert fp["orientation_deg"] == pytest.approx(60.0, abs=1.0)
    assert fp["mean_latitude_deg"] == pytest.approx(-2.0, abs=0.01)
    assert fp["mean_longitude_deg"] == pytest.approx(-20.0, abs=0.01)
    # a bivariate normal puts 1 - exp(-9/2) of its mass inside the 3-sigma ellipse
    assert fp["fraction_inside"] == pytest.approx(1.0 - math.exp(-4.5), abs=0.004)
    # the miss distance is Rayleigh-like: its median below the 3-sigma semi-major axis
    pct = fp["miss_distance_km_percentiles"]
    assert pct["50"] < pct["90"] < pct["99"] < fp["semi_major_km"]
    # 2-D: downrange only, its 3 sigma; none impacted: no footprint
    flat = footprint(table, cols, three_d=False)
    assert flat["semi_major_km"] == pytest.approx(3.0 * np.std(table["dr"], ddof=1))
    assert flat["mean_latitude_deg"] is None and flat["orientation_deg"] is None
    assert footprint({**table, "dr": np.full(20000, np.nan)}, cols, three_d=True) is None


def _closed_loop_case():
    """The paper's mission flown closed loop, judged on its orbit (a shipped case)."""
    from slv_mdao.case import load_case
    from slv_mdao.testing import CASES_DIR

    return load_case(CASES_DIR / "paper_guided_600km.toml")


def test_the_accuracy_band_open_and_closed_loop(paper_case, tmp_path):
    """Zero sigmas: the open-loop optimum (615 x 682 km) lies outside the default band,
    its closed-loop flight inside; with dispersions the guided flight lands in the band
    more often. The guidance alone: without the kick's energy reserves (G1, G2), which the
    open-loop optimum was not designed for."""
    case_cl = _closed_loop_case().with_overrides({"guidance.energy_reserve": "0"})
    runs = {}
    for name, case in (("open", paper_case), ("closed", case_cl)):
        folder = _run_folder(tmp_path / name, case)
        zero = run_dispersions(folder, samples=2, seed=1, sigmas=ZERO)
        runs[name] = run_dispersions(folder, samples=40, seed=5, overwrite=True)
        assert zero["guidance"] == f"{name}_loop"
        assert zero["probability_within_accuracy_band"] == (1.0 if name == "closed" else 0.0)
        assert zero["accuracy_band"]["insertion_apse"] == case.accuracy["insertion_apse"]
        rows = read_samples(folder / "dispersions" / "samples.csv")
        band = accuracy_band_hits(case, rows)
        assert runs[name]["probability_within_accuracy_band"] == pytest.approx(np.mean(band))
    p_open = runs["open"]["probability_within_accuracy_band"]
    p_closed = runs["closed"]["probability_within_accuracy_band"]
    assert p_closed > p_open + 0.3, (p_open, p_closed)


def test_a_trim_stage_brings_the_flights_it_can_afford_into_the_band(tmp_path, monkeypatch):
    """The same 40 guided flights with and without a trim stage (its mass made small, so
    that the vehicle flies nearly as before; with it the design misses O1 by a little, which
    is not this test's subject): every flight the trim corrects within its budget
    ends inside the band (it aims at half of it), none spends more than the budget, and
    P(within the band) can only rise; the summary says what the budget bought."""
    base = _closed_loop_case()
    trim = load_case_from_text(
        base.to_toml() + "\n[trim]\ndelta_v = 100.0\ndry_mass = 0.0\n", tmp_path
    )
    runs, tables = {}, {}
    for name, case in (("plain", base), ("trim", trim)):
        design = json.loads(GOLDEN.read_text())["design"]
        folder = infeasible_run_of(tmp_path / name, case, design, monkeypatch)
        runs[name] = run_dispersions(folder, samples=40, seed=5)
        tables[name] = read_samples(folder / "dispersions" / "samples.csv")
    t = tables["trim"]
    used = t["trim_delta_v_used"]
    assert np.all(used <= 100.0 + 1e-9) and np.any(used > 0.0)
    apses = np.vstack([t["trimmed_insertion_altitude"], t["trimmed_other_altitude"]])
    afforded = (t["status"] == 0.0) & (used < 100.0 - 1e-9) & (apses.min(axis=0) >= 100e3)
    assert afforded.sum() >= 10
    assert accuracy_band_hits(trim, t)[afforded].all()
    assert np.all(np.abs(t["trimmed_insertion_altitude"][afforded] - 600e3) <= 10e3 + 1e-3)
    summary = runs["trim"]["trim"]
    assert summary["delta_v"] == 100.0 and runs["plain"]["trim"] is None
    assert summary["probability_budget_spent"] == pytest.approx(np.mean(used >= 100.0 - 1e-9))
    p_plain = runs["plain"]["probability_within_accuracy_band"]
    p_trim = runs["trim"]["probability_within_accuracy_band"]
    assert p_trim > p_plain, (p_plain, p_trim)


#: Two designs of the guided paper case's optimum, both 12 + 23 at 22,190.3 kg: the search's
#: pick without the kick's energy reserves (its kick spends the nominal excess at the load
#: limit) and its pick with the default reserves (``slv-mdao optimize
#: cases/paper_guided_600km.toml --set guidance.energy_reserve=0`` and without the --set).
SPENT = {
    "stage1_motor": 12, "stage2_motor": 23, "motor_length": 0.8, "motor_diameter": 0.8,
    "chamber_pressure": 7173309.745996855, "exit_pressure": 7820.454093132091,
    "grain_shape_coeff": 1.3205986977664506, "burn_rate": 0.006727647012346467,
    "grain_density": 1668.4299198160143, "vertical_time": 3.0,
    "pitchover_end_time": 18.518273333186684, "coast1_time": 4.734030602028691,
    "coast2_time": 384.92973782650387, "alpha_max": 6.0, "maneuver_param": 0.3922762337693736,
}  # fmt: skip
RESERVED = {
    "stage1_motor": 12, "stage2_motor": 23, "motor_length": 0.8000003557726371,
    "motor_diameter": 0.8000016616978873, "chamber_pressure": 7463059.974020435,
    "exit_pressure": 13280.68599733062, "grain_shape_coeff": 1.1565543524535415,
    "burn_rate": 0.006496661783126541, "grain_density": 1664.6860410571203,
    "vertical_time": 3.00397460451316, "pitchover_end_time": 19.338023072655186,
    "coast1_time": 6.822411245666528, "coast2_time": 360.3852560039752,
    "alpha_max": 5.841364412121127, "maneuver_param": 0.2866147193032211,
}  # fmt: skip


def test_the_energy_reserves_choose_the_equal_mass_design_that_lands_in_the_band(tmp_path):
    """The guided optimum's mass is pinned (C3 fixes the stage 3's mass), and designs of that
    mass differ in how they fly: the one whose kick spends its nominal excess at the load
    limit has no excess reserve (G2 violated) and lands in the band far less often under the
    same 300 dispersed flights than the one that keeps both reserves, at the same mass.
    The flights spend the reserves: the samples' G1 and G2 keep the nominal margins."""
    import io

    from slv_mdao.model.results import json_safe, results_of
    from slv_mdao.optimization.dispersions import fly_samples

    case = _closed_loop_case()
    out = {}
    for name, design in (("spent", SPENT), ("reserved", RESERVED)):
        best = json_safe(results_of(problem_at(case, design), case))
        table = fly_samples(case, design, 300, 7, io.StringIO())
        out[name] = (best, float(np.mean(accuracy_band_hits(case, table))), table)
    spent, p_spent, _ = out["spent"]
    reserved, p_reserved, table = out["reserved"]
    assert spent["gross_mass_kg"] == pytest.approx(reserved["gross_mass_kg"], rel=1e-6)
    assert spent["constraints"]["g2_kick_excess_reserve"] > 1.0  # the excess reserve < 0
    assert reserved["feasible"]
    assert min(reserved["trajectory"]["kick_short_reserve_m_s"],
               reserved["trajectory"]["kick_excess_reserve_m_s"]) >= 100.0 - 1e-3  # fmt: skip
    assert p_spent < 0.75 and p_reserved > 0.95, (p_spent, p_reserved)
    for g in ("g1_kick_short_reserve", "g2_kick_excess_reserve"):
        np.testing.assert_array_equal(table[g], reserved["constraints"][g])
