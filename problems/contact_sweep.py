"""What sets the default's pressure: the coupled default stance over clearance and Poisson's ratio.

Each cell rebuilds the generic pair with that radial clearance and ratio (the rest as the
default) and solves the stance coupled; the table (Markdown) goes to the terminal and, with the
rows, to ``OUT/contact_sweep.md`` and ``OUT/contact_sweep.json``::

    python problems/contact_sweep.py                      # 101 instants, 0/0.25/0.5/1 mm, 0.45/0.49
    python problems/contact_sweep.py --instants 14 --clearance-mm 0 0.5 --poisson 0.49
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hipocp.io import write_summary
from hipocp.problem import default_problem
from hipocp.studies.sweep import CLEARANCES_M, POISSONS, contact_sweep, markdown_table

ROOT = Path(__file__).resolve().parents[1]


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instants", type=int, default=101, help="instants over stance (101)")
    ap.add_argument(
        "--clearance-mm",
        type=float,
        nargs="+",
        default=[1e3 * c for c in CLEARANCES_M],
        help="radial clearances (mm; 0 0.25 0.5 1)",
    )
    ap.add_argument(
        "--poisson", type=float, nargs="+", default=list(POISSONS), help="ratios (0.45 0.49)"
    )
    ap.add_argument("--law", choices=["linear", "log"], default="linear", help="law (linear)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "contact_sweep")
    return ap.parse_args(argv)


def main(argv=None) -> list[dict]:
    args = parse_args(argv)
    rows = contact_sweep(
        default_problem(n_instants=args.instants),
        clearances_m=[1e-3 * c for c in args.clearance_mm],
        poissons=args.poisson,
        law=args.law,
    )
    table = markdown_table(rows)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "contact_sweep.md").write_text(table + "\n")
    write_summary(
        {"n_instants": args.instants, "law": args.law, "rows": rows},
        args.out / "contact_sweep.json",
    )
    print(table)
    print(f"results in {args.out}")
    return rows


if __name__ == "__main__":
    main()
