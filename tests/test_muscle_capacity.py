"""Muscle force capacity as OpenSim models define it: Millard2012 Bézier curves (analytic
points, smooth joins, OpenSim's own values), DeGrooteFregly2016 and Thelen2003 curves, the
rigid-tendon capacity of static optimisation, bad input."""

from __future__ import annotations

import csv
from collections import defaultdict

import numpy as np
import pytest

from hipocp.muscles import degroote, millard
from hipocp.muscles.bezier import SegmentedCurve, corner_control_points
from hipocp.muscles.curves import thelen_force_velocity
from hipocp.opensim.capacity import read_muscle_curves, rigid_tendon_capacity
from hipocp.opensim.model import Muscle

RAJAGOPAL = "opensim-rajagopal-lai-uhlrich2023"


def _slopes_at_joins(curve: SegmentedCurve, h=1e-7):
    x = curve.joins
    left = (curve(x) - curve(x - h)) / h
    right = (curve(x + h) - curve(x)) / h
    return left, right, curve.derivative(x)


def test_millard_active_force_length_at_known_points():
    fl = millard.active_force_length_curve()
    assert fl(1.0) == pytest.approx(1.0, abs=1e-12)
    assert fl.derivative(1.0) == pytest.approx(0.0, abs=1e-9)  # the top of the plateau
    x0, x3, ymin = 0.47 - 0.0259, 1.8123, 0.1
    assert fl(x0) == pytest.approx(ymin, abs=1e-12) and fl(x3) == pytest.approx(ymin, abs=1e-12)
    assert fl(np.array([0.0, 0.2, 2.5])) == pytest.approx([ymin] * 3, abs=1e-15)
    x = np.linspace(x0, 1.0, 400)
    assert np.all(np.diff(fl(x)) >= -1e-12)  # ascending limb rises
    x = np.linspace(1.0, x3, 400)
    assert np.all(np.diff(fl(x)) <= 1e-12)  # descending limb falls


def test_millard_force_velocity_at_known_points():
    fv = millard.force_velocity_curve(max_eccentric_velocity_force_multiplier=1.6)
    assert fv(0.0) == pytest.approx(1.0, abs=1e-12)
    assert fv(-1.0) == pytest.approx(0.0, abs=1e-12)
    assert fv(1.0) == pytest.approx(1.6, abs=1e-12)
    assert fv.derivative(0.0) == pytest.approx(5.0, rel=1e-9)  # the isometric slope
    assert fv(np.array([-2.0, 2.0])) == pytest.approx([0.0, 1.6], abs=1e-15)  # flat beyond


def test_millard_passive_and_tendon_curves_at_known_points():
    fp = millard.fiber_force_length_curve(strain_at_zero_force=-0.1, strain_at_one_norm_force=0.5)
    assert fp(0.9) == pytest.approx(0.0, abs=1e-12) and fp(0.5) == 0.0
    assert fp(1.5) == pytest.approx(1.0, abs=1e-12)
    assert fp.derivative(1.5) == pytest.approx(2.0 / 0.6, rel=1e-9)  # default stiffness
    assert fp(1.6) == pytest.approx(1.0 + 0.1 * 2.0 / 0.6, rel=1e-12)  # linear beyond
    ft = millard.tendon_force_length_curve()
    assert ft(1.0) == pytest.approx(0.0, abs=1e-12) and ft(0.95) == 0.0
    assert ft(1.049) == pytest.approx(1.0, abs=1e-12)
    assert ft.derivative(1.049) == pytest.approx(1.375 / 0.049, rel=1e-9)


