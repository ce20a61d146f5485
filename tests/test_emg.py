"""EMG chain on a synthetic signal of known envelope, channel maps, tracking, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from hipocp.muscles import emg, hill
from hipocp.opensim.files import write_sto

RATE = 1000.0


def _synthetic(tmp_path, kind="sto"):
    """Two channels: a 150 Hz carrier modulated by known envelopes."""
    t = np.arange(0, 2.0, 1 / RATE)
    rise = 0.5 * (1 - np.cos(np.pi * np.clip((t - 0.6) / 0.4, 0.0, 1.0)))
    rise *= 0.5 * (1 + np.cos(np.pi * np.clip((t - 1.3) / 0.4, 0.0, 1.0)))
    env = np.column_stack([1.0 + 0.5 * np.sin(2 * np.pi * t), 0.2 + 0.8 * rise])
    carrier = np.sin(2 * np.pi * 150.0 * t)
    data = 0.3 * env * carrier[:, None]
    if kind == "sto":
        path = write_sto(tmp_path / "emg.sto", time_s=t, columns=["a_r", "b_r"], data=data)
    else:
        path = tmp_path / "emg.csv"
        rows = ["time,a_r,b_r"] + [
            ",".join(repr(float(v)) for v in r) for r in np.column_stack([t, data])
        ]
        path.write_text("\n".join(rows) + "\n")
    return path, t, env


@pytest.mark.parametrize("kind", ["sto", "csv"])
def test_emg_chain_recovers_a_known_envelope(tmp_path, kind):
    path, t, env = _synthetic(tmp_path, kind)
    rec = emg.read_emg(path)
    assert rec.channels == ("a_r", "b_r") and rec.rate_hz == pytest.approx(RATE)
    out = emg.process_emg(rec)
    inner = (t > 0.2) & (t < 1.8)
    expect = env / env.max(axis=0)
    assert np.abs(out.excitation[inner] - expect[inner]).max() < 0.01
    assert out.maxima == pytest.approx(0.3 * env.max(axis=0) * 2 / np.pi, rel=0.01)
    given = emg.process_emg(rec, maxima={"a_r": 1.0, "b_r": 1.0})
    assert given.excitation[inner, 0] == pytest.approx(0.3 * env[inner, 0] * 2 / np.pi, abs=0.005)


def test_emg_activations_follow_the_dynamics(tmp_path):
    path, t, env = _synthetic(tmp_path)
    out = emg.process_emg(emg.read_emg(path), channels=["b_r"])
    times = np.array([0.5, 0.8, 1.2])
    a = emg.emg_activations(out, ["b_r"], times, curves=hill.CARDIFF)
    assert a[0, 0] == pytest.approx(0.2, abs=0.005)
    assert a[2, 0] == pytest.approx(1.0, abs=0.005)
    # rising: the activation lags the excitation by about tau_act
    u = out.channel("b_r")
    k = np.searchsorted(t, 0.8)
    assert u[k - 14] < a[1, 0] < u[k]
    late = emg.emg_activations(out, ["b_r"], times, curves=hill.CARDIFF, delay_s=0.05)
    assert late[1, 0] < a[1, 0]
    with pytest.raises(ValueError, match=r"outside the EMG recording"):
        emg.emg_activations(out, ["b_r"], [2.5])


def test_channel_map_and_its_errors():
    names = ("glmed_1", "glmed_2", "rf_1")
    groups = ("gluteus_medius", "gluteus_medius", "rectus_femoris")
    cmap = emg.map_channels(
        {"GluMed_r": "gluteus_medius", "RF_r": ["rf_1"]},
        names,
        groups,
        available=["GluMed_r", "RF_r"],
    )
    assert cmap.elements == ((0, 1), (2,))
    assert cmap.tracked.tolist() == [0, 1, 2] and cmap.channel_of_tracked.tolist() == [0, 0, 1]
    with pytest.raises(ValueError, match=r"EMG channel 'TA_r' maps to no muscle"):
        emg.map_channels({"TA_r": []}, names, groups)
    with pytest.raises(ValueError, match=r"maps to 'tibialis', which is neither a muscle nor"):
        emg.map_channels({"TA_r": ["tibialis"]}, names, groups)
    with pytest.raises(ValueError, match=r"EMG channel 'Sol_r' is not in the recording"):
        emg.map_channels({"Sol_r": ["rf_1"]}, names, groups, available=["RF_r"])
    with pytest.raises(ValueError, match=r"mapped to more than one EMG channel"):
        emg.map_channels({"A": ["rf_1"], "B": ["rectus_femoris"]}, names, groups)


def test_unreadable_sampling_rate(tmp_path):
    t = np.concatenate([np.arange(0, 0.1, 0.001), np.arange(0.1005, 0.2, 0.002)])
    path = write_sto(tmp_path / "jitter.sto", time_s=t, columns=["a"], data=np.zeros((len(t), 1)))
    with pytest.raises(ValueError, match=r"cannot read the sampling rate from the time column"):
        emg.read_emg(path)
    bad = tmp_path / "notime.csv"
    bad.write_text("frame,a\n1,0.1\n2,0.2\n")
    with pytest.raises(ValueError, match=r"the first column must be the time"):
        emg.read_emg(bad)
    one = tmp_path / "one.csv"
    one.write_text("time,a\n0.0,0.1\n")
    with pytest.raises(ValueError, match=r"cannot read the sampling rate: the time column needs"):
        emg.read_emg(one)
    with pytest.raises(ValueError, match=r"EMG must be a .mot, .sto or .csv file"):
        emg.read_emg(tmp_path / "emg.c3d")


def test_filter_cutoffs_are_checked(tmp_path):
    path, _, _ = _synthetic(tmp_path)
    rec = emg.read_emg(path)
    with pytest.raises(ValueError, match=r"band-pass high cut-off 600 Hz must be between 0 and"):
        emg.process_emg(rec, band_hz=(20, 600))
    with pytest.raises(ValueError, match=r"no EMG channel 'c_r'"):
        emg.process_emg(rec, channels=["c_r"])


def test_tracking_term_pulls_activations_to_targets():
    from hipocp.problem import default_problem
    from hipocp.solve import solve

    n = 11
    problem = default_problem(n_instants=n, mode="rigid")
    trial = problem.trial.resampled(n)
    par = hill.generic_parameters(problem.model)
    hs = hill.hill_stance(
        par, hill.generic_musculotendon_lengths(problem.model, trial), trial.time_s
    )
    model = problem.model
    cmap = emg.map_channels(
        {"GluMed": "gluteus_medius_anterior", "RF": "rectus_femoris"},
        model.muscle_names,
        [m.muscle for m in model.muscles],
    )
    targets_c = np.column_stack([np.full(n, 0.3), np.full(n, 0.2)])
    hp = hill.with_hill(problem, hs)
    effort = hp.terms
    tracked = hill.with_hill(problem, hs, terms=(*effort, emg.emg_tracking_term(cmap, weight=50)))
    from dataclasses import replace

    tracked = replace(
        tracked,
        parameter_values=tracked.parameter_values
        | {"emg_target": emg.emg_targets(cmap, targets_c)},
    )
    base = solve(hp, force_bounds=hill.HillBounds(hs, dynamics=False), progress=False)
    res = solve(tracked, force_bounds=hill.HillBounds(hs, dynamics=False), progress=False)
    assert base.solved.all() and res.solved.all()
    err0 = emg.tracking_error(cmap, hs.activations(base.forces_n), targets_c)
    err1 = emg.tracking_error(cmap, hs.activations(res.forces_n), targets_c)
    for channel in ("GluMed", "RF"):
        assert err1[channel]["rms_error"] < 0.5 * err0[channel]["rms_error"]
    assert set(res.records[0].terms) == {"activation_squared", "emg_tracking"}


def test_shared_emg_trial_channels(shared_data):
    folder = shared_data / "emg-walking-gait2392"
    if not folder.is_dir():
        pytest.skip(f"{folder} not found")
    rec = emg.read_emg(folder / "EMG_gait.mot")
    assert rec.rate_hz == pytest.approx(1000.0)
    out = emg.process_emg(rec, channels=["GluMed_r", "RF_r", "HamM_r", "HamL_r"])
    assert np.all(out.excitation.max(axis=0) == pytest.approx(1.0))
    from hipocp.opensim.kinematics import read_osim

    osim = read_osim(folder / "ScaledModel.osim")
    names = osim.muscles_crossing("hip_r")
    cmap = emg.map_channels(
        {"GluMed_r": ["glut_med1_r", "glut_med2_r", "glut_med3_r"], "RF_r": ["rect_fem_r"]},
        names,
        available=rec.channels,
    )
    assert len(cmap.tracked) == 4
    with pytest.raises(ValueError, match=r"EMG channel 'TFL_r' is not in the recording"):
        emg.map_channels({"TFL_r": ["tfl_r"]}, names, available=rec.channels)
