"""The knobs of the simulated operator and of the sensor that watches it, declared once.

They are the workcell options the ``simulated-operator`` and ``pybullet-operator``
sensors share, so the source components, the ``reachflow simulate`` command and the
PyBullet plugin build the same :class:`OperatorParams` from the same options and get the
same operator for the same seed.

The sensor's defaults are the noise measured on a real RGB-D camera with an
OpenPose-style pose model (docs/sensor-noise.md): 30 Hz, 3 mm jitter per axis with AR(1)
correlation 0.36, short dropout bursts, 2 % gross errors in runs, two thirds of them
sideways. The thesis' Kinect v1 (1 m high, a pose network that drops frames, about
1.3 cm of jitter) is :data:`KINECT_NOISE`, a set of options a workcell can give instead
(docs/evaluation.md says when). Each (origin, target) pair keeps one path shape with a
small variation from reach to reach (``paths: persistent``), as real people repeat their
path; ``paths: random`` draws every reach's shape afresh (the random bow).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Mapping
from typing import Any, ClassVar, Literal, Self

from reachflow.settings import Settings, option

Range = tuple[float, float]

DEFAULT_SENSOR_POSITION = (0.0, 0.0, 1.0)
"""Where the sensor is when neither the options nor the workcell's ``frame`` say."""


def range_problems(ranges: Mapping[str, Range]) -> Iterator[str]:
    """A message for every ``[low, high]`` option whose low is above its high or that is
    not finite, by option name."""
    for name, (low, high) in ranges.items():
        if not (math.isfinite(low) and math.isfinite(high)):
            yield f"{name}: {[low, high]!r} must be finite numbers"
        elif low > high:
            yield f"{name}: {[low, high]!r} must be [low, high] with low <= high"


KINECT_NOISE: dict[str, Any] = {
    "rate_hz": [10, 30],
    "jitter_m": 0.015,
    "jitter_ar1": 0.0,
    "dropout": {"fraction": 0.05, "burst_s": [0.1, 0.6]},
    "outliers": {"fraction": 0.02, "jump_m": [0.2, 1.0], "run_frames": 1.0, "lateral": 0.0},
}
"""The sensor options of the earlier, Kinect-like default (the thesis' camera as its text
describes it, not measured): white 1.5-cm jitter at a wandering 10-30 Hz, long dropout
bursts, single depth outliers along the ray. ``paths: random`` with these gives the
earlier simulated operator."""


class Dropout(Settings):
    """Runs of samples without a hand (written as empty x,y,z)."""

    fraction: float = option(
        0.02,
        minimum=0,
        exclusive_maximum=1,
        description="Share of the time the hand is lost (0 for never).",
    )
    burst_s: Range = option(
        (0.03, 0.3),
        exclusive_minimum=0,
        description="Duration of one run of lost samples, seconds [low, high]; default "
        "[0.03, 0.3] (measured: median 67 ms, p90 0.33 s).",
    )


class Outliers(Settings):
    """Gross errors: the wrist keypoint lands elsewhere in the image or on background depth."""

    fraction: float = option(
        0.02,
        minimum=0,
        maximum=1,
        description="Share of valid samples that are gross errors (measured 0.08-4 %).",
    )
    jump_m: Range = option(
        (0.05, 0.4),
        minimum=0,
        description="How far an outlier jumps, metres [low, high]; default [0.05, 0.4] "
        "(measured: 4-38 cm, 10-90 %).",
    )
    run_frames: float = option(
        4.2,
        minimum=1.0,
        maximum=100.0,
        description="Mean length of a run of outliers in samples (geometric); the run keeps "
        "one offset. Default 4.2 (measured); 1: single samples.",
    )
    lateral: float = option(
        0.67,
        minimum=0.0,
        maximum=1.0,
        description="Share of outlier runs moved sideways (across the sensor ray) rather "
        "than along it away from the sensor. Default 0.67 (measured).",
    )
    into_areas: bool = option(
        False,
        description="Allow outliers to land inside key-areas (fake visits). Default false: "
        "the areas the track visits are the ones the operator meant.",
    )


