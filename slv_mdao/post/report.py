"""``write_report``: figures and a Markdown report of a run folder, without re-optimizing.

Reads the run folder with :func:`slv_mdao.post.history.load_run`, picks the best feasible case of
the recorder (else the least infeasible one), runs the model once at that design (for the
time series, the geometry and the masses), and writes into the run folder:

- ``figures/flight.png`` (paper Fig. 7), ``figures/vehicle.png`` (Fig. 6),
  ``figures/margins.png``, ``figures/convergence.png``, ``figures/motor_pairs.png``,
  ``figures/design_space.png`` (and ``.svg`` on request);
- ``cases.csv``: every recorded case (:meth:`slv_mdao.post.history.RunHistory.to_csv`): every
  evaluated case, or the ones the run's record mode kept (``optimize --record``, which the
  report and the CSV's ``record_mode`` column say);
- ``report.md``: best design vs the paper's Table 6, third stage vs Table 7, constraints
  with margins, run statistics.

The OpenMDAO report plugin (a launcher report beside OpenMDAO's own after ``run_driver``) is
in :mod:`slv_mdao.post.reports_plugin`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from slv_mdao import safe_files
from slv_mdao.data.constraints import BY_OUTPUT
from slv_mdao.errors import InputError
from slv_mdao.feasibility import FEASIBILITY_TOL
from slv_mdao.names import (
    CASES_CSV,
    CERTIFICATE_FIGURE,
    CERTIFICATE_FILE,
    FIGURES_DIR,
    MOTOR_SLOTS,
    REPORT_FILE,
)
from slv_mdao.post.formatting import format_g, format_margin, format_objective
from slv_mdao.post.history import EvaluatedCase, RunHistory, load_run, model_at

#: The paper's Table 6 (optimum values of the variables): the comparison column of the
#: continuous variables when the case has a ``[paper_reference]``.

#: Rows of the trim stage the third stage carries (a case with ``[trim]``): label, unit,
#: key of ``results_of(...)['trim']``.
TRIM_ROWS = (
    ("trim stage mass, with its propellant", "kg", "module_mass_kg"),
    ("trim propellant mass", "kg", "propellant_mass_kg"),
    ("trim velocity budget", "m/s", "delta_v_m_s"),
)

#: Table 7 rows: label, unit, key of ``results_of(...)['stage3']``, scale, paper key.
TABLE7_ROWS = (
    ("third-stage mass", "kg", "total_mass_kg", 1.0, "stage3_total_mass"),
    ("grain mass", "kg", "grain_mass_kg", 1.0, "stage3_grain_mass"),
    ("structural (inert) mass", "kg", "structural_mass_kg", 1.0, "stage3_structural_mass"),
    ("mass fraction", "-", "mass_fraction", 1.0, "stage3_mass_fraction"),
    ("vacuum thrust", "kN", "thrust_vac_N", 1e-3, "stage3_thrust"),
    ("vacuum specific impulse", "N.s/kg", "isp_vac_m_s", 1.0, "stage3_isp"),
    ("expansion ratio", "-", "expansion_ratio", 1.0, "stage3_expansion_ratio"),
    ("burn time", "s", "burn_time_s", 1.0, "stage3_burn_time"),
    ("throat diameter", "m", "throat_diameter_m", 1.0, None),
    ("exit diameter", "m", "exit_diameter_m", 1.0, None),
    ("grain fineness", "-", "grain_fineness", 1.0, None),
    ("case wall thickness", "mm", "case_wall_thickness_mm", 1.0, None),
)


#: The figures of a report (``figures/<name>.png``), in the order they are written; a
#: 3-D flight over the rotating Earth adds :data:`GROUND_TRACK_FIGURE`, a certificate
#: ``certificate``.
REPORT_FIGURES = ("vehicle", "flight", "margins", "convergence", "motor_pairs", "design_space")
GROUND_TRACK_FIGURE = "ground_track"

#: Wall time of a report's fixed part: the imports (Matplotlib), the model built and run at
#: the reported design, ``report.md``. Measured on the paper case on a 2-core machine
#: shared with other work: 2.4 s of imports and 1.5 s for the model (rounded up).
REPORT_START_S = 4.0
#: One figure drawn and written as PNG: 0.8 to 1.1 s each, same machine.
REPORT_FIGURE_S = 1.0
#: One recorded case read from ``cases.sqlite`` and written to ``cases.csv``: 0.06 s for
#: the 271 cases of a 30 x 10 run, same machine (rounded up).
REPORT_CASE_S = 2.0e-4


def report_figures(case: Any | None = None, certificate: bool = False) -> tuple[str, ...]:
    """Names of the figures the report of a run of ``case`` writes.

    Parameters
    ----------
    case : Case or None
        The run's case (a rotating-Earth case adds the ground track); None: the base set.
    certificate : bool
        The report adds a certificate.
    """
    extra = (GROUND_TRACK_FIGURE,) if case is not None and case.site else ()
    return extra + REPORT_FIGURES + (("certificate",) if certificate else ())


def estimate_report_time(
    case: Any | None = None, cases: int | None = None, svg: bool = False
) -> float:
    """Seconds :func:`write_report` takes on a run folder (for the ETA of ``optimize``).

    :data:`REPORT_START_S`, plus :data:`REPORT_FIGURE_S` per figure (twice with SVG), plus
    :data:`REPORT_CASE_S` per recorded case.

    Parameters
    ----------
    case : Case or None
        The run's case (its figures; without ``cases``, its budget is the number of cases).
    cases : int or None
        Recorded cases of the run.
    svg : bool
        Every figure also as SVG.
    """
    if cases is None and case is not None:
        cases = case.optimizer.pop_size * case.optimizer.generations + 2
    n_fig = len(report_figures(case)) * (2 if svg else 1)
    return REPORT_START_S + n_fig * REPORT_FIGURE_S + (cases or 0) * REPORT_CASE_S


def _fmt(v: Any, digits: int = 5) -> str:
    if v is None:
        return ""
    if isinstance(v, (int,)) and not isinstance(v, bool):
        return str(v)
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if not math.isfinite(f):
        return "—"
    return f"{f:.{digits}g}"


def _diff(v: Any, ref: Any) -> str:
    try:
        v, ref = float(v), float(ref)
    except (TypeError, ValueError):
        return ""
    if ref == 0 or not (math.isfinite(v) and math.isfinite(ref)):
        return ""
    return f"{100.0 * (v / ref - 1.0):+.1f} %"


def constraint_rows(prob: Any, case: Any) -> list[tuple[str, str, str, str, float]]:
    """Constraint table rows of the model's current point: (id, quantity, value, limit, g).

    Every row comes from the constraint table (:mod:`slv_mdao.data.constraints`): the
    constrained quantity is read from the model in its display units, the limit from the
    case (with where it came from), the normalized ``g`` from the model.

    Parameters
    ----------
    prob : om.Problem
        A problem of the case's model after ``run_model``.
    case : Case
        The case (its ``constraint_names``, ``constraints`` and ``limit_sources``).
    """
    rows = []
    for name in case.constraint_names:
        c = BY_OUTPUT[name]
        unit, scale = c.display
        label = f"{c.label} ({unit})" if unit else c.label
        if c.sense == "apogee<=":  # shown as the apogee altitude it limits
            val = float(prob.get_val("apogee_altitude", units="m")[0]) * scale
        else:
            val = float(prob.get_val(c.quantity, units=c.units)[0])
            if c.sense == "<=L*ref":
                val /= float(prob.get_val(c.reference, units=c.units)[0])
            else:
                val *= scale
        if c.limit is None:  # a comparison with stage 1
            ref = float(prob.get_val(c.reference, units=c.units)[0]) * scale
            limit = f"{c.relation} stage 1: {_fmt(ref)}"
        else:
            lim = case.constraints[c.limit]
            shown = lim * scale if c.sense not in ("<=L*ref",) else lim
            limit = f"{c.relation} {_fmt(shown)} ({case.limit_sources[c.limit]})"
        rows.append((c.id, label, _fmt(val), limit, float(prob.get_val(name)[0])))
    return rows


def margins_table(prob: Any, case: Any) -> list[str]:
    """The report's constraint table (Markdown lines): value, limit, ``g``, margin, status.

    A constraint on its bound (``|g| <= FEASIBILITY_TOL``) has ``g`` and margin ``0``
    (:func:`slv_mdao.post.formatting.format_g`), never ``-0.000`` or ``-4e-11``.

    Parameters
    ----------
    prob : om.Problem
        A problem of the case's model after ``run_model``.
    case : Case
        The case.
    """
    crow = [
        [
            pid,
            label,
            val,
            limit,
            format_g(g),
            format_margin(g),
            "ok" if g <= FEASIBILITY_TOL else "**violated**",
        ]
        for pid, label, val, limit, g in constraint_rows(prob, case)
    ]
    return _table(["id", "quantity", "value", "limit", "g", "margin", "status"], crow)


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def evidence_section(result: dict[str, Any]) -> list[str]:
    """The per-pair stage's table: every motor pair, its status and the gap to the best."""
    rows = []
    for r in result["evidence"]:
        gap = r.get("gap")
        rows.append(
            [
                f"{r['motors'][0]} + {r['motors'][1]}",
                r["status"],
                r["reason"],
                f"{100 * gap:+.2f} %" if isinstance(gap, (int, float)) else "",
                f"{r.get('evaluations', 0):,}",
            ]
        )
    return [
        "## Evidence: every motor pair",
        "",
        f"{result.get('evidence_headline', '')}. A pair is *proven infeasible* by a bound "
        "that no trajectory can beat, *bounded out* when its gross-mass floor is above the "
        "incumbent, or optimized by SLSQP from several starts: *feasible* at its best, or "
        "*infeasible from all starts* (its own optimum, not a proof).",
        "",
        *_table(["motors", "status", "why", "gap to the best", "evaluations"], rows),
        "",
    ]


