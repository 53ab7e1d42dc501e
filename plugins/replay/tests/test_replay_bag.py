"""``replay`` of ROS bags: real ROS 1 and ROS 2 bags written with rosbags' own writers."""

from __future__ import annotations

import struct
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
from reachflow_replay import ReplaySource
from replay_rgbd_support import (
    CAMERA_INFO,
    COLOR_TOPIC,
    DEPTH_TOPIC,
    INFO_TOPIC,
    PERIOD_NS,
    T0_NS,
    H,
    Message,
    Messages,
    W,
    depth_plane,
    gradient_rgb,
    make_source,
    replay,
    rgbd_stream,
    write_bag,
)

from reachflow.components import ComponentError

BAGS = ["ros1", "ros2-sqlite3", "ros2-mcap"]


def bag_path(folder: Path, kind: str) -> Path:
    return folder / ("session.bag" if kind == "ros1" else "session")


def make_bag(folder: Path, kind: str, count: int = 6, **stream: Any) -> Path:
    ros, _, storage = kind.partition("-")
    messages = rgbd_stream(ros, count, **stream)
    return write_bag(bag_path(folder, kind), ros, messages, storage=storage or "sqlite3")


def open_error(folder: Path, **options: Any) -> str:
    source, _ = make_source(folder, **options)
    with pytest.raises(ComponentError) as info:
        source.open()
    source.close()
    return str(info.value)


# --------------------------------------------------------------------------- ROS 1 and 2


@pytest.mark.parametrize("kind", BAGS)
def test_frames_carry_the_recorded_pixels_times_and_intrinsics(tmp_path: Path, kind: str) -> None:
    bag = make_bag(tmp_path, kind, count=6)
    frames, source, events = replay(tmp_path, bag=bag.name)
    assert len(frames) == 6
    for i, frame in enumerate(frames):
        assert np.array_equal(frame.rgb, gradient_rgb(i))
        assert frame.rgb.dtype == np.uint8 and frame.depth_mm.dtype == np.uint16
        assert np.array_equal(frame.depth_mm, depth_plane(i))
        # Stamps start at an epoch time; frame times count from the first colour image.
        assert frame.t == pytest.approx(i * PERIOD_NS / 1e9, abs=1e-9)
        assert frame.seq == i
        assert frame.size == (W, H)
    # CameraInfo: K in ROS 1, k in ROS 2; fx=fy=30, cx=15.5, cy=11.5.
    k = frames[0].intrinsics
    assert k is not None
    assert (k.fx, k.fy, k.cx, k.cy, k.width, k.height) == (30.0, 30.0, 15.5, 11.5, W, H)
    assert source.figures() == {"frames_paired": 6, "color_dropped": 0, "depth_dropped": 0}
    assert events == []


def test_a_ros2_storage_file_names_its_bag(tmp_path: Path) -> None:
    bag = make_bag(tmp_path, "ros2-sqlite3", count=2)
    (db3,) = bag.glob("*.db3")
    frames, _, _ = replay(tmp_path, bag=str(db3.relative_to(tmp_path)))
    assert len(frames) == 2


def test_replay_produces_frames_for_bag_and_recording_options() -> None:
    assert ReplaySource.produces_for({"bag": "s.bag"}) == "frames"
    assert ReplaySource.produces_for({"frames": "rec"}) == "frames"
    assert ReplaySource.produces_for({"positions": "s.csv"}) == "positions"


def test_clock_starts_at_zero_before_open(tmp_path: Path) -> None:
    source, _ = make_source(tmp_path, bag="not-read-yet.bag")
    assert source.make_clock().now() == 0.0
    source, _ = make_source(tmp_path, bag="not-read-yet.bag", start_s=2.5)
    assert source.make_clock().now() == 2.5


def test_samples_of_a_bag_replay_is_an_error(tmp_path: Path) -> None:
    source, _ = make_source(tmp_path, bag="s.bag")
    with pytest.raises(ComponentError, match="pose_model"):
        source.samples()


# --------------------------------------------------------------------------- times


