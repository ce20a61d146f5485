"""Muscle contributions: they add up, with the GRF, gravity and inertia, to the HCF."""

from __future__ import annotations

import numpy as np
import pytest

from hipocp.problem import default_problem
from hipocp.solve import solve
from hipocp.studies.contributions import Contributions, muscle_contributions


@pytest.fixture(scope="module")
def problem():
    # zero strain at neutral, so that the capsule carries load in this stance (with the default
    # gait-range slack lengths it stays slack throughout)
    return default_problem(n_instants=14, ligament_slack="neutral")


@pytest.mark.parametrize("mode", ["coupled", "rigid", "uncoupled"])
@pytest.mark.parametrize("frame", ["pelvis", "femur"])
def test_contributions_sum_to_the_hcf_at_every_instant(problem, mode, frame):
    """Eq. 1: HCF + F_inertial + F_gravity + GRF + F_lig + sum F_i = 0, instant by instant."""
    p = problem.with_mode(mode)
    res = solve(p, progress=False)
    assert res.solved.all()
    con = muscle_contributions(p, res, frame=frame)
    assert np.abs(con.residual_bw).max() < 1e-6
    # equivalently: sum F_i + GRF + gravity + inertia + ligaments = -HCF
    assert np.abs(con.ligament_n).max() > 1.0  # the capsule carries some load
    forces = -(
        con.muscle_hcf_n.sum(axis=1) + con.grf_n + con.gravity_n + con.inertia_n + con.ligament_n
    )
    np.testing.assert_allclose(
        forces / res.body_weight_n, -con.hcf_n / res.body_weight_n, atol=1e-6
    )


def test_moment_contributions_balance_the_external_moments(problem):
    """The muscles' moments about the head centre plus those of the external loads vanish."""
    from hipocp.studies.contributions import stance_instant_loads

    res = solve(problem, progress=False)
    con = muscle_contributions(problem, res)
    for k, ld in enumerate(stance_instant_loads(problem)):
        c = res.translation_m[k]
        external = (
            np.cross(ld.cop_m - c, ld.grf_n)
            + ld.free_moment_nm
            + np.cross(ld.leg_com_m - c, ld.leg_weight_n + ld.inertial_force_n)
            + ld.inertial_couple_nm
        )
        assert np.abs(con.net_moment_nm[k] + external).max() < 1e-6 * res.body_weight_n


def _toy(force, moment, net, hcf):
    """One instant, one-element muscles, 100 N body weight."""
    m = len(force)
    return Contributions(
        frame="pelvis",
        stance_pct=np.array([0.0]),
        body_weight_n=100.0,
        muscle_names=tuple(f"m{i}" for i in range(m)),
        muscle_groups=tuple(f"m{i}" for i in range(m)),
        muscle_hcf_n=np.array([force], dtype=float),
        grf_n=np.zeros((1, 3)),
        gravity_n=np.zeros((1, 3)),
        inertia_n=np.zeros((1, 3)),
        hcf_n=np.array([hcf], dtype=float),
        muscle_moment_nm=np.array([moment], dtype=float),
        net_moment_nm=np.array([net], dtype=float),
    )


def test_the_two_criteria_on_known_cases():
    con = _toy(
        force=[[0, -50, 0], [0, -50, 0], [0, -0.5, 0]],
        # m0: lever 5 mm (criterion 1); m1: lever 40 mm and 2 N·m about z > net 1 N·m
        # (criterion 2); m2 pulls less than 1 % BW: never flagged
        moment=[[0, 0, 0.25], [0, 0, 2.0], [0, 0, 5.0]],
        net=[0, 0, 1.0],
        hcf=[0, 200, 0],
    )
    first, second = con.flags(hcf_fraction=0.1, lever_mm=20.0, min_force_bw=0.01)
    assert first[0].tolist() == [True, False, False]
    assert second[0, :, 2].tolist() == [False, True, False]
    assert not second[0, :, :2].any()
