"""Command-line interface: ``slv-mdao`` and its subcommands.

``evaluate``, ``optimize``, ``enumerate``, ``study``, ``capability``, ``dispersions``,
``aero``, ``n2``, ``report``, ``cases``.

Bad input (a malformed case file, an unknown motor id, reversed bounds, a non-finite value,
a flag out of range, an output path that cannot be written, a run folder that is not one)
prints one line naming the field or flag and the value and exits with code 2, without a
traceback, before any work starts. Nothing from a case file or a run folder runs as code:
a ``module:Class`` objective needs ``--allow-import`` (``docs/security.md``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from slv_mdao.cli.cases_cmd import add_cases_parser, case_argument
from slv_mdao.cli.checks import (
    check_input_folder,
    check_output_file,
    check_output_folder,
    image_suffixes,
)
from slv_mdao.errors import InputError
from slv_mdao.names import (
    CERTIFY_DEFAULTS,
    EVIDENCE_MODES,
    OPTIMIZE_RECORD,
    RECORD_MODES,
    RESULT_FILE,
    STUDY_RECORD,
)
from slv_mdao.optimization.parallel import barrier, is_root

EXIT_INPUT_ERROR = 2  # also slv_mdao.storage.folder.EXIT_INPUT_ERROR


def _parse_sets(items: Sequence[str] | None) -> dict[str, str]:
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InputError("command line", "--set", item, "expected NAME=VALUE")
        out[name.strip()] = value.strip()
    return out


def _load(args: argparse.Namespace):
    """The resolved case of a command.

    The file, then ``--set``, then ``--objective`` and the optimizer flags, so that every
    path (workers, run folders, reports) sees them.
    """
    from slv_mdao.case import load_case

    case = load_case(case_argument(args.case), allow_import=args.allow_import)
    sets = _parse_sets(getattr(args, "set", None))
    if sets:
        case = case.with_overrides(sets)
    return case.with_settings(
        objective=getattr(args, "objective", None),
        algorithm=getattr(args, "algorithm", None),
        pop_size=getattr(args, "pop", None),
        generations=getattr(args, "gen", None),
        evidence=getattr(args, "evidence", None),
    )


def _command_line(args: argparse.Namespace) -> str:
    import shlex

    return " ".join(shlex.quote(a) for a in ["slv-mdao", *args.argv])


def format_evaluation(res: dict[str, Any], paper: dict[str, Any] | None = None) -> str:
    """A readable table of one evaluation, with the paper's values beside where known."""
    paper = paper or {}
    s3 = res["stage3"]
    tr = res["trajectory"]
    rows = [
        ("gross lift-off mass", "kg", res["gross_mass_kg"], paper.get("gross_mass")),
        ("vehicle length", "m", res["length_m"], paper.get("vehicle_length")),
        ("cost to first launch", "MUSD", res["total_cost_MUSD"], None),
        ("development time", "month", res["development_time_month"], None),
        ("stage-3 total mass", "kg", s3["total_mass_kg"], paper.get("stage3_total_mass")),
        ("stage-3 grain mass", "kg", s3["grain_mass_kg"], paper.get("stage3_grain_mass")),
        (
            "stage-3 structural mass",
            "kg",
            s3["structural_mass_kg"],
            paper.get("stage3_structural_mass"),
        ),
        ("stage-3 mass fraction", "-", s3["mass_fraction"], paper.get("stage3_mass_fraction")),
        *(
            [
                ("trim stage mass", "kg", res["trim"]["module_mass_kg"], None),
                ("trim propellant mass", "kg", res["trim"]["propellant_mass_kg"], None),
                ("trim velocity budget", "m/s", res["trim"]["delta_v_m_s"], None),
            ]
            if "trim" in res
            else []
        ),
        ("stage-3 vacuum thrust", "N", s3["thrust_vac_N"], paper.get("stage3_thrust")),
        ("stage-3 vacuum Isp", "m/s", s3["isp_vac_m_s"], paper.get("stage3_isp")),
        (
            "stage-3 expansion ratio",
            "-",
            s3["expansion_ratio"],
            paper.get("stage3_expansion_ratio"),
        ),
        ("stage-3 burn time", "s", s3["burn_time_s"], paper.get("stage3_burn_time")),
        ("stage-3 exit diameter", "m", s3["exit_diameter_m"], None),
        ("stage-3 grain fineness", "-", s3["grain_fineness"], None),
        ("final altitude", "km", tr["final_altitude_m"] / 1e3, None),
        ("final velocity", "m/s", tr["final_velocity_m_s"], None),
        ("final flight-path angle", "deg", tr["final_flight_path_angle_deg"], None),
        ("range", "km", tr["range_km"], None),
        ("max dynamic pressure", "kPa", tr["max_dynamic_pressure_Pa"] / 1e3, None),
        ("max axial load factor", "-", tr["max_axial_load_factor"], None),
        ("max normal load factor", "-", tr["max_normal_load_factor"], None),
        ("Mach at pitch-over end", "-", tr["pitchover_end_mach"], None),
        ("lift-off thrust/weight", "-", tr["liftoff_thrust_to_weight"], None),
        ("stage-3 thrust/weight", "-", tr["stage3_thrust_to_weight"], None),
        ("orbit: perigee altitude", "km", res["orbit"]["perigee_altitude_m"] / 1e3, None),
        ("orbit: apogee altitude", "km", res["orbit"]["apogee_altitude_m"] / 1e3, None),
        ("orbit: eccentricity", "-", res["orbit"]["eccentricity"], None),
        ("orbit: semi-major axis", "km", res["orbit"]["semi_major_axis_m"] / 1e3, None),
    ]
    if "elements" in res["orbit"]:  # J2: the rows above are mean elements
        orb = res["orbit"]
        rows += [
            ("osculating perigee alt.", "km", orb["osculating_perigee_altitude_m"] / 1e3, None),
            ("osculating apogee alt.", "km", orb["osculating_apogee_altitude_m"] / 1e3, None),
            ("osculating eccentricity", "-", orb["osculating_eccentricity"], None),
        ]
    if "inclination_deg" in res["orbit"]:  # a 3-D flight over the rotating Earth
        rows += [
            ("relative velocity", "m/s", tr["final_relative_velocity_m_s"], None),
            ("orbit: inclination", "deg", res["orbit"]["inclination_deg"], None),
            ("orbit: RAAN (Greenwich)", "deg", res["orbit"]["raan_deg"], None),
        ]
    d = res["design"]
    lines = [
        f"objective: {res['objective']['name']} = {res['objective']['value']:.6g}",
        f"motors: stage 1 = {d['stage1_motor']}, stage 2 = {d['stage2_motor']}",
        f"{'quantity':<26}{'unit':>7}{'model':>14}{'paper':>12}{'diff':>9}",
    ]
    for label, unit, val, ref in rows:
        ref_s = f"{ref:12.5g}" if ref is not None else f"{'':12}"
        diff = f"{100 * (val / ref - 1):+8.2f}%" if ref else f"{'':9}"
        lines.append(f"{label:<26}{unit:>7}{val:14.6g}{ref_s}{diff}")
    from slv_mdao.feasibility import FEASIBILITY_TOL

    lines.append(
        f"constraints (targets = {res['targets']!r}; g <= {FEASIBILITY_TOL:g} "
        "feasible; limit and where it came from):"
    )
    limit_of = {v["constraint"]: v for v in res["limits"].values()}
    from slv_mdao.data.constraints import BY_OUTPUT

    for name, g in res["constraints"].items():
        lim = limit_of.get(BY_OUTPUT[name].id)
        lim_s = f"{lim['value']:.6g} ({lim['source']})" if lim else ""
        lines.append(
            f"  {name:<30}{g:+10.4f}  {'ok' if g <= FEASIBILITY_TOL else 'VIOLATED':<9}{lim_s}"
        )
    lines.append(f"feasible: {res['feasible']}")
    return "\n".join(lines)


