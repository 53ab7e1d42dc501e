"""Departures: with ``Predictor.departure_m`` a reach starts where the hand rested inside
its origin, so the target can be named before the hand leaves the area."""

from __future__ import annotations

import pytest

from reachflow.geometry import Area
from reachflow.tracker import SETTLE_S, STALL_S
from tests.test_tracker import ScriptedPredictor, of
from tests.test_tracker import make as make_tracker

# A wide origin, so a departure has room inside it: radius 0.16 m.
WIDE_A = Area("A", (0.0, 0.0, 0.8), 0.16, 0.1)
REST = (0.0, 0.0, 0.8)


def make(depart_m=0.04, min_distance_m=0.06):
    predictor = ScriptedPredictor(answer="B")
    predictor.departure_m = depart_m
    tracker, feed, events, _clock = make_tracker(predictor, min_distance_m=min_distance_m)
    tracker._areas = [WIDE_A, *(a for a in tracker._areas if a.name != "A")]
    return tracker, predictor, feed, events


def rest(feed, t0, t1, jitter=0.0, dt=0.05):
    """Samples at REST from t0 to t1; with jitter, alternately ±jitter in x and y."""
    t, i = t0, 0
    while t <= t1 + 1e-9:
        sign = 1 if i % 2 else -1
        feed(round(t, 6), (REST[0] + sign * jitter, REST[1] - sign * jitter, REST[2]))
        t, i = t + dt, i + 1


def test_a_reach_starts_at_the_rest_point_and_is_named_before_the_hand_leaves():
    _tracker, predictor, feed, events = make()
    rest(feed, 0.0, 1.0)
    # set off towards B (x = 0.5) at 0.5 m/s: 2.5 cm per 50 ms sample
    xs = [0.025 * i for i in range(1, 21)]  # 0.025 .. 0.5
    inside_named = None
    for i, x in enumerate(xs):
        feed(round(1.0 + 0.05 * (i + 1), 6), (x, 0.0, 0.8))
        named = [e for e in of(events, "prediction") if e["target"] == "B"]
        if named and inside_named is None:
            inside_named = x
    begins = [c for c in predictor.calls if c[0] == "begin"]
    assert len(begins) == 1, "leaving the area must not start the reach again"
    assert begins[0][1] == "A"
    # two samples beyond 4 cm (x 0.05, 0.075: their mean 6.25 cm >= 4 cm) start it,
    # at the time of the sample before them (the rest point is the median at rest)
    assert begins[0][2] == pytest.approx(1.05)
    # named once 6 cm from the rest point (the MIN_DIST gate), still inside A (r 0.16)
    assert inside_named == pytest.approx(0.075)
    first = next(e for e in of(events, "prediction") if e["target"] == "B")
    assert first["origin"] == "A"
    assert first["t"] < next(e for e in of(events, "area") if e["left"] == "A")["t"]
    # the motion learnt runs from the rest point: rest + every sample of the departure
    learn = next(c for c in predictor.calls if c[0] == "learn")
    assert learn[1:3] == ("A", "B")
    # the rest point, then x 0.05 .. 0.475 (18 samples): x 0.025 was still "at rest" by
    # the 4-cm rule, and B (0.5 ± 0.04) is entered at 0.475
    assert learn[3] == 1 + 18


def test_the_hand_still_gliding_in_after_arriving_is_no_departure():
    _tracker, predictor, feed, _events = make()
    # enter A at its rim moving inwards, and keep going inwards for 0.25 s (< SETTLE_S)
    for i in range(6):
        feed(0.05 * i, (0.14 - 0.025 * i, 0.0, 0.8))
    assert SETTLE_S > 0.25
    assert not [c for c in predictor.calls if c[0] == "begin"]


def test_jitter_at_rest_is_no_departure():
    _, predictor, feed, events = make()
    rest(feed, 0.0, 5.0, jitter=0.02)  # ±2 cm in x and y: 2.8 cm from the rest point
    assert not [c for c in predictor.calls if c[0] == "begin"]
    assert not of(events, "prediction")


def test_a_departure_that_stalls_inside_the_area_is_called_off():
    tracker, predictor, feed, events = make()
    rest(feed, 0.0, 1.0)
    for i, x in enumerate((0.03, 0.06, 0.09)):  # sets off, named at 9 cm ...
        feed(round(1.05 + 0.05 * i, 6), (x, 0.0, 0.8))
    assert [e["target"] for e in of(events, "prediction")] == ["B"]
    t = 1.15
    while t < 1.15 + STALL_S + 0.1:  # ... then stays there (placing a part at the rim)
        t = round(t + 0.05, 6)
        feed(t, (0.09, 0.0, 0.8))
    predictions = of(events, "prediction")
    assert [e["target"] for e in predictions] == ["B", None]
    assert predictions[-1]["t"] == pytest.approx(1.15 + STALL_S + 0.05, abs=0.051)
    assert ("end",) in predictor.calls
    assert tracker.current == "A" and not of(events, "motion")


