"""Keypoint names a workcell may ask for, and the BlazePose landmark each one is.

reachflow names keypoints as COCO does (``right_wrist``, ``left_elbow`` …), so a workcell
can switch between ``mediapipe-pose`` and ``openpose`` without renaming its keypoint. The
17 COCO keypoints all exist among BlazePose's 33 landmarks; BlazePose adds three points
on each hand (pinky, index and thumb knuckles), offered under MediaPipe's own names
because a reach is made with the hand. Its face and foot extras are not offered: nothing
in a workcell tracks them. Indices are those of ``mediapipe.solutions.pose.PoseLandmark``
(checked against it in the tests).

"Right" and "left" are the person's own sides, as BlazePose labels them: a person facing
the camera has the right wrist on the image's left.
"""

from __future__ import annotations

BLAZEPOSE_LANDMARKS: dict[str, int] = {
    "nose": 0,
    "left_eye": 2,
    "right_eye": 5,
    "left_ear": 7,
    "right_ear": 8,
    "left_shoulder": 11,
    "right_shoulder": 12,
    "left_elbow": 13,
    "right_elbow": 14,
    "left_wrist": 15,
    "right_wrist": 16,
    "left_pinky": 17,
    "right_pinky": 18,
    "left_index": 19,
    "right_index": 20,
    "left_thumb": 21,
    "right_thumb": 22,
    "left_hip": 23,
    "right_hip": 24,
    "left_knee": 25,
    "right_knee": 26,
    "left_ankle": 27,
    "right_ankle": 28,
}
"""Keypoint name → index of the BlazePose landmark."""

KEYPOINT_NAMES: tuple[str, ...] = tuple(BLAZEPOSE_LANDMARKS)
DEFAULT_KEYPOINT = "right_wrist"
