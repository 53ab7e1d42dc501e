"""libfreenect for one Kinect: open it, stream it in a thread of its own, reopen it.

This uses the binding's asynchronous API (``init``/``open_device``/``runloop``), not
its ``sync_get_*`` calls. Measured with fakenect: when libfreenect's event loop ends (a
recording runs out; on a real device, an unplugged cable or a USB error)
``sync_get_video`` blocks forever inside the driver, so a source built on it could never
report "recovered" and could only leak a stuck thread. ``runloop`` returns instead, and
the device can be closed and opened again. The binding also exposes tilt and LED only on
an open device handle, which the sync calls do not give.

The binding keeps its frame callbacks in module globals, so one process drives one
Kinect. Nothing here emits events: the driver thread hands frames and trouble to a
:class:`Mailbox`, and the source turns them into frames and ``sensor`` events on the
thread that reads it.
"""

from __future__ import annotations

import contextlib
import importlib
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from reachflow_freenect.pairing import FramePairer, Pair, Stamped

BINDING = "freenect"
WIDTH, HEIGHT = 640, 480

LEDS = {
    "off": "LED_OFF",
    "green": "LED_GREEN",
    "red": "LED_RED",
    "yellow": "LED_YELLOW",
    "blink_green": "LED_BLINK_GREEN",
    "blink_red_yellow": "LED_BLINK_RED_YELLOW",
}
"""Option value → the binding's constant for ``freenect_set_led``."""

CHECK_DEVICE = (
    "check `lsusb | grep 045e` lists the Kinect (045e:02ae camera, 045e:02b0 motor), that "
    "its own power supply is plugged in (USB alone does not power a Kinect v1), and udev "
    "permissions: libfreenect's rules give the plugdev group access, so run as a user in "
    "plugdev (then re-plug the Kinect)"
)
"""What to check whenever the device is missing or stops delivering."""

RESTART_AFTER_S = 2.0
"""A device that is open but has delivered nothing for this long is closed and reopened."""
BACKOFF_S = (0.25, 0.5, 1.0, 2.0)
"""Waits between attempts to reopen a failed device; the last one repeats."""
MAILBOX_PAIRS = 4


class DeviceUnavailable(Exception):
    """The device could not be opened or set up; the message says what to check."""


def load_binding() -> ModuleType:
    """Import the PyPI ``freenect`` binding (which loads libfreenect)."""
    return importlib.import_module(BINDING)


def fakenect_library(maps: Path = Path("/proc/self/maps")) -> str | None:
    """The path of fakenect's libfreenect when this process loaded it, else None.

    fakenect replays a recording instead of a device (``LD_LIBRARY_PATH`` points the
    binding at it). It plays only 11-bit raw depth, so the driver must know.
    """
    try:
        text = maps.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None
    for line in text.splitlines():
        fields = line.split(maxsplit=5)  # address perms offset device inode [path]
        path = fields[5].strip() if len(fields) == 6 else ""
        if "/fakenect/" in path and Path(path).name.startswith("libfreenect"):
            return path
    return None


# ---------------------------------------------------------------------- mailbox


@dataclass(frozen=True)
class Trouble:
    """The device stopped delivering or could not be reopened."""

    reason: str


@dataclass(frozen=True)
class Reopened:
    """The device was opened again after trouble (frames may or may not follow)."""


@dataclass(frozen=True)
class Notice:
    """Something to report as a ``warning`` event (an LED the device refused …)."""

    message: str


@dataclass(frozen=True)
class Delivered:
    """A colour/depth pair and its place in the sensor's sequence."""

    pair: Pair
    seq: int


Item = Trouble | Reopened | Notice | Delivered


class Mailbox:
    """Driver thread → reader: everything in order, but at most a few frames waiting.

    A reader that falls behind loses the oldest frames (counted in ``dropped``), never
    a note: a live robot wants the newest frame, and every ``lost`` its cause.
    """

    def __init__(self, capacity: int = MAILBOX_PAIRS) -> None:
        self._cond = threading.Condition()
        self._items: deque[Item] = deque()
        self._frames = 0
        self._capacity = capacity
        self.dropped = 0

    def put(self, item: Item) -> None:
        with self._cond:
            if isinstance(item, Delivered):
                if self._frames >= self._capacity:
                    oldest = next(i for i in self._items if isinstance(i, Delivered))
                    self._items.remove(oldest)
                    self._frames -= 1
                    self.dropped += 1
                self._frames += 1
            self._items.append(item)
            self._cond.notify()

    def take(self, timeout: float) -> Item | None:
        with self._cond:
            if not self._items:
                self._cond.wait(timeout)
            if not self._items:
                return None
            item = self._items.popleft()
            if isinstance(item, Delivered):
                self._frames -= 1
            return item


