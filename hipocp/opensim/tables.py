"""Muscle geometry tables in the format of OpenSim's own geometry (the oracle's CSV files).

* ``poses.csv``: a ``pose`` column and one column per coordinate (radians or metres);
* ``lengths.csv``: a ``pose`` column and one column per muscle, musculotendon length (m);
* ``moment_arms.csv``: long format ``pose,muscle,coordinate,moment_arm_m`` (OpenSim's sign
  convention), entries that are exactly zero (the muscle does not span the coordinate) left out.

:func:`read_poses`, :func:`write_geometry` and :func:`compare_geometry` (our tables against
OpenSim's: length and moment-arm differences, the fractions within tolerance, the worst).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hipocp.opensim.geometry import PathGeometry

LENGTHS, MOMENT_ARMS = "lengths.csv", "moment_arms.csv"


def _number(text: str, where: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"{where}: {text!r} is not a number") from None


def read_poses(path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The pose numbers and coordinate columns (SI) of a poses table."""
    path = Path(path)
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows or not rows[0] or rows[0][0] != "pose":
        raise ValueError(f"{path}: expected a header starting with 'pose'")
    header = rows[0]
    if len(set(header)) != len(header):
        raise ValueError(f"{path}: repeated column names in the header")
    body = [r for r in rows[1:] if r]
    if not body:
        raise ValueError(f"{path}: no poses")
    for i, r in enumerate(body, start=2):
        if len(r) != len(header):
            raise ValueError(f"{path}: line {i} has {len(r)} values, the header {len(header)}")
    values = np.array(
        [
            [_number(v, f"{path} line {i} column {header[j]!r}") for j, v in enumerate(r)]
            for i, r in enumerate(body, start=2)
        ]
    )
    poses = values[:, 0].astype(int)
    return poses, {c: values[:, j] for j, c in enumerate(header) if j > 0}


def _fmt(v: float) -> str:
    return f"{v:.10g}"


def write_geometry(geometry: PathGeometry, poses: np.ndarray, out) -> tuple[Path, Path]:
    """Write ``lengths.csv`` and ``moment_arms.csv`` into the folder ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lengths, arms = out / LENGTHS, out / MOMENT_ARMS
    with lengths.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["pose", *geometry.muscles])
        for p, row in zip(poses, geometry.lengths_m, strict=True):
            w.writerow([int(p), *(_fmt(v) for v in row)])
    with arms.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["pose", "muscle", "coordinate", "moment_arm_m"])
        for i, p in enumerate(poses):
            for j, m in enumerate(geometry.muscles):
                for k, c in enumerate(geometry.coordinates):
                    v = geometry.moment_arms_m[i, j, k]
                    if v != 0.0:
                        w.writerow([int(p), m, c, _fmt(v)])
    return lengths, arms


def _read_lengths(path: Path) -> dict[tuple[int, str], float]:
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    return {
        (int(r[0]), header[j]): float(v) for r in rows[1:] if r for j, v in enumerate(r) if j > 0
    }


def _read_arms(path: Path) -> dict[tuple[int, str, str], float]:
    with path.open(newline="") as fh:
        return {
            (int(r["pose"]), r["muscle"], r["coordinate"]): float(r["moment_arm_m"])
            for r in csv.DictReader(fh)
        }


@dataclass(frozen=True)
class Agreement:
    """Our geometry against a reference's (OpenSim's), pair by pair.

    ``length_errors``: (pose, muscle, |difference| m); ``arm_errors``: (pose, muscle,
    coordinate, ours, reference, |difference| m), over the union of both tables' non-zero
    entries (an entry absent from one table counts as zero there).
    """

    length_errors: list
    arm_errors: list
    length_tol_m: float
    arm_tol_m: float

    @property
    def length_fraction(self) -> float:
        return float(np.mean([e[2] <= self.length_tol_m for e in self.length_errors]))

    @property
    def arm_fraction(self) -> float:
        return float(np.mean([e[5] <= self.arm_tol_m for e in self.arm_errors]))

    def per_muscle(self) -> list[tuple[str, float, float, float, float]]:
        """(muscle, max length error, fraction within, max arm error, fraction within)."""
        out = []
        for m in dict.fromkeys(e[1] for e in self.length_errors):
            le = np.array([e[2] for e in self.length_errors if e[1] == m])
            ae = np.array([e[5] for e in self.arm_errors if e[1] == m] or [0.0])
            out.append(
                (
                    m,
                    float(le.max()),
                    float(np.mean(le <= self.length_tol_m)),
                    float(ae.max()),
                    float(np.mean(ae <= self.arm_tol_m)),
                )
            )
        return out


def compare_geometry(
    ours, reference, *, muscles=None, length_tol_m: float = 0.5e-3, arm_tol_m: float = 2e-3
) -> Agreement:
    """Compare the tables in folder ``ours`` with those in folder ``reference``.

    ``muscles``: only these (default: every muscle of the reference's lengths table); only the
    poses of our tables are compared.
    """
    ours, reference = Path(ours), Path(reference)
    l_ours, l_ref = _read_lengths(ours / LENGTHS), _read_lengths(reference / LENGTHS)
    poses = sorted({p for p, _ in l_ours})
    names = list(dict.fromkeys(m for _, m in l_ref)) if muscles is None else list(muscles)
    missing = sorted({m for m in names if (poses[0], m) not in l_ours})
    if missing:
        raise ValueError(f"{ours / LENGTHS}: no column for muscles {missing}")
    length_errors = [(p, m, abs(l_ours[p, m] - l_ref[p, m])) for p in poses for m in names]
    a_ours, a_ref = _read_arms(ours / MOMENT_ARMS), _read_arms(reference / MOMENT_ARMS)
    keys = sorted(
        {k for k in a_ref if k[0] in set(poses) and k[1] in set(names)}
        | {k for k in a_ours if k[1] in set(names)}
    )
    arm_errors = []
    for k in keys:
        mine, theirs = a_ours.get(k, 0.0), a_ref.get(k, 0.0)
        arm_errors.append((*k, mine, theirs, abs(mine - theirs)))
    return Agreement(length_errors, arm_errors, length_tol_m, arm_tol_m)
