"""``drive`` mode: reachflow sequences the workcell's motions itself.

Each waypoint is one asynchronous ``moveJ`` (the robot comes to rest at every waypoint,
like the kinematic robot), a pause is ``stopJ`` at a comfortable deceleration, and a
resume issues the ``moveJ`` to the same waypoint again. ur_rtde's
``RTDEControlInterface`` uploads its own URScript to run these, which **replaces the
pendant program** while reachflow drives.

The mode talks to the arm through :class:`MotionBackend`, a small protocol around
``RTDEControlInterface``: :class:`UrControlMotion` in production, a simulated arm in the
tests. Joint positions and velocities come from the RTDE receive link, as in the other
modes.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Protocol

from reachflow.api import ComponentError, RobotStatus, native_output_to_log
from reachflow_ur.link import LinkLost, import_ur_rtde, port_open
from reachflow_ur.rtde_state import RTDE_PORT, RtdeSample

Warn = Callable[[str], None]

STEADY_RAD_S = 0.005
"""Joint speed (norm) below which the arm stands still."""
START_GRACE_S = 0.05
"""An asynchronous move may report 'not running' for a cycle or two after it was sent."""


class MotionBackend(Protocol):
    """What drive mode needs from ``RTDEControlInterface``."""

    def connect(self) -> None:
        """Open the control interface (uploads the control script); raise ComponentError."""

    def move_joints(self, q: Sequence[float], speed: float, acceleration: float) -> None:
        """Start an asynchronous joint move to ``q``; raise LinkLost when it is refused."""

    def stop_joints(self, deceleration: float) -> None:
        """Decelerate to rest at ``deceleration`` (rad/s²), asynchronously."""

    def busy(self) -> bool:
        """Whether an asynchronous move or stop is still executing."""

    def restore(self) -> None:
        """Reconnect after a loss (blocking; background thread)."""

    def close(self) -> None:
        """Stop the control script and disconnect."""


class UrControlMotion:
    """:class:`MotionBackend` on ur_rtde's ``RTDEControlInterface``."""

    def __init__(self, host: str, frequency: float | None) -> None:
        self.host = host
        self.frequency = frequency
        self._control: Any = None

    def connect(self) -> None:
        rtde_control = import_ur_rtde("rtde_control")
        if not port_open(self.host, RTDE_PORT, 2.0):
            raise ComponentError(f"cannot reach RTDE at {self.host}:{RTDE_PORT}; check `host:`")
        try:
            with native_output_to_log("reachflow_ur"):  # boost's own line when it fails
                self._control = rtde_control.RTDEControlInterface(
                    self.host, -1.0 if self.frequency is None else float(self.frequency)
                )
        except RuntimeError as exc:
            raise ComponentError(
                f"cannot start RTDE control of {self.host} ({' '.join(str(exc).split())}); "
                "is the robot on, in Remote Control (e-Series), and no other RTDE control "
                "client connected?"
            ) from None

    def move_joints(self, q: Sequence[float], speed: float, acceleration: float) -> None:
        if not self._call("moveJ", list(q), speed, acceleration, True):
            raise LinkLost("the controller refused moveJ (is the control script running?)")

    def stop_joints(self, deceleration: float) -> None:
        self._call("stopJ", deceleration, True)

    def busy(self) -> bool:
        return int(self._call("getAsyncOperationProgress")) >= 0

    def restore(self) -> None:
        if self._control is None:
            self.connect()
            return
        try:
            self._control.disconnect()
            if not self._control.reconnect():
                raise LinkLost(f"RTDE control of {self.host} did not reconnect")
        except RuntimeError as exc:
            raise LinkLost(f"RTDE control of {self.host}: {exc}") from None

    def close(self) -> None:
        control, self._control = self._control, None
        if control is None:
            return
        for method in ("stopScript", "disconnect"):
            with contextlib.suppress(RuntimeError):
                getattr(control, method)()

    def _call(self, method: str, *args: Any) -> Any:
        if self._control is None:
            raise LinkLost("RTDE control is not connected")
        try:
            return getattr(self._control, method)(*args)
        except RuntimeError as exc:
            raise LinkLost(f"RTDE control failed in {method}: {exc}") from None


