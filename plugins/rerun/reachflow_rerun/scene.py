"""What the view draws, and where: the entity paths and the Rerun calls, on the worker.

Everything here runs on the logging thread (``handoff.py``), never on the run's, so it
may take its time. It receives batches of the reduced events the output makes and
writes them on the timeline ``t``, the run's own clock in seconds (for a replay, the
file's time), so that a moment named by ``reachflow eval`` is a moment on the timeline.

Entity paths (the tests and docs/viewing.md rely on them):

- ``areas/NAME``: the key-areas as cylinders (static): critical ones red, neutral blue;
- ``hand/raw``: every valid hand sample; ``hand/trail``: the last ``trail_s`` seconds
  of them, fading; ``hand/lost``: 1 while the sensor has lost the hand, else 0;
- ``prediction/target``: the predicted area, highlighted (cleared when withdrawn);
  ``scores/NAME``: each area's score as a time series (0 when not scored);
- ``robot/state``: the robot's state, target and reason as a text log;
  ``robot/hold``: a marker above the area a paused robot is kept out of, with the reason;
  ``robot/joints``: the joint values, one series per joint; ``robot/arm``: the arm as capsules;
- ``contacts``: a marker at the hand for each contact, with its link and distance;
- ``log``: the other events as text (motions, warnings, sensor trouble).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reachflow.api import Area
from reachflow_rerun.handoff import HAND, Item

CRITICAL_RGB = (220, 60, 50)
NEUTRAL_RGB = (70, 130, 200)
TARGET_RGB = (255, 200, 0)
HAND_RGB = (242, 153, 102)
CONTACT_RGB = (255, 0, 255)
HOLD_RGB = (150, 0, 20)
HOLD_ABOVE_M = 0.12
ARM_RGB = (180, 190, 205)
HAND_RADIUS_M = 0.03
TRAIL_RADIUS_M = 0.01
FADED_RGB = (225, 225, 225)
"""What a trail point fades to as it ages: the viewer's light background."""
TIMELINE = "t"
HELD_STATES = ("stopping", "paused", "waiting", "lost")


def area_colour(area: Area) -> tuple[int, int, int]:
    return CRITICAL_RGB if area.critical else NEUTRAL_RGB


