"""The decoder on maps drawn with known answers (openpose_testing.draw_maps)."""

from __future__ import annotations

import numpy as np
import pytest
from openpose_testing import draw_maps as draw
from openpose_testing import person_at
from reachflow_openpose.decode import (
    LIMBS,
    PARTS,
    DecodeSettings,
    Peak,
    Person,
    decode_people,
    find_peaks,
    pick_person,
    score_limb,
)

TOLERANCE_PX = 0.25
"""Peaks of symmetric Gaussians at integer pixels: the parabola refinement has no bias
to speak of there; a wrong part would be tens of pixels off."""


def assert_person_is(person: Person, skeleton: dict[str, tuple[float, float]]) -> None:
    for name in PARTS:
        peak = person.part(name)
        if name not in skeleton:
            assert peak is None, name
            continue
        assert peak is not None, f"{name} missing"
        assert peak.x == pytest.approx(skeleton[name][0], abs=TOLERANCE_PX), name
        assert peak.y == pytest.approx(skeleton[name][1], abs=TOLERANCE_PX), name


def test_limb_table_is_a_tree_from_the_neck_plus_two_redundant_links() -> None:
    # Every PAF channel is used exactly once, and walking the first 17 limbs in order
    # reaches every part from the neck, each part after its parent.
    channels = sorted(c for limb in LIMBS for c in (limb.paf_x, limb.paf_y))
    assert channels == list(range(38))
    reached = {PARTS.index("neck")}
    for limb in LIMBS[:17]:
        assert limb.part_a in reached
        reached.add(limb.part_b)
    assert reached == set(range(18))


def test_peaks_are_local_maxima_above_the_threshold_strongest_first() -> None:
    heat, _ = draw(
        [{"right_wrist": (30.0, 20.0)}, {"right_wrist": (70.0, 40.0)},
         {"right_wrist": (50.0, 60.0)}],
        100, 80, amplitudes=[0.6, 1.0, 0.05],
    )
    peaks = find_peaks(heat[4])
    # The 0.05 one is under CMU's 0.1 threshold; the others come strongest first.
    assert [(round(p.x), round(p.y)) for p in peaks] == [(70, 40), (30, 20)]
    assert peaks[0].score == pytest.approx(1.0, abs=1e-6)
    assert peaks[1].score == pytest.approx(0.6, abs=1e-6)


def test_peaks_are_refined_below_a_pixel() -> None:
    # A Gaussian centred between pixels: the integer maximum is 0.3 px off, the
    # parabola through the neighbours recovers most of it.
    heat, _ = draw([{"nose": (40.3, 25.7)}], 80, 50, sigma=3.0)
    (peak,) = find_peaks(heat[0])
    assert peak.x == pytest.approx(40.3, abs=0.1)
    assert peak.y == pytest.approx(25.7, abs=0.1)


def test_a_plateau_gives_one_peak_not_many() -> None:
    heat = np.zeros((20, 20), dtype=np.float32)
    heat[8:11, 8:11] = 0.9  # a flat 3x3 top, every pixel an equal maximum
    assert len(find_peaks(heat, DecodeSettings(sigma=0.0))) == 1


def test_a_weaker_maximum_within_the_nms_radius_is_suppressed() -> None:
    heat = np.zeros((30, 40), dtype=np.float32)
    heat[10, 10], heat[10, 12] = 0.9, 0.8  # 2 px apart: one part, seen twice
    heat[20, 30] = 0.5  # 18 px away: another candidate
    peaks = find_peaks(heat, DecodeSettings(sigma=0.0, nms_radius=3))
    assert [(p.x, p.y, p.score) for p in peaks] == [
        (10.0, 10.0, pytest.approx(0.9)), (30.0, 20.0, pytest.approx(0.5))
    ]


def test_max_peaks_bounds_the_candidates_of_a_noisy_map() -> None:
    noise = np.random.default_rng(1).uniform(0.2, 1.0, (200, 200)).astype(np.float32)
    peaks = find_peaks(noise, DecodeSettings(sigma=0.0, max_peaks=7))
    assert len(peaks) == 7
    assert [p.score for p in peaks] == sorted((p.score for p in peaks), reverse=True)


