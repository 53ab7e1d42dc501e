"""A hostile or odd motion library path ends in one located line, never a MemoryError."""

from __future__ import annotations

import io
import os
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from reachflow.cli import main
from reachflow.library_file import check_library_file, remove_stale_temps
from reachflow.prediction import LibraryError
from reachflow.testing import write_bench_workcell


def _forged_npy(shape: tuple[int, ...]) -> bytes:
    """A .npy header claiming ``shape`` float64s, followed by only 8 bytes of data."""
    out = io.BytesIO()
    header = {"descr": "<f8", "fortran_order": False, "shape": shape}
    np.lib.format.write_array_header_1_0(out, header)
    return out.getvalue() + b"\0" * 8


def _run(bench: Path, capsys) -> tuple[int, str]:
    capsys.readouterr()
    status = main(["run", str(bench)])
    return status, capsys.readouterr().err


def test_a_member_claiming_terabytes_is_refused_before_allocating(tmp_path, capsys):
    bench = write_bench_workcell(tmp_path)
    with zipfile.ZipFile(tmp_path / "motions.npz", "w") as archive:
        archive.writestr("header.npy", _forged_npy((1 << 20, 1 << 20, 3 << 19)))  # ~3 TiB
    status, err = _run(bench, capsys)
    assert status == 1
    assert err.count("\n") == 1 and "MemoryError" not in err and "this is a bug" not in err
    assert "motions.npz: motion library member 'header' claims" in err
    assert "delete it to relearn" in err


def test_a_zip_bomb_is_refused(tmp_path):
    library = tmp_path / "motions.npz"
    with (
        zipfile.ZipFile(library, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as z,
        z.open("padding.bin", "w", force_zip64=True) as member,
    ):
        block = bytes(1 << 20)
        for _ in range(200):  # 200 MiB of zeros in about 200 KB
            member.write(block)
    assert library.stat().st_size < 2 << 20
    with pytest.raises(LibraryError, match=r"would expand to 209,715,200 bytes"):
        check_library_file(library)


def test_a_folder_is_said_to_be_a_folder(tmp_path, capsys):
    bench = write_bench_workcell(tmp_path)
    (tmp_path / "motions.npz").mkdir()
    status, err = _run(bench, capsys)
    assert status == 1
    assert "motions.npz: is a folder, not a motion library file" in err
    assert "not found" not in err


def test_a_library_reachflow_wrote_passes(tmp_path, capsys):
    bench = write_bench_workcell(tmp_path)
    assert main(["run", str(bench)]) == 0
    check_library_file(tmp_path / "motions.npz")  # no error
    assert main(["run", str(bench)]) == 0


def test_stale_temporary_files_of_a_killed_save_are_removed_on_the_next_save(tmp_path):
    bench = write_bench_workcell(tmp_path)
    stale = tmp_path / ".motions.npz.abc123.tmp"
    fresh = tmp_path / ".motions.npz.def456.tmp"  # another process saving right now
    for temp in (stale, fresh):
        temp.write_bytes(b"half a library")
    an_hour_ago = time.time() - 3600
    os.utime(stale, (an_hour_ago, an_hour_ago))
    assert main(["run", str(bench)]) == 0
    assert not stale.exists()
    assert fresh.exists()
    assert (tmp_path / "motions.npz").is_file()
    assert remove_stale_temps(tmp_path / "motions.npz", older_than_s=0) == [fresh]
