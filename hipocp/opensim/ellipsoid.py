r"""OpenSim's ``WrapEllipsoid``: when a segment wraps, its wrapping plane and its path.

Batched over segments and complex-step safe (decisions on real parts, analytic arithmetic).
Points are in the wrap object's frame, centre at the origin, semi-axes ``dimensions``
:math:`(a_x, a_y, a_z)` along its axes. What OpenSim's ``WrapEllipsoid::wrapLine`` computes,
and how it is computed here:

* *inside*: an end inside the ellipsoid, no wrap (OpenSim's ``insideRadius``).
* *wraps* only when the segment passes through the ellipsoid (both intersections of its line
  strictly between its ends), whatever the quadrant (OpenSim tests the intersection first);
  then it must wrap (``mandatoryWrap``).
* *wrapping plane*: the plane through the two ends and a point :math:`c_1` on the surface,
  the point of the ellipsoid closest to the midpoint of the chord that the segment cuts
  (OpenSim's ``midpoint`` method), or, with the ``hybrid`` method (OpenSim's default), a
  blend by the chord's direction: the *fan* (the mean direction from 298 points along the
  chord to their nearest surface points, laid off one mean semi-axis from the chord's middle
  and brought to the surface) when the chord is more than 45 degrees from every axis of the
  ellipsoid, the *axial* choice (the nearest point of the elliptical section through the point
  where the chord crosses the plane normal to its most parallel axis) when it is within about
  26 degrees of that axis, and between them a linear blend in the direction cosine (0.7073 to
  0.9), the axial choice faded out where its crossing lies within 30 % of the chord's ends.
  All choices coincide on a sphere. (The ``axial`` method alone is refused: OpenSim then
  starts its tangent-point search from other points, which this module does not reproduce.)
  Closest point: the Lagrange
  condition :math:`x_i = s_i a_i^2 / (a_i^2 + \lambda)` with the one root
  :math:`\lambda \in (-\min a_i^2, 0]` of :math:`\sum_i (s_i a_i / (a_i^2+\lambda))^2 = 1`,
  bracketed by bisection on real parts and finished by Newton steps in the input's dtype (so
  a complex step carries the derivative).
* *quadrant*: when :math:`c_1` lies on the inactive side, it is mirrored to the active side
  (OpenSim flips its component along the quadrant's axis) and, in proportion to the fan's
  weight, pulled back towards the dividing plane and onto the surface.
* *path*: in the wrapping plane, the section of the ellipsoid is an ellipse; the path is the
  two straight tangents from the ends and the arc of that ellipse between the tangent points,
  the way round that passes :math:`c_1` (OpenSim's ``calcTangentPoint`` iterations converge
  to these tangent points; its ``CalcDistanceOnEllipsoid`` sums chords of that arc, here the
  arc is integrated by Gauss-Legendre quadrature). Scaling each axis by :math:`1/a_i` maps the
  ellipsoid to the unit sphere and the section to a circle, and tangency is preserved, so the
  tangent points are those of a circle (:func:`hipocp.wrapping.helical_wrap` with no axial
  offset) mapped back.

On a sphere the plane contains the centre and the path is :mod:`hipocp.opensim.wraps`'s great
circle. Off a principal plane of an ellipsoid the planar path is not the surface geodesic and
its plane turns with the pose, so the moment arms of :mod:`hipocp.opensim.geometry` (the
path's segments against their ends' velocities, as OpenSim's MomentArmSolver computes them)
are not the derivative of this length; in a principal plane they are.
"""

from __future__ import annotations

import numpy as np

from hipocp.opensim.model import WrapObject
from hipocp.wrapping import helical_wrap

NO_WRAP, MANDATORY, INSIDE = 0, 2, -1
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(32)


def semi_axes(obj: WrapObject) -> np.ndarray:
    """The ellipsoid's three semi-axes (m)."""
    return np.asarray(obj.dimensions["dimensions"], dtype=float)


def _dot(u, v):
    return np.sum(u * v, axis=-1)


def _unit(v):
    return v / np.sqrt(_dot(v, v))[..., None]


def _cuts(a: np.ndarray, b: np.ndarray, axes: np.ndarray):
    """(inside, cuts) on real parts: an end inside; the segment passes through."""
    pa, pb = np.real(a) / axes, np.real(b) / axes
    inside = (_dot(pa, pa) < 1.0) | (_dot(pb, pb) < 1.0)
    d = pb - pa
    qa, qb, qc = _dot(d, d), 2.0 * _dot(pa, d), _dot(pa, pa) - 1.0
    disc = qb * qb - 4.0 * qa * qc
    root = np.sqrt(np.where(disc > 0, disc, 0.0))
    safe = np.where(qa > 0, qa, 1.0)
    l1, l2 = (-qb - root) / (2 * safe), (-qb + root) / (2 * safe)
    return inside, (disc > 0) & (l1 > 0) & (l1 < 1) & (l2 > 0) & (l2 < 1)


