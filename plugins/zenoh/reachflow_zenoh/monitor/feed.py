"""The monitor's Zenoh side: a subscriber on every workcell's events and areas.

The callbacks run on Zenoh's threads; they only parse into :class:`MonitorState` and
tell the web side which workcell changed. At start the monitor also asks every running
``zenoh`` output for its areas (a query), so a monitor started late still draws them.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import Any

from reachflow_zenoh.monitor.state import MonitorState
from reachflow_zenoh.transport import Endpoints, open_session

EVENTS_KEY = "reachflow/*/events/**"
AREAS_KEY = "reachflow/*/areas"


class ZenohFeed:
    """Subscribes while entered; ``changed(name)`` is called for every accepted message."""

    def __init__(
        self, endpoints: Endpoints, state: MonitorState, changed: Callable[[str], None]
    ) -> None:
        self.endpoints = endpoints
        self.state = state
        self.changed = changed
        self._session: Any = None
        self._subscribers: list[Any] = []

    def __enter__(self) -> ZenohFeed:
        session = open_session(self.endpoints, "monitor")
        self._session = session
        for key in (EVENTS_KEY, AREAS_KEY):
            self._subscribers.append(session.declare_subscriber(key, self._on_sample))
        self._ask_areas()
        return self

    def _on_sample(self, sample: Any) -> None:
        try:
            payload = sample.payload.to_bytes()
            key = str(sample.key_expr)
        except Exception:  # never let a bad sample reach Zenoh's thread as an error
            self.state.ingest("", b"")
            return
        name = self.state.ingest(key, payload)
        if name is not None:
            self.changed(name)

    def _ask_areas(self) -> None:
        def reply(answer: Any) -> None:
            ok = getattr(answer, "ok", None)
            if ok is not None:
                self._on_sample(ok)

        with contextlib.suppress(Exception):  # the next run's output sends them anyway
            self._session.get(AREAS_KEY, reply, timeout=2.0)

    def __exit__(self, *exc: object) -> None:
        session, self._session = self._session, None
        self._subscribers.clear()
        if session is not None:
            session.close()
