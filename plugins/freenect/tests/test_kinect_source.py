"""The kinect source against a stand-in binding: registration, options, open errors,
copies, pairing, tilt/LED, and what it does when the device goes away and comes back."""

from __future__ import annotations

import subprocess
import sys
import threading
from collections import deque
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pytest
import reachflow_freenect.driver as driver_module
import reachflow_freenect.source as source_module
from fake_freenect_binding import Script, Session, make_binding
from reachflow_freenect import KinectSource

from reachflow.clock import WallClock
from reachflow.components import ComponentContext, ComponentError
from reachflow.host import load_host
from reachflow.perception.frames import Frame
from reachflow.perception.projection import KINECT_V1
from reachflow.workcell.model import ComponentConfig, Workcell


class Harness:
    def __init__(self, folder: Path, options: dict[str, Any]) -> None:
        self.events: list[dict[str, Any]] = []
        self.clock = WallClock()
        workcell = Workcell(
            path=folder / "bench.yaml",
            name="bench",
            sensor=ComponentConfig("kinect", dict(options), "sensor"),
            areas={},
        )
        context = ComponentContext(workcell, self.clock, self.emit, "sensor")
        self.source = KinectSource(options, context)

    def emit(self, type: str, **fields: Any) -> dict[str, Any]:
        event = {"t": self.clock.now(), "type": type, **fields}
        self.events.append(event)
        return event

    def statuses(self) -> list[str]:
        return [e["status"] for e in self.events if e["type"] == "sensor"]

    def collect(self, enough: Callable[[list[Frame]], bool], timeout: float = 5.0) -> list[Frame]:
        """Frames until ``enough(frames)``; the source is stopped after ``timeout``."""
        frames: list[Frame] = []
        timer = threading.Timer(timeout, self.source.stop)
        timer.start()
        try:
            for frame in self.source.frames():
                frames.append(frame)
                if enough(frames):
                    break
        finally:
            timer.cancel()
        return frames


@pytest.fixture
def binding(monkeypatch: pytest.MonkeyPatch) -> Callable[[Script], Any]:
    def install(script: Script) -> Any:
        module = make_binding(script)
        monkeypatch.setitem(sys.modules, "freenect", module)
        return module

    return install


@pytest.fixture
def harness(tmp_path: Path) -> Iterator[Callable[..., Harness]]:
    made: list[Harness] = []

    def make(**options: Any) -> Harness:
        h = Harness(tmp_path, options)
        made.append(h)
        return h

    yield make
    for h in made:
        h.source.stop()
        h.source.close()


def frame_number(frame: Frame) -> tuple[int, int]:
    """The fake's frame counter as seen in the colour and in the depth image."""
    rgb, depth = np.unique(frame.rgb), np.unique(frame.depth_mm)
    assert rgb.size == 1 and depth.size == 1, "a frame changed after it was delivered"
    return int(rgb[0]), int(depth[0]) - 1000


# ---------------------------------------------------------------------- registration


def test_installed_plugin_provides_the_kinect_sensor_type() -> None:
    host = load_host(autoload=True)
    assert host.component_type("sensor", "kinect") is KinectSource
    provider = host.provider("sensor", "kinect")
    assert provider is not None
    assert provider.distribution == "reachflow-freenect"
    assert KinectSource.produces_for({}) == "frames"


def test_importing_the_plugin_loads_neither_binding_nor_libfreenect() -> None:
    code = "import sys, reachflow_freenect; print('freenect' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.strip() == "False", done.stderr


@pytest.mark.parametrize(
    "options",
    [{}, {"device": 1}, {"tilt_deg": -30}, {"tilt_deg": 12.5, "led": "blink_red_yellow"}],
)
def test_valid_options(options: dict[str, Any]) -> None:
    jsonschema.validate(options, KinectSource.options_schema)


@pytest.mark.parametrize(
    "options",
    [{"device": -1}, {"device": 0.5}, {"tilt_deg": 31}, {"tilt_deg": "up"}, {"led": "purple"}],
)
def test_invalid_options(options: dict[str, Any]) -> None:
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(options, KinectSource.options_schema)


# ---------------------------------------------------------------------- open


