"""The stay's rest point, kept in sorted order, is numpy's median of the same samples."""

from __future__ import annotations

import numpy as np

from reachflow.tracker import REST_WINDOW_S, Stay


def test_the_rest_point_is_the_median_of_all_but_the_last_two_samples_in_the_window():
    rng = np.random.default_rng(3)
    stay = Stay()
    kept: list[tuple[float, tuple[float, float, float]]] = []
    for i in range(400):
        t = i / 30.0
        point = tuple(float(v) for v in rng.normal(0.0, 0.01, 3).round(4))  # ties too
        stay.append(t, point)
        stay.prune(t - REST_WINDOW_S)
        kept.append((t, point))
        while len(kept) > 2 and kept[0][0] < t - REST_WINDOW_S:
            kept.pop(0)
        assert list(stay.samples) == kept
        if len(kept) >= 3:
            expected = np.median(np.asarray([p for _, p in kept[:-2]]), axis=0)
            assert stay.rest_point() == tuple(float(v) for v in expected)


def test_a_restarted_stay_forgets_the_old_samples():
    stay = Stay()
    for i in range(10):
        stay.append(i * 0.03, (1.0, 1.0, 1.0))
    stay.restart(1.0, (0.0, 0.0, 0.0))
    stay.append(1.03, (0.0, 0.0, 0.0))
    stay.append(1.06, (0.0, 0.0, 0.0))
    assert len(stay) == 3 and stay.rest_point() == (0.0, 0.0, 0.0)