def _run_statistics(run: RunHistory) -> list[str]:
    r = run.result
    gens = run.generations()
    rows = [
        [
            "status",
            "finished"
            if run.complete
            else (
                f"{run.status}: best design so far (result.json)"
                if r is not None
                else f"{run.status}: no result.json, statistics from the recorder only"
            ),
        ],
        ["recorded cases", str(len(run.cases))],
        ["recorded", run.recorded],
        ["GA evaluations in the recorder", str(len(run.ga_cases()))],
        ["failed evaluations in the recorder", str(run.n_failed)],
        ["feasible evaluations", str(run.n_feasible)],
        ["generations recorded", str(len(gens))],
        ["generation of a case", run.generation_source],
    ]
    if r is not None:
        failed = r.get("failed_evaluations") or {}
        rows += [
            ["algorithm", str(r.get("algorithm"))],
            [
                "population / generations / seed",
                f"{r.get('pop_size')} / {r.get('generations')} / {r.get('seed')}",
            ],
            ["evaluations (driver)", str(r.get("evaluations"))],
            [
                "failed evaluations (driver)",
                f"{sum(failed.values())} ("
                + ", ".join(f"{k} {v}" for k, v in failed.items())
                + ")",
            ],
            ["wall time", f"{_fmt(r.get('wall_time_s'), 4)} s"],
            ["time per evaluation", f"{_fmt(r.get('time_per_evaluation_ms'), 3)} ms"],
        ]
    else:  # the settings the run started with (run.json), else the effective case.toml
        st = run.settings or {}
        where = "run.json" if st else "case.toml"
        opt = run.case.optimizer
        rows += [
            ["algorithm", f"{st.get('algorithm', opt.algorithm)} ({where})"],
            [
                "population / generations / seed",
                f"{st.get('pop_size', opt.pop_size)} / {st.get('generations', opt.generations)}"
                f" / {st.get('seed', opt.seed)} ({where})",
            ],
            ["wall time", "unknown (killed run)"],
        ]
    return _table(["quantity", "value"], rows)


