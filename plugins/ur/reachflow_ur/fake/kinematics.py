"""The fake controller's ``actual_TCP_pose``: a UR10's forward kinematics, TCP at the flange.

A real controller reports the TCP pose in its base frame from its own kinematics (and
the TCP offset set on the pendant); the fake does the same from Universal Robots'
published UR10 DH table, so a client reading ``actual_TCP_pose`` gets where a UR10's
flange would be for the joints it streams.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

UR10_D_M = (0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922)
UR10_A_M = (0.0, -0.612, -0.5723, 0.0, 0.0, 0.0)
UR10_ALPHA_RAD = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)


def flange_pose(q: Sequence[float]) -> np.ndarray:
    """The flange's 4×4 pose in the base frame (standard DH)."""
    pose = np.eye(4)
    for theta, d, a, alpha in zip(q, UR10_D_M, UR10_A_M, UR10_ALPHA_RAD, strict=True):
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        pose = pose @ np.array([
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ])
    return pose


def tcp_pose(q: Sequence[float]) -> tuple[float, ...]:
    """``actual_TCP_pose`` as RTDE sends it: x, y, z (metres) and a rotation vector."""
    import cv2

    pose = flange_pose(q)
    rotation_vector, _ = cv2.Rodrigues(pose[:3, :3])
    return (*(float(v) for v in pose[:3, 3]), *(float(v) for v in rotation_vector.ravel()))
