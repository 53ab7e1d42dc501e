"""Reading RGB-D frames out of a ROS 1 ``.bag`` file or a ROS 2 bag folder.

Everything goes through ``rosbags`` (pure Python, no ROS install): ``AnyReader`` opens
ROS 1 bags and ROS 2 bags in sqlite3 or mcap storage, with the message definitions the
bag carries (a bag without them, such as a ROS 2 Humble sqlite3 bag, falls back to the
standard ROS 1 Noetic / ROS 2 Humble types).

Times: each image's time is its ``header.stamp`` (when the camera took it); the bag's
receive time is used only where a driver left the stamp at zero. A frame's ``t`` is its
colour image's time minus the first colour image's, so the run's clock starts at 0 as a
positions replay starting at ``t = 0`` would. Colour and depth are paired by
:mod:`reachflow_replay.pairing`.

``check()`` opens the bag at ``open()`` time and decodes the first colour and depth
images, so a wrong topic, an unsupported encoding or unregistered depth fails before the
run starts; ``frames()`` then streams the bag once.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from reachflow.api import ComponentError, Frame, PinholeIntrinsics
from reachflow_replay import images
from reachflow_replay.pairing import ApproximateTimePairer, Pair
from reachflow_replay.positions import Window

if TYPE_CHECKING:
    from reachflow_replay.source import ReplaySource

IMAGE = "sensor_msgs/msg/Image"
COMPRESSED = "sensor_msgs/msg/CompressedImage"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
IMAGE_TYPES = (IMAGE, COMPRESSED)
ROS1_MAGIC = b"#ROSBAG V2.0\n"

DROP_WARNING_SHARE = 0.10
"""Warn at the end of a replay when pairing dropped more than this share of a stream."""
MAX_PENDING_COLOR = 30
"""Colour images held while waiting for depth (one second at 30 Hz)."""


@dataclass(frozen=True)
class BagSummary:
    """What ``check()`` found: the topics used, their message counts, the frame size."""

    color_topic: str
    depth_topic: str
    camera_info_topic: str | None
    color_messages: int
    depth_messages: int
    size: tuple[int, int]
    intrinsics: PinholeIntrinsics | None


def camera_info_sibling(color_topic: str) -> str:
    """``/camera/rgb/image_color`` → ``/camera/rgb/camera_info`` (the driver's naming)."""
    parent = color_topic.rsplit("/", 1)[0]
    return f"{parent}/camera_info"


def stamp_ns(msg: Any, received_ns: int) -> int:
    """The header stamp in nanoseconds; the bag's receive time where the stamp is zero."""
    stamp = msg.header.stamp
    ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    return ns if ns > 0 else int(received_ns)


def intrinsics_from_camera_info(msg: Any, *, rectified: bool = False) -> PinholeIntrinsics | None:
    """Pinhole intrinsics from a ``CameraInfo`` (ROS 1 spells its fields K/D/R/P, ROS 2 k/d/r/p).

    ``K`` describes the raw (distorted) image, ``P`` the rectified one, so a rectified
    topic (``image_rect…``) uses ``P``. Distortion (``D``) is not applied: the localizer
    looks up one pixel's depth. An uncalibrated camera (zeros) gives None.
    """
    width, height = int(msg.width), int(msg.height)
    if rectified:
        p = _field(msg, "p")
        fx, fy, cx, cy = float(p[0]), float(p[5]), float(p[2]), float(p[6])
    else:
        k = _field(msg, "k")
        fx, fy, cx, cy = float(k[0]), float(k[4]), float(k[2]), float(k[5])
    if not (fx > 0 and fy > 0 and width > 0 and height > 0):
        return None
    return PinholeIntrinsics(fx, fy, cx, cy, width, height)


def _field(msg: Any, name: str) -> Any:
    value = getattr(msg, name, None)
    return getattr(msg, name.upper()) if value is None else value


class BagReplay:
    """One bag, its colour/depth/camera-info topics and the pairing of colour with depth.

    ``settings`` are the replay's (its topics and ``slop_s``; a ``camera_info_topic`` of
    None is the colour topic's sibling ``camera_info``, if the bag has it). ``label`` is
    how messages name the bag (the path as the workcell wrote it). ``emit`` publishes the
    end-of-replay warning when pairing dropped too much.
    """

    def __init__(
        self,
        path: Path,
        settings: ReplaySource.Settings,
        *,
        label: str | None = None,
        window: Window | None = None,
        emit: Callable[..., Any] | None = None,
    ) -> None:
        self.path = path
        self.label = label or str(path)
        self.settings = settings
        self.window = window or Window()
        self._emit = emit
        self.summary: BagSummary | None = None
        self._origin_ns: int | None = None
        self._pairer: ApproximateTimePairer[Any, Any] | None = None

    # ------------------------------------------------------------------ public

    def check(self) -> BagSummary:
        """Open the bag, check the topics and decode the first colour and depth images."""
        reader = self._open()
        try:
            color, depth, info = self._topics(reader)
            first_color, color_ns = self._first_message(reader, color)
            first_depth, _ = self._first_message(reader, depth)
            rgb = self._decode(first_color, color, "colour")
            depth_mm = self._decode(first_depth, depth, "depth")
            self._check_registered(rgb, depth_mm)
            intrinsics = None
            if info is not None:
                first_info, _ = self._first_message(reader, info)
                intrinsics = self._intrinsics(first_info)
            self._origin_ns = color_ns
            self.summary = BagSummary(
                color_topic=color,
                depth_topic=depth,
                camera_info_topic=info,
                color_messages=reader.topics[color].msgcount,
                depth_messages=reader.topics[depth].msgcount,
                size=(int(rgb.shape[1]), int(rgb.shape[0])),
                intrinsics=intrinsics,
            )
            return self.summary
        finally:
            _close(reader)

    def frames(self) -> Iterator[Frame]:
        """Stream the bag as paired frames, in colour-time order; warn at the end when
        pairing dropped more than 10 % of either stream."""
        summary = self.summary if self.summary is not None else self.check()
        assert self._origin_ns is not None
        pairer: ApproximateTimePairer[Any, Any] = ApproximateTimePairer(
            self.settings.slop_s, max_pending=MAX_PENDING_COLOR
        )
        self._pairer = pairer
        intrinsics = summary.intrinsics
        start, end = self.window.start_s, self.window.end_s
        slop = self.settings.slop_s
        color_index = 0
        past_end: set[str] = set()
        reader = self._open()
        try:
            wanted = {summary.color_topic, summary.depth_topic, summary.camera_info_topic}
            connections = [c for c in reader.connections if c.topic in wanted]
            for connection, received_ns, raw in self._messages(reader, connections):
                msg = self._deserialize(reader, raw, connection)
                topic = connection.topic
                if topic == summary.camera_info_topic:
                    intrinsics = self._intrinsics(msg) or intrinsics
                    continue
                t = (stamp_ns(msg, received_ns) - self._origin_ns) / 1e9
                is_color = topic == summary.color_topic
                if is_color:
                    index = color_index  # the colour stream's own count: gaps are drops
                    color_index += 1
                if end is not None and t > end + slop:
                    past_end.add(topic)
                    if len(past_end) == 2:
                        break  # both streams are past the window: nothing more to pair
                    continue
                if start is not None and t < start - slop:
                    continue
                if is_color:
                    outside = (start is not None and t < start) or (end is not None and t > end)
                    pairs = [] if outside else pairer.push_color(t, (index, msg))
                else:
                    pairs = pairer.push_depth(t, msg)
                for pair in pairs:
                    yield self._frame(pair, intrinsics, summary)
            for pair in pairer.finish():
                yield self._frame(pair, intrinsics, summary)
        finally:
            _close(reader)
        self._warn_if_many_dropped(pairer)

    def first_time(self) -> float:
        """Where the replay's clock starts: 0 (the first colour image), or the window's
        start. Needs no reading of the bag."""
        start = self.window.start_s
        return max(0.0, start) if start is not None else 0.0

    def figures(self) -> dict[str, Any]:
        """Pairing figures for the run's summary (zeros before the replay ran)."""
        pairer = self._pairer
        if pairer is None:
            return {"frames_paired": 0, "color_dropped": 0, "depth_dropped": 0}
        return {
            "frames_paired": pairer.paired,
            "color_dropped": pairer.color_dropped,
            "depth_dropped": pairer.depth_dropped,
        }

    # ------------------------------------------------------------------ opening

    def _open(self) -> Any:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore

        path = self._bag_path()
        store = Stores.ROS2_HUMBLE if path.is_dir() else Stores.ROS1_NOETIC
        try:
            reader = AnyReader([path], default_typestore=get_typestore(store))
            reader.open()
        except Exception as exc:  # rosbags raises many kinds for a damaged bag
            raise ComponentError(f"cannot read bag {self.label}: {_reason(exc)}") from None
        return reader

    def _bag_path(self) -> Path:
        path = self.path
        if not path.exists():
            raise ComponentError(
                f"bag {path} does not exist (relative paths resolve against the workcell "
                "file's folder)"
            )
        storage_file = path.is_file() and path.suffix in (".db3", ".mcap")
        if storage_file and (path.parent / "metadata.yaml").is_file():
            return path.parent  # a ROS 2 bag's storage file: the bag is its folder
        if path.is_dir():
            if not (path / "metadata.yaml").is_file():
                hint = (
                    "; it holds a reachflow recording: use frames: instead of bag:"
                    if (path / "recording.json").is_file()
                    else ""
                )
                raise ComponentError(
                    f"{self.label} is a folder without metadata.yaml, so not a ROS 2 bag{hint}"
                )
            return path
        try:
            with open(path, "rb") as stream:
                head = stream.read(len(ROS1_MAGIC))
        except OSError as exc:
            raise ComponentError(f"cannot read bag {self.label}: {exc.strerror or exc}") from None
        if head != ROS1_MAGIC:
            raise ComponentError(
                f"{self.label} is not a ROS bag: a ROS 1 bag is a .bag file starting with "
                f"{ROS1_MAGIC.strip().decode()!r}, a ROS 2 bag a folder with metadata.yaml"
            )
        if path.suffix != ".bag":
            raise ComponentError(
                f"{self.label} is a ROS 1 bag whose name does not end in .bag; rename it "
                "(rosbags tells ROS 1 from ROS 2 by that suffix)"
            )
        return path

    def _topics(self, reader: Any) -> tuple[str, str, str | None]:
        topics = reader.topics
        if self.settings.color_topic == self.settings.depth_topic:
            raise ComponentError(
                f"color_topic and depth_topic are both {self.settings.color_topic}; "
                "name the colour and the depth image topics"
            )
        color = self._image_topic(topics, self.settings.color_topic, "color_topic")
        depth = self._image_topic(topics, self.settings.depth_topic, "depth_topic")
        info = self.settings.camera_info_topic
        if info is not None:
            self._require(topics, info, "camera_info_topic", (CAMERA_INFO,))
        else:
            sibling = camera_info_sibling(color)
            if sibling in topics and topics[sibling].msgtype == CAMERA_INFO:
                info = sibling
        if info is not None and topics[info].msgcount == 0:
            info = None
        return color, depth, info

    def _image_topic(self, topics: dict[str, Any], name: str, option: str) -> str:
        self._require(topics, name, option, IMAGE_TYPES)
        if topics[name].msgcount == 0:
            raise ComponentError(f"bag {self.label}: topic {name} ({option}) has no messages")
        return name

    def _require(
        self, topics: dict[str, Any], name: str, option: str, types: tuple[str, ...]
    ) -> None:
        expected = " or ".join(types)
        if name not in topics:
            listing = ", ".join(
                f"{topic} ({info.msgtype or 'mixed types'})" for topic, info in topics.items()
            )
            images_only = [t for t, i in topics.items() if i.msgtype in types]
            hint = f"; set {option} to one of {', '.join(images_only)}" if images_only else ""
            raise ComponentError(
                f"bag {self.label} has no topic {name} ({option}); its topics: "
                f"{listing or 'none'}{hint}"
            )
        msgtype = topics[name].msgtype
        if msgtype not in types:
            raise ComponentError(
                f"bag {self.label}: topic {name} ({option}) carries {msgtype or 'mixed types'}; "
                f"expected {expected}"
            )

    # ------------------------------------------------------------------ reading

    def _first_message(self, reader: Any, topic: str) -> tuple[Any, int]:
        connections = [c for c in reader.connections if c.topic == topic]
        stream = self._messages(reader, connections)
        try:
            for connection, received_ns, raw in stream:
                msg = self._deserialize(reader, raw, connection)
                return msg, stamp_ns(msg, received_ns)
        finally:
            stream.close()
        raise ComponentError(f"bag {self.label}: topic {topic} has no messages")

    def _messages(self, reader: Any, connections: list[Any]) -> Iterator[tuple[Any, int, bytes]]:
        try:
            yield from reader.messages(connections=connections)
        except ComponentError:
            raise
        except Exception as exc:
            raise ComponentError(
                f"bag {self.label} is damaged or truncated: {_reason(exc)}"
            ) from None

    def _deserialize(self, reader: Any, raw: bytes, connection: Any) -> Any:
        try:
            return reader.deserialize(raw, connection.msgtype)
        except Exception as exc:
            raise ComponentError(
                f"bag {self.label}: a {connection.msgtype} message on {connection.topic} "
                f"cannot be read: {_reason(exc)}"
            ) from None

    def _decode(self, msg: Any, topic: str, role: str) -> np.ndarray:
        msgtype = _msgtype(msg)
        try:
            if role == "colour":
                if msgtype == COMPRESSED:
                    return images.color_from_compressed(msg)
                return images.color_from_image(msg)
            if msgtype == COMPRESSED:
                return images.depth_from_compressed(msg)
            return images.depth_from_image(msg)
        except images.ImageError as exc:
            raise ComponentError(f"bag {self.label}: {role} topic {topic}: {exc}") from None

    def _check_registered(self, rgb: np.ndarray, depth_mm: np.ndarray) -> None:
        if rgb.shape[:2] != depth_mm.shape:
            raise ComponentError(
                f"bag {self.label}: depth images ({self.settings.depth_topic}) are "
                f"{depth_mm.shape[1]}x{depth_mm.shape[0]} but colour images "
                f"({self.settings.color_topic}) are {rgb.shape[1]}x{rgb.shape[0]}; depth must "
                "be registered to colour (e.g. /camera/depth_registered/image_raw)"
            )

    def _intrinsics(self, msg: Any) -> PinholeIntrinsics | None:
        rectified = "rect" in self.settings.color_topic.rsplit("/", 1)[-1]
        try:
            return intrinsics_from_camera_info(msg, rectified=rectified)
        except (AttributeError, IndexError, TypeError, ValueError):
            return None

    def _frame(self, pair: Pair[Any, Any], intrinsics: Any, summary: BagSummary) -> Frame:
        color_index, color_msg = pair.color
        depth_msg = pair.depth
        rgb = self._decode(color_msg, summary.color_topic, "colour")
        depth = self._decode(depth_msg, summary.depth_topic, "depth")
        self._check_registered(rgb, depth)
        return Frame(pair.t, rgb, depth, intrinsics, color_index)

    def _warn_if_many_dropped(self, pairer: ApproximateTimePairer[Any, Any]) -> None:
        colors, depths = pairer.colors_seen, pairer.depths_seen
        color_share = pairer.color_dropped / colors if colors else 0.0
        depth_share = pairer.depth_dropped / depths if depths else 0.0
        if self._emit is None or max(color_share, depth_share) <= DROP_WARNING_SHARE:
            return
        self._emit(
            "warning",
            message=(
                f"bag {self.label}: pairing colour with depth within slop_s="
                f"{self.settings.slop_s:g} s dropped {pairer.color_dropped} of {colors} colour "
                f"images ({color_share:.0%}) and {pairer.depth_dropped} of {depths} depth "
                f"images ({depth_share:.0%}); check the bag for missing images, or raise slop_s "
                "if the streams are offset by more than it"
            ),
        )


def _msgtype(msg: Any) -> str:
    """The rosbags message type of a deserialised message (its ``__msgtype__``)."""
    return str(getattr(msg, "__msgtype__", IMAGE))


def _close(reader: Any) -> None:
    # Closing a reader that failed half-way must not hide the real error.
    with contextlib.suppress(Exception):
        reader.close()


def _reason(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return text.splitlines()[0]
