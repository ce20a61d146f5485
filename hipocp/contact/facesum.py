r"""The contact force as a CasADi Function with hand-written first and second derivatives.

For the linear law and a spherical head (every face's local centre at the head centre) the
force of :func:`hipocp.contact.foundation.contact_state` on the head is

.. math::

    F(u) = \frac{K}{h}\, G(u), \qquad
    G(u) = -\sum_i c_i\, q(d_i)\, e_i, \qquad
    d_i = o_i - \kappa_i \rho_i, \quad \rho_i = |w_i - u|, \quad e_i = (w_i - u) / \rho_i,

with :math:`w_i = x_i - c_0`, :math:`o_i = \kappa_i |w_i| - g_i`, :math:`c_i = A_i \kappa_i /
r_i` (:math:`r_i` the local thickness over the mean, 1 for a uniform layer), :math:`q` the
smooth positive part of width :math:`\varepsilon` (:func:`hipocp.vocab.smooth_pos`), :math:`K`
the aggregate modulus and :math:`h` the mean thickness. With :math:`\partial \rho_i / \partial u =
-e_i`, :math:`\partial d_i / \partial u = \kappa_i e_i` and :math:`\partial e_i / \partial u =
-(I - e_i e_i^T) / \rho_i`, the Jacobian is a sum of rank-one terms over the faces,

.. math::

    \frac{\partial G}{\partial u} = \Big(\sum_i \alpha_i\Big) I - \sum_i \beta_i e_i e_i^T,
    \qquad \alpha_i = c_i q_i / \rho_i, \quad \beta_i = c_i \kappa_i q'_i + \alpha_i,

and its derivative the symmetric third-order tensor

.. math::

    \frac{\partial^2 G_a}{\partial u_b \partial u_c} = \delta_{ab} v_c + \delta_{ac} v_b +
    \delta_{bc} v_a - \sum_i \mu_i e_{ia} e_{ib} e_{ic}, \qquad
    v = \sum_i \frac{\beta_i}{\rho_i} e_i, \quad
    \mu_i = c_i \kappa_i^2 q''_i + 3 \beta_i / \rho_i .

Each is a handful of vector operations over the faces and one (3 x F)(F x k) product, where
CasADi's automatic derivatives of the same graph sweep it forwards and backwards once per
direction. :func:`contact_force_function` gives :math:`G` with these as its custom Jacobian and
the Jacobian's custom Jacobian, which is what the NLP's constraint Jacobian and Hessian of the
Lagrangian are made of (``docs/speed.md``).

A Newton step needs the tensor only contracted with the multipliers :math:`\lambda` of the
three force equations,

.. math::

    \sum_a \lambda_a \frac{\partial^2 G_a}{\partial u \partial u} = \lambda v^T + v \lambda^T
        + (\lambda \cdot v) I - \sum_i \mu_i (\lambda \cdot e_i) e_i e_i^T,

six sums over the faces instead of ten: :func:`contact_parts` gives it with :math:`G` and its
Jacobian from one evaluation of the face geometry (:mod:`hipocp.newton`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from hipocp.contact.foundation import Cartilage


def supported(cartilage: Cartilage) -> bool:
    """Whether the force of ``cartilage`` has the hand-written derivatives: the linear law and a
    spherical head (no contact moment)."""
    return cartilage.law == "linear" and cartilage.spherical


def _faces(cartilage: Cartilage):
    w0 = cartilage.face_x_m - cartilage.face_centres_m  # (F, 3)
    rho0 = np.linalg.norm(w0, axis=1)
    kappa = cartilage.face_kappa
    offset = kappa * rho0 - cartilage.face_gap_m
    c = cartilage.mesh.areas_m2 * kappa
    if cartilage.face_thickness_m is not None:  # relative local thickness (1 when uniform)
        c = c / (cartilage.face_h_m / cartilage.thickness_m)
    return w0.T.copy(), offset, kappa, c


def contact_force_function(cartilage: Cartilage, *, name: str = "contact_g") -> ca.Function:
    r""":math:`G(u)` (N m per Pa) as a CasADi Function of the head translation ``u`` (m,
    3 x 1), with hand-written first and second derivatives.

    The contact force is ``K / h * G(u)`` for the aggregate modulus ``K`` and the mean
    thickness ``h``; the local thicknesses keep their ratios to the mean.

    Raises
    ------
    ValueError
        If the cartilage has the log law or a non-spherical head (:func:`supported`).
    """
    if not supported(cartilage):
        raise ValueError(
            f"cartilage {cartilage.name!r}: hand-written contact derivatives need the linear "
            f"law and a spherical head (law {cartilage.law!r}, spherical {cartilage.spherical})"
        )
    w0, offset, kappa, c = _faces(cartilage)
    eps2 = float(cartilage.smoothing_m) ** 2
    OFF, KAP, C = ca.DM(offset).T, ca.DM(kappa).T, ca.DM(c).T
    rows0 = [ca.DM(w0[a]).T for a in range(3)]  # 1 x F each

    def parts(u):
        """Per-face rows: x_i - c_i - u by component, rho, and q, q', q'' of the penetration."""
        rel = [rows0[a] - u[a] for a in range(3)]
        rho = ca.sqrt(rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2)
        d = OFF - KAP * rho
        root = ca.sqrt(d**2 + eps2)
        return rel, rho, d, root

    def jacobian_weights(rho, d, root):
        q = 0.5 * (d + root)
        alpha = C * q / rho
        beta = C * KAP * 0.5 * (1 + d / root) + alpha
        return q, alpha, beta

    u = ca.MX.sym("u", 3)
    rel, rho, d, root = parts(u)
    weight = -C * 0.5 * (d + root) / rho
    g_expr = ca.vertcat(*[ca.sum2(weight * rel[a]) for a in range(3)])

    def symmetric(values):
        """A 3 x 3 matrix from its entries (a, b), a <= b."""
        return ca.blockcat([[values[min(a, b), max(a, b)] for b in range(3)] for a in range(3)])

    # the Jacobian, (sum alpha) I - sum beta e e'
    uj, gj = ca.MX.sym("u", 3), ca.MX.sym("out_g", 3)
    rel, rho, d, root = parts(uj)
    _, alpha, beta = jacobian_weights(rho, d, root)
    b2 = beta / rho**2
    pair = {(a, b): ca.sum2(b2 * rel[a] * rel[b]) for a in range(3) for b in range(a, 3)}
    jac_expr = ca.sum2(alpha) * ca.MX.eye(3) - symmetric(pair)

    # the Jacobian's Jacobian: row a + 3 b, column c holds d J_ab / d u_c
    uh, gh, jh = ca.MX.sym("u", 3), ca.MX.sym("out_g", 3), ca.MX.sym("out_jac", 3, 3)
    rel, rho, d, root = parts(uh)
    _, alpha, beta = jacobian_weights(rho, d, root)
    v = [ca.sum2(beta / rho**2 * rel[a]) for a in range(3)]
    q2 = 0.5 * eps2 / root**3
    mu = (C * KAP**2 * q2 + 3 * beta / rho) / rho**3
    pairs = {(a, b): mu * rel[a] * rel[b] for a in range(3) for b in range(a, 3)}
    cubic = {}
    for a in range(3):
        for b in range(a, 3):
            for k in range(b, 3):
                cubic[a, b, k] = ca.sum2(pairs[a, b] * rel[k])
    rows = []
    for b in range(3):
        for a in range(3):
            row = []
            for k in range(3):
                entry = (v[k] if a == b else 0) + (v[b] if a == k else 0)
                entry = entry + (v[a] if b == k else 0) - cubic[tuple(sorted((a, b, k)))]
                row.append(entry)
            rows.append(ca.horzcat(*row))
    tensor = ca.vertcat(*rows)

    opts = {"jac_penalty": 0}
    hess = ca.Function(f"jac_jac_{name}", [uh, gh, jh], [tensor, ca.MX.zeros(9, 3)])
    jac = ca.Function(f"jac_{name}", [uj, gj], [jac_expr], opts | {"custom_jacobian": hess})
    return ca.Function(name, [u], [g_expr], opts | {"custom_jacobian": jac})


