"""Monte Carlo dispersion analysis of a run's best design (``slv-mdao dispersions RUN_DIR``).

The best design of a run folder (``result.json``) is built once; every sample draws the
dispersion factors and offsets of :mod:`slv_mdao.data.dispersions` (``1 + sigma z`` for a
factor, ``sigma z`` for an offset, ``z`` standard normal from numpy's seeded
``Generator``, the 1-sigma values of the case's ``[dispersions]``) and flies the vehicle
with them. The vehicle itself (motor sizes, geometry, aerodynamic tables) is the nominal
one: the dispersions are those of the flown hardware and atmosphere, so only the flight
and what follows from it (the injection orbit and the flight's constraints) change; the
design constraints (length, diameters, catalog comparisons, and the guided kick's energy
reserves G1 and G2, which the dispersed flights spend) keep their nominal margins.

Each sample is flown by the model's own trajectory component at the nominal trajectory
inputs with the sample's dispersion inputs, then the injection orbit
(:func:`~slv_mdao.trajectory.orbit.injection_orbit`, :func:`~slv_mdao.trajectory.orbit.orbit_plane`)
and the constraints (:func:`~slv_mdao.data.constraints.margin`, at the real limits:
without the knock-downs of a robust design, :mod:`slv_mdao.optimization.robust`) are
evaluated with the same functions as the model's components (a full model run per sample
would rebuild the aerodynamic tables, ~4.7 ms against ~0.6 ms).
``tests/test_dispersions.py`` checks that a sample equals a full model run with the same
inputs, and that zero sigmas give the nominal flight exactly.

Every sample also flies the bodies its ascent drops to the ground
(:meth:`~slv_mdao.trajectory.trajectory_comp.TrajectoryComp.impacts`, the nominal
vehicle's masses and areas with the sample's dispersions), and the summary gives each
body's footprint (:func:`footprint`): the 3-sigma ellipse of its impact points, its
orientation and the percentiles of the miss distance and the downrange.

A sample reaches orbit when its flight ends normally (kernel status 0) and every
constraint of :data:`~slv_mdao.data.dispersions.ORBIT_CONSTRAINT_IDS` that the case
applies holds (the one feasibility rule, :mod:`slv_mdao.feasibility`). A flight that
fails (any exception of the kernel, a crash, a NaN) is recorded and counts as not
reaching orbit and as exceeding every constraint it cannot evaluate.
"""

from __future__ import annotations

import csv
import io
import math
import time
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import IO, Any

import numpy as np
import openmdao.api as om

from slv_mdao import safe_files
from slv_mdao.case import Case, load_case
from slv_mdao.data.constraints import CONSTRAINT_TABLE, margin
from slv_mdao.data.dispersions import DISPERSIONS, ORBIT_CONSTRAINT_IDS, STREAM_OF_KIND
from slv_mdao.data.earth import R_EARTH
from slv_mdao.errors import InputError
from slv_mdao.feasibility import FEASIBILITY_TOL
from slv_mdao.model.problem import build_problem
from slv_mdao.model.results import json_safe, trajectory_inputs
from slv_mdao.names import (
    CASE_FILE,
    CERTIFICATE_FILE,
    DISPERSION_SAMPLES_FILE,
    DISPERSIONS_DIR,
    DISPERSIONS_FILE,
    MOTOR_SLOTS,
    RESULT_FILE,
)
from slv_mdao.storage.folder import FolderLock
from slv_mdao.storage.json_files import check_design, read_folder_json
from slv_mdao.trajectory.guidance import apses_within_band, insertion_apses
from slv_mdao.trajectory.impact import (
    BODIES,
    GEOMETRY_INPUTS,
    azimuth_deviation,
    bearing,
    distance_to_polygon,
)
from slv_mdao.trajectory.mean_elements import mean_injection_orbit
from slv_mdao.trajectory.orbit import injection_orbit, orbit_plane
from slv_mdao.trajectory.trim import trim_correction

#: Largest number of samples of one analysis (a memory and time bound: 10**6 samples are
#: about 10 minutes of flights and a 0.5 GB CSV).
MAX_SAMPLES = 1_000_000
#: Default number of samples: the probability of orbit to +-2 % (95 %) at p = 0.5.
DEFAULT_SAMPLES = 2000

#: Outputs of the injection orbit (OrbitComp) recomputed for every sample.
ORBIT_OUTPUTS = (
    "semi_major_axis",
    "eccentricity",
    "semi_latus_rectum",
    "perigee_altitude",
    "apogee_altitude",
)
#: Columns of a case with a trim stage: the apses after its burns and the budget they used.
TRIM_COLUMNS = ("trimmed_insertion_altitude", "trimmed_other_altitude", "trim_delta_v_used")

