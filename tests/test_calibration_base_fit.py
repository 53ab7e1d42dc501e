"""The base fit: a known base recovered from noisy pairs, a bad spot picked by its
left-out residual, spots on one line refused."""

from __future__ import annotations

import numpy as np
import pytest

from reachflow.calibration.base_fit import fit_base, spread_problem
from reachflow.calibration.rigid import RigidTransform, rotation_angle_deg

BASE = RigidTransform.from_position_rpy((1.35, -0.05, 0.72), (0.5, -1.0, 178.0))
TOOL = np.array([[0.6, 0.2, 0.3], [0.5, -0.4, 0.1], [0.2, 0.5, 0.6], [0.8, 0.0, 0.5],
                 [0.4, -0.2, 0.7], [0.7, 0.4, 0.0]])


def seen(noise_m: float, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return BASE.apply(TOOL) + rng.normal(0.0, noise_m, TOOL.shape)


def test_a_known_base_comes_back_through_sensor_noise() -> None:
    fit = fit_base(TOOL, seen(0.002))
    assert np.linalg.norm(fit.base.translation - BASE.translation) < 0.004
    assert rotation_angle_deg(fit.base.rotation, BASE.rotation) < 0.5
    assert fit.rms_m < 0.004 and fit.standing_out() is None


@pytest.mark.parametrize("bad", [0, 3, 5])
def test_one_bad_spot_is_the_one_picked(bad: int) -> None:
    points = seen(0.002)
    points[bad] += [0.0, 0.025, -0.01]
    fit = fit_base(TOOL, points)
    assert fit.standing_out() == bad
    # Its own residual hides part of its error; left out, it shows nearly all of it.
    assert fit.left_out_m[bad] > fit.residuals_m[bad] > 0.01


def test_spots_along_one_line_are_refused_and_spread_ones_are_not() -> None:
    line = np.outer(np.linspace(0.0, 0.6, 5), [1.0, 0.5, 0.2]) + np.array([0.1, 0.0, 0.3])
    assert "nearly on one line" in spread_problem(line)
    assert spread_problem(TOOL) is None
