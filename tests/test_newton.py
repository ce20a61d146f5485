"""The primal-dual active-set Newton method of :mod:`hipocp.newton` against analytic optima, and
the coupled solve with it against Ipopt at a tight tolerance."""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import brentq

import hipocp.solve as solve_module
from hipocp.newton import NewtonResult, active_set_newton, kkt_function
from hipocp.problem import default_problem
from hipocp.solve import build_nlp, solve


def _kkt(f_of, g_of, n, n_p):
    x, p = ca.MX.sym("x", n), ca.MX.sym("p", n_p)
    g = g_of(x, p)
    return kkt_function(x, p, f_of(x, p), g, ca.MX.sym("lam", g.numel()))


def test_separable_qp_with_both_bounds_active_is_solved_exactly():
    # min sum(w x^2 / 2 - a x) s.t. sum(x) = b, 0 <= x <= h: x_i = clip((a_i - lam) / w_i, 0, h_i)
    w = np.array([1.0, 2.0, 0.5, 4.0, 1.5, 3.0])
    a = np.array([3.0, -1.0, 2.5, 8.0, 0.2, 1.0])
    h = np.array([1.0, 1.0, 4.0, 0.5, 2.0, 2.0])
    b = 3.0
    kkt = _kkt(lambda x, p: ca.sum1(ca.DM(w) * x**2 / 2 - p * x), lambda x, p: ca.sum1(x), 6, 6)

    def x_of(lam):
        return np.clip((a - lam) / w, 0, h)

    lam = brentq(lambda m: x_of(m).sum() - b, -50, 50, xtol=1e-15)
    expected = x_of(lam)
    assert np.any(expected == 0) and np.any(expected == h)  # both kinds of bound active
    zero = np.zeros(6)
    res = active_set_newton(
        kkt, a, (zero, zero, np.zeros(1)), lbx=zero, ubx=h, b=np.array([b]), tol=1e-12,
        constr_tol=1e-12,
    )  # fmt: skip
    assert res.success, res.status
    np.testing.assert_allclose(res.x, expected, rtol=0, atol=1e-13)
    np.testing.assert_allclose(res.lam_g, [lam], rtol=1e-12)
    at_upper, at_lower = expected == h, expected == 0
    assert np.all(res.lam_x[at_upper] > 0) and np.all(res.lam_x[at_lower] < 0)
    assert np.all(res.lam_x[~(at_upper | at_lower)] == 0)
    # stationarity in CasADi's convention: grad f + lam_g * grad g + lam_x = 0
    np.testing.assert_allclose(w * res.x - a + res.lam_g[0] + res.lam_x, 0, atol=1e-12)


def test_nonlinear_constraint_with_an_active_bound():
    # the point of the unit circle nearest to (2, 1) with x0 <= 0.5: (0.5, sqrt(0.75))
    kkt = _kkt(lambda x, p: ca.sumsqr(x - p), lambda x, p: ca.sumsqr(x), 2, 2)
    res = active_set_newton(
        kkt, np.array([2.0, 1.0]), (np.array([0.6, 0.8]), np.zeros(2), np.zeros(1)),
        lbx=np.full(2, -np.inf), ubx=np.array([0.5, np.inf]), b=np.array([1.0]), tol=1e-12,
        constr_tol=1e-14,
    )  # fmt: skip
    assert res.success, res.status
    np.testing.assert_allclose(res.x, [0.5, np.sqrt(0.75)], rtol=0, atol=1e-14)
    assert res.lam_x[0] > 0 and res.lam_x[1] == 0
    assert res.iterations <= 8


def test_hand_written_term_gives_the_automatic_derivatives():
    # g = (x0 + sin(x1) x2, x0 x2): sin(x1) x2 as a placeholder with its derivatives by hand
    x, p, lam = ca.MX.sym("x", 3), ca.MX.sym("p", 1), ca.MX.sym("lam", 2)
    f = ca.sumsqr(x - p) + x[0] ** 4
    auto = kkt_function(x, p, f, ca.vertcat(x[0] + ca.sin(x[1]) * x[2], x[0] * x[2]), lam)
    held = ca.MX.sym("held")
    s, c = ca.sin(x[1]), ca.cos(x[1])
    grad_term = ca.horzcat(0, c * x[2], s)  # of sin(x1) x2
    hess_term = lam[0] * ca.blockcat([[0, 0, 0], [0, -s * x[2], c], [0, c, 0]])
    hand = kkt_function(
        x, p, f, ca.vertcat(x[0] + held, x[0] * x[2]), lam, placeholders=[held],
        values=[s * x[2]], extra_jacobian=ca.vertcat(grad_term, ca.DM.zeros(1, 3)),
        extra_hessian=hess_term,
    )  # fmt: skip
    point = (np.array([0.3, 1.1, -0.7]), np.array([0.2]), np.array([1.5, -0.4]))
    for a, b in zip(auto(*point), hand(*point), strict=True):
        np.testing.assert_allclose(b, a, rtol=1e-14, atol=1e-14)


