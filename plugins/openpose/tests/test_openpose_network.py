"""The body network's layout and its outputs on a Kinect-sized frame."""

from __future__ import annotations

import time

import numpy as np
import pytest
import torch
from reachflow_openpose.inference import BodyPoseEstimator
from reachflow_openpose.network import build_body_network, expected_shapes


def test_state_dict_keys_are_pytorch_openposes_names_for_the_cmu_model() -> None:
    shapes = expected_shapes(6)
    # 12 backbone convolutions, 5 per branch in stage 1, 7 per branch in stages 2-6:
    # 12 + 2*5 + 5*2*7 = 92 convolutions, a weight and a bias each.
    assert len(shapes) == 184
    assert shapes["model0.conv1_1.weight"] == (64, 3, 3, 3)
    assert shapes["model0.conv4_4_CPM.weight"] == (128, 256, 3, 3)
    assert shapes["model1_1.conv5_5_CPM_L1.weight"] == (38, 512, 1, 1)
    assert shapes["model1_2.conv5_5_CPM_L2.bias"] == (19,)
    # Refinement stages see PAFs + heatmaps + features: 38 + 19 + 128 = 185 channels.
    assert shapes["model2_1.Mconv1_stage2_L1.weight"] == (128, 185, 7, 7)
    assert shapes["model6_2.Mconv7_stage6_L2.weight"] == (19, 128, 1, 1)
    net = build_body_network(6)
    assert {k: tuple(v.shape) for k, v in net.state_dict().items()} == shapes
    assert set(expected_shapes(2)) < set(shapes)


@pytest.mark.parametrize("stages", [0, 7])
def test_stage_count_is_one_to_six(stages: int) -> None:
    with pytest.raises(ValueError, match="from 1 to 6"):
        build_body_network(stages)


def test_outputs_are_at_stride_8() -> None:
    net = build_body_network(stages=2)
    with torch.inference_mode():
        pafs, heatmaps = net(torch.zeros(1, 3, 64, 80))
    assert tuple(pafs.shape) == (1, 38, 8, 10)
    assert tuple(heatmaps.shape) == (1, 19, 8, 10)


def test_a_640x480_frame_resized_to_368_rows(capsys: pytest.CaptureFixture[str]) -> None:
    # 640 x 480 → 491 x 368, padded to 496 x 368 → outputs 62 x 46 cells; the maps the
    # decoder sees are upsampled back to the resized frame, padding cropped: 491 x 368.
    torch.set_num_threads(2)
    torch.manual_seed(0)
    estimator = BodyPoseEstimator(build_body_network(stages=2), input_height=368)
    rgb = np.random.default_rng(0).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    image, _ = estimator.network_input(rgb)
    assert tuple(image.shape) == (1, 3, 368, 496)
    with torch.inference_mode():
        pafs, heatmaps = estimator.net(image)
    assert tuple(pafs.shape) == (1, 38, 46, 62)
    assert tuple(heatmaps.shape) == (1, 19, 46, 62)
    started = time.perf_counter()
    heat, paf, _ = estimator.maps(rgb)
    elapsed = time.perf_counter() - started
    assert heat.shape == (19, 368, 491)
    assert paf.shape == (38, 368, 491)
    with capsys.disabled():
        print(f"\n[openpose] 640x480 at 368 rows, 2 stages, random weights, "
              f"{torch.get_num_threads()} threads: {elapsed * 1000:.0f} ms per frame "
              "(network + upsampling)")