def cmd_evaluate(args: argparse.Namespace) -> int:
    """``evaluate``: run the model once at the case's initial design."""
    from slv_mdao.model.results import evaluate, json_safe, timeseries_of

    if args.timeseries:
        check_output_file(args.timeseries, "--timeseries")
    case = _load(args)
    prob, res = evaluate(case)
    if args.timeseries:
        from slv_mdao.trajectory.trajectory_comp import write_timeseries_csv

        write_timeseries_csv(args.timeseries, timeseries_of(prob))
    if args.json:
        print(json.dumps(json_safe(res), indent=2))
    else:
        print(format_evaluation(res, case.paper_reference))
    return 0


def cmd_aero(args: argparse.Namespace) -> int:
    """``aero``: print (and plot) the aerodynamic tables of the case's vehicle."""
    from slv_mdao.aerodynamics.tables_report import format_tables, plot_tables
    from slv_mdao.model.results import evaluate

    if args.plot:
        check_output_file(args.plot, "--plot", image_suffixes())
    case = _load(args)
    prob, _ = evaluate(case)
    mach = prob.model.trajectory.aero.options["mach"]
    alpha = prob.model.trajectory.aero.options["alpha_deg"]
    cd, cl, sref = (prob.get_val(n) for n in ("CD", "CL", "reference_area"))
    print(format_tables(mach, alpha, cd, cl, sref))
    if args.plot:
        fig = plot_tables(mach, alpha, cd, cl, sref)
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")
    return 0


def cmd_n2(args: argparse.Namespace) -> int:
    """``n2``: write OpenMDAO's N2 diagram of the model."""
    import openmdao.api as om

    from slv_mdao.model.problem import build_problem

    check_output_file(args.out, "--out", (".html",))
    case = _load(args)
    prob = build_problem(case)
    prob.final_setup()
    om.n2(prob, outfile=args.out, show_browser=False)
    print(f"wrote {args.out}")
    return 0


def _refuse_with_resume(args: argparse.Namespace, flags: Sequence[str], what: str) -> None:
    """``--resume`` continues with the folder's own case and settings: refuse any other.

    The first of ``flags`` (argparse destinations, in the order they are reported) that
    the command line gives is refused in one line.
    """
    for f in flags:
        value = getattr(args, f)
        if value not in (None, [], False):
            raise InputError(
                "command line",
                f if f == "case" else f"--{f}",
                value,
                f"not with --resume (the {what} continues with its own case and settings)",
            )


