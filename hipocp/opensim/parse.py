"""Reading a whole ``.osim`` file into an :class:`~hipocp.opensim.model.OsimModel`.

:func:`read_osim` (re-exported by :mod:`hipocp.opensim.kinematics`) handles both layouts, OpenSim 4
(``<JointSet>``, sockets, PhysicalOffsetFrames) and OpenSim 3 (joints nested in bodies), turns
every joint into its six transform axes, orders the joints parents first and reads the muscles,
markers and the names of the other forces and constraints. The elements themselves are read by
:mod:`hipocp.opensim.elements`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from hipocp.opensim.elements import _EX, _EY, _EZ, _Reader
from hipocp.opensim.functions import Constant, LinearFunction
from hipocp.opensim.model import (
    Coordinate,
    Frame,
    Joint,
    Marker,
    Muscle,
    OsimModel,
    TransformAxis,
    WrapObject,
    body_fixed_xyz,
)

JOINT_TYPES = (
    "CustomJoint",
    "PinJoint",
    "SliderJoint",
    "WeldJoint",
    "UniversalJoint",
    "GimbalJoint",
    "BallJoint",
    "FreeJoint",
    "PlanarJoint",
)


def _motion_type(coord: str, axes: tuple[TransformAxis, ...]) -> str:
    """OpenSim 4's rule: pure (slope ±1 LinearFunction) rotation/translation, else coupled."""
    mt = None
    for j, ax in enumerate(axes):
        if coord not in ax.coordinates:
            continue
        f = ax.function
        if isinstance(f, LinearFunction) and abs(f.slope) == 1.0:
            mt = "rotational" if j < 3 else "translational"
        elif mt is None:
            mt = "coupled"
    return mt or "coupled"


def _standard_axes(kind: str, coords: tuple[str, ...]) -> tuple[TransformAxis, ...] | None:
    """The six transform axes equivalent to a non-custom joint, or None when the count is off."""
    # (rotation axes with their coordinate index, translation axes with theirs)
    layouts = {
        "WeldJoint": ([], []),
        "PinJoint": ([(_EZ, 0)], []),
        "SliderJoint": ([], [(_EX, 0)]),
        "UniversalJoint": ([(_EX, 0), (_EY, 1)], []),
        "GimbalJoint": ([(_EX, 0), (_EY, 1), (_EZ, 2)], []),
        "BallJoint": ([(_EX, 0), (_EY, 1), (_EZ, 2)], []),
        "FreeJoint": ([(_EX, 0), (_EY, 1), (_EZ, 2)], [(_EX, 3), (_EY, 4), (_EZ, 5)]),
        "PlanarJoint": ([(_EZ, 0)], [(_EX, 1), (_EY, 2)]),
    }
    rotations, translations = layouts[kind]
    if len(coords) != len(rotations) + len(translations):
        return None
    spare = [_EX, _EY, _EZ]

    def fill(items, prefix):
        used = [a for a, _ in items]
        rest = [a for a in spare if a not in used]
        out = [
            TransformAxis(f"{prefix}{k + 1}", (coords[i],), a, LinearFunction(1.0, 0.0))
            for k, (a, i) in enumerate(items)
        ]
        out += [
            TransformAxis(f"{prefix}{len(out) + k + 1}", (), a, Constant(0.0))
            for k, a in enumerate(rest[: 3 - len(items)])
        ]
        return out

    return tuple(fill(rotations, "rotation") + fill(translations, "translation"))


def osim_root(path) -> ET.Element:
    """The root element of an ``.osim`` file's XML (a ValueError naming the file when it is not
    well-formed); pass it to :func:`read_osim` and
    :func:`hipocp.opensim.capacity.read_muscle_curves` to parse the file once."""
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as err:
        raise ValueError(f"{path}: not well-formed XML ({err})") from None


