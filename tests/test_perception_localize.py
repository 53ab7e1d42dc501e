"""The localizer on synthetic depth images whose every pixel is known.

Expected points are worked out by hand from the pinhole and FOV equations (sensor frame
x forward, y left, z up), so they do not depend on the code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from reachflow.components import ComponentError
from reachflow.perception.frames import Frame, Keypoint
from reachflow.perception.localize import (
    DEPTH_JUMP,
    NO_DEPTH,
    OK,
    OUT_OF_RANGE,
    OUTSIDE_IMAGE,
    Localizer,
    LocalizerOptions,
    scaled_intrinsics,
)
from reachflow.perception.projection import KINECT_V1, PinholeIntrinsics, SensorPose
from reachflow.workcell.model import ComponentConfig, Workcell

PINHOLE = LocalizerOptions(method="pinhole", fx=525.0, fy=525.0, cx=319.5, cy=239.5)
WINDOW = (slice(235, 246), slice(315, 326))
"""The default 11×11 window around pixel (320, 240): rows 235-245, columns 315-325."""


def flat_frame(depth_mm: int, t: float = 0.0, size: tuple[int, int] = (640, 480),
               intrinsics: PinholeIntrinsics | None = None) -> Frame:
    width, height = size
    depth = np.full((height, width), depth_mm, dtype=np.uint16)
    return Frame(t, np.zeros((height, width, 3), np.uint8), depth, intrinsics)


def with_depth(frame: Frame, depth: np.ndarray, t: float | None = None) -> Frame:
    return Frame(frame.t if t is None else t, frame.rgb, depth, frame.intrinsics)


def workcell(localizer: dict | None, frame: dict | None = None) -> Workcell:
    return Workcell(None, "w", ComponentConfig("x", {}, "sensor"), {}, localizer=localizer,
                    frame=frame)


# ------------------------------------------------------------------ projection


def test_pinhole_point_at_the_principal_point_is_straight_ahead() -> None:
    located = Localizer(PINHOLE).locate(flat_frame(1500), Keypoint(319.5, 239.5, 0.9))
    assert located.reason == OK
    assert located.point == pytest.approx((1.5, 0.0, 0.0), abs=1e-9)
    assert located.depth_m == pytest.approx(1.5)


def test_pinhole_off_centre_pixel() -> None:
    # 105 px right and 52.5 px up of the centre at 1.5 m: y = -105·1.5/525 = -0.3 (right is
    # -y), z = +52.5·1.5/525 = +0.15 (up is +z).
    located = Localizer(PINHOLE).locate(flat_frame(1500), Keypoint(424.5, 187.0, 1.0))
    assert located.point == pytest.approx((1.5, -0.3, 0.15), abs=1e-9)


def test_fov_equations() -> None:
    # Thesis: φh = -θh/2 + θh/W·Px, y = d·tan(-φh); the same for φv and z. Px = W/2 and
    # Py = H/2 are straight ahead.
    localizer = Localizer(LocalizerOptions(method="fov", fov_deg=(57.0, 43.0)))
    assert localizer.locate(flat_frame(2000), Keypoint(320.0, 240.0, 1.0)).point == (
        pytest.approx((2.0, 0.0, 0.0), abs=1e-9)
    )
    located = localizer.locate(flat_frame(2000, t=2.0), Keypoint(480.0, 0.0, 1.0))
    # Px = 480: φh = -28.5 + 57·0.75 = 14.25°; Py = 0: φv = -21.5°.
    assert located.point == pytest.approx(
        (2.0, 2.0 * math.tan(math.radians(-14.25)), 2.0 * math.tan(math.radians(21.5))),
        abs=1e-9,
    )


def test_fov_uses_the_frames_own_size() -> None:
    # A 320×240 frame: Px = 160 is its centre, whatever the Kinect's 640×480 would say.
    localizer = Localizer(LocalizerOptions(method="fov"))
    located = localizer.locate(flat_frame(1000, size=(320, 240)), Keypoint(160.0, 120.0, 1.0))
    assert located.point == pytest.approx((1.0, 0.0, 0.0), abs=1e-9)


def test_sensor_pose_moves_the_point_into_the_workcell_frame() -> None:
    # Yaw 90°: the sensor looks along the workcell's +y; 1.5 m ahead lands at y + 1.5.
    pose = SensorPose((1.0, 2.0, 3.0), (0.0, 0.0, 90.0))
    located = Localizer(PINHOLE, pose).locate(flat_frame(1500), Keypoint(319.5, 239.5, 1.0))
    assert located.point == pytest.approx((1.0, 3.5, 3.0), abs=1e-9)
    # Pitch 30° tilts the forward axis down: 2 m ahead is 2·cos30 forward, 2·sin30 lower.
    pose = SensorPose((0.0, 0.0, 1.0), (0.0, 30.0, 0.0))
    located = Localizer(PINHOLE, pose).locate(flat_frame(2000), Keypoint(319.5, 239.5, 1.0))
    assert located.point == pytest.approx((math.sqrt(3.0), 0.0, 0.0), abs=1e-9)


# ------------------------------------------------------------------ robust depth


def test_median_outvotes_holes_and_speckle() -> None:
    frame = flat_frame(1500)
    depth = frame.depth_mm.copy()
    flat = depth[WINDOW].reshape(-1)
    flat[:40] = 0  # 40 of 121 holes: 81 readings left, above half
    flat[40:70] = 3800  # 30 speckle readings far behind
    depth[WINDOW] = flat.reshape(11, 11)
    located = Localizer(PINHOLE).locate(with_depth(frame, depth), Keypoint(320, 240, 1.0))
    # 81 readings: 51 at 1500, 30 at 3800 → the median (41st) is 1500.
    assert located.reason == OK and located.depth_m == pytest.approx(1.5)


def test_a_window_mostly_without_readings_gives_no_point() -> None:
    frame = flat_frame(1500)
    depth = frame.depth_mm.copy()
    depth[235:246, 315:323] = 0  # 88 of 121 holes: 33 readings, below half (60.5)
    located = Localizer(PINHOLE).locate(with_depth(frame, depth), Keypoint(320, 240, 1.0))
    assert (located.point, located.reason) == (None, NO_DEPTH)


def test_window_size_and_fraction_are_options() -> None:
    frame = flat_frame(1500)
    core_only = frame.depth_mm.copy()
    core_only[WINDOW] = 0
    core_only[239:242, 319:322] = 1500  # readings only in the 3×3 core: 9 of 121
    k = Keypoint(320, 240, 1)
    assert Localizer(PINHOLE).locate(with_depth(frame, core_only), k).reason == NO_DEPTH
    options = LocalizerOptions(window_px=1)  # 3×3: all nine read
    assert Localizer(options).locate(with_depth(frame, core_only), k).reason == OK
    sparse = frame.depth_mm.copy()
    sparse[235:246, 315:323] = 0  # 33 of 121 read: 0.27
    assert Localizer(PINHOLE).locate(with_depth(frame, sparse), k).reason == NO_DEPTH
    options = LocalizerOptions(min_valid_fraction=0.25)
    assert Localizer(options).locate(with_depth(frame, sparse), k).reason == OK


def test_depth_outside_the_sensor_range_is_not_trusted() -> None:
    localizer = Localizer(PINHOLE)
    assert localizer.locate(flat_frame(350), Keypoint(320, 240, 1)).reason == OUT_OF_RANGE
    assert localizer.locate(flat_frame(4600), Keypoint(320, 240, 1)).reason == OUT_OF_RANGE
    assert localizer.locate(flat_frame(400), Keypoint(320, 240, 1)).reason == OK  # inclusive
    wide = Localizer(LocalizerOptions(min_depth_m=0.2, max_depth_m=6.0))
    assert wide.locate(flat_frame(350), Keypoint(320, 240, 1)).reason == OK


def test_mixed_holes_and_out_of_range_readings() -> None:
    # 50 holes and 71 readings, 60 of them too near: enough readings (71 ≥ 60.5) but only
    # 11 in range → out of range, not "no depth".
    frame = flat_frame(1500)
    depth = frame.depth_mm.copy()
    flat = depth[WINDOW].reshape(-1)
    flat[:50], flat[50:110] = 0, 200
    depth[WINDOW] = flat.reshape(11, 11)
    located = Localizer(PINHOLE).locate(with_depth(frame, depth), Keypoint(320, 240, 1))
    assert located.reason == OUT_OF_RANGE


@pytest.mark.parametrize(
    "u, v", [(-0.6, 240), (639.5, 240), (320, -0.6), (320, 479.5), (math.nan, 240),
             (320, math.inf)]
)
def test_keypoints_off_the_image(u: float, v: float) -> None:
    located = Localizer(PINHOLE).locate(flat_frame(1500), Keypoint(u, v, 1.0))
    assert (located.point, located.reason) == (None, OUTSIDE_IMAGE)


def test_window_is_clipped_at_the_border() -> None:
    # Pixel (0, 0): the window is 6×6 = 36 pixels, all reading 1 m.
    located = Localizer(PINHOLE).locate(flat_frame(1000), Keypoint(-0.4, 0.0, 1.0))
    assert located.reason == OK
    assert located.point == pytest.approx((1.0, 319.9 / 525, 239.5 / 525), abs=1e-9)


# ------------------------------------------------------------------ depth jumps


def test_a_jump_to_the_background_is_refused_then_the_track_resumes() -> None:
    localizer = Localizer(PINHOLE)
    k = Keypoint(320, 240, 1.0)
    assert localizer.locate(flat_frame(1500, t=0.0), k).reason == OK
    # One frame later (1/30 s) the allowance is 0.10 + 2.5/30 = 0.183 m: 2.0 m is a jump.
    refused = localizer.locate(flat_frame(2000, t=1 / 30), k)
    assert (refused.point, refused.reason) == (None, DEPTH_JUMP)
    assert refused.depth_m == pytest.approx(2.0)
    # A refused point does not move the track: 1.65 m two frames after the last accepted
    # one is 0.15 m away, within 0.10 + 2.5·2/30 = 0.267 m.
    assert localizer.locate(flat_frame(1650, t=2 / 30), k).reason == OK


def test_a_nearer_jump_is_refused_too() -> None:
    localizer = Localizer(PINHOLE)
    k = Keypoint(320, 240, 1.0)
    localizer.locate(flat_frame(1500, t=0.0), k)
    assert localizer.locate(flat_frame(1200, t=1 / 30), k).reason == DEPTH_JUMP  # 0.3 > 0.183


def test_the_allowed_jump_grows_with_time() -> None:
    localizer = Localizer(PINHOLE)
    k = Keypoint(320, 240, 1.0)
    localizer.locate(flat_frame(1500, t=0.0), k)
    # 0.3 s later: 0.10 + 2.5·0.3 = 0.85 m allowed; 2.2 m is 0.7 m away.
    assert localizer.locate(flat_frame(2200, t=0.3), k).reason == OK
    # 0.2 s after that: 0.6 m allowed, 3.0 m is 0.8 away: refused.
    assert localizer.locate(flat_frame(3000, t=0.5), k).reason == DEPTH_JUMP


def test_after_a_long_gap_any_depth_is_accepted() -> None:
    localizer = Localizer(PINHOLE)
    k = Keypoint(320, 240, 1.0)
    localizer.locate(flat_frame(1000, t=0.0), k)
    # 0.6 s > track_reset_s (0.5): 3.5 m is 2.5 m away, more than 0.10 + 2.5·0.6 = 1.6 m,
    # and accepted because the hand could be anywhere by now.
    assert localizer.locate(flat_frame(3500, t=0.6), k).reason == OK
    assert localizer.locate(flat_frame(1000, t=0.6 + 1 / 30), k).reason == DEPTH_JUMP


def test_time_going_backwards_restarts_the_track() -> None:
    localizer = Localizer(PINHOLE)
    k = Keypoint(320, 240, 1.0)
    localizer.locate(flat_frame(1000, t=10.0), k)
    assert localizer.locate(flat_frame(3000, t=0.0), k).reason == OK


def test_reset_forgets_the_track() -> None:
    localizer = Localizer(PINHOLE)
    k = Keypoint(320, 240, 1.0)
    localizer.locate(flat_frame(1000, t=0.0), k)
    localizer.reset()
    assert localizer.locate(flat_frame(3000, t=0.01), k).reason == OK


def test_jump_check_can_be_loosened() -> None:
    options = LocalizerOptions(max_depth_jump_m=1.5)
    localizer = Localizer(options)
    k = Keypoint(320, 240, 1.0)
    localizer.locate(flat_frame(1000, t=0.0), k)
    assert localizer.locate(flat_frame(2400, t=0.01), k).reason == OK  # 1.4 < 1.5 + 0.025


# ------------------------------------------------------------------ intrinsics


def test_pinhole_falls_back_to_the_sensors_intrinsics() -> None:
    sensor = PinholeIntrinsics(600.0, 600.0, 300.0, 200.0, 640, 480)
    localizer = Localizer(LocalizerOptions(method="pinhole"))
    located = localizer.locate(flat_frame(1200, intrinsics=sensor), Keypoint(360, 170, 1.0))
    # y = -(360-300)·1.2/600 = -0.12; z = -(170-200)·1.2/600 = +0.06.
    assert located.point == pytest.approx((1.2, -0.12, 0.06), abs=1e-9)


def test_the_workcells_intrinsics_win_over_the_sensors() -> None:
    sensor = PinholeIntrinsics(600.0, 600.0, 300.0, 200.0, 640, 480)
    located = Localizer(PINHOLE).locate(
        flat_frame(1050, intrinsics=sensor), Keypoint(319.5 + 50, 239.5, 1.0)
    )
    assert located.point == pytest.approx((1.05, -50 * 1.05 / 525, 0.0), abs=1e-9)


def test_sensor_intrinsics_for_another_image_size_are_scaled() -> None:
    # KINECT_V1 for 640×480 on a 320×240 frame: f = 262.5, c = (319.5+0.5)/2-0.5 = 159.5.
    k = scaled_intrinsics(KINECT_V1, 320, 240)
    assert (k.fx, k.fy, k.cx, k.cy, k.width, k.height) == (262.5, 262.5, 159.5, 119.5, 320, 240)
    localizer = Localizer(LocalizerOptions(method="pinhole"))
    frame = flat_frame(1000, size=(320, 240), intrinsics=KINECT_V1)
    located = localizer.locate(frame, Keypoint(159.5 + 26.25, 119.5, 1.0))
    assert located.point == pytest.approx((1.0, -0.1, 0.0), abs=1e-9)


def test_pinhole_without_any_intrinsics_is_a_configuration_error() -> None:
    localizer = Localizer(LocalizerOptions(method="pinhole"))
    with pytest.raises(ComponentError, match="fx, fy, cx, cy under localizer"):
        localizer.locate(flat_frame(1500), Keypoint(320, 240, 1.0))


# ------------------------------------------------------------------ options and the workcell


def test_from_workcell_defaults_to_the_kinect_fov() -> None:
    localizer = Localizer.from_workcell(workcell(None))
    assert localizer.options == LocalizerOptions()
    assert localizer.options.method == "fov" and localizer.options.fov_deg == (57.0, 43.0)
    assert localizer.pose == SensorPose()


def test_from_workcell_reads_localizer_and_frame() -> None:
    built = Localizer.from_workcell(
        workcell(
            {"method": "pinhole", "fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5,
             "window_px": 3, "max_depth_m": 3.0},
            {"sensor_position": [0.0, 0.0, 1.0], "sensor_rpy_deg": [0.0, 0.0, 180.0]},
        )
    )
    assert built.options.window_px == 3 and built.options.max_depth_m == 3.0
    # Yaw 180°: 2 m ahead of the sensor is at x = -2 in the workcell, 1 m up.
    located = built.locate(flat_frame(2000), Keypoint(319.5, 239.5, 1.0))
    assert located.point == pytest.approx((-2.0, 0.0, 1.0), abs=1e-9)


def test_unknown_option_names_a_close_one() -> None:
    with pytest.raises(ComponentError, match=r"localizer\.window: unknown key 'window'; did you "
                                             r"mean 'window_px'"):
        LocalizerOptions.from_workcell_key({"window": 3})


@pytest.mark.parametrize(
    "spec, key",
    [
        ({"method": "pinhole", "fx": 525, "fy": 525}, "missing key 'cx': fx, fy, cx and cy"),
        ({"window_px": -1}, "window_px"),
        ({"window_px": 2.5}, "window_px"),
        ({"min_valid_fraction": 0}, "min_valid_fraction"),
        ({"min_depth_m": 2.0, "max_depth_m": 1.0}, "min_depth_m"),
        ({"track_reset_s": -1}, "track_reset_s"),
        ({"method": "stereo"}, "method"),
        ({"fov_deg": [57]}, "fov_deg"),
        ({"min_depth_m": "near"}, ""),
    ],
)
def test_bad_options_are_one_line_errors(spec: dict, key: str) -> None:
    with pytest.raises(ComponentError, match=rf"^localizer[.:] ?{key}") as caught:
        LocalizerOptions.from_workcell_key(spec)
    assert "\n" not in str(caught.value)


def test_whole_float_window_is_accepted() -> None:
    assert LocalizerOptions.from_workcell_key({"window_px": 4.0}).window_px == 4
