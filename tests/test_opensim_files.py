"""OpenSim table and ExternalLoads readers, on the shared data and on bad input."""

from __future__ import annotations

import re

import numpy as np
import pytest

from hipocp.opensim.files import (
    external_force_columns,
    read_external_loads,
    read_storage,
    write_sto,
)


@pytest.fixture(scope="module")
def gait(shared_data):
    return shared_data / "opensim-gait2392"


def test_ik_motion_storage_header(gait):
    ik = read_storage(gait / "subject01_walk1_ik.mot", require_in_degrees=True)
    assert ik.name == "Coordinates"
    assert ik.in_degrees is True
    assert len(ik.columns) == 23
    assert int(ik.header["nColumns"]) == len(ik.columns) + 1
    assert ik.n_rows == int(ik.header["nRows"])
    assert ik.time_s[0] == pytest.approx(0.5) and ik.time_s[-1] == pytest.approx(4.0)
    assert {"hip_flexion_r", "knee_angle_r", "pelvis_tx"} <= set(ik.columns)
    assert ik.has("hip_adduction_l") and not ik.has("time")
    assert ik.column("hip_flexion_r").shape == (ik.n_rows,)


def test_grf_in_simm_motion_style(gait):
    grf = read_storage(gait / "subject01_walk1_grf.mot")
    assert grf.name == "subject01_walk1_grf.mot"
    assert grf.in_degrees is None  # this header says nothing about degrees
    assert int(grf.header["datacolumns"]) == len(grf.columns) + 1
    assert grf.n_rows == int(grf.header["datarows"])
    for side in ("right", "left"):
        for kind in ("force_v", "force_p", "torque_"):
            assert all(grf.has(f"{side}_foot_{kind}{a}") for a in "xyz")
    lo, hi = (float(v) for v in grf.header["range"].split())
    assert grf.time_s[0] == pytest.approx(lo) and grf.time_s[-1] == pytest.approx(hi)


@pytest.mark.parametrize(
    "name, column",
    [
        ("subject01_StaticOptimization_force.sto", "glut_med1_r"),
        ("subject01_StaticOptimization_activation.sto", "iliacus_r"),
        ("subject01_JointReaction_ReactionLoads.sto", "hip_r_on_femur_r_in_femur_r_fx"),
    ],
)
def test_reference_outputs(gait, name, column):
    s = read_storage(gait / "reference" / name, require_in_degrees=True)
    assert s.in_degrees is False
    assert s.n_rows == int(s.header["nRows"])
    assert s.time_s[0] == pytest.approx(0.5) and s.time_s[-1] == pytest.approx(2.0, abs=0.02)
    assert np.all(np.isfinite(s.column(column)))


def test_kilohertz_kinematics(gait):
    s = read_storage(gait / "subject01_walk1_Kinematics.sto", require_in_degrees=True)
    assert s.in_degrees is True and len(s.columns) == 23
    assert np.allclose(np.diff(s.time_s), 1e-3)


def test_emg_table_with_mixed_header(shared_data):
    path = shared_data / "emg-walking-gait2392" / "EMG_gait.mot"
    emg = read_storage(path)
    assert len(emg.columns) == 24
    assert {"GluMed_r", "RF_r", "TFL_l"} <= set(emg.columns)
    assert emg.header["datarows"] == str(emg.n_rows)
    assert np.allclose(np.diff(emg.time_s), 1e-3)
    msg = f"{path}: header has no inDegrees=yes|no line; cannot tell whether angles are in degrees"
    with pytest.raises(ValueError, match=re.escape(msg)):
        read_storage(path, require_in_degrees=True)


def test_missing_in_degrees_is_refused_when_required(tmp_path):
    path = tmp_path / "angles.mot"
    path.write_text(
        "Coordinates\nversion=1\nnRows=2\nnColumns=2\nendheader\n"
        "time\thip_flexion_r\n0.0\t10.0\n0.01\t11.0\n"
    )
    assert read_storage(path).in_degrees is None
    msg = f"{path}: header has no inDegrees=yes|no line; cannot tell whether angles are in degrees"
    with pytest.raises(ValueError, match=re.escape(msg)):
        read_storage(path, require_in_degrees=True)


def test_opensim4_header_without_name(tmp_path):
    path = tmp_path / "states.sto"
    path.write_text(
        "version=1\nOpenSimVersion=4.1\nDataType=double\ninDegrees=no\nendheader\n"
        "time\ta\tb\n0\t1\t2\n0.5\t3\t4\n"
    )
    s = read_storage(path, require_in_degrees=True)
    assert s.name == "" and s.in_degrees is False
    assert s.header["OpenSimVersion"] == "4.1" and s.header["DataType"] == "double"
    assert s.columns == ("a", "b")
    assert np.array_equal(s.data, [[1, 2], [3, 4]])


