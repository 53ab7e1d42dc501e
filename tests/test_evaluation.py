"""The judge, on hand-written event streams; every expected value is reasoned by hand.

Layout: N and M neutral, R and L critical. Helpers write the events a tracker emits.
A reach's window is [t_leave, t_enter): t_leave is the last sample inside the origin
(``left_t``), t_enter the time of the area event entering the target.
"""

from __future__ import annotations

import json
import math

import pytest

from reachflow.evaluation import Judge, judge_events
from reachflow.event_records import event_from_dict
from reachflow.geometry import Area

AREAS = {
    "N": Area("N", (0.3, 0.0, 0.8), 0.08, 0.1),
    "M": Area("M", (0.3, 0.4, 0.8), 0.08, 0.1),
    "R": Area("R", (0.8, -0.4, 0.8), 0.08, 0.1, critical=True),
    "L": Area("L", (0.8, 0.4, 0.8), 0.08, 0.1, critical=True),
}


def area(t, name, left=None, left_t=None):
    return {"t": t, "type": "area", "area": name, "left": left, "left_t": left_t}


def leave(t, name, left_t):
    """The hand left ``name`` at ``t``; its last sample inside was at ``left_t``."""
    return area(t, None, name, left_t)


def predict(t, target, origin=None):
    return {"t": t, "type": "prediction", "origin": origin, "target": target, "scores": {}}


def reach(origin, target, t_leave, t_enter, *predictions):
    """Leave ``origin`` (first sample outside 0.05 s after t_leave), predictions, enter."""
    return [leave(t_leave + 0.05, origin, t_leave), *predictions, area(t_enter, target)]


def start(at="N", t=0.0):
    return [area(t, at)]


def judge(*chunks):
    events = [e for chunk in chunks for e in chunk]
    return judge_events(AREAS, events)


# Demonstrations of N→R and R→N, so the reaches after them are judged.
DEMOS = [*start("N"), *reach("N", "R", 1.0, 2.0), *reach("R", "N", 3.0, 4.0)]


def test_the_first_reach_of_each_class_is_a_demonstration_not_judged():
    figures = judge(start(), reach("N", "R", 1.0, 2.0, predict(1.5, "R")))
    assert figures["reaches"] == 1 and figures["judged"] == 0
    assert figures["critical_reaches"] == 0
    assert figures["in_time_rate"] is None and figures["wrong_rate"] is None
    assert figures["median_lead_s"] is None
    assert figures["records"][0]["verdict"] == "demonstration"


def test_classes_are_ordered_pairs_of_areas():
    # N→R, R→N, N→L, L→N are four classes: all demonstrations. Then N→R is judged.
    figures = judge(
        start(),
        reach("N", "R", 1, 2),
        reach("R", "N", 3, 4),
        reach("N", "L", 5, 6),
        reach("L", "N", 7, 8),
        reach("N", "R", 9, 10, predict(9.5, "R")),
    )
    assert figures["reaches"] == 5 and figures["judged"] == 1
    assert [r["verdict"] for r in figures["records"]] == ["demonstration"] * 4 + ["in_time"]


def test_in_time_and_its_lead():
    figures = judge(DEMOS, reach("N", "R", 5.0, 6.0, predict(5.4, "R")))
    record = figures["records"][-1]
    assert (record["origin"], record["target"]) == ("N", "R")
    assert (record["t_leave"], record["t_enter"]) == (5.0, 6.0)
    assert record["verdict"] == "in_time" and record["wrong"] is False
    assert record["lead"] == pytest.approx(0.6)  # 6.0 - 5.4
    assert figures["in_time"] == 1 and figures["critical_reaches"] == 1
    assert figures["in_time_rate"] == 1.0 and figures["wrong_rate"] == 0.0
    assert figures["median_lead_s"] == pytest.approx(0.6)


