"""The ``replay`` sensor type: plays a recording back on the run's clock.

One type, three recording formats chosen by which option is given (exactly one):

- ``positions:`` a CSV of hand positions (:mod:`reachflow_replay.positions`); the
  replay yields hand samples and skips the pose model.
- ``frames:`` a reachflow RGB-D recording folder (:mod:`reachflow_replay.frames`).
- ``bag:`` a ROS 1 ``.bag`` file or a ROS 2 bag folder (:mod:`reachflow_replay.bag`).

The last two yield RGB-D frames for the workcell's pose model. A replay runs on a
:class:`~reachflow.clock.SimulatedClock`: as fast as the CPU allows, or paced to wall
time with ``realtime: true``. Its clock starts at the recording's first time: a CSV's
first ``t``, a recording's first frame, 0 for a bag (whose times count from its first
colour image).
"""

from __future__ import annotations

from collections.abc import Generator, Iterator, Mapping
from typing import TYPE_CHECKING, Any, ClassVar

from reachflow.api import ComponentContext, ComponentError, HandSample, Settings, Source, option
from reachflow_replay.positions import PositionsFile, ScanSummary, Window

if TYPE_CHECKING:
    from reachflow.api import Clock, Frame
    from reachflow_replay.bag import BagReplay
    from reachflow_replay.frames import RecordingReplay

RECORDINGS = ("positions", "frames", "bag")
"""Options that name a recording; a replay needs exactly one."""
BAG_OPTIONS = ("color_topic", "depth_topic", "camera_info_topic", "slop_s")
"""Options that only a ``bag:`` replay reads."""

_ONE_RECORDING = (
    "Only one recording per replay: keep one of positions:, frames:, bag: and remove the others."
)
_NO_RECORDING = (
    "Exactly one recording per replay: positions: (a CSV of hand positions), frames: (a "
    "reachflow RGB-D recording) or bag: (a ROS bag)."
)
_BAG_ONLY = "An option of bag: replays only (" + ", ".join(BAG_OPTIONS) + "); remove it here."


def _exactly_one_of_them(name: str) -> dict[str, Any]:
    return {
        "required": [name],
        "properties": {name: {"description": _NO_RECORDING}},
    }


def _not_together_with(*names: str) -> dict[str, Any]:
    return {"propertyNames": {"not": {"enum": list(names)}, "description": _ONE_RECORDING}}


