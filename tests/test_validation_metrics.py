"""HCF validation metrics against known answers, and the reader's checks of frame and unit."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from hipocp.opensim.files import write_sto
from hipocp.studies.validation import MeasuredHCF, hcf_errors, read_measured_hcf

PCT = np.linspace(0.0, 100.0, 11)


def _model():
    """A model series with only a vertical component: -(1 + 2 sin(pi t)) BW, peak 3 BW at 50 %."""
    f = np.zeros((11, 3))
    f[:, 1] = -(1.0 + 2.0 * np.sin(np.pi * PCT / 100))
    return f


def test_constant_offsets_give_exact_component_rmse():
    model = _model()
    measured = MeasuredHCF(PCT, model + [0.3, 0.0, -0.4], "femur")
    e = hcf_errors(PCT, model, measured)
    assert e["rmse_x_bw"] == pytest.approx(0.3, abs=1e-12)
    assert e["rmse_y_bw"] == pytest.approx(0.0, abs=1e-12)
    assert e["rmse_z_bw"] == pytest.approx(0.4, abs=1e-12)
    # |measured| = sqrt(y^2 + 0.25), so the magnitude error is known instant by instant
    y = model[:, 1]
    expected = np.sqrt(np.mean((np.abs(y) - np.sqrt(y**2 + 0.25)) ** 2))
    assert e["rmse_magnitude_bw"] == pytest.approx(expected, rel=1e-12)
    assert e["n_instants"] == 11


def test_scaled_series_gives_exact_mape_and_peak_errors():
    model = _model()
    measured = MeasuredHCF(PCT, 1.25 * model, "pelvis")
    e = hcf_errors(PCT, model, measured)
    assert e["mape_pct"] == pytest.approx(20.0, rel=1e-12)  # |m - 1.25 m| / 1.25 m
    assert e["peak_bw"] == pytest.approx(3.0, rel=1e-12)
    assert e["measured_peak_bw"] == pytest.approx(3.75, rel=1e-12)
    assert e["peak_error_bw"] == pytest.approx(-0.75, rel=1e-12)
    assert e["peak_error_pct"] == pytest.approx(-20.0, rel=1e-12)
    assert e["peak_timing_error_pct"] == 0.0
    assert e["rmse_magnitude_bw"] == pytest.approx(
        0.25 * np.sqrt(np.mean(model[:, 1] ** 2)), rel=1e-12
    )


def test_shifted_peak_gives_the_timing_error():
    model = _model()
    shifted = np.zeros_like(model)
    shifted[:, 1] = -(1.0 + 2.0 * np.sin(np.pi * np.clip(PCT - 20, 0, 100) / 80))
    e = hcf_errors(PCT, model, MeasuredHCF(PCT, shifted, "femur"))
    assert e["peak_time_pct"] == 50.0
    assert e["measured_peak_time_pct"] == 60.0
    assert e["peak_timing_error_pct"] == -10.0


def test_measured_series_is_interpolated_to_the_model_instants():
    model = _model()
    fine = np.linspace(0, 100, 201)
    linear = np.column_stack([fine / 100, -fine / 50, np.zeros_like(fine)])  # exact under lerp
    e = hcf_errors(
        PCT, np.column_stack([PCT / 100, -PCT / 50, 0 * PCT]), MeasuredHCF(fine, linear, "femur")
    )
    assert e["rmse_x_bw"] == pytest.approx(0.0, abs=1e-14)
    assert e["rmse_magnitude_bw"] == pytest.approx(0.0, abs=1e-14)
    assert model.shape == (11, 3)


def test_mape_skips_instants_below_the_floor():
    model = np.column_stack([np.zeros(11), -np.ones(11), np.zeros(11)])
    ref = model.copy()
    ref[0, 1] = -0.05  # below the 0.1 BW floor: left out of the MAPE
    e = hcf_errors(PCT, model, MeasuredHCF(PCT, ref, "femur"))
    assert e["mape_instants"] == 10
    assert e["mape_pct"] == 0.0


def _write_csv(path, pct, force, header="stance_pct,fx,fy,fz"):
    rows = [header] + [
        ",".join(f"{v:.17g}" for v in [t, *f]) for t, f in zip(pct, force, strict=True)
    ]
    path.write_text("# measured in vivo, invented numbers\n" + "\n".join(rows) + "\n")
    return path


def test_csv_in_percent_bw_with_axis_mapping(tmp_path):
    model = _model()
    # measured axes (lateral, anterior, superior): hipocp X = measured y, Y = z, Z = x
    measured_axes = np.column_stack([model[:, 2], model[:, 0], model[:, 1]]) * 100
    path = _write_csv(tmp_path / "hcf.csv", PCT, measured_axes)
    m = read_measured_hcf(path, frame="femur", unit="%BW", axes=("y", "z", "x"))
    np.testing.assert_allclose(m.force_bw, model, rtol=1e-15)
    assert m.frame == "femur"


def test_sto_in_newtons_with_time_rescaled_to_stance(tmp_path):
    model = _model()
    t = 0.2 + 0.65 * PCT / 100
    path = write_sto(tmp_path / "hcf.sto", time_s=t, columns=["hx", "hy", "hz"], data=model * 700)
    m = read_measured_hcf(path, frame="pelvis", unit="N", body_weight_n=700.0)
    np.testing.assert_allclose(m.stance_pct, PCT, atol=1e-12)
    np.testing.assert_allclose(m.force_bw, model, rtol=1e-14)


@pytest.mark.parametrize(
    ("frame", "unit", "message"),
    [
        ("tibia", "BW", "unknown frame 'tibia'"),
        ("femur", "kN", "unknown unit 'kN'"),
        ("femur", "N", "unit 'N' needs the subject's body weight"),
    ],
)
def test_unknown_frame_or_unit_names_the_file_and_value(tmp_path, frame, unit, message):
    path = _write_csv(tmp_path / "in_vivo.csv", PCT, _model())
    with pytest.raises(ValueError, match=message) as err:
        read_measured_hcf(path, frame=frame, unit=unit)
    assert "in_vivo.csv" in str(err.value)


def test_more_than_three_force_columns_need_naming(tmp_path):
    force = np.hstack([_model(), np.linalg.norm(_model(), axis=1, keepdims=True)])
    path = _write_csv(tmp_path / "m.csv", PCT, force, header="stance_pct,fx,fy,fz,fres")
    with pytest.raises(ValueError, match=r"m.csv: 4 force columns .* say which three"):
        read_measured_hcf(path, frame="femur", unit="BW")
    m = read_measured_hcf(path, frame="femur", unit="BW", columns=("fx", "fy", "fz"))
    np.testing.assert_allclose(m.force_bw, _model(), rtol=1e-15)


def test_bad_axes_are_named(tmp_path):
    path = _write_csv(tmp_path / "m.csv", PCT, _model())
    with pytest.raises(ValueError, match="must use each of x, y, z once"):
        read_measured_hcf(path, frame="femur", unit="BW", axes=("x", "x", "z"))


def test_stance_window_crops_and_rescales(tmp_path):
    t = np.linspace(0.0, 2.0, 201)
    force = np.column_stack([t, -2 * t, np.zeros_like(t)])  # linear: exact under interpolation
    lines = ["time_s,fx,fy,fz"] + [f"{a:.17g},{a:.17g},{b:.17g},{c:.17g}" for a, b, c in force]
    path = tmp_path / "cycle.csv"
    path.write_text("\n".join(lines) + "\n")
    m = read_measured_hcf(path, frame="femur", unit="BW", stance_s=(0.505, 1.2))
    assert m.stance_pct[0] == 0.0 and m.stance_pct[-1] == 100.0
    np.testing.assert_allclose(m.force_bw[[0, -1], 0], [0.505, 1.2], rtol=1e-12)
    np.testing.assert_allclose(m.force_bw[:, 1], -2 * m.force_bw[:, 0], rtol=1e-12)
    with pytest.raises(ValueError, match=r"cycle.csv: stance 1.5-2.5 s is not inside"):
        read_measured_hcf(path, frame="femur", unit="BW", stance_s=(1.5, 2.5))


def test_opensim_joint_reaction_reads_as_a_measured_series(shared_data):
    """A real .sto (OpenSim's hip reaction on the femur, N, femur frame) over one stance."""
    from hipocp.opensim.files import read_storage

    path = (
        shared_data / "opensim-gait2392" / "reference" / "subject01_JointReaction_ReactionLoads.sto"
    )
    prefix = "hip_r_on_femur_r_in_femur_r_f"
    table = read_storage(path)
    bw = 700.0
    m = read_measured_hcf(
        path,
        frame="femur",
        unit="N",
        body_weight_n=bw,
        columns=tuple(prefix + a for a in "xyz"),
        stance_s=(0.62, 1.41),
    )
    inside = (table.time_s >= 0.62) & (table.time_s <= 1.41)
    peak = np.linalg.norm(np.column_stack([table.column(prefix + a) for a in "xyz"]), axis=1)
    assert m.magnitude_bw.max() == pytest.approx(peak[inside].max() / bw, rel=1e-9)
    assert m.stance_pct[0] == 0.0 and m.stance_pct[-1] == 100.0


def _agreement_inputs(n_ref: int):
    """A double-peaked HCF at 101 instants and the same curve sampled at ``n_ref`` times."""
    from types import SimpleNamespace

    def curve(t):
        peaks = np.exp(-(((t - 0.25) / 0.08) ** 2)) + np.exp(-(((t - 0.75) / 0.08) ** 2))
        return np.column_stack([0.2 * peaks, -3.0 * peaks, 0.1 * peaks]) * 700.0

    t = np.linspace(0.0, 1.0, 101)
    res = SimpleNamespace(time_s=t, hcf_femur_n=curve(t), body_weight_n=700.0)
    ref_t = np.linspace(0.0, 1.0, n_ref)
    return res, ref_t, curve(ref_t)


def test_reaction_agreement_warns_about_a_coarse_reference(caplog):
    """A reference sampled 6 times over stance (an OpenSim analysis with step_interval 10)
    is warned about, and its interpolation alone differs from the exact curve; sampled at
    every frame it agrees."""
    from hipocp.studies.validation import reaction_agreement

    with caplog.at_level(logging.WARNING, logger="hipocp"):
        coarse = reaction_agreement(*_agreement_inputs(6))
    assert "the reference has 6 samples" in caplog.text
    assert coarse["reference_samples"] == 6 and coarse["rms_diff_pct_of_peak"] > 5.0
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="hipocp"):
        fine = reaction_agreement(*_agreement_inputs(101))
    assert caplog.text == ""
    assert fine["reference_samples"] == 101 and fine["rms_diff_pct_of_peak"] < 1e-9
