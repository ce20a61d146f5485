r"""A primal-dual active-set Newton method for an NLP with equality constraints and simple bounds.

The warm-started instants of the coupled NLP (``docs/formulation.md``, section 8) solve

.. math::

    \min_x f(x) \quad \text{s.t.} \quad g(x) = b, \quad l \le x \le h

from the previous instant's primal-dual solution, a few Newton steps away. Ipopt needs about six
barrier iterations per instant there, each with its own set-up; this method takes the
semismooth Newton steps of the KKT conditions (the primal-dual active-set method of
Hintermüller, Ito & Kunisch 2002, SIAM J Optim 13:865-888, applied to the NLP's Lagrangian):
with the bound multipliers :math:`z` (CasADi's ``lam_x``: positive at an upper bound, negative
at a lower one) and :math:`c > 0`, the bounds predicted active are

.. math::

    A^+ = \{i : z_i + c (x_i - h_i) > 0\}, \qquad A^- = \{i : z_i + c (x_i - l_i) < 0\},

those variables are set to their bounds, the others' multipliers to zero, and the Newton step of
:math:`\nabla f + J^T \lambda + z = 0`, :math:`g = b` on the free variables :math:`I` solves

.. math::

    \begin{pmatrix} H_{II} & J_I^T \\ J_I & 0 \end{pmatrix}
    \begin{pmatrix} \Delta x_I \\ \lambda^+ \end{pmatrix} =
    -\begin{pmatrix} \nabla f_I + H_{IA} \Delta x_A \\ g - b + J_A \Delta x_A \end{pmatrix},
    \qquad z^+_A = -(\nabla f + H \Delta x + J^T \lambda^+)_A,

with :math:`H` the Hessian of the Lagrangian and :math:`J` the constraint Jacobian at the
current point. It stops when a point's active set is the one predicted at the point before,
its multipliers have the signs of their bounds, every free variable lies within its bounds and
the stationarity and constraint residuals are below the tolerances; it gives up (and the
caller hands the instant to Ipopt) on a singular step, a non-finite value or after
``max_iter`` steps. At the solution the active set is exact (a force at zero is zero, not
Ipopt's barrier distance from it), so the solution agrees with Ipopt's to Ipopt's tolerance
(``docs/speed.md``).
"""

from __future__ import annotations

import ctypes
import glob
import hashlib
import os
from collections import OrderedDict
from contextlib import contextmanager
from dataclasses import dataclass

import casadi as ca
import numpy as np

from hipocp.buffers import NumpyFunction


def kkt_function(
    x, p, f, g, lam, *, placeholders=(), values=(), extra_jacobian=None, extra_hessian=None
) -> KKTFunction:
    r"""The gradient, constraints, Jacobian and Hessian of the Lagrangian :math:`f + \lambda^T
    g` (CasADi expressions of the symbols ``x`` and ``p``; ``lam`` the multipliers' symbol)
    as one Function of ``(x, p, lam)``.

    ``g`` may hold ``placeholders``, symbols for terms whose values are ``values`` and whose
    derivatives are written by hand: the automatic derivatives are taken with the placeholders
    held fixed, ``extra_jacobian`` and ``extra_hessian`` (matrices, n_g x n_x and n_x x n_x, the
    Hessian whole) are added to them, and the values replace the placeholders everywhere.
    """
    placeholders, values = list(placeholders), list(values)
    grad, g, jac, hess = _automatic_parts(x, p, f, g, lam, placeholders)
    if placeholders:
        grad, g, jac, hess = ca.substitute([grad, g, jac, hess], placeholders, values)
    if extra_jacobian is not None:
        jac = jac + extra_jacobian
    if extra_hessian is not None:
        hess = hess + ca.triu(extra_hessian)
    flat = ca.vertcat(grad, g, ca.vec(jac.nz[:]), ca.vec(hess.nz[:]))
    fn = ca.Function("kkt_parts", [x, p, lam], [flat])
    jr, jc = jac.sparsity().get_triplet()
    hr, hc = hess.sparsity().get_triplet()
    return KKTFunction(
        fn=fn,
        n_x=int(x.numel()),
        n_g=int(g.numel()),
        jac_index=(np.asarray(jr, dtype=int), np.asarray(jc, dtype=int)),
        hess_index=(np.asarray(hr, dtype=int), np.asarray(hc, dtype=int)),
    )


