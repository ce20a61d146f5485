"""OpenSim trials through hipocp: stance processing, agreement with OpenSim, bad input.

Uses OpenSim's gait2392 tutorial (subject01 walk 1) from the shared reference data.
"""

from __future__ import annotations

import logging
import re
import shutil
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from hipocp.errors import ImplausibleInputError
from hipocp.generic.cartilage import generic_cartilage
from hipocp.objectives import builtin_term
from hipocp.opensim.stance import detect_stance, opensim_stance
from hipocp.problem import Problem
from hipocp.results import compare
from hipocp.solve import solve
from hipocp.studies.validation import reaction_agreement, read_reference_reaction

TRIAL = "opensim-gait2392"


@pytest.fixture(scope="module")
def tutorial(shared_data):
    from hipocp.opensim.problem import tutorial_problem

    return tutorial_problem(shared_data, n_instants=41)


@pytest.fixture(scope="module")
def reference(shared_data):
    return read_reference_reaction(
        shared_data / TRIAL / "reference" / "subject01_JointReaction_ReactionLoads.sto"
    )


def test_stance_detection_finds_right_stance(tutorial):
    _, info = tutorial
    # the data README: right stance roughly 0.62-1.41 s
    assert info.start_s == pytest.approx(0.62, abs=0.02)
    assert info.end_s == pytest.approx(1.41, abs=0.02)
    assert len(info.hip_muscles) == 27
    assert info.extra_coordinates == (
        "knee_angle_r", "ankle_angle_r", "subtalar_angle_r", "mtp_angle_r"
    )  # fmt: skip


def test_stance_loads_are_physically_consistent(tutorial):
    problem, _ = tutorial
    bw = problem.model.body_mass_kg * 9.81
    for loads in problem.trial.loads:
        # the CoP lies below the hip, about a leg length down, and the GRF pushes up
        assert -1.05 < loads.cop_m[1] < -0.75
        assert loads.grf_n[1] > 0
        assert np.linalg.norm(loads.leg_weight_n) == pytest.approx(
            9.81 * 72.6 * 0.161, rel=0.25
        )  # about 16 % of body mass (Winter 2009)
        assert np.abs(loads.inertial_force_n).max() < 0.5 * bw
        np.testing.assert_allclose(
            loads.femur_rotation @ loads.femur_rotation.T, np.eye(3), atol=1e-12
        )


def test_rigid_mode_agrees_with_opensim_joint_reaction(tutorial, reference):
    """Target: RMS difference within 5 % of OpenSim's peak, with whole-leg equilibrium and the
    muscle capacity OpenSim's static optimisation uses (force-length-velocity, pennation,
    activation from min_control to 1)."""
    problem, _ = tutorial
    res = solve(problem, progress=False)
    assert res.solved.all()
    agreement = reaction_agreement(res, *reference)
    assert agreement["rms_diff_pct_of_peak"] < 5.0
    assert abs(agreement["peak_diff_pct_of_peak"]) < 5.0
    assert agreement["reference_peak_bw"] == pytest.approx(3.75, abs=0.01)
    # reserves at the hip, knee, ankle, subtalar and mtp stay negligible
    assert np.abs(res.reserve_nm).max() < 1.0


def test_coupled_mode_on_the_tutorial(tutorial):
    problem, _ = tutorial
    coupled_problem = problem.with_cartilage(generic_cartilage()).with_mode("coupled")
    coupled = solve(coupled_problem, progress=False)
    uncoupled = solve(coupled_problem.with_mode("uncoupled"), progress=False)
    assert coupled.solved.all() and uncoupled.solved.all()
    assert compare(coupled, uncoupled)["coupled_vs_uncoupled_hcf_max_diff_pct"] < 1.0
    assert coupled.summary()["max_head_translation_mm"] < 1.0


def test_detect_stance_threshold_never_reached():
    t = np.linspace(0, 1, 11)
    with pytest.raises(
        ValueError,
        match=r"grf.mot: the vertical force never exceeds the stance "
        r"threshold 1000.0 N",
    ):
        detect_stance(t, np.full(11, 500.0), threshold_n=1000.0, source="grf.mot")


def _paths(shared_data):
    d = shared_data / TRIAL
    return d / "subject01_simbody_adjusted.osim", d / "subject01_walk1_ik.mot", d


