"""The ``ur-rtde`` robot's options: JSON Schema (validated with line numbers by the host) and
the parsed values the backend uses."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from reachflow_ur.rtde_state import (
    DASHBOARD_PORT,
    LOWER_USER_INT_REGISTERS,
    UPPER_USER_INT_REGISTERS,
)

MODES = ("supervise", "slow", "drive")
MIN_SLIDER_FRACTION = 0.01
"""Never 0.0: a zero slider has been reported to protective-stop the next change."""

_REGISTERS = [*LOWER_USER_INT_REGISTERS, *UPPER_USER_INT_REGISTERS]


def _number(description: str, default: float, minimum: float = 0.0, *,
            exclusive: bool = True, maximum: float | None = None) -> dict[str, Any]:
    schema: dict[str, Any] = {"type": "number", "description": description, "default": default}
    schema["exclusiveMinimum" if exclusive else "minimum"] = minimum
    if maximum is not None:
        schema["maximum"] = maximum
    return schema


def _triple(description: str) -> dict[str, Any]:
    return {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3,
            "description": description, "default": [0.0, 0.0, 0.0]}


OPTIONS_SCHEMA: dict[str, Any] = {
    "type": "object",
    "additionalProperties": False,
    "required": ["host"],
    "properties": {
        "host": {
            "type": "string",
            "minLength": 1,
            "description": "The controller's IP address or host name.",
        },
        "mode": {
            "enum": list(MODES),
            "default": "supervise",
            "description": (
                "supervise: the pendant program runs the task, reachflow pauses/plays it "
                "through the Dashboard server. slow: reachflow turns the speed slider down "
                "instead of pausing. drive: reachflow moves the robot itself with moveJ "
                "(replaces the pendant program)."
            ),
        },
        "frequency": {
            "type": "number",
            "exclusiveMinimum": 0,
            "maximum": 500,
            "description": "RTDE rate in Hz; default 125 on CB3, 500 on e-Series.",
        },
        "dashboard_port": {
            "type": "integer",
            "minimum": 1,
            "maximum": 65535,
            "default": DASHBOARD_PORT,
            "description": "Dashboard server port (supervise mode).",
        },
        "target_register": {
            "enum": _REGISTERS,
            "description": (
                "Output int register (12–19, or 36–43) the pendant program sets to the index "
                "of the joint state it is moving to (-1: none). Without it the target is "
                "found by matching joint positions and velocities to the joint states."
            ),
        },
        "match_min_cos": _number(
            "Matching: minimum cosine between the joint velocity and the direction to a "
            "joint state for that state to count as the target.", 0.95, 0.0, maximum=1.0),
        "match_min_speed_rad_s": _number(
            "Matching: joint speed (norm, rad/s) below which the arm counts as standing "
            "still and keeps its last target.", 0.02),
        "arrived_rad": _number(
            "Largest joint error (rad) at which the arm is at a joint state.", 0.01),
        "poll_s": _number(
            "How often the run thread reads the RTDE state, seconds.", 0.008, maximum=0.1),
        "link_timeout_s": _number(
            "The link counts as lost when the RTDE timestamp has not advanced for this long.",
            0.2, maximum=5.0),
        "command_timeout_s": _number(
            "Time allowed for a pause or resume to show in the robot state (and for a "
            "Dashboard reply) before it is reported.", 1.0, maximum=10.0),
        "reconnect_initial_s": _number("First wait between reconnect attempts.", 0.5),
        "reconnect_max_s": _number("Longest wait between reconnect attempts.", 5.0),
        "pause_on_link_loss": {
            "type": "boolean",
            "default": True,
            "description": (
                "supervise: when the RTDE stream stops but the Dashboard server still "
                "answers, pause the program (it then resumes only after fresh state)."
            ),
        },
        "slow_fraction": _number(
            "slow: speed slider fraction while the operator reaches into the robot's area "
            "(never 0; at least 0.01).", 0.05, MIN_SLIDER_FRACTION, exclusive=False,
            maximum=1.0),
        "resume_fraction": {
            "type": "number",
            "minimum": MIN_SLIDER_FRACTION,
            "maximum": 1.0,
            "description": "slow: slider fraction to return to; default: its value at start.",
        },
        "speed": _number(
            "drive: fraction of max_joint_speed_rad_s for moveJ.", 0.6, MIN_SLIDER_FRACTION,
            exclusive=False, maximum=1.0),
        "max_joint_speed_rad_s": _number(
            "drive: leading-axis joint speed at speed 1.0 (UR10 base: 2.09).", 2.09,
            maximum=3.14),
        "acceleration_rad_s2": _number(
            "drive: moveJ leading-axis acceleration.", 1.4, maximum=40.0),
        "stop_deceleration_rad_s2": _number(
            "drive: stopJ deceleration for a pause (a comfortable stop, not a protective "
            "stop).", 4.0, maximum=40.0),
        # Where the arm stands (reachflow teach base writes these), declared as the
        # pybullet robot declares them.
        "base_position": _triple("The robot base in the workcell frame, metres."),
        "base_rpy_deg": _triple(
            "The robot base's roll, pitch, yaw in the workcell frame, degrees."),
    },
}


@dataclass(frozen=True)
class UrOptions:
    host: str
    mode: str = "supervise"
    frequency: float | None = None
    dashboard_port: int = DASHBOARD_PORT
    target_register: int | None = None
    match_min_cos: float = 0.95
    match_min_speed_rad_s: float = 0.02
    arrived_rad: float = 0.01
    poll_s: float = 0.008
    link_timeout_s: float = 0.2
    command_timeout_s: float = 1.0
    reconnect_initial_s: float = 0.5
    reconnect_max_s: float = 5.0
    pause_on_link_loss: bool = True
    slow_fraction: float = 0.05
    resume_fraction: float | None = None
    speed: float = 0.6
    max_joint_speed_rad_s: float = 2.09
    acceleration_rad_s2: float = 1.4
    stop_deceleration_rad_s2: float = 4.0
    base_position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    base_rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def parse(cls, options: Mapping[str, Any]) -> UrOptions:
        """Options the schema already validated; unknown keys were refused there."""
        fields = {k: v for k, v in options.items() if k in cls.__dataclass_fields__}
        for key in ("base_position", "base_rpy_deg"):
            if key in fields:
                fields[key] = tuple(float(v) for v in fields[key])
        return cls(**fields)

    @property
    def move_speed_rad_s(self) -> float:
        return self.speed * self.max_joint_speed_rad_s
