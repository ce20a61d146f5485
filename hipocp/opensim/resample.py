r"""Cubic spline of sampled coordinates with not-a-knot ends, for resampling kinematics.

The same spline as :class:`scipy.interpolate.CubicSpline` with its default end conditions
(equal to it to rounding, ``tests/test_resample.py``), written here because importing
``scipy.interpolate`` costs about a third of a second, a sixth of a whole OpenSim-trial run.
With knots :math:`x_0 < \dots < x_{n-1}`, steps :math:`h_i = x_{i+1} - x_i` and secant slopes
:math:`\delta_i = (y_{i+1} - y_i) / h_i`, the knot slopes :math:`s_i` solve the tridiagonal
system of continuous second derivatives,

.. math:: h_i s_{i-1} + 2 (h_{i-1} + h_i) s_i + h_{i-1} s_{i+1}
          = 3 (h_i \delta_{i-1} + h_{i-1} \delta_i), \qquad 0 < i < n - 1,

closed by continuous third derivatives at :math:`x_1` and :math:`x_{n-2}` (not-a-knot), and
each piece is the cubic Hermite interpolant of its end values and slopes.
"""

from __future__ import annotations

import numpy as np


class NotAKnotSpline:
    """``f(t)`` of samples ``y`` (``(n,)`` or ``(n, m)``) at increasing ``x``, ``n >= 4``.

    Outside ``[x[0], x[-1]]`` the end pieces are extrapolated, as scipy does.
    """

    def __init__(self, x, y):
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.ndim != 1 or len(x) < 4 or y.shape[0] != len(x):
            raise ValueError(
                f"a not-a-knot spline needs at least 4 increasing knots and one row of values "
                f"per knot; got {x.shape} knots and values of shape {y.shape}"
            )
        h = np.diff(x)
        if not np.all(h > 0):
            raise ValueError("spline knots must be strictly increasing")
        self.x, self.y = x, y
        self.slopes = _knot_slopes(x, y.reshape(len(x), -1)).reshape(y.shape)

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        x, y, s = self.x, self.y, self.slopes
        i = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)
        h = x[i + 1] - x[i]
        u = (t - x[i]) / h
        shape = t.shape + (1,) * (y.ndim - 1)
        u, h = u.reshape(shape), h.reshape(shape)
        h00 = (1 + 2 * u) * (1 - u) ** 2
        h10 = u * (1 - u) ** 2
        h01 = u**2 * (3 - 2 * u)
        h11 = u**2 * (u - 1)
        return h00 * y[i] + h10 * h * s[i] + h01 * y[i + 1] + h11 * h * s[i + 1]


def _knot_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Knot slopes (n, m) of the not-a-knot spline, by the Thomas algorithm."""
    n = len(x)
    h = np.diff(x)
    delta = np.diff(y, axis=0) / h[:, None]
    lower, diag, upper = np.zeros(n), np.zeros(n), np.zeros(n)
    rhs = np.zeros_like(y)
    lower[1:-1], diag[1:-1], upper[1:-1] = h[1:], 2 * (h[:-1] + h[1:]), h[:-1]
    rhs[1:-1] = 3 * (h[1:, None] * delta[:-1] + h[:-1, None] * delta[1:])
    d0, d1 = x[2] - x[0], x[-1] - x[-3]
    diag[0], upper[0] = h[1], d0
    rhs[0] = ((h[0] + 2 * d0) * h[1] * delta[0] + h[0] ** 2 * delta[1]) / d0
    lower[-1], diag[-1] = d1, h[-2]
    rhs[-1] = (h[-1] ** 2 * delta[-2] + (2 * d1 + h[-1]) * h[-2] * delta[-1]) / d1
    # forward elimination, then back substitution
    c, d = np.zeros(n), np.zeros_like(y)
    c[0], d[0] = upper[0] / diag[0], rhs[0] / diag[0]
    for k in range(1, n):
        denom = diag[k] - lower[k] * c[k - 1]
        c[k] = upper[k] / denom
        d[k] = (rhs[k] - lower[k] * d[k - 1]) / denom
    s = np.zeros_like(y)
    s[-1] = d[-1]
    for k in range(n - 2, -1, -1):
        s[k] = d[k] - c[k] * s[k + 1]
    return s