def test_stance_that_never_reaches_the_threshold(shared_data):
    model, kin, d = _paths(shared_data)
    with pytest.raises(ValueError, match="never exceeds the stance threshold 100000.0 N"):
        opensim_stance(
            model,
            kin,
            d / "foot_floor_loads.xml",
            grf_path=d / "subject01_walk1_grf.mot",
            threshold_n=1e5,
        )


def test_kinematics_missing_a_coordinate(shared_data, tmp_path, caplog):
    model, kin, d = _paths(shared_data)
    lines = kin.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader") + 1
    while not lines[start].strip():
        start += 1
    header = lines[start].split("\t")
    drop = [i for i, c in enumerate(header) if c.strip() == "knee_angle_r"]
    assert drop
    cut = [
        "\t".join(c for j, c in enumerate(line.split("\t")) if j not in drop)
        for line in lines[start:]
    ]
    body = [re.sub(r"nColumns=\d+", f"nColumns={len(header) - 1}", line) for line in lines[:start]]
    bad = tmp_path / "no_knee.mot"
    bad.write_text("\n".join(body + cut) + "\n")
    # as OpenSim: the coordinate stays at its default value, with one warning naming it
    with caplog.at_level(logging.WARNING, logger="hipocp"):
        _, stance, _ = opensim_stance(
            model,
            bad,
            d / "foot_floor_loads.xml",
            grf_path=d / "subject01_walk1_grf.mot",
            n_instants=5,
        )
    notes = [r.getMessage() for r in caplog.records if "default values" in r.getMessage()]
    assert len(notes) == 1
    assert "no_knee.mot" in notes[0] and notes[0].endswith(": knee_angle_r")
    assert len(stance.loads) == 5


def test_model_without_hip_crossing_muscles(shared_data, tmp_path):
    model, kin, d = _paths(shared_data)
    tree = ET.parse(model)
    for objects in tree.getroot().iter("objects"):
        for el in list(objects):
            if el.tag.endswith("Muscle"):
                objects.remove(el)
    bare = tmp_path / "no_muscles.osim"
    tree.write(bare)
    with pytest.raises(ValueError, match=r"no_muscles.osim: no muscle crosses hip_r"):
        opensim_stance(
            bare, kin, d / "foot_floor_loads.xml", grf_path=d / "subject01_walk1_grf.mot"
        )


