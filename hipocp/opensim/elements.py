"""Reading the elements of an ``.osim`` file, one at a time (used by :mod:`hipocp.opensim.parse`).

:class:`_Reader` holds the parsing state (the file, for messages, and the bodies, frames and
coordinates seen so far) and reads numbers, functions, frames, bodies' mass properties, wrap
objects, coordinates, CustomJoint spatial transforms, path points and muscles, raising
ValueErrors that name the file and the element.
"""

from __future__ import annotations

import functools
import math
import posixpath
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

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
    CoordinateCoupler,
    Frame,
    MovingPathPoint,
    Muscle,
    PathPoint,
    PathWrap,
    TransformAxis,
    WrapObject,
    body_fixed_xyz,
)

PATH_POINT_TYPES = ("PathPoint", "ConditionalPathPoint", "MovingPathPoint")
WRAP_TYPES = ("WrapCylinder", "WrapEllipsoid", "WrapSphere", "WrapTorus")
# the quadrant spellings OpenSim's WrapObject accepts, normalised
QUADRANTS = {"all": "all", "ALL": "all", "All": "all", "Unassigned": "all"} | {
    spelling: f"{sign}{axis}"
    for axis in "xyz"
    for sign in "+-"
    for spelling in (
        [f"{sign}{axis}", f"{sign}{axis.upper()}"] + ([axis, axis.upper()] if sign == "+" else [])
    )
}
WRAP_DIMENSIONS = {
    "WrapCylinder": {"radius": 1, "length": 1},
    "WrapSphere": {"radius": 1},
    "WrapEllipsoid": {"dimensions": 3},
}
_EX, _EY, _EZ = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


@functools.lru_cache(maxsize=256)
def _body_frame(body: str) -> Frame:
    """A body's own frame (one object per name, its arrays read-only: frames are shared)."""
    translation, rotation = np.zeros(3), np.eye(3)
    translation.flags.writeable = rotation.flags.writeable = False
    return Frame(body, body, translation, rotation)


# geometric quantities that must be finite (a NaN is refused wherever it appears)
_FINITE_TAGS = {
    "location", "orientation", "translation", "location_in_parent", "orientation_in_parent",
    "mass", "mass_center", "inertia", "max_isometric_force", "optimal_fiber_length",
    "tendon_slack_length", "pennation_angle_at_optimal",
}  # fmt: skip


