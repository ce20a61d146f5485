r"""A muscle's wrapped path in every frame, as OpenSim's GeometryPath builds it.

The path is an array of nodes per frame (:class:`Nodes`: positions, bodies, wrap and path point
indices, arcs), so that OpenSim's decisions, removals and insertions are array operations over
all frames at once (:class:`MusclePath`, used by :mod:`hipocp.opensim.geometry`).

*Wrapping as OpenSim's GeometryPath applies it*: the active path points in order; then each
PathWrap of the PathWrapSet in turn removes its previous tangent points, tries every segment of
the current path within its ``range`` (skipping a segment between two tangent points of one
wrap object) and inserts the two tangent points of the first segment that must wrap (its line
cuts the object) or else of the one whose wrapping lengthens the path least. With two or more
wraps this pass repeats, up to eight times, until the length changes by less than 0.5 mm; when
after the first pass the first wrap did not wrap and the second had an end inside it, their order
is swapped. The length sums the straight segments and the arcs over the surfaces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hipocp.opensim.model import ConditionalPathPoint, MovingPathPoint, OsimModel
from hipocp.opensim.wraps import (
    INSIDE,
    MANDATORY,
    NO_WRAP,
    WRAPPED,
    check_supported,
    wrap_over,
    wrap_segments,
)

CONVERGED_M = 0.0005  # OpenSim's length tolerance between wrapping passes
MAX_PASSES = 8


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


def apply_pose(pose, local) -> np.ndarray:
    r, p = pose
    return _rotate(r, np.asarray(local)) + p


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
        """The nodes reordered in each row: node ``order[b, j]`` of row ``b`` becomes its
        ``j``-th."""
        rows = np.arange(order.shape[0])[:, None]
        return Nodes(
            self.x[rows, order],
            self.xs[rows, order],
            self.body[rows, order],
            self.wrap[rows, order],
            self.point[rows, order],
            self.arc[rows, order],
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


class MusclePath:
    """One muscle's path (its points and wraps) in a model, evaluated over frames."""

    def __init__(self, model: OsimModel, name: str, bodies: list[str]):
        m = model.muscle(name)
        self.model, self.muscle = model, m
        self.bodies = bodies
        self.wraps = [model.wrap_objects[w.wrap_object] for w in m.wraps]
        self.methods = [w.method for w in m.wraps]
        for obj, method in zip(self.wraps, self.methods, strict=True):
            check_supported(obj, name, model.path, method=method)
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
        # per path point and per wrap; (B, ...) arrays per row in a stack (see :meth:`stack`)
        self.body_of = np.array([bodies.index(p.body) for p in m.path])
        self.wrap_body = [bodies.index(w.body) for w in self.wraps]
        self.shape_args = [{} for _ in self.wraps]
        self.far = [4.0 * max(max(v) for v in w.dimensions.values()) for w in self.wraps]

    def layout(self) -> tuple:
        """What paths must share to be solved as one stack (:meth:`stack`): the number of path
        points and, per wrap, its kind, quadrant, method, range and activity; only cylinders
        (a path with another kind of wrap is its own layout)."""
        if any(w.kind != "WrapCylinder" for w in self.wraps):
            return ("alone", self.muscle.name)
        wraps = tuple(
            (w.kind, w.quadrant, method, r, w.active)
            for w, method, r in zip(self.wraps, self.methods, self.ranges, strict=True)
        )
        return (len(self.muscle.path), wraps)

    @classmethod
    def stack(cls, paths: list[MusclePath], rows: list[int]) -> MusclePath:
        """One path over the rows of several paths of one :meth:`layout`, ``rows[i]`` rows of
        ``paths[i]`` after those of the paths before: bodies, wrap bodies, cylinder radii and
        lengths per row. Its :meth:`solve` takes the rows' points, activity and wrap frames
        stacked alike, the frames under the names of ``paths[0]``'s wraps."""
        if len({p.layout() for p in paths}) != 1:
            raise ValueError("paths of different layouts cannot be stacked")
        out = object.__new__(cls)
        out.__dict__.update(paths[0].__dict__)
        per_row = lambda v: np.concatenate(  # noqa: E731
            [np.broadcast_to(x, (n, *np.shape(x))) for x, n in zip(v, rows, strict=True)]
        )
        out.body_of = per_row([p.body_of for p in paths])
        out.wrap_body = [
            per_row([p.wrap_body[k] for p in paths])[:, None] for k in range(len(out.wraps))
        ]
        out.shape_args = [
            {
                key: per_row([float(p.wraps[k].dimensions[key][0]) for p in paths])
                for key in ("radius", "length")
            }
            for k in range(len(out.wraps))
        ]
        out.far = [max(p.far[k] for p in paths) for k in range(len(out.wraps))]
        return out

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
            xs.append(apply_pose(poses[pt.body], local))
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
        if self.body_of.ndim == 1:
            body_of = self.body_of[order]
        else:
            body_of = self.body_of[np.arange(b)[:, None], order]
        body = np.concatenate([body_of, -np.ones((b, pad), int)], 1)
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
        code, sigma, t1, t2, arc = wrap_segments(
            obj, local_a, local_c, method=self.methods[k], **self.shape_args[k]
        )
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
        every = np.arange(b)
        tried = code[every, last_tried]
        result = np.where(any_m, MANDATORY, np.where(eligible.any(axis=1), tried, NO_WRAP))
        return chosen, sigma[every, np.maximum(chosen, 0)], result

    def place(self, nodes: Nodes, k: int, chosen, sigma, frame, earlier):
        """Wrap ``k``'s tangent points on segment ``chosen`` (see :meth:`decide`), winding
        ``sigma``, computed from the current segment ends (any dtype, complex-step safe).

        ``earlier``: (stored (B,), x1, x2), the tangent points this wrap was first given in
        this evaluation, which become ``Nodes.xs`` where stored. Returns the new nodes, the
        rows that wrapped and the new tangent points (ground)."""
        obj = self.wraps[k]
        nodes = _remove(nodes, k)
        put = chosen >= 0
        every, pick = np.arange(chosen.shape[0]), np.maximum(chosen, 0)
        a, c = nodes.x[every, pick], nodes.x[every, pick + 1]
        rot, origin = frame
        local_a = _unrotate(rot, a - origin)
        local_c = _unrotate(rot, c - origin)
        # rows that do not wrap get harmless ends outside the object
        far = self.far[k]
        local_a = np.where(put[:, None], local_a, np.array([far, 0.0, 0.0]))
        local_c = np.where(put[:, None], local_c, np.array([0.0, far, 0.0]))
        t1, t2, arc = wrap_over(
            obj, local_a, local_c, sigma, method=self.methods[k], **self.shape_args[k]
        )
        x1 = _rotate(rot, t1) + origin
        x2 = _rotate(rot, t2) + origin
        stored, f1, f2 = earlier
        xs1 = np.where(stored[:, None], f1, x1)
        xs2 = np.where(stored[:, None], f2, x2)
        return _insert(nodes, chosen, x1, x2, xs1, xs2, self.wrap_body[k], k, arc), put, x1, x2

    def _rows(self, idx: np.ndarray) -> MusclePath:
        """This path over the rows ``idx`` of a stack (itself when not a stack)."""
        if self.body_of.ndim == 1:
            return self
        out = object.__new__(type(self))
        out.__dict__.update(self.__dict__)
        out.body_of = self.body_of[idx]
        out.wrap_body = [w[idx] for w in self.wrap_body]
        out.shape_args = [{key: v[idx] for key, v in a.items()} for a in self.shape_args]
        return out

    def _stores(self, b: int, dtype):
        return [
            (np.zeros(b, dtype=bool), np.zeros((b, 3), dtype), np.zeros((b, 3), dtype))
            for _ in self.wraps
        ]

    def _step(self, new, k, rows, chosen, sigma, frame, stores, as_opensim):
        cand, put, x1, x2 = self.place(new, k, chosen, sigma, frame, stores[k])
        if as_opensim.any():
            fresh = rows & put & ~stores[k][0] & as_opensim
            stores[k] = (
                stores[k][0] | fresh,
                np.where(fresh[:, None], x1, stores[k][1]),
                np.where(fresh[:, None], x2, stores[k][2]),
            )
        return cand.select(rows, new)

    def solve(self, x, active, frames, *, as_opensim: bool | np.ndarray) -> Nodes:
        """The wrapped path in every row, OpenSim's passes (see the module notes).

        ``x`` (B, P, 3) path points in ground, ``active`` (B, P), ``frames``: wrap object name
        -> (rotations (B, 3, 3), origins (B, 3)); ``as_opensim``: for all rows or per row (B,)
        (see :func:`~hipocp.opensim.geometry.path_geometry`), so that both kinds of path are
        found in one call. A pass runs only on the rows whose length has not yet settled."""
        nodes = self.initial(x, active)
        n_w = len(self.wraps)
        if n_w == 0:
            return nodes
        b = nodes.n.shape[0]
        as_opensim = np.broadcast_to(np.asarray(as_opensim, dtype=bool), (b,))
        stores = self._stores(b, x.dtype)
        order = np.tile(np.arange(n_w), (b, 1))
        done = np.zeros(b, dtype=bool)
        last = np.full(b, np.inf)
        for kk in range(1 if n_w < 2 else MAX_PASSES):
            every = not done.any()  # all rows: no copies in and out
            idx = np.arange(b) if every else np.flatnonzero(~done)
            sub = nodes if every else nodes.rows(idx)
            sub_active = active if every else active[idx]
            sub_stores = stores if every else [tuple(v[idx] for v in st) for st in stores]
            sub_frames = [
                frames[w.name] if every else tuple(v[idx] for v in frames[w.name])
                for w in self.wraps
            ]
            sub_opensim = as_opensim if every else as_opensim[idx]
            solver = self if every else self._rows(idx)
            results = np.zeros((idx.size, n_w), int)
            for i in range(n_w):
                for k in range(n_w):
                    rows = order[idx, i] == k
                    if not rows.any():
                        continue
                    chosen, sigma, res = solver.decide(sub, k, sub_active, sub_frames[k])
                    sub = solver._step(
                        sub, k, rows, chosen, sigma, sub_frames[k], sub_stores, sub_opensim
                    )
                    results[:, i] = np.where(rows, res, results[:, i])
            if every:
                nodes, stores = sub, sub_stores
            else:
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
