r"""The per-instant NLP, built once with CasADi parameters and solved instant after instant.

Unknowns (scaled for Ipopt): muscle forces in body weights, head translation in mm (coupled
mode) or the joint reaction in body weights (rigid mode), optional reserve moments, and any
auxiliary variables of the objective terms. Constraints: force and moment equilibrium of the
leg (femur, shank and foot at the measured pose), ``docs/formulation.md`` section 3:

.. math::

    \sum_j f_j e_j + F_{grf} + W_{leg} + F_c(u) = 0

    \sum_j (s_j + u - c) \times f_j e_j + (p_{cop} - c) \times F_{grf} + M_{free}
        + (g_{leg} - c) \times W_{leg} + M_c(u) + r = 0

with :math:`c = c_0 + u` the head centre and :math:`e_j` the unit vector from the leg point
:math:`s_j + u` to the pelvis point :math:`P_j` of muscle element :math:`j`. :math:`F_c` and
:math:`M_c` (the contact moment about the head centre, zero for a spherical head) are those of
:func:`hipocp.contact.foundation.contact_state`. Hip capsule
ligaments, when the model has them, add their springs' tensions to both equations as further
forces on the femur whose length depends on the pose and on :math:`u`
(:mod:`hipocp.muscles.ligaments`); whole-leg models add the moment equilibrium about the knee
and ankle axes (:mod:`hipocp.equilibrium`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from hipocp.buffers import NumpyFunction
from hipocp.contact import facesum
from hipocp.contact.foundation import Cartilage, contact_state
from hipocp.contact.inverse import ContactOnlySolver, contact_only_solver
from hipocp.coupled_kkt import coupled_kkt
from hipocp.model import Model, MuscleSet
from hipocp.newton import KKTFunction
from hipocp.objectives import Context, Term, check_terms
from hipocp.solvers import NLPSolvers, QuadraticForm, quadratic_form
from hipocp.trial import InstantLoads

log = logging.getLogger("hipocp")

MODES = ("coupled", "rigid", "uncoupled")


@dataclass(frozen=True)
class SolverOptions:
    """Ipopt and formulation options (keyword-only).

    ``tol`` is Ipopt's tolerance on the scaled problem (forces in BW, moments in BW·m).
    Warm starts take the previous instant's primal and dual solution, with ``mu_init_warm`` and
    the bound pushes below (``docs/formulation.md`` section 8). ``jit`` compiles the NLP
    functions with a C compiler when one is found and falls back, with a logged message, when
    none is; measured on the default stance (14 instants, MX graph) it costs about 40 s of
    compilation and solves no faster, so it is off and no script offers it.
    ``translation_bound`` bounds each head-translation component by that fraction of the
    cartilage thickness. ``reserve_weight`` adds reserve moments at the hip, penalised by
    ``weight * sum(r_bwm**2)``; ``None`` leaves them out. ``graph`` picks CasADi's expression
    type: ``"MX"`` (default) keeps the contact law as vector operations over the faces, about
    twice as fast to evaluate as the scalar ``"SX"`` graph for a few thousand faces.
    ``qp`` solves the instants of a rigid or uncoupled NLP with qpOASES (an active-set QP
    solver bundled with CasADi, hot-started from the previous instant's active set) when the
    NLP is a convex QP: an objective whose Hessian does not depend on the unknowns and is
    positive semi-definite at the instant, and constraints linear in the unknowns (the
    built-in terms and reserves are). Other objectives, and any instant qpOASES does not solve,
    go to Ipopt (``docs/speed.md``). ``contact_derivatives="hand"`` gives the coupled NLP the
    contact force with hand-written first and second derivatives (sums of rank-one terms over
    the faces, :mod:`hipocp.contact.facesum`) where the law is linear and the head spherical;
    ``"ad"`` keeps CasADi's automatic derivatives of the face sum (the same numbers to rounding).
    ``newton`` solves the warm-started instants of such a coupled NLP (MX graph, equality
    constraints only) by primal-dual active-set Newton steps (:mod:`hipocp.newton`), about
    three per instant, and hands any instant they do not solve to Ipopt from the same start;
    they end at the exact active set, where Ipopt stops at its barrier tolerance, so the
    results move at Ipopt's tolerance (``docs/formulation.md`` section 8). ``False`` sends every
    instant to Ipopt.
    """

    warm_start: bool = True
    tol: float = 1e-8
    max_iter: int = 3000
    mu_init_warm: float = 1e-9
    bound_push_warm: float = 1e-12
    jit: bool = False
    translation_bound: float = 0.5
    reserve_weight: float | None = None
    force_tol_bw: float = 1e-6
    moment_tol_bwm: float = 1e-6
    print_level: int = 0
    graph: str = "MX"
    qp: bool = True
    contact_derivatives: str = "hand"
    newton: bool = True

    def __post_init__(self):
        if self.contact_derivatives not in ("hand", "ad"):
            raise ValueError(
                f"contact_derivatives must be 'hand' or 'ad', got {self.contact_derivatives!r}"
            )
        if self.graph not in ("SX", "MX"):
            raise ValueError(f"graph must be 'SX' or 'MX', got {self.graph!r}")
        if not 0 < self.translation_bound < 1:
            raise ValueError(
                f"translation_bound must be in (0, 1) of the thickness, "
                f"got {self.translation_bound}"
            )


@dataclass(frozen=True)
class Layout:
    """Slices of the decision vector and names of the parameter blocks."""

    forces: slice
    translation: slice | None
    reaction: slice | None
    reserve: slice | None
    aux: dict[str, slice]
    n_x: int
    n_p: int
    user_parameters: dict[str, slice]


@dataclass(frozen=True)
class InstantNLP:
    """One instant's NLP, built once: solvers (cold and warm), layout and helper Functions."""

    mode: str
    model: MuscleSet
    cartilage: Cartilage | None
    terms: tuple[Term, ...]
    options: SolverOptions
    layout: Layout
    solvers: NLPSolvers
    lbg: np.ndarray
    ubg: np.ndarray
    term_values: ca.Function
    contact_solver: ContactOnlySolver | None
    body_weight_n: float
    aux_bounds: tuple[tuple[float, float, slice], ...] = ()
    quadratic: QuadraticForm | None = None
    newton: KKTFunction | None = None
    face_capacity: int | None = None
    face_parameters: np.ndarray | None = None

    def is_qp(self, p: np.ndarray) -> bool:
        """Whether the instant of parameters ``p`` is a convex QP to solve with qpOASES
        (:attr:`SolverOptions.qp`); otherwise Ipopt solves it."""
        return self.quadratic is not None and self.quadratic.convex(p)

    def solve_qp(self, **data) -> tuple[dict, dict]:
        """qpOASES's solution and statistics, called as the Ipopt solvers are."""
        return self.solvers.solve_qp(**data)

    @property
    def cold(self) -> NumpyFunction:
        """Ipopt from a cold start (Ipopt's default barrier start)."""
        return self.solvers.get(warm=False)

    @property
    def warm(self) -> NumpyFunction:
        """Ipopt from a primal-dual warm start (:class:`SolverOptions`)."""
        return self.solvers.get(warm=True)

    def bounds(self, *, thickness_m: float | None = None, f_max_n=None, f_min_n=None):
        """Simple bounds of the scaled decision vector (``f_max_n``, ``f_min_n``: this
        instant's maximum and minimum forces; default the model's maxima and 0)."""
        lay, bw = self.layout, self.body_weight_n
        lbx, ubx = np.full(lay.n_x, -np.inf), np.full(lay.n_x, np.inf)
        f_max = self.model.f_max_n if f_max_n is None else f_max_n
        f_min = 0.0 if f_min_n is None else np.asarray(f_min_n, dtype=float)
        lbx[lay.forces], ubx[lay.forces] = f_min / bw, f_max / bw
        if lay.translation is not None:
            lim = translation_bounds_mm(self.cartilage, self.options, thickness_m)
            lbx[lay.translation], ubx[lay.translation] = -lim, lim
        for lb, ub, sl in self.aux_bounds:
            lbx[sl], ubx[sl] = lb, ub
        return lbx, ubx

    def parameter_vector(
        self, loads: InstantLoads, *, thickness_m=None, k_aggregate_pa=None, user=None
    ) -> np.ndarray:
        """Parameter vector of one instant, in the order the NLP was built with."""
        blocks = [
            loads.pelvis_points_m.T.ravel(),
            loads.leg_points_m.T.ravel(),
            loads.grf_n,
            loads.cop_m,
            loads.free_moment_nm,
            loads.leg_weight_n,
            loads.leg_com_m,
            self.model.f_max_n if loads.f_max_n is None else loads.f_max_n,
            np.zeros(len(self.model.f_max_n)) if loads.f_passive_n is None else loads.f_passive_n,
            np.zeros(3) if loads.inertial_force_n is None else loads.inertial_force_n,
            np.zeros(3) if loads.inertial_couple_nm is None else loads.inertial_couple_nm,
        ]
        n_extra = len(self.model.extra_coordinates)
        if n_extra:
            if loads.extra_arms_m is None or loads.extra_loads_nm is None:
                raise ValueError(
                    f"whole-leg equilibrium about {self.model.extra_coordinates} needs the "
                    "moment arms and loads of every instant (extra_arms_m, extra_loads_nm)"
                )
            blocks += [np.asarray(loads.extra_arms_m).T.ravel(), loads.extra_loads_nm]
        ligaments = self.model.ligaments
        if ligaments is not None:
            if loads.ligament_pelvis_points_m is None or loads.ligament_femur_points_m is None:
                raise ValueError(
                    f"the model has {len(ligaments)} ligament springs but the loads of "
                    f"t = {loads.time_s:g} s carry no ligament attachments"
                )
            blocks += [
                np.asarray(loads.ligament_pelvis_points_m).T.ravel(),
                np.asarray(loads.ligament_femur_points_m).T.ravel(),
                ligaments.slack_length_m,
                ligaments.stiffness_n_per_m,
            ]
        if self.cartilage is not None:
            h = self.cartilage.thickness_m if thickness_m is None else thickness_m
            k = self.cartilage.aggregate_modulus_pa if k_aggregate_pa is None else k_aggregate_pa
            blocks.append(np.array([h, k]))
        if self.face_capacity is not None:
            blocks.append(self.face_parameters)
        user = user or {}
        for name, sl in self.layout.user_parameters.items():
            if name not in user:
                raise ValueError(
                    f"objective parameter {name!r} needs a value at every instant; got none"
                )
            value = np.atleast_1d(np.asarray(user[name], dtype=float))
            if value.size != sl.stop - sl.start:
                raise ValueError(
                    f"objective parameter {name!r} has {value.size} values, expected "
                    f"{sl.stop - sl.start}"
                )
            blocks.append(value)
        return np.concatenate(blocks)

    def with_cartilage(self, cartilage: Cartilage) -> InstantNLP:
        """The same NLP for a cartilage that differs only in its material or, for an NLP
        built with a ``face_capacity``, in its faces.

        The mean thickness (every local thickness scaled with it) and the modulus are
        parameters of the NLP (and Poisson's ratio only enters through the aggregate modulus),
        so a variant that keeps the surfaces, gaps, relative thicknesses, law and smoothing is
        solved exactly as by a freshly built NLP. With a face capacity the faces are
        parameters too (:func:`hipocp.contact.facesum.face_table`): any spherical cartilage of
        the linear law, the same head centre and smoothing and at most that many faces.

        Raises
        ------
        ValueError
            If anything but ``thickness_m`` (with the local thicknesses in proportion),
            ``modulus_pa``, ``poisson``, ``head_radius_m`` or ``name`` differs (with a face
            capacity: the head centre, law or smoothing, or more faces than the capacity).
        """
        ours = self.cartilage
        if ours is None or cartilage is None:
            raise ValueError("with_cartilage needs an NLP built with a cartilage model")
        built_in = ("head_centre_m", "law", "smoothing_m")
        if self.face_capacity is None:
            built_in += ("clearance_m",)
        differ = [
            key
            for key in built_in
            if np.any(np.asarray(getattr(ours, key)) != np.asarray(getattr(cartilage, key)))
        ]
        if self.face_capacity is not None:
            if differ or not facesum.supported(cartilage):
                raise ValueError(
                    f"cartilage {cartilage.name!r} differs from the NLP's in {differ or 'law'}: "
                    "an NLP with the faces as parameters takes spherical cartilages of the "
                    f"linear law, head centre {tuple(ours.head_centre_m)} and smoothing "
                    f"{ours.smoothing_m:g} m"
                )
            table = facesum.face_table(cartilage, self.face_capacity)
            return replace(self, cartilage=cartilage, face_parameters=table.ravel())
        mesh_a, mesh_b = ours.mesh, cartilage.mesh
        if mesh_a is not mesh_b and not (
            np.array_equal(mesh_a.points_m, mesh_b.points_m)
            and np.array_equal(mesh_a.faces, mesh_b.faces)
        ):
            differ.append("mesh")
        if "mesh" not in differ:
            for key in ("face_x_m", "face_centres_m", "face_kappa"):
                if not np.array_equal(getattr(ours, key), getattr(cartilage, key)):
                    differ.append(key)
            gaps = (c.face_gap_m - c.clearance_m for c in (ours, cartilage))
            if not np.array_equal(*gaps):
                differ.append("gap_m")
            rel_a = ours.face_h_m / ours.thickness_m
            rel_b = cartilage.face_h_m / cartilage.thickness_m
            if not np.allclose(rel_a, rel_b, rtol=1e-12, atol=0):
                differ.append("relative face thickness")
        if differ:
            raise ValueError(
                f"cartilage {cartilage.name!r} differs from the NLP's in {differ}, which are "
                "built into the NLP; build a new one"
            )
        return replace(self, cartilage=cartilage)


def ligament_loads(pelvis_points, femur_points, u, centre0, slack, stiffness, toe_strain):
    """Force and moment about the head centre of the ligament springs on the femur (CasADi).

    ``femur_points`` (3 x L) are in the pelvis frame at the pose; they move with ``u``.
    """
    from hipocp.muscles.ligaments import tension_n

    n = femur_points.shape[1]
    ends = femur_points + ca.repmat(u, 1, n)
    rel = pelvis_points - ends
    length = ca.sqrt(ca.sum1(rel**2)).T
    tension = tension_n(length - slack, stiffness, 2 * toe_strain * slack)
    e = rel / ca.repmat(length.T, 3, 1)
    arm = femur_points - ca.repmat(centre0, 1, n)  # (S + u) - (c0 + u)
    return e @ tension, ca.cross(arm, e, 1) @ tension


def translation_bounds_mm(cartilage: Cartilage, options: SolverOptions, thickness_m=None):
    """Bound of each head-translation component (mm): a fraction of the cartilage thickness."""
    h = cartilage.thickness_m if thickness_m is None else thickness_m
    return options.translation_bound * h * 1e3


def muscle_directions(pelvis_points, leg_points):
    """Unit vectors from the leg points to the pelvis points (3xM, CasADi or numpy)."""
    if isinstance(pelvis_points, (ca.SX, ca.MX)):
        rel = pelvis_points - leg_points
        return rel / ca.repmat(ca.sqrt(ca.sum1(rel**2)), 3, 1)
    rel = pelvis_points - leg_points
    return rel / np.linalg.norm(rel, axis=0)


def build_instant_nlp(
    model: Model | MuscleSet,
    cartilage: Cartilage | None,
    *,
    mode: str = "coupled",
    terms: tuple[Term, ...],
    options: SolverOptions | None = None,
    face_capacity: int | None = None,
) -> InstantNLP:
    """Build the per-instant NLP once.

    Parameters
    ----------
    model : muscle elements (names, PCSA, maximum forces) and mass.
    cartilage : contact surface and law; required for the coupled and uncoupled modes.
    mode : ``"coupled"`` (translation free, contact inside the NLP), ``"rigid"`` (no
        translation, free joint reaction) or ``"uncoupled"`` (rigid, then a contact-only solve).
    terms : the objective's named, weighted terms.
    face_capacity : with a number, the cartilage's faces are parameters of the NLP, padded
        to that many faces (:func:`hipocp.contact.facesum.face_table`): one NLP and Ipopt
        solver then serve every cartilage of up to that many faces
        (:meth:`InstantNLP.with_cartilage`), as the samples of a Monte Carlo study with the
        geometry sampled. Coupled mode, the linear law and a spherical head only (the
        hand-written face-sum derivatives, ``contact_derivatives="hand"``).
    """
    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}; expected one of {MODES}")
    if mode != "rigid" and cartilage is None:
        raise ValueError(f"mode {mode!r} needs a cartilage model")
    options = options or SolverOptions()
    terms = check_terms(terms)
    if face_capacity is not None:
        _check_face_capacity(face_capacity, cartilage, mode, options)
    S = ca.MX if options.graph == "MX" else ca.SX
    model = model.muscle_set
    m = len(model.muscle_names)
    n_extra = len(model.extra_coordinates)
    bw = model.body_mass_kg * 9.81
    coupled = mode == "coupled"

    # parameters
    pelvis_pts = S.sym("pelvis_points", 3, m)
    leg_pts = S.sym("leg_points", 3, m)
    grf, cop, m_free = S.sym("grf", 3), S.sym("cop", 3), S.sym("free_moment", 3)
    weight, com = S.sym("leg_weight", 3), S.sym("leg_com", 3)
    f_max, f_passive = S.sym("f_max", m), S.sym("f_passive", m)
    f_in, m_in = S.sym("inertial_force", 3), S.sym("inertial_couple", 3)
    p_blocks = [ca.vec(pelvis_pts), ca.vec(leg_pts), grf, cop, m_free, weight, com, f_max]
    p_blocks += [f_passive]
    p_blocks += [f_in, m_in]
    if n_extra:
        extra_arms = S.sym("extra_arms", n_extra, m)
        extra_loads = S.sym("extra_loads", n_extra)
        p_blocks += [ca.vec(extra_arms), extra_loads]
    n_lig = 0 if model.ligaments is None else len(model.ligaments)
    if n_lig:
        lig_pelvis, lig_femur = (
            S.sym("ligament_pelvis", 3, n_lig),
            S.sym("ligament_femur", 3, n_lig),
        )
        lig_slack, lig_k = S.sym("ligament_slack", n_lig), S.sym("ligament_stiffness", n_lig)
        p_blocks += [ca.vec(lig_pelvis), ca.vec(lig_femur), lig_slack, lig_k]
    c0 = np.zeros(3) if cartilage is None else np.asarray(cartilage.head_centre_m, dtype=float)
    if cartilage is not None:
        thickness, k_agg = S.sym("thickness"), S.sym("k_aggregate")
        p_blocks += [thickness, k_agg]
    if face_capacity is not None:
        faces = facesum.face_symbols(face_capacity)
        p_blocks += faces

    # decision variables (scaled)
    f_bw = S.sym("f_bw", m)
    forces = f_bw * bw
    x_blocks, offset = [f_bw], m
    sl_forces = slice(0, m)
    sl_u = sl_r = sl_res = None
    if coupled:
        u_mm = S.sym("u_mm", 3)
        u = u_mm * 1e-3
        x_blocks.append(u_mm)
        sl_u, offset = slice(offset, offset + 3), offset + 3
    else:
        u = S.zeros(3)
        reaction_bw = S.sym("reaction_bw", 3)
        x_blocks.append(reaction_bw)
        sl_r, offset = slice(offset, offset + 3), offset + 3
    if options.reserve_weight is not None:
        n_res = 3 + n_extra
        reserve_bwm = S.sym("reserve_bwm", n_res)
        x_blocks.append(reserve_bwm)
        sl_res, offset = slice(offset, offset + n_res), offset + n_res
        reserve = reserve_bwm[:3] * bw
        reserve_extra = reserve_bwm[3:] * bw
    else:
        reserve = S.zeros(3)
        reserve_extra = S.zeros(n_extra)

    # contact
    hand = None  # (placeholder, K / h) of the contact force with hand-written derivatives
    if face_capacity is not None:  # the faces are parameters: the hand-written face sum
        hand = (S.sym("contact_force", 3), k_agg / thickness)
        f_contact = hand[0]  # replaced by K / h * G(u, faces) below
        pressures = k_agg / thickness * facesum.table_pressures(faces, u, cartilage.smoothing_m)
        m_contact = S.zeros(3)
    elif coupled:
        pressures, f_contact, m_contact = contact_state(
            cartilage, u, thickness=thickness, k_aggregate=k_agg
        )
        if options.contact_derivatives == "hand" and facesum.supported(cartilage):
            # K / h with h as contact_state scales it (the same bits for a shared NLP)
            scale = k_agg / (cartilage.thickness_m * (thickness / cartilage.thickness_m))
            hand = (S.sym("contact_force", 3), scale)
            f_contact = hand[0]  # replaced by scale * G(u) below
    else:
        pressures, f_contact, m_contact = None, reaction_bw * bw, S.zeros(3)

    # equilibrium of the leg (only hip-crossing elements act on it as a free body)
    centre = ca.DM(c0) + u
    hip = [int(i) for i in np.flatnonzero(model.crosses_hip)]
    m_hip = len(hip)
    hip_forces = forces[hip]
    e = muscle_directions(pelvis_pts[:, hip], leg_pts[:, hip] + ca.repmat(u, 1, m_hip))
    arm = leg_pts[:, hip] - ca.repmat(ca.DM(c0), 1, m_hip)  # (s_j + u) - c(u)
    line_force, line_moment = e @ hip_forces, ca.cross(arm, e, 1) @ hip_forces
    lines = None  # the muscle lines as placeholders, for the Newton steps' derivatives by hand
    if hand is not None and options.newton and S is ca.MX:
        lines = (S.sym("line_force", 3), S.sym("line_moment", 3))
        line_force, line_moment = lines  # replaced by the lines' expressions below
    force_eq = line_force + grf + weight + f_in + f_contact
    moment_eq = (
        line_moment
        + ca.cross(cop - centre, grf)
        + m_free
        + ca.cross(com - centre, weight + f_in)
        + m_in
        + m_contact
        + reserve
    )

    springs = None  # the ligaments as placeholders, for the Newton steps' derivatives by hand
    if n_lig:  # hip capsule ligaments: tension-only springs, femur ends move with u
        f_lig, m_lig = ligament_loads(
            lig_pelvis, lig_femur, u, ca.DM(c0), lig_slack, lig_k, model.ligaments.toe_strain
        )
        if lines is not None:
            springs = (S.sym("ligament_force", 3), S.sym("ligament_moment", 3))
        force_eq += f_lig if springs is None else springs[0]
        moment_eq += m_lig if springs is None else springs[1]

    # objective
    ctx = Context(
        forces_n=forces,
        activations=(forces - f_passive) / (f_max - f_passive),
        translation_m=u,
        pressures_pa=pressures,
        muscle_names=tuple(model.muscle_names),
        pcsa_m2=model.pcsa_m2,
        f_max_n=model.f_max_n,
        body_weight_n=bw,
        symbol=S,
        muscle_groups=tuple(model.muscle_groups),
    )
    values = [t.weight * t.fn(ctx) for t in terms]
    objective = ca.sum1(ca.vertcat(*values))
    if options.reserve_weight is not None:
        objective += options.reserve_weight * ca.sumsqr(reserve_bwm)
    aux_slices, aux_bounds = {}, []
    for name, sym, lb, ub in ctx.aux_variables:
        n = sym.numel()
        aux_slices[name] = slice(offset, offset + n)
        aux_bounds.append((lb, ub, aux_slices[name]))
        x_blocks.append(sym)
        offset += n
    user_slices, p_offset = {}, int(sum(b.numel() for b in p_blocks))
    for name, sym in ctx.parameters.items():
        user_slices[name] = slice(p_offset, p_offset + sym.numel())
        p_blocks.append(sym)
        p_offset += sym.numel()

    g = [force_eq / bw, moment_eq / bw]
    lbg, ubg = [np.zeros(6)], [np.zeros(6)]
    if n_extra:  # moment equilibrium about the knee, ankle, ... coordinates
        g.append((extra_arms @ forces + extra_loads + reserve_extra) / bw)
        lbg.append(np.zeros(n_extra))
        ubg.append(np.zeros(n_extra))
    for expr, lb, ub in ctx.aux_constraints:
        g.append(expr)
        n = expr.numel()
        lbg.append(np.broadcast_to(np.asarray(lb, dtype=float), (n,)).copy())
        ubg.append(np.broadcast_to(np.asarray(ub, dtype=float), (n,)).copy())

    x, p = ca.vertcat(*x_blocks), ca.vertcat(*p_blocks)
    g = ca.vertcat(*g)
    lbg, ubg = np.concatenate(lbg), np.concatenate(ubg)
    newton = None
    if hand is not None:
        if face_capacity is None:
            force = hand[1] * facesum.contact_force_function(cartilage)(u)
            parts = facesum.contact_parts(cartilage)
        else:
            smoothing = cartilage.smoothing_m
            g_faces = facesum.parametric_force_function(face_capacity, smoothing)
            force = hand[1] * g_faces(u, *faces[:6])
            parts = facesum.parametric_contact_parts(face_capacity, smoothing)
        placeholders, replacements = [hand[0]], [force]
        if lines is not None:
            placeholders += list(lines)
            replacements += [e @ hip_forces, ca.cross(arm, e, 1) @ hip_forces]
        if springs is not None:
            placeholders += list(springs)
            replacements += [f_lig, m_lig]
            toe = model.ligaments.toe_strain
            springs = (*springs, lig_pelvis, lig_femur, lig_slack, lig_k, toe, c0)
        if lines is not None and np.array_equal(lbg, ubg):
            face_in = [] if face_capacity is None else faces[:6]
            newton = coupled_kkt(
                x,
                p,
                objective,
                g,
                contact=(hand[0], hand[1], parts, face_in),
                lines=(*lines, pelvis_pts[:, hip], leg_pts[:, hip], f_bw[hip], c0),
                u_mm=u_mm,
                sl_u=sl_u,
                hip_columns=hip,
                bw=bw,
                ligaments=springs,
            )
        g = ca.substitute([g], placeholders, replacements)[0]
    nlp = {"x": x, "p": p, "f": objective, "g": g}
    quadratic = None
    if not coupled and options.qp:  # rigid: equilibrium linear in the unknowns
        quadratic = quadratic_form(objective, nlp["g"], x, p)
    term_values = ca.Function(
        "term_values", [x, p], [ca.densify(ca.vertcat(*values))], ["x", "p"], ["terms"]
    )
    solvers = NLPSolvers(f"hip_{mode}", nlp, options, term_values)

    contact_solver = None
    if mode == "uncoupled":
        contact_solver = contact_only_solver(cartilage, bw)

    layout = Layout(
        forces=sl_forces,
        translation=sl_u,
        reaction=sl_r,
        reserve=sl_res,
        aux=aux_slices,
        n_x=int(x.numel()),
        n_p=int(p.numel()),
        user_parameters=user_slices,
    )
    return InstantNLP(
        mode=mode,
        model=model,
        cartilage=cartilage,
        terms=terms,
        options=options,
        layout=layout,
        solvers=solvers,
        lbg=lbg,
        ubg=ubg,
        term_values=term_values,
        contact_solver=contact_solver,
        body_weight_n=bw,
        aux_bounds=tuple(aux_bounds),
        quadratic=quadratic,
        newton=newton,
        face_capacity=face_capacity,
        face_parameters=None
        if face_capacity is None
        else facesum.face_table(cartilage, face_capacity).ravel(),
    )


