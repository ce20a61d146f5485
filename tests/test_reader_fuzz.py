"""Seeded fuzzing of the trial-table and OpenSim-table readers.

Each case mutates a valid file: random truncation, byte flips, NaN/Inf injected into a cell,
ragged rows, duplicated columns, binary junk, and column shuffles. A shuffle (the same columns
in another order) must read back to the same data; every other case must either read (a byte
flip can turn a digit into another digit, which is still a valid file) or raise the reader's
own error type with a message that names the file. No other exception is acceptable.
"""

from __future__ import annotations

import numpy as np
import pytest

from hipocp.generic.stance import representative_stance
from hipocp.opensim.files import StorageFileError, read_storage, write_sto
from hipocp.trial import TrialFileError, read_trial_csv, write_trial_csv

N_CASES = 250  # per reader


def _mutate(text: bytes, rng: np.random.Generator, sep: bytes) -> tuple[str, bytes]:
    kind = rng.choice(
        ["truncate", "flip", "nonfinite", "ragged", "duplicate", "junk", "empty", "header_only"]
    )
    lines = text.split(b"\n")
    header_at = _header_line(lines)
    if kind == "truncate":
        return kind, text[: int(rng.integers(0, len(text)))]
    if kind == "flip":
        data = bytearray(text)
        for _ in range(int(rng.integers(1, 6))):
            data[int(rng.integers(0, len(data)))] = int(rng.integers(0, 256))
        return kind, bytes(data)
    if kind in ("nonfinite", "ragged", "duplicate"):
        k = int(rng.integers(header_at + 1, len(lines) - 1))
        cells = lines[k].split(sep)
        if kind == "nonfinite":
            j = int(rng.integers(0, len(cells)))
            cells[j] = rng.choice([b"nan", b"inf", b"-inf", b"NaN", b"1e999"])
        elif kind == "ragged":
            cells = cells[:-1] if rng.random() < 0.5 else cells + [b"1.0"]
        else:
            head = lines[header_at].split(sep)
            j = int(rng.integers(1, len(head)))
            lines[header_at] = sep.join(head + [head[j]])
            for i in range(header_at + 1, len(lines)):
                if lines[i].strip():
                    row = lines[i].split(sep)
                    lines[i] = sep.join(row + [row[min(j, len(row) - 1)]])
            return kind, b"\n".join(lines)
        lines[k] = sep.join(cells)
        return kind, b"\n".join(lines)
    if kind == "junk":
        at = int(rng.integers(0, len(text)))
        return kind, text[:at] + rng.bytes(int(rng.integers(1, 64))) + text[at:]
    if kind == "empty":
        return kind, b""
    return kind, b"\n".join(lines[: header_at + 1]) + b"\n"


def _header_line(lines: list[bytes]) -> int:
    for i, line in enumerate(lines):
        if line.startswith((b"time", b"time_s")):
            return i
    raise AssertionError("no header line")


def _shuffled(text: bytes, rng: np.random.Generator, sep: bytes, keep_first: bool) -> bytes:
    lines = text.split(b"\n")
    h = _header_line(lines)
    n = len(lines[h].split(sep))
    order = list(range(n))
    rest = order[1:] if keep_first else order
    rng.shuffle(rest)
    order = [0] + rest if keep_first else rest
    for i in range(h, len(lines)):
        if lines[i].strip():
            end = b"\r" if lines[i].endswith(b"\r") else b""
            cells = lines[i].removesuffix(b"\r").split(sep)
            lines[i] = sep.join(cells[j] for j in order) + end
    return b"\n".join(lines)


def _check(read, error, path, mutated: bytes, kind: str):
    path.write_bytes(mutated)
    try:
        return read(path)
    except error as err:
        assert str(path) in str(err), (kind, str(err))
        return None
    except Exception as err:  # noqa: BLE001 - the point of the test
        pytest.fail(f"{kind}: {type(err).__name__} instead of {error.__name__}: {err}")