def test_header_stamps_win_over_receive_times(tmp_path: Path) -> None:
    # Colour is received 45 ms after its stamp, depth 5-35 ms after its own (stamped 5 ms
    # after colour): by receive time the nearest depth to colour i is often depth i + 1;
    # by header stamp every frame pairs with its own depth image (depth_plane(i) belongs
    # to gradient_rgb(i)).
    rng = np.random.default_rng(7)
    messages = rgbd_stream("ros2", 20, camera_info=False, depth_latency_ns=0)
    shifted = [
        m._replace(
            received_ns=m.received_ns
            + (44_000_000 if m.topic == COLOR_TOPIC else int(rng.integers(0, 30_000_000)))
        )
        for m in messages
    ]
    bag = write_bag(tmp_path / "s", "ros2", sorted(shifted, key=lambda m: m.received_ns))
    frames, source, _ = replay(tmp_path, bag=bag.name)
    assert source.figures()["frames_paired"] == 20
    for i, frame in enumerate(frames):
        assert np.array_equal(frame.depth_mm, depth_plane(i))
        assert frame.t == pytest.approx(i * PERIOD_NS / 1e9, abs=1e-9)


def test_receive_time_is_used_where_the_stamp_is_zero(tmp_path: Path) -> None:
    build = Messages("ros1")
    messages = []
    for i in range(4):
        at = T0_NS + i * 50_000_000  # 20 Hz by receive time, depth 4 ms after colour
        messages.append(
            Message(
                COLOR_TOPIC, "sensor_msgs/msg/Image", at, build.image(0, gradient_rgb(i), "rgb8")
            )
        )
        messages.append(
            Message(
                DEPTH_TOPIC,
                "sensor_msgs/msg/Image",
                at + 4_000_000,
                build.image(0, depth_plane(i), "16UC1"),
            )
        )
    bag = write_bag(tmp_path / "s.bag", "ros1", messages)
    frames, source, _ = replay(tmp_path, bag=bag.name)
    assert [round(f.t, 6) for f in frames] == [0.0, 0.05, 0.1, 0.15]
    assert source.figures()["frames_paired"] == 4


def test_start_and_end_keep_frames_inside_the_window(tmp_path: Path) -> None:
    bag = make_bag(tmp_path, "ros2-sqlite3", count=30)
    # t_i = i × 33.333333 ms: i = 10 (0.333 s) .. 18 (0.600 s) lie in [0.31, 0.61].
    frames, _, _ = replay(tmp_path, bag=bag.name, start_s=0.31, end_s=0.61)
    assert [f.seq for f in frames] == list(range(10, 19))
    assert np.array_equal(frames[0].rgb, gradient_rgb(10))


# --------------------------------------------------------------------------- pairing


@pytest.mark.parametrize("kind", ["ros1", "ros2-sqlite3"])
def test_jittered_depth_outside_slop_is_dropped_and_reported(tmp_path: Path, kind: str) -> None:
    # Depth is 5 ms after colour, but 15 ms after it for k % 5 == 2 (k = 2, 7, ..., 27: six
    # frames); slop 10 ms, and the next colour is 33.3 - 15 = 18.3 ms away: those six
    # colours and six depths cannot pair. Depth 10 is missing: colour 10 has nothing
    # within slop either. Paired 30 - 7 = 23; colour dropped 7; depth dropped 6 of 29.
    offsets = {k: 10_000_000 for k in range(30) if k % 5 == 2}
    bag = make_bag(tmp_path, kind, count=30, depth_offsets_ns=offsets, missing_depth=[10])
    frames, source, events = replay(tmp_path, bag=bag.name, slop_s=0.01)
    assert source.figures() == {"frames_paired": 23, "color_dropped": 7, "depth_dropped": 6}
    dropped = {2, 7, 10, 12, 17, 22, 27}
    assert [f.seq for f in frames] == [k for k in range(30) if k not in dropped]
    for frame in frames:
        assert np.array_equal(frame.depth_mm, depth_plane(frame.seq))
    # 7 of 30 colour images (23 %) is over the 10 % that earns a warning at the end.
    assert [e for e, _ in events] == ["warning"]
    message = events[0][1]["message"]
    assert "dropped 7 of 30 colour images (23%)" in message
    assert "6 of 29 depth images (21%)" in message
    assert "slop_s=0.01" in message


def test_a_few_missing_depth_images_pair_the_rest_without_a_warning(tmp_path: Path) -> None:
    # Two depth images of 30 missing, default slop 20 ms: their colours find nothing
    # within 20 ms (the neighbours' depths are 28 and 38 ms away); 2/30 = 7 % is no warning.
    bag = make_bag(tmp_path, "ros2-sqlite3", count=30, missing_depth=[4, 20])
    _, source, events = replay(tmp_path, bag=bag.name)
    assert source.figures() == {"frames_paired": 28, "color_dropped": 2, "depth_dropped": 0}
    assert events == []