def test_lead_counts_from_the_first_prediction_of_the_final_unbroken_run():
    # R at 5.1, withdrawn at 5.2, R again at 5.5 and repeated at 5.7: the final run of R
    # starts at 5.5, so the lead is 6.0 - 5.5.
    figures = judge(
        DEMOS,
        reach(
            "N", "R", 5.0, 6.0,
            predict(5.1, "R"), predict(5.2, None), predict(5.5, "R"), predict(5.7, "R"),
        ),
    )
    assert figures["records"][-1]["lead"] == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("predictions", "wrong"),
    [
        ([], False),  # never predicted
        ([predict(5.5, "R"), predict(5.8, None)], False),  # withdrawn before arrival
        ([predict(5.5, "M")], False),  # a neutral area named: late, but not wrong
        ([predict(5.5, "L")], True),  # the other critical area: late and wrong
    ],
)
def test_late_when_the_last_prediction_in_the_window_does_not_name_the_target(
    predictions, wrong
):
    figures = judge(DEMOS, reach("N", "R", 5.0, 6.0, *predictions))
    record = figures["records"][-1]
    assert record["verdict"] == "late" and record["lead"] is None
    assert record["wrong"] is wrong
    assert figures["in_time"] == 0 and figures["in_time_rate"] == 0.0
    assert figures["wrong"] == int(wrong)


def test_a_reach_can_be_in_time_and_wrong():
    # L named first (a robot heading to L would stop for nothing), then R in time.
    figures = judge(DEMOS, reach("N", "R", 5.0, 6.0, predict(5.2, "L"), predict(5.6, "R")))
    record = figures["records"][-1]
    assert record["verdict"] == "in_time" and record["wrong"] is True
    assert record["lead"] == pytest.approx(0.4)
    assert figures["in_time_rate"] == 1.0 and figures["wrong_rate"] == 1.0


def test_the_window_is_half_open():
    # A prediction at exactly t_leave counts; one at exactly t_enter does not.
    at_leave = judge(DEMOS, reach("N", "R", 5.0, 6.0, predict(5.0, "R")))
    assert at_leave["records"][-1]["verdict"] == "in_time"
    assert at_leave["records"][-1]["lead"] == pytest.approx(1.0)
    at_enter = [leave(5.05, "N", 5.0), predict(6.0, "R"), area(6.0, "R")]
    assert judge(DEMOS, at_enter)["records"][-1]["verdict"] == "late"


def test_a_prediction_standing_when_the_hand_left_counts_from_when_it_was_made():
    # R named at 4.5 while the hand was setting off inside N (left at 5.0) and never
    # withdrawn: the robot was kept out of R from 4.5, so the lead is 6.0 - 4.5.
    figures = judge(DEMOS, [predict(4.5, "R")], reach("N", "R", 5.0, 6.0))
    record = figures["records"][-1]
    assert record["verdict"] == "in_time" and record["predicted"] == ["R"]
    assert record["lead"] == pytest.approx(1.5)
    assert figures["stray_stops"] == 0


def test_a_standing_prediction_of_another_area_is_wrong():
    figures = judge(DEMOS, [predict(4.5, "L")], reach("N", "R", 5.0, 6.0, predict(5.5, "R")))
    record = figures["records"][-1]
    assert record["predicted"] == ["L", "R"]
    assert record["verdict"] == "in_time" and record["wrong"] is True
    assert record["lead"] == pytest.approx(0.5)


def test_a_prediction_withdrawn_before_the_hand_left_is_a_stray_stop():
    # L named at 4.2 and withdrawn at 4.4 while the hand stayed in N: it stopped a robot
    # for nothing but belongs to no window; R named again (4.6-4.7) is the reach's own target.
    events = [predict(4.2, "L"), predict(4.4, None), predict(4.6, "R"), predict(4.7, None)]
    figures = judge(DEMOS, events, reach("N", "R", 5.0, 6.0))
    record = figures["records"][-1]
    assert record["verdict"] == "late" and record["predicted"] == []
    assert record["stray_stops"] == 1 and figures["stray_stops"] == 1


