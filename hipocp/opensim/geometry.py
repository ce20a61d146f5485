r"""Muscle geometry of an OpenSim model over many frames at once: poses, wrapped paths, lengths
and moment arms.

Everything is vectorised over frames (no Python loop per frame): the forward kinematics
composes batched rotations joint by joint, path points are placed in all frames at once, and
the wrapping of :mod:`hipocp.opensim.wraps` runs on arrays of path nodes, one row per frame.

*Coordinates as OpenSim resolves them* (:func:`resolve_coordinates`): coordinates absent from
the table take their default value (one warning lists them), a CoordinateCouplerConstraint's
dependent coordinate is set from its independent one, ``dependent = scale f(independent)``.

*Wrapping as OpenSim's GeometryPath applies it*: the active path points in order; then each
PathWrap of the PathWrapSet in turn removes its previous tangent points, tries every segment of
the current path within its ``range`` (skipping a segment between two tangent points of one
wrap object) and inserts the two tangent points of the first segment that must wrap (its line
cuts the object) or else of the one whose wrapping lengthens the path least. With two or more
wraps this pass repeats, up to eight times, until the length changes by less than 0.5 mm; when
after the first pass the first wrap did not wrap and the second had an end inside it, their order
is swapped. The length sums the straight segments and the arcs over the surfaces.

*Moment arms* :math:`r_k = -\partial L/\partial q_k` (OpenSim's sign convention), by complex
step: each coordinate of interest is perturbed by :math:`ih` with :math:`h = 10^{-20}` and
:math:`\partial L/\partial q_k = \operatorname{Im} L(q + ih e_k)/h`, exact to rounding (no
differencing error) and through the wrapping too. A coupler's dependent coordinate follows its
independent one, so the moment arm about the independent coordinate includes the chain rule
(OpenSim's MomentArmSolver does the same through its coupling vector).
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from hipocp.opensim.model import ConditionalPathPoint, MovingPathPoint, OsimModel, body_fixed_xyz
from hipocp.opensim.wraps import (
    INSIDE,
    MANDATORY,
    NO_WRAP,
    WRAPPED,
    check_supported,
    wrap_over,
    wrap_segments,
)

log = logging.getLogger("hipocp")

STEP = 1e-20  # complex step
CONVERGED_M = 0.0005  # OpenSim's length tolerance between wrapping passes
MAX_PASSES = 8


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


def _rotate(rot: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R v`` for rotations ``rot`` (B, 3, 3) and vectors ``v`` (B, ..., 3) or (3,)."""
    if v.ndim == 1:
        return rot[..., 0] * v[0] + rot[..., 1] * v[1] + rot[..., 2] * v[2]
    shape = (rot.shape[0],) + (1,) * (v.ndim - 2) + (3,)
    return sum(v[..., j : j + 1] * rot[:, :, j].reshape(shape) for j in range(3))


