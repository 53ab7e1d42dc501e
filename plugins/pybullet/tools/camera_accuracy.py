"""Localisation error of the FOV and pinhole methods on rendered frames, and capture time.

A small sphere (the "wrist") is placed on a grid of directions at 1.0, 1.5 and 2.0 m; the
keypoint is the pixel its centre projects to; its depth is read from the rendered frame
and back-projected with each method. The error is the distance to the true surface point
that pixel sees. Two cameras are rendered: the nominal 57°×43° one (projection from the
vertical FOV) and one with the Kinect v1 intrinsics fx = fy = 525. The pinhole method
always uses the intrinsics the frame was rendered with.

    .venv/bin/python plugins/pybullet/tools/camera_accuracy.py      # about 5 s
"""

from __future__ import annotations

import math
import time

import numpy as np
import pybullet as p
from reachflow_pybullet.camera import KinectCamera

from reachflow.perception.projection import KINECT_V1, pixel_to_point, point_to_pixel

RADIUS_M = 0.04
DISTANCES_M = (1.0, 1.5, 2.0)
ANGLES_DEG = [(h, v) for h in (-24.0, -12.0, 0.0, 12.0, 24.0) for v in (-18.0, 0.0, 18.0)]


def surface_point(centre: np.ndarray, ray: np.ndarray) -> np.ndarray | None:
    """Where the pixel's ray first meets the sphere, or None when it misses."""
    u = ray / np.linalg.norm(ray)
    along = float(u @ centre)
    across2 = float(centre @ centre) - along * along
    if across2 > RADIUS_M**2:
        return None
    return u * (along - math.sqrt(RADIUS_M**2 - across2))


def measure(intrinsics_name: str) -> tuple[dict[tuple[float, str], list[float]], list[float]]:
    client = p.connect(p.DIRECT)
    intrinsics = KINECT_V1 if intrinsics_name == "fx=525" else None
    camera = KinectCamera(client, [0.0, 0.0, 1.0], [0.0, 6.0, 0.0], intrinsics=intrinsics)
    shape = p.createVisualShape(p.GEOM_SPHERE, radius=RADIUS_M, physicsClientId=client)
    body = p.createMultiBody(0, -1, shape, physicsClientId=client)
    errors: dict[tuple[float, str], list[float]] = {}
    times: list[float] = []
    for distance in DISTANCES_M:
        for h, v in ANGLES_DEG:
            centre = np.array(
                [distance, distance * math.tan(math.radians(h)),
                 distance * math.tan(math.radians(v))]
            )
            p.resetBasePositionAndOrientation(
                body, camera.sensor_to_workcell(centre).tolist(), [0, 0, 0, 1],
                physicsClientId=client,
            )
            start = time.perf_counter()
            frame = camera.capture()
            times.append(time.perf_counter() - start)
            projected = point_to_pixel(centre, camera.intrinsics)
            assert projected is not None
            col, row = round(projected[0]), round(projected[1])
            if not (0 <= col < camera.width and 0 <= row < camera.height):
                continue
            depth_m = frame.depth_mm[row, col] / 1000.0
            ray = pixel_to_point(col, row, 1.0, "pinhole", intrinsics=camera.intrinsics)
            truth = surface_point(centre, ray)
            for method in ("fov", "pinhole"):
                point = pixel_to_point(col, row, depth_m, method, intrinsics=camera.intrinsics)
                if point is None or truth is None:
                    errors.setdefault((distance, method + " (no point)"), []).append(1.0)
                    continue
                errors.setdefault((distance, method), []).append(
                    float(np.linalg.norm(point - truth))
                )
    p.disconnect(physicsClientId=client)
    return errors, times


def main() -> None:
    for name in ("57x43 (fov projection)", "fx=525"):
        errors, times = measure(name)
        print(f"\ncamera {name}: {len(ANGLES_DEG)} directions per distance, ±24° h, ±18° v")
        print("| distance | method | mean error | max error | centre-pixel error |")
        print("|---|---|---|---|---|")
        centre_index = ANGLES_DEG.index((0.0, 0.0))
        for (distance, method), values in sorted(errors.items()):
            print(
                f"| {distance:.1f} m | {method} | {1000 * np.mean(values):.1f} mm "
                f"| {1000 * np.max(values):.1f} mm | {1000 * values[centre_index]:.1f} mm |"
            )
        ms = 1000 * np.array(times)
        print(f"capture 640×480: median {np.median(ms):.1f} ms, max {ms.max():.1f} ms "
              f"({len(ms)} frames)")


if __name__ == "__main__":
    main()
