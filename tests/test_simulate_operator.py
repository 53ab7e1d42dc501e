"""The simulated operator's motion: where its hand goes, how it moves, in which order."""

from __future__ import annotations

import itertools
from collections import Counter

import numpy as np
import pytest

from reachflow.geometry import Area
from reachflow.simulate import OperatorParams, simulate_session
from reachflow.simulate.operator import plan_operator
from reachflow.simulate.params import Dropout
from reachflow.simulate.paths import DwellPath, ReachPath, inside, min_jerk
from reachflow.simulate.sequence import visit_order

# The thesis' short quality-control separation: N→Right 49 cm, N→Left 54 cm, R↔L 38 cm.
QC = {
    "N": Area("N", (0.300, 0.000, 0.80), 0.08, 0.10),
    "Right": Area("Right", (0.775, -0.122, 0.80), 0.08, 0.10, critical=True),
    "Left": Area("Left", (0.775, 0.258, 0.80), 0.08, 0.10, critical=True),
}

# A row of targets 15 cm apart: reaching from one end to the other passes over the middle.
ROW = {
    "rest": Area("rest", (0.30, 0.00, 0.80), 0.06, 0.10),
    "A": Area("A", (0.55, -0.15, 0.80), 0.06, 0.10, critical=True),
    "B": Area("B", (0.55, 0.00, 0.80), 0.06, 0.10, critical=True),
    "C": Area("C", (0.55, 0.15, 0.80), 0.06, 0.10, critical=True),
}


def reach_segments(plan):
    return [s for s in plan.segments if isinstance(s.path, ReachPath)]


def fine_track(plan, step=0.002):
    times = np.arange(0.0, plan.duration, step)
    return times, plan.position(times)


def visited(points, areas):
    """Areas entered along a track, consecutive repeats merged (what a tracker sees)."""
    names = []
    for p in points:
        if np.isnan(p[0]):
            continue
        hit = [n for n, a in areas.items() if a.contains(p)]
        assert len(hit) <= 1
        if hit and (not names or names[-1] != hit[0]):
            names.append(hit[0])
    return names


def test_min_jerk_profile_is_smooth_and_symmetric():
    s = np.linspace(0, 1, 1001)
    y = min_jerk(s)
    assert y[0] == 0.0 and y[-1] == pytest.approx(1.0)
    assert min_jerk(0.5) == pytest.approx(0.5)
    v = np.gradient(y, s)
    assert np.argmax(v) == 500  # peak speed exactly at the middle
    assert v.max() == pytest.approx(1.875, rel=1e-3)  # 30 s²(1-s)² at s = 1/2
    assert v[0] < 1e-3 and v[-1] < 1e-3


@pytest.mark.parametrize("areas", [QC, ROW], ids=["qc", "row"])
def test_paths_end_inside_their_targets_and_stay_there_while_dwelling(areas):
    plan = plan_operator(areas, 40, np.random.default_rng(3), OperatorParams())
    for segment, reach in zip(reach_segments(plan), plan.reaches, strict=True):
        target = areas[reach.target]
        assert target.contains(segment.path.end)
        assert areas[reach.origin].contains(segment.path.start)
    for segment, visit in zip(
        (s for s in plan.segments if isinstance(s.path, DwellPath)), plan.visits, strict=True
    ):
        t = np.linspace(0, segment.path.duration, 200)
        assert inside(areas[visit.area], segment.path.at(t)).all()


@pytest.mark.parametrize("areas", [QC, ROW], ids=["qc", "row"])
def test_paths_pass_above_other_areas_so_the_track_visits_only_the_intended_areas(areas):
    plan = plan_operator(areas, 60, np.random.default_rng(11), OperatorParams())
    _, track = fine_track(plan)
    assert visited(track, areas) == [v.area for v in plan.visits]
    assert all(r.clear for r in plan.reaches)


def test_a_reach_over_a_neighbour_lifts_above_it_with_clearance():
    params = OperatorParams()
    plan = plan_operator(ROW, 2, np.random.default_rng(0), params, ["A", "C", "A"])
    middle = ROW["B"]
    for segment in reach_segments(plan):
        assert segment.path.passes_over == ("B",)
        t = np.arange(0, segment.path.duration, 0.001)
        p = segment.path.at(t)
        above = np.hypot(p[:, 0] - 0.55, p[:, 1] - 0.0) <= middle.radius
        # Over B the hand is higher than B's top plus the clearance: 0.8 + 0.1 + 0.04.
        assert above.any() and p[above, 2].min() >= 0.94 - 1e-9


