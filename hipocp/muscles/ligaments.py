r"""Hip capsule ligaments as bundles of tension-only springs between the pelvis and the femur.

Each spring runs from a point fixed in the pelvis, :math:`P`, to a point fixed in the femur,
:math:`S` (which moves with the femoral-head translation :math:`u` in coupled mode, as the
muscles' leg points do). Its length is :math:`L = |P - (S + u)|`, its stretch
:math:`\delta = L - L_0` past the slack length :math:`L_0`, and its tension follows the
tension-only law of Blankevoort et al. (1991, J Biomech Eng 113:263-269) with a quadratic toe
region, which has no kink at the slack length (force and stiffness both continuous):

.. math::

    F(\delta) = k \begin{cases} 0 & \delta \le 0 \\ \delta^2 / (2 \delta_t) & 0 < \delta <
    \delta_t \\ \delta - \delta_t / 2 & \delta \ge \delta_t \end{cases}, \qquad
    \delta_t = 2 \varepsilon_l L_0,

with :math:`\varepsilon_l = 0.03` (Blankevoort et al.'s value) and :math:`k` the linear
stiffness of the spring. The spring pulls the femur towards :math:`P`.

Stiffness and number of springs per ligament are those of the thesis among the seed documents,
after Zou et al.: ischiofemoral 8 springs of 5 N/mm, inferior iliofemoral 6 of 17 N/mm,
superior iliofemoral 6 of 16 N/mm, pubofemoral 6 of 6 N/mm, ligamentum teres 6 of 12 N/mm
(:data:`ZOU_SPRINGS`).

Slack lengths are an assumption, stated with the set (``slack_pose``), chosen by name
(:data:`SLACK_ASSUMPTIONS`) and applied identically to every model by :func:`slack_at_pose`:

* ``"gait_range"`` (the default): each spring's slack length is its greatest length over the
  hip poses of normal walking (:data:`GAIT_RANGE_DEG`), times :data:`GAIT_RANGE_PRESTRAIN`
  (1: zero strain at the pose of the range that stretches it most). The capsule is then slack
  throughout a normal gait and engages only beyond it, towards the ends of the range of motion,
  as the cadaver studies describe it: the iliofemoral ligament restrains extension and external
  rotation, the ischiofemoral internal rotation, the pubofemoral abduction and extension, each
  near the end of range and little in the mid-range (Fuss & Bacher 1991, Am J Anat 192:1-13;
  Hewitt et al. 2002, J Arthroplasty 17:82-89; Martin et al. 2008, Arthroscopy 24:188-195;
  van Arkel et al. 2015, Bone Joint J 97-B:484-491).
* ``"neutral"``: zero strain in the neutral standing pose (all hip angles zero), the former
  default; it makes the iliofemoral bands pull hundreds of newtons in terminal stance.

Ligament files (:func:`read_ligament_csv`) give attachments for models that carry none.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

TOE_STRAIN = 0.03
"""Blankevoort et al.'s (1991) :math:`\\varepsilon_l`; the toe region ends at twice it."""

ZOU_SPRINGS = {
    "ischiofemoral": (8, 5.0e3),
    "iliofemoral_inferior": (6, 17.0e3),
    "iliofemoral_superior": (6, 16.0e3),
    "pubofemoral": (6, 6.0e3),
    "ligamentum_teres": (6, 12.0e3),
}
"""Ligament -> (number of springs, stiffness per spring in N/m), after Zou et al."""

SEGMENTS = ("pelvis", "femur")

GAIT_RANGE_DEG = {"flexion": (-20.0, 40.0), "adduction": (-10.0, 10.0), "rotation": (-10.0, 10.0)}
"""Hip angles of normal walking (degrees; flexion, adduction and internal rotation positive,
hipocp's hip sequence :func:`hipocp.vocab.rot_zxy`): the normative means of Kadaba et al.
(1990, J Orthop Res 8:383-392) and Perry & Burnfield (2010, Gait Analysis, ch. 9) reach about
30-35 deg of flexion at initial contact and 10 deg of extension in terminal stance, about 7-10
deg of adduction and of abduction and under 10 deg of rotation either way; the bounds add
about two inter-subject SD (5 deg) to those means, rounded, so that the range covers most
normal walkers. A chosen envelope: the slack lengths, hence the ligament forces, follow it."""

GAIT_RANGE_PRESTRAIN = 1.0
"""Slack length over the greatest length in :data:`GAIT_RANGE_DEG` (1: slack up to the edge of
the gait range, taut beyond it). A chosen number."""

GAIT_RANGE_STEPS = 5
"""Angles per hip axis in the grid over :data:`GAIT_RANGE_DEG` (5 x 5 x 5 poses)."""

