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
from hipocp.vocab import smooth_pos


def supported(cartilage: Cartilage) -> bool:
    """Whether the force of ``cartilage`` has the hand-written derivatives: the linear law and a
    spherical head (no contact moment)."""
    return cartilage.law == "linear" and cartilage.spherical


def _face_rows(cartilage: Cartilage) -> list:
    """The six constant rows of the face sum (w by component, o, kappa, c; 1 x F DM each) of a
    cartilage with the hand-written derivatives; raises ``ValueError`` otherwise."""
    _check(cartilage)
    w0, offset, kappa, c = _faces(cartilage)
    return [ca.DM(w0[a]).T for a in range(3)] + [ca.DM(v).T for v in (offset, kappa, c)]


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
    rows = _face_rows(cartilage)
    return _face_sum(rows, float(cartilage.smoothing_m) ** 2, name)


#: The rows of a face table (:func:`face_table`), one column per face.
FACE_ROWS = ("w_x_m", "w_y_m", "w_z_m", "offset_m", "kappa", "weight_m2", "inverse_relative_h")


def face_table(cartilage: Cartilage, capacity: int | None = None) -> np.ndarray:
    r"""The faces of ``cartilage`` as the (7, ``capacity``) table of
    :func:`parametric_force_function`'s face inputs: :math:`w_i` by component, :math:`o_i`,
    :math:`\kappa_i`, :math:`c_i` and the inverse relative local thickness
    (:data:`FACE_ROWS`).

    Columns past the cartilage's faces are padding: the first face's geometry with a zero
    weight :math:`c_i` and a zero inverse thickness, so that they carry no force and no
    pressure (and add exact zeros to every sum of the Function and its derivatives).

    Raises
    ------
    ValueError
        If the cartilage is not :func:`supported` or has more faces than ``capacity``.
    """
    _check(cartilage)
    n = cartilage.n_faces
    capacity = n if capacity is None else int(capacity)
    if n > capacity:
        raise ValueError(
            f"cartilage {cartilage.name!r} has {n} faces, more than the {capacity} the NLP "
            "was built for; build one with a larger face capacity"
        )
    w0, offset, kappa, c = _faces(cartilage)
    table = np.empty((len(FACE_ROWS), capacity))
    table[:3, :n], table[3, :n], table[4, :n], table[5, :n] = w0, offset, kappa, c
    table[6, :n] = cartilage.thickness_m / cartilage.face_h_m
    table[:5, n:] = table[:5, :1]
    table[5:, n:] = 0.0
    return table


def face_symbols(capacity: int) -> list[ca.MX]:
    """One column symbol (``capacity`` x 1) per row of a face table (:data:`FACE_ROWS`)."""
    return [ca.MX.sym(row, int(capacity)) for row in FACE_ROWS]


def parametric_force_function(
    capacity: int, smoothing_m: float, *, name: str = "contact_g"
) -> ca.Function:
    r""":math:`G(u)` of :func:`contact_force_function` with the faces as inputs: a CasADi
    Function of the translation ``u`` (3 x 1) and the first six rows of a face table
    (:func:`face_table`), each a ``capacity`` x 1 column, with the same hand-written
    derivatives in ``u``.

    The face inputs are declared not differentiable (CasADi's ``is_diff_in``): one NLP serves
    every spherical linear cartilage of up to ``capacity`` faces and this smoothing width,
    its faces set per solve (the geometry sampled by a Monte Carlo study). Separate columns,
    not one table, so that the face sums read them in place (slicing rows out of one table
    parameter cost about 40 % more per evaluation).
    """
    if int(capacity) != capacity or capacity < 1:
        raise ValueError(f"capacity must be a positive integer, got {capacity!r}")
    if not (np.isfinite(smoothing_m) and smoothing_m > 0):
        raise ValueError(f"smoothing_m must be positive, got {smoothing_m!r}")
    return _face_sum(None, float(smoothing_m) ** 2, name, capacity=int(capacity))


def table_pressures(columns, u, smoothing_m: float):
    r"""Face pressures over :math:`K / h` (m, one per face-table column) of the smoothed law,
    :math:`q(d_i) / r_i`, for the face symbols ``columns`` (:func:`face_symbols`) at the
    translation ``u``; zero on padding."""
    rel = [columns[a] - u[a] for a in range(3)]
    rho = ca.sqrt(rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2)
    d = columns[3] - columns[4] * rho
    return smooth_pos(d, smoothing_m) * columns[6]


