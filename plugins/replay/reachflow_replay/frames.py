"""Replaying a reachflow RGB-D recording (the folder ``reachflow record`` writes).

The format and its checks live in the core (:mod:`reachflow.perception.recording`), next
to the recorder, so writer and reader cannot drift apart; this is the replay's side:
check at ``open()``, then stream. Frame times are the recording's own ``t``, as a
positions CSV keeps its file's time.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

from reachflow.api import ComponentError, Frame, RecordingInfo, read_recording
from reachflow_replay.positions import Window


class RecordingReplay:
    """One recording folder, replayed within an optional window of its time."""

    def __init__(self, path: Path, *, label: str | None = None, window: Window | None = None):
        self.path = path
        self.label = label or str(path)
        self.window = window or Window()
        self.info: RecordingInfo | None = None
        self.replayed = 0

    def check(self) -> RecordingInfo:
        """Read the index and check every frame of the window has its images."""
        info, _ = self._read()
        self.info = info
        start, end = self.window.start_s, self.window.end_s
        assert info.first_t is not None and info.last_t is not None
        if (start is not None and start > info.last_t) or (end is not None and end < info.first_t):
            raise ComponentError(
                f"recording {self.label} has no frames between {self.window.describe()} "
                f"(its frames span t={info.first_t:g} to {info.last_t:g} s); nothing to replay"
            )
        return info

    def first_time(self) -> float | None:
        """Where the replay's clock starts: the window's start, or the first frame."""
        info = self.info if self.info is not None else self.check()
        if info.first_t is None:
            return None
        start = self.window.start_s
        return info.first_t if start is None else max(info.first_t, start)

    def frames(self) -> Iterator[Frame]:
        _, stream = self._read()
        for frame in stream:
            self.replayed += 1
            yield frame

    def figures(self) -> dict[str, Any]:
        return {"frames_replayed": self.replayed}

    def _read(self) -> tuple[RecordingInfo, Iterator[Frame]]:
        info, stream = read_recording(
            self.path, start_s=self.window.start_s, end_s=self.window.end_s
        )
        if info.frames == 0:
            raise ComponentError(f"recording {self.label} has no frames; nothing to replay")
        return info, stream
