"""Resize, padding and the way back to pixels of the original frame."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from reachflow_openpose.decode import find_peaks
from reachflow_openpose.geometry import InputGeometry
from reachflow_openpose.inference import BodyPoseEstimator
from torch import nn


def test_a_kinect_frame_at_cmu_size() -> None:
    # 640 x 480 at height 368: width 640 * 368 / 480 = 490.67 → 491, padded to 496.
    g = InputGeometry.for_frame(640, 480, 368)
    assert (g.resized_width, g.resized_height) == (491, 368)
    assert (g.padded_width, g.padded_height) == (496, 368)
    assert g.output_size == (62, 46)


def test_portrait_and_odd_sizes_pad_to_the_stride() -> None:
    g = InputGeometry.for_frame(480, 640, 100)  # width 480 * 100 / 640 = 75
    assert (g.resized_width, g.resized_height, g.padded_width, g.padded_height) == (
        75, 100, 80, 104,
    )


def test_outer_edges_and_centres_map_onto_each_other() -> None:
    # Half-pixel centres: the frame's outer edge (-0.5 and W - 0.5) is the resized
    # image's outer edge, whatever the two scales.
    g = InputGeometry.for_frame(640, 480, 368)
    assert g.to_original(-0.5, -0.5) == pytest.approx((-0.5, -0.5))
    assert g.to_original(491 - 0.5, 368 - 0.5) == pytest.approx((640 - 0.5, 480 - 0.5))
    # The frame's centre pixel (319.5, 239.5) is the resized centre (245, 183.5).
    assert g.to_resized(319.5, 239.5) == pytest.approx((245.0, 183.5))


def test_width_and_height_have_their_own_scale() -> None:
    # Rounding the width makes x's scale 491/640 = 0.767188, not 368/480 = 0.766667:
    # at the right edge a single scale would be 0.4 px off.
    g = InputGeometry.for_frame(640, 480, 368)
    assert g.scale_x == pytest.approx(491 / 640)
    assert g.scale_y == pytest.approx(368 / 480)
    u, v = g.to_original(*g.to_resized(601.25, 17.5))
    assert (u, v) == pytest.approx((601.25, 17.5))


class DeltaNetwork(nn.Module):
    """Outputs one hot cell in the right-wrist heatmap, whatever the image."""

    def __init__(self, cell: tuple[int, int]) -> None:
        super().__init__()
        self.cell = cell

    def forward(self, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        n, _, h, w = image.shape
        heat = torch.zeros(n, 19, h // 8, w // 8)
        heat[:, 4, self.cell[0], self.cell[1]] = 1.0
        return torch.zeros(n, 38, h // 8, w // 8), heat


def test_an_output_cell_maps_back_to_its_pixel_of_the_original_frame() -> None:
    # 320 x 200 at height 96: resized 154 x 96 (x scale 0.48125, y 0.48), padded 160 x 96.
    # Output cell (row 7, column 17) is centred on resized (8*17 + 3.5, 8*7 + 3.5) =
    # (139.5, 59.5); in the frame u = 140 / 0.48125 - 0.5 = 290.41, v = 60 / 0.48 - 0.5
    # = 124.5. The upsampled delta is symmetric about that centre, so the peak is too.
    estimator = BodyPoseEstimator(DeltaNetwork((7, 17)), input_height=96)
    rgb = np.zeros((200, 320, 3), dtype=np.uint8)
    heatmaps, pafs, geometry = estimator.maps(rgb)
    assert heatmaps.shape == (19, 96, 154)  # padding cropped off
    assert pafs.shape == (38, 96, 154)
    (peak,) = find_peaks(heatmaps[4])
    assert (peak.x, peak.y) == pytest.approx((139.5, 59.5), abs=0.05)
    u, v = geometry.to_original(peak.x, peak.y)
    assert (u, v) == pytest.approx((140 / 0.48125 - 0.5, 60 / 0.48 - 0.5), abs=0.1)


class RedSpotNetwork(nn.Module):
    """Heatmap 4 is how much redder than green (BGR channels 2 and 1) each 8x8 cell is:
    zero on black, on grey padding and on a green-blue decoy."""

    def forward(self, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        redness = torch.relu(image[:, 2:3] - image[:, 1:2])
        red = nn.functional.avg_pool2d(redness, 8)
        n, _, h, w = red.shape
        heat = torch.zeros(n, 19, h, w)
        heat[:, 4:5] = red
        return torch.zeros(n, 38, h, w), heat


@pytest.mark.parametrize(("u", "v"), [(250.0, 60.0), (300.0, 100.0), (40.0, 30.0), (123.4, 77.7)])
def test_a_red_spot_is_found_where_it_is_in_the_original_frame(u: float, v: float) -> None:
    # The whole input path: RGB → BGR, resize, scaling, padding, network, upsampling,
    # crop, peak, back to the frame. A spot (Gaussian, sigma 16 px, 2 output cells) of
    # pure red at (u, v); a green-blue spot elsewhere must not register (BGR order).
    # Sampled on the 8-px output grid and resampled, the peak stays within a pixel of
    # the truth; a lost stride offset (3.5 resized px) would move it 7 px, mixing up
    # width and height scales or dropping padding wrongly more. (The exact sub-pixel
    # chain is the delta test's job.)
    rows, cols = np.mgrid[0:200, 0:320]
    spot = np.exp(-((cols - u) ** 2 + (rows - v) ** 2) / (2 * 16.0**2))
    decoy = np.exp(-((cols - 160) ** 2 + (rows - 170) ** 2) / (2 * 8.0**2))
    rgb = np.zeros((200, 320, 3), dtype=np.uint8)
    rgb[..., 0] = np.rint(255 * spot)
    rgb[..., 1] = np.rint(255 * decoy)
    rgb[..., 2] = np.rint(255 * decoy)
    estimator = BodyPoseEstimator(RedSpotNetwork(), input_height=96)
    heatmaps, _, geometry = estimator.maps(rgb)
    peaks = find_peaks(heatmaps[4])
    assert len(peaks) == 1
    found = geometry.to_original(peaks[0].x, peaks[0].y)
    assert found == pytest.approx((u, v), abs=1.0)


def test_the_network_sees_cmu_scaled_bgr_with_neutral_padding() -> None:
    estimator = BodyPoseEstimator(nn.Identity(), input_height=20)
    rgb = np.zeros((10, 15, 3), dtype=np.uint8)
    rgb[..., 0] = 255  # red
    rgb[..., 2] = 64  # blue
    image, geometry = estimator.network_input(rgb)
    assert tuple(image.shape) == (1, 3, 24, 32)  # 30 x 20 resized, padded to 8s
    assert (geometry.resized_width, geometry.resized_height) == (30, 20)
    inside = image[0, :, :20, :30]
    # Channel 0 is blue, 2 is red; / 256 - 0.5; a uniform image stays uniform.
    assert torch.allclose(inside[0], torch.tensor(64 / 256 - 0.5))
    assert torch.allclose(inside[1], torch.tensor(-0.5))
    assert torch.allclose(inside[2], torch.tensor(255 / 256 - 0.5))
    assert torch.all(image[0, :, 20:, :] == 0.0) and torch.all(image[0, :, :, 30:] == 0.0)


def test_frames_that_are_not_rgb_uint8_are_refused() -> None:
    estimator = BodyPoseEstimator(nn.Identity())
    with pytest.raises(ValueError, match="shape"):
        estimator.network_input(np.zeros((10, 10), dtype=np.uint8))
    with pytest.raises(ValueError, match="uint8"):
        estimator.network_input(np.zeros((10, 10, 3), dtype=np.float32))