def test_an_unfinished_replay_warns_about_nothing(tmp_path: Path) -> None:
    bag = make_bag(tmp_path, "ros2-sqlite3", count=10, missing_depth=range(0, 10, 2))
    source, events = make_source(tmp_path, bag=bag.name)
    source.open()
    stream = source.frames()
    next(stream)
    source.close()
    assert events == []


# --------------------------------------------------------------------------- CameraInfo


def test_rectified_topics_take_p_and_raw_topics_take_k(tmp_path: Path) -> None:
    build = Messages("ros1")
    rect = "/camera/rgb/image_rect_color"
    messages = [
        Message(
            INFO_TOPIC,
            CAMERA_INFO,
            T0_NS,
            build.camera_info(T0_NS, 30.0, 30.0, 15.5, 11.5, p_scale=0.5),
        )
    ]
    for i in range(2):
        stamp = T0_NS + i * PERIOD_NS
        for topic in (rect, COLOR_TOPIC):
            messages.append(
                Message(
                    topic,
                    "sensor_msgs/msg/Image",
                    stamp + 1,
                    build.image(stamp, gradient_rgb(i), "rgb8"),
                )
            )
        messages.append(
            Message(
                DEPTH_TOPIC,
                "sensor_msgs/msg/Image",
                stamp + 2,
                build.image(stamp, depth_plane(i), "16UC1"),
            )
        )
    bag = write_bag(tmp_path / "s.bag", "ros1", messages)
    rectified, _, _ = replay(tmp_path, bag=bag.name, color_topic=rect)
    raw, _, _ = replay(tmp_path, bag=bag.name)
    assert (rectified[0].intrinsics.fx, rectified[0].intrinsics.cx) == (15.0, 7.75)
    assert (raw[0].intrinsics.fx, raw[0].intrinsics.cx) == (30.0, 15.5)


def test_camera_info_topic_can_be_named_and_is_optional(tmp_path: Path) -> None:
    ros = "ros2"
    messages = [
        m._replace(topic="/calib") if m.topic == INFO_TOPIC else m for m in rgbd_stream(ros, 3)
    ]
    bag = write_bag(tmp_path / "s", ros, messages)
    unnamed, _, _ = replay(tmp_path, bag=bag.name)  # no sibling camera_info: no intrinsics
    assert unnamed[0].intrinsics is None
    named, _, _ = replay(tmp_path, bag=bag.name, camera_info_topic="/calib")
    assert named[0].intrinsics is not None and named[0].intrinsics.fy == 30.0


# --------------------------------------------------------------------------- encodings


def bayer(rgb: np.ndarray, pattern: str) -> np.ndarray:
    """The mosaic a Bayer sensor with ``pattern`` (ROS naming: row 0 then row 1) records."""
    channel = {"r": 0, "g": 1, "b": 2}
    mosaic = np.zeros(rgb.shape[:2], dtype=rgb.dtype)
    for (dy, dx), letter in zip([(0, 0), (0, 1), (1, 0), (1, 1)], pattern, strict=True):
        mosaic[dy::2, dx::2] = rgb[dy::2, dx::2, channel[letter]]
    return mosaic


def bayer_message(pattern: str) -> Any:
    return lambda b, ns: b.image(ns, bayer(SOLID, pattern), f"bayer_{pattern}8")


SOLID = np.zeros((H, W, 3), dtype=np.uint8)
SOLID[...] = (200, 100, 30)
GRADIENT = gradient_rgb(0)
GRAY = GRADIENT[..., 0]


def with_alpha(rgb: np.ndarray) -> np.ndarray:
    return np.concatenate([rgb, np.full((H, W, 1), 77, dtype=np.uint8)], axis=2)


