"""Joint states for workcells/quality-control-sim.yaml, by inverse kinematics on the model.

Run once (``.venv/bin/python plugins/pybullet/tools/qc_joint_states.py``) and copy the
printed numbers into the workcell: for each slot the flange (``tool0``) is put
``FLANGE_ABOVE_M`` above the slot area's centre, pointing straight down, with PyBullet's
``calculateInverseKinematics`` on the capsule UR10, started from an elbow-up seed and
iterated until the flange is within 1 mm; the result is checked by forward kinematics.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pybullet as p
from reachflow_pybullet.model import FLANGE_LINK, JOINT_NAMES, write_ur10_urdf

BASE = (1.35, 0.0, 0.72)
BASE_YAW_DEG = 0.0
"""The robot stands across the bench from the operator; at pan 0 its arm points to -x, at them."""
FLANGE_ABOVE_M = 0.03
"""Flange height above a slot area's centre (the height the hand grasps a product at):
the gripper's fingers close around the product there, so hand and arm meet in the slot."""
TARGETS = {  # workcell frame: slot centres (areas) and robot-only spots
    "home": (0.95, 0.0, 1.15),
    "product_in": (1.25, -0.80, 0.80),
    "product_out": (1.25, 0.80, 0.80),
    "qc1_in": (0.85, -0.40, 0.80),
    "qc1_out": (0.55, -0.55, 0.80),
    "qc2_in": (0.85, 0.40, 0.80),
    "qc2_out": (0.55, 0.55, 0.80),
}
SEED = (0.0, -1.9, 1.9, -1.571, -1.571, 0.0)


def main() -> None:
    client = p.connect(p.DIRECT)
    with tempfile.TemporaryDirectory() as folder:
        body = p.loadURDF(
            str(write_ur10_urdf(Path(folder))), basePosition=BASE,
            baseOrientation=p.getQuaternionFromEuler([0, 0, math.radians(BASE_YAW_DEG)]),
            useFixedBase=True, physicsClientId=client,
        )
    names = {p.getJointInfo(body, i)[1].decode(): i for i in range(p.getNumJoints(body))}
    links = {p.getJointInfo(body, i)[12].decode(): i for i in range(p.getNumJoints(body))}
    joints = [names[n] for n in JOINT_NAMES]
    flange = links[FLANGE_LINK]
    down = p.getQuaternionFromEuler([math.pi, 0, 0])
    for name, (x, y, z) in TARGETS.items():
        goal = (x, y, z + (0 if name == "home" else FLANGE_ABOVE_M))
        base_to_goal = math.atan2(goal[1] - BASE[1], goal[0] - BASE[0])
        seed = list(SEED)
        seed[0] = base_to_goal - math.radians(BASE_YAW_DEG) + math.pi
        for j, q in zip(joints, seed, strict=True):
            p.resetJointState(body, j, q)
        for _ in range(200):
            q = p.calculateInverseKinematics(body, flange, goal, down, maxNumIterations=200)
            for j, v in zip(joints, q, strict=True):
                p.resetJointState(body, j, v)
            reached = np.array(p.getLinkState(body, flange, computeForwardKinematics=True)[4])
            if np.linalg.norm(reached - goal) < 1e-4:
                break
        q = [(v + math.pi) % (2 * math.pi) - math.pi for v in q]
        error = np.linalg.norm(reached - goal) * 1000
        print(f"  {name + ':':13} [{', '.join(f'{v:.4f}' for v in q)}]   # {error:.2f} mm")
    p.disconnect(client)


if __name__ == "__main__":
    main()
