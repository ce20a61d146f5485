"""The contact-only step of the uncoupled route (damped Newton) against an Ipopt solve of the
same square system, and its failures flagged with a reason."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from hipocp.contact.foundation import contact_state
from hipocp.contact.inverse import contact_only_solver
from hipocp.nlp import SolverOptions, translation_bounds_mm
from hipocp.problem import default_problem
from hipocp.solve import solve
from hipocp.solvers import ipopt_options


def ipopt_contact_only(cart, bw):
    """Reference: F_c(u) = target as an Ipopt problem with a zero objective, with the NLP's
    Ipopt options (the route the Newton step replaced); ``target`` (BW) is its parameter."""
    u_mm, target = ca.SX.sym("u_mm", 3), ca.SX.sym("target_bw", 3)
    _, f_c, _ = contact_state(cart, u_mm * 1e-3)
    solver = ca.nlpsol(
        "ref",
        "ipopt",
        {"x": u_mm, "p": target, "f": 0, "g": f_c / bw - target},
        ipopt_options(SolverOptions(), warm=False),
    )

    def run(target_n, start_m, bound_mm):
        sol = solver(x0=start_m * 1e3, p=target_n / bw, lbx=-bound_mm, ubx=bound_mm, lbg=0, ubg=0)
        assert solver.stats()["success"], solver.stats()["return_status"]
        return np.asarray(sol["x"]).ravel() * 1e-3

    return run


@pytest.fixture(scope="module")
def uncoupled():
    """The default without its ligaments: the contact-only step then carries the rigid
    reaction itself (with ligaments it carries the cartilage's share of it, tested in
    test_default_problem.py)."""
    problem = default_problem(n_instants=14, mode="uncoupled")
    problem = replace(problem, model=problem.model.without_ligaments())
    return problem, solve(problem, progress=False)


@pytest.mark.slow
def test_newton_matches_ipopt_on_the_default(uncoupled):
    problem, res = uncoupled
    cart, bw = problem.cartilage, res.body_weight_n
    assert res.solved.all()
    bound = translation_bounds_mm(cart, SolverOptions())
    reference = ipopt_contact_only(cart, bw)
    for k in range(res.n_instants):
        target = res.hcf_pelvis_n[k]
        ref = reference(target, cart.translation_guess(target), bound)
        # translations agree to 1e-9 mm, and so do the contact forces to 1e-9 BW
        np.testing.assert_allclose(res.translation_m[k] * 1e3, ref * 1e3, rtol=0, atol=1e-9)
        _, f_new, _ = contact_state(cart, res.translation_m[k])
        _, f_ref, _ = contact_state(cart, ref)
        np.testing.assert_allclose(f_new / bw, f_ref / bw, rtol=0, atol=1e-9)
        np.testing.assert_allclose(f_new / bw, target / bw, rtol=0, atol=1e-11)
    assert res.contact_residual_bw.max() < 1e-11


def test_newton_from_a_cold_start_reaches_the_warm_start_root(uncoupled):
    problem, res = uncoupled
    cart, bw = problem.cartilage, res.body_weight_n
    solver = contact_only_solver(cart, bw)
    bound = translation_bounds_mm(cart, SolverOptions())
    k = int(np.argmax(np.linalg.norm(res.hcf_pelvis_n, axis=1)))
    out = solver(res.hcf_pelvis_n[k], start_m=np.zeros(3), bound_mm=bound)
    assert out.success, out.reason
    assert out.residual_bw <= solver.tol_bw
    np.testing.assert_allclose(out.translation_m, res.translation_m[k], rtol=0, atol=1e-12)


def test_unreachable_force_is_a_failure_with_its_reason(uncoupled):
    problem, res = uncoupled
    cart, bw = problem.cartilage, res.body_weight_n
    solver = contact_only_solver(cart, bw)
    bound = translation_bounds_mm(cart, SolverOptions())
    # a pull on the head out of the cup: no compression can carry it
    outward = 2.0 * bw * cart.dome_direction
    out = solver(outward, start_m=cart.translation_guess(), bound_mm=bound)
    assert not out.success
    assert out.reason
    assert out.residual_bw > 1.0
    # a push of 500 BW needs more than the translation bound
    out = solver(-500 * bw * cart.dome_direction, start_m=np.zeros(3), bound_mm=bound)
    assert not out.success
    assert "translation bound" in out.reason


def test_a_failed_contact_only_step_flags_its_instant():
    # a bound of 1 % of the thickness (0.04 mm) keeps the head inside a 0.5 mm clearance
    from hipocp.generic.cartilage import generic_cartilage

    problem = (
        default_problem(n_instants=3, mode="uncoupled")
        .with_cartilage(generic_cartilage(clearance_m=0.5e-3))
        .with_options(translation_bound=0.01)
    )
    res = solve(problem, progress=False)
    assert not res.solved.any()
    for record in res.records:
        assert record.success  # the rigid NLP solved; the contact-only step did not
        assert "contact-only solve: " in record.reason
        assert "contact force misses the joint reaction" in record.reason