COLOR_CASES: dict[str, tuple[Any, np.ndarray, int]] = {
    # name: (Messages -> message at stamp, expected RGB, largest allowed error)
    "rgb8": (lambda b, ns: b.image(ns, GRADIENT, "rgb8"), GRADIENT, 0),
    "bgr8": (lambda b, ns: b.image(ns, GRADIENT[..., ::-1], "bgr8"), GRADIENT, 0),
    "rgba8": (lambda b, ns: b.image(ns, with_alpha(GRADIENT), "rgba8"), GRADIENT, 0),
    "bgra8": (lambda b, ns: b.image(ns, with_alpha(GRADIENT[..., ::-1]), "bgra8"), GRADIENT, 0),
    "mono8": (lambda b, ns: b.image(ns, GRAY, "mono8"), np.stack([GRAY] * 3, axis=2), 0),
    "mono16": (
        lambda b, ns: b.image(ns, GRAY.astype(np.uint16) * 256 + 255, "mono16"),
        np.stack([GRAY] * 3, axis=2),
        0,
    ),
    "rgb8-padded": (lambda b, ns: b.image(ns, GRADIENT, "rgb8", pad=5), GRADIENT, 0),
    **{f"bayer_{p}8": (bayer_message(p), SOLID, 1) for p in ("rggb", "bggr", "gbrg", "grbg")},
    "bayer_rggb16": (
        lambda b, ns: b.image(ns, bayer(SOLID.astype(np.uint16) * 257, "rggb"), "bayer_rggb16"),
        SOLID,
        1,
    ),
    "png bgr8": (
        lambda b, ns: b.compressed(ns, "rgb8; png compressed bgr8", png(GRADIENT[..., ::-1])),
        GRADIENT,
        0,
    ),
    "png rgb8": (
        lambda b, ns: b.compressed(ns, "rgb8; png compressed rgb8", png(GRADIENT)),
        GRADIENT,
        0,
    ),
    "jpeg": (lambda b, ns: b.compressed(ns, "jpeg", jpeg(SOLID[..., ::-1])), SOLID, 3),
}


def png(image: np.ndarray) -> bytes:
    ok, data = cv2.imencode(".png", np.ascontiguousarray(image))
    assert ok
    return data.tobytes()


def jpeg(image: np.ndarray) -> bytes:
    ok, data = cv2.imencode(".jpg", np.ascontiguousarray(image), [cv2.IMWRITE_JPEG_QUALITY, 100])
    assert ok
    return data.tobytes()


def one_frame(tmp_path: Path, ros: str, *, color: Any = None, depth: Any = None) -> Any:
    messages = rgbd_stream(
        ros,
        1,
        color=(lambda b, i, ns: color(b, ns)) if color else None,
        depth=(lambda b, i, ns: depth(b, ns)) if depth else None,
    )
    # ROS 2 as mcap: the storage does not change decoding, and sqlite3 writes are slow.
    bag = write_bag(tmp_path / ("s.bag" if ros == "ros1" else "s"), ros, messages, storage="mcap")
    frames, _, _ = replay(tmp_path, bag=bag.name)
    assert len(frames) == 1
    return frames[0]


@pytest.mark.parametrize("ros", ["ros1", "ros2"])
@pytest.mark.parametrize("case", list(COLOR_CASES))
def test_colour_encodings_become_rgb(tmp_path: Path, ros: str, case: str) -> None:
    build, expected, tolerance = COLOR_CASES[case]
    frame = one_frame(tmp_path, ros, color=build)
    assert frame.rgb.shape == (H, W, 3) and frame.rgb.dtype == np.uint8
    inner = (slice(2, -2), slice(2, -2))  # demosaicing guesses at the border
    error = np.abs(frame.rgb[inner].astype(int) - expected[inner].astype(int)).max()
    assert error <= tolerance
    if tolerance == 0:
        assert np.array_equal(frame.rgb, expected)


PLANE = depth_plane(0)
PLANE_M = np.where(PLANE > 0, PLANE / 1000.0, np.nan).astype(np.float32)


def compressed_depth_header(a: float = 0.0, b: float = 0.0) -> bytes:
    return struct.pack("<iff", 0, a, b)


def inverse_depth_png(metres: np.ndarray) -> tuple[bytes, float, float]:
    """compressed_depth_image_transport's 32FC1 encoding (quantisation 100, max 10 m)."""
    quant_a = 100.0 * (100.0 + 1.0)
    quant_b = 1.0 - quant_a / 10.0
    with np.errstate(invalid="ignore", divide="ignore"):
        inverse = np.where(np.isfinite(metres), quant_a / metres + quant_b, 0)
    return png(inverse.astype(np.uint16)), quant_a, quant_b


def _inverse_depth_message(b: Messages, ns: int) -> Any:
    data, quant_a, quant_b = inverse_depth_png(PLANE_M)
    return b.compressed(
        ns, "32FC1; compressedDepth png", compressed_depth_header(quant_a, quant_b) + data
    )


