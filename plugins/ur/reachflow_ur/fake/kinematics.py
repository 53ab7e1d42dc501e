"""The fake controller's ``actual_TCP_pose``: a UR10's forward kinematics, TCP at the flange.

A real controller reports the TCP pose in its base frame from its own kinematics (and
the TCP offset set on the pendant); the fake does the same from Universal Robots'
published UR10 DH table, so a client reading ``actual_TCP_pose`` gets where a UR10's
flange would be for the joints it streams.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from reachflow.api import URArm

_ARM = URArm()
"""The UR10 with its base at the origin: the controller reports in its own base frame."""


def flange_pose(q: Sequence[float]) -> np.ndarray:
    """The flange's 4×4 pose in the base frame (standard DH)."""
    return _ARM.flange(q)


def tcp_pose(q: Sequence[float]) -> tuple[float, ...]:
    """``actual_TCP_pose`` as RTDE sends it: x, y, z (metres) and a rotation vector."""
    import cv2

    pose = flange_pose(q)
    rotation_vector, _ = cv2.Rodrigues(pose[:3, :3])
    return (*(float(v) for v in pose[:3, 3]), *(float(v) for v in rotation_vector.ravel()))