def _check(cartilage: Cartilage) -> None:
    if not supported(cartilage):
        raise ValueError(
            f"cartilage {cartilage.name!r}: hand-written contact derivatives need the linear "
            f"law and a spherical head (law {cartilage.law!r}, spherical {cartilage.spherical})"
        )


def _face_sum(rows, eps2: float, name: str, *, capacity: int | None = None) -> ca.Function:
    """The face sum and its custom Jacobians (the module docstring's formulas).

    ``rows``: the six constant rows (w by component, o, kappa, c; 1 x F DM each); or, with
    ``capacity``, None, and the six are inputs of every Function after ``u`` (``capacity``
    x 1 columns, not differentiable: their derivative blocks are structural zeros)."""
    fixed = capacity is None
    total = ca.sum2 if fixed else ca.sum1

    def symbols(*named):
        """Inputs of one Function (the named ones, the face columns after the first) and the
        six face rows or columns."""
        syms = [ca.MX.sym(label, *shape) for label, shape in named]
        if fixed:
            return syms, rows
        faces = face_symbols(capacity)[:6]
        return syms[:1] + faces + syms[1:], faces

    def parts(u, rows):
        """Per-face rows: x_i - c_i - u by component, rho, and q, q', q'' of the penetration."""
        w, OFF, KAP = rows[:3], rows[3], rows[4]
        rel = [w[a] - u[a] for a in range(3)]
        rho = ca.sqrt(rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2)
        d = OFF - KAP * rho
        root = ca.sqrt(d**2 + eps2)
        return rel, rho, d, root

    def jacobian_weights(rows, rho, d, root):
        KAP, C = rows[4], rows[5]
        q = 0.5 * (d + root)
        alpha = C * q / rho
        beta = C * KAP * 0.5 * (1 + d / root) + alpha
        return q, alpha, beta

    (u, *face_in), frows = symbols(("u", (3, 1)))
    rel, rho, d, root = parts(u, frows)
    weight = -frows[5] * 0.5 * (d + root) / rho
    g_expr = ca.vertcat(*[total(weight * rel[a]) for a in range(3)])

    def symmetric(values):
        """A 3 x 3 matrix from its entries (a, b), a <= b."""
        return ca.blockcat([[values[min(a, b), max(a, b)] for b in range(3)] for a in range(3)])

    # the Jacobian, (sum alpha) I - sum beta e e'
    jac_in, frows = symbols(("u", (3, 1)), ("out_g", (3, 1)))
    rel, rho, d, root = parts(jac_in[0], frows)
    _, alpha, beta = jacobian_weights(frows, rho, d, root)
    b2 = beta / rho**2
    pair = {(a, b): total(b2 * rel[a] * rel[b]) for a in range(3) for b in range(a, 3)}
    jac_expr = total(alpha) * ca.MX.eye(3) - symmetric(pair)

    # the Jacobian's Jacobian: row a + 3 b, column c holds d J_ab / d u_c
    named = [("u", (3, 1)), ("out_g", (3, 1)), ("out_jac", (3, 3))]
    if not fixed:  # the Jacobian's (zero) blocks with respect to the face inputs
        named += [(f"out_jac_{row}", (3, capacity)) for row in FACE_ROWS[:6]]
    hess_in, frows = symbols(*named)
    rel, rho, d, root = parts(hess_in[0], frows)
    _, alpha, beta = jacobian_weights(frows, rho, d, root)
    KAP, C = frows[4], frows[5]
    v = [total(beta / rho**2 * rel[a]) for a in range(3)]
    q2 = 0.5 * eps2 / root**3
    mu = (C * KAP**2 * q2 + 3 * beta / rho) / rho**3
    pairs = {(a, b): mu * rel[a] * rel[b] for a in range(3) for b in range(a, 3)}
    cubic = {}
    for a in range(3):
        for b in range(a, 3):
            for k in range(b, 3):
                cubic[a, b, k] = total(pairs[a, b] * rel[k])
    hess_rows = []
    for b in range(3):
        for a in range(3):
            row = []
            for k in range(3):
                entry = (v[k] if a == b else 0) + (v[b] if a == k else 0)
                entry = entry + (v[a] if b == k else 0) - cubic[tuple(sorted((a, b, k)))]
                row.append(entry)
            hess_rows.append(ca.horzcat(*row))
    tensor = ca.vertcat(*hess_rows)

    opts = {"jac_penalty": 0}
    if fixed:
        hess = ca.Function(f"jac_jac_{name}", hess_in, [tensor, ca.MX.zeros(9, 3)])
        jac = ca.Function(f"jac_{name}", jac_in, [jac_expr], opts | {"custom_jacobian": hess})
        return ca.Function(name, [u], [g_expr], opts | {"custom_jacobian": jac})
    # every block of the Jacobian's outputs (J by u, then J by each face input) by each of
    # its inputs (u, the face inputs, out_g) but J by u is a structural zero
    jac_out = [jac_expr] + [ca.MX(3, capacity) for _ in range(6)]
    hess_out = [
        tensor if (o, i) == (0, 0) else ca.MX(out.numel(), inp.numel())
        for o, out in enumerate(jac_out)
        for i, inp in enumerate(jac_in)
    ]
    hess = ca.Function(f"jac_jac_{name}", hess_in, hess_out)
    diff = [True] + [False] * 6
    jac = ca.Function(
        f"jac_{name}",
        jac_in,
        jac_out,
        opts | {"custom_jacobian": hess, "is_diff_in": diff + [True]},
    )
    return ca.Function(
        name, [u, *face_in], [g_expr], opts | {"custom_jacobian": jac, "is_diff_in": diff}
    )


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
    rows = _face_rows(cartilage)
    u, lam = ca.MX.sym("u", 3), ca.MX.sym("lam", 3)
    outputs = _parts(u, lam, rows, float(cartilage.smoothing_m) ** 2, ca.sum2)
    return ca.Function(name, [u, lam], outputs, ["u", "lam"], ["g", "jac", "hess"])