def cmd_optimize(args: argparse.Namespace) -> int:
    """``optimize``: the GA, then (unless ``--no-report``) the run folder's report."""
    from slv_mdao.optimization.run import optimize
    from slv_mdao.post.report import estimate_report_time, write_report
    from slv_mdao.post.summary import format_summary

    if args.resume is not None:
        from slv_mdao.case import load_case
        from slv_mdao.names import CASE_FILE
        from slv_mdao.optimization.run import resume

        _refuse_with_resume(
            args,
            ("overwrite", "case", "set", "pop", "gen", "seed", "out", "algorithm", "objective")
            + ("objectives", "record", "evidence", "reliability"),
            "run",
        )
        folder = check_input_folder(args.resume, "--resume")
        result = resume(
            folder,
            progress=not args.quiet,
            command=_command_line(args),
            allow_import=args.allow_import,
            report_s=0.0 if args.no_report else estimate_report_time(),
        )
        case = load_case(folder / CASE_FILE, allow_import=args.allow_import)
    else:
        if args.case is None:
            raise InputError("command line", "case", None, "a case file or --resume RUN_DIR")
        if args.out is not None:
            check_output_folder(args.out, "--out")
        if args.objectives is not None:
            if args.reliability is not None:
                raise InputError(
                    "command line",
                    "--reliability",
                    args.reliability,
                    "not with --objectives (a reliability-based design has one objective)",
                )
            return _optimize_front(args)
        if args.reliability is not None:
            return _optimize_reliable(args)
        case = _load(args)
        result = optimize(
            case,
            seed=args.seed,
            out_dir=args.out,
            progress=not args.quiet,
            command=_command_line(args),
            overwrite=args.overwrite,
            record=OPTIMIZE_RECORD if args.record is None else args.record,
            report_s=0.0 if args.no_report else estimate_report_time(case),
        )
    if is_root():  # under mpiexec, rank 0 writes the report and prints
        if not args.no_report:
            write_report(Path(result["out_dir"]), allow_import=args.allow_import)
        print(format_summary(result, case))
    return 0 if result.get("best") is not None else 1


def _optimize_reliable(args: argparse.Namespace) -> int:
    """``optimize --reliability P``: SORA cycles of the search, each verified by samples."""
    from slv_mdao.names import RELIABILITY_FILE
    from slv_mdao.optimization.reliability import format_reliability, optimize_reliable
    from slv_mdao.post.report import write_report
    from slv_mdao.storage.folder import default_run_dir

    _check_reliability(args.reliability)
    case = _load(args).with_settings(seed=args.seed)
    if args.out is not None:
        out = Path(args.out)
    else:
        base = default_run_dir(case)
        out = base.with_name(f"{base.name}-reliability-{args.reliability:g}")
    summary = optimize_reliable(
        case,
        args.reliability,
        out,
        progress=not args.quiet,
        command=_command_line(args),
        overwrite=args.overwrite,
        record=OPTIMIZE_RECORD if args.record is None else args.record,
    )
    robust = summary.get("robust")
    if not args.no_report and robust is not None:
        write_report(out / robust["run_dir"], allow_import=args.allow_import)
    print(format_reliability(summary))
    print(f"wrote {out / RELIABILITY_FILE}")
    return 0 if summary["accepted"] else 1


def _check_reliability(probability: float) -> None:
    """``--reliability P``: P within its range, and one process (not under ``mpiexec``)."""
    from slv_mdao.data.reliability import PROBABILITY_RANGE
    from slv_mdao.optimization.parallel import size

    reason = PROBABILITY_RANGE.problem(probability)
    if reason:
        raise InputError("command line", "--reliability", probability, reason)
    if size() > 1:
        raise InputError(
            "command line",
            "--reliability",
            probability,
            f"runs on one process, not under mpiexec ({size()} ranks); its cycles use "
            "--workers (enumerate) or the case's search",
        )


def _enumerate_reliable(args: argparse.Namespace) -> int:
    """``enumerate --reliability P``: SORA cycles of the certificate, each verified."""
    from slv_mdao.names import CERTIFICATE_FILE, RELIABILITY_FILE
    from slv_mdao.optimization.certificate import default_certificate_dir
    from slv_mdao.optimization.reliability import (
        format_reliability,
        optimize_reliable,
        search_by_enumerate,
    )
    from slv_mdao.post.certificate_report import write_certificate_report
    from slv_mdao.storage.json_files import read_folder_json

    _check_reliability(args.reliability)
    case = _load(args)
    if args.out is not None:
        out = Path(args.out)
    else:
        base = default_certificate_dir(case, args.seed)
        out = base.with_name(f"{base.name}-reliability-{args.reliability:g}")
    search = search_by_enumerate(
        workers=args.workers,
        progress=not args.quiet,
        command=_command_line(args),
        seed=args.seed,
        n_starts=args.starts,
        maxiter=args.maxiter,
        ga_budget=args.ga_budget,
    )
    summary = optimize_reliable(
        case,
        args.reliability,
        out,
        search=search,
        progress=not args.quiet,
        command=_command_line(args),
        overwrite=args.overwrite,
    )
    for row in summary["cycles"]:  # each cycle's certificate, with its figure
        folder = out / row["run_dir"]
        cert = read_folder_json(folder / CERTIFICATE_FILE, optional=True)
        if cert is not None:
            write_certificate_report(cert, folder)
    print(format_reliability(summary))
    print(f"wrote {out / RELIABILITY_FILE}")
    return 0 if summary["accepted"] else 1


