"""The UR10 as PyBullet sees it: a URDF of capsules written from the published DH table.

Why capsules and not the meshes of the official description: no mesh files to ship or
download, a URDF of a few kilobytes instead of tens of megabytes, and
``getClosestPoints`` between a sphere (the hand) and capsules is exact and cheap (a
point-to-segment distance), which matters because it runs at every simulation step.

Frames follow the standard Denavit–Hartenberg convention of Universal Robots'
published table: joint *i* turns about ``z`` of frame *i−1*; link *i*'s URDF frame is
frame *i−1* turned by ``θi``, and the next joint sits at ``(a_i, 0, d_i)`` in it, turned by
``α_i`` about ``x``. So the kinematics are exactly the DH forward kinematics, and the
flange (``tool0``) is DH frame 6.

The DH chain puts the upper arm and forearm in the plane of the base axis; the real arm
has them offset sideways along the shoulder-lift axis (``SHOULDER_OFFSET_M`` for the
upper arm, ``SHOULDER_OFFSET_M + ELBOW_OFFSET_M`` for the forearm, from Universal Robots'
``ur_description``). Those offsets move only the capsules, never a joint, so the model
stays the DH model while its surface is where the real arm's is (within the capsule
radii, which are round approximations of the UR10's housings and tubes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from reachflow.api import atomic_write

UR10_D_M = (0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922)
UR10_A_M = (0.0, -0.612, -0.5723, 0.0, 0.0, 0.0)
UR10_ALPHA_RAD = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
"""Universal Robots' published DH parameters of the UR10 (CB3 and e-Series share them)."""

SHOULDER_OFFSET_M = 0.220941
ELBOW_OFFSET_M = -0.1719
"""Sideways offsets of the upper arm and forearm along the shoulder-lift axis."""

JOINT_NAMES = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
LINK_NAMES = (
    "base_link",
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
)
"""The names of ``ur_description``, so a ``contact`` event's ``link`` reads the same."""
FLANGE_LINK = "tool0"


@dataclass(frozen=True)
class Capsule:
    """A capsule between two points of a link's frame (metres)."""

    start: tuple[float, float, float]
    end: tuple[float, float, float]
    radius: float


def _link_capsules() -> dict[str, tuple[Capsule, ...]]:
    """The arm's surface, link by link, in each link's own frame (see the module doc)."""
    d1, _, _, d4, d5, d6 = UR10_D_M
    a2, a3 = UR10_A_M[1], UR10_A_M[2]
    upper = SHOULDER_OFFSET_M
    fore = SHOULDER_OFFSET_M + ELBOW_OFFSET_M
    return {
        "shoulder_link": (Capsule((0, 0, 0), (0, 0, d1), 0.075),),
        "upper_arm_link": (
            Capsule((0, 0, 0), (0, 0, upper), 0.075),  # shoulder-lift housing
            Capsule((0, 0, upper), (a2, 0, upper), 0.06),  # upper-arm tube
        ),
        "forearm_link": (
            Capsule((0, 0, fore), (0, 0, upper), 0.06),  # elbow housing
            Capsule((0, 0, fore), (a3, 0, fore), 0.05),  # forearm tube
        ),
        "wrist_1_link": (Capsule((0, 0, fore), (0, 0, d4), 0.045),),
        "wrist_2_link": (Capsule((0, 0, 0), (0, 0, d5), 0.045),),
        "wrist_3_link": (Capsule((0, 0, 0), (0, 0, d6), 0.045),),
    }


def link_capsules() -> dict[str, tuple[Capsule, ...]]:
    """The arm's capsules, link by link, each in its link's own frame (for drawing it)."""
    return _link_capsules()


def _capsule_xml(capsule: Capsule) -> str:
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
    capsules = _link_capsules()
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
                f'<origin xyz="{UR10_A_M[i - 1]} 0 {UR10_D_M[i - 1]}" '
                f'rpy="{UR10_ALPHA_RAD[i - 1]:.12f} 0 0"/>'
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
        f'<origin xyz="{UR10_A_M[5]} 0 {UR10_D_M[5]}" rpy="{UR10_ALPHA_RAD[5]} 0 0"/>\n'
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
