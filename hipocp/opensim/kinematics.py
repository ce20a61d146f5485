"""OpenSim models (``.osim``) read without the ``opensim`` package, and their kinematics.

:func:`read_osim` parses an OpenSim 4 model (``<JointSet>``, sockets, PhysicalOffsetFrames) or
an OpenSim 3 model (joints nested in bodies) into frozen data: bodies and their mass
properties, joints with their spatial transforms, coordinates, muscles with their path points
and the wrap objects. :func:`body_poses` does the forward kinematics, :func:`muscle_path`,
:func:`path_length` and :func:`moment_arms` the muscle geometry.

Semantics follow OpenSim (and Simbody, which it builds on):

* A joint connects its parent frame ``F`` (a frame fixed in the parent body) to its child frame
  ``M`` (fixed in the child body); the child body's pose is
  ``X_GB = X_GP · X_PF · X_FM(q) · X_BM⁻¹``.
* A PhysicalOffsetFrame's ``orientation`` is a body-fixed X-Y-Z Euler sequence (radians),
  ``R = Rx(a) Ry(b) Rz(c)``; its ``translation`` is expressed in its parent frame.
* A CustomJoint's ``X_FM``: rotation ``R1(f1) R2(f2) R3(f3)`` about the (normalised) axes of
  ``rotation1..3``, each axis taken in the frame left by the rotations before it (body-fixed);
  translation ``f4 a4 + f5 a5 + f6 a6`` along the axes of ``translation1..3`` expressed in ``F``
  (not rotated). ``fi`` is the TransformAxis' function of its coordinate.
* Other joints are the CustomJoints they are equivalent to: PinJoint (rotation about ``F``'s Z),
  SliderJoint (translation along X), WeldJoint (none), UniversalJoint (X then Y),
  GimbalJoint and BallJoint (X, Y, Z body-fixed; Simbody's Euler-angle mode), FreeJoint
  (X, Y, Z body-fixed rotations, then translations in ``F``), PlanarJoint (Z rotation, X and Y
  translations).
* A ConditionalPathPoint is active when its coordinate lies in ``[range0 - 1e-5,
  range1 + 1e-5]``; a MovingPathPoint's location is ``(fx(qx), fy(qy), fz(qz))``.
* Moment arm ``r = -dL/dq`` (analytic, see :mod:`hipocp.opensim.geometry`), OpenSim's sign
  convention.
* A CoordinateCouplerConstraint's dependent coordinate follows its independent one.

Path wrapping (WrapCylinder) and the batched versions of all of this, over many frames at once,
are in :mod:`hipocp.opensim.geometry`; :func:`path_lengths` and :func:`moment_arms` use it,
:func:`muscle_path` and :func:`path_length` give the path points without wrapping.

Not modelled: constraints other than couplers (recorded in :attr:`OsimModel.constraints`; the
coordinates given must already satisfy them, as inverse-kinematics output does), coordinate
clamping, and functions of more than one coordinate.

The ``opensim`` Python package is deliberately not imported: in the same process as CasADi it
breaks CasADi.

This module holds the kinematics and re-exports the rest: the functions of one coordinate from
:mod:`hipocp.opensim.functions`, the model dataclasses and rotations from
:mod:`hipocp.opensim.model` and :func:`read_osim` from :mod:`hipocp.opensim.parse` (which reads
the elements with :mod:`hipocp.opensim.elements`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from hipocp.opensim.elements import PATH_POINT_TYPES, WRAP_TYPES
from hipocp.opensim.functions import (
    FUNCTION_TYPES,
    Constant,
    LinearFunction,
    MultiplierFunction,
    NaturalCubicSpline,
    OsimFunction,
    PiecewiseLinearFunction,
    PolynomialFunction,
    SimmSpline,
)
from hipocp.opensim.model import (
    Body,
    ConditionalPathPoint,
    Coordinate,
    Frame,
    Joint,
    Marker,
    MovingPathPoint,
    Muscle,
    OsimModel,
    PathPoint,
    PathWrap,
    TransformAxis,
    WrapObject,
    body_fixed_xyz,
    rotation_about,
)
from hipocp.opensim.parse import JOINT_TYPES, read_osim

__all__ = [
    # functions of one coordinate (hipocp.opensim.functions)
    "FUNCTION_TYPES",
    "Constant",
    "LinearFunction",
    "MultiplierFunction",
    "NaturalCubicSpline",
    "OsimFunction",
    "PiecewiseLinearFunction",
    "PolynomialFunction",
    "SimmSpline",
    # rotations and model data (hipocp.opensim.model)
    "Body",
    "ConditionalPathPoint",
    "Coordinate",
    "Frame",
    "Joint",
    "Marker",
    "MovingPathPoint",
    "Muscle",
    "OsimModel",
    "PathPoint",
    "PathWrap",
    "TransformAxis",
    "WrapObject",
    "body_fixed_xyz",
    "rotation_about",
    # parsing (hipocp.opensim.parse, hipocp.opensim.elements)
    "JOINT_TYPES",
    "PATH_POINT_TYPES",
    "WRAP_TYPES",
    "read_osim",
    # kinematics (here)
    "Pose",
    "body_poses",
    "check_coordinates",
    "coordinate_values",
    "coordinates_from_storage",
    "model_com",
    "moment_arms",
    "muscle_path",
    "path_length",
    "path_lengths",
    "point_in_ground",
    "required_coordinates",
    "segment_com",
]

# ---------------------------------------------------------------------------------------------
# Kinematics
# ---------------------------------------------------------------------------------------------

Pose = tuple[np.ndarray, np.ndarray]


def required_coordinates(model: OsimModel) -> tuple[str, ...]:
    """The coordinates a pose must give: all except the locked ones (those keep the default)."""
    return tuple(c.name for c in model.coordinates.values() if not c.locked)


def check_coordinates(model: OsimModel, coords: Mapping[str, float]) -> None:
    """Raise a ValueError listing required coordinates missing from ``coords`` and unknown ones."""
    missing = [c for c in required_coordinates(model) if c not in coords]
    unknown = [c for c in coords if c not in model.coordinates]
    problems = []
    if missing:
        problems.append(f"missing values for coordinates {missing}")
    if unknown:
        problems.append(f"unknown coordinates {unknown}")
    if problems:
        raise ValueError(f"{model.path}: {'; '.join(problems)}")


def coordinate_values(model: OsimModel, coords: Mapping[str, float] | None) -> dict[str, float]:
    """Every coordinate's value: from ``coords`` (SI) where given, else the model's default;
    a CoordinateCouplerConstraint's dependent coordinate follows its independent one."""
    q = {c.name: c.default_value for c in model.coordinates.values()}
    if coords:
        for k, v in coords.items():
            if k in q:
                q[k] = float(v)
    for c in model.couplers:
        q[c.dependent] = c.scale * c.function(q[c.independent])
    return q


