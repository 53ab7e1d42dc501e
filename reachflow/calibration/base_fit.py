"""The robot base's pose in the workcell from pairs of tool positions: where the robot
says its tool is (its base frame) and where the sensor sees it (the workcell frame).

A least-squares rigid fit (:func:`reachflow.calibration.rigid.fit_rigid`) of the
robot's points onto the sensor's. Each spot's residual says how far the fit leaves it
from where it was seen; its *left-out* residual, against the fit of the other spots
alone, says how far the others would have expected it. One bad spot (the marker slid,
the sensor saw something else) pulls the whole fit towards itself, which hides part of
its own residual and spreads the rest over the good spots; left out, it stands out by
nearly its whole error, so that is what picks it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reachflow.calibration.rigid import RigidTransform, fit_rigid

MIN_SPOTS = 4
"""Three spots determine the fit exactly; a fourth is the first that can disagree."""
MAX_RMS_M = 0.01
"""Refuse a fit whose residuals are larger than this, RMS: a sensor's noise at 1-2 m
with a marker of known size is a few millimetres."""
STANDS_OUT_M = 0.01
"""A spot the other spots' fit misses by more than this is reported as bad."""
MIN_SPOT_DISTANCE_M = 0.05
"""Spots closer than this to each other add little but noise."""
MIN_SPREAD_M = 0.05
"""The spots' RMS distance from their best line must be at least this: spots along one
line leave the rotation about it undetermined."""


@dataclass(frozen=True)
class BaseFit:
    """The base's pose in the workcell frame and how well each spot agrees with it."""

    base: RigidTransform
    residuals_m: np.ndarray
    left_out_m: np.ndarray

    @property
    def rms_m(self) -> float:
        return float(np.sqrt(np.mean(self.residuals_m**2)))

    def standing_out(self) -> int | None:
        """The index of the spot the others disagree with most, if by more than
        :data:`STANDS_OUT_M`; None when every spot fits."""
        if len(self.left_out_m) <= MIN_SPOTS - 1:
            return None
        worst = int(np.argmax(self.left_out_m))
        return worst if self.left_out_m[worst] > STANDS_OUT_M else None


def fit_base(tool: np.ndarray, seen: np.ndarray) -> BaseFit:
    """Fit ``seen ≈ base · tool`` (N×3 each, N ≥ 4) and judge every spot."""
    tool, seen = np.asarray(tool, dtype=float), np.asarray(seen, dtype=float)
    if len(tool) < MIN_SPOTS:
        raise ValueError(f"fit_base needs at least {MIN_SPOTS} spots")
    base = fit_rigid(tool, seen)
    residuals = np.linalg.norm(base.apply(tool) - seen, axis=1)
    left_out = np.empty(len(tool))
    for i in range(len(tool)):
        keep = np.arange(len(tool)) != i
        others = fit_rigid(tool[keep], seen[keep])
        left_out[i] = float(np.linalg.norm(others.apply(tool[i]) - seen[i]))
    return BaseFit(base, residuals, left_out)


def spread_problem(tool: np.ndarray) -> str | None:
    """Why these tool positions cannot determine the base's rotation, or None."""
    points = np.asarray(tool, dtype=float)
    centred = points - points.mean(axis=0)
    singular = np.linalg.svd(centred, compute_uv=False)
    off_line = float(np.sqrt(np.sum(singular[1:] ** 2) / len(points)))
    if off_line < MIN_SPREAD_M:
        return (
            f"the spots lie nearly on one line ({1000 * off_line:.0f} mm off it, at least "
            f"{1000 * MIN_SPREAD_M:.0f} mm needed): spread them out, left and right, near "
            "and far, high and low"
        )
    return None
