"""The default search against the certificate, several seeds on every shipped case.

Reads run folders named ``<case stem>-s<seed>`` (each the ``--out`` of ``slv-mdao optimize
cases/<case stem>.toml --seed <seed>``) and prints the table of ``docs/optimization.md``
("The default search on every shipped case"): per case the seeds, the pairs they ended on,
how many ended within 0.5 % of the certificate's best objective, the median and worst gap,
and the most evaluations of a run.

Usage::

    python docs/tools/seed_table.py RUNS_DIR --reference STEM=CERT [STEM=CERT ...]

``CERT`` is a ``certificate.json`` (``slv-mdao enumerate cases/<stem>.toml --out DIR``) or,
for a certificate whose folder is not at hand, its best objective as a number (the value
the docs quote, with its date).
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
from pathlib import Path

#: A run within this fraction of the certificate's best objective found the optimum.
WITHIN = 0.005


def reference(text: str) -> tuple[str, float, str]:
    """``STEM=CERT`` -> (stem, the certificate's best objective, its pair or '')."""
    stem, _, cert = text.partition("=")
    path = Path(cert)
    if path.is_file():
        best = json.loads(path.read_text())["best"]
        return stem, float(best["objective"]), "+".join(str(m) for m in best["motors"])
    return stem, float(cert), ""


def runs(folder: Path) -> dict[str, list[dict]]:
    """Every finished run of ``folder``, by case stem, in seed order."""
    out: dict[str, list[dict]] = {}
    for d in sorted(folder.iterdir()):
        m = re.fullmatch(r"(.+)-s(\d+)", d.name)
        if not m or not (d / "result.json").is_file():
            continue
        res = json.loads((d / "result.json").read_text())
        best = res.get("best")
        out.setdefault(m.group(1), []).append(
            {
                "seed": int(m.group(2)),
                "objective": best["objective"]["value"] if best else None,
                "pair": f"{best['design']['stage1_motor']}+{best['design']['stage2_motor']}"
                if best
                else None,
                "evaluations": int(res["evaluations"]),
                "certified": bool(res.get("certified")),
            }
        )
    for rows in out.values():
        rows.sort(key=lambda r: r["seed"])
    return out


def table(found: dict[str, list[dict]], refs: dict[str, tuple[float, str]]) -> str:
    lines = [
        "| case | seeds | pairs found | certificate | within 0.5 % | median gap | worst gap "
        "| evaluations (max) | certified |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for stem, rows in found.items():
        if stem not in refs:
            continue
        ref, pair = refs[stem]
        gaps = [(r["objective"] - ref) / ref if r["objective"] is not None else None for r in rows]
        ok = sum(g is not None and g <= WITHIN for g in gaps)
        real = [g for g in gaps if g is not None]
        pairs = sorted({r["pair"] or "none" for r in rows})
        lines.append(
            f"| {stem} | {len(rows)} | {', '.join(pairs)} | {pair + ' ' if pair else ''}{ref:,.2f} "
            f"| {ok} / {len(rows)} | {100 * statistics.median(real):+.3f} % "
            f"| {100 * max(real):+.3f} % | {max(r['evaluations'] for r in rows):,} "
            f"| {sum(r['certified'] for r in rows)} / {len(rows)} |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", type=Path)
    ap.add_argument("--reference", nargs="+", required=True, metavar="STEM=CERT")
    a = ap.parse_args()
    refs = {}
    for text in a.reference:
        stem, value, pair = reference(text)
        refs[stem] = (value, pair)
    print(table(runs(a.runs), refs))


if __name__ == "__main__":
    main()
