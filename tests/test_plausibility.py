"""Implausible input is refused before solving, naming the file, the column and the value:
degrees read as radians and the reverse, angles far outside the model's ranges, a GRF far from
body weight, NaN or gaps inside the stance (filled only when asked); reserves are flagged."""

from __future__ import annotations

import logging
from dataclasses import replace

import numpy as np
import pytest

from hipocp import cli
from hipocp.errors import EXIT_INPUT, ImplausibleInputError, InputError
from hipocp.generic.stance import representative_stance
from hipocp.opensim.files import read_storage, write_sto
from hipocp.opensim.stance import opensim_stance
from hipocp.plausibility import check_trial
from hipocp.trial import write_trial_csv

TRIAL = "opensim-gait2392"


@pytest.fixture(scope="module")
def files(shared_data):
    d = shared_data / TRIAL
    return {
        "model": d / "subject01_simbody_adjusted.osim",
        "kinematics": d / "subject01_walk1_ik.mot",
        "loads": d / "foot_floor_loads.xml",
        "grf": d / "subject01_walk1_grf.mot",
    }


def _stance(files, **changes):
    kw = dict(grf_path=files["grf"], n_instants=5, kinematics_cutoff_hz=None) | changes
    return opensim_stance(
        files["model"], files.pop("kin", files["kinematics"]), files["loads"], **kw
    )


def _rewrite(src, dst, *, in_degrees=None, change=None):
    s = read_storage(src)
    data = s.data.copy()
    if change is not None:
        change(s, data)
    write_sto(
        dst,
        time_s=s.time_s,
        columns=s.columns,
        data=data,
        in_degrees=s.in_degrees if in_degrees is None else in_degrees,
    )
    return dst


def test_the_tutorial_trial_is_plausible(files):
    _, stance, _ = _stance(dict(files))
    assert stance.n_samples == 5


def test_degrees_read_as_radians_are_refused(files, tmp_path):
    kin = _rewrite(files["kinematics"], tmp_path / "ik.mot", in_degrees=False)
    with pytest.raises(ImplausibleInputError) as err:
        _stance(dict(files, kin=kin))
    msg = str(err.value)
    assert msg.startswith(f"{kin}: ") and "degrees read as radians" in msg
    assert "outside the model's range" in msg and "--allow-implausible" in msg


def test_radians_labelled_as_degrees_are_refused(files, tmp_path):
    def to_radians(s, data):
        for j, c in enumerate(s.columns):
            if c not in ("pelvis_tx", "pelvis_ty", "pelvis_tz"):
                data[:, j] = np.deg2rad(data[:, j])

    kin = _rewrite(files["kinematics"], tmp_path / "ik.mot", change=to_radians)
    with pytest.raises(ImplausibleInputError, match=r"ik\.mot: every angle .* radians labelled"):
        _stance(dict(files, kin=kin))


def test_a_coordinate_far_outside_its_range_is_refused_and_allowed_on_request(
    files, tmp_path, caplog
):
    def flex(s, data):
        data[:, s.columns.index("hip_flexion_r")] += 5000.0

    kin = _rewrite(files["kinematics"], tmp_path / "ik.mot", change=flex)
    with pytest.raises(ImplausibleInputError, match=r"ik\.mot: hip_flexion_r is 50\d\d°"):
        _stance(dict(files, kin=kin))
    with caplog.at_level(logging.WARNING, logger="hipocp.plausibility"):
        _, stance, _ = _stance(dict(files, kin=kin), allow_implausible=True)
    assert stance.n_samples == 5
    assert "hip_flexion_r is 50" in caplog.text and "solved as given" in caplog.text


def test_grf_far_from_body_weight_is_refused(files, tmp_path):
    def scale(s, data):
        data[:, :] *= 1e4

    grf = _rewrite(files["grf"], tmp_path / "grf.mot", change=scale)
    with pytest.raises(ImplausibleInputError, match=r"grf\.mot: the GRF peaks at .*body weights"):
        _stance(dict(files), grf_path=grf)


def test_nan_inside_the_stance_is_refused_or_filled_when_asked(files, tmp_path):
    def hole(s, data):
        k = int(np.searchsorted(s.time_s, 1.0))
        data[k : k + 3, s.columns.index("right_foot_force_vy")] = np.nan

    src = read_storage(files["grf"])
    assert "right_foot_force_vy" in src.columns
    grf = _rewrite(files["grf"], tmp_path / "grf.mot", change=hole)
    with pytest.raises(InputError, match=r"grf\.mot: column 'right_foot_force_vy' is nan at t = 1"):
        _stance(dict(files), grf_path=grf)
    _, filled, info = _stance(dict(files), grf_path=grf, fill_gaps=True)
    _, clean, clean_info = _stance(dict(files))
    assert (info.start_s, info.end_s) == (clean_info.start_s, clean_info.end_s)  # same step
    assert filled.n_samples == clean.n_samples


def test_trial_table_checks_name_the_column(tmp_path):
    t = representative_stance()
    check_trial(t)  # the embedded stance is plausible
    with pytest.raises(ImplausibleInputError, match=r"x\.csv: hip_flexion_deg is .*degrees read"):
        check_trial(replace(t, hip_rad=np.rad2deg(t.hip_rad)), source="x.csv")
    small = {k: np.deg2rad(getattr(t, k)) for k in ("hip_rad", "knee_flexion_rad")}
    small["ankle_dorsiflexion_rad"] = np.deg2rad(t.ankle_dorsiflexion_rad)
    with pytest.raises(ImplausibleInputError, match=r"radians labelled as degrees"):
        check_trial(replace(t, **small), source="x.csv")
    with pytest.raises(ImplausibleInputError, match=r"1\.1\de\+04 body weights"):
        check_trial(replace(t, grf_n=t.grf_n * 1e4), source="x.csv")


def test_implausible_trial_table_exits_3_before_writing(tmp_path, capsys):
    from problems import muscle_contributions

    t = representative_stance()
    path = tmp_path / "radians.csv"
    angles = ("hip_rad", "knee_flexion_rad", "ankle_dorsiflexion_rad", "pelvis_rotation_rad")
    radians = replace(t, **{k: np.deg2rad(getattr(t, k)) for k in angles})
    write_trial_csv(radians, path)  # radians in the _deg columns
    out = tmp_path / "run"
    argv = ["--trial", str(path), "--instants", "3", "--out", str(out), "--no-progress"]
    assert cli.run(muscle_contributions.main, argv) == EXIT_INPUT
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "radians.csv" in err[0] and "radians labelled" in err[0]
    assert not out.exists()
