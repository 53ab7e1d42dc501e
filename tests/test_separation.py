"""The distance guard's formula and rules, against an arm of one capsule placed in code.

Numbers used below (the defaults): v_h 1.6 m/s, T_r 0.1 s, T_s 0.4 s, B 0.4 m, C 0.1 m,
minimum scale 0.1, so a standing arm at the minimum scale needs
S = 1.6·(0.1 + 0.04) + 0.004 + 0.1 = 0.328 m, and at full speed
S(1) = 1.6·0.5 + 0.4 + 0.1 = 1.3 m (plus v_r·T_r while it approaches).
"""

from __future__ import annotations

import math

import pytest

from reachflow.separation import SeparationGuard, SeparationSettings

RADIUS = 0.05


class Arm:
    """One capsule along x at height 1 m, from x0 to x0 + 0.5 m; move it by setting x0."""

    def __init__(self) -> None:
        self.x0 = 0.0

    def joints(self) -> list[float]:
        return []

    def arm_capsules(self):
        return [((self.x0, 0.0, 1.0), (self.x0 + 0.5, 0.0, 1.0), RADIUS)]


def guard(arm: Arm, **options) -> SeparationGuard:
    return SeparationGuard(
        SeparationSettings.from_options(options), arm, resume_after_s=1.0,
        hand_lost_s=0.5, now=0.0,
    )


def hand_at(distance: float) -> tuple[float, float, float]:
    """A hand ``distance`` from the capsule's surface, beside its middle (along y)."""
    return (0.25, distance + RADIUS, 1.0)


def test_the_protective_distance_is_the_iso_formula_scaled_by_speed() -> None:
    g = guard(Arm())
    assert g.protective_distance(1.0, 0.0) == pytest.approx(1.6 * 0.5 + 0.4 + 0.1)
    assert g.protective_distance(1.0, 2.0) == pytest.approx(1.3 + 2.0 * 0.1)
    assert g.protective_distance(0.1, 0.0) == pytest.approx(1.6 * 0.14 + 0.004 + 0.1)
    fixed = guard(Arm(), stopping_scales_with_speed=False)
    assert fixed.protective_distance(0.1, 0.0) == pytest.approx(1.3)


def walk_in(g: SeparationGuard, to: float, *, start: float = 1.8, t: float = 0.0):
    """The hand approaching at the standard's 1.6 m/s (5 cm per 30-Hz sample) from
    ``start`` to ``to``; returns the verdicts and the time after the last."""
    verdicts, d = [], start
    while d > to + 1e-9:
        verdicts.append(g.assess(t, hand_at(d)))
        d, t = max(to, d - 0.0533), t + 1 / 30
    verdicts.append(g.assess(t, hand_at(to)))
    return verdicts, t + 1 / 30


def test_a_hand_walking_in_slows_the_arm_step_by_step_without_stopping_it() -> None:
    g = guard(Arm())
    verdicts, _ = walk_in(g, 0.4)
    scales = [v.speed_scale for v in verdicts]
    assert scales[0] == 1.0
    assert not any(v.stop for v in verdicts)
    assert scales == sorted(scales, reverse=True)
    assert scales[-1] == pytest.approx(0.1)
    assert verdicts[-1].text.startswith("separation 0.40 m: speed 10 %")
    # Half-way up the ramp (S(0.1) + v_h·T_r = 0.488 m, band 0.972 m) the scale is
    # half-way from 0.1 to 1.
    g2 = guard(Arm())
    middle = walk_in(g2, 0.488 + 0.972 / 2)[0][-1]
    assert middle.speed_scale == pytest.approx(0.55, abs=0.05)


def test_below_the_protective_distance_it_stops_and_resumes_after_the_resume_time() -> None:
    g = guard(Arm())
    _, t = walk_in(g, 0.4)  # slowed to the minimum first
    stop = g.assess(t, hand_at(0.2))
    assert stop.stop and stop.text == "separation 0.20 m < 0.33 m"
    assert g.assess(t + 0.1, hand_at(1.5)).stop  # clear, but the resume time runs from here
    assert g.assess(t + 1.0, hand_at(1.5)).stop
    back = g.assess(t + 1.15, hand_at(1.5))
    assert not back.stop
    assert back.text.startswith("separation 1.50 m: resumed")
    # Clear again only after an unbroken second: a new intrusion restarts the timer.
    t += 1.2
    assert g.assess(t, hand_at(0.1)).stop
    assert g.assess(t + 0.1, hand_at(1.5)).stop
    assert g.assess(t + 1.0, hand_at(1.5)).stop
    assert not g.assess(t + 1.15, hand_at(1.5)).stop


def test_a_hand_appearing_close_to_an_arm_at_full_speed_stops_it() -> None:
    g = guard(Arm())
    assert g.assess(0.0, hand_at(1.8)).speed_scale == 1.0
    verdict = g.assess(0.033, hand_at(0.9))  # fine at 10 %, too close for 100 %
    assert verdict.stop
    assert verdict.protective_m == pytest.approx(1.3)
    assert verdict.text == "separation 0.90 m < 1.30 m"


def test_the_arm_approaching_the_hand_raises_the_protective_distance() -> None:
    arm = Arm()
    g = guard(arm)
    hand = (3.5, 0.0, 1.0)  # on the capsule's axis, 2.95 m ahead of its end
    first = g.assess(0.0, hand)
    arm.x0 = 0.02  # 2 cm in 10 ms: 2 m/s towards the hand
    second = g.assess(0.01, hand)
    assert second.separation_m == pytest.approx(first.separation_m - 0.02)
    assert second.protective_m == pytest.approx(1.3 + 2.0 * 0.1)
    arm.x0 = 0.0  # moving away: no approach speed
    assert g.assess(0.02, hand).protective_m == pytest.approx(1.3)


def test_a_short_dropout_moves_the_last_hand_closer_and_a_long_one_stops() -> None:
    g = guard(Arm())
    g.assess(0.0, hand_at(2.0))
    gap = g.assess(0.25, None)
    assert not gap.stop
    assert gap.separation_m == pytest.approx(2.0 - 1.6 * 0.25)
    lost = g.assess(0.5, None)
    assert lost.stop and lost.text == "hand lost: no hand data for 0.5 s"
    assert lost.separation_m == -math.inf
    assert g.assess(0.6, hand_at(2.0)).stop  # the resume time runs from the first sample
    assert not g.assess(1.65, hand_at(2.0)).stop


def test_no_hand_yet_is_not_a_stop_until_hand_lost_s() -> None:
    g = guard(Arm())
    assert not g.assess(0.1, None).stop
    assert g.assess(0.5, None).stop


def test_the_scale_changes_in_steps_with_hysteresis() -> None:
    g = guard(Arm(), scale_step=0.1)
    _, t = walk_in(g, 0.8)
    seen = [g.assess(t + i * 0.03, hand_at(d)).speed_scale
            for i, d in enumerate([0.8, 0.805, 0.795, 0.81, 0.8, 0.79])]
    assert len(set(seen)) == 1  # a centimetre of jitter changes nothing
    assert round(seen[0] * 10) == pytest.approx(seen[0] * 10)  # a multiple of the step
    higher = g.assess(t + 0.3, hand_at(1.0)).speed_scale
    assert higher >= seen[0] + 0.1 - 1e-9