def _optimize_front(args: argparse.Namespace) -> int:
    """``optimize --objectives A,B[,C]``: the Pareto front, ``pareto.csv`` and its figure."""
    from slv_mdao.optimization.pareto import (
        default_front_dir,
        format_front,
        optimize_front,
        parse_objectives,
    )
    from slv_mdao.post.plots.pareto import write_front_figure

    objectives = parse_objectives(args.objectives)
    if args.algorithm is not None:
        raise InputError(
            "command line",
            "--algorithm",
            args.algorithm,
            "not with --objectives (a front is searched by MixedVariableGA with "
            "rank-and-crowding survival; its end runs use the case's [optimizer] algorithm)",
        )
    if args.objective is not None:
        raise InputError(
            "command line", "--objective", args.objective, "not with --objectives (give one)"
        )
    if args.record is not None:
        raise InputError(
            "command line", "--record", args.record, "not with --objectives (a front records all)"
        )
    case = _load(args).with_settings(seed=args.seed)
    out = Path(args.out) if args.out is not None else default_front_dir(case, objectives)
    result = optimize_front(
        case,
        objectives,
        out,
        progress=not args.quiet,
        command=_command_line(args),
        overwrite=args.overwrite,
    )
    if not args.no_report:
        write_front_figure(out)
    print(format_front(result))
    return 0 if result["front"] else 1


def cmd_enumerate(args: argparse.Namespace) -> int:
    """``enumerate``: the certificate, then its report and figure."""
    from slv_mdao.optimization.certificate import enumerate_pairs
    from slv_mdao.post.certificate_report import format_certificate, write_certificate_report

    if args.budget is not None:
        raise InputError(
            "command line",
            "--budget",
            args.budget,
            "was never a cap on evaluations and is renamed --starts (SLSQP starts per pair, "
            "about 3,000 evaluations each)",
        )
    if args.reliability is not None:
        if args.resume is not None:
            raise InputError(
                "command line",
                "--reliability",
                args.reliability,
                "not with --resume (a reliability-based design starts afresh)",
            )
        if args.case is None:
            raise InputError("command line", "case", None, "a case file is needed")
        if args.out is not None:
            check_output_folder(args.out, "--out")
        return _enumerate_reliable(args)
    if args.resume is not None:
        from slv_mdao.case import load_case
        from slv_mdao.names import CASE_FILE
        from slv_mdao.storage.folder import read_settings

        folder = check_input_folder(args.resume, "--resume")
        st = read_settings(folder)
        if st is None or st.get("command_kind") != "enumerate":
            raise InputError("command line", "--resume", str(folder), "holds no certificate")
        missing = [k for k in ("seed", "starts_per_pair", "maxiter", "ga_budget") if k not in st]
        if missing:
            raise InputError(
                "command line", "--resume", str(folder), f"run.json has no {missing[0]}"
            )
        for flag, val in (("case", args.case), ("--out", args.out), ("--set", args.set)):
            if val:
                raise InputError(
                    "command line", flag, val, "not with --resume (the folder's case is used)"
                )
        if args.objective or args.overwrite:
            flag = "--objective" if args.objective else "--overwrite"
            raise InputError("command line", flag, True, "not with --resume")
        # the effective case of the certificate: the folder's own case.toml
        case = load_case(folder / CASE_FILE, allow_import=args.allow_import)
        kwargs = {
            "out_dir": folder,
            "seed": st["seed"],
            "n_starts": st["starts_per_pair"],
            "maxiter": st["maxiter"],
            "ga_budget": st["ga_budget"],
            "command": st.get("command"),
            "resume": True,
        }
    else:
        if args.case is None:
            raise InputError("command line", "case", None, "a case file or --resume DIR is needed")
        if args.out is not None:
            check_output_folder(args.out, "--out")
        case = _load(args)
        kwargs = {
            "out_dir": args.out,
            "seed": args.seed,
            "n_starts": args.starts,
            "ga_budget": args.ga_budget,
            "maxiter": args.maxiter,
            "command": _command_line(args),
            "overwrite": args.overwrite,
        }
    cert = enumerate_pairs(case, workers=args.workers, progress=not args.quiet, **kwargs)
    if is_root():  # under mpiexec, rank 0 writes the report and prints
        write_certificate_report(cert, Path(cert["out_dir"]))
        print(format_certificate(cert))
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    """``study``: one search per point of a grid of missions, then the study's report."""
    from slv_mdao.optimization.study import (
        axes_of,
        load_study_settings,
        parse_vary,
        run_study,
        with_bounds,
    )
    from slv_mdao.post.study_report import format_study

    if args.workers < 1:
        raise InputError("command line", "--workers", args.workers, "must be >= 1")
    for key in CERTIFY_DEFAULTS:
        val = getattr(args, key)
        if val is not None and args.resume is None and not args.certify:
            raise InputError("command line", f"--{key}", val, "only with --certify")
        if val is not None and val < 1:
            raise InputError("command line", f"--{key}", val, "must be >= 1")
    given = {k: getattr(args, k) for k in CERTIFY_DEFAULTS if getattr(args, k) is not None}
    certify = {**CERTIFY_DEFAULTS, **given} if args.certify else None
    if args.resume is not None:
        from slv_mdao.case import load_case
        from slv_mdao.names import CASE_FILE

        _refuse_with_resume(
            args,
            ("case", "set", "vary", "bounds", "pop", "gen", "seed", "out", "algorithm")
            + ("objective", "certify", "starts", "maxiter", "record", "evidence")
            + ("reliability",),
            "study",
        )
        folder = check_input_folder(args.resume, "--resume")
        st = load_study_settings(folder)
        case = load_case(folder / CASE_FILE, allow_import=args.allow_import)
        study = run_study(
            case,
            axes_of(st),
            out_dir=folder,
            workers=args.workers,
            certify=st.get("certify"),
            command=st.get("command"),
            resume=True,
            progress=not args.quiet,
            record=st.get("record", "all"),  # a study from before the record modes: all
            reliability=st.get("reliability"),
        )
    else:
        if args.case is None:
            raise InputError("command line", "case", None, "a case file or --resume DIR")
        axes = [parse_vary(v) for v in args.vary or []]
        if args.out is not None:
            check_output_folder(args.out, "--out")
        if args.reliability is not None:
            _check_reliability(args.reliability)
        case = with_bounds(_load(args).with_settings(seed=args.seed), args.bounds or [])
        study = run_study(
            case,
            axes,
            out_dir=args.out,
            workers=args.workers,
            certify=certify,
            command=_command_line(args),
            progress=not args.quiet,
            record=STUDY_RECORD if args.record is None else args.record,
            reliability=args.reliability,
        )
    if is_root():
        if not args.no_report:
            from slv_mdao.post.study_report import write_study_report

            write_study_report(Path(study["out_dir"]))
        print(format_study(study))
    return 0


