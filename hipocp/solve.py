"""The solve loop: instants in order, each warm-started (primal and dual) from the last."""

from __future__ import annotations

import sys
import time
import types
from collections.abc import Callable

import numpy as np
from tqdm import tqdm

from hipocp.contact.foundation import contact_report
from hipocp.equilibrium import (
    equilibrium_residuals,
    hip_muscle_moments_over,
    net_joint_moments_over,
)
from hipocp.errors import check_interrupt, interruptible
from hipocp.muscles.ligaments import ligament_forces
from hipocp.newton import active_set_newton
from hipocp.nlp import InstantNLP, build_instant_nlp, translation_bounds_mm
from hipocp.problem import Problem
from hipocp.results import InstantRecord, Results

LIGAMENT_SHARE_ITERATIONS = 50
"""Fixed-point passes of the uncoupled route's contact-only step with ligaments."""


def build_nlp(problem: Problem, *, face_capacity: int | None = None) -> InstantNLP:
    """The problem's NLP (build once; pass it to :func:`solve` to reuse it). With
    ``face_capacity`` the cartilage's faces are parameters of the NLP
    (:func:`hipocp.nlp.build_instant_nlp`)."""
    return build_instant_nlp(
        problem.model,
        problem.cartilage,
        mode=problem.mode,
        terms=problem.terms,
        options=problem.options,
        face_capacity=face_capacity,
    )


def _initial_guess(nlp: InstantNLP) -> np.ndarray:
    """Cold start: 1 % activation; the head past any clearance, towards the acetabular dome."""
    x0 = np.zeros(nlp.layout.n_x)
    x0[nlp.layout.forces] = 0.01 * nlp.model.f_max_n / nlp.body_weight_n
    if nlp.layout.aux:
        for sl in nlp.layout.aux.values():
            x0[sl] = 0.01
    if nlp.layout.translation is not None:
        x0[nlp.layout.translation] = 1e3 * nlp.cartilage.translation_guess()
    return x0


def solve(
    problem: Problem,
    *,
    nlp: InstantNLP | None = None,
    progress: bool = True,
    force_bounds: Callable[[int, np.ndarray | None], tuple[np.ndarray, np.ndarray]] | None = None,
    starts: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] | None = None,
) -> Results:
    """Solve every instant of ``problem`` and return labelled results.

    Instants are solved in time order. The first (and any instant after a failed one) starts
    cold; the others start from the previous primal-dual solution when
    ``problem.options.warm_start`` is set. Failed instants are kept with their reason.

    ``force_bounds``, when given, is called before each instant ``k`` with the muscle forces
    (N) of instant ``k - 1`` (``None`` at the first instant and after an instant Ipopt did not
    solve) and returns the lower and upper bounds (N, one per element) of instant ``k``'s
    forces, which replace the default ``[0, f_max]``: the hook for bounds that depend on the
    previous solution (activation dynamics, :mod:`hipocp.muscles.hill`).

    Ctrl-C or SIGTERM during the loop raises :class:`hipocp.errors.Interrupted` (the instant
    being solved is abandoned; nothing is returned).

    ``starts``, when given, maps instant indices to primal-dual points ``(x, lam_x, lam_g)`` of
    an NLP of the same layout (e.g. the same instant of a study's previous run): instant ``k``
    is warm-started from ``starts[k]`` when present, rather than from instant ``k - 1``, and
    every solved instant's point is written back into it. A start changes the path of the
    iterates, not the solution (to the solver's tolerance).
    """
    with interruptible():
        return _solve(problem, nlp=nlp, progress=progress, force_bounds=force_bounds, starts=starts)