SLACK_ASSUMPTIONS = ("gait_range", "neutral")
"""Names of the slack-length assumptions of :func:`slack_at_pose`."""


def gait_range_rotations() -> np.ndarray:
    """The femur's orientations in the pelvis frame over :data:`GAIT_RANGE_DEG`, (P, 3, 3)."""
    from hipocp.vocab import rot_zxy

    axes = [
        np.deg2rad(np.linspace(*GAIT_RANGE_DEG[k], GAIT_RANGE_STEPS))
        for k in ("flexion", "adduction", "rotation")
    ]
    return np.array([rot_zxy(f, a, r) for f in axes[0] for a in axes[1] for r in axes[2]])


def slack_lengths_m(pelvis: np.ndarray, femur_neutral: np.ndarray, slack: str) -> np.ndarray:
    """Slack lengths (n,) of springs from ``pelvis`` (n, 3) to ``femur_neutral`` (n, 3), the
    femur points in the pelvis frame at the neutral pose, under the assumption ``slack``
    (:data:`SLACK_ASSUMPTIONS`); the femur turns about the hip centre (the origin)."""
    if slack == "neutral":
        return np.linalg.norm(pelvis - femur_neutral, axis=1)
    if slack == "gait_range":
        moved = np.einsum("pij,nj->pni", gait_range_rotations(), femur_neutral)
        return GAIT_RANGE_PRESTRAIN * np.linalg.norm(pelvis[None] - moved, axis=2).max(axis=0)
    raise ValueError(f"unknown slack-length assumption {slack!r}; known: {SLACK_ASSUMPTIONS}")


def slack_description(slack: str, model: str) -> str:
    """The assumption ``slack`` in words, as results report it."""
    if slack == "neutral":
        return f"zero strain at the neutral pose of {model} (hip angles zero)"
    if slack == "gait_range":
        r = GAIT_RANGE_DEG
        return (
            f"slack up to the edge of the normal gait range ({model}): greatest length over hip "
            f"flexion {r['flexion'][0]:g} to {r['flexion'][1]:g} deg, adduction "
            f"{r['adduction'][0]:g} to {r['adduction'][1]:g} deg, rotation {r['rotation'][0]:g} "
            f"to {r['rotation'][1]:g} deg, times {GAIT_RANGE_PRESTRAIN:g}"
        )
    raise ValueError(f"unknown slack-length assumption {slack!r}; known: {SLACK_ASSUMPTIONS}")


@dataclass(frozen=True)
class Ligament:
    """One spring of a ligament bundle.

    Parameters
    ----------
    name : unique spring name (e.g. ``"pubofemoral_3"``).
    bundle : the ligament it belongs to (e.g. ``"pubofemoral"``).
    pelvis_point_m : attachment on the pelvis, pelvis frame (hip-centre origin), m.
    femur_point_m : attachment on the femur, femur frame (head-centre origin), m.
    stiffness_n_per_m : linear stiffness past the toe region (> 0).
    slack_length_m : length at which it starts to pull (> 0).
    """

    name: str
    bundle: str
    pelvis_point_m: tuple[float, float, float]
    femur_point_m: tuple[float, float, float]
    stiffness_n_per_m: float
    slack_length_m: float

    def __post_init__(self):
        for key in ("pelvis_point_m", "femur_point_m"):
            v = np.asarray(getattr(self, key), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ValueError(f"ligament {self.name!r}: {key} must be 3 finite numbers")
        if not (np.isfinite(self.stiffness_n_per_m) and self.stiffness_n_per_m > 0):
            raise ValueError(
                f"ligament {self.name!r}: stiffness must be a positive number of N/m, got "
                f"{self.stiffness_n_per_m!r}"
            )
        if not (np.isfinite(self.slack_length_m) and self.slack_length_m > 0):
            raise ValueError(
                f"ligament {self.name!r}: slack length must be a positive number of metres, got "
                f"{self.slack_length_m!r}"
            )


@dataclass(frozen=True)
class LigamentSet:
    """The hip capsule ligaments of a model, with the assumption that set their slack lengths.

    ``slack_pose`` states it in words (e.g. "zero strain at the neutral pose"), reported with
    the results.
    """

    ligaments: tuple[Ligament, ...]
    slack_pose: str
    toe_strain: float = TOE_STRAIN

    def __post_init__(self):
        names = [lig.name for lig in self.ligaments]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"duplicate ligament spring names {dup}")
        if not 0 < self.toe_strain < 1:
            raise ValueError(f"toe_strain must be in (0, 1), got {self.toe_strain}")

    def __len__(self) -> int:
        return len(self.ligaments)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(lig.name for lig in self.ligaments)

    @property
    def bundles(self) -> tuple[str, ...]:
        return tuple(lig.bundle for lig in self.ligaments)

    @property
    def stiffness_n_per_m(self) -> np.ndarray:
        return np.array([lig.stiffness_n_per_m for lig in self.ligaments])

    @property
    def slack_length_m(self) -> np.ndarray:
        return np.array([lig.slack_length_m for lig in self.ligaments])

    @property
    def pelvis_points_m(self) -> np.ndarray:
        """3 x L attachments on the pelvis (pelvis frame)."""
        return np.array([lig.pelvis_point_m for lig in self.ligaments], dtype=float).T

    @property
    def femur_points_m(self) -> np.ndarray:
        """3 x L attachments on the femur (femur frame)."""
        return np.array([lig.femur_point_m for lig in self.ligaments], dtype=float).T

    def scaled(self, length_scale: float) -> LigamentSet:
        """Attachments and slack lengths scaled by ``length_scale`` (stiffness unchanged)."""
        from dataclasses import replace

        return replace(
            self,
            ligaments=tuple(
                replace(
                    lig,
                    pelvis_point_m=tuple(length_scale * c for c in lig.pelvis_point_m),
                    femur_point_m=tuple(length_scale * c for c in lig.femur_point_m),
                    slack_length_m=lig.slack_length_m * length_scale,
                )
                for lig in self.ligaments
            ),
        )

    def with_slack_scale(self, factor: float) -> LigamentSet:
        """Every slack length times ``factor`` (below 1: tighter; the sensitivity study)."""
        from dataclasses import replace

        if not factor > 0:
            raise ValueError(f"slack-length factor must be positive, got {factor}")
        return replace(
            self,
            ligaments=tuple(
                replace(lig, slack_length_m=lig.slack_length_m * factor) for lig in self.ligaments
            ),
            slack_pose=f"{self.slack_pose}, times {factor:g}",
        )


