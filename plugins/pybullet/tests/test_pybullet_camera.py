"""The simulated Kinect: depth and projection against known geometry, and the localizer maths."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import numpy as np
import pytest
from reachflow_pybullet.camera import KinectCamera, opengl_projection

from reachflow.perception.projection import (
    KINECT_V1,
    PinholeIntrinsics,
    pixel_to_point,
    point_to_pixel,
)

pybullet = pytest.importorskip("pybullet")


@pytest.fixture
def client() -> Iterator[int]:
    """An empty headless scene of its own (the global default client is never used)."""
    cid = pybullet.connect(pybullet.DIRECT)
    yield cid
    pybullet.disconnect(physicsClientId=cid)


def add_sphere(client: int, position: Sequence[float], radius: float) -> int:
    shape = pybullet.createVisualShape(
        pybullet.GEOM_SPHERE, radius=radius, rgbaColor=[1, 0, 0, 1], physicsClientId=client
    )
    return pybullet.createMultiBody(
        0, -1, shape, basePosition=list(position), physicsClientId=client
    )


def ray_hit(centre: np.ndarray, radius: float, direction: np.ndarray) -> np.ndarray:
    """Where a ray from the sensor origin first meets the sphere (sensor frame)."""
    u = direction / np.linalg.norm(direction)
    along = float(u @ centre)
    across2 = float(centre @ centre) - along * along
    return u * (along - math.sqrt(radius * radius - across2))


def test_projection_from_intrinsics_equals_pybullets_fov_projection() -> None:
    ours = opengl_projection(PinholeIntrinsics.from_vertical_fov(640, 480, 43.0), 0.05, 4.5)
    theirs = pybullet.computeProjectionMatrixFOV(43.0, 640 / 480, 0.05, 4.5)
    assert np.allclose(ours, theirs, atol=1e-6)


def test_vertical_fov_intrinsics() -> None:
    k = PinholeIntrinsics.from_vertical_fov(640, 480, 43.0)
    # 240 / tan(21.5°) = 240 / 0.39391 = 609.28; square pixels; centre of a 640×480 image.
    assert k.fx == pytest.approx(609.28, abs=0.01) and k.fy == k.fx
    assert (k.cx, k.cy) == (319.5, 239.5)
    assert k.fov_deg()[0] == pytest.approx(55.4, abs=0.1)
    assert KINECT_V1.fov_deg() == pytest.approx((62.7, 49.1), abs=0.1)


@pytest.mark.parametrize("distance", [1.0, 1.5, 2.0])
def test_sphere_depth_and_back_projection_within_a_centimetre(client: int, distance: float) -> None:
    camera = KinectCamera(client, [0.2, -0.1, 1.0], [0.0, 6.0, 10.0])
    radius = 0.06
    centre = np.array([distance, 0.15, -0.08])  # sensor frame, off the optical axis
    add_sphere(client, camera.sensor_to_workcell(centre), radius)
    frame = camera.capture(t=12.5)

    assert frame.t == 12.5
    assert frame.rgb.shape == (480, 640, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth_mm.shape == (480, 640) and frame.depth_mm.dtype == np.uint16
    px, py = point_to_pixel(centre, camera.intrinsics)
    col, row = round(px), round(py)
    assert frame.rgb[row, col, 0] > 150 > frame.rgb[row, col, 1]  # the red sphere

    depth_m = frame.depth_mm[row, col] / 1000.0
    pixel_ray = pixel_to_point(col, row, 1.0, "pinhole", intrinsics=camera.intrinsics)
    surface = ray_hit(centre, radius, pixel_ray)
    assert depth_m == pytest.approx(surface[0], abs=0.01)  # z-depth, not ray length
    point = pixel_to_point(col, row, depth_m, "pinhole", intrinsics=camera.intrinsics)
    assert np.linalg.norm(point - surface) < 0.01


def test_every_valid_pixel_lies_on_the_object_and_background_is_zero(client: int) -> None:
    camera = KinectCamera(client, [0.0, 0.0, 1.0], [0.0, 0.0, 0.0])
    centre, radius = np.array([1.5, -0.2, 0.1]), 0.08
    add_sphere(client, camera.sensor_to_workcell(centre), radius)
    depth = camera.capture().depth_mm

    rows, cols = np.nonzero(depth)
    # The silhouette of an 8 cm sphere at 1.5 m: about π·(609·0.08/1.5)² ≈ 3300 pixels.
    assert 2500 < rows.size < 4200
    assert depth[0, 0] == depth[-1, -1] == 0
    for row, col in zip(rows, cols, strict=True):
        point = pixel_to_point(col, row, depth[row, col] / 1000.0, "pinhole",
                               intrinsics=camera.intrinsics)
        assert abs(np.linalg.norm(point - centre) - radius) < 0.01


def test_beyond_max_range_and_nearer_than_min_range_is_invalid(client: int) -> None:
    camera = KinectCamera(client, [0.0, 0.0, 1.0], max_range_m=4.0, min_range_m=0.4)
    add_sphere(client, [4.3, 0.0, 1.0], 0.1)  # surface at 4.2 m
    add_sphere(client, [0.3, 0.0, 1.25], 0.05)  # surface at 0.25 m, above the axis
    assert not camera.capture().depth_mm.any()


def test_sensor_pose_follows_the_frame_key(client: int) -> None:
    """Pitch tilts the view down, yaw turns it left: an object on the axis lands mid-image."""
    tilted = KinectCamera(client, [0.0, 0.0, 1.0], [0.0, 30.0, 0.0])
    add_sphere(client, [1.0, 0.0, 1.0 - math.tan(math.radians(30.0))], 0.05)
    turned = KinectCamera(client, [0.0, 0.0, 1.0], [0.0, 0.0, 90.0])
    add_sphere(client, [0.0, 1.5, 1.0], 0.05)
    for camera in (tilted, turned):
        rows, cols = np.nonzero(camera.capture().depth_mm)
        assert abs(cols.mean() - 319.5) < 1.0 and abs(rows.mean() - 239.5) < 1.0


@pytest.mark.parametrize("intrinsics", [None, KINECT_V1, PinholeIntrinsics(540, 530, 330, 230)])
def test_a_point_lands_on_the_pixel_the_intrinsics_predict(
    client: int, intrinsics: PinholeIntrinsics | None
) -> None:
    camera = KinectCamera(client, [0.5, 0.3, 1.1], [0.0, 6.0, -20.0], intrinsics=intrinsics)
    point = np.array([1.6, 0.35, 0.2])  # left of and above the axis
    add_sphere(client, camera.sensor_to_workcell(point), 0.01)
    rows, cols = np.nonzero(camera.capture().depth_mm)
    k = camera.intrinsics
    # Left (y > 0) is towards column 0 and up (z > 0) towards row 0.
    expected = (k.cx - k.fx * 0.35 / 1.6, k.cy - k.fy * 0.2 / 1.6)
    assert point_to_pixel(point, k) == pytest.approx(expected)
    assert expected[0] < k.cx and expected[1] < k.cy
    assert abs(cols.mean() - expected[0]) < 1.0 and abs(rows.mean() - expected[1]) < 1.0


def test_fov_equations_as_in_the_thesis() -> None:
    # Image centre (W/2, H/2): straight ahead.
    assert pixel_to_point(320, 240, 2.0) == pytest.approx([2.0, 0.0, 0.0])
    # Left edge: φh = −28.5°, y = 2·tan(28.5°) = 1.08591 (left is +y); top: z = 2·tan(21.5°).
    assert pixel_to_point(0, 0, 2.0) == pytest.approx([2.0, 1.08591, 0.78782], abs=1e-4)
    assert pixel_to_point(640, 480, 2.0) == pytest.approx([2.0, -1.08591, -0.78782], abs=1e-4)


def test_pinhole_with_the_kinect_intrinsics() -> None:
    assert pixel_to_point(319.5, 239.5, 1.0, "pinhole") == pytest.approx([1.0, 0.0, 0.0])
    # x = 2, y = −(0 − 319.5)·2/525 = 1.2171, z = −(479 − 239.5)·2/525 = −0.9124.
    assert pixel_to_point(0, 479, 2.0, "pinhole") == pytest.approx(
        [2.0, 1.2171, -0.9124], abs=1e-4
    )


@pytest.mark.parametrize("depth", [0.0, -1.0, float("nan"), float("inf")])
def test_invalid_depth_gives_no_point(depth: float) -> None:
    assert pixel_to_point(100, 100, depth, "fov") is None
    assert pixel_to_point(100, 100, depth, "pinhole") is None


def test_unknown_method_is_refused() -> None:
    with pytest.raises(ValueError, match="'fov' or 'pinhole'"):
        pixel_to_point(1, 1, 1.0, "orthographic")


@pytest.mark.parametrize("distance", [1.0, 2.0])
def test_a_face_square_to_the_axis_has_one_z_depth_everywhere(client: int, distance: float) -> None:
    """Z-depth, not ray length: at the face's corners the ray is 6 % longer than its z at 1 m."""
    camera = KinectCamera(client, [0.0, 0.0, 1.0])
    box = pybullet.createVisualShape(
        pybullet.GEOM_BOX, halfExtents=[0.05, 0.3, 0.2], physicsClientId=client
    )
    pybullet.createMultiBody(
        0, -1, box, basePosition=[distance + 0.05, 0.0, 1.0], physicsClientId=client
    )
    depth = camera.capture().depth_mm
    valid = depth[depth > 0]
    # The face spans 0.6 m × 0.4 m: 609·0.6/d × 609·0.4/d pixels.
    assert valid.size == pytest.approx(609.28**2 * 0.24 / distance**2, rel=0.03)
    assert abs(int(valid.min()) - 1000 * distance) <= 1
    assert abs(int(valid.max()) - 1000 * distance) <= 1


@pytest.mark.parametrize("point", [(1.5, 0.0, 0.0), (1.5, 0.3, 0.2), (1.8, -0.45, -0.3)])
def test_a_small_spheres_image_is_centred_to_a_fifth_of_a_pixel(client: int, point) -> None:
    # Not only within a pixel: calibrating against this camera (reachflow teach base)
    # would learn the tiny renderer's corner sampling (half a pixel) as a pose error.
    camera = KinectCamera(client, (0, 0, 0), (0, 0, 0), intrinsics=KINECT_V1)
    add_sphere(client, point, 0.03)
    rows, cols = np.nonzero(camera.capture().depth_mm)
    u, v = point_to_pixel(point, KINECT_V1)
    # A sphere's image is centred a hair off its centre's projection (perspective).
    assert abs(cols.mean() - u) < 0.2 and abs(rows.mean() - v) < 0.2
