"""The monitor's web side: the page, ``GET /api/state`` and server-sent events.

Push, not polling: the page opens ``/api/events`` (an ``EventSource``); it gets the
whole state first, then one ``workcell`` message for each workcell whose state changed.
Changes are coalesced for :data:`PUSH_INTERVAL_S`, so twenty workcells' hand samples
at 30 Hz cost the browser and the server a few small messages a second each, not 600.
A timer every :data:`STALE_CHECK_S` marks workcells that went silent as stale.

Read-only by construction: every route is GET. With a token, every route requires it
(``?token=`` or ``Authorization: Bearer``), compared in constant time.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import json
from collections.abc import AsyncIterator
from importlib import resources
from typing import Any

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, Response, StreamingResponse
from starlette.routing import Route

from reachflow_zenoh.monitor.state import MonitorState

PUSH_INTERVAL_S = 0.25
STALE_CHECK_S = 1.0
CLIENT_QUEUE = 64
"""Messages a slow browser may fall behind by before it is sent the whole state again."""
KEEPALIVE_S = 15.0


def page_html() -> str:
    """The page with its script and style inlined: one response, nothing from a CDN."""
    static = resources.files("reachflow_zenoh") / "static"
    html = (static / "index.html").read_text(encoding="utf-8")
    script = (static / "app.js").read_text(encoding="utf-8")
    style = (static / "style.css").read_text(encoding="utf-8")
    return html.replace("/*STYLE*/", style).replace("/*SCRIPT*/", script)


class Hub:
    """Fans state changes out to every connected page, on the server's event loop."""

    def __init__(self, state: MonitorState) -> None:
        self.state = state
        self.loop: asyncio.AbstractEventLoop | None = None
        self.clients: set[asyncio.Queue[str | None]] = set()
        self._dirty: set[str] = set()
        self._flush_pending = False
        self._stale: set[str] = set()
        self.pushed = 0

    def changed(self, name: str) -> None:
        """From any thread (Zenoh's): ``name``'s state changed."""
        loop = self.loop
        if loop is None:
            return
        if name in self._dirty and self._flush_pending:
            return  # already on its way (a racy read is harmless: the flush takes all)
        loop.call_soon_threadsafe(self._mark, name)

    def _mark(self, name: str) -> None:
        self._dirty.add(name)
        if not self._flush_pending:
            self._flush_pending = True
            assert self.loop is not None
            self.loop.call_later(PUSH_INTERVAL_S, self._flush)

    def _flush(self) -> None:
        self._flush_pending = False
        names, self._dirty = self._dirty, set()
        if not names or not self.clients:
            return
        message = _sse("workcells", self.state.snapshot(names))
        for client in list(self.clients):
            try:
                client.put_nowait(message)
            except asyncio.QueueFull:  # too slow: drop its backlog, send everything anew
                _drain(client)
                client.put_nowait(_sse("state", self.state.snapshot()))
        self.pushed += 1

    def close_clients(self) -> None:
        """From any thread: end every page's stream, so that the server can stop at once
        instead of cancelling streams that are still open."""
        if self.loop is not None:
            self.loop.call_soon_threadsafe(self._end_streams)

    def _end_streams(self) -> None:
        for client in list(self.clients):
            _drain(client)
            client.put_nowait(None)

    async def watch_staleness(self) -> None:
        while True:
            await asyncio.sleep(STALE_CHECK_S)
            stale = self.state.stale_names()
            for name in stale ^ self._stale:
                self._mark(name)
            self._stale = stale


def _drain(client: asyncio.Queue[str | None]) -> None:
    with contextlib.suppress(asyncio.QueueEmpty):
        while True:
            client.get_nowait()


def _sse(event: str, data: Any) -> str:
    return f"event: {event}\ndata: {json.dumps(data, separators=(',', ':'))}\n\n"


def make_app(state: MonitorState, token: str | None) -> tuple[Starlette, Hub]:
    """The starlette app and its hub (the feed calls ``hub.changed``)."""
    hub = Hub(state)
    html = page_html()

    def allowed(request: Request) -> bool:
        if token is None:
            return True
        given = request.query_params.get("token", "")
        header = request.headers.get("authorization", "")
        if header.lower().startswith("bearer "):
            given = header[7:].strip()
        return hmac.compare_digest(given.encode(), token.encode())

    def refused() -> Response:
        return JSONResponse(
            {"error": "this monitor needs its token: open /?token=TOKEN"}, status_code=401
        )

    async def index(request: Request) -> Response:
        if not allowed(request):
            return refused()
        return HTMLResponse(html, headers={"Cache-Control": "no-store"})

    async def api_state(request: Request) -> Response:
        if not allowed(request):
            return refused()
        return JSONResponse(state.snapshot())

    async def api_counters(request: Request) -> Response:
        if not allowed(request):
            return refused()
        return JSONResponse(state.counters())

    async def api_events(request: Request) -> Response:
        if not allowed(request):
            return refused()
        queue: asyncio.Queue[str | None] = asyncio.Queue(CLIENT_QUEUE)

        async def stream() -> AsyncIterator[str]:
            hub.clients.add(queue)
            try:
                yield _sse("state", state.snapshot())
                while True:
                    try:
                        message = await asyncio.wait_for(queue.get(), KEEPALIVE_S)
                    except TimeoutError:
                        message = ": keepalive\n\n"
                    if message is None:
                        return
                    yield message
            finally:
                hub.clients.discard(queue)

        return StreamingResponse(
            stream(), media_type="text/event-stream",
            headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"},
        )

    @contextlib.asynccontextmanager
    async def lifespan(app: Starlette) -> AsyncIterator[None]:
        hub.loop = asyncio.get_running_loop()
        watcher = asyncio.create_task(hub.watch_staleness())
        try:
            yield
        finally:
            watcher.cancel()
            hub._end_streams()

    routes = [
        Route("/", index, methods=["GET"]),
        Route("/api/state", api_state, methods=["GET"]),
        Route("/api/counters", api_counters, methods=["GET"]),
        Route("/api/events", api_events, methods=["GET"]),
    ]
    return Starlette(routes=routes, lifespan=lifespan), hub
