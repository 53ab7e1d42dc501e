"""One RGB frame through the body network and the decoder, in CMU's single-scale recipe.

1. RGB → BGR (the CMU model was trained on OpenCV's BGR images).
2. Bicubic resize to ``input_height`` rows, width in proportion (geometry module),
   values clamped to 0-255 as OpenCV's uint8 resize does.
3. ``pixel / 256 - 0.5``, padded right and bottom with 0 (CMU pads with grey 128,
   which is 0 after that scaling) to a multiple of 8.
4. The network; both outputs upsampled x8 (bicubic, half-pixel centres) back to the
   padded input, and the padding cropped off: maps on the resized frame's grid.
5. :func:`reachflow_openpose.decode.decode_people` on those maps, then every part
   taken back to pixels of the original frame with :class:`InputGeometry`.

torch is imported inside the methods: constructing an estimator needs a network, which
only :meth:`OpenPoseModel.open` builds.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from reachflow_openpose.decode import DEFAULT_SETTINGS, DecodeSettings, Person, decode_people
from reachflow_openpose.geometry import InputGeometry
from reachflow_openpose.network import STRIDE

if TYPE_CHECKING:
    import torch
    from torch import nn

PAD_VALUE = 0.0
"""CMU's grey padding (128) after ``/ 256 - 0.5``."""


class BodyPoseEstimator:
    """Frames in, people out, with a network whose forward returns ``(pafs, heatmaps)``."""

    def __init__(
        self,
        net: nn.Module,
        input_height: int = 368,
        settings: DecodeSettings = DEFAULT_SETTINGS,
    ) -> None:
        self.net = net
        self.input_height = input_height
        self.settings = settings

    def geometry(self, width: int, height: int) -> InputGeometry:
        return InputGeometry.for_frame(width, height, self.input_height)

    def network_input(self, rgb: np.ndarray) -> tuple[torch.Tensor, InputGeometry]:
        """Steps 1-3: the ``(1, 3, H, W)`` tensor the network sees, and its geometry."""
        import torch
        import torch.nn.functional as F

        check_rgb(rgb)
        geometry = self.geometry(rgb.shape[1], rgb.shape[0])
        bgr = np.ascontiguousarray(rgb[:, :, ::-1])
        image = torch.from_numpy(bgr).permute(2, 0, 1).unsqueeze(0).to(torch.float32)
        size = (geometry.resized_height, geometry.resized_width)
        if size != tuple(image.shape[2:]):
            image = F.interpolate(image, size=size, mode="bicubic", align_corners=False)
            image = image.clamp_(0.0, 255.0)
        image = image / 256.0 - 0.5
        pad_right = geometry.padded_width - geometry.resized_width
        pad_bottom = geometry.padded_height - geometry.resized_height
        if pad_right or pad_bottom:
            image = F.pad(image, (0, pad_right, 0, pad_bottom), value=PAD_VALUE)
        return image, geometry

    def maps(self, rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, InputGeometry]:
        """Steps 1-4: ``heatmaps (19, h, w)``, ``pafs (38, h, w)`` on the resized grid."""
        import torch
        import torch.nn.functional as F

        image, geometry = self.network_input(rgb)
        with torch.inference_mode():
            pafs, heatmaps = self.net(image)
            both = torch.cat([heatmaps, pafs], dim=1)
            expected = (geometry.padded_height // STRIDE, geometry.padded_width // STRIDE)
            if tuple(both.shape[2:]) != expected:
                raise RuntimeError(
                    f"network output is {tuple(both.shape[2:])}, expected {expected} "
                    f"(stride {STRIDE})"
                )
            both = F.interpolate(
                both,
                size=(geometry.padded_height, geometry.padded_width),
                mode="bicubic",
                align_corners=False,
            )
            both = both[0, :, : geometry.resized_height, : geometry.resized_width]
            array = both.numpy().astype(np.float32, copy=True)
        count = heatmaps.shape[1]
        return array[:count], array[count:], geometry

    def people(self, rgb: np.ndarray) -> list[Person]:
        """Everyone found in the frame, best first, in pixels of ``rgb`` itself."""
        heatmaps, pafs, geometry = self.maps(rgb)
        found = decode_people(heatmaps, pafs, self.settings)
        return [person.mapped(geometry.to_original) for person in found]


def check_rgb(rgb: np.ndarray) -> None:
    """Frames must be RGB ``uint8`` (H, W, 3), as :class:`reachflow.perception.Frame` says."""
    if not isinstance(rgb, np.ndarray) or rgb.ndim != 3 or rgb.shape[2] != 3:
        shape = getattr(rgb, "shape", None)
        raise ValueError(f"expected an RGB image of shape (H, W, 3), got shape {shape}")
    if rgb.dtype != np.uint8:
        raise ValueError(f"expected an RGB image of dtype uint8, got {rgb.dtype}")
