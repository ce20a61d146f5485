"""The embedded representative walking stance: metadata, plausibility, consistency with the model.

The stance is representative (authored analytic curves), not measured; these tests check what
the project relies on: the subject and timing, a double-hump vertical force of about a body
weight, a centre of pressure that is a point of the model's foot lying on the ground, and the
Trial's checks on resampling and on corrupted tables.
"""

from __future__ import annotations

import importlib.util
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hipocp.generic.model import generic_model
from hipocp.generic.stance import REPRESENTATIVE_STANCE_CSV, representative_stance
from hipocp.model import leg_pose
from hipocp.trial import COLUMNS, read_trial_csv
from hipocp.vocab import body_weight_n, rot_zxy

ROOT = Path(__file__).resolve().parents[1]
CSV = ROOT / "hipocp" / "data" / REPRESENTATIVE_STANCE_CSV


@pytest.fixture(scope="module")
def trial():
    return representative_stance()


@pytest.fixture(scope="module")
def model(trial):
    return generic_model(height_m=trial.height_m, body_mass_kg=trial.body_mass_kg)


def _foot_frame_cop(model, trial, k: int) -> np.ndarray:
    """The ground CoP of sample ``k`` in the foot frame, by the trial's forward kinematics."""
    pose = leg_pose(
        model, trial.hip_rad[k], trial.knee_flexion_rad[k], trial.ankle_dorsiflexion_rad[k]
    )
    in_pelvis = rot_zxy(*trial.pelvis_rotation_rad[k]).T @ (
        trial.cop_m[k] - trial.pelvis_position_m[k]
    )
    return pose.rotation["foot"].T @ (in_pelvis - pose.origin_m["foot"])


def _foot_point_on_ground(model, trial, k: int, xyz_foot) -> np.ndarray:
    pose = leg_pose(
        model, trial.hip_rad[k], trial.knee_flexion_rad[k], trial.ankle_dorsiflexion_rad[k]
    )
    return trial.pelvis_position_m[k] + rot_zxy(*trial.pelvis_rotation_rad[k]) @ pose.to_pelvis(
        "foot", xyz_foot
    )


def test_loads_with_subject_and_timing(trial):
    assert trial.body_mass_kg == 78.0
    assert trial.height_m == 1.72
    assert trial.time_s[0] == 0.0
    assert trial.time_s[-1] - trial.time_s[0] == pytest.approx(0.65, abs=1e-9)
    assert trial.n_samples == 201
    assert np.allclose(np.diff(trial.time_s), 0.00325, atol=1e-9)


def test_is_labelled_representative(trial):
    assert trial.source == "representative"
    header = [line for line in CSV.read_text().splitlines() if line.startswith("#")]
    text = " ".join(header).lower()
    assert "representative" in text and "not measured" in text
    assert "winter" in text and "kadaba" in text and "perry" in text


def test_vertical_force_double_hump_about_body_weight(trial):
    fy = trial.grf_n[:, 1] / body_weight_n(trial.body_mass_kg)
    pct = trial.stance_pct
    assert np.all(trial.grf_n[:, 1] > 10.0)
    assert 1.0 <= fy.max() <= 1.3
    first, second = fy[pct < 50].max(), fy[pct >= 50].max()
    valley = fy[(pct > 35) & (pct < 65)].min()
    assert 1.0 <= first <= 1.3 and 1.0 <= second <= 1.3
    assert valley < min(first, second) - 0.2
    assert fy[0] < 0.1 and fy[-1] < 0.1


def test_shear_and_free_moment_signs(trial):
    f = trial.grf_n / body_weight_n(trial.body_mass_kg)
    pct = trial.stance_pct
    assert f[pct < 40, 0].min() < -0.15  # braking
    assert f[pct > 60, 0].max() > 0.15  # propulsion
    assert np.all(f[(pct > 10) & (pct < 90), 2] < 0)  # medial on the right foot
    assert np.all(trial.free_moment_nm[:, [0, 2]] == 0)
    assert np.abs(trial.free_moment_nm[:, 1]).max() < 10.0


