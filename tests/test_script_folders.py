"""Whole output folders of ``problems/opensim_tutorial.py`` and ``problems/hill_emg_walking.py``:
an unwritable ``--out`` is refused before anything is solved, a run that fails leaves ``--out``
as it was, and a run that completes replaces it whole."""

from __future__ import annotations

import json

import pytest
from folder_helpers import unwritable_out

from hipocp import cli
from hipocp.errors import EXIT_INPUT
from problems import hill_emg_walking, opensim_tutorial


def _snapshot(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def _old_run(folder):
    folder.mkdir()
    (folder / "summary.json").write_text('{"old": true}\n')
    (folder / "stale_from_an_old_run.csv").write_text("x\n")
    return _snapshot(folder)


def _script_args(script, shared, out):
    if script is opensim_tutorial:
        return ["--data-dir", str(shared), "--instants", "5", "--no-figures", "--out", str(out)]
    return ["--default-trial", "--instants", "5", "--no-progress", "--out", str(out)]


@pytest.mark.parametrize("script", [opensim_tutorial, hill_emg_walking])
@pytest.mark.parametrize("kind", ["file", "readonly"])
def test_unwritable_out_is_refused_before_solving(tmp_path, script, kind, capsys, monkeypatch):
    def no_run(*args, **kwargs):
        raise AssertionError("ran before checking --out")

    monkeypatch.setattr(script, "_run", no_run)
    out, expected = unwritable_out(tmp_path, kind)
    before = sorted(tmp_path.rglob("*"))
    code = cli.run(script.main, _script_args(script, tmp_path, out))
    err = capsys.readouterr().err.strip().splitlines()
    assert code == EXIT_INPUT and len(err) == 1 and expected in err[0]
    assert sorted(tmp_path.rglob("*")) == before


def test_failed_tutorial_run_leaves_out_as_it_was(shared_data, tmp_path, monkeypatch):
    """The ligament file is written into the fresh folder, then the first solve fails."""

    def failing_solve(*args, **kwargs):
        raise RuntimeError("solver broke")

    monkeypatch.setattr(opensim_tutorial, "solve", failing_solve)
    out = tmp_path / "run"
    before = _old_run(out)
    with pytest.raises(RuntimeError, match="solver broke"):
        opensim_tutorial.main(_script_args(opensim_tutorial, shared_data, out))
    assert _snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no temporary left


def test_failed_hill_run_leaves_out_as_it_was(tmp_path, monkeypatch):
    def half_written(out, **kwargs):
        (out / "ideal_forces.csv").write_text("half\n")
        raise RuntimeError("solver broke")

    monkeypatch.setattr(hill_emg_walking, "hill_vs_ideal", half_written)
    out = tmp_path / "run"
    before = _old_run(out)
    with pytest.raises(RuntimeError, match="solver broke"):
        hill_emg_walking.main(_script_args(hill_emg_walking, tmp_path, out))
    assert _snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


@pytest.mark.slow
def test_completed_tutorial_run_replaces_out_whole(shared_data, tmp_path):
    out = tmp_path / "run"
    _old_run(out)
    opensim_tutorial.main(_script_args(opensim_tutorial, shared_data, out))
    assert not (out / "stale_from_an_old_run.csv").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert "old" not in summary and summary["rigid, whole leg, inertia"]["n_instants"] == 5
    assert (out / "generic_ligaments.csv").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_completed_hill_run_replaces_out_whole(tmp_path):
    out = tmp_path / "run"
    _old_run(out)
    hill_emg_walking.main(_script_args(hill_emg_walking, tmp_path, out))
    assert not (out / "stale_from_an_old_run.csv").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["study"] == "hill_vs_ideal" and summary["n_instants"] == 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
