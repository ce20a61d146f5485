"""The not-a-knot spline that resamples kinematics, against scipy's CubicSpline."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from hipocp.opensim.resample import NotAKnotSpline


@pytest.mark.parametrize("n", [4, 5, 9, 1500])
def test_equals_scipy_cubic_spline_with_its_default_ends(n):
    rng = np.random.default_rng(n)
    step = 1.5 / (n - 1)  # sampled in time, unevenly (knots jittered by up to 30 % of a step)
    x = np.linspace(0.0, 1.5, n) + rng.uniform(-0.3, 0.3, n) * step
    y = rng.normal(size=(n, 7)).cumsum(axis=0)
    t = np.linspace(x[0] - 0.5 * step, x[-1] + 0.5 * step, 301)  # a little past both ends
    expected = CubicSpline(x, y, axis=0)(t)
    tol = 1e-12 * np.abs(expected).max()  # rounding: the two solve the same system differently
    np.testing.assert_allclose(NotAKnotSpline(x, y)(t), expected, rtol=0, atol=tol)
    np.testing.assert_allclose(NotAKnotSpline(x, y[:, 0])(t), expected[:, 0], rtol=0, atol=tol)


def test_a_cubic_is_reproduced_exactly():
    x = np.array([0.0, 0.3, 0.35, 1.0, 1.2, 2.0])
    cubic = 2.0 - x + 0.5 * x**2 - 0.25 * x**3
    t = np.linspace(0.0, 2.0, 41)
    np.testing.assert_allclose(NotAKnotSpline(x, cubic)(t), 2 - t + 0.5 * t**2 - 0.25 * t**3)


def test_bad_knots_are_refused():
    with pytest.raises(ValueError, match="at least 4 increasing knots"):
        NotAKnotSpline([0.0, 1.0, 2.0], [0.0, 1.0, 4.0])
    with pytest.raises(ValueError, match="strictly increasing"):
        NotAKnotSpline([0.0, 1.0, 1.0, 2.0], [0.0, 1.0, 1.0, 4.0])
