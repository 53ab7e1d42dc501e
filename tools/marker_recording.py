"""Write an RGB-D recording of a printed ArUco marker seen by a camera at a known pose.

For trying ``reachflow teach frame`` without a camera (replay the folder with
``sensor: {type: replay, frames: OUT}``) and for the example output in
docs/perception.md. The frames are rendered by :mod:`reachflow.calibration.synthetic`
(blur and sensor noise, Kinect v1 intrinsics); the depth is empty.

    .venv/bin/python tools/marker_recording.py OUT [--eye X Y Z] [--at X Y Z] [--frames K]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from reachflow.calibration.rigid import RigidTransform
from reachflow.calibration.synthetic import PlacedMarker, looking_at, render_markers
from reachflow.perception.frames import Frame
from reachflow.perception.projection import KINECT_V1
from reachflow.perception.recording import FrameRecorder


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="new recording folder")
    parser.add_argument("--eye", type=float, nargs=3, default=[-0.9, -0.6, 0.95],
                        help="camera position in the marker's frame, metres")
    parser.add_argument("--at", type=float, nargs=3, default=[0.05, 0.02, 0.0],
                        help="the point the camera looks at")
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--size", type=float, default=0.15, help="black square, metres")
    args = parser.parse_args()
    sensor = looking_at(args.eye, args.at, 3.0)
    marker = PlacedMarker(0, args.size, RigidTransform.identity())
    rng = np.random.default_rng(0)
    with FrameRecorder(args.out, sensor_type="kinect", intrinsics=KINECT_V1) as recorder:
        for i in range(args.frames):
            rgb = render_markers(sensor, KINECT_V1, [marker], "4X4_50", rng,
                                 noise_grey=3.0, blur_px=0.8)
            recorder.write(Frame(i / 30.0, rgb, np.zeros(rgb.shape[:2], np.uint16), None, i))
    x, y, z = sensor.position
    roll, pitch, yaw = sensor.rpy_deg
    print(f"wrote {args.frames} frames to {args.out}; the camera is at [{x:.3f}, {y:.3f}, "
          f"{z:.3f}] m, rpy [{roll:.2f}, {pitch:.2f}, {yaw:.2f}] deg in the marker's frame")


if __name__ == "__main__":
    main()
