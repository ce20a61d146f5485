"""The musculoskeletal model as data: segments, joints, muscle elements, and their geometry.

Frames follow ISB/OpenSim: X anterior, Y superior, Z to the right. The pelvis frame of the
modelled (right) side has its origin at the hip joint centre. The femur frame has its origin at
the femoral-head centre and coincides with the pelvis frame at the neutral pose; its Y axis runs
from the knee joint centre to the hip joint centre. The tibia frame has its origin at the knee
joint centre (Y towards it from the ankle), the foot frame at the ankle joint centre.

Joint angles (radians): hip flexion (about Z), adduction (about X), internal rotation (about Y),
applied body-fixed in that order as OpenSim's ``hip_r``; knee flexion positive (the shank rotates
about the femur's Z axis by ``-knee``); ankle dorsiflexion positive (about the shank's Z axis).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from hipocp.vocab import rot_z, rot_zxy

if TYPE_CHECKING:
    from hipocp.muscles.ligaments import LigamentSet

SEGMENTS = ("pelvis", "femur", "tibia", "foot")
LEG_SEGMENTS = ("femur", "tibia", "foot")
LEG_COORDINATES = ("knee_flexion", "ankle_dorsiflexion")


@dataclass(frozen=True)
class PathPoint:
    """A point of a muscle path, fixed in one segment (coordinates in metres, segment frame)."""

    segment: str
    xyz_m: tuple[float, float, float]

    def __post_init__(self):
        if self.segment not in SEGMENTS:
            raise ValueError(f"path point segment {self.segment!r} is not one of {SEGMENTS}")
        if len(self.xyz_m) != 3 or not np.all(np.isfinite(self.xyz_m)):
            raise ValueError(f"path point coordinates {self.xyz_m!r} must be 3 finite numbers")


@dataclass(frozen=True)
class WrapCylinder:
    """A wrapping cylinder fixed in one segment (centre and unit axis in its frame, metres).

    The hip-crossing segment of an element with a cylinder wraps around it when the straight
    line would pass through it; see :func:`hipocp.wrapping.wrap_segment`.
    """

    name: str
    segment: str
    centre_m: tuple[float, float, float]
    axis: tuple[float, float, float]
    radius_m: float
    direction: int | None = None

    def __post_init__(self):
        if self.direction not in (None, 1, -1):
            raise ValueError(f"wrap cylinder {self.name!r}: direction must be None, +1 or -1")
        if self.segment not in SEGMENTS:
            raise ValueError(f"wrap cylinder {self.name!r}: segment {self.segment!r} unknown")
        if not self.radius_m > 0:
            raise ValueError(f"wrap cylinder {self.name!r}: radius must be positive")
        if not np.isclose(np.linalg.norm(self.axis), 1.0):
            raise ValueError(f"wrap cylinder {self.name!r}: axis must be a unit vector")


@dataclass(frozen=True)
class MuscleElement:
    """One line-of-action element of a muscle.

    Parameters
    ----------
    name : element name, unique in the model (e.g. ``"glmed_2"``).
    muscle : the anatomical muscle it belongs to (e.g. ``"gluteus_medius"``).
    path : origin, via points and insertion, in order from proximal to distal (from the
        pelvis for a hip-crossing element).
    pcsa_m2 : physiological cross-sectional area of the element, m^2 (> 0).
    wrap : optional cylinder the hip-crossing segment wraps around.
    """

    name: str
    muscle: str
    path: tuple[PathPoint, ...]
    pcsa_m2: float
    wrap: WrapCylinder | None = None

    def __post_init__(self):
        if not (np.isfinite(self.pcsa_m2) and self.pcsa_m2 > 0):
            raise ValueError(
                f"muscle element {self.name!r}: PCSA must be a positive number of m^2, "
                f"got {self.pcsa_m2!r}"
            )
        if len(self.path) < 2:
            raise ValueError(f"muscle element {self.name!r}: a path needs at least two points")
        first = self.path[0].segment
        if all(p.segment == first for p in self.path):
            raise ValueError(
                f"muscle element {self.name!r}: the path never leaves the {first} (it crosses "
                "no joint)"
                if first != "pelvis"
                else f"muscle element {self.name!r}: the path never reaches the leg"
            )

    @property
    def crosses_hip(self) -> bool:
        """Whether the element starts on the pelvis (and so crosses the hip)."""
        return self.path[0].segment == "pelvis"

    @property
    def crossing_index(self) -> int:
        """Index of the first path point off the first segment: for a hip-crossing element,
        the hip-crossing segment ends there."""
        first = self.path[0].segment
        return next(i for i, p in enumerate(self.path) if p.segment != first)


@dataclass(frozen=True)
class MuscleSet:
    """What the per-instant NLP needs of a model: its muscles and the subject's mass.

    Parameters
    ----------
    name : model label.
    muscle_names, muscle_groups : element names and the muscle (part) each belongs to.
    pcsa_m2, f_max_n : PCSA and maximum isometric force of every element.
    crosses_hip : which elements cross the hip (only those act on the leg as a free body).
    body_mass_kg : the subject's mass (body weight scales the NLP).
    extra_coordinates : joint coordinates below the hip whose moment equilibrium is also
        imposed (whole-leg equilibrium), in the order of ``InstantLoads.extra_arms_m`` rows.
    ligaments : hip capsule ligaments (:mod:`hipocp.muscles.ligaments`), or ``None``; their
        attachments at each instant come with the loads.
    """

    name: str
    muscle_names: tuple[str, ...]
    muscle_groups: tuple[str, ...]
    pcsa_m2: np.ndarray
    f_max_n: np.ndarray
    crosses_hip: np.ndarray
    body_mass_kg: float
    extra_coordinates: tuple[str, ...] = ()
    ligaments: LigamentSet | None = None

    def __post_init__(self):
        m = len(self.muscle_names)
        for key in ("muscle_groups", "pcsa_m2", "f_max_n", "crosses_hip"):
            if len(getattr(self, key)) != m:
                raise ValueError(f"muscle set {self.name!r}: {key} must have {m} entries")
        bad = [n for n, a in zip(self.muscle_names, self.pcsa_m2, strict=True) if not a > 0]
        if bad:
            raise ValueError(f"muscle set {self.name!r}: PCSA must be positive for {bad}")
        if not np.any(self.crosses_hip):
            raise ValueError(f"model {self.name!r} has no hip-crossing muscle elements")

    @property
    def muscles(self) -> tuple[str, ...]:
        return self.muscle_names

    @property
    def muscle_set(self) -> MuscleSet:
        return self


@dataclass(frozen=True)
class Segment:
    """Mass properties of a leg segment: mass (kg), centre of mass in its own frame (m) and
    the radii of gyration (m) about axes through the centre of mass parallel to the segment
    frame's X, Y and Z axes (principal axes; zero inertia when omitted)."""

    mass_kg: float
    com_m: tuple[float, float, float]
    gyration_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def inertia_kgm2(self) -> np.ndarray:
        """Inertia tensor about the centre of mass, segment frame (kg m^2)."""
        return self.mass_kg * np.diag(np.asarray(self.gyration_m, dtype=float) ** 2)


