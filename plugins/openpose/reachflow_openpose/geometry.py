"""Where a pixel of the original frame lands in the network's input, and back.

CMU's recipe, kept exactly: the frame is resized so that its height is
``input_height`` (width in proportion, rounded to whole pixels), then padded on the
right and at the bottom to a multiple of the network's stride (8). Padding there
shifts nothing, so the only change of coordinates is the resize.

Coordinates are pixel centres: pixel column ``i`` spans ``[i - 0.5, i + 0.5)`` and has
centre ``u = i``, in the original frame and in the resized one alike. A resize with
half-pixel centres (OpenCV's, and torch's ``interpolate(align_corners=False)``) maps
resized ``x`` to original ``u = (x + 0.5) * width / resized_width - 0.5``: the outer
edges of the two images coincide. Width and height get their own factor because the
rounded width is not exactly in proportion (640 x 480 at height 368 is 491 x 368, not
490.67 x 368).

Network output cell ``j`` (stride 8) is centred on resized pixel ``8 j + 3.5``;
:mod:`reachflow_openpose.inference` upsamples the outputs back to the resized size
(half-pixel centres again), so the decoder works on the resized grid and this module
takes its peaks back to the frame.
"""

from __future__ import annotations

from dataclasses import dataclass

from reachflow_openpose.network import STRIDE


@dataclass(frozen=True)
class InputGeometry:
    """The resize and padding between one frame size and the network input."""

    width: int
    """Original frame, pixels."""
    height: int
    resized_width: int
    """The frame after the resize, before padding."""
    resized_height: int
    padded_width: int
    """The network input: the resized frame padded right and bottom to a multiple of 8."""
    padded_height: int

    @classmethod
    def for_frame(cls, width: int, height: int, input_height: int) -> InputGeometry:
        """The geometry CMU's demo uses for a ``width`` x ``height`` frame."""
        if width < 1 or height < 1:
            raise ValueError(f"frame size must be positive, got {width} x {height}")
        if input_height < STRIDE:
            raise ValueError(f"input_height must be at least {STRIDE}, got {input_height}")
        scale = input_height / height
        resized_width = max(1, round(width * scale))
        return cls(
            width=width,
            height=height,
            resized_width=resized_width,
            resized_height=input_height,
            padded_width=_pad(resized_width),
            padded_height=_pad(input_height),
        )

    @property
    def scale_x(self) -> float:
        """Resized pixels per original pixel, along a row."""
        return self.resized_width / self.width

    @property
    def scale_y(self) -> float:
        return self.resized_height / self.height

    @property
    def output_size(self) -> tuple[int, int]:
        """(width, height) of the network's output maps."""
        return self.padded_width // STRIDE, self.padded_height // STRIDE

    def to_original(self, x: float, y: float) -> tuple[float, float]:
        """A point of the resized (or padded) input → the same point in the frame."""
        return (x + 0.5) / self.scale_x - 0.5, (y + 0.5) / self.scale_y - 0.5

    def to_resized(self, u: float, v: float) -> tuple[float, float]:
        """A point of the frame → the resized input (inverse of :meth:`to_original`)."""
        return (u + 0.5) * self.scale_x - 0.5, (v + 0.5) * self.scale_y - 0.5


def _pad(size: int) -> int:
    return -(-size // STRIDE) * STRIDE