def _unrotate(rot: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R^T v`` for rotations ``rot`` (B, 3, 3) and vectors ``v`` (B, ..., 3)."""
    shape = (rot.shape[0],) + (1,) * (v.ndim - 2) + (3,)
    return sum(v[..., j : j + 1] * rot[:, j, :].reshape(shape) for j in range(3))


def _apply(pose, local) -> np.ndarray:
    r, p = pose
    return _rotate(r, np.asarray(local)) + p


def _wrap_frames(model: OsimModel, poses, names) -> dict[str, tuple]:
    """The frames in ground (rotation, origin) of the wrap objects ``names``."""
    out = {}
    for w in (model.wrap_objects[n] for n in names):
        r_b, p_b = poses[w.body]
        rot = body_fixed_xyz(w.xyz_body_rotation)
        out[w.name] = (r_b @ rot, _apply((r_b, p_b), np.asarray(w.translation)))
    return out


# ---------------------------------------------------------------------------------------------
# Paths: nodes per frame (path points and wrap tangent points)
# ---------------------------------------------------------------------------------------------


@dataclass
class Nodes:
    """A muscle's current path in every frame: ``x`` (B, N, 3) positions in ground, ``body``
    (B, N) body index, ``wrap`` (B, N) PathWrap index (-1 for a path point), ``point`` (B, N)
    path point index (-1 for a tangent point), ``arc`` (B, N) length over the wrap surface
    ending at this node, ``n`` (B,) number of nodes in use; ``xs`` (B, N, 3) the positions
    the straight segments' lengths are measured between (see :func:`path_geometry`'s
    ``as_opensim``)."""

    x: np.ndarray
    xs: np.ndarray
    body: np.ndarray
    wrap: np.ndarray
    point: np.ndarray
    arc: np.ndarray
    n: np.ndarray

    def select(self, keep: np.ndarray, other: Nodes) -> Nodes:
        """Rows from ``self`` where ``keep`` (B,), else from ``other``."""
        k2 = keep[:, None]
        return Nodes(
            np.where(k2[..., None], self.x, other.x),
            np.where(k2[..., None], self.xs, other.xs),
            np.where(k2, self.body, other.body),
            np.where(k2, self.wrap, other.wrap),
            np.where(k2, self.point, other.point),
            np.where(k2, self.arc, other.arc),
            np.where(keep, self.n, other.n),
        )

    def rows(self, idx: np.ndarray) -> Nodes:
        """The rows ``idx``."""
        return Nodes(*(a[idx] for a in self._arrays()))

    def put(self, idx: np.ndarray, part: Nodes) -> Nodes:
        """A copy with rows ``idx`` replaced by ``part``'s."""
        out = [a.copy() for a in self._arrays()]
        for a, p in zip(out, part._arrays(), strict=True):
            a[idx] = p
        return Nodes(*out)

    def _arrays(self):
        return (self.x, self.xs, self.body, self.wrap, self.point, self.arc, self.n)

    def take(self, order: np.ndarray) -> Nodes:
        def t(a):
            return np.take_along_axis(a, order, axis=1)

        return Nodes(
            np.take_along_axis(self.x, order[..., None], axis=1),
            np.take_along_axis(self.xs, order[..., None], axis=1),
            t(self.body),
            t(self.wrap),
            t(self.point),
            t(self.arc),
            self.n,
        )

    def length(self) -> np.ndarray:
        """Path length (B,): straight segments plus the arcs over wrap surfaces."""
        idx = np.arange(self.x.shape[1] - 1)
        valid = idx[None, :] + 1 < self.n[:, None]
        on_surface = (self.wrap[:, :-1] >= 0) & (self.wrap[:, :-1] == self.wrap[:, 1:])
        d = self.xs[:, 1:] - self.xs[:, :-1]
        d2 = np.sum(d * d, axis=-1)
        zero = np.real(d2) <= 0.0
        straight = np.sqrt(np.where(zero, 1.0, d2))
        seg = np.where(on_surface, self.arc[:, 1:], np.where(zero, 0.0, straight))
        return np.sum(np.where(valid, seg, 0.0), axis=1)


def _remove(nodes: Nodes, w: int) -> Nodes:
    if not (nodes.wrap == w).any():
        return nodes
    n_max = nodes.x.shape[1]
    keep = (nodes.wrap != w) & (np.arange(n_max)[None, :] < nodes.n[:, None])
    order = np.argsort(~keep, axis=1, kind="stable")
    out = nodes.take(order)
    out.n = keep.sum(axis=1)
    return out


def _insert(nodes: Nodes, at: np.ndarray, x1, x2, xs1, xs2, body: int, w: int, arc) -> Nodes:
    """Insert two nodes after node ``at`` (B,) in rows where ``at >= 0``."""
    b, n_max = nodes.body.shape
    j = np.arange(n_max)[None, :]
    rows = at >= 0
    a = np.where(rows, at, n_max)[:, None]
    src = np.where(j <= a, j, np.maximum(j - 2, 0))
    moved = nodes.take(src)
    first, second = (j == a + 1), (j == a + 2)
    new = first | second
    moved.x = np.where(
        first[..., None], x1[:, None, :], np.where(second[..., None], x2[:, None, :], moved.x)
    )
    moved.xs = np.where(
        first[..., None], xs1[:, None, :], np.where(second[..., None], xs2[:, None, :], moved.xs)
    )
    moved.body = np.where(new, body, moved.body)
    moved.wrap = np.where(new, w, moved.wrap)
    moved.point = np.where(new, -1, moved.point)
    moved.arc = np.where(second, arc[:, None], np.where(first, 0.0, moved.arc))
    moved.n = nodes.n + 2 * rows
    return moved


