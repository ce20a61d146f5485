r"""The coupled NLP's KKT parts for the Newton steps, with the terms that move with the head by
hand.

Two terms of the equilibrium (``docs/formulation.md``, section 3) depend nonlinearly on the head
translation :math:`u`: the contact force :math:`F_c(u) = (K/h) G(u)`
(:mod:`hipocp.contact.facesum`) and the muscle lines, whose directions
:math:`e_j = r_j / \ell_j`, :math:`r_j = P_j - s_j - u`, turn as the femur's points move,

.. math::

    F_m = \sum_j f_j e_j, \qquad M_m = \sum_j f_j\, a_j \times e_j \quad (a_j = s_j - c_0).

Automatic derivatives of the muscle lines cost about 50 000 scalar operations for the default's
97 lines (the Jacobian by reverse sweeps over the whole graph, the Hessian by forward sweeps
over those); by hand they are a few vector operations over the lines. With
:math:`\partial e_j / \partial u = -(I - e_j e_j^T) / \ell_j` and, for the multipliers
:math:`\lambda_F, \lambda_M` of the force and moment equations, the Lagrangian's part
:math:`\sum_j f_j\, b_j \cdot e_j` with :math:`b_j = \lambda_F + \lambda_M \times a_j` and
:math:`c_j = b_j \cdot e_j`:

.. math::

    \frac{\partial F_m}{\partial u} = -\sum_j \frac{f_j}{\ell_j} (I - e_j e_j^T), \qquad
    \frac{\partial M_m}{\partial u} = -\sum_j \frac{f_j}{\ell_j} [a_j]_\times (I - e_j e_j^T),

    \frac{\partial^2 L}{\partial f_j \partial u} = -\frac{b_j - c_j e_j}{\ell_j}, \qquad
    \frac{\partial^2 L}{\partial u^2} = \sum_j \frac{f_j}{\ell_j^2}
        \left(3 c_j e_j e_j^T - c_j I - b_j e_j^T - e_j b_j^T\right),

and :math:`\partial^2 L / \partial f^2 = 0` (the lines are linear in the forces). Both terms
enter the NLP's graph as placeholders (:func:`hipocp.newton.kkt_function`): everything else
(the objective, ligaments, loads, reserves, knee and ankle equations) keeps CasADi's
derivatives.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from hipocp.newton import KKTFunction, kkt_function


def _selection(rows: int, cols: int, pairs) -> ca.DM:
    """A sparse 0/1 matrix with ones at ``pairs`` (row, column)."""
    out = ca.DM.zeros(rows, cols)
    for r, c in pairs:
        out[r, c] = 1.0
    return ca.sparsify(out)


def muscle_line_parts(pelvis, leg, u, f, lam_f, lam_m, centre):
    r"""Values, derivatives and Lagrangian Hessian terms of the muscle lines (module docstring).

    ``pelvis``, ``leg`` (3 x M, the leg points at zero translation), ``u`` (3), ``f`` (M, the
    forces), ``lam_f``, ``lam_m`` (3 each) are CasADi expressions (SX or MX); ``centre`` the head
    centre at zero translation (numpy, 3). Returns ``(F_m, M_m, dF/df, dM/df, dF/du, dM/du,
    d2L/df du (3 x M), d2L/du2)``.
    """
    m = pelvis.shape[1]
    r = pelvis - leg - ca.repmat(u, 1, m)
    length = ca.sqrt(ca.sum1(r**2))  # 1 x M
    e = r / ca.repmat(length, 3, 1)
    arm = leg - ca.repmat(ca.DM(centre), 1, m)
    arm_e = ca.cross(arm, e, 1)
    w = f.T / length  # f_j / l_j
    ew = e * ca.repmat(w, 3, 1)
    d_force = -(ca.sum2(w) * ca.DM.eye(3) - ew @ e.T)
    arm_w = ca.sum2(arm * ca.repmat(w, 3, 1))
    d_moment = -(_skew(arm_w) - (arm_e * ca.repmat(w, 3, 1)) @ e.T)
    b = ca.repmat(lam_f, 1, m) + ca.cross(ca.repmat(lam_m, 1, m), arm, 1)
    c = ca.sum1(b * e)  # 1 x M
    h_fu = -(b - e * ca.repmat(c, 3, 1)) / ca.repmat(length, 3, 1)
    w2 = f.T / length**2
    ew2 = e * ca.repmat(w2, 3, 1)
    h_uu = 3 * (e * ca.repmat(w2 * c, 3, 1)) @ e.T - ca.sum2(w2 * c) * ca.DM.eye(3)
    h_uu -= b @ ew2.T + ew2 @ b.T
    return e @ f, arm_e @ f, e, arm_e, d_force, d_moment, h_fu, h_uu


def ligament_parts(pelvis, femur, u, slack, stiffness, toe_strain, lam_f, lam_m, centre):
    r"""Values, derivatives and Lagrangian Hessian term of the capsule's springs (as
    :func:`hipocp.nlp.ligament_loads`: tension :math:`T(\ell - \ell_0)` of
    :func:`hipocp.muscles.ligaments.tension_n` along :math:`e_i`, femur ends moving with
    :math:`u`).

    With :math:`T'`, :math:`T''` the law's derivatives in the length,
    :math:`\partial (T e)/\partial u = -T' e e^T - (T/\ell)(I - e e^T)` and the Hessian of
    :math:`T c` (:math:`c = b \cdot e` as for the muscle lines)
    :math:`T'' c\, e e^T + T' (e d^T + d e^T + c (I - e e^T)) / \ell + T (3 c e e^T - c I - b e^T
    - e b^T) / \ell^2` with :math:`d = b - c e`. Returns ``(F, M, dF/du, dM/du, d2L/du2)``.
    """
    n = pelvis.shape[1]
    r = pelvis - femur - ca.repmat(u, 1, n)
    length = ca.sqrt(ca.sum1(r**2))  # 1 x L
    e = r / ca.repmat(length, 3, 1)
    arm = femur - ca.repmat(ca.DM(centre), 1, n)
    arm_e = ca.cross(arm, e, 1)
    slack, stiffness = slack.T, stiffness.T
    toe = 2 * toe_strain * slack
    stretch = length - slack
    tension = _tension(stretch, stiffness, toe)
    t1 = stiffness * ca.fmin(ca.fmax(stretch, 0), toe) / toe
    t2 = stiffness / toe * (stretch > 0) * (stretch < toe)
    w = tension / length
    e1 = e * ca.repmat(t1 - w, 3, 1)  # (T' - T / l) e
    d_force = -(ca.sum2(w) * ca.DM.eye(3) + e1 @ e.T)
    arm_w = ca.sum2(arm * ca.repmat(w, 3, 1))
    d_moment = -(_skew(arm_w) + (arm_e * ca.repmat(t1 - w, 3, 1)) @ e.T)
    b = ca.repmat(lam_f, 1, n) + ca.cross(ca.repmat(lam_m, 1, n), arm, 1)
    c = ca.sum1(b * e)
    d = b - e * ca.repmat(c, 3, 1)
    w1 = t1 / length
    w2 = tension / length**2
    ee = e * ca.repmat(t2 * c - w1 * c + 3 * w2 * c, 3, 1) @ e.T
    mixed = (e * ca.repmat(w1, 3, 1)) @ d.T
    h_uu = ee + mixed + mixed.T + ca.sum2(w1 * c - w2 * c) * ca.DM.eye(3)
    h_uu -= b @ (e * ca.repmat(w2, 3, 1)).T + (e * ca.repmat(w2, 3, 1)) @ b.T
    return e @ tension.T, arm_e @ tension.T, d_force, d_moment, h_uu


def _tension(stretch, stiffness, toe):
    from hipocp.muscles.ligaments import tension_n

    return tension_n(stretch, stiffness, toe)


def _skew(v):
    return ca.vertcat(
        ca.horzcat(0, -v[2], v[1]),
        ca.horzcat(v[2], 0, -v[0]),
        ca.horzcat(-v[1], v[0], 0),
    )


def _ligament_function(n: int, toe_strain: float, centre) -> ca.Function:
    """:func:`ligament_parts` of ``n`` springs as an SX Function."""
    shapes = [(3, n), (3, n), (3, 1), (n, 1), (n, 1), (3, 1), (3, 1)]
    names = ["pelvis", "femur", "u", "slack", "stiffness", "lam_f", "lam_m"]
    args = [ca.SX.sym(name, *shape) for name, shape in zip(names, shapes, strict=True)]
    pelvis, femur, u, slack, stiffness, lam_f, lam_m = args
    outputs = ligament_parts(pelvis, femur, u, slack, stiffness, toe_strain, lam_f, lam_m, centre)
    return ca.Function("ligament_parts", args, list(outputs))


def _line_function(m: int, centre) -> ca.Function:
    """:func:`muscle_line_parts` of ``m`` lines as an SX Function (scalar operations: about
    6000 for the default's 97 lines, cheaper to evaluate than the same matrix operations in an
    MX graph)."""
    args = [ca.SX.sym(n, *shape) for n, shape in _LINE_INPUTS(m)]
    return ca.Function("muscle_lines", args, list(muscle_line_parts(*args, centre)))


def _LINE_INPUTS(m):
    return [("pelvis", (3, m)), ("leg", (3, m)), ("u", (3, 1)), ("f", (m, 1))] + [
        ("lam_f", (3, 1)),
        ("lam_m", (3, 1)),
    ]


def coupled_kkt(
    x, p, objective, g, *, contact, lines, u_mm, sl_u, hip_columns, bw, ligaments=None
) -> KKTFunction:
    """The KKT parts of the coupled NLP for :func:`hipocp.newton.active_set_newton`.

    ``contact = (placeholder, scale, parts, face_inputs)``: the contact force enters the first
    three constraints (force equilibrium, in BW) as ``scale * G(u)``, ``parts`` being
    :func:`hipocp.contact.facesum.contact_parts` or its parametric form (with
    ``face_inputs``). ``lines``, when given, ``(force placeholder, moment placeholder, pelvis
    points, leg points, forces in BW, centre)``: the muscle lines of the hip-crossing
    elements, whose forces are the unknowns ``hip_columns``, enter the force and moment
    equations (constraints 0-2 and 3-5, in BW) as :func:`muscle_line_parts` gives them, by
    hand. ``ligaments``, when given, ``(force placeholder, moment placeholder, pelvis points,
    femur points, slack lengths, stiffnesses, toe strain, centre)``: the capsule's springs, the
    same way (:func:`ligament_parts`). ``u_mm`` is the translation's symbol (mm) at ``sl_u`` of
    the unknowns.
    """
    n_g, n_x = g.numel(), x.numel()
    lam = ca.MX.sym("lam_g", n_g)
    placeholder, scale, parts, face_in = contact
    parts = parts(u_mm * 1e-3, lam[:3], *face_in)
    rows_f = _selection(n_g, 3, [(i, i) for i in range(3)])
    rows_m = _selection(n_g, 3, [(3 + i, i) for i in range(3)])
    cols_u = _selection(3, n_x, [(i, sl_u.start + i) for i in range(3)])
    jac = rows_f @ (scale * 1e-3 / bw * parts[1]) @ cols_u
    hess = cols_u.T @ (scale * 1e-6 / bw * parts[2]) @ cols_u
    placeholders, values = [placeholder], [scale * parts[0]]
    if lines is not None:
        f_ph, m_ph, pelvis, leg, f_bw, centre = lines
        lf, lm, e, arm_e, df_u, dm_u, h_fu, h_uu = _line_function(pelvis.shape[1], centre)(
            pelvis, leg, u_mm * 1e-3, f_bw, lam[:3], lam[3:6]
        )
        cols_f = _selection(len(hip_columns), n_x, list(enumerate(hip_columns)))
        # forces in BW, so F_m / bw = e f_bw; u in mm
        jac += rows_f @ (e @ cols_f + 1e-3 * df_u @ cols_u)
        jac += rows_m @ (arm_e @ cols_f + 1e-3 * dm_u @ cols_u)
        cross = cols_f.T @ (1e-3 * h_fu.T) @ cols_u
        hess += cross + cross.T + cols_u.T @ (1e-6 * h_uu) @ cols_u
        placeholders += [f_ph, m_ph]
        values += [bw * lf, bw * lm]
    if ligaments is not None:
        f_ph, m_ph, pelvis, femur, slack, stiffness, toe_strain, centre = ligaments
        parts = _ligament_function(pelvis.shape[1], toe_strain, centre)
        lf, lm, df_u, dm_u, h_uu = parts(
            pelvis, femur, u_mm * 1e-3, slack, stiffness, lam[:3], lam[3:6]
        )
        jac += (rows_f @ df_u + rows_m @ dm_u) @ (1e-3 / bw * cols_u)
        hess += cols_u.T @ (1e-6 / bw * h_uu) @ cols_u
        placeholders += [f_ph, m_ph]
        values += [lf, lm]
    return kkt_function(
        x,
        p,
        objective,
        g,
        lam,
        placeholders=placeholders,
        values=values,
        extra_jacobian=jac,
        extra_hessian=hess,
    )


def hip_columns(crosses_hip) -> list[int]:
    """Indices of the hip-crossing elements among the unknowns (the forces come first)."""
    return [int(i) for i in np.flatnonzero(crosses_hip)]