@dataclass(frozen=True)
class Model:
    """A right lower-limb model: leg segments, joint centres and hip-crossing muscle elements.

    Parameters
    ----------
    name : label used in results.
    body_mass_kg, height_m : the subject the model describes.
    femur_length_m : hip joint centre to knee joint centre.
    tibia_length_m : knee joint centre to ankle joint centre.
    segments : mass properties of ``femur``, ``tibia`` and ``foot``.
    muscles : the hip-crossing muscle elements.
    leg_muscles : elements that cross the knee or ankle but not the hip (vasti, triceps surae,
        ...); they enter only the moment equilibrium about ``extra_coordinates``.
    extra_coordinates : joint coordinates below the hip whose moment equilibrium is imposed
        (whole-leg equilibrium): any of ``"knee_flexion"`` and ``"ankle_dorsiflexion"``.
    ligaments : hip capsule ligaments between pelvis and femur, or ``None``.
    specific_tension_pa : maximum isometric stress; ``f_max = specific_tension * pcsa``.
    foot_points_m : named points of the foot frame (``heel``, ``toe``, ...), for trials.
    """

    name: str
    body_mass_kg: float
    height_m: float
    femur_length_m: float
    tibia_length_m: float
    segments: dict[str, Segment]
    muscles: tuple[MuscleElement, ...]
    specific_tension_pa: float = 1.0e6
    foot_points_m: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    leg_muscles: tuple[MuscleElement, ...] = ()
    extra_coordinates: tuple[str, ...] = ()
    ligaments: LigamentSet | None = None

    def __post_init__(self):
        names = [m.name for m in self.muscles + self.leg_muscles]
        duplicated = sorted({n for n in names if names.count(n) > 1})
        if duplicated:
            raise ValueError(f"model {self.name!r}: duplicate muscle element names {duplicated}")
        if not self.muscles:
            raise ValueError(f"model {self.name!r} has no hip-crossing muscle elements")
        missing = [s for s in LEG_SEGMENTS if s not in self.segments]
        if missing:
            raise ValueError(f"model {self.name!r}: missing mass properties for {missing}")
        off_hip = [m.name for m in self.muscles if not m.crosses_hip]
        if off_hip:
            raise ValueError(
                f"model {self.name!r}: muscles {off_hip[:3]} do not start on the pelvis; "
                "put elements that do not cross the hip in leg_muscles"
            )
        on_hip = [m.name for m in self.leg_muscles if m.crosses_hip]
        if on_hip:
            raise ValueError(
                f"model {self.name!r}: leg_muscles {on_hip[:3]} start on the pelvis; hip-crossing "
                "elements belong in muscles"
            )
        unknown = [c for c in self.extra_coordinates if c not in LEG_COORDINATES]
        if unknown:
            raise ValueError(
                f"model {self.name!r}: unknown extra coordinates {unknown}; expected any of "
                f"{LEG_COORDINATES}"
            )

    @property
    def all_muscles(self) -> tuple[MuscleElement, ...]:
        """Every element the NLP sees: the hip-crossing ones, then (whole leg only) the others."""
        return self.muscles + (self.leg_muscles if self.extra_coordinates else ())

    @property
    def muscle_names(self) -> list[str]:
        return [m.name for m in self.all_muscles]

    @property
    def muscle_set(self) -> MuscleSet:
        """The model's muscles as the NLP sees them (``crosses_hip`` marks the hip-crossing)."""
        return MuscleSet(
            name=self.name,
            muscle_names=tuple(self.muscle_names),
            muscle_groups=tuple(m.muscle for m in self.all_muscles),
            pcsa_m2=self.pcsa_m2,
            f_max_n=self.f_max_n,
            crosses_hip=np.array([m.crosses_hip for m in self.all_muscles]),
            body_mass_kg=self.body_mass_kg,
            extra_coordinates=self.extra_coordinates,
            ligaments=self.ligaments,
        )

    def hip_only(self) -> Model:
        """The same model with equilibrium of the hip alone (no knee or ankle muscles)."""
        return replace(self, extra_coordinates=())

    def without_ligaments(self) -> Model:
        """The same model without its hip capsule ligaments."""
        return replace(self, ligaments=None)

    def whole_leg(self, coordinates: tuple[str, ...] = LEG_COORDINATES) -> Model:
        """The same model with moment equilibrium about ``coordinates`` too."""
        return replace(self, extra_coordinates=tuple(coordinates))

    @property
    def pcsa_m2(self) -> np.ndarray:
        return np.array([m.pcsa_m2 for m in self.all_muscles])

    @property
    def f_max_n(self) -> np.ndarray:
        return self.specific_tension_pa * self.pcsa_m2

    @property
    def leg_mass_kg(self) -> float:
        return sum(self.segments[s].mass_kg for s in LEG_SEGMENTS)

    def scaled(self, *, height_m: float, body_mass_kg: float) -> Model:
        """Linear scaling to a subject: lengths with height, masses with mass.

        PCSA scales with muscle volume over fibre length, i.e. with ``mass / height``.
        """
        if height_m <= 0 or body_mass_kg <= 0:
            raise ValueError(
                f"scaling needs a positive height and mass, got {height_m} m, {body_mass_kg} kg"
            )
        ls, ms = height_m / self.height_m, body_mass_kg / self.body_mass_kg

        def point(p: PathPoint) -> PathPoint:
            return PathPoint(p.segment, tuple(ls * c for c in p.xyz_m))

        def wrap(w: WrapCylinder | None) -> WrapCylinder | None:
            if w is None:
                return None
            return replace(w, centre_m=tuple(ls * c for c in w.centre_m), radius_m=w.radius_m * ls)

        def muscle(m: MuscleElement) -> MuscleElement:
            return replace(
                m,
                path=tuple(point(p) for p in m.path),
                pcsa_m2=m.pcsa_m2 * ms / ls,
                wrap=wrap(m.wrap),
            )

        muscles = tuple(muscle(m) for m in self.muscles)
        leg_muscles = tuple(muscle(m) for m in self.leg_muscles)
        segments = {
            k: Segment(
                s.mass_kg * ms, tuple(ls * c for c in s.com_m), tuple(ls * c for c in s.gyration_m)
            )
            for k, s in self.segments.items()
        }
        feet = {k: tuple(ls * c for c in v) for k, v in self.foot_points_m.items()}
        return replace(
            self,
            body_mass_kg=body_mass_kg,
            height_m=height_m,
            femur_length_m=self.femur_length_m * ls,
            tibia_length_m=self.tibia_length_m * ls,
            segments=segments,
            muscles=muscles,
            leg_muscles=leg_muscles,
            foot_points_m=feet,
            ligaments=None if self.ligaments is None else self.ligaments.scaled(ls),
        )


