"""libfreenect's raw → mm table, worked by hand, and its inverse used for recordings."""

from __future__ import annotations

import math

import numpy as np
import pytest
from reachflow_freenect.depth import (
    RAW_NO_READING,
    DepthCalibration,
    mm_to_raw,
    raw_to_mm,
    raw_to_mm_table,
)


@pytest.mark.parametrize(
    ("raw", "mm"),
    [
        # fixed = (raw - 800) / 4 - 0.375; metric = fixed * 0.1042;
        # mm = trunc(10 * (metric * 120 / (7.5 - metric) + 120))
        (800, 1193),  # fixed -0.375, metric -0.039075 → 10 × 119.378 = 1193.78
        (1000, 3864),  # fixed 49.625, metric 5.170925 → 10 × 386.42
        (600, 705),  # fixed -50.375, metric -5.249075 → 10 × 70.594
        (0, 317),  # fixed -200.375, metric -20.879075 → 10 × 31.714
    ],
)
def test_table_values_worked_by_hand(raw: int, mm: int) -> None:
    assert int(raw_to_mm(np.array([raw]))[0]) == mm


def test_no_reading_and_past_the_projector_are_zero() -> None:
    # metric reaches the 7.5 cm emitter distance at raw = 4 × (7.5 / 0.1042 + 0.375) + 800
    limit = 4 * (7.5 / 0.1042 + 0.375) + 800
    assert 1088 < limit < 1090
    raw = np.array([RAW_NO_READING, 1100, 1500, 2046, 4095])
    assert raw_to_mm(raw).tolist() == [0, 0, 0, 0, 0]


def test_table_is_monotonic_where_valid_and_read_only() -> None:
    table = raw_to_mm_table()
    valid = table[table > 0].astype(int)
    assert np.all(np.diff(valid) >= 0)
    assert valid.max() < 10000
    with pytest.raises(ValueError):
        table[0] = 1


def test_calibration_constants_change_the_table() -> None:
    shifted = DepthCalibration(const_shift=210.0)  # +40 raw for the same depth
    assert int(raw_to_mm(np.array([840]), shifted)[0]) == 1193


def test_agrees_with_an_independent_fit_within_three_percent() -> None:
    # Magnenat's fit of Kinect raw disparity to metres: 0.1236 * tan(raw / 2842.5 + 1.1863)
    for raw in range(600, 950, 25):
        fit_mm = 1000 * 0.1236 * math.tan(raw / 2842.5 + 1.1863)
        assert abs(int(raw_to_mm(np.array([raw]))[0]) - fit_mm) / fit_mm < 0.03


@pytest.mark.parametrize("depth_mm", [500, 800, 1000, 1200, 1500, 2000, 3000])
def test_inverse_is_within_half_a_step_plus_truncation(depth_mm: int) -> None:
    raw = int(mm_to_raw(np.array([depth_mm]))[0])
    table = raw_to_mm_table()
    step = max(int(table[raw + 1]) - int(table[raw]), int(table[raw]) - int(table[raw - 1]))
    back = int(raw_to_mm(np.array([raw]))[0])
    assert abs(back - depth_mm) <= step / 2 + 1


def test_inverse_of_no_reading_and_of_unreachable_depths_is_2047() -> None:
    assert mm_to_raw(np.array([0, 100, 20000])).tolist() == [RAW_NO_READING] * 3
    image = np.array([[0, 1200], [800, 0]], dtype=np.uint16)
    assert mm_to_raw(image).shape == (2, 2)
    assert raw_to_mm(mm_to_raw(image))[0, 0] == 0
