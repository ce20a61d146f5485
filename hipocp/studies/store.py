"""Where a study keeps its finished runs: data-only files that nothing can execute.

Each finished run is ``KEY.json`` (its meta data and the plain-data part of its value, with
``"format"`` and the hipocp version that wrote it) and, for :class:`~hipocp.results.Results`
values, ``KEY.npz`` beside it with the arrays, read back with ``numpy.load(...,
allow_pickle=False)``. No pickle is ever written or read: a file planted in a study folder
can at worst be refused (its name reported, the run computed again), never run.

The ``.npz`` is written first and the ``.json`` last, each under a unique temporary name
renamed when complete, so a run counts as stored only once both are whole. ``_plan.json``
records the study's plan, the store format and the hipocp version; a folder whose plan,
format or version differ is refused with the folder and the differing keys named.
"""

from __future__ import annotations

import json
import re
import warnings
import zipfile
from dataclasses import fields
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

from hipocp.errors import InputError
from hipocp.folders import atomic_file
from hipocp.results import InstantRecord, Results

FORMAT = "hipocp-study-run/1"
KEY = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def hipocp_version() -> str:
    try:
        return version("hipocp")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "unknown"


class StoreError(InputError):
    """A stored run that cannot be read back (truncated, foreign or of another version)."""


def plain(value):
    """JSON ``default`` for numpy scalars and arrays."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot store {type(value).__name__} as JSON")


def results_to_data(res: Results) -> tuple[dict, dict[str, np.ndarray]]:
    """Split :class:`~hipocp.results.Results` into plain JSON data and named arrays."""
    data, arrays = {}, {}
    for f in fields(res):
        value = getattr(res, f.name)
        if f.name == "records":
            data[f.name] = [{g.name: getattr(r, g.name) for g in fields(r)} for r in value]
        elif isinstance(value, np.ndarray):
            arrays[f.name] = value
        elif value is None or isinstance(value, (str, float, int)):
            data[f.name] = value
        else:
            data[f.name] = list(value)
    return data, arrays


def results_from_data(data: dict, arrays: dict[str, np.ndarray]) -> Results:
    """The inverse of :func:`results_to_data`."""
    kwargs = {}
    for f in fields(Results):
        if f.name in arrays:
            kwargs[f.name] = arrays[f.name]
        elif f.name == "records":
            kwargs[f.name] = tuple(InstantRecord(**r) for r in data[f.name])
        elif f.name in data:
            value = data[f.name]
            kwargs[f.name] = tuple(value) if isinstance(value, list) else value
    return Results(**kwargs)


class ResultStore:
    """One finished run per ``KEY.json`` (+ ``KEY.npz``) in ``folder`` (see the module).

    ``plan`` (plain data describing the study: problem fingerprint, settings) is written to
    ``folder/_plan.json`` on first use; a folder holding another plan, or one written by
    another store format or hipocp version, raises :class:`~hipocp.errors.InputError` rather
    than mixing runs of two studies.
    """

    def __init__(self, folder, *, plan: dict | None = None):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.rejected: dict[str, str] = {}  # key -> why its file was not used
        stamp = {"store_format": FORMAT, "hipocp_version": hipocp_version()}
        plan = json.loads(json.dumps((plan or {}) | stamp, default=plain))
        path = self.folder / "_plan.json"
        if path.exists():
            try:
                old = json.loads(path.read_text())
                if not isinstance(old, dict):
                    raise ValueError("not a JSON object")
            except (ValueError, UnicodeDecodeError) as err:
                raise InputError(f"{path}: not a study plan ({err}); use another folder") from None
            differ = sorted(k for k in set(old) | set(plan) if old.get(k) != plan.get(k))
            if differ:
                what = "another hipocp version" if "hipocp_version" in differ else "another study"
                raise InputError(
                    f"{self.folder} holds runs of {what} (its plan differs in {differ}); use "
                    "another folder or the same settings"
                )
        else:
            with atomic_file(path) as fh:
                json.dump(plan, fh, indent=1, sort_keys=True)

    def _path(self, key: str, suffix: str) -> Path:
        return self.folder / f"{key}{suffix}"

    def done(self) -> set[str]:
        """Keys that have a stored record (not yet checked: see :meth:`load`)."""
        return {p.stem for p in self.folder.glob("*.json") if KEY.match(p.stem)}

    def save(self, key: str, value, meta: dict) -> Path:
        record = {"format": FORMAT, "hipocp_version": hipocp_version(), "key": key}
        if isinstance(value, Results):
            data, arrays = results_to_data(value)
            with atomic_file(self._path(key, ".npz"), "wb") as fh:
                np.savez(fh, **arrays)
            record |= {"type": "results", "value": data}
        elif isinstance(value, dict):
            record |= {"type": "dict", "value": value}
        else:
            raise TypeError(
                f"run {key!r}: a study run must return a dict or Results, got "
                f"{type(value).__name__}"
            )
        record["meta"] = meta
        path = self._path(key, ".json")
        with atomic_file(path) as fh:
            json.dump(record, fh, indent=1, default=plain)
        return path

    def load(self, key: str) -> tuple[object, dict]:
        """``(value, meta)`` of a stored run; :class:`StoreError` names a bad file."""
        path = self._path(key, ".json")
        try:
            record = json.loads(path.read_text())
        except (OSError, ValueError, UnicodeDecodeError) as err:
            raise StoreError(f"{path}: not a whole stored run ({type(err).__name__})") from None
        if not isinstance(record, dict) or record.get("format") != FORMAT:
            got = record.get("format") if isinstance(record, dict) else type(record).__name__
            raise StoreError(f"{path}: format {got!r}, expected {FORMAT!r}")
        if record.get("key") != key or "meta" not in record or "value" not in record:
            raise StoreError(f"{path}: not the stored run {key!r}")
        if record.get("type") == "dict":
            return record["value"], record["meta"]
        if record.get("type") != "results":
            raise StoreError(f"{path}: unknown value type {record.get('type')!r}")
        npz = self._path(key, ".npz")
        try:
            with np.load(npz, allow_pickle=False) as z:
                arrays = {name: z[name] for name in z.files}
            value = results_from_data(record["value"], arrays)
        except (OSError, ValueError, TypeError, KeyError, zipfile.BadZipFile, EOFError) as err:
            raise StoreError(f"{npz}: not the arrays of run {key!r} ({err})") from None
        return value, record["meta"]

    def load_all(self, keys) -> dict[str, tuple[object, dict]]:
        """Every stored run of ``keys`` that reads back whole. A bad one is warned about by
        name, recorded in :attr:`rejected` and left to be computed again."""
        out = {}
        for key in sorted(self.done() & set(keys)):
            try:
                out[key] = self.load(key)
            except StoreError as err:
                self.rejected[key] = str(err)
                warnings.warn(f"{err}; computing run {key!r} again", stacklevel=2)
        return out