def test_singular_newton_system_is_reported():
    # no curvature and one constraint on two free unknowns: the Newton system is singular
    kkt = _kkt(lambda x, p: 0 * ca.sum1(x), lambda x, p: ca.sum1(x), 2, 0)
    res = active_set_newton(
        kkt, np.zeros(0), (np.zeros(2), np.zeros(2), np.zeros(1)), lbx=np.full(2, -np.inf),
        ubx=np.full(2, np.inf), b=np.array([1.0]), tol=1e-10, constr_tol=1e-12,
    )  # fmt: skip
    assert not res.success and res.status == "singular Newton system"


@pytest.fixture(scope="module")
def coupled_runs():
    problem = default_problem(n_instants=21).prepared()
    return {
        "newton": solve(problem, progress=False),
        "ipopt": solve(problem.with_options(newton=False), progress=False),
        "tight": solve(problem.with_options(newton=False, tol=1e-12), progress=False),
    }


def test_coupled_default_agrees_with_ipopt_at_a_tight_tolerance(coupled_runs):
    newton, ipopt, tight = (coupled_runs[k] for k in ("newton", "ipopt", "tight"))
    assert newton.solved.all() and tight.solved.all()
    by_newton = np.array([r.status.startswith("Newton:") for r in newton.records])
    assert not by_newton[0]  # the first instant starts cold, with Ipopt
    assert by_newton.sum() >= 15
    # the Newton instants end at the exact active set: nearer Ipopt at 1e-12 than Ipopt at 1e-8
    near = np.abs(newton.forces_n - tight.forces_n)[by_newton].max()
    default = np.abs(ipopt.forces_n - tight.forces_n)[by_newton].max()
    assert near < 1e-4 and near < 0.01 * default  # measured 1.5e-5 N against 5.9e-3 N
    np.testing.assert_allclose(
        newton.translation_m[by_newton], tight.translation_m[by_newton], rtol=0, atol=1e-11
    )
    # HCF of every instant, the three solved by Ipopt (at 1e-8) included: 2.0e-3 N measured
    np.testing.assert_allclose(newton.hcf_pelvis_n, tight.hcf_pelvis_n, rtol=0, atol=5e-3)


def test_failed_newton_instant_goes_to_ipopt(monkeypatch):
    def failing(kkt, p, start, **kw):
        return NewtonResult(start[0], start[1], start[2], np.zeros(8), False, 3, "made to fail")

    problem = default_problem(n_instants=4)
    nlp = build_nlp(problem)
    reference = solve(problem, nlp=replace(nlp, newton=None), progress=False)  # Ipopt only
    monkeypatch.setattr(solve_module, "active_set_newton", failing)
    res = solve(problem, nlp=nlp, progress=False)
    assert res.solved.all()
    assert all(r.status == "Solve_Succeeded" for r in res.records)
    # Ipopt from the same warm start: the same iterates, plus the three failed Newton steps
    assert [r.iterations for r in res.records[1:]] == [
        r.iterations + 3 for r in reference.records[1:]
    ]
    np.testing.assert_array_equal(res.forces_n, reference.forces_n)


@pytest.mark.parametrize("slack", ["default", "neutral"])
def test_kkt_parts_by_hand_equal_the_automatic_ones(slack):
    # the coupled NLP's Newton parts (contact, muscle lines and ligaments by hand) against
    # CasADi's derivatives of the NLP Ipopt solves, at an instant's solution and other
    # multipliers; with the neutral slack lengths the capsule carries load there
    kw = {} if slack == "default" else {"ligament_slack": slack}
    problem = default_problem(n_instants=11, **kw).prepared()
    nlp = build_nlp(problem)
    res = solve(problem, nlp=nlp, progress=False)
    graph = nlp.solvers._nlp
    x_sym, g = graph["x"], graph["g"]
    auto = kkt_function(x_sym, graph["p"], graph["f"], g, ca.MX.sym("lam", g.numel()))
    k = 5
    lay, bw = nlp.layout, res.body_weight_n
    x = np.zeros(lay.n_x)
    x[lay.forces] = res.forces_n[k] / bw
    x[lay.translation] = 1e3 * res.translation_m[k]
    pk = nlp.parameter_vector(problem.stance_loads().loads[k])
    lam = np.random.default_rng(3).normal(size=g.numel())
    assert np.abs(res.translation_m[k]).max() > 1e-5 and res.forces_n[k].max() > 100
    assert (res.ligament_forces_n[k].max() > 0.5) == (slack == "neutral")
    for a, b in zip(auto(x, pk, lam), nlp.newton(x, pk, lam), strict=True):
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(a).max()))