class SceneWriter:
    """Turns batches of reduced events into Rerun calls on one recording stream."""

    def __init__(
        self,
        rr: Any,
        stream: Any,
        areas: Mapping[str, Area],
        critical_map: Mapping[str, str],
        trail_s: float,
        trail_hz: float,
    ) -> None:
        self.rr, self.stream = rr, stream
        self.areas = dict(areas)
        self.critical_map = dict(critical_map)
        self.trail_s, self.trail_every_s = trail_s, 1.0 / trail_hz
        self._trail: deque[tuple[float, tuple[float, float, float]]] = deque()
        self._trail_drawn_t = -math.inf
        self._hand: tuple[float, float, float] | None = None
        self._lost: bool | None = None

    # ------------------------------------------------------------------ static

    def write_static(self) -> None:
        """The key-areas: a cylinder each, as tall as the allowed ``|z - center_z|`` band."""
        rr = self.rr
        for name, area in self.areas.items():
            self.stream.log(
                f"areas/{name}",
                rr.Cylinders3D(
                    centers=[area.center],
                    radii=[area.radius],
                    lengths=[2 * area.height],
                    colors=[(*area_colour(area), 90)],
                    labels=[name],
                    fill_mode="transparentfillmajorwireframe",
                ),
                static=True,
            )
        self.stream.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        # The hand as a ball the size of a hand; its positions come as columns.
        self.stream.log("hand/raw", rr.Points3D.from_fields(radii=[HAND_RADIUS_M],
                                                            colors=[HAND_RGB]), static=True)

    # ------------------------------------------------------------------ batches

    def write(self, batch: Sequence[Item]) -> None:
        """One batch, in order. Hand samples, trail frames and arm poses are collected
        and sent as columns, one call per entity and batch: a Rerun ``log`` call costs
        about 100 us here, a column of 256 rows about as much as two. The rare events
        (areas, predictions, robot states) are logged one by one, in order."""
        columns = _Columns()
        for item in batch:
            kind = item[0]
            if kind == HAND:
                self._hand_sample(item[1], item[2], columns)
            elif kind == "arm":
                columns.arms.append(item[1:])
            else:
                self._event(item)
        self._send(columns)

    def _hand_sample(
        self, t: float, position: Sequence[float] | None, columns: _Columns
    ) -> None:
        lost = position is None
        if lost != self._lost:  # ``hand/lost`` only where it changes: a step series
            self._lost = lost
            columns.lost.append((t, 1.0 if lost else 0.0))
        if position is None:
            return
        point = (float(position[0]), float(position[1]), float(position[2]))
        self._hand = point
        columns.hands.append((t, point))
        if self.trail_s <= 0:
            return
        self._trail.append((t, point))
        while self._trail and self._trail[0][0] < t - self.trail_s:
            self._trail.popleft()
        if t - self._trail_drawn_t >= self.trail_every_s:
            self._trail_drawn_t = t
            columns.trails.append((t, [p for _, p in self._trail], [t - s for s, _ in self._trail]))

    def _send(self, columns: _Columns) -> None:
        rr, stream = self.rr, self.stream

        def times(rows: Sequence[tuple[Any, ...]]) -> list[Any]:
            return [rr.TimeColumn(TIMELINE, duration=np.array([row[0] for row in rows]))]

        if columns.hands:
            positions = np.array([p for _, p in columns.hands])
            stream.send_columns("hand/raw", indexes=times(columns.hands),
                                columns=rr.Points3D.columns(positions=positions))
        if columns.lost:
            stream.send_columns("hand/lost", indexes=times(columns.lost),
                                columns=rr.Scalars.columns(scalars=[v for _, v in columns.lost]))
        if columns.trails:
            self._send_trails(columns.trails, times(columns.trails))
        if columns.arms:
            self._send_arms(columns.arms, times(columns.arms))

    def _send_trails(self, trails: list[Any], index: list[Any]) -> None:
        """Each trail frame: the last ``trail_s`` of samples, more transparent with age."""
        points = np.array([p for _, frame, _ in trails for p in frame])
        ages = np.array([a for _, _, frame_ages in trails for a in frame_ages])
        old = (ages / max(self.trail_s, 1e-9)).clip(0.0, 1.0)[:, None]
        # Rerun draws points opaque, so the trail fades in colour and size, not alpha.
        colours = (np.array(HAND_RGB) * (1 - old) + np.array(FADED_RGB) * old).round()
        columns = self.rr.Points3D.columns(
            positions=points, colors=colours.astype(np.uint8),
            radii=(TRAIL_RADIUS_M * (1 - 0.6 * old[:, 0])),
        ).partition([len(frame) for _, frame, _ in trails])
        self.stream.send_columns("hand/trail", indexes=index, columns=columns)

    def _send_arms(self, arms: list[Any], index: list[Any]) -> None:
        """``robot/joints``: one series per joint; ``robot/arm``: the capsules."""
        rr = self.rr
        joints = np.array([list(j) for _, j, _ in arms], dtype=float)
        self.stream.send_columns("robot/joints", indexes=index,
                                 columns=rr.Scalars.columns(scalars=joints))
        shaped = [c for _, _, c in arms if c]
        if len(shaped) != len(arms):
            return  # a robot without a surface model: joints only
        starts = np.array([c[0] for capsules in shaped for c in capsules], dtype=float)
        ends = np.array([c[1] for capsules in shaped for c in capsules], dtype=float)
        axes = ends - starts
        columns = rr.Capsules3D.columns(
            lengths=np.linalg.norm(axes, axis=1),
            radii=[c[2] for capsules in shaped for c in capsules],
            translations=starts,
            quaternions=[_z_onto(axis) for axis in axes],
            colors=np.tile([*ARM_RGB, 255], (len(starts), 1)).astype(np.uint8),
        ).partition([len(capsules) for capsules in shaped])
        self.stream.send_columns("robot/arm", indexes=index, columns=columns)

    def _event(self, item: Item) -> None:
        kind, t = item[0], item[1]
        self.stream.set_time(TIMELINE, duration=t)
        handler = getattr(self, f"_on_{kind}", None)
        if handler is not None:
            handler(*item[2:])

    # ------------------------------------------------------------------ events

    def _on_prediction(self, target: str | None, scores: Mapping[str, float]) -> None:
        rr = self.rr
        for name in self.areas:
            self.stream.log(f"scores/{name}", rr.Scalars(float(scores.get(name, 0.0))))
        area = self.areas.get(target) if target is not None else None
        if area is None:
            self.stream.log("prediction/target", rr.Clear(recursive=False))
            return
        self.stream.log(
            "prediction/target",
            rr.Cylinders3D(
                centers=[area.center],
                radii=[area.radius * 1.15],
                lengths=[2 * area.height * 1.15],
                colors=[(*TARGET_RGB, 160)],
                labels=[f"predicted: {target} ({scores.get(target, 0.0):.0%})"],
                fill_mode="transparentfillmajorwireframe",
            ),
        )

    def _on_area(self, area: str | None) -> None:
        self.stream.log("log", self.rr.TextLog(f"hand in {area}" if area else "hand left"))

    def _on_robot(self, state: str, target: str | None, reason: str) -> None:
        rr = self.rr
        held = state in HELD_STATES
        text = f"{state} → {target}: {reason}" if target else f"{state}: {reason}"
        level = rr.TextLogLevel.WARN if held else rr.TextLogLevel.INFO
        self.stream.log("robot/state", rr.TextLog(text, level=level))
        area = self.areas.get(self.critical_map.get(target or "", ""))
        if held and area is not None:
            x, y, z = area.center
            self.stream.log(  # above the area, so its label clears the area's own
                "robot/hold",
                rr.Points3D([(x, y, z + area.height + HOLD_ABOVE_M)], colors=[HOLD_RGB],
                            radii=0.02, labels=[f"robot {state}: {reason}"]),
            )
        else:
            self.stream.log("robot/hold", rr.Clear(recursive=False))

    def _on_contact(self, distance_m: float, link: str) -> None:
        where = self._hand or (0.0, 0.0, 0.0)
        self.stream.log(
            "contacts",
            self.rr.Points3D([where], colors=[CONTACT_RGB], radii=0.03,
                             labels=[f"contact: {link} at {distance_m * 1000:.0f} mm"]),
        )

    def _on_text(self, text: str) -> None:
        self.stream.log("log", self.rr.TextLog(text))


@dataclass
class _Columns:
    """What one batch sends as columns: ``(t, ...)`` rows per entity."""

    hands: list[tuple[float, tuple[float, float, float]]] = field(default_factory=list)
    lost: list[tuple[float, float]] = field(default_factory=list)
    trails: list[tuple[float, list[Any], list[float]]] = field(default_factory=list)
    arms: list[tuple[Any, ...]] = field(default_factory=list)


def _z_onto(axis: np.ndarray) -> tuple[float, float, float, float]:
    """The quaternion (x, y, z, w) that turns +z onto ``axis`` (Capsules3D lie along z)."""
    norm = float(np.linalg.norm(axis))
    if norm == 0:
        return (0.0, 0.0, 0.0, 1.0)
    v = axis / norm
    cross = np.cross((0.0, 0.0, 1.0), v)
    w = 1.0 + float(v[2])
    if w < 1e-9:  # pointing straight down: half a turn about x
        return (1.0, 0.0, 0.0, 0.0)
    q = np.array([*cross, w])
    q /= np.linalg.norm(q)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