def _solve(problem, *, nlp, progress, force_bounds, starts) -> Results:
    nlp = nlp or build_nlp(problem)
    muscles = problem.model.muscle_set
    if nlp.mode != problem.mode or nlp.model.muscle_names != muscles.muscle_names:
        raise ValueError("the NLP was built for another problem (mode or model differ)")
    stance = problem.stance_loads()
    time_s, stance_pct = stance.time_s, stance.stance_pct

    def loads_at(k):
        return stance.loads[k]

    cart, opts = problem.cartilage, problem.options
    bw, n, m = nlp.body_weight_n, problem.n_instants, len(muscles.muscle_names)
    n_extra = len(muscles.extra_coordinates)
    lay = nlp.layout
    lbx, ubx = nlp.bounds()
    nlp.solvers.restart_qp()  # each run hot-starts qpOASES from its own instants only
    c0 = np.zeros(3) if cart is None else np.asarray(cart.head_centre_m, dtype=float)
    user = {k: np.asarray(v, dtype=float) for k, v in problem.parameter_values.items()}
    for name, values in user.items():
        if len(values) != n:
            raise ValueError(
                f"parameter {name!r} has {len(values)} rows, expected one per instant ({n})"
            )

    forces = np.full((n, m), np.nan)
    hcf, u_all = np.full((n, 3), np.nan), np.zeros((n, 3))
    f_res, m_res = np.full((n, 3), np.nan), np.full((n, 3), np.nan)
    extra_res = np.full((n, n_extra), np.nan)
    reserves = np.zeros((n, 3 + n_extra))
    hip = np.full((n, 3), np.nan)
    femur_rot = np.zeros((n, 3, 3))
    n_faces = 0 if cart is None else cart.n_faces
    pressures = None if cart is None else np.full((n, n_faces), np.nan)
    exact_force = None if cart is None else np.full((n, 3), np.nan)
    contact_res = np.full(n, np.nan) if problem.mode == "uncoupled" else None
    groups = list(dict.fromkeys(muscles.muscle_groups))
    member = np.array([[g == h for g in groups] for h in muscles.muscle_groups], dtype=float)
    n_lig = 0 if muscles.ligaments is None else len(muscles.ligaments)
    lig_forces = np.full((n, n_lig), np.nan)
    hcf_after_contact = np.full((n, 3), np.nan)
    lig_resultant = np.zeros((n, 3))
    records = []
    previous = None  # (x, lam_x, lam_g) of the last solved instant
    previous_u = None  # translation of the last successful contact-only solve
    previous_forces = None  # muscle forces (N) of the last instant Ipopt solved
    u_lim = None if cart is None else translation_bounds_mm(cart, opts)

    steps = range(n)  # tqdm, even disabled, creates a multiprocessing lock (an import)
    if progress:
        steps = tqdm(steps, desc=f"{problem.name} [{problem.mode}]")
    for k in steps:
        loads = loads_at(k)
        femur_rot[k] = loads.femur_rotation
        if loads.hip_rad is not None:
            hip[k] = loads.hip_rad
        if loads.f_max_n is not None or loads.f_min_n is not None:
            lbx, ubx = nlp.bounds(f_max_n=loads.f_max_n, f_min_n=loads.f_min_n)
        if force_bounds is not None:
            lower, upper = force_bounds(k, previous_forces)
            lbx, ubx = lbx.copy(), ubx.copy()
            lbx[lay.forces], ubx[lay.forces] = _checked_bounds(lower, upper, m, k, bw)
        pk = nlp.parameter_vector(loads, user={name: v[k] for name, v in user.items()})
        start = starts.get(k) if starts is not None and opts.warm_start else None
        if start is None and opts.warm_start:
            start = previous
        t0 = time.perf_counter()
        sol, stats, qp_failure = _solve_instant(nlp, pk, lbx, ubx, start)
        elapsed = time.perf_counter() - t0
        check_interrupt()
        x = np.asarray(sol["x"]).ravel()
        f_k = x[lay.forces] * bw
        forces[k] = f_k
        reserve_all = np.zeros(3 + n_extra) if lay.reserve is None else x[lay.reserve] * bw
        reserves[k] = reserve_all
        reserve = reserve_all[:3]
        reasons = []
        if not stats["success"]:
            reasons += [qp_failure] if qp_failure else []
            reasons.append(f"Ipopt: {stats['return_status']}")

        report = None  # the contact at this instant's translation (contact_report)
        if problem.mode == "coupled":
            u = x[lay.translation] * 1e-3
            report = contact_report(cart, u)
            joint_force, joint_moment = report[0], report[1]
        else:
            u = np.zeros(3)
            joint_force, joint_moment = x[lay.reaction] * bw, np.zeros(3)
        fr, mr = equilibrium_residuals(
            loads,
            f_k,
            translation_m=u,
            joint_force_n=joint_force,
            joint_moment_nm=joint_moment,
            head_centre_m=c0,
            reserve_nm=reserve,
            crosses_hip=muscles.crosses_hip,
            ligaments=muscles.ligaments,
        )
        f_res[k], m_res[k] = fr, mr
        if muscles.ligaments is not None:
            lig_forces[k] = ligament_forces(
                muscles.ligaments,
                loads.ligament_pelvis_points_m,
                loads.ligament_femur_points_m,
                translation_m=u,
            )[0]
            lig_resultant[k] = _ligament_resultant(muscles.ligaments, loads, u)
        if n_extra:
            extra_res[k] = loads.extra_arms_m @ f_k + loads.extra_loads_nm + reserve_all[3:]
            mr = np.concatenate([mr, extra_res[k]])
        force_res_bw = float(np.abs(fr).max() / bw)
        moment_res_bwm = float(np.abs(mr).max() / bw)
        if force_res_bw > opts.force_tol_bw:
            reasons.append(f"force residual {force_res_bw:.2e} BW > {opts.force_tol_bw:g}")
        if moment_res_bwm > opts.moment_tol_bwm:
            reasons.append(f"moment residual {moment_res_bwm:.2e} BW·m > {opts.moment_tol_bwm:g}")
        hcf[k] = joint_force
        iterations = int(stats["iter_count"])

        if problem.mode == "uncoupled":
            t1 = time.perf_counter()
            u_start = previous_u if previous_u is not None else cart.translation_guess(joint_force)
            lig_0 = (
                None
                if muscles.ligaments is None
                else _ligament_resultant(muscles.ligaments, loads, np.zeros(3))
            )
            target = joint_force
            for _ in range(LIGAMENT_SHARE_ITERATIONS):
                csol = nlp.contact_solver(
                    target,
                    start_m=u_start,
                    bound_mm=u_lim,
                    thickness_m=cart.thickness_m,
                    k_aggregate_pa=cart.aggregate_modulus_pa,
                )
                iterations += csol.iterations
                u = csol.translation_m
                if lig_0 is None or not csol.success:
                    break
                # the capsule takes its share once u is known: F_c(u) = R + L(0) - L(u),
                # a contraction (ligaments are far softer than the cartilage)
                new = joint_force + lig_0 - _ligament_resultant(muscles.ligaments, loads, u)
                converged = np.abs(new - target).max() <= 1e-14 * bw
                target, u_start = new, u
                if converged:
                    break
            elapsed += time.perf_counter() - t1
            check_interrupt()
            report = contact_report(cart, u)
            f_c = report[0]
            if lig_0 is not None:
                lig_u = _ligament_resultant(muscles.ligaments, loads, u)
                target = joint_force + lig_0 - lig_u
                lig_resultant[k] = lig_u
                hcf_after_contact[k] = f_c
                lig_forces[k] = ligament_forces(
                    muscles.ligaments,
                    loads.ligament_pelvis_points_m,
                    loads.ligament_femur_points_m,
                    translation_m=u,
                )[0]
            contact_res[k] = float(np.abs(f_c - target).max() / bw)
            if not csol.success:
                reasons.append(f"contact-only solve: {csol.reason}")
            if contact_res[k] > opts.force_tol_bw:
                reasons.append(
                    f"contact force misses the joint reaction by {contact_res[k]:.2e} BW"
                )
            previous_u = u if csol.success else None

        u_all[k] = u
        if cart is not None:
            _, _, p_exact, f_exact, depth = report or contact_report(cart, u)
            pressures[k], exact_force[k] = p_exact, f_exact
            if depth.max() >= 1.0:
                i = int(np.argmax(depth))
                reasons.append(
                    f"face {i} penetrates {depth[i]:.2f} of its local thickness (beyond the "
                    "cartilage: outside the foundation law)"
                )

        solved = not reasons
        terms = nlp.solvers.term_values(x, pk)
        records.append(
            InstantRecord(
                index=k,
                time_s=float(time_s[k]),
                stance_pct=float(stance_pct[k]),
                status=str(stats["return_status"]),
                success=bool(stats["success"]),
                solved=solved,
                reason="; ".join(reasons),
                iterations=iterations,
                solve_time_s=elapsed,
                force_residual_bw=force_res_bw,
                moment_residual_bwm=moment_res_bwm,
                terms={t.name: float(v) for t, v in zip(problem.terms, terms, strict=True)},
            )
        )
        previous = (
            (x, np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())
            if stats["success"]
            else None
        )
        if starts is not None and previous is not None:
            starts[k] = previous
        previous_forces = f_k.copy() if stats["success"] else None

    if problem.mode == "uncoupled" and muscles.ligaments is not None:
        hcf = hcf_after_contact  # the cartilage's share of the joint load
    hcf_femur = np.einsum("kji,kj->ki", femur_rot, hcf)  # R^T f, per instant
    # every instant at once: the net joint moments (of the loads alone) and each group's
    # moments at its solved forces
    every = [loads_at(k) for k in range(n)]
    net_moments = net_joint_moments_over(every, centre_m=c0)
    element_moments = hip_muscle_moments_over(every, forces, muscles.crosses_hip, centre_m=c0)
    group_moments = np.swapaxes(element_moments @ member, 1, 2)
    contact = {}
    if cart is not None:
        contact = _contact_summary(cart, pressures)
    return Results(
        problem_name=problem.name,
        mode=problem.mode,
        model_name=muscles.name,
        trial_name=problem.trial.name,
        trial_source=problem.trial.source,
        muscle_names=tuple(muscles.muscle_names),
        muscle_groups=tuple(muscles.muscle_groups),
        time_s=time_s,
        stance_pct=stance_pct,
        body_weight_n=bw,
        forces_n=forces,
        hcf_pelvis_n=hcf,
        hcf_femur_n=hcf_femur,
        translation_m=u_all,
        hip_angles_rad=hip,
        records=tuple(records),
        force_residual_n=f_res,
        moment_residual_nm=m_res,
        pressures_pa=pressures,
        exact_contact_force_n=exact_force,
        contact_residual_bw=contact_res,
        reserve_nm=reserves if lay.reserve is not None else None,
        extra_coordinates=muscles.extra_coordinates,
        extra_residual_nm=extra_res if n_extra else None,
        joint_moment_names=("hip_flexion", "hip_adduction", "hip_rotation")
        + tuple(muscles.extra_coordinates),
        net_joint_moments_nm=net_moments,
        hip_group_moments_nm=group_moments,
        ligament_names=() if muscles.ligaments is None else muscles.ligaments.names,
        ligament_bundles=() if muscles.ligaments is None else muscles.ligaments.bundles,
        ligament_forces_n=lig_forces if n_lig else None,
        ligament_resultant_n=lig_resultant if n_lig else None,
        ligament_slack_pose=None if muscles.ligaments is None else muscles.ligaments.slack_pose,
        **contact,
    )


