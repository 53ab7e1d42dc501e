"""The frame pipeline: every frame in order on a simulated clock, latest-first when live."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from reachflow.builtins.marker import ColourMarker
from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext, ComponentError, Source
from reachflow.host import load_host
from reachflow.perception.frames import Frame
from reachflow.perception.localize import Localizer
from reachflow.perception.pipeline import FramePipeline, LatestFrameSlot
from reachflow.perception.projection import KINECT_V1, pixel_to_point
from reachflow.testing import BENCH_WORKCELL
from reachflow.workcell import load_workcell

WIDTH, HEIGHT = 640, 480
DEPTH_MM = 1500


def marker_frame(t: float, u: int, v: int, seq: int = 0, *, depth_mm: int = DEPTH_MM) -> Frame:
    """A grey frame at a flat depth with a 10×10 red square centred on pixel (u, v)."""
    rgb = np.full((HEIGHT, WIDTH, 3), 90, dtype=np.uint8)
    rgb[v - 5 : v + 5, u - 5 : u + 5] = (255, 0, 0)
    depth = np.full((HEIGHT, WIDTH), depth_mm, dtype=np.uint16)
    return Frame(t, rgb, depth, KINECT_V1, seq)


class ListSource(Source):
    """Frames from a list, optionally paced in wall time, as a device would deliver them."""

    type_name = "test-frames"
    produces = "frames"

    def __init__(self, context: ComponentContext, frames: list[Frame], gap_s: float = 0.0):
        super().__init__({}, context)
        self._frames = frames
        self._gap_s = gap_s
        self.emitted_from: list[str] = []

    def frames(self) -> Iterator[Frame]:
        for frame in self._frames:
            if self._gap_s:
                time.sleep(self._gap_s)
            yield frame


class SlowMarker(ColourMarker):
    """The marker model, made as slow as a pose network, to make the live source outrun it."""

    def detect(self, frame: Frame):  # type: ignore[no-untyped-def]
        time.sleep(0.02)
        return super().detect(frame)


@pytest.fixture()
def workcell(tmp_path):
    path = tmp_path / "cell.yaml"
    path.write_text(BENCH_WORKCELL)
    return load_workcell(path, load_host())


def context(workcell, events: list[tuple[str, dict[str, Any], str]]) -> ComponentContext:
    def emit(type: str, **fields: Any) -> dict[str, Any]:
        events.append((type, fields, threading.current_thread().name))
        return {"type": type, **fields}

    return ComponentContext(workcell, SimulatedClock(), emit, "sensor")


def test_slot_keeps_only_the_newest_frame_and_counts_the_rest_as_dropped():
    slot = LatestFrameSlot()
    for seq in range(3):
        slot.put(marker_frame(seq * 0.1, 100, 100, seq))
    taken = slot.take(0.0)
    assert isinstance(taken, Frame) and taken.seq == 2
    assert slot.dropped == 2
    assert slot.take(0.01) is None  # nothing waiting: a timeout, not a frame


def test_slot_end_does_not_drop_the_frame_still_waiting():
    from reachflow.perception.pipeline import _End

    slot = LatestFrameSlot()
    slot.put(marker_frame(0.0, 100, 100, 7))
    slot.finish(_End())
    first = slot.take(0.0)
    assert isinstance(first, Frame) and first.seq == 7
    assert isinstance(slot.take(0.0), _End)
    assert isinstance(slot.take(0.0), _End)  # the end stays the end
    assert slot.dropped == 0


def test_every_frame_is_processed_in_order_off_the_wall_clock(workcell):
    events: list = []
    ctx = context(workcell, events)
    pixels = [(320, 240), (400, 200), (250, 300)]
    frames = [marker_frame(0.1 * i, u, v, i) for i, (u, v) in enumerate(pixels)]
    pipeline = FramePipeline(
        ListSource(ctx, frames),
        ColourMarker({}, ctx),
        Localizer.from_workcell(workcell),
        latest_first=False,
        emit=ctx.emit,
    )
    samples = list(pipeline.samples())
    assert [s.t for s in samples] == pytest.approx([0.0, 0.1, 0.2])
    for sample, (u, v) in zip(samples, pixels, strict=True):
        # The square spans u-5 .. u+4, so its centroid is half a pixel left/up of (u, v).
        expected = pixel_to_point(
            u - 0.5, v - 0.5, DEPTH_MM / 1000.0, "fov", size=(WIDTH, HEIGHT)
        )
        assert sample.position == pytest.approx(tuple(expected), abs=0.005)
    figures = pipeline.figures()
    assert figures["frames_processed"] == 3 and figures["frames_dropped"] == 0


def test_a_frame_without_the_marker_is_a_lost_sample_not_a_missing_one(workcell):
    ctx = context(workcell, [])
    blank = Frame(0.0, np.zeros((HEIGHT, WIDTH, 3), np.uint8), np.zeros((HEIGHT, WIDTH), np.uint16))
    no_depth = marker_frame(0.1, 320, 240, 1, depth_mm=0)
    pipeline = FramePipeline(
        ListSource(ctx, [blank, no_depth]),
        ColourMarker({}, ctx),
        Localizer.from_workcell(workcell),
        latest_first=False,
        emit=ctx.emit,
    )
    samples = list(pipeline.samples())
    assert [s.lost for s in samples] == [True, True]
    outcomes = pipeline.figures()["frame_outcomes"]
    assert outcomes["no keypoint"] == 1
    assert sum(outcomes.values()) == 2 and "ok" not in outcomes


def test_a_live_source_faster_than_the_model_drops_frames_instead_of_queueing(workcell):
    ctx = context(workcell, [])
    # 40 frames 2 ms apart against a 20 ms model: at most ~1 frame in 10 can be processed.
    frames = [marker_frame(0.002 * i, 320, 240, i) for i in range(40)]
    pipeline = FramePipeline(
        ListSource(ctx, frames, gap_s=0.002),
        SlowMarker({}, ctx),
        Localizer.from_workcell(workcell),
        latest_first=True,
        emit=ctx.emit,
    )
    samples = [s for s in pipeline.samples() if s is not None]
    figures = pipeline.figures()
    assert figures["frames_dropped"] > 0
    assert figures["frames_processed"] + figures["frames_dropped"] == 40
    times = [s.t for s in samples]
    assert times == sorted(times)
    assert times[-1] == pytest.approx(frames[-1].t)  # the newest frame is never the one dropped


def test_sensor_events_reach_the_run_thread_and_idle_ticks_let_timers_run(workcell):
    events: list = []
    ctx = context(workcell, events)

    class TroubledSource(ListSource):
        def frames(self) -> Iterator[Frame]:
            self.context.emit("sensor", status="lost", message="no frame from device 0")
            time.sleep(0.2)  # longer than the idle poll: the run must get ticks meanwhile
            self.context.emit("sensor", status="recovered", message="frames again")
            yield marker_frame(0.3, 320, 240)

    pipeline = FramePipeline(
        TroubledSource(ctx, []),
        ColourMarker({}, ctx),
        Localizer.from_workcell(workcell),
        latest_first=True,
        emit=ctx.emit,
    )
    items = list(pipeline.samples())
    assert None in items  # idle ticks while the sensor was quiet
    assert next(s for s in items if s is not None).position is not None
    sensor_events = [(fields["status"], thread) for type, fields, thread in events]
    main = threading.current_thread().name
    assert sensor_events == [("lost", main), ("recovered", main)]


def test_a_source_error_in_the_reader_thread_is_raised_in_the_run_thread(workcell):
    ctx = context(workcell, [])

    class BrokenSource(ListSource):
        def frames(self) -> Iterator[Frame]:
            yield marker_frame(0.0, 320, 240)
            raise ComponentError("device unplugged")

    pipeline = FramePipeline(
        BrokenSource(ctx, []),
        ColourMarker({}, ctx),
        Localizer.from_workcell(workcell),
        latest_first=True,
        emit=ctx.emit,
    )
    with pytest.raises(ComponentError, match="device unplugged"):
        list(pipeline.samples())
