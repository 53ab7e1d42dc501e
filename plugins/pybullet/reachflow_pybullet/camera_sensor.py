"""Sensor type ``pybullet-camera``: a simulated Kinect v1 watching the PyBullet scene.

The ``pybullet-operator`` renders the scene too, but brings an operator who needs a
task; this camera watches the cell alone: the arm and whatever it carries (a robot
``tool_marker``), so calibration (``reachflow teach base``) can be tried and tested
without hardware. It renders at ``fps`` on a simulated clock it advances itself, so the
robot's simulation has run up to each frame's instant (a closed-loop source), and it
goes on until ``duration_s`` or, without one, for as long as it is read.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import replace
from typing import TYPE_CHECKING, Literal

from reachflow.api import Settings, Source, option
from reachflow_pybullet.scene import PyBulletScene

if TYPE_CHECKING:
    from reachflow.api import Clock, Frame


class PyBulletCamera(Source):
    """A Kinect v1 at the workcell's ``frame:`` pose in the pybullet robot's scene."""

    type_name = "pybullet-camera"
    kind = "sensor"
    produces = "frames"
    needs = (PyBulletScene,)
    description = (
        "A simulated Kinect v1 at the workcell's frame: pose, rendering the pybullet "
        "robot's scene (the arm and its tool marker) as 640x480 RGB-D frames."
    )

    class Settings(Settings):
        fps: float = option(
            15.0, exclusive_minimum=0, maximum=30,
            description="Frames per simulated second (a Kinect v1 gives 30).",
        )
        intrinsics: Literal["kinect-v1", "fov"] = option(
            "kinect-v1",
            description="`kinect-v1`: the registered Kinect's pinhole (fx = fy = 525); "
            "`fov`: square pixels from the 43 degree vertical field of view.",
        )
        duration_s: float | None = option(
            None, exclusive_minimum=0,
            description="Simulated seconds of frames; then the data ends.",
            default_text="no end: frames for as long as they are read",
        )

    settings: Settings

    def make_clock(self) -> Clock:
        from reachflow.api import SimulatedClock

        return SimulatedClock()

    def start(self) -> None:
        self.scene = self.context.service(PyBulletScene)

    def frames(self) -> Iterator[Frame]:
        from reachflow.api import KINECT_V1, SensorPose
        from reachflow_pybullet.camera import KinectCamera

        pose = SensorPose.from_frame_key(self.context.workcell.frame)
        kinect = KinectCamera(
            self.scene.client, pose.position, pose.rpy_deg,
            intrinsics=KINECT_V1 if self.settings.intrinsics == "kinect-v1" else None,
        )
        period = 1.0 / self.settings.fps
        t_start = self.context.clock.now()
        duration = self.settings.duration_s
        for seq in itertools.count():
            t = t_start + seq * period
            if duration is not None and t > t_start + duration + 1e-9:
                return
            self.context.clock.advance_to(t)
            self.scene.sync()
            yield replace(kinect.capture(t), seq=seq)
