"""The localizer against the simulated Kinect: known geometry in, centimetre accuracy out.

Each scene holds a box whose front face is turned square to the sensor (its z-depth is
then the same over the whole face), so the surface point a keypoint pixel sees is known
exactly: the face centre we placed. A sphere (a wrist-sized curved surface) checks that
the window median stays within the centimetre where depth varies across the window.
The sensor poses are tilted and offset, and the expected points are computed with
PyBullet's own rotation (``getMatrixFromQuaternion``), not the code under test's.

Invalid depth (keypoint on the background, a hole, out of range, a slip onto the wall
behind the hand) must give no point at all. About 40 renders, well under 5 s.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import numpy as np
import pytest
from reachflow_pybullet.camera import KinectCamera

from reachflow.perception.frames import Frame, Keypoint
from reachflow.perception.localize import (
    DEPTH_JUMP,
    NO_DEPTH,
    OK,
    OUT_OF_RANGE,
    Localizer,
    LocalizerOptions,
)
from reachflow.perception.projection import KINECT_V1, SensorPose, point_to_pixel
from reachflow.workcell.model import ComponentConfig, Workcell

pybullet = pytest.importorskip("pybullet")

TOLERANCE_M = 0.01
HALF_M = 0.05
"""Half the box's side: a 10 cm face is 26 px wide at 2 m, wider than the 11 px window."""
TILTED = ([0.3, -0.2, 1.1], [3.0, 12.0, -20.0])
"""A sensor pose with roll, pitch, yaw and an offset, so the transform is exercised."""
THESIS = ([0.0, 0.0, 1.0], [0.0, 6.0, 0.0])
"""The thesis' mounting: 1 m high, tilted 6° down."""


@pytest.fixture(scope="module")
def client() -> Iterator[int]:
    cid = pybullet.connect(pybullet.DIRECT)
    yield cid
    pybullet.disconnect(physicsClientId=cid)


class Scene:
    """Bodies placed in the sensor's own frame, with expectations from PyBullet's maths."""

    def __init__(self, client: int, pose: tuple[Sequence[float], Sequence[float]]) -> None:
        self.client = client
        self.position = np.asarray(pose[0], dtype=float)
        self.rpy_deg = tuple(float(v) for v in pose[1])
        self.quaternion = pybullet.getQuaternionFromEuler([math.radians(v) for v in pose[1]])
        self.rotation = np.array(pybullet.getMatrixFromQuaternion(self.quaternion)).reshape(3, 3)
        self.bodies: list[int] = []

    def to_workcell(self, sensor_point: Sequence[float]) -> np.ndarray:
        return self.position + self.rotation @ np.asarray(sensor_point, dtype=float)

    def add_box(self, face_centre: Sequence[float], half: float = HALF_M) -> None:
        """A cube whose front face, square to the sensor, is centred at ``face_centre``
        (sensor frame): every pixel of that face has z-depth ``face_centre[0]``."""
        centre = np.asarray(face_centre, dtype=float) + np.array([half, 0.0, 0.0])
        shape = pybullet.createVisualShape(
            pybullet.GEOM_BOX, halfExtents=[half] * 3, physicsClientId=self.client
        )
        self.bodies.append(
            pybullet.createMultiBody(
                0, -1, shape, basePosition=self.to_workcell(centre).tolist(),
                baseOrientation=self.quaternion, physicsClientId=self.client,
            )
        )

    def add_sphere(self, centre: Sequence[float], radius: float) -> None:
        shape = pybullet.createVisualShape(
            pybullet.GEOM_SPHERE, radius=radius, physicsClientId=self.client
        )
        self.bodies.append(
            pybullet.createMultiBody(
                0, -1, shape, basePosition=self.to_workcell(centre).tolist(),
                physicsClientId=self.client,
            )
        )

    def clear(self) -> None:
        for body in self.bodies:
            pybullet.removeBody(body, physicsClientId=self.client)
        self.bodies = []

    def camera(self, **options: object) -> KinectCamera:
        return KinectCamera(self.client, self.position, self.rpy_deg, **options)  # type: ignore[arg-type]

    def localizer(self, **options: object) -> Localizer:
        return Localizer(LocalizerOptions(**options), SensorPose(tuple(self.position),
                                                                 self.rpy_deg))


def ahead(distance: float, h_deg: float, v_deg: float) -> np.ndarray:
    """The sensor-frame point ``distance`` ahead, ``h_deg`` to the left, ``v_deg`` up."""
    return np.array([distance, distance * math.tan(math.radians(h_deg)),
                     distance * math.tan(math.radians(v_deg))])


