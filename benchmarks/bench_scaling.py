"""Cost against problem size: instants, contact faces and muscle elements, one at a time.

From the default problem (101 instants, 2389 faces, 97 muscle elements, coupled, warm starts),
each size is varied alone:

* instants 14, 101, 401 (the stance resampled);
* faces 500, 2400, 8000, 32 000 (the generic lunate triangulated finer);
* muscle elements about 40, 97, 200: every muscle part keeps its total PCSA and gets
  ``round(n_part * target / 97)`` elements (at least one), taken evenly from its own elements
  (fewer) or repeated (more), so that the mechanics stay those of the default.

For each: NLP build (s), coupled solve (s, Ipopt time summed over instants), preparation of the
per-instant loads and the rest of the Python loop (s), Ipopt iterations, and the growth
exponent against the smallest size, ``log(cost / cost_0) / log(size / size_0)`` (1 = linear,
below 1 = better than linear). Run::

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
    rows = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        nlp = build_nlp(problem)
        t1 = time.perf_counter()
        res = solve(problem, nlp=nlp, progress=False)
        t2 = time.perf_counter()
        ipopt = sum(r.solve_time_s for r in res.records)
        rows.append(
            {
                "build_s": t1 - t0,
                "solve_s": ipopt,
                "loop_s": (t2 - t1) - ipopt,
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
        f"{'size':>6} {'build s':>8} {'solve s':>8} {'loop s':>7} {'iters':>6} "
        f"{'solved':>7} {'ms/inst':>8} {'growth build':>12} {'growth solve':>12}"
    )
    print(head)
    print("-" * len(head))
    out, first = [], None
    for size, problem in zip(sizes, problems, strict=True):
        r = measure(problem, repeats) | {"size": size}
        first = first or r
        print(
            f"{size:6d} {r['build_s']:8.3f} {r['solve_s']:8.3f} {r['loop_s']:7.3f} "
            f"{int(r['iterations']):6d} {int(r['solved']):4d}/{int(r['n']):<3d}"
            f"{1e3 * r['solve_s'] / r['n']:8.2f} "
            f"{growth(r['build_s'], first['build_s'], size, first['size']):12.2f} "
            f"{growth(r['solve_s'], first['solve_s'], size, first['size']):12.2f}"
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
