"""The OpenSim functions of one coordinate used in ``.osim`` models.

Constant, LinearFunction, PolynomialFunction, PiecewiseLinearFunction, SimmSpline,
NaturalCubicSpline and MultiplierFunction, as frozen callables ``f(x) -> float``. Each has an
``is_constant`` property. :data:`FUNCTION_TYPES` lists the OpenSim class names supported.
Re-exported by :mod:`hipocp.opensim.kinematics`.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Constant:
    """``f(x) = value``."""

    value: float

    def __call__(self, x: float) -> float:
        return self.value

    def values(self, x: np.ndarray) -> np.ndarray:
        """Vectorised (complex-step safe) evaluation."""
        return np.full_like(x, self.value)

    @property
    def is_constant(self) -> bool:
        return True


@dataclass(frozen=True)
class LinearFunction:
    """``f(x) = slope x + intercept`` (OpenSim ``coefficients = slope intercept``)."""

    slope: float
    intercept: float

    def __call__(self, x: float) -> float:
        return self.slope * x + self.intercept

    def values(self, x: np.ndarray) -> np.ndarray:
        """Vectorised (complex-step safe) evaluation."""
        return self.slope * x + self.intercept

    @property
    def is_constant(self) -> bool:
        return self.slope == 0.0


@dataclass(frozen=True)
class PolynomialFunction:
    """``f(x) = c0 x^n + c1 x^(n-1) + ... + cn``: coefficients from the highest power down."""

    coefficients: tuple[float, ...]

    def __call__(self, x: float) -> float:
        value = 0.0
        for c in self.coefficients:
            value = value * x + c
        return value

    def values(self, x: np.ndarray) -> np.ndarray:
        """Vectorised (complex-step safe) evaluation."""
        value = np.zeros_like(x)
        for c in self.coefficients:
            value = value * x + c
        return value

    @property
    def is_constant(self) -> bool:
        return all(c == 0.0 for c in self.coefficients[:-1])


def _check_knots(kind: str, x: tuple[float, ...], y: tuple[float, ...], need: int) -> None:
    if len(x) != len(y):
        raise ValueError(f"{kind}: {len(x)} x values but {len(y)} y values")
    if len(x) < need:
        raise ValueError(f"{kind}: needs at least {need} points, got {len(x)}")
    if any(b <= a for a, b in zip(x, x[1:], strict=False)):
        raise ValueError(f"{kind}: x values must be strictly increasing, got {x}")
    if not all(math.isfinite(v) for v in x + y):
        raise ValueError(f"{kind}: x and y values must be finite")


@dataclass(frozen=True)
class PiecewiseLinearFunction:
    """Linear interpolation through ``(x, y)``, extrapolated with the end segments' slopes."""

    x: tuple[float, ...]
    y: tuple[float, ...]

    def __post_init__(self):
        object.__setattr__(self, "x", tuple(float(v) for v in self.x))
        object.__setattr__(self, "y", tuple(float(v) for v in self.y))
        _check_knots("PiecewiseLinearFunction", self.x, self.y, 2)

    def __call__(self, x: float) -> float:
        xs, ys = self.x, self.y
        k = min(max(bisect.bisect_right(xs, x) - 1, 0), len(xs) - 2)
        return ys[k] + (x - xs[k]) * (ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k])

    def values(self, x: np.ndarray) -> np.ndarray:
        """Vectorised (complex-step safe) evaluation; the piece is chosen by the real part."""
        xs, ys = np.array(self.x), np.array(self.y)
        k = np.clip(np.searchsorted(xs, np.real(x), side="right") - 1, 0, len(xs) - 2)
        slope = np.diff(ys) / np.diff(xs)
        return ys[k] + (x - xs[k]) * slope[k]

    @property
    def is_constant(self) -> bool:
        return len(set(self.y)) == 1