def tension_n(stretch_m, stiffness_n_per_m, toe_m):
    r"""The tension-only law :math:`F(\delta)` above, numpy or CasADi (elementwise).

    Written as :math:`k\,(\min(p, \delta_t)^2 / (2\delta_t) + \max(p - \delta_t, 0))` with
    :math:`p = \max(\delta, 0)`.
    """
    try:
        import casadi as ca

        symbolic = isinstance(stretch_m, (ca.SX, ca.MX))
    except ImportError:  # pragma: no cover
        symbolic = False
    if symbolic:
        p = ca.fmax(stretch_m, 0)
        return stiffness_n_per_m * (ca.fmin(p, toe_m) ** 2 / (2 * toe_m) + ca.fmax(p - toe_m, 0))
    p = np.maximum(np.asarray(stretch_m, dtype=float), 0.0)
    return stiffness_n_per_m * (np.minimum(p, toe_m) ** 2 / (2 * toe_m) + np.maximum(p - toe_m, 0))


def ligament_forces(
    ligaments: LigamentSet,
    pelvis_points_m: np.ndarray,
    femur_points_m: np.ndarray,
    *,
    translation_m=None,
    slack_length_m=None,
    stiffness_n_per_m=None,
) -> tuple[np.ndarray, np.ndarray]:
    """Tensions (N, L) and unit directions (3 x L, from the femur towards the pelvis) of the
    springs at one instant; ``femur_points_m`` in the pelvis frame at the pose (before the head
    translation ``translation_m``)."""
    u = np.zeros(3) if translation_m is None else np.asarray(translation_m, dtype=float)
    rel = pelvis_points_m - (femur_points_m + u[:, None])
    length = np.linalg.norm(rel, axis=0)
    slack = ligaments.slack_length_m if slack_length_m is None else np.asarray(slack_length_m)
    k = ligaments.stiffness_n_per_m if stiffness_n_per_m is None else np.asarray(stiffness_n_per_m)
    toe = 2 * ligaments.toe_strain * slack
    return tension_n(length - slack, k, toe), rel / length