def test_opensim_trial_script_writes_outputs(shared_data, tmp_path):
    from problems import opensim_trial

    model, kin, d = _paths(shared_data)
    shutil.copy(d / "foot_floor_loads.xml", tmp_path / "loads.xml")
    summary = opensim_trial.main([
        "--model", str(model), "--kinematics", str(kin),
        "--external-loads", str(d / "foot_floor_loads.xml"),
        "--grf", str(d / "subject01_walk1_grf.mot"), "--out", str(tmp_path / "out"),
        "--mode", "rigid", "--instants", "11", "--no-progress",
    ])  # fmt: skip
    assert summary["instants_solved"] == 11
    for name in ("rigid_hcf.csv", "rigid_muscle_forces.sto", "rigid_hcf.sto", "summary.json"):
        assert (tmp_path / "out" / name).is_file()
    # three right stances in the IK file; the longest is taken, and all are reported
    assert len(summary["stance"]["stances_found_s"]) == 3
    reserves = summary["max_abs_reserve_nm"]
    assert set(reserves) == {"hip_x", "hip_y", "hip_z", "knee_angle_r", "ankle_angle_r",
                             "subtalar_angle_r", "mtp_angle_r"}  # fmt: skip
    header = (tmp_path / "out" / "rigid_reserves.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["time_s", "stance_pct", "reserve_hip_x_nm"]
    assert "reserve_knee_angle_r_nm" in header
    from hipocp.opensim.files import read_storage

    sto = read_storage(tmp_path / "out" / "rigid_hcf.sto")
    assert sto.n_rows == 11 and "hcf_femur_y_n" in sto.columns


def test_opensim_trial_start_and_end_pick_the_stance(shared_data, tmp_path, capsys):
    from problems import opensim_trial

    model, kin, d = _paths(shared_data)
    summary = opensim_trial.main([
        "--model", str(model), "--kinematics", str(kin),
        "--external-loads", str(d / "foot_floor_loads.xml"),
        "--grf", str(d / "subject01_walk1_grf.mot"), "--out", str(tmp_path / "out"),
        "--mode", "rigid", "--instants", "5", "--no-progress", "--equilibrium", "hip",
        "--start", "1.7", "--end", "2.8",
    ])  # fmt: skip
    stance = summary["stance"]
    assert list(stance["search_window_s"]) == [1.7, 2.8]
    assert len(stance["stances_found_s"]) == 1
    assert 1.8 < stance["start_s"] < 1.9 and 2.6 < stance["end_s"] < 2.7  # the second stance
    assert f"stance {stance['start_s']:g}-{stance['end_s']:g} s" in capsys.readouterr().out
    import json

    saved = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert saved["stance"]["start_s"] == stance["start_s"]


def test_stance_window_outside_the_kinematics(shared_data):
    model, kin, d = _paths(shared_data)
    with pytest.raises(ValueError, match=r"kinematics cover 0.5-4 s, outside .* 5-6 s"):
        opensim_stance(model, kin, d / "foot_floor_loads.xml", start_s=5.0, end_s=6.0,
                       grf_path=d / "subject01_walk1_grf.mot")  # fmt: skip
    with pytest.raises(ValueError, match=r"start 2 s must be before end 1 s"):
        opensim_stance(model, kin, d / "foot_floor_loads.xml", start_s=2.0, end_s=1.0,
                       grf_path=d / "subject01_walk1_grf.mot")  # fmt: skip


def test_capacity_bounds_of_the_tutorial(tutorial, shared_data):
    """Activation between min_control (0.01) and 1 of the static-optimisation capacity; with
    the passive force the bounds shift by it."""
    problem, _ = tutorial
    for ld in problem.trial.loads:
        np.testing.assert_allclose(ld.f_min_n, 0.01 * ld.f_max_n, rtol=1e-12)
        assert ld.f_passive_n is None
        assert np.all(ld.f_max_n <= problem.model.f_max_n * 1.8 + 1e-9)  # Flen 1.8
    model, _, d = _paths(shared_data)
    _, stance, info = opensim_stance(
        model, d / "subject01_walk1_Kinematics.sto", d / "foot_floor_loads.xml",
        grf_path=d / "subject01_walk1_grf.mot", n_instants=5, passive_force=True,
    )  # fmt: skip
    assert info.passive_force
    for ld in stance.loads:
        active = ld.f_max_n - ld.f_passive_n
        assert np.all(ld.f_passive_n >= 0) and np.any(ld.f_passive_n > 1.0)
        np.testing.assert_allclose(ld.f_min_n, ld.f_passive_n + 0.01 * active, rtol=1e-12)


def test_left_stance_is_mirrored_into_right_limb_frames(shared_data):
    model, kin, d = _paths(shared_data)
    runs = {}
    for side in "rl":
        muscles, stance, info = opensim_stance(
            model, kin, d / "foot_floor_loads.xml", side=side, n_instants=21,
            equilibrium="leg", inertia=True,
        )  # fmt: skip
        assert all(n.endswith(f"_{side}") for n in muscles.muscle_names)
        problem = Problem(
            model=muscles,
            trial=stance,
            cartilage=None,
            mode="rigid",
            n_instants=21,
            terms=(builtin_term("activation_squared"),),
        )
        runs[side] = solve(problem.with_options(reserve_weight=1e6), progress=False)
        assert runs[side].solved.all()
        # the pelvis pushes the femur down; in the (mirrored) femur frame the HCF has the
        # same lateral-positive Z component on both sides
        k = int(np.argmax(runs[side].hcf_magnitude_n))
        assert runs[side].hcf_pelvis_n[k, 1] < 0
        assert runs[side].hcf_femur_n[k, 2] > 0
        # the right-limb frames put the CoP near the hip's sagittal plane, medial side
        assert np.median([ld.cop_m[2] for ld in stance.loads]) < 0.03
    peaks = {s: r.hcf_magnitude_n.max() / r.body_weight_n for s, r in runs.items()}
    assert 2.0 < peaks["l"] < 6.0 and 2.0 < peaks["r"] < 6.0


def test_kinematics_outside_the_coordinate_ranges_are_named(shared_data, tmp_path, caplog):
    """Knee flexion of the opposite sign (another model's convention): refused as implausible;
    solved with ``allow_implausible``, with one warning naming the coordinate and its ranges."""
    model, kin, d = _paths(shared_data)
    lines = kin.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader") + 1
    while not lines[start].strip():
        start += 1
    header = [c.strip() for c in lines[start].split("\t")]
    k = header.index("knee_angle_r")
    rows = []
    for line in lines[start + 1 :]:
        cells = line.split("\t")
        cells[k] = f"{-float(cells[k]):.6f}"
        rows.append("\t".join(cells))
    flipped = tmp_path / "flipped_knee.mot"
    flipped.write_text("\n".join(lines[: start + 1] + rows) + "\n")
    args = (model, flipped, d / "foot_floor_loads.xml")
    kw = dict(grf_path=d / "subject01_walk1_grf.mot", n_instants=5, equilibrium="leg")
    with pytest.raises(ImplausibleInputError, match=r"flipped_knee\.mot: knee_angle_r is 3"):
        opensim_stance(*args, **kw)
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="hipocp"):
        opensim_stance(*args, **kw, allow_implausible=True)
    notes = [r.getMessage() for r in caplog.records]
    ranges = [n for n in notes if "outside the ranges" in n]
    assert len(ranges) == 1
    assert "flipped_knee.mot" in ranges[0] and "knee_angle_r" in ranges[0]
    assert "(range -120 to 10)" in ranges[0]