def _cubic_pieces(x, y, natural: bool) -> tuple[tuple[float, ...], ...]:
    """Coefficients ``b, c, d`` of ``y_k + b_k t + c_k t^2 + d_k t^3`` (``t = x - x_k``).

    ``natural``: zero second derivative at both ends. Otherwise the end conditions of OpenSim's
    SimmSpline (Forsythe, Malcolm and Moler): the third derivative at each end equals that of
    the cubic through the four end points (three points: a parabola, two: a line).
    """
    n = len(x)
    h = np.diff(x)
    delta = np.diff(y) / h
    if n == 2:
        return (float(delta[0]),) * 2, (0.0, 0.0), (0.0, 0.0)
    # sigma_i = S''(x_i) / 6
    a = np.zeros((n, n))
    r = np.zeros(n)
    for i in range(1, n - 1):
        a[i, i - 1 : i + 2] = h[i - 1], 2.0 * (h[i - 1] + h[i]), h[i]
        r[i] = delta[i] - delta[i - 1]
    if natural:
        a[0, 0] = a[-1, -1] = 1.0
    else:
        a[0, :2] = -h[0], h[0]
        a[-1, -2:] = h[-1], -h[-1]
        if n > 3:
            d3_start = ((delta[2] - delta[1]) / (x[3] - x[1]) - r[1] / (x[2] - x[0])) / (
                x[3] - x[0]
            )
            d3_end = (
                r[n - 2] / (x[n - 1] - x[n - 3])
                - (delta[n - 3] - delta[n - 4]) / (x[n - 2] - x[n - 4])
            ) / (x[n - 1] - x[n - 4])
            r[0] = h[0] ** 2 * d3_start
            r[-1] = -(h[-1] ** 2) * d3_end
    sigma = np.linalg.solve(a, r)
    b = np.empty(n)
    b[:-1] = delta - h * (sigma[1:] + 2.0 * sigma[:-1])
    b[-1] = delta[-1] + h[-1] * (sigma[-2] + 2.0 * sigma[-1])
    c = 3.0 * sigma
    d = np.append(np.diff(sigma) / h, 0.0)
    return tuple(b.tolist()), tuple(c.tolist()), tuple(d.tolist())


@dataclass(frozen=True)
class _CubicSpline:
    x: tuple[float, ...]
    y: tuple[float, ...]
    _natural = False
    _coefficients: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "x", tuple(float(v) for v in self.x))
        object.__setattr__(self, "y", tuple(float(v) for v in self.y))
        _check_knots(type(self).__name__, self.x, self.y, 2)
        coefficients = _cubic_pieces(np.array(self.x), np.array(self.y), self._natural)
        object.__setattr__(self, "_coefficients", coefficients)

    def __call__(self, x: float) -> float:
        xs, ys = self.x, self.y
        b, c, d = self._coefficients
        if x <= xs[0]:
            return ys[0] + (x - xs[0]) * b[0]
        if x >= xs[-1]:
            return ys[-1] + (x - xs[-1]) * b[-1]
        k = bisect.bisect_right(xs, x) - 1
        t = x - xs[k]
        return ys[k] + t * (b[k] + t * (c[k] + t * d[k]))

    def values(self, x: np.ndarray) -> np.ndarray:
        """Vectorised (complex-step safe) evaluation; the piece is chosen by the real part.

        Outside the knots the end tangents continue, as in :meth:`__call__`.
        """
        xs, ys = np.array(self.x), np.array(self.y)
        b, c, d = (np.array(v) for v in self._coefficients)
        xr = np.real(x)
        k = np.clip(np.searchsorted(xs, xr, side="right") - 1, 0, len(xs) - 1)
        t = x - xs[k]
        inside = ys[k] + t * (b[k] + t * (c[k] + t * d[k]))
        below = ys[0] + (x - xs[0]) * b[0]
        above = ys[-1] + (x - xs[-1]) * b[-1]
        return np.where(xr <= xs[0], below, np.where(xr >= xs[-1], above, inside))

    @property
    def is_constant(self) -> bool:
        return len(set(self.y)) == 1


@dataclass(frozen=True)
class SimmSpline(_CubicSpline):
    """OpenSim's SimmSpline: interpolating cubic spline with Forsythe-Malcolm-Moler ends.

    The third derivative at each end matches the cubic through the four end points (so a cubic
    is reproduced exactly); outside ``[x0, xn]`` the spline continues along its end tangent.
    """


@dataclass(frozen=True)
class NaturalCubicSpline(_CubicSpline):
    """Interpolating cubic spline with zero end curvature, continued along its end tangents."""

    _natural = True


@dataclass(frozen=True)
class MultiplierFunction:
    """``f(x) = scale g(x)``."""

    function: OsimFunction
    scale: float

    def __call__(self, x: float) -> float:
        return self.scale * self.function(x)

    def values(self, x: np.ndarray) -> np.ndarray:
        """Vectorised (complex-step safe) evaluation."""
        return self.scale * self.function.values(x)

    @property
    def is_constant(self) -> bool:
        return self.scale == 0.0 or self.function.is_constant


OsimFunction = (
    Constant
    | LinearFunction
    | PolynomialFunction
    | PiecewiseLinearFunction
    | SimmSpline
    | NaturalCubicSpline
    | MultiplierFunction
)
FUNCTION_TYPES = (
    "Constant",
    "LinearFunction",
    "PolynomialFunction",
    "PiecewiseLinearFunction",
    "SimmSpline",
    "NaturalCubicSpline",
    "MultiplierFunction",
)