class _Path:
    """One muscle's path machinery (points, wraps) for a model."""

    def __init__(self, model: OsimModel, name: str, bodies: list[str]):
        m = model.muscle(name)
        self.model, self.muscle = model, m
        self.bodies = bodies
        self.wraps = [model.wrap_objects[w.wrap_object] for w in m.wraps]
        for obj in self.wraps:
            check_supported(obj, name, model.path)
        n_pts = len(m.path)
        self.ranges = [
            (
                0 if w.range[0] < 1 else w.range[0] - 1,
                n_pts - 1 if w.range[1] < 1 else w.range[1] - 1,
            )
            for w in m.wraps
        ]
        self.n_max = n_pts + 2 * len(self.wraps)
        # every body a node of this path can be on
        self.body_set = np.array(
            sorted(
                {bodies.index(p.body) for p in m.path} | {bodies.index(w.body) for w in self.wraps}
            )
        )

    def points(self, q, poses) -> tuple[np.ndarray, np.ndarray]:
        """Path points in ground (B, P, 3) and whether each is active (B, P)."""
        self.poses = poses
        xs, active = [], []
        shape = next(iter(q.values())).shape
        for pt in self.muscle.path:
            if isinstance(pt, MovingPathPoint):
                comps = [
                    f.values(q[c]) if f is not None else np.full(shape, loc)
                    for f, c, loc in zip(pt.functions, pt.coordinates, pt.location, strict=True)
                ]
                local = np.einsum("ij,...j->...i", pt.frame.rotation, np.stack(comps, -1))
                local = local + pt.frame.translation
            else:
                local = pt.frame.to_body(pt.location)
            xs.append(_apply(poses[pt.body], local))
            if isinstance(pt, ConditionalPathPoint):
                v = np.real(q[pt.coordinate])
                active.append((v >= pt.range[0] - 1e-5) & (v <= pt.range[1] + 1e-5))
            else:
                active.append(np.ones(shape, dtype=bool))
        return np.stack(xs, axis=-2), np.stack(active, axis=-1)

    def initial(self, x: np.ndarray, active: np.ndarray) -> Nodes:
        b, n_pts = active.shape
        if active.all():
            order = np.broadcast_to(np.arange(n_pts), (b, n_pts))
        else:
            order = np.argsort(~active, axis=1, kind="stable")
        pad = self.n_max - n_pts
        xx = np.concatenate(
            [np.take_along_axis(x, order[..., None], axis=1), np.zeros((b, pad, 3), x.dtype)], 1
        )
        point = np.concatenate([order, -np.ones((b, pad), int)], 1)
        body_of = np.array([self.bodies.index(p.body) for p in self.muscle.path])
        body = np.concatenate([body_of[order], -np.ones((b, pad), int)], 1)
        return Nodes(
            xx,
            xx,
            body,
            -np.ones((b, self.n_max), int),
            point,
            np.zeros((b, self.n_max), x.dtype),
            active.sum(axis=1),
        )

    def decide(self, nodes: Nodes, k: int, active: np.ndarray, frame):
        """Where PathWrap ``k`` goes on the current path (real rows): OpenSim's choice.

        Returns the segment (index into the path without wrap ``k``'s nodes, -1 for none),
        the winding direction and OpenSim's result code for the wrap (that of the segment taken
        if it must wrap, else that of the last segment tried)."""
        obj = self.wraps[k]
        nodes = _remove(nodes, k)
        b = nodes.n.shape[0]
        if not obj.active:
            return np.full(b, -1), np.ones(b), np.full(b, NO_WRAP)
        lo, hi = self.ranges[k]
        span = active[:, lo : hi + 1]
        has = span.any(axis=1)
        start = np.argmax(nodes.point == (lo + np.argmax(span, axis=1))[:, None], axis=1)
        end = np.argmax(nodes.point == (hi - np.argmax(span[:, ::-1], axis=1))[:, None], axis=1)
        rot, origin = frame
        a, c = nodes.x[:, :-1], nodes.x[:, 1:]
        local_a = _unrotate(rot, a - origin[:, None, :])
        local_c = _unrotate(rot, c - origin[:, None, :])
        code, sigma, t1, t2, arc = wrap_segments(obj, local_a, local_c)
        j = np.arange(self.n_max - 1)[None, :]
        same = (nodes.wrap[:, :-1] >= 0) & (nodes.wrap[:, :-1] == nodes.wrap[:, 1:])
        eligible = has[:, None] & (j >= start[:, None]) & (j < end[:, None]) & ~same
        eligible &= j + 1 < nodes.n[:, None]
        code = np.where(eligible, code, NO_WRAP)
        # OpenSim's length change, measured from the segment ends' (first-pass) positions
        g1 = _rotate(rot, t1) + origin[:, None, :]
        g2 = _rotate(rot, t2) + origin[:, None, :]
        a_s, c_s = nodes.xs[:, :-1], nodes.xs[:, 1:]
        change = (
            np.linalg.norm(g1 - a_s, axis=-1)
            + arc
            + np.linalg.norm(c_s - g2, axis=-1)
            - np.linalg.norm(c_s - a_s, axis=-1)
        )
        mandatory, wrapped = code == MANDATORY, code == WRAPPED
        any_m = mandatory.any(axis=1)
        j_w = np.argmin(np.where(wrapped, change, np.inf), axis=1)
        chosen = np.where(any_m, np.argmax(mandatory, axis=1), np.where(wrapped.any(1), j_w, -1))
        last_tried = (self.n_max - 2) - np.argmax(eligible[:, ::-1], axis=1)
        tried = np.take_along_axis(code, last_tried[:, None], axis=1)[:, 0]
        result = np.where(any_m, MANDATORY, np.where(eligible.any(axis=1), tried, NO_WRAP))
        pick = np.maximum(chosen, 0)[:, None]
        return chosen, np.take_along_axis(sigma, pick, axis=1)[:, 0], result

    def place(self, nodes: Nodes, k: int, chosen, sigma, frame, earlier):
        """Wrap ``k``'s tangent points on segment ``chosen`` (see :meth:`decide`), winding
        ``sigma``, computed from the current segment ends (any dtype, complex-step safe).

        ``earlier``: (stored (B,), x1, x2), the tangent points this wrap was first given in
        this evaluation, which become ``Nodes.xs`` where stored. Returns the new nodes, the
        rows that wrapped and the new tangent points (ground)."""
        obj = self.wraps[k]
        nodes = _remove(nodes, k)
        put = chosen >= 0
        pick = np.maximum(chosen, 0)[:, None, None]
        a = np.take_along_axis(nodes.x, pick, axis=1)[:, 0]
        c = np.take_along_axis(nodes.x, pick + 1, axis=1)[:, 0]
        rot, origin = frame
        local_a = _unrotate(rot, a - origin)
        local_c = _unrotate(rot, c - origin)
        # rows that do not wrap get harmless ends outside the object
        far = 4.0 * max(max(v) for v in obj.dimensions.values())
        local_a = np.where(put[:, None], local_a, np.array([far, 0.0, 0.0]))
        local_c = np.where(put[:, None], local_c, np.array([0.0, far, 0.0]))
        t1, t2, arc = wrap_over(obj, local_a, local_c, sigma)
        x1 = _rotate(rot, t1) + origin
        x2 = _rotate(rot, t2) + origin
        stored, f1, f2 = earlier
        xs1 = np.where(stored[:, None], f1, x1)
        xs2 = np.where(stored[:, None], f2, x2)
        body = self.bodies.index(obj.body)
        return _insert(nodes, chosen, x1, x2, xs1, xs2, body, k, arc), put, x1, x2

    def _stores(self, b: int, dtype):
        return [
            (np.zeros(b, dtype=bool), np.zeros((b, 3), dtype), np.zeros((b, 3), dtype))
            for _ in self.wraps
        ]

    def _step(self, new, k, rows, chosen, sigma, frame, stores, done, as_opensim):
        cand, put, x1, x2 = self.place(new, k, chosen, sigma, frame, stores[k])
        if as_opensim:
            fresh = rows & put & ~done & ~stores[k][0]
            stores[k] = (
                stores[k][0] | fresh,
                np.where(fresh[:, None], x1, stores[k][1]),
                np.where(fresh[:, None], x2, stores[k][2]),
            )
        return cand.select(rows, new)

    def solve(self, x, active, frames, *, as_opensim: bool) -> Nodes:
        """The wrapped path in every row, OpenSim's passes (see the module notes).

        ``x`` (B, P, 3) path points in ground, ``active`` (B, P). A pass runs only on the rows
        whose length has not yet settled."""
        nodes = self.initial(x, active)
        n_w = len(self.wraps)
        if n_w == 0:
            return nodes
        b = nodes.n.shape[0]
        stores = self._stores(b, x.dtype)
        order = np.tile(np.arange(n_w), (b, 1))
        done = np.zeros(b, dtype=bool)
        last = np.full(b, np.inf)
        for kk in range(1 if n_w < 2 else MAX_PASSES):
            idx = np.flatnonzero(~done)
            sub = nodes.rows(idx)
            sub_active = active[idx]
            sub_stores = [tuple(v[idx] for v in st) for st in stores]
            sub_frames = [tuple(v[idx] for v in frames[w.name]) for w in self.wraps]
            fresh = np.zeros(idx.size, dtype=bool)
            results = np.zeros((idx.size, n_w), int)
            for i in range(n_w):
                for k in range(n_w):
                    rows = order[idx, i] == k
                    if not rows.any():
                        continue
                    chosen, sigma, res = self.decide(sub, k, sub_active, sub_frames[k])
                    sub = self._step(
                        sub, k, rows, chosen, sigma, sub_frames[k], sub_stores, fresh, as_opensim
                    )
                    results[:, i] = np.where(rows, res, results[:, i])
            nodes = nodes.put(idx, sub)
            for st, ss in zip(stores, sub_stores, strict=True):
                for whole, part in zip(st, ss, strict=True):
                    whole[idx] = part
            length = nodes.length()
            done |= np.abs(length - last) < CONVERGED_M
            last = length
            if kk == 0 and n_w > 1:
                swap = np.zeros(b, dtype=bool)
                swap[idx] = (results[:, 0] == NO_WRAP) & (results[:, 1] == INSIDE)
                swap &= ~done
                order[swap, 0], order[swap, 1] = order[swap, 1], order[swap, 0]
            if done.all():
                break
        return nodes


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
    poses = body_transforms(model, q_r, used)
    wraps_used = {w.wrap_object for n in muscles for w in model.muscle(n).wraps}
    frames = _wrap_frames(model, poses, wraps_used)
    bodies = [model.ground, *model.bodies]
    motions = [coordinate_motion(model, q_r, poses, c, bodies) for c in coordinates]
    lengths = np.empty((f, len(muscles)))
    arms = np.zeros((f, len(muscles), len(coordinates)))
    nodes_out = {}
    for i, name in enumerate(muscles):
        path = _Path(model, name, bodies)
        x, active = path.points(q_r, poses)
        nodes = path.solve(x, active, frames, as_opensim=False)
        lengths[:, i] = nodes.length()
        for k, motion in enumerate(motions):
            arms[:, i, k] = -_length_rate(path, nodes, motion, q_r)
        if as_opensim and len(path.wraps) > 1:
            lengths[:, i] = path.solve(x, active, frames, as_opensim=True).length()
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