def keypoint_at(sensor_point: Sequence[float], camera: KinectCamera, du: float = 0.0,
                dv: float = 0.0) -> Keypoint:
    px, py = point_to_pixel(sensor_point, camera.intrinsics)  # type: ignore[misc]
    return Keypoint(px + du, py + dv, 0.9)


def error_m(located_point: Sequence[float] | None, truth: np.ndarray) -> float:
    assert located_point is not None, "expected a point"
    return float(np.linalg.norm(np.asarray(located_point) - truth))


PINHOLE_CASES = [(d, h, v) for d in (1.0, 1.5, 2.0)
                 for h, v in ((0.0, 0.0), (22.0, 15.0), (-24.0, -12.0), (10.0, -18.0))]


@pytest.mark.parametrize("workcell_intrinsics", [True, False],
                         ids=["workcell-intrinsics", "frame-intrinsics"])
def test_pinhole_box_faces_within_a_centimetre(client: int, workcell_intrinsics: bool) -> None:
    scene = Scene(client, TILTED)
    camera = scene.camera(intrinsics=KINECT_V1)
    own = {"fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5} if workcell_intrinsics else {}
    errors = []
    for distance, h, v in PINHOLE_CASES:
        face = ahead(distance, h, v)
        scene.add_box(face)
        frame = camera.capture(t=0.0)
        scene.clear()
        located = scene.localizer(method="pinhole", **own).locate(frame, keypoint_at(face, camera))
        assert located.reason == OK, (distance, h, v)
        errors.append(error_m(located.point, scene.to_workcell(face)))
    assert max(errors) <= TOLERANCE_M


def test_from_workcell_with_the_frame_key(client: int) -> None:
    scene = Scene(client, TILTED)
    camera = scene.camera(intrinsics=KINECT_V1)
    face = ahead(1.5, -15.0, 8.0)
    scene.add_box(face)
    frame = camera.capture()
    scene.clear()
    workcell = Workcell(
        None, "accuracy", ComponentConfig("x", {}, "sensor"), {},
        localizer={"method": "pinhole"},
        frame={"sensor_position": TILTED[0], "sensor_rpy_deg": TILTED[1]},
    )
    located = Localizer.from_workcell(workcell).locate(frame, keypoint_at(face, camera))
    assert error_m(located.point, scene.to_workcell(face)) <= TOLERANCE_M


@pytest.mark.parametrize("distance", [1.0, 1.5, 2.0])
def test_a_wrist_sized_sphere_within_a_centimetre(client: int, distance: float) -> None:
    """Depth varies across the window on a curved surface; the truth is where the
    keypoint pixel's ray meets the sphere."""
    scene = Scene(client, TILTED)
    camera = scene.camera(intrinsics=KINECT_V1)
    radius = 0.04
    centre = ahead(distance, 12.0, -6.0)
    scene.add_sphere(centre, radius)
    frame = camera.capture()
    scene.clear()
    keypoint = keypoint_at(centre, camera)
    ray = np.array([1.0, -(keypoint.u - KINECT_V1.cx) / KINECT_V1.fx,
                    -(keypoint.v - KINECT_V1.cy) / KINECT_V1.fy])
    ray /= np.linalg.norm(ray)
    along = float(ray @ centre)
    surface = ray * (along - math.sqrt(radius**2 - (centre @ centre - along**2)))
    located = scene.localizer(method="pinhole").locate(frame, keypoint)
    assert error_m(located.point, scene.to_workcell(surface)) <= TOLERANCE_M


@pytest.mark.parametrize("distance", [1.0, 1.5, 2.0])
def test_fov_method_near_the_optical_axis(client: int, distance: float) -> None:
    """The thesis' equations, on the camera built from the fields of view.

    An angle linear in the pixel index is not a pinhole's, so away from the image centre
    the FOV method errs by up to 2 cm at 2 m (docs/perception.md): the centimetre holds
    within about 3° of the optical axis at 2 m, and over the whole image at 1 m.
    """
    scene = Scene(client, THESIS)
    camera = scene.camera()  # from the 43° vertical field: it renders 55.4° × 43°
    for h, v in ((0.0, 0.0), (3.0, -2.0), (-2.0, 3.0)):
        face = ahead(distance, h, v)
        scene.add_box(face)
        frame = camera.capture()
        scene.clear()
        located = scene.localizer(method="fov", fov_deg=(57.0, 43.0)).locate(
            frame, keypoint_at(face, camera)
        )
        assert error_m(located.point, scene.to_workcell(face)) <= TOLERANCE_M, (h, v)


# ------------------------------------------------------------------ no point from bad depth


def render_box(scene: Scene, camera: KinectCamera, face: np.ndarray, t: float = 0.0) -> Frame:
    scene.add_box(face)
    frame = camera.capture(t=t)
    scene.clear()
    return frame


def test_keypoint_on_the_background_gives_no_point(client: int) -> None:
    scene = Scene(client, TILTED)
    camera = scene.camera(intrinsics=KINECT_V1)
    face = ahead(1.5, 0.0, 0.0)
    frame = render_box(scene, camera, face)
    localizer = scene.localizer(method="pinhole")
    # The face is 2·0.05·525/1.5 = 35 px wide. 60 px to the side: only background (no
    # reading in the simulator); 20 px: the window's edge just touches the face.
    for du in (60.0, 20.0, -20.0):
        located = localizer.locate(frame, keypoint_at(face, camera, du=du))
        assert (located.point, located.reason) == (None, NO_DEPTH), du


def test_a_hole_in_the_depth_gives_no_point_and_a_partial_one_is_outvoted(client: int) -> None:
    scene = Scene(client, TILTED)
    camera = scene.camera(intrinsics=KINECT_V1)
    face = ahead(1.2, -10.0, 5.0)
    frame = render_box(scene, camera, face)
    keypoint = keypoint_at(face, camera)
    col, row = math.floor(keypoint.u + 0.5), math.floor(keypoint.v + 0.5)
    localizer = scene.localizer(method="pinhole")

    shadow = frame.depth_mm.copy()
    shadow[row - 4 : row + 5, col - 4 : col + 5] = 0  # a 9×9 shadow: 81 of 121 holes
    located = localizer.locate(Frame(0.0, frame.rgb, shadow, frame.intrinsics), keypoint)
    assert (located.point, located.reason) == (None, NO_DEPTH)

    speckled = frame.depth_mm.copy()
    speckled[row - 5 : row + 6, col - 5 : col - 1] = 0  # 44 holes: 77 readings remain
    located = localizer.locate(Frame(0.0, frame.rgb, speckled, frame.intrinsics), keypoint)
    assert error_m(located.point, scene.to_workcell(face)) <= TOLERANCE_M


@pytest.mark.parametrize("distance", [0.3, 4.8])
def test_depth_outside_the_kinects_range_gives_no_point(client: int, distance: float) -> None:
    scene = Scene(client, TILTED)
    # A camera that renders far beyond what a Kinect reads, so the localizer's own range
    # check (0.4-4.5 m) is the one that refuses.
    camera = scene.camera(intrinsics=KINECT_V1, min_range_m=0.1, max_range_m=6.0)
    face = ahead(distance, 5.0, 0.0)
    frame = render_box(scene, camera, face, t=0.0)
    located = scene.localizer(method="pinhole").locate(frame, keypoint_at(face, camera))
    assert (located.point, located.reason) == (None, OUT_OF_RANGE)


def test_a_keypoint_slipping_onto_the_wall_behind_is_refused(client: int) -> None:
    """The hand at 1.2 m, a wall 1 m behind it; the pose model's keypoint slips off the
    hand for one frame: that frame gives no point, not the wall."""
    scene = Scene(client, TILTED)
    camera = scene.camera(intrinsics=KINECT_V1)
    hand = ahead(1.2, 0.0, 0.0)
    wall = ahead(2.2, 0.0, 0.0)

    def render(t: float) -> Frame:
        scene.add_box(hand)
        scene.add_box(wall, half=0.4)
        frame = camera.capture(t=t)
        scene.clear()
        return frame

    localizer = scene.localizer(method="pinhole")
    first = localizer.locate(render(0.0), keypoint_at(hand, camera))
    assert error_m(first.point, scene.to_workcell(hand)) <= TOLERANCE_M
    beside = hand + np.array([0.0, 0.15, 0.0])  # 0.15 m left of the hand's centre, on the wall
    slipped_pixel = keypoint_at(beside, camera)
    slipped = localizer.locate(render(1 / 30), slipped_pixel)
    assert (slipped.point, slipped.reason) == (None, DEPTH_JUMP)
    assert slipped.depth_m == pytest.approx(2.2, abs=0.01)
    # Long after (0.7 s > track_reset_s), the wall is accepted: the hand may really be gone.
    later = localizer.locate(render(0.7), slipped_pixel)
    assert later.reason == OK
