"""Restore lost links from a background thread, with backoff, and hand them back.

The run graph is single-threaded on its clock, and ur_rtde's reconnect blocks (connect,
handshake, waiting for the first data package). So the blocking part runs here, in one
daemon thread, while the run thread keeps polling :meth:`Reconnector.done`; nothing the
thread touches is used by the run thread until ``done()`` has returned True.
"""

from __future__ import annotations

import threading
from collections.abc import Callable


class Reconnector:
    """Calls ``restore`` until it returns without raising, waiting longer after each failure."""

    def __init__(
        self, restore: Callable[[], None], *, initial_s: float = 0.5, max_s: float = 5.0
    ) -> None:
        self._restore = restore
        self._initial_s = initial_s
        self._max_s = max_s
        self._stop = threading.Event()
        self._done = threading.Event()
        self._lock = threading.Lock()
        self._thread: threading.Thread | None = None
        self._attempts = 0
        self._last_error = ""

    @property
    def running(self) -> bool:
        return self._thread is not None and not self._done.is_set()

    @property
    def attempts(self) -> int:
        with self._lock:
            return self._attempts

    @property
    def last_error(self) -> str:
        with self._lock:
            return self._last_error

    def start(self) -> None:
        """Begin restoring (no-op while a restore is already under way)."""
        if self.running:
            return
        self._done.clear()
        with self._lock:
            self._attempts = 0
            self._last_error = ""
        self._thread = threading.Thread(target=self._loop, name="reachflow-ur-reconnect",
                                        daemon=True)
        self._thread.start()

    def done(self) -> bool:
        """True once, after a restore succeeded: the links are the run thread's again."""
        if self._thread is None or not self._done.is_set():
            return False
        self._thread.join()
        self._thread = None
        return not self._stop.is_set()

    def stop(self, timeout_s: float = 3.0) -> bool:
        """Stop retrying; False when the thread is stuck inside ``restore`` (leave it be)."""
        self._stop.set()
        thread = self._thread
        if thread is None:
            return True
        thread.join(timeout_s)
        return not thread.is_alive()

    def _loop(self) -> None:
        delay = self._initial_s
        try:
            while not self._stop.is_set():
                with self._lock:
                    self._attempts += 1
                try:
                    self._restore()
                    return
                except Exception as exc:  # every failure is retried; the last one is shown
                    with self._lock:
                        self._last_error = str(exc)
                if self._stop.wait(delay):
                    return
                delay = min(delay * 2.0, self._max_s)
        finally:
            self._done.set()
