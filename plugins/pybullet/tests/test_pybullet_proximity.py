"""Hand–arm distance and ``contact`` events for a hand scripted into the forearm.

At the home pose the forearm tube is a capsule of radius 0.05 m on the line from the
elbow to the wrist, offset 0.049041 m (0.220941 − 0.1719) along the elbow axis. A hand
sphere of radius 0.04 m at distance ``s`` from that line, level with its middle, is
``s − 0.09`` m from the forearm's surface.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from pybullet_testing import pybullet_robot

HOME = [0.0, -1.571, 1.571, -1.571, -1.571, 0.0]
HAND_R = 0.04
FOREARM_R = 0.05
FOREARM_OFFSET = 0.220941 - 0.1719
A3 = -0.5723


def forearm_line(robot) -> tuple[np.ndarray, np.ndarray]:
    """The middle of the forearm tube's axis and a direction away from the rest of the arm."""
    origin, rotation = robot.link_pose("forearm_link")
    middle = origin + rotation @ np.array([A3 / 2, 0.0, FOREARM_OFFSET])
    side = rotation[:, 1]  # perpendicular to the tube and to the elbow axis
    shoulder, _ = robot.link_pose("upper_arm_link")
    if np.dot(side, shoulder - origin) > 0:  # approach from the side the upper arm is not
        side = -side
    return middle, side


def test_a_hand_pushed_into_the_forearm_gives_one_contact_there() -> None:
    with pybullet_robot({"home": HOME}, contact_m=0.05) as (robot, _, recorder):
        robot.add_hand(HAND_R)
        middle, side = forearm_line(robot)
        readings = []
        for s in np.linspace(0.49, 0.07, 22):  # 2 cm a step, ending 2 cm into it
            robot.set_hand(middle + s * side)
            readings.append((s, *robot.min_distance()))
        distances = [d for _, d, _ in readings]
        assert all(b < a for a, b in itertools.pairwise(distances))
        for s, distance, link in readings:
            assert link == "forearm_link"
            assert distance == pytest.approx(s - HAND_R - FOREARM_R, abs=1e-3)
        contacts = [e for e in recorder.events if e["type"] == "contact"]
        assert len(contacts) == 1  # once per approach, although many readings are < 5 cm
        assert contacts[0]["link"] == "forearm_link"
        # First reading under 5 cm: s = 0.15 gives 0.06; s = 0.13 gives 0.04.
        assert contacts[0]["distance_m"] == pytest.approx(0.13 - 0.09, abs=1e-3)
        # Not clipped at 0: the hand ended 2 cm inside the forearm's surface.
        figures = robot.proximity_figures()
        assert figures["contacts"] == 1 and figures["contacts_moving"] == 0  # arm standing
        assert figures["min_distance_m"] == pytest.approx(0.07 - 0.09, abs=1e-3)


def test_each_new_approach_counts_once_more() -> None:
    with pybullet_robot({"home": HOME}) as (robot, _, recorder):
        robot.add_hand(HAND_R)
        middle, side = forearm_line(robot)
        # in, hover, back off past 5 + 1 cm, in again; a retreat to only 5.5 cm is no new approach.
        for gap in (0.3, 0.02, 0.01, 0.03, 0.2, 0.03, 0.055, 0.03):
            robot.set_hand(middle + (gap + HAND_R + FOREARM_R) * side)
        assert [e["type"] for e in recorder.events] == ["contact", "contact"]
        assert robot.proximity_figures()["min_distance_m"] == pytest.approx(0.01, abs=1e-3)


def test_a_lost_or_far_hand_is_no_distance() -> None:
    with pybullet_robot({"home": HOME}, proximity_range_m=0.5) as (robot, _, recorder):
        assert robot.min_distance() == (math.inf, None)  # no hand yet
        robot.add_hand(HAND_R)
        middle, side = forearm_line(robot)
        robot.set_hand(middle + 2.0 * side)
        assert robot.min_distance() == (math.inf, None)  # beyond the range
        robot.set_hand(None)
        assert robot.min_distance() == (math.inf, None)
        assert recorder.events == []
        assert robot.proximity_figures() == {
            "contacts": 0, "contacts_moving": 0, "min_distance_m": None,
            "reach_closest_m": None, "reaches_in_contact": 0,
        }


def test_the_closest_approach_is_kept_per_reach_from_departure_to_departure() -> None:
    from reachflow.event_records import AreaEvent

    with pybullet_robot({"home": HOME}) as (robot, _, recorder):
        robot.add_hand(HAND_R)
        middle, side = forearm_line(robot)

        def reach(gaps, origin, target) -> None:
            robot.observe(AreaEvent(t=0.0, area=None, left=origin, left_t=0.0))
            for gap in gaps:
                robot.set_hand(middle + (gap + HAND_R + FOREARM_R) * side)
            robot.observe(AreaEvent(t=0.0, area=target))

        robot.observe(AreaEvent(t=0.0, area="N"))  # the first area: no reach yet
        robot.set_hand(middle + (0.001 + HAND_R + FOREARM_R) * side)
        reach((0.4, 0.2), "N", "QC1")
        reach((0.3, 0.03, 0.3), "QC1", "N")  # a contact on the way
        reach((0.5, -0.01, 0.5), "N", "QC2")  # 1 cm deep into the forearm
        robot.observe(AreaEvent(t=0.0, area=None, left="QC2", left_t=0.0))  # ends it
        figures = robot.proximity_figures()
        assert figures["reaches_in_contact"] == 2  # the first reach (0.2 m) is clear
        spread = figures["reach_closest_m"]
        assert spread["min"] == pytest.approx(-0.01, abs=1e-3)
        assert spread["p50"] == pytest.approx(0.03, abs=1e-3)
        assert figures["min_distance_m"] == pytest.approx(-0.01, abs=1e-3)
        contacts = [e["distance_m"] for e in recorder.events if e["type"] == "contact"]
        assert contacts[-1] < 0  # penetration as a negative distance in the event too