#: Injection quantities summarized by mean and 3-sigma, JSON key -> model output.
INJECTION_SUMMARY = {
    "perigee_altitude_m": "perigee_altitude",
    "apogee_altitude_m": "apogee_altitude",
    "inclination_deg": "inclination",
}
#: Peak loads summarized, JSON key -> model output.
LOAD_SUMMARY = {
    "max_dynamic_pressure_Pa": "max_dynamic_pressure",
    "max_axial_load_factor": "max_axial_load_factor",
    "max_normal_load_factor": "max_normal_load_factor",
}


def sample_inputs(sigmas: Mapping[str, float], n: int, seed: int) -> np.ndarray:
    """The dispersion inputs of ``n`` samples, one row each, columns of ``DISPERSIONS``.

    Parameters
    ----------
    sigmas : Mapping
        ``[dispersions]`` key -> 1-sigma (:attr:`Case.dispersions`).
    n : int
        Number of samples.
    seed : int
        Seed of numpy's ``default_rng``: the same seed gives the same samples, and the
        first ``n`` samples of a larger analysis are those of a smaller one.

    Returns
    -------
    ndarray (n, len(DISPERSIONS))
        ``nominal + sigma z`` (a factor ``1 + sigma z``, an offset ``sigma z``); a zero
        sigma gives the nominal value exactly.
    """
    # one stream per kind of STREAM_OF_KIND, so that adding a stream changes no other column
    # (the navigation errors: the seed's second stream, ``default_rng([seed, 1])``)
    streams = [STREAM_OF_KIND[d.kind] for d in DISPERSIONS]
    z = np.empty((n, len(DISPERSIONS)))
    for stream in sorted(set(streams)):
        cols = [j for j, s in enumerate(streams) if s == stream]
        rng = np.random.default_rng(seed if stream == 0 else [seed, stream])
        z[:, cols] = rng.standard_normal((n, len(cols)))
    nominal = np.array([d.nominal for d in DISPERSIONS])
    sigma = np.array([float(sigmas[d.key]) for d in DISPERSIONS])
    return nominal + sigma * z


def problem_at(case: Case, design: Mapping[str, Any]) -> om.Problem:
    """The case's problem at a recorded design (motor ids, continuous values), run once."""
    overrides = {}
    for k, v in design.items():
        if k in MOTOR_SLOTS:
            overrides[k] = str(int(v))
        elif k in case.variables:  # recorded values may sit a rounding error outside
            var = case.variables[k]
            overrides[k] = repr(min(max(float(v), var.lower), var.upper))
    prob = build_problem(case.with_overrides(overrides))
    prob.run_model()
    return prob


