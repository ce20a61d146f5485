"""The cartilage's faces as parameters of one coupled NLP (a Monte Carlo study's sampled
geometry): the padded face sum is the face sum, a sample is solved as by an NLP built for it,
padding changes nothing, and what cannot be a parameter is refused by name.
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from shared_inputs import incongruent

from hipocp.contact import facesum
from hipocp.generic.cartilage import generic_cartilage
from hipocp.problem import default_problem
from hipocp.solve import build_nlp, solve
from hipocp.studies.distributions import ContactDistributions
from hipocp.studies.montecarlo import _run_sample, face_capacity, sample_cartilage


def _incongruent(cartilage):
    return incongruent(cartilage, seed=3)


@pytest.mark.parametrize("kind", ["congruent", "incongruent"])
def test_padded_face_table_gives_the_face_sum_and_its_derivatives_exactly(kind):
    cart = generic_cartilage(n_faces=800)
    cart = cart if kind == "congruent" else _incongruent(cart)
    capacity = cart.n_faces + 137
    table = facesum.face_table(cart, capacity)
    assert table.shape == (7, capacity)
    assert np.all(table[5:, cart.n_faces :] == 0)  # padding: no weight, no pressure
    u = ca.MX.sym("u", 3)
    faces = facesum.face_symbols(capacity)
    weights = ca.DM([0.3, -1.2, 0.7])

    def outputs(g, inputs):
        lagrangian = ca.dot(weights, g)
        return ca.Function("f", inputs, [g, ca.jacobian(g, u), ca.hessian(lagrangian, u)[0]])

    fixed = outputs(facesum.contact_force_function(cart)(u), [u])
    g_param = facesum.parametric_force_function(capacity, cart.smoothing_m)(u, *faces[:6])
    param = outputs(g_param, [u, *faces[:6]])
    u0 = 1.3 * cart.translation_guess()
    loaded = facesum.table_pressures([ca.DM(row) for row in table], ca.DM(u0), cart.smoothing_m)
    assert np.all(np.asarray(loaded)[cart.n_faces :] == 0)
    for a, b in zip(fixed(u0), param(u0, *table[:6]), strict=True):
        a, b = np.asarray(a), np.asarray(b)
        assert np.abs(a).max() > 0
        np.testing.assert_allclose(b, a, rtol=1e-13, atol=1e-15 * np.abs(a).max())


def _sample_problems(n_instants=5):
    problem = default_problem(n_instants=n_instants)
    problem = replace(problem, trial=problem.stance_loads())
    draws = ContactDistributions()
    carts = [sample_cartilage(problem.cartilage, draws.sample(0, i), n_faces=900) for i in (0, 1)]
    assert carts[0].n_faces != carts[1].n_faces
    return [problem.with_cartilage(c).with_mode("coupled") for c in carts]


def test_one_nlp_with_the_faces_as_parameters_solves_each_sample_as_its_own_nlp():
    first, second = _sample_problems()
    shared = build_nlp(first, face_capacity=950)
    for run in (first, second, first):  # and back: nothing of a sample stays in the NLP
        own = solve(run, progress=False)
        reused = solve(run, nlp=shared.with_cartilage(run.cartilage), progress=False)
        assert own.solved.all() and reused.solved.all()
        assert [r.iterations for r in own.records] == [r.iterations for r in reused.records]
        for name in ("forces_n", "translation_m", "hcf_pelvis_n", "pressures_pa"):
            a, b = getattr(own, name), getattr(reused, name)
            np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-12 * np.abs(a).max())
        np.testing.assert_allclose(reused.summary()["peak_pressure_mpa"], own.summary()[
            "peak_pressure_mpa"
        ], rtol=1e-9)  # fmt: skip


def test_padding_changes_nothing():
    run = _sample_problems()[1]
    n = run.cartilage.n_faces
    tight = solve(run, nlp=build_nlp(run, face_capacity=n), progress=False)
    padded = solve(run, nlp=build_nlp(run, face_capacity=n + 500), progress=False)
    assert tight.solved.all()
    assert [r.iterations for r in tight.records] == [r.iterations for r in padded.records]
    np.testing.assert_array_equal(padded.forces_n, tight.forces_n)
    np.testing.assert_array_equal(padded.translation_m, tight.translation_m)
    np.testing.assert_array_equal(padded.pressures_pa, tight.pressures_pa)


def test_what_cannot_be_a_parameter_is_refused():
    first, second = sorted(_sample_problems(n_instants=2), key=lambda r: r.cartilage.n_faces)
    shared = build_nlp(first, face_capacity=first.cartilage.n_faces)
    with pytest.raises(ValueError, match=f"has {second.cartilage.n_faces} faces, more than"):
        shared.with_cartilage(second.cartilage)
    with pytest.raises(ValueError, match="smoothing_m"):
        shared.with_cartilage(replace(first.cartilage, smoothing_m=1e-8))
    with pytest.raises(ValueError, match="law"):
        shared.with_cartilage(replace(first.cartilage, law="log"))
    with pytest.raises(ValueError, match="mode 'rigid' \\(coupled only\\)"):
        build_nlp(first.with_mode("rigid"), face_capacity=3000)
    with pytest.raises(ValueError, match="contact_derivatives 'ad'"):
        build_nlp(first.with_options(contact_derivatives="ad"), face_capacity=3000)
    with pytest.raises(ValueError, match="more than face_capacity 10"):
        build_nlp(first, face_capacity=10)


def test_monte_carlo_sample_is_the_same_with_the_faces_as_parameters():
    problem = default_problem(n_instants=4)
    draws = ContactDistributions()
    for i in (0, 1):
        sample = draws.sample(3, i)
        own = _run_sample(problem, sample, 900, False)
        shared = _run_sample(problem, sample, 900, True)
        assert shared["instants_solved"] == 4
        for key, value in own.items():
            if key == "solve_time_s":
                continue
            if isinstance(value, float):
                # to the solvers' tolerance: the two paths start the instants differently
                assert shared[key] == pytest.approx(value, rel=1e-6, abs=1e-9), key
            else:
                assert shared[key] == value, key
    assert face_capacity(2400) == 2448
    assert face_capacity(2400, 2500) == 2550


def test_cache_keys_follow_the_problems_content_not_its_objects():
    from hipocp.studies.engine import start_signature, structural_signature

    a, b = default_problem(n_instants=3), default_problem(n_instants=3)
    assert a.model is not b.model
    assert start_signature(a) == start_signature(b)
    assert structural_signature(a) == structural_signature(b)
    assert start_signature(a) != start_signature(a.with_instants(4))
    lighter = replace(a, model=replace(a.model, body_mass_kg=a.model.body_mass_kg * 0.9))
    assert structural_signature(a) != structural_signature(lighter)
    assert structural_signature(a, face_capacity=2448) != structural_signature(a)
