"""Tracker behaviour on the simulated clock: areas, motions, TTL, motion timeout, MIN_DIST."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from reachflow.clock import SimulatedClock
from reachflow.events import EventBus
from reachflow.geometry import Area
from reachflow.prediction.base import Decision, LearningJob
from reachflow.samples import HandSample
from reachflow.tracker import Tracker, TtlBuffer
from reachflow.workcell.model import ComponentConfig, ReactionConfig, TrackingConfig, Workcell

A = Area("A", (0.0, 0.0, 0.8), 0.04, 0.1)
B = Area("B", (0.5, 0.0, 0.8), 0.04, 0.1, critical=True)


@dataclass
class _Library:
    dirty: bool = False

    def __len__(self) -> int:
        return 0


@dataclass
class ScriptedPredictor:
    """Always names ``answer``; records every call so tests can check the protocol."""

    answer: str | None = "B"
    calls: list[tuple] = field(default_factory=list)
    known: set[tuple[str, str]] = field(default_factory=set)
    library: _Library = field(default_factory=_Library)
    method = "scripted"
    departure_m = None  # reaches start when the hand leaves an area
    departure_onset = False
    min_distance_scale = 1.0  # MIN_DIST as the workcell gives it

    def begin_reach(self, origin, t, position):
        self.calls.append(("begin", origin, t))

    def update(self, t, position, window):
        self.calls.append(("update", t, len(window)))
        return Decision(self.answer, {self.answer: 1.0} if self.answer else {})

    def end_reach(self):
        self.calls.append(("end",))

    def knows(self, origin, target):
        return (origin, target) in self.known

    def learn(self, origin, target, times, positions):
        self.calls.append(("learn", origin, target, len(times)))
        new = (origin, target) not in self.known
        self.known.add((origin, target))
        self.library.dirty = new
        return new

    def learning_job(self, origin, target, times, positions):
        return LearningJob(origin, target, self.learn(origin, target, times, positions))

    def library_scope(self, origin):
        return None

    def eta_to(self, area):
        return None


def make(predictor=None, reactions=None, **tracking):
    # these tracks are coarse lines that jump where a hand would not; the continuity
    # gate has its own tests (test_continuity.py)
    tracking.setdefault("jump_m", 0.0)
    wc = Workcell(
        path=None,
        name="t",
        sensor=ComponentConfig("replay", {}, "sensor"),
        areas={"A": A, "B": B},
        tracking=TrackingConfig(**tracking),
        reactions=ReactionConfig(**(reactions or {})),
    )
    clock = SimulatedClock()
    events: list[dict] = []
    bus = EventBus(clock)
    bus.subscribe(lambda record: events.append(record.as_dict()))
    tracker = Tracker(wc, predictor, clock, bus.emit)

    def feed(t, pos):
        clock.advance_to(t)
        tracker.observe(HandSample(t, pos))

    return tracker, feed, events, clock


def of(events, kind):
    return [e for e in events if e["type"] == kind]


def line(t0, t1, p0, p1, n):
    """n samples evenly spaced in time and space from (t0, p0) to (t1, p1)."""
    for i in range(n):
        f = i / (n - 1)
        yield t0 + f * (t1 - t0), tuple(float(a + f * (b - a)) for a, b in zip(p0, p1, strict=True))


def test_area_events_carry_the_last_sample_inside_the_area_left():
    _, feed, events, _ = make()
    feed(0.0, (0.0, 0.0, 0.8))
    feed(0.1, (0.01, 0.0, 0.8))
    feed(0.2, (0.2, 0.0, 0.8))  # left A; last sample inside was at 0.1
    feed(0.3, (0.5, 0.0, 0.8))  # entered B
    areas = of(events, "area")
    assert [(e["area"], e["left"], e["left_t"]) for e in areas] == [
        ("A", None, None),
        (None, "A", 0.1),
        ("B", None, None),
    ]
    assert areas[1]["t"] == 0.2 and areas[2]["t"] == 0.3


def test_a_completed_motion_is_learnt_once_then_only_reported():
    predictor = ScriptedPredictor()
    _, feed, events, _ = make(predictor)
    for _ in range(2):
        t0 = events[-1]["t"] + 0.5 if events else 0.0
        for t, p in line(t0, t0 + 1.0, (0.0, 0.0, 0.8), (0.5, 0.0, 0.8), 11):
            feed(t, p)
        for t, p in line(t0 + 1.5, t0 + 2.5, (0.5, 0.0, 0.8), (0.0, 0.0, 0.8), 11):
            feed(t, p)
    motions = of(events, "motion")
    assert [(m["origin"], m["target"], m["learnt"]) for m in motions] == [
        ("A", "B", True),
        ("B", "A", True),
        ("A", "B", False),
        ("B", "A", False),
    ]
    # The learnt trajectory runs from the last sample in A to the first in B:
    # x = 0.0 .. 0.5 in steps of 0.05; the radius is 0.04 so only sample 0 is inside A
    # and only sample 10 is inside B: all 11 samples make the trajectory.
    first_learn = next(c for c in predictor.calls if c[0] == "learn")
    assert first_learn == ("learn", "A", "B", 11)


def test_no_prediction_before_min_distance_and_withdrawn_on_entering_an_area():
    predictor = ScriptedPredictor(answer="B")
    _, feed, events, _ = make(predictor, min_distance_m=0.18)
    for t, p in line(0.0, 1.0, (0.0, 0.0, 0.8), (0.5, 0.0, 0.8), 11):
        feed(t, p)
    predictions = of(events, "prediction")
    # Exit point x = 0.0 (last inside A); the first sample 0.18 m further is x = 0.2 at t = 0.4.
    assert [(p["t"], p["target"]) for p in predictions] == [(0.4, "B"), (1.0, None)]
    assert predictions[0]["origin"] == "A"


def test_motion_timeout_forgets_the_origin_but_not_the_call():
    """After the timeout no motion is recorded (thesis 4.3.2), but the hand may still be
    on its way: the call stands, the predictor goes on, and the reach ends, withdrawing
    it, when the hand enters an area."""
    predictor = ScriptedPredictor()
    _, feed, events, _ = make(predictor, max_motion_s=1.0)
    feed(0.0, (0.0, 0.0, 0.8))
    feed(0.1, (0.2, 0.0, 0.8))  # left A, last inside at 0.0: timeout due at 1.0
    feed(0.5, (0.3, 0.0, 0.8))
    feed(1.2, (0.3, 0.1, 0.8))  # after the timeout
    feed(1.3, (0.5, 0.0, 0.8))  # enters B: no motion, origin unknown
    assert of(events, "motion") == []
    assert [c for c in predictor.calls if c[0] == "learn"] == []
    assert [c[1] for c in predictor.calls if c[0] == "update"] == [0.1, 0.5, 1.2]
    predictions = of(events, "prediction")
    assert [(p["target"], p["origin"], p["t"]) for p in predictions] == [
        ("B", "A", 0.1),
        (None, None, 1.3),
    ]


def test_a_call_stands_one_more_timeout_then_the_reach_ends():
    """A hand resting between areas cannot hold a robot for ever: the call made before
    the timeout is withdrawn one more max_motion_s later."""
    predictor = ScriptedPredictor()
    _, feed, events, _ = make(predictor, max_motion_s=1.0)
    feed(0.0, (0.0, 0.0, 0.8))
    for i in range(1, 40):
        feed(0.1 * i, (0.2, 0.0, 0.8))  # left A at 0.0, then stays put outside every area
    predictions = of(events, "prediction")
    assert [p["target"] for p in predictions] == ["B", None]
    assert predictions[1]["t"] == pytest.approx(2.0)
    updates = [c[1] for c in predictor.calls if c[0] == "update"]
    assert max(updates) == pytest.approx(1.9)  # none after the reach ended


def test_entering_just_before_the_timeout_still_counts():
    _, feed, events, _ = make(ScriptedPredictor(), max_motion_s=1.0)
    feed(0.0, (0.0, 0.0, 0.8))
    feed(0.1, (0.2, 0.0, 0.8))
    feed(0.99, (0.5, 0.0, 0.8))
    assert [(m["origin"], m["target"]) for m in of(events, "motion")] == [("A", "B")]


def test_returning_to_the_same_area_is_not_a_motion():
    _, feed, events, _ = make(ScriptedPredictor())
    feed(0.0, (0.0, 0.0, 0.8))
    feed(0.1, (0.2, 0.0, 0.8))
    feed(0.2, (0.0, 0.0, 0.8))
    assert of(events, "motion") == []


def test_lost_samples_are_reported_but_do_not_move_the_hand():
    _, feed, events, _ = make(ScriptedPredictor())
    feed(0.0, (0.0, 0.0, 0.8))
    feed(0.1, None)
    feed(0.2, (0.0, 0.0, 0.8))
    hands = of(events, "hand")
    assert [h["position"] is None for h in hands] == [False, True, False]
    assert len(of(events, "area")) == 1


def test_ttl_buffer_drops_samples_older_than_ttl_on_the_clock():
    buffer = TtlBuffer(1.0)
    for i in range(30):
        buffer.append(i * 0.1, (float(i), 0.0, 0.0))
    buffer.prune(2.9)
    times = buffer.times()
    assert times[0] == pytest.approx(1.9) and times[-1] == pytest.approx(2.9)
    assert len(buffer) == 11
    assert np.array_equal(buffer.positions()[:, 0], np.arange(19, 30, dtype=float))


def test_predictor_sees_the_ttl_window_not_the_whole_history():
    predictor = ScriptedPredictor()
    _, feed, _, _ = make(predictor, ttl_s=0.35, max_motion_s=10.0)
    for t, p in line(0.0, 2.0, (0.0, 0.0, 0.8), (0.45, 0.0, 0.8), 21):
        feed(t, p)
    sizes = [c[2] for c in predictor.calls if c[0] == "update"]
    # 10 Hz samples with a 0.35 s TTL: at most 4 samples (t-0.3 .. t) are kept.
    assert max(sizes) == 4


@dataclass
class RampPredictor(ScriptedPredictor):
    """Never names an area; P(B) rises 0.1 per update (calibrated probabilities)."""

    min_distance_scale: float = 1.0
    steps: int = 0

    def begin_reach(self, origin, t, position):
        self.steps = 0

    def update(self, t, position, window):
        self.steps += 1
        p = min(1.0, 0.1 * self.steps)
        return Decision(None, {"B": 0.5}, probabilities={"B": p})

    def eta_to(self, area):
        return 1.0 - 0.1 * self.steps if area == "B" else None


def test_a_probability_crossing_pause_probability_is_emitted_though_the_target_is_unchanged():
    _, feed, events, _ = make(RampPredictor(), {"pause_probability": 0.35}, min_distance_m=0.01)
    for t, p in line(0.0, 1.0, (0.0, 0.0, 0.8), (0.5, 0.0, 0.8), 11):
        feed(t, p)
    predictions = of(events, "prediction")
    # updates at x = 0.05 .. 0.45 (t 0.1 .. 0.9): P(B) reaches 0.4 >= 0.35 at the 4th
    assert [(e["t"], e["target"]) for e in predictions] == [(0.4, None), (1.0, None)]
    assert predictions[0]["probabilities"] == {"B": 0.4}
    assert predictions[0]["etas"] == {"B": 0.6}  # B is held: its hand's arrival with it
    assert predictions[1]["probabilities"] == {}  # the reach ended: withdrawn
    assert predictions[1]["etas"] == {}


def test_no_event_for_probabilities_when_pause_probability_is_off():
    _, feed, events, _ = make(RampPredictor(), min_distance_m=0.01)
    for t, p in line(0.0, 1.0, (0.0, 0.0, 0.8), (0.5, 0.0, 0.8), 11):
        feed(t, p)
    assert of(events, "prediction") == []


def test_min_distance_scale_of_the_predictor_scales_the_distance_gate():
    predictor = ScriptedPredictor(answer="B")
    predictor.min_distance_scale = 0.5  # the gate is 0.09 instead of 0.18
    _, feed, events, _ = make(predictor, min_distance_m=0.18)
    for t, p in line(0.0, 1.0, (0.0, 0.0, 0.8), (0.5, 0.0, 0.8), 11):
        feed(t, p)
    predictions = of(events, "prediction")
    assert [(p["t"], p["target"]) for p in predictions] == [(0.2, "B"), (1.0, None)]
    assert predictions[0]["probabilities"] == {"B": 1.0}  # the scores, for a plain method