class FlightSampler:
    """Fly dispersed samples of one built design (the nominal problem after ``run_model``).

    Parameters
    ----------
    prob : om.Problem
        The design's problem, run once (its trajectory inputs are the nominal ones).
    case : Case
        Its case (the active constraints, the target mode, the Earth model).
    """

    def __init__(self, prob: om.Problem, case: Case) -> None:
        self.case = case
        self.flight = prob.model.trajectory.flight
        self.nominal_inputs = trajectory_inputs(prob)
        self.three_d = hasattr(prob.model, "orbit_plane")
        #: over an oblate Earth the orbit outputs are the mean elements, as in the model
        self.mean_elements = bool(getattr(prob.model.orbit, "MEAN_ELEMENTS", False))
        self.target_inclination = float(case.mission.get("inclination") or 0.0)
        self.specs = [c for c in CONSTRAINT_TABLE if c.output in case.constraint_names]
        self.flight_outputs = tuple(self.flight._output_table())
        self.plane_outputs = ("inclination", "raan", "inclination_error") if self.three_d else ()
        self.trim_outputs = TRIM_COLUMNS if case.trim else ()
        flown = set(self.flight_outputs) | set(ORBIT_OUTPUTS) | set(self.plane_outputs)
        # the constraint component's own inputs (its units): quantities not flown, limits,
        # and the kick's energy reserves (G1, G2), which are the nominal design's: the
        # dispersed flights spend them, as they do not change the vehicle's length
        self.fixed: dict[str, np.ndarray] = {}
        for c in self.specs:
            for name in (c.quantity, c.limit_name, c.reference):
                nominal_only = name == c.quantity and c.source == "guidance"
                if name is not None and (name not in flown or nominal_only):
                    self.fixed[name] = np.asarray(prob.get_val(f"constraints.{name}")).copy()
        self.targets = tuple(c.output for c in self.specs if c.id in ORBIT_CONSTRAINT_IDS)
        #: the nominal vehicle's geometry of the dropped bodies (not dispersed)
        self.geometry = {
            name: np.asarray(prob.get_val(name, units=d[1])).copy()
            for name, d in GEOMETRY_INPUTS.items()
        }
        #: columns of the impact points: body -> (JSON key of the impact, column)
        self.impact_columns = {
            body: {key: f"{body}_impact_{key}" for key in IMPACT_KEYS} for body in BODIES
        }
        #: column names of one sample's outputs, in order
        self.columns = (
            *self.flight_outputs,
            *ORBIT_OUTPUTS,
            *self.plane_outputs,
            *self.trim_outputs,
            *(c.output for c in self.specs),
            *(col for cols in self.impact_columns.values() for col in cols.values()),
            "orbit",
            "error",
        )

    def fly(self, row: np.ndarray) -> dict[str, Any]:
        """One sample: its dispersion inputs (a row of :func:`sample_inputs`) to outputs.

        Returns
        -------
        dict
            Every name of :attr:`columns`: the flight, orbit and constraint values (NaN if
            the flight failed), ``orbit`` (1 reached, 0 not) and ``error`` (empty, or the
            failure).
        """
        inputs = dict(self.nominal_inputs)
        for d, v in zip(DISPERSIONS, row, strict=True):
            inputs[d.input] = np.array([v])
        res: dict[str, Any] = {}
        error = ""
        try:
            out: dict[str, Any] = {}
            self.flight.compute(inputs, out)
            res = {k: np.asarray(out[k], dtype=float).reshape(1) for k in self.flight_outputs}
            state = (res["final_altitude"], res["final_velocity"], res["final_flight_path_angle"])
            if self.mean_elements:
                orbit = mean_injection_orbit(
                    *state, res["final_latitude"], res["final_inertial_azimuth"]
                )
                res.update({k: orbit[k] for k in ORBIT_OUTPUTS})
            else:
                res.update(injection_orbit(*state))
            if self.three_d:
                plane = orbit_plane(
                    res["final_latitude"],
                    res["final_inertial_azimuth"],
                    res["final_inertial_longitude"],
                )
                res.update(plane)
                res["inclination_error"] = plane["inclination"] - self.target_inclination
            if self.trim_outputs:
                res.update(self.trimmed(res))
            values = {**res, **self.fixed}
            for c in self.specs:
                res[c.output] = margin(
                    c,
                    values[c.quantity],
                    values[c.limit_name] if c.limit_name is not None else None,
                    values[c.reference] if c.reference is not None else None,
                )
            for body, imp in self.flight.impacts(inputs, self.geometry).items():
                if imp["impacted"]:
                    for key, col in self.impact_columns[body].items():
                        if imp[key] is not None:
                            res[col] = imp[key]
        except Exception as exc:  # noqa: BLE001 - a failed flight is a sample, never a crash
            error = f"{type(exc).__name__}: {exc}".replace("\n", " ")
            res = {}
        flat = {
            k: float(np.asarray(res[k]).ravel()[0]) if k in res else math.nan
            for k in self.columns[:-2]
        }
        ok = (
            not error
            and flat.get("status") == 0.0
            and all(flat[t] <= FEASIBILITY_TOL for t in self.targets)
        )
        flat["orbit"] = 1 if ok else 0
        flat["error"] = error
        return flat

    def trimmed(self, res: Mapping[str, Any]) -> dict[str, np.ndarray]:
        """The trim stage's correction of one flight's orbit (:data:`TRIM_COLUMNS`).

        :func:`~slv_mdao.trajectory.trim.trim_correction` of its insertion and other apse,
        with the case's ``[trim]`` and ``[mission.accuracy]``; a flight that did not end
        normally is not trimmed.
        """
        trim = self.case.trim
        ins, other = insertion_apses(
            res["final_altitude"], res["perigee_altitude"], res["apogee_altitude"]
        )
        budget = trim["delta_v"] if float(np.ravel(res["status"])[0]) == 0.0 else 0.0
        out = trim_correction(
            ins,
            other,
            self.case.mission["orbit_altitude"],
            self.case.accuracy,
            budget,
            trim["aim"],
            trim["perigee_floor"],
        )
        return {
            "trimmed_insertion_altitude": out["insertion_altitude"],
            "trimmed_other_altitude": out["other_altitude"],
            "trim_delta_v_used": out["delta_v_used"],
        }


#: Quantities of each body's impact recorded per sample (keys of its ``impacts`` entry).
IMPACT_KEYS = ("latitude_deg", "longitude_deg", "downrange_km", "time_s")

#: Percentiles of a footprint: of the miss distance from the mean impact, and of the
#: downrange (the 3-sigma and 2-sigma tails of a normal distribution and the median).
MISS_PERCENTILES = (50.0, 90.0, 99.0, 99.73)
DOWNRANGE_PERCENTILES = (0.135, 2.275, 50.0, 97.725, 99.865)


