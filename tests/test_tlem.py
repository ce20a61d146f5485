"""The TLEM 2.0 importer, against the published tables read from the shared data folder.

Expected values are computed here from the tables themselves (never written down): counts,
PCSA, joint centres, distances. Textbook actions at the neutral pose as in
``tests/test_generic_model.py`` (Dostal, Soderberg & Andrews 1986; Németh & Ohlsén 1985).
"""

from __future__ import annotations

import csv
import shutil
import time
from dataclasses import replace

import numpy as np
import pytest

from hipocp.generic.cartilage import generic_cartilage
from hipocp.generic.stance import representative_stance
from hipocp.model import crossing_points, hip_moment_arms, leg_pose
from hipocp.nlp import SolverOptions
from hipocp.problem import DEFAULT_RESERVE_WEIGHT, Problem
from hipocp.solve import solve
from hipocp.tlem.model import DONOR_HEIGHT_M, DONOR_MASS_KG, TABLE_FILES, tlem2_frames, tlem2_model

FLEX, ADD, ROT = 0, 1, 2


@pytest.fixture(scope="module")
def tlem_dir(shared_data):
    path = shared_data / "tlem2"
    if not path.is_dir():
        pytest.skip(f"TLEM 2.0 tables not found at {path}")
    return path


@pytest.fixture(scope="module")
def model(tlem_dir):
    return tlem2_model(tlem_dir)


@pytest.fixture(scope="module")
def neutral(model):
    return leg_pose(model, (0.0, 0.0, 0.0), 0.0, 0.0)


def read_rows(path):
    with path.open(newline="", encoding="utf-8-sig") as fh:
        return [[c.strip() for c in r] for r in csv.reader(fh)]


def joint_centres(tlem_dir) -> dict[tuple[str, str], np.ndarray]:
    rows, out, joint = read_rows(tlem_dir / TABLE_FILES["joints"])[2:], {}, None
    for r in rows:
        joint = r[0] or joint
        out[(joint, r[1])] = np.array([float(c) for c in r[2:5]])
    return out


def joint_axes(tlem_dir) -> dict[tuple[str, str], np.ndarray]:
    rows, out, joint = read_rows(tlem_dir / TABLE_FILES["joints"])[2:], {}, None
    for r in rows:
        joint = r[0] or joint
        if r[5] not in ("", "-"):
            out[(joint, r[1])] = np.array([float(c) for c in r[5:8]])
    return out


def a3_points(tlem_dir) -> dict[str, list[tuple[str, np.ndarray | None]]]:
    """Element name -> [(segment, xyz or None)], straight from table A3."""
    out, element = {}, None
    for r in read_rows(tlem_dir / TABLE_FILES["lines"])[1:]:
        element = r[1] or element
        xyz = None if r[4] in ("", "-") else np.array([float(c) for c in r[4:7]])
        out.setdefault(element, []).append((r[3].rstrip("*"), xyz))
    return out


def group_mean(model, arms, prefix, axis):
    idx = [i for i, m in enumerate(model.muscles) if m.muscle.startswith(prefix)]
    assert idx, f"no muscle named {prefix}*"
    return float(arms[axis, idx].mean())


# ----------------------------------------------------------------------------- content


def test_33_parts_100_elements(model, tlem_dir):
    assert model.name == "tlem2"
    assert len({m.muscle for m in model.muscles}) == 33
    assert len(model.muscles) == 100
    # the selection rule, recomputed from table A3: points on the pelvis and on the leg
    leg = {"Femur", "Tibia", "Patella", "Foot", "Talus"}
    crossing = [
        e
        for e, pts in a3_points(tlem_dir).items()
        if any(s == "Pelvis" for s, _ in pts) and any(s in leg for s, _ in pts)
    ]
    assert len(crossing) == 100
    # element counts per part agree with table 1
    listed = {r[0]: int(r[1]) for r in read_rows(tlem_dir / TABLE_FILES["muscles"])[1:] if r[0]}
    counts = {}
    for m in model.muscles:
        counts[m.muscle] = counts.get(m.muscle, 0) + 1
    for name, n in listed.items():
        key = name.lower().replace(" ", "_")
        if key in counts:
            assert counts[key] == n, name


def test_pcsa_positive_and_from_table_a7(model, tlem_dir):
    assert np.all(model.pcsa_m2 > 0)
    a7 = {r[0]: float(r[4]) for r in read_rows(tlem_dir / TABLE_FILES["architecture"])[1:]}
    names = {m.name: m for m in model.muscles}
    assert names["gluteus_medius_anterior_1"].pcsa_m2 == pytest.approx(
        a7["GluteusMediusAnterior1"] * 1e-4
    )
    assert names["rectus_femoris_1"].pcsa_m2 == pytest.approx(a7["RectusFemorisLateralis1"] * 1e-4)
    assert names["rectus_femoris_2"].pcsa_m2 == pytest.approx(a7["RectusFemorisMedialis1"] * 1e-4)
    total = sum(a7[n.title().replace("_", "")] for n in names if not n.startswith("rectus"))
    assert model.pcsa_m2.sum() == pytest.approx(
        1e-4 * (total + a7["RectusFemorisLateralis1"] + a7["RectusFemorisMedialis1"])
    )


