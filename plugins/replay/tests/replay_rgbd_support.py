"""Real ROS bags and reachflow recordings made from synthetic frames whose values are known.

Bags are written with rosbags' own writers (``rosbags.rosbag1.Writer``,
``rosbags.rosbag2.Writer``) and messages serialised with its typestores, so the tests read
exactly what a ROS 1 Noetic or ROS 2 Humble recorder would have written. Images are tiny
(32×24) to keep every test fast.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from reachflow_replay import ReplaySource
from rosbags.typesys import Stores, get_typestore

from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext
from reachflow.workcell.model import ComponentConfig, Workcell

W, H = 32, 24
T0_NS = 1_700_000_000 * 10**9
"""Stamps start at a realistic epoch time; frame times must still start at 0."""
PERIOD_NS = 33_333_333
"""30 Hz."""
IMAGE = "sensor_msgs/msg/Image"
COMPRESSED = "sensor_msgs/msg/CompressedImage"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
COLOR_TOPIC = "/camera/rgb/image_color"
DEPTH_TOPIC = "/camera/depth_registered/image_raw"
INFO_TOPIC = "/camera/rgb/camera_info"

TYPESTORES = {"ros1": get_typestore(Stores.ROS1_NOETIC), "ros2": get_typestore(Stores.ROS2_HUMBLE)}


def gradient_rgb(i: int = 0) -> np.ndarray:
    """Red rises along x, green along y, blue with the frame number: every pixel differs."""
    rgb = np.zeros((H, W, 3), dtype=np.uint8)
    rgb[..., 0] = (np.arange(W) * 8)[None, :]
    rgb[..., 1] = (np.arange(H) * 10)[:, None]
    rgb[..., 2] = (i * 7) % 256
    return rgb


def depth_plane(i: int = 0) -> np.ndarray:
    """A tilted plane in millimetres (1000 + 3x + 5y + i), with a hole of no reading."""
    ys, xs = np.mgrid[0:H, 0:W]
    depth = (1000 + 3 * xs + 5 * ys + i).astype(np.uint16)
    depth[2:4, 2:5] = 0
    return depth


class Message(NamedTuple):
    topic: str
    msgtype: str
    received_ns: int
    msg: Any


class Messages:
    """Builds messages for one ROS version's typestore."""

    def __init__(self, ros: str) -> None:
        self.ros = ros
        self.store = TYPESTORES[ros]
        self.types = self.store.types

    def header(self, stamp_ns: int, frame_id: str = "camera_rgb_optical_frame") -> Any:
        header_type = self.types["std_msgs/msg/Header"]
        stamp = self.types["builtin_interfaces/msg/Time"](
            sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9
        )
        if self.ros == "ros1":
            return header_type(seq=0, stamp=stamp, frame_id=frame_id)
        return header_type(stamp=stamp, frame_id=frame_id)

    def image(
        self,
        stamp_ns: int,
        pixels: np.ndarray,
        encoding: str,
        *,
        pad: int = 0,
        bigendian: bool = False,
    ) -> Any:
        """A ``sensor_msgs/Image`` of ``pixels`` (H, W[, C]), rows padded by ``pad`` bytes."""
        pixels = np.ascontiguousarray(pixels)
        if bigendian and pixels.dtype.itemsize > 1:
            pixels = pixels.astype(pixels.dtype.newbyteorder(">"))
        height, width = pixels.shape[:2]
        row = pixels.reshape(height, -1).view(np.uint8).reshape(height, -1)
        rows = np.concatenate([row, np.full((height, pad), 0xAB, dtype=np.uint8)], axis=1)
        return self.types[IMAGE](
            header=self.header(stamp_ns),
            height=height,
            width=width,
            encoding=encoding,
            is_bigendian=int(bigendian),
            step=rows.shape[1],
            data=rows.reshape(-1),
        )

    def compressed(self, stamp_ns: int, fmt: str, data: bytes) -> Any:
        return self.types[COMPRESSED](
            header=self.header(stamp_ns), format=fmt, data=np.frombuffer(data, dtype=np.uint8)
        )

    def camera_info(
        self, stamp_ns: int, fx: float, fy: float, cx: float, cy: float, p_scale: float = 1.0
    ) -> Any:
        """``CameraInfo`` with K = (fx, fy, cx, cy) and P = K × ``p_scale`` (rectified)."""
        k = np.array([fx, 0, cx, 0, fy, cy, 0, 0, 1], dtype=np.float64)
        p = np.array(
            [fx * p_scale, 0, cx * p_scale, 0, 0, fy * p_scale, cy * p_scale, 0, 0, 0, 1, 0],
            dtype=np.float64,
        )
        fields = {
            "d": np.zeros(5, dtype=np.float64),
            "k": k,
            "r": np.eye(3).reshape(-1),
            "p": p,
        }
        if self.ros == "ros1":  # ROS 1 spells them in capitals
            fields = {name.upper(): value for name, value in fields.items()}
        roi = self.types["sensor_msgs/msg/RegionOfInterest"](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
        )
        return self.types[CAMERA_INFO](
            header=self.header(stamp_ns),
            height=H,
            width=W,
            distortion_model="plumb_bob",
            binning_x=0,
            binning_y=0,
            roi=roi,
            **fields,
        )


