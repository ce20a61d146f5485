"""Readers and a writer for OpenSim's data files, without the ``opensim`` package.

* :func:`read_storage` reads ``.mot`` / ``.sto`` tables in every header style in use: the
  Storage style (a name line, ``version=1``, ``nRows=``, ``nColumns=``, ``inDegrees=``,
  ``endheader``), the OpenSim 4 style (``version=``, ``OpenSimVersion=``, ``DataType=double``,
  ``inDegrees=``, ``endheader``) and the SIMM motion style (``name``, ``datacolumns``,
  ``datarows``, ``range``, ``endheader``), or a mix of them. Free-text header lines are kept out
  of :attr:`Storage.header`.
* :func:`write_sto` writes a table that :func:`read_storage` and OpenSim both read.
* :func:`read_external_loads` reads an ``ExternalLoads`` XML file and
  :func:`external_force_columns` picks the force, point and torque of one
  :class:`ExternalForce` out of the ground-reaction table.

The ``opensim`` Python package is deliberately not used: importing it in the same process as
CasADi breaks CasADi.
"""

from __future__ import annotations

import difflib
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hipocp.errors import InputError

# Header keys of the SIMM motion style, written "key value" rather than "key=value".
_SIMM_KEYS = ("name", "datacolumns", "datarows", "range", "wrap", "keys", "enforce_loops")


def _close(name: str, options, n: int = 3) -> str:
    """`` (close: 'a', 'b')`` for a misspelt name, or nothing."""
    near = difflib.get_close_matches(name, list(options), n=n, cutoff=0.6)
    return f" (close: {', '.join(repr(c) for c in near)})" if near else ""


class StorageFileError(InputError):
    """An OpenSim table that cannot be read; the message names the file (and line, column)."""


@dataclass(frozen=True)
class Storage:
    """One OpenSim table: time column, named data columns and the header.

    Parameters
    ----------
    path : the file it was read from (or will be written to).
    name : the table's name (first header line or the ``name`` key), ``""`` when absent.
    columns : column labels, time excluded.
    time_s : (N,) strictly increasing sample times.
    data : (N, C) values, one column per label.
    in_degrees : ``True``/``False`` from ``inDegrees=yes|no``; ``None`` when the header has none.
    header : every ``key=value`` (and SIMM ``key value``) header entry, as text.
    """

    path: Path
    name: str
    columns: tuple[str, ...]
    time_s: np.ndarray
    data: np.ndarray
    in_degrees: bool | None = None
    header: dict[str, str] = field(default_factory=dict)

    def __post_init__(self):
        time = np.asarray(self.time_s, dtype=float)
        data = np.asarray(self.data, dtype=float)
        if time.ndim != 1:
            raise ValueError(f"{self.path}: time must be 1-D, got shape {time.shape}")
        if data.shape != (len(time), len(self.columns)):
            raise ValueError(
                f"{self.path}: data has shape {data.shape}, expected "
                f"{(len(time), len(self.columns))} (samples, columns)"
            )
        duplicated = sorted({c for c in self.columns if self.columns.count(c) > 1})
        if duplicated:
            raise ValueError(f"{self.path}: duplicate column labels {duplicated}")
        object.__setattr__(self, "path", Path(self.path))
        object.__setattr__(self, "columns", tuple(self.columns))
        object.__setattr__(self, "time_s", time)
        object.__setattr__(self, "data", data)

    @property
    def n_rows(self) -> int:
        return len(self.time_s)

    def has(self, name: str) -> bool:
        """Whether the table has a column labelled ``name``."""
        return name in self.columns

    def column(self, name: str) -> np.ndarray:
        """The (N,) values of column ``name``; a ValueError names the file and close labels."""
        try:
            i = self.columns.index(name)
        except ValueError:
            raise ValueError(
                f"{self.path}: no column {name!r}{_close(name, self.columns)}"
            ) from None
        return self.data[:, i]


def _parse_bool(path: Path, key: str, text: str) -> bool:
    value = text.strip().lower()
    if value in ("yes", "true", "1"):
        return True
    if value in ("no", "false", "0"):
        return False
    raise ValueError(f"{path}: header {key}={text!r}, expected yes or no")