def _design_table(run: RunHistory, best: EvaluatedCase, res: dict[str, Any]) -> list[str]:
    paper = run.case.paper_reference
    ref = paper or {}
    header = ["variable", "lower", "upper", "this run"] + (["paper", "diff"] if ref else [])
    rows = []
    for slot in MOTOR_SLOTS:
        ids = sorted(m.id for m in run.case.candidates[slot])
        row = [slot, str(ids[0]), str(ids[-1]), str(best.design[slot])]
        if ref:
            row += [_fmt(ref.get(slot)), ""]
        rows.append(row)
    for name, var in run.case.variables.items():
        unit = f" ({var.units})" if var.units else ""
        row = [name + unit, _fmt(var.lower), _fmt(var.upper), _fmt(best.design[name])]
        if ref:
            row += [_fmt(ref.get(name)), _diff(best.design[name], ref.get(name))]
        rows.append(row)
    for label, val, key in (
        ("gross lift-off mass (kg)", res["gross_mass_kg"], "gross_mass"),
        ("vehicle length (m)", res["length_m"], "vehicle_length"),
    ):
        row = [label, "", "", _fmt(val)]
        if ref:
            row += [_fmt(ref.get(key)), _diff(val, ref.get(key))]
        rows.append(row)
    return _table(header, rows)


