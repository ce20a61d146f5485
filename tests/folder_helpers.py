"""Output folders a run cannot write, for the scripts' fault tests."""

from __future__ import annotations

import os
from pathlib import Path

import pytest


def unwritable_out(tmp_path: Path, kind: str) -> tuple[Path, str]:
    """An ``--out`` that cannot be written and the message that must name it: ``"file"`` (a
    file in its place) or ``"readonly"`` (its parent folder read-only; skipped as root, which
    writes anywhere)."""
    if kind == "file":
        out = tmp_path / "taken"
        out.write_text("a file")
        return out, f"output folder {out} is a file, not a folder"
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders")
    parent = tmp_path / "ro"
    parent.mkdir()
    parent.chmod(0o500)
    return parent / "run", f"its folder {parent} is not writable"