class _Reader:
    """Parsing state: the file (for messages) and the frames and coordinates seen so far."""

    def __init__(self, path: Path):
        self.path = path
        self.frames: dict[str, tuple[str, np.ndarray, np.ndarray]] = {}  # path -> parent, t, o
        self.bodies: dict[str, Body] = {}
        self.ground = "ground"
        self.coordinate_names: set[str] = set()

    # ---- text helpers
    def fail(self, message: str) -> ValueError:
        return ValueError(f"{self.path}: {message}")

    def text(self, el: ET.Element, tag: str, default: str | None = None, *, what: str) -> str:
        child = el.find(tag)
        if child is None or child.text is None or not child.text.strip():
            if default is not None:
                return default
            raise self.fail(f"{what}: missing <{tag}>")
        return child.text.strip()

    def numbers(
        self, el: ET.Element, tag: str, n: int | None, *, what: str, default=None
    ) -> tuple[float, ...]:
        child = el.find(tag)
        if child is None or child.text is None or not child.text.strip():
            if default is not None:
                return tuple(default)
            raise self.fail(f"{what}: missing <{tag}>")
        try:
            values = tuple(map(float, child.text.split()))
        except ValueError:
            raise self.fail(f"{what}: <{tag}> {child.text.strip()!r} is not numbers") from None
        if n is not None and len(values) != n:
            raise self.fail(f"{what}: <{tag}> has {len(values)} numbers, expected {n}")
        if not all(map(math.isfinite, values)) and (
            any(map(math.isnan, values)) or tag in _FINITE_TAGS
        ):  # a NaN anywhere, an infinity where the quantity must be finite
            raise self.fail(f"{what}: <{tag}> {child.text.strip()!r} is not finite")
        return values

    def number(self, el: ET.Element, tag: str, *, what: str, default: float | None = None):
        d = None if default is None else (default,)
        return self.numbers(el, tag, 1, what=what, default=d)[0]

    def flag(self, el: ET.Element, tag: str, default: bool, *, what: str) -> bool:
        value = self.text(el, tag, "true" if default else "false", what=what).lower()
        if value not in ("true", "false"):
            raise self.fail(f"{what}: <{tag}> is {value!r}, expected true or false")
        return value == "true"

    # ---- functions
    def function(self, el: ET.Element, *, what: str) -> OsimFunction:
        kind, label = el.tag, f"{what}: {el.tag}"
        if kind == "Constant":
            return Constant(self.number(el, "value", what=label))
        if kind == "LinearFunction":
            slope, intercept = self.numbers(el, "coefficients", 2, what=label)
            return LinearFunction(slope, intercept)
        if kind == "PolynomialFunction":
            return PolynomialFunction(self.numbers(el, "coefficients", None, what=label))
        if kind in ("SimmSpline", "NaturalCubicSpline", "PiecewiseLinearFunction"):
            x = self.numbers(el, "x", None, what=label)
            y = self.numbers(el, "y", None, what=label)
            cls = {
                "SimmSpline": SimmSpline,
                "NaturalCubicSpline": NaturalCubicSpline,
                "PiecewiseLinearFunction": PiecewiseLinearFunction,
            }[kind]
            try:
                return cls(x, y)
            except ValueError as err:
                raise self.fail(f"{what}: {err}") from None
        if kind == "MultiplierFunction":
            inner = self.function_in(el, "function", what=f"{what}: MultiplierFunction")
            return MultiplierFunction(inner, self.number(el, "scale", what=label, default=1.0))
        raise self.fail(
            f"function type {kind} ({what}) is not supported; "
            f"supported: {', '.join(FUNCTION_TYPES)}"
        )

    def function_in(self, el: ET.Element, tag: str, *, what: str) -> OsimFunction:
        """The function held in child ``tag`` (``<tag><Type>..</Type></tag>``)."""
        holder = el.find(tag)
        inner = list(holder) if holder is not None else []
        if len(inner) != 1:
            raise self.fail(f"{what}: <{tag}> must hold exactly one function")
        return self.function(inner[0], what=what)

    # ---- frames
    def add_frame(self, component_path: str, el: ET.Element, *, what: str) -> None:
        parent = self.text(el, "socket_parent", what=what)
        t = np.array(self.numbers(el, "translation", 3, what=what, default=(0, 0, 0)))
        o = self.numbers(el, "orientation", 3, what=what, default=(0, 0, 0))
        self.frames[component_path] = (_resolve(component_path, parent), t, body_fixed_xyz(o))

    def frame(self, owner: str, ref: str, *, what: str, _seen=()) -> Frame:
        """The frame ``ref`` (a socket path relative to component ``owner``) as body + offset."""
        target = _resolve(owner, ref)
        name = posixpath.basename(target)
        if target in (f"/{self.ground}", "/ground") or (ref == self.ground):
            return _body_frame(self.ground)
        if target == f"/bodyset/{name}" and name in self.bodies:
            return _body_frame(name)
        if target in self.frames:
            if target in _seen:
                raise self.fail(f"{what}: frames {list(_seen)} form a loop")
            parent_path, t, r = self.frames[target]
            base = self.frame("/", parent_path, what=what, _seen=(*_seen, target))
            return Frame(name, base.body, base.rotation @ t + base.translation, base.rotation @ r)
        if "/" not in ref and ref in self.bodies:  # a plain body name
            return _body_frame(ref)
        raise self.fail(f"{what}: frame {ref!r} (resolved to {target!r}) is not a body or frame")

    # ---- pieces shared by both layouts
    def body_mass(self, el: ET.Element, name: str) -> Body:
        what = f"Body {name!r}"
        mass = self.number(el, "mass", what=what, default=0.0)
        com = self.numbers(el, "mass_center", 3, what=what, default=(0, 0, 0))
        if el.find("inertia") is not None:
            inertia = self.numbers(el, "inertia", 6, what=what)
        else:
            inertia = tuple(
                self.number(el, f"inertia_{k}", what=what, default=0.0)
                for k in ("xx", "yy", "zz", "xy", "xz", "yz")
            )
        return Body(name, mass, com, inertia)

    def wrap_objects(self, el: ET.Element, body: str) -> list[WrapObject]:
        objects = el.find("WrapObjectSet/objects")
        out = []
        for w in objects if objects is not None else ():
            name = w.get("name", "")
            what = f"{w.tag} {name!r} on {body!r}"
            if w.tag not in WRAP_TYPES:
                raise self.fail(
                    f"wrap object type {w.tag} ({name!r}) is not supported; supported: "
                    f"{', '.join(WRAP_TYPES)}"
                )
            dims = {
                key: self.numbers(w, key, None, what=what)
                for key in ("radius", "length", "dimensions", "inner_radius", "outer_radius")
                if w.find(key) is not None
            }
            quadrant = self.text(w, "quadrant", "all", what=what)
            if quadrant not in QUADRANTS:
                raise self.fail(
                    f"{what}: unknown quadrant {quadrant!r}; expected one of "
                    f"{', '.join(sorted(set(QUADRANTS) - {'Unassigned'}))}"
                )
            for key, need in WRAP_DIMENSIONS.get(w.tag, {}).items():
                values = dims.get(key)
                if values is None or len(values) != need or min(values) < 0:
                    raise self.fail(
                        f"{what}: <{key}> must hold {need} non-negative number(s), got "
                        f"{values if values is not None else 'nothing'}"
                    )
            out.append(
                WrapObject(
                    name=name,
                    kind=w.tag,
                    body=body,
                    translation=self.numbers(w, "translation", 3, what=what, default=(0, 0, 0)),
                    xyz_body_rotation=self.numbers(
                        w, "xyz_body_rotation", 3, what=what, default=(0, 0, 0)
                    ),
                    quadrant=QUADRANTS[quadrant],
                    active=self.flag(w, "active", True, what=what),
                    dimensions=dims,
                )
            )
        return out

    def coupler(self, el: ET.Element, v4: bool) -> CoordinateCoupler | None:
        """A CoordinateCouplerConstraint, or None when it is not enforced."""
        name = el.get("name", "")
        what = f"CoordinateCouplerConstraint {name!r}"
        if v4 or el.find("isEnforced") is not None:
            enforced = self.flag(el, "isEnforced", True, what=what)
        else:
            enforced = not self.flag(el, "isDisabled", False, what=what)
        if not enforced:
            return None
        if el.find("coupled_coordinates_function") is None:
            raise self.fail(f"{what}: missing <coupled_coordinates_function>")
        function = self.function_in(el, "coupled_coordinates_function", what=what)
        independent = self.text(el, "independent_coordinate_names", what=what).split()
        dependent = self.text(el, "dependent_coordinate_name", what=what)
        if len(independent) != 1:
            raise self.fail(
                f"{what}: {len(independent)} independent coordinates {independent}; only a "
                "function of one coordinate is supported"
            )
        for c in (*independent, dependent):
            self.coordinate_ref(c, what=what)
        scale = self.number(el, "scale_factor", what=what, default=1.0)
        return CoordinateCoupler(name, dependent, independent[0], function, scale)

    def coordinate(self, el: ET.Element, joint: str, motion_type: str) -> Coordinate:
        name = el.get("name", "")
        what = f"Coordinate {name!r} of joint {joint!r}"
        lo, hi = self.numbers(el, "range", 2, what=what, default=(-math.inf, math.inf))
        return Coordinate(
            name=name,
            joint=joint,
            default_value=self.number(el, "default_value", what=what, default=0.0),
            range=(lo, hi),
            motion_type=motion_type,
            locked=self.flag(el, "locked", False, what=what),
            clamped=self.flag(el, "clamped", False, what=what),
        )

    def spatial_transform(self, el: ET.Element, joint: str) -> tuple[TransformAxis, ...]:
        st = el.find("SpatialTransform")
        if st is None:
            raise self.fail(f"CustomJoint {joint!r}: missing <SpatialTransform>")
        by_name = {ax.get("name"): ax for ax in st.findall("TransformAxis")}
        axes = []
        for axis_name in ("rotation1", "rotation2", "rotation3") + tuple(
            f"translation{i}" for i in (1, 2, 3)
        ):
            what = f"CustomJoint {joint!r} TransformAxis {axis_name!r}"
            ax = by_name.get(axis_name)
            if ax is None:
                raise self.fail(f"{what}: missing")
            coords = tuple(self.text(ax, "coordinates", "", what=what).split())
            vec = np.array(self.numbers(ax, "axis", 3, what=what))
            norm = float(np.linalg.norm(vec))
            if ax.find("function") is not None:
                func = self.function_in(ax, "function", what=what)
            else:
                funcs = [c for c in ax if c.tag not in ("coordinates", "axis")]
                if not funcs:
                    func = Constant(0.0)
                elif len(funcs) > 1:
                    raise self.fail(f"{what}: more than one function")
                else:
                    func = self.function(funcs[0], what=what)
            if len(coords) > 1:
                raise self.fail(
                    f"{what}: functions of {len(coords)} coordinates {list(coords)} are not "
                    "supported (one coordinate or none)"
                )
            if not coords and not func.is_constant:
                raise self.fail(f"{what}: a non-constant {type(func).__name__} of no coordinate")
            if norm == 0.0:
                if func.is_constant and func(0.0) == 0.0:
                    vec, norm = np.array(_EX), 1.0
                else:
                    raise self.fail(f"{what}: zero axis")
            axes.append(TransformAxis(axis_name, coords, tuple((vec / norm).tolist()), func))
        return tuple(axes)

    def path_point(self, el: ET.Element, owner: str, muscle: str, v4: bool) -> PathPoint:
        name = el.get("name", "")
        what = f"muscle {muscle!r} {el.tag} {name!r}"
        if el.tag not in PATH_POINT_TYPES:
            raise self.fail(
                f"path point type {el.tag} ({name!r}, muscle {muscle!r}) is not supported; "
                f"supported: {', '.join(PATH_POINT_TYPES)}"
            )
        point_path = f"{owner}/{name}"
        if v4:
            frame = self.frame(
                point_path, self.text(el, "socket_parent_frame", what=what), what=what
            )
        else:
            frame = self.frame("/", self.text(el, "body", what=what), what=what)
        if el.tag == "MovingPathPoint":
            location = self.numbers(el, "location", 3, what=what, default=(0, 0, 0))
            functions, coords = [], []
            for axis in "xyz":
                if el.find(f"{axis}_location") is None:
                    functions.append(None)
                    coords.append("")
                    continue
                functions.append(self.function_in(el, f"{axis}_location", what=what))
                tag = f"socket_{axis}_coordinate" if v4 else f"{axis}_coordinate"
                coords.append(self.coordinate_ref(self.text(el, tag, what=what), what=what))
            return MovingPathPoint(name, frame, location, tuple(functions), tuple(coords))
        location = self.numbers(el, "location", 3, what=what)
        if el.tag == "ConditionalPathPoint":
            tag = "socket_coordinate" if v4 else "coordinate"
            coord = self.coordinate_ref(self.text(el, tag, what=what), what=what)
            lo, hi = self.numbers(el, "range", 2, what=what)
            return ConditionalPathPoint(name, frame, location, coord, (lo, hi))
        return PathPoint(name, frame, location)

    def coordinate_ref(self, ref: str, *, what: str) -> str:
        name = posixpath.basename(ref.rstrip("/"))
        if name not in self.coordinate_names:
            raise self.fail(f"{what}: coordinate {ref!r} is not a coordinate of the model")
        return name

    def muscle(self, el: ET.Element, v4: bool) -> Muscle:
        name = el.get("name", "")
        what = f"{el.tag} {name!r}"
        gp = el.find("GeometryPath")
        if gp is None:
            raise self.fail(f"{what}: missing <GeometryPath>")
        owner = f"/forceset/{name}/{gp.get('name', 'geometrypath')}"
        points_el = gp.find("PathPointSet/objects")
        points = tuple(
            self.path_point(p, owner, name, v4)
            for p in (points_el if points_el is not None else ())
        )
        if len(points) < 2:
            raise self.fail(f"{what}: a path needs at least two points, got {len(points)}")
        wraps_el = gp.find("PathWrapSet/objects")
        wraps = []
        for w in wraps_el if wraps_el is not None else ():
            wwhat = f"{what} PathWrap {w.get('name', '')!r}"
            if w.tag != "PathWrap":
                raise self.fail(f"{wwhat}: element type {w.tag} is not supported")
            obj = self.text(w, "wrap_object", what=wwhat)
            rng = self.numbers(w, "range", 2, what=wwhat, default=(-1, -1))
            first = 1 if rng[0] < 1 else int(rng[0])
            last = len(points) if rng[1] < 1 else int(rng[1])
            if rng[0] > len(points) or rng[1] > len(points) or first >= last:
                raise self.fail(
                    f"{wwhat} (wrap object {obj!r}): range {int(rng[0])} {int(rng[1])} is "
                    f"outside the path of {len(points)} points (1-based point numbers, -1 for "
                    "the first or last point, first before last)"
                )
            wraps.append(
                PathWrap(
                    obj, self.text(w, "method", "hybrid", what=wwhat), (int(rng[0]), int(rng[1]))
                )
            )
        if v4 or el.find("appliesForce") is not None:
            applies = self.flag(el, "appliesForce", True, what=what)
        else:
            applies = not self.flag(el, "isDisabled", False, what=what)
        return Muscle(
            name=name,
            kind=el.tag,
            max_isometric_force=self.number(el, "max_isometric_force", what=what),
            optimal_fiber_length=self.number(el, "optimal_fiber_length", what=what),
            tendon_slack_length=self.number(el, "tendon_slack_length", what=what),
            pennation_angle_at_optimal=self.number(
                el, "pennation_angle_at_optimal", what=what, default=0.0
            ),
            path=points,
            wraps=tuple(wraps),
            applies_force=applies,
        )


def _resolve(owner: str, ref: str) -> str:
    """Absolute component path of socket ``ref`` given relative to component ``owner``."""
    ref = ref.strip()
    joined = ref if ref.startswith("/") else posixpath.join(owner, ref)
    out = posixpath.normpath(joined)
    return "/" + out.lstrip("/")