def _solve_instant(nlp: InstantNLP, pk, lbx, ubx, start):
    """One instant's solution and solver statistics: by qpOASES where the NLP is a convex QP
    (its status prefixed ``qpOASES:``), by active-set Newton steps from ``start`` where the NLP
    has them (:attr:`InstantNLP.newton`; status ``Newton: converged``), otherwise, or where
    those fail (the third value then says how), by Ipopt from ``start`` (warm) or from the cold
    guess; the iterations then count the failed Newton steps too."""
    data = {"p": pk, "lbx": lbx, "ubx": ubx, "lbg": nlp.lbg, "ubg": nlp.ubg}
    qp_failure = ""
    if nlp.is_qp(pk):
        sol, stats = nlp.solve_qp(**data)
        g = np.asarray(sol["g"]).ravel()
        tol = 1e-3 * min(nlp.options.force_tol_bw, nlp.options.moment_tol_bwm)
        violation = np.maximum(nlp.lbg - g, g - nlp.ubg).max(initial=0.0)
        if stats["success"] and violation <= tol:
            stats["return_status"] = f"qpOASES: {stats['return_status']}"
            return sol, stats, ""
        status = stats["return_status"]
        if stats["success"]:
            status = f"solution off the constraints by {violation:.1e}"
        qp_failure = f"qpOASES: {status}, then Ipopt"
    newton_steps = 0
    if start is not None and nlp.newton is not None:
        opts = nlp.options
        result = active_set_newton(
            nlp.newton,
            pk,
            start,
            lbx=lbx,
            ubx=ubx,
            b=nlp.lbg,
            tol=opts.tol,
            constr_tol=1e-3 * min(opts.force_tol_bw, opts.moment_tol_bwm),
        )
        if result.success:
            sol = {"x": result.x, "lam_x": result.lam_x, "lam_g": result.lam_g, "g": result.g}
            stats = {
                "success": True,
                "return_status": f"Newton: {result.status}",
                "iter_count": result.iterations,
            }
            return sol, stats, ""
        newton_steps = result.iterations
        qp_failure = f"Newton: {result.status}, then Ipopt"
    if start is not None:
        solver, args = nlp.warm, {"x0": start[0], "lam_x0": start[1], "lam_g0": start[2]}
    else:
        solver, args = nlp.cold, {"x0": _initial_guess(nlp)}
    sol = solver(**data, **args)
    stats = dict(solver.stats())
    stats["iter_count"] += newton_steps
    return sol, stats, qp_failure