def _stage3_table(run: RunHistory, res: dict[str, Any]) -> list[str]:
    paper = run.case.paper_reference
    header = ["quantity", "unit", "this run"] + (["paper", "diff"] if paper else [])
    rows = []
    for label, unit, key, scale, pkey in TABLE7_ROWS:
        val = res["stage3"][key] * scale
        row = [label, unit, _fmt(val)]
        if paper:
            pval = paper.get(pkey) if pkey else None
            if pval is not None and pkey == "stage3_thrust":
                pval = pval * 1e-3
            row += [_fmt(pval), _diff(val, pval)]
        rows.append(row)
    trim = res.get("trim")  # a case with [trim]: the stage it carries
    for label, unit, key in TRIM_ROWS if trim else ():
        rows.append([label, unit, _fmt(trim[key])] + (["", ""] if paper else []))
    return _table(header, rows)


def write_report(
    run_dir: Path, svg: bool = False, certificate: Path | None = None, allow_import: bool = False
) -> Path:
    """Write the figures and ``report.md`` of a run folder.

    Everything is checked before the first file is written: the folder (a run folder whose
    recorder is of the known format, that this process can write into), its ``case.toml``
    and the certificate.

    Parameters
    ----------
    run_dir : Path
        Folder written by ``slv-mdao optimize`` (finished or interrupted).
    svg : bool
        Also write every figure as SVG.
    certificate : Path or None
        A ``certificate.json`` of ``slv-mdao enumerate`` to add (table and bar chart, and
        the run's gap to the certificate's best); default: ``run_dir/certificate.json``
        if it exists.
    allow_import : bool
        Accept a ``module:Class`` objective in the folder's ``case.toml`` (its module is
        imported to run the model at the reported design).

    Returns
    -------
    Path
        The written ``report.md``.

    Raises
    ------
    InputError
        If ``run_dir`` is not a run folder (see :func:`slv_mdao.post.history.load_run`),
        cannot be written, or ``certificate`` is not a certificate.
    """
    from slv_mdao.post.certificate_report import read_certificate

    run_dir = Path(run_dir)
    cert_path = Path(certificate) if certificate else run_dir / CERTIFICATE_FILE
    cert = None
    if certificate is not None or cert_path.is_file():
        cert = read_certificate(cert_path, "--certificate" if certificate else CERTIFICATE_FILE)
    run = load_run(run_dir, allow_import=allow_import)
    fig_dir = run_dir / FIGURES_DIR
    with safe_files.Batch(run_dir) as batch:  # every file renamed into place at the end
        _check_links(batch, run_dir, fig_dir, svg, run.case)
        _check_writable(run_dir, fig_dir, svg, run.case)
        best, feasible = run.best()
        cert_lines: list[str] = []
        cert_fig = None
        if cert is not None:  # in memory, before anything is written
            cert_lines, cert_fig = _certificate_section(cert_path, cert, best, feasible)
        return _write_files(batch, run, run_dir, fig_dir, svg, best, feasible, cert_lines, cert_fig)


def _check_links(batch: safe_files.Batch, run_dir: Path, fig_dir: Path, svg: bool, case) -> None:
    """Refuse a link or special file at any file the report writes, before it writes."""
    batch.make_dir(fig_dir)
    for p in _targets(run_dir, fig_dir, svg, case):
        batch.check(p)


