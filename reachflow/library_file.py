"""Guards around the motion library file that the loader itself does not give.

``np.load`` trusts an archive: a member's ``.npy`` header may claim terabytes and numpy
allocates them before noticing the data is not there, and a zip bomb expands to what it
claims. A library reachflow wrote is an uncompressed ``np.savez`` of small arrays, so
this module refuses, before anything is allocated, a member whose header claims more
bytes than the member holds, and an archive that expands far beyond its size on disk.
It also says "is a folder" for a folder, and removes the temporary files a killed save
left behind (``.motions.npz.*.tmp``, see reachflow.files.atomic_write) on the next save.
"""

from __future__ import annotations

import contextlib
import math
import time
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from reachflow.prediction import LibraryError

if TYPE_CHECKING:
    from reachflow.prediction.library import MotionLibrary

MAX_EXPANSION = 100
"""An archive may expand to at most this many times its size on disk (above the floor):
``np.savez`` stores, so a real library expands about 1×."""

EXPANSION_FLOOR_BYTES = 64 << 20
"""Below this total, expansion is never refused: small compressed archives are fine."""

STALE_TEMP_S = 60.0
"""A temporary file older than this is left over from a killed save, not a save going on."""


def check_library_file(path: Path) -> None:
    """Raise :class:`LibraryError` for a library path that cannot be loaded safely.

    A missing file is fine (the run starts empty and creates it); a file that is not a
    zip archive is left to the loader, which says so with its own message.
    """
    if path.is_dir():
        raise LibraryError(
            f"{path}: is a folder, not a motion library file; point prediction.library at "
            "a file name (for example motions.npz) inside it"
        )
    if not path.is_file() or not zipfile.is_zipfile(path):
        return
    disk = path.stat().st_size
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
            expanded = sum(m.file_size for m in members)
            if expanded > max(EXPANSION_FLOOR_BYTES, MAX_EXPANSION * disk):
                raise LibraryError(
                    f"{path}: motion library would expand to {expanded:,} bytes from "
                    f"{disk:,} on disk (more than {MAX_EXPANSION}×); it is not a library "
                    "reachflow wrote: delete it to relearn"
                )
            for member in members:
                _check_member(path, archive, member)
    except (zipfile.BadZipFile, OSError, EOFError):
        return  # the loader reports an unreadable archive in its own words


def _check_member(path: Path, archive: zipfile.ZipFile, member: zipfile.ZipInfo) -> None:
    if not member.filename.endswith(".npy"):
        return
    with archive.open(member) as stream:
        try:
            version = np.lib.format.read_magic(stream)
            read = (
                np.lib.format.read_array_header_1_0
                if version == (1, 0)
                else np.lib.format.read_array_header_2_0
            )
            shape, _fortran, dtype = read(stream, max_header_size=10_000)
        except ValueError:
            return  # a malformed header: the loader says the file is unreadable
    if dtype.hasobject:
        return  # the loader refuses pickled members with its own message
    claimed = math.prod(shape) * dtype.itemsize
    if claimed > member.file_size:
        name = member.filename.removesuffix(".npy")
        raise LibraryError(
            f"{path}: motion library member {name!r} claims {claimed:,} bytes "
            f"({'×'.join(map(str, shape)) or 'scalar'} {dtype}) but holds "
            f"{member.file_size:,}; the file is corrupt or not reachflow's: delete it to "
            "relearn"
        )


def write_library(path: Path, snapshot: MotionLibrary) -> None:
    """A run's save of its library: stale temporary files of killed saves removed first,
    then the snapshot written atomically (module-level, so the learner can run it in its
    child process)."""
    remove_stale_temps(path)
    snapshot.save(path)


def remove_stale_temps(path: Path, older_than_s: float = STALE_TEMP_S) -> list[Path]:
    """Delete ``.NAME.*.tmp`` files beside ``path`` that a killed save left; return them.

    Only files older than ``older_than_s`` go, so another process's save in progress is
    never touched.
    """
    folder = path.parent if str(path.parent) else Path(".")
    removed = []
    cutoff = time.time() - older_than_s
    for temp in folder.glob(f".{path.name}.*.tmp"):
        with contextlib.suppress(OSError):
            if temp.is_file() and temp.stat().st_mtime < cutoff:
                temp.unlink()
                removed.append(temp)
    return removed
