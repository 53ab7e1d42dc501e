"""What reachflow reads from a UR controller over RTDE, and what the numbers mean.

The controller streams one data package per control cycle (125 Hz on CB3, 500 Hz on
e-Series). reachflow subscribes to a short, explicit list of outputs instead of ur_rtde's
default list, so the same recipe works on every PolyScope version that has RTDE and a
misspelt register is refused by the controller at start, not guessed at.
"""

from __future__ import annotations

from dataclasses import dataclass

RTDE_PORT = 30004
"""Fixed by the controller; ur_rtde does not let a client choose it."""
DASHBOARD_PORT = 29999

CB3_FREQUENCY_HZ = 125.0
E_SERIES_FREQUENCY_HZ = 500.0
E_SERIES_MAJOR_VERSION = 5

# RTDE ``runtime_state``: the state of the program on the controller.
STOPPING, STOPPED, PLAYING, PAUSING, PAUSED, RESUMING = range(6)
RUNTIME_STATE_NAMES = {
    STOPPING: "stopping",
    STOPPED: "stopped",
    PLAYING: "playing",
    PAUSING: "pausing",
    PAUSED: "paused",
    RESUMING: "resuming",
}

# RTDE ``safety_mode``: anything but normal or reduced stops the program by itself.
SAFETY_MODE_NAMES = {
    1: "normal",
    2: "reduced",
    3: "protective stop",
    4: "recovery",
    5: "safeguard stop",
    6: "system emergency stop",
    7: "robot emergency stop",
    8: "violation",
    9: "fault",
    10: "validate joint id",
    11: "undefined safety mode",
    12: "automatic mode safeguard stop",
    13: "system three-position enabling stop",
}
SAFETY_OK = (1, 2)

LOWER_USER_INT_REGISTERS = range(12, 20)
"""Output int registers ur_rtde's receive interface reads in its lower range (12–19)."""
UPPER_USER_INT_REGISTERS = range(36, 44)
"""... and in its upper range (36–43), for cells whose fieldbus uses the lower one."""

BASE_VARIABLES = (
    "timestamp",
    "actual_q",
    "actual_qd",
    "runtime_state",
    "robot_mode",
    "safety_mode",
    "target_speed_fraction",
    "actual_TCP_pose",  # the tool position (reachflow teach base); every PolyScope has it
)


def int_register_variable(index: int) -> str:
    return f"output_int_register_{index}"


def recipe(target_register: int | None) -> list[str]:
    """The RTDE output recipe: the base variables and the target register, if any."""
    names = list(BASE_VARIABLES)
    if target_register is not None:
        names.append(int_register_variable(target_register))
    return names


@dataclass(frozen=True)
class RtdeSample:
    """One data package as reachflow uses it (radians, rad/s, fractions)."""

    timestamp: float
    """Seconds since the controller started; it advancing is what proves the link alive."""
    q: tuple[float, ...]
    qd: tuple[float, ...]
    runtime_state: int
    safety_mode: int = 1
    speed_fraction: float = 1.0
    """The speed slider (``target_speed_fraction``)."""
    register: int | None = None
    """The target register's value, when one is configured."""

    @property
    def program_running(self) -> bool:
        return self.runtime_state in (PLAYING, PAUSING, PAUSED, RESUMING)

    @property
    def safety_stopped(self) -> bool:
        return self.safety_mode not in SAFETY_OK

    @property
    def safety_text(self) -> str:
        return SAFETY_MODE_NAMES.get(self.safety_mode, f"safety mode {self.safety_mode}")