# ---------------------------------------------------------------------- one session


@dataclass(frozen=True)
class DeviceSettings:
    index: int = 0
    tilt_deg: float | None = None
    led: str | None = None
    raw_depth: bool = False
    """True under fakenect: ask for 11-bit raw depth (the only format it plays)."""


class DeviceSession:
    """One opened device: a libfreenect context, the device, its modes, tilt and LED."""

    def __init__(self, binding: ModuleType, settings: DeviceSettings) -> None:
        self.binding = binding
        self.settings = settings
        self._ctx: Any = None
        self._dev: Any = None

    def open(self) -> list[str]:
        """Open and configure the device; returns warnings. Raises DeviceUnavailable."""
        fn, index = self.binding, self.settings.index
        self._ctx = fn.init()
        if self._ctx is None:
            raise DeviceUnavailable(
                "libfreenect could not start (libusb failed to initialise): check that "
                "this process can see USB devices (/dev/bus/usb)"
            )
        count = fn.num_devices(self._ctx)
        if count <= index:
            self.close()
            seen = "no Kinect" if count <= 0 else f"only {count} (device 0..{count - 1})"
            raise DeviceUnavailable(f"Kinect device {index} not found, libfreenect sees {seen}")
        self._dev = fn.open_device(self._ctx, index)
        if self._dev is None:
            self.close()
            raise DeviceUnavailable(
                f"Kinect device {index} is there but cannot be opened (permissions, or "
                "another program such as freenect-glview holds it)"
            )
        depth_format = fn.DEPTH_11BIT if self.settings.raw_depth else fn.DEPTH_REGISTERED
        if fn.set_depth_mode(self._dev, fn.RESOLUTION_MEDIUM, depth_format) < 0:
            self.close()
            raise DeviceUnavailable(f"Kinect device {index} refused 640x480 registered depth")
        if fn.set_video_mode(self._dev, fn.RESOLUTION_MEDIUM, fn.VIDEO_RGB) < 0:
            self.close()
            raise DeviceUnavailable(f"Kinect device {index} refused 640x480 RGB video")
        return self._apply_motor_and_led()

    def _apply_motor_and_led(self) -> list[str]:
        warnings: list[str] = []
        fn = self.binding
        if self.settings.tilt_deg is not None:
            # The binding returns nothing here: the motor gives no confirmation to check.
            fn.set_tilt_degs(self._dev, float(self.settings.tilt_deg))
        if self.settings.led is not None:
            code = fn.set_led(self._dev, getattr(fn, LEDS[self.settings.led]))
            if code is not None and code < 0:
                warnings.append(
                    f"Kinect device {self.settings.index} refused LED {self.settings.led!r} "
                    f"(libfreenect error {code}); frames are not affected"
                )
        return warnings

    def stream(
        self,
        on_video: Callable[[Any, int], None],
        on_depth: Callable[[Any, int], None],
        keep_going: Callable[[], bool],
    ) -> None:
        """Run libfreenect's event loop until it ends by itself or ``keep_going`` is false.

        The binding releases the GIL while it waits for USB events and calls ``body``
        between them, which is where a stop request ends the loop (binding's ``Kill``).
        """
        fn = self.binding

        def body(_dev: Any, _ctx: Any) -> None:
            if not keep_going():
                raise fn.Kill

        fn.runloop(
            depth=lambda _dev, data, timestamp: on_depth(data, timestamp),
            video=lambda _dev, data, timestamp: on_video(data, timestamp),
            body=body,
            dev=self._dev,
        )

    def close(self) -> None:
        """Release the device and the context; safe after a partial open."""
        fn = self.binding
        if self._dev is not None:
            with contextlib.suppress(Exception):
                fn.close_device(self._dev)
            self._dev = None
        if self._ctx is not None:
            with contextlib.suppress(Exception):
                fn.shutdown(self._ctx)
            self._ctx = None


# ---------------------------------------------------------------------- the driver


