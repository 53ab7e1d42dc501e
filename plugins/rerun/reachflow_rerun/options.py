"""The ``rerun`` output's options, declared once.

``save``, ``spawn`` and ``serve`` are the fixed keys of DESIGN.md (#11); at least one must
say where the recording goes. The rest tune what is drawn and how the hand-off to the
logging thread behaves when the sink cannot keep up.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Literal

from reachflow.api import Settings, option


class RerunSettings(Settings):
    """The options of one ``rerun`` output."""

    save: str | None = option(
        None,
        min_length=1,
        pattern=r"\.rrd$",
        description="An .rrd file to write, relative to the workcell file's folder; it is "
        "written beside the target and renamed over it when the run ends, so an existing "
        "session stays whole until the new one is. Open it with `reachflow view FILE`.",
        default_text="not saved",
    )
    spawn: bool = option(
        False, description="Start a local Rerun viewer (a window; needs a display) and stream "
        "the run into it as it goes."
    )
    serve: bool = option(
        False, description="Serve the run to Rerun's web viewer on this machine: open "
        "http://127.0.0.1:WEB_PORT in a browser (the URL is printed when the run starts). "
        "The server ends with the run: for a live run or a paced replay (realtime: true)."
    )
    web_port: int = option(
        9090, minimum=1, maximum=65535, description="The web viewer's HTTP port, with serve."
    )
    grpc_port: int = option(
        9876, minimum=1, maximum=65535,
        description="The port of the data stream the viewer reads: the spawned viewer "
        "listens on it (spawn), or this output serves on it (serve).",
    )
    trail_s: float = option(
        2.0, minimum=0, description="Seconds of hand samples drawn as a fading trail behind "
        "the hand (0: no trail)."
    )
    trail_hz: float = option(
        10.0, exclusive_minimum=0, description="How often the trail is redrawn, per second "
        "of the run's clock."
    )
    robot_hz: float = option(
        10.0, exclusive_minimum=0, description="How often the robot's joint values and arm "
        "are read, per second of the run's clock (needs a robot that provides RobotGeometry, "
        "such as pybullet)."
    )
    buffer: int = option(
        64, minimum=1, maximum=100_000, description="Batches waiting for the logging thread "
        "(each up to 256 events, or 0.1 s of a live run); when they are all taken, hand samples "
        "are dropped and counted, or the run waits (see when_full)."
    )
    when_full: Literal["auto", "drop", "wait"] = option(
        "auto",
        description="What to do when the logging thread cannot keep up: drop hand samples "
        "(and count them), or wait for it. auto drops on a live run (the wall clock: the "
        "sample path never stalls) and waits on a replay (a simulated clock has no "
        "deadline, so a saved session is complete and the same every time).",
    )

    def problems(self) -> Iterator[str]:
        if self.save is None and not self.spawn and not self.serve:
            yield ("say where the recording goes: save: FILE.rrd, spawn: true (a local "
                   "viewer) or serve: true (the web viewer)")