def footprint(
    table: Mapping[str, np.ndarray], columns: Mapping[str, str], three_d: bool
) -> dict[str, Any] | None:
    """The 3-sigma footprint of one body's impact points over the samples.

    Over the rotating Earth the impacts are projected on the plane tangent to the sphere
    at their mean point (the normalized mean of their unit vectors), east and north
    (km); their sample covariance ``C`` has eigenvalues ``l1 >= l2``: the 3-sigma ellipse
    has semi-axes ``3 sqrt(l1)`` and ``3 sqrt(l2)`` (a normal distribution puts
    ``1 - exp(-9/2)`` = 98.9 % of the impacts inside it; ``fraction_inside`` counts the
    samples inside), its major axis along the bearing ``orientation_deg`` (from north
    toward east, in [0, 180)). Over the non-rotating Earth of the 2-D flight the impacts
    are downrange distances only: ``semi_major_km`` is 3 sigma of the downrange, the
    cross-range is not modelled.

    Returns
    -------
    dict or None
        None when no sample's body came down.
    """
    dr = np.asarray(table[columns["downrange_km"]], dtype=float)
    hit = np.isfinite(dr)
    n = int(np.sum(hit))
    if n == 0:
        return None
    out: dict[str, Any] = {"samples": n, "not_impacted": int(hit.size - n)}
    out["downrange_km"] = {
        **_stats(dr[hit]),
        "percentiles": {f"{p:g}": float(np.percentile(dr[hit], p)) for p in DOWNRANGE_PERCENTILES},
    }
    out["time_s"] = _stats(np.asarray(table[columns["time_s"]], dtype=float)[hit])
    if not three_d:
        std = out["downrange_km"]["std"]
        miss = np.abs(dr[hit] - np.mean(dr[hit]))
        out.update(
            mean_latitude_deg=None,
            mean_longitude_deg=None,
            semi_major_km=3.0 * std,
            semi_minor_km=None,
            orientation_deg=None,
            fraction_inside=float(np.mean(miss <= 3.0 * std)) if std > 0 else 1.0,
            miss_distance_km_percentiles={
                f"{p:g}": float(np.percentile(miss, p)) for p in MISS_PERCENTILES
            },
            note="2-D flight: downrange only, no cross-range dispersion",
        )
        return out
    lat = np.radians(np.asarray(table[columns["latitude_deg"]], dtype=float)[hit])
    lon = np.radians(np.asarray(table[columns["longitude_deg"]], dtype=float)[hit])
    u = np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], 1)
    m = u.mean(axis=0)
    m /= np.linalg.norm(m)
    lat0, lon0 = math.asin(m[2]), math.atan2(m[1], m[0])
    east = np.array([-math.sin(lon0), math.cos(lon0), 0.0])
    north = np.array(
        [-math.sin(lat0) * math.cos(lon0), -math.sin(lat0) * math.sin(lon0), math.cos(lat0)]
    )
    r_km = R_EARTH / 1e3
    xy = np.stack([u @ east, u @ north], 1) * r_km
    cov = np.cov(xy.T) if n > 1 else np.zeros((2, 2))
    val, vec = np.linalg.eigh(cov)
    val = np.maximum(val, 0.0)
    major = vec[:, 1]
    orientation = math.degrees(math.atan2(major[0], major[1])) % 180.0
    d = xy - xy.mean(axis=0)
    miss = np.hypot(d[:, 0], d[:, 1])
    # Mahalanobis distance on the principal axes; an axis of no spread (to rounding) drops
    maha = np.zeros(len(d))
    for k in range(2):
        if val[k] > 1e-12 * max(val[1], 1e-300):
            maha += (d @ vec[:, k]) ** 2 / val[k]
    inside = float(np.mean(maha <= 9.0))
    out.update(
        mean_latitude_deg=math.degrees(lat0),
        mean_longitude_deg=math.degrees(lon0),
        semi_major_km=3.0 * math.sqrt(val[1]),
        semi_minor_km=3.0 * math.sqrt(val[0]),
        orientation_deg=orientation,
        fraction_inside=inside,
        miss_distance_km_percentiles={
            f"{p:g}": float(np.percentile(miss, p)) for p in MISS_PERCENTILES
        },
    )
    return out