def write_bag(
    path: Path, ros: str, messages: Iterable[Message], *, storage: str = "sqlite3"
) -> Path:
    """Write ``messages`` (in the order given, with their receive times) as a real bag."""
    store = TYPESTORES[ros]
    messages = list(messages)
    if ros == "ros1":
        from rosbags.rosbag1 import Writer

        writer: Any = Writer(path)
        serialize: Callable[[Any, str], bytes] = store.serialize_ros1
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        writer = Writer(path, version=9, storage_plugin=plugin)
        serialize = store.serialize_cdr
    connections: dict[str, Any] = {}
    with writer:
        for m in messages:
            if m.topic not in connections:
                connections[m.topic] = writer.add_connection(m.topic, m.msgtype, typestore=store)
            writer.write(connections[m.topic], m.received_ns, serialize(m.msg, m.msgtype))
    return path


def rgbd_stream(
    ros: str,
    count: int,
    *,
    depth_offsets_ns: dict[int, int] | None = None,
    missing_depth: Iterable[int] = (),
    color: Callable[[Messages, int, int], Any] | None = None,
    depth: Callable[[Messages, int, int], Any] | None = None,
    camera_info: bool = True,
    depth_latency_ns: int = 4_000_000,
) -> list[Message]:
    """``count`` colour images at 30 Hz and a depth image 5 ms after each (plus any
    per-frame offset), in receive order: depth arrives ``depth_latency_ns`` after its stamp.

    By default colour is :func:`gradient_rgb` as rgb8 and depth :func:`depth_plane` as
    16UC1; a camera_info message (fx=fy=30, cx=15.5, cy=11.5) comes first.
    """
    build = Messages(ros)
    color = color or (lambda b, i, ns: b.image(ns, gradient_rgb(i), "rgb8"))
    depth = depth or (lambda b, i, ns: b.image(ns, depth_plane(i), "16UC1"))
    offsets = depth_offsets_ns or {}
    missing = set(missing_depth)
    messages = []
    if camera_info:
        info = build.camera_info(T0_NS, 30.0, 30.0, 15.5, 11.5)
        messages.append(Message(INFO_TOPIC, CAMERA_INFO, T0_NS, info))
    for i in range(count):
        stamp = T0_NS + i * PERIOD_NS
        msg = color(build, i, stamp)
        messages.append(Message(COLOR_TOPIC, _type(msg), stamp + 1_000_000, msg))
        if i not in missing:
            depth_stamp = stamp + 5_000_000 + offsets.get(i, 0)
            msg = depth(build, i, depth_stamp)
            messages.append(Message(DEPTH_TOPIC, _type(msg), depth_stamp + depth_latency_ns, msg))
    messages.sort(key=lambda m: m.received_ns)
    return messages


def _type(msg: Any) -> str:
    return str(msg.__msgtype__)


def make_source(folder: Path, **options: Any) -> tuple[ReplaySource, list[tuple[str, dict]]]:
    """A replay source for a workcell in ``folder``, and the list its events go to."""
    events: list[tuple[str, dict]] = []

    def emit(event_type: str, **fields: Any) -> dict:
        events.append((event_type, fields))
        return {"type": event_type, **fields}

    workcell = Workcell(
        path=folder / "bench.yaml",
        name="bench",
        sensor=ComponentConfig("replay", dict(options), "sensor"),
        areas={},
    )
    context = ComponentContext(
        workcell=workcell, clock=SimulatedClock(), emit=emit, yaml_path="sensor"
    )
    return ReplaySource(options, context), events


def replay(folder: Path, **options: Any) -> tuple[list[Any], ReplaySource, list]:
    """Open a replay, read every frame, close it: (frames, source, events)."""
    source, events = make_source(folder, **options)
    source.open()
    try:
        frames = list(source.frames())
    finally:
        source.close()
    return frames, source, events
