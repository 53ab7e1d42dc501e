"""Synthetic network outputs with known answers, and a component without a workcell file.

:func:`draw_maps` draws what a perfect network would output for people whose parts sit
at chosen pixels: each part's heatmap a Gaussian of height ``amplitude`` at the part,
each limb's PAF the unit vector from its first part to its second on the pixels within
``limb_width`` of the segment, averaged where limbs of the same type overlap (as the
paper builds its ground truth). The decoder must then find exactly those people.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from reachflow_openpose.decode import LIMBS, PART_INDEX, PARTS
from reachflow_openpose.model import OpenPoseModel

from reachflow.clock import SimulatedClock
from reachflow.components import ComponentContext
from reachflow.workcell.model import ComponentConfig, Workcell

Skeleton = dict[str, tuple[float, float]]

TEMPLATE: Skeleton = {
    "neck": (0, 0),
    "nose": (0, -25),
    "right_eye": (-6, -31),
    "left_eye": (6, -31),
    "right_ear": (-13, -27),
    "left_ear": (13, -27),
    "right_shoulder": (-20, 0),
    "left_shoulder": (20, 0),
    "right_elbow": (-25, 30),
    "left_elbow": (25, 30),
    "right_wrist": (-28, 58),
    "left_wrist": (28, 58),
    "right_hip": (-12, 70),
    "left_hip": (12, 70),
    "right_knee": (-13, 110),
    "left_knee": (13, 110),
    "right_ankle": (-14, 148),
    "left_ankle": (14, 148),
}
"""A person facing the sensor, neck at the origin: their right is the image's left."""


def person_at(x: float, y: float, **moved: tuple[float, float]) -> Skeleton:
    """:data:`TEMPLATE` with the neck at (x, y); ``moved`` places parts absolutely."""
    skeleton = {name: (x + dx, y + dy) for name, (dx, dy) in TEMPLATE.items()}
    skeleton.update(moved)
    return skeleton


def draw_maps(
    people: list[Skeleton],
    width: int,
    height: int,
    *,
    sigma: float = 2.5,
    limb_width: float = 3.0,
    amplitudes: list[Mapping[str, float] | float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """``(heatmaps (19, H, W), pafs (38, H, W))`` for these people (module docstring).

    ``amplitudes[i]`` is person i's peak height, one number or per part (default 1).
    """
    ys, xs = np.mgrid[0:height, 0:width].astype(np.float64)
    heat = np.zeros((len(PARTS) + 1, height, width))
    paf_sum = np.zeros((2 * len(LIMBS), height, width))
    paf_count = np.zeros((len(LIMBS), height, width))
    for i, skeleton in enumerate(people):
        amplitude = 1.0 if amplitudes is None else amplitudes[i]
        for name, (px, py) in skeleton.items():
            a = amplitude.get(name, 1.0) if isinstance(amplitude, Mapping) else amplitude
            blob = a * np.exp(-((xs - px) ** 2 + (ys - py) ** 2) / (2 * sigma**2))
            index = PART_INDEX[name]
            heat[index] = np.maximum(heat[index], blob)
        for k, limb in enumerate(LIMBS):
            a_name, b_name = PARTS[limb.part_a], PARTS[limb.part_b]
            if a_name not in skeleton or b_name not in skeleton:
                continue
            (ax, ay), (bx, by) = skeleton[a_name], skeleton[b_name]
            length = np.hypot(bx - ax, by - ay)
            ux, uy = (bx - ax) / length, (by - ay) / length
            along = (xs - ax) * ux + (ys - ay) * uy
            across = np.abs((xs - ax) * uy - (ys - ay) * ux)
            on_limb = (along >= -1e-9) & (along <= length + 1e-9) & (across <= limb_width + 1e-9)
            paf_sum[limb.paf_x][on_limb] += ux
            paf_sum[limb.paf_y][on_limb] += uy
            paf_count[k][on_limb] += 1
    heat[len(PARTS)] = 1.0 - heat[: len(PARTS)].max(axis=0)
    pafs = np.zeros_like(paf_sum)
    for k, limb in enumerate(LIMBS):
        count = np.maximum(paf_count[k], 1)
        pafs[limb.paf_x] = paf_sum[limb.paf_x] / count
        pafs[limb.paf_y] = paf_sum[limb.paf_y] / count
    return heat.astype(np.float32), pafs.astype(np.float32)


def make_model(folder: Path, **options: Any) -> OpenPoseModel:
    """An ``openpose`` component of a workcell in ``folder`` (not opened)."""
    options = {"weights": "weights.pth", **options}
    workcell = Workcell(
        path=folder / "bench.yaml",
        name="bench",
        sensor=ComponentConfig("replay", {}, "sensor"),
        areas={},
        pose_model=ComponentConfig("openpose", dict(options), "pose_model"),
    )
    context = ComponentContext(
        workcell=workcell, clock=SimulatedClock(), emit=lambda *a, **k: {}, yaml_path="pose_model"
    )
    return OpenPoseModel(options, context)
