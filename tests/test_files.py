"""Atomic writes: the old file or the whole new one, never half of it."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from reachflow.files import atomic_write


def test_a_clean_write_replaces_the_file_and_keeps_its_permissions(tmp_path: Path):
    path = tmp_path / "wc.yaml"
    path.write_text("old\n")
    os.chmod(path, 0o640)
    with atomic_write(path, text=True) as f:
        f.write("new\n")
    assert path.read_text() == "new\n"
    assert path.stat().st_mode & 0o777 == 0o640
    assert os.listdir(tmp_path) == ["wc.yaml"]  # no temporary file left behind


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path):
    path = tmp_path / "motions.npz"
    path.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic_write(path) as f:
        f.write(b"half")
        raise RuntimeError("disk on fire")
    assert path.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["motions.npz"]


def test_a_new_file_is_readable_by_others(tmp_path: Path):
    path = tmp_path / "session.csv"
    with atomic_write(path, text=True) as f:
        f.write("t,x,y,z\n")
    assert path.stat().st_mode & 0o777 == 0o644
