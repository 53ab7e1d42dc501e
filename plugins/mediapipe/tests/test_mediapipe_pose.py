"""BlazePose on a real photograph: where it must find the wrist, and when it must not.

The person is scikit-image's astronaut photo (see :mod:`reachflow_mediapipe.testing`),
placed in a 640 × 480 frame. Where a body part is was read off the photo by eye, in
photo pixels (512 × 512), and is checked through ``PLACEMENT``: the test states where the
wrist is, not where the model happened to put it.

- Her right forearm runs from the elbow at the photo's left edge (x ≈ 40–90,
  y ≈ 400–430) down to a purple glove at the bottom edge (x ≈ 120–175, y ≈ 490–512), so
  the right wrist, where sleeve meets glove, lies in x 90–220, y 420–512: left of the
  photo's middle, as a person facing the camera has her right side.
- Her left hand is behind the helmet she holds on the right of the photo: not visible.
- Her shoulders are at about (113, 235) (right) and (300, 250) (left).

The wrist is cut by the photo's bottom edge, so BlazePose rates its visibility only
about 0.5–0.65; tests of geometry rather than of the threshold lower ``min_confidence``.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from mediapipe_testing import make_model, opened_model
from reachflow_mediapipe.testing import FRAME_SIZE, PLACEMENT, blank_frame, person_frame

from reachflow.components import ComponentError
from reachflow.perception.frames import Frame, Keypoint

WIDTH, HEIGHT = FRAME_SIZE
RIGHT_WRIST_IN_PHOTO = ((90.0, 220.0), (420.0, 512.0))
"""(x range, y range) in photo pixels where the right wrist must be."""


def in_photo_region(keypoint: Keypoint, du: int = 0) -> bool:
    x, y = PLACEMENT.shifted(du, 0).to_photo(keypoint.u, keypoint.v)
    (x0, x1), (y0, y1) = RIGHT_WRIST_IN_PHOTO
    return x0 <= x <= x1 and y0 <= y <= y1


def mirrored(keypoint: Keypoint) -> tuple[float, float]:
    """Where a pixel lands when the frame is flipped left to right (centres at integers)."""
    return WIDTH - 1 - keypoint.u, keypoint.v


def distance(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def test_finds_the_right_wrist_where_sleeve_meets_glove() -> None:
    with opened_model() as model:  # every option at its default: right_wrist, 0.5
        keypoint = model.detect(person_frame())
    assert keypoint is not None
    assert in_photo_region(keypoint), PLACEMENT.to_photo(keypoint.u, keypoint.v)
    assert 0.5 <= keypoint.confidence <= 1.0
    assert keypoint.u < WIDTH / 2  # the person's right is the image's left


def test_the_hand_behind_the_helmet_gives_no_keypoint() -> None:
    with opened_model(keypoint="left_wrist") as model:
        assert model.detect(person_frame()) is None


def test_a_frame_without_a_person_gives_none() -> None:
    with opened_model(min_confidence=0.0) as model:
        assert model.detect(blank_frame(0)) is None
        assert model.detect(blank_frame(128)) is None


def test_a_keypoint_cut_off_by_the_image_border_gives_none() -> None:
    # Moved 240 px left, her right shoulder (photo x ~113, so frame u ~ -54) is outside
    # the frame while her face is in it; BlazePose may still guess the shoulder, even
    # confidently, but no depth can be read there: at any threshold the answer is None.
    with opened_model(keypoint="right_shoulder", min_confidence=0.0) as model:
        assert model.detect(person_frame(-240)) is None


def test_tracks_the_wrist_across_a_moving_sequence() -> None:
    shifts = list(range(0, 48, 3))  # the person moves 3 px right per frame, 45 px in all
    with opened_model(min_confidence=0.3) as model:
        found = [model.detect(person_frame(du, t=i / 30, seq=i)) for i, du in enumerate(shifts)]
    assert all(k is not None for k in found)
    for du, keypoint in zip(shifts, found, strict=True):
        assert in_photo_region(keypoint, du), (du, keypoint)
    start = np.mean([k.u for k in found[:4]])
    end = np.mean([k.u for k in found[-4:]])
    moved = np.mean(shifts[-4:]) - np.mean(shifts[:4])
    assert end - start > moved / 2  # the keypoint follows the person, in frame pixels


def test_loses_the_person_on_a_blank_frame_and_finds_her_again() -> None:
    frames = [person_frame(0), person_frame(3), blank_frame(0), person_frame(6), person_frame(9)]
    with opened_model(min_confidence=0.3) as model:
        found = [model.detect(frame) for frame in frames]
    assert found[2] is None
    for index, du in ((0, 0), (1, 3), (3, 6), (4, 9)):
        assert found[index] is not None and in_photo_region(found[index], du), (index, found)


def test_a_mirrored_image_swaps_left_and_right() -> None:
    # A mirrored person facing the camera looks like a person whose sides are exchanged:
    # BlazePose labels sides by the body's appearance, so the labels swap with the image.
    # Each detection is a fresh model, so no tracking state carries across.
    def first(keypoint: str, *, mirror: bool) -> Keypoint:
        with opened_model(keypoint=keypoint, min_confidence=0.3) as model:
            found = model.detect(person_frame(mirror=mirror))
        assert found is not None, (keypoint, mirror)
        return found

    for side, other in (("right", "left"), ("left", "right")):
        shoulder = first(f"{side}_shoulder", mirror=False)
        swapped = first(f"{other}_shoulder", mirror=True)
        assert distance(mirrored(shoulder), (swapped.u, swapped.v)) < 20
    glove = mirrored(first("right_wrist", mirror=False))
    assert distance(glove, astuple(first("left_wrist", mirror=True))) < 30
    with opened_model(keypoint="right_wrist", min_confidence=0.3) as model:
        right_in_mirror = model.detect(person_frame(mirror=True))
    assert right_in_mirror is None or distance(glove, astuple(right_in_mirror)) > 60


def test_pixels_are_those_of_the_frame_it_was_given() -> None:
    # The same picture at half the size: the wrist is at half the coordinates (MediaPipe
    # works in 0..1 of the image; reachflow wants pixels of the original frame).
    full = person_frame()
    half_rgb = cv2.resize(full.rgb, (WIDTH // 2, HEIGHT // 2), interpolation=cv2.INTER_AREA)
    half = Frame(0.0, half_rgb, np.zeros((HEIGHT // 2, WIDTH // 2), np.uint16))
    with opened_model(keypoint="right_shoulder") as model:
        at_full = model.detect(full)
    with opened_model(keypoint="right_shoulder") as model:
        at_half = model.detect(half)
    assert at_full is not None and at_half is not None
    expected = ((at_full.u + 0.5) / 2 - 0.5, (at_full.v + 0.5) / 2 - 0.5)
    assert distance(expected, astuple(at_half)) < 6


def test_lifecycle_close_is_safe_and_detect_needs_open() -> None:
    model = make_model()
    model.close()  # before open: nothing to release
    with pytest.raises(RuntimeError, match="before open"):
        model.detect(blank_frame())
    model.open()
    model.open()  # a second open keeps the graph it has
    assert model.detect(blank_frame()) is None
    model.close()
    model.close()
    with pytest.raises(RuntimeError):
        model.detect(blank_frame())


def test_a_frame_that_is_not_rgb_is_a_component_error() -> None:
    grey = Frame(0.0, np.zeros((HEIGHT, WIDTH), np.uint8), np.zeros((HEIGHT, WIDTH), np.uint16))
    with opened_model() as model, pytest.raises(ComponentError, match=r"\(height, width, 3\)"):
        model.detect(grey)


def astuple(keypoint: Keypoint) -> tuple[float, float]:
    return keypoint.u, keypoint.v