def coordinates_from_storage(model: OsimModel, storage) -> dict[str, np.ndarray]:
    """The model's coordinates found in a table (e.g. IK output), in SI units.

    Columns are matched by coordinate name or by OpenSim 4 state path
    (``/jointset/<joint>/<coordinate>/value``). Rotational coordinates are converted from
    degrees when the table says ``inDegrees=yes``; a table without ``inDegrees`` is refused.
    """
    if storage.in_degrees is None:
        raise ValueError(
            f"{storage.path}: header has no inDegrees=yes|no line; cannot tell whether angles "
            "are in degrees"
        )
    out: dict[str, np.ndarray] = {}
    for label in storage.columns:
        name = label
        if label.startswith("/") and label.endswith("/value"):
            name = label.split("/")[-2]
        coord = model.coordinates.get(name)
        if coord is None:
            continue
        values = storage.column(label).copy()
        if storage.in_degrees and coord.motion_type == "rotational":
            values = np.deg2rad(values)
        out[name] = values
    return out


def body_poses(model: OsimModel, coords: Mapping[str, float] | None = None) -> dict[str, Pose]:
    """Each body's ``(R, p)``: rotation body-to-ground (3x3) and origin in ground (3,), m.

    ``coords`` are coordinate values in SI units (rad, m); coordinates not given take their
    default value and names that are not coordinates are ignored (see
    :func:`check_coordinates` for a strict check). The ground is included (identity).
    """
    q = coordinate_values(model, coords)
    poses: dict[str, Pose] = {model.ground: (np.eye(3), np.zeros(3))}
    for j in model.joints:
        rp, pp = poses[j.parent.body]
        r_f = rp @ j.parent.rotation
        p_f = rp @ j.parent.translation + pp
        r_fm, p_fm = j.transform(q)
        r_m = r_f @ r_fm
        p_m = r_f @ p_fm + p_f
        r_b = r_m @ j.child.rotation.T
        poses[j.child.body] = (r_b, p_m - r_b @ j.child.translation)
    return poses