def _write_files(
    batch: safe_files.Batch,
    run: RunHistory,
    run_dir: Path,
    fig_dir: Path,
    svg: bool,
    best: EvaluatedCase | None,
    feasible: bool,
    cert_lines: list[str],
    cert_fig: Any,
) -> Path:
    """Stage ``cases.csv``, the figures and ``report.md`` of a run folder in ``batch``."""
    from slv_mdao.model.results import results_of, timeseries_of
    from slv_mdao.post.plots.history import plot_convergence, plot_design_space, plot_motor_pairs
    from slv_mdao.post.plots.vehicle import vehicle_geometry

    with batch.open(run_dir / CASES_CSV, "w", newline="") as fh:
        run.write_csv(fh)
    figures: dict[str, Any] = {}
    lines = [
        f"# Launcher report: {run.case.title}",
        "",
        f"Run folder `{run_dir}`; case `{run.case.source}`; objective `{run.objective_name}`.",
        "",
    ]
    if best is None and run.record_mode != "all":
        lines += [
            f"**No design recorded**: this run records {run.recorded}, and none was; "
            "`result.json` holds its final point.",
            "",
        ]
    elif best is None:
        lines += ["**No successful evaluation in this run**: no design to show.", ""]
    else:
        prob = model_at(run.case, best.design)
        res, ts = results_of(prob, run.case), timeseries_of(prob)
        figures.update(_design_figures(run, best, feasible, res, ts, vehicle_geometry(prob)))
        lines += _design_sections(run, best, feasible, prob, res, ts)
    if run.result is not None and run.result.get("evidence"):
        lines += evidence_section(run.result)
    figures["convergence"] = plot_convergence(run)
    figures["motor_pairs"] = plot_motor_pairs(run)
    figures["design_space"] = plot_design_space(run)
    lines += ["## Run statistics", ""]
    lines += _run_statistics(run)
    lines += [
        "",
        "![convergence](figures/convergence.png)",
        "",
        "![motor pairs](figures/motor_pairs.png)",
        "",
        "![design space](figures/design_space.png)",
        "",
        f"`{CASES_CSV}`: {run.recorded}.",
        "",
    ]
    if cert_fig is not None:
        lines += cert_lines
        figures["certificate"] = cert_fig
    for name, fig in figures.items():
        batch.savefig(fig_dir / f"{name}.png", fig, dpi=110)
        if svg:
            batch.savefig(fig_dir / f"{name}.svg", fig)
    path = run_dir / REPORT_FILE
    batch.write_text(path, "\n".join(lines))
    return path


def _targets(run_dir: Path, fig_dir: Path, svg: bool, case: Any) -> list[Path]:
    """Every file the report of a run folder writes."""
    targets = [run_dir / REPORT_FILE, run_dir / CASES_CSV]
    return targets + [
        fig_dir / f"{f}.{ext}"
        for f in report_figures(case)
        for ext in (("png", "svg") if svg else ("png",))
    ]


def _check_writable(run_dir: Path, fig_dir: Path, svg: bool, case: Any = None) -> None:
    """Refuse a run folder the report cannot write into, before anything is written."""
    import os

    from slv_mdao.storage.folder import check_writable_folder

    check_writable_folder(run_dir, "run_dir")
    if fig_dir.exists():
        check_writable_folder(fig_dir, "run_dir")
    for p in _targets(run_dir, fig_dir, svg, case):
        if p.is_dir() or (p.exists() and not os.access(p, os.W_OK)):
            raise InputError("command line", "run_dir", str(p), "cannot be written")


def _design_figures(
    run: RunHistory, best: EvaluatedCase, feasible: bool, res: dict, ts: dict, geo: dict
) -> dict[str, Any]:
    """Vehicle, flight and margins figures of the reported design."""
    from slv_mdao.post.plots.flight import plot_flight, plot_ground_track
    from slv_mdao.post.plots.margins import plot_margins
    from slv_mdao.post.plots.vehicle import plot_vehicle

    kind = "best feasible design" if feasible else "least infeasible design"
    extra = {}
    if "latitude" in ts:  # a 3-D flight over the rotating Earth
        extra["ground_track"] = plot_ground_track(
            ts,
            title=f"ground track of the {kind}",
            impacts=res.get("impacts"),
            keepout=[z["polygon"] for z in run.case.range.get("keepout", [])],
        )
    return {
        **extra,
        "vehicle": plot_vehicle(geo),
        "flight": plot_flight(
            ts,
            run.case.constraints,
            title=f"flight of the {kind} (case {best.index})",
            orbit=res["orbit"],
            impacts=res.get("impacts"),
        ),
        "margins": plot_margins(res["constraints"], title=f"constraint margins of the {kind}"),
    }


