"""The default problem: generic model, representative walking stance, generic cartilage.

Solves the stance coupled and uncoupled (the uncoupled route includes the rigid static
optimisation), then writes tables, ``summary.json``, figures and the pressure series to
``results/walking_default/``::

    python problems/walking_default.py                 # 101 instants
    python problems/walking_default.py --instants 14   # as in the paper
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from hipocp import cli
from hipocp.folders import output_folder
from hipocp.io import write_pressure_series, write_results, write_summary
from hipocp.objectives import builtin_term
from hipocp.plots import (
    plot_contact,
    plot_hcf,
    plot_muscle_forces,
    plot_translation,
    pressure_map_figure,
    save,
)
from hipocp.problem import Problem, default_problem
from hipocp.results import Results, compare
from hipocp.solve import solve

ROOT = Path(__file__).resolve().parents[1]

SUMMARY_KEYS = [
    "n_instants",
    "n_muscle_elements",
    "n_muscles",
    "n_contact_faces",
    "peak_hcf_bw",
    "peak_hcf_time_pct",
    "peak_pressure_mpa",
    "max_contact_area_mm2",
    "max_head_translation_mm",
    "coupled_vs_uncoupled_hcf_max_diff_pct",
    "coupled_vs_uncoupled_muscle_max_diff_pct",
    "instants_solved",
    "instants_failed",
    "solve_time_s_total",
    "solve_time_ms_median",
    "wall_time_s",
]


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    cli.add_instants(ap, default=101)
    cli.add_out(ap, default=ROOT / "results" / "walking_default")
    cli.add_objective(ap, default="stress_squared", why="as the paper")
    ap.add_argument("--law", choices=["linear", "log"], default="linear", help="contact law")
    ap.add_argument(
        "--cartilage",
        type=Path,
        help="acetabular cartilage layer (STL/PLY/OBJ/VTK, mm, CT LPS frame) for the generic one",
    )
    ap.add_argument(
        "--femoral-cartilage",
        type=Path,
        help="femoral-head cartilage layer of the same hip (head fit and measured thickness)",
    )
    ap.add_argument("--jit", action="store_true", help="compile the NLP with a C compiler")
    cli.add_progress(ap)
    cli.add_no_figures(ap)
    cli.add_debug(ap)
    args = ap.parse_args(argv)
    if args.femoral_cartilage is not None and args.cartilage is None:
        ap.error("--femoral-cartilage needs --cartilage (the acetabular layer)")
    return args


def write_outputs(
    coupled: Results, uncoupled: Results, problem: Problem, out: Path, *, figures: bool = True
) -> dict:
    """Tables, summary, pressure series and (unless ``figures`` is false) figures of a
    coupled/uncoupled pair."""
    out.mkdir(parents=True, exist_ok=True)
    write_results(coupled, out, prefix="coupled_")
    write_results(uncoupled, out, prefix="uncoupled_")
    write_pressure_series(coupled, problem.cartilage, out / "pressure_series")
    summary = coupled.summary() | compare(coupled, uncoupled)
    summary["uncoupled"] = uncoupled.summary()
    if figures:
        save(plot_hcf([coupled, uncoupled]), out / "hcf.png")
        save(plot_hcf([coupled, uncoupled], frame="femur"), out / "hcf_femur.png")
        save(plot_muscle_forces(coupled), out / "muscle_forces.png")
        save(plot_contact([coupled, uncoupled]), out / "contact.png")
        save(plot_translation([coupled, uncoupled]), out / "head_translation.png")
        save(pressure_map_figure(coupled, problem.cartilage), out / "pressure_maps.png")
    summary["exit_code"] = cli.outcome_code(summary, summary["uncoupled"])
    write_summary(summary, out / "summary.json")
    return summary


def main(argv=None) -> dict:
    args = parse_args(argv)
    problem = default_problem(n_instants=args.instants)
    if args.cartilage is not None:
        from hipocp.contact.surfaces import cartilage_from_file

        problem = problem.with_cartilage(
            cartilage_from_file(args.cartilage, head_path=args.femoral_cartilage)
        )
    if args.law != problem.cartilage.law:
        from dataclasses import replace

        problem = problem.with_cartilage(replace(problem.cartilage, law=args.law))
    problem = problem.with_objective(builtin_term(args.objective)).with_options(jit=args.jit)
    t0 = time.perf_counter()
    with output_folder(args.out) as fresh:  # swapped in for --out once complete
        coupled = solve(problem, progress=not args.no_progress)
        uncoupled = solve(problem.with_mode("uncoupled"), progress=not args.no_progress)
        summary = write_outputs(coupled, uncoupled, problem, fresh, figures=not args.no_figures)
    summary["wall_time_s"] = time.perf_counter() - t0
    print(json.dumps({k: summary.get(k) for k in SUMMARY_KEYS}, indent=2))
    print(f"results written to {args.out}")
    if summary["exit_code"]:
        print(
            f"some instants failed (exit {summary['exit_code']}); see solver.csv and summary.json",
            file=sys.stderr,
        )
    return summary


if __name__ == "__main__":
    raise SystemExit(cli.run(main))
