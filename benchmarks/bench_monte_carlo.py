"""Monte Carlo throughput: the study of ``problems/monte_carlo.py`` on a local Dask cluster, in
a fresh temporary folder, with where its CPU time goes.

Prints the wall time and runs per minute, and the CPU seconds of the whole process tree (this
process, the scheduler and the workers: ``getrusage`` of this process and its reaped children)
against the CPU seconds of the tasks themselves (each task's thread, stored with each sample)
and of their Ipopt calls: what is left is the cluster's own cost (start, imports, scheduling)::

    python benchmarks/bench_monte_carlo.py [--samples 200] [--workers 2] [--instants 14]
    python benchmarks/bench_monte_carlo.py --parts [--samples 20]

``--parts`` times, in this process and without Dask, what one worker does for each sample
(as :func:`hipocp.studies.montecarlo._run_sample` does it, step by step): the sample's
cartilage, the NLP's signature and graph, its Ipopt solver, the warm-start and stance look-ups
and the solve; CPU milliseconds per sample (medians), after one sample that fills the caches.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import tempfile
import time
from pathlib import Path


def _cpu(who=None) -> float:
    """CPU seconds of this process and its reaped children, or of ``who`` alone."""
    if who is not None:
        use = resource.getrusage(who)
        return use.ru_utime + use.ru_stime
    return _cpu(resource.RUSAGE_SELF) + _cpu(resource.RUSAGE_CHILDREN)


def parts(n_samples: int, instants: int, *, nlp_per_sample: bool = False) -> None:
    """Per-sample CPU of the steps of one worker's sample (see the module docstring)."""
    import numpy as np

    from hipocp.solve import build_nlp, solve
    from hipocp.studies import engine
    from hipocp.studies.distributions import ContactDistributions
    from hipocp.studies.montecarlo import _run_sample, face_capacity, sample_cartilage

    problem = engine.study_problem(None, n_instants=instants)
    draws = ContactDistributions()
    faces = not nlp_per_sample
    _run_sample(problem, draws.sample(0, n_samples), 2400, faces)  # fills the caches
    steps: dict[str, list[float]] = {}
    load0 = os.getloadavg()[0]
    clock = [0.0]

    def tick(name):
        now = time.process_time()
        steps.setdefault(name, []).append(now - clock[0])
        clock[0] = now

    for i in range(n_samples):
        clock[0] = time.process_time()

        cart = sample_cartilage(problem.cartilage, draws.sample(0, i), n_faces=2400)
        run = problem.with_cartilage(cart).with_mode("coupled")
        tick("sample cartilage (generic lunate)")
        capacity = face_capacity(2400, cart.n_faces) if faces else None
        if faces:
            nlp, _ = engine.cached_nlp(run, face_capacity=capacity)
        else:
            engine.structural_signature(run)
            nlp = build_nlp(run)
        tick("NLP: the worker's with the sample's faces (cache key, face table) or a new graph")
        nlp.warm  # noqa: B018 - creates the Ipopt solver
        tick("Ipopt solver (nlpsol)")
        starts = engine._lru(engine._STATE.starts, engine.start_signature(run), dict)
        stance = engine.cached_stance(run)
        tick("warm starts and stance (cache keys)")
        res = solve(stance, nlp=nlp, progress=False, starts=starts)
        tick("solve (Ipopt and the per-instant work)")
        res.summary()
        tick("summary")
        steps.setdefault("Ipopt iterations", []).append(sum(r.iterations for r in res.records))
    how = "a new NLP per sample" if nlp_per_sample else "the faces as NLP parameters"
    print(
        f"one worker's sample, {n_samples} samples of {instants} instants in this process, "
        f"{how}; 1-minute load average {load0:.1f} to {os.getloadavg()[0]:.1f}\n"
    )
    print("| step | CPU ms per sample (median) |")
    print("|---|---|")
    total = 0.0
    for name, values in steps.items():
        if name == "Ipopt iterations":
            continue
        total += float(np.median(values))
        print(f"| {name} | {1e3 * np.median(values):.1f} |")
    print(f"| sum | {1e3 * total:.1f} |")
    print(f"\nIpopt iterations per sample (median): {np.median(steps['Ipopt iterations']):.0f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--instants", type=int, default=14)
    ap.add_argument("--parts", action="store_true", help="time one worker's steps per sample")
    ap.add_argument(
        "--nlp-per-sample",
        action="store_true",
        help="with --parts: build an NLP per sample (the faces built in), as before",
    )
    args = ap.parse_args(argv)
    if args.parts:
        parts(
            args.samples if args.samples != 200 else 20,
            args.instants,
            nlp_per_sample=args.nlp_per_sample,
        )
        return

    from hipocp.studies.cluster import ClusterOptions, dask_client
    from hipocp.studies.engine import study_problem
    from hipocp.studies.montecarlo import monte_carlo

    load0 = os.getloadavg()[0]
    t0, c0, own0 = time.perf_counter(), _cpu(), _cpu(resource.RUSAGE_SELF)
    problem = study_problem(None, n_instants=args.instants)
    with tempfile.TemporaryDirectory() as tmp:
        with dask_client(ClusterOptions(workers=args.workers)) as client:
            t_ready = time.perf_counter()
            outcome = monte_carlo(
                problem,
                Path(tmp) / "mc",
                n_samples=args.samples,
                client=client,
                progress=False,
                figures=False,
            )
        wall, cpu, own = time.perf_counter() - t0, _cpu() - c0, _cpu(resource.RUSAGE_SELF) - own0
        metas = [
            json.loads(p.read_text())["meta"] for p in (Path(tmp) / "mc" / "samples").glob("s*")
        ]
    task_cpu = sum(m["cpu_time_s"] for m in metas)
    solve = sum(r["solve_time_s"] for r in outcome.rows)
    n = outcome.computed
    print(
        f"Monte Carlo: {n} samples of {args.instants} instants on {args.workers} local "
        f"workers; 1-minute load average {load0:.1f} to {os.getloadavg()[0]:.1f}\n"
    )
    print("| | seconds | per sample (ms) |")
    print("|---|---|---|")
    rows = [
        ("wall, cluster start to cluster closed", wall, None),
        ("wall, the study (samples submitted to the last stored)", outcome.wall_time_s, None),
        ("cluster start (wall)", t_ready - t0, None),
        ("CPU, whole process tree", cpu, cpu / n),
        ("CPU, the tasks (sum over samples)", task_cpu, task_cpu / n),
        ("CPU, this process (client and scheduler: samples drawn, results stored)", own, own / n),
        ("CPU, the nannies and workers but their tasks", cpu - own - task_cpu, None),
        ("Ipopt wall inside the tasks (sum)", solve, solve / n),
    ]
    for name, s, per in rows:
        print(f"| {name} | {s:.2f} | {'' if per is None else f'{1e3 * per:.0f}'} |")
    print(
        f"\nruns per minute: {60 * n / outcome.wall_time_s:.0f} (the study's wall time), "
        f"{60 * n * args.workers / task_cpu:.0f} at the tasks' CPU time on {args.workers} "
        f"idle cores, {60 * n * args.workers / cpu:.0f} at the whole tree's"
    )


if __name__ == "__main__":
    main()