def corridor_probabilities(
    table: Mapping[str, np.ndarray],
    impact_columns: Mapping[str, Mapping[str, str]],
    case: Case,
) -> dict[str, dict[str, float]] | None:
    """Per body, the fraction of the samples whose impact leaves the case's corridor.

    ``outside_band``: the impact's bearing from the pad outside ``[range] azimuth_band``;
    ``near_keepout``: the impact closer than ``clearance`` to a keep-out zone (or inside
    one); ``outside_corridor``: either. A sample whose body did not come down counts as
    inside. None without a ``[range]``.
    """
    corridor = case.range
    if not corridor:
        return None
    band, zones = corridor.get("azimuth_band"), corridor.get("keepout") or []
    lat0, lon0 = case.site["latitude"], case.site["longitude"]
    half = None if band is None else 0.5 * ((band[1] - band[0]) % 360.0)
    out = {}
    for body, cols in impact_columns.items():
        lat = np.asarray(table[cols["latitude_deg"]], dtype=float)
        lon = np.asarray(table[cols["longitude_deg"]], dtype=float)
        n = lat.size
        off_band = np.zeros(n, dtype=bool)
        near = np.zeros(n, dtype=bool)
        for i in range(n):
            if not (np.isfinite(lat[i]) and np.isfinite(lon[i])):
                continue
            if half is not None:
                off_band[i] = azimuth_deviation(bearing(lat0, lon0, lat[i], lon[i]), band) > half
            near[i] = any(
                distance_to_polygon(lat[i], lon[i], z["polygon"]) < corridor["clearance"]
                for z in zones
            )
        out[body] = {
            "outside_band": float(np.mean(off_band)) if n else 0.0,
            "near_keepout": float(np.mean(near)) if n else 0.0,
            "outside_corridor": float(np.mean(off_band | near)) if n else 0.0,
        }
    return out


