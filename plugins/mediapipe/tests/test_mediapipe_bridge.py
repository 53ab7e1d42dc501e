"""every_nth_frame: the model on one frame in N, the frames between bridged."""

from __future__ import annotations

import math

import pytest
from reachflow_mediapipe.bridge import Bridge

from reachflow.api import Keypoint

SIZE = (640, 480)


def test_one_frame_in_two_runs_the_model_and_the_other_continues_the_motion():
    bridge = Bridge(2)
    asked = []
    answers = {0: Keypoint(100, 200, 0.9), 2: Keypoint(110, 204, 0.8), 4: Keypoint(120, 208, 0.7)}
    got = {}
    for k in range(6):
        t = k / 30
        if bridge.wants_model():
            asked.append(k)
            bridge.observed(t, answers[k])
            got[k] = answers[k]
        else:
            got[k] = bridge.bridged(t, SIZE)
    assert asked == [0, 2, 4]
    assert got[1] == Keypoint(100, 200, 0.9)  # one answer: held, no velocity yet
    assert got[3].u == pytest.approx(115) and got[3].v == pytest.approx(206)
    assert got[3].confidence == 0.8
    assert got[5].u == pytest.approx(125) and got[5].v == pytest.approx(210)


def test_it_never_bridges_from_nothing_nor_outside_the_image():
    bridge = Bridge(3)
    assert bridge.wants_model()
    bridge.observed(0.0, None)
    assert bridge.wants_model()  # no answer: the next frame runs the model again
    bridge.observed(1 / 30, Keypoint(630, 10, 0.9))
    bridge.observed(2 / 30, Keypoint(638, 2, 0.9))
    # (what the model is asked is the caller's business; here it is told every frame)
    assert bridge.bridged(3 / 30, SIZE) is None  # heading out of the image: no keypoint


def test_every_one_is_the_full_model_on_every_frame():
    bridge = Bridge(1)
    for k in range(5):
        assert bridge.wants_model()
        bridge.observed(k / 30, Keypoint(1, 1, 1))


def test_the_real_model_on_one_frame_in_two_stays_near_the_full_model():
    pytest.importorskip("mediapipe")
    pytest.importorskip("skimage")
    from mediapipe_testing import opened_model
    from reachflow_mediapipe.testing import person_frame

    shifts = [round(12 * math.sin(2 * math.pi * i / 20)) for i in range(20)]
    frames = [person_frame(du, t=i / 30, seq=i) for i, du in enumerate(shifts)]
    with opened_model() as model:
        full = [model.detect(frame) for frame in frames]
    with opened_model(every_nth_frame=2) as model:
        calls = []
        real = model._model
        model._model = lambda frame: calls.append(frame.seq) or real(frame)
        halved = [model.detect(frame) for frame in frames]
    assert calls == list(range(0, 20, 2))  # the model saw half the frames
    assert all(k is not None for k in halved)
    errors = [math.hypot(a.u - b.u, a.v - b.v) for a, b in zip(halved, full, strict=True) if b]
    assert len(errors) >= 18
    assert sorted(errors)[len(errors) // 2] < 25  # the full model's own jitter is ~10 px
