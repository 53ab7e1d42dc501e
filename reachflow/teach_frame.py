"""``reachflow teach frame WORKCELL``: the sensor's pose in the workcell, from a marker.

A tape measure gets the sensor's position to a centimetre or two and its angles to a
degree or two, which at 1.5 m is another 3-5 cm; nothing checks it. Here the sensor
looks at a printed ArUco marker for K frames; the marker's pose is solved from its
corners (:mod:`reachflow.calibration.sensor_pose`) and the sensor's pose in the
workcell follows. By default the workcell frame *is* the marker's (origin at its
centre, x to its right edge, y to its top edge, z out of its face: a marker lying face
up on the table makes z point up); ``--marker-pose`` puts the marker elsewhere in an
existing workcell frame instead. The result is written as ``frame.sensor_position`` /
``frame.sensor_rpy_deg`` the way ``teach areas`` writes (:mod:`reachflow.teach_write`).

It refuses, with the reason and what to do, when the marker is not seen (or in fewer
than half the frames), when the reprojection error exceeds 2 px, or when the per-frame
positions spread more than 5 mm.
"""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from reachflow.calibration.aruco import DEFAULT_DICTIONARY
from reachflow.calibration.rigid import RigidTransform
from reachflow.calibration.sensor_pose import (
    MAX_REPROJECTION_PX,
    MAX_SPREAD_M,
    FrameEstimate,
    FrameRefused,
    MarkerSpec,
    estimate_sensor_pose,
)
from reachflow.teach_write import WorkcellFile, add_teach_parser, pose_lines, pose_numbers

if TYPE_CHECKING:
    from reachflow.perception.frames import Frame
    from reachflow.perception.projection import PinholeIntrinsics
    from reachflow.workcell.model import Workcell

DEFAULT_FRAMES = 30
DEFAULT_MARKER_SIZE_M = 0.15
"""The black square of a marker printed on A4 with room for its white border and caption."""
POSITION = ("frame", "sensor_position")
ANGLES = ("frame", "sensor_rpy_deg")
COMMAND = "reachflow teach frame"


class TeachFrameError(Exception):
    """The frame cannot be taught; one line with the reason and the fix. The workcell
    file is not changed when this is raised."""


@dataclass(frozen=True)
class FrameRequest:
    """What to look for and how long: the marker, where it lies in the workcell (None:
    its frame is the workcell frame) and how many frames to average."""

    marker: MarkerSpec
    marker_pose: RigidTransform | None = None
    frames: int = DEFAULT_FRAMES


def teach_frame(
    target: WorkcellFile,
    frames: Iterator[Frame],
    request: FrameRequest,
    *,
    assume_yes: bool = False,
    ask: Callable[[str], str] = input,
    say: Callable[[str], None] = print,
) -> FrameEstimate | None:
    """Measure the sensor's pose from ``request.frames`` of ``frames`` and write it into
    ``target`` once confirmed (or with ``assume_yes``). Returns the estimate written, or
    None when nothing was written. Raises :class:`TeachFrameError` when it refuses."""
    try:
        estimate = estimate_sensor_pose(
            itertools.islice(frames, request.frames),
            request.marker,
            intrinsics_chooser(target.workcell),
            request.marker_pose,
        )
    except FrameRefused as exc:
        raise TeachFrameError(f"{exc}; {target.file} not changed") from None
    for line in describe(estimate, request.marker, target.written(POSITION),
                         target.written(ANGLES)):
        say(line)
    problems = estimate.problems()
    if problems:
        raise TeachFrameError(f"{problems[0]}; {target.file} not changed")
    written = target.offer(
        pose_numbers("frame.sensor", estimate.sensor),
        unchanged="frame: the file already holds these values",
        assume_yes=assume_yes, ask=ask, say=say, command=COMMAND,
    )
    return estimate if written else None


def describe(
    estimate: FrameEstimate,
    marker: MarkerSpec,
    old_position: object = None,
    old_angles: object = None,
) -> list[str]:
    """What was seen and solved, in the lines the command shows."""
    e = estimate
    lines = [
        f"marker {marker.dictionary} id {e.marker_id}, {1000 * marker.size_m:.0f} mm: seen in "
        f"{e.seen} of {e.frames} frames, {e.side_px:.0f} px wide, {e.distance_m:.2f} m "
        f"from the sensor (intrinsics fx {e.intrinsics.fx:.1f}, fy {e.intrinsics.fy:.1f}, "
        f"cx {e.intrinsics.cx:.1f}, cy {e.intrinsics.cy:.1f})",
        f"reprojection error {e.reprojection_px:.2f} px RMS (at most "
        f"{MAX_REPROJECTION_PX:g}); spread over the frames {1000 * e.spread_m:.1f} mm, "
        f"{e.spread_deg:.2f}° (at most {1000 * MAX_SPREAD_M:g} mm)",
    ]
    lines.extend(f"warning: {warning}" for warning in e.warnings())
    return lines + pose_lines("frame.sensor", e.sensor, old_position, old_angles)


