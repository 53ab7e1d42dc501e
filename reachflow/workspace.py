"""The plausible-workspace gate: hand positions no bench can produce never reach the tracker.

A sensor fault (a depth outlier gone wild, a corrupt replay row, a hostile file) can
deliver positions of 1e30 m. Downstream, the motion library fits Gaussian mixtures to
reaches, and such values overflow the fit. Rather than make every consumer robust to
absurd numbers, the sensing stage gates them once: a position outside the box
``|x|, |y|, |z| <= tracking.workspace_m`` (or not finite) becomes a lost sample, which
is what it is -- no trustworthy hand data -- so the robot's perception-lost hold applies.
One ``warning`` event names the option at the start of each run of gated samples, so a
log shows the fault without one line per sample.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

from reachflow.samples import HandSample


def plausible(position: tuple[float, float, float], limit_m: float) -> bool:
    """True when every coordinate is finite and within ``limit_m`` of the origin (a NaN
    fails every comparison and an infinity the bound, so no separate finiteness test)."""
    x, y, z = position
    return -limit_m <= x <= limit_m and -limit_m <= y <= limit_m and -limit_m <= z <= limit_m


def gate_samples(
    samples: Iterator[HandSample | None],
    limit_m: float,
    emit: Callable[..., Any],
) -> Iterator[HandSample | None]:
    """``samples`` with implausible positions replaced by lost samples (same time)."""
    gating = False
    for sample in samples:
        if sample is None or sample.position is None or plausible(sample.position, limit_m):
            gating = gating and (sample is None or sample.position is None)
            yield sample
            continue
        if not gating:
            shown = ", ".join(f"{c:.3g}" for c in sample.position)
            emit(
                "warning",
                message=(
                    f"hand position [{shown}] m is outside the plausible workspace "
                    f"(tracking.workspace_m: {limit_m:g} m from the workcell origin); "
                    "treating it and the samples like it as lost. Check the sensor or "
                    "the replayed file, or raise tracking.workspace_m if the bench is "
                    "that large"
                ),
            )
            gating = True
        yield HandSample(sample.t, None, 0.0)
