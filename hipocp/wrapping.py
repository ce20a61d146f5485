r"""Wrapping of a muscle's hip-crossing segment around a cylinder.

The path of a muscle from a point :math:`P` to a point :math:`S` around an infinite cylinder is
the shortest path that does not enter the cylinder: the straight line when that line clears the
cylinder, otherwise a straight tangent line from :math:`P`, a helical arc on the surface and a
straight tangent line to :math:`S`. :func:`wrap_segment` computes it and returns the part of the
path that transmits the muscle's pull across the hip.

:func:`helical_wrap` is the batched kernel (any number of segments at once, complex-step safe so
that derivatives can be taken through it); :func:`wrap_path` and the OpenSim wrap objects
(:mod:`hipocp.opensim.wraps`) build on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class WrapPath:
    """The shortest path from ``p`` to ``s`` around a cylinder (pelvis-frame coordinates, m).

    Attributes
    ----------
    wrapped : whether the path touches the cylinder (otherwise the straight line).
    tangent_p, tangent_s : where the path meets the cylinder coming from ``p`` and where it
        leaves it towards ``s`` (``p`` and ``s`` themselves when not wrapped).
    length_m : length of the whole path.
    arc_rad : angle the path winds around the axis (0 when not wrapped).
    direction : +1 when the path winds counter-clockwise about the axis, -1 clockwise, 0 when
        not wrapped.
    """

    wrapped: bool
    tangent_p: np.ndarray
    tangent_s: np.ndarray
    length_m: float
    arc_rad: float
    direction: int


def _basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing ``axis`` to a right-handed orthonormal basis."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(axis, e1)


def _sqrt_sum(v: np.ndarray) -> np.ndarray:
    """Euclidean norm along the last axis without ``abs`` (complex-step safe)."""
    return np.sqrt(np.sum(v * v, axis=-1))


def helical_wrap(p, s, radius, sigma):
    r"""Straight tangents and helical arc from ``p`` round a cylinder to ``s``, batched.

    The cylinder's axis is the z axis of the frame ``p`` and ``s`` are given in; ``sigma`` is the
    winding direction about it (+1 counter-clockwise, -1 clockwise). Every operation is
    analytic (no ``abs``, branches taken on real parts), so a complex-step perturbation of the
    inputs carries exact derivatives through.

    Parameters
    ----------
    p, s : (..., 3) end points, outside the cylinder.
    radius : cylinder radius, broadcastable to the batch shape.
    sigma : +1 or -1, broadcastable to the batch shape.

    Returns
    -------
    t_p, t_s : (..., 3) tangent points (where the path meets and leaves the surface).
    arc : (...) length of the helical arc between them.
    length : (...) length of the whole path ``|p t_p| + arc + |t_s s|``.

    Notes
    -----
    With :math:`u` the unit radial direction of a point at distance :math:`d` from the axis,
    its tangent point in the cross-section is :math:`r(\cos\beta\,u + \sigma\sin\beta\,
    \hat z\times u)` with :math:`\cos\beta = r/d` (the arrival point at ``s`` uses
    :math:`-\sigma`), and the tangent's projected length is :math:`\ell = \sqrt{d^2-r^2}`.
    The arc angle :math:`\Delta\varphi \in [0, 2\pi)` is the angle from the first tangent
    point to the second in the direction :math:`\sigma`. Unrolling the cylinder makes the
    geodesic a straight line: with :math:`L = \ell_p + r\Delta\varphi + \ell_s` and
    :math:`\Delta z = z_s - z_p` the axial coordinate changes in proportion to :math:`L`, the
    length is :math:`\sqrt{L^2 + \Delta z^2}` and the arc :math:`r\Delta\varphi
    \sqrt{1 + (\Delta z/L)^2}`.
    """
    p, s = np.asarray(p), np.asarray(s)
    r = np.asarray(radius)
    sigma = np.asarray(sigma)

    def tangent(x, sign):
        d2 = x[..., 0] ** 2 + x[..., 1] ** 2
        d = np.sqrt(d2)
        ell = np.sqrt(d2 - r * r)
        ux, uy = x[..., 0] / d, x[..., 1] / d
        cb, sb = r / d, sign * ell / d
        # r (cos b u + sin b z x u), z x u = (-uy, ux)
        return r * (cb * ux - sb * uy), r * (cb * uy + sb * ux), ell

    tpx, tpy, ell_p = tangent(p, sigma)
    tsx, tsy, ell_s = tangent(s, -sigma)
    c = (tpx * tsx + tpy * tsy) / (r * r)
    sn = sigma * (tpx * tsy - tpy * tsx) / (r * r)
    # angle from t_p to t_s in direction sigma, in [0, 2 pi), by half-angle formulas
    near = 2.0 * np.arctan(sn / (1.0 + np.where(np.real(c) >= 0, c, 0.0)))
    far = np.pi + 2.0 * np.arctan(-sn / (1.0 - np.where(np.real(c) < 0, c, 0.0)))
    dphi = np.where(np.real(c) >= 0, np.where(np.real(near) < 0, near + 2 * np.pi, near), far)
    big_l = ell_p + r * dphi + ell_s
    dz = s[..., 2] - p[..., 2]
    slope = dz / big_l
    zt_p = p[..., 2] + slope * ell_p
    zt_s = p[..., 2] + slope * (ell_p + r * dphi)
    t_p = np.stack([tpx, tpy, zt_p], axis=-1)
    t_s = np.stack([tsx, tsy, zt_s], axis=-1)
    stretch = np.sqrt(1.0 + slope * slope)
    return t_p, t_s, r * dphi * stretch, big_l * stretch


def wrap_path(p, s, *, centre, axis, radius, direction: int | None = None) -> WrapPath:
    r"""Shortest path from ``p`` to ``s`` that does not enter an infinite cylinder.

    Parameters
    ----------
    p, s : end points (3,), any common frame, metres.
    centre : a point on the cylinder's axis (3,).
    axis : direction of the axis (3,); normalised here.
    radius : cylinder radius (> 0).
    direction : ``None`` for the shorter of the two winding directions; ``+1`` or ``-1`` to
        impose counter-clockwise or clockwise winding about ``axis`` (for a muscle known to pass
        one side of a surface where both ways are about equally long).

    Returns
    -------
    WrapPath

    Notes
    -----
    Cylinder coordinates: with :math:`\hat a` the unit axis and :math:`e_1, e_2` completing it to
    a right-handed basis, a point :math:`x` has the axial coordinate
    :math:`z = (x - c)\cdot\hat a` and the radial vector :math:`\rho = (x - c) - z\hat a` of
    length :math:`d` and polar angle :math:`\alpha = \operatorname{atan2}(\rho\cdot e_2,
    \rho\cdot e_1)`.

    *Whether it wraps.* Both ends must be outside (:math:`d_P, d_S > r`; otherwise the
    straight line is returned) and the straight segment must enter the cylinder: its radial
    part :math:`\rho(t) = \rho_P + t(\rho_S - \rho_P)`, :math:`t \in [0, 1]`, comes closer than
    :math:`r` to the axis, :math:`\min_t |\rho(t)| < r`.

    *Cross-section.* Projected along the axis the problem is planar: the shortest path from a
    point at distance :math:`d` outside a circle of radius :math:`r` touches it at a tangent
    point, at the angle :math:`\beta = \arccos(r/d)` from the point's own polar angle, after a
    tangent of length :math:`\ell = \sqrt{d^2 - r^2}` perpendicular to the radius there. Going
    counter-clockwise (:math:`\sigma = +1`) or clockwise (:math:`\sigma = -1`),

    .. math::

        \varphi_P = \alpha_P + \sigma\beta_P, \qquad
        \varphi_S = \alpha_S - \sigma\beta_S, \qquad
        \Delta\varphi = \bigl(\sigma(\varphi_S - \varphi_P)\bigr) \bmod 2\pi,

    and the projected length is :math:`L_\sigma = \ell_P + r\,\Delta\varphi + \ell_S`. The
    direction with the smaller :math:`L_\sigma` is taken unless one is imposed.

    *Axial direction (unrolling).* Tangent plane, cylinder and tangent plane develop
    isometrically into one plane in which the geodesic is a straight line: the axial
    coordinate changes in proportion to the projected (unrolled) length. With
    :math:`\Delta z = z_S - z_P`,

    .. math::

        z_{T_P} = z_P + \Delta z\,\frac{\ell_P}{L}, \qquad
        z_{T_S} = z_P + \Delta z\,\frac{\ell_P + r\Delta\varphi}{L}, \qquad
        \text{length} = \sqrt{L^2 + \Delta z^2},

    and the tangent points are :math:`T = c + z_T\hat a + r(\cos\varphi\,e_1 +
    \sin\varphi\,e_2)`. Between them the path is the helix of constant pitch
    :math:`\Delta z / L` per unit of unrolled length.
    """
    p, s = np.asarray(p, dtype=float), np.asarray(s, dtype=float)
    c = np.asarray(centre, dtype=float)
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    r = float(radius)
    if not r > 0:
        raise ValueError(f"wrapping cylinder radius must be positive, got {radius!r}")
    if direction not in (None, 1, -1):
        raise ValueError(f"wrapping direction must be None, +1 or -1, got {direction!r}")
    straight = WrapPath(False, p, s, float(np.linalg.norm(s - p)), 0.0, 0)

    z_p, z_s = (p - c) @ a, (s - c) @ a
    rho_p, rho_s = (p - c) - z_p * a, (s - c) - z_s * a
    d_p, d_s = np.linalg.norm(rho_p), np.linalg.norm(rho_s)
    if d_p <= r or d_s <= r:
        return straight
    step = rho_s - rho_p
    t = 0.0 if step @ step == 0 else float(np.clip(-(rho_p @ step) / (step @ step), 0.0, 1.0))
    if np.linalg.norm(rho_p + t * step) >= r:
        return straight

    e1, e2 = _basis(a)
    frame = np.stack([e1, e2, a])  # rows: cylinder axes in the common frame
    lp, ls = frame @ (p - c), frame @ (s - c)
    best = None
    for sigma in (1, -1) if direction is None else (direction,):
        t_p, t_s, arc, length = helical_wrap(lp, ls, r, sigma)
        if best is None or length < best[0]:
            best = (float(length), sigma, t_p, t_s, float(arc))
    length, sigma, t_p, t_s, arc = best
    return WrapPath(
        True,
        c + frame.T @ t_p,
        c + frame.T @ t_s,
        length,
        arc / (r * np.hypot(1.0, (ls[2] - lp[2]) / (length**2 - (ls[2] - lp[2]) ** 2) ** 0.5)),
        sigma,
    )


def wrap_segment(p, s, *, centre, axis, radius, on_pelvis: bool, direction: int | None = None):
    r"""The hip-crossing segment of a muscle from ``p`` to ``s`` wrapping around a cylinder.

    Parameters
    ----------
    p : the pelvis-side point (3,), pelvis frame, metres.
    s : the leg-side point (3,), pelvis frame, metres.
    centre, axis, radius : the infinite cylinder in the pelvis frame (a point on its axis, the
        unit axis, the radius in metres).
    on_pelvis : whether the cylinder is fixed in the pelvis (otherwise in the leg).
    direction : winding direction about ``axis`` (``+1`` counter-clockwise, ``-1``
        clockwise); ``None`` (default) takes the shorter path.

    Returns
    -------
    (pelvis_point, leg_point) : the straight segment ``(p, s)`` when the line clears the
        cylinder (or an end lies inside it). Otherwise, with the shortest wrapping path of
        :func:`wrap_path` (tangent points :math:`T_P`, :math:`T_S`):

        * cylinder in the leg (``on_pelvis=False``): :math:`(P, T_P)`. The part of the muscle
          from :math:`T_P` on lies on the leg; the leg as a whole receives the tension along
          :math:`P - T_P`, applied at :math:`T_P` (the cylinder's reaction and the pull at
          :math:`S` add up to it).
        * cylinder on the pelvis (``on_pelvis=True``): :math:`(T_S, S)`. The leg receives the
          tension at :math:`S` along :math:`T_S - S`.

    Notes
    -----
    The geometry, with the cross-section tangents :math:`\beta = \arccos(r/d)`, the choice of
    the shorter winding direction and the helical arc from unrolling the cylinder, is given in
    :func:`wrap_path`.
    """
    path = wrap_path(p, s, centre=centre, axis=axis, radius=radius, direction=direction)
    p, s = np.asarray(p, dtype=float), np.asarray(s, dtype=float)
    if not path.wrapped:
        return p, s
    return (path.tangent_s, s) if on_pelvis else (p, path.tangent_p)
