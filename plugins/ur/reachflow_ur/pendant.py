"""``supervise`` and ``slow`` modes: the teach-pendant program runs the task; reachflow brakes it.

The program moves the robot by itself; reachflow only applies a *brake* (Dashboard
``pause``, or the speed slider turned down) and releases it again. What the robot is
doing is read back from RTDE every poll, never assumed from what was sent:

- ``runtime_state`` says whether the program plays (``moving``), is pausing
  (``stopping``), paused (``paused``) or stopped (``idle``);
- a brake command shows as ``stopping`` from the moment it is written until the state
  confirms it; if the controller has not confirmed it within ``command_timeout_s`` a
  warning is emitted and the real state is reported again, so the dispatcher asks again;
- reachflow resumes only a pause it applied itself: a program paused on the pendant or
  by a safety stop stays paused until someone presses play there.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Protocol

from reachflow.api import ComponentError, RobotStatus
from reachflow_ur.rtde_state import PAUSED, PAUSING, RtdeSample
from reachflow_ur.targets import MatchedTargets, RegisterTargets

Warn = Callable[[str], None]
PROGRAM_REASON = "pendant program"


class Brake(Protocol):
    """How a pendant mode slows or stops the program, and how it sees that it worked."""

    name: str
    """The verb, for messages: ``pause``, ``slow down``."""
    done_text: str
    """The state it leaves, for ``reason``: ``paused by reachflow`` …"""
    no_effect_hint: str
    """What to check when the controller did not follow a command."""

    def connect(self) -> None: ...
    def check_state(self, sample: RtdeSample) -> None: ...
    def apply(self) -> None: ...
    def release(self) -> None: ...
    def engaged(self, sample: RtdeSample) -> bool: ...
    def released(self, sample: RtdeSample) -> bool: ...
    def service(self) -> None: ...
    def pause_on_link_loss(self) -> bool: ...
    def restore(self) -> None: ...
    def close(self) -> None: ...


class PendantMode:
    """State, target and brake bookkeeping for a robot run by its pendant program."""

    def __init__(
        self,
        brake: Brake,
        joint_states: Mapping[str, Sequence[float]],
        *,
        warn: Warn,
        target_register: int | None,
        command_timeout_s: float,
        match_min_cos: float = 0.95,
        match_min_speed_rad_s: float = 0.02,
        arrived_rad: float = 0.01,
    ) -> None:
        self.brake = brake
        self._warn = warn
        self._timeout = command_timeout_s
        self._targets: RegisterTargets | MatchedTargets
        if target_register is not None:
            self._targets = RegisterTargets(list(joint_states), warn)
        else:
            self._targets = MatchedTargets(
                joint_states,
                min_cos=match_min_cos,
                min_speed_rad_s=match_min_speed_rad_s,
                arrived_rad=arrived_rad,
            )
        self._sample: RtdeSample | None = None
        self._target: str | None = None
        self._we_paused = False
        self._pending: str | None = None  # "apply" or "release", until the state shows it
        self._pending_since = 0.0
        self._status = RobotStatus("idle", reason="no state yet")

    # ------------------------------------------------------------------ lifecycle

    def connect(self) -> None:
        self.brake.connect()

    def first_sample(self, sample: RtdeSample) -> None:
        self.brake.check_state(sample)

    def restore(self) -> None:
        self.brake.restore()

    def close(self) -> None:
        self.brake.close()

    def service(self) -> None:
        self.brake.service()

    @property
    def paused_by_reachflow(self) -> bool:
        return self._we_paused

    # ------------------------------------------------------------------ commands

    def execute(self, motion: str, waypoints: Sequence[str], now: float) -> RobotStatus:
        raise ComponentError(
            "the ur-rtde robot in mode supervise/slow runs the pendant program and takes no "
            "motions from reachflow; remove `task:` or use `mode: drive`"
        )

    def pause(self, now: float) -> RobotStatus:
        if self._status.state == "moving" and self._pending != "apply":
            self.brake.apply()
            self._we_paused = True
            self._pending, self._pending_since = "apply", now
            self._status = RobotStatus("stopping", self._target, None, self.brake.done_text)
        return self._status

    def resume(self, now: float) -> RobotStatus:
        if self._status.state not in ("stopping", "paused"):
            return self._status
        if not self._we_paused:
            self._warn(
                "not resuming: the program was paused on the pendant or by the robot, not by "
                "reachflow; press play on the teach pendant"
            )
            return self._status
        sample = self._sample
        if sample is not None and sample.safety_stopped:
            self._warn(
                f"not resuming: the robot is in {sample.safety_text}; clear it on the pendant"
            )
            return self._status
        self.brake.release()
        self._we_paused = False
        self._pending, self._pending_since = "release", now
        self._status = RobotStatus("moving", self._target, None, PROGRAM_REASON)
        return self._status

    def link_lost(self) -> None:
        """The RTDE stream stopped: pause a playing program if the brake still works."""
        self._pending = None
        if self._status.state != "moving" or not self.brake.pause_on_link_loss():
            return
        try:
            self.brake.apply()
        except Exception as exc:  # the link is gone anyway; say so, keep going
            self._warn(f"could not {self.brake.name} the program after the link loss: {exc}")
            return
        self._we_paused = True

    def link_restored(self) -> None:
        self._pending = None

    # ------------------------------------------------------------------ state

    def status(self) -> RobotStatus:
        return self._status

    def update(self, sample: RtdeSample, now: float) -> RobotStatus:
        self._sample = sample
        self._target = self._targets.update(sample)
        if not sample.program_running:
            self._we_paused = False
            self._pending = None
            reason = sample.safety_text if sample.safety_stopped else "no program running"
            self._status = RobotStatus("idle", None, None, reason)
            return self._status
        state = self._state_of(sample)
        if self._pending == "apply":
            if self.brake.engaged(sample):
                self._pending = None
            elif now - self._pending_since > self._timeout:
                self._pending = None
                self._we_paused = False
                self._warn(
                    f"the robot did not {self.brake.name} within {self._timeout:g} s; "
                    f"{self.brake.no_effect_hint}"
                )
            else:
                state = "stopping"
        elif self._pending == "release":
            if self.brake.released(sample):
                self._pending = None
            elif now - self._pending_since > self._timeout:
                self._pending = None
                self._warn(
                    f"the robot did not resume within {self._timeout:g} s; it stays as it is "
                    f"({state}); {self.brake.no_effect_hint}"
                )
            else:
                state = "moving"
        self._status = RobotStatus(state, self._target, None, self._reason(state, sample))
        return self._status

    def _state_of(self, sample: RtdeSample) -> str:
        if sample.runtime_state == PAUSING:
            return "stopping"
        if sample.runtime_state == PAUSED:
            return "paused"
        if self._we_paused and self.brake.engaged(sample):
            return "paused"  # slow mode: still playing, at the slow fraction
        return "moving"

    def _reason(self, state: str, sample: RtdeSample) -> str:
        if state in ("stopping", "paused"):
            if sample.safety_stopped:
                return sample.safety_text
            if self._we_paused:
                return self.brake.done_text
            return "paused on the pendant"
        return PROGRAM_REASON