def test_tlem_frames_are_parallel_at_the_reference_pose(tlem_dir):
    """Each joint axis has the same components in both segments it joins."""
    axes = joint_axes(tlem_dir)
    for joint in ("Knee", "Patella", "Talocrural", "Subtalar"):
        pair = [v for (j, _), v in axes.items() if j == joint]
        assert len(pair) == 2, joint
        np.testing.assert_allclose(pair[0], pair[1], atol=1e-9)


def test_tlem_pelvis_frame_is_the_isb_frame(tlem_dir):
    """From the ASIS and PSIS of table A2: Z from left to right ASIS, X in the ASIS-PSIS plane
    towards the front, Y up: the identity within a degree."""
    rows = read_rows(tlem_dir / TABLE_FILES["landmarks"])[2:]
    marks = {r[0]: np.array([float(c) for c in r[1:4]]) for r in rows if len(r) > 3 and r[1]}
    asis, psis = "Anterior Superior Iliac Spine", "Posterior Superior Iliac Spine"
    rasi, lasi = marks[f"Right {asis}"], marks[f"Left {asis}"]
    rpsi, lpsi = marks[f"Right {psis}"], marks[f"Left {psis}"]
    z = (rasi - lasi) / np.linalg.norm(rasi - lasi)
    back = 0.5 * (rasi + lasi) - 0.5 * (rpsi + lpsi)
    x = back - (back @ z) * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    cos_tol = np.cos(np.radians(1.0))
    assert x[0] > cos_tol and y[1] > cos_tol and z[2] > cos_tol


def test_joint_centres_map_as_documented(tlem_dir, model):
    """Femoral head centre at the femur origin, knee at (0, -L, 0) in the femur and at the
    tibia origin, ankle at (0, -L_t, 0) in the tibia: the documented hipocp frames."""
    c = joint_centres(tlem_dir)
    fr = tlem2_frames(tlem_dir)

    def to(segment, tlem_segment, xyz):
        return fr.local(segment, fr.neutral(tlem_segment, xyz))

    femur_l = np.linalg.norm(c[("Hip", "Femur")] - c[("Knee", "Femur")])
    tibia_l = np.linalg.norm(c[("Knee", "Tibia")] - c[("Talocrural", "Tibia")])
    assert model.femur_length_m == pytest.approx(femur_l)
    assert model.tibia_length_m == pytest.approx(tibia_l)
    np.testing.assert_allclose(to("femur", "Femur", c[("Hip", "Femur")]), 0.0, atol=1e-12)
    np.testing.assert_allclose(to("pelvis", "Pelvis", c[("Hip", "Pelvis")]), 0.0, atol=1e-12)
    np.testing.assert_allclose(
        to("femur", "Femur", c[("Knee", "Femur")]), [0.0, -femur_l, 0.0], atol=1e-12
    )
    np.testing.assert_allclose(to("tibia", "Tibia", c[("Knee", "Tibia")]), 0.0, atol=1e-12)
    np.testing.assert_allclose(
        to("tibia", "Tibia", c[("Talocrural", "Tibia")]), [0.0, -tibia_l, 0.0], atol=1e-12
    )
    np.testing.assert_allclose(to("foot", "Talus", c[("Talocrural", "Talus")]), 0.0, atol=1e-12)
    # the hipocp femur is TLEM's turned by well under a degree; its Z stays lateral
    assert fr.axes["femur"][1, 1] > np.cos(np.radians(1.0))
    assert fr.axes["tibia"][1, 1] > np.cos(np.radians(3.0))
    for r in fr.axes.values():
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) == pytest.approx(1.0)


def test_path_points_keep_their_place(tlem_dir, model):
    """Pelvis points are TLEM's (hip centre at the origin); femur points keep their distance
    to the femoral head centre; a muscle's pelvis-femur distance at the neutral pose is TLEM's
    (all TLEM frames parallel there, hipocp's femur turned about the head centre)."""
    c = joint_centres(tlem_dir)
    raw = a3_points(tlem_dir)
    for m in model.muscles:
        tlem = [(s, x) for s, x in raw[m.name.replace("_", " ").title()] if x is not None]
        assert len(tlem) == len(m.path), m.name
        for (seg, xyz), p in zip(tlem, m.path, strict=True):
            if seg == "Pelvis":
                assert p.segment == "pelvis"
                np.testing.assert_allclose(p.xyz_m, xyz - c[("Hip", "Pelvis")], atol=1e-12)
            elif seg == "Femur":
                assert p.segment == "femur"
                assert np.linalg.norm(p.xyz_m) == pytest.approx(
                    np.linalg.norm(xyz - c[("Hip", "Femur")])
                )
            elif seg in ("Tibia", "Patella"):
                assert p.segment == "tibia"
    # rectus femoris 2 (patella insertion) lies in front of the knee, near its height
    rf = next(m for m in model.muscles if m.name == "rectus_femoris_2")
    x, y, _ = rf.path[-1].xyz_m
    assert 0.02 < x < 0.08 and -0.01 < y < 0.05