@dataclass(frozen=True)
class LegPose:
    """Rotations (segment to pelvis frame) and origins (in the pelvis frame) of the leg segments."""

    rotation: dict[str, np.ndarray]
    origin_m: dict[str, np.ndarray]

    def to_pelvis(self, segment: str, xyz_m) -> np.ndarray:
        """Coordinates of a point of ``segment`` in the pelvis frame."""
        return self.rotation[segment] @ np.asarray(xyz_m, dtype=float) + self.origin_m[segment]


def leg_pose(model: Model, hip_rad, knee_flexion_rad: float, ankle_dorsiflexion_rad: float):
    """Forward kinematics of the leg relative to the pelvis frame.

    Parameters
    ----------
    hip_rad : (flexion, adduction, internal rotation) in radians.
    knee_flexion_rad : knee flexion, positive when flexed.
    ankle_dorsiflexion_rad : ankle dorsiflexion, positive when dorsiflexed.
    """
    r_femur = rot_zxy(*hip_rad)
    r_tibia = r_femur @ rot_z(-knee_flexion_rad)
    r_foot = r_tibia @ rot_z(ankle_dorsiflexion_rad)
    knee = r_femur @ np.array([0.0, -model.femur_length_m, 0.0])
    ankle = knee + r_tibia @ np.array([0.0, -model.tibia_length_m, 0.0])
    return LegPose(
        rotation={"pelvis": np.eye(3), "femur": r_femur, "tibia": r_tibia, "foot": r_foot},
        origin_m={"pelvis": np.zeros(3), "femur": np.zeros(3), "tibia": knee, "foot": ankle},
    )