def test_t_leave_is_the_last_time_the_hand_left_the_origin():
    # N left at 5.0, back in N at 5.3 (not a reach), left again at 5.6, then R at 6.0.
    # The window starts at 5.6: L predicted at 5.2 (first excursion) is outside it.
    events = [
        leave(5.05, "N", 5.0),
        predict(5.2, "L"),
        area(5.3, "N"),
        leave(5.65, "N", 5.6),
        predict(5.8, "R"),
        area(6.0, "R"),
    ]
    figures = judge(DEMOS, events)
    record = figures["records"][-1]
    assert figures["reaches"] == 3  # the excursion was no reach
    assert record["t_leave"] == 5.6
    assert record["verdict"] == "in_time" and record["wrong"] is False
    assert record["lead"] == pytest.approx(0.2)
    # re-entering N withdrew L (the tracker does so): L stopped a robot for nothing
    assert record["stray_stops"] == 1


def test_reentering_the_origin_is_not_a_reach():
    figures = judge(start(), [leave(1.05, "N", 1.0), area(1.5, "N"), leave(2.05, "N", 2.0)])
    assert figures["reaches"] == 0 and figures["records"] == []


def test_a_direct_change_of_area_is_a_reach_with_a_window_of_one_interval():
    # The tracker's area event entering R also reports leaving N, last inside at 5.95.
    events = [predict(5.95, "R"), area(6.0, "R", left="N", left_t=5.95)]
    record = judge(DEMOS, events)["records"][-1]
    assert (record["t_leave"], record["t_enter"]) == (5.95, 6.0)
    assert record["verdict"] == "in_time" and record["lead"] == pytest.approx(0.05)


def test_false_stops_count_each_distinct_critical_area_named_on_a_neutral_reach():
    # R→N judged: L, R, L named on the way back to neutral N: two distinct areas, two stops.
    events = reach(
        "N", "R", 5.0, 6.0, predict(5.5, "R")
    ) + reach("R", "N", 7.0, 8.0, predict(7.2, "L"), predict(7.4, "R"), predict(7.6, "L"))
    figures = judge(DEMOS, events)
    record = figures["records"][-1]
    assert record["verdict"] == "false_stop" and record["false_stops"] == 2
    assert figures["false_stops"] == 2
    # The neutral reach is judged but is no critical reach: the rates are N→R's only.
    assert figures["judged"] == 2 and figures["critical_reaches"] == 1
    assert figures["in_time_rate"] == 1.0


def test_a_neutral_reach_naming_only_neutral_areas_is_fine():
    figures = judge(DEMOS, reach("N", "R", 5, 6), reach("R", "N", 7, 8, predict(7.5, "N")))
    record = figures["records"][-1]
    assert record["verdict"] == "ok" and record["false_stops"] == 0
    assert figures["false_stops"] == 0


def test_demonstrations_count_no_false_stops():
    figures = judge(start(), reach("N", "M", 1, 2, predict(1.5, "R")))
    assert figures["false_stops"] == 0 and figures["records"][0]["false_stops"] == 0


def test_rates_and_median_lead_over_several_reaches():
    # Four judged N→R reaches, the k-th leaving N at t = 5 + 4k and entering R 1 s later:
    #   k=0: R at 5.8             → in time, lead 6.0 - 5.8 = 0.2
    #   k=1: L at 9.2, R at 9.6   → in time, lead 10.0 - 9.6 = 0.4, and wrong
    #   k=2: R at 13.1            → in time, lead 14.0 - 13.1 = 0.9
    #   k=3: nothing              → late
    # in time 3/4, wrong 1/4, median lead of (0.2, 0.4, 0.9) = 0.4.
    predictions = [
        [predict(5.8, "R")],
        [predict(9.2, "L"), predict(9.6, "R")],
        [predict(13.1, "R")],
        [],
    ]
    events = list(DEMOS)
    for k, made in enumerate(predictions):
        t = 5.0 + 4 * k
        events += reach("N", "R", t, t + 1.0, *made)
        events += reach("R", "N", t + 2.0, t + 3.0)
    figures = judge(events)
    in_time = [r for r in figures["records"] if r["verdict"] == "in_time"]
    assert [r["lead"] for r in in_time] == pytest.approx([0.2, 0.4, 0.9])
    assert figures["critical_reaches"] == 4 and figures["in_time"] == 3
    assert figures["in_time_rate"] == 0.75 and figures["wrong_rate"] == 0.25
    assert figures["median_lead_s"] == pytest.approx(0.4)
    # The R→N reaches after the demonstration are judged neutral reaches.
    assert figures["judged"] == 8 and figures["reaches"] == 10