def _design_sections(
    run: RunHistory, best: EvaluatedCase, feasible: bool, prob: Any, res: dict, ts: dict
) -> list[str]:
    """The report's sections on the reported design.

    Variables, stage 3, constraints, flight and orbit.
    """
    kind = "Best feasible design" if feasible else "No feasible design: least infeasible design"
    lines = [
        f"**{kind}**: recorder case {best.index} (generation "
        f"{best.generation if best.generation is not None else 're-evaluation'}), "
        f"{run.objective_name} = {format_objective(best.objective, run.objective_name)}, "
        "violation "
        f"{_fmt(best.violation, 4)}.",
        "",
    ]
    if not feasible:
        if run.status == "running":
            why = "The run is still running and has found no feasible design yet"
        elif not run.complete:
            why = f"The run stopped ({run.status}) before it found a feasible design"
        else:
            why = "The GA ended without a feasible design"
        lines += [
            f"{why}; the tables and figures show the least infeasible case (smallest sum "
            "of positive constraint values).",
            "",
        ]
    lines += ["![vehicle](figures/vehicle.png)", "", "## Design variables (paper Table 6)", ""]
    lines += _design_table(run, best, res)
    lines += ["", "## Third stage (paper Table 7)", ""]
    lines += _stage3_table(run, res)
    mode = {"paper": "the paper's Table 4 form", "orbit": "the injection orbit"}
    lines += [
        "",
        f"## Constraints (targets = {run.case.targets!r}: {mode[run.case.targets]})",
        "",
        "g is the normalized constraint value (feasible when g <= "
        f"{FEASIBILITY_TOL:g}); margin = -g. Each limit says where it came from "
        "(the mission, the case file or the command line).",
        "",
    ]
    lines += margins_table(prob, run.case)
    lines += [
        "",
        "![margins](figures/margins.png)",
        "",
        "## Flight (paper Fig. 7)",
        "",
        "![flight](figures/flight.png)",
        "",
    ]
    if "latitude" in ts:
        lines += ["![ground track](figures/ground_track.png)", ""]
    tr = res["trajectory"]
    lines += [
        f"Final altitude {tr['final_altitude_m'] / 1e3:.1f} km, final velocity "
        f"{tr['final_velocity_m_s']:.1f} m/s, ground range {tr['range_km']:.0f} km, "
        f"time of stage-3 burnout {float(ts['t'][-1]):.1f} s (the model's flight "
        "ends there).",
        "",
    ]
    lines += impact_section(res.get("impacts") or {})
    orb = res["orbit"]
    target = _fmt(run.case.mission["orbit_altitude"] / 1e3, 6)
    mean = "elements" in orb  # J2: mean elements, the osculating ones beside them
    osculating = []
    if mean:
        for label, key, scale, digits in (
            ("perigee altitude (km)", "osculating_perigee_altitude_m", 1e-3, 6),
            ("apogee altitude (km)", "osculating_apogee_altitude_m", 1e-3, 6),
            ("eccentricity", "osculating_eccentricity", 1.0, 4),
            ("semi-major axis (km)", "osculating_semi_major_axis_m", 1e-3, 6),
        ):
            osculating.append([f"osculating {label}", _fmt(orb[key] * scale, digits), ""])
    lines += [
        "## Orbit at injection (mean elements, J2 short-period terms removed)"
        if mean
        else "## Orbit at injection (two-body)",
        "",
        *_table(
            ["quantity", "value", "target"],
            [
                ["perigee altitude (km)", _fmt(orb["perigee_altitude_m"] / 1e3, 6), target],
                ["apogee altitude (km)", _fmt(orb["apogee_altitude_m"] / 1e3, 6), target],
                ["eccentricity", _fmt(orb["eccentricity"], 4), "0"],
                ["semi-major axis (km)", _fmt(orb["semi_major_axis_m"] / 1e3, 6), ""],
                *osculating,
                *_plane_rows(orb, run.case.mission),
            ],
        ),
        "",
    ]
    return lines


