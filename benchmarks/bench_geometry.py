"""Speed of the muscle geometry over a stance: a table of median times.

The Rajagopal-family model of the shared data (80 muscles, 42 of them wrapping over cylinders,
the gastrocnemii over two) at 150 frames of the gait2392 tutorial's walking kinematics (its
inverse-kinematics file; the coordinates it lacks stay at their defaults): forward kinematics
of every body, and the whole geometry (wrapped paths, lengths and moment arms about the right
leg's seven coordinates) vectorised over frames. Also the gait2392 model (no wrapping, 92
muscles, conditional and moving path points). Run::

    python benchmarks/bench_geometry.py [--frames 150] [--repeat 5]
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import time
from pathlib import Path

import numpy as np

from hipocp.opensim.files import read_storage
from hipocp.opensim.geometry import body_transforms, path_geometry, resolve_coordinates
from hipocp.opensim.kinematics import coordinates_from_storage, read_osim

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("HIPOCP_SHARED_DATA", ROOT.parent / "shared" / "data"))
LEG = (
    "hip_flexion_r",
    "hip_adduction_r",
    "hip_rotation_r",
    "knee_angle_r",
    "ankle_angle_r",
    "subtalar_angle_r",
    "mtp_angle_r",
)


def frames_of(model, n_frames: int) -> dict[str, np.ndarray]:
    kin = read_storage(DATA / "opensim-gait2392" / "subject01_walk1_ik.mot")
    q = coordinates_from_storage(model, kin)
    t = np.linspace(kin.time_s[0], kin.time_s[-1], n_frames)
    return {c: np.interp(t, kin.time_s, v) for c, v in q.items()}


def median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    logging.getLogger("hipocp").setLevel(logging.ERROR)  # the defaults' warning, once per call
    rows = []
    for folder, name in (
        ("opensim-rajagopal-lai-uhlrich2023", "RajagopalLaiUhlrich2023.osim"),
        ("opensim-gait2392", "subject01_simbody_adjusted.osim"),
    ):
        model = read_osim(DATA / folder / name)
        q = frames_of(model, args.frames)
        muscles = list(model.muscles)
        wrapped = sum(bool(m.wraps) for m in model.muscles.values())
        full = resolve_coordinates(model, q)
        fk = median_time(lambda m=model, f=full: body_transforms(m, f), args.repeat)
        geo = median_time(
            lambda m=model, q=q, mu=muscles: path_geometry(m, q, mu, LEG, warn_inside=False),
            args.repeat,
        )
        rows.append(
            {
                "model": name,
                "muscles": len(muscles),
                "wrapped": wrapped,
                "frames": args.frames,
                "kinematics_s": fk,
                "geometry_s": geo,
            }
        )
    print(
        f"{'model':<34} {'muscles':>7} {'wrapped':>7} {'frames':>6} {'FK s':>7} {'geometry s':>10}"
    )
    for r in rows:
        print(
            f"{r['model']:<34} {r['muscles']:7d} {r['wrapped']:7d} {r['frames']:6d} "
            f"{r['kinematics_s']:7.3f} {r['geometry_s']:10.3f}"
        )
    load = os.getloadavg()[0]
    print(f"(medians of {args.repeat}; load average {load:.1f} on {os.cpu_count()} cores)")
    return rows


if __name__ == "__main__":
    main()