def contact_parts(cartilage: Cartilage, *, name: str = "contact_parts") -> ca.Function:
    r""":math:`G(u)`, its Jacobian and the Hessian of :math:`\lambda^T G(u)` as one CasADi
    Function of ``u`` (m, 3 x 1) and ``lam`` (3 x 1), from one evaluation of the faces.

    The same numbers as :func:`contact_force_function`'s output, custom Jacobian and tensor
    contracted with ``lam``, to rounding (``tests/test_facesum.py``).

    Raises
    ------
    ValueError
        If the cartilage has the log law or a non-spherical head (:func:`supported`).
    """
    if not supported(cartilage):
        raise ValueError(
            f"cartilage {cartilage.name!r}: hand-written contact derivatives need the linear "
            f"law and a spherical head (law {cartilage.law!r}, spherical {cartilage.spherical})"
        )
    w0, offset, kappa, c = _faces(cartilage)
    eps2 = float(cartilage.smoothing_m) ** 2
    OFF, KAP, C = ca.DM(offset).T, ca.DM(kappa).T, ca.DM(c).T
    u, lam = ca.MX.sym("u", 3), ca.MX.sym("lam", 3)
    rel = [ca.DM(w0[a]).T - u[a] for a in range(3)]  # 1 x F each
    rho = ca.sqrt(rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2)
    d = OFF - KAP * rho
    root = ca.sqrt(d**2 + eps2)
    q = 0.5 * (d + root)
    alpha = C * q / rho
    beta = C * KAP * 0.5 * (1 + d / root) + alpha
    g = ca.vertcat(*[-ca.sum2(alpha * rel[a]) for a in range(3)])
    b2 = beta / rho**2
    vrow = [b2 * rel[a] for a in range(3)]
    v = ca.vertcat(*[ca.sum2(vrow[a]) for a in range(3)])
    mu = (C * KAP**2 * (0.5 * eps2 / root**3) + 3 * beta / rho) / rho**3
    lam_e = lam[0] * rel[0] + lam[1] * rel[1] + lam[2] * rel[2]
    w = mu * lam_e
    entries = {}
    for a in range(3):
        for b in range(a, 3):
            entries[a, b] = (ca.sum2(vrow[a] * rel[b]), ca.sum2(w * rel[a] * rel[b]))
    sum_alpha = ca.sum2(alpha)
    jac = ca.blockcat(
        [
            [(sum_alpha if a == b else 0) - entries[min(a, b), max(a, b)][0] for b in range(3)]
            for a in range(3)
        ]
    )
    hess = lam @ v.T + v @ lam.T + ca.dot(lam, v) * ca.MX.eye(3)
    hess -= ca.blockcat([[entries[min(a, b), max(a, b)][1] for b in range(3)] for a in range(3)])
    return ca.Function(name, [u, lam], [g, jac, hess], ["u", "lam"], ["g", "jac", "hess"])