def _face_parameter_obstacles(cartilage, mode: str, options: SolverOptions) -> list[str]:
    why = []
    if mode != "coupled":
        why.append(f"mode {mode!r} (coupled only)")
    if options.contact_derivatives != "hand":
        why.append(f"contact_derivatives {options.contact_derivatives!r} ('hand' only)")
    if options.graph != "MX":
        why.append(f"graph {options.graph!r} ('MX' only)")
    if cartilage is not None and not facesum.supported(cartilage):
        why.append(f"law {cartilage.law!r} and spherical head {cartilage.spherical}")
    return why


def faces_can_be_parameters(cartilage: Cartilage, mode: str, options: SolverOptions) -> bool:
    """Whether an NLP of this cartilage, mode and options can take the faces as parameters
    (``face_capacity`` of :func:`build_instant_nlp`): the coupled mode, the MX graph and the
    hand-written face-sum derivatives (linear law, spherical head)."""
    return not _face_parameter_obstacles(cartilage, mode, options)


def _check_face_capacity(capacity, cartilage, mode: str, options: SolverOptions) -> None:
    """Refuse a face capacity where the faces cannot be parameters (see build_instant_nlp)."""
    if int(capacity) != capacity or capacity < 1:
        raise ValueError(f"face_capacity must be a positive integer, got {capacity!r}")
    why = _face_parameter_obstacles(cartilage, mode, options)
    if why:
        raise ValueError(
            "the faces can be parameters of the NLP only for the coupled mode, the MX graph "
            "and the hand-written face-sum derivatives (linear law, spherical head); got "
            + ", ".join(why)
        )
    if cartilage is not None and cartilage.n_faces > capacity:
        raise ValueError(
            f"cartilage {cartilage.name!r} has {cartilage.n_faces} faces, more than "
            f"face_capacity {capacity}"
        )
