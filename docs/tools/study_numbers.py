"""Regenerate the figures and numbers of ``docs/studies.md``.

The worked study is the paper's case over payload 50 to 250 kg and circular altitude 400
to 1,000 km (5 x 5 points, each a full PairNichingGA search of 100 x 200), made by
``benchmarks/bench_study.py --out STUDY_DIR`` (or the ``slv-mdao study`` command it prints);
the capability chart is that of the paper-size run of the paper's case (``slv-mdao
optimize cases/paper_100kg_600km.toml --out RUN_DIR``) by ``slv-mdao capability RUN_DIR
--vary orbit_altitude=400e3:1000e3:7 --bounds coast2_time=200:800``.

This script reads those folders, writes the figures to ``docs/figures/`` and prints
every number the page quotes: the table of the points, where each pair stops being
feasible, the plateaus where the C3 axial-load limit holds the mass above stage 2 fixed,
the rocket-equation sensitivity of the third stage, and the capability table.

Usage: ``python docs/tools/study_numbers.py STUDY_DIR [--capability CAP_DIR]``
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FIGURES = ROOT / "docs" / "figures"
G0 = 9.80665


def grid_table(study: dict) -> str:
    """Markdown: payload rows, altitude columns, each cell the best pair and gross mass."""
    names = [a["name"] for a in study["axes"]]
    xs, ys = (a["values"] for a in study["axes"])
    cells = {(r[names[0]], r[names[1]]): r for r in study["rows"]}
    lines = [
        "| payload \\ altitude | " + " | ".join(f"{y / 1e3:g} km" for y in ys) + " |",
        "|---|" + "---|" * len(ys),
    ]
    for x in xs:
        row = []
        for y in ys:
            r = cells.get((x, y))
            if r is None:
                row.append("not run")
            elif r["feasible"]:
                row.append(f"{r['stage1_motor']}+{r['stage2_motor']} {r['gross_mass_kg']:,.0f}")
            else:
                row.append("infeasible")
        lines.append(f"| {x:g} kg | " + " | ".join(row) + " |")
    return "\n".join(lines)


def main() -> None:
    from slv_mdao.post.plots.study import (
        plot_capability,
        plot_mass_against,
        plot_pair_edges,
        plot_study_map,
    )
    from slv_mdao.post.study_report import format_capability, format_study, pair_ranges

    ap = argparse.ArgumentParser()
    ap.add_argument("study", type=Path)
    ap.add_argument("--capability", type=Path, default=None)
    a = ap.parse_args()
    study = json.loads((a.study / "study.json").read_text())
    FIGURES.mkdir(exist_ok=True)
    for name, fn in (
        ("study_map", plot_study_map),
        ("study_edges", plot_pair_edges),
        ("study_mass", plot_mass_against),
    ):
        fn(study).savefig(FIGURES / f"{name}.png", dpi=100)
        print(f"wrote docs/figures/{name}.png")
    print(format_study(study))
    print("\nthe grid (markdown):")
    print(grid_table(study))
    rows = study["rows"]
    print(
        f"\npoints {len(rows)}, feasible {sum(r['feasible'] for r in rows)}, evaluations "
        f"{study['evaluations']:,}, wall time {study['wall_time_s']:.0f} s"
    )
    print("\nlargest feasible payload of each pair at each altitude (kg):")
    for pair, edge in pair_ranges(study).items():
        cells = ", ".join(
            f"{k[0] / 1e3:g} km: {'-' if v is None else f'{v:g}'}" for k, v in sorted(edge.items())
        )
        print(f"  {pair}: {cells}")
    print("\npoints where C3 (axial load) is among the tightest constraints:")
    for r in rows:
        if r["feasible"] and "c03_axial_load" in (r.get("tightest") or {}):
            print(
                f"  {r['payload_mass']:g} kg, {r['orbit_altitude'] / 1e3:g} km: "
                f"{r['stage1_motor']}+{r['stage2_motor']} {r['gross_mass_kg']:,.1f} kg"
            )
    print("\nat a bound of the case:")
    for r in rows:
        if r.get("at_bounds"):
            print(f"  {r['payload_mass']:g} kg, {r['orbit_altitude'] / 1e3:g} km: {r['at_bounds']}")
    # rocket equation of the third stage: d(dv)/d(m_pay) for the paper's stage 3
    isp, m3, mp3 = 2702.8, 893.6, 762.1  # Table 7: Isp (m/s), total and grain mass (kg)
    # above stage 3 at its ignition: the instrument and deployment modules (50 + 50 kg; the
    # fairing goes at stage-2 separation) and the 100 kg payload
    m_up = 100.0 + 100.0
    m0, mf = m3 + m_up, m3 - mp3 + m_up
    dv = isp * math.log(m0 / mf)
    ddv = isp * (1.0 / m0 - 1.0 / mf)
    print(
        f"\nstage 3 (Table 7): dv = {dv:,.0f} m/s, d(dv)/d(m_pay) = {ddv:.2f} m/s per kg "
        f"(m0 {m0:.0f} kg, burnout {mf:.0f} kg)"
    )
    for h in (400e3, 600e3, 1000e3):
        r = 6_371_000.0 + h
        v = math.sqrt(3.986004418e14 / r)
        print(f"  circular speed at {h / 1e3:g} km: {v:,.0f} m/s; g*h {G0 * h / 1e3:,.0f} kJ/kg")
    if a.capability:
        table = json.loads((a.capability / "capability.json").read_text())
        plot_capability(table).savefig(FIGURES / "capability.png", dpi=100)
        print("\nwrote docs/figures/capability.png")
        print(format_capability(table))


if __name__ == "__main__":
    main()
