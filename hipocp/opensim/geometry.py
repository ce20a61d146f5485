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
from hipocp.opensim.wraps import INSIDE, MANDATORY, NO_WRAP, WRAPPED, check_supported, wrap_segments

log = logging.getLogger("hipocp")

STEP = 1e-20  # complex step
CONVERGED_M = 0.0005  # OpenSim's length tolerance between wrapping passes
MAX_PASSES = 8


# ---------------------------------------------------------------------------------------------
# Coordinates
# ---------------------------------------------------------------------------------------------


def resolve_coordinates(
    model: OsimModel, values: Mapping[str, np.ndarray], *, source=None, n_frames: int | None = None
) -> dict[str, np.ndarray]:
    """Every coordinate's values over the frames, as OpenSim resolves them.

    Parameters
    ----------
    values : coordinate name -> values (SI) over the frames; names that are not coordinates of
        the model are ignored.
    source : named in the warning (e.g. the kinematics file).
    n_frames : the number of frames when ``values`` is empty.

    Returns
    -------
    dict of every coordinate's values: from ``values`` where given, else the default value
    (one warning lists those, couplers' dependents excepted); each coupler's dependent set to
    ``scale f(independent)``.
    """
    arrays = {k: np.asarray(v) for k, v in values.items() if k in model.coordinates}
    shapes = {a.shape for a in arrays.values()}
    if len(shapes) > 1:
        raise ValueError(f"{source or model.path}: coordinate columns differ in length {shapes}")
    shape = shapes.pop() if shapes else (n_frames if n_frames is not None else 1,)
    dtype = np.result_type(float, *arrays.values()) if arrays else float
    dependents = model.dependent_coordinates
    missing = [c for c in model.coordinates if c not in arrays and c not in dependents]
    if missing:
        log.warning(
            "%s: %d coordinates of %s are not given and stay at their default values: %s",
            source or "coordinates",
            len(missing),
            model.path.name,
            ", ".join(missing),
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


def body_transforms(model: OsimModel, q: Mapping[str, np.ndarray]) -> dict[str, tuple]:
    """Each body's ``(R, p)`` over the frames: rotations body-to-ground ``(B, 3, 3)`` and origins
    in ground ``(B, 3)`` (m), for resolved coordinates ``q`` (see :func:`resolve_coordinates`).
    """
    first = next(iter(q.values()))
    shape, dtype = first.shape, first.dtype
    eye = np.broadcast_to(np.eye(3, dtype=dtype), (*shape, 3, 3))
    out = {model.ground: (eye, np.zeros((*shape, 3), dtype=dtype))}
    for j in model.joints:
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


def _apply(pose, local) -> np.ndarray:
    r, p = pose
    return np.einsum("...ij,...j->...i", r, local) + p


def _wrap_frames(model: OsimModel, poses) -> dict[str, tuple]:
    """Each wrap object's frame in ground (rotation, origin) over the frames."""
    out = {}
    for w in model.wrap_objects.values():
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
    ending at this node, ``n`` (B,) number of nodes in use."""

    x: np.ndarray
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
            np.where(k2, self.body, other.body),
            np.where(k2, self.wrap, other.wrap),
            np.where(k2, self.point, other.point),
            np.where(k2, self.arc, other.arc),
            np.where(keep, self.n, other.n),
        )

    def take(self, order: np.ndarray) -> Nodes:
        def t(a):
            return np.take_along_axis(a, order, axis=1)

        return Nodes(
            np.take_along_axis(self.x, order[..., None], axis=1),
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
        d = self.x[:, 1:] - self.x[:, :-1]
        d2 = np.sum(d * d, axis=-1)
        zero = np.real(d2) <= 0.0
        straight = np.sqrt(np.where(zero, 1.0, d2))
        seg = np.where(on_surface, self.arc[:, 1:], np.where(zero, 0.0, straight))
        return np.sum(np.where(valid, seg, 0.0), axis=1)


def _remove(nodes: Nodes, w: int) -> Nodes:
    n_max = nodes.x.shape[1]
    keep = (nodes.wrap != w) & (np.arange(n_max)[None, :] < nodes.n[:, None])
    order = np.argsort(~keep, axis=1, kind="stable")
    out = nodes.take(order)
    out.n = keep.sum(axis=1)
    return out


def _insert(nodes: Nodes, at: np.ndarray, x1, x2, body: int, w: int, arc) -> Nodes:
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

    def points(self, q, poses) -> tuple[np.ndarray, np.ndarray]:
        """Path points in ground (B, P, 3) and whether each is active (B, P)."""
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
            body,
            -np.ones((b, self.n_max), int),
            point,
            np.zeros((b, self.n_max), x.dtype),
            active.sum(axis=1),
        )

    def apply_wrap(
        self, nodes: Nodes, k: int, active: np.ndarray, frame
    ) -> tuple[Nodes, np.ndarray]:
        """One PathWrap (index ``k``) on the current path, in every row; returns the new nodes and
        OpenSim's result code for the wrap (that of the segment taken, or of the last tried)."""
        obj = self.wraps[k]
        nodes = _remove(nodes, k)
        b = nodes.n.shape[0]
        if not obj.active:
            return nodes, np.full(b, NO_WRAP)
        lo, hi = self.ranges[k]
        span = active[:, lo : hi + 1]
        has = span.any(axis=1)
        first = lo + np.argmax(span, axis=1)
        last = hi - np.argmax(span[:, ::-1], axis=1)
        start = np.argmax(nodes.point == first[:, None], axis=1)
        end = np.argmax(nodes.point == last[:, None], axis=1)
        rot, origin = frame
        a, c = nodes.x[:, :-1], nodes.x[:, 1:]
        local_a = np.einsum("bji,bnj->bni", rot, a - origin[:, None, :])
        local_c = np.einsum("bji,bnj->bni", rot, c - origin[:, None, :])
        code, t1, t2, arc = wrap_segments(obj, local_a, local_c)
        j = np.arange(self.n_max - 1)[None, :]
        same = (nodes.wrap[:, :-1] >= 0) & (nodes.wrap[:, :-1] == nodes.wrap[:, 1:])
        eligible = has[:, None] & (j >= start[:, None]) & (j < end[:, None]) & ~same
        eligible &= j + 1 < nodes.n[:, None]
        code = np.where(eligible, code, NO_WRAP)
        # ground positions of the tangent points
        g1 = np.einsum("bij,bnj->bni", rot, t1) + origin[:, None, :]
        g2 = np.einsum("bij,bnj->bni", rot, t2) + origin[:, None, :]
        change = (
            np.linalg.norm(np.real(g1 - a), axis=-1)
            + np.real(arc)
            + np.linalg.norm(np.real(c - g2), axis=-1)
            - np.linalg.norm(np.real(c - a), axis=-1)
        )
        mandatory = code == MANDATORY
        wrapped = code == WRAPPED
        any_m = mandatory.any(axis=1)
        j_m = np.argmax(mandatory, axis=1)
        j_w = np.argmin(np.where(wrapped, change, np.inf), axis=1)
        any_w = wrapped.any(axis=1)
        chosen = np.where(any_m, j_m, np.where(any_w, j_w, -1))
        # result code: the mandatory segment's, else that of the last segment tried
        last_tried = (self.n_max - 2) - np.argmax(eligible[:, ::-1], axis=1)
        tried = np.take_along_axis(code, last_tried[:, None], axis=1)[:, 0]
        result = np.where(any_m, MANDATORY, np.where(eligible.any(axis=1), tried, NO_WRAP))
        pick = np.maximum(chosen, 0)[:, None]
        x1 = np.take_along_axis(g1, pick[..., None], axis=1)[:, 0]
        x2 = np.take_along_axis(g2, pick[..., None], axis=1)[:, 0]
        arc_c = np.take_along_axis(arc, pick, axis=1)[:, 0]
        body = self.bodies.index(obj.body)
        return _insert(nodes, chosen, x1, x2, body, k, arc_c), result

    def solve(self, q, poses, frames) -> Nodes:
        x, active = self.points(q, poses)
        nodes = self.initial(x, active)
        n_w = len(self.wraps)
        if n_w == 0:
            return nodes
        frames_k = [frames[w.name] for w in self.wraps]
        b = nodes.n.shape[0]
        order = np.tile(np.arange(n_w), (b, 1))
        done = np.zeros(b, dtype=bool)
        last = np.full(b, np.inf)
        for kk in range(1 if n_w < 2 else MAX_PASSES):
            new, results = nodes, np.zeros((b, n_w), int)
            for i in range(n_w):
                for k in range(n_w):
                    rows = order[:, i] == k
                    if not rows.any():
                        continue
                    cand, res = self.apply_wrap(new, k, active, frames_k[k])
                    new = cand.select(rows, new)
                    results[:, i] = np.where(rows, res, results[:, i])
            nodes = new.select(~done, nodes)
            length = np.real(nodes.length())
            done |= np.abs(length - last) < CONVERGED_M
            last = length
            if kk == 0 and n_w > 1:
                swap = ~done & (results[:, 0] == NO_WRAP) & (results[:, 1] == INSIDE)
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
) -> PathGeometry:
    """Lengths and moment arms of ``muscles`` about ``coordinates`` over the frames of ``q``.

    ``q``: coordinate values (SI) over F frames; missing coordinates at their defaults (see
    :func:`resolve_coordinates`). A moment arm about a coupler's dependent coordinate is that
    about its independent one divided by the coupling derivative.
    """
    muscles, coordinates = tuple(muscles), tuple(coordinates)
    unknown = [c for c in coordinates if c not in model.coordinates]
    if unknown:
        raise ValueError(f"{model.path}: unknown coordinates {unknown}")
    base = resolve_coordinates(model, q, source=source)
    f = next(iter(base.values())).shape[0]
    dependents = model.dependent_coordinates
    k_n = len(coordinates)
    # rows: block 0 real values, block k+1 perturbed along coordinate k
    q_c = {}
    for name, v in base.items():
        blocks = [np.asarray(v, dtype=complex)] * (k_n + 1)
        q_c[name] = np.concatenate(blocks) if k_n else np.asarray(v, dtype=float)
    scale = np.ones((f, k_n))
    for k, c in enumerate(coordinates):
        target = dependents[c].independent if c in dependents else c
        rows = slice((k + 1) * f, (k + 2) * f)
        q_c[target][rows] = q_c[target][rows] + 1j * STEP
        if c in dependents:
            cc = dependents[c]
            x = np.asarray(base[cc.independent], dtype=float)
            scale[:, k] = cc.scale * cc.function.values(x + 1j * STEP).imag / STEP
    for cc in model.couplers:
        q_c[cc.dependent] = cc.scale * cc.function.values(q_c[cc.independent])
    poses = body_transforms(model, q_c)
    frames = _wrap_frames(model, poses)
    bodies = [model.ground, *model.bodies]
    lengths = np.empty((f, len(muscles)))
    arms = np.empty((f, len(muscles), k_n))
    nodes_out = {}
    for i, name in enumerate(muscles):
        path = _Path(model, name, bodies)
        nodes = path.solve(q_c, poses, frames)
        length = nodes.length()
        lengths[:, i] = np.real(length[:f])
        for k in range(k_n):
            arms[:, i, k] = -np.imag(length[(k + 1) * f : (k + 2) * f]) / STEP / scale[:, k]
        nodes_out[name] = Nodes(
            np.real(nodes.x[:f]),
            nodes.body[:f],
            nodes.wrap[:f],
            nodes.point[:f],
            np.real(nodes.arc[:f]),
            nodes.n[:f],
        )
        if warn_inside and path.wraps:
            _warn_inside(model, path, nodes_out[name], frames, f)
    return PathGeometry(muscles, coordinates, lengths, arms, nodes_out, tuple(bodies))


def _warn_inside(model, path: _Path, nodes: Nodes, frames, f: int) -> None:
    """Warn when a path point lies inside a wrap cylinder (OpenSim then leaves the segment
    straight: its ``insideRadius`` result), naming the muscle, point, wrap and frame count."""
    for k, obj in enumerate(path.wraps):
        if obj.kind != "WrapCylinder":
            continue
        rot, origin = (np.real(a[:f]) for a in frames[obj.name])
        r = float(obj.dimensions["radius"][0])
        for j, pt in enumerate(path.muscle.path):
            sel = nodes.point == j
            x = np.sum(np.where(sel[..., None], nodes.x, 0.0), axis=1)
            local = np.einsum("bji,bj->bi", rot, x - origin)
            inside = sel.any(axis=1) & (local[:, 0] ** 2 + local[:, 1] ** 2 < r * r)
            lo, hi = path.ranges[k]
            if inside.any() and lo <= j <= hi:
                log.warning(
                    "%s: muscle %s: path point %s lies inside wrap cylinder %s in %d of %d "
                    "frames; as in OpenSim, its segments do not wrap there (straight line)",
                    model.path,
                    path.muscle.name,
                    pt.name,
                    obj.name,
                    int(inside.sum()),
                    f,
                )
