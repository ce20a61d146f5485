"""Hill-type muscles on walking stances (hipocp.muscles.walking, hipocp.muscles.tracking), the
plate inference and ExternalLoads writer (hipocp.opensim.plates), and the thin problem script."""

from __future__ import annotations

import numpy as np
import pytest

from hipocp.muscles.measures import hcf_change, major_muscles, smoothness
from hipocp.muscles.tracking import emg_walking
from hipocp.muscles.walking import hill_vs_ideal, summary_lines
from hipocp.opensim.files import read_external_loads
from hipocp.opensim.plates import foot_plates, write_external_loads
from hipocp.problem import default_problem
from hipocp.solve import solve
from problems.hill_emg_walking import main


@pytest.fixture(scope="module")
def emg_folder(shared_data):
    folder = shared_data / "emg-walking-gait2392"
    if not folder.is_dir():
        pytest.skip(f"{folder} not found")
    return folder


def test_smoothness_of_a_ramp_and_a_parabola():
    """a = 2 t on two elements: rate 2/s everywhere, no second difference; a = t²: the second
    difference is 2/s² and the largest rise rate is the last step's."""
    t = np.linspace(0.0, 1.0, 11)
    ramp = smoothness(np.column_stack([2 * t, 2 * t]), t)
    assert ramp["rms_rate_per_s"] == pytest.approx(2.0)
    assert ramp["max_rise_rate_per_s"] == pytest.approx(2.0)
    assert ramp["max_decay_rate_per_s"] == pytest.approx(-2.0)
    assert ramp["total_variation_per_element"] == pytest.approx(2.0)
    assert ramp["rms_second_difference_per_s2"] == pytest.approx(0.0, abs=1e-9)
    parabola = smoothness(t[:, None] ** 2, t)
    assert parabola["rms_second_difference_per_s2"] == pytest.approx(2.0)
    assert parabola["max_rise_rate_per_s"] == pytest.approx((1.0 - 0.81) / 0.1)


@pytest.fixture(scope="module")
def default_rigid():
    return solve(default_problem(n_instants=5, mode="rigid"), progress=False)


def test_changes_of_a_run_against_itself_are_zero(default_rigid):
    change = hcf_change(default_rigid, default_rigid)
    assert change["peak_change_pct"] == 0 and change["max_vector_change_bw"] == 0
    assert change["peak_hcf_bw"][0] == change["peak_hcf_bw"][1] > 1
    muscles = major_muscles(default_rigid, default_rigid)
    assert muscles and all(m["change_pct"] == 0 for m in muscles.values())
    bw = default_rigid.body_weight_n
    assert all(max(m["peak_n"]) > 0.05 * bw for m in muscles.values())


def test_external_loads_file_reads_back(tmp_path):
    grf = tmp_path / "grf.mot"
    grf.write_text("")
    path = write_external_loads(tmp_path / "loads.xml", "1_", grf, body="calcn_r")
    (force,) = read_external_loads(path)
    assert force.applied_to_body == "calcn_r"
    assert force.force_identifier == "1_ground_force_v"
    assert force.point_identifier == "1_ground_force_p"
    assert force.torque_identifier == "1_ground_torque_"
    assert force.datafile == grf.resolve()


def test_foot_plates_are_told_apart_by_the_centre_of_pressure(emg_folder):
    plates = foot_plates(
        emg_folder / "ScaledModel.osim", emg_folder / "IK_gait.mot", emg_folder / "GRF_gait.mot"
    )
    r, left = plates["r"], plates["l"]
    assert r != left
    d = plates["distances_m"]
    assert d[r]["r"] < d[r]["l"] and d[left]["l"] < d[left]["r"]


@pytest.mark.slow
def test_emg_trial_tracking_lowers_the_error(emg_folder, tmp_path):
    summary = emg_walking(emg_folder, tmp_path, n_instants=21, weights=(10.0,), progress=False)
    assert all(e["instants_failed"] == 0 for e in summary["equilibrium"].values())
    err = summary["mean_rms_tracking_error"]
    assert err["hill_emg_w10"] < err["hill"]
    assert "hill_emg_w10_vs_hill" in summary["hcf"]
    for name in ("external_loads_right.xml", "geometry_points.csv", "emg_tracking.png"):
        assert (tmp_path / name).exists(), name
    lines = summary_lines(summary)
    assert len(lines) < 15 and any("hill_emg_w10" in line for line in lines)


@pytest.mark.slow
def test_default_trial_comparison(tmp_path):
    summary = hill_vs_ideal(tmp_path, n_instants=21, progress=False)
    for key in ("hill_rigid", "hill_rigid_dynamics", "hill_compliant", "hill_compliant_dynamics"):
        run = summary[key]
        assert run["equilibrium"]["instants_failed"] == 0
        assert run["equilibrium"]["max_force_residual_bw"] < 1e-6
        assert run["max_fraction_of_flv_maximum"] <= 1 + 1e-6
        assert set(run["smoothness"]) >= {"rms_rate_per_s", "max_rise_rate_per_s"}
    assert summary["curves"] == "cardiff" and "Cardiff" in summary["curves_source"]
    assert (tmp_path / "hcf.png").exists() and (tmp_path / "summary.json").exists()
    assert len(summary_lines(summary)) == 5


def test_script_prints_a_short_summary(tmp_path, capsys):
    main(["--default-trial", "--instants", "5", "--out", str(tmp_path), "--no-progress"])
    printed = capsys.readouterr().out.strip().splitlines()
    assert len(printed) <= 8
    assert printed[-1] == f"results in {tmp_path} (summary.json)"


def test_script_needs_a_trial():
    with pytest.raises(SystemExit, match=r"give --data-dir"):
        main([])