def _ligament_resultant(ligaments, loads, u) -> np.ndarray:
    tension, e = ligament_forces(
        ligaments, loads.ligament_pelvis_points_m, loads.ligament_femur_points_m, translation_m=u
    )
    return e @ tension


def _checked_bounds(lower, upper, m: int, k: int, bw: float):
    """Force bounds from a hook, checked and scaled to body weights."""
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if lower.shape != (m,) or upper.shape != (m,):
        raise ValueError(
            f"force_bounds at instant {k}: expected {m} lower and {m} upper bounds, got "
            f"shapes {lower.shape} and {upper.shape}"
        )
    if np.any(~np.isfinite(lower)) or np.any(np.isnan(upper)) or np.any(lower > upper):
        j = int(np.argmax(~np.isfinite(lower) | np.isnan(upper) | (lower > upper)))
        raise ValueError(
            f"force_bounds at instant {k}: element {j} has bounds [{lower[j]!r}, {upper[j]!r}] N"
        )
    return lower / bw, upper / bw


def _contact_summary(cart, pressures: np.ndarray) -> dict:
    """Peak and mean pressure over loaded faces, contact area (faces with d > 0), and the
    pressure-weighted centre of the loaded faces, per instant."""
    area = cart.mesh.areas_m2
    centroids = cart.face_x_m
    loaded = pressures > 0
    contact_area = loaded @ area
    load = pressures @ area
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(contact_area > 0, load / contact_area, 0.0)
        centre = (pressures * area) @ centroids / load[:, None]
    return {
        "peak_pressure_pa": pressures.max(axis=1),
        "mean_pressure_pa": mean,
        "contact_area_m2": contact_area,
        "pressure_centre_m": centre,
    }


class _CallableModule(types.ModuleType):
    """This module, callable as :func:`solve`.

    ``hipocp.solve`` is both this module and the function the package exports. Importing the
    module (``from hipocp.solve import solve`` anywhere) rebinds the package attribute
    ``hipocp.solve`` to the module, so ``hipocp.solve(problem)`` must work on the module too.
    """

    def __call__(self, problem: Problem, **options):
        return solve(problem, **options)


sys.modules[__name__].__class__ = _CallableModule
