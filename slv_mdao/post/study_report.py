"""The report of a trade study (``study.md``) and the figure of a performance chart.

:func:`write_study_report` reads ``study.json`` of a study folder and writes ``study.md``
with the figures of :mod:`slv_mdao.post.plots.study` in ``figures/``: the gross-mass map
over the grid with the best motor pair as regions, each pair's feasibility edge, and the
gross mass against each varied quantity, one curve per pair; then the table of the
points and, for each pair, where it is feasible.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from slv_mdao import safe_files
from slv_mdao.errors import InputError
from slv_mdao.names import (
    FIGURES_DIR,
    RECORD_MODES,
    STUDY_CSV,
    STUDY_JSON,
    STUDY_REPORT,
)
from slv_mdao.optimization.study import monotonicity_breaks
from slv_mdao.post.plots.study import (
    all_pairs,
    axis_title,
    label,
    pair_masses,
    pair_of,
    plot_mass_against,
    plot_pair_edges,
    plot_study_map,
)
from slv_mdao.storage.json_files import read_folder_json

#: The figures of a study report: file stem -> (function, caption).
STUDY_FIGURES = {
    "study_map": (
        plot_study_map,
        "Gross mass of the best design over the grid, best pair as regions",
    ),
    "study_edges": (plot_pair_edges, "Where each motor pair is feasible, and its edge"),
    "study_mass": (
        plot_mass_against,
        "Gross mass against each varied quantity, one curve per pair",
    ),
}


def read_study(folder: Path) -> dict[str, Any]:
    """``study.json`` of a study folder.

    Raises
    ------
    InputError
        No ``study.json``, or one that is not the package's
        (:func:`~slv_mdao.storage.json_files.read_folder_json`).
    """
    path = Path(folder) / STUDY_JSON
    if not path.is_file():
        raise InputError("command line", "run_dir", str(folder), f"holds no {STUDY_JSON}")
    return read_folder_json(path)


def _v(name: str, value: float) -> str:
    return f"{value * label(name)[2]:g}"


def format_study(study: dict[str, Any]) -> str:
    """A table of the study's rows, for the terminal."""
    names = [a["name"] for a in study["axes"]]
    lines = [
        f"study: {study['points_done']}/{study['points']} points, "
        f"{sum(bool(r['feasible']) for r in study['rows'])} feasible, "
        f"{study['evaluations']:,} evaluations, {study['wall_time_s']:.1f} s"
        + (f" -> {study['out_dir']}" if "out_dir" in study else ""),
        "".join(f"{axis_title(n):>24}" for n in names)
        + f"{'pair':>8}{'gross mass [kg]':>17}  tightest constraints",
    ]
    for r in study["rows"]:
        vals = "".join(f"{_v(n, r[n]):>24}" for n in names)
        gm = f"{r['gross_mass_kg']:17,.1f}" if r["feasible"] else f"{'infeasible':>17}"
        tight = ", ".join(r.get("tightest") or {}) if r["feasible"] else r.get("reason", "")
        if r.get("source") == "reliability" and r["feasible"]:
            tight = f"{reliability_verdict(r)}; {tight}"
        lines.append(f"{vals}{pair_of(r) or '-':>8}{gm}  {tight}")
    lines.append(format_study_evidence(study))
    return "\n".join(lines)


def reliability_verdict(row: dict[str, Any]) -> str:
    """``P(band) 0.9430 (95 % from 0.9320), accepted`` for a point of ``--reliability``."""
    p, lo = row.get("probability_within_band"), row.get("wilson95_low")
    if p is None:
        return "no verified design"
    return f"P(band) {p:.4f} (95 % from {lo:.4f}), " + (
        "accepted" if row.get("accepted") else "NOT accepted"
    )


def format_study_evidence(study: dict[str, Any]) -> str:
    """One line: how many points end with every motor pair accounted for, and which do not.

    A point is *certified* when its per-pair stage ran at full strength (each pair proven
    infeasible, bounded out or optimized from several starts) or when ``--certify`` made
    its certificate; a point of a search alone is not.
    """
    rows = study["rows"]
    names = [a["name"] for a in study["axes"]]
    sure = [r for r in rows if r.get("certified") or r.get("source") == "certificate"]
    line = f"evidence: {len(sure)} of {len(rows)} points certified among their motor pairs"
    others = [r for r in rows if r not in sure]
    if others and sure:
        where = "; ".join(
            ", ".join(f"{axis_title(n)} {_v(n, r[n])}" for n in names) for r in others[:5]
        )
        line += f"; not: {where}" + (" ..." if len(others) > 5 else "")
    return line


