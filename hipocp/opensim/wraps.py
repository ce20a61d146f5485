r"""OpenSim's wrap objects: when a path segment wraps, and its shortest path over the surface.

Batched over path segments and complex-step safe (decisions on real parts, analytic
arithmetic), so that :mod:`hipocp.opensim.geometry` differentiates lengths through them.
Points are given in the wrap object's own frame (OpenSim's ``translation`` and
``xyz_body_rotation`` on its body).

``WrapCylinder`` follows OpenSim's ``WrapCylinder::wrapLine``:

* *inside*: an end point closer to the (infinite) axis than the radius: no wrap (OpenSim's
  ``insideRadius``; the path stays straight through the cylinder).
* *unconstrained* (``quadrant`` ``all``): the segment wraps only when the infinite line through
  its ends passes closer to the axis than the radius at a point strictly between the ends
  (``mandatoryWrap``), the shorter way round.
* *constrained* (``+x``, ``-x``, ``+y``, ``-y``; the path must pass on that side): when an end
  lies on the active side the segment wraps if the line cuts the cylinder, or if the ends lie on
  opposite sides while the line's point nearest the axis is on the inactive side; when neither end
  is on the active side it always wraps (round the active side). The winding direction is the
  one whose tangent points lie on the active side, chosen as OpenSim chooses among its four
  tangent-point candidates.
* *finite length*: no wrap when both tangent points lie beyond ``length / 2`` along the axis.

The wrapped segment is the geodesic: straight tangents and a helix
(:func:`hipocp.wrapping.helical_wrap`). OpenSim approximates the helix's axial placement (a
plane through the two ends and an apex, refined to within 0.1 degree of tangency when a path has
more than one wrap); the geodesic is what those iterations converge to.

``WrapSphere`` follows ``WrapSphere::wrapLine``: an end inside the sphere gives no wrap; the
segment wraps only when it passes through the sphere (both intersections of its line strictly
between its ends), over the great circle in the plane of its ends and the centre (the shortest
path over a sphere), the shorter way round; with a quadrant, the way whose arc passes on the
active side (OpenSim reaches it through its tangent-point flips), and a segment with an end on
the active side that cuts the sphere must wrap.

``WrapEllipsoid`` follows ``WrapEllipsoid::wrapLine`` (:mod:`hipocp.opensim.ellipsoid`).
``WrapTorus`` is refused by :func:`check_supported` with an error naming the muscle and the wrap
object, as is an ellipsoid with a semi-axis that is not positive.
"""

from __future__ import annotations

import numpy as np

from hipocp.opensim.ellipsoid import ellipsoid, wrap_ellipsoid
from hipocp.opensim.model import WrapObject
from hipocp.wrapping import helical_wrap

NO_WRAP, WRAPPED, MANDATORY, INSIDE = 0, 1, 2, -1
SUPPORTED = ("WrapCylinder", "WrapSphere", "WrapEllipsoid")


def check_supported(obj: WrapObject, muscle: str, source, *, method: str = "hybrid") -> None:
    """Raise a ValueError when ``obj`` is a wrap object type whose wrapping is not computed
    (or an ellipsoid with a semi-axis that is not positive, or wrapped by the axial method)."""
    if obj.kind not in SUPPORTED:
        raise ValueError(
            f"{source}: muscle {muscle!r} wraps over {obj.kind} {obj.name!r} (on body "
            f"{obj.body!r}); only {', '.join(SUPPORTED)} wrapping is computed. Remove the "
            "PathWrap or replace the wrap object with a cylinder"
        )
    if obj.kind == "WrapEllipsoid" and min(obj.dimensions["dimensions"]) <= 0:
        raise ValueError(
            f"{source}: muscle {muscle!r} wraps over WrapEllipsoid {obj.name!r} (on body "
            f"{obj.body!r}) whose <dimensions> {obj.dimensions['dimensions']} are not all "
            "positive; expected three semi-axes > 0 (m)"
        )
    if obj.kind == "WrapEllipsoid" and method == "axial":
        raise ValueError(
            f"{source}: muscle {muscle!r} wraps over WrapEllipsoid {obj.name!r} (on body "
            f"{obj.body!r}) by the axial method, which is not computed; use <method>hybrid"
            "</method> or midpoint in its PathWrap"
        )


