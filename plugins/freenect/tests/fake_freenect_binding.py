"""A stand-in for the PyPI ``freenect`` binding, for tests of what fakenect cannot show.

fakenect always has one device, opens it, and ignores tilt and LED. This fake has the
same functions the plugin calls (``init``, ``num_devices``, ``open_device``,
``set_*_mode``, ``set_tilt_degs``, ``set_led``, ``runloop``, ``Kill`` …) with the
binding's conventions (``None`` for a failure, negative codes), and it records every
call. Like libfreenect, it hands the callbacks ONE buffer per stream that it overwrites
for the next frame, so a source that keeps the buffer instead of copying it sees its
frames change afterwards.
"""

from __future__ import annotations

import time
import types
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np


class Kill(Exception):
    """The binding's way for ``body`` to end ``runloop``."""


@dataclass
class Session:
    """What one ``runloop`` call does: deliver ``frames``, then end or hold."""

    frames: int = 0
    hold: bool = False
    """After the frames, keep the loop alive (calling ``body``) until it is killed."""
    period_s: float = 0.005
    ticks: int = 1000


@dataclass
class Script:
    devices: int = 1
    init_ok: bool = True
    open_results: deque[bool] = field(default_factory=deque)
    """Results of successive ``open_device`` calls; True once exhausted."""
    sessions: deque[Session] = field(default_factory=deque)
    """Successive ``runloop`` calls; an empty one that ends at once when exhausted."""
    led_result: int = 0
    depth_mode_result: int = 0


def make_binding(script: Script) -> types.ModuleType:
    """A module object that quacks like ``freenect``; ``module.calls`` lists the calls."""
    module = types.ModuleType("freenect")
    calls: list[tuple[Any, ...]] = []
    rgb_buffer = np.zeros((480, 640, 3), np.uint8)
    depth_buffer = np.zeros((480, 640), np.uint16)
    counter = {"frame": 0}

    constants = {
        "VIDEO_RGB": 0,
        "DEPTH_11BIT": 0,
        "DEPTH_REGISTERED": 4,
        "DEPTH_MM": 5,
        "RESOLUTION_MEDIUM": 1,
        "LED_OFF": 0,
        "LED_GREEN": 1,
        "LED_RED": 2,
        "LED_YELLOW": 3,
        "LED_BLINK_GREEN": 4,
        "LED_BLINK_RED_YELLOW": 6,
    }
    for name, value in constants.items():
        setattr(module, name, value)
    module.Kill = Kill  # type: ignore[attr-defined]

    def init() -> Any:
        calls.append(("init",))
        return "ctx" if script.init_ok else None

    def num_devices(ctx: Any) -> int:
        return script.devices

    def open_device(ctx: Any, index: int) -> Any:
        ok = script.open_results.popleft() if script.open_results else True
        calls.append(("open_device", index, ok))
        return f"dev{index}" if ok else None

    def set_depth_mode(dev: Any, res: int, fmt: int) -> int:
        assert dev is not None, "the real binding segfaults on None"
        calls.append(("set_depth_mode", res, fmt))
        return script.depth_mode_result

    def set_video_mode(dev: Any, res: int, fmt: int) -> int:
        assert dev is not None, "the real binding segfaults on None"
        calls.append(("set_video_mode", res, fmt))
        return 0

    def set_tilt_degs(dev: Any, angle: float) -> None:
        calls.append(("set_tilt_degs", angle))

    def set_led(dev: Any, option: int) -> int:
        calls.append(("set_led", option))
        return script.led_result

    def runloop(
        depth: Callable[..., None],
        video: Callable[..., None],
        body: Callable[..., None],
        dev: Any,
    ) -> None:
        assert dev is not None
        session = script.sessions.popleft() if script.sessions else Session()
        calls.append(("runloop", session.frames, session.hold))
        try:
            for _ in range(session.frames):
                n = counter["frame"]
                counter["frame"] += 1
                depth_buffer[...] = 1000 + n
                depth(dev, depth_buffer, n * session.ticks)
                rgb_buffer[...] = n % 256
                video(dev, rgb_buffer, n * session.ticks + session.ticks // 4)
                body(dev, "ctx")
                time.sleep(session.period_s)
            while session.hold:
                body(dev, "ctx")
                time.sleep(session.period_s)
        except Kill:
            pass
        # Like libfreenect's next frame: the buffers change after the callbacks returned.
        depth_buffer[...] = 0
        rgb_buffer[...] = 255

    def close_device(dev: Any) -> int:
        calls.append(("close_device",))
        return 0

    def shutdown(ctx: Any) -> int:
        calls.append(("shutdown",))
        return 0

    for fn in (
        init,
        num_devices,
        open_device,
        set_depth_mode,
        set_video_mode,
        set_tilt_degs,
        set_led,
        runloop,
        close_device,
        shutdown,
    ):
        setattr(module, fn.__name__, fn)
    module.calls = calls  # type: ignore[attr-defined]
    return module