def closest_point(s: np.ndarray, axes: np.ndarray, *, skip: int | None = None) -> np.ndarray:
    """The point of the ellipsoid nearest each point ``s`` (..., 3), inside or outside.

    ``skip``: an axis along which the point stays (OpenSim's special case for a point in a
    coordinate plane: the nearest point of the elliptical section there).
    """
    a2 = axes * axes
    keep = np.ones(3, dtype=bool) if skip is None else np.arange(3) != skip
    sr = np.real(s)

    def excess(lam, x):
        terms = x * x * a2 / (a2 + lam[..., None]) ** 2
        return np.sum(np.where(keep, terms, 0.0), axis=-1) - 1.0

    lo = np.full(sr.shape[:-1], -a2[keep].min() * (1.0 - 1e-12))
    hi = np.sqrt(np.sum(sr * sr, axis=-1)) * axes.max()  # excess(hi) <= 0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        above = excess(mid, sr) > 0
        lo, hi = np.where(above, mid, lo), np.where(above, hi, mid)
    lam = (0.5 * (lo + hi)).astype(np.result_type(s, float))
    for _ in range(2):
        den = a2 + lam[..., None]
        slope = -2.0 * np.sum(np.where(keep, s * s * a2 / den**3, 0.0), axis=-1)
        lam = lam - excess(lam, s) / np.where(np.real(slope) < 0, slope, -1.0)
    return np.where(keep, s * a2 / (a2 + lam[..., None]), s)


def _rsign(x):
    return np.where(np.real(x) >= 0, 1.0, -1.0)


def _touch_point(a, b, axes, method: str, quadrant: str):
    """OpenSim's point ``c1`` that, with the ends, sets the wrapping plane."""
    scale = axes.mean()  # OpenSim's unit length (it normalises by the mean semi-axis)
    pa, pb = a / axes, b / axes
    d = pb - pa
    qa, qb, qc = _dot(d, d), 2.0 * _dot(pa, d), _dot(pa, pa) - 1.0
    root = np.sqrt(qb * qb - 4.0 * qa * qc)
    r1 = a + ((-qb - root) / (2 * qa))[..., None] * (b - a)  # the chord the segment cuts
    r2 = a + ((-qb + root) / (2 * qa))[..., None] * (b - a)
    chord = r2 - r1
    mid = 0.5 * (r1 + r2)
    if method == "midpoint":
        return _flip(closest_point(mid, axes), axes, quadrant, None)
    u = _unit(b - a)
    mu = u * _rsign(u)
    best = np.argmax(np.real(mu), axis=-1)
    pick = best[..., None]
    mu_b = np.take_along_axis(mu, pick, axis=-1)[..., 0]
    step = np.take_along_axis(chord, pick, axis=-1)[..., 0]
    start = np.take_along_axis(r1, pick, axis=-1)[..., 0]
    t_b = -start / np.where(np.real(step) != 0, step, 1.0)
    sv = r1 + t_b[..., None] * chord  # where the line crosses the plane normal to that axis
    frans = np.zeros_like(sv)
    for k in range(3):
        frans = np.where((best == k)[..., None], closest_point(sv, axes, skip=k), frans)
    if method == "axial":
        return _flip(frans, axes, quadrant, None)
    # hybrid: fade the axial choice out where its crossing nears the chord's ends
    edge = 0.3
    tr = np.real(t_b)
    fade = np.where((tr < 0) | (tr > 1), 0.0, np.where(tr < edge, t_b / edge, (1.0 - t_b) / edge))
    fade = np.where((tr >= edge) & (tr <= 1 - edge), 1.0, fade)
    lo_mu, hi_mu = 0.7073, 0.9  # all fan below lo_mu, all axial above hi_mu
    mu_b = np.where(np.real(mu_b) > lo_mu, lo_mu + fade * (mu_b - lo_mu), mu_b)
    # the fan: the mean direction from points along the chord to their nearest surface points
    tt = np.arange(1, 299) / 300.0
    samples = r1[..., None, :] + tt[:, None] * chord[..., None, :]
    blades = _unit(closest_point(samples, axes) - samples)
    fan = mid + scale * _unit(np.sum(blades, axis=-2))
    fan_c1 = closest_point(fan, axes)
    w = np.clip((np.real(mu_b) - lo_mu) / (hi_mu - lo_mu), 0.0, 1.0)
    w = np.where(
        (np.real(mu_b) > lo_mu) & (np.real(mu_b) < hi_mu), (mu_b - lo_mu) / (hi_mu - lo_mu), w
    )
    blend = closest_point(w[..., None] * frans + (1 - w[..., None]) * fan_c1, axes)
    c1 = np.where((np.real(mu_b) <= lo_mu)[..., None], fan_c1, blend)
    c1 = np.where((np.real(mu_b) >= hi_mu)[..., None], frans, c1)
    return _flip(c1, axes, quadrant, 1.0 - w)


