# reachflow_walkthrough/heading.py
"""Prediction method ``walk-heading``: the area the hand's recent velocity points at.

A prediction method turns the samples of one reach into a decision: an area, or none.
This one learns nothing. It names the area whose direction from the hand is closest
to the direction the hand has moved in over the last ``window_s``, if that area is at
least ``margin_deg`` closer in angle than the next one. It is a baseline to measure the
learnt methods against (``reachflow eval``): it cannot know a curved reach.
"""

from __future__ import annotations

import math

import numpy as np

from reachflow import hookimpl
from reachflow.api import Component, Decision, Predictor, SampleWindow, Settings, option


class WalkHeading(Predictor):
    """Names the area straight ahead of the hand, with a margin over the next one."""

    type_name = "walk-heading"  # prediction.method in the workcell
    description = "The area the hand's recent velocity points at (example)."

    class Settings(Settings):  # prediction.options in the workcell
        window_s: float = option(
            0.2, exclusive_minimum=0, description="Seconds of samples the velocity is taken over."
        )
        min_speed_m_s: float = option(
            0.2, minimum=0, description="Slower than this, the hand heads nowhere: undecided."
        )
        margin_deg: float = option(
            10.0, minimum=0, description="How much closer in angle than the next area, degrees."
        )

    settings: Settings
    origin: str | None = None

    def begin_reach(self, origin: str | None, t: float, position: np.ndarray) -> None:
        self.origin = origin  # the area just left is never the destination

    def update(self, t: float, position: np.ndarray, window: SampleWindow) -> Decision:
        times, points = window.times(), window.positions()
        recent = times >= t - self.settings.window_s
        if recent.sum() < 2 or times[recent][-1] <= times[recent][0]:
            return Decision(None)
        moved = points[recent][-1, :2] - points[recent][0, :2]
        speed = float(np.hypot(*moved)) / float(times[recent][-1] - times[recent][0])
        if speed < self.settings.min_speed_m_s:
            return Decision(None)
        angles = {
            name: _angle_deg(moved, np.asarray(area.center[:2]) - position[:2])
            for name, area in self.areas.items()
            if name != self.origin
        }
        if not angles:
            return Decision(None)
        weights = {name: max(0.0, math.cos(math.radians(a))) for name, a in angles.items()}
        total = sum(weights.values())
        scores = {name: w / total for name, w in weights.items()} if total else {}
        best, *rest = sorted(angles, key=angles.__getitem__)
        lead = angles[rest[0]] - angles[best] if rest else math.inf
        if angles[best] >= 90 or lead < self.settings.margin_deg:
            return Decision(None, scores)  # heading away from every area, or no clear winner
        return Decision(best, scores)

    def end_reach(self) -> None:
        self.origin = None

    def learn(self, origin: str, target: str, times: np.ndarray, positions: np.ndarray) -> bool:
        return False  # nothing to learn: the library stays empty


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """The angle between two horizontal vectors, 0 to 180 degrees."""
    norms = float(np.linalg.norm(a) * np.linalg.norm(b))
    if norms == 0:
        return 180.0
    return math.degrees(math.acos(max(-1.0, min(1.0, float(np.dot(a, b)) / norms))))


@hookimpl
def reachflow_component_types() -> list[type[Component]]:
    """This module is an entry point of its own: see pyproject.toml."""
    return [WalkHeading]
