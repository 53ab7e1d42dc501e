"""The ``ur-rtde`` robot: a Universal Robots arm over RTDE (and the Dashboard server).

Everything here runs on the run thread: a clock timer (``poll_s``) reads the latest RTDE
state that ur_rtde's own receive thread keeps, services the mode's link (Dashboard
replies), and reports every change to the dispatcher. Only reconnecting runs elsewhere
(:mod:`reachflow_ur.reconnect`), and the links are not touched by the run thread while
it does.

On a lost link the robot reports ``lost`` and the dispatcher stops commanding it; when
the links are back, the first report is built from fresh RTDE state, so a program is
never resumed on the strength of what it was doing before the loss.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol

from reachflow.api import (
    Capsule,
    ComponentContext,
    ComponentError,
    Robot,
    RobotGeometry,
    RobotStatus,
    ToolPosition,
    URArm,
    checked_speed_scale,
)
from reachflow_ur.geometry import ArmModelCheck, UrArmGeometry
from reachflow_ur.link import LinkLost, RtdeReceiver
from reachflow_ur.options import UrSettings
from reachflow_ur.reconnect import Reconnector
from reachflow_ur.rtde_state import RtdeSample
from reachflow_ur.speed import SpeedSlider

if TYPE_CHECKING:
    from reachflow.api import Timer
    from reachflow_ur.drive import MotionBackend


class Mode(Protocol):
    """What :class:`UrRobot` needs of a mode (pendant modes, drive mode)."""

    def connect(self) -> None: ...
    def first_sample(self, sample: RtdeSample) -> None: ...
    def update(self, sample: RtdeSample, now: float) -> RobotStatus: ...
    def service(self) -> None: ...
    def execute(self, motion: str, waypoints: Sequence[str], now: float) -> RobotStatus: ...
    def pause(self, now: float) -> RobotStatus: ...
    def resume(self, now: float) -> RobotStatus: ...
    def status(self) -> RobotStatus: ...
    def link_lost(self) -> None: ...
    def link_restored(self) -> None: ...
    def restore(self) -> None: ...
    def close(self) -> None: ...


class UrRobot(Robot):
    """A UR10 / UR e-Series supervised over RTDE; see the plugin's README for the modes."""

    type_name = "ur-rtde"
    description = (
        "A Universal Robots arm (CB3 or e-Series) over RTDE: supervise pauses and plays the "
        "pendant program through the Dashboard server, slow turns the speed slider down, "
        "drive moves the robot itself with moveJ."
    )
    Settings = UrSettings
    settings: UrSettings
    provides = (ToolPosition, RobotGeometry)
    supports_speed_scale = True
    """In supervise mode, through the speed slider (:mod:`reachflow_ur.speed`)."""

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self._joint_states: dict[str, tuple[float, ...]] = {}
        self._receiver: RtdeReceiver | None = None
        self._mode: Mode | None = None
        self._reconnector: Reconnector | None = None
        self._timer: Timer | None = None
        self._lost_reason: str | None = None
        self._status = RobotStatus("idle", reason="not connected")
        self._reported: RobotStatus | None = None
        self._slider: SpeedSlider | None = None
        s = self.settings
        self._arm = UrArmGeometry(
            s.arm, s.base_position, s.base_rpy_deg, s.stop_deceleration_rad_s2
        )
        self._model_check = ArmModelCheck(self._arm)
        self.supports_speed_scale = s.mode == "supervise"  # type: ignore[misc]
        """Only supervise mode has the slider free to scale; slow uses it as the brake."""

    # ------------------------------------------------------------------ factories

    def make_slider(self) -> SpeedSlider:
        """supervise mode's speed scaling (tests may replace its IO factory)."""
        return SpeedSlider(self.settings.host)

    def make_receiver(self) -> RtdeReceiver:
        """The RTDE receive link (tests replace it)."""
        s = self.settings
        return RtdeReceiver(
            s.host,
            frequency=s.frequency,
            target_register=s.target_register,
            timeout_s=s.link_timeout_s,
        )

    def make_mode(self) -> Mode:
        """The mode's state machine with the link it commands through."""
        from reachflow_ur.brakes import DashboardBrake, SliderBrake
        from reachflow_ur.drive import DriveMode

        s = self.settings
        if s.mode == "drive":
            return DriveMode(
                self.make_motion(),
                self._joint_states,
                warn=self.warn,
                speed_rad_s=s.move_speed_rad_s,
                acceleration_rad_s2=s.acceleration_rad_s2,
                stop_deceleration_rad_s2=s.stop_deceleration_rad_s2,
                arrived_rad=s.arrived_rad,
                command_timeout_s=s.command_timeout_s,
            )
        brake: Any
        if s.mode == "slow":
            brake = SliderBrake(
                s.host, slow_fraction=s.slow_fraction, resume_fraction=s.resume_fraction
            )
        else:
            brake = DashboardBrake(
                s.host,
                s.dashboard_port,
                warn=self.warn,
                timeout_s=s.command_timeout_s,
                pause_on_link_loss=s.pause_on_link_loss,
            )
        return self._pendant_mode(brake)

    def make_motion(self) -> MotionBackend:
        """drive mode's arm: ``RTDEControlInterface`` (tests replace it)."""
        from reachflow_ur.drive import UrControlMotion

        return UrControlMotion(self.settings.host, self.settings.frequency)

    def _pendant_mode(self, brake: Any) -> Mode:
        from reachflow_ur.pendant import PendantMode

        s = self.settings
        return PendantMode(
            brake,
            self._joint_states,
            warn=self.warn,
            target_register=s.target_register,
            command_timeout_s=s.command_timeout_s,
            match_min_cos=s.match_min_cos,
            match_min_speed_rad_s=s.match_min_speed_rad_s,
            arrived_rad=s.arrived_rad,
        )

    # ------------------------------------------------------------------ lifecycle

    def open(self) -> None:
        workcell = self.context.workcell
        self._joint_states = _joint_states(workcell.joint_states, self.joint_count)
        # Whether the workcell's task suits the mode is checked at validation
        # (reachflow_ur.checks), so a file that cannot run never gets this far.
        self._receiver = self.make_receiver()
        self._mode = self.make_mode()
        self._mode.connect()
        try:
            self._receiver.open()
            sample = self._receiver.read()
        except LinkLost as exc:
            raise ComponentError(str(exc)) from None
        self._mode.first_sample(sample)
        self._arm.observe(sample.q, sample.qd)
        self._check_arm_model(sample)
        if self.settings.mode == "supervise":
            self._slider = self.make_slider()
            self._slider.base = sample.speed_fraction
        self._status = self._mode.update(sample, self.context.clock.now())
        s = self.settings
        self._reconnector = Reconnector(
            self._restore, initial_s=s.reconnect_initial_s, max_s=s.reconnect_max_s
        )

    def start(self) -> None:
        if self._timer is None:
            self._timer = self.context.clock.call_every(self.settings.poll_s, self.poll)
        self._report()

    def stop(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None
        # A program paused (or slowed) at the end stays so: failing towards a stopped
        # robot. No warning event here: stop() runs after the run's summary event.

    def close(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None
        stuck = self._reconnector is not None and not self._reconnector.stop()
        if stuck:
            return  # the reconnect thread still holds the links; leave them to it
        if self._mode is not None:
            self._mode.close()
        if self._slider is not None:
            self._slider.close()
        if self._receiver is not None:
            self._receiver.close()

    # ------------------------------------------------------------------ commands

    def execute(self, motion: str, waypoints: Sequence[str]) -> None:
        self._command(lambda mode, now: mode.execute(motion, waypoints, now))

    def pause(self) -> None:
        self._command(lambda mode, now: mode.pause(now))

    def resume(self) -> None:
        self._command(lambda mode, now: mode.resume(now))

    def status(self) -> RobotStatus:
        return self._status

    def set_speed_scale(self, scale: float) -> None:
        """supervise mode: the speed slider at ``scale`` of the operator's setting (the
        controller ramps to it; the program keeps running). While the link is lost the
        scale is kept and set again once it is back."""
        scale = checked_speed_scale(scale)
        if self._slider is None:
            raise ComponentError(
                f"speed scaling works in mode: supervise; in mode: {self.settings.mode} "
                + ("the speed slider is the brake already" if self.settings.mode == "slow"
                   else "reachflow drives moveJ at move_speed_rad_s")
            )
        self._slider.scale = scale
        if self._lost_reason is not None:
            return
        try:
            self._slider.set(scale)
        except LinkLost as exc:
            self._on_link_lost(str(exc))

    def base_pose(self) -> tuple[Sequence[float], Sequence[float]]:
        """The configured base pose (:class:`~reachflow.api.ToolPosition`)."""
        return self.settings.base_position, self.settings.base_rpy_deg

    def tool_position(self) -> tuple[float, float, float]:
        """The controller's actual TCP position (its TCP offset as set on the pendant),
        in the robot's base frame: :class:`~reachflow.api.ToolPosition`."""
        if self._receiver is None or self._lost_reason is not None:
            raise ComponentError(
                f"the robot link is {'lost' if self._receiver else 'not open'}: "
                "no tool position"
            )
        try:
            return self._receiver.tcp_position()
        except LinkLost as exc:
            raise ComponentError(str(exc)) from None

    @classmethod
    def surface_for(cls, options: Mapping[str, Any]) -> URArm:
        s = cls.Settings.from_options(options)
        return UrArmGeometry(
            s.arm, s.base_position, s.base_rpy_deg, s.stop_deceleration_rad_s2
        ).surface_model()

    # RobotGeometry: the arm as the controller last streamed it (the last values while
    # the link is lost, when the dispatcher no longer commands it anyway).

    def joints(self) -> Sequence[float]:
        return self._arm.joints()

    def joint_velocities(self) -> Sequence[float]:
        return self._arm.joint_velocities()

    def stop_joints(self) -> Sequence[float]:
        return self._arm.stop_joints()

    def arm_capsules(self) -> Sequence[Capsule]:
        return self._arm.arm_capsules()

    def surface_model(self) -> URArm:
        return self._arm.surface_model()

    def _check_arm_model(self, sample: RtdeSample) -> None:
        """Warn once when ``arm:`` cannot be the arm that streams ``sample`` (a TCP read
        each time the arm has moved a good way, not every poll)."""
        assert self._receiver is not None
        if not self._model_check.due(sample.q):
            return
        try:
            tcp = self._receiver.tcp_position()
        except LinkLost:
            return  # the next poll reports the loss
        problem = self._model_check.observe(sample.q, tcp)
        if problem is not None:
            self.warn(problem)

    @property
    def link_lost(self) -> bool:
        return self._lost_reason is not None

    def warn(self, message: str) -> None:
        self.context.emit("warning", message=f"{self.context.yaml_path}: {message}")

    # ------------------------------------------------------------------ polling

    def poll(self) -> None:
        """One look at the robot: the clock timer calls this every ``poll_s``."""
        mode, receiver = self._mode, self._receiver
        if mode is None or receiver is None:
            return
        if self._lost_reason is not None:
            assert self._reconnector is not None
            if not self._reconnector.done():
                return
            self._lost_reason = None
            mode.link_restored()
            if self._slider is not None and self._slider.scale != 1.0:
                try:  # the scale persists across the loss
                    self._slider.set(self._slider.scale)
                except LinkLost as exc:
                    self._on_link_lost(str(exc))
                    return
        try:
            sample = receiver.read()
            mode.service()
        except LinkLost as exc:
            self._on_link_lost(str(exc))
            return
        self._arm.observe(sample.q, sample.qd)
        self._check_arm_model(sample)
        self._status = mode.update(sample, self.context.clock.now())
        self._report()

    def _command(self, action: Any) -> None:
        if self._mode is None or self._lost_reason is not None:
            return  # a lost robot is not commanded; the dispatcher knows it is lost
        try:
            self._status = action(self._mode, self.context.clock.now())
        except LinkLost as exc:
            self._on_link_lost(str(exc))
            return
        self._report()

    def _on_link_lost(self, reason: str) -> None:
        assert self._mode is not None and self._reconnector is not None
        self._lost_reason = reason
        self._mode.link_lost()
        previous = self._status
        self._status = RobotStatus(
            "lost", previous.target, previous.motion, f"{reason}; reconnecting"
        )
        self._report()
        self._reconnector.start()

    def _restore(self) -> None:
        """Background thread: every link again, RTDE receive first (it proves the robot)."""
        assert self._receiver is not None and self._mode is not None
        self._receiver.restore()
        self._mode.restore()
        if self._slider is not None:
            self._slider.restore()

    def _report(self) -> None:
        if self._status != self._reported:
            self._reported = self._status
            self.notify(self._status)


def _joint_states(
    joint_states: Mapping[str, Sequence[float]], joint_count: int
) -> dict[str, tuple[float, ...]]:
    if not joint_states:
        raise ComponentError(
            "the ur-rtde robot needs `joint_states:` (teach them with "
            "`reachflow teach joints WORKCELL NAME`)"
        )
    wrong = [name for name, q in joint_states.items() if len(q) != joint_count]
    if wrong:
        raise ComponentError(
            f"joint state {wrong[0]!r} has {len(joint_states[wrong[0]])} values; a UR arm "
            f"has {joint_count} joints"
        )
    return {name: tuple(float(v) for v in q) for name, q in joint_states.items()}