def test_segment_masses_scale_with_body_mass(tlem_dir, model):
    scaled = tlem2_model(tlem_dir, height_m=1.72, body_mass_kg=78.0)
    assert model.body_mass_kg == DONOR_MASS_KG and model.height_m == DONOR_HEIGHT_M
    for k in ("femur", "tibia", "foot"):
        assert scaled.segments[k].mass_kg == pytest.approx(
            model.segments[k].mass_kg * 78.0 / DONOR_MASS_KG
        )
    # femur centre of mass below the head, inside the thigh
    com = np.array(model.segments["femur"].com_m)
    assert -0.6 * model.femur_length_m < com[1] < -0.3 * model.femur_length_m
    assert 0.1 < model.leg_mass_kg / model.body_mass_kg < 0.25
    # wrapping cylinders scale with the lengths
    ls = 1.72 / DONOR_HEIGHT_M
    for m, s in zip(model.muscles, scaled.muscles, strict=True):
        if m.wrap is not None:
            assert s.wrap.radius_m == pytest.approx(ls * m.wrap.radius_m)
            np.testing.assert_allclose(s.wrap.centre_m, ls * np.array(m.wrap.centre_m))


# ----------------------------------------------------------------------------- actions


def test_textbook_actions_at_neutral(model, neutral):
    arms = hip_moment_arms(model, neutral)
    for part in ("gluteus_medius_anterior", "gluteus_medius_posterior", "gluteus_minimus"):
        assert group_mean(model, arms, part, ADD) < -0.01, part  # abducts
    for part in ("adductor_longus", "adductor_brevis", "adductor_magnus", "gracilis"):
        assert group_mean(model, arms, part, ADD) > 0.02, part  # adducts
    for part in ("iliacus", "psoas_major"):
        assert group_mean(model, arms, part, FLEX) > 0.01, part  # flexes
    for part in (
        "gluteus_maximus",
        "biceps_femoris_caput_longum",
        "semimembranosus",
        "semitendinosus",
    ):
        assert group_mean(model, arms, part, FLEX) < -0.02, part  # extends
    assert group_mean(model, arms, "tensor_fasciae_latae", FLEX) > 0
    assert group_mean(model, arms, "gluteus_medius_posterior", ROT) < 0  # external rotation
    assert group_mean(model, arms, "piriformis", ROT) < 0
    assert group_mean(model, arms, "quadratus_femoris", ROT) < 0


def test_wrapping_changes_iliopsoas_and_gluteus_maximus(model, neutral):
    bare = replace(model, muscles=tuple(replace(m, wrap=None) for m in model.muscles))
    idx = {
        k: [i for i, m in enumerate(model.muscles) if m.muscle.startswith(k)]
        for k in ("iliacus", "psoas", "gluteus_maximus")
    }
    p, s = crossing_points(model, neutral)
    p0, s0 = crossing_points(bare, neutral)
    arms, arms0 = hip_moment_arms(model, neutral), hip_moment_arms(bare, neutral)
    for i in idx["iliacus"] + idx["psoas"]:
        m = model.muscles[i]
        assert m.wrap.segment == "femur"
        np.testing.assert_array_equal(p[:, i], p0[:, i])  # pelvis end kept
        w = m.wrap
        axis = np.asarray(w.axis)
        v = s[:, i] - np.asarray(w.centre_m)  # femur frame = pelvis frame at neutral
        assert np.linalg.norm(v - (v @ axis) * axis) == pytest.approx(w.radius_m)
        # over the femoral head: a longer flexion lever than the straight line
        assert arms[FLEX, i] > arms0[FLEX, i]
        assert 0.015 < arms[FLEX, i] < 0.045
    for i in idx["gluteus_maximus"]:
        m = model.muscles[i]
        assert m.wrap.segment == "pelvis"
        np.testing.assert_array_equal(s[:, i], s0[:, i])  # femur end kept
        assert not np.allclose(p[:, i], p0[:, i])
        assert arms[FLEX, i] < arms0[FLEX, i] < 0  # a stronger extensor
        assert arms[FLEX, i] > -0.1
    # in deep flexion the straight lines of the upper gluteus maximus pass in front of the
    # head; around the cylinder it stays an extensor
    flexed = leg_pose(model, (np.radians(60.0), 0.0, 0.0), np.radians(60.0), 0.0)
    a60, b60 = hip_moment_arms(model, flexed), hip_moment_arms(bare, flexed)
    upper = [i for i in idx["gluteus_maximus"] if "superior" in model.muscles[i].name]
    assert np.all(b60[FLEX, upper] > 0) and np.all(a60[FLEX, upper] < 0)