def point_in_ground(poses: Mapping[str, Pose], body: str, location) -> np.ndarray:
    """A point given in ``body``'s frame, in ground (m)."""
    r, p = poses[body]
    return r @ np.asarray(location, dtype=float) + p


def segment_com(model: OsimModel, body: str, poses: Mapping[str, Pose]) -> np.ndarray:
    """Centre of mass of ``body`` in ground (m)."""
    if body not in model.bodies:
        raise ValueError(f"{model.path}: no body {body!r}; bodies are {model.body_names}")
    return point_in_ground(poses, body, model.bodies[body].mass_center)


def model_com(model: OsimModel, poses: Mapping[str, Pose]) -> np.ndarray:
    """Whole-model centre of mass in ground (m)."""
    total = sum(b.mass * segment_com(model, b.name, poses) for b in model.bodies.values())
    return total / model.mass


def muscle_path(
    model: OsimModel,
    muscle_name: str,
    poses: Mapping[str, Pose],
    coords: Mapping[str, float] | None = None,
) -> list[tuple[str, np.ndarray]]:
    """The active path points of a muscle as ``(body, location in ground)``, origin first.

    Conditional points outside their range are left out; moving points are evaluated at the
    coordinate values ``coords`` (SI, defaults where missing), which must be those of ``poses``.
    Wrapping is not applied here (see :mod:`hipocp.opensim.geometry`).
    """
    m = model.muscle(muscle_name)
    q = coordinate_values(model, coords)
    return _active_points(m, poses, q)


def _active_points(m: Muscle, poses, q) -> list[tuple[str, np.ndarray]]:
    out = []
    for pt in m.path:
        if isinstance(pt, ConditionalPathPoint) and not pt.is_active(q):
            continue
        r, p = poses[pt.body]
        out.append((pt.body, r @ pt.local(q) + p))
    return out


def _length(points) -> float:
    return float(sum(np.linalg.norm(b[1] - a[1]) for a, b in zip(points, points[1:], strict=False)))


def path_length(
    model: OsimModel,
    muscle_name: str,
    poses: Mapping[str, Pose],
    coords: Mapping[str, float] | None = None,
) -> float:
    """Length (m) of the polyline through the muscle's active path points (no wrapping; see
    :func:`path_lengths` for the wrapped length)."""
    return _length(muscle_path(model, muscle_name, poses, coords))


def path_lengths(
    model: OsimModel, muscle_names: Iterable[str], coords: Mapping[str, float] | None = None
) -> np.ndarray:
    """Lengths (m) of several muscles at one set of coordinate values, wrapping included
    (:func:`hipocp.opensim.geometry.path_geometry`)."""
    from hipocp.opensim.geometry import path_geometry

    q = {k: np.array([v]) for k, v in coordinate_values(model, coords).items()}
    return path_geometry(model, q, list(muscle_names)).lengths_m[0]


def moment_arms(
    model: OsimModel,
    muscle_names: Iterable[str],
    coords: Mapping[str, float] | None,
    coordinate_names: Iterable[str],
) -> np.ndarray:
    """Moment arms ``-dL/dq`` (m for rotational coordinates), wrapping included, analytic
    (:func:`hipocp.opensim.geometry.path_geometry`).

    Returns
    -------
    (M, K) array: muscle ``i``'s moment arm about coordinate ``k``. Positive means tension
    drives the coordinate positive (OpenSim's convention: e.g. a hip flexor has a positive
    moment arm about ``hip_flexion_r``).
    """
    muscle_names = list(muscle_names)
    coordinate_names = list(coordinate_names)
    unknown = [c for c in coordinate_names if c not in model.coordinates]
    if unknown:
        raise ValueError(f"{model.path}: unknown coordinates {unknown}")
    for n in muscle_names:
        model.muscle(n)
    from hipocp.opensim.geometry import path_geometry

    q = {k: np.array([v]) for k, v in coordinate_values(model, coords).items()}
    return path_geometry(model, q, muscle_names, coordinate_names).moment_arms_m[0]