class DriveMode:
    """Waypoint sequencing, pause by stopJ, resume by reissuing the move."""

    def __init__(
        self,
        motion: MotionBackend,
        joint_states: Mapping[str, Sequence[float]],
        *,
        warn: Warn,
        speed_rad_s: float,
        acceleration_rad_s2: float,
        stop_deceleration_rad_s2: float,
        arrived_rad: float,
        command_timeout_s: float,
    ) -> None:
        self.motion = motion
        self._joint_states = {name: tuple(q) for name, q in joint_states.items()}
        self._warn = warn
        self._speed = speed_rad_s
        self._accel = acceleration_rad_s2
        self._decel = stop_deceleration_rad_s2
        self._arrived = arrived_rad
        self._timeout = command_timeout_s
        self._state = "idle"
        self._motion_name: str | None = None
        self._queue: list[str] = []
        self._target: str | None = None
        self._issued_at = -math.inf
        self._sample: RtdeSample | None = None
        self._reason = ""
        self._at: str | None = None

    # ------------------------------------------------------------------ lifecycle

    def connect(self) -> None:
        self.motion.connect()

    def first_sample(self, sample: RtdeSample) -> None:
        self._sample = sample
        self._at = self._pose_at(sample.q)

    def restore(self) -> None:
        self.motion.restore()

    def close(self) -> None:
        self.motion.close()

    def service(self) -> None:
        """Nothing to collect: replies come back as state on the receive link."""

    # ------------------------------------------------------------------ commands

    def execute(self, motion: str, waypoints: Sequence[str], now: float) -> RobotStatus:
        if self._state != "idle":
            raise RuntimeError(f"the robot is {self._state}; execute() needs it idle")
        unknown = [name for name in waypoints if name not in self._joint_states]
        if unknown:
            raise ComponentError(f"motion {motion!r}: unknown joint state {unknown[0]!r}")
        self._motion_name = motion
        self._queue = list(waypoints)
        self._state = "moving"
        self._reason = f"motion {motion}"
        if not self._next_waypoint(now):
            # Already at every waypoint: the motion completes on the next poll, never
            # inside execute().
            self._target = waypoints[-1] if waypoints else None
            self._issued_at = now
        return self.status()

    def pause(self, now: float) -> RobotStatus:
        if self._state == "moving":
            self.motion.stop_joints(self._decel)
            self._state, self._issued_at = "stopping", now
        return self.status()

    def resume(self, now: float) -> RobotStatus:
        if self._state in ("stopping", "paused") and self._target is not None:
            self._move_to(self._target, now)
            self._state = "moving"
        return self.status()

    def link_lost(self) -> None:
        """Nothing can be sent while the link is down: a move already issued runs on to
        its waypoint under the controller (and its safety functions)."""

    def link_restored(self) -> None:
        """Whatever was moving stopped: report paused, so the dispatcher resumes under its
        checks (a reissued moveJ goes to the same waypoint)."""
        if self._state in ("moving", "stopping"):
            self._state = "paused"
            self._reason = "robot link back"

    # ------------------------------------------------------------------ state

    def status(self) -> RobotStatus:
        idle = self._state == "idle"
        return RobotStatus(
            self._state,
            None if idle else self._target,
            None if idle else self._motion_name,
            (f"at {self._at}" if self._at else "ready") if idle else self._reason,
        )

    def update(self, sample: RtdeSample, now: float) -> RobotStatus:
        self._sample = sample
        if now - self._issued_at < START_GRACE_S:
            return self.status()
        if self._state == "moving" and not self.motion.busy():
            if self._target is None or self._reached(sample, self._target):
                self._at = self._target or self._at
                if not self._next_waypoint(now):
                    self._state, self._target, self._motion_name = "idle", None, None
            elif self._steady(sample):
                # The move ended short of its waypoint: something else stopped the arm (a
                # protective stop, the pendant). Report it paused; reachflow did not pause it.
                self._state = "paused"
                self._reason = f"stopped short of {self._target} (not by reachflow)"
                self._warn(f"the robot stopped before reaching {self._target}")
        elif self._state == "stopping" and self._steady(sample):
            self._state = "paused"
        return self.status()

    # ------------------------------------------------------------------ internals

    def _next_waypoint(self, now: float) -> bool:
        """Issue the move to the next waypoint not already reached; False when none is left."""
        q = self._sample.q if self._sample is not None else None
        while self._queue:
            name = self._queue.pop(0)
            self._target = name
            if q is not None and self._close_to(q, self._joint_states[name]):
                self._at = name  # already there: the next one
                continue
            self._move_to(name, now)
            return True
        return False

    def _move_to(self, name: str, now: float) -> None:
        self.motion.move_joints(self._joint_states[name], self._speed, self._accel)
        self._issued_at = now

    def _reached(self, sample: RtdeSample, name: str) -> bool:
        return self._close_to(sample.q, self._joint_states[name]) and self._steady(sample)

    def _close_to(self, q: Sequence[float], pose: Sequence[float]) -> bool:
        return max(abs(a - b) for a, b in zip(q, pose, strict=True)) <= self._arrived

    def _steady(self, sample: RtdeSample) -> bool:
        return math.sqrt(sum(v * v for v in sample.qd)) < STEADY_RAD_S

    def _pose_at(self, q: Sequence[float]) -> str | None:
        for name, pose in self._joint_states.items():
            if len(pose) == len(q) and self._close_to(q, pose):
                return name
        return None
