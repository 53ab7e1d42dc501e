"""The ``zenoh`` output type: every event of the run on ``<prefix>/<workcell>/events/<type>``.

The payload is the event log's JSON for that event (``encode_event``), so whatever reads
an event log reads these. ``hand`` events (one per sample, the densest) go out with
congestion control DROP: a slow monitor or a congested link must never slow the run
that pauses the robot. Every other event goes out reliably with BLOCK, which in practice
never blocks at their rate (a few per second).

The workcell's key-areas go on ``<prefix>/<workcell>/areas`` when the output opens, and
a queryable on the same key answers a monitor that starts later: the monitor draws its
top view from them.
"""

from __future__ import annotations

import contextlib
import json
import threading
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from reachflow import hookimpl
from reachflow.api import ComponentContext, ComponentError, Event, Output, encode_event, option
from reachflow_zenoh.options import KEY_CHUNK_FORBIDDEN, KEY_PATTERN, ZenohSettings
from reachflow_zenoh.transport import endpoints_from_settings, open_session

if TYPE_CHECKING:
    import zenoh


def key_chunk_problem(name: str) -> str | None:
    """Why ``name`` cannot be one chunk of a key expression, or None when it can."""
    bad = sorted({c for c in name if c in KEY_CHUNK_FORBIDDEN + "/" or c.isspace()})
    if not name:
        return "it is empty"
    if bad:
        return f"it contains {' '.join(repr(c) for c in bad)}"
    return None


def areas_payload(context: ComponentContext) -> bytes:
    """The workcell's key-areas as JSON: what the monitor's top view draws."""
    areas = {
        name: {"center": [float(v) for v in area.center], "radius": float(area.radius),
               "height": float(area.height), "critical": bool(area.critical)}
        for name, area in context.workcell.areas.items()
    }
    return json.dumps({"workcell": context.workcell.name, "areas": areas}).encode()


class ZenohOutput(Output):
    """Publishes every event of the run on Zenoh, as the event log's JSON."""

    type_name = "zenoh"
    description = (
        "Publishes every event of the run, as the event log's JSON, on "
        "<prefix>/<workcell name>/events/<event type> (what `reachflow monitor` shows)."
    )

    class Settings(ZenohSettings):
        prefix: str = option(
            "reachflow",
            pattern=KEY_PATTERN,
            description="First chunks of every key (`reachflow monitor` subscribes to "
            "reachflow/*/events/**).",
        )
        wait_subscriber_s: float = option(
            0.0,
            minimum=0,
            description="Seconds to wait, when the output opens, for a subscriber (a "
            "monitor) to match, so that it sees the run's first events; the run goes on "
            "either way.",
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        name = context.workcell.name
        problem = key_chunk_problem(name)
        if problem is not None:
            raise ComponentError(
                f"the workcell's name {name!r} cannot be part of a Zenoh key: {problem}; "
                "rename the workcell (name:)"
            )
        self.base = f"{self.settings.prefix}/{name}"
        self._session: zenoh.Session | None = None
        self._publishers: dict[str, Any] = {}
        self._queryable: Any = None
        self.published = 0
        self.failed = 0

    def open(self) -> None:
        endpoints = endpoints_from_settings(self.settings, self.context.resolve)
        self._session = session = open_session(endpoints, f"events on {self.base}/events")
        areas_key, areas = f"{self.base}/areas", areas_payload(self.context)

        def answer(query: Any) -> None:
            query.reply(areas_key, areas)

        self._queryable = session.declare_queryable(areas_key, answer)
        session.put(areas_key, areas)
        if self.settings.wait_subscriber_s > 0:
            summary = self._publisher("summary")
            matched = threading.Event()
            listener = summary.declare_matching_listener(
                lambda status: matched.set() if status.matching else None
            )
            if not summary.matching_status.matching:
                matched.wait(self.settings.wait_subscriber_s)
            listener.undeclare()

    def _publisher(self, event_type: str) -> Any:
        publisher = self._publishers.get(event_type)
        if publisher is None:
            import zenoh

            assert self._session is not None
            dense = event_type == "hand"
            publisher = self._session.declare_publisher(
                f"{self.base}/events/{event_type}",
                congestion_control=(
                    zenoh.CongestionControl.DROP if dense else zenoh.CongestionControl.BLOCK
                ),
                express=not dense,
            )
            self._publishers[event_type] = publisher
        return publisher

    @hookimpl
    def reachflow_event(self, event: Event) -> None:
        event_type = str(event.get("type", ""))
        if self._session is None or key_chunk_problem(event_type) is not None:
            self.failed += 1
            return
        try:
            self._publisher(event_type).put(encode_event(event).encode())
            self.published += 1
        except Exception:  # a closed link must not stop the run; counted in the summary
            self.failed += 1

    def figures(self) -> dict[str, Any]:
        return {"zenoh_events_published": self.published, "zenoh_events_failed": self.failed}

    def close(self) -> None:
        session, self._session = self._session, None
        for publisher in self._publishers.values():
            with contextlib.suppress(Exception):
                publisher.undeclare()
        self._publishers.clear()
        if self._queryable is not None:
            with contextlib.suppress(Exception):
                self._queryable.undeclare()
            self._queryable = None
        if session is not None:
            session.close()
