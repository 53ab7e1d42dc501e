"""The sensor's pose in the workcell frame from K frames of one ArUco marker.

The sensor stands still while it is calibrated, so the K sightings are K noisy
measurements of the same four corners: their mean is solved once (noise averages down
by √K, a bias does not, hence :mod:`.corners`). Each frame is also solved on its own,
for the spread: how far apart the per-frame poses put the marker. The spread is of the
marker's position *in the sensor frame*, because that is what a hand near the marker
inherits; a tilt error moves the sensor's own position by the tilt times the distance,
but moves the points near the marker, where the hand works, hardly at all. The angular
spread is shown beside it.

The reprojection error is over every frame's corners against the one averaged pose:
it grows when the sensor moved during the frames, when the marker is not flat, or when
the intrinsics are wrong for the lens.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from reachflow.calibration.aruco import (
    Sighting,
    detect_markers,
    in_sensor_frame,
    markers_of_other_dictionaries,
    reprojection_px,
    side_px,
    solve_marker_pose,
)
from reachflow.calibration.rigid import (
    RigidTransform,
    mean_rotation,
    rotation_angle_deg,
)
from reachflow.perception.frames import Frame
from reachflow.perception.projection import PinholeIntrinsics

MAX_REPROJECTION_PX = 2.0
"""Refuse above this RMS reprojection error: a still, flat marker seen through the right
intrinsics reprojects to a small fraction of a pixel."""
MAX_SPREAD_M = 0.005
"""Refuse above this spread of the per-frame marker positions (RMS distance from their
mean): the frame's error budget."""
MIN_MODULE_PX = 4.5
"""Below this many pixels per module across the marker's narrowest edge, blur from the
neighbouring bits reaches the edges and biases the corners by a tenth of a pixel or more:
measured on rendered markers, a 15 cm marker at 2 m seen 60 degrees off its face (3.6
px) comes out up to 10 mm off, at 4.5 px and more within 4 mm. Shown as a warning."""
MIN_SEEN_FRACTION = 0.5
"""Refuse when the marker is found in fewer than this part of the frames: it is at the
edge of detection (too small, too oblique, badly lit) and the sightings are unreliable."""


class FrameRefused(Exception):
    """The frame cannot be calibrated from these frames; the message says why and what
    to do."""


@dataclass(frozen=True)
class MarkerSpec:
    """The printed marker: its dictionary, its id (None: the one in view) and the side of
    its black square in metres."""

    dictionary: str
    marker_id: int | None
    size_m: float


@dataclass(frozen=True)
class FrameEstimate:
    """The sensor's pose in the workcell frame and how well the frames support it."""

    sensor: RigidTransform
    """The sensor's pose in the workcell frame (reachflow axes)."""
    marker_in_sensor: RigidTransform
    marker_id: int
    frames: int
    seen: int
    reprojection_px: float
    """RMS over every frame's corners, against the averaged pose."""
    spread_m: float
    """RMS distance of the per-frame marker positions (sensor frame) from their mean."""
    spread_deg: float
    """RMS angle of the per-frame marker orientations from their mean."""
    side_px: float
    """The marker's mean side in the image, pixels."""
    unrefined: int
    """Sightings whose corners could not be refined on the edges."""
    module_px: float
    """The mean over the frames of a module's size across the narrowest edge, pixels."""
    intrinsics: PinholeIntrinsics

    @property
    def distance_m(self) -> float:
        return float(np.linalg.norm(self.marker_in_sensor.translation))

    def warnings(self) -> list[str]:
        """What makes this estimate less exact than it looks, with the way out."""
        found = []
        if self.unrefined:
            found.append(
                f"in {self.unrefined} frames the marker's edges could not be measured and its "
                "corners are OpenCV's (a few tenths of a pixel less exact): bring it closer"
            )
        if self.module_px < MIN_MODULE_PX:
            found.append(
                f"the marker's squares are {self.module_px:.1f} px across its narrowest edge "
                f"(at least {MIN_MODULE_PX:g} wanted), so the pose may be off by a centimetre: "
                "bring it closer, print it larger or turn it towards the sensor"
            )
        return found

    def problems(self) -> list[str]:
        """What makes this estimate unfit to write, each with the way out."""
        found = []
        if self.reprojection_px > MAX_REPROJECTION_PX:
            found.append(
                f"the reprojection error is {self.reprojection_px:.2f} px (at most "
                f"{MAX_REPROJECTION_PX:g} px): the sensor or the marker moved, the marker "
                "is not flat, or the intrinsics are wrong; fix the sensor and flatten the "
                "marker, or give the localizer's fx, fy, cx, cy"
            )
        if self.spread_m > MAX_SPREAD_M:
            found.append(
                f"the marker's position spreads {1000 * self.spread_m:.1f} mm over the frames "
                f"(at most {1000 * MAX_SPREAD_M:g} mm): it is too small or too far for this "
                f"camera ({self.side_px:.0f} px wide); print it larger or move it closer"
            )
        return found