def _sign(x: np.ndarray) -> np.ndarray:
    """OpenSim's DSIGN on the real part: +1 for x >= 0, else -1."""
    return np.where(np.real(x) >= 0.0, 1, -1)


def _constrained_direction(ar, br, r: float, axis: int, sign: int) -> np.ndarray:
    """OpenSim's winding direction over a constrained cylinder (+1 counter-clockwise).

    Of the tangent-point candidates at each end (OpenSim's r1a, r1b at ``a`` and r2a, r2b at
    ``b``; "a" at the angle +beta from the end's own polar angle), the pair (r1a, r2b) winds
    counter-clockwise and (r1b, r2a) clockwise; the choice follows which candidates lie on the
    active side, and when none does, the pair farther apart.
    """

    def candidates(x):
        d = np.hypot(x[:, 0], x[:, 1])
        alpha = np.arctan2(x[:, 1], x[:, 0])
        beta = np.arccos(np.clip(r / np.where(d > 0, d, r), -1, 1))
        return alpha + beta, alpha - beta

    def active(angle, z):
        # the candidate's coordinate along the quadrant axis (z: the end's own)
        comp = {0: r * np.cos(angle), 1: r * np.sin(angle)}.get(axis, z)
        return _sign(comp) == sign

    a_plus, a_minus = candidates(ar)
    b_plus, b_minus = candidates(br)
    s1a, s1b = active(a_plus, ar[:, 2]), active(a_minus, ar[:, 2])
    s2a, s2b = active(b_plus, br[:, 2]), active(b_minus, br[:, 2])
    # angles between the radial directions of the pairs (r1a, r2b) and (r1b, r2a)
    sep_ccw = np.abs(np.angle(np.exp(1j * (a_plus - b_minus))))
    sep_cw = np.abs(np.angle(np.exp(1j * (a_minus - b_plus))))
    none_active = np.where(s2a, False, np.where(s2b, True, sep_ccw > sep_cw))
    ccw = np.where(s1a & s1b, ~s2a, np.where(s1a, True, np.where(s1b, False, none_active)))
    return np.where(ccw, 1.0, -1.0)