def slack_at_pose(
    bundles: dict[str, tuple[np.ndarray, np.ndarray]],
    femur_rotation: np.ndarray,
    *,
    springs: dict[str, tuple[int, float]] | None = None,
    pose: str = "the generic model",
    slack: str = "gait_range",
) -> LigamentSet:
    """Springs whose slack lengths follow the assumption ``slack`` (:data:`SLACK_ASSUMPTIONS`).

    Parameters
    ----------
    bundles : ligament -> (pelvis points, femur points), each (n, 3) in their segment frames
        (the springs' attachments, one row per spring).
    femur_rotation : the femur's orientation in the pelvis frame at the neutral pose.
    springs : ligament -> (number of springs, stiffness N/m); :data:`ZOU_SPRINGS` by default.
    pose : the model, in words (it goes into the stated assumption).
    slack : ``"gait_range"`` (slack over the normal gait range) or ``"neutral"`` (zero strain
        at the neutral pose).
    """
    springs = ZOU_SPRINGS if springs is None else springs
    slack_description(slack, pose)  # refuses an unknown assumption before any work
    out = []
    for bundle, (pelvis, femur) in bundles.items():
        if bundle not in springs:
            raise ValueError(f"no stiffness for ligament {bundle!r}; known: {sorted(springs)}")
        n, k = springs[bundle]
        pelvis, femur = np.atleast_2d(pelvis), np.atleast_2d(femur)
        if len(pelvis) != n or len(femur) != n:
            raise ValueError(
                f"ligament {bundle!r}: {len(pelvis)} pelvis and {len(femur)} femur points for "
                f"{n} springs"
            )
        lengths = slack_lengths_m(pelvis, femur @ np.asarray(femur_rotation).T, slack)
        for i in range(n):
            out.append(
                Ligament(
                    f"{bundle}_{i + 1}",
                    bundle,
                    tuple(pelvis[i]),
                    tuple(femur[i]),
                    k,
                    float(lengths[i]),
                )
            )
    return LigamentSet(tuple(out), slack_pose=slack_description(slack, pose))


def spread(start, end, n: int) -> np.ndarray:
    """``n`` points at the centres of ``n`` equal pieces of the line from ``start`` to ``end``."""
    t = (np.arange(n) + 0.5) / n
    a, b = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    return a + t[:, None] * (b - a)


LIGAMENT_COLUMNS = ("ligament", "segment", "x_m", "y_m", "z_m")


def read_ligament_csv(path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Ligament attachments from a CSV file, for models that carry none (e.g. OpenSim ones).

    Columns ``ligament, segment, x_m, y_m, z_m``: one row per spring end, ``segment`` either
    ``pelvis`` (hipocp pelvis frame, hip-centre origin) or ``femur`` (hipocp femur frame,
    head-centre origin), the k-th pelvis row of a ligament paired with its k-th femur row.
    Returns ligament -> (pelvis points, femur points), as :func:`slack_at_pose` takes them.
    """
    path = Path(path)
    with path.open() as fh:
        rows = [r for r in csv.DictReader(line for line in fh if not line.startswith("#"))]
    if not rows:
        raise ValueError(f"{path}: no ligament rows")
    missing = [c for c in LIGAMENT_COLUMNS if c not in rows[0]]
    if missing:
        raise ValueError(f"{path}: missing column(s) {missing}; expected {LIGAMENT_COLUMNS}")
    points: dict[str, dict[str, list]] = {}
    for i, r in enumerate(rows, start=2):
        name, seg = r["ligament"].strip(), r["segment"].strip().lower()
        if seg not in SEGMENTS:
            raise ValueError(
                f"{path}, line {i}: ligament {name!r} is attached to segment {seg!r}; a hip "
                f"ligament joins {SEGMENTS}"
            )
        try:
            xyz = [float(r[c]) for c in ("x_m", "y_m", "z_m")]
        except ValueError:
            raise ValueError(
                f"{path}, line {i}: ligament {name!r}: a coordinate is not a number"
            ) from None
        points.setdefault(name, {"pelvis": [], "femur": []})[seg].append(xyz)
    out = {}
    for name, p in points.items():
        if len(p["pelvis"]) != len(p["femur"]) or not p["pelvis"]:
            raise ValueError(
                f"{path}: ligament {name!r} has {len(p['pelvis'])} pelvis and "
                f"{len(p['femur'])} femur points; they must pair up"
            )
        out[name] = (np.array(p["pelvis"]), np.array(p["femur"]))
    return out


def write_ligament_csv(ligaments: LigamentSet, path, *, comment: str = "") -> Path:
    """Write a ligament file that :func:`read_ligament_csv` reads (one pelvis and one femur row
    per spring, in the springs' order)."""
    path = Path(path)
    with path.open("w", newline="") as fh:
        if comment:
            fh.write(f"# {comment}\n")
        w = csv.writer(fh)
        w.writerow(LIGAMENT_COLUMNS)
        for lig in ligaments.ligaments:
            w.writerow([lig.bundle, "pelvis", *(f"{c:.9g}" for c in lig.pelvis_point_m)])
            w.writerow([lig.bundle, "femur", *(f"{c:.9g}" for c in lig.femur_point_m)])
    return path
