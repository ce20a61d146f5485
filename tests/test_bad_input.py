"""Bad input gets a clear error naming what is wrong."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hipocp.generic.model import generic_model
from hipocp.generic.stance import representative_stance
from hipocp.model import Model, MuscleElement, PathPoint
from hipocp.problem import Problem
from hipocp.trial import read_trial_csv, write_trial_csv


@pytest.mark.parametrize("pcsa", [0.0, -1e-4, float("nan")])
def test_non_positive_pcsa_is_named(pcsa):
    with pytest.raises(ValueError, match=r"muscle element 'bad': PCSA must be a positive"):
        MuscleElement(
            "bad", "bad", (PathPoint("pelvis", (0, 0, 0)), PathPoint("femur", (0, -1, 0))), pcsa
        )


def test_path_that_never_reaches_the_leg():
    with pytest.raises(ValueError, match="'p': the path never reaches the leg"):
        MuscleElement(
            "p", "p", (PathPoint("pelvis", (0, 0, 0)), PathPoint("pelvis", (1, 0, 0))), 1e-4
        )


def test_unknown_segment():
    with pytest.raises(ValueError, match="segment 'scapula' is not one of"):
        PathPoint("scapula", (0, 0, 0))


def test_model_without_hip_crossing_muscles():
    with pytest.raises(ValueError, match="has no hip-crossing muscle elements"):
        replace(generic_model(), muscles=())


def test_duplicate_muscle_names():
    m = generic_model()
    with pytest.raises(ValueError, match="duplicate muscle element names"):
        replace(m, muscles=m.muscles + m.muscles[:1])


def test_missing_column_in_trial_file(tmp_path):
    path = tmp_path / "trial.csv"
    write_trial_csv(representative_stance(), path)
    lines = path.read_text().splitlines()
    header_at = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    cols = lines[header_at].split(",")
    drop = cols.index("grf_y_n")
    lines = lines[:header_at] + [
        ",".join(c for j, c in enumerate(r.split(",")) if j != drop) for r in lines[header_at:]
    ]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"trial.csv: missing column\(s\) \['grf_y_n'\]"):
        read_trial_csv(path)


def test_empty_value_in_trial_file_is_named(tmp_path):
    path = tmp_path / "trial.csv"
    write_trial_csv(representative_stance(), path)
    text = path.read_text().splitlines()
    text[-5] = ",".join([text[-5].split(",")[0], ""] + text[-5].split(",")[2:])
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(ValueError, match=r"pelvis_position_m \(pelvis_tx_m\) is not finite"):
        read_trial_csv(path)


def test_unknown_mode_and_missing_cartilage():
    trial = representative_stance()
    model = generic_model()
    with pytest.raises(ValueError, match="unknown mode 'soft'"):
        Problem(model=model, trial=trial, cartilage=None, mode="soft")
    with pytest.raises(ValueError, match="mode 'coupled' needs a cartilage model"):
        Problem(model=model, trial=trial, cartilage=None)


def test_scaling_needs_positive_size():
    with pytest.raises(ValueError, match="scaling needs a positive height and mass"):
        generic_model().scaled(height_m=0.0, body_mass_kg=70.0)


def test_model_type_is_frozen():
    with pytest.raises(AttributeError):
        generic_model().name = "x"  # type: ignore[misc]
    assert isinstance(generic_model(), Model)
    assert np.all(generic_model().f_max_n > 0)