def test_write_read_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    time = np.linspace(0.0, 1.0, 7)
    data = rng.normal(size=(7, 3)) * np.array([1e-9, 1.0, 1e6])
    path = write_sto(
        tmp_path / "out.sto",
        time_s=time,
        columns=["a", "hip_flexion_r", "force_n"],
        data=data,
        name="results",
        in_degrees=True,
    )
    assert not list(tmp_path.glob("*.part"))
    s = read_storage(path, require_in_degrees=True)
    assert s.name == "results" and s.in_degrees is True
    assert s.columns == ("a", "hip_flexion_r", "force_n")
    assert np.array_equal(s.time_s, time) and np.array_equal(s.data, data)
    assert s.header["DataType"] == "double" and s.header["version"] == "1"
    # written twice: replaced, not appended
    write_sto(path, time_s=time[:2], columns=["x"], data=[[1.0], [2.0]])
    assert read_storage(path).columns == ("x",)


def test_write_rejects_bad_shapes(tmp_path):
    with pytest.raises(ValueError, match=r"data has shape \(2, 2\), expected \(2, 3\)"):
        write_sto(tmp_path / "x.sto", time_s=[0, 1], columns=["a", "b", "c"], data=np.ones((2, 2)))
    with pytest.raises(ValueError, match="without whitespace"):
        write_sto(tmp_path / "x.sto", time_s=[0, 1], columns=["a b"], data=np.ones((2, 1)))
    assert not (tmp_path / "x.sto").exists()


def _table(tmp_path, header: str, rows: str):
    path = tmp_path / "t.sto"
    path.write_text(header + "endheader\n" + rows)
    return path


def test_column_count_against_header(tmp_path):
    path = _table(tmp_path, "x\nnColumns=4\ninDegrees=no\n", "time\ta\tb\n0\t1\t2\n")
    msg = f"{path}: header declares 4 columns (time included) but line 5 has 3 labels"
    with pytest.raises(ValueError, match=re.escape(msg)):
        read_storage(path)


def test_non_numeric_cell_names_line_and_column(tmp_path):
    path = _table(tmp_path, "x\ninDegrees=no\n", "time\ta\tb\n0\t1\t2\n0.1\t1\tabc\n")
    with pytest.raises(ValueError, match=re.escape(f"{path}: line 6, column 'b': 'abc' is not")):
        read_storage(path)


def test_times_must_increase(tmp_path):
    path = _table(tmp_path, "x\ninDegrees=no\n", "time\ta\n0\t1\n0.1\t1\n0.1\t2\n")
    msg = f"{path}: time does not increase at data row 3 (line 7): 0.1 then 0.1"
    with pytest.raises(ValueError, match=re.escape(msg)):
        read_storage(path)


def test_first_column_must_be_time(tmp_path):
    path = _table(tmp_path, "x\n", "frame\ta\n0\t1\n")
    with pytest.raises(ValueError, match="the first column must be 'time', got 'frame'"):
        read_storage(path)


def test_unknown_column_lists_close_names(gait):
    ik = read_storage(gait / "subject01_walk1_ik.mot")
    with pytest.raises(ValueError, match=r"no column 'hip_flexion' \(close: 'hip_flexion_r'"):
        ik.column("hip_flexion")


def test_external_loads(gait):
    forces = read_external_loads(gait / "foot_floor_loads.xml")
    assert [f.name for f in forces] == ["right_foot", "left_foot"]
    assert [f.applied_to_body for f in forces] == ["calcn_r", "calcn_l"]
    assert all(f.force_expressed_in_body == "ground" for f in forces)
    assert forces[0].force_identifier == "right_foot_force_v"
    assert forces[0].point_identifier == "right_foot_force_p"
    assert forces[0].datafile == gait / "subject01_walk1_grf.mot"
    grf = read_storage(forces[0].datafile)
    for f in forces:
        force, point, torque = external_force_columns(f, grf)
        assert force.shape == point.shape == torque.shape == (grf.n_rows, 3)
        assert np.array_equal(force[:, 1], grf.column(f"{f.name}_force_vy"))
        assert force[:, 1].max() > 500.0  # the vertical reaction is the large one
        assert np.ptp(point[force[:, 1] > 50, 1]) < 1e-6  # the centre of pressure is on the floor


def test_grf_columns_not_matching_external_loads(gait, tmp_path):
    xml = gait / "foot_floor_loads.xml"
    forces = read_external_loads(xml)
    grf_path = write_sto(
        tmp_path / "plates.mot",
        time_s=[0.0, 0.001],
        columns=[f"FP1_{k}{a}" for k in "FPM" for a in "XYZ"],
        data=np.zeros((2, 9)),
    )
    grf = read_storage(grf_path)
    msg = (
        f"{xml}: ExternalForce 'right_foot': force_identifier 'right_foot_force_v' needs column "
        f"'right_foot_force_vx', not in {grf_path}"
    )
    with pytest.raises(ValueError, match=re.escape(msg) + "$"):
        external_force_columns(forces[0], grf)