def test_an_unfinished_reach_and_other_event_types_are_ignored():
    events = [
        *DEMOS,
        {"t": 4.5, "type": "robot", "state": "moving", "target": "qc1_in", "reason": ""},
        {"t": 4.6, "type": "hand", "position": None, "confidence": 0.0},
        {"t": 4.7, "type": "motion", "origin": "R", "target": "N", "learnt": True},
        leave(5.05, "N", 5.0),
        predict(5.5, "R"),
    ]
    figures = judge(events)
    assert figures["reaches"] == 2 and figures["judged"] == 0


def test_area_events_before_the_first_area_are_ignored():
    figures = judge([area(0.0, None)], start(t=0.5), reach("N", "R", 1.0, 2.0))
    assert figures["reaches"] == 1
    assert figures["records"][0]["t_leave"] == 1.0


def test_feeding_events_one_by_one_equals_judging_the_stream_and_is_json():
    events = [*DEMOS, *reach("N", "R", 5.0, 6.0, predict(5.4, "R"))]
    one_by_one = Judge(AREAS)
    for event in events:  # the run's subscribers get typed records
        one_by_one.observe(event_from_dict(event))
    figures = one_by_one.figures()
    assert figures == judge_events(AREAS, events)
    assert json.loads(json.dumps(figures)) == figures
    assert set(figures["records"][0]) >= {
        "origin", "target", "t_leave", "t_enter", "verdict", "lead", "wrong", "false_stops",
    }


def scored(t, target, **scores):
    return {"t": t, "type": "prediction", "origin": "N", "target": target, "scores": scores}


def test_lead_distribution_has_the_tenth_median_and_ninetieth_percentiles():
    # five judged N→R reaches with leads 0.1 .. 0.5 s (named at t_enter - lead)
    chunks = [DEMOS]
    for i, lead in enumerate([0.3, 0.1, 0.5, 0.2, 0.4]):
        t0 = 10.0 * (i + 1)
        chunks.append(reach("N", "R", t0, t0 + 1.0, predict(t0 + 1.0 - lead, "R")))
        chunks.append(reach("R", "N", t0 + 2.0, t0 + 3.0))
    figures = judge(*chunks)
    assert figures["median_lead_s"] == pytest.approx(0.3)
    # sorted 0.1 0.2 0.3 0.4 0.5: p10 lies 0.4 of the way from 0.1 to 0.2
    assert figures["lead_s"] == pytest.approx({"p10": 0.14, "p50": 0.3, "p90": 0.46})


def test_no_in_time_reach_gives_no_lead_percentiles_and_no_calibration():
    figures = judge(DEMOS, reach("N", "R", 10.0, 11.0))
    assert figures["lead_s"] == {"p10": None, "p50": None, "p90": None}
    assert figures["calibration"] == {"pairs": 0, "brier": None, "reliability": []}


def test_calibration_pairs_every_scored_area_of_each_decision_with_the_truth():
    figures = judge(
        DEMOS,
        # judged N→R: first named L at 0.7 (wrong), then R at 0.9
        reach(
            "N", "R", 10.0, 11.0, scored(10.3, "L", L=0.7, R=0.3), scored(10.6, "R", R=0.9, L=0.1)
        ),
        reach("R", "N", 12.0, 13.0),
    )
    cal = figures["calibration"]
    assert cal["pairs"] == 4
    # (0.3-1)² + (0.7-0)² + (0.9-1)² + (0.1-0)² = 0.49 + 0.49 + 0.01 + 0.01
    assert cal["brier"] == pytest.approx(1.0 / 4)
    bins = {round(b["p"], 2): (b["observed"], b["count"]) for b in cal["reliability"]}
    assert bins == {0.1: (0.0, 1), 0.3: (1.0, 1), 0.7: (0.0, 1), 0.9: (1.0, 1)}


