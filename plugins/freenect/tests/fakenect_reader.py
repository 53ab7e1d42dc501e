"""Runs the kinect source in a process of its own, on fakenect, and saves what it saw.

The tests start this script with LD_LIBRARY_PATH pointing at fakenect's libfreenect,
LD_PRELOAD at the shim, and FAKENECT_PATH at a recording, because the library a process
loads cannot be changed after it started. Usage:

    python fakenect_reader.py OUT_PREFIX SECONDS [MAX_FRAMES] [OPTIONS_JSON]

It reads frames for at most SECONDS (stopping the source from a timer, as the run does)
or until MAX_FRAMES, then writes OUT_PREFIX.npz (rgb, depth_mm, t, seq) and
OUT_PREFIX.json (events with their clock time, figures, the clock before open and
after the last frame, or the one-line ComponentError).
"""

from __future__ import annotations

import json
import sys
import threading
from pathlib import Path

import numpy as np
from reachflow_freenect import KinectSource

from reachflow.clock import WallClock
from reachflow.components import ComponentContext, ComponentError
from reachflow.workcell.model import ComponentConfig, Workcell


def main() -> int:
    out = Path(sys.argv[1])
    seconds = float(sys.argv[2])
    max_frames = int(sys.argv[3]) if len(sys.argv) > 3 else 1_000_000
    options = json.loads(sys.argv[4]) if len(sys.argv) > 4 else {}
    clock = WallClock()
    events: list[dict] = []

    def emit(type: str, **fields: object) -> dict:
        event = {"t": clock.now(), "type": type, **fields}
        events.append(event)
        return event

    workcell = Workcell(
        path=out.parent / "bench.yaml",
        name="bench",
        sensor=ComponentConfig("kinect", dict(options), "sensor"),
        areas={},
    )
    source = KinectSource(options, ComponentContext(workcell, clock, emit, "sensor"))
    report: dict[str, object] = {"events": events, "clock_at_open": clock.now()}
    frames = []
    try:
        source.open()
    except ComponentError as exc:
        report["error"] = str(exc)
        out.with_suffix(".json").write_text(json.dumps(report))
        return 0
    source.start()
    timer = threading.Timer(seconds, source.stop)
    timer.start()
    try:
        for frame in source.frames():
            frames.append(frame)
            if len(frames) >= max_frames:
                break
        report["clock_after_last"] = clock.now()
    finally:
        timer.cancel()
        source.stop()
        source.close()
    report["figures"] = source.figures()
    report["intrinsics"] = [
        None if f.intrinsics is None else list(vars_of(f.intrinsics)) for f in frames
    ]
    report["dtypes"] = [[str(f.rgb.dtype), str(f.depth_mm.dtype)] for f in frames]
    report["shapes"] = [[list(f.rgb.shape), list(f.depth_mm.shape)] for f in frames]
    if frames:
        np.savez(
            out.with_suffix(".npz"),
            rgb=np.stack([f.rgb for f in frames]),
            depth_mm=np.stack([f.depth_mm for f in frames]),
            t=np.array([f.t for f in frames], dtype=np.float64),
            seq=np.array([f.seq for f in frames], dtype=np.int64),
        )
    out.with_suffix(".json").write_text(json.dumps(report))
    return 0


def vars_of(intrinsics: object) -> tuple[float, ...]:
    return tuple(getattr(intrinsics, k) for k in ("fx", "fy", "cx", "cy", "width", "height"))


if __name__ == "__main__":
    raise SystemExit(main())