def read_osim(path, *, root: ET.Element | None = None) -> OsimModel:
    """Read an OpenSim model file (OpenSim 4 layout, or the OpenSim 3 layout).

    ``root``: the file's XML already parsed (:func:`osim_root`), or ``None`` to parse it.

    Raises
    ------
    ValueError
        Naming the file, the element type and its name, for any joint, function, path point or
        wrap object type that is not supported, and for missing or malformed properties.
    """
    path = Path(path)
    if root is None:
        root = osim_root(path)
    model_el = root.find("Model") if root.tag == "OpenSimDocument" else root
    if model_el is None or model_el.tag != "Model":
        raise ValueError(f"{path}: no <Model> element; not an OpenSim model")
    try:
        version = int(root.get("Version", "0"))
    except ValueError:
        version = 0
    if version < 30000:
        raise ValueError(
            f"{path}: OpenSimDocument Version {root.get('Version')!r} is not supported (3.0 or "
            "later is: open and save the model with OpenSim 4)"
        )
    rd = _Reader(path)
    v4 = model_el.find("JointSet") is not None
    gravity = rd.numbers(model_el, "gravity", 3, what="Model", default=(0, -9.80665, 0))

    wrap_objects: list[WrapObject] = []
    joints_raw: list[tuple[ET.Element, str, Frame | None, Frame | None]] = []
    bodyset = model_el.find("BodySet/objects")
    body_els = list(bodyset) if bodyset is not None else []
    for b in body_els:
        if b.tag != "Body":
            raise rd.fail(f"body type {b.tag} ({b.get('name')!r}) is not supported; expected Body")
    if v4:
        ground_el = model_el.find("Ground")
        rd.ground = ground_el.get("name", "ground") if ground_el is not None else "ground"
        if ground_el is not None:
            wrap_objects += rd.wrap_objects(ground_el, rd.ground)
        for b in body_els:
            name = b.get("name", "")
            rd.bodies[name] = rd.body_mass(b, name)
            wrap_objects += rd.wrap_objects(b, name)
        for b in body_els:  # frames fixed to bodies
            for f in b.findall("components/PhysicalOffsetFrame"):
                fpath = f"/bodyset/{b.get('name')}/{f.get('name')}"
                rd.add_frame(fpath, f, what=f"PhysicalOffsetFrame {f.get('name')!r}")
        jointset = model_el.find("JointSet/objects")
        for j in jointset if jointset is not None else ():
            jpath = f"/jointset/{j.get('name')}"
            for f in j.findall("frames/PhysicalOffsetFrame"):
                rd.add_frame(
                    f"{jpath}/{f.get('name')}",
                    f,
                    what=f"PhysicalOffsetFrame {f.get('name')!r} of joint {j.get('name')!r}",
                )
            joints_raw.append((j, jpath, None, None))
    else:
        ground_names = [
            b.get("name", "")
            for b in body_els
            if b.find("Joint") is None or len(b.find("Joint")) == 0
        ]
        if len(ground_names) != 1:
            raise rd.fail(f"expected one body without a joint (the ground), found {ground_names}")
        rd.ground = ground_names[0]
        for b in body_els:
            name = b.get("name", "")
            if name != rd.ground:
                rd.bodies[name] = rd.body_mass(b, name)
            wrap_objects += rd.wrap_objects(b, name)
        for b in body_els:
            holder = b.find("Joint")
            if holder is None or len(holder) == 0:
                continue
            j = holder[0]
            what = f"{j.tag} {j.get('name')!r}"
            if rd.flag(j, "reverse", False, what=what):
                raise rd.fail(f"{what}: reversed joints are not supported")
            parent_name = rd.text(j, "parent_body", what=what)
            parent = Frame(
                f"{j.get('name')}_parent",
                parent_name,
                np.array(rd.numbers(j, "location_in_parent", 3, what=what, default=(0, 0, 0))),
                body_fixed_xyz(
                    rd.numbers(j, "orientation_in_parent", 3, what=what, default=(0, 0, 0))
                ),
            )
            child = Frame(
                f"{j.get('name')}_child",
                b.get("name", ""),
                np.array(rd.numbers(j, "location", 3, what=what, default=(0, 0, 0))),
                body_fixed_xyz(rd.numbers(j, "orientation", 3, what=what, default=(0, 0, 0))),
            )
            joints_raw.append((j, "", parent, child))

    # ---- joints and coordinates
    joints: list[Joint] = []
    coordinates: dict[str, Coordinate] = {}
    for j, jpath, parent, child in joints_raw:
        kind, name = j.tag, j.get("name", "")
        what = f"{kind} {name!r}"
        if kind not in JOINT_TYPES:
            raise rd.fail(
                f"joint type {kind} ({name!r}) is not supported; "
                f"supported: {', '.join(JOINT_TYPES)}"
            )
        if v4:
            parent = rd.frame(jpath, rd.text(j, "socket_parent_frame", what=what), what=what)
            child = rd.frame(jpath, rd.text(j, "socket_child_frame", what=what), what=what)
            coord_els = j.findall("coordinates/Coordinate")
        else:
            coord_els = j.findall("CoordinateSet/objects/Coordinate")
        if parent.body not in rd.bodies and parent.body != rd.ground:
            raise rd.fail(f"{what}: parent body {parent.body!r} is not in the BodySet")
        if child.body not in rd.bodies:
            raise rd.fail(f"{what}: child {child.body!r} is not a body of the BodySet")
        coord_names = tuple(c.get("name", "") for c in coord_els)
        if kind == "CustomJoint":
            axes = rd.spatial_transform(j, name)
            used = [c for ax in axes for c in ax.coordinates]
            unknown = sorted(set(used) - set(coord_names))
            if unknown:
                raise rd.fail(
                    f"{what}: transform axes use coordinates {unknown} it does not define"
                )
        else:
            axes = _standard_axes(kind, coord_names)
            if axes is None:
                raise rd.fail(f"{what}: has {len(coord_names)} coordinates, unexpected for {kind}")
        for c in coord_els:
            cname = c.get("name", "")
            if cname in coordinates:
                raise rd.fail(f"coordinate {cname!r} is defined by two joints")
            if not v4 and c.find("motion_type") is not None:
                mt = rd.text(c, "motion_type", what=f"Coordinate {cname!r}").lower()
            else:
                mt = _motion_type(cname, axes)
            coordinates[cname] = rd.coordinate(c, name, mt)
        joints.append(Joint(name, kind, parent, child, coord_names, axes))
    rd.coordinate_names = set(coordinates)
    joints = _tree_order(rd, joints)

    # ---- forces
    muscles: dict[str, Muscle] = {}
    others = []
    forceset = model_el.find("ForceSet/objects")
    for f in forceset if forceset is not None else ():
        if f.tag.endswith("Muscle"):
            m = rd.muscle(f, v4)
            if m.name in muscles:
                raise rd.fail(f"duplicate muscle name {m.name!r}")
            muscles[m.name] = m
        else:
            others.append((f.tag, f.get("name", "")))
    wraps = {w.name: w for w in wrap_objects}
    for m in muscles.values():
        for w in m.wraps:
            if w.wrap_object not in wraps:
                raise rd.fail(
                    f"muscle {m.name!r}: PathWrap names wrap object {w.wrap_object!r}, which is "
                    f"not on any body (wrap objects of the model: {sorted(wraps)})"
                )
    markers: dict[str, Marker] = {}
    marker_set = model_el.find("MarkerSet/objects")
    for mk in marker_set if marker_set is not None else ():
        name = mk.get("name", "")
        what = f"{mk.tag} {name!r}"
        if mk.tag != "Marker":
            raise rd.fail(f"marker type {mk.tag} ({name!r}) is not supported; expected Marker")
        if v4:
            ref = rd.text(mk, "socket_parent_frame", what=what)
            frame = rd.frame(f"/markerset/{name}", ref, what=what)
        else:
            frame = rd.frame("/", rd.text(mk, "body", what=what), what=what)
        location = frame.to_body(rd.numbers(mk, "location", 3, what=what))
        markers[name] = Marker(name, frame.body, tuple(location.tolist()))
    constraint_set = model_el.find("ConstraintSet/objects")
    constraint_els = list(constraint_set) if constraint_set is not None else []
    constraints = tuple((c.tag, c.get("name", "")) for c in constraint_els)
    couplers = tuple(
        cc
        for c in constraint_els
        if c.tag == "CoordinateCouplerConstraint"
        for cc in [rd.coupler(c, v4)]
        if cc is not None
    )
    twice = sorted(
        {c.dependent for c in couplers if [d.dependent for d in couplers].count(c.dependent) > 1}
    )
    if twice:
        raise rd.fail(f"coordinates {twice} are the dependent of more than one coupler")
    return OsimModel(
        path=path,
        name=model_el.get("name", ""),
        version=version,
        gravity=gravity,
        ground=rd.ground,
        bodies=rd.bodies,
        joints=tuple(joints),
        coordinates=coordinates,
        muscles=muscles,
        wrap_objects=wraps,
        markers=markers,
        other_forces=tuple(others),
        constraints=constraints,
        couplers=couplers,
    )


def _tree_order(rd: _Reader, joints: list[Joint]) -> list[Joint]:
    """Joints sorted parents first; every body must be the child of exactly one joint."""
    children = [j.child.body for j in joints]
    twice = sorted({b for b in children if children.count(b) > 1})
    if twice:
        raise rd.fail(f"bodies {twice} are the child of more than one joint (closed loop)")
    loose = [b for b in rd.bodies if b not in children]
    if loose:
        raise rd.fail(f"bodies {loose} are not connected by any joint")
    placed, ordered, pending = {rd.ground}, [], list(joints)
    while pending:
        ready = [j for j in pending if j.parent.body in placed]
        if not ready:
            raise rd.fail(
                f"joints {[j.name for j in pending]} do not connect to {rd.ground!r} "
                "(reversed joints or a loop)"
            )
        for j in ready:
            ordered.append(j)
            placed.add(j.child.body)
            pending.remove(j)
    return ordered