def read_samples(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of a ``samples.csv`` (numbers as floats, ``error`` as strings)."""
    with open(path, newline="") as fh:
        return parse_samples(fh)


def parse_samples(fh: Iterable[str]) -> dict[str, np.ndarray]:
    """The columns of the lines of a ``samples.csv`` (as :func:`read_samples`)."""
    rows = list(csv.reader(fh))
    head, body = rows[0], rows[1:]
    cols: dict[str, np.ndarray] = {}
    for j, name in enumerate(head):
        vals = [r[j] for r in body]
        if name == "error":
            cols[name] = np.array(vals, dtype=object)
        else:
            cols[name] = np.array([float(v) if v != "" else np.nan for v in vals])
    return cols


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default).

    Parameters
    ----------
    successes, n : int
        Successes and trials (``n >= 1``).
    z : float
        Standard normal quantile of the confidence (1.96: 95 %).
    """
    p = successes / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


#: Percentiles (%) of each injection and load statistic: the central 95 % and the median,
#: which describe a skewed sample where its mean +- 3 sigma does not.
STAT_PERCENTILES = (2.5, 50.0, 97.5)


def _stats(values: np.ndarray) -> dict[str, Any]:
    v = values[np.isfinite(values)]
    keys = ("mean", "std", "three_sigma", "min", "max", *(f"p{p:g}" for p in STAT_PERCENTILES))
    if v.size == 0:
        return {"n": 0, **dict.fromkeys(keys)}
    # identical samples (zero sigmas): no spread and their value, exactly (the rounding of
    # a sum of equal numbers would otherwise leave a spread of 1e-14)
    same = bool(np.min(v) == np.max(v))
    std = float(np.std(v, ddof=1)) if v.size > 1 and not same else 0.0
    return {
        "n": int(v.size),
        "mean": float(v[0]) if same else float(np.mean(v)),
        "std": std,
        "three_sigma": 3.0 * std,
        "min": float(np.min(v)),
        "max": float(np.max(v)),
        **{
            f"p{p:g}": float(q)
            for p, q in zip(STAT_PERCENTILES, np.percentile(v, STAT_PERCENTILES), strict=True)
        },
    }


def check_samples(n: int, flag: str = "--samples") -> int:
    """``n`` as a number of samples, ``1 <= n <= MAX_SAMPLES`` (else an ``InputError``)."""
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_SAMPLES:
        raise InputError("command line", flag, n, f"must be an integer in [1, {MAX_SAMPLES}]")
    return n


def check_seed(seed: int, flag: str = "--seed") -> int:
    """``seed`` as a seed of numpy's ``default_rng``: an integer >= 0 (else an ``InputError``)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError("command line", flag, seed, "must be an integer >= 0")
    return seed


def read_best_design(run_dir: Path) -> tuple[Case, dict[str, Any]]:
    """The folder's own case and its best design.

    A run folder of ``slv-mdao optimize`` gives the best design of its ``result.json``; a
    certificate folder of ``slv-mdao enumerate`` (a ``certificate.json``, no
    ``result.json``) the best pair's design of its complete certificate.

    Raises
    ------
    InputError
        When the folder holds no ``case.toml`` or neither file, a file that is not the
        package's (:func:`~slv_mdao.storage.json_files.read_folder_json`), a certificate not
        complete, no feasible best design, or a best design that is not one of the case's
        (:func:`~slv_mdao.storage.json_files.check_design`: every variable present,
        finite, within the bounds; motors among the candidates).
    """
    case_path = run_dir / CASE_FILE
    result_path = run_dir / RESULT_FILE
    if not result_path.is_file() and (run_dir / CERTIFICATE_FILE).is_file():
        result_path = run_dir / CERTIFICATE_FILE
    for path in (case_path, result_path):
        if not path.is_file():
            raise InputError("command line", "run_dir", str(run_dir), f"holds no {path.name}")
    result = read_folder_json(result_path)
    if result_path.name == CERTIFICATE_FILE and not result["complete"]:
        raise InputError(
            str(result_path),
            "status",
            result["status"],
            "the certificate is not complete: finish it with enumerate --resume first",
        )
    best = result["best"]
    if best is None:
        raise InputError(
            str(result_path), "best", None, "the run found no feasible design to disperse"
        )
    case = load_case(case_path)
    check_design(best["design"], case, str(result_path), "best.design")
    return case, dict(best["design"])


def run_dispersions(
    run_dir: str | Path,
    samples: int = DEFAULT_SAMPLES,
    seed: int = 1,
    overwrite: bool = False,
    sigmas: Mapping[str, float] | None = None,
    progress: bool = False,
    figures: Callable[[dict[str, np.ndarray], dict[str, Any]], dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """Fly ``samples`` dispersed copies of a run's best design; write and return the summary.

    Writes ``RUN_DIR/dispersions.json`` (the summary) and ``RUN_DIR/dispersions/samples.csv``
    (every sample's dispersion inputs and outputs, one row each, written as it is flown).

    Parameters
    ----------
    run_dir : str or Path
        A run folder of ``slv-mdao optimize`` (its ``case.toml`` and ``result.json``), or a
        certificate folder of ``slv-mdao enumerate`` (its best pair's design).
    samples : int
        Number of samples.
    seed : int
        Seed of the samples.
    overwrite : bool
        Replace an earlier analysis of the folder (else refused).
    sigmas : Mapping or None
        1-sigma values overriding the case's ``[dispersions]`` (tests, studies).
    progress : bool
        Print a line every 10 % of the samples.
    figures : callable or None
        ``figures(samples, summary)`` -> ``{file name: matplotlib figure}``, drawn from the
        new samples (the columns of :func:`read_samples`) and saved in ``dispersions/``.

    The samples, the summary and the figures are written to temporary files and renamed
    into place together once all are complete (:class:`slv_mdao.safe_files.Batch`); only
    then does ``overwrite`` remove what is left of the earlier analysis. A failure (a full
    disk: :class:`~slv_mdao.safe_files.DiskFaultError`) leaves the folder as it was.

    Raises
    ------
    InputError
        A folder that is not a finished run, a live run in it, an earlier analysis without
        ``overwrite``, a bad number of samples, a link at ``dispersions/`` or at a file the
        analysis writes.
    """
    run_dir = Path(run_dir)
    check_samples(samples)
    check_seed(seed)
    case, design = read_best_design(run_dir)
    summary_path = run_dir / DISPERSIONS_FILE
    out_dir = run_dir / DISPERSIONS_DIR
    if (summary_path.exists() or out_dir.exists()) and not overwrite:
        what = (
            f"an earlier analysis ({DISPERSIONS_FILE})"
            if summary_path.exists()
            else f"an unfinished analysis ({DISPERSIONS_DIR}/ without {DISPERSIONS_FILE})"
        )
        raise InputError(
            "command line", "run_dir", str(run_dir), f"holds {what}; pass --overwrite to replace it"
        )
    sig = dict(case.dispersions if sigmas is None else {**case.dispersions, **sigmas})
    csv_path = out_dir / DISPERSION_SAMPLES_FILE
    with FolderLock(run_dir, flag="run_dir"), safe_files.Batch(run_dir) as batch:
        batch.make_dir(out_dir)  # a link there, or at a file written, is refused first
        for p in (summary_path, csv_path):
            batch.check(p)
        t0 = time.perf_counter()
        prob = problem_at(case, design)
        sampler = FlightSampler(prob, case)
        nominal = sampler.fly(np.array([d.nominal for d in DISPERSIONS]))
        values = sample_inputs(sig, samples, seed)
        with batch.open(csv_path, "w", newline="") as fh:
            table = _fly_all(sampler, values, fh, progress)
        wall = time.perf_counter() - t0
        summary = _summary(case, design, sampler, nominal, table, sig, samples, seed, wall)
        summary["run_dir"] = str(run_dir)
        summary = json_safe(summary)  # as written: what the figures and the caller see
        batch.write_json(summary_path, summary)
        written = {csv_path.name}
        if figures is not None:
            staged = parse_samples(io.StringIO(batch.read_staged(csv_path).decode()))
            for name, fig in figures(staged, summary).items():
                batch.savefig(out_dir / name, fig)  # at the figure's own dpi
                written.add(name)
        if overwrite and out_dir.is_dir() and not out_dir.is_symlink():
            for old in out_dir.iterdir():  # the earlier analysis, once the new one is in place
                if old.name not in written and not old.name.startswith("."):
                    batch.remove(old)
    return summary


def fly_samples(
    case: Case, design: Mapping[str, Any], samples: int, seed: int, fh: IO[str]
) -> dict[str, np.ndarray]:
    """Fly ``samples`` dispersed copies of ``design`` (seeded); their columns, and a CSV.

    The same flights as :func:`run_dispersions` (the case's sigmas, numpy's seeded
    ``default_rng``), without a run folder: each sample is written to ``fh`` as it is
    flown, in the columns of ``samples.csv``.
    """
    check_samples(samples)
    check_seed(seed)
    sampler = FlightSampler(problem_at(case, design), case)
    return _fly_all(sampler, sample_inputs(case.dispersions, samples, seed), fh, False)


def _fly_all(
    sampler: FlightSampler, values: np.ndarray, fh: IO[str], progress: bool
) -> dict[str, np.ndarray]:
    """Fly every row, appending each sample to the CSV file ``fh`` as it is flown; the columns."""
    inputs = [d.input for d in DISPERSIONS]
    cols: dict[str, list] = {name: [] for name in (*inputs, *sampler.columns)}
    n = len(values)
    writer = csv.writer(fh)
    writer.writerow(["sample", *inputs, *sampler.columns])
    for i, row in enumerate(values):
        res = sampler.fly(row)
        writer.writerow([i, *(repr(float(v)) for v in row), *(res[c] for c in sampler.columns)])
        for name, v in zip(inputs, row, strict=True):
            cols[name].append(float(v))
        for c in sampler.columns:
            cols[c].append(res[c])
        if progress and n >= 10 and (i + 1) % (n // 10) == 0:
            print(f"dispersions: {i + 1}/{n} samples", flush=True)
    return {k: np.asarray(v) for k, v in cols.items()}


def accuracy_band_hits(case: Case, table: Mapping[str, np.ndarray]) -> np.ndarray:
    """Which samples end normally inside the mission's ``[mission.accuracy]`` band.

    The insertion apse within ``insertion_apse`` of the target altitude, the other apse
    within ``other_apse`` and, for a 3-D flight, the inclination within ``inclination``
    (:func:`~slv_mdao.trajectory.guidance.within_accuracy_band`); a failed flight is not.
    """
    return band_hits(table, case.accuracy, case.mission["orbit_altitude"])


def judged_apses(table: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The insertion and other apse (m) each sample is judged on.

    After the trim stage's burns when the table has its columns (:data:`TRIM_COLUMNS`), else
    those of the injection orbit (:func:`~slv_mdao.trajectory.guidance.insertion_apses`).
    """
    if "trimmed_insertion_altitude" in table:
        return (
            np.asarray(table["trimmed_insertion_altitude"], dtype=float),
            np.asarray(table["trimmed_other_altitude"], dtype=float),
        )
    return insertion_apses(
        table["final_altitude"], table["perigee_altitude"], table["apogee_altitude"]
    )


def band_hits(
    table: Mapping[str, np.ndarray], accuracy: Mapping[str, float], target_altitude: float
) -> np.ndarray:
    """:func:`accuracy_band_hits` for a band and target altitude given as such (m, deg).

    Judged on :func:`judged_apses` (after the trim, for a case with a trim stage).
    """
    ins, other = judged_apses(table)
    inside = apses_within_band(
        ins, other, target_altitude, accuracy, table.get("inclination_error")
    )
    return inside & (np.asarray(table["status"]) == 0.0)


def safe_orbit_hits(case: Case, table: Mapping[str, np.ndarray]) -> np.ndarray:
    """Which samples end normally in a closed orbit whose perigee is a safe one.

    The perigee altitude at least ``[mission.accuracy] safe_perigee`` and a finite apogee
    (an ellipse, not an escape), of :func:`judged_apses` (after the trim stage's burns if
    the case has one); a failed flight is not.
    """
    ins, other = judged_apses(table)
    with np.errstate(invalid="ignore"):
        perigee, apogee = np.minimum(ins, other), np.maximum(ins, other)
        ok = (perigee >= case.accuracy["safe_perigee"]) & np.isfinite(apogee)
    return ok & (np.asarray(table["status"]) == 0.0)


def _trim_summary(case: Case, table: Mapping[str, np.ndarray]) -> dict[str, Any] | None:
    """The trim stage of the analysis: its settings and the budget its flights used."""
    if not case.trim:
        return None
    used = np.asarray(table["trim_delta_v_used"], dtype=float)
    ok = np.asarray(table["status"]) == 0.0
    spent = used[ok & np.isfinite(used)]
    return {
        **case.trim,
        "delta_v_used_percentiles_m_s": {
            f"{q:g}": float(np.percentile(spent, q)) if spent.size else None
            for q in (50.0, 90.0, 99.0, 100.0)
        },
        # a flight that spent the whole budget (its orbit moved as far as the propellant allowed)
        "probability_budget_spent": float(np.mean(ok & (used >= case.trim["delta_v"] * (1 - 1e-9))))
        if case.trim["delta_v"] > 0
        else 0.0,
    }


def _summary(
    case: Case,
    design: dict[str, Any],
    sampler: FlightSampler,
    nominal: dict[str, Any],
    table: dict[str, np.ndarray],
    sigmas: dict[str, float],
    n: int,
    seed: int,
    wall: float,
) -> dict[str, Any]:
    reached = int(np.sum(table["orbit"]))
    failed = int(np.sum(table["error"] != "")) + int(
        np.sum((table["error"] == "") & (table["status"] != 0.0))
    )
    h = case.mission["orbit_altitude"]
    tol = case.mission["altitude_tolerance"]
    box = (table["perigee_altitude"] >= h - tol) & (table["apogee_altitude"] <= h + tol)
    exceed = {
        c.output: float(np.mean(~(table[c.output] <= FEASIBILITY_TOL))) for c in sampler.specs
    }
    injection = {
        key: (_stats(table[out]) if out in table else None)
        for key, out in INJECTION_SUMMARY.items()
    }
    lo, hi = wilson_interval(reached, n)
    track = sampler.flight.timeseries(sampler.nominal_inputs)
    if sampler.three_d:
        nominal_track = {
            "latitude_deg": [float(v) for v in track["latitude"]],
            "longitude_deg": [float(v) for v in track["longitude"]],
        }
    else:
        nominal_track = {
            "downrange_km": [float(v) * R_EARTH / 1e3 for v in np.radians(track["range_angle"])],
            "altitude_km": [float(v) / 1e3 for v in track["h"]],
        }
    band = accuracy_band_hits(case, table)
    band_lo, band_hi = wilson_interval(int(np.sum(band)), n)
    safe = safe_orbit_hits(case, table)
    safe_lo, safe_hi = wilson_interval(int(np.sum(safe)), n)
    one = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in nominal.items() if k != "error"}
    nominal_in_band = bool(accuracy_band_hits(case, one)[0])
    return {
        "case": case.source,
        "design": design,
        "samples": n,
        "seed": seed,
        "sigmas": sigmas,
        "dispersed_inputs": {d.key: d.input for d in DISPERSIONS},
        # the case's injection constraints met (C1, C2, C7 in the paper's mode: an
        # injection state, which a far-off ellipse can meet; not "an orbit reached")
        "probability_injection_targets": reached / n,
        "probability_injection_targets_95ci": [lo, hi],
        "orbit_constraints": list(sampler.targets),
        "probability_in_altitude_box": float(np.mean(box)),
        # not short of orbit: a normal flight whose perigee is at least the box's floor
        "probability_not_short": float(
            np.mean((table["status"] == 0.0) & (table["perigee_altitude"] >= h - tol))
        ),
        "altitude_box_m": [h - tol, h + tol],
        "guidance": case.guidance["mode"],
        "accuracy_band": {**case.accuracy, "target_altitude_m": h},
        "probability_within_accuracy_band": float(np.mean(band)),
        "probability_within_accuracy_band_95ci": [band_lo, band_hi],
        "nominal_within_accuracy_band": nominal_in_band,
        "trim": _trim_summary(case, table),
        "probability_safe_orbit": float(np.mean(safe)),
        "probability_safe_orbit_95ci": [safe_lo, safe_hi],
        "failed_flights": failed,
        "probability_of_exceedance": exceed,
        "injection": injection,
        "injection_note": None
        if sampler.three_d
        else "2-D flight over a non-rotating Earth: the orbit plane is not modelled, "
        "so there is no inclination",
        "peak_loads": {key: _stats(table[out]) for key, out in LOAD_SUMMARY.items()},
        "footprints": {
            body: footprint(table, cols, sampler.three_d)
            for body, cols in sampler.impact_columns.items()
        },
        "nominal_track": nominal_track,
        "corridor_probabilities": corridor_probabilities(table, sampler.impact_columns, case),
        "nominal": nominal,
        "limits": {name: float(np.ravel(v)[0]) for name, v in sampler.fixed.items()},
        "wall_time_s": wall,
        "files": {
            "summary": DISPERSIONS_FILE,
            "samples": f"{DISPERSIONS_DIR}/{DISPERSION_SAMPLES_FILE}",
        },
    }