def crossing_points(model: Model, pose: LegPose) -> tuple[np.ndarray, np.ndarray]:
    """Hip-crossing segment of every muscle element at a pose, in the pelvis frame.

    Returns
    -------
    pelvis_points, leg_points : 3xM arrays; the last path point fixed in the pelvis and the
        first path point fixed in the leg, for each element.
    """
    pelvis, leg = [], []
    for m in model.muscles:
        k = m.crossing_index
        p = pose.to_pelvis(m.path[k - 1].segment, m.path[k - 1].xyz_m)
        s = pose.to_pelvis(m.path[k].segment, m.path[k].xyz_m)
        if m.wrap is not None:
            from hipocp.wrapping import wrap_segment

            w = m.wrap
            r = pose.rotation[w.segment]
            p, s = wrap_segment(
                p,
                s,
                centre=pose.to_pelvis(w.segment, w.centre_m),
                axis=r @ np.asarray(w.axis, dtype=float),
                radius=w.radius_m,
                on_pelvis=w.segment == "pelvis",
                direction=w.direction,
            )
        pelvis.append(p)
        leg.append(s)
    return np.array(pelvis).T, np.array(leg).T


def leg_centre_of_mass(model: Model, pose: LegPose) -> np.ndarray:
    """Centre of mass of femur, shank and foot together, pelvis frame (m)."""
    total = sum(
        model.segments[s].mass_kg * pose.to_pelvis(s, model.segments[s].com_m) for s in LEG_SEGMENTS
    )
    return total / model.leg_mass_kg if model.leg_mass_kg > 0 else np.zeros(3)


