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
  ``robot/hold``: a marker on the area a paused robot is kept out of, with the reason;
  ``robot/joints/J``: the joint values; ``robot/arm``: the arm as capsules;
- ``contacts``: a marker at the hand for each contact, with its link and distance;
- ``log``: the other events as text (motions, warnings, sensor trouble).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from reachflow.api import Area
from reachflow_rerun.handoff import HAND, Item

CRITICAL_RGB = (220, 60, 50)
NEUTRAL_RGB = (70, 130, 200)
TARGET_RGB = (255, 200, 0)
HAND_RGB = (242, 153, 102)
CONTACT_RGB = (255, 0, 255)
ARM_RGB = (180, 190, 205)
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
                    labels=[f"{name} (critical)" if area.critical else name],
                    fill_mode="transparentfillmajorwireframe",
                ),
                static=True,
            )
        self.stream.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    # ------------------------------------------------------------------ batches

    def write(self, batch: Sequence[Item]) -> None:
        """One batch, in order. Runs of hand samples go out as columns (one call)."""
        run: list[Item] = []
        for item in batch:
            if item[0] == HAND:
                run.append(item)
                continue
            if run:
                self._hands(run)
                run = []
            self._event(item)
        if run:
            self._hands(run)

    def _at(self, t: float) -> None:
        self.stream.set_time(TIMELINE, duration=t)

    def _hands(self, items: list[Item]) -> None:
        rr = self.rr
        valid = [(t, p) for _, t, p in items if p is not None]
        if valid:
            times = np.array([t for t, _ in valid])
            self.stream.send_columns(
                "hand/raw",
                indexes=[rr.TimeColumn(TIMELINE, duration=times)],
                columns=rr.Points3D.columns(positions=np.array([p for _, p in valid])),
            )
        self._lost_series(items)
        for _, t, position in items:
            if position is None:
                continue
            self._hand = position
            if self.trail_s > 0:
                self._trail.append((t, position))
                while self._trail and self._trail[0][0] < t - self.trail_s:
                    self._trail.popleft()
                if t - self._trail_drawn_t >= self.trail_every_s:
                    self._draw_trail(t)

    def _lost_series(self, items: list[Item]) -> None:
        """``hand/lost`` only where it changes: a step series, not one row per sample."""
        changes_t, changes_v = [], []
        for _, t, position in items:
            lost = position is None
            if lost != self._lost:
                self._lost = lost
                changes_t.append(t)
                changes_v.append(1.0 if lost else 0.0)
        if changes_t:
            self.stream.send_columns(
                "hand/lost",
                indexes=[self.rr.TimeColumn(TIMELINE, duration=np.array(changes_t))],
                columns=self.rr.Scalars.columns(scalars=np.array(changes_v)),
            )

    def _draw_trail(self, t: float) -> None:
        self._trail_drawn_t = t
        points = np.array([p for _, p in self._trail])
        ages = np.array([t - s for s, _ in self._trail])
        alpha = (255 * (1.0 - ages / max(self.trail_s, 1e-9))).clip(20, 255).astype(np.uint8)
        colours = np.column_stack([np.tile(HAND_RGB, (len(points), 1)), alpha]).astype(np.uint8)
        self._at(t)
        self.stream.log("hand/trail", self.rr.Points3D(points, colors=colours, radii=0.006))

    def _event(self, item: Item) -> None:
        kind, t = item[0], item[1]
        self._at(t)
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
            self.stream.log(
                "robot/hold",
                rr.Points3D([area.center], colors=[CRITICAL_RGB], radii=0.02,
                            labels=[f"{state}: {reason}"]),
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

    def _on_arm(self, joints: Sequence[float], capsules: Sequence[Any]) -> None:
        rr = self.rr
        for i, value in enumerate(joints):
            self.stream.log(f"robot/joints/{i}", rr.Scalars(float(value)))
        if not capsules:
            return
        starts = np.array([c[0] for c in capsules], dtype=float)
        ends = np.array([c[1] for c in capsules], dtype=float)
        axes = ends - starts
        lengths = np.linalg.norm(axes, axis=1)
        self.stream.log(
            "robot/arm",
            rr.Capsules3D(
                lengths=lengths,
                radii=[c[2] for c in capsules],
                translations=starts,
                quaternions=[_z_onto(axis) for axis in axes],
                colors=[ARM_RGB],
            ),
        )

    def _on_text(self, text: str) -> None:
        self.stream.log("log", self.rr.TextLog(text))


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