#: Names of the dropped bodies in the report.
_BODY_NAMES = {
    "stage1": "stage 1",
    "stage2": "stage 2",
    "fairing": "fairing",
    "stage3": "stage 3 + payload",
}


def impact_section(impacts: dict[str, Any]) -> list[str]:
    """The report's section on the impact points of the dropped bodies (none: no lines)."""
    if not impacts:
        return []
    rows = []
    three_d = any(imp.get("latitude_deg") is not None for imp in impacts.values())
    for body, imp in impacts.items():
        sep = imp["separation"]
        where = []
        if three_d:
            where = [_fmt(imp["latitude_deg"], 5), _fmt(imp["longitude_deg"], 5)]
        rows.append(
            [
                _BODY_NAMES.get(body, body),
                _fmt(sep["time_s"], 4),
                _fmt(sep["altitude_m"] / 1e3, 4),
                _fmt(sep["speed_m_s"], 4),
                _fmt(imp["ballistic_coefficient_kg_m2"], 3),
                *where,
                _fmt(imp["downrange_km"], 5) if imp["impacted"] else "in orbit",
                _fmt(imp["time_s"], 5) if imp["impacted"] else "",
            ]
        )
    head = ["body", "separation (s)", "altitude (km)", "speed (m/s)", "m/(C_D A) (kg/m^2)"]
    head += ["latitude (deg)", "longitude (deg)"] if three_d else []
    head += ["downrange (km)", "impact (s after lift-off)"]
    note = (
        "on the rotating Earth; latitude and longitude geocentric on the model sphere"
        if three_d
        else "over the non-rotating Earth of the 2-D flight, which has no position on the "
        "globe: downrange only"
    )
    return [
        "## Impact points",
        "",
        "Each dropped body flown ballistically from its separation state to the ground "
        f"(tumbling-body drag, docs/trajectory.md), {note}.",
        "",
        *_table(head, rows),
        "",
    ]


def _plane_rows(orb: dict[str, Any], mission: dict[str, Any]) -> list[list[str]]:
    """Inclination and RAAN rows of the orbit table, after a 3-D flight (else none)."""
    if orb.get("inclination_deg") is None:
        return []
    target = mission.get("inclination")
    return [
        [
            "inclination (deg)",
            _fmt(orb["inclination_deg"], 5),
            "" if target is None else _fmt(target, 5),
        ],
        ["RAAN from Greenwich at lift-off (deg)", _fmt(orb["raan_deg"], 5), ""],
    ]


def _certificate_section(
    cert_path: Path, cert: dict[str, Any], best: EvaluatedCase | None, feasible: bool
) -> tuple[list[str], Any]:
    """The certificate's section and figure (``cert`` read by ``read_certificate``)."""
    from slv_mdao.post.plots.certificate import certificate_markdown, plot_certificate

    try:
        cert_fig = plot_certificate(cert)
        table = certificate_markdown(cert)
    except (ValueError, KeyError, TypeError, IndexError) as exc:
        raise InputError(
            "command line",
            "--certificate",
            str(cert_path),
            f"not a certificate.json ({type(exc).__name__}: {exc})",
        ) from None
    lines = ["## Certificate (slv-mdao enumerate)", "", f"From `{cert_path}`.", ""]
    if cert.get("best") and best is not None and feasible:
        gap = best.objective / cert["best"]["objective"] - 1.0
        lines += [
            f"This run's best is {100 * gap:+.3f} % from the certificate's best "
            f"(motors {cert['best']['motors'][0]} + {cert['best']['motors'][1]}, "
            f"{format_objective(cert['best']['objective'], cert.get('objective'), 2)}).",
            "",
        ]
    lines += [f"![certificate](figures/{CERTIFICATE_FIGURE})", "", *table, ""]
    return lines, cert_fig