_DERIVATIVES: OrderedDict[str, ca.Function] = OrderedDict()
"""Scalar derivative Functions by a digest of the graph they differentiate (a few recent ones:
a study builds an NLP per sampled cartilage, whose equilibrium graph is the same)."""


def _automatic_parts(x, p, f, g, lam, placeholders):
    """Gradient, constraints, Jacobian and upper triangle of the Hessian of the Lagrangian by
    CasADi's automatic derivatives.

    An MX graph is expanded to scalar operations where it can be, and differentiated as such:
    the derivatives are an SX Function called from the MX graph (a few thousand operations
    for the default's loads, ligaments and objective once the muscle lines and the contact are
    placeholders: :mod:`hipocp.coupled_kkt`; 55 000 with the muscle lines in it, evaluated in
    0.18 ms, against about 0.3 ms for the MX derivatives of their matrix operations). The
    Function is kept for the next graph of the same digest (the serialised MX graph: every
    constant in it)."""
    if not isinstance(x, ca.MX):
        return _plain_parts(x, f, g, lam)
    inputs = [x, p, *placeholders]
    base = ca.Function("kkt_base", inputs, [f, g])
    key = hashlib.sha1(base.serialize().encode()).hexdigest()
    fn = _DERIVATIVES.get(key)
    if fn is None:
        try:
            base = base.expand()
        except RuntimeError:  # an operation without a scalar form: keep the MX graph
            return _plain_parts(x, f, g, lam)
        sx = [ca.SX.sym(f"in{i}", a.sparsity()) for i, a in enumerate(inputs)]
        sx_lam = ca.SX.sym("lam_g", lam.sparsity())
        fs, gs = base(*sx)
        fn = ca.Function("kkt_automatic", [*sx, sx_lam], _plain_parts(sx[0], fs, gs, sx_lam))
        _DERIVATIVES[key] = fn
        while len(_DERIVATIVES) > 8:
            _DERIVATIVES.popitem(last=False)
    return fn(*inputs, lam)


def _plain_parts(x, f, g, lam):
    jac = ca.jacobian(g, x)
    hess = ca.triu(ca.hessian(f + ca.dot(lam, g), x)[0])
    return ca.gradient(f, x), g, jac, hess


@dataclass(frozen=True)
class KKTFunction:
    """A Function of ``(x, p, lam_g)`` giving ``[grad f; g; nonzeros of J; nonzeros of
    triu(H)]`` in one vector, and the positions of the nonzeros."""

    fn: ca.Function
    n_x: int
    n_g: int
    jac_index: tuple[np.ndarray, np.ndarray]
    hess_index: tuple[np.ndarray, np.ndarray]

    def __post_init__(self):
        object.__setattr__(self, "_numpy", NumpyFunction(self.fn))

    def __call__(self, x, p, lam):
        """Dense ``(grad_f, g, J, H)`` at a point (numpy), through the Function's buffers (an
        NLP with thousands of parameters costs no conversion)."""
        v = self._numpy(x, p, lam)[self.fn.name_out(0)]
        n, m = self.n_x, self.n_g
        jac = np.zeros((m, n))
        jac[self.jac_index] = v[n + m : n + m + len(self.jac_index[0])]
        hess = np.zeros((n, n))
        hv = v[n + m + len(self.jac_index[0]) :]
        hess[self.hess_index] = hv
        hess[self.hess_index[::-1]] = hv
        return v[:n], v[n : n + m], jac, hess


@dataclass(frozen=True)
class NewtonResult:
    """The end point of :func:`active_set_newton` and how it ended."""

    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    g: np.ndarray
    success: bool
    iterations: int
    status: str


def active_set_newton(
    kkt: KKTFunction,
    p: np.ndarray,
    start: tuple[np.ndarray, np.ndarray, np.ndarray],
    *,
    lbx: np.ndarray,
    ubx: np.ndarray,
    b: np.ndarray,
    tol: float,
    constr_tol: float,
    c: float = 1.0,
    max_iter: int = 12,
) -> NewtonResult:
    """Solve ``min f(x) s.t. g(x) = b, lbx <= x <= ubx`` by primal-dual active-set Newton
    steps from ``start = (x, lam_x, lam_g)`` (module docstring).

    ``tol`` bounds the stationarity residual ``|grad f + J' lam_g + lam_x|`` and
    ``constr_tol`` the constraint residual ``|g - b|`` (max norms, in the NLP's scaled units).
    ``iterations`` counts the Newton steps taken.
    """
    with _one_blas_thread():
        return _newton(kkt, p, start, lbx, ubx, b, tol, constr_tol, c, max_iter)