def _knee_flexion_positive(kin, out):
    """The gait2392 trial in the Rajagopal family's knee convention (flexion positive)."""
    lines = kin.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader") + 1
    while not lines[start].strip():
        start += 1
    header = lines[start].split("\t")
    flip = [i for i, c in enumerate(header) if c.strip() in ("knee_angle_r", "knee_angle_l")]
    body = []
    for line in lines[start + 1 :]:
        values = line.split("\t")
        for i in flip:
            values[i] = repr(-float(values[i]))
        body.append("\t".join(values))
    out.write_text("\n".join(lines[: start + 1] + body) + "\n")
    return out


def test_rajagopal_model_with_the_tutorial_trial(shared_data, tmp_path, caplog):
    """A Rajagopal-family model (cylinder wraps, patella coupler, Millard muscles) under the
    gait2392 trial, rigid with whole-leg equilibrium: the arms (absent from the trial) at their
    defaults with one warning; every instant solved with reserves near zero once the trial's
    knee angle is in the model's convention. As the trial comes (knee flexion negative, outside
    the model's range) it is refused as implausible, and with ``allow_implausible`` the range
    warning names the knee."""
    model = shared_data / "opensim-rajagopal-lai-uhlrich2023" / "RajagopalLaiUhlrich2023.osim"
    if not model.is_file():
        pytest.skip(f"{model} not found")
    d = shared_data / TRIAL
    loads = (d / "foot_floor_loads.xml", d / "subject01_walk1_grf.mot")
    kin = d / "subject01_walk1_ik.mot"
    with pytest.raises(ImplausibleInputError, match=r"walk1_ik\.mot: knee_angle_r is -"):
        opensim_stance(model, kin, loads[0], grf_path=loads[1], n_instants=3)
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="hipocp"):
        opensim_stance(
            model, kin, loads[0], grf_path=loads[1], n_instants=3, allow_implausible=True
        )
    ranges = [r.getMessage() for r in caplog.records if "outside the ranges" in r.getMessage()]
    assert len(ranges) == 1 and "knee_angle_r -" in ranges[0] and "(range 0 to 140)" in ranges[0]
    caplog.clear()
    fixed = _knee_flexion_positive(kin, tmp_path / "walk1_knee_positive.mot")
    with caplog.at_level(logging.WARNING, logger="hipocp"):
        muscles, stance, info = opensim_stance(
            model, fixed, loads[0], grf_path=loads[1], n_instants=41, equilibrium="leg"
        )
    defaults = [r.getMessage() for r in caplog.records if "default values" in r.getMessage()]
    listed = defaults[0].split("default values: ")[1].split(", ") if defaults else []
    assert len(defaults) == 1 and "arm_flex_r" in listed and "knee_angle_r_beta" not in listed
    assert info.extra_coordinates == ("knee_angle_r", "ankle_angle_r")
    problem = Problem(
        model=muscles,
        trial=stance,
        cartilage=None,
        mode="rigid",
        n_instants=41,
        terms=(builtin_term("activation_squared"),),
    ).with_options(reserve_weight=1e6)
    res = solve(problem, progress=False)
    assert res.solved.all()
    bw_m = muscles.body_mass_kg * 9.81 * 1.0
    assert np.abs(res.reserve_nm).max() < 0.01 * bw_m
    assert 2.0 < res.summary()["peak_hcf_bw"] < 5.0