def test_without_departure_m_the_reach_starts_when_the_hand_leaves():
    _tracker, predictor, feed, events = make(depart_m=None)
    rest(feed, 0.0, 1.0)
    for i in range(1, 21):
        feed(round(1.0 + 0.05 * i, 6), (0.025 * i, 0.0, 0.8))
    begins = [c for c in predictor.calls if c[0] == "begin"]
    assert len(begins) == 1 and begins[0][2] == pytest.approx(1.3)  # x 0.15: last inside
    first = next(e for e in of(events, "prediction") if e["target"] == "B")
    assert first["t"] > next(e for e in of(events, "area") if e["left"] == "A")["t"]


def test_a_hand_that_leaves_in_one_stride_still_starts_its_reach_at_rest():
    # Too fast for a departure inside A (one sample on the way out, at 5 cm): the reach
    # still starts at the rest point, so MIN_DIST (0.18 m here) counts from there: the
    # first sample outside, 0.20 m from rest but only 0.15 m from the last sample inside,
    # may already be named.
    _, predictor, feed, events = make(min_distance_m=0.18)
    rest(feed, 0.0, 1.0)
    feed(1.05, (0.05, 0.0, 0.8))  # still inside A (r 0.16)
    feed(1.10, (0.20, 0.0, 0.8))  # outside
    begins = [c for c in predictor.calls if c[0] == "begin"]
    assert begins == [("begin", "A", 1.0)]  # at rest, as of the last sample there
    # the sample at 5 cm is the reach's but is not shown to the predictor as evidence
    updates = [c[1] for c in predictor.calls if c[0] == "update"]
    assert updates == [1.10]
    assert [(e["t"], e["target"]) for e in of(events, "prediction")] == [(1.10, "B")]
    feed(1.15, (0.48, 0.0, 0.8))  # B entered
    learn = next(c for c in predictor.calls if c[0] == "learn")
    assert learn == ("learn", "A", "B", 4)  # rest point, 0.05, 0.20, 0.48


def _resting_in_wide_a(onset: bool):  # type: ignore[no-untyped-def]
    """A tracker whose predictor departs 4 cm out (``departure_onset`` as given), the
    origin A widened so a departure has room in it: (predictor, feed, events)."""
    predictor = ScriptedPredictor(answer="B")
    predictor.departure_m = 0.04
    predictor.departure_onset = onset
    tracker, feed, events, _clock = make_tracker(predictor, min_distance_m=0.01)
    tracker._areas = [WIDE_A, *(a for a in tracker._areas if a.name != "A")]
    return predictor, feed, events


def _set_off(onset: bool) -> tuple[float, list]:
    """Rest 1 s (30 Hz, 2-mm jitter), then set off towards B at 0.5 m/s: when does the
    reach begin, and what was emitted."""
    predictor, feed, events = _resting_in_wide_a(onset)
    rest(feed, 0.0, 1.0, jitter=0.002, dt=1 / 30)
    for i in range(1, 10):
        feed(round(1.0 + i / 30, 6), (0.5 / 30 * i, 0.0, 0.8))
    begins = [c for c in predictor.calls if c[0] == "begin"]
    assert len(begins) == 1
    first = next(e for e in of(events, "prediction") if e["target"] == "B")
    return first["t"], events


def test_with_departure_onset_a_reach_starts_at_the_estimators_onset_before_depart_m():
    early, _ = _set_off(onset=True)
    late, _ = _set_off(onset=False)
    # 1.67 cm per sample: 4 cm (and a two-sample mean beyond it) takes three samples
    # out; the estimator's onset (1.5 cm, 0.15 m/s) one or two
    assert early < late
    assert early == pytest.approx(1.0 + 2 / 30, abs=1e-5)
    assert late >= 1.0 + 3 / 30 - 1e-5


def test_departure_onset_does_not_start_a_reach_on_jitter_at_rest():
    predictor, feed, events = _resting_in_wide_a(onset=True)
    rest(feed, 0.0, 5.0, jitter=0.004, dt=1 / 30)
    assert not [c for c in predictor.calls if c[0] == "begin"]
    assert not of(events, "prediction")