def _header_int(path: Path, header: dict[str, str], key: str) -> int | None:
    if key not in header:
        return None
    try:
        return int(header[key].split()[0])
    except (ValueError, IndexError):
        raise ValueError(f"{path}: header {key}={header[key]!r} is not an integer") from None


def read_storage(path, *, require_in_degrees: bool = False) -> Storage:
    """Read an OpenSim ``.mot`` / ``.sto`` table.

    Parameters
    ----------
    path : the file.
    require_in_degrees : raise when the header does not say whether angles are in degrees.

    Returns
    -------
    Storage
        Time excluded from :attr:`Storage.columns`; the first column must be labelled ``time``
        (any case).

    Raises
    ------
    StorageFileError
        (a ``ValueError``) on a missing ``endheader``, a column count that disagrees with
        ``nColumns`` / ``datacolumns`` (time included) or a row count that disagrees with
        ``nRows`` / ``datarows``, a non-numeric cell (file, line and column named), a row of
        the wrong length, or times that do not increase (file and row named).
    """
    path = Path(path)
    try:
        return _read_storage(path, require_in_degrees)
    except StorageFileError:
        raise
    except ValueError as err:
        text = str(err)
        raise StorageFileError(text if text.startswith(str(path)) else f"{path}: {text}") from None


def _fast_read(path: Path) -> tuple[list[str] | None, np.ndarray | None]:
    """The lines up to the column labels and the numbers below them, parsed by numpy's
    ``loadtxt`` in one pass; ``(None, None)`` when anything is unusual (no ``endheader``, no
    labels, no rows, a cell that is not a number, a ragged row, a line separator other than a
    newline in the header), so that the line-by-line reader names what is wrong."""
    head: list[str] = []
    try:
        with path.open(errors="replace") as fh:
            for line in fh:
                head.append(line.rstrip("\n"))
                if line.strip().lower() == "endheader":
                    break
            else:
                return None, None
            for line in fh:
                head.append(line.rstrip("\n"))
                if line.strip():
                    break
            else:
                return None, None
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # no rows: the line-by-line reader says so
                table = np.loadtxt(fh, dtype=float, comments=None, ndmin=2)
    except (ValueError, TypeError, OverflowError):
        return None, None
    if table.shape[0] == 0 or any(len(line.splitlines()) > 1 for line in head):
        return None, None
    return head, table


def _read_storage(path: Path, require_in_degrees: bool, *, fast: bool = True) -> Storage:
    """The table of ``path``: its numbers parsed in one pass (:func:`_fast_read`) when
    ``fast`` and the file is regular, otherwise line by line (the reader that names a bad
    file's line and column; both give the same numbers)."""
    lines, table = _fast_read(path) if fast else (None, None)
    if table is None:
        lines = path.read_text(errors="replace").splitlines()
    try:
        end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    except StopIteration:
        raise ValueError(f"{path}: no 'endheader' line; not an OpenSim storage file") from None

    header: dict[str, str] = {}
    name = ""
    for i, raw in enumerate(lines[:end]):
        line = raw.strip()
        if not line:
            continue
        if "=" in line:
            key, value = line.split("=", 1)
            if key.strip() and " " not in key.strip():
                header[key.strip()] = value.strip()
            continue
        word, _, rest = line.partition(" ")
        if word.lower() in _SIMM_KEYS:
            header[word.lower()] = rest.strip()
            if word.lower() == "name" and not name:
                name = rest.strip()
        elif i == 0:
            name = line
    in_degrees = (
        _parse_bool(path, "inDegrees", header["inDegrees"]) if "inDegrees" in header else None
    )
    if require_in_degrees and in_degrees is None:
        raise ValueError(
            f"{path}: header has no inDegrees=yes|no line; cannot tell whether angles are in "
            "degrees"
        )

    label_at = next((k for k in range(end + 1, len(lines)) if lines[k].strip()), None)
    if label_at is None:
        raise ValueError(f"{path}: no column labels after 'endheader'")
    label_line_no, label_line = label_at + 1, lines[label_at]
    if "\t" in label_line:
        labels = [c.strip() for c in label_line.strip("\r\n").split("\t")]
        labels = [c for c in labels if c]
    else:
        labels = label_line.split()
    if not labels or labels[0].lower() != "time":
        raise ValueError(
            f"{path}: line {label_line_no}: the first column must be 'time', got "
            f"{labels[0] if labels else ''!r}"
        )
    n_declared = _header_int(path, header, "nColumns") or _header_int(path, header, "datacolumns")
    if n_declared is not None and n_declared != len(labels):
        raise ValueError(
            f"{path}: header declares {n_declared} columns (time included) but line "
            f"{label_line_no} has {len(labels)} labels"
        )
    rows_declared = _header_int(path, header, "nRows") or _header_int(path, header, "datarows")

    if table is not None:
        if (
            table.shape[1] != len(labels)
            or (rows_declared is not None and rows_declared != len(table))
            or np.any(~(np.diff(table[:, 0]) > 0))
        ):  # the line-by-line reader names the row
            return _read_storage(path, require_in_degrees, fast=False)
    else:
        table, body_line_no = _parse_rows(path, lines[label_at + 1 :], label_at + 2, labels)
        if rows_declared is not None and rows_declared != len(table):
            raise ValueError(
                f"{path}: header declares {rows_declared} rows but the file has {len(table)}"
            )
        time = table[:, 0]
        steps = np.diff(time)
        if np.any(~(steps > 0)):
            k = int(np.argmax(~(steps > 0))) + 1
            raise ValueError(
                f"{path}: time does not increase at data row {k + 1} (line "
                f"{body_line_no[k]}): {float(time[k - 1])!r} then {float(time[k])!r}"
            )
    return Storage(
        path=path,
        name=name,
        columns=tuple(labels[1:]),
        time_s=table[:, 0],
        data=table[:, 1:],
        in_degrees=in_degrees,
        header=header,
    )