def test_cop_on_the_ground_under_the_model_foot(model, trial):
    """The CoP is the foot's sole path carried to the ground by the kinematics (forward), on
    the ground, at the authored lateral position."""
    from hipocp.generic.stance import cop_in_foot_m

    heel = np.array(model.foot_points_m["heel"])
    toe = np.array(model.foot_points_m["toe"])
    assert np.all(trial.cop_m[:, 1] == 0.0)
    assert np.all(trial.cop_m[:, 2] == pytest.approx(0.09))
    path = cop_in_foot_m(model, trial.stance_pct / 100)
    for k in range(trial.n_samples):
        c = path[k]
        assert heel[0] - 1e-3 <= c[0] <= toe[0] + 1e-3
        assert c[1] == pytest.approx(heel[1], abs=1e-9)  # on the sole
        g = _foot_point_on_ground(model, trial, k, c)
        assert g[0] == pytest.approx(trial.cop_m[k, 0], abs=1e-5)
        assert abs(g[1]) < 0.02  # the sole point is near the ground


def test_cop_rolls_from_heel_over_first_metatarsal_head_to_hallux(model, trial):
    from hipocp.generic.stance import cop_in_foot_m

    heel = np.array(model.foot_points_m["heel"])
    mth = np.array(model.foot_points_m["first_metatarsal_head"])
    toe = np.array(model.foot_points_m["toe"])
    first, at_mth, last = cop_in_foot_m(model, np.array([0.0, 0.65, 1.0]))
    np.testing.assert_allclose(first, heel, atol=1e-12)
    np.testing.assert_allclose(at_mth, mth, atol=1e-9)
    np.testing.assert_allclose(last, mth + 0.7 * (toe - mth), atol=1e-9)
    path = cop_in_foot_m(model, trial.stance_pct / 100)
    assert np.all(np.diff(path[:, 0]) >= -1e-12)  # forward along the sole
    # on the ground it advances, apart from a slide back of 6 cm in pre-swing (the foot slides
    # with a steady pelvis: hipocp.generic.stance)
    x = trial.cop_m[:, 0]
    assert x[-1] - x[0] > 0.1
    assert (np.maximum.accumulate(x) - x).max() < 0.06


def test_foot_slides_less_than_seven_centimetres(trial):
    """The price of a steady pelvis with hand-authored angles (hipocp.generic.stance)."""
    from hipocp.generic.stance import foot_slip_m

    assert foot_slip_m(trial) < 0.07


def test_pelvis_speed_and_height_plausible(trial):
    p = trial.pelvis_position_m
    speed = (p[-1, 0] - p[0, 0]) / (trial.time_s[-1] - trial.time_s[0])
    assert 1.2 <= speed <= 1.5
    v = np.diff(p[:, 0]) / np.diff(trial.time_s)
    np.testing.assert_allclose(v, speed, rtol=1e-3)  # steady: no 0.9-2.6 m/s swings
    assert 0.80 <= p[:, 1].min() and p[:, 1].max() <= 0.95


@pytest.mark.parametrize("n", [14, 101])
def test_resampled_keeps_start_and_end(trial, n):
    r = representative_stance(n)
    assert r.n_samples == n
    assert r.time_s[0] == trial.time_s[0] and r.time_s[-1] == trial.time_s[-1]
    assert r.source == "representative"
    assert np.allclose(r.grf_n[[0, -1]], trial.grf_n[[0, -1]])


def test_nan_in_a_column_is_named(tmp_path):
    lines = CSV.read_text().splitlines()
    header_at = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    column = lines[header_at].split(",").index("knee_flexion_deg")
    row = lines[header_at + 11].split(",")
    row[column] = "nan"
    lines[header_at + 11] = ",".join(row)
    bad = tmp_path / "corrupted.csv"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"knee_flexion_deg.*not finite at sample 10"):
        read_trial_csv(bad)


def test_zero_length_stance_raises(trial):
    with pytest.raises(ValueError, match="zero length"):
        replace(trial, time_s=np.zeros(trial.n_samples))


def test_generator_reproduces_the_embedded_table(tmp_path, trial):
    path = ROOT / "problems" / "make_representative_stance.py"
    spec = importlib.util.spec_from_file_location("make_representative_stance", path)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    script.main(tmp_path / "stance.csv")
    again = read_trial_csv(tmp_path / "stance.csv")
    for name in COLUMNS:
        assert np.allclose(getattr(again, name), getattr(trial, name), rtol=1e-5, atol=1e-6), name