# ----------------------------------------------------------------------------- solve


def test_tlem2_model_solves_the_default_trial(tlem_dir):
    trial = representative_stance()
    model = tlem2_model(tlem_dir, height_m=trial.height_m, body_mass_kg=trial.body_mass_kg)
    problem = Problem(
        model=model,
        trial=trial,
        cartilage=generic_cartilage(),
        n_instants=14,
        name="tlem2",
        options=SolverOptions(reserve_weight=DEFAULT_RESERVE_WEIGHT),
    )
    t0 = time.perf_counter()
    res = solve(problem, progress=False)
    elapsed = time.perf_counter() - t0
    assert res.solved.all(), [r.reason for r in res.records if not r.solved]
    s = res.summary()
    assert s["model"] == "tlem2" and s["n_muscle_elements"] == 100
    assert 1.5 < s["peak_hcf_bw"] < 6.0
    assert 0.5 < s["peak_pressure_mpa"] < 20.0
    assert elapsed < 120.0


def test_problem_script_writes_outputs(tlem_dir, tmp_path):
    from problems.tlem2_walking import main

    summary = main(
        [
            "--tlem-dir",
            str(tlem_dir),
            "--out",
            str(tmp_path),
            "--instants",
            "5",
            "--mode",
            "rigid",
            "--no-progress",
        ]
    )
    assert summary["instants_failed"] == 0
    assert (tmp_path / "summary.json").is_file()
    assert (tmp_path / "rigid_muscle_forces.csv").is_file()


# ----------------------------------------------------------------------------- bad input


@pytest.fixture
def tlem_copy(tlem_dir, tmp_path):
    """The tables copied to a scratch folder (outside the repository) to be broken."""
    dst = tmp_path / "tlem2"
    shutil.copytree(tlem_dir, dst)
    return dst


def test_missing_table_is_named(tlem_copy):
    (tlem_copy / TABLE_FILES["wrapping"]).unlink()
    with pytest.raises(FileNotFoundError, match="tableA5_wrapping_surfaces.csv not found"):
        tlem2_model(tlem_copy)


def test_missing_folder_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere"):
        tlem2_model(tmp_path / "nowhere")


def test_missing_column_is_named(tlem_copy):
    path = tlem_copy / TABLE_FILES["architecture"]
    rows = read_rows(path)
    drop = rows[0].index("PCSA (cm2)")
    with path.open("w", newline="") as fh:
        csv.writer(fh).writerows([c for j, c in enumerate(r) if j != drop] for r in rows)
    with pytest.raises(
        ValueError, match=r"tableA7_muscle_architecture.csv: missing column\(s\) \['PCSA \(cm2\)'\]"
    ):
        tlem2_model(tlem_copy)


def test_missing_sub_column_is_named(tlem_copy):
    path = tlem_copy / TABLE_FILES["joints"]
    rows = read_rows(path)
    rows[1][4] = "W"  # the Z of the centre of rotation
    with path.open("w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    with pytest.raises(ValueError, match=r"tableA6_joint_centres_axes.csv: missing column"):
        tlem2_model(tlem_copy)


def test_missing_architecture_row_is_named(tlem_copy):
    path = tlem_copy / TABLE_FILES["architecture"]
    rows = [r for r in read_rows(path) if r[0] != "RectusFemorisMedialis1"]
    with path.open("w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    with pytest.raises(ValueError, match="tableA7.*'Rectus Femoris 2'"):
        tlem2_model(tlem_copy)


def test_unknown_segment_is_named(tlem_copy):
    path = tlem_copy / TABLE_FILES["lines"]
    rows = read_rows(path)
    k = next(i for i, r in enumerate(rows) if r[3] == "Femur")
    rows[k][3] = "Scapula"
    with path.open("w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    with pytest.raises(ValueError, match="tableA3.*unknown segment 'Scapula'"):
        tlem2_model(tlem_copy)


def test_missing_joint_is_named(tlem_copy):
    path = tlem_copy / TABLE_FILES["joints"]
    rows = [r for r in read_rows(path) if r[0] != "Talocrural"]
    with path.open("w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    with pytest.raises(ValueError, match="tableA6.*talocrural joint in segment 'Tibia'"):
        tlem2_model(tlem_copy)


def test_left_side_is_refused(tlem_dir):
    with pytest.raises(ValueError, match="right leg"):
        tlem2_model(tlem_dir, side="l")