def cylinder(obj: WrapObject, a: np.ndarray, b: np.ndarray, *, radius=None, length=None):
    """Wrap the segments ``a -> b`` (``(..., 3)``, wrap frame) over the cylinder ``obj``.

    ``radius``, ``length``: per row of the batch (its first axis) instead of ``obj``'s, for
    segments of several cylinders of one quadrant at once.

    Returns
    -------
    code : (...) int: NO_WRAP, WRAPPED, MANDATORY or INSIDE (see the module notes).
    sigma : (...) winding direction about the axis (+1 counter-clockwise, -1 clockwise).
    t_a, t_b : (..., 3) tangent points (meaningful where code > 0), wrap frame.
    arc : (...) length of the helical arc between them.
    """
    if radius is None:
        r = float(obj.dimensions["radius"][0])
        half = 0.5 * float(obj.dimensions["length"][0])
    else:  # per row, broadcast over the segments of each row
        batch = np.shape(a)[:-1]
        expand = (-1,) + (1,) * (len(batch) - 1)
        r = np.broadcast_to(np.reshape(radius, expand), batch)
        half = np.broadcast_to(0.5 * np.reshape(length, expand), batch)
    ar, br = np.real(a), np.real(b)
    inside = (ar[..., 0] ** 2 + ar[..., 1] ** 2 < r * r) | (
        br[..., 0] ** 2 + br[..., 1] ** 2 < r * r
    )

    # the line's point nearest the axis: radial part rho(t) = rho_a + t (rho_b - rho_a)
    step = br[..., :2] - ar[..., :2]
    denom = np.sum(step * step, axis=-1)
    t_near = np.where(
        denom > 0, -np.sum(ar[..., :2] * step, axis=-1) / np.where(denom > 0, denom, 1), 0.5
    )
    near = ar + t_near[..., None] * (br - ar)
    cuts = (near[..., 0] ** 2 + near[..., 1] ** 2 < r * r) & (t_near > 0.0) & (t_near < 1.0)

    if obj.quadrant == "all":
        code = np.where(cuts, MANDATORY, NO_WRAP)
    else:
        axis = "xyz".index(obj.quadrant[1])
        sign = 1 if obj.quadrant[0] == "+" else -1
        end_active = (_sign(ar[..., axis]) == sign) | (_sign(br[..., axis]) == sign)
        opposite = _sign(ar[..., axis]) != _sign(br[..., axis])
        wrong_side = _sign(near[..., axis]) != sign
        code = np.where(
            end_active,
            np.where(cuts, MANDATORY, np.where(opposite & wrong_side, WRAPPED, NO_WRAP)),
            WRAPPED,
        )
    code = np.where(inside, INSIDE, code)

    # the geometry only where the segment wraps
    shape = code.shape
    code = code.reshape(-1)
    sel = np.flatnonzero(code > 0)
    sa, sb = a.reshape(-1, 3)[sel], b.reshape(-1, 3)[sel]
    if radius is not None:
        r, half = r.reshape(-1)[sel], half.reshape(-1)[sel]
    if obj.quadrant == "all":  # the shorter way round (the one of the two ways computed)
        ccw, cw = helical_wrap(sa, sb, r, 1.0), helical_wrap(sa, sb, r, -1.0)
        first = np.real(ccw[3]) <= np.real(cw[3])
        sig = np.where(first, 1.0, -1.0)
        t_1, t_2 = (np.where(first[:, None], u, v) for u, v in zip(ccw[:2], cw[:2], strict=True))
        arc_s = np.where(first, ccw[2], cw[2])
    else:
        sig = _constrained_direction(np.real(sa), np.real(sb), r, axis, sign)
        t_1, t_2, arc_s, _ = helical_wrap(sa, sb, r, sig)
    beyond = (np.abs(np.real(t_1[:, 2])) > half) & (np.abs(np.real(t_2[:, 2])) > half)
    code[sel[beyond]] = NO_WRAP
    sigma = np.ones(code.shape)
    sigma[sel] = sig
    t_a = np.zeros((code.size, 3), dtype=np.result_type(a, b))
    t_b = np.zeros_like(t_a)
    arc = np.zeros(code.size, dtype=t_a.dtype)
    t_a[sel], t_b[sel], arc[sel] = t_1, t_2, arc_s
    code, sigma, arc = code.reshape(shape), sigma.reshape(shape), arc.reshape(shape)
    t_a, t_b = t_a.reshape(*shape, 3), t_b.reshape(*shape, 3)
    return code, sigma, t_a, t_b, arc