def cmd_capability(args: argparse.Namespace) -> int:
    """``capability``: the payload a run's vehicle carries to each orbit."""
    from slv_mdao.optimization.capability import capability
    from slv_mdao.optimization.study import parse_vary
    from slv_mdao.post.plots.study import plot_capability
    from slv_mdao.post.study_report import format_capability

    run_dir = check_input_folder(args.run_dir, "run_dir")
    axes = [parse_vary(v) for v in args.vary or []]
    if args.out is not None:
        check_output_folder(args.out, "--out")
    table = capability(
        run_dir,
        axes,
        out_dir=args.out,
        maxiter=args.maxiter,
        workers=args.workers,
        allow_import=args.allow_import,
        command=_command_line(args),
        progress=not args.quiet,
        bounds=args.bounds or [],
        figure=plot_capability,  # saved, and renamed into place, with the table
    )
    if is_root():
        print(format_capability(table))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    """``report``: figures and ``report.md`` of a run folder (or ``study.md`` of a study)."""
    from slv_mdao.post.report import write_report

    folder = check_input_folder(args.run_dir, "run_dir")
    from slv_mdao.storage.folder import read_settings

    if (read_settings(folder) or {}).get("command_kind") == "study":
        from slv_mdao.post.study_report import write_study_report

        if args.certificate:
            raise InputError(
                "command line", "--certificate", args.certificate, "not for a study folder"
            )
        print(f"wrote {write_study_report(folder, svg=args.svg)}")
        return 0
    path = write_report(
        folder,
        svg=args.svg,
        certificate=Path(args.certificate).expanduser() if args.certificate else None,
        allow_import=args.allow_import,
    )
    print(f"wrote {path}")
    return 0


def cmd_dispersions(args: argparse.Namespace) -> int:
    """``dispersions``: Monte Carlo flights of a run's best design, summary and figures."""
    from slv_mdao.optimization.dispersions import check_samples, check_seed, run_dispersions
    from slv_mdao.post.dispersions_report import format_dispersions
    from slv_mdao.post.plots.dispersions import dispersion_figures

    folder = check_input_folder(args.run_dir, "run_dir")
    check_samples(args.samples)
    check_seed(args.seed)
    summary = run_dispersions(
        folder,
        samples=args.samples,
        seed=args.seed,
        overwrite=args.overwrite,
        progress=not args.quiet,
        figures=dispersion_figures,  # drawn, and renamed into place, with the analysis
    )
    print(format_dispersions(summary) + f"; wrote {folder / 'dispersions.json'}")
    return 0


