r"""Segmented quintic Bézier curves: the shape of OpenSim's Millard (2012) muscle curves.

Each of OpenSim's Millard curves (Millard et al. 2013, J Biomech Eng 135:021005) is a chain of
"corners": a quintic Bézier segment that leaves a point :math:`(x_0, y_0)` with slope
:math:`y'_0` and arrives at :math:`(x_1, y_1)` with slope :math:`y'_1`. The two tangent lines
meet at a corner point :math:`C`; with the curviness :math:`c \in [0, 1]` the six control points
are

.. math::

    P_0, \; P_0 + c (C - P_0), \; P_0 + c (C - P_0), \;
    P_1 + c (C - P_1), \; P_1 + c (C - P_1), \; P_1 ,

so each segment starts and ends on its tangent lines with zero curvature (doubled control
points), and consecutive segments join with continuous value, slope and curvature. A point of
the curve at abscissa :math:`x` is :math:`y(u)` with :math:`x(u) = x` solved for the Bézier
parameter :math:`u \in [0, 1]` (:math:`x(u)` is monotonic for a proper corner). Outside the
curve's domain it continues as the straight line of its end value and end slope.

:func:`corner_control_points` and :class:`SegmentedCurve` are this construction, written from
its description in Millard et al. (2013) and from what OpenSim's ``SegmentedQuinticBezierToolkit``
computes; the Millard curves themselves are built in :mod:`hipocp.muscles.millard`.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np

_BINOMIAL = np.array([comb(5, k) for k in range(6)], dtype=float)
_BINOMIAL4 = np.array([comb(4, k) for k in range(5)], dtype=float)


def corner_control_points(x0, y0, dydx0, x1, y1, dydx1, curviness: float) -> np.ndarray:
    """(2, 6) control points (x row, y row) of the corner from ``(x0, y0)`` with slope ``dydx0``
    to ``(x1, y1)`` with slope ``dydx1``; ``curviness`` in [0, 1] (0: sharp, 1: round).

    Raises
    ------
    ValueError
        When the two tangent lines do not form a C-shaped corner (the distance between the end
        points must exceed their distances to the tangents' intersection).
    """
    if not 0.0 <= curviness <= 1.0:
        raise ValueError(f"corner curviness must be in [0, 1], got {curviness}")
    if abs(dydx0 - dydx1) > np.sqrt(np.finfo(float).eps):
        xc = (y1 - y0 - x1 * dydx1 + x0 * dydx0) / (dydx0 - dydx1)
    else:
        xc = 0.5 * (x0 + x1)
    yc = (xc - x1) * dydx1 + y1
    a = (xc - x0) ** 2 + (yc - y0) ** 2
    b = (xc - x1) ** 2 + (yc - y1) ** 2
    c = (x1 - x0) ** 2 + (y1 - y0) ** 2
    if not (c > a and c > b):
        raise ValueError(
            f"corner from ({x0:g}, {y0:g}) slope {dydx0:g} to ({x1:g}, {y1:g}) slope {dydx1:g}: "
            "the tangent lines do not form a C-shaped corner"
        )
    x0m, y0m = x0 + curviness * (xc - x0), y0 + curviness * (yc - y0)
    x1m, y1m = x1 + curviness * (xc - x1), y1 + curviness * (yc - y1)
    return np.array([[x0, x0m, x0m, x1m, x1m, x1], [y0, y0m, y0m, y1m, y1m, y1]], dtype=float)


def _bernstein(u: np.ndarray) -> np.ndarray:
    """(..., 6) quintic Bernstein polynomials at ``u``."""
    k = np.arange(6)
    u = np.asarray(u, dtype=float)[..., None]
    return _BINOMIAL * u**k * (1.0 - u) ** (5 - k)


def _bernstein_derivative(u: np.ndarray) -> np.ndarray:
    """(..., 6) first derivatives of the quintic Bernstein polynomials."""
    u = np.asarray(u, dtype=float)[..., None]
    j = np.arange(5)
    quartic = _BINOMIAL4 * u**j * (1.0 - u) ** (4 - j)
    out = np.zeros((*u.shape[:-1], 6))  # B'_k = 5 (B_{k-1,4} - B_{k,4})
    out[..., 1:] += 5.0 * quartic
    out[..., :5] -= 5.0 * quartic
    return out


@dataclass(frozen=True)
class SegmentedCurve:
    """A chain of quintic Bézier segments with linear extrapolation outside its domain.

    Parameters
    ----------
    x_points, y_points : (S, 6) control points of the S segments, in order of increasing x.
    x_start, x_end : the domain; outside it the curve is ``y_start + slope_start (x - x_start)``
        and ``y_end + slope_end (x - x_end)``.
    name : for messages.
    """

    x_points: np.ndarray
    y_points: np.ndarray
    x_start: float
    x_end: float
    y_start: float
    y_end: float
    slope_start: float
    slope_end: float
    name: str = ""

    def __post_init__(self):
        x, y = np.atleast_2d(self.x_points), np.atleast_2d(self.y_points)
        if x.shape != y.shape or x.shape[1] != 6:
            raise ValueError(f"curve {self.name!r}: control points must be (segments, 6)")
        if np.any(np.diff(x, axis=1) < 0) or np.any(np.diff(x[:, [0, 5]].ravel()) < 0):
            raise ValueError(f"curve {self.name!r}: control abscissae must not decrease")
        object.__setattr__(self, "x_points", x)
        object.__setattr__(self, "y_points", y)

    @classmethod
    def from_corners(cls, corners, *, start, end, name: str = "") -> SegmentedCurve:
        """A curve from a list of :func:`corner_control_points` arrays and its end conditions
        ``start`` / ``end`` = ``(x, y, slope)``."""
        pts = np.stack(corners)
        return cls(
            x_points=pts[:, 0],
            y_points=pts[:, 1],
            x_start=float(start[0]),
            x_end=float(end[0]),
            y_start=float(start[1]),
            y_end=float(end[1]),
            slope_start=float(start[2]),
            slope_end=float(end[2]),
            name=name,
        )

    @property
    def joins(self) -> np.ndarray:
        """Abscissae where consecutive segments meet."""
        return self.x_points[1:, 0]

    def _locate(self, x: np.ndarray):
        """Segment index and Bézier parameter of every abscissa inside the domain."""
        xs = self.x_points
        seg = np.clip(np.searchsorted(xs[:, 0], x, side="right") - 1, 0, len(xs) - 1)
        px = xs[seg]
        lo, hi = np.zeros_like(x), np.ones_like(x)
        for _ in range(60):  # bisection on the monotonic x(u): 2^-60
            mid = 0.5 * (lo + hi)
            left = np.einsum("...k,...k->...", _bernstein(mid), px) < x
            lo, hi = np.where(left, mid, lo), np.where(left, hi, mid)
        u = 0.5 * (lo + hi)
        for _ in range(2):  # Newton polish where the slope allows
            fx = np.einsum("...k,...k->...", _bernstein(u), px) - x
            dx = np.einsum("...k,...k->...", _bernstein_derivative(u), px)
            step = np.where(np.abs(dx) > 1e-12, fx / np.where(dx == 0, 1.0, dx), 0.0)
            u = np.clip(u - step, 0.0, 1.0)
        return seg, u

    def __call__(self, x):
        """Curve value at ``x`` (any shape)."""
        x = np.asarray(x, dtype=float)
        flat = x.ravel()
        out = np.empty_like(flat)
        below, above = flat < self.x_start, flat > self.x_end
        inside = ~(below | above)
        out[below] = self.y_start + self.slope_start * (flat[below] - self.x_start)
        out[above] = self.y_end + self.slope_end * (flat[above] - self.x_end)
        if inside.any():
            seg, u = self._locate(flat[inside])
            out[inside] = np.einsum("...k,...k->...", _bernstein(u), self.y_points[seg])
        return out.reshape(x.shape)

    def derivative(self, x):
        """Slope :math:`dy/dx` at ``x``."""
        x = np.asarray(x, dtype=float)
        flat = x.ravel()
        out = np.where(flat < self.x_start, self.slope_start, self.slope_end).astype(float)
        inside = (flat >= self.x_start) & (flat <= self.x_end)
        if inside.any():
            seg, u = self._locate(flat[inside])
            db = _bernstein_derivative(u)
            dy = np.einsum("...k,...k->...", db, self.y_points[seg])
            dx = np.einsum("...k,...k->...", db, self.x_points[seg])
            with np.errstate(divide="ignore", invalid="ignore"):
                out[inside] = dy / dx
        return out.reshape(x.shape)