def test_no_kinect_at_open_is_a_one_line_error_saying_what_to_check(
    binding: Callable[[Script], Any], harness: Callable[..., Harness]
) -> None:
    fake = binding(Script(devices=0))
    with pytest.raises(ComponentError) as caught:
        harness().source.open()
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith("Kinect device 0 not found, libfreenect sees no Kinect")
    for words in ("lsusb | grep 045e", "power supply", "plugdev"):
        assert words in message
    assert fake.calls[-1] == ("shutdown",)  # the libusb context is released


def test_a_device_index_past_the_last_kinect_names_how_many_there_are(
    binding: Callable[[Script], Any], harness: Callable[..., Harness]
) -> None:
    binding(Script(devices=1))
    with pytest.raises(ComponentError, match=r"device 2 not found, libfreenect sees only 1"):
        harness(device=2).source.open()


def test_a_kinect_that_cannot_be_opened_points_at_permissions(
    binding: Callable[[Script], Any], harness: Callable[..., Harness]
) -> None:
    fake = binding(Script(open_results=deque([False])))
    with pytest.raises(ComponentError, match=r"cannot be opened \(permissions.*plugdev"):
        harness().source.open()
    assert not [c for c in fake.calls if c[0] == "set_depth_mode"]  # never on a None device
    assert fake.calls[-1] == ("shutdown",)


def test_without_the_binding_open_says_how_to_install_it(
    monkeypatch: pytest.MonkeyPatch, harness: Callable[..., Harness]
) -> None:
    monkeypatch.setitem(sys.modules, "freenect", None)  # import freenect → ImportError
    with pytest.raises(ComponentError, match=r"plugins/freenect/system-deps.sh"):
        harness().source.open()


# ---------------------------------------------------------------------- frames


def test_frames_are_paired_copies_of_registered_depth_on_the_run_clock(
    binding: Callable[[Script], Any], harness: Callable[..., Harness]
) -> None:
    fake = binding(Script(sessions=deque([Session(frames=8, hold=True)])))
    h = harness()
    h.source.open()
    before = h.clock.now()
    frames = h.collect(lambda got: len(got) == 6)
    after = h.clock.now()
    assert ("set_depth_mode", fake.RESOLUTION_MEDIUM, fake.DEPTH_REGISTERED) in fake.calls
    assert ("set_video_mode", fake.RESOLUTION_MEDIUM, fake.VIDEO_RGB) in fake.calls
    numbers = [frame_number(f) for f in frames]  # read after the fake overwrote its buffers
    assert all(rgb == depth for rgb, depth in numbers)  # colour and depth of one moment
    assert [n for n, _ in numbers] == list(range(numbers[0][0], numbers[0][0] + 6))
    for frame in frames:
        assert frame.rgb.shape == (480, 640, 3) and frame.rgb.dtype == np.uint8
        assert frame.depth_mm.shape == (480, 640) and frame.depth_mm.dtype == np.uint16
        assert frame.intrinsics == KINECT_V1
        assert before <= frame.t <= after
    assert [f.t for f in frames] == sorted(f.t for f in frames)
    assert [f.seq for f in frames] == list(range(6))
    assert h.statuses() == []
    figures = h.source.figures()
    assert figures["frames_delivered"] == 6
    assert figures["driver"] == "libfreenect"


def test_losing_the_device_is_lost_then_recovered_never_an_exception(
    binding: Callable[[Script], Any], harness: Callable[..., Harness]
) -> None:
    # Five frames, then the event loop ends (unplugged); the first reopen fails, the
    # second works and frames flow again.
    fake = binding(
        Script(
            open_results=deque([True, False, True]),
            sessions=deque([Session(frames=5), Session(frames=6, hold=True)]),
        )
    )
    h = harness(tilt_deg=-12.5, led="blink_red_yellow")
    h.source.open()
    frames = h.collect(lambda got: len(got) >= 8)
    assert len(frames) >= 8
    assert h.statuses() == ["lost", "recovered"]
    lost = next(e for e in h.events if e["type"] == "sensor")
    assert "event loop ended" in lost["message"]
    assert "lsusb | grep 045e" in lost["message"]
    numbers = [frame_number(f) for f in frames]
    assert all(rgb == depth for rgb, depth in numbers)
    figures = h.source.figures()
    assert figures["reconnects"] == 1
    assert figures["read_failures"] == 2  # the loop that ended, the reopen that failed
    # Tilt and LED are set on every open, the reopen included.
    assert fake.calls.count(("set_tilt_degs", -12.5)) == 2
    assert fake.calls.count(("set_led", fake.LED_BLINK_RED_YELLOW)) == 2


