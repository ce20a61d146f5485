"""Bad input files get one clear error naming the file and the line, column, muscle or value;
from a script, one line on stderr, exit code 3 and no output folder."""

from __future__ import annotations

import shutil

import pytest

from hipocp import cli
from hipocp.errors import EXIT_INPUT
from hipocp.generic.stance import representative_stance
from hipocp.trial import TrialFileError, read_trial_csv, write_trial_csv


@pytest.fixture
def table(tmp_path):
    path = tmp_path / "trial.csv"
    write_trial_csv(representative_stance(), path)
    return path


def _lines(path):
    return path.read_text().splitlines()


def test_empty_and_header_only_tables(table):
    lines = _lines(table)
    header_at = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    table.write_text("")
    with pytest.raises(TrialFileError, match=r"trial\.csv: no table found"):
        read_trial_csv(table)
    table.write_text("\n".join(lines[: header_at + 1]) + "\n")
    with pytest.raises(TrialFileError, match=r"trial\.csv: the table has a header but no data"):
        read_trial_csv(table)


def test_binary_file(table):
    table.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00binary")
    with pytest.raises(TrialFileError, match=r"trial\.csv: not a text file"):
        read_trial_csv(table)


def test_ragged_row_names_the_line(table):
    lines = _lines(table)
    lines[-3] += ",1.0"
    table.write_text("\n".join(lines) + "\n")
    n = len(lines) - 2
    with pytest.raises(TrialFileError, match=rf"trial\.csv: line {n} has 22 values, expected 21"):
        read_trial_csv(table)


def test_non_number_names_line_and_column(table):
    lines = _lines(table)
    cells = lines[-1].split(",")
    cells[7] = "abc"
    lines[-1] = ",".join(cells)
    table.write_text("\n".join(lines) + "\n")
    with pytest.raises(
        TrialFileError, match=rf"line {len(lines)}, column 'hip_flexion_deg': 'abc' is not a number"
    ):
        read_trial_csv(table)


def test_duplicated_column_is_refused(table):
    lines = _lines(table)
    header_at = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    for i in range(header_at, len(lines)):
        lines[i] += "," + lines[i].split(",")[7]
    table.write_text("\n".join(lines) + "\n")
    with pytest.raises(TrialFileError, match=r"duplicate column\(s\) \['hip_flexion_deg'\]"):
        read_trial_csv(table)


def test_bad_body_mass_is_named(table):
    table.write_text(table.read_text().replace("# body_mass_kg: ", "# body_mass_kg: x"))
    with pytest.raises(TrialFileError, match=r"'# body_mass_kg: x.*' is not a number"):
        read_trial_csv(table)


def test_a_bad_trial_from_a_script_is_one_line_exit_3(table, tmp_path, capsys):
    from problems import muscle_contributions

    table.write_text("")
    out = tmp_path / "run"
    code = cli.run(muscle_contributions.main, ["--trial", str(table), "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == EXIT_INPUT and len(err) == 1
    assert f"error: {table}: no table found" in err[0]
    assert not out.exists()


def test_nan_path_point_in_an_osim_names_the_file_and_muscle(shared_data, tmp_path):
    from hipocp.opensim.parse import read_osim

    src = shared_data / "opensim-gait2392" / "subject01_simbody_adjusted.osim"
    text = src.read_text()
    at = text.index('<PathPoint name="glut_med1_r-P1">')
    loc = text.index("<location>", at)
    end = text.index("</location>", loc)
    bad = tmp_path / "model.osim"
    bad.write_text(text[: loc + len("<location>")] + "nan 0 0" + text[end:])
    with pytest.raises(ValueError, match=r"model\.osim.*glut_med1_r.*<location> 'nan 0 0' is not"):
        read_osim(bad)


def test_nan_tlem_coordinate_names_file_line_and_muscle(shared_data, tmp_path):
    from hipocp.tlem.model import tlem2_model

    folder = tmp_path / "tlem2"
    shutil.copytree(shared_data / "tlem2", folder)
    path = folder / "tableA3_muscle_lines_of_action.csv"
    lines = path.read_text().splitlines(keepends=True)
    k = next(i for i, line in enumerate(lines) if line.startswith("Adductor Brevis Mid,"))
    cells = lines[k].split(",")
    cells[4] = "nan"
    lines[k] = ",".join(cells)
    path.write_text("".join(lines))
    with pytest.raises(
        ValueError,
        match=rf"tableA3_muscle_lines_of_action\.csv: line {k + 1}: column 'X': 'nan' is not a "
        r"finite number \(muscle part 'Adductor Brevis Mid', element 'Adductor Brevis Mid 1'\)",
    ):
        tlem2_model(folder)