@pytest.mark.parametrize(
    "curve",
    [
        millard.active_force_length_curve(),
        millard.force_velocity_curve(),
        millard.fiber_force_length_curve(),
        millard.tendon_force_length_curve(),
    ],
    ids=lambda c: c.name,
)
def test_millard_curves_are_smooth_at_the_segment_joins(curve):
    """Value and slope continuous where two Bézier corners meet and at the domain's ends."""
    left, right, slope = _slopes_at_joins(curve)
    np.testing.assert_allclose(left, right, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(slope, right, rtol=1e-4, atol=1e-5)
    for x in curve.joins:
        assert curve(x - 1e-12) == pytest.approx(curve(x + 1e-12), abs=1e-9)
    for x, s in ((curve.x_start, curve.slope_start), (curve.x_end, curve.slope_end)):
        assert curve.derivative(x) == pytest.approx(s, rel=1e-6, abs=1e-9)


def test_bezier_corner_refuses_an_s_shaped_section():
    with pytest.raises(ValueError, match=r"do not form a C-shaped corner"):
        corner_control_points(0.0, 0.0, 1.0, 1.0, 1.0, 1.0 + 1e-3, 0.5)
    with pytest.raises(ValueError, match=r"curviness must be in \[0, 1\]"):
        corner_control_points(0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 1.5)


def test_millard_optional_properties_all_or_none():
    with pytest.raises(ValueError, match=r"give all of .*stiffness_at_low_force.* or none"):
        millard.fiber_force_length_curve(stiffness_at_low_force=0.2)
    with pytest.raises(ValueError, match=r"norm_force_at_toe_end .* must be in \(0, 1\)"):
        millard.tendon_force_length_curve(
            stiffness_at_one_norm_force=30, norm_force_at_toe_end=1.2, curviness=0.5
        )


def test_degroote_curves_at_known_points():
    assert degroote.active_force_length(1.0) == pytest.approx(1.0, abs=1e-15)
    assert degroote.active_force_length(2.0, width_scale=2.0) == pytest.approx(
        degroote.active_force_length(1.5), rel=1e-14
    )
    assert degroote.force_velocity(0.0) == pytest.approx(1.0, abs=1e-15)
    assert degroote.force_velocity(-1.0) == pytest.approx(0.0, abs=1e-15)
    v = np.linspace(-1, 1, 201)
    assert np.all(np.diff(degroote.force_velocity(v)) > 0)
    assert degroote.passive_force_length(0.2) == pytest.approx(0.0, abs=1e-15)
    assert degroote.passive_force_length(1.6) == pytest.approx(1.0, rel=1e-14)
    assert degroote.tendon_force_length(1.0) == pytest.approx(0.0, abs=1e-15)
    assert degroote.tendon_force_length(1.049) == pytest.approx(1.0, rel=1e-14)


def test_thelen_force_velocity_extrapolates_smoothly():
    af, flen = 0.3, 1.8
    k = 2 + 2 / af
    f0 = 0.95 * flen
    v0 = (f0 - 1) * (flen - 1) / (k * (flen - f0))
    fv = thelen_force_velocity(np.array([v0 - 1e-7, v0, v0 + 1e-7]), af=af, flen=flen)
    assert fv[1] == pytest.approx(f0, rel=1e-14)
    assert (fv[1] - fv[0]) == pytest.approx(fv[2] - fv[1], rel=1e-4)
    assert thelen_force_velocity(5.0, af=af, flen=flen) > flen  # a line, not the asymptote
    no_line = thelen_force_velocity(5.0, af=af, flen=flen, extrapolation_threshold=None)
    assert no_line < flen
    assert thelen_force_velocity(-1.5, af=af, flen=flen) == 0.0


def _one_muscle(**kw) -> Muscle:
    return Muscle(
        name="m",
        kind="Millard2012EquilibriumMuscle",
        max_isometric_force=1000.0,
        optimal_fiber_length=0.1,
        tendon_slack_length=0.2,
        pennation_angle_at_optimal=0.2,
        path=(),
        **kw,
    )


def test_rigid_tendon_capacity_is_static_optimisations_active_force(tmp_path):
    """A = F0 fl(l) fv(v) cos(alpha), v = L' cos(alpha) / (v_max l_o), passive apart."""
    osim = tmp_path / "m.osim"
    osim.write_text(
        "<OpenSimDocument><Model><ForceSet><objects>"
        '<Millard2012EquilibriumMuscle name="m"><max_isometric_force>1000'
        "</max_isometric_force></Millard2012EquilibriumMuscle>"
        "</objects></ForceSet></Model></OpenSimDocument>"
    )
    curves = read_muscle_curves(osim)
    mu = _one_muscle()
    length = 0.2 + 0.1 * np.cos(0.2) + np.array([0.0, 0.02])  # optimal, then stretched
    rate = np.array([0.0, -0.3])  # shortening 0.3 m/s
    cap = rigid_tendon_capacity([mu], curves, length[:, None], rate[:, None])
    assert cap.fibre_length_norm[0, 0] == pytest.approx(1.0, rel=1e-14)
    assert cap.active_max_n[0, 0] == pytest.approx(1000 * np.cos(0.2), rel=1e-9)
    c = curves["m"]
    ln, cos_a = cap.fibre_length_norm[1, 0], cap.cos_pennation[1, 0]
    v = -0.3 * cos_a / (10 * 0.1)
    expected = 1000 * c.active_force_length(ln) * c.force_velocity(v) * cos_a
    assert cap.fibre_velocity_norm[1, 0] == pytest.approx(v, rel=1e-14)
    assert cap.active_max_n[1, 0] == pytest.approx(expected, rel=1e-12)
    assert cap.passive_n[1, 0] == pytest.approx(1000 * c.passive_force_length(ln) * cos_a)
    assert cap.min_activation[0] == 0.01 and cap.max_activation[0] == 1.0


def test_unsupported_muscle_class_is_named(tmp_path):
    osim = tmp_path / "m.osim"
    osim.write_text(
        "<OpenSimDocument><Model><ForceSet><objects>"
        '<RigidTendonMuscle name="soleus"/>'
        "</objects></ForceSet></Model></OpenSimDocument>"
    )
    with pytest.raises(ValueError, match=r"muscle 'soleus' is a RigidTendonMuscle"):
        read_muscle_curves(osim)


def test_bad_curve_property_names_the_muscle(tmp_path):
    osim = tmp_path / "m.osim"
    osim.write_text(
        "<OpenSimDocument><Model><ForceSet><objects>"
        '<Millard2012EquilibriumMuscle name="vasmed"><FiberForceLengthCurve>'
        "<stiffness_at_low_force>0.2</stiffness_at_low_force></FiberForceLengthCurve>"
        "</Millard2012EquilibriumMuscle></objects></ForceSet></Model></OpenSimDocument>"
    )
    with pytest.raises(ValueError, match=r"Millard2012EquilibriumMuscle 'vasmed'.*give all of"):
        read_muscle_curves(osim)


@pytest.mark.slow
def test_millard_curves_match_opensim(shared_data):
    """Every right-side muscle's four Millard curves within 1e-3 of OpenSim's own values
    (the oracle's curves.csv, written by OpenSim from the same model)."""
    folder = shared_data / RAJAGOPAL
    with (folder / "oracle" / "curves.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    curves = read_muscle_curves(
        folder / "RajagopalLaiUhlrich2023.osim", {r["muscle"] for r in rows}
    )
    attr = {
        "active_force_length": "active_force_length",
        "fiber_force_length": "passive_force_length",
        "force_velocity": "force_velocity",
        "tendon_force_length": "tendon_force_length",
    }
    worst = defaultdict(float)
    for r in rows:
        value = getattr(curves[r["muscle"]], attr[r["curve"]])(float(r["x"]))
        worst[r["curve"]] = max(worst[r["curve"]], abs(float(value) - float(r["value"])))
    assert set(worst) == set(attr)
    assert max(worst.values()) < 1e-3, dict(worst)


def test_passive_force_and_minimum_activation_in_the_nlp():
    """F = P + a A with a >= a_min, objective sum a^2, one moment equation (planar toys of
    test_analytic): a_j = M' z_j A_j / sum_k z_k^2 A_k^2 with M' = M - sum_k z_k (P_k +
    a_min,k A_k [antagonists at their bound])."""
    from dataclasses import replace

    from toys import planar_model, static_trial

    from hipocp.muscles.hill import stance_loads
    from hipocp.objectives import builtin_term
    from hipocp.problem import Problem
    from hipocp.solve import solve

    f_grf, b = 700.0, 0.1
    z = np.array([0.07, 0.04, -0.03])
    muscles = [(n, (0.0, 0.05, zj), (0.0, -0.05, zj), 4e-4) for n, zj in zip("abc", z, strict=True)]
    model = planar_model(muscles)
    trial = static_trial((0.0, f_grf, 0.0), (0.0, -0.9, -b))
    problem = Problem(model=model, trial=trial, cartilage=None, mode="rigid", n_instants=3)
    stance = stance_loads(problem)
    passive, active, a_min = np.array([50.0, 20.0, 30.0]), np.array([900.0, 600.0, 500.0]), 0.05
    loads = tuple(
        replace(ld, f_max_n=passive + active, f_min_n=passive + a_min * active, f_passive_n=passive)
        for ld in stance.loads
    )
    problem = replace(
        problem, trial=replace(stance, loads=loads), terms=(builtin_term("activation_squared"),)
    )
    res = solve(problem.with_options(reserve_weight=1e10), progress=False)
    assert res.solved.all()
    antagonist = passive[2] + a_min * active[2]
    m_rest = f_grf * b - z @ np.append(passive[:2], 0.0) - z[2] * antagonist
    a = m_rest * z[:2] * active[:2] / np.sum(z[:2] ** 2 * active[:2] ** 2)
    expected = np.append(passive[:2] + a * active[:2], antagonist)
    np.testing.assert_allclose(res.forces_n, np.tile(expected, (3, 1)), rtol=1e-6)
    assert res.records[0].terms["activation_squared"] == pytest.approx(
        np.sum(a**2) + a_min**2, rel=1e-6
    )


def test_muscles_without_active_capacity_are_named(tmp_path, caplog):
    """A Millard muscle stretched past its active force-length curve: one warning naming it."""
    import logging

    from hipocp.opensim.stance import _warn_weak_muscles

    osim = tmp_path / "m.osim"
    osim.write_text(
        "<OpenSimDocument><Model><ForceSet><objects>"
        '<Millard2012EquilibriumMuscle name="m"/></objects></ForceSet></Model></OpenSimDocument>'
    )
    mu = _one_muscle()
    length = 0.2 + np.array([0.1, 0.3])[:, None]  # optimal, then 3 l_o
    cap = rigid_tendon_capacity([mu], read_muscle_curves(osim), length, np.zeros((2, 1)))
    assert cap.active_max_n[1, 0] == pytest.approx(1e-3 * 1000)  # the floor
    with caplog.at_level(logging.WARNING, logger="hipocp"):
        _warn_weak_muscles(cap, [mu], "m.osim")
    (note,) = [r.getMessage() for r in caplog.records]
    assert "almost no active capacity" in note and "m (fibre 1.0" in note
