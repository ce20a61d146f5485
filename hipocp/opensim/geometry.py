r"""Muscle geometry of an OpenSim model over many frames at once: poses, wrapped paths, lengths
and moment arms.

Everything is vectorised over frames (no Python loop per frame): the forward kinematics
composes batched rotations joint by joint, path points are placed in all frames at once, and
the wrapping of :mod:`hipocp.opensim.wraps` runs on arrays of path nodes, one row per frame;
muscles of one path layout (:meth:`~hipocp.opensim.paths.MusclePath.layout`) are solved as one
stack of rows, each row computing exactly what it would alone.

*Coordinates as OpenSim resolves them* (:func:`resolve_coordinates`): coordinates absent from
the table take their default value (one warning lists them), a CoordinateCouplerConstraint's
dependent coordinate is set from its independent one, ``dependent = scale f(independent)``.

*Wrapping as OpenSim's GeometryPath applies it*: see :mod:`hipocp.opensim.paths`.

*Moment arms* :math:`r_k = -\partial L/\partial q_k` (OpenSim's sign convention), analytic:
every straight segment contributes :math:`\hat u \cdot (v_{end} - v_{start})`, its unit
direction against the velocities of its ends per unit rate of the coordinate (path points move
with their bodies and along their location functions, tangent points with the wrap object's
body). By the envelope theorem this is the derivative of the geodesic's length; it is also what
OpenSim's MomentArmSolver computes with a unit tension. A coupler's dependent coordinate moves
with its independent one, so the moment arm about the independent coordinate includes the
chain rule (OpenSim's coupling vector); the joints' function derivatives are taken by complex
step (exact to rounding). A coordinate whose joint does not separate two nodes of a path gives
exactly zero.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from hipocp.opensim.model import MovingPathPoint, OsimModel, body_fixed_xyz
from hipocp.opensim.paths import MusclePath, Nodes, apply_pose

log = logging.getLogger("hipocp")

STEP = 1e-20  # complex step for the derivatives of the joints' functions


# ---------------------------------------------------------------------------------------------
# Coordinates
# ---------------------------------------------------------------------------------------------


def resolve_coordinates(
    model: OsimModel,
    values: Mapping[str, np.ndarray],
    *,
    source=None,
    n_frames: int | None = None,
    warn: bool = True,
    check_ranges: bool = True,
) -> dict[str, np.ndarray]:
    """Every coordinate's values over the frames, as OpenSim resolves them.

    Parameters
    ----------
    values : coordinate name -> values (SI) over the frames; names that are not coordinates of
        the model are ignored.
    source : named in the warnings (e.g. the kinematics file).
    n_frames : the number of frames when ``values`` is empty.
    warn : ``False`` for no warnings (values already resolved once).
    check_ranges : warn about values more than 1 degree or 1 mm outside a coordinate's range.

    Returns
    -------
    dict of every coordinate's values: from ``values`` where given, else the default value
    (one warning lists those, couplers' dependents excepted); each coupler's dependent set to
    ``scale f(independent)``. Values outside a coordinate's range are used as given, with one
    warning listing them.
    """
    arrays = {k: np.asarray(v) for k, v in values.items() if k in model.coordinates}
    shapes = {a.shape for a in arrays.values()}
    if len(shapes) > 1:
        raise ValueError(f"{source or model.path}: coordinate columns differ in length {shapes}")
    shape = shapes.pop() if shapes else (n_frames if n_frames is not None else 1,)
    dtype = np.result_type(float, *arrays.values()) if arrays else float
    dependents = model.dependent_coordinates
    missing = [c for c in model.coordinates if c not in arrays and c not in dependents]
    if missing and warn:
        log.warning(
            "%s: %d coordinates of %s are not given and stay at their default values: %s",
            source or "coordinates",
            len(missing),
            model.path.name,
            ", ".join(missing),
        )
    outside = []
    for name, a in arrays.items() if check_ranges else ():
        c = model.coordinates[name]
        lo, hi = c.range
        rotational = c.motion_type == "rotational"
        tol = np.deg2rad(1.0) if rotational else 1e-3  # 1 degree or 1 mm
        v = np.real(a)
        if v.size and (v.min() < lo - tol or v.max() > hi + tol):
            scale, unit = (180 / np.pi, "deg") if rotational else (1.0, "m")
            outside.append(
                f"{name} {v.min() * scale:.4g} to {v.max() * scale:.4g} {unit} (range "
                f"{lo * scale:.4g} to {hi * scale:.4g})"
            )
    if outside and warn:
        log.warning(
            "%s: coordinates outside the ranges of %s, used as given (kinematics from another "
            "model or convention?): %s",
            source or "coordinates",
            model.path.name,
            "; ".join(outside),
        )
    q = {
        name: np.array(arrays[name], dtype=dtype)
        if name in arrays
        else np.full(shape, c.default_value, dtype=dtype)
        for name, c in model.coordinates.items()
    }
    for c in model.couplers:
        q[c.dependent] = c.scale * c.function.values(q[c.independent])
    return q


# ---------------------------------------------------------------------------------------------
# Forward kinematics
# ---------------------------------------------------------------------------------------------


def _rotations(axis, angle: np.ndarray) -> np.ndarray:
    """(B, 3, 3) rotations by ``angle`` (B,) about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    c, s = np.cos(angle), np.sin(angle)
    v = 1.0 - c
    return np.stack(
        [
            np.stack([c + x * x * v, x * y * v - z * s, x * z * v + y * s], -1),
            np.stack([y * x * v + z * s, c + y * y * v, y * z * v - x * s], -1),
            np.stack([z * x * v - y * s, z * y * v + x * s, c + z * z * v], -1),
        ],
        -2,
    )


def body_transforms(
    model: OsimModel, q: Mapping[str, np.ndarray], bodies: Iterable[str] | None = None
) -> dict[str, tuple]:
    """Each body's ``(R, p)`` over the frames: rotations body-to-ground ``(B, 3, 3)`` and origins
    in ground ``(B, 3)`` (m), for resolved coordinates ``q`` (see :func:`resolve_coordinates`).

    ``bodies``: only these bodies (and the ground, and the bodies between) when given.
    """
    first = next(iter(q.values()))
    shape, dtype = first.shape, first.dtype
    eye = np.broadcast_to(np.eye(3, dtype=dtype), (*shape, 3, 3))
    out = {model.ground: (eye, np.zeros((*shape, 3), dtype=dtype))}
    joints = model.joints
    if bodies is not None:
        parent = {j.child.body: j for j in model.joints}
        needed: set[str] = set()
        for b in bodies:
            while b in parent and b not in needed:
                needed.add(b)
                b = parent[b].parent.body
        joints = tuple(j for j in model.joints if j.child.body in needed)
    for j in joints:
        rp, pp = out[j.parent.body]
        r_f = rp @ j.parent.rotation
        p_f = rp @ j.parent.translation + pp
        r_fm, p_fm = eye, np.zeros((*shape, 3), dtype=dtype)
        for ax in j.axes[:3]:
            if ax.coordinates:
                r_fm = r_fm @ _rotations(ax.axis, ax.function.values(q[ax.coordinates[0]]))
            elif ax.function(0.0) != 0.0:
                r_fm = r_fm @ _rotations(ax.axis, np.full(shape, ax.function(0.0)))
        for ax in j.axes[3:]:
            if ax.coordinates:
                d = ax.function.values(q[ax.coordinates[0]])
            else:
                d = np.full(shape, ax.function(0.0))
            p_fm = p_fm + d[..., None] * np.asarray(ax.axis)
        r_m = r_f @ r_fm
        p_m = np.einsum("...ij,...j->...i", r_f, p_fm) + p_f
        r_b = r_m @ j.child.rotation.T
        out[j.child.body] = (r_b, p_m - r_b @ j.child.translation)
    return out


def _wrap_frames(model: OsimModel, poses, names) -> dict[str, tuple]:
    """The frames in ground (rotation, origin) of the wrap objects ``names``."""
    out = {}
    for w in (model.wrap_objects[n] for n in names):
        r_b, p_b = poses[w.body]
        rot = body_fixed_xyz(w.xyz_body_rotation)
        out[w.name] = (r_b @ rot, apply_pose((r_b, p_b), np.asarray(w.translation)))
    return out


# ---------------------------------------------------------------------------------------------
# Lengths and moment arms
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PathGeometry:
    """Muscle geometry over frames.

    Attributes
    ----------
    muscles, coordinates : names, in the order of the arrays.
    lengths_m : (F, M) musculotendon path lengths (wrapping included).
    moment_arms_m : (F, M, K) ``-dL/dq`` (m per rad for rotational coordinates).
    nodes : muscle name -> its path in every frame (:class:`Nodes`, real).
    bodies : body names indexed by ``Nodes.body``.
    """

    muscles: tuple[str, ...]
    coordinates: tuple[str, ...]
    lengths_m: np.ndarray
    moment_arms_m: np.ndarray
    nodes: dict
    bodies: tuple[str, ...]


def path_geometry(
    model: OsimModel,
    q: Mapping[str, np.ndarray],
    muscles: Iterable[str],
    coordinates: Iterable[str] = (),
    *,
    source=None,
    warn_inside: bool = True,
    warn_coordinates: bool = True,
    as_opensim: bool = True,
    poses: Mapping[str, tuple] | None = None,
    motions: tuple | None = None,
) -> PathGeometry:
    r"""Lengths and moment arms of ``muscles`` about ``coordinates`` over the frames of ``q``.

    Parameters
    ----------
    q : coordinate values (SI) over F frames; missing coordinates at their defaults (see
        :func:`resolve_coordinates`).
    coordinates : the moment arms' coordinates. A moment arm about a coupler's dependent
        coordinate is that about its independent one divided by the coupling derivative.
    source : named in warnings.
    warn_inside : warn when a path point lies inside a wrap cylinder.
    warn_coordinates : warn about missing coordinates and values outside their ranges.
    as_opensim : lengths of paths with two or more wraps as OpenSim 4.6 reports them (see
        Notes); ``False`` for the consistent path's length.
    poses, motions : the bodies' poses over these frames (:func:`body_transforms` of the
        resolved ``q``, every body or at least those of the paths and their ancestors) and the
        :func:`coordinate_motion` of each of ``coordinates``, when the caller has them already.

    Notes
    -----
    On a path with two or more wraps, OpenSim 4.6 measures the straight segments between the
    tangent points each wrap was *first* given during the evaluation (the first pass) while the
    arcs over the surfaces are those of the last pass; with the gastrocnemii of the Rajagopal
    family at an extended knee this is up to 9 mm shorter than the consistent path through the
    last pass's tangent points (even shorter than with one of the two wraps alone). With
    ``as_opensim`` the lengths reproduce OpenSim's; the moment arms are always
    :math:`-\partial L/\partial q` of the consistent path, the quantity OpenSim's force-based
    ``computeMomentArm`` measures (the derivative of the reproduced length is not). Paths with
    one wrap are the same either way.
    """
    muscles, coordinates = tuple(muscles), tuple(coordinates)
    unknown = [c for c in coordinates if c not in model.coordinates]
    if unknown:
        raise ValueError(f"{model.path}: unknown coordinates {unknown}")
    base = resolve_coordinates(model, q, source=source, warn=warn_coordinates)
    f = next(iter(base.values())).shape[0]
    q_r = {c: np.asarray(v, dtype=float) for c, v in base.items()}
    used = {p.body for n in muscles for p in model.muscle(n).path} | {
        model.wrap_objects[w.wrap_object].body for n in muscles for w in model.muscle(n).wraps
    }
    if poses is None:
        poses = body_transforms(model, q_r, used)
    wraps_used = {w.wrap_object for n in muscles for w in model.muscle(n).wraps}
    frames = _wrap_frames(model, poses, wraps_used)
    bodies = [model.ground, *model.bodies]
    if motions is None:
        motions = [coordinate_motion(model, q_r, poses, c, bodies) for c in coordinates]
    lengths = np.empty((f, len(muscles)))
    arms = np.zeros((f, len(muscles), len(coordinates)))
    paths = [MusclePath(model, name, bodies) for name in muscles]
    points = [path.points(q_r, poses) for path in paths]
    layouts: dict[tuple, list[int]] = {}
    for i, path in enumerate(paths):
        layouts.setdefault(path.layout(), []).append(i)
    solved = {}
    for members in layouts.values():
        # one solve for the muscles of one layout, each in f rows; with two or more wraps (and
        # as_opensim) another f rows each for OpenSim's lengths
        double = as_opensim and len(paths[members[0]].wraps) > 1
        blocks = [i for i in members for _ in range(2 if double else 1)]
        group = paths[members[0]]
        if len(members) > 1:
            group = MusclePath.stack([paths[i] for i in members], [f * (1 + double)] * len(members))
        names = [w.name for w in group.wraps]
        both = group.solve(
            np.concatenate([points[i][0] for i in blocks]),
            np.concatenate([points[i][1] for i in blocks]),
            {
                name: tuple(
                    np.concatenate([frames[paths[i].wraps[k].name][j] for i in blocks])
                    for j in range(2)
                )
                for k, name in enumerate(names)
            },
            as_opensim=np.tile(np.arange((1 + double) * f) >= f, len(members)),
        )
        every_length = both.length()  # row by row: each muscle's rows as they would alone
        for n, i in enumerate(members):
            start = n * (1 + double) * f
            nodes = both.rows(np.arange(start, start + f))
            shown = start + f if double else start
            solved[i] = nodes, every_length[shown : shown + f]
    nodes_out = {}
    for i, (name, path) in enumerate(zip(muscles, paths, strict=True)):
        nodes, lengths[:, i] = solved[i]
        for k, motion in enumerate(motions):
            arms[:, i, k] = -_length_rate(path, nodes, motion, q_r)
        nodes_out[name] = nodes
        if warn_inside and path.wraps:
            _warn_inside(model, path, nodes, frames, f)
    return PathGeometry(muscles, coordinates, lengths, arms, nodes_out, tuple(bodies))


def _derivative(function, x: np.ndarray) -> np.ndarray:
    """``function'(x)`` by complex step (exact to rounding)."""
    return function.values(np.asarray(x, dtype=float) + 1j * STEP).imag / STEP


@dataclass(frozen=True)
class CoordinateMotion:
    """How the bodies move per unit rate of one coordinate (its couplers' dependents along).

    ``terms``: per joint moved, ``(downstream (n_bodies,) bool, omega (F, 3), centre (F, 3),
    drift (F, 3))``: a point ``x`` of a downstream body moves at
    ``drift + omega x (x - centre)``; ``rates``: coordinate -> its rate (F,) (1 for the
    coordinate itself, the coupling derivative for a coupler's dependent); ``bodies``: the body
    names the ``downstream`` masks index.
    """

    terms: tuple
    rates: dict
    bodies: tuple = ()

    def velocity(self, body: str, point: np.ndarray, frame) -> tuple[np.ndarray, np.ndarray]:
        """Angular velocity of ``body`` and velocity of ``point`` (ground, on that body) per
        unit rate of the coordinate, at ``frame`` (an index or a slice of frames)."""
        k = self.bodies.index(body)
        omega = np.zeros(np.shape(point))
        v = np.zeros(np.shape(point))
        for downstream, w, centre, drift in self.terms:
            if downstream[k]:
                wf, r = w[frame], point - centre[frame]
                omega = omega + wf
                v = (
                    v
                    + drift[frame]
                    + np.stack(
                        [
                            wf[..., 1] * r[..., 2] - wf[..., 2] * r[..., 1],
                            wf[..., 2] * r[..., 0] - wf[..., 0] * r[..., 2],
                            wf[..., 0] * r[..., 1] - wf[..., 1] * r[..., 0],
                        ],
                        axis=-1,
                    )
                )
        return omega, v


def coordinate_motion(model: OsimModel, q, poses, name: str, bodies) -> CoordinateMotion:
    """The rigid motions of the bodies per unit rate of coordinate ``name``.

    A coupler's dependent follows its independent coordinate with rate ``scale f'``; a moment
    arm about the dependent itself is taken per unit rate of the dependent (OpenSim's coupling
    vector normalised by the coordinate's own speed).
    """
    dependents = model.dependent_coordinates
    root = dependents[name].independent if name in dependents else name
    f = q[root].shape[0]
    rates = {root: np.ones(f)}
    for cc in model.couplers:
        if cc.independent == root:
            rates[cc.dependent] = cc.scale * _derivative(cc.function, q[root])
    if name != root:
        rates = {c: r / rates[name] for c, r in rates.items()}
    terms = []
    for j in model.joints:
        moved = [c for c in j.coordinates if c in rates]
        if not moved or j.parent.body not in poses:
            continue
        rp, pp = poses[j.parent.body]
        r_f = rp @ j.parent.rotation
        p_f = np.einsum("...ij,j->...i", rp, j.parent.translation) + pp
        omega = np.zeros((f, 3))
        r_acc = np.broadcast_to(np.eye(3), (f, 3, 3))
        for ax in j.axes[:3]:
            c = ax.coordinates[0] if ax.coordinates else None
            value = ax.function.values(q[c]) if c else np.full(f, ax.function(0.0))
            if c in rates:
                rate = _derivative(ax.function, q[c]) * rates[c]
                omega = omega + rate[:, None] * np.einsum("bij,j->bi", r_acc, ax.axis)
            r_acc = r_acc @ _rotations(ax.axis, value)
        p_fm = np.zeros((f, 3))
        drift = np.zeros((f, 3))
        for ax in j.axes[3:]:
            c = ax.coordinates[0] if ax.coordinates else None
            value = ax.function.values(q[c]) if c else np.full(f, ax.function(0.0))
            p_fm = p_fm + value[:, None] * np.asarray(ax.axis)
            if c in rates:
                rate = _derivative(ax.function, q[c]) * rates[c]
                drift = drift + rate[:, None] * np.asarray(ax.axis)
        downstream = np.isin(bodies, list(model.descendants(j.child.body)))
        terms.append(
            (
                downstream,
                np.einsum("bij,bj->bi", r_f, omega),
                p_f + np.einsum("bij,bj->bi", r_f, p_fm),
                np.einsum("bij,bj->bi", r_f, drift),
            )
        )
    return CoordinateMotion(tuple(terms), rates, tuple(bodies))


def _length_rate(path: MusclePath, nodes: Nodes, motion: CoordinateMotion, q) -> np.ndarray:
    r"""Rate of the path length (F,) per unit rate of a coordinate.

    Each straight segment contributes :math:`\hat u \cdot (v_{end} - v_{start})`, the
    nodes moving with their bodies (tangent points with the wrap object's body) and moving path
    points also along their location functions. By the envelope theorem this is the derivative
    of the geodesic's length (the tangent points' sliding over the surface changes it only to
    second order), as OpenSim's MomentArmSolver computes it with a unit tension.
    """
    x = nodes.x
    # joints that split the path's bodies (else the whole path moves rigidly, or not at all:
    # no length change) and moving path points that follow the coordinate
    terms = [t for t in motion.terms if 0 < t[0][path.body_set].sum() < path.body_set.size]
    movers = [
        (j, pt)
        for j, pt in enumerate(path.muscle.path)
        if isinstance(pt, MovingPathPoint)
        and any(
            fn is not None and c in motion.rates
            for fn, c in zip(pt.functions, pt.coordinates, strict=True)
        )
    ]
    if not terms and not movers:
        return np.zeros(x.shape[0])
    vel = np.zeros_like(x)
    in_use = np.arange(x.shape[1])[None, :] < nodes.n[:, None]
    moving = False
    for downstream, omega, centre, drift in terms:
        on = downstream[nodes.body] & in_use
        # rows where the joint splits the path; elsewhere the motion is rigid, exactly no rate
        split = on.any(axis=1) & (~on & in_use).any(axis=1)
        r = x - centre[:, None, :]
        w = omega[:, None, :]
        v = (  # omega x r, the formula np.cross evaluates
            np.stack(
                [
                    w[..., 1] * r[..., 2] - w[..., 2] * r[..., 1],
                    w[..., 2] * r[..., 0] - w[..., 0] * r[..., 2],
                    w[..., 0] * r[..., 1] - w[..., 1] * r[..., 0],
                ],
                axis=-1,
            )
            + drift[:, None, :]
        )
        vel = vel + np.where((on & split[:, None])[..., None], v, 0.0)
        moving = True
    for j, pt in movers:
        d_local = np.zeros((x.shape[0], 3))
        for axis, (fn, c) in enumerate(zip(pt.functions, pt.coordinates, strict=True)):
            if fn is not None and c in motion.rates:
                d_local[:, axis] = _derivative(fn, q[c]) * motion.rates[c]
        if not d_local.any():
            continue
        moving = True
        rot = path.poses[pt.body][0] @ pt.frame.rotation
        extra = np.einsum("bij,bj->bi", rot, d_local)
        vel = vel + np.where((nodes.point == j)[..., None], extra[:, None, :], 0.0)
    if not moving:
        return np.zeros(x.shape[0])
    d = x[:, 1:] - x[:, :-1]
    dist = np.linalg.norm(d, axis=-1)
    unit = d / np.where(dist > 0, dist, 1.0)[..., None]
    rate = np.sum(unit * (vel[:, 1:] - vel[:, :-1]), axis=-1)
    valid = np.arange(x.shape[1] - 1)[None, :] + 1 < nodes.n[:, None]
    on_surface = (nodes.wrap[:, :-1] >= 0) & (nodes.wrap[:, :-1] == nodes.wrap[:, 1:])
    return np.sum(np.where(valid & ~on_surface & (dist > 0), rate, 0.0), axis=1)


def _warn_inside(model, path: MusclePath, nodes: Nodes, frames, f: int) -> None:
    """Warn when a path point lies inside a wrap cylinder, sphere or ellipsoid (OpenSim then
    leaves the segment straight: its ``insideRadius`` result), naming the muscle, point, wrap
    and frame count."""
    for k, obj in enumerate(path.wraps):
        rot, origin = frames[obj.name]
        if obj.kind == "WrapEllipsoid":  # scaled to the unit sphere
            scale, r = np.asarray(obj.dimensions["dimensions"], dtype=float), 1.0
        else:
            scale, r = np.ones(3), float(obj.dimensions["radius"][0])
        for j, pt in enumerate(path.muscle.path):
            sel = nodes.point == j
            x = np.sum(np.where(sel[..., None], nodes.x, 0.0), axis=1)
            local = np.einsum("bji,bj->bi", rot, x - origin) / scale
            axes = 2 if obj.kind == "WrapCylinder" else 3  # radial distance, or from the centre
            inside = sel.any(axis=1) & (np.sum(local[:, :axes] ** 2, axis=1) < r * r)
            lo, hi = path.ranges[k]
            if inside.any() and lo <= j <= hi:
                log.warning(
                    "%s: muscle %s: path point %s lies inside %s %s in %d of %d "
                    "frames; as in OpenSim, its segments do not wrap there (straight line)",
                    model.path,
                    path.muscle.name,
                    pt.name,
                    obj.kind,
                    obj.name,
                    int(inside.sum()),
                    f,
                )