def pair_ranges(study: dict[str, Any]) -> dict[str, dict[tuple[float, ...], float | None]]:
    """For each pair and each value of the other axes: the largest feasible first-axis value.

    With a payload axis first, the largest payload each pair was found to carry at each
    altitude (``None``: not feasible at any payload there): the pair's edge in numbers.
    """
    names = [a["name"] for a in study["axes"]]
    out: dict[str, dict[tuple[float, ...], float | None]] = {}
    for p in all_pairs(study):
        edge: dict[tuple[float, ...], float | None] = {}
        for r in study["rows"]:
            key = tuple(r[n] for n in names[1:])
            ok = pair_masses(r).get(p) is not None or pair_of(r) == p
            cur = edge.get(key)
            edge[key] = (
                max(cur, r[names[0]]) if (ok and cur is not None) else (r[names[0]] if ok else cur)
            )
        out[p] = edge
    return out


def study_markdown(study: dict[str, Any], figures: dict[str, str]) -> list[str]:
    """The lines of ``study.md``."""
    names = [a["name"] for a in study["axes"]]
    rows = study["rows"]
    feas = [r for r in rows if r["feasible"]]
    record = study.get("record", "all")  # a study from before the record modes: all
    evidence = format_study_evidence(study)
    lines = [
        "# Trade study",
        "",
        f"Case `{study['case']}`, objective `{study['objective']}`, "
        f"{study['algorithm']} {study['pop_size']} x {study['generations']} (seed "
        f"{study['seed']}) at each point"
        + (
            f", then a certificate of every candidate pair ({study['certify']['starts']} "
            f"SLSQP start(s), {study['certify']['maxiter']} iterations)"
            if study.get("certify")
            else ""
        )
        + (
            f", in the SORA cycles of a reliability-based design: P(within the accuracy "
            f"band) >= {study['reliability']} (each point's `reliability/reliability.json`)"
            if study.get("reliability")
            else ""
        )
        + ".",
        "",
        "Varied: "
        + "; ".join(
            f"{axis_title(a['name'])} = " + ", ".join(_v(a["name"], v) for v in a["values"])
            for a in study["axes"]
        )
        + f" ({study['points']} points, {study['points_done']} done, {len(feas)} feasible; "
        f"{study['evaluations']:,} evaluations, wall time {study['wall_time_s']:.0f} s).",
        "",
        f"Each point's `cases.sqlite` holds {RECORD_MODES.get(record, record)} "
        f"(`--record {record}`); the pairs of each point count every evaluation.",
        "",
        evidence[0].upper() + evidence[1:] + " (each point's table: its `result.json`, "
        "`evidence`).",
        "",
    ]
    if study.get("limits_following_mission"):
        lines += [
            "The case file's "
            + ", ".join(f"`{k}`" for k in study["limits_following_mission"])
            + " follow each point's orbit (circular speed and altitude of that point).",
            "",
        ]
    if study.get("overrides"):
        lines += ["Overrides: " + ", ".join(f"`{o}`" for o in study["overrides"]), ""]
    for stem, (_fn, caption) in STUDY_FIGURES.items():
        if stem in figures:
            lines += [f"![{caption}]({figures[stem]})", "", f"*{caption}.*", ""]
    lines += [
        "## Points",
        "",
        "| # | "
        + " | ".join(axis_title(n) for n in names)
        + " | pair | gross mass [kg] | tightest constraints (g) | at a bound | evaluations |",
        "|" + "---|" * (len(names) + 6),
    ]
    for r in rows:
        tight = ", ".join(f"{k} {v:+.2g}" for k, v in (r.get("tightest") or {}).items())
        if r.get("source") == "reliability" and r["feasible"]:
            tight = f"{reliability_verdict(r)}; {tight}"
        gm = f"{r['gross_mass_kg']:,.1f}" if r["feasible"] else f"infeasible: {r.get('reason', '')}"
        lines.append(
            f"| {r['index']} | "
            + " | ".join(_v(n, r[n]) for n in names)
            + f" | {pair_of(r) or '-'} | {gm} | {tight} | {' '.join(r.get('at_bounds') or [])} "
            f"| {r['evaluations']:,} |"
        )
    lines += ["", f"Every row, with its run folder: `{STUDY_CSV}`.", ""]
    breaks = monotonicity_breaks(study)
    # the study's own check of each break (older studies have none: every break a miss)
    checked = {(c["easier"], c["harder"]): c for c in study.get("cross_checks") or []}

    def desc(row: dict[str, Any]) -> str:
        return "#{} ({})".format(
            row["index"], ", ".join(f"{_v(n, row[n])} {label(n)[1]}" for n in names)
        )

    def best(row: dict[str, Any]) -> str:
        return f"{pair_of(row)} {row['gross_mass_kg']:,.1f} kg" if row["feasible"] else "infeasible"

    missed = [
        (r, h)
        for r, h in breaks
        if checked.get((r["index"], h["index"]), {}).get("missed", True) is not False
    ]
    not_harder = [(r, h) for r, h in breaks if (r, h) not in missed]
    if missed:
        lines += [
            "## Points whose search missed a lighter design",
            "",
            "The harder neighbour's best design flies the easier point's mission and is "
            "lighter there (or was not checked): the easier point's search missed it. Rerun "
            "those points with `--certify` or a larger budget.",
            "",
            "| point | its best | harder neighbour | neighbour's best |",
            "|---|---|---|---|",
        ]
        for r, nxt in missed:
            lines.append(f"| {desc(r)} | {best(r)} | {desc(nxt)} | {best(nxt)} |")
        lines.append("")
    if not_harder:
        lines += [
            "## Where the mass falls toward a harder mission",
            "",
            "A larger payload or a higher orbit usually needs a heavier vehicle. Here the "
            "harder neighbour is lighter, but its best design, evaluated at this point's "
            "mission, does not fly it. The column gives its most violated constraint. This "
            "is not a missed optimum: for this vehicle the neighbour's mission is not the "
            "harder one. In the paper's target mode, for example, a lower orbit asks for "
            "more speed (C1).",
            "",
            "| point | its best | harder neighbour | neighbour's best | neighbour's design here |",
            "|---|---|---|---|---|",
        ]
        for r, nxt in not_harder:
            c = checked[(r["index"], nxt["index"])]
            k, g = c["most_violated"]
            here = (
                f"feasible, {c['gross_mass_kg']:,.1f} kg"
                if c.get("flies")
                else f"infeasible: {k} {g:+.3g}"
            )
            lines.append(f"| {desc(r)} | {best(r)} | {desc(nxt)} | {best(nxt)} | {here} |")
        lines.append("")
    edges = pair_ranges(study)
    if edges:
        first = names[0]
        others = names[1:]
        lines += [
            "## Where each pair stops being feasible",
            "",
            f"The largest {label(first)[0]} [{label(first)[1]}] at which each pair was "
            "found feasible"
            + (" at each " + ", ".join(label(n)[0] for n in others) if others else "")
            + " ('-': at none).",
            "",
        ]
        keys = sorted({k for e in edges.values() for k in e})
        head = [
            ", ".join(f"{_v(n, v)} {label(n)[1]}" for n, v in zip(others, k, strict=True)) or "all"
            for k in keys
        ]
        lines += ["| pair | " + " | ".join(head) + " |", "|" + "---|" * (len(keys) + 1)]
        for p, e in edges.items():
            cells = [_v(first, e[k]) if e.get(k) is not None else "-" for k in keys]
            lines.append(f"| {p} | " + " | ".join(cells) + " |")
        lines.append("")
    return lines