@pytest.mark.parametrize("side", ["r", "l"])
def test_loads_of_every_frame_are_those_of_the_frames_own_pose(shared_data, side):
    """The per-frame loads, computed over all frames at once, against each frame's pose from
    the frame-by-frame kinematics (``body_poses``) at the kinematics resampled to the instant
    (unfiltered, so the spline is the only step between the file and the pose)."""
    from hipocp.opensim.files import read_storage
    from hipocp.opensim.geometry import resolve_coordinates
    from hipocp.opensim.kinematics import body_poses, coordinates_from_storage, read_osim
    from hipocp.opensim.resample import NotAKnotSpline
    from hipocp.vocab import GRAVITY_M_S2

    model, kin, d = _paths(shared_data)
    _, stance, _ = opensim_stance(
        model, kin, d / "foot_floor_loads.xml", side=side, n_instants=7, inertia=True,
        kinematics_cutoff_hz=None, allow_implausible=side == "l",
    )  # fmt: skip
    osim = read_osim(model)
    q = coordinates_from_storage(osim, read_storage(kin))
    table = read_storage(kin)
    spline = NotAKnotSpline(table.time_s, np.column_stack(list(q.values())))
    at = dict(zip(q, spline(stance.time_s).T, strict=True))
    at = resolve_coordinates(osim, at, warn=False)
    mirror = np.diag([1.0, 1.0, -1.0]) if side == "l" else np.eye(3)
    femur = osim.joint(f"hip_{side}").child.body
    leg = osim.descendants(femur)
    hip = osim.joint(f"hip_{side}")
    for k, loads in enumerate(stance.loads):
        poses = body_poses(osim, {c: float(v[k]) for c, v in at.items()})
        r_b, o_b = poses[hip.parent.body]
        to_pelvis = mirror @ (r_b @ hip.parent.rotation).T
        centre = r_b @ hip.parent.translation + o_b
        mass = sum(osim.bodies[b].mass for b in leg)
        com = (
            sum(
                osim.bodies[b].mass * (poses[b][0] @ osim.bodies[b].mass_center + poses[b][1])
                for b in leg
            )
            / mass
        )
        np.testing.assert_allclose(loads.leg_com_m, to_pelvis @ (com - centre), atol=1e-12)
        np.testing.assert_allclose(
            loads.femur_rotation, to_pelvis @ poses[femur][0] @ mirror, atol=1e-12
        )
        weight = to_pelvis @ np.array([0.0, -GRAVITY_M_S2 * mass, 0.0])
        np.testing.assert_allclose(loads.leg_weight_n, weight, rtol=1e-12, atol=1e-12)
        assert loads.inertial_force_n is not None and np.all(np.isfinite(loads.inertial_force_n))


def test_moments_of_every_instant_at_once_are_the_per_instant_ones(tutorial):
    from hipocp.equilibrium import (
        hip_muscle_moments,
        hip_muscle_moments_over,
        net_joint_moments,
        net_joint_moments_over,
    )

    problem, _ = tutorial
    loads = problem.stance_loads().loads
    muscles = problem.model.muscle_set
    forces = np.random.default_rng(7).uniform(0, 500, (len(loads), len(muscles.muscle_names)))
    centre = np.array([0.001, -0.002, 0.003])
    net = net_joint_moments_over(loads, centre_m=centre)
    each = hip_muscle_moments_over(loads, forces, muscles.crosses_hip, centre_m=centre)
    assert net.shape == (len(loads), 3 + len(muscles.extra_coordinates))
    for k, ld in enumerate(loads):
        np.testing.assert_allclose(net[k], net_joint_moments(ld, centre_m=centre), rtol=1e-13)
        expected = hip_muscle_moments(ld, forces[k], muscles.crosses_hip, centre_m=centre)
        np.testing.assert_allclose(each[k], expected, rtol=1e-13, atol=1e-12)
    assert np.abs(each[:, :, ~muscles.crosses_hip]).max() == 0.0
    assert np.abs(each).max() > 1.0