def test_a_device_that_goes_quiet_is_reopened(
    binding: Callable[[Script], Any],
    harness: Callable[..., Harness],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(driver_module, "RESTART_AFTER_S", 0.8)
    binding(Script(sessions=deque([Session(frames=4, hold=True), Session(frames=6, hold=True)])))
    h = harness()
    h.source.open()
    frames = h.collect(lambda got: len(got) >= 7)
    assert len(frames) >= 7
    assert h.statuses() == ["lost", "recovered"]
    lost = next(e for e in h.events if e["type"] == "sensor")
    assert "no frame for 0.5 s" in lost["message"]
    assert h.source.figures()["reconnects"] == 1


def test_a_kinect_that_never_starts_is_lost_after_the_grace_period(
    binding: Callable[[Script], Any],
    harness: Callable[..., Harness],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(source_module, "FIRST_FRAME_GRACE_S", 0.3)
    binding(Script(sessions=deque([Session(frames=0, hold=True)])))
    h = harness()
    h.source.open()
    assert h.collect(lambda got: True, timeout=0.8) == []
    assert h.statuses() == ["lost"]
    assert h.source.figures()["read_failures"] == 1


def test_a_refused_led_is_a_warning_and_frames_still_flow(
    binding: Callable[[Script], Any], harness: Callable[..., Harness]
) -> None:
    binding(Script(led_result=-1, sessions=deque([Session(frames=4, hold=True)])))
    h = harness(led="green")
    h.source.open()
    assert len(h.collect(lambda got: len(got) == 2)) == 2
    warnings = [e for e in h.events if e["type"] == "warning"]
    assert len(warnings) == 1
    assert "refused LED 'green'" in warnings[0]["message"]


def test_stop_ends_frames_and_close_releases_the_device(
    binding: Callable[[Script], Any], harness: Callable[..., Harness]
) -> None:
    fake = binding(Script(sessions=deque([Session(frames=0, hold=True)])))
    h = harness()
    h.source.open()
    h.source.start()
    threading.Timer(0.2, h.source.stop).start()
    assert list(h.source.frames()) == []  # returns once stopped, without a frame
    h.source.close()
    assert fake.calls[-2:] == [("close_device",), ("shutdown",)]
    with pytest.raises(ComponentError, match="not open"):
        next(iter(h.source.frames()))


def test_a_failing_driver_thread_is_reported_lost_not_raised(
    binding: Callable[[Script], Any], harness: Callable[..., Harness]
) -> None:
    fake = binding(Script())

    def broken_runloop(**_: Any) -> None:
        raise RuntimeError("boom")

    fake.runloop = broken_runloop
    h = harness()
    h.source.open()
    assert h.collect(lambda got: True, timeout=0.5) == []
    lost = [e for e in h.events if e["type"] == "sensor"]
    assert [e["status"] for e in lost] == ["lost"]
    assert "the driver thread failed (RuntimeError: boom)" in lost[0]["message"]


def test_fakenect_is_recognised_from_the_libraries_the_process_mapped(tmp_path: Path) -> None:
    maps = tmp_path / "maps"
    maps.write_text(
        "7f00-7f01 r-xp 00000000 08:01 12 /usr/lib/x86_64-linux-gnu/libfreenect.so.0.5.3\n"
        "7f00-7f01 rw-p 00000000 00:00 0\n"
    )
    assert driver_module.fakenect_library(maps) is None
    fake = "/usr/lib/x86_64-linux-gnu/fakenect/libfreenect.so.0.5.3"
    maps.write_text(f"7f00-7f01 r-xp 00000000 08:01 12    {fake}\n")
    assert driver_module.fakenect_library(maps) == fake
    assert driver_module.fakenect_library(tmp_path / "absent") is None