DEPTH_CASES: dict[str, tuple[Any, int]] = {
    # name: (Messages -> message at stamp, largest allowed error in mm)
    "16UC1": (lambda b, ns: b.image(ns, PLANE, "16UC1"), 0),
    "mono16": (lambda b, ns: b.image(ns, PLANE, "mono16"), 0),
    "16UC1 big-endian padded": (
        lambda b, ns: b.image(ns, PLANE, "16UC1", pad=4, bigendian=True),
        0,
    ),
    "32FC1": (lambda b, ns: b.image(ns, PLANE_M, "32FC1"), 0),
    "32FC1 big-endian": (lambda b, ns: b.image(ns, PLANE_M, "32FC1", bigendian=True), 0),
    "png 16-bit": (lambda b, ns: b.compressed(ns, "16UC1; png compressed", png(PLANE)), 0),
    "compressedDepth 16UC1": (
        lambda b, ns: b.compressed(
            ns, "16UC1; compressedDepth png", compressed_depth_header() + png(PLANE)
        ),
        0,
    ),
    # Quantised inverse depth: one step is depth²/A = 1.2 m²/10100 ≈ 0.14 mm at most here.
    "compressedDepth 32FC1": (_inverse_depth_message, 1),
}


@pytest.mark.parametrize("ros", ["ros1", "ros2"])
@pytest.mark.parametrize("case", list(DEPTH_CASES))
def test_depth_encodings_become_millimetres(tmp_path: Path, ros: str, case: str) -> None:
    build, tolerance = DEPTH_CASES[case]
    frame = one_frame(tmp_path, ros, depth=build)
    assert frame.depth_mm.dtype == np.uint16 and frame.depth_mm.shape == (H, W)
    assert np.all(frame.depth_mm[PLANE == 0] == 0)  # no reading stays no reading
    error = np.abs(frame.depth_mm.astype(int) - PLANE.astype(int)).max()
    assert error <= tolerance


def test_metres_that_are_nan_inf_or_not_positive_are_no_reading(tmp_path: Path) -> None:
    metres = PLANE_M.copy()
    metres[0, 0], metres[0, 1], metres[0, 2] = np.inf, -1.0, 0.0
    frame = one_frame(tmp_path, "ros2", depth=lambda b, ns: b.image(ns, metres, "32FC1"))
    assert list(frame.depth_mm[0, :3]) == [0, 0, 0]
    assert frame.depth_mm[0, 5] == PLANE[0, 5]


# --------------------------------------------------------------------------- bad input


def test_a_missing_topic_lists_the_topics_the_bag_has(tmp_path: Path) -> None:
    messages = [
        m._replace(topic="/kinect/rgb") if m.topic == COLOR_TOPIC else m
        for m in rgbd_stream("ros1", 2)
    ]
    write_bag(tmp_path / "s.bag", "ros1", messages)
    message = open_error(tmp_path, bag="s.bag")
    assert message.startswith("bag s.bag has no topic /camera/rgb/image_color (color_topic); ")
    assert "/kinect/rgb (sensor_msgs/msg/Image)" in message
    assert f"{DEPTH_TOPIC} (sensor_msgs/msg/Image)" in message
    assert f"{INFO_TOPIC} (sensor_msgs/msg/CameraInfo)" in message
    assert "set color_topic to one of" in message


def test_a_topic_of_the_wrong_type_is_named(tmp_path: Path) -> None:
    make_bag(tmp_path, "ros2-sqlite3", count=2)
    message = open_error(tmp_path, bag="session", depth_topic=INFO_TOPIC)
    assert "carries sensor_msgs/msg/CameraInfo; expected sensor_msgs/msg/Image or" in message


def test_colour_and_depth_must_be_two_topics(tmp_path: Path) -> None:
    make_bag(tmp_path, "ros2-sqlite3", count=2)
    message = open_error(tmp_path, bag="session", depth_topic=COLOR_TOPIC)
    assert message.startswith(f"color_topic and depth_topic are both {COLOR_TOPIC}")


def test_a_named_camera_info_topic_must_exist(tmp_path: Path) -> None:
    make_bag(tmp_path, "ros2-sqlite3", count=2)
    message = open_error(tmp_path, bag="session", camera_info_topic="/calib")
    assert "has no topic /calib (camera_info_topic)" in message


