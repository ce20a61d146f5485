"""Hill-type curves at known points, fibre geometry, force bounds, activation dynamics."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hipocp.muscles import hill
from hipocp.muscles.hill import CARDIFF, THELEN2003

SETS = [CARDIFF, THELEN2003]


@pytest.mark.parametrize("curves", SETS, ids=lambda c: c.name)
def test_active_force_length_is_one_at_the_optimal_length(curves):
    assert hill.active_force_length(1.0, curves) == 1.0
    width = np.sqrt(curves.active_width)
    assert hill.active_force_length([1 - width, 1 + width], curves) == pytest.approx(
        [np.exp(-1)] * 2, rel=1e-15
    )


@pytest.mark.parametrize("curves", [THELEN2003], ids=lambda c: c.name)
def test_passive_force_length_is_zero_below_optimal_and_one_at_the_strain(curves):
    e0, k = curves.passive_strain, curves.passive_shape
    assert np.all(hill.passive_force_length([0.5, 0.9, 1.0], curves) == 0.0)
    assert hill.passive_force_length(1 + e0, curves) == pytest.approx(1.0, rel=1e-14)
    half = (np.exp(k * 0.5) - 1) / (np.exp(k) - 1)
    assert hill.passive_force_length(1 + e0 / 2, curves) == pytest.approx(half, rel=1e-14)


@pytest.mark.parametrize("curves", [THELEN2003], ids=lambda c: c.name)
def test_force_velocity_shape_at_rest_and_the_limits(curves):
    af, flen = curves.fv_curvature, curves.fv_eccentric_max
    fv = hill.force_velocity
    assert fv(0.0, curves) == 1.0
    assert fv(-1.0, curves) == 0.0 and fv(-3.0, curves) == 0.0
    assert fv(1e9, curves) == pytest.approx(flen, rel=1e-8)
    # Hill's hyperbola on the concentric side
    assert fv(-0.5, curves) == pytest.approx(0.5 / (1 + 0.5 / af), rel=1e-15)
    # the eccentric slope at rest is twice the concentric one (Thelen 2003)
    h = 1e-7
    up, down = (fv(h, curves) - 1) / h, (1 - fv(-h, curves)) / h
    assert up == pytest.approx(2 * (1 + 1 / af), rel=1e-5)
    assert down == pytest.approx(1 + 1 / af, rel=1e-5)
    v = np.linspace(-1, 5, 601)
    assert np.all(np.diff(fv(v, curves)) > 0)


@pytest.mark.parametrize("curves", [THELEN2003], ids=lambda c: c.name)
def test_tendon_curve_toe_and_linear_parts(curves):
    e0, e_toe, f_toe = curves.tendon_strain, curves.tendon_toe_strain, curves.tendon_toe_force
    assert e_toe == pytest.approx(0.609 * e0, rel=1e-3)  # Thelen's rounded value
    assert np.all(hill.tendon_force([-0.01, 0.0], curves) == 0.0)
    assert hill.tendon_force(e_toe, curves) == pytest.approx(f_toe, rel=1e-14)
    assert hill.tendon_force(e0, curves) == pytest.approx(1.0, rel=1e-14)
    h = 1e-9
    left = (hill.tendon_force(e_toe, curves) - hill.tendon_force(e_toe - h, curves)) / h
    right = (hill.tendon_force(e_toe + h, curves) - hill.tendon_force(e_toe, curves)) / h
    assert left == pytest.approx(right, rel=1e-5)


def test_curve_sets_activation_constants_and_provenance():
    assert CARDIFF.tau_act_s == 0.012 and CARDIFF.beta == 0.5
    assert CARDIFF.tau_deact_s == pytest.approx(0.024)
    assert THELEN2003.tau_deact_s == pytest.approx(0.050)
    assert hill.curve_set("thelen2003") is THELEN2003
    with pytest.raises(ValueError, match=r"unknown curve set 'hill'; expected one of"):
        hill.curve_set("hill")


def _one_muscle(pennation=0.3):
    return hill.MuscleParameters(
        names=("m",),
        f0_n=np.array([1000.0]),
        optimal_fibre_m=np.array([0.1]),
        tendon_slack_m=np.array([0.2]),
        pennation_rad=np.array([pennation]),
    )


def test_rigid_tendon_fibre_geometry_and_bounds():
    par = _one_muscle()
    alpha0 = 0.3
    width = 0.1 * np.sin(alpha0)
    t = np.linspace(0.0, 0.1, 11)
    lmt = 0.2 + 0.1 * np.cos(alpha0) + 0.05 * t  # optimal at t = 0, lengthening 5 cm/s
    hs = hill.hill_stance(par, lmt[:, None], t, curves=CARDIFF)
    assert hs.fibre_length_norm[0, 0] == pytest.approx(1.0, rel=1e-14)
    assert hs.cos_pennation[0, 0] == pytest.approx(np.cos(alpha0), rel=1e-14)
    fibre = hs.fibre_length_norm[:, 0] * 0.1
    sin_a = np.sqrt(1 - hs.cos_pennation[:, 0] ** 2)
    assert fibre * sin_a == pytest.approx(np.full(11, width), rel=1e-12)  # constant width
    v = hs.cos_pennation[:, 0] * 0.05 / (CARDIFF.max_velocity * 0.1)
    assert hs.fibre_velocity_norm[:, 0] == pytest.approx(v, rel=1e-12)
    f0, c = 1000.0, hs.cos_pennation[:, 0]
    fl = hill.active_force_length(hs.fibre_length_norm[:, 0], CARDIFF)
    fp = hill.passive_force_length(hs.fibre_length_norm[:, 0], CARDIFF)
    fv = hill.force_velocity(v, CARDIFF)
    # Eq. 4 of Cardiff et al.: damping B_m v_M in newtons, along the tendon
    damping = CARDIFF.damping_ns_per_m * c * (c * 0.05)
    assert hs.passive_n[:, 0] == pytest.approx(f0 * fp * c + damping, rel=1e-12)
    assert hs.active_max_n[:, 0] == pytest.approx(f0 * fl * fv * c, rel=1e-12)
    forces = hs.passive_n + 0.25 * hs.active_max_n
    assert hs.activations(forces) == pytest.approx(np.full((11, 1), 0.25), rel=1e-12)


def test_compliant_tendon_equilibrium_holds_at_both_activations():
    par = _one_muscle(pennation=0.2)
    t = np.linspace(0.0, 0.05, 6)
    lmt = np.linspace(0.30, 0.33, 6)[:, None]
    hs = hill.hill_stance(par, lmt, t, curves=THELEN2003, tendon="compliant")
    assert hs.tendon == "compliant" and "compliant tendon" in hs.notes[0]
    arch = (0.1, 0.2, 0.1 * np.sin(0.2))
    for k in range(6):
        for a, force in ((0.0, hs.passive_n[k, 0]), (1.0, hs.upper_n[k, 0])):
            fibre, ft = hill._equilibrium(lmt[k, 0], arch, a, hs.force_velocity[k, 0], THELEN2003)
            along = np.sqrt(fibre**2 - arch[2] ** 2)
            strain = (lmt[k, 0] - along) / 0.2 - 1
            assert ft == pytest.approx(hill.tendon_force(strain, THELEN2003), rel=1e-12)
            ln = fibre / 0.1
            fm = a * hill.active_force_length(ln, THELEN2003) * hs.force_velocity[k, 0]
            fm += hill.passive_force_length(ln, THELEN2003)
            assert ft == pytest.approx(fm * along / fibre, abs=1e-9)
            assert 1000.0 * ft == pytest.approx(force, rel=1e-9, abs=1e-9)
    rigid = hill.hill_stance(par, lmt, t, curves=THELEN2003)
    assert np.all(hs.fibre_length_norm < rigid.fibre_length_norm)  # the tendon stretches


def test_bad_hill_inputs():
    par = _one_muscle()
    with pytest.raises(ValueError, match=r"unknown tendon model 'elastic'"):
        hill.hill_stance(par, np.ones((3, 1)), np.arange(3.0), tendon="elastic")
    with pytest.raises(ValueError, match=r"expected \(3, 1\)"):
        hill.hill_stance(par, np.ones((3, 2)), np.arange(3.0))


@pytest.mark.parametrize("curves", SETS, ids=lambda c: c.name)
def test_activation_range_is_the_exact_solution_at_full_and_no_excitation(curves):
    a0, dt = np.array([0.0, 0.3, 1.0]), 0.0065
    lo, hi = hill.activation_range(a0, dt, curves)
    for u, expect in ((1.0, hi), (0.0, lo)):
        for a, e in zip(a0, expect, strict=True):

            def rhs(_t, y, u=u):
                tau = curves.tau_act_s if u >= y[0] else curves.tau_deact_s
                return [(u - y[0]) / tau]

            sol = solve_ivp(rhs, (0, dt), [a], rtol=1e-12, atol=1e-14)
            assert sol.y[0, -1] == pytest.approx(e, abs=1e-10)
    assert hill.activation_range(0.4, 10.0, curves)[1] == pytest.approx(1.0)


def test_activation_from_excitation_steps_and_steady_state():
    t = np.linspace(0, 0.5, 501)
    u = np.where(t < 0.25, 0.6, 0.1)
    a = hill.activation_from_excitation(t, u, CARDIFF, a0=0.0)
    k = np.searchsorted(t, 0.1)
    assert a[k] == pytest.approx(0.6 * (1 - np.exp(-t[k] / 0.012)), rel=1e-9)
    assert a[250] == pytest.approx(0.6, rel=1e-6)
    j = 400
    expect = 0.1 + (a[250] - 0.1) * np.exp(-(t[j] - t[250]) / 0.024)
    assert a[j] == pytest.approx(expect, rel=1e-9)


def _default_hill(n=31, tendon="rigid"):
    from hipocp.problem import default_problem

    problem = default_problem(n_instants=n, mode="rigid")
    trial = problem.trial.resampled(n)
    par = hill.generic_parameters(problem.model)
    lengths = hill.generic_musculotendon_lengths(problem.model, trial)
    return problem, hill.hill_stance(par, lengths, trial.time_s, tendon=tendon)


def test_generic_parameters_are_optimal_at_the_reference_pose():
    from hipocp.generic.model import generic_model
    from hipocp.model import leg_pose

    model = generic_model()
    neutral = ((0.0, 0.0, 0.0), 0.0, 0.0)
    par = hill.generic_parameters(model, fibre_ratio=0.4, pennation_rad=0.1, reference_pose=neutral)
    lmt = hill.path_lengths(model, leg_pose(model, np.zeros(3), 0.0, 0.0))
    assert par.optimal_fibre_m * np.cos(0.1) + par.tendon_slack_m == pytest.approx(lmt)
    ratio = par.optimal_fibre_m / (par.optimal_fibre_m + par.tendon_slack_m)
    assert ratio == pytest.approx(np.full(len(ratio), 0.4))
    hs = hill.hill_stance(par, lmt[None, :].repeat(2, axis=0), np.array([0.0, 0.1]))
    assert hs.fibre_length_norm == pytest.approx(np.ones_like(hs.fibre_length_norm))
    hip, knee, ankle = hill.REFERENCE_POSE
    default = hill.generic_parameters(model)
    at_ref = hill.path_lengths(model, leg_pose(model, np.array(hip), knee, ankle))
    assert default.optimal_fibre_m + default.tendon_slack_m == pytest.approx(at_ref)
    with pytest.raises(ValueError, match=r"fibre_ratio must be in \(0, 1\)"):
        hill.generic_parameters(model, fibre_ratio=1.2)


def test_generic_fibre_ratio_within_the_spread_of_gait2392(shared_data):
    from hipocp.opensim.kinematics import read_osim

    path = shared_data / "opensim-gait2392" / "gait2392_thelen2003muscle.osim"
    if not path.exists():
        pytest.skip(f"{path} not found")
    osim = read_osim(path)
    ratios = [
        m.optimal_fiber_length / (m.optimal_fiber_length + m.tendon_slack_length)
        for m in (osim.muscle(n) for n in osim.muscles_crossing("hip_r"))
    ]
    q1, q3 = np.percentile(ratios, [25, 75])
    assert q1 < 0.5 < q3


def test_hill_problem_bounds_and_activation_dynamics_between_instants():
    from hipocp.solve import solve

    problem, hs = _default_hill(n=31)
    hp = hill.with_hill(problem, hs)
    assert hp.n_instants == 31 and set(hp.parameter_values) >= {"hill_passive_n"}
    bounds = hill.HillBounds(hs, dynamics=True)
    res = solve(hp, force_bounds=bounds, progress=False)
    assert res.solved.all()
    f = res.forces_n
    tol = 1e-7 * res.body_weight_n
    assert np.all(f >= hs.passive_n - tol) and np.all(f <= hs.upper_n + tol)
    a = hs.activations(f)
    dt = np.diff(hs.time_s)
    for k in range(1, 31):
        lo, hi = hill.activation_range(a[k - 1], dt[k - 1], hs.curves)
        slack = tol / hs.active_max_n[k]
        assert np.all(a[k] >= lo - slack) and np.all(a[k] <= hi + slack), k
    assert [entry[0] for entry in bounds.log] == list(range(31))


def test_force_bounds_hook_checks_its_bounds():
    from hipocp.solve import solve

    problem, hs = _default_hill(n=5)
    hp = hill.with_hill(problem, hs)
    with pytest.raises(ValueError, match=r"force_bounds at instant 0: expected 124 lower"):
        solve(hp, force_bounds=lambda k, prev: (np.zeros(3), np.ones(3)), progress=False)
    with pytest.raises(ValueError, match=r"force_bounds at instant 0: element 0 has bounds"):
        solve(hp, force_bounds=lambda k, prev: (np.ones(124), np.zeros(124)), progress=False)
