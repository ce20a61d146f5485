"""Speed of the stance solve: a table, with ratios against a baseline run in the same process.

For 500 / 2400 (the default mesh) / 8000 contact faces and 14 / 101 instants, the default
coupled problem is solved with warm starts (the default) and cold starts (the baseline: every
instant from the same initial guess with Ipopt's default barrier start). Reported: NLP build
time, total and median per-instant solve time, Ipopt iterations, problem size, and warm/cold
ratios. With the shared data present, the rigid OpenSim tutorial (151 frames, as OpenSim's own
static optimisation) is timed too. Run::

    python benchmarks/bench_solve.py [--faces 500 2400 8000] [--instants 14 101]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from hipocp.generic.cartilage import generic_cartilage
from hipocp.problem import default_problem
from hipocp.solve import build_nlp, solve

ROOT = Path(__file__).resolve().parents[1]


def run(problem):
    t0 = time.perf_counter()
    nlp = build_nlp(problem)
    nlp.cold, nlp.warm  # noqa: B018 - the solvers are created on first use
    build = time.perf_counter() - t0
    res = solve(problem, nlp=nlp, progress=False)
    times = np.array([r.solve_time_s for r in res.records])
    return {
        "build_s": build,
        "total_s": times.sum(),
        "median_ms": 1e3 * np.median(times),
        "iterations": sum(r.iterations for r in res.records),
        "solved": int(res.solved.sum()),
        "n_x": nlp.layout.n_x,
        "n_g": len(nlp.lbg),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", type=int, nargs="+", default=[500, 2400, 8000])
    ap.add_argument("--instants", type=int, nargs="+", default=[14, 101])
    args = ap.parse_args(argv)
    head = (
        f"{'faces':>6} {'inst':>5} {'start':>5} {'build s':>8} {'total s':>8} {'med ms':>7} "
        f"{'iters':>6} {'solved':>6} {'n_x':>4} {'n_g':>4} {'t/cold':>7} {'it/cold':>7}"
    )
    print(head)
    print("-" * len(head))
    rows = []
    for faces in args.faces:
        cartilage = generic_cartilage(n_faces=faces)
        for n in args.instants:
            base = default_problem(n_instants=n).with_cartilage(cartilage)
            cold = run(base.with_options(warm_start=False))
            warm = run(base)
            for label, r in (("cold", cold), ("warm", warm)):
                rows.append((faces, n, label, r))
                print(
                    f"{cartilage.n_faces:6d} {n:5d} {label:>5} {r['build_s']:8.2f} "
                    f"{r['total_s']:8.3f} {r['median_ms']:7.2f} {r['iterations']:6d} "
                    f"{r['solved']:6d} {r['n_x']:4d} {r['n_g']:4d} "
                    f"{r['total_s'] / cold['total_s']:7.2f} "
                    f"{r['iterations'] / cold['iterations']:7.2f}"
                )
    data = ROOT.parent / "shared" / "data"
    if data.is_dir():
        from hipocp.opensim.problem import tutorial_problem

        t0 = time.perf_counter()
        problem, _ = tutorial_problem(data, n_instants=151)
        prep = time.perf_counter() - t0
        r = run(problem)
        print(
            f"\nOpenSim tutorial, rigid, whole leg, 151 frames: preparation {prep:.2f} s, "
            f"build {r['build_s']:.2f} s, solve {r['total_s']:.3f} s "
            f"({r['median_ms']:.2f} ms median, {r['iterations']} iterations, {r['solved']} "
            f"solved); OpenSim itself on the same trial: benchmarks/bench_vs_opensim.py"
        )
    return rows


if __name__ == "__main__":
    main()
