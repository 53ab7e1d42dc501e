"""Robot type ``pybullet``: the kinematic UR10 mirrored into a PyBullet world.

Motion planning is the built-in ``kinematic`` robot's (synchronised trapezoidal joint
moves, pauses that decelerate at the acceleration limit, resume towards the same
target), inherited rather than copied, so the two backends move identically and the
dispatcher sees the same states from both. What PyBullet adds is geometry: every
``step_s`` on the run's clock the joint positions are written into the PyBullet model
with ``resetJointState`` (kinematics only, no dynamics: reproducible and much faster
than real time), which gives link poses from PyBullet's forward kinematics and the
distance from a simulated operator's hand to the arm.

Proximity is for the simulated operator that drives :meth:`PyBulletRobot.set_hand`:
the hand is a sphere; after every step and every hand move the minimum hand–arm
distance is measured with ``getClosestPoints``, and a ``contact`` event is emitted when
it drops below ``contact_m`` — once per approach: the hand must back off past
``contact_m`` + :data:`CONTACT_RELEASE_M` before another approach counts. Distances are
not clipped: an overlap is a negative distance, its depth (in ``contact`` events and
the summary's ``min_distance_m``), so a run says how deep the hand went, not only that
it touched. Per reach (from the hand leaving one key-area to leaving the next, so the
visit at the target, where hand and arm meet, belongs to the reach), the closest
approach is kept; the summary gives its distribution.
"""

from __future__ import annotations

import math
import os
import shutil
import sys
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from reachflow.api import (
    Capsule,
    ComponentContext,
    ComponentError,
    KinematicRobot,
    RobotGeometry,
    RobotScene,
    Settings,
    ToolPosition,
    URArm,
    native_output_to_log,
    option,
)
from reachflow_pybullet.model import (
    FLANGE_LINK,
    JOINT_NAMES,
    LINK_NAMES,
    link_capsules,
    write_ur10_urdf,
)
from reachflow_pybullet.scene import PyBulletScene

if TYPE_CHECKING:
    from reachflow.api import Timer

CONTACT_RELEASE_M = 0.01
"""Hysteresis: a new approach starts once the hand is this much beyond ``contact_m``."""
_HIDDEN = (0.0, 0.0, -100.0)
"""Where the hand sphere waits while the sensor has lost the hand."""

def display_problem(environ: Mapping[str, str] | None = None) -> str | None:
    """Why a PyBullet window could not open here, or None when it can (as far as can be
    told without trying: on Linux, an X display that is named and, if local, listening)."""
    if sys.platform != "linux":
        return None
    environ = os.environ if environ is None else environ
    display = environ.get("DISPLAY", "")
    if not display:
        return "DISPLAY is not set (no X display)"
    host, _, rest = display.rpartition(":")
    number = rest.split(".")[0]
    if host in ("", "unix") and number.isdigit():
        socket = Path(f"/tmp/.X11-unix/X{number}")
        if not socket.exists():
            return f"no X server listens on display {display} ({socket} is missing)"
    return None


class ToolMarker(Settings):
    """The ``tool_marker`` option: a coloured ball on the tool, for a simulated camera."""

    radius_m: float = option(
        0.03, exclusive_minimum=0, description="The ball's radius, metres."
    )
    rgb: tuple[int, int, int] = option(
        (40, 200, 60), minimum=0, maximum=255, description="The ball's colour, 0-255."
    )


