"""``reachflow teach joints WORKCELL NAME``: save where the arm is as a named joint state.

Move the arm by hand (freedrive: hold the teach button on the pendant, or the
freedrive button on the e-Series arm), let go, and run the command. It reads the actual
joint positions over RTDE, checks that the arm stands still and no program is moving it,
shows the values and, after you confirm, writes them under ``joint_states`` in the
workcell, changing nothing else in the file (see :mod:`reachflow_ur.yaml_edit`).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from reachflow_ur.rtde_state import PLAYING, RESUMING

EXIT_OK, EXIT_FAILED, EXIT_INVALID = 0, 1, 2
STILL_RAD_S = 0.01
"""Joint speed (norm) above which the arm is still moving: not a pose to save."""
SETTLE_S = 0.1

JointReader = Callable[[str, float | None], tuple[float, ...]]


class TeachError(Exception):
    """A user-facing failure of the teach command: one line, with an exit status."""

    def __init__(self, message: str, code: int = EXIT_FAILED) -> None:
        super().__init__(message)
        self.code = code


def add_teach_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add ``teach joints`` under the core's ``teach`` command (which has ``teach areas``)."""
    teach = subparsers.choices["teach"]
    what = next(a for a in teach._actions if isinstance(a, argparse._SubParsersAction))
    p = what.add_parser(
        "joints",
        help="save the UR arm's current joint positions as a joint state (ur-rtde)",
        description=(
            "Read the arm's actual joint positions over RTDE (move it in freedrive first) "
            "and write them under joint_states.NAME in the workcell, keeping its comments "
            "and layout. Asks before writing."
        ),
    )
    p.add_argument("workcell", type=Path, help="workcell YAML file to write into")
    p.add_argument("name", help="joint-state name (added, or replaced when it exists)")
    # `dest` is not `host`: the CLI keeps its plugin host in `args.host`.
    p.add_argument("--host", dest="robot_host", metavar="HOST",
                   help="controller address (default: robot.host in the workcell)")
    p.add_argument("--yes", "-y", action="store_true", help="write without asking")
    p.set_defaults(func=cmd_teach_joints)


def cmd_teach_joints(args: argparse.Namespace) -> int:
    try:
        return teach_joints(args.workcell, args.name, host=args.robot_host, assume_yes=args.yes)
    except TeachError as exc:
        print(f"reachflow: error: {exc}", file=sys.stderr)
        return exc.code


def teach_joints(
    workcell: Path,
    name: str,
    *,
    host: str | None = None,
    assume_yes: bool = False,
    read: JointReader | None = None,
    ask: Callable[[str], str] = input,
    out: Any = None,
) -> int:
    """The command's work; ``read`` and ``ask`` are replaceable for tests."""
    from reachflow_ur.yaml_edit import (
        MAX_FILE_BYTES,
        YamlEditError,
        format_radians,
        load_round_trip,
        plain,
        set_joint_state,
        write_atomically,
    )

    out = out or sys.stdout
    file = str(workcell)
    text = _read_text(workcell, MAX_FILE_BYTES)
    try:
        data = plain(load_round_trip(text, file))
        host, frequency = _robot_address(data, host, file)
        set_joint_state(text, name, [0.0] * 6, file)  # the name and the file can be edited
    except YamlEditError as exc:
        raise TeachError(str(exc), EXIT_INVALID) from None
    q = (read or read_joints)(host, frequency)
    shown = ", ".join(format_radians(v) for v in q)
    print(f"joint_states.{name}: [{shown}]  (radians, read from {host})", file=out)
    states = data.get("joint_states")
    old = states.get(name) if isinstance(states, dict) else None
    if old is not None:
        print(f"  replaces: {old}", file=out)
    if not assume_yes and not _confirmed(ask, f"Write joint_states.{name} to {file}? [y/N] "):
        print("not written", file=out)
        return EXIT_FAILED
    try:
        edited = set_joint_state(text, name, q, file)
    except YamlEditError as exc:
        raise TeachError(str(exc), EXIT_INVALID) from None
    try:
        write_atomically(workcell, edited)
    except OSError as exc:
        raise TeachError(f"{file}: cannot write: {exc.strerror or exc}") from None
    print(f"wrote joint_states.{name} to {file}", file=out)
    return EXIT_OK


def read_joints(host: str, frequency: float | None) -> tuple[float, ...]:
    """The arm's joint positions, once it has stood still for a moment (RTDE receive)."""
    from reachflow_ur.link import LinkLost, RtdeReceiver

    receiver = RtdeReceiver(host, frequency=frequency, target_register=None, timeout_s=1.0)
    try:
        receiver.open()
        time.sleep(SETTLE_S)
        sample = receiver.read()
    except LinkLost as exc:
        raise TeachError(str(exc)) from None
    finally:
        receiver.close()
    if sample.runtime_state in (PLAYING, RESUMING):
        raise TeachError(
            "a program is playing on the robot: stop it on the pendant, move the arm by "
            "hand (freedrive) and run this again"
        )
    if math.sqrt(sum(v * v for v in sample.qd)) > STILL_RAD_S:
        raise TeachError("the arm is moving: hold it still at the pose and run this again")
    if len(sample.q) != 6 or not all(math.isfinite(v) for v in sample.q):
        raise TeachError(f"the controller sent unusable joint positions: {list(sample.q)}")
    return tuple(float(v) for v in sample.q)


def _read_text(path: Path, limit: int) -> str:
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise TeachError(f"{path}: no such file; check the path", EXIT_INVALID) from None
    except OSError as exc:
        raise TeachError(f"{path}: cannot read: {exc.strerror or exc}", EXIT_INVALID) from None
    if len(raw) > limit:
        raise TeachError(f"{path}: larger than a workcell file can be", EXIT_INVALID)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise TeachError(f"{path}: not UTF-8 text", EXIT_INVALID) from None


def _robot_address(data: Any, host: str | None, file: str) -> tuple[str, float | None]:
    from reachflow_ur.yaml_edit import YamlEditError

    robot = data.get("robot") if isinstance(data, dict) else None
    frequency = robot.get("frequency") if isinstance(robot, dict) else None
    if host:
        return host, frequency
    if not isinstance(robot, dict) or robot.get("type") != "ur-rtde":
        raise YamlEditError(
            f"{file}: robot: teaching joints reads a UR arm: give `robot: {{type: ur-rtde, "
            "host: ...}}` in the workcell, or --host"
        )
    if not robot.get("host"):
        raise YamlEditError(f"{file}: robot.host: missing; give the controller's address")
    return str(robot["host"]), frequency


def _confirmed(ask: Callable[[str], str], prompt: str) -> bool:
    try:
        answer = ask(prompt)
    except EOFError:
        return False
    return answer.strip().lower() in ("y", "yes")