def parametric_contact_parts(
    capacity: int, smoothing_m: float, *, name: str = "contact_parts"
) -> ca.Function:
    """:func:`contact_parts` with the faces as inputs after ``u`` and ``lam``: the first six
    rows of a face table (:func:`face_table`), each a ``capacity`` x 1 column, as for
    :func:`parametric_force_function`."""
    u, lam = ca.MX.sym("u", 3), ca.MX.sym("lam", 3)
    faces = face_symbols(int(capacity))[:6]
    outputs = _parts(u, lam, faces, float(smoothing_m) ** 2, ca.sum1)
    names = ["u", "lam", *FACE_ROWS[:6]]
    return ca.Function(name, [u, lam, *faces], outputs, names, ["g", "jac", "hess"])


def _parts(u, lam, rows, eps2: float, total):
    """G, its Jacobian and the Hessian of lam' G from the six face rows (or columns, summed
    by ``total``)."""
    w0, OFF, KAP, C = rows[:3], rows[3], rows[4], rows[5]
    rel = [w0[a] - u[a] for a in range(3)]
    rho = ca.sqrt(rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2)
    d = OFF - KAP * rho
    root = ca.sqrt(d**2 + eps2)
    q = 0.5 * (d + root)
    alpha = C * q / rho
    beta = C * KAP * 0.5 * (1 + d / root) + alpha
    g = ca.vertcat(*[-total(alpha * rel[a]) for a in range(3)])
    b2 = beta / rho**2
    vrow = [b2 * rel[a] for a in range(3)]
    v = ca.vertcat(*[total(vrow[a]) for a in range(3)])
    mu = (C * KAP**2 * (0.5 * eps2 / root**3) + 3 * beta / rho) / rho**3
    lam_e = lam[0] * rel[0] + lam[1] * rel[1] + lam[2] * rel[2]
    w = mu * lam_e
    entries = {}
    for a in range(3):
        for b in range(a, 3):
            entries[a, b] = (total(vrow[a] * rel[b]), total(w * rel[a] * rel[b]))
    sum_alpha = total(alpha)
    jac = ca.blockcat(
        [
            [(sum_alpha if a == b else 0) - entries[min(a, b), max(a, b)][0] for b in range(3)]
            for a in range(3)
        ]
    )
    hess = lam @ v.T + v @ lam.T + ca.dot(lam, v) * ca.MX.eye(3)
    hess -= ca.blockcat([[entries[min(a, b), max(a, b)][1] for b in range(3)] for a in range(3)])
    return [g, jac, hess]