class KinectDriver:
    """Keeps one device streaming in a background thread, reopening it when it fails.

    ``open()`` opens the device on the caller's thread (so a missing device fails the
    run before it starts); ``start()`` begins streaming. Frames are copied out of
    libfreenect's buffers in its callbacks, paired, stamped with ``now()`` (the run's
    clock) and put in ``mailbox``.
    """

    def __init__(
        self,
        binding: ModuleType,
        settings: DeviceSettings,
        now: Callable[[], float],
        mailbox: Mailbox,
        *,
        monotonic: Callable[[], float],
    ) -> None:
        self.binding = binding
        self.settings = settings
        self.mailbox = mailbox
        self._now = now
        self._monotonic = monotonic
        self.pairer = FramePairer()
        self._session: DeviceSession | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._seq = 0
        self._last_frame_at = 0.0
        self.callback_errors = 0

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> None:
        self._session = self._open_session()

    def start(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(
                target=self._run, name=f"reachflow-kinect-{self.settings.index}", daemon=True
            )
            self._thread.start()

    def request_stop(self) -> None:
        self._stop.set()

    def close(self, timeout: float = 3.0) -> bool:
        """Stop and release the device; False if the driver thread did not finish in
        ``timeout`` (it is then left to close the device itself when libfreenect lets
        go: closing it from here while it streams would crash the driver)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            if self._thread.is_alive():
                return False
            self._thread = None
        if self._session is not None:
            self._session.close()
            self._session = None
        return True

    # ------------------------------------------------------------------ thread

    def _open_session(self) -> DeviceSession:
        session = DeviceSession(self.binding, self.settings)
        for message in session.open():
            self.mailbox.put(Notice(message))
        return session

    def _run(self) -> None:
        try:
            self._stream_and_reopen()
        except Exception as exc:  # a bug, not the device: report it, the robot pauses
            self.mailbox.put(Trouble(f"the driver thread failed ({type(exc).__name__}: {exc})"))

    def _stream_and_reopen(self) -> None:
        failures = 0
        while not self._stop.is_set():
            if self._session is None:
                try:
                    self._session = self._open_session()
                except DeviceUnavailable as exc:
                    self.mailbox.put(Trouble(f"cannot reopen it: {exc}"))
                    failures += 1
                    self._stop.wait(BACKOFF_S[min(failures, len(BACKOFF_S)) - 1])
                    continue
                self.pairer.reset()
                self.mailbox.put(Reopened())
            self._last_frame_at = self._monotonic()
            frames_before = self._seq
            self._session.stream(self._on_video, self._on_depth, self._keep_streaming)
            self._session.close()
            self._session = None
            if self._stop.is_set():
                break
            if self._seq > frames_before:
                failures = 0
            stalled = self._monotonic() - self._last_frame_at >= RESTART_AFTER_S
            reason = (
                f"nothing for {RESTART_AFTER_S:g} s, device closed to be reopened"
                if stalled
                else "libfreenect's event loop ended, as when the Kinect is unplugged or USB fails"
            )
            self.mailbox.put(Trouble(reason))
            failures += 1
            self._stop.wait(BACKOFF_S[min(failures, len(BACKOFF_S)) - 1])

    def _keep_streaming(self) -> bool:
        if self._stop.is_set():
            return False
        return self._monotonic() - self._last_frame_at < RESTART_AFTER_S

    # ------------------------------------------------------------------ callbacks

    def _on_video(self, data: Any, timestamp: int) -> None:
        self._guarded(self._receive, "rgb", data, timestamp, (HEIGHT, WIDTH, 3), np.uint8)

    def _on_depth(self, data: Any, timestamp: int) -> None:
        self._guarded(self._receive, "depth", data, timestamp, (HEIGHT, WIDTH), np.uint16)

    def _guarded(self, fn: Callable[..., None], *args: Any) -> None:
        # libfreenect calls back from C, where a Python exception is printed and lost.
        try:
            fn(*args)
        except Exception:
            self.callback_errors += 1

    def _receive(
        self, stream: str, data: Any, timestamp: int, shape: tuple[int, ...], dtype: Any
    ) -> None:
        if not isinstance(data, np.ndarray) or data.shape != shape or data.dtype != dtype:
            self.callback_errors += 1  # a mode this driver did not ask for
            return
        # libfreenect reuses its buffers as soon as the callback returns: copy now.
        image = np.array(data, copy=True)
        arrived = self._now()
        self._last_frame_at = self._monotonic()
        pair = self.pairer.add(stream, Stamped(image, int(timestamp), arrived))
        if pair is not None:
            self.mailbox.put(Delivered(pair, self._seq))
            self._seq += 1
