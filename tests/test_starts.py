"""Warm starts from an earlier run of the same layout (the studies' reuse of solutions)."""

from __future__ import annotations

import numpy as np

from hipocp.problem import default_problem
from hipocp.solve import build_nlp, solve
from hipocp.studies.engine import solve_cached, start_signature


def test_starts_from_an_earlier_run_change_the_path_not_the_solution():
    base = default_problem(n_instants=6)
    starts = {}
    first = solve(base, progress=False, starts=starts)
    assert sorted(starts) == list(range(6))  # every solved instant's point is kept
    stiffer = base.with_cartilage(base.cartilage.with_modulus(1.3 * base.cartilage.modulus_pa))
    nlp = build_nlp(stiffer)
    alone = solve(stiffer, nlp=nlp, progress=False)
    started = solve(stiffer, nlp=nlp, progress=False, starts=dict(starts))
    assert alone.solved.all() and started.solved.all() and first.solved.all()
    bw = alone.body_weight_n
    np.testing.assert_allclose(started.hcf_pelvis_n / bw, alone.hcf_pelvis_n / bw, atol=1e-5)
    np.testing.assert_allclose(started.translation_m, alone.translation_m, atol=1e-8)
    np.testing.assert_allclose(started.forces_n / bw, alone.forces_n / bw, atol=1e-5)
    its_alone = sum(r.iterations for r in alone.records)
    its_started = sum(r.iterations for r in started.records)
    assert its_started < its_alone


def test_start_signature_ignores_the_cartilage_only():
    base = default_problem(n_instants=6)
    thinner = base.with_cartilage(base.cartilage.with_thickness(0.003))
    assert start_signature(base) == start_signature(thinner)
    assert start_signature(base) != start_signature(base.with_instants(7))
    assert start_signature(base) != start_signature(base.with_mode("uncoupled"))


def test_solve_cached_reuses_starts_on_request():
    base = default_problem(n_instants=6)
    softer = base.with_cartilage(base.cartilage.with_modulus(0.8 * base.cartilage.modulus_pa))
    solve_cached(base, reuse_starts=True)
    reused = solve_cached(softer, reuse_starts=True)
    fresh = solve_cached(softer)
    assert reused.solved.all() and fresh.solved.all()
    assert sum(r.iterations for r in reused.records) < sum(r.iterations for r in fresh.records)
    np.testing.assert_allclose(reused.translation_m, fresh.translation_m, atol=1e-8)


def test_cached_stance_keeps_the_inertial_loads():
    """A study worker's cached stance is the problem's own stance, inertia included: with and
    without inertia the cached loads differ, each equal to :meth:`Problem.stance_loads`."""
    from dataclasses import replace

    from hipocp.studies.engine import cached_stance

    base = default_problem(n_instants=6)
    assert base.inertia
    quasi_static = replace(base, inertia=False)
    for problem in (base, quasi_static):
        cached, own = cached_stance(problem).trial, problem.stance_loads()
        for a, b in zip(cached.loads, own.loads, strict=True):
            for name, value in vars(a).items():
                if value is not None:
                    np.testing.assert_array_equal(value, getattr(b, name), err_msg=name)
    assert all(x.inertial_force_n is not None for x in cached_stance(base).trial.loads)
    assert all(x.inertial_force_n is None for x in cached_stance(quasi_static).trial.loads)