def _sphere_plane(a: np.ndarray, b: np.ndarray):
    """Rows of the frame (e1, e2, n) of the plane through ``a``, ``b`` and the centre."""
    e1 = a / np.sqrt(np.sum(a * a, axis=-1))[..., None]
    n = np.cross(a, b)
    size = np.sqrt(np.sum(n * n, axis=-1))
    # collinear with the centre: any plane through the line
    other = np.where(np.abs(np.real(e1[..., :1])) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    n = np.where((np.real(size) > 1e-12)[..., None], n, np.cross(e1, other))
    n = n / np.sqrt(np.sum(n * n, axis=-1))[..., None]
    return np.stack([e1, np.cross(n, e1), n], axis=-2)


def _sphere_arc(a, b, r: float, sigma):
    frame = _sphere_plane(a, b)
    la = np.einsum("...ij,...j->...i", frame, a)
    lb = np.einsum("...ij,...j->...i", frame, b)
    t_a, t_b, arc, length = helical_wrap(la, lb, r, sigma)
    back = np.swapaxes(frame, -1, -2)
    return (
        np.einsum("...ij,...j->...i", back, t_a),
        np.einsum("...ij,...j->...i", back, t_b),
        arc,
        length,
    )


def sphere(obj: WrapObject, a: np.ndarray, b: np.ndarray):
    """Wrap the segments ``a -> b`` (wrap frame, centre at the origin) over the sphere ``obj``;
    returns as :func:`cylinder` (``sigma``: the way round in the plane of the ends and the
    centre, counter-clockwise about ``a x b``)."""
    r = float(obj.dimensions["radius"][0])
    ar, br = np.real(a), np.real(b)
    inside = (np.sum(ar * ar, axis=-1) < r * r) | (np.sum(br * br, axis=-1) < r * r)
    d = br - ar
    qa = np.sum(d * d, axis=-1)
    qb = 2.0 * np.sum(ar * d, axis=-1)
    qc = np.sum(ar * ar, axis=-1) - r * r
    disc = qb * qb - 4.0 * qa * qc
    root = np.sqrt(np.where(disc > 0, disc, 0.0))
    safe = np.where(qa > 0, qa, 1.0)
    l1, l2 = (-qb - root) / (2 * safe), (-qb + root) / (2 * safe)
    cuts = (disc > 0) & (l1 > 0) & (l1 < 1) & (l2 > 0) & (l2 < 1)
    code = np.where(cuts, WRAPPED, NO_WRAP)
    shape = code.shape
    code = code.reshape(-1)
    if obj.quadrant != "all":
        axis = "xyz".index(obj.quadrant[1])
        sign = 1 if obj.quadrant[0] == "+" else -1
        end_active = (_sign(ar[..., axis]) == sign) | (_sign(br[..., axis]) == sign)
        code = np.where(cuts.reshape(-1) & end_active.reshape(-1), MANDATORY, code)
    code = np.where(inside.reshape(-1), INSIDE, code)
    sel = np.flatnonzero(code > 0)
    sa, sb = a.reshape(-1, 3)[sel], b.reshape(-1, 3)[sel]
    ways = [_sphere_arc(sa, sb, r, sg) for sg in (1.0, -1.0)]
    if obj.quadrant == "all":
        sig = np.where(np.real(ways[0][3]) <= np.real(ways[1][3]), 1.0, -1.0)
    else:
        # the way whose arc's midpoint lies on the active side
        mid = [np.real(w[0] + w[1])[:, axis] for w in ways]
        sig = np.where(_sign(mid[0]) == sign, 1.0, np.where(_sign(mid[1]) == sign, -1.0, 1.0))
    t_1, t_2, arc_s, _ = _sphere_arc(sa, sb, r, sig)
    sigma = np.ones(code.shape)
    sigma[sel] = sig
    t_a = np.zeros((code.size, 3), dtype=np.result_type(a, b))
    t_b = np.zeros_like(t_a)
    arc = np.zeros(code.size, dtype=t_a.dtype)
    t_a[sel], t_b[sel], arc[sel] = t_1, t_2, arc_s
    return (
        code.reshape(shape),
        sigma.reshape(shape),
        t_a.reshape(*shape, 3),
        t_b.reshape(*shape, 3),
        arc.reshape(shape),
    )


def wrap_segments(
    obj: WrapObject,
    a: np.ndarray,
    b: np.ndarray,
    *,
    method: str = "hybrid",
    radius=None,
    length=None,
):
    """Whether and how the segments ``a -> b`` wrap (see :func:`cylinder`, :func:`sphere`);
    ``radius`` and ``length`` per row for cylinders only."""
    if obj.kind == "WrapCylinder":
        return cylinder(obj, a, b, radius=radius, length=length)
    if obj.kind == "WrapSphere":
        return sphere(obj, a, b)
    if obj.kind == "WrapEllipsoid":
        return ellipsoid(obj, a, b, method=method)
    raise ValueError(f"wrap object {obj.name!r}: {obj.kind} wrapping is not computed")


def wrap_over(
    obj: WrapObject,
    a: np.ndarray,
    b: np.ndarray,
    sigma: np.ndarray,
    *,
    method: str = "hybrid",
    radius=None,
    length=None,
):
    """Tangent points and arc of segments known to wrap, winding ``sigma`` (complex-step safe).

    Where a row does not wrap, pass any end points outside the object; its values are unused.
    ``method``: the PathWrap's method (it sets an ellipsoid's wrapping plane); ``radius``
    (and ``length``, unused here) per row for cylinders only.
    """
    if obj.kind == "WrapCylinder":
        r = float(obj.dimensions["radius"][0]) if radius is None else radius
        t_a, t_b, arc, _ = helical_wrap(a, b, r, sigma)
        return t_a, t_b, arc
    if obj.kind == "WrapSphere":
        t_a, t_b, arc, _ = _sphere_arc(a, b, float(obj.dimensions["radius"][0]), sigma)
        return t_a, t_b, arc
    if obj.kind == "WrapEllipsoid":
        return wrap_ellipsoid(obj, a, b, method=method)
    raise ValueError(f"wrap object {obj.name!r}: {obj.kind} wrapping is not computed")