def write_study_report(folder: Path, svg: bool = False) -> Path:
    """``study.md`` and its figures (``figures/``) of a study folder; returns the path."""
    folder = Path(folder)
    study = read_study(folder)
    fig_dir = folder / FIGURES_DIR
    figures: dict[str, str] = {}
    path = folder / STUDY_REPORT
    with safe_files.Batch(folder) as batch:  # renamed into place together, never followed
        batch.make_dir(fig_dir)
        for stem, (fn, _caption) in STUDY_FIGURES.items():
            if stem == "study_map" and len(study["axes"]) != 2:
                continue
            if not study["rows"]:
                continue
            fig = fn(study)
            batch.savefig(fig_dir / f"{stem}.png", fig, dpi=110)
            if svg:
                batch.savefig(fig_dir / f"{stem}.svg", fig)
            figures[stem] = f"{FIGURES_DIR}/{stem}.png"
        batch.write_text(path, "\n".join(study_markdown(study, figures)))
    return path


def format_capability(table: dict[str, Any]) -> str:
    """The performance chart as a table, for the terminal."""
    names = [a["name"] for a in table["axes"]]
    m1, m2 = table["motors"]
    lines = [
        f"capability of the vehicle {m1}+{m2} of {table['run_dir']} (payload "
        f"{table['run_payload_kg']:g} kg in its run) -> {table.get('out_dir', '')}",
        "".join(f"{axis_title(n):>24}" for n in names) + f"{'payload [kg]':>14}  tightest",
    ]
    for r in table["rows"]:
        pay = f"{r['payload_mass_kg']:14.2f}" if r["feasible"] else f"{'none':>14}"
        tight = ", ".join(r.get("tightest") or {}) if r["feasible"] else r["reason"]
        held = " ".join(r.get("at_bounds") or [])
        held = f"; at a bound: {held}" if held else ""
        if r.get("monotonic") is False:
            held += "; NOT FALLING: a higher orbit carries more (re-solved, still below)"
        lines.append("".join(f"{_v(n, r[n]):>24}" for n in names) + f"{pay}  {tight}{held}")
    floor = table.get("payload_floor")
    if floor:
        limit = f", limit {floor['limit']:g}" if floor.get("limit") is not None else ""
        lines.append(
            f"payload floor {floor['payload_kg']:.2f} kg: below it {floor['constraint']} (the "
            f"axial load factor{limit}) is exceeded; an orbit that needs a lighter payload is "
            "out of this vehicle's reach"
        )
    if any(r.get("at_bounds") for r in table["rows"]):
        lines.append(
            "at a bound: an ascent variable held by its bound (name< lower, name> upper), not "
            "by a constraint; widen it with --bounds NAME=LO:HI"
        )
    return "\n".join(lines)
