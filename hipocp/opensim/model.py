"""An OpenSim model as frozen data: bodies, frames, joints, coordinates, muscles, markers.

Also the rotations OpenSim's frames and joints are built from.
:func:`hipocp.opensim.parse.read_osim` fills these dataclasses; the kinematics in
:mod:`hipocp.opensim.kinematics` evaluate them. Re-exported by :mod:`hipocp.opensim.kinematics`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hipocp.opensim.functions import OsimFunction

# ---------------------------------------------------------------------------------------------
# Rotations
# ---------------------------------------------------------------------------------------------


def rotation_about(axis, angle: float) -> np.ndarray:
    """Rotation matrix by ``angle`` (radians, right-handed) about the unit vector ``axis``."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    v = 1.0 - c
    return np.array(
        [
            [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
            [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
            [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
        ]
    )


def body_fixed_xyz(angles) -> np.ndarray:
    """``Rx(a) Ry(b) Rz(c)``: OpenSim's ``orientation`` of frames (body-fixed X-Y-Z)."""
    a, b, c = angles
    return (
        rotation_about((1.0, 0.0, 0.0), a)
        @ rotation_about((0.0, 1.0, 0.0), b)
        @ rotation_about((0.0, 0.0, 1.0), c)
    )


# ---------------------------------------------------------------------------------------------
# Model data
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Body:
    """A rigid body: mass (kg), centre of mass in the body frame (m), inertia about the centre
    of mass in the body axes ``(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)`` (kg m^2)."""

    name: str
    mass: float
    mass_center: tuple[float, float, float]
    inertia: tuple[float, float, float, float, float, float]


@dataclass(frozen=True, eq=False)
class Frame:
    """A frame fixed in ``body``: ``rotation`` (frame to body) and origin ``translation`` (m)."""

    name: str
    body: str
    translation: np.ndarray
    rotation: np.ndarray

    def to_body(self, location) -> np.ndarray:
        """A point given in this frame, in its body's frame."""
        return self.rotation @ np.asarray(location, dtype=float) + self.translation

    @property
    def is_body_frame(self) -> bool:
        return bool(np.all(self.translation == 0.0) and np.all(self.rotation == np.eye(3)))


@dataclass(frozen=True)
class Coordinate:
    """A generalized coordinate. ``default_value`` and ``range`` in SI units (rad or m).

    ``motion_type`` is ``"rotational"``, ``"translational"`` or ``"coupled"`` (OpenSim 4 infers
    it from the transform axes: a LinearFunction of slope ±1 on a rotation axis makes it
    rotational, on a translation axis translational, anything else coupled). Only rotational
    coordinates are converted when a table is in degrees.
    """

    name: str
    joint: str
    default_value: float
    range: tuple[float, float]
    motion_type: str
    locked: bool = False
    clamped: bool = False


@dataclass(frozen=True)
class TransformAxis:
    """One of a joint's six spatial-transform axes: ``function`` of ``coordinates`` (0 or 1)."""

    name: str
    coordinates: tuple[str, ...]
    axis: tuple[float, float, float]
    function: OsimFunction

    def value(self, q: Mapping[str, float]) -> float:
        return self.function(q[self.coordinates[0]] if self.coordinates else 0.0)


@dataclass(frozen=True)
class Joint:
    """A joint from ``parent`` (frame in the parent body) to ``child`` (frame in the child body).

    ``kind`` is the OpenSim class (``CustomJoint``, ``PinJoint``, ...); ``axes`` the six
    equivalent transform axes (``rotation1..3``, ``translation1..3``).
    """

    name: str
    kind: str
    parent: Frame
    child: Frame
    coordinates: tuple[str, ...]
    axes: tuple[TransformAxis, ...]

    def transform(self, q: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """``(R_FM, p_FM)``: the child frame in the parent frame for coordinate values ``q``."""
        r = np.eye(3)
        for ax in self.axes[:3]:
            angle = ax.value(q)
            if angle != 0.0:
                r = r @ rotation_about(ax.axis, angle)
        p = np.zeros(3)
        for ax in self.axes[3:]:
            d = ax.value(q)
            if d != 0.0:
                p = p + d * np.asarray(ax.axis)
        return r, p


@dataclass(frozen=True)
class PathPoint:
    """A path point fixed at ``location`` (m) in ``frame``; ``body`` is the frame's body."""

    name: str
    frame: Frame
    location: tuple[float, float, float]

    @property
    def body(self) -> str:
        return self.frame.body

    def local(self, q: Mapping[str, float]) -> np.ndarray:
        """Location in the body frame."""
        return self.frame.to_body(self.location)


@dataclass(frozen=True)
class ConditionalPathPoint(PathPoint):
    """A path point active only while ``coordinate`` is within ``range`` (±1e-5)."""

    coordinate: str = ""
    range: tuple[float, float] = (0.0, 0.0)

    def is_active(self, q: Mapping[str, float]) -> bool:
        v = q[self.coordinate]
        return self.range[0] - 1e-5 <= v <= self.range[1] + 1e-5


@dataclass(frozen=True)
class MovingPathPoint(PathPoint):
    """A path point whose location components are functions of coordinates.

    Component ``i`` is ``functions[i](q[coordinates[i]])``, or ``location[i]`` where no
    function is given.
    """

    functions: tuple[OsimFunction | None, OsimFunction | None, OsimFunction | None] = (
        None,
        None,
        None,
    )
    coordinates: tuple[str, str, str] = ("", "", "")

    def local(self, q: Mapping[str, float]) -> np.ndarray:
        xyz = [
            f(q[c]) if f is not None else loc
            for f, c, loc in zip(self.functions, self.coordinates, self.location, strict=True)
        ]
        return self.frame.to_body(xyz)


@dataclass(frozen=True)
class WrapObject:
    """A wrap object fixed in ``body``; :mod:`hipocp.opensim.wraps` computes the wrapping.

    ``dimensions``: ``radius``/``length`` (WrapCylinder), ``radius`` (WrapSphere),
    ``dimensions`` (WrapEllipsoid), ``inner_radius``/``outer_radius`` (WrapTorus), metres.
    ``translation`` and ``xyz_body_rotation`` (body-fixed X-Y-Z, rad) place the wrap object's
    frame in its body. ``quadrant`` is normalised to ``"all"`` or a signed axis (``"+x"``,
    ``"-y"``, ...).
    """

    name: str
    kind: str
    body: str
    translation: tuple[float, float, float]
    xyz_body_rotation: tuple[float, float, float]
    quadrant: str
    active: bool
    dimensions: dict[str, tuple[float, ...]]


@dataclass(frozen=True)
class PathWrap:
    """A muscle's use of a wrap object (``method``: hybrid, midpoint, axial).

    ``range``: first and last path point (1-based, of all path points, active or not) whose
    segments may wrap; a value below 1 means the first (or last) point.
    """

    wrap_object: str
    method: str
    range: tuple[int, int]


@dataclass(frozen=True)
class Muscle:
    """A muscle (any OpenSim ``*Muscle`` class): parameters in SI units and its path.

    Parameters
    ----------
    kind : OpenSim class, e.g. ``"Thelen2003Muscle"``.
    max_isometric_force : N.
    optimal_fiber_length, tendon_slack_length : m.
    pennation_angle_at_optimal : rad.
    path : path points from origin to insertion, conditional and moving points included.
    wraps : the PathWrap entries, in PathWrapSet order.
    applies_force : OpenSim's ``appliesForce`` (``not isDisabled`` in OpenSim 3).
    """

    name: str
    kind: str
    max_isometric_force: float
    optimal_fiber_length: float
    tendon_slack_length: float
    pennation_angle_at_optimal: float
    path: tuple[PathPoint, ...]
    wraps: tuple[PathWrap, ...] = ()
    applies_force: bool = True

    @property
    def bodies(self) -> tuple[str, ...]:
        """Bodies of the path points, in path order, without repeats."""
        return tuple(dict.fromkeys(p.body for p in self.path))


@dataclass(frozen=True)
class CoordinateCoupler:
    """A CoordinateCouplerConstraint: ``dependent = scale * function(independent)``."""

    name: str
    dependent: str
    independent: str
    function: OsimFunction
    scale: float = 1.0


@dataclass(frozen=True)
class Marker:
    """A model marker at ``location`` (m) in ``body``'s frame."""

    name: str
    body: str
    location: tuple[float, float, float]


@dataclass(frozen=True)
class OsimModel:
    """An OpenSim model as data. Bodies, joints (parents before children), coordinates, muscles.

    ``other_forces`` and ``constraints`` list ``(class, name)`` of the ForceSet and
    ConstraintSet entries; ``couplers`` are the enforced CoordinateCouplerConstraints, which
    the geometry resolves (the other constraints are only recorded).
    """

    path: Path
    name: str
    version: int
    gravity: tuple[float, float, float]
    ground: str
    bodies: dict[str, Body]
    joints: tuple[Joint, ...]
    coordinates: dict[str, Coordinate]
    muscles: dict[str, Muscle]
    wrap_objects: dict[str, WrapObject] = field(default_factory=dict)
    markers: dict[str, Marker] = field(default_factory=dict)
    other_forces: tuple[tuple[str, str], ...] = ()
    constraints: tuple[tuple[str, str], ...] = ()
    couplers: tuple[CoordinateCoupler, ...] = ()

    @property
    def body_names(self) -> list[str]:
        return list(self.bodies)

    @property
    def coordinate_names(self) -> list[str]:
        return list(self.coordinates)

    @property
    def muscle_names(self) -> list[str]:
        return list(self.muscles)

    @property
    def mass(self) -> float:
        return sum(b.mass for b in self.bodies.values())

    def joint(self, name: str) -> Joint:
        for j in self.joints:
            if j.name == name:
                return j
        raise ValueError(
            f"{self.path}: no joint {name!r}; joints are {[j.name for j in self.joints]}"
        )

    def muscle(self, name: str) -> Muscle:
        try:
            return self.muscles[name]
        except KeyError:
            import difflib

            near = difflib.get_close_matches(name, list(self.muscles), n=3)
            raise ValueError(f"{self.path}: no muscle {name!r} (close: {near})") from None

    def descendants(self, body: str) -> set[str]:
        """``body`` and every body distal to it in the tree."""
        out = {body}
        for j in self.joints:  # parents come first
            if j.parent.body in out:
                out.add(j.child.body)
        return out

    def muscles_crossing(self, joint_name: str) -> list[str]:
        """Muscles with path points both distal and proximal to the joint (any point kind)."""
        distal = self.descendants(self.joint(joint_name).child.body)
        return [
            m.name
            for m in self.muscles.values()
            if any(b in distal for b in m.bodies) and any(b not in distal for b in m.bodies)
        ]

    @property
    def dependent_coordinates(self) -> dict[str, CoordinateCoupler]:
        """Dependent coordinate name -> the coupler that sets it."""
        return {c.dependent: c for c in self.couplers}