def intrinsics_chooser(workcell: Workcell) -> Callable[[Frame], PinholeIntrinsics]:
    """The intrinsics to solve with, as the localizer chooses them: the workcell's own
    ``localizer: {fx, fy, cx, cy}`` when given, else what the sensor reports with its
    frames (a bag's CameraInfo, the Kinect's factory values), scaled to the frame."""
    from reachflow.perception.localize import LocalizerOptions, frame_intrinsics

    options = LocalizerOptions.from_workcell_key(workcell.localizer)

    def choose(frame: Frame) -> PinholeIntrinsics:
        intrinsics = frame_intrinsics(options, frame)
        if intrinsics is None:
            raise FrameRefused(
                "the sensor reports no camera intrinsics and the workcell gives none: add "
                "fx, fy, cx, cy under localizer: (a Kinect v1: 525, 525, 319.5, 239.5)"
            )
        return intrinsics

    return choose


# ---------------------------------------------------------------------- command line


def add_parser(what: argparse._SubParsersAction) -> None:
    """``teach frame`` under the core's ``teach`` command."""
    p = add_teach_parser(
        what,
        "frame",
        cmd_teach_frame,
        help="put the sensor in the workcell frame by showing it a printed ArUco marker",
        description=(
            "Average K frames of an ArUco marker seen by the workcell's sensor, solve the "
            "sensor's pose (the workcell frame is the marker's unless --marker-pose says "
            "where the marker is), show the reprojection error and the spread, and after "
            "you confirm write frame: into the workcell, keeping its comments and layout."
        ),
    )
    p.add_argument("--dictionary", default=DEFAULT_DICTIONARY, metavar="NAME",
                   help=f"ArUco dictionary of the printed marker (default {DEFAULT_DICTIONARY})")
    p.add_argument("--id", type=int, dest="marker_id", metavar="N",
                   help="the marker's id (default: the one marker in view)")
    p.add_argument("--marker-size", type=float, default=DEFAULT_MARKER_SIZE_M, metavar="M",
                   help="side of the black square in metres, as measured on the print "
                        f"(default {DEFAULT_MARKER_SIZE_M})")
    p.add_argument("--marker-pose", type=float, nargs=6,
                   metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
                   help="where the marker lies in the workcell frame (metres, degrees); "
                        "default: the marker's frame is the workcell frame")
    p.add_argument("--frames", type=int, default=DEFAULT_FRAMES, metavar="K",
                   help=f"frames to average (default {DEFAULT_FRAMES})")
    p.add_argument("--write-marker", type=Path, metavar="FILE",
                   help="write a printable marker (.png, or .pdf with matplotlib) at true "
                        "size for --dictionary, --id (default 0) and --marker-size, and stop")


def cmd_teach_frame(args: argparse.Namespace) -> int:
    from reachflow.cli import CliError

    try:
        return _run(args)
    except TeachFrameError as exc:
        raise CliError(str(exc)) from None


def _run(args: argparse.Namespace) -> int:
    from reachflow.calibration.aruco import MarkerError, dictionary_size, marker_dictionary
    from reachflow.cli import EXIT_INVALID, CliError, _TroubleReporter
    from reachflow.sensing import open_sensing

    try:
        marker_dictionary(args.dictionary)
        size = dictionary_size(args.dictionary)
    except MarkerError as exc:
        raise CliError(str(exc), EXIT_INVALID) from None
    dictionary = args.dictionary.upper().removeprefix("DICT_")
    if args.marker_id is not None and not 0 <= args.marker_id < size:
        raise CliError(f"--id: {dictionary} has ids 0 to {size - 1}, not {args.marker_id}",
                       EXIT_INVALID)
    if not args.marker_size > 0:
        raise CliError("--marker-size: the black square's side in metres, e.g. 0.15",
                       EXIT_INVALID)
    if args.write_marker is not None:
        from reachflow.calibration.marker_file import write_marker

        try:
            print(write_marker(args.write_marker, dictionary, args.marker_id or 0,
                               args.marker_size))
        except ValueError as exc:
            raise CliError(str(exc), EXIT_INVALID) from None
        return 0
    if args.frames < 1:
        raise CliError("--frames: at least 1 (30 by default)", EXIT_INVALID)
    request = FrameRequest(
        MarkerSpec(dictionary, args.marker_id, args.marker_size),
        _marker_pose(args.marker_pose),
        args.frames,
    )
    target = WorkcellFile(args.workcell, args.host)
    target.check_editable({POSITION: 3, ANGLES: 3})
    sensor = target.workcell.sensor
    cls = args.host.component_type("sensor", sensor.type)
    if cls is not None and cls.produces_for(sensor.options) != "frames":
        raise CliError(
            f"{target.file}: sensor.type: {sensor.type} yields hand positions, not images; "
            "teach frame needs a frame sensor (kinect, a replay of frames or a bag)"
        )
    reporter = _TroubleReporter()
    with open_sensing(target.workcell, args.host, reporter.reachflow_event,
                      hands=False) as sensing:
        teach_frame(target, sensing.sensor.frames(), request, assume_yes=args.yes)
    return 0


def _marker_pose(values: Sequence[float] | None) -> RigidTransform | None:
    if values is None:
        return None
    return RigidTransform.from_position_rpy(values[:3], values[3:])