class _OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line on stderr and exit code 2.

    argparse prints the usage and then the error (two lines or more); the house rule for
    bad input is one line naming the flag and the value, and ``--help`` has the usage.
    """

    def error(self, message: str):
        """Print ``slv-mdao: error: MESSAGE (see PROG --help)`` and exit with code 2."""
        self.exit(EXIT_INPUT_ERROR, f"slv-mdao: error: {message} (see {self.prog} --help)\n")


#: Help of ``--allow-import`` (every command that loads a case file or a run folder).
ALLOW_IMPORT_HELP = (
    "import the module of a 'module:Class' objective named in the case file (or the run "
    "folder's case.toml): its code runs; only for a module you trust (docs/security.md)"
)


#: ``--record all|feasible|improving`` in the usage of ``optimize`` and ``study``.
RECORD_METAVAR = "|".join(RECORD_MODES)


def _allow_import(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--allow-import", action="store_true", help=ALLOW_IMPORT_HELP)


def _break_lock(sp: argparse.ArgumentParser) -> None:
    sp.add_argument(
        "--break-lock",
        action="store_true",
        help="take over the folder's lock even though the process it names still runs on "
        "this host (only when that process is not slv-mdao working on the folder; "
        "docs/runs.md)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``slv-mdao``."""
    from slv_mdao.optimization.certificate import ENUMERATE_DEFAULTS  # one place

    p = _OneLineParser(prog="slv-mdao", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    case_help = "case file (TOML), or the name of a shipped case (slv-mdao cases)"

    def case_cmd(
        name: str,
        help_: str,
        optional: bool = False,
        set_help: str = "override an initial design value or a parameter",
    ) -> argparse.ArgumentParser:
        sp = sub.add_parser(name, help=help_)
        if optional:
            sp.add_argument("case", nargs="?", help=f"{case_help}; not with --resume")
        else:
            sp.add_argument("case", help=case_help)
        sp.add_argument("--set", action="append", metavar="NAME=VALUE", help=set_help)
        _allow_import(sp)
        return sp

    ev = case_cmd("evaluate", "run the model once at the case's initial design")
    ev.add_argument("--json", action="store_true", help="print one JSON object")
    ev.add_argument("--timeseries", metavar="FILE.csv", help="write the flight's time series")
    ev.add_argument("--objective", help="objective name overriding the case's")
    ev.set_defaults(func=cmd_evaluate)

    op = case_cmd("optimize", "optimize with the mixed-variable GA (pymooDriver)", optional=True)
    op.add_argument("--pop", type=int, help="population size (default: case)")
    op.add_argument("--gen", type=int, help="number of generations (default: case)")
    op.add_argument("--seed", type=int, help="random seed (default: case)")
    op.add_argument(
        "--out",
        default=None,
        help="run folder (default: runs/<case>-<algorithm>-<objective>-p<pop>-g<gen>-s<seed>"
        "[-o<hash of the --set overrides>]); refused if it holds files, unless --overwrite",
    )
    op.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run of a non-empty run folder (its run files only)",
    )
    op.add_argument(
        "--resume",
        metavar="RUN_DIR",
        help="continue a stopped run (interrupted or killed) with its own case and settings: "
        "the same result as an uninterrupted run",
    )
    op.add_argument("--algorithm", help="MixedVariableGA or PairNichingGA (default: case)")
    op.add_argument(
        "--evidence",
        metavar="|".join(EVIDENCE_MODES),
        help="PairNichingGA's per-pair stage after the search (default: case, 'pairs'): "
        "every motor pair proven infeasible, bounded out or optimized from several starts; "
        "'none': the search alone",
    )
    op.add_argument("--objective", help="objective name overriding the case's")
    op.add_argument(
        "--objectives",
        metavar="A,B[,C]",
        help="two or three of gross_mass, cost, development_time: the Pareto front "
        "(pareto.csv and its figure; docs/uncertainty.md)",
    )
    op.add_argument(
        "--reliability",
        type=float,
        metavar="P",
        help="reliability-based design: the lightest vehicle that lands in the "
        "[mission.accuracy] band with probability P under the case's dispersions (SORA "
        "cycles of the search, each verified by 2,000 dispersed flights; docs/uncertainty.md)",
    )
    op.add_argument(
        "--record",
        metavar=RECORD_METAVAR,
        help=f"which evaluated cases cases.sqlite holds (default {OPTIMIZE_RECORD}): every "
        "one, the feasible ones, or each new best design; the result is the same, --resume "
        "works in every mode (docs/runs.md)",
    )
    op.add_argument("--quiet", action="store_true", help="no progress display")
    _break_lock(op)
    op.add_argument("--no-report", action="store_true", help="do not write the report")
    op.set_defaults(func=cmd_optimize)

    en = case_cmd(
        "enumerate", "optimize every admissible motor pair: the certificate", optional=True
    )
    en.add_argument(
        "--out",
        default=None,
        help="output folder (default: runs/<case>-enumerate-s<seed>); refused if it holds "
        "files, unless --overwrite",
    )
    en.add_argument("--overwrite", action="store_true", help="replace the folder's certificate")
    en.add_argument(
        "--resume",
        metavar="DIR",
        help="continue the certificate of DIR (its case and settings), skipping finished pairs",
    )
    en.add_argument("--seed", type=int, default=1, help="random seed of the starts")
    en.add_argument("--objective", help="objective name overriding the case's")
    en.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes")
    en.add_argument(
        "--starts",
        type=int,
        default=ENUMERATE_DEFAULTS["n_starts"],
        help="SLSQP starts per pair, the GA screening's best adds one (~3,000 evaluations "
        "a start; not a cap)",
    )
    en.add_argument(
        "--ga-budget",
        type=int,
        default=ENUMERATE_DEFAULTS["ga_budget"],
        help="evaluations of the GA screening of each pair (0: none)",
    )
    en.add_argument(
        "--maxiter",
        type=int,
        default=ENUMERATE_DEFAULTS["maxiter"],
        help="SLSQP iterations per start",
    )
    en.add_argument(
        "--reliability",
        type=float,
        metavar="P",
        help="reliability-based design: SORA cycles of the certificate (every pair at the "
        "cycle's shifted points), each verified by 2,000 dispersed flights, until the "
        "vehicle lands in the [mission.accuracy] band with probability P "
        "(docs/uncertainty.md)",
    )
    en.add_argument("--budget", type=int, default=None, help=argparse.SUPPRESS)
    en.add_argument("--quiet", action="store_true", help="no progress display")
    _break_lock(en)
    en.set_defaults(func=cmd_enumerate)

    di = sub.add_parser(
        "dispersions",
        help="Monte Carlo dispersion analysis of a run folder's (or a certificate's) best design",
    )
    di.add_argument(
        "run_dir", help="run folder written by optimize, or a certificate folder of enumerate"
    )
    di.add_argument(
        "--samples", type=int, default=2000, help="number of dispersed flights (default 2000)"
    )
    di.add_argument("--seed", type=int, default=1, help="random seed of the samples")
    di.add_argument(
        "--overwrite", action="store_true", help="replace the folder's earlier analysis"
    )
    di.add_argument("--quiet", action="store_true", help="no progress display")
    _break_lock(di)
    di.set_defaults(func=cmd_dispersions)

    ae = case_cmd("aero", "print (and plot) the aerodynamic tables of the case's vehicle")
    ae.add_argument(
        "--plot", metavar="FILE.png", help="save a figure of the tables (png, svg, pdf, ...)"
    )
    ae.set_defaults(func=cmd_aero)

    n2 = case_cmd("n2", "write the N2 diagram of the model")
    n2.add_argument("--out", default="n2.html", help="output HTML file (.html)")
    n2.set_defaults(func=cmd_n2)

    st = case_cmd(
        "study",
        "a trade study: one search per point of a grid of missions",
        optional=True,
        set_help="override an initial design value or a parameter (every point)",
    )
    st.add_argument(
        "--vary",
        action="append",
        metavar="NAME=SPEC",
        help="a [mission] field and its values: a:b:n (n values from a to b) or v1,v2,...; "
        "repeat for a grid",
    )
    st.add_argument(
        "--bounds",
        action="append",
        metavar="NAME=LO:HI",
        help="new bounds of a continuous design variable for every point (an orbit far from "
        "the case's needs another coast2_time range)",
    )
    st.add_argument(
        "--out",
        default=None,
        help="study folder (default: runs/<case>-study-<hash of the --vary specs>); refused "
        "if it holds files (continue a stopped study with --resume)",
    )
    st.add_argument("--resume", metavar="DIR", help="continue the study of DIR point by point")
    st.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes")
    st.add_argument("--pop", type=int, help="population size of each point (default: case)")
    st.add_argument("--gen", type=int, help="generations of each point (default: case)")
    st.add_argument("--seed", type=int, help="random seed of each point (default: case)")
    st.add_argument("--algorithm", help="MixedVariableGA or PairNichingGA (default: case)")
    st.add_argument(
        "--evidence",
        metavar="|".join(EVIDENCE_MODES),
        help="each point's per-pair stage after its search (default: case, 'pairs'); "
        "'none': the search alone",
    )
    st.add_argument("--objective", help="objective name overriding the case's")
    st.add_argument(
        "--certify",
        action="store_true",
        help="after each point's search, a certificate of its candidate pairs (multi-start "
        "SLSQP from the case's design, no GA screening)",
    )
    st.add_argument(
        "--starts",
        type=int,
        help=f"SLSQP starts per pair (--certify only; default {CERTIFY_DEFAULTS['starts']})",
    )
    st.add_argument(
        "--maxiter",
        type=int,
        help=f"SLSQP iterations (--certify only; default {CERTIFY_DEFAULTS['maxiter']})",
    )
    st.add_argument(
        "--record",
        metavar=RECORD_METAVAR,
        help=f"what each point's cases.sqlite holds (default {STUDY_RECORD}: each new best "
        "design; all: every evaluated case), as optimize --record (docs/studies.md)",
    )
    st.add_argument(
        "--reliability",
        type=float,
        metavar="P",
        help="each point a reliability-based design (optimize --reliability P: SORA cycles "
        "of the point's search, each verified by 2,000 dispersed flights); not with "
        "--certify",
    )
    st.add_argument("--quiet", action="store_true", help="no progress display")
    _break_lock(st)
    st.add_argument("--no-report", action="store_true", help="do not write the report")
    st.set_defaults(func=cmd_study)

    ca = sub.add_parser(
        "capability", help="payload of a run's vehicle to each orbit (the user's guide chart)"
    )
    ca.add_argument("run_dir", help="a finished run folder of optimize")
    _allow_import(ca)
    ca.add_argument(
        "--vary",
        action="append",
        metavar="NAME=SPEC",
        help="orbit_altitude (and inclination on a rotating-Earth case): a:b:n or v1,v2,...",
    )
    ca.add_argument(
        "--out",
        default=None,
        help="output folder (default: RUN_DIR/capability); refused if it holds files",
    )
    ca.add_argument(
        "--bounds",
        action="append",
        metavar="NAME=LO:HI",
        help="new bounds of an ascent variable (coast2_time grows with the altitude)",
    )
    ca.add_argument("--maxiter", type=int, default=100, help="SLSQP iterations per orbit")
    ca.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes")
    ca.add_argument("--quiet", action="store_true", help="no progress display")
    _break_lock(ca)
    ca.set_defaults(func=cmd_capability)

    rp = sub.add_parser(
        "report", help="figures and report.md of a run folder (study.md of a study folder)"
    )
    rp.add_argument("run_dir", help="run folder written by optimize, or a study folder")
    rp.add_argument("--svg", action="store_true", help="also write SVG figures")
    _allow_import(rp)
    rp.add_argument(
        "--certificate",
        metavar="certificate.json",
        help="add the certificate of slv-mdao enumerate to the report",
    )
    rp.set_defaults(func=cmd_report)
    add_cases_parser(sub)
    return p


