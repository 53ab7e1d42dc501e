"""The UR10 as PyBullet sees it: a URDF of capsules written from the published DH table.

Why capsules and not the meshes of the official description: no mesh files to ship or
download, a URDF of a few kilobytes instead of tens of megabytes, and
``getClosestPoints`` between a sphere (the hand) and capsules is exact and cheap (a
point-to-segment distance), which matters because it runs at every simulation step.

The DH table and the capsules are the core's (:mod:`reachflow.arm_model`, through
``reachflow.api``): link *i*'s URDF frame is DH frame *i−1* turned by ``θi``, so
PyBullet's kinematics are exactly the DH forward kinematics the core plans with, and
the flange (``tool0``) is DH frame 6.
"""

from __future__ import annotations

import math
from pathlib import Path

from reachflow.api import (
    FLANGE_LINK,
    LINK_NAMES,
    UR10,
    UR_ALPHA_RAD,
    LinkCapsule,
    atomic_write,
    link_capsules,
)

__all__ = [
    "FLANGE_LINK", "JOINT_NAMES", "LINK_NAMES", "link_capsules", "ur10_urdf", "write_ur10_urdf",
]

JOINT_NAMES = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)


def _capsule_xml(capsule: LinkCapsule) -> str:
    """A URDF ``<collision>``/``<visual>`` pair; URDF capsules lie along their own ``z``."""
    (x0, y0, z0), (x1, y1, z1) = capsule.start, capsule.end
    dx, dy, dz = x1 - x0, y1 - y0, z1 - z0
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    # Turn z onto the segment: pitch about y, then yaw about z (URDF rpy is fixed-axis).
    pitch = math.atan2(math.hypot(dx, dy), dz)
    yaw = math.atan2(dy, dx) if math.hypot(dx, dy) > 0 else 0.0
    origin = (
        f'<origin xyz="{(x0 + x1) / 2:.6f} {(y0 + y1) / 2:.6f} {(z0 + z1) / 2:.6f}" '
        f'rpy="0 {pitch:.9f} {yaw:.9f}"/>'
    )
    shape = f'<geometry><capsule radius="{capsule.radius}" length="{length:.6f}"/></geometry>'
    return (
        f"    <visual>{origin}{shape}<material name=\"ur\"/></visual>\n"
        f"    <collision>{origin}{shape}</collision>\n"
    )


def _inertial(mass: float) -> str:
    # Kinematic use only (resetJointState); PyBullet still wants a plausible inertial.
    return (
        f'    <inertial><mass value="{mass}"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>\n'
    )


def ur10_urdf(max_joint_speed_rad_s: tuple[float, ...] | None = None) -> str:
    """The UR10 capsule model as URDF text (joint velocity limits are informative only)."""
    speeds = max_joint_speed_rad_s or tuple(
        math.radians(v) for v in (120.0, 120.0, 180.0, 180.0, 180.0, 180.0)
    )
    capsules = link_capsules()
    parts = [
        '<?xml version="1.0"?>\n<robot name="ur10_capsules">\n',
        '  <material name="ur"><color rgba="0.7 0.75 0.8 1"/></material>\n',
        f'  <link name="{LINK_NAMES[0]}">\n{_inertial(0.0)}  </link>\n',
    ]
    for i, joint in enumerate(JOINT_NAMES):
        parent, child = LINK_NAMES[i], LINK_NAMES[i + 1]
        if i == 0:
            origin = '<origin xyz="0 0 0" rpy="0 0 0"/>'
        else:
            # Joint i+1 sits at (a_i, 0, d_i) of link i's frame, turned by alpha_i about x.
            origin = (
                f'<origin xyz="{UR10.a_m[i - 1]} 0 {UR10.d_m[i - 1]}" '
                f'rpy="{UR_ALPHA_RAD[i - 1]:.12f} 0 0"/>'
            )
        parts.append(
            f'  <joint name="{joint}" type="revolute">\n'
            f'    <parent link="{parent}"/><child link="{child}"/>{origin}\n'
            '    <axis xyz="0 0 1"/>\n'
            f'    <limit lower="{-2 * math.pi:.9f}" upper="{2 * math.pi:.9f}" '
            f'effort="330" velocity="{speeds[i]:.6f}"/>\n'
            "  </joint>\n"
        )
        body = "".join(_capsule_xml(c) for c in capsules[child])
        parts.append(f'  <link name="{child}">\n{_inertial(1.0)}{body}  </link>\n')
    parts.append(
        f'  <joint name="flange" type="fixed">\n'
        f'    <parent link="{LINK_NAMES[-1]}"/><child link="{FLANGE_LINK}"/>'
        f'<origin xyz="{UR10.a_m[5]} 0 {UR10.d_m[5]}" rpy="{UR_ALPHA_RAD[5]} 0 0"/>\n'
        "  </joint>\n"
        f'  <link name="{FLANGE_LINK}">\n{_inertial(0.01)}  </link>\n'
        "</robot>\n"
    )
    return "".join(parts)


def write_ur10_urdf(folder: Path, max_joint_speed_rad_s: tuple[float, ...] | None = None) -> Path:
    """Write the model into ``folder`` (atomically) and return the file's path."""
    path = Path(folder) / "ur10_capsules.urdf"
    with atomic_write(path, text=True) as stream:
        stream.write(ur10_urdf(max_joint_speed_rad_s))
    return path