@pytest.mark.parametrize(
    ("role", "encoding", "supported"),
    [("color", "yuv422", "rgb8, bgr8"), ("depth", "8UC1", "16UC1, mono16, 32FC1")],
)
def test_an_unsupported_encoding_is_named_with_the_supported_ones(
    tmp_path: Path, role: str, encoding: str, supported: str
) -> None:
    raw = lambda b, i, ns: b.image(ns, GRAY if role == "depth" else GRADIENT, encoding)  # noqa: E731
    messages = rgbd_stream("ros2", 2, **{role: raw})
    write_bag(tmp_path / "s", "ros2", messages)
    message = open_error(tmp_path, bag="s")
    topic = COLOR_TOPIC if role == "color" else DEPTH_TOPIC
    assert f"topic {topic}: " in message
    assert f"encoding {encoding!r} is not supported; supported: {supported}" in message


def test_compressed_depth_that_cannot_hold_millimetres_is_refused(tmp_path: Path) -> None:
    lossy = lambda b, i, ns: b.compressed(ns, "jpeg", jpeg(GRAY))  # noqa: E731
    write_bag(tmp_path / "s", "ros2", rgbd_stream("ros2", 1, depth=lossy))
    message = open_error(tmp_path, bag="s")
    assert "compressed depth encoding 'jpeg' is not supported" in message
    assert "cannot hold millimetres" in message


def test_rvl_compressed_depth_is_refused_by_name(tmp_path: Path) -> None:
    rvl = lambda b, i, ns: b.compressed(  # noqa: E731
        ns, "16UC1; compressedDepth rvl", compressed_depth_header() + b"\x01\x02\x03\x04" * 50
    )
    write_bag(tmp_path / "s", "ros2", rgbd_stream("ros2", 1, depth=rvl))
    message = open_error(tmp_path, bag="s")
    assert "payload is RVL, which is not supported" in message
    assert "16UC1; compressedDepth png" in message


def test_depth_of_another_size_than_colour_is_refused(tmp_path: Path) -> None:
    small = lambda b, i, ns: b.image(ns, PLANE[::2, ::2], "16UC1")  # noqa: E731
    write_bag(tmp_path / "s.bag", "ros1", rgbd_stream("ros1", 2, depth=small))
    message = open_error(tmp_path, bag="s.bag")
    assert f"depth images ({DEPTH_TOPIC}) are 16x12 but colour images" in message
    assert f"are {W}x{H}; depth must be registered to colour" in message


def test_a_missing_bag(tmp_path: Path) -> None:
    message = open_error(tmp_path, bag="gone.bag")
    assert message.startswith(f"bag {tmp_path / 'gone.bag'} does not exist")


def test_a_file_that_is_not_a_bag(tmp_path: Path) -> None:
    (tmp_path / "notes.bag").write_text("t,x,y,z\n0,0,0,0\n")
    message = open_error(tmp_path, bag="notes.bag")
    assert message.startswith("notes.bag is not a ROS bag: a ROS 1 bag is a .bag file")


def test_a_folder_that_is_not_a_bag(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    assert "folder without metadata.yaml, so not a ROS 2 bag" in open_error(tmp_path, bag="empty")
    (tmp_path / "rec").mkdir()
    (tmp_path / "rec" / "recording.json").write_text("{}")
    assert "use frames: instead of bag:" in open_error(tmp_path, bag="rec")


def test_a_ros1_bag_without_the_bag_suffix_is_told_to_rename(tmp_path: Path) -> None:
    make_bag(tmp_path, "ros1", count=1).rename(tmp_path / "session.ros1")
    assert "rename it" in open_error(tmp_path, bag="session.ros1")


def test_a_truncated_bag_fails_with_its_name(tmp_path: Path) -> None:
    bag = make_bag(tmp_path, "ros1", count=6)
    data = bag.read_bytes()
    bag.write_bytes(data[: len(data) // 2])
    source, _ = make_source(tmp_path, bag=bag.name)
    with pytest.raises(ComponentError, match=r"session\.bag"):
        source.open()
        list(source.frames())
    source.close()


def test_bag_options_are_refused_without_a_bag(tmp_path: Path) -> None:
    with pytest.raises(ComponentError) as info:
        make_source(tmp_path, positions="s.csv", slop_s=0.05)
    assert str(info.value) == (
        "slop_s: 'slop_s' is not a valid name; expected an option of bag: replays only "
        "(color_topic, depth_topic, camera_info_topic, slop_s); remove it here"
    )