def test_trial_table_reader_fuzz(tmp_path):
    rng = np.random.default_rng(20261215)
    good = tmp_path / "good.csv"
    write_trial_csv(representative_stance(), good)
    reference = read_trial_csv(good)
    text = good.read_bytes()
    path = tmp_path / "case.csv"
    kinds = set()
    for _ in range(N_CASES):
        kind, mutated = _mutate(text, rng, b",")
        kinds.add(kind)
        trial = _check(read_trial_csv, TrialFileError, path, mutated, kind)
        if trial is not None:
            assert np.isfinite(trial.grf_n).all() and trial.n_samples >= 2, kind
    for _ in range(20):
        trial = _check(
            read_trial_csv, TrialFileError, path, _shuffled(text, rng, b",", False), "shuffle"
        )
        np.testing.assert_array_equal(trial.grf_n, reference.grf_n)
        np.testing.assert_array_equal(trial.hip_rad, reference.hip_rad)
    assert len(kinds) == 8


def test_opensim_table_reader_fuzz(tmp_path):
    rng = np.random.default_rng(20261216)
    good = tmp_path / "good.mot"
    t = np.linspace(0.0, 1.0, 60)
    columns = ["hip_flexion_r", "hip_adduction_r", "knee_angle_r", "ground_force_vy"]
    data = np.column_stack([30 * np.sin(t), 5 * np.cos(t), 40 * t, 700 + 10 * t])
    write_sto(good, time_s=t, columns=columns, data=data, in_degrees=True)
    reference = read_storage(good)
    text = good.read_bytes()
    path = tmp_path / "case.mot"
    kinds = set()
    for _ in range(N_CASES):
        kind, mutated = _mutate(text, rng, b"\t")
        kinds.add(kind)
        table = _check(read_storage, StorageFileError, path, mutated, kind)
        if table is not None:
            assert table.data.shape == (table.n_rows, len(table.columns)), kind
            assert np.all(np.diff(table.time_s) > 0), kind
    for _ in range(20):
        table = _check(
            read_storage, StorageFileError, path, _shuffled(text, rng, b"\t", True), "shuffle"
        )
        for c in columns:
            np.testing.assert_array_equal(table.column(c), reference.column(c))
    assert len(kinds) == 8


def _outcome(path, *, fast: bool):
    """What the OpenSim-table reader makes of a file: its parts, or its error's message."""
    from hipocp.opensim.files import _read_storage

    try:
        t = _read_storage(path, False, fast=fast)
    except ValueError as err:
        return str(err)
    return (t.name, t.columns, t.header, t.in_degrees, t.time_s.tobytes(), t.data.tobytes())


def test_one_pass_parse_agrees_with_line_by_line(tmp_path):
    """The numbers parsed in one pass (``loadtxt``) are those of the line-by-line reader, bit
    for bit, and every file it cannot take is left to that reader, which names the error."""
    rng = np.random.default_rng(20261217)
    good = tmp_path / "good.mot"
    t = np.linspace(0.0, 1.0, 40)
    data = np.column_stack([np.pi * t, np.exp(t) * 1e-7, 1e5 / (1 + t), -(t**3)])
    write_sto(good, time_s=t, columns=["a", "b", "c", "d"], data=data, in_degrees=True)
    text = good.read_bytes()
    cases = [text, text.replace(b"\n", b"\r\n"), text.replace(b"\t", b"   ")]
    cases += [text + b"\n\n", text.replace(b"endheader\n", b"endheader\n\n\n")]
    cases += [_mutate(text, rng, b"\t")[1] for _ in range(300)]
    path = tmp_path / "case.mot"
    parsed = 0
    for mutated in cases:
        path.write_bytes(mutated)
        fast = _outcome(path, fast=True)
        assert fast == _outcome(path, fast=False), mutated
        parsed += not isinstance(fast, str)
    assert parsed > 30  # the comparison covered tables read, not only errors