def _parse_rows(path: Path, lines, first_line_no: int, labels) -> tuple[np.ndarray, list[int]]:
    """The numbers of the non-blank ``lines`` (the first is line ``first_line_no`` of the file)
    one cell at a time, and each row's line number; a ragged row or a cell that is not a number
    raises a ValueError naming its line (and column)."""
    rows, line_nos = [], []
    for line_no, line in enumerate(lines, start=first_line_no):
        if not line.strip():
            continue
        cells = line.split()
        if len(cells) != len(labels):
            raise ValueError(
                f"{path}: line {line_no} has {len(cells)} values, expected {len(labels)}"
            )
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            for c, label in zip(cells, labels, strict=True):
                try:
                    float(c)
                except ValueError:
                    raise ValueError(
                        f"{path}: line {line_no}, column {label!r}: {c!r} is not a number"
                    ) from None
        line_nos.append(line_no)
    return np.array(rows, dtype=float).reshape(len(rows), len(labels)), line_nos


def write_sto(
    path, *, time_s, columns, data, name: str = "hipocp", in_degrees: bool = False
) -> Path:
    """Write an OpenSim ``.sto`` table (tab separated, time first), atomically.

    The header is ``name``, ``version=1``, ``nRows``, ``nColumns`` (time included),
    ``inDegrees``, ``DataType=double``, ``endheader``: both OpenSim 3's Storage and OpenSim 4's
    STOFileAdapter read it. The file is written to a temporary name and renamed once complete.
    Numbers are written with 17 significant digits, so :func:`read_storage` gets them back
    exactly.
    """
    path = Path(path)
    time = np.asarray(time_s, dtype=float)
    values = np.asarray(data, dtype=float)
    columns = [str(c) for c in columns]
    if time.ndim != 1 or values.shape != (len(time), len(columns)):
        raise ValueError(
            f"{path}: data has shape {values.shape}, expected {(len(time), len(columns))} "
            "(len(time_s), len(columns))"
        )
    bad = [c for c in columns if not c or any(ch.isspace() for ch in c)]
    if bad:
        raise ValueError(f"{path}: column labels must be non-empty without whitespace: {bad}")
    if np.any(np.diff(time) <= 0):
        raise ValueError(f"{path}: time_s must be strictly increasing")
    if "\n" in name or "=" in name:
        raise ValueError(f"{path}: table name {name!r} must be one line without '='")
    lines = [
        name,
        "version=1",
        f"nRows={len(time)}",
        f"nColumns={len(columns) + 1}",
        f"inDegrees={'yes' if in_degrees else 'no'}",
        "DataType=double",
        "endheader",
        "\t".join(["time", *columns]),
    ]
    lines += ["\t".join(f"{v:.17g}" for v in row) for row in np.column_stack([time, values])]
    from hipocp.folders import atomic_file

    with atomic_file(path) as fh:
        fh.write("\n".join(lines) + "\n")
    return path


