"""A goal-conditioned "reach shape" shared by every motion class.

Why: a class's own mixture is learnt from its first one to five reaches, and one reach's
bow and lift say little about the next one's (the side of the bow, how high the hand
lifts). Expressed relative to its start and target, though, every reach looks alike:
progress s along the start→target chord, lateral offset normalised by the chord length,
height above the chord line. Pooling those coordinates over all completed reaches gives
a likelihood for "the hand is on a reach from here to area T" for any T, even a target
seen once or never.

The model is a table over progress bins: mean and variance of the normalised lateral
offset and of the height, from all pooled reaches. The density of a hand position x
under target T is p(s) · N(lat | bin) · N(h | bin) / L², the 1/L² being the Jacobian of
the normalisation, so a near target is not favoured merely because its chord is short.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

PROGRESS_BINS = 10
"""Bins over progress s in [0, 1]; samples outside use the end bins."""
PRIOR_REACHES = 2.0
"""Weight, in reaches, of the broad prior each bin starts from (few reaches seen)."""
PRIOR_LATERAL_STD = 0.12
"""Prior spread of the normalised lateral offset (bows reach 15 % of the distance)."""
PRIOR_HEIGHT_M = 0.08
"""Prior mean height above the chord (operators lift 5-20 cm)."""
PRIOR_HEIGHT_STD_M = 0.06
PROGRESS_TAIL = 0.05
"""Std (as a share of the chord) of the Gaussian tails of p(s) outside [0, 1]."""
MIN_CHORD_M = 0.03
"""Chords shorter than this (a reach back to the spot it left) are not pooled."""
TABLES = ("count", "lat_sum", "lat_sq", "h_sum", "h_sq")
"""The pooled sums of a :class:`ReachShape`, in the row order of a statistics table
(:meth:`PathStats.table`; a reach's ``count`` is whether it visited the bin)."""


def chord_coordinates(
    points: np.ndarray, start: np.ndarray, end_xy: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Progress, normalised lateral offset, height above the start, and chord length.

    ``points`` (..., 3); ``end_xy`` (T, 2) gives one chord per target, so results are
    (T, ...) broadcasts. Height is measured from the start's height: targets sit on the
    same bench, and the chord's own slope is folded into the pooled height profile.
    """
    chord = end_xy - start[None, :2]
    length = np.maximum(np.hypot(chord[:, 0], chord[:, 1]), 1e-6)
    ux, uy = chord[:, 0] / length, chord[:, 1] / length
    dx = points[..., 0] - start[0]
    dy = points[..., 1] - start[1]
    shape = (-1,) + (1,) * (np.ndim(dx))
    ux, uy, ln = ux.reshape(shape), uy.reshape(shape), length.reshape(shape)
    progress = (dx * ux + dy * uy) / ln
    lateral = (dy * ux - dx * uy) / ln
    height = np.broadcast_to(points[..., 2] - start[2], progress.shape)
    return progress, lateral, height, length


@dataclass(frozen=True, eq=False)
class PathStats:
    """One completed reach's share of a :class:`ReachShape`: per progress bin, whether it
    visited the bin and its weighted sums of lateral offset and height (and squares).

    A reach's share never changes, so a predictor that rebuilds the pooled shape whenever
    its library changes keeps these instead of recomputing every reach's chord
    coordinates each time.
    """

    visited: np.ndarray
    lat_sum: np.ndarray
    lat_sq: np.ndarray
    h_sum: np.ndarray
    h_sq: np.ndarray

    @classmethod
    def of(cls, path: np.ndarray, centre: np.ndarray) -> PathStats | None:
        """The share of ``path`` (N, 3, evenly timed from its start) towards the area
        centred at ``centre``; None when it is too short to pool.

        The chord runs to the area's centre, as at prediction time. Each reach weighs one
        in every progress bin it visits, whatever its sampling.
        """
        path = np.asarray(path, dtype=float)
        if path.shape[0] < 3:
            return None
        end_xy = np.asarray(centre, dtype=float)[None, :2]
        progress, lateral, height, length = chord_coordinates(path, path[0], end_xy)
        if length[0] < MIN_CHORD_M:
            return None
        bins = _bins(progress[0])
        counts = np.bincount(bins, minlength=PROGRESS_BINS).astype(float)
        per_point = 1.0 / np.maximum(counts, 1.0)[bins]
        return cls(
            visited=counts > 0,
            lat_sum=np.bincount(bins, per_point * lateral[0], PROGRESS_BINS),
            lat_sq=np.bincount(bins, per_point * lateral[0] ** 2, PROGRESS_BINS),
            h_sum=np.bincount(bins, per_point * height[0], PROGRESS_BINS),
            h_sq=np.bincount(bins, per_point * height[0] ** 2, PROGRESS_BINS),
        )

    def table(self) -> np.ndarray:
        """The share as one (len(TABLES), PROGRESS_BINS) array, rows in :data:`TABLES`
        order (``visited`` as 0 or 1)."""
        return np.array(
            [self.visited, self.lat_sum, self.lat_sq, self.h_sum, self.h_sq], dtype=float
        )


_PRIOR_TABLE = np.array([
    np.full(PROGRESS_BINS, PRIOR_REACHES),
    np.zeros(PROGRESS_BINS),
    np.full(PROGRESS_BINS, PRIOR_REACHES * PRIOR_LATERAL_STD**2),
    np.full(PROGRESS_BINS, PRIOR_REACHES * PRIOR_HEIGHT_M),
    np.full(PROGRESS_BINS, PRIOR_REACHES * (PRIOR_HEIGHT_STD_M**2 + PRIOR_HEIGHT_M**2)),
])  # fmt: skip
"""The broad prior every bin starts from, as a statistics table (:data:`TABLES`)."""
_PRIOR_TABLE.flags.writeable = False


class ReachShape:
    """Pooled per-progress-bin statistics of lateral offset and height (see module doc)."""

    def __init__(self) -> None:
        self._set(_PRIOR_TABLE.copy(), 0)

    def _set(self, table: np.ndarray, reaches: int) -> None:
        """Take the pooled sums from ``table`` (rows in :data:`TABLES` order)."""
        self.count, self.lat_sum, self.lat_sq, self.h_sum, self.h_sq = table
        self.reaches = reaches
        self._finalise()

    @classmethod
    def from_paths(cls, paths: Iterable[tuple[np.ndarray, np.ndarray]]) -> ReachShape:
        """Pool every (path, target centre): path (N, 3) evenly timed from its start."""
        shape = cls()
        for path, centre in paths:
            shape.add(path, centre)
        shape._finalise()
        return shape

    @classmethod
    def from_stats(cls, stats: Iterable[PathStats | None]) -> ReachShape:
        """Pool reaches already reduced to their :class:`PathStats` (in that order): the
        same shape as :meth:`from_paths` of their paths, at a fraction of the cost."""
        tables = [part.table() for part in stats if part is not None]
        return cls.from_tables([np.array(tables).reshape(-1, len(TABLES), PROGRESS_BINS)])

    @classmethod
    def from_tables(cls, blocks: Sequence[np.ndarray]) -> ReachShape:
        """Pool reaches given as blocks of their :meth:`PathStats.table`, each block
        (n, len(TABLES), PROGRESS_BINS), in order: the same shape as :meth:`from_stats`.

        One reduction over every reach instead of five array additions per reach (a busy
        library pools 150 reaches); over axis 0 numpy adds the rows in order, so the sums
        are those of adding the reaches one by one, bit for bit.
        """
        rows = np.concatenate([_PRIOR_TABLE[None], *blocks], axis=0)
        shape = cls.__new__(cls)
        shape._set(np.add.reduce(rows, axis=0), rows.shape[0] - 1)
        return shape

    def add(self, path: np.ndarray, centre: np.ndarray) -> None:
        """Pool one completed reach towards the area centred at ``centre``."""
        self.add_stats(PathStats.of(path, centre))

    def add_stats(self, part: PathStats | None) -> None:
        """Pool one reach's statistics (None: a reach too short to pool)."""
        if part is None:
            return
        self.count += part.visited
        self.lat_sum += part.lat_sum
        self.lat_sq += part.lat_sq
        self.h_sum += part.h_sum
        self.h_sq += part.h_sq
        self.reaches += 1

    def _finalise(self) -> None:
        n = self.count
        self.lat_mean = self.lat_sum / n
        self.lat_var = np.maximum(self.lat_sq / n - self.lat_mean**2, 1e-6)
        self.h_mean = self.h_sum / n
        self.h_var = np.maximum(self.h_sq / n - self.h_mean**2, 1e-6)

    def log_densities(
        self, x: np.ndarray, start: np.ndarray, centres_xy: np.ndarray, jitter_m: float
    ) -> np.ndarray:
        """log p(x | reach from ``start`` to each centre): (T,) for one point x (3,), (T, ...)
        for points (..., 3). The jitter widens the lateral, height and progress terms."""
        progress, lateral, height, length = chord_coordinates(x, start, centres_xy)
        length = length.reshape((-1,) + (1,) * (progress.ndim - 1))
        b = _bins(progress)
        lat_var = self.lat_var[b] + (jitter_m / length) ** 2
        h_var = self.h_var[b] + jitter_m**2
        below = np.minimum(progress, 0.0)
        above = np.maximum(progress - 1.0, 0.0)
        tail = (below * below + above * above) / (PROGRESS_TAIL**2 + (jitter_m / length) ** 2)
        return (
            -0.5 * (lateral - self.lat_mean[b]) ** 2 / lat_var
            - 0.5 * np.log(lat_var)
            - 0.5 * (height - self.h_mean[b]) ** 2 / h_var
            - 0.5 * np.log(h_var)
            - 0.5 * tail
            - 2.0 * np.log(length)
            - math.log(2.0 * math.pi)
        )


class ShapePool:
    """The reaches a :class:`ReachShape` pools, in groups (a motion class's kept
    reaches), re-pooled only when a group changes, at the cost of one reduction.

    Each group's reaches are kept as one block of their :meth:`PathStats.table` rows,
    so a changed group costs the :class:`PathStats` of its new reaches only (those it
    kept are reused) and the pooled sums are one :meth:`ReachShape.from_tables` over
    the blocks. A running sum that added a new reach and subtracted a dropped one would
    cost less still, but not give the same sums: floating-point addition does not undo
    exactly, and the pooled sums are those of adding the reaches one by one in order.
    """

    def __init__(self) -> None:
        self._groups: dict[Hashable, _Group] = {}
        self._shape: ReachShape | None = None

    def shape(
        self, groups: Iterable[tuple[Hashable, Sequence[np.ndarray], np.ndarray]]
    ) -> ReachShape:
        """The shape pooled over ``groups``: (key, paths, target centre) in order, each
        path (N, 3) evenly timed from its start (:meth:`PathStats.of`).

        A group whose key and paths sequence (the same object: a group is replaced,
        never changed in place) are those of the last call is not recomputed; when no
        group changed, the last shape is returned as it is.
        """
        groups = list(groups)
        last = self._groups
        unchanged = list(last) == [key for key, _, _ in groups] and all(
            last[key].paths is paths for key, paths, _ in groups
        )
        if unchanged and self._shape is not None:
            return self._shape
        kept: dict[Hashable, _Group] = {}
        for key, paths, centre in groups:
            entry = last.get(key)
            if entry is None or entry.paths is not paths:
                entry = _Group.of(paths, centre, entry)
            kept[key] = entry
        self._groups = kept  # groups no longer pooled are forgotten
        self._shape = ReachShape.from_tables([entry.block for entry in kept.values()])
        return self._shape


@dataclass(frozen=True, eq=False)
class _Group:
    paths: Sequence[np.ndarray]
    stats: list[PathStats | None]
    """One per path, in order."""
    block: np.ndarray
    """(n, len(TABLES), PROGRESS_BINS): the tables of the paths that pool."""

    @classmethod
    def of(cls, paths: Sequence[np.ndarray], centre: np.ndarray, before: _Group | None) -> _Group:
        """The group of ``paths`` towards ``centre``, reusing the statistics of the paths
        it shares with ``before`` (the same arrays: a refit keeps most of its reaches)."""
        known = {}
        if before is not None:
            known = {id(p): (p, st) for p, st in zip(before.paths, before.stats, strict=True)}
        centre = np.asarray(centre, dtype=float)
        stats = []
        for path in paths:
            hit = known.get(id(path))
            stats.append(
                hit[1] if hit is not None and hit[0] is path else PathStats.of(path, centre)
            )
        tables = [part.table() for part in stats if part is not None]
        block = np.array(tables).reshape(-1, len(TABLES), PROGRESS_BINS)
        return cls(paths, stats, block)


class ShapeScorer:
    """:meth:`ReachShape.log_densities` for one reach (start and targets fixed), per sample.

    Everything that depends only on the start and the targets is computed once, so a
    sample costs a handful of (T,)-array operations.
    """

    def __init__(
        self, shape: ReachShape, start: np.ndarray, centres_xy: np.ndarray, jitter_m: float
    ) -> None:
        self.start = np.asarray(start, dtype=float)
        chord = centres_xy - self.start[None, :2]
        length = np.maximum(np.hypot(chord[:, 0], chord[:, 1]), 1e-6)
        self.ux, self.uy = chord[:, 0] / length, chord[:, 1] / length
        self.inv_length = 1.0 / length
        rel = (jitter_m / length) ** 2
        # per target and bin: everything but the sample-dependent squares
        self.lat_mean = shape.lat_mean[None, :]
        self.lat_inv = 1.0 / (shape.lat_var[None, :] + rel[:, None])
        self.h_mean = shape.h_mean
        self.h_inv = 1.0 / (shape.h_var + jitter_m**2)
        self.tail_inv = 1.0 / (PROGRESS_TAIL**2 + rel)
        self.constant = (
            0.5 * np.log(self.lat_inv)
            + 0.5 * np.log(self.h_inv)[None, :]
            - 2.0 * np.log(length)[:, None]
            - math.log(2.0 * math.pi)
        )
        self._start = tuple(float(v) for v in self.start)
        # per target: its chord, and per progress bin everything the density reads
        lat_mean_h = list(
            zip(shape.lat_mean.tolist(), shape.h_mean.tolist(), self.h_inv.tolist(), strict=True)
        )
        self._rows = [
            (
                ux,
                uy,
                inv_l,
                tail_inv,
                [
                    (const, lat_mean, lat_inv, h_mean, h_inv)
                    for const, lat_inv, (lat_mean, h_mean, h_inv) in zip(
                        constants, lat_invs, lat_mean_h, strict=True
                    )
                ],
            )
            for ux, uy, inv_l, tail_inv, lat_invs, constants in zip(
                self.ux.tolist(),
                self.uy.tolist(),
                self.inv_length.tolist(),
                self.tail_inv.tolist(),
                self.lat_inv.tolist(),
                self.constant.tolist(),
                strict=True,
            )
        ]

    def __call__(self, x: float, y: float, z: float) -> list[float]:
        """Log-density of the hand at (x, y, z) under each target, in target order."""
        # plain floats over the few targets: a dozen tiny numpy calls would cost more
        sx, sy, sz = self._start
        dx, dy, height = x - sx, y - sy, z - sz
        last_bin = PROGRESS_BINS - 1
        out = []
        for ux, uy, inv_l, tail_inv, bins in self._rows:
            progress = (dx * ux + dy * uy) * inv_l
            lateral = (dy * ux - dx * uy) * inv_l
            if 0.0 < progress < 1.0:
                const, lat_mean, lat_inv, h_mean, h_inv = bins[int(progress * PROGRESS_BINS)]
                over = 0.0
            elif progress <= 0.0:
                const, lat_mean, lat_inv, h_mean, h_inv = bins[0]
                over = progress
            else:  # beyond the target, or not a number
                const, lat_mean, lat_inv, h_mean, h_inv = bins[last_bin]
                over = progress - 1.0 if progress > 1.0 else 0.0
            dl = lateral - lat_mean
            dh = height - h_mean
            out.append(const - 0.5 * (over * over * tail_inv + dl * dl * lat_inv + dh * dh * h_inv))
        return out


def _bins(progress: np.ndarray) -> np.ndarray:
    return np.clip((np.asarray(progress) * PROGRESS_BINS).astype(int), 0, PROGRESS_BINS - 1)