def test_velocity_profile_is_bell_shaped():
    plan = plan_operator(QC, 40, np.random.default_rng(5), OperatorParams())
    segments = [s for s in reach_segments(plan) if not s.path.passes_over]
    assert len(segments) > 30
    for segment in segments:
        t = np.linspace(0, segment.path.duration, 801)
        speed = np.linalg.norm(np.gradient(segment.path.at(t), t, axis=0), axis=1)
        peak = int(np.argmax(speed))
        assert 0.3 <= t[peak] / segment.path.duration <= 0.7
        assert speed[0] < 0.02 * speed[peak] and speed[-1] < 0.02 * speed[peak]
        # Rising before the peak and falling after it, sampled coarsely.
        coarse = speed[::80]
        k = int(np.argmax(coarse))
        assert np.all(np.diff(coarse[: k + 1]) > 0) and np.all(np.diff(coarse[k:]) < 0)


def test_random_paths_vary_durations_lifts_and_bows_within_their_ranges():
    params = OperatorParams(paths="random")
    plan = plan_operator(QC, 80, np.random.default_rng(8), params)
    reaches = [s.path for s in reach_segments(plan)]
    durations = np.array([p.duration for p in reaches])
    low = params.reach_s[0] * (1 - params.reach_spread)
    high = params.reach_s[1] * (1 + params.reach_spread)
    assert durations.min() >= low and durations.max() <= high
    assert durations.std() > 0.05
    # Longer reaches take longer: R↔L (38 cm) on average shorter than N→Left (54 cm).
    by_pair = {}
    for reach, path in zip(plan.reaches, reaches, strict=True):
        by_pair.setdefault(frozenset((reach.origin, reach.target)), []).append(path.duration)
    assert np.mean(by_pair[frozenset(("Right", "Left"))]) < np.mean(
        by_pair[frozenset(("N", "Left"))]
    )
    lifts = np.array([p.lift for p in reaches])
    assert lifts.min() >= params.lift_m[0] and lifts.max() <= params.lift_m[1]
    assert lifts.std() > 0.01
    bows = []
    for path in reaches:
        t = np.linspace(0, path.duration, 401)
        xy = path.at(t)[:, :2] - path.start[:2]
        d = path.end[:2] - path.start[:2]
        sideways = (d[0] * xy[:, 1] - d[1] * xy[:, 0]) / np.hypot(*d)
        bows.append(sideways[np.argmax(np.abs(sideways))] / np.hypot(*d))
    bows = np.array(bows)
    assert np.abs(bows).max() <= params.bow[1] + 1e-9
    assert (bows > 0.02).any() and (bows < -0.02).any()  # both sides
    dwells = [s.path.duration for s in plan.segments if isinstance(s.path, DwellPath)]
    assert min(dwells) >= params.dwell_s[0] and max(dwells) <= params.dwell_s[1]


def test_the_hand_moves_a_little_while_dwelling():
    plan = plan_operator(QC, 10, np.random.default_rng(2), OperatorParams(dwell_motion_m=0.01))
    for segment in plan.segments:
        if isinstance(segment.path, DwellPath):
            t = np.linspace(0, segment.path.duration, 300)
            offsets = np.linalg.norm(segment.path.at(t) - segment.path.point, axis=1)
            assert offsets.max() <= 0.01 + 1e-12
            if segment.path.duration > 1.0:
                assert offsets.max() > 0.001


def test_truth_times_are_when_the_noise_free_hand_enters_each_target():
    plan = plan_operator(QC, 20, np.random.default_rng(4), OperatorParams())
    for reach in plan.reaches:
        target = QC[reach.target]
        just_before, at = plan.position(np.array([reach.t_enter - 0.002, reach.t_enter]))
        assert not target.contains(just_before) and target.contains(at)
        assert reach.t_start <= reach.t_leave < reach.t_enter <= reach.t_end
    assert [v.t_enter for v in plan.visits[1:]] == [r.t_enter for r in plan.reaches]


def test_task_sequence_goes_neutral_critical_neutral_with_some_critical_to_critical():
    order = visit_order(QC, 400, np.random.default_rng(1), "task")
    assert len(order) == 401 and order[0] == "N"
    moves = Counter(itertools.pairwise(order))
    assert all(a != b for a, b in moves)
    # With one neutral area every reach from N goes to a critical one; from a critical
    # area 75 % go back to N and the rest to the other critical area.
    from_critical = sum(c for (a, _), c in moves.items() if a != "N")
    back = sum(c for (a, b), c in moves.items() if a != "N" and b == "N")
    assert 0.68 <= back / from_critical <= 0.82
    assert moves[("Right", "Left")] > 5 and moves[("Left", "Right")] > 5


def test_task_sequence_also_moves_between_neutral_areas():
    areas = {**QC, "M": Area("M", (0.3, 0.3, 0.8), 0.08, 0.1)}
    order = visit_order(areas, 300, np.random.default_rng(2), "task")
    moves = Counter(itertools.pairwise(order))
    neutral_pairs = moves[("N", "M")] + moves[("M", "N")]
    from_neutral = sum(c for (a, _), c in moves.items() if a in ("N", "M"))
    assert 0.12 <= neutral_pairs / from_neutral <= 0.28  # 20 % of neutral departures


