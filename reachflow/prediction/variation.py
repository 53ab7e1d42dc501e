"""How consistently this operator repeats a motion, and so how much the mixtures blur.

A class learnt from one demonstration knows nothing of how the next reach of the same
motion will differ from it. The mixtures are therefore widened by a blur (added to every
component's covariance). How much is right depends on the operator:

- one who repeats the same path between two places (most people at a bench) needs little,
  and a small blur tells neighbouring targets apart centimetres after the hand sets off;
- one whose paths vary (bowing to either side, lifting more or less) needs a large one,
  or the first centimetres of a reach are read as the wrong neighbour.

So the blur is measured, not set: every repeated motion is compared with the previous
reach of its class (both resampled by arc length, the earlier one moved to start where
the later one did, as the mixtures are anchored), and the deviation, relative to the
reach's length, is pooled over every class of the operator. A class is then blurred by
that relative deviation times its own length, between a floor (the sensor and the
smoothing) and the cautious blur used before any motion was repeated. Measured on the
evaluation sets in docs/prediction.md.
"""

from __future__ import annotations

import statistics
from collections import deque

import numpy as np

RECENT_REPEATS = 20
"""Deviations pooled: the operator's last twenty repeated motions, so a change of habit
(tiredness, a new task) shows within a few minutes."""


def by_arc_length(path: np.ndarray, points: int) -> np.ndarray:
    """``path`` (N, 3) resampled to ``points`` points evenly spaced along its length."""
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(steps)])
    if along[-1] <= 0.0:
        return np.repeat(path[:1], points, axis=0)
    grid = np.linspace(0.0, along[-1], points)
    return np.stack([np.interp(grid, along, path[:, d]) for d in range(path.shape[1])], axis=1)


def relative_deviation(later: np.ndarray, earlier: np.ndarray, points: int = 24) -> float:
    """RMS distance between two reaches of one motion, matched by the share of the path
    covered, over the later reach's chord length; the earlier reach is moved to start
    where the later one did, fading to no shift at the end (as the mixtures are
    anchored). NaN for a reach with no length."""
    a = by_arc_length(np.asarray(later, dtype=float), points)
    b = by_arc_length(np.asarray(earlier, dtype=float), points)
    chord = float(np.linalg.norm(a[-1] - a[0]))
    if chord <= 0.0:
        return float("nan")
    share = np.linspace(0.0, 1.0, points)[:, None]
    b = b + (1.0 - share) * (a[0] - b[0])
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1)))) / chord


class OperatorVariation:
    """The operator's reach-to-reach variation, pooled over every motion class."""

    def __init__(self, recent: int = RECENT_REPEATS) -> None:
        self._deviations: deque[float] = deque(maxlen=recent)

    def observe(self, later: np.ndarray, earlier: np.ndarray) -> None:
        """A repeated motion: ``later`` and ``earlier`` are two reaches of one class."""
        deviation = relative_deviation(later, earlier)
        if np.isfinite(deviation):
            self._deviations.append(deviation)

    @property
    def relative(self) -> float | None:
        """Median relative deviation of the recent repeats; None before any."""
        return statistics.median(self._deviations) if self._deviations else None

    def blur_m(self, path: np.ndarray, *, per_deviation: float, floor_m: float,
               prior_m: float) -> float:
        """The blur for a class whose mean path is ``path``: ``per_deviation`` times the
        operator's relative deviation times the path's chord, within [``floor_m``,
        ``prior_m``]; ``prior_m`` before any repeat was seen or with ``per_deviation`` 0."""
        relative = self.relative
        if per_deviation <= 0.0 or relative is None:
            return prior_m
        path = np.asarray(path)
        chord = float(np.linalg.norm(path[-1] - path[0]))
        return min(prior_m, max(floor_m, per_deviation * relative * chord))
