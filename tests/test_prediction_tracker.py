"""The predictors behind the lead's real tracker: learn from reaches, then predict them."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from test_prediction_support import builtins, layout, reach

from reachflow.clock import SimulatedClock
from reachflow.prediction import make_predictor
from reachflow.samples import HandSample
from reachflow.tracker import Tracker
from reachflow.workcell.model import ComponentConfig, PredictionConfig, Workcell

HOST = builtins()


def session(pairs: list[tuple[str, str]]) -> tuple[np.ndarray, np.ndarray]:
    """Reaches back to back with a 0.5 s dwell at each area centre, 30 Hz, 5 mm jitter."""
    areas = layout()
    times, positions, t = [], [], 0.0
    for i, (origin, target) in enumerate(pairs):
        dwell = np.arange(t, t + 0.5, 1 / 30)
        times.append(dwell)
        positions.append(np.tile(areas[origin].center, (len(dwell), 1)))
        t = dwell[-1] + 1 / 30
        rt, rp = reach(areas, origin, target, noise_m=0.005, seed=i, t0=t)
        times.append(rt)
        positions.append(rp)
        t = rt[-1] + 1 / 30
    return np.concatenate(times), np.concatenate(positions)


def run(method: str, pairs: list[tuple[str, str]]) -> list[dict[str, Any]]:
    areas = layout()
    workcell = Workcell(
        path=None,
        name="t",
        sensor=ComponentConfig("replay", {}, "sensor"),
        areas=areas,
        prediction=PredictionConfig(method=method),
    )
    predictor = make_predictor(HOST, workcell.prediction, areas)
    clock = SimulatedClock()
    events: list[dict[str, Any]] = []

    def emit(type: str, **fields: Any) -> dict[str, Any]:
        events.append({"t": clock.now(), "type": type, **fields})
        return events[-1]

    tracker = Tracker(workcell, predictor, clock, emit)
    for t, p in zip(*session(pairs), strict=True):
        clock.advance_to(float(t))
        tracker.observe(HandSample(float(t), (float(p[0]), float(p[1]), float(p[2]))))
    return events


@pytest.mark.parametrize("method", ["fused", "thesis"])
def test_learnt_reaches_are_predicted_before_the_hand_arrives(method):
    demos = [("N", "A"), ("A", "N"), ("N", "B"), ("B", "N")]
    events = run(method, [*demos, ("N", "A"), ("A", "N"), ("N", "B")])
    motions = [e for e in events if e["type"] == "motion"]
    assert [m["learnt"] for m in motions] == [True] * 4 + [False] * 3
    # the judged reaches to a critical area: the final prediction before arriving names it
    arrivals = [m for m in motions[4:] if m["target"] in ("A", "B")]
    assert len(arrivals) == 2
    for arrival in arrivals:
        before = [e for e in events if e["type"] == "prediction" and e["t"] < arrival["t"]]
        assert before[-1]["target"] == arrival["target"]
        assert before[-1]["scores"][arrival["target"]] > 0.5