def test_demonstrations_add_no_calibration_pairs():
    figures = judge(start(), reach("N", "R", 1.0, 2.0, scored(1.5, "R", R=0.9, L=0.1)))
    assert figures["calibration"]["pairs"] == 0



def hand(t, x, y, z=0.8):
    return {"t": t, "type": "hand", "position": [x, y, z], "confidence": 1.0}


STEP_M = 0.5 / 30
"""The tracked hand moves 0.5 m/s at 30 Hz: 1.67 cm a sample."""


def tracked_reach(t0: float) -> tuple[list[dict], float, float]:
    """Enter N at ``t0``, rest at its centre for 12 samples (one of them 1 cm off,
    which the rest point, a median, ignores), then move straight towards R at STEP_M a
    sample until inside R. Returns the events, when the hand was first 3 cm from where
    it rested (the 2nd sample of the reach: 3.3 cm) and when it entered R."""
    rest = AREAS["N"].center
    ux, uy = 0.5 / math.hypot(0.5, 0.4), -0.4 / math.hypot(0.5, 0.4)
    events, left = [area(t0, "N")], False
    for i in range(12):
        events.append(hand(t0 + i / 30, rest[0] + (0.01 if i == 5 else 0.0), rest[1]))
    k = 0
    while True:
        k += 1
        t = t0 + (11 + k) / 30
        point = (rest[0] + ux * STEP_M * k, rest[1] + uy * STEP_M * k, 0.8)
        events.append(hand(t, *point[:2]))
        if not left and not AREAS["N"].contains(point):
            events.append(leave(t, "N", t - 1 / 30))
            left = True
        if AREAS["R"].contains(point):
            events.append(area(t, "R"))
            return events, t0 + 13 / 30, t


def test_the_oracle_names_the_target_3_cm_from_the_rest_point():
    """Its lead is t_enter minus the first sample 3 cm from where the hand rested in
    the origin, whatever the methods predicted (here: nothing)."""
    demo, _, t_end = tracked_reach(0.0)
    judged, three_cm, t_enter = tracked_reach(t_end + 1.0)
    figures = judge_events(AREAS, [*demo, *judged])
    record = figures["records"][-1]
    assert (record["origin"], record["target"], record["verdict"]) == ("N", "R", "late")
    assert record["oracle_lead"] == pytest.approx(t_enter - three_cm, abs=1e-5)
    oracle = figures["oracle"]
    assert oracle["distance_m"] == 0.03 and oracle["in_time_rate"] == 1.0
    assert oracle["median_lead_s"] == pytest.approx(record["oracle_lead"])
    assert figures["records"][0]["oracle_lead"] is None  # a demonstration: not judged


def test_without_hand_events_there_is_no_oracle():
    figures = judge(DEMOS, reach("N", "R", 5.0, 6.0, predict(5.5, "R")))
    assert figures["records"][-1]["oracle_lead"] is None
    assert figures["oracle"]["in_time_rate"] is None  # unknown, not 0 %
    assert figures["oracle"]["median_lead_s"] is None


def test_the_judge_keeps_only_the_hands_last_seconds():
    """A hand that never enters an area must not grow the judge's memory."""
    from reachflow.evaluation import ORACLE_TRACK_S
    from reachflow.event_records import event_from_dict

    judge_ = Judge(AREAS)
    for i in range(3000):  # 100 s at 30 Hz, between the areas
        judge_.observe(event_from_dict(hand(i / 30, 0.55, 0.0)))
    assert len(judge_._track) <= ORACLE_TRACK_S * 30 + 1
