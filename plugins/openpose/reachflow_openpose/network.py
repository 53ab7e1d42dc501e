"""The OpenPose body network (Cao et al., CVPR 2017), COCO-18 layout, in plain torch.

Written to match CMU's ``pose_iter_440000.caffemodel`` (``pose_deploy_linevec.prototxt``)
layer for layer, so that a converted copy of those weights loads without renaming:

- ``model0``: the first ten convolutions of VGG-19 plus two CPM layers. Input is a BGR
  image scaled as ``pixel / 256 - 0.5`` (see :mod:`reachflow_openpose.inference`);
  output 128 feature channels at stride 8.
- ``model1_1`` (branch L1, part affinity fields) and ``model1_2`` (branch L2, heatmaps):
  stage 1, five convolutions each (3x3, 3x3, 3x3, 1x1, 1x1).
- ``model{t}_1`` / ``model{t}_2`` for t = 2 … stages: refinement stages, seven
  convolutions each (five 7x7, two 1x1), whose input is the previous stage's PAFs, its
  heatmaps and the backbone features, concatenated in that order (38 + 19 + 128 = 185).

Every convolution but each branch's last is followed by a ReLU; the three max pools are
2x2 with stride 2, so the outputs are at stride 8: an output cell ``(j, i)`` is centred
on input pixel ``(8 j + 3.5, 8 i + 3.5)``.

State-dict keys are ``<block>.<caffe layer name>.weight`` / ``.bias``, the layout
pytorch-openpose uses (``model0.conv1_1.weight``, ``model1_1.conv5_1_CPM_L1.weight``,
``model2_2.Mconv1_stage2_L2.weight`` …); :func:`expected_shapes` lists them all with their
shapes, and :mod:`reachflow_openpose.weights` also accepts the bare caffe names
(``conv1_1.weight``) that a direct conversion produces.

torch is imported inside the functions, so importing this module costs nothing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

if TYPE_CHECKING:
    import torch
    from torch import nn

HEATMAP_CHANNELS = 19
"""18 COCO body parts plus one background channel (the last)."""
PAF_CHANNELS = 38
"""19 limbs, an (x, y) vector field each: channels 2k, 2k+1 (see decode.LIMBS)."""
FEATURE_CHANNELS = 128
STRIDE = 8
"""Input pixels per output cell, in each direction."""
DEFAULT_STAGES = 6
"""The CMU model: stage 1 and five refinement stages."""
MAX_STAGES = 6


class ConvSpec(NamedTuple):
    """One convolution of the network: caffe layer name and geometry."""

    name: str
    in_channels: int
    out_channels: int
    kernel: int
    relu: bool = True


POOL = None
"""A 2x2, stride-2 max pool in :data:`BACKBONE`."""

BACKBONE: tuple[ConvSpec | None, ...] = (
    ConvSpec("conv1_1", 3, 64, 3),
    ConvSpec("conv1_2", 64, 64, 3),
    POOL,
    ConvSpec("conv2_1", 64, 128, 3),
    ConvSpec("conv2_2", 128, 128, 3),
    POOL,
    ConvSpec("conv3_1", 128, 256, 3),
    ConvSpec("conv3_2", 256, 256, 3),
    ConvSpec("conv3_3", 256, 256, 3),
    ConvSpec("conv3_4", 256, 256, 3),
    POOL,
    ConvSpec("conv4_1", 256, 512, 3),
    ConvSpec("conv4_2", 512, 512, 3),
    ConvSpec("conv4_3_CPM", 512, 256, 3),
    ConvSpec("conv4_4_CPM", 256, FEATURE_CHANNELS, 3),
)
"""``model0``; pool layers are named ``pool1_stage1`` … as in the prototxt."""

BRANCH_OUTPUTS = {1: PAF_CHANNELS, 2: HEATMAP_CHANNELS}
"""Branch L1 predicts part affinity fields, branch L2 heatmaps."""


def stage_specs(stage: int, branch: int) -> tuple[ConvSpec, ...]:
    """The convolutions of ``model{stage}_{branch}`` (branch 1 = L1 PAFs, 2 = L2 heatmaps)."""
    out = BRANCH_OUTPUTS[branch]
    if stage == 1:
        return (
            ConvSpec(f"conv5_1_CPM_L{branch}", FEATURE_CHANNELS, 128, 3),
            ConvSpec(f"conv5_2_CPM_L{branch}", 128, 128, 3),
            ConvSpec(f"conv5_3_CPM_L{branch}", 128, 128, 3),
            ConvSpec(f"conv5_4_CPM_L{branch}", 128, 512, 1),
            ConvSpec(f"conv5_5_CPM_L{branch}", 512, out, 1, relu=False),
        )
    first_in = PAF_CHANNELS + HEATMAP_CHANNELS + FEATURE_CHANNELS
    specs = [ConvSpec(f"Mconv1_stage{stage}_L{branch}", first_in, 128, 7)]
    specs += [ConvSpec(f"Mconv{i}_stage{stage}_L{branch}", 128, 128, 7) for i in range(2, 6)]
    specs.append(ConvSpec(f"Mconv6_stage{stage}_L{branch}", 128, 128, 1))
    specs.append(ConvSpec(f"Mconv7_stage{stage}_L{branch}", 128, out, 1, relu=False))
    return tuple(specs)


def block_layout(stages: int = DEFAULT_STAGES) -> dict[str, tuple[ConvSpec, ...]]:
    """Block name (``model0``, ``model1_1`` …) → its convolutions, in forward order."""
    check_stages(stages)
    layout: dict[str, tuple[ConvSpec, ...]] = {
        "model0": tuple(spec for spec in BACKBONE if spec is not None)
    }
    for stage in range(1, stages + 1):
        for branch in (1, 2):
            layout[f"model{stage}_{branch}"] = stage_specs(stage, branch)
    return layout


def expected_shapes(stages: int = DEFAULT_STAGES) -> dict[str, tuple[int, ...]]:
    """Every state-dict key of :func:`build_body_network` and its tensor shape.

    ``model0.conv1_1.weight`` → ``(64, 3, 3, 3)``, ``model0.conv1_1.bias`` → ``(64,)`` …;
    a weights file must provide exactly these for the stages it is loaded into.
    """
    shapes: dict[str, tuple[int, ...]] = {}
    for block, specs in block_layout(stages).items():
        for spec in specs:
            k = spec.kernel
            shapes[f"{block}.{spec.name}.weight"] = (spec.out_channels, spec.in_channels, k, k)
            shapes[f"{block}.{spec.name}.bias"] = (spec.out_channels,)
    return shapes


def check_stages(stages: int) -> None:
    if not (isinstance(stages, int) and 1 <= stages <= MAX_STAGES):
        raise ValueError(f"stages must be an integer from 1 to {MAX_STAGES}, got {stages!r}")


def build_body_network(stages: int = DEFAULT_STAGES) -> nn.Module:
    """The body network with ``stages`` stages (1 … 6; the CMU model has 6), in eval mode.

    Weights are torch's default initialisation; load real ones with
    :func:`reachflow_openpose.weights.load_weights`. Calling the module on a
    ``(N, 3, H, W)`` float tensor (H and W multiples of 8) returns ``(pafs, heatmaps)``
    of the last stage: ``(N, 38, H/8, W/8)`` and ``(N, 19, H/8, W/8)``.
    """
    from collections import OrderedDict

    from torch import nn

    check_stages(stages)

    def sequential(specs: tuple[ConvSpec | None, ...]) -> nn.Sequential:
        layers: OrderedDict[str, nn.Module] = OrderedDict()
        pools = 0
        for spec in specs:
            if spec is None:
                pools += 1
                layers[f"pool{pools}_stage1"] = nn.MaxPool2d(kernel_size=2, stride=2)
                continue
            layers[spec.name] = nn.Conv2d(
                spec.in_channels, spec.out_channels, spec.kernel, padding=spec.kernel // 2
            )
            if spec.relu:
                layers[f"relu_{spec.name}"] = nn.ReLU(inplace=True)
        return nn.Sequential(layers)

    class BodyNetwork(nn.Module):
        """OpenPose body network: backbone, then ``stages`` two-branch stages."""

        def __init__(self) -> None:
            super().__init__()
            self.stages = stages
            self.model0 = sequential(BACKBONE)
            for stage in range(1, stages + 1):
                for branch in (1, 2):
                    setattr(self, f"model{stage}_{branch}", sequential(stage_specs(stage, branch)))

        def forward(self, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            import torch

            features = self.model0(image)
            pafs = self.model1_1(features)
            heatmaps = self.model1_2(features)
            for stage in range(2, self.stages + 1):
                both = torch.cat([pafs, heatmaps, features], dim=1)
                pafs = getattr(self, f"model{stage}_1")(both)
                heatmaps = getattr(self, f"model{stage}_2")(both)
            return pafs, heatmaps

    return BodyNetwork().eval()