def estimate_sensor_pose(
    frames: Iterable[Frame],
    marker: MarkerSpec,
    intrinsics_for: Callable[[Frame], PinholeIntrinsics],
    marker_pose: RigidTransform | None = None,
) -> FrameEstimate:
    """Find the marker in ``frames``, solve, and put the sensor in the workcell frame,
    where the marker is at ``marker_pose`` (default: the marker's frame is the
    workcell frame). Raises :class:`FrameRefused` when the marker is not seen, seen in
    fewer than half the frames, or not the only one in view and no id was given."""
    sightings: list[Sighting] = []
    ids_seen: set[int] = set()
    count = 0
    intrinsics: PinholeIntrinsics | None = None
    last: Frame | None = None
    for frame in frames:
        count += 1
        last = frame
        intrinsics = intrinsics or intrinsics_for(frame)
        found = detect_markers(frame.rgb, marker.dictionary)
        ids_seen.update(s.id for s in found)
        wanted = [s for s in found if marker.marker_id in (None, s.id)]
        if marker.marker_id is None and len({s.id for s in found}) > 1:
            continue  # refused below, once every frame has been looked at
        width, height = frame.size
        sightings.extend(s for s in wanted[:1] if not s.touches_border(width, height))
    if last is None or intrinsics is None:
        raise FrameRefused("the sensor delivered no frames; check that it is connected")
    if marker.marker_id is None and len(ids_seen) > 1:
        raise FrameRefused(
            f"several {marker.dictionary} markers are in view (ids "
            f"{', '.join(map(str, sorted(ids_seen)))}): choose one with --id, or cover "
            "the others"
        )
    if not sightings:
        raise FrameRefused(_not_seen(marker, ids_seen, last, count))
    if len(sightings) < MIN_SEEN_FRACTION * count:
        raise FrameRefused(
            f"the marker was seen in only {len(sightings)} of {count} frames (at least "
            f"half are needed): light it evenly, avoid glare, bring it closer or turn it "
            "towards the sensor"
        )
    return _solve(sightings, marker, intrinsics, marker_pose or RigidTransform.identity(),
                  count)


def _not_seen(marker: MarkerSpec, ids_seen: set[int], frame: Frame, count: int) -> str:
    what = f"{marker.dictionary} marker" + (
        f" id {marker.marker_id}" if marker.marker_id is not None else ""
    )
    if ids_seen:
        ids = sorted(ids_seen)
        which = f"id {ids[0]} is" if len(ids) == 1 else f"ids {', '.join(map(str, ids))} are"
        return f"no {what} in {count} frames, but {which} in view: give --id with one of them"
    others = markers_of_other_dictionaries(frame.rgb, marker.dictionary)
    if others:
        name, ids = next(iter(others.items()))
        return (
            f"no {what} in {count} frames, but a {name} marker (id {ids[0]}) is in view: "
            f"give --dictionary {name}"
        )
    return (
        f"no {what} in {count} frames: put the whole marker, with its white border, in "
        "the sensor's view (reachflow teach frame --write-marker FILE prints one)"
    )


def _solve(
    sightings: list[Sighting],
    marker: MarkerSpec,
    intrinsics: PinholeIntrinsics,
    marker_pose: RigidTransform,
    count: int,
) -> FrameEstimate:
    size = marker.size_m
    corners = np.asarray([s.corners for s in sightings])
    mean_pose = solve_marker_pose(corners.mean(axis=0), size, intrinsics)
    errors = np.concatenate([reprojection_px(mean_pose, c, size, intrinsics) for c in corners])
    per_frame = [in_sensor_frame(solve_marker_pose(c, size, intrinsics)) for c in corners]
    positions = np.asarray([p.translation for p in per_frame])
    centre = positions.mean(axis=0)
    rotations = [p.rotation for p in per_frame]
    mean_r = mean_rotation(rotations)
    marker_in_sensor = in_sensor_frame(mean_pose)
    return FrameEstimate(
        sensor=marker_pose @ marker_in_sensor.inverse(),
        marker_in_sensor=marker_in_sensor,
        marker_id=sightings[0].id,
        frames=count,
        seen=len(sightings),
        reprojection_px=float(np.sqrt(np.mean(errors**2))),
        spread_m=float(np.sqrt(np.mean(np.sum((positions - centre) ** 2, axis=1)))),
        spread_deg=math.sqrt(
            float(np.mean([rotation_angle_deg(mean_r, r) ** 2 for r in rotations]))
        ),
        side_px=float(np.mean([side_px(c) for c in corners])),
        unrefined=sum(not s.refined for s in sightings),
        module_px=float(np.mean([s.module_px for s in sightings])),
        intrinsics=intrinsics,
    )