def _flip(c1, axes, quadrant: str, fan_weight):
    """Move ``c1`` to the active side (OpenSim mirrors it, then, as far as the fan set it,
    pulls it towards the dividing plane and back onto the surface)."""
    if quadrant == "all":
        return c1
    axis = "xyz".index(quadrant[1])
    sign = 1.0 if quadrant[0] == "+" else -1.0
    wrong = _rsign(c1[..., axis]) != sign
    moved = c1.copy()
    moved[..., axis] = -c1[..., axis]
    if fan_weight is not None:
        pulled = moved.copy()
        pulled[..., axis] = moved[..., axis] * (1.0 - fan_weight)
        moved = np.where((np.real(fan_weight) > 0)[..., None], closest_point(pulled, axes), moved)
    return np.where(wrong[..., None], moved, c1)


def _section(a, b, axes, method: str, quadrant: str):
    """The wrapping plane in the unit-sphere space: ends and frame."""
    pa, pb = a / axes, b / axes
    d = pb - pa
    c = _touch_point(a, b, axes, method, quadrant) / axes
    n = _unit(np.cross(d, c - pa))
    centre = _dot(n, pa)[..., None] * n
    rho = np.sqrt(1.0 - _dot(centre, centre))
    e1 = _unit(c - centre)
    e2 = np.cross(n, e1)

    def local(p):
        q = p - centre
        return np.stack([_dot(q, e1), _dot(q, e2), np.zeros_like(q[..., 0])], axis=-1)

    return local(pa), local(pb), centre, e1, e2, rho


def _path(a, b, axes, method: str, quadrant: str):
    """Tangent points and arc length for segments known to cut the ellipsoid."""
    la, lb, centre, e1, e2, rho = _section(a, b, axes, method, quadrant)
    # c1 lies left of a -> b seen from the plane normal: the path passes it clockwise
    t_a, t_b, arc_circle, _ = helical_wrap(la, lb, rho, -1.0)
    dphi = arc_circle / rho
    cos1, sin1 = t_a[..., 0] / rho, t_a[..., 1] / rho
    phi = -dphi[..., None] * 0.5 * (_NODES + 1.0)  # clockwise from the first tangent point
    c, s = np.cos(phi), np.sin(phi)
    cos_t, sin_t = (
        cos1[..., None] * c - sin1[..., None] * s,
        sin1[..., None] * c + cos1[..., None] * s,
    )
    velocity = (-sin_t[..., None] * e1[..., None, :] + cos_t[..., None] * e2[..., None, :]) * axes
    speed = rho[..., None] * np.sqrt(_dot(velocity, velocity))
    arc = 0.5 * dphi * np.sum(_WEIGHTS * speed, axis=-1)

    def back(t):
        return (centre + t[..., :1] * e1 + t[..., 1:2] * e2) * axes

    return back(t_a), back(t_b), arc


def ellipsoid(obj: WrapObject, a: np.ndarray, b: np.ndarray, *, method: str = "hybrid"):
    """Wrap the segments ``a -> b`` (``(..., 3)``, wrap frame) over the ellipsoid ``obj``.

    Returns as :func:`hipocp.opensim.wraps.cylinder`: code (NO_WRAP, MANDATORY or INSIDE),
    sigma (always -1: the side is carried by the wrapping plane), tangent points and arc.
    """
    axes = semi_axes(obj)
    inside, cuts = _cuts(a, b, axes)
    code = np.where(inside, INSIDE, np.where(cuts, MANDATORY, NO_WRAP))
    shape = code.shape
    t_a, t_b, arc = wrap_ellipsoid(obj, a, b, rows=(code > 0), method=method)
    return (
        code,
        -np.ones(shape),
        t_a.reshape(*shape, 3),
        t_b.reshape(*shape, 3),
        arc.reshape(shape),
    )


def wrap_ellipsoid(
    obj: WrapObject, a: np.ndarray, b: np.ndarray, *, rows=None, method: str = "hybrid"
):
    """Tangent points and arc of the segments that wrap (``rows``; default: those whose line
    cuts the ellipsoid); zeros elsewhere."""
    axes = semi_axes(obj)
    shape = np.shape(a)[:-1]
    if rows is None:
        inside, cuts = _cuts(a, b, axes)
        rows = cuts & ~inside
    sel = np.flatnonzero(np.reshape(rows, -1))
    dtype = np.result_type(a, b, float)
    t_a = np.zeros((int(np.prod(shape, dtype=int)), 3), dtype=dtype)
    t_b = np.zeros_like(t_a)
    arc = np.zeros(t_a.shape[0], dtype=dtype)
    if sel.size:
        sa, sb = np.reshape(a, (-1, 3))[sel], np.reshape(b, (-1, 3))[sel]
        t_a[sel], t_b[sel], arc[sel] = _path(sa, sb, axes, method, obj.quadrant)
    return t_a.reshape(*shape, 3), t_b.reshape(*shape, 3), arc.reshape(shape)
