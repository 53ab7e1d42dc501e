"""Keeping what native libraries print off the user's terminal, into logging instead.

Some libraries a plugin wraps write straight to file descriptor 2 from C or C++, past
Python's ``sys.stderr``: PyBullet prints its build line when imported, ur_rtde prints a
boost exception line when a connection fails (and then raises, which the plugin turns
into one clear error). Those lines would sit in the middle of reachflow's own one-line
messages. :func:`native_output_to_log` points descriptor 2 at a temporary file for the
duration of such a call and hands what was written to the ``logging`` logger named, at
DEBUG level, where ``--debug`` or a log handler can still see it.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import tempfile
from collections.abc import Iterator


@contextlib.contextmanager
def native_output_to_log(logger: str, fd: int = 2) -> Iterator[None]:
    """Capture what is written to ``fd`` (stderr) inside the block; log it as DEBUG."""
    with contextlib.suppress(Exception):
        sys.stderr.flush()
    try:
        saved = os.dup(fd)
    except OSError:  # no such descriptor (an embedded interpreter): nothing to hide
        yield
        return
    with tempfile.TemporaryFile() as capture:
        os.dup2(capture.fileno(), fd)
        try:
            yield
        finally:
            with contextlib.suppress(Exception):
                sys.stderr.flush()
            os.dup2(saved, fd)
            os.close(saved)
            capture.seek(0)
            text = capture.read().decode(errors="replace")
        log = logging.getLogger(logger)
        for line in text.splitlines():
            if line.strip():
                log.debug("%s", line)
