r"""The contact-only step of the uncoupled route: the head translation that carries a force.

Given the joint reaction :math:`F^*` of a rigid solve, find the translation :math:`u` with

.. math:: F_c(u) = F^*, \qquad |u_i| \le u_{max},

three equations in three unknowns. :math:`F_c` is the face sum of
:func:`~hipocp.contact.foundation.contact_state` (with the NLP's smooth positive part), and so is
its Jacobian, :math:`J = \partial F_c / \partial u = \sum_i A_i \, \partial (p_i n_i) / \partial u`,
built once as a function of the translation, thickness and aggregate modulus: for the linear
law on a spherical head the hand-written face sum of :mod:`hipocp.contact.facesum` (one pass
over the faces for both, the force :math:`(K/h)\,G(u)` scaling with the modulus over the mean
thickness), otherwise a CasADi Function of the automatic graph. The system
is solved by Newton's method in scaled units (translation in mm, force in body weights):

.. math:: J_k \, \Delta u_k = -(F_c(u_k) - F^*), \qquad u_{k+1} = \Pi(u_k + \alpha_k \Delta u_k),

with the step capped at a quarter of the translation bound, :math:`\Pi` the projection on the
box of bounds and :math:`\alpha_k` halved until the residual norm decreases (damped Newton). It
replaces an Ipopt solve of the same square system: the same root (to rounding), a few face-sum
evaluations instead of an interior-point run. A solve that does not converge says why
(:attr:`ContactSolve.reason`); the caller flags its instant.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from hipocp.buffers import NumpyFunction
from hipocp.contact import facesum
from hipocp.contact.foundation import Cartilage, contact_state


@dataclass(frozen=True)
class ContactSolve:
    """Outcome of one contact-only solve.

    ``translation_m`` is the last iterate (pelvis frame, m); ``residual_bw`` the largest
    component of :math:`F_c(u) - F^*` there (BW, smooth law); ``reason`` is empty on success.
    """

    translation_m: np.ndarray
    iterations: int
    success: bool
    reason: str
    residual_bw: float


@dataclass(frozen=True)
class ContactOnlySolver:
    """Damped Newton solve of :math:`F_c(u) = F^*`; build with :func:`contact_only_solver`.

    ``force_jacobian`` maps ``(u_mm, thickness_m, k_aggregate_pa)`` to the contact force on the
    head (BW) and its Jacobian (BW/mm). ``tol_bw`` is the residual at which a solve has
    converged; ``max_iter`` bounds the Newton iterations.
    """

    cartilage: Cartilage
    body_weight_n: float
    force_jacobian: Callable
    tol_bw: float = 1e-12
    max_iter: int = 50

    def __call__(
        self,
        force_n,
        *,
        start_m,
        bound_mm: float,
        thickness_m: float | None = None,
        k_aggregate_pa: float | None = None,
    ) -> ContactSolve:
        """The translation (m) whose contact force equals ``force_n`` (N, on the head).

        Parameters
        ----------
        force_n : the target force on the head, pelvis frame (N).
        start_m : the first iterate (m), e.g. the previous instant's translation.
        bound_mm : bound of each translation component (mm).
        thickness_m, k_aggregate_pa : the cartilage's values unless given.
        """
        cart = self.cartilage
        h = cart.thickness_m if thickness_m is None else thickness_m
        k = cart.aggregate_modulus_pa if k_aggregate_pa is None else k_aggregate_pa
        target = np.asarray(force_n, dtype=float) / self.body_weight_n
        lim = float(bound_mm)
        cap = 0.25 * lim
        u = np.clip(np.asarray(start_m, dtype=float) * 1e3, -lim, lim)

        def residual(v):
            f, jac = self.force_jacobian(v, h, k)
            return np.asarray(f).ravel() - target, np.asarray(jac)

        r, jac = residual(u)
        norm = np.linalg.norm(r)
        for it in range(self.max_iter + 1):
            if np.abs(r).max() <= self.tol_bw:
                return self._outcome(u, r, it, "")
            if it == self.max_iter:
                break
            try:
                step = np.linalg.solve(jac, -r)
            except np.linalg.LinAlgError:
                step = np.linalg.lstsq(jac, -r, rcond=None)[0]
            if not np.all(np.isfinite(step)):
                return self._outcome(u, r, it, "the contact Jacobian is singular (no contact?)")
            longest = np.abs(step).max()
            if longest > cap:
                step *= cap / longest
            alpha = 1.0
            while True:
                trial = np.clip(u + alpha * step, -lim, lim)
                r_trial, jac_trial = residual(trial)
                norm_trial = np.linalg.norm(r_trial)
                if norm_trial < norm:
                    break
                alpha *= 0.5
                if alpha < 1e-10:
                    at_bound = " at the translation bound" if np.any(np.abs(u) >= lim) else ""
                    return self._outcome(
                        u, r, it, f"no Newton step reduces the force residual{at_bound}"
                    )
            u, r, jac, norm = trial, r_trial, jac_trial, norm_trial
        return self._outcome(
            u,
            r,
            self.max_iter,
            f"no convergence to {self.tol_bw:g} BW in {self.max_iter} iterations",
        )

    def _outcome(self, u_mm, r, iterations: int, reason: str) -> ContactSolve:
        return ContactSolve(
            translation_m=u_mm * 1e-3,
            iterations=iterations,
            success=not reason,
            reason=reason,
            residual_bw=float(np.abs(r).max()),
        )


def contact_only_solver(
    cartilage: Cartilage, body_weight_n: float, *, tol_bw: float = 1e-12, max_iter: int = 50
) -> ContactOnlySolver:
    """Build the contact-only solver of ``cartilage`` once (its face sum and Jacobian)."""
    if facesum.supported(cartilage):
        fn = _HandWritten(NumpyFunction(facesum.contact_parts(cartilage)), body_weight_n)
    else:
        u_mm = ca.MX.sym("u_mm", 3)
        h, k = ca.MX.sym("thickness"), ca.MX.sym("k_aggregate")
        _, force, _ = contact_state(cartilage, u_mm * 1e-3, thickness=h, k_aggregate=k)
        force_bw = force / body_weight_n
        fn = ca.Function(
            "contact_force_jacobian",
            [u_mm, h, k],
            [force_bw, ca.jacobian(force_bw, u_mm)],
            ["u_mm", "thickness", "k_aggregate"],
            ["force_bw", "jacobian_bw_per_mm"],
        )
    return ContactOnlySolver(
        cartilage=cartilage,
        body_weight_n=float(body_weight_n),
        force_jacobian=fn,
        tol_bw=tol_bw,
        max_iter=max_iter,
    )


class _HandWritten:
    r"""The force (BW) and Jacobian (BW/mm) at ``(u_mm, thickness_m, k_aggregate_pa)`` from the
    hand-written face sum :math:`G(u)` of :func:`hipocp.contact.facesum.contact_parts`: the
    linear law's force is :math:`(K/h)\,G(u)` (every local thickness scaled with the mean)."""

    def __init__(self, parts: NumpyFunction, body_weight_n: float):
        self._parts, self._bw = parts, float(body_weight_n)
        self._lam = np.zeros(3)

    def __call__(self, u_mm, thickness_m, k_aggregate_pa):
        out = self._parts(np.asarray(u_mm, dtype=float) * 1e-3, self._lam)
        scale = float(k_aggregate_pa) / float(thickness_m) / self._bw
        return scale * out["g"], (scale * 1e-3) * out["jac"].reshape(3, 3, order="F")
