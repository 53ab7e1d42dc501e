"""The ``ur-rtde`` robot's options, declared once: the schema the host validates with line
numbers, and the typed values the backend reads."""

from __future__ import annotations

from typing import Literal

from reachflow.api import UR_MODELS, Settings, option
from reachflow_ur.rtde_state import (
    DASHBOARD_PORT,
    LOWER_USER_INT_REGISTERS,
    UPPER_USER_INT_REGISTERS,
)

MIN_SLIDER_FRACTION = 0.01
"""Never 0.0: a zero slider has been reported to protective-stop the next change."""

_REGISTERS = [*LOWER_USER_INT_REGISTERS, *UPPER_USER_INT_REGISTERS]


class UrSettings(Settings):
    """The options of one ``ur-rtde`` robot."""

    host: str = option(min_length=1, description="The controller's IP address or host name.")
    arm: str = option(
        "ur10",
        enum=sorted(UR_MODELS),
        description="The arm's model: its published DH table places the arm's surface for "
        "the conflict check, `critical_map: auto` and the distance guard. Checked against "
        "the TCP the controller reports as the arm moves (a warning names a better fit).",
    )
    mode: Literal["supervise", "slow", "drive"] = option(
        "supervise",
        description="supervise: the pendant program runs the task, reachflow pauses/plays it "
        "through the Dashboard server. slow: reachflow turns the speed slider down instead of "
        "pausing. drive: reachflow moves the robot itself with moveJ (replaces the pendant "
        "program).",
    )
    frequency: float | None = option(
        None,
        exclusive_minimum=0,
        maximum=500,
        description="RTDE rate in Hz; default 125 on CB3, 500 on e-Series. Not above the "
        "controller's.",
        default_text="125 CB3, 500 e-Series",
    )
    dashboard_port: int = option(
        DASHBOARD_PORT,
        minimum=1,
        maximum=65535,
        description="Dashboard server port (supervise mode).",
    )
    target_register: int | None = option(
        None,
        enum=_REGISTERS,
        description="Output int register (12–19, or 36–43) the pendant program sets to the "
        "index of the joint state it is moving to (-1: none). Without it the target is found "
        "by matching joint positions and velocities to the joint states.",
        default_text="none: joint matching",
    )
    match_min_cos: float = option(
        0.95,
        exclusive_minimum=0.0,
        maximum=1.0,
        description="Matching: minimum cosine between the joint velocity and the direction "
        "to a joint state for that state to count as the target.",
    )
    match_min_speed_rad_s: float = option(
        0.02,
        exclusive_minimum=0.0,
        description="Matching: joint speed (norm, rad/s) below which the arm counts as "
        "standing still and keeps its last target.",
    )
    arrived_rad: float = option(
        0.01,
        exclusive_minimum=0.0,
        description="Largest joint error (rad) at which the arm is at a joint state.",
    )
    poll_s: float = option(
        0.008,
        exclusive_minimum=0.0,
        maximum=0.1,
        description="How often the run thread reads the RTDE state, seconds.",
    )
    link_timeout_s: float = option(
        0.2,
        exclusive_minimum=0.0,
        maximum=5.0,
        description="The link counts as lost when the RTDE timestamp has not advanced for "
        "this long.",
    )
    command_timeout_s: float = option(
        1.0,
        exclusive_minimum=0.0,
        maximum=10.0,
        description="Time allowed for a pause or resume to show in the robot state (and for a "
        "Dashboard reply) before it is reported.",
    )
    reconnect_initial_s: float = option(
        0.5,
        exclusive_minimum=0.0,
        description="First wait between reconnect attempts; the wait doubles each try.",
    )
    reconnect_max_s: float = option(
        5.0, exclusive_minimum=0.0, description="Longest wait between reconnect attempts."
    )
    pause_on_link_loss: bool = option(
        True,
        description="supervise: when the RTDE stream stops but the Dashboard server still "
        "answers, pause the program (it then resumes only after fresh state).",
    )
    slow_fraction: float = option(
        0.05,
        minimum=MIN_SLIDER_FRACTION,
        maximum=1.0,
        description="slow: speed slider fraction while the operator reaches into the robot's "
        "area (never 0; at least 0.01).",
    )
    resume_fraction: float | None = option(
        None,
        minimum=MIN_SLIDER_FRACTION,
        maximum=1.0,
        description="slow: slider fraction to return to; default: its value at start.",
        default_text="the slider at start",
    )
    speed: float = option(
        0.6,
        minimum=MIN_SLIDER_FRACTION,
        maximum=1.0,
        description="drive: fraction of max_joint_speed_rad_s for moveJ.",
    )
    max_joint_speed_rad_s: float = option(
        2.09,
        exclusive_minimum=0.0,
        maximum=3.14,
        description="drive: leading-axis joint speed at speed 1.0 (UR10 base: 2.09).",
    )
    acceleration_rad_s2: float = option(
        1.4,
        exclusive_minimum=0.0,
        maximum=40.0,
        description="drive: moveJ leading-axis acceleration.",
    )
    stop_deceleration_rad_s2: float = option(
        4.0,
        exclusive_minimum=0.0,
        maximum=40.0,
        description="Leading-axis deceleration of a pause (a comfortable stop, not a "
        "protective stop): drive's stopJ uses it; every mode forecasts from it where a "
        "pause leaves the arm.",
    )
    base_position: tuple[float, float, float] = option(
        (0.0, 0.0, 0.0),
        description="The robot base in the workcell frame, metres (reachflow teach base "
        "writes it).",
    )
    base_rpy_deg: tuple[float, float, float] = option(
        (0.0, 0.0, 0.0),
        description="The robot base's roll, pitch, yaw in the workcell frame, degrees.",
    )

    @property
    def move_speed_rad_s(self) -> float:
        return self.speed * self.max_joint_speed_rad_s
