"""Writing files so that nothing a user has is ever half-written.

Every file reachflow writes for a user (motion libraries, sessions, event logs, edited
workcells) goes through here: a temporary file in the same folder, flushed and fsynced,
renamed over the target, then the folder fsynced, so a crash leaves either the old file
or the whole new one.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any


@contextlib.contextmanager
def atomic_write(
    path: str | Path, *, text: bool = False, mode: int | None = None
) -> Iterator[IO[Any]]:
    """Open a temporary file for ``path``; on a clean exit it replaces ``path``.

    ``text`` opens it as UTF-8 text (newlines written as given). ``mode`` is the new
    file's permission bits; by default those of the file it replaces, else 0o644. If the
    block raises, the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if mode is None:
        mode = path.stat().st_mode & 0o7777 if path.exists() else 0o644
    fd, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        options: dict[str, Any] = {"encoding": "utf-8", "newline": ""} if text else {}
        with os.fdopen(fd, "w" if text else "wb", **options) as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        os.chmod(temp, mode)
        os.replace(temp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temp)
        raise
    fsync_folder(folder)


def fsync_folder(folder: str | Path) -> None:
    """Make a rename in ``folder`` durable, where the platform allows it."""
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
