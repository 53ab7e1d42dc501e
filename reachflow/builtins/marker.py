"""The ``colour-marker`` pose model: the hand is wherever a coloured marker is.

A glove, a wristband or a sticker of one vivid colour is how many integrators track a
hand when a body-pose network is too slow, too heavy or not allowed on the cell PC. It
needs no weights and no GPU, costs about a millisecond per frame, and is exact on
synthetic frames, which makes it the pose model of the perception tests and of the
simulator's camera. The keypoint is the centroid of the pixels within ``tolerance`` of
``color``; too few such pixels is "not seen".
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from reachflow.components import ComponentContext, PoseModel
from reachflow.perception.frames import Frame, Keypoint
from reachflow.settings import Settings, option


class ColourMarker(PoseModel):
    type_name = "colour-marker"
    description = "Tracks a marker of one vivid colour (a glove, a wristband) in the RGB image."

    class Settings(Settings):
        color: tuple[int, int, int] = option(
            (255, 0, 0),
            minimum=0,
            maximum=255,
            description="The marker's colour, [r, g, b] from 0 to 255. Default: pure red.",
        )
        tolerance: int = option(
            60,
            minimum=0,
            maximum=255,
            description="Largest difference per channel that still counts as the "
            "marker's colour (0-255). Default 60.",
        )
        min_pixels: int = option(
            20,
            minimum=1,
            description="Fewest marker pixels that count as seeing the marker; "
            "fewer is 'not seen'. Default 20.",
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.color = np.array(self.settings.color, dtype=np.int16)

    def detect(self, frame: Frame) -> Keypoint | None:
        rgb = frame.rgb.astype(np.int16)
        mask = np.all(np.abs(rgb - self.color) <= self.settings.tolerance, axis=2)
        count = int(np.count_nonzero(mask))
        if count < self.settings.min_pixels:
            return None
        rows, cols = np.nonzero(mask)
        # More pixels than the minimum is more certain; saturate at 10× the minimum.
        confidence = min(1.0, count / (10.0 * self.settings.min_pixels))
        return Keypoint(float(cols.mean()), float(rows.mean()), confidence)
