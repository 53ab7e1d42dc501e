"""The ``kinect`` sensor type: RGB and registered depth from a Kinect v1 (libfreenect).

Each :class:`~reachflow.perception.frames.Frame` holds 640×480 RGB and depth registered
to it in millimetres (``FREENECT_DEPTH_REGISTERED``), one colour and one depth frame
paired by the device's timestamps, copied out of the driver's buffers, stamped with the
run's clock when the pair is complete, with the Kinect v1 intrinsics.

A Kinect that stops delivering never ends the run and never raises: the source emits a
``sensor`` event with status ``lost`` (what to check), keeps retrying with a short
backoff, and emits ``recovered`` when frames come back. The hand samples stop meanwhile,
and the dispatcher pauses the robot once they have been missing for
``tracking.hand_lost_s``. A Kinect that is missing when the run starts is a one-line
error instead.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

from reachflow.api import (
    KINECT_V1,
    ComponentContext,
    ComponentError,
    Frame,
    Settings,
    Source,
    option,
)
from reachflow_freenect.depth import raw_to_mm
from reachflow_freenect.driver import (
    CHECK_DEVICE,
    LEDS,
    Delivered,
    DeviceSettings,
    DeviceUnavailable,
    KinectDriver,
    Mailbox,
    Notice,
    Reopened,
    Trouble,
    fakenect_library,
    load_binding,
)

LOST_AFTER_S = 0.5
"""No frame for this long (15 frame periods) reports the sensor ``lost``."""
FIRST_FRAME_GRACE_S = 3.0
"""A Kinect takes a moment to start streaming: the first frame may take this long."""
POLL_S = 0.05


class KinectSource(Source):
    """A Kinect v1 through libfreenect (the PyPI ``freenect`` binding)."""

    type_name = "kinect"
    kind = "sensor"
    produces = "frames"
    description = (
        "Microsoft Kinect v1 through libfreenect: 640x480 RGB with depth registered to it "
        "in millimetres, 30 Hz."
    )

    class Settings(Settings):
        device: int = option(
            0, minimum=0, description="Which Kinect, in libfreenect's order (0 is the first)."
        )
        tilt_deg: float | None = option(
            None,
            minimum=-30,
            maximum=30,
            description="Tilt the Kinect's motor to this angle (degrees, up positive) when it "
            "is opened and reopened. Unset: leave the motor where it is. Keep the "
            "workcell's frame.sensor_rpy_deg in step with it.",
            default_text="unset",
        )
        led: str | None = option(
            None,
            enum=sorted(LEDS),
            description="Set the Kinect's LED when it is opened. Unset: leave it.",
            default_text="unset",
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.index = self.settings.device
        self.fakenect: str | None = None
        """fakenect's libfreenect when it replays a recording in place of a device."""
        self._mailbox = Mailbox()
        self._driver: KinectDriver | None = None
        self._closed = True
        self._stopping = threading.Event()
        self._delivered = 0
        self._read_failures = 0
        self._reconnects = 0

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> None:
        """Load libfreenect and open the device, or say in one line what to check."""
        binding = self._binding()
        self.fakenect = fakenect_library()
        if self.fakenect is not None:
            _check_fakenect_recording()
        settings = DeviceSettings(
            index=self.index,
            tilt_deg=self.settings.tilt_deg,
            led=self.settings.led,
            raw_depth=self.fakenect is not None,
        )
        self._mailbox = Mailbox()  # nothing from an earlier open() may leak into this one
        driver = KinectDriver(binding, settings, self._now, self._mailbox, monotonic=time.monotonic)
        try:
            driver.open()
        except DeviceUnavailable as exc:
            raise ComponentError(f"{exc}; {CHECK_DEVICE}") from None
        self._driver = driver
        self._closed = False
        self._stopping.clear()

    def start(self) -> None:
        if self._driver is not None and not self._closed:
            self._driver.start()

    def stop(self) -> None:
        self._stopping.set()
        if self._driver is not None:
            self._driver.request_stop()

    def close(self) -> None:
        self._stopping.set()
        if self._driver is not None and not self._closed:
            self._driver.close()  # kept afterwards: figures() still reads its counts
        self._closed = True

    # ------------------------------------------------------------------ Source

    def frames(self) -> Iterator[Frame]:
        """Frames until ``stop()``; trouble becomes ``sensor`` events, never an exception."""
        if self._driver is None or self._closed:
            raise ComponentError("the Kinect is not open (open() first)")
        self._driver.start()
        started = time.monotonic()
        last_frame_at: float | None = None
        lost_since: float | None = None
        while not self._stopping.is_set():
            item = self._mailbox.take(POLL_S)
            now = time.monotonic()
            if item is None:
                quiet_since = started if last_frame_at is None else last_frame_at
                allowed = FIRST_FRAME_GRACE_S if last_frame_at is None else LOST_AFTER_S
                if lost_since is None and now - quiet_since >= allowed:
                    self._read_failures += 1
                    lost_since = self._lost(f"no frame for {allowed:g} s", now)
                continue
            if isinstance(item, Trouble):
                self._read_failures += 1
                if lost_since is None:
                    lost_since = self._lost(item.reason, now)
            elif isinstance(item, Reopened):
                self._reconnects += 1
            elif isinstance(item, Notice):
                self.context.emit("warning", message=item.message)
            elif isinstance(item, Delivered):
                if lost_since is not None:
                    self.context.emit(
                        "sensor",
                        status="recovered",
                        message=(
                            f"Kinect device {self.index} delivers frames again after "
                            f"{now - lost_since:.1f} s"
                        ),
                    )
                    lost_since = None
                last_frame_at = now
                self._delivered += 1
                yield self._frame(item)

    def figures(self) -> dict[str, Any]:
        driver = self._driver
        return {
            "frames_delivered": self._delivered,
            "frames_behind": self._mailbox.dropped,
            "frames_unpaired": driver.pairer.unpaired if driver is not None else 0,
            "read_failures": self._read_failures,
            "reconnects": self._reconnects,
            "driver": "fakenect" if self.fakenect else "libfreenect",
        }

    # ------------------------------------------------------------------ helpers

    def _binding(self) -> ModuleType:
        try:
            return load_binding()
        except ImportError as exc:
            raise ComponentError(
                f"the freenect binding cannot be loaded ({exc}); run "
                "plugins/freenect/system-deps.sh, then pip install -e plugins/freenect"
            ) from None

    def _now(self) -> float:
        return self.context.clock.now()  # read each time: the run sets the clock late

    def _lost(self, reason: str, now: float) -> float:
        self.context.emit(
            "sensor",
            status="lost",
            message=(
                f"Kinect device {self.index} delivers no frames: {reason}; {CHECK_DEVICE}; retrying"
            ),
        )
        return now

    def _frame(self, item: Delivered) -> Frame:
        pair = item.pair
        depth = pair.depth.image
        if self.fakenect is not None:
            depth = raw_to_mm(depth)  # fakenect plays raw disparity only
        return Frame(
            t=max(pair.rgb.arrived, pair.depth.arrived),
            rgb=pair.rgb.image,
            depth_mm=depth,
            intrinsics=KINECT_V1,
            seq=item.seq,
        )


def _check_fakenect_recording() -> None:
    """fakenect ends the whole process (``exit(1)``) when its recording is missing."""
    folder = os.environ.get("FAKENECT_PATH")
    if not folder:
        raise ComponentError(
            "libfreenect is fakenect (a replay library) but FAKENECT_PATH is not set; set "
            "it to a recording folder, or drop fakenect from LD_LIBRARY_PATH to use a Kinect"
        )
    if not (Path(folder) / "INDEX.txt").is_file():
        raise ComponentError(
            f"FAKENECT_PATH={folder} has no INDEX.txt, so fakenect has nothing to replay; "
            "point it at a recording (fakenect-record, or python -m "
            "reachflow_freenect.fakenect_recording)"
        )