def test_random_sequence_visits_every_area_and_never_repeats():
    order = visit_order(ROW, 200, np.random.default_rng(3), "random")
    assert set(order) == set(ROW)
    assert all(a != b for a, b in itertools.pairwise(order))


def test_explicit_sequences_are_followed_and_repeated():
    rng = np.random.default_rng(0)
    assert visit_order(QC, 5, rng, ["N", "Right", "N", "Left"]) == [
        "N", "Right", "N", "Left", "N", "Right",
    ]
    # A closed loop [N, Right, N] repeats as N Right N Right ..., never N N.
    assert visit_order(QC, 4, rng, ["N", "Right", "N"]) == ["N", "Right", "N", "Right", "N"]


@pytest.mark.parametrize(
    ("sequence", "message"),
    [
        (["N", "Rigth"], "sequence[1]: unknown area 'Rigth'"),
        (["N", "N"], "at least two different areas"),
        (["N", "Left", "Left"], "'Left' follows itself"),
        ("round-robin", "unknown mode 'round-robin'"),
    ],
)
def test_bad_sequences_are_refused_with_the_reason(sequence, message):
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        visit_order(QC, 4, np.random.default_rng(0), sequence)


def test_same_seed_gives_the_same_session_and_another_seed_does_not():
    a = simulate_session(QC, 20, 42)
    b = simulate_session(QC, 20, 42)
    c = simulate_session(QC, 20, 43)
    assert np.array_equal(a.times, b.times)
    assert np.array_equal(a.positions, b.positions, equal_nan=True)
    assert a.truth == b.truth
    assert a.truth != c.truth


def test_changing_the_sensor_noise_leaves_the_operator_alone():
    quiet_params = OperatorParams(jitter_m=0.0, dropout=Dropout(fraction=0.0))
    quiet = simulate_session(QC, 20, 9, quiet_params)
    noisy = simulate_session(QC, 20, 9, OperatorParams(jitter_m=0.03, rate_hz=(20, 20)))
    assert quiet.truth == noisy.truth
    assert quiet.reaches == noisy.reaches


def test_invalid_params_name_the_field():
    with pytest.raises(ValueError, match=r"rate_hz: \[30.0, 10.0\] must be \[low, high\]"):
        OperatorParams.from_options({"rate_hz": [30, 10]})
    with pytest.raises(ValueError, match="jitter_m"):
        OperatorParams.from_options({"jitter_m": -0.01})
    with pytest.raises(ValueError, match="at least two areas"):
        simulate_session({"N": QC["N"]}, 3, 0)


def _shapes_by_pair(plan):  # type: ignore[no-untyped-def]
    by_pair: dict[tuple[str, str], list] = {}
    for reach, segment in zip(plan.reaches, reach_segments(plan), strict=True):
        by_pair.setdefault((reach.origin, reach.target), []).append(segment.path)
    return by_pair


def _bow_shares(paths):  # type: ignore[no-untyped-def]
    return np.array([p.bow / np.hypot(*(p.end[:2] - p.start[:2])) for p in paths])


def test_persistent_paths_repeat_each_pairs_shape_with_a_small_variation():
    params = OperatorParams(paths="persistent", path_spread=0.1, bow=(0.05, 0.15))
    by_pair = _shapes_by_pair(plan_operator(QC, 80, np.random.default_rng(8), params))
    repeated = {pair: paths for pair, paths in by_pair.items() if len(paths) >= 5}
    assert len(repeated) >= 3
    means = []
    for paths in repeated.values():
        bows = _bow_shares(paths)
        assert np.all(np.sign(bows) == np.sign(bows[0]))  # a habit keeps its side
        durations = np.array([p.duration for p in paths])
        assert 0.02 < durations.std() / durations.mean() < 0.2
        means.append(float(np.mean(bows)))
    assert np.ptp(means) > 0.02  # each pair has its own habit


def test_persistent_paths_without_spread_are_the_same_shape_every_time():
    params = OperatorParams(paths="persistent", path_spread=0.0)
    by_pair = _shapes_by_pair(plan_operator(QC, 40, np.random.default_rng(3), params))
    for paths in by_pair.values():
        first = paths[0]
        for p in paths[1:]:
            if not p.passes_over and not first.passes_over and p.reshaped == first.reshaped:
                assert (p.duration, p.lift, p.rise) == (first.duration, first.lift, first.rise)
        assert len(set(np.round(_bow_shares(paths), 12))) == 1


def test_random_paths_bow_to_either_side_within_one_pair():
    params = OperatorParams(paths="random", bow=(0.05, 0.15))
    by_pair = _shapes_by_pair(plan_operator(QC, 80, np.random.default_rng(8), params))
    assert any(len(set(np.sign(_bow_shares(p)))) == 2 for p in by_pair.values())
