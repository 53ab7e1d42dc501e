"""A robot without hardware: moves through the workcell's joint states on the run's clock.

It stands in for a UR10 wherever a run needs a robot that takes time to move and time
to stop: demos, replays, tests, and the dispatcher's own evaluation. Every segment
between two waypoints is a synchronised joint-space move (all joints start and arrive
together along the straight line in joint space) with a trapezoidal speed profile, and
the robot comes to rest at each waypoint (a ``movej`` without blending). A pause
decelerates at the acceleration limit, as a real arm does, so a late pause still
travels ``v²/2a`` before it stands still.

Positions are computed in closed form from the profile at any instant; the periodic step
(``step_s``, 125 Hz like a CB3 controller) only decides when a waypoint is reached or a
stop is complete, so reported times lag the exact ones by less than one step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from reachflow.builtins.tasks.references import unknown_name
from reachflow.components import (
    ComponentContext,
    ComponentError,
    Robot,
    RobotStatus,
    checked_speed_scale,
)
from reachflow.settings import Settings, option

if TYPE_CHECKING:
    from reachflow.clock import Timer

UR10_MAX_JOINT_SPEED_DEG_S = (120.0, 120.0, 180.0, 180.0, 180.0, 180.0)
"""UR10 joint speed limits (base, shoulder, elbow, wrist 1–3)."""
DEFAULT_MAX_JOINT_ACCEL_DEG_S2 = (300.0,) * 6
"""Stops from full joint speed in 0.4–0.6 s: a comfortable, non-protective stop."""
DEFAULT_SPEED = 0.6
DEFAULT_STEP_S = 0.008

_SAME_POSE_RAD = 1e-9
"""Waypoints closer than this to where the robot stands are already reached."""


def _limits_option(default: Sequence[float], description: str) -> Any:
    """A per-joint limit: six positive numbers."""
    return option(
        tuple(default), exclusive_minimum=0, min_items=6, max_items=6, description=description
    )


# --------------------------------------------------------------------------- profiles


@dataclass(frozen=True)
class Profile:
    """Motion of the path parameter ``s`` (0 at the segment's start, 1 at its waypoint).

    Piecewise-constant acceleration from ``(t0, s0, v0)``: each phase is
    ``(duration_s, acceleration)``. ``s_end`` is where the profile comes to rest, used
    exactly at the end so rounding never leaves the robot a hair short of a waypoint.
    """

    t0: float
    s0: float
    v0: float
    phases: tuple[tuple[float, float], ...]
    s_end: float

    @property
    def end_t(self) -> float:
        return self.t0 + sum(duration for duration, _ in self.phases)

    def at(self, t: float) -> tuple[float, float]:
        """``(s, ds/dt)`` at time ``t``."""
        if t >= self.end_t:
            return self.s_end, 0.0
        s, v = self.s0, self.v0
        left = max(0.0, t - self.t0)
        for duration, accel in self.phases:
            dt = min(left, duration)
            s += v * dt + 0.5 * accel * dt * dt
            v += accel * dt
            left -= dt
            if left <= 0.0:
                break
        return min(s, self.s_end), max(v, 0.0)


def travel_profile(t0: float, s0: float, v0: float, vmax: float, amax: float) -> Profile:
    """Fastest motion from ``(s0, v0)`` to rest at ``s = 1`` within ``vmax`` and ``amax``.

    Accelerate to the peak speed, cruise, decelerate: a trapezoid, or a triangle when the
    distance is too short to reach ``vmax``. Starting faster than ``vmax`` (the speed scale
    was just lowered), it first decelerates to ``vmax`` at ``amax``: the speed stays
    continuous, only the acceleration steps.
    """
    distance = max(0.0, 1.0 - s0)
    v0 = max(v0, 0.0)
    if distance <= 0.0:
        return Profile(t0, 1.0, 0.0, (), 1.0)
    if v0 * v0 / (2.0 * amax) >= distance:
        # Already too fast to stop short of the waypoint (rounding, or a lower scale while
        # braking onto it anyway): brake onto it.
        return Profile(t0, s0, v0, ((2.0 * distance / v0, -v0 * v0 / (2.0 * distance)),), 1.0)
    if v0 > vmax * (1.0 + 1e-9):
        # Slow down to the new peak, cruise, brake: v0²/2a < distance was checked above.
        slow = (v0 - vmax) / amax
        cruise = (distance - v0 * v0 / (2.0 * amax)) / vmax
        return Profile(t0, s0, v0, ((slow, -amax), (cruise, 0.0), (vmax / amax, -amax)), 1.0)
    v0 = min(v0, vmax)
    accel_distance = (vmax * vmax - v0 * v0) / (2.0 * amax)
    brake_distance = vmax * vmax / (2.0 * amax)
    if accel_distance + brake_distance <= distance:
        peak = vmax
        cruise = (distance - accel_distance - brake_distance) / vmax
    else:
        peak = math.sqrt(amax * distance + 0.5 * v0 * v0)
        cruise = 0.0
    phases = ((peak - v0) / amax, amax), (cruise, 0.0), (peak / amax, -amax)
    return Profile(t0, s0, v0, phases, 1.0)


def stop_profile(t0: float, s0: float, v0: float, amax: float) -> Profile:
    """Decelerate from ``(s0, v0)`` to rest at ``amax``: takes v0/a, travels v0²/2a."""
    v0 = max(v0, 0.0)
    s_end = min(1.0, s0 + v0 * v0 / (2.0 * amax))
    return Profile(t0, s0, v0, ((v0 / amax, -amax),), s_end)


@dataclass(frozen=True)
class Segment:
    """A straight line in joint space from ``start`` to the waypoint ``target``.

    ``vmax`` and ``amax`` are limits on ``ds/dt`` and ``d²s/dt²`` set by the joint that
    would exceed its own limit first, which is what keeps the joints synchronised;
    ``vmax`` is at speed scale 1 (the profile uses ``vmax`` times the robot's scale).
    """

    target: str
    start: np.ndarray
    delta: np.ndarray
    vmax: float
    amax: float

    def joints(self, s: float) -> np.ndarray:
        return self.start + s * self.delta


# --------------------------------------------------------------------------- the robot


class KinematicRobot(Robot):
    """Simulated arm on the run's clock: trapezoidal joint-space moves, decelerating pauses."""

    type_name = "kinematic"
    supports_retreat = True
    description = (
        "A simulated robot without hardware: moves through the workcell's joint states on "
        "the run's clock with speed and acceleration limits (default: UR10)."
    )

    class Settings(Settings):
        speed: float = option(
            DEFAULT_SPEED,
            minimum=0.01,
            maximum=1.0,
            description="Fraction of each joint's maximum speed (the speed slider).",
        )
        max_joint_speed_deg_s: tuple[float, ...] = _limits_option(
            UR10_MAX_JOINT_SPEED_DEG_S,
            "Maximum speed of each joint at speed 1.0, degrees per second (UR10 default).",
        )
        max_joint_accel_deg_s2: tuple[float, ...] = _limits_option(
            DEFAULT_MAX_JOINT_ACCEL_DEG_S2,
            "Maximum acceleration of each joint, degrees per second squared; pauses "
            "decelerate at this rate.",
        )
        step_s: float = option(
            DEFAULT_STEP_S,
            exclusive_minimum=0,
            maximum=1.0,
            description="Control period in seconds (0.008 = 125 Hz, like a UR CB3).",
        )
        start: str | None = option(
            None, description="Joint state the robot starts at; default the first one."
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self._joint_states: dict[str, np.ndarray] = {}
        self._state = "idle"
        self._motion: str | None = None
        self._queue: list[str] = []
        self._target: str | None = None
        self._segment: Segment | None = None
        self._profile: Profile | None = None
        self._timer: Timer | None = None
        self._reported: RobotStatus | None = None
        self._q = np.zeros(0)
        self._at: str | None = None
        self._vmax = np.zeros(0)
        self._amax = np.zeros(0)
        self._step_s = DEFAULT_STEP_S
        self._scale = 1.0

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> None:
        workcell = self.context.workcell
        if not workcell.joint_states:
            raise ComponentError(
                "the kinematic robot needs joint states: add `joint_states:` to the workcell"
            )
        self._joint_states = {
            name: np.asarray(q, dtype=float) for name, q in workcell.joint_states.items()
        }
        joint_count = {len(q) for q in self._joint_states.values()}
        if len(joint_count) != 1:
            raise ComponentError("joint states have different numbers of joints; give each 6")
        (n,) = joint_count
        settings = self.settings
        vmax = self._limits("max_joint_speed_deg_s", settings.max_joint_speed_deg_s, n)
        self._vmax = np.radians(vmax) * settings.speed
        self._amax = np.radians(
            self._limits("max_joint_accel_deg_s2", settings.max_joint_accel_deg_s2, n)
        )
        self._step_s = settings.step_s
        start = settings.start if settings.start is not None else next(iter(self._joint_states))
        if start not in self._joint_states:
            raise ComponentError(unknown_name("start", start, "joint state", self._joint_states))
        self._q = self._joint_states[start].copy()
        self._at = start

    @staticmethod
    def _limits(key: str, values: Sequence[float], n: int) -> list[float]:
        if len(values) != n:
            raise ComponentError(f"{key}: give {n} positive numbers, one per joint")
        return list(values)

    def start(self) -> None:
        self._report()

    def stop(self) -> None:
        self._stop_stepping()

    def close(self) -> None:
        self._stop_stepping()

    # ------------------------------------------------------------------ commands

    def execute(self, motion: str, waypoints: Sequence[str]) -> None:
        if self._state != "idle":
            raise RuntimeError(f"the robot is {self._state}; execute() needs it idle")
        for i, name in enumerate(waypoints):
            if name not in self._joint_states:
                raise ComponentError(
                    unknown_name(f"motion {motion!r} waypoint {i}", name, "joint state",
                                 self._joint_states)
                )
        self._motion = motion
        self._queue = list(waypoints)
        self._state = "moving"
        if not self._next_segment(self.context.clock.now()):
            # Already at every waypoint: the motion still completes on the next step, so a
            # caller never sees a motion finish inside its own execute() call.
            self._target = waypoints[-1] if waypoints else None
        self._start_stepping()
        self._report()

    def pause(self) -> None:
        if self._state != "moving":
            return
        now = self.context.clock.now()
        if self._segment is None or self._profile is None:
            self._state = "paused"
        else:
            s, v = self._profile.at(now)
            self._profile = stop_profile(now, s, v, self._segment.amax)
            self._state = "stopping"
        self._report()

    def resume(self) -> None:
        if self._state not in ("stopping", "paused"):
            return
        now = self.context.clock.now()
        if self._segment is not None and self._profile is not None:
            s, v = self._profile.at(now)
            self._profile = self._travel(now, s, v)
        self._state = "moving"
        self._start_stepping()
        self._report()

    def retreat(self, motion: str, joint_state: str) -> None:
        """Give up the present motion and go to ``joint_state`` (the ``yield`` reaction):
        decelerate along the path at the acceleration limit, then head straight there.

        One continuous move, reported as ``moving`` towards ``joint_state`` throughout,
        so nothing sees the arm stand still in between.
        """
        if joint_state not in self._joint_states:
            raise ComponentError(unknown_name("retreat", joint_state, "joint state",
                                              self._joint_states))
        now = self.context.clock.now()
        if self._segment is not None and self._profile is not None:
            if self._state == "moving":
                s, v = self._profile.at(now)
                self._profile = stop_profile(now, s, v, self._segment.amax)
            elif now >= self._profile.end_t:  # paused: at rest part-way along
                self._q = self._segment.joints(self._profile.s_end)
                self._at = None
                self._segment = self._profile = None
        self._motion = motion
        self._queue = [joint_state]
        self._target = joint_state
        self._state = "moving"
        if self._segment is None:
            self._next_segment(now)
        self._start_stepping()
        self._report()

    supports_speed_scale = True

    def set_speed_scale(self, scale: float) -> None:
        """Run at ``scale`` of the configured speed from now on (1 restores).

        Moving, the current segment is re-planned from its present ``s`` and speed with
        the new peak: a lower scale decelerates to it at the acceleration limit, a higher
        one accelerates. Stopping or paused, nothing changes now; the resume uses the
        scale. It persists across motions until changed.
        """
        scale = checked_speed_scale(scale)
        if scale == self._scale:
            return
        self._scale = scale
        if self._state == "moving" and self._segment is not None and self._profile is not None:
            now = self.context.clock.now()
            s, v = self._profile.at(now)
            self._profile = self._travel(now, s, v)

    @property
    def speed_scale(self) -> float:
        """The scale set by :meth:`set_speed_scale` (1.0 until then)."""
        return self._scale

    def _travel(self, t0: float, s0: float, v0: float) -> Profile:
        """The current segment's profile from ``(s0, v0)`` at the present scale."""
        assert self._segment is not None
        return travel_profile(
            t0, s0, v0, self._segment.vmax * self._scale, self._segment.amax
        )

    def status(self) -> RobotStatus:
        return RobotStatus(
            state=self._state,
            target=self._target if self._state != "idle" else None,
            motion=self._motion if self._state != "idle" else None,
            reason=f"at {self._at}" if self._state == "idle" and self._at else "",
        )

    # ------------------------------------------------------------------ observation

    def joints(self) -> np.ndarray:
        """Joint positions now (radians), exact between steps."""
        if self._segment is None or self._profile is None:
            return self._q.copy()
        s, _ = self._profile.at(self.context.clock.now())
        return self._segment.joints(s)

    def stop_joints(self) -> np.ndarray:
        """Where the joints come to rest if paused now: a pause decelerates along the
        path at the acceleration limit, so it still carries the arm this far."""
        if self._segment is None or self._profile is None:
            return self._q.copy()
        now = self.context.clock.now()
        s, v = self._profile.at(now)
        if self._state == "moving":
            rest = stop_profile(now, s, v, self._segment.amax)
        else:
            rest = self._profile
        return self._segment.joints(rest.s_end)

    def joint_velocities(self) -> np.ndarray:
        """Joint velocities now (radians per second)."""
        if self._segment is None or self._profile is None:
            return np.zeros_like(self._q)
        _, v = self._profile.at(self.context.clock.now())
        return self._segment.delta * v

    # ------------------------------------------------------------------ stepping

    def _next_segment(self, t0: float) -> bool:
        """Head for the next queued waypoint that is not where the robot stands."""
        self._segment = self._profile = None
        while self._queue:
            name = self._queue.pop(0)
            delta = self._joint_states[name] - self._q
            self._target = name
            moving = np.abs(delta) > _SAME_POSE_RAD
            if not moving.any():
                self._at = name
                continue
            span = np.abs(delta[moving])
            vmax = float(np.min(self._vmax[moving] / span))
            amax = float(np.min(self._amax[moving] / span))
            self._segment = Segment(name, self._q.copy(), delta, vmax, amax)
            self._profile = self._travel(t0, 0.0, 0.0)
            return True
        return False

    def _step(self) -> None:
        now = self.context.clock.now()
        if self._state == "moving":
            while self._segment is not None and self._profile is not None:
                if now < self._profile.end_t:
                    break
                arrived = self._profile.end_t
                if self._profile.s_end >= 1.0:
                    self._q = self._joint_states[self._segment.target].copy()
                    self._at = self._segment.target
                else:  # a retreat's braking phase ended short of the waypoint
                    self._q = self._segment.joints(self._profile.s_end)
                    self._at = None
                # The next segment starts when this one ended, not at this step, so step
                # quantisation never accumulates along a motion.
                self._next_segment(arrived)
            if self._segment is None:
                self._state = "idle"
                self._motion = None
                self._target = None
                self._stop_stepping()
        elif self._state == "stopping" and (self._profile is None or now >= self._profile.end_t):
            self._state = "paused"
            self._stop_stepping()
        self._report()

    def _start_stepping(self) -> None:
        if self._timer is None:
            self._timer = self.context.clock.call_every(self._step_s, self._step)

    def _stop_stepping(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None

    def _report(self) -> None:
        status = self.status()
        if status != self._reported:
            self._reported = status
            self.notify(status)
