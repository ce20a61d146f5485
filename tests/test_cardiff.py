"""The ``cardiff`` curve set against Cardiff et al.'s equations and mid-stance results.

The checks named in the constants' README (``../shared/data/hill-cardiff2013``): Eq. 2
normalised by F_max, its sign convention and both limits, damping in newtons, and what the
mid-stance forces imply through Eq. 3 and the active force-length curve.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from hipocp.muscles import hill
from hipocp.muscles.curves import CARDIFF, force_velocity, passive_force_length, tendon_force


def test_constants_are_the_papers():
    """Each constant against the published values (Table I, Eqs. 3-7)."""
    c = CARDIFF
    assert (c.fv_curvature, c.fv_b, c.fv_curvature_ecc, c.fv_b_ecc) == (0.25,) * 4
    assert (c.fv_eccentric_max, c.max_velocity) == (1.8, 10.0)
    assert (c.passive_shape, c.passive_normaliser, c.damping_ns_per_m) == (10.0, 5.0, 1.0)
    assert (c.tendon_toe_coefficient, c.tendon_toe_end) == (1480.3, 0.0127)
    assert (c.tendon_slope, c.tendon_offset) == (37.5, -0.2375)
    assert (c.tau_act_s, c.beta) == (0.012, 0.5)
    assert not hasattr(c, "unverified")


def test_constants_match_the_shared_transcription(shared_data):
    p = json.loads((shared_data / "hill-cardiff2013" / "parameters.json").read_text())
    fv, tendon = p["force_velocity_table_I"], p["tendon_force_strain_eq7"]
    assert CARDIFF.fv_curvature == fv["a_over_fmax"] and CARDIFF.fv_b == fv["b_over_vmax"]
    assert CARDIFF.fv_curvature_ecc == fv["a_prime_over_fmax"]
    assert CARDIFF.fv_b_ecc == fv["b_prime_over_vmax"]
    assert CARDIFF.fv_eccentric_max == fv["f_ecc"]
    assert CARDIFF.max_velocity == fv["vmax_optimal_fibre_lengths_per_s"]
    assert CARDIFF.passive_shape == p["passive_force_length_eq3"]["strain_coefficient"]
    assert CARDIFF.passive_normaliser == p["passive_force_length_eq3"]["normaliser_exponent"]
    assert CARDIFF.damping_ns_per_m == p["damping_eq4"]["B_m_N_s_per_m"]
    assert CARDIFF.tendon_toe_coefficient == tendon["toe_coefficient"]
    assert CARDIFF.tendon_toe_end == tendon["toe_strain"]
    assert CARDIFF.tendon_slope == tendon["linear_slope"]
    assert CARDIFF.tendon_offset == tendon["linear_offset"]
    act = p["activation_dynamics_eq5_6"]
    assert (CARDIFF.tau_act_s, CARDIFF.beta, act["K_act"]) == (act["tau_act_s"], act["beta"], 1.0)


def test_force_velocity_is_normalised_and_shortening_is_negative():
    """Eq. 2 divided by F_max: 1 at rest; shortening (v < 0) below 1 down to 0 at -v_max;
    lengthening above 1 rising to F_ecc; smooth at rest."""
    a, b = CARDIFF.fv_curvature, CARDIFF.fv_b
    assert force_velocity(0.0, CARDIFF) == 1.0
    assert force_velocity(-1.0, CARDIFF) == 0.0 and force_velocity(-2.0, CARDIFF) == 0.0
    assert force_velocity(-0.5, CARDIFF) == pytest.approx((b - 0.5 * a) / (b + 0.5), rel=1e-15)
    assert force_velocity(1e9, CARDIFF) == pytest.approx(1.8, rel=1e-8)
    v = np.linspace(-1.0, 20.0, 2101)
    f = force_velocity(v, CARDIFF)
    assert np.all(np.diff(f) > 0) and np.all(f < 1.8)
    assert np.all(f[v < 0] < 1) and np.all(f[v > 0] > 1)
    h = 1e-7
    left = (1.0 - force_velocity(-h, CARDIFF)) / h
    right = (force_velocity(h, CARDIFF) - 1.0) / h
    assert left == pytest.approx((1 + a) / b, rel=1e-5)
    assert right == pytest.approx(left, rel=1e-5)


def test_passive_curve_eq3_and_tendon_eq7():
    assert passive_force_length([0.8, 0.999], CARDIFF).tolist() == [0.0, 0.0]
    assert passive_force_length(1.0, CARDIFF) == pytest.approx(np.exp(-5.0), rel=1e-15)
    assert passive_force_length(1.5, CARDIFF) == pytest.approx(1.0, rel=1e-15)
    assert tendon_force([-0.01, 0.0], CARDIFF).tolist() == [0.0, 0.0]
    assert tendon_force(0.01, CARDIFF) == pytest.approx(1480.3e-4, rel=1e-15)
    assert tendon_force(CARDIFF.tendon_strain, CARDIFF) == pytest.approx(1.0, rel=1e-14)
    # the two branches of Eq. 7 meet at the end of the toe within the paper's rounding
    toe, line = 1480.3 * 0.0127**2, 37.5 * 0.0127 - 0.2375
    assert abs(toe - line) < 1e-5
    assert 2 * 1480.3 * 0.0127 == pytest.approx(37.5, rel=3e-3)  # and nearly with one slope


def test_damping_force_is_in_newtons():
    """Eq. 4 read as a force B_m v_M (N): a fibre lengthening at 0.2 m/s adds 0.2 N."""
    par = hill.MuscleParameters(
        names=("m",),
        f0_n=np.array([1000.0]),
        optimal_fibre_m=np.array([0.1]),
        tendon_slack_m=np.array([0.2]),
        pennation_rad=np.array([0.0]),
    )
    t = np.linspace(0.0, 0.1, 11)
    lmt = (0.25 + 0.2 * t)[:, None]  # fibre below optimal: no elastic passive force
    hs = hill.hill_stance(par, lmt, t, curves=CARDIFF)
    assert hs.passive_n[:, 0] == pytest.approx(np.full(11, 0.2), rel=1e-12)


def _mid_stance(shared_data):
    p = json.loads((shared_data / "hill-cardiff2013" / "parameters.json").read_text())
    return p["muscle_parameters_table_III"], p["mid_stance_results"]


@pytest.mark.parametrize(
    ("muscle", "key", "length"), [("gluteus_medius", "gluteus_medius_n", 1.29),
                                   ("gluteus_minimus", "gluteus_minimus_n", 1.42)]
)  # fmt: skip
def test_mid_stance_passive_forces_imply_the_fibre_lengths(shared_data, muscle, key, length):
    """Eq. 3 inverted at the published passive forces (constant-width pennation)."""
    table, results = _mid_stance(shared_data)
    par, forces = table[muscle], results[key]
    ln = _passive_length(forces["passive"], par)
    assert ln == pytest.approx(length, abs=0.01)  # the lengths the mid-stance results imply
    assert forces["active"] + forces["passive"] == forces["total"]


def _passive_length(force_n, par):
    """Normalised fibre length at which Eq. 3 (along the tendon) gives ``force_n``."""
    from scipy.optimize import brentq

    sin0 = np.sin(np.deg2rad(par["pennation_deg"]))

    def residual(ln):
        cos_a = np.sqrt(1.0 - (sin0 / ln) ** 2)
        return par["f_max_n"] * passive_force_length(ln, CARDIFF) * cos_a - force_n

    return brentq(residual, 1.0, 1.6)


def test_mid_stance_active_forces_and_the_active_curve(shared_data):
    """What the published active forces say about the active force-length curve.

    At the lengths Eq. 3 implies and the published excitation (steady state, a = u with
    K_act = 1, isometric), the set's Gaussian active curve (width 0.45, not a constant of the
    paper) predicts more active force than published for both gluteals, by different factors;
    the widths that would reproduce each are narrower, about 0.1-0.13 (docs/hill_curves.md).
    """
    table, results = _mid_stance(shared_data)
    u = results["excitation_both"]
    ratios, widths = [], []
    for muscle, key in (
        ("gluteus_medius", "gluteus_medius_n"),
        ("gluteus_minimus", "gluteus_minimus_n"),
    ):
        par, forces = table[muscle], results[key]
        ln = _passive_length(forces["passive"], par)
        cos_a = np.sqrt(1.0 - (np.sin(np.deg2rad(par["pennation_deg"])) / ln) ** 2)
        predicted = u * par["f_max_n"] * hill.active_force_length(ln, CARDIFF) * cos_a
        ratios.append(forces["active"] / predicted)
        fl_needed = forces["active"] / (u * par["f_max_n"] * cos_a)
        widths.append((ln - 1.0) ** 2 / -np.log(fl_needed))
    assert all(r < 0.7 for r in ratios)  # the Gaussian of width 0.45 over-predicts both
    assert abs(ratios[0] - ratios[1]) > 0.3  # by different factors: not one excitation scale
    assert all(0.08 < w < 0.15 for w in widths)