class OperatorParams(Settings):
    """Timing of the operator's reaches and the noise of the sensor, in SI units.

    Every ``[low, high]`` pair is a uniform range drawn from per reach, dwell or
    segment.
    """

    # ---- the sensor
    rate_hz: float | Range = option(
        30.0,
        exclusive_minimum=0,
        description="Effective sample rate in Hz: a number (regular; default 30), or [low, "
        "high] for irregular intervals whose rate wanders between the bounds (a Kinect "
        "whose pose network drops frames: [10, 30]). Every interval lies in [1/high, "
        "1/low]; the rate changes every 1-3 s.",
    )
    jitter_m: float = option(
        0.003,
        minimum=0,
        description="Position noise, standard deviation per axis in metres (measured 2.8 mm).",
    )
    jitter_ar1: float = option(
        0.36,
        minimum=0.0,
        exclusive_maximum=1.0,
        description="AR(1) coefficient of the jitter from one sample to the next (measured "
        "0.36; 0: white); the std per axis stays `jitter_m`.",
    )
    dropout: Dropout = option(
        Dropout(),
        description="Runs of samples without a hand (written as empty x,y,z): `fraction` of "
        "the time, in runs of `burst_s` seconds.",
    )
    outliers: Outliers = option(
        Outliers(),
        description="Gross errors: about a `fraction` of the valid samples, in runs of "
        "`run_frames` samples on average that keep one offset of `jump_m`: a `lateral` "
        "share across the sensor ray (the keypoint elsewhere in the image), the rest along "
        "it away from the sensor (background depth); with `into_areas: false` none lands "
        "inside a key-area.",
    )
    sensor_position: tuple[float, float, float] | None = option(
        None,
        description="Sensor position [x, y, z] in the workcell frame, metres, for the "
        "direction of outlier jumps. Default: frame.sensor_position, else [0, 0, 1].",
        default_text="`frame.sensor_position`, else `[0, 0, 1]`",
    )
    # ---- the operator
    reach_s: Range = option(
        (0.6, 1.4),
        exclusive_minimum=0,
        description="Reach duration for 0.1 m and 0.9 m reaches, seconds [low, high]; "
        "default [0.6, 1.4]. Linear between, ±15 % per reach.",
    )
    dwell_s: Range = option(
        (0.3, 1.5),
        exclusive_minimum=0,
        description="Time the hand stays in an area, seconds [low, high]; default [0.3, 1.5].",
    )
    lift_m: Range = option(
        (0.05, 0.20),
        minimum=0,
        description="Lift of the hand between areas, metres [low, high]; default "
        "[0.05, 0.2]. At most 35 % of the reach distance, unless more is needed to pass "
        "above another area.",
    )
    paths: Literal["persistent", "random"] = option(
        "persistent",
        description="persistent: each (origin, target) pair keeps the shape of its first "
        "reach (lift, bow, timing), varied by `path_spread` from reach to reach, as real "
        "people repeat their path; random: every reach draws its shape afresh.",
    )
    path_spread: float = option(
        0.1,
        minimum=0.0,
        maximum=1.0,
        description="With persistent paths: relative std of the reach-to-reach variation of "
        "duration, lift and bow.",
    )
    bow: Range = option(
        (0.0, 0.15),
        minimum=0,
        description="Sideways bow of a path as a share of its length [low, high]; default "
        "[0.0, 0.15]. The side is random.",
    )
    dwell_motion_m: float = option(
        0.01,
        minimum=0,
        description="Amplitude of the hand's motion while it stays in an area, metres.",
    )
    clearance_m: float = option(
        0.04,
        minimum=0,
        description="How far paths stay above and beside areas they pass, metres.",
    )

    reach_spread: ClassVar[float] = 0.15
    """Each reach's duration is scaled by a factor drawn from 1 ± this (not an option)."""
    rate_change_s: ClassVar[Range] = (1.0, 3.0)
    """How long one effective rate lasts before the sensor's load changes it."""

    @property
    def rate_range(self) -> Range:
        """``rate_hz`` as bounds: every sample interval lies in [1/high, 1/low]."""
        rate = self.rate_hz
        return (rate, rate) if isinstance(rate, float | int) else rate

    @property
    def sensor_xyz(self) -> tuple[float, float, float]:
        """Where the sensor is: outliers jump along its rays."""
        return self.sensor_position or DEFAULT_SENSOR_POSITION

    def in_frame(self, frame: Mapping[str, Any] | None) -> Self:
        """These knobs with the sensor where the workcell's ``frame`` puts it, unless
        ``sensor_position`` says where."""
        given = (frame or {}).get("sensor_position")
        if self.sensor_position is not None or given is None:
            return self
        position = (float(given[0]), float(given[1]), float(given[2]))
        return dataclasses.replace(self, sensor_position=position)

    def problems(self) -> Iterator[str]:
        """Ranges with their low above their high, and numbers that are not finite."""
        yield from range_problems({
            "rate_hz": self.rate_range,
            "dropout.burst_s": self.dropout.burst_s,
            "outliers.jump_m": self.outliers.jump_m,
            "reach_s": self.reach_s,
            "dwell_s": self.dwell_s,
            "lift_m": self.lift_m,
            "bow": self.bow,
        })
        for name in ("jitter_m", "dwell_motion_m", "clearance_m", "path_spread"):
            if not math.isfinite(getattr(self, name)):
                yield f"{name}: {getattr(self, name)!r} must be a finite number"
