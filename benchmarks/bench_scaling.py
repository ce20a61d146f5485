"""Cost against problem size: instants, contact faces and muscle elements, one at a time.

From the default problem (101 instants, 2389 faces, 97 muscle elements, coupled, warm starts),
each size is varied alone:

* instants 14, 101, 401 (the stance resampled);
* faces 500, 2400, 8000, 32 000 (the generic lunate triangulated finer);
* muscle elements about 40, 97, 200: every muscle part keeps its total PCSA and gets
  ``round(n_part * target / 97)`` elements (at least one), taken evenly from its own elements
  (fewer) or repeated (more), so that the mechanics stay those of the default.

For each: CPU seconds of the NLP build and of the coupled solve (CPU time of this process: the
machine may be shared; the wall time of the solve is printed too), Ipopt iterations, and the
growth exponent of the solve's CPU time against the smallest size,
``log(cost / cost_0) / log(size / size_0)`` (1 = linear, below 1 = better than linear). Run::

    python benchmarks/bench_scaling.py [--instants 14 101 401] [--faces 500 2400 8000 32000]
        [--muscles 40 97 200] [--repeats 1]
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections import defaultdict
from dataclasses import replace

import numpy as np

from hipocp.generic.cartilage import generic_cartilage
from hipocp.problem import Problem, default_problem
from hipocp.solve import build_nlp, solve


def resampled_elements(problem: Problem, target: int) -> Problem:
    """The problem with about ``target`` muscle elements (see the module docstring)."""
    model = problem.model
    parts = defaultdict(list)
    for element in model.muscles:
        parts[element.muscle].append(element)
    factor = target / len(model.muscles)
    elements = []
    for muscle, own in parts.items():
        n = max(1, round(len(own) * factor))
        total = sum(e.pcsa_m2 for e in own)
        picks = [own[int(i)] for i in np.floor((np.arange(n) + 0.5) * len(own) / n)]
        elements += [
            replace(e, name=f"{muscle}_s{k + 1}", pcsa_m2=total / n) for k, e in enumerate(picks)
        ]
    return replace(problem, model=replace(model, muscles=tuple(elements)))


def measure(problem: Problem, repeats: int) -> dict:
    """CPU seconds (this process) of the NLP build (graph and both Ipopt solvers) and of the
    solve, wall seconds of the solve, Ipopt iterations; medians over ``repeats``."""
    rows = []
    for _ in range(repeats):
        c0 = time.process_time()
        nlp = build_nlp(problem)
        nlp.cold, nlp.warm  # noqa: B018 - the solvers are created on first use
        c1, t1 = time.process_time(), time.perf_counter()
        res = solve(problem, nlp=nlp, progress=False)
        c2, t2 = time.process_time(), time.perf_counter()
        rows.append(
            {
                "build_cpu_s": c1 - c0,
                "solve_cpu_s": c2 - c1,
                "solve_wall_s": t2 - t1,
                "iterations": sum(r.iterations for r in res.records),
                "solved": int(res.solved.sum()),
                "n": res.n_instants,
            }
        )
    return {k: float(np.median([r[k] for r in rows])) for k in rows[0]}


def growth(cost: float, cost0: float, size: float, size0: float) -> float:
    if size == size0 or cost <= 0 or cost0 <= 0:
        return float("nan")
    return math.log(cost / cost0) / math.log(size / size0)


def table(label: str, sizes: list[int], problems: list[Problem], repeats: int) -> list[dict]:
    print(f"\n{label}")
    head = (
        f"{'size':>6} {'build CPU s':>11} {'solve CPU s':>11} {'solve wall s':>12} "
        f"{'iters':>6} {'solved':>8} {'CPU ms/inst':>11} {'growth':>6}"
    )
    print(head)
    print("-" * len(head))
    out, first = [], None
    for size, problem in zip(sizes, problems, strict=True):
        r = measure(problem, repeats) | {"size": size}
        first = first or r
        print(
            f"{size:6d} {r['build_cpu_s']:11.3f} {r['solve_cpu_s']:11.3f} "
            f"{r['solve_wall_s']:12.3f} {int(r['iterations']):6d} "
            f"{int(r['solved']):4d}/{int(r['n']):<3d} {1e3 * r['solve_cpu_s'] / r['n']:11.2f} "
            f"{growth(r['solve_cpu_s'], first['solve_cpu_s'], size, first['size']):6.2f}"
        )
        out.append(r)
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instants", type=int, nargs="+", default=[14, 101, 401])
    ap.add_argument("--faces", type=int, nargs="+", default=[500, 2400, 8000, 32000])
    ap.add_argument("--muscles", type=int, nargs="+", default=[40, 97, 200])
    ap.add_argument("--repeats", type=int, default=1, help="runs per size, median (1)")
    args = ap.parse_args(argv)
    print(f"2-core machine shared: 1-min load average {os.getloadavg()[0]:.2f} at the start")
    base = default_problem(n_instants=101)
    results = {}
    results["instants"] = table(
        "instants (2389 faces, 97 elements)",
        args.instants,
        [base.with_instants(n) for n in args.instants],
        args.repeats,
    )
    carts = [generic_cartilage(n_faces=n) for n in args.faces]
    results["faces"] = table(
        "contact faces (101 instants, 97 elements)",
        [c.n_faces for c in carts],
        [base.with_cartilage(c) for c in carts],
        args.repeats,
    )
    problems = [resampled_elements(base, n) for n in args.muscles]
    results["muscles"] = table(
        "muscle elements (101 instants, 2389 faces)",
        [len(p.model.muscles) for p in problems],
        problems,
        args.repeats,
    )
    print(f"\n1-min load average {os.getloadavg()[0]:.2f} at the end")
    return results


if __name__ == "__main__":
    main()
