"""Rigid instants of a quadratic objective solved as QPs (qpOASES), others by Ipopt.

The QP route must give Ipopt's answer (to Ipopt's tolerance) on the closed-form toy problems
and on OpenSim's tutorial stance, keep every custom term working (a term that is not quadratic,
or a quadratic that is not convex, goes to Ipopt) and report failures as before.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from test_analytic import F_GRF, RESERVE, B, _problem, _vertical

from hipocp.objectives import Term, builtin_term
from hipocp.solve import build_nlp, solve

SYNERGISTS = [_vertical("abd1", 0.07, 4e-4), _vertical("abd2", 0.04, 2e-4)]


def _both(problem):
    """The problem solved with the QP route and with Ipopt alone."""
    qp = solve(problem, progress=False)
    ipopt = solve(problem.with_options(qp=False), progress=False)
    return qp, ipopt


def _solver(res) -> set[str]:
    return {"qpOASES" if r.status.startswith("qpOASES") else "Ipopt" for r in res.records}


@pytest.mark.parametrize("mode", ["rigid", "uncoupled"])
def test_quadratic_stress_is_a_qp_with_ipopts_answer_and_the_closed_form(mode):
    from hipocp.generic.cartilage import generic_cartilage

    muscles = [*SYNERGISTS, _vertical("add", -0.03, 3e-4)]
    cartilage = generic_cartilage() if mode == "uncoupled" else None
    problem = _problem(muscles, mode=mode, cartilage=cartilage).with_options(**RESERVE)
    qp, ipopt = _both(problem)
    assert _solver(qp) == {"qpOASES"} and _solver(ipopt) == {"Ipopt"}
    assert qp.solved.all() and ipopt.solved.all()
    z, a = np.array([0.07, 0.04]), np.array([4e-4, 2e-4])
    expected = F_GRF * B * z * a**2 / np.sum(z**2 * a**2)
    np.testing.assert_allclose(qp.forces_n[:, :2], np.tile(expected, (3, 1)), rtol=1e-6)
    np.testing.assert_allclose(qp.forces_n, ipopt.forces_n, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(qp.hcf_pelvis_n, ipopt.hcf_pelvis_n, rtol=1e-6, atol=1e-5)
    np.testing.assert_allclose(qp.translation_m, ipopt.translation_m, atol=1e-10)


def test_min_max_with_its_linear_constraint_is_a_qp():
    problem = _problem(SYNERGISTS).with_options(**RESERVE).with_objective(builtin_term("min_max"))
    qp, ipopt = _both(problem)
    assert _solver(qp) == {"qpOASES"} and qp.solved.all()
    np.testing.assert_allclose(qp.forces_n, ipopt.forces_n, rtol=1e-4)


def test_a_term_that_is_not_quadratic_goes_to_ipopt():
    problem = _problem(SYNERGISTS).with_options(**RESERVE)
    cubed = problem.with_objective(builtin_term("activation_cubed"))
    assert build_nlp(cubed).quadratic is None
    res = solve(cubed, progress=False)
    assert _solver(res) == {"Ipopt"} and res.solved.all()
    # sum a^3 with a = f / f_max: f_j proportional to sqrt(z_j) f_max_j^(3/2)
    z, f_max = np.array([0.07, 0.04]), 1e7 * np.array([4e-4, 2e-4])
    w = np.sqrt(z) * f_max**1.5
    np.testing.assert_allclose(res.forces_n[0], F_GRF * B * w / np.sum(z * w), rtol=1e-5)


def test_a_quadratic_that_is_not_convex_goes_to_ipopt():
    def pull_apart(ctx):  # concave in the difference of the two forces
        return -((ctx.stresses_mpa[0] - ctx.stresses_mpa[1]) ** 2)

    problem = _problem(SYNERGISTS).with_options(**RESERVE)
    problem = problem.with_objective(
        builtin_term("stress_squared"), Term("pull_apart", pull_apart, weight=2.0)
    )
    nlp = build_nlp(problem)
    assert nlp.quadratic is not None and not nlp.quadratic.diagonal
    p = nlp.parameter_vector(problem.stance_loads().loads[0])
    assert not nlp.is_qp(p)
    res = solve(problem, nlp=nlp, progress=False)
    assert _solver(res) == {"Ipopt"}


def test_a_convex_custom_quadratic_is_a_qp_with_ipopts_answer():
    def together(ctx):
        return (ctx.stresses_mpa[0] - ctx.stresses_mpa[1]) ** 2

    problem = _problem(SYNERGISTS).with_options(**RESERVE)
    problem = problem.with_objective(
        builtin_term("stress_squared"), Term("together", together, weight=2.0)
    )
    qp, ipopt = _both(problem)
    assert _solver(qp) == {"qpOASES"} and qp.solved.all()
    np.testing.assert_allclose(qp.forces_n, ipopt.forces_n, rtol=1e-5)
    for a, b in zip(qp.records, ipopt.records, strict=True):
        assert a.terms == pytest.approx(b.terms, rel=1e-5)


def test_the_qp_prints_nothing(capfd):
    solve(_problem(SYNERGISTS).with_options(**RESERVE), progress=False)
    out, _ = capfd.readouterr()
    assert out == ""


def test_tutorial_stance_qp_against_a_tight_ipopt(shared_data):
    """On OpenSim's tutorial (rigid, whole leg, reserves), the QP solution is the optimum:
    Ipopt at a tolerance of 1e-12 lands on it."""
    from hipocp.opensim.problem import tutorial_problem

    problem, _ = tutorial_problem(shared_data, n_instants=6)
    qp = solve(problem, progress=False)
    tight = solve(problem.with_options(qp=False, tol=1e-12), progress=False)
    assert _solver(qp) == {"qpOASES"} and qp.solved.all() and tight.solved.all()
    bw = qp.body_weight_n
    np.testing.assert_allclose(qp.forces_n / bw, tight.forces_n / bw, atol=1e-6)
    np.testing.assert_allclose(qp.hcf_pelvis_n / bw, tight.hcf_pelvis_n / bw, atol=1e-6)
    objective = [r.terms["activation_squared"] for r in qp.records]
    np.testing.assert_allclose(objective, [r.terms["activation_squared"] for r in tight.records])
    assert ca.has_conic("qpoases")


def test_buffered_calls_give_casadis_own_results_bit_for_bit(shared_data):
    """The QP solver, the Hessian check and the term values called through their buffers
    (:class:`hipocp.nlp.NumpyFunction`) give what CasADi's own calls give, instant after
    instant (the hot-started QP too), statistics included."""
    from hipocp.buffers import NumpyFunction
    from hipocp.opensim.problem import tutorial_problem
    from hipocp.solvers import quiet_stdout

    problem, _ = tutorial_problem(shared_data, n_instants=12)
    nlp = build_nlp(problem)
    opts = {"printLevel": "none", "sparse": True, "error_on_fail": False, "print_time": False}
    with quiet_stdout():
        own = ca.qpsol("own", "qpoases", nlp.solvers._nlp, opts)
    nlp.solvers.restart_qp()
    terms = NumpyFunction(nlp.term_values)
    iterations = 0
    for loads in problem.stance_loads().loads:
        p = nlp.parameter_vector(loads)
        lbx, ubx = nlp.bounds(f_max_n=loads.f_max_n, f_min_n=loads.f_min_n)
        data = {"p": p, "lbx": lbx, "ubx": ubx, "lbg": nlp.lbg, "ubg": nlp.ubg}
        sol, stats = nlp.solve_qp(**data)
        with quiet_stdout():
            ref = own(**data)
        assert stats["iter_count"] == own.stats()["iter_count"]
        iterations += stats["iter_count"]
        assert stats["return_status"] == own.stats()["return_status"]
        for key in ("x", "f", "g", "lam_x", "lam_g"):
            np.testing.assert_array_equal(sol[key], np.asarray(ref[key]).ravel())
        x = sol["x"]
        expected = np.asarray(nlp.term_values(x, p)).ravel()
        np.testing.assert_array_equal(terms(x, p)["terms"], expected)
        np.testing.assert_array_equal(terms(p=p, x=x)["terms"], expected)
        np.testing.assert_array_equal(nlp.solvers.term_values(x, p), expected)
    np.testing.assert_array_equal(terms(p=p)["terms"], np.asarray(nlp.term_values(0, p)).ravel())
    assert iterations > 12  # the active set changed along the stance


def test_a_buffered_function_refuses_sparse_outputs():
    from hipocp.buffers import NumpyFunction

    x = ca.MX.sym("x", 2)
    with pytest.raises(ValueError, match="output 'y' is not dense"):
        NumpyFunction(ca.Function("f", [x], [ca.diag(ca.vertcat(x[0], 0))], ["x"], ["y"]))
