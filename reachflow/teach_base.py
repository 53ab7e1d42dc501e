"""``reachflow teach base WORKCELL``: the robot's base in the workcell frame.

The sensor and the robot each measure the tool in their own frame; showing both the
same few spots ties the frames together. The operator moves the tool (with a coloured
marker on it, or held in the tracked hand) to N spread-out spots, in freedrive or by
jogging, and lets go; at each, the tool position the robot reports
(:class:`reachflow.services.ToolPosition`: a UR's actual TCP pose) is paired with the
still position the sensor sees (measured as ``teach areas`` measures a still hand). A
least-squares rigid fit (:mod:`reachflow.calibration.base_fit`) gives the base's pose,
with a residual per spot; one spot the others disagree with is named and can be
measured again. The fit is refused above 1 cm RMS. It is written as
``robot.base_position`` / ``robot.base_rpy_deg`` (:mod:`reachflow.teach_write`).

The sensor sees a marker ball's near surface, not its centre: ``--marker-radius``
moves each seen point that far further along the sensor's line of sight, onto the
centre (the TCP should be set there). A simulated arm (the ``pybullet`` robot) cannot
be moved by hand, so it is moved by naming a joint state at the prompt.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from reachflow.calibration.base_fit import (
    MAX_RMS_M,
    MIN_SPOT_DISTANCE_M,
    MIN_SPOTS,
    STANDS_OUT_M,
    BaseFit,
    fit_base,
    spread_problem,
)
from reachflow.calibration.rigid import RigidTransform
from reachflow.teach_areas import (
    NotMeasured,
    TeachSettings,
    _answer,
    format_metres,
    measure_still_hand,
)
from reachflow.teach_write import WorkcellFile, add_teach_parser, pose_lines, pose_numbers

if TYPE_CHECKING:
    from reachflow.clock import Clock
    from reachflow.components import Robot
    from reachflow.samples import HandSample
    from reachflow.services import ToolPosition

DEFAULT_POINTS = 6
DEFAULT_HOLD_S = 2.0
MAX_TOOL_MOVE_M = 0.002
"""The tool positions read before and after a hold must agree this well: the arm stood."""
POSITION = ("robot", "base_position")
ANGLES = ("robot", "base_rpy_deg")
COMMAND = "reachflow teach base"


class TeachBaseError(Exception):
    """The base cannot be taught; one line with the reason and the fix. The workcell
    file is not changed when this is raised."""


@dataclass
class Rig:
    """What teaching the base reads: the robot's tool, the sensor's still positions, and
    where the sensor is (for the marker-radius correction)."""

    tool: ToolPosition
    samples: Iterator[HandSample | None]
    sensor_position: np.ndarray
    move: Callable[[str], None] | None = None
    """Moves a simulated arm to a joint state (None: the operator moves the arm)."""
    joint_states: tuple[str, ...] = ()


@dataclass
class Spot:
    """One spot: the tool where the robot says it is (base frame) and where the sensor
    saw it (workcell frame, on the marker's centre)."""

    tool: np.ndarray
    seen: np.ndarray
    samples: int
    spread_m: float


@dataclass(frozen=True)
class BaseRequest:
    """How many spots, the marker ball's radius, how long each hold averages, and the
    stillness thresholds (``teach areas``' own)."""

    points: int = DEFAULT_POINTS
    marker_radius_m: float = 0.0
    hold_s: float = DEFAULT_HOLD_S
    settings: TeachSettings = field(default_factory=TeachSettings)


def teach_base(
    target: WorkcellFile,
    rig: Rig,
    request: BaseRequest,
    *,
    assume_yes: bool = False,
    ask: Callable[[str], str] = input,
    say: Callable[[str], None] = print,
) -> BaseFit | None:
    """Measure ``request.points`` spots, fit the base and, once confirmed, write it.

    Returns the fit written, or None when nothing was written. Raises
    :class:`TeachBaseError` when it refuses (too few spots, spots on a line, a spot the
    others disagree with, an RMS residual above 1 cm)."""
    spots: list[Spot] = []
    while len(spots) < request.points:
        spot = _measure_spot(rig, request, len(spots) + 1, spots, ask, say)
        if spot is None:
            break
        spots.append(spot)
    if len(spots) < MIN_SPOTS:
        raise TeachBaseError(
            f"only {len(spots)} spots were measured, at least {MIN_SPOTS} are needed; "
            f"{target.file} not changed"
        )
    say(configured_base_line(rig.tool, spots))
    fit = _judged_fit(rig, request, spots, ask, say)
    for line in describe(fit, spots, target.written(POSITION), target.written(ANGLES)):
        say(line)
    if fit.rms_m > MAX_RMS_M:
        worst = int(np.argmax(fit.residuals_m))
        raise TeachBaseError(
            f"the fit's RMS residual is {1000 * fit.rms_m:.1f} mm (at most "
            f"{1000 * MAX_RMS_M:.0f} mm; spot {worst + 1} is worst at "
            f"{1000 * fit.residuals_m[worst]:.1f} mm): check the marker's radius and that the "
            f"TCP is set to the marker's centre, then teach again; {target.file} not changed"
        )
    written = target.offer(
        pose_numbers("robot.base", fit.base),
        unchanged="robot: the file already holds this base pose",
        assume_yes=assume_yes, ask=ask, say=say, command=COMMAND,
    )
    return fit if written else None


def _measure_spot(
    rig: Rig,
    request: BaseRequest,
    number: int,
    spots: list[Spot],
    ask: Callable[[str], str],
    say: Callable[[str], None],
) -> Spot | None:
    """One spot, measured until it is good (returned) or the operator stops (None)."""
    prompt = f"[{number}/{request.points}] Move the tool to a new spot, let go and press Enter ("
    if rig.move is not None:
        prompt += "a joint state's name moves the simulated arm there; "
    prompt += "q: stop) "
    while True:
        answer = _answer(ask, prompt)
        choice = (answer if answer is not None else "q").strip()
        if choice.lower() in ("q", "quit", "stop"):
            return None
        if choice:
            if rig.move is None or choice not in rig.joint_states:
                known = f" (joint states: {', '.join(rig.joint_states)})" if rig.move else ""
                say(f"  {choice!r}: not a joint state to move to{known}")
                continue
            rig.move(choice)
        spot = _measure(rig, request, say)
        if spot is None:
            continue
        near = [i for i, s in enumerate(spots, 1)
                if math.dist(s.tool, spot.tool) < MIN_SPOT_DISTANCE_M]
        if near:
            say(f"  only {100 * math.dist(spots[near[0] - 1].tool, spot.tool):.1f} cm from spot "
                f"{near[0]}: move the tool at least {100 * MIN_SPOT_DISTANCE_M:.0f} cm "
                "further and measure again")
            continue
        say(f"  spot {number}: robot [{_metres(spot.tool)}] (base frame), sensor "
            f"[{_metres(spot.seen)}] (workcell frame), {spot.samples} samples, spread "
            f"{1000 * spot.spread_m:.1f} mm")
        return spot


def _measure(rig: Rig, request: BaseRequest, say: Callable[[str], None]) -> Spot | None:
    """The still marker's position and the robot's tool position, or None (said why)."""
    before = np.asarray(rig.tool.tool_position(), dtype=float)
    say("  waiting for the marker to hold still ...")
    try:
        measurement = measure_still_hand(rig.samples, request.hold_s, request.settings)
    except NotMeasured as exc:
        say(f"  not measured: {exc}")
        return None
    for warning in measurement.warnings:
        say(f"  warning: {warning}")
    after = np.asarray(rig.tool.tool_position(), dtype=float)
    if math.dist(before, after) > MAX_TOOL_MOVE_M:
        say(f"  the robot says the tool moved {1000 * math.dist(before, after):.1f} mm during "
            "the measurement: let go of the arm and measure again")
        return None
    seen = on_marker_centre(np.asarray(measurement.centre), rig.sensor_position,
                            request.marker_radius_m)
    return Spot((before + after) / 2.0, seen, measurement.samples,
                float(np.linalg.norm(measurement.std_m)))


def on_marker_centre(
    seen: np.ndarray, sensor_position: np.ndarray, radius_m: float
) -> np.ndarray:
    """A point seen on a ball's near surface, moved ``radius_m`` further along the line
    of sight: the ball's centre."""
    ray = np.asarray(seen, dtype=float) - np.asarray(sensor_position, dtype=float)
    return seen + radius_m * ray / np.linalg.norm(ray)


def _judged_fit(
    rig: Rig,
    request: BaseRequest,
    spots: list[Spot],
    ask: Callable[[str], str],
    say: Callable[[str], None],
) -> BaseFit:
    """The fit, after the operator measured again (or dropped) a spot that stood out."""
    while True:
        problem = spread_problem(np.asarray([s.tool for s in spots]))
        if problem is not None:
            raise TeachBaseError(f"{problem}; the file was not changed")
        fit = fit_base(np.asarray([s.tool for s in spots]), np.asarray([s.seen for s in spots]))
        bad = fit.standing_out()
        if bad is None:
            return fit
        off = 1000 * fit.left_out_m[bad]
        for line in spot_table(fit, spots):
            say(line)
        say(f"spot {bad + 1} stands out: the other spots put it {off:.1f} mm from where the "
            f"sensor saw it (more than {1000 * STANDS_OUT_M:.0f} mm); the marker may have "
            "slid, or the sensor saw something else there")
        can_drop = len(spots) > MIN_SPOTS
        choices = "r: measure it again" + (", d: drop it" if can_drop else "")
        answer = (_answer(ask, f"{choices}, anything else: give up ") or "").strip().lower()
        if answer in ("r", "retry", "again"):
            spot = _measure_spot(rig, request, bad + 1, spots[:bad] + spots[bad + 1:], ask, say)
            if spot is not None:
                spots[bad] = spot
                continue
        elif answer in ("d", "drop") and can_drop:
            del spots[bad]
            continue
        raise TeachBaseError(
            f"spot {bad + 1} is {off:.1f} mm off the fit of the others (more than "
            f"{1000 * STANDS_OUT_M:.0f} mm): measure it again; the file was not changed"
        )


def configured_base_line(tool: ToolPosition, spots: list[Spot]) -> str:
    """How far the robot's present base pose puts the tool from where the sensor saw it:
    what the arm's geometry is off by in the workcell frame before this calibration."""
    position, angles = tool.base_pose()
    base = RigidTransform.from_position_rpy(position, angles)
    predicted = base.apply(np.array([s.tool for s in spots]))
    seen = np.array([s.seen for s in spots])
    rms = float(np.sqrt(np.mean(np.sum((predicted - seen) ** 2, axis=1))))
    return (
        f"with the base as configured now, the robot's tool positions land {1000 * rms:.1f} "
        "mm (RMS) from where the sensor sees them"
    )


def describe(
    fit: BaseFit, spots: list[Spot], old_position: object = None, old_angles: object = None
) -> list[str]:
    """The fit as the command shows it: a line per spot, then the base pose."""
    return [*spot_table(fit, spots),
            *pose_lines("robot.base", fit.base, old_position, old_angles)]


def spot_table(fit: BaseFit, spots: list[Spot]) -> list[str]:
    """A line per spot with its residual and its left-out residual, then the RMS."""
    lines = ["spot  robot (base frame), m     sensor (workcell), m      residual  left out"]
    for i, (spot, r, left) in enumerate(
        zip(spots, fit.residuals_m, fit.left_out_m, strict=True), 1
    ):
        lines.append(f"{i:>4}  [{_metres(spot.tool, 6)}]  [{_metres(spot.seen, 6)}]  "
                     f"{1000 * r:5.1f} mm  {1000 * left:5.1f} mm")
    lines.append(f"RMS residual {1000 * fit.rms_m:.1f} mm over {len(spots)} spots "
                 f"(at most {1000 * MAX_RMS_M:.0f} mm)")
    return lines


def _metres(values: object, width: int = 0) -> str:
    return ", ".join(format_metres(v).rjust(width) for v in values)  # type: ignore[attr-defined]


# ---------------------------------------------------------------------- the rig


def advancing(
    samples: Iterator[HandSample | None], clock: Clock
) -> Iterator[HandSample | None]:
    """The samples, with the clock advanced to each as a run does, so the robot's own
    timers (its link watch, a simulation's steps) run while teaching."""
    for sample in samples:
        clock.advance_to(clock.now() if sample is None else max(clock.now(), sample.t))
        yield sample


def simulated_mover(
    robot: Robot, samples: Iterator[HandSample | None]
) -> Callable[[str], None] | None:
    """For a simulated arm (the kinematic robot and those built on it), a move to a
    joint state that lets the sensor's time run until the arm has arrived."""
    from reachflow.builtins.kinematic import KinematicRobot

    if not isinstance(robot, KinematicRobot):
        return None

    def move(joint_state: str) -> None:
        robot.execute("teach base", [joint_state])
        for _ in samples:
            if robot.status().state == "idle":
                return
        raise TeachBaseError("the sensor's data ended while the arm was moving")

    return move


# ---------------------------------------------------------------------- command line


def add_parser(what: argparse._SubParsersAction) -> None:
    """``teach base`` under the core's ``teach`` command."""
    p = add_teach_parser(
        what,
        "base",
        cmd_teach_base,
        help="put the robot's base in the workcell frame by showing the sensor its tool",
        description=(
            "Move the robot's tool, with a coloured marker on it, to N spread-out spots; "
            "at each, the tool position the robot reports is paired with the position the "
            "sensor sees. A least-squares rigid fit gives the base's pose, with a residual "
            "per spot; after you confirm it is written as robot.base_position and "
            "robot.base_rpy_deg, keeping the workcell's comments and layout."
        ),
    )
    p.add_argument("--points", type=int, default=DEFAULT_POINTS, metavar="N",
                   help=f"spots to measure, at least {MIN_SPOTS} (default {DEFAULT_POINTS})")
    p.add_argument("--marker-radius", type=float, default=0.0, metavar="M",
                   help="radius of the marker ball in metres: the sensor sees its near "
                        "surface (default 0: a flat marker, or the hand)")
    p.add_argument("--hold", type=float, default=DEFAULT_HOLD_S, metavar="S",
                   help=f"seconds of still marker to average per spot (default {DEFAULT_HOLD_S:g})")


def cmd_teach_base(args: argparse.Namespace) -> int:
    from reachflow.cli import EXIT_INVALID, CliError, _TroubleReporter
    from reachflow.perception.projection import SensorPose
    from reachflow.sensing import open_sensing
    from reachflow.services import ToolPosition

    if args.points < MIN_SPOTS:
        raise CliError(f"--points: at least {MIN_SPOTS} spots (three fit exactly, so "
                       "nothing would check them)", EXIT_INVALID)
    if args.marker_radius < 0 or not args.hold > 0:
        raise CliError("--marker-radius must be 0 or more and --hold positive", EXIT_INVALID)
    target = WorkcellFile(args.workcell, args.host)
    workcell = target.workcell
    config = workcell.robot
    cls = None if config is None else args.host.component_type("robot", config.type)
    if config is None:
        raise CliError(
            f"{target.file}: the workcell has no robot, and teach base pairs the tool "
            "position a robot reports with what the sensor sees: add robot: (ur-rtde, pybullet)"
        )
    if cls is None or ToolPosition not in cls.provides:
        raise CliError(
            f"{target.file}: robot.type: {config.type} cannot report its tool position; "
            "teach base needs a robot that does (ur-rtde, pybullet)"
        )
    target.check_editable({POSITION: 3, ANGLES: 3})
    request = BaseRequest(args.points, args.marker_radius, args.hold)
    reporter = _TroubleReporter()
    try:
        with open_sensing(workcell, args.host, reporter.reachflow_event, robot=True) as sensing:
            assert sensing.stream is not None and sensing.robot is not None
            samples = advancing(sensing.stream.samples(), sensing.clock)
            rig = Rig(
                tool=sensing.robot,  # type: ignore[arg-type]
                samples=samples,
                sensor_position=np.asarray(SensorPose.from_frame_key(workcell.frame).position),
                move=simulated_mover(sensing.robot, samples),
                joint_states=tuple(workcell.joint_states),
            )
            teach_base(target, rig, request, assume_yes=args.yes)
    except TeachBaseError as exc:
        raise CliError(str(exc)) from None
    return 0