def run_command(*argv: object) -> None:
    """Run one ``slv-mdao`` command in this process (scripts such as ``docs/tools``).

    The arguments as on the command line (paths and numbers are turned into text); a
    non-zero exit code raises ``SystemExit`` naming the command and the code.
    """
    words = [str(a) for a in argv]
    rc = main(words)
    if rc != 0:
        raise SystemExit(f"slv-mdao {' '.join(words)}: exit {rc}")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``slv-mdao``; returns the exit code."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    args.argv = argv
    from slv_mdao.storage.folder import RunInterrupted, RunStopped, break_locks

    try:
        with break_locks(getattr(args, "break_lock", False)):
            rc = int(args.func(args) or 0)
    except InputError as exc:  # under mpiexec every rank stops, rank 0 says why
        if is_root():
            print(f"slv-mdao: error: {exc}", file=sys.stderr)
        rc = EXIT_INPUT_ERROR
    except RunStopped as exc:
        if is_root():
            msg = _stop_message(exc, isinstance(exc, RunInterrupted))
            print(f"slv-mdao: {msg}", file=sys.stderr)
        rc = exc.exit_code
    except Exception as exc:  # a full disk, a quota, an I/O error: one line, exit code 3
        from slv_mdao.safe_files import EXIT_DISK_FAULT, is_disk_fault

        if not is_disk_fault(exc):
            raise
        if is_root():
            print(f"slv-mdao: {_disk_fault_message(exc, args)}", file=sys.stderr)
        rc = EXIT_DISK_FAULT
    barrier()  # under mpiexec: a rank that exits non-zero first gets rank 0 killed
    return rc


