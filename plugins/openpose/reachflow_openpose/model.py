"""The ``openpose`` pose model type: CMU's body network on the CPU, one keypoint out.

``open()`` imports torch, builds the network with the configured number of stages and
loads the user's weights (never a full pickle, see :mod:`reachflow_openpose.weights`);
nothing heavy happens before, so a workcell that does not use this type pays nothing.
``detect()`` finds every person in the frame, tracks the best-scoring one
(:func:`reachflow_openpose.decode.pick_person`) and returns that person's keypoint, in
pixels of the frame as given. When the tracked person's keypoint is missing, or below
``min_confidence``, it returns None rather than someone else's: no keypoint is better
than a wrong one.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from reachflow.api import (
    ComponentContext,
    ComponentError,
    Frame,
    Keypoint,
    PoseModel,
    Settings,
    option,
)
from reachflow_openpose.decode import PART_INDEX, PARTS, Person, pick_person
from reachflow_openpose.network import DEFAULT_STAGES, MAX_STAGES, STRIDE

if TYPE_CHECKING:
    from reachflow_openpose.inference import BodyPoseEstimator

DEFAULT_INPUT_HEIGHT = 368
"""CMU's ``boxsize``: the frame is resized to this many rows before inference."""


class OpenPoseModel(PoseModel):
    """OpenPose body network (CMU COCO-18, Cao et al. 2017); weights supplied by the user."""

    type_name = "openpose"
    kind = "pose_model"
    description = (
        "OpenPose body network (CMU, COCO-18) on the CPU with torch; finds one keypoint "
        "(default right_wrist). Needs the converted CMU body weights (non-commercial license)."
    )

    class Settings(Settings):
        weights: str = option(
            min_length=1,
            description="Path of the body network's weights, a torch state dict (.pth). "
            "Converted from CMU's pose_iter_440000.caffemodel, as pytorch-openpose's "
            "body_pose_model.pth is; relative to the workcell file's folder.",
        )
        keypoint: str = option(
            "right_wrist",
            enum=PARTS,
            description="The COCO-18 keypoint to report (the person's own right/left). The "
            "names are listed in the plugin's README.",
        )
        input_height: int = option(
            DEFAULT_INPUT_HEIGHT,
            minimum=4 * STRIDE,
            maximum=2048,
            description="Rows the frame is resized to before inference, keeping its aspect; "
            "smaller is faster and finds smaller people worse (CMU's boxsize: 368).",
        )
        stages: int = option(
            DEFAULT_STAGES,
            minimum=1,
            maximum=MAX_STAGES,
            description="Network stages to run (CMU's model has 6); fewer is faster, coarser. "
            "Weights with more stages use the first ones.",
        )
        min_confidence: float = option(
            0.1,
            minimum=0,
            maximum=1,
            description="Lowest heatmap score of a reported keypoint (parts under 0.1 are "
            "never candidates, CMU's threshold).",
        )
        threads: int = option(
            2,
            minimum=1,
            maximum=256,
            description="CPU threads for torch (torch.set_num_threads, process-wide).",
        )

    settings: Settings

    def __init__(self, options: Mapping[str, Any], context: ComponentContext) -> None:
        super().__init__(options, context)
        self.keypoint_index = PART_INDEX[self.settings.keypoint]
        self.estimator: BodyPoseEstimator | None = None
        self.last_people: list[Person] = []
        """Everyone the last ``detect`` found (original pixels), for views and debugging."""

    def open(self) -> None:
        """Import torch, build the network and load the weights; errors name the fix."""
        try:
            import torch
        except ImportError as error:
            raise ComponentError(
                f"torch is not importable ({error}); install the plugin with its "
                "dependencies: pip install -e plugins/openpose (torch==2.13.0, CPU)"
            ) from None
        from reachflow_openpose.inference import BodyPoseEstimator
        from reachflow_openpose.network import build_body_network
        from reachflow_openpose.weights import load_weights

        torch.set_num_threads(self.settings.threads)
        path = self.context.resolve(self.settings.weights)
        net = build_body_network(self.settings.stages)
        try:
            load_weights(path, net)
        except ComponentError as error:
            if path.exists():
                raise
            raise ComponentError(
                f"{error} (relative paths resolve against the workcell file's folder)"
            ) from None
        self.estimator = BodyPoseEstimator(net, self.settings.input_height)

    def detect(self, frame: Frame) -> Keypoint | None:
        if self.estimator is None:
            raise RuntimeError("OpenPoseModel.detect called before open()")
        try:
            people = self.estimator.people(frame.rgb)
        except ValueError as error:
            raise ComponentError(f"openpose cannot use this frame: {error}") from None
        self.last_people = people
        person = pick_person(people)
        part = None if person is None else person.part(self.keypoint_index)
        if part is None or part.score < self.settings.min_confidence:
            return None
        width, height = frame.size
        u = min(max(part.x, 0.0), width - 1.0)
        v = min(max(part.y, 0.0), height - 1.0)
        return Keypoint(u, v, min(max(part.score, 0.0), 1.0))

    def close(self) -> None:
        self.estimator = None
        self.last_people = []
