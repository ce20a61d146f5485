"""The study scripts run end to end and write every output (few instants)."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytestmark = pytest.mark.filterwarnings("ignore::ResourceWarning")  # distributed's teardown

SCRIPTS = [
    "sensitivity_study",
    "monte_carlo",
    "muscle_contributions",
    "recruitment_criteria",
    "validate_hcf",
]


@pytest.mark.parametrize("name", SCRIPTS)
def test_every_script_has_help(name, capsys):
    import importlib

    module = importlib.import_module(f"problems.{name}")
    with pytest.raises(SystemExit) as exit_:
        module.main(["--help"])
    assert exit_.value.code == 0
    assert "usage" in capsys.readouterr().out


@pytest.mark.slow
def test_sensitivity_script(tmp_path):
    from problems import sensitivity_study

    out = sensitivity_study.main(
        ["--instants", "5", "--workers", "2", "--out", str(tmp_path), "--no-progress"]
    )
    assert out["complete"]
    for name in [
        "sensitivity.csv",
        "coupled_vs_uncoupled.csv",
        "findings.json",
        "sensitivity_coupled.png",
        "sensitivity_uncoupled.png",
    ]:
        assert (tmp_path / name).is_file(), name
    assert len(list((tmp_path / "runs").glob("*.npz"))) == 10
    findings = {f["finding"]: f for f in out["findings"]}
    assert findings["coupled vs uncoupled HCF differ < 1 %"]["holds"]
    assert findings["cartilage variants change the HCF < 5 %"]["holds"]
    again = sensitivity_study.main(  # resumes from the stored runs
        ["--instants", "5", "--workers", "1", "--out", str(tmp_path), "--no-progress"]
    )
    assert again["findings"] == out["findings"]


@pytest.mark.slow
def test_recruitment_script(tmp_path):
    from problems import recruitment_criteria

    rows = recruitment_criteria.main(
        [
            "--instants",
            "5",
            "--workers",
            "2",
            "--criteria",
            "stress_squared",
            "min_max",
            "--out",
            str(tmp_path),
            "--no-progress",
        ]
    )
    assert [r["criterion"] for r in rows] == ["stress_squared", "min_max"]
    assert rows[0]["hcf_max_diff_pct"] == 0.0 and rows[1]["hcf_max_diff_pct"] > 0.0
    assert (tmp_path / "recruitment.csv").is_file() and (tmp_path / "recruitment.png").is_file()


def test_muscle_contributions_script(tmp_path):
    from problems import muscle_contributions

    s = muscle_contributions.main(["--instants", "5", "--out", str(tmp_path), "--no-progress"])
    assert s["instants_solved"] == 5 and s["max_sum_residual_bw"] < 1e-6
    for name in [
        "contributions.csv",
        "contribution_flags.csv",
        "contributions.png",
        "contributions_summary.json",
    ]:
        assert (tmp_path / name).is_file(), name


def test_validate_hcf_script_recovers_a_known_error(tmp_path):
    """A 'measured' series 10 % above the model's own HCF gives a MAPE of 100 * 0.1 / 1.1."""
    from hipocp.problem import default_problem
    from hipocp.solve import solve
    from problems import validate_hcf

    res = solve(default_problem(n_instants=5), progress=False)
    measured = 1.1 * res.hcf_femur_n / res.body_weight_n * 100  # % BW
    lines = ["stance_pct,fx,fy,fz"] + [
        ",".join(f"{v:.17g}" for v in [t, *f])
        for t, f in zip(res.stance_pct, measured, strict=True)
    ]
    path = tmp_path / "in_vivo.csv"
    path.write_text("\n".join(lines) + "\n")
    report = validate_hcf.main(
        [
            "--measured",
            str(path),
            "--frame",
            "femur",
            "--unit",
            "%BW",
            "--instants",
            "5",
            "--out",
            str(tmp_path / "v"),
            "--no-progress",
        ]
    )
    assert report["mape_pct"] == pytest.approx(100 * 0.1 / 1.1, rel=1e-9)
    assert report["peak_timing_error_pct"] == 0.0
    assert json.loads((tmp_path / "v" / "validation.json").read_text())["frame"] == "femur"
    assert (tmp_path / "v" / "validation.png").is_file()
    assert np.isfinite(report["rmse_magnitude_bw"])


def test_validate_hcf_script_checks_the_file_before_solving(tmp_path):
    from problems import validate_hcf

    path = tmp_path / "m.csv"
    path.write_text("stance_pct,fx,fy,fz\n0,0,-1,0\n100,0,-1,0\n")
    with pytest.raises(ValueError, match=r"m.csv: unknown unit 'lbf'"):
        validate_hcf.main(
            [
                "--measured",
                str(path),
                "--frame",
                "femur",
                "--unit",
                "lbf",
                "--out",
                str(tmp_path / "v"),
            ]
        )
    assert not (tmp_path / "v").exists()