def test_one_person_is_found_whole() -> None:
    skeleton = person_at(60, 40)
    heat, pafs = draw([skeleton], 120, 200)
    (person,) = decode_people(heat, pafs)
    assert_person_is(person, skeleton)
    # 18 parts of score 1 plus 17 connections (the 2 redundant links add nothing new)
    # each scoring 1 (the field is exactly the unit vector along the limb, every sample).
    assert person.score == pytest.approx(18 + 17, abs=1e-3)


def test_two_people_are_kept_apart_and_the_stronger_one_is_tracked() -> None:
    left, right = person_at(60, 40), person_at(180, 40)
    heat, pafs = draw([left, right], 240, 200, amplitudes=[0.7, 1.0])
    people = decode_people(heat, pafs)
    assert len(people) == 2
    strong, weak = people  # best first
    assert_person_is(strong, right)
    assert_person_is(weak, left)
    assert pick_person(people) is strong


def test_crossing_forearms_of_the_same_limb_are_connected_along_their_fields() -> None:
    # Both right forearms cross at about (97, 86). Each elbow is nearer the other
    # person's wrist (25 px) than its own (65 and 56 px), so only the PAF can tell.
    a = person_at(60, 40, right_elbow=(70, 75), right_wrist=(130, 100))
    b = person_at(160, 40, right_elbow=(120, 75), right_wrist=(70, 100))
    heat, pafs = draw([a, b], 230, 200)
    people = decode_people(heat, pafs)
    assert len(people) == 2
    by_neck = {round(p.part("neck").x): p for p in people}  # type: ignore[union-attr]
    assert_person_is(by_neck[60], a)
    assert_person_is(by_neck[160], b)


def test_a_part_below_the_threshold_is_missing_not_borrowed() -> None:
    # The tracked (stronger) person's right wrist is too faint; the other person's is
    # clear. The tracked person must come without one.
    strong = person_at(60, 40)
    other = person_at(180, 40)
    heat, pafs = draw(
        [strong, other], 240, 200, amplitudes=[{"right_wrist": 0.05}, 0.6]
    )
    people = decode_people(heat, pafs)
    tracked = pick_person(people)
    assert tracked is not None
    assert tracked.part("neck") is not None
    assert tracked.part("neck").x == pytest.approx(60, abs=TOLERANCE_PX)  # type: ignore[union-attr]
    assert tracked.part("right_wrist") is None
    assert tracked.part_count == 17


def test_fragments_too_small_to_be_a_person_are_dropped() -> None:
    # A lone forearm (2 parts, one limb) is below CMU's 4-part minimum.
    heat, pafs = draw([{"right_elbow": (40, 30), "right_wrist": (45, 60)}], 100, 100)
    assert decode_people(heat, pafs) == []
    assert pick_person([]) is None


def test_a_field_pointing_the_other_way_connects_nothing() -> None:
    starts = [Peak(10.0, 10.0, 1.0)]
    ends = [Peak(10.0, 40.0, 1.0)]
    paf_x = np.zeros((60, 30), dtype=np.float32)
    paf_y = np.zeros((60, 30), dtype=np.float32)
    paf_y[:, 8:13] = -1.0  # along the segment, but upwards
    assert score_limb(starts, ends, paf_x, paf_y) == []
    paf_y[:, 8:13] = 1.0
    ((i, j, score),) = score_limb(starts, ends, paf_x, paf_y)
    assert (i, j) == (0, 0)
    assert score == pytest.approx(1.0)


def test_limbs_longer_than_half_the_map_are_penalised() -> None:
    # A perfectly aligned field, but the limb is 0.8 of the map height: the score is
    # 1 + (0.5 / 0.8 - 1) = 0.625.
    paf_x = np.zeros((100, 20), dtype=np.float32)
    paf_y = np.ones((100, 20), dtype=np.float32)
    ((_, _, score),) = score_limb([Peak(5.0, 10.0, 1.0)], [Peak(5.0, 90.0, 1.0)], paf_x, paf_y)
    assert score == pytest.approx(0.625)


def test_maps_of_the_wrong_shape_are_refused() -> None:
    with pytest.raises(ValueError, match="pafs must be"):
        decode_people(np.zeros((19, 10, 10)), np.zeros((38, 10, 11)))
    with pytest.raises(ValueError, match="heatmaps must be"):
        decode_people(np.zeros((10, 10)), np.zeros((38, 10, 10)))
