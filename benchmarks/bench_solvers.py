"""The solves with and without their speed paths: rigid QPs (qpOASES), the contact force's
hand-written derivatives and the coupled instants' active-set Newton steps, a table of CPU
seconds.

Each case is solved alternately with the path on and off (``SolverOptions(qp=...)``,
``SolverOptions(contact_derivatives=...)``, ``SolverOptions(newton=...)``), ``--repeats``
times, in this process after one untimed warm-up of each (the stance prepared once), and the
medians of the CPU seconds of the NLP build plus solve are printed with the largest difference
of the results between the two; for the Newton steps also the largest difference of each from
Ipopt at ``tol=1e-12``::

    python benchmarks/bench_solvers.py [--repeats 3] [--data-dir ../shared/data]

Cases: OpenSim's tutorial stance, rigid, whole leg, 151 instants (when the shared data are
there); the default's uncoupled route and its coupled solve, 101 instants (the derivatives
compared with Ipopt at every instant).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np

from hipocp.problem import default_problem
from hipocp.solve import build_nlp, solve

ROOT = Path(__file__).resolve().parents[1]


def timed(problem) -> tuple[float, object]:
    c0 = time.process_time()
    res = solve(problem, nlp=build_nlp(problem), progress=False)
    return time.process_time() - c0, res


def cases(data_dir: Path):
    out = []
    if (data_dir / "opensim-gait2392").is_dir():
        from hipocp.opensim.problem import tutorial_problem

        tutorial, _ = tutorial_problem(data_dir, n_instants=151)
        out.append(("tutorial, rigid, 151 instants", tutorial, {"qp": True}, {"qp": False}))
    uncoupled = default_problem(mode="uncoupled")
    out.append(("default, uncoupled, 101 instants", uncoupled, {"qp": True}, {"qp": False}))
    coupled = default_problem()
    on, off = {"contact_derivatives": "hand"}, {"contact_derivatives": "ad"}
    ipopt = {"newton": False}
    out.append(("default, coupled, 101 instants", coupled, on | ipopt, off | ipopt))
    newton = ("default, coupled, Newton steps", coupled, {"newton": True}, ipopt)
    out.append(newton + ({"newton": False, "tol": 1e-12},))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--data-dir", type=Path, default=ROOT.parent / "shared" / "data")
    args = ap.parse_args(argv)
    print(f"2-core machine shared: 1-min load average {os.getloadavg()[0]:.2f} at the start")
    print(f"{'case':34s} {'path on':>9s} {'path off':>9s}  {'ratio':>6s}  largest difference")
    for label, problem, on, off, *reference in cases(args.data_dir):
        problem.stance_loads()  # prepared once, outside the timings
        runs = {"on": [], "off": []}
        results = {}
        for k in range(args.repeats + 1):
            for key, options in (("on", on), ("off", off)):
                cpu, results[key] = timed(problem.with_options(**options))
                if k:  # the first round warms up
                    runs[key].append(cpu)
        a, b = results["on"], results["off"]
        force = np.abs(a.forces_n - b.forces_n).max()
        hcf = np.abs(a.hcf_pelvis_n - b.hcf_pelvis_n).max()
        t_on, t_off = statistics.median(runs["on"]), statistics.median(runs["off"])
        print(
            f"{label:34s} {t_on:9.3f} {t_off:9.3f}  {t_off / t_on:6.2f}  forces {force:.1e} N, "
            f"HCF {hcf:.1e} N, solved {int(a.solved.sum())}/{int(b.solved.sum())}"
        )
        if reference:
            ref = solve(problem.with_options(**reference[0]), progress=False)
            print(
                f"{'':34s} against Ipopt at tol 1e-12: on, forces "
                f"{np.abs(a.forces_n - ref.forces_n).max():.1e} N, HCF "
                f"{np.abs(a.hcf_pelvis_n - ref.hcf_pelvis_n).max():.1e} N; off, forces "
                f"{np.abs(b.forces_n - ref.forces_n).max():.1e} N, HCF "
                f"{np.abs(b.hcf_pelvis_n - ref.hcf_pelvis_n).max():.1e} N"
            )
    print(f"1-min load average {os.getloadavg()[0]:.2f} at the end (CPU seconds, medians)")


if __name__ == "__main__":
    main()
