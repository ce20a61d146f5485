"""The benchmark helpers that can be checked without timing anything: the OpenSim setup
rewrite (inputs absolute, outputs in the temporary folder) and the output comparison."""

from __future__ import annotations

import json
import sys
import xml.etree.ElementTree as ET

from conftest import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))

import compare_outputs  # noqa: E402
import opensim_so_jr  # noqa: E402


def test_opensim_setups_read_from_the_data_and_write_only_to_the_work_folder(shared_data, tmp_path):
    data = shared_data / "opensim-gait2392"
    so = opensim_so_jr.rewrite_setup(data / "setup_static_optimization.xml", tmp_path, None)
    forces = tmp_path / "results" / "subject01_StaticOptimization_force.sto"
    jr = opensim_so_jr.rewrite_setup(data / "setup_JointReaction.xml", tmp_path, forces)
    assert so.parent == tmp_path and jr.parent == tmp_path
    for setup in (so, jr):
        tool = ET.parse(setup).getroot().find("AnalyzeTool")
        for tag in opensim_so_jr.INPUTS:
            path = tool.find(tag).text
            assert path.startswith(str(data.resolve())), (tag, path)
            assert (data / path).exists()
        for name in tool.find("force_set_files").text.split():
            assert name.startswith(str(data.resolve())) and (data / name).exists()
        assert tool.find("results_directory").text == str(tmp_path / "results")
    assert [f.text for f in ET.parse(jr).getroot().iter("forces_file")] == [str(forces)]


def _folder(path, force, seconds):
    path.mkdir()
    (path / "hcf.csv").write_text(f"time_s,hcf_x_bw,solve_time_ms\n0,{force},{seconds}\n")
    (path / "summary.json").write_text(json.dumps({"peak_hcf_bw": force, "wall_time_s": seconds}))
    return path


def test_compare_outputs_ignores_timings_and_finds_a_changed_result(tmp_path, capsys):
    before = _folder(tmp_path / "a", 3.0, 1.0)
    same = _folder(tmp_path / "b", 3.0 + 1e-9, 2.0)
    changed = _folder(tmp_path / "c", 3.1, 1.0)
    assert compare_outputs.main([str(before), str(same)]) == 0
    assert compare_outputs.main([str(before), str(changed)]) == 1
    out = capsys.readouterr().out
    assert "DIFFERS  hcf.csv" in out and "hcf_x_bw" in out
    assert "DIFFERS  summary.json" in out and "peak_hcf_bw" in out