@dataclass(frozen=True)
class ExternalForce:
    """One ``ExternalForce`` of an OpenSim ``ExternalLoads`` file.

    The identifiers are column-label prefixes: ``force_identifier = "ground_force_v"`` means
    the columns ``ground_force_vx``, ``ground_force_vy``, ``ground_force_vz``. ``datafile`` is
    the ``ExternalLoads``' ``<datafile>``, resolved against the folder of ``source`` (``None``
    when empty).
    """

    name: str
    applied_to_body: str
    force_expressed_in_body: str
    point_expressed_in_body: str
    force_identifier: str
    point_identifier: str
    torque_identifier: str
    data_source_name: str
    source: Path
    datafile: Path | None = None
    applies_force: bool = True


def _text(el: ET.Element | None, tag: str, default: str = "") -> str:
    if el is None:
        return default
    child = el.find(tag)
    return child.text.strip() if child is not None and child.text else default


def read_external_loads(path) -> tuple[ExternalForce, ...]:
    """Read the ``ExternalForce`` entries of an OpenSim ``ExternalLoads`` XML file.

    Only the entries under ``<ExternalLoads><objects>`` are read (not the ``<defaults>``).
    """
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise ValueError(f"{path}: not well-formed XML ({err})") from None
    loads = root if root.tag == "ExternalLoads" else root.find("ExternalLoads")
    if loads is None:
        raise ValueError(f"{path}: no <ExternalLoads> element")
    datafile_text = _text(loads, "datafile")
    datafile = (path.parent / datafile_text) if datafile_text else None
    objects = loads.find("objects")
    forces = []
    for el in objects if objects is not None else ():
        if el.tag != "ExternalForce":
            raise ValueError(
                f"{path}: element type {el.tag} ({el.get('name')!r}) in ExternalLoads is not "
                "supported; expected ExternalForce"
            )
        name = el.get("name", "")
        body = _text(el, "applied_to_body")
        if not body:
            raise ValueError(f"{path}: ExternalForce {name!r} has no applied_to_body")
        forces.append(
            ExternalForce(
                name=name,
                applied_to_body=body,
                force_expressed_in_body=_text(el, "force_expressed_in_body", "ground"),
                point_expressed_in_body=_text(el, "point_expressed_in_body", "ground"),
                force_identifier=_text(el, "force_identifier"),
                point_identifier=_text(el, "point_identifier"),
                torque_identifier=_text(el, "torque_identifier"),
                data_source_name=_text(el, "data_source_name"),
                source=path,
                datafile=datafile,
                applies_force=_text(el, "appliesForce", "true").lower() != "false",
            )
        )
    names = [f.name for f in forces]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise ValueError(f"{path}: duplicate ExternalForce names {duplicated}")
    return tuple(forces)


def external_force_columns(
    force: ExternalForce, storage: Storage
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The (N, 3) force, point and torque of ``force`` from the ground-reaction table.

    Returns
    -------
    force, point, torque
        ``point`` / ``torque`` are ``None`` when the ExternalForce has no point / torque
        identifier. Units and frames are those of the file (``force_expressed_in_body``,
        ``point_expressed_in_body``).

    Raises
    ------
    ValueError
        Naming the ExternalLoads file, the force, the identifier, the missing column and the
        table, when a column is not in ``storage``.
    """
    if not force.force_identifier:
        raise ValueError(f"{force.source}: ExternalForce {force.name!r} has no force_identifier")

    def triple(kind: str, ident: str) -> np.ndarray | None:
        if not ident:
            return None
        labels = [f"{ident}{a}" for a in "xyz"]
        missing = [c for c in labels if not storage.has(c)]
        if missing:
            raise ValueError(
                f"{force.source}: ExternalForce {force.name!r}: {kind}_identifier {ident!r} "
                f"needs column {missing[0]!r}, not in {storage.path}"
                f"{_close(missing[0], storage.columns)}"
            )
        return np.column_stack([storage.column(c) for c in labels])

    return (
        triple("force", force.force_identifier),
        triple("point", force.point_identifier),
        triple("torque", force.torque_identifier),
    )
