"""The ``rerun`` output: the run in 3-D, on its own clock, saved, spawned or served.

The run's thread does as little as it can: :meth:`RerunOutput.reachflow_event` reduces
each event to a tuple of what the view draws and appends it to the hand-off
(``handoff.py``); a worker thread makes the Rerun calls (``scene.py``). Rerun itself is
imported in :meth:`open`, so a workcell without this output never loads it, and a
missing or broken install is reported before the run starts.

The robot's joints and arm come from the :class:`~reachflow.api.RobotGeometry` service
(the ``pybullet`` robot provides it), read on the run's thread ``robot_hz`` times a
second of the run's clock, because a simulator is not to be called from another thread.

A saved session is written to ``NAME.rrd.partial`` and renamed over ``NAME.rrd`` when
the run ends, so that an existing session stays whole until the new one is.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from reachflow import hookimpl
from reachflow.api import ComponentContext, ComponentError, Event, Output, RobotGeometry
from reachflow_rerun.handoff import BATCH_S, HAND, Handoff
from reachflow_rerun.options import RerunSettings

if TYPE_CHECKING:
    from reachflow_rerun.scene import SceneWriter

APPLICATION_ID = "reachflow"
CLOSE_TIMEOUT_S = 30.0
"""How long the end of a run waits for the worker to write what is left."""
WARN_EVERY_S = 10.0
"""While samples are being dropped, a ``warning`` event at most this often (run time)."""
TEXT_EVENTS = ("motion", "warning", "sensor")

_log = logging.getLogger(__name__)


class RerunOutput(Output):
    """Logs the run to Rerun: key-areas, hand and trail, prediction, robot, contacts."""

    type_name = "rerun"
    description = (
        "The run in 3-D with Rerun: key-areas, the hand and its trail, the prediction's "
        "scores and target, the robot's state, joints and arm, contacts and holds; saved to "
        "an .rrd file, a local viewer, or the web viewer."
    )
    Settings = RerunSettings
    settings: RerunSettings
    wants = (RobotGeometry,)
    emits = ("warning",)

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        save = self.settings.save
        self.path: Path | None = context.resolve(save) if save else None
        self._partial: Path | None = None
        self._rr: Any = None
        self._stream: Any = None
        self.scene: SceneWriter | None = None
        """Makes the Rerun calls, on the worker; built in ``open()``."""
        self.handoff: Handoff | None = None
        self.geometry: RobotGeometry | None = None
        self._next_arm_t = float("-inf")
        self._warned_dropped = 0
        self._next_warning_t = float("-inf")
        self.viewer_url: str | None = None
        """The web viewer's address (``serve: true``)."""

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> None:
        try:
            import rerun
        except ImportError as exc:
            raise ComponentError(
                f"the rerun output needs rerun-sdk ({exc}); install it with "
                "`pip install reachflow-rerun` (it pins the version it was tested with)"
            ) from None
        self._rr = rerun
        if self.path is not None:
            if self.path.is_dir():
                raise ComponentError(f"save: {self.path} is a folder; give an .rrd file name")
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise ComponentError(
                    f"cannot create the folder {self.path.parent}: {exc.strerror or exc}"
                ) from None
            self._partial = self.path.with_name(self.path.name + ".partial")
        stream = rerun.RecordingStream(APPLICATION_ID, send_properties=False)
        stream.set_log_time_enabled(False)  # only the run's clock: a replay is reproducible
        stream.set_log_tick_enabled(False)
        from reachflow_rerun.layout import default_blueprint
        from reachflow_rerun.scene import SceneWriter

        workcell = self.context.workcell
        layout = default_blueprint(rerun.blueprint, workcell.areas)
        stream.set_sinks(*self._sinks(rerun), default_blueprint=layout)
        self._stream = stream
        self.scene = SceneWriter(
            rerun, stream, workcell.areas, workcell.critical_map,
            self.settings.trail_s, self.settings.trail_hz,
        )
        self.scene.write_static()

    def _sinks(self, rr: Any) -> list[Any]:
        s = self.settings
        sinks: list[Any] = []
        if self._partial is not None:
            sinks.append(rr.FileSink(str(self._partial)))
        if s.spawn:
            try:
                rr.spawn(port=s.grpc_port, connect=False)
            except Exception as exc:
                raise ComponentError(f"spawn: could not start the Rerun viewer: {exc}") from None
            sinks.append(rr.GrpcSink(f"rerun+http://127.0.0.1:{s.grpc_port}/proxy"))
        if s.serve:
            server = rr.GrpcServerSink("127.0.0.1", s.grpc_port)  # this machine only
            sinks.append(server)
            url = f"rerun+http://127.0.0.1:{s.grpc_port}/proxy"
            rr.serve_web_viewer(web_port=s.web_port, open_browser=False, connect_to=url)
            self.viewer_url = f"http://127.0.0.1:{s.web_port}/?url={url}"
            # stderr: `reachflow run --json` keeps stdout for its JSON
            print(f"reachflow: rerun web viewer at {self.viewer_url}", file=sys.stderr, flush=True)
        return sinks

    def start(self) -> None:
        live = self.context.clock.waits_for_wall_time
        when_full = self.settings.when_full
        if when_full == "auto":
            when_full = "drop" if live else "wait"
        if self.scene is None:
            raise RuntimeError("the rerun output was started before it was opened")
        self.handoff = Handoff(self.scene.write, self.settings.buffer, wait=when_full == "wait",
                               latency_s=BATCH_S if live else None)
        self.geometry = self.context.optional_service(RobotGeometry)

    def figures(self) -> dict[str, Any]:
        """``rerun_dropped``: hand samples a slow sink cost (live runs only; a replay
        waits for the sink instead)."""
        handoff = self.handoff
        return {"rerun_dropped": handoff.dropped_total} if handoff is not None else {}

    def close(self) -> None:
        """Write what is left, then rename the session into place. Safe to call twice."""
        handoff, self.handoff = self.handoff, None
        stream, self._stream = self._stream, None
        if stream is None:
            return
        finished = handoff.close(CLOSE_TIMEOUT_S) if handoff is not None else True
        if handoff is not None and handoff.dropped_total:
            self._note_dropped(stream, handoff)
        stream.flush()
        stream.disconnect()
        if not finished:
            _log.warning("rerun: the logging thread did not finish in %.0f s", CLOSE_TIMEOUT_S)
        if self._partial is not None and self.path is not None and self._partial.exists():
            os.replace(self._partial, self.path)
        if handoff is not None and handoff.error is not None:
            raise ComponentError(
                f"{self.context.yaml_path}: logging to Rerun failed: {handoff.error}"
            )

    def _note_dropped(self, stream: Any, handoff: Handoff) -> None:
        """The count goes into the session itself, where whoever watches it looks."""
        counts = ", ".join(f"{n} {kind}" for kind, n in sorted(handoff.dropped.items()))
        message = f"rerun: dropped {counts} events: the viewer or sink was too slow"
        _log.warning(message)
        with contextlib.suppress(Exception):
            if handoff.last_t is not None:  # times are per thread: this is not the worker
                stream.set_time("t", duration=handoff.last_t)
            stream.log("log", self._rr.TextLog(message, level=self._rr.TextLogLevel.WARN))

    # ------------------------------------------------------------------ hooks

    @hookimpl
    def reachflow_event(self, event: Event) -> None:
        """Every event, on the run's thread: reduce it, hand it off, return."""
        handoff = self.handoff
        if handoff is None:
            return
        kind, t = event["type"], event["t"]
        if kind == HAND:
            handoff.put((HAND, t, event["position"]))
            if self.geometry is not None and t >= self._next_arm_t:
                hz = self.settings.robot_hz  # on a grid of the clock: no drift
                self._next_arm_t = (math.floor(t * hz + 1e-9) + 1) / hz
                handoff.put(("arm", t, tuple(self.geometry.joints()),
                             self.geometry.arm_capsules()))
            if handoff.dropped_total > self._warned_dropped and t >= self._next_warning_t:
                self._warn_dropped(t, handoff.dropped_total)
        elif kind == "prediction":
            handoff.put(("prediction", t, event["target"], dict(event["scores"])))
        elif kind == "area":
            handoff.put(("area", t, event["area"]))
        elif kind == "robot":
            handoff.put(("robot", t, event["state"], event["target"], event["reason"]))
        elif kind == "contact":
            handoff.put(("contact", t, event["distance_m"], event["link"]))
        elif kind in TEXT_EVENTS:
            handoff.put(("text", t, describe(event)))

    def _warn_dropped(self, t: float, dropped: int) -> None:
        self._warned_dropped = dropped
        self._next_warning_t = t + WARN_EVERY_S
        self.context.emit(
            "warning",
            message=f"rerun: the viewer or sink is too slow; {dropped} events dropped so far "
            "(the run goes on; the view misses those hand samples)",
        )


def describe(event: Event) -> str:
    """One line for the ``log`` entity."""
    kind = event["type"]
    if kind == "motion":
        learnt = " (learnt)" if event.get("learnt") else ""
        return f"motion {event['origin']} → {event['target']}{learnt}"
    if kind == "sensor":
        return f"sensor {event.get('status')}: {event.get('message', '')}"
    return f"{kind}: {event.get('message', '')}"
