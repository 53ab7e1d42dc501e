"""A simulated session: the operator's plan seen through the sensor model.

The motion and the sensor noise come from two independent random streams of one seed,
so changing a noise knob (rate, jitter, dropouts) leaves the operator's reaches as they
were, and the same seed always gives the same session. Values are rounded to what the
positions CSV holds (microseconds, 10 µm), so a run on the ``simulated-operator`` source
and a replay of the CSV that ``reachflow simulate`` writes see identical samples.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from reachflow.geometry import Area
from reachflow.simulate.operator import OperatorPlan, ReachRecord, Visit, plan_operator
from reachflow.simulate.params import OperatorParams
from reachflow.simulate.sensor import add_jitter, add_outliers, dropout_mask, sample_times

TIME_DECIMALS = 6
POSITION_DECIMALS = 5


@dataclass(frozen=True)
class Session:
    """What the sensor reported, with the truth beside it.

    ``times`` (N,) seconds, increasing; ``positions`` (N, 3) metres in the workcell frame,
    NaN rows where the hand was lost; ``clean`` (N, 3) the true hand position at each
    sample; ``outlier`` (N,) True where the depth jumped to the background; ``truth``
    the areas visited, in order, with the time the hand entered each (the first is where
    it starts, at t = 0); ``reaches`` one record per reach; ``plan`` the continuous,
    noise-free operator.
    """

    times: np.ndarray
    positions: np.ndarray
    clean: np.ndarray
    outlier: np.ndarray
    truth: list[Visit]
    reaches: list[ReachRecord]
    plan: OperatorPlan

    @property
    def lost(self) -> np.ndarray:
        return np.isnan(self.positions[:, 0])

    def rows(self) -> Iterator[tuple[float, tuple[float, float, float] | None]]:
        """``(t, (x, y, z) | None)`` per sample, as plain floats."""
        for t, p in zip(self.times.tolist(), self.positions.tolist(), strict=True):
            yield t, (None if p[0] != p[0] else (p[0], p[1], p[2]))


def simulate_session(
    areas: Mapping[str, Area],
    reaches: int,
    rng: np.random.Generator | int | None = 0,
    params: OperatorParams | None = None,
    sequence: str | Sequence[str] | None = None,
) -> Session:
    """Simulate ``reaches`` reaches between ``areas`` and the sensor that watched them.

    :param rng: a seed or a Generator; the same seed gives the same session.
    :param sequence: ``"task"`` (default), ``"random"`` or a list of area names.
    :raises ValueError: unknown area names or modes, fewer than two areas.
    """
    params = params or OperatorParams()
    motion_rng, sensor_rng = _streams(rng)
    plan = plan_operator(areas, reaches, motion_rng, params, sequence or "task")
    times = quantize(sample_times(plan.duration, sensor_rng, params), TIME_DECIMALS)
    clean = plan.position(times)
    lost = dropout_mask(times, sensor_rng, params)
    noisy = add_jitter(clean, sensor_rng, params)
    noisy, outlier = add_outliers(noisy, lost, areas.values(), sensor_rng, params)
    noisy[lost] = np.nan
    return Session(
        times=times,
        positions=quantize(noisy, POSITION_DECIMALS),
        clean=clean,
        outlier=outlier,
        truth=plan.visits,
        reaches=plan.reaches,
        plan=plan,
    )


def quantize(values: np.ndarray, decimals: int) -> np.ndarray:
    """Round exactly as ``f"{v:.{decimals}f}"`` prints, so a CSV round trip is lossless.

    (``np.round`` scales, rounds and scales back, which can differ from the printed
    decimal by one unit in the last place.)
    """
    flat = [v if v != v else float(f"{v:.{decimals}f}") for v in values.ravel().tolist()]
    return np.array(flat, dtype=float).reshape(values.shape)


def _streams(rng: np.random.Generator | int | None) -> tuple[np.random.Generator, ...]:
    if isinstance(rng, np.random.Generator):
        return tuple(rng.spawn(2))
    seeds = np.random.SeedSequence(rng).spawn(2)
    return tuple(np.random.default_rng(s) for s in seeds)