class ReplaySource(Source):
    """Replays a recording (hand positions or RGB-D frames) as if a sensor produced it."""

    type_name = "replay"
    kind = "sensor"
    produces = "positions"
    description = (
        "Replays a recording: hand positions from a CSV file (t,x,y,z), a reachflow RGB-D "
        "recording (frames:) or a ROS bag (bag:)."
    )

    class Settings(Settings):
        positions: str | None = option(
            None,
            min_length=1,
            description="CSV of hand positions with the header t,x,y,z: t in seconds, x,y,z "
            "in metres in the workcell frame, x,y,z all empty where the hand was lost. "
            "Relative to the workcell file's folder.",
        )
        frames: str | None = option(
            None,
            min_length=1,
            description="Folder of a reachflow RGB-D recording (what `reachflow record` "
            "writes: recording.json, frames.csv, NNNNNN-color.png, NNNNNN-depth.png). "
            "Relative to the workcell file's folder.",
        )
        bag: str | None = option(
            None,
            min_length=1,
            description="ROS 1 .bag file or ROS 2 bag folder (sqlite3 or mcap) with colour "
            "and registered depth images (a ROS 2 bag's .db3 or .mcap file works too). "
            "Relative to the workcell file's folder.",
        )
        realtime: bool = option(
            False,
            description="Pace the replay to wall time. Default false: as fast as the CPU "
            "allows, with the same events.",
        )
        start_s: float | None = option(
            None,
            description="Replay only samples with t >= start_s (seconds, file time).",
            default_text="recording start",
        )
        end_s: float | None = option(
            None,
            description="Replay only samples with t <= end_s (seconds, file time).",
            default_text="recording end",
        )
        color_topic: str = option(
            "/camera/rgb/image_color",
            pattern="^/",
            min_length=2,
            description="Bag topic of the colour images (sensor_msgs/Image or "
            "CompressedImage). Default: what the ROS freenect driver publishes.",
        )
        depth_topic: str = option(
            "/camera/depth_registered/image_raw",
            pattern="^/",
            min_length=2,
            description="Bag topic of the depth images, registered to colour (16UC1 mm or "
            "32FC1 m; Image or CompressedImage).",
        )
        camera_info_topic: str | None = option(
            None,
            pattern="^/",
            min_length=2,
            description="Bag topic of sensor_msgs/CameraInfo for the frames' intrinsics. "
            "Default: camera_info beside the colour topic, if the bag has it.",
            default_text="`camera_info` beside the colour topic, if the bag has it",
        )
        slop_s: float = option(
            0.02,
            minimum=0,
            maximum=1,
            description="Pairing tolerance in seconds: a colour image pairs with the nearest "
            "depth image stamped within slop_s of it.",
        )

        schema_extra: ClassVar[Mapping[str, Any]] = {
            "anyOf": [_exactly_one_of_them(name) for name in RECORDINGS],
            "dependentSchemas": {
                "positions": _not_together_with("frames", "bag"),
                "frames": _not_together_with("bag"),
            },
            "if": {"not": {"required": ["bag"]}},
            "then": {
                "propertyNames": {"not": {"enum": list(BAG_OPTIONS)}, "description": _BAG_ONLY}
            },
        }

        def problems(self) -> Iterator[str]:
            start_s, end_s = self.start_s, self.end_s
            if start_s is not None and end_s is not None and end_s < start_s:
                yield (
                    f"end_s ({end_s:g}) is before start_s ({start_s:g}); "
                    "swap them or drop one to replay to the end"
                )

    settings: Settings

    @classmethod
    def produces_for(cls, options: Mapping[str, Any]) -> str:
        """``frames`` for an RGB-D recording or a bag, ``positions`` for a CSV."""
        settings = cls.Settings.from_options(options)
        return "positions" if settings.positions is not None else "frames"

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.summary: ScanSummary | None = None
        """What ``open()`` found in a positions file (samples, lost, first and last time)."""
        self._reader: PositionsFile | None = None
        self._frame_reader: RecordingReplay | BagReplay | None = None
        self._stream: Generator[Any, None, None] | None = None

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> None:
        """Check the whole recording before anything starts moving.

        A positions CSV is read in full: on a 1-hour 30 Hz file (108 000 lines) that is
        well under a second (see the plugin's README), so a broken line 90 000 fails the
        run before it starts. An RGB-D recording's index and image files are checked; a
        bag's topics are checked and its first colour and depth images decoded.
        """
        if self._mode() == "positions":
            reader = self._recording()
            summary = reader.scan()
            if summary.samples == 0:
                raise _nothing_to_replay(reader)
            self.summary = summary
        else:
            self._frames_recording().check()

    def close(self) -> None:
        if self._stream is not None:
            self._stream.close()  # releases the open file of an unfinished replay
            self._stream = None

    # ------------------------------------------------------------------ Source

    def make_clock(self) -> Clock:
        """A simulated clock starting at the recording's first time; paced if realtime.

        Works before ``open()`` (the run graph asks for the clock first): it then reads
        a CSV only as far as its first sample, a recording only its index, and a bag
        not at all (its times start at 0).
        """
        from reachflow.api import SimulatedClock

        pace = 1.0 if self.settings.realtime else None
        if self._mode() != "positions":
            first = self._frames_recording().first_time()
            return SimulatedClock(start=first if first is not None else 0.0, pace=pace)
        first = self.summary.first_t if self.summary is not None else None
        if first is None:
            reader = self._recording()
            first = reader.first_time()
            if first is None:
                raise _nothing_to_replay(reader)
        return SimulatedClock(start=first, pace=pace)

    def samples(self) -> Iterator[HandSample]:
        """Stream the recording; a line that became invalid since ``open()`` still raises."""
        if self._mode() != "positions":
            raise ComponentError(
                f"this replay of {self._mode()}: yields RGB-D frames, not hand positions; "
                "the workcell needs a pose_model for it"
            )
        self.close()
        self._stream = self._recording().samples()
        return self._stream

    def frames(self) -> Iterator[Frame]:
        """Stream the RGB-D frames of a ``frames:`` recording or a ``bag:``, in time order."""
        if self._mode() == "positions":
            raise ComponentError("a replay of positions: yields hand positions, not frames")
        self.close()
        self._stream = self._frames_recording().frames()
        return self._stream

    def span(self) -> tuple[float, float] | None:
        """A positions file's first and last time in the window (known once opened)."""
        summary = self.summary
        if summary is None or summary.first_t is None or summary.last_t is None:
            return None
        return (summary.first_t, summary.last_t)

    def figures(self) -> dict[str, Any]:
        """Frames replayed (``frames:``) or paired and dropped (``bag:``); none for a CSV."""
        return self._frame_reader.figures() if self._frame_reader is not None else {}

    # ------------------------------------------------------------------ helpers

    def _recordings(self) -> dict[str, str]:
        """The recordings the options name, by option (the schema allows exactly one)."""
        s = self.settings
        named = {"positions": s.positions, "frames": s.frames, "bag": s.bag}
        return {mode: path for mode, path in named.items() if path is not None}

    def _mode(self) -> str:
        """The one recording's option: ``positions``, ``frames`` or ``bag``."""
        given = list(self._recordings())
        if len(given) != 1:
            names = ", ".join(f"{name}:" for name in RECORDINGS)
            raise ComponentError(f"give exactly one recording ({names}); got {len(given)}")
        return given[0]

    def _label(self) -> str:
        """The recording's path as the workcell wrote it."""
        return self._recordings()[self._mode()]

    def _window(self) -> Window:
        return Window(self.settings.start_s, self.settings.end_s)

    def _recording(self) -> PositionsFile:
        if self._reader is None:
            label = self._label()
            path = self.context.resolve(label)
            window = self._window()
            self._reader = PositionsFile(path, label=label, window=window)
        return self._reader

    def _frames_recording(self) -> RecordingReplay | BagReplay:
        if self._frame_reader is None:
            mode, label = self._mode(), self._label()
            window = self._window()
            path = self.context.resolve(label)
            if mode == "frames":
                from reachflow_replay.frames import RecordingReplay

                self._frame_reader = RecordingReplay(path, label=label, window=window)
            else:
                from reachflow_replay.bag import BagReplay

                self._frame_reader = BagReplay(
                    path, self.settings, label=label, window=window, emit=self._emit
                )
        return self._frame_reader

    def _emit(self, event_type: str, **fields: Any) -> Any:
        # Looked up at call time: the run hands the sensor its event bus after building it.
        return self.context.emit(event_type, **fields)


def _nothing_to_replay(reader: PositionsFile) -> ComponentError:
    window = reader.window.describe()
    where = f" between {window}" if window else ""
    return ComponentError(
        f"{reader.label} has no samples{where}; nothing to replay "
        "(check the file, or the start_s/end_s window)"
    )
