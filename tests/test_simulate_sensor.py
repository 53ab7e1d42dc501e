"""The sensor model: sample rate, jitter, dropout bursts and depth outliers."""

from __future__ import annotations

import numpy as np
import pytest

from reachflow.geometry import Area
from reachflow.simulate import OperatorParams, simulate_session
from reachflow.simulate.params import Dropout, Outliers
from reachflow.simulate.sensor import add_jitter, sample_times

AREAS = {
    "N": Area("N", (0.30, 0.00, 0.80), 0.08, 0.10),
    "Right": Area("Right", (0.814, -0.445, 0.80), 0.08, 0.10, critical=True),
    "Left": Area("Left", (0.814, 0.445, 0.80), 0.08, 0.10, critical=True),
}
# Quantisation of the times to microseconds can move an interval by 1 µs.
TICK = 1.1e-6


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) index of each run of True."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))


def test_intervals_stay_within_the_rate_bounds_and_are_irregular():
    session = simulate_session(AREAS, 60, 1, OperatorParams(rate_hz=(10, 30)))
    dt = np.diff(session.times)
    assert dt.min() >= 1 / 30 - TICK and dt.max() <= 1 / 10 + TICK
    assert 10 <= 1 / dt.mean() <= 30
    assert dt.std() > 0.005  # irregular, not a fixed frame rate
    # The effective rate wanders: one-second windows see clearly different rates.
    counts = np.histogram(session.times, bins=np.arange(0, session.times[-1], 1.0))[0]
    assert counts.max() - counts.min() >= 8


def test_a_single_rate_gives_regular_samples():
    times = sample_times(10.0, np.random.default_rng(0), OperatorParams(rate_hz=(25, 25)))
    assert np.allclose(np.diff(times), 0.04)
    assert times[0] == 0.0 and times[-1] <= 10.0


def test_the_samples_cover_the_whole_session():
    session = simulate_session(AREAS, 10, 2)
    assert session.times[0] == 0.0
    assert session.plan.duration - session.times[-1] < 0.1  # within one longest interval
    assert np.all(np.diff(session.times) > 0)


def test_jitter_std_is_close_to_the_configured_value():
    params = OperatorParams(jitter_m=0.015, outliers=Outliers(fraction=0.0))
    session = simulate_session(AREAS, 80, 3, params)
    residual = (session.positions - session.clean)[~session.lost]
    assert len(residual) > 2000
    assert residual.mean(axis=0) == pytest.approx([0, 0, 0], abs=0.002)
    assert residual.std(axis=0) == pytest.approx([0.015] * 3, rel=0.08)


def test_no_jitter_means_the_clean_path_to_the_csv_precision():
    params = OperatorParams(
        jitter_m=0.0, outliers=Outliers(fraction=0.0), dropout=Dropout(fraction=0.0)
    )
    session = simulate_session(AREAS, 5, 3, params)
    assert np.abs(session.positions - session.clean).max() <= 5e-6


def test_dropouts_come_in_bursts_covering_the_configured_share_of_time():
    params = OperatorParams(dropout=Dropout(fraction=0.2, burst_s=(0.2, 0.5)))
    session = simulate_session(AREAS, 200, 4, params)
    lost = session.lost
    assert lost.mean() == pytest.approx(0.2, abs=0.03)
    bursts = runs(lost)
    assert len(bursts) > 50
    # A burst of 0.2-0.5 s at 10-30 Hz is several samples long; a run lasts (last - first)
    # at most its burst, unless a very short good spell joined two bursts.
    lengths = np.array([b - a + 1 for a, b in bursts])
    spans = np.array([session.times[b] - session.times[a] for a, b in bursts])
    assert np.median(lengths) >= 4
    assert np.median(spans) <= 0.5 and np.percentile(spans, 90) <= 0.6
    # Lost rows are all-NaN: x, y and z together.
    assert np.isnan(session.positions[lost]).all()
    assert not np.isnan(session.positions[~lost]).any()


def test_no_dropouts_when_the_fraction_is_zero():
    session = simulate_session(AREAS, 20, 5, OperatorParams(dropout=Dropout(fraction=0.0)))
    assert not session.lost.any()