def hip_moment_arms(model: Model, pose: LegPose) -> np.ndarray:
    r"""Moment arms (m) of every element about the hip's flexion, adduction and rotation axes.

    The moment of a unit tension about the head centre, :math:`s \times e` with :math:`e` the
    unit vector from the leg point towards the pelvis point, projected on the joint axes: the
    pelvis Z axis (flexion), the intermediate X axis (adduction) and the femur Y axis (internal
    rotation), i.e. the Euler axes of the Z-X-Y sequence. Positive values mean the muscle flexes,
    adducts, rotates internally. Returns a 3xM array.
    """
    p, s = crossing_points(model, pose)
    e = (p - s) / np.linalg.norm(p - s, axis=0)
    moment = np.cross(s, e, axis=0)
    return hip_axes(pose.rotation["femur"]) @ moment


def hip_axes(r_femur: np.ndarray) -> np.ndarray:
    """Rows: the hip's flexion, adduction and internal-rotation axes in the pelvis frame.

    The Euler axes of the Z-X-Y sequence :math:`R = R_z(a) R_x(b) R_y(c)`: the pelvis Z axis,
    the X axis after the first rotation, and the femur's Y axis.
    """
    axes = np.zeros((3, 3))
    axes[0, 2] = 1.0
    axes[1] = _intermediate_x(r_femur)
    axes[2] = r_femur[:, 1]
    return axes


def hip_axes_over(r_femur: np.ndarray) -> np.ndarray:
    """:func:`hip_axes` of a stack of femur rotations (K, 3, 3): (K, 3, 3)."""
    a = np.arctan2(-r_femur[:, 0, 1], r_femur[:, 1, 1])
    axes = np.zeros(r_femur.shape)
    axes[:, 0, 2] = 1.0
    axes[:, 1, 0], axes[:, 1, 1] = np.cos(a), np.sin(a)
    axes[:, 2] = r_femur[:, :, 1]
    return axes


def _intermediate_x(r_zxy: np.ndarray) -> np.ndarray:
    """The X axis after the first (Z) rotation of a Z-X-Y sequence, from the full matrix."""
    # For R = Rz(a) Rx(b) Ry(c): R[0,1] = -sin(a) cos(b), R[1,1] = cos(a) cos(b).
    a = np.arctan2(-r_zxy[0, 1], r_zxy[1, 1])
    return np.array([np.cos(a), np.sin(a), 0.0])