class PyBulletRobot(KinematicRobot):
    """A UR10 of capsules in PyBullet, moving like the ``kinematic`` robot on the run's clock."""

    type_name = "pybullet"
    provides = (RobotScene, PyBulletScene, ToolPosition, RobotGeometry)
    emits = ("contact",)
    consumes = ("area",)
    """The hand's area changes delimit reaches, for the closest approach per reach."""
    description = (
        "A simulated UR10 in PyBullet (headless by default): moves through the workcell's "
        "joint states on the run's clock like the kinematic robot, and measures the "
        "distance to a simulated operator's hand."
    )

    class Settings(KinematicRobot.Settings):
        gui: bool = option(
            False,
            description="Open a PyBullet window to watch (needs a display). Without one the "
            "run stops with advice instead of PyBullet ending the process; tested under Xvfb "
            "(system-deps.sh).",
        )
        contact_m: float = option(
            0.05,
            exclusive_minimum=0,
            description="A hand closer than this to any link (metres) is a contact.",
        )
        proximity_range_m: float = option(
            1.0,
            exclusive_minimum=0,
            description="Distances are measured only up to this far (metres); beyond it "
            "the hand counts as far away.",
        )
        base_position: tuple[float, float, float] = option(
            (0.0, 0.0, 0.0), description="The robot base in the workcell frame, metres."
        )
        base_rpy_deg: tuple[float, float, float] = option(
            (0.0, 0.0, 0.0),
            description="The robot base's roll, pitch, yaw in the workcell frame, degrees.",
        )
        # For calibration (reachflow teach base): the tool the arm carries.
        tcp_offset_m: tuple[float, float, float] = option(
            (0.0, 0.0, 0.0),
            description="The tool centre point in the flange frame (tool0), metres: what a "
            "UR pendant calls the TCP. The tool position the robot reports is there.",
        )
        tool_marker: ToolMarker | None = option(
            None,
            description="A coloured ball centred on the TCP, visible to a simulated camera "
            "(not part of the arm: it never counts in contacts).",
            default_text="none",
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self._p: Any = None
        self._client = -1
        self._body = -1
        self._joint_indices: list[int] = []
        self._link_index: dict[str, int] = {}
        self._link_name: dict[int, str] = {}
        self._synced: np.ndarray | None = None
        self._sync_timer: Timer | None = None
        self._hand = -1
        self._hand_position: tuple[float, float, float] | None = None
        self._in_contact = False
        self._contacts = 0
        self._contacts_moving = 0
        self._closest_m = math.inf
        self._reach_closest_m = math.inf
        self._reach_arrived = False
        self._departed = False
        """A first departure was seen: before it the hand was in its first area, no reach."""
        self._reach_closest: list[float] = []
        self._started_at: float | None = None
        self._moving_since: float | None = None
        self._moving_s = 0.0
        self._motion_number = 0
        self._destination: str | None = None
        self._marker = -1
        self._surface: URArm | None = None

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> None:
        super().open()
        with native_output_to_log("reachflow_pybullet"):  # its "pybullet build time" line
            import pybullet

        self._p = pybullet
        gui = self.settings.gui
        if gui and (problem := display_problem()) is not None:
            # PyBullet ends the whole process when it cannot open its window: say so first.
            raise ComponentError(f"gui: true needs a screen, but {problem}; set `gui: false` "
                                 "to run headless, or run under `xvfb-run`")
        client = pybullet.connect(pybullet.GUI if gui else pybullet.DIRECT)
        if client < 0:
            raise ComponentError(
                "could not open a PyBullet window (no display?): set `gui: false`"
                if gui else "could not start a PyBullet physics client"
            )
        self._client = client
        folder = tempfile.mkdtemp(prefix="reachflow-ur10-")
        try:
            urdf = write_ur10_urdf(Path(folder))
            rpy = [math.radians(v) for v in self.settings.base_rpy_deg]
            self._body = pybullet.loadURDF(
                str(urdf),
                basePosition=list(self.settings.base_position),
                baseOrientation=pybullet.getQuaternionFromEuler(rpy),
                useFixedBase=True,
                physicsClientId=client,
            )
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        self._index_model()
        self._add_tool_marker()
        self._write_joints()

    def _index_model(self) -> None:
        p, body, client = self._p, self._body, self._client
        self._link_name = {-1: LINK_NAMES[0]}
        by_joint: dict[str, int] = {}
        for index in range(p.getNumJoints(body, physicsClientId=client)):
            info = p.getJointInfo(body, index, physicsClientId=client)
            by_joint[info[1].decode()] = index
            self._link_name[index] = info[12].decode()
        self._link_index = {name: index for index, name in self._link_name.items()}
        self._joint_indices = [by_joint[name] for name in JOINT_NAMES]

    def start(self) -> None:
        super().start()
        if self._started_at is None:
            self._started_at = self.context.clock.now()
        if self._sync_timer is None:
            self._sync_timer = self.context.clock.call_every(self._step_s, self._step_simulation)

    def stop(self) -> None:
        if self._sync_timer is not None:
            self._sync_timer.cancel()
            self._sync_timer = None
        super().stop()

    def close(self) -> None:
        self.stop()
        if self._p is not None and self._client >= 0:
            self._p.disconnect(physicsClientId=self._client)
        self._client = self._body = self._hand = self._marker = -1
        super().close()

    # ------------------------------------------------------------------ kinematics

    def link_positions(self) -> dict[str, np.ndarray]:
        """World position (workcell frame, metres) of every link frame, ``tool0`` included."""
        return {name: self.link_pose(name)[0] for name in self._link_index}

    def link_pose(self, link: str) -> tuple[np.ndarray, np.ndarray]:
        """``(position, 3×3 rotation)`` of a link frame now, from PyBullet's kinematics."""
        self._require()
        if link not in self._link_index:
            raise KeyError(f"no link {link!r}; links: {', '.join(self._link_index)}")
        self._write_joints()
        return self._read_pose(link)

    def _read_pose(self, link: str) -> tuple[np.ndarray, np.ndarray]:
        """A link frame's pose as the PyBullet model stands (joints as last written)."""
        p, client = self._p, self._client
        index = self._link_index[link]
        if index < 0:
            position, orientation = p.getBasePositionAndOrientation(
                self._body, physicsClientId=client
            )
        else:
            state = p.getLinkState(
                self._body, index, computeForwardKinematics=True, physicsClientId=client
            )
            position, orientation = state[4], state[5]
        rotation = np.array(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        return np.array(position), rotation

    def flange_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Pose of the tool flange (DH frame 6)."""
        return self.link_pose(FLANGE_LINK)

    # ------------------------------------------------------------------ the tool

    def tcp_world(self) -> np.ndarray:
        """The tool centre point now, in the workcell frame."""
        self._write_joints()
        return self._read_tcp()

    def _read_tcp(self) -> np.ndarray:
        position, rotation = self._read_pose(FLANGE_LINK)
        return position + rotation @ np.asarray(self.settings.tcp_offset_m)

    def base_pose(self) -> tuple[Sequence[float], Sequence[float]]:
        """The configured base pose (:class:`~reachflow.api.ToolPosition`), where the
        arm was placed in the scene."""
        return self.settings.base_position, self.settings.base_rpy_deg

    def tool_position(self) -> tuple[float, float, float]:
        """The TCP in the robot's base frame (:class:`~reachflow.api.ToolPosition`), as a
        UR controller reports it: independent of where the base stands."""
        base, rotation = self.link_pose(LINK_NAMES[0])
        x, y, z = (float(v) for v in rotation.T @ (self.tcp_world() - base))
        return (x, y, z)

    def sync(self) -> None:
        """Bring the scene to this instant (joints, tool marker) before it is rendered."""
        self._write_joints()

    def _add_tool_marker(self) -> None:
        marker = self.settings.tool_marker
        if marker is None:
            return
        p, client = self._p, self._client
        visual = p.createVisualShape(
            p.GEOM_SPHERE, radius=marker.radius_m,
            rgbaColor=[*(c / 255.0 for c in marker.rgb), 1.0], physicsClientId=client,
        )
        self._marker = p.createMultiBody(
            baseMass=0.0, baseVisualShapeIndex=visual, basePosition=_HIDDEN,
            physicsClientId=client,
        )

    def arm_capsules(self) -> list[Capsule]:
        """The model's capsules now, in the workcell frame (the ``RobotGeometry`` service):
        the very surface ``getClosestPoints`` measures the hand against."""
        capsules: list[Capsule] = []
        for link, pieces in link_capsules().items():
            position, rotation = self.link_pose(link)
            for piece in pieces:
                start = position + rotation @ np.asarray(piece.start, dtype=float)
                end = position + rotation @ np.asarray(piece.end, dtype=float)
                capsules.append((_xyz(start), _xyz(end), piece.radius))
        return capsules

    @classmethod
    def surface_for(cls, options: Mapping[str, Any]) -> URArm:
        settings = cls.Settings.from_options(options)
        return URArm(settings.base_position, settings.base_rpy_deg)

    def surface_model(self) -> URArm:
        """The same capsules in numpy, placed at this robot's base (``RobotGeometry``):
        for the swept volume of motions not yet made, without moving the PyBullet model."""
        if self._surface is None:
            self._surface = URArm(self.settings.base_position, self.settings.base_rpy_deg)
        return self._surface

    # ------------------------------------------------------------------ proximity

    def add_hand(
        self, radius_m: float, rgb: Sequence[int] = (242, 153, 102)
    ) -> None:
        """Give the operator's hand a body: a sphere of ``radius_m`` (replaces an earlier one),
        coloured ``rgb`` (0-255; skin by default, a glove's colour for a camera run)."""
        p, client = self._require(), self._client
        if radius_m <= 0:
            raise ValueError("the hand's radius must be positive")
        if self._hand >= 0:
            p.removeBody(self._hand, physicsClientId=client)
        shape = p.createCollisionShape(p.GEOM_SPHERE, radius=radius_m, physicsClientId=client)
        visual = p.createVisualShape(
            p.GEOM_SPHERE, radius=radius_m, rgbaColor=[*(c / 255.0 for c in rgb), 1.0],
            physicsClientId=client,
        )
        self._hand = p.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=shape,
            baseVisualShapeIndex=visual,
            basePosition=_HIDDEN,
            physicsClientId=client,
        )
        self._hand_position = None
        self._in_contact = False

    def set_hand(self, position: Sequence[float] | None) -> None:
        """Move the hand (workcell frame, metres), or hide it (None: the hand is lost)."""
        p = self._require()
        if self._hand < 0:
            raise RuntimeError("add_hand() first")
        self._hand_position = None if position is None else tuple(float(v) for v in position)
        p.resetBasePositionAndOrientation(
            self._hand, self._hand_position or _HIDDEN, (0, 0, 0, 1),
            physicsClientId=self._client,
        )
        self._write_joints()
        self._check_proximity()

    def min_distance(self) -> tuple[float, str | None]:
        """``(distance_m, link)`` from the hand's surface to the nearest link surface.

        Negative when they overlap; ``(inf, None)`` without a hand, while it is lost, or
        when no link is within ``proximity_range_m``.
        """
        p = self._require()
        if self._hand < 0 or self._hand_position is None:
            return math.inf, None
        self._write_joints()
        points = p.getClosestPoints(
            self._body, self._hand, self.settings.proximity_range_m, physicsClientId=self._client
        )
        if not points:
            return math.inf, None
        nearest = min(points, key=lambda point: point[8])
        return float(nearest[8]), self._link_name[nearest[3]]

    def figures(self) -> dict[str, Any]:
        """The run's summary reports what the simulator measured, zero contacts included."""
        return {**self.proximity_figures(), **self.time_figures()}

    def time_figures(self) -> dict[str, Any]:
        """``sim_s`` (simulated seconds since start) and ``robot_idle_s`` (not ``moving``).

        Idle counts every second the backend was not in the ``moving`` state, whatever
        the reason (no work, stopping, paused, the dispatcher waiting), measured from the
        robot's own state changes: the cost of pausing shows here as well as in throughput.
        """
        now = self.context.clock.now()
        sim_s = 0.0 if self._started_at is None else now - self._started_at
        moving_s = self._moving_s
        if self._moving_since is not None:
            moving_s += now - self._moving_since
        return {"sim_s": round(sim_s, 3), "robot_idle_s": round(max(0.0, sim_s - moving_s), 3)}

    @property
    def client(self) -> int:
        """The PyBullet physics client of this robot's scene (-1 before ``open()``), for
        components that share the scene, such as the simulated Kinect camera."""
        return self._client

    @property
    def motion_number(self) -> int:
        """How many motions the robot was given so far (tells one delivery from the next)."""
        return self._motion_number

    @property
    def destination(self) -> str | None:
        """The last joint state of the current motion (where it is bringing something)."""
        return None if self._state == "idle" else self._destination

    def execute(self, motion: str, waypoints: Sequence[str]) -> None:
        self._destination = waypoints[-1] if waypoints else None
        super().execute(motion, waypoints)
        self._motion_number += 1

    def retreat(self, motion: str, joint_state: str) -> None:
        self._destination = joint_state
        super().retreat(motion, joint_state)
        self._motion_number += 1

    def _report(self) -> None:
        """Keep the time spent ``moving`` (for ``robot_idle_s``), then report as usual."""
        now = self.context.clock.now()
        if self._state == "moving" and self._moving_since is None:
            self._moving_since = now
        elif self._state != "moving" and self._moving_since is not None:
            self._moving_s += now - self._moving_since
            self._moving_since = None
        super()._report()

    def proximity_figures(self) -> dict[str, Any]:
        """For the run's summary: ``contacts`` (and how many with the arm in motion),
        ``min_distance_m`` (negative: the deepest overlap; None: never near) and the
        closest approach per reach: its min, p10 and p50, and how many reaches came
        closer than ``contact_m`` (reaches never within ``proximity_range_m`` count as
        that far)."""
        closest = None if math.isinf(self._closest_m) else self._closest_m
        reaches = [min(d, self.settings.proximity_range_m) for d in self._reach_closest]
        spread = None
        if reaches:
            p10, p50 = np.percentile(reaches, [10, 50])
            spread = {"min": round(min(reaches), 3), "p10": round(float(p10), 3),
                      "p50": round(float(p50), 3)}
        return {
            "contacts": self._contacts,
            "contacts_moving": self._contacts_moving,
            "min_distance_m": closest,
            "reach_closest_m": spread,
            "reaches_in_contact": sum(d < self.settings.contact_m for d in reaches),
        }

    def observe(self, event: Any) -> None:
        """An ``area`` event: a reach runs from one departure to the next, and counts
        once it arrived somewhere between them."""
        area = getattr(event, "area", "")
        if area is None:  # the hand left every area: a reach (and its visit) ended
            if self._reach_arrived:
                self._reach_closest.append(self._reach_closest_m)
            self._reach_closest_m, self._reach_arrived = math.inf, False
        else:
            self._reach_arrived = self._departed
        self._departed = self._departed or area is None

    def _check_proximity(self) -> None:
        distance, link = self.min_distance()
        if link is None:
            self._in_contact = False
            return
        self._closest_m = min(self._closest_m, distance)
        self._reach_closest_m = min(self._reach_closest_m, distance)
        if distance < self.settings.contact_m and not self._in_contact:
            self._in_contact = True
            self._contacts += 1
            if self._state in ("moving", "stopping"):
                self._contacts_moving += 1
            self.context.emit("contact", distance_m=distance, link=link)
        elif distance >= self.settings.contact_m + CONTACT_RELEASE_M:
            self._in_contact = False

    # ------------------------------------------------------------------ stepping

    def _step_simulation(self) -> None:
        """One simulation step on the run's clock: move the model, measure if it moved."""
        if self._write_joints() and self._hand >= 0:
            self._check_proximity()

    def _write_joints(self) -> bool:
        """Write this instant's joint positions into PyBullet; False if nothing changed.

        Positions come from the kinematic profile in closed form, so the model is exact at
        whatever instant it is asked about, not only at steps.
        """
        if self._p is None or self._client < 0:
            return False
        q = self.joints()
        if self._synced is not None and np.array_equal(q, self._synced):
            return False
        for index, angle in zip(self._joint_indices, q, strict=True):
            self._p.resetJointState(self._body, index, float(angle), physicsClientId=self._client)
        self._synced = q.copy()
        if self._marker >= 0:
            self._p.resetBasePositionAndOrientation(
                self._marker, self._read_tcp().tolist(), (0, 0, 0, 1),
                physicsClientId=self._client,
            )
        return True

    def _require(self) -> Any:
        if self._p is None or self._client < 0:
            raise RuntimeError("the pybullet robot is not open")
        return self._p


def _xyz(point: np.ndarray) -> tuple[float, float, float]:
    return (float(point[0]), float(point[1]), float(point[2]))
