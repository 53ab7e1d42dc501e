"""The simulated Kinect puts a point on the pixel its intrinsics predict to a tenth of a
pixel, not only within one: calibrating against it (``reachflow teach base``) would
otherwise learn the renderer's sampling offset as a pose error."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from reachflow_pybullet.camera import KinectCamera

from reachflow.perception.projection import KINECT_V1, point_to_pixel

pybullet = pytest.importorskip("pybullet")


@pytest.fixture
def client() -> Iterator[int]:
    c = pybullet.connect(pybullet.DIRECT)
    yield c
    pybullet.disconnect(physicsClientId=c)


@pytest.mark.parametrize("point", [(1.5, 0.0, 0.0), (1.5, 0.3, 0.2), (1.8, -0.45, -0.3)])
def test_a_small_spheres_image_is_centred_where_its_centre_projects(client, point) -> None:
    camera = KinectCamera(client, (0, 0, 0), (0, 0, 0), intrinsics=KINECT_V1)
    visual = pybullet.createVisualShape(pybullet.GEOM_SPHERE, radius=0.03,
                                        rgbaColor=[0, 1, 0, 1], physicsClientId=client)
    pybullet.createMultiBody(baseMass=0, baseVisualShapeIndex=visual, basePosition=point,
                             physicsClientId=client)
    rows, cols = np.nonzero(camera.capture().depth_mm)
    u, v = point_to_pixel(point, KINECT_V1)
    # A sphere's image is centred a hair off its centre's projection (perspective), far
    # less than the half pixel the renderer's corner sampling would add.
    assert abs(cols.mean() - u) < 0.2 and abs(rows.mean() - v) < 0.2
