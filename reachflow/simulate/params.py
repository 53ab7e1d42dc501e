"""The knobs of the simulated operator and of the sensor that watches it.

Kept apart from the model so the source component, the ``reachflow simulate`` command
and the PyBullet plugin all build the same :class:`OperatorParams` and get the same
operator for the same seed. Defaults follow the thesis' setting (Kinect v1 about 1 m
high, a pose network that drops frames, wrist jitter of about 1.3 cm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

Range = tuple[float, float]


@dataclass(frozen=True)
class OperatorParams:
    """Timing of the operator's reaches and the noise of the sensor, in SI units.

    Every ``(low, high)`` pair is a uniform range drawn from per reach, dwell or
    segment. Invalid values raise :class:`ValueError` naming the field, so a bad
    workcell option is reported before anything runs.
    """

    # ---- the operator
    reach_s: Range = (0.6, 1.4)
    """Reach duration for short (≤ 0.1 m) and long (≥ 0.9 m) reaches; linear between."""
    reach_spread: float = 0.15
    """Each reach's duration is scaled by a factor drawn from 1 ± this."""
    dwell_s: Range = (0.3, 1.5)
    """Time spent inside an area between reaches."""
    dwell_motion_m: float = 0.01
    """Amplitude of the slow hand motion while dwelling (picking, placing)."""
    lift_m: Range = (0.05, 0.20)
    """Lift of the hand above the line between the endpoints (at most 35 % of the reach
    distance, unless more is needed to pass above another area)."""
    bow: Range = (0.0, 0.15)
    """Sideways bow of the path as a fraction of the reach distance; the side is random."""
    clearance_m: float = 0.04
    """How far above (and beside) other areas' cylinders a path must stay, so sensor
    noise does not make the hand appear in an area it passes over."""

    # ---- the sensor
    rate_hz: Range = (10.0, 30.0)
    """Effective sample rate bounds; every sample interval lies in [1/high, 1/low]."""
    rate_change_s: Range = (1.0, 3.0)
    """How long one effective rate lasts before the sensor's load changes it."""
    jitter_m: float = 0.015
    """Standard deviation of the position noise, per axis."""
    dropout_fraction: float = 0.05
    """Fraction of the session's time during which the hand is lost."""
    dropout_burst_s: Range = (0.1, 0.6)
    """Duration of one run of lost samples."""
    outlier_fraction: float = 0.02
    """Fraction of valid samples whose depth jumps towards the background."""
    outlier_jump_m: Range = (0.2, 1.0)
    """How far along the sensor ray an outlier jumps, away from the sensor."""
    outliers_into_areas: bool = False
    """When false, an outlier never lands inside a key-area, so the areas the track
    visits are exactly the ones the operator meant to reach."""
    sensor_position: tuple[float, float, float] = (0.0, 0.0, 1.0)
    """Where the sensor is, in the workcell frame: outliers jump along its rays."""

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool):
                continue
            values = value if isinstance(value, tuple) else (value,)
            if not all(isinstance(v, int | float) and math.isfinite(v) for v in values):
                raise ValueError(f"{f.name}: {value!r} must be finite numbers")
            if f.name == "sensor_position":
                if len(values) != 3:
                    raise ValueError(f"sensor_position: {value!r} must be [x, y, z]")
                continue
            if any(v < 0 for v in values):
                raise ValueError(f"{f.name}: {value!r} must not be negative")
            if isinstance(value, tuple) and (len(value) != 2 or value[0] > value[1]):
                raise ValueError(f"{f.name}: {list(value)!r} must be [low, high] with low <= high")
        positive = ("reach_s", "dwell_s", "rate_hz", "rate_change_s", "dropout_burst_s")
        for name in positive:
            if getattr(self, name)[0] <= 0:
                raise ValueError(f"{name}: {list(getattr(self, name))!r} must be positive")
        if self.reach_spread >= 1:
            raise ValueError(f"reach_spread: {self.reach_spread} must be below 1")
        if self.dropout_fraction >= 1:
            raise ValueError(f"dropout_fraction: {self.dropout_fraction} must be below 1")
        if self.outlier_fraction > 1:
            raise ValueError(f"outlier_fraction: {self.outlier_fraction} must be at most 1")