def _length_rate(path: _Path, nodes: Nodes, motion: CoordinateMotion, q) -> np.ndarray:
    r"""Rate of the path length (F,) per unit rate of a coordinate.

    Each straight segment contributes :math:`\hat u \cdot (v_{end} - v_{start})`, the
    nodes moving with their bodies (tangent points with the wrap object's body) and moving path
    points also along their location functions. By the envelope theorem this is the derivative
    of the geodesic's length (the tangent points' sliding over the surface changes it only to
    second order), as OpenSim's MomentArmSolver computes it with a unit tension.
    """
    x = nodes.x
    vel = np.zeros_like(x)
    in_use = np.arange(x.shape[1])[None, :] < nodes.n[:, None]
    moving = False
    for downstream, omega, centre, drift in motion.terms:
        if downstream[path.body_set].all() or not downstream[path.body_set].any():
            continue  # the whole path moves rigidly (or not at all): no length change
        on = downstream[nodes.body] & in_use
        # rows where the joint splits the path; elsewhere the motion is rigid, exactly no rate
        split = on.any(axis=1) & (~on & in_use).any(axis=1)
        v = np.cross(omega[:, None, :], x - centre[:, None, :]) + drift[:, None, :]
        vel = vel + np.where((on & split[:, None])[..., None], v, 0.0)
        moving = True
    for j, pt in enumerate(path.muscle.path):
        if not isinstance(pt, MovingPathPoint):
            continue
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


def _warn_inside(model, path: _Path, nodes: Nodes, frames, f: int) -> None:
    """Warn when a path point lies inside a wrap cylinder or sphere (OpenSim then leaves the
    segment straight: its ``insideRadius`` result), naming the muscle, point, wrap and frame
    count."""
    for k, obj in enumerate(path.wraps):
        rot, origin = frames[obj.name]
        r = float(obj.dimensions["radius"][0])
        for j, pt in enumerate(path.muscle.path):
            sel = nodes.point == j
            x = np.sum(np.where(sel[..., None], nodes.x, 0.0), axis=1)
            local = np.einsum("bji,bj->bi", rot, x - origin)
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