def test_outliers_jump_away_from_the_sensor_along_its_ray():
    sensor = np.array([0.0, 0.0, 1.0])
    params = OperatorParams(
        jitter_m=0.0,
        outliers=Outliers(fraction=0.05, jump_m=(0.2, 1.0), run_frames=1.0, lateral=0.0),
        sensor_position=(0, 0, 1),
    )
    session = simulate_session(AREAS, 80, 6, params)
    valid = ~session.lost
    share = session.outlier[valid].mean()
    # Some outliers are refused because they would land inside an area.
    assert 0.035 <= share <= 0.06
    outliers = session.outlier
    moved = session.positions[outliers] - session.clean[outliers]
    ray = session.clean[outliers] - sensor
    ray /= np.linalg.norm(ray, axis=1, keepdims=True)
    along = np.einsum("ij,ij->i", moved, ray)
    across = np.linalg.norm(moved - along[:, None] * ray, axis=1)
    assert along.min() >= 0.2 - 1e-4 and along.max() <= 1.0 + 1e-4
    assert across.max() < 1e-4
    # From a sensor 1 m high in front of the bench, the jump is mostly in x and z.
    assert (np.abs(moved[:, 0]) + np.abs(moved[:, 2]) > np.abs(moved[:, 1])).mean() > 0.8
    # Everything that is not an outlier is where the hand is.
    rest = valid & ~outliers
    assert np.abs(session.positions[rest] - session.clean[rest]).max() <= 5e-6


def test_outliers_do_not_land_in_areas_unless_allowed():
    params = OperatorParams(outliers=Outliers(fraction=0.3))
    session = simulate_session(AREAS, 40, 7, params)
    for point in session.positions[session.outlier]:
        assert not any(a.contains(point) for a in AREAS.values())


def test_outliers_may_land_in_areas_when_allowed():
    # The sensor level with the table, behind N: from N its rays run along +x through
    # "Far" 0.45 m further on, so jumps of 0.37-0.53 m from N land inside Far.
    areas = {
        "N": Area("N", (0.30, 0.0, 0.80), 0.08, 0.10),
        "Far": Area("Far", (0.75, 0.0, 0.80), 0.08, 0.10),
        "Side": Area("Side", (0.30, 0.40, 0.80), 0.08, 0.10),
    }
    sensor = (-0.5, 0.0, 0.80)
    allowed_params = OperatorParams(
        outliers=Outliers(fraction=0.5, into_areas=True), sensor_position=sensor
    )
    allowed = simulate_session(areas, 20, 8, allowed_params)
    refused_params = OperatorParams(outliers=Outliers(fraction=0.5), sensor_position=sensor)
    refused = simulate_session(areas, 20, 8, refused_params)
    far = areas["Far"]
    assert sum(far.contains(p) for p in allowed.positions[allowed.outlier]) >= 10
    assert not any(
        a.contains(p) for p in refused.positions[refused.outlier] for a in areas.values()
    )
    assert refused.outlier.sum() > 50  # refused ones were redrawn, not all dropped


def test_no_outliers_when_the_fraction_is_zero():
    session = simulate_session(AREAS, 20, 9, OperatorParams(outliers=Outliers(fraction=0.0)))
    assert not session.outlier.any()


def test_jitter_is_ar1_correlated_with_the_configured_std():
    params = OperatorParams(jitter_m=0.003, jitter_ar1=0.36)
    clean = np.zeros((20000, 3))
    noise = add_jitter(clean, np.random.default_rng(4), params)
    assert noise.std(axis=0) == pytest.approx([0.003] * 3, rel=0.05)
    lag1 = [np.corrcoef(noise[:-1, k], noise[1:, k])[0, 1] for k in range(3)]
    assert lag1 == pytest.approx([0.36] * 3, abs=0.03)
    white_params = OperatorParams(jitter_m=0.003, jitter_ar1=0)
    white = add_jitter(clean, np.random.default_rng(4), white_params)
    assert max(abs(np.corrcoef(white[:-1, k], white[1:, k])[0, 1]) for k in range(3)) < 0.03


def _runs(mask: np.ndarray) -> list[int]:
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    return list(edges[1::2] - edges[::2])


def test_outliers_come_in_runs_that_keep_one_offset_mostly_sideways():
    params = OperatorParams(
        jitter_m=0.0,
        dropout=Dropout(fraction=0.0),
        outliers=Outliers(fraction=0.04, jump_m=(0.05, 0.4), run_frames=4.0, lateral=0.67),
        sensor_position=(0, 0, 1),
    )
    session = simulate_session(AREAS, 150, 6, params)
    runs = _runs(session.outlier)
    assert 2.5 <= np.mean(runs) <= 5.5 and max(runs) > 4
    assert 0.02 <= session.outlier.mean() <= 0.05
    moved = session.positions - session.clean
    ray = session.clean - np.array([0.0, 0.0, 1.0])
    ray /= np.linalg.norm(ray, axis=1, keepdims=True)
    along = np.einsum("ij,ij->i", moved, ray)[session.outlier]
    size = np.linalg.norm(moved[session.outlier], axis=1)
    assert size.min() >= 0.05 - 1e-4 and size.max() <= 0.4 + 1e-4
    lateral = np.abs(along) < 0.5 * size
    assert 0.5 <= lateral.mean() <= 0.85
