"""The contact force's hand-written derivatives against CasADi's automatic ones.

The face sum of :mod:`hipocp.contact.facesum` must give the force of
:func:`hipocp.contact.foundation.contact_state`, its Jacobian and the Hessian of any weighted sum
of its components to rounding, for a congruent cartilage and for per-face gaps, thicknesses and
normal factors, and the coupled NLP must solve to the same numbers with either.
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from shared_inputs import incongruent

from hipocp.contact import facesum
from hipocp.contact.foundation import contact_state
from hipocp.generic.cartilage import generic_cartilage
from hipocp.problem import default_problem
from hipocp.solve import solve


def _incongruent(cartilage):
    return incongruent(cartilage, seed=7)


@pytest.mark.parametrize("kind", ["congruent", "incongruent"])
def test_force_jacobian_and_hessian_match_automatic_derivatives(kind):
    cart = generic_cartilage()
    cart = cart if kind == "congruent" else _incongruent(cart)
    assert facesum.supported(cart)
    u, h, k = ca.MX.sym("u", 3), ca.MX.sym("h"), ca.MX.sym("k")
    _, force_ad, _ = contact_state(cart, u, thickness=h, k_aggregate=k)
    force_hand = k / h * facesum.contact_force_function(cart)(u)
    weights = ca.DM([0.3, -1.2, 0.7])

    def outputs(f):
        lagrangian = ca.dot(weights, f)
        return ca.Function("f", [u, h, k], [f, ca.jacobian(f, u), ca.hessian(lagrangian, u)[0]])

    args = (1.3 * cart.translation_guess(), 1.1 * cart.thickness_m, cart.aggregate_modulus_pa)
    loaded = contact_state(cart, args[0], smooth=False)[0] > 0
    assert 10 < loaded.sum() < cart.n_faces  # some faces loaded, others not
    expected = outputs(force_ad)(*args)
    for a, b in zip(expected, outputs(force_hand)(*args), strict=True):
        a, b = np.asarray(a), np.asarray(b)
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-12 * np.abs(a).max())
    # the same three from one evaluation of the faces, the tensor contracted with the weights
    scale = args[2] / args[1]
    parts = facesum.contact_parts(cart)(args[0], scale * weights)
    for a, b in zip(expected, (scale * parts[0], scale * parts[1], parts[2]), strict=True):
        a, b = np.asarray(a), np.asarray(b)
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-12 * np.abs(a).max())


def test_unsupported_cartilage_is_refused():
    cart = replace(generic_cartilage(), law="log")
    assert not facesum.supported(cart)
    with pytest.raises(ValueError, match="linear law and a spherical head"):
        facesum.contact_force_function(cart)


def test_coupled_solve_is_the_same_with_either_derivatives():
    problem = default_problem(n_instants=6).with_options(newton=False)  # Ipopt at every instant
    hand = solve(problem, progress=False)
    auto = solve(problem.with_options(contact_derivatives="ad"), progress=False)
    assert hand.solved.all() and auto.solved.all()
    assert [r.iterations for r in hand.records] == [r.iterations for r in auto.records]
    np.testing.assert_allclose(hand.forces_n, auto.forces_n, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(hand.translation_m, auto.translation_m, rtol=0, atol=1e-13)
    np.testing.assert_allclose(hand.hcf_pelvis_n, auto.hcf_pelvis_n, rtol=1e-9, atol=1e-8)