def _newton(kkt, p, start, lbx, ubx, b, tol, constr_tol, c, max_iter) -> NewtonResult:
    x, z, lam = (np.array(a, dtype=float).ravel() for a in start)
    n, m = len(x), len(b)
    lower, upper = np.isfinite(lbx), np.isfinite(ubx)
    predicted = None
    for it in range(max_iter + 1):
        grad, g, jac, hess = kkt(x, p, lam)
        r = g - b
        if not (np.isfinite(grad).all() and np.isfinite(hess).all()):
            return NewtonResult(x, z, lam, g, False, it, "non-finite derivatives")
        up = upper & (z + c * (x - ubx) > 0)
        lo = lower & (z + c * (x - lbx) < 0)
        active = up | lo
        free = np.flatnonzero(~active)
        if predicted is not None and np.array_equal(active, predicted):
            stationarity = np.abs(grad + jac.T @ lam + z).max()
            xf = x[free]
            inside = (xf >= lbx[free]).all() and (xf <= ubx[free]).all()
            if stationarity <= tol and np.abs(r).max() <= constr_tol and inside:
                return NewtonResult(x, z, lam, g, True, it, "converged")
        if it == max_iter:
            break
        predicted = active
        dx = np.zeros(n)
        dx[up] = ubx[up] - x[up]
        dx[lo] = lbx[lo] - x[lo]
        n_free = len(free)
        jac_free = jac.take(free, axis=1)
        kkt_matrix = np.zeros((n_free + m, n_free + m))
        kkt_matrix[:n_free, :n_free] = hess.take(free, axis=0).take(free, axis=1)
        kkt_matrix[:n_free, n_free:] = jac_free.T
        kkt_matrix[n_free:, :n_free] = jac_free
        rhs = np.empty(n_free + m)  # dx is zero on the free variables here
        rhs[:n_free] = -(grad + hess @ dx)[free]
        rhs[n_free:] = -(r + jac @ dx)
        try:
            step = np.linalg.solve(kkt_matrix, rhs)
        except np.linalg.LinAlgError:
            return NewtonResult(x, z, lam, g, False, it, "singular Newton system")
        if not np.isfinite(step).all():
            return NewtonResult(x, z, lam, g, False, it, "non-finite Newton step")
        dx[free] = step[:n_free]
        lam = step[n_free:]
        z = np.where(active, -(grad + hess @ dx + jac.T @ lam), 0.0)
        x = x + dx
        x[up], x[lo] = ubx[up], lbx[lo]  # exactly at the bounds
    return NewtonResult(x, z, lam, g, False, max_iter, f"no convergence in {max_iter} steps")


def _numpy_openblas():
    """The thread-count getter and setter of the OpenBLAS that numpy's wheels bundle, or None
    (another BLAS, another platform's file names)."""
    folder = os.path.dirname(os.path.dirname(np.__file__))
    for path in glob.glob(os.path.join(folder, "numpy.libs", "lib*openblas*.so*")):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix, suffix in (("scipy_openblas_", "64_"), ("openblas_", "64_"), ("openblas_", "")):
            get = getattr(lib, f"{prefix}get_num_threads{suffix}", None)
            put = getattr(lib, f"{prefix}set_num_threads{suffix}", None)
            if get is not None and put is not None:
                get.restype, put.argtypes = ctypes.c_int, [ctypes.c_int]
                return get, put
    return None


_OPENBLAS = _numpy_openblas()


@contextmanager
def _one_blas_thread():
    """numpy's BLAS on one thread for a while: the Newton steps' matrices (about 140 rows) are
    too small for threads, whose start and waiting made a dense solve 3 to 4 times slower
    (0.44 against 0.13 ms at 140 rows, 2.6 against 0.6 ms at 237, on two busy cores)."""
    if _OPENBLAS is None:
        yield
        return
    get, put = _OPENBLAS
    threads = get()
    if threads <= 1:
        yield
        return
    put(1)
    try:
        yield
    finally:
        put(threads)
