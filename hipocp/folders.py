"""Whole files and whole output folders.

* :func:`atomic_file` writes a file under a unique temporary name beside it and renames it
  once complete: a reader never sees half a file, and two writers never share a temporary.
* :func:`output_folder` gives a run a fresh, uniquely named folder next to ``--out``; when the
  run completes, the folder is swapped in for ``--out`` in one rename (the old contents go,
  nothing mixes); when it fails or is interrupted, the fresh folder is removed and ``--out``
  is left as it was. It first checks that ``--out`` can be written, so a bad ``--out`` is
  refused before anything is solved.
* :func:`locked_folder` is the lock both take: a second run on the same ``--out`` while the
  first is running gets an :class:`~hipocp.errors.InputError` at once, naming the folder.
  Study folders, which resume from what they hold, take the lock and write in place.
"""

from __future__ import annotations

import ctypes
import errno
import fcntl
import os
import shutil
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from hipocp.errors import InputError, Interrupted

_RENAME_EXCHANGE = 2


def temporary_path(path: Path) -> Path:
    """A unique hidden name beside ``path`` (same folder, so a rename is atomic); it keeps
    the suffix, for writers that choose the format by it."""
    return path.with_name(f".{path.stem}.{os.getpid()}-{uuid.uuid4().hex[:8]}.part{path.suffix}")


@contextmanager
def atomic_file(path, mode: str = "w") -> Iterator:
    """Open a temporary file for writing; rename it to ``path`` when the block completes,
    remove it when the block raises."""
    path = Path(path)
    tmp = temporary_path(path)
    try:
        with tmp.open(mode, newline="" if "b" not in mode else None) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


@contextmanager
def atomic_target(path) -> Iterator[Path]:
    """A temporary path for a writer that takes a file name (meshio); renamed to ``path``
    when the block completes, removed when it raises."""
    path = Path(path)
    tmp = temporary_path(path)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _check_target(out: Path) -> Path:
    out = Path(os.path.abspath(out))
    if out.exists() and not out.is_dir():
        raise InputError(f"output folder {out} is a file, not a folder")
    parent = out.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(
            f"output folder {out}: cannot create its parent folder ({err.strerror})"
        ) from None
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"output folder {out}: its folder {parent} is not writable")
    if out.exists() and not os.access(out, os.W_OK | os.X_OK):
        raise InputError(f"output folder {out} is not writable")
    return out


@contextmanager
def locked_folder(out) -> Iterator[Path]:
    """Hold the lock of output folder ``out`` (``.NAME.lock`` beside it) for the block.

    Raises :class:`~hipocp.errors.InputError` at once when another run holds it or ``out``
    cannot be written. Yields the absolute path of ``out``.
    """
    out = _check_target(out)
    lock = out.with_name(f".{out.name}.lock")
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise InputError(
                f"output folder {out}: cannot create the lock {lock} ({err.strerror})"
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            os.close(fd)
            if err.errno in (errno.EAGAIN, errno.EACCES):
                raise InputError(
                    f"output folder {out}: another run is writing this folder (lock {lock}); "
                    "wait for it to finish or choose another --out"
                ) from None
            raise
        try:  # the holder before us may have removed the lock file: lock the current one
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        yield out
    finally:
        lock.unlink(missing_ok=True)
        os.close(fd)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two existing paths in one step (Linux ``renameat2``); ``False`` if unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd = -100
    rc = fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE)
    return rc == 0


def _remove_stale(out: Path) -> None:
    """Temporary folders of earlier runs on ``out`` that were killed (lock held)."""
    for stale in out.parent.glob(f".{out.name}.*.part"):
        if stale.is_dir():
            shutil.rmtree(stale, ignore_errors=True)
    for stale in out.parent.glob(f".{out.name}.*.old"):
        shutil.rmtree(stale, ignore_errors=True)


@contextmanager
def output_folder(out) -> Iterator[Path]:
    """A fresh folder for a run's outputs, swapped in for ``out`` when the block completes.

    Yields the fresh folder (``.NAME.<unique>.part`` next to ``out``). On success ``out``
    holds exactly what the block wrote (an earlier ``out`` is replaced whole); on any
    exception, :class:`~hipocp.errors.Interrupted` included, the fresh folder is removed and
    ``out`` is untouched.
    """
    with locked_folder(out) as out:
        _remove_stale(out)
        token = f"{os.getpid()}-{uuid.uuid4().hex[:8]}"
        fresh = out.with_name(f".{out.name}.{token}.part")
        try:
            fresh.mkdir()
        except OSError as err:
            raise InputError(
                f"output folder {out}: cannot create a folder there ({err.strerror})"
            ) from None
        try:
            try:
                yield fresh
            except Interrupted as err:
                if not getattr(err, "kept", None):
                    state = "left as it was" if out.exists() else "not created"
                    err.kept = f"nothing was written: {out} {state}"
                raise
            if out.exists() and _exchange(fresh, out):
                shutil.rmtree(fresh)  # now holds the old contents
            else:
                if out.exists():
                    old = out.with_name(f".{out.name}.{token}.old")
                    os.replace(out, old)
                    os.replace(fresh, out)
                    shutil.rmtree(old)
                else:
                    os.replace(fresh, out)
        finally:
            if fresh.exists():
                shutil.rmtree(fresh, ignore_errors=True)