#: Commands whose stopped folder continues with ``--resume``.
_RESUMABLE = ("optimize", "study", "enumerate")


def _disk_fault_message(exc: BaseException, args: argparse.Namespace) -> str:
    """One line: which write failed, that nothing half-written was kept, what to do next."""
    from slv_mdao.safe_files import disk_fault_reason

    where = getattr(exc, "filename", None)
    why = getattr(exc, "strerror", None) or str(exc)
    command = getattr(args.func, "__name__", "").removeprefix("cmd_")
    again = (
        f"slv-mdao {command} --resume DIR continues it"
        if command in _RESUMABLE
        else f"run slv-mdao {command} again"
    )
    return (
        f"stopped: {disk_fault_reason(exc)} ({why}{f': {where}' if where else ''}); "
        f"no partial file was kept; free space, then {again}"
    )


def _stop_message(exc: BaseException, interrupted: bool) -> str:
    """One line: why the run stopped, what it kept, what to do next."""
    result = getattr(exc, "result", None) or {}
    out = result.get("out_dir") or getattr(exc, "out_dir", None) or "the run folder"
    what = f"{result['evaluations']} evaluations recorded" if "evaluations" in result else ""
    if interrupted:
        again = getattr(exc, "resume_hint", None) or f"slv-mdao optimize --resume {out}"
        kept = getattr(exc, "kept", None) or f"{RESULT_FILE}: best so far, status interrupted"
        return (
            f"interrupted ({exc}); {what or 'partial results kept'} in {out}"
            f" ({kept}); next: {again}"
        )
    hint = ""
    if getattr(exc, "exit_code", None) == 3 and result.get("out_dir"):  # a recorder fault
        hint = f"; fix the disk, then: slv-mdao optimize --resume {out}"
    return f"stopped: {exc}; {what or 'recorded cases kept'} in {out}{hint}"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
