"""Reading the human-assembly recordings, and the cleaning both of its tools share.

The data (``../shared/data/human-assembly``, MIT, Intelligent Control Lab) are 20 trials
of two people assembling LEGO objects, seen by a RealSense D415 with OpenPose: one row per
frame, 18 columns (left/right wrist, elbow, shoulder x y z), metres, camera frame, no
timestamps. ``tools/sensor_noise_fit.py`` measures the sensor's noise from them and
``tools/human_assembly_eval.py`` builds evaluation sets; both read the files and find the
gross errors the same way, through this module.

Camera frame: the optical frame of the camera (x right in the image, y down, z along the
optical axis = depth). The camera faces the seated operator across the table: the wrists
are nearer to it than the shoulders, and the left wrist appears at positive x.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FRAME_RATE_HZ = 30.0
"""Frame rate the rows are taken to have; the files do not say. ``sensor_noise_fit.py``
estimates it from the reaches (minimum-jerk durations against human reaching norms) and
docs/sensor-noise.md gives the method and its uncertainty: 30 Hz, the D415's usual
colour/depth rate, is inside the estimate's range."""

JOINTS = {
    "left_wrist": 0,
    "right_wrist": 3,
    "left_elbow": 6,
    "right_elbow": 9,
    "left_shoulder": 12,
    "right_shoulder": 15,
}
"""Joint name -> first of its three columns (x, y, z) in a row."""

BROKEN = {("right", 3, 2, 2)}
"""(side, task, human, trial) whose arm the pose model never found: in Task3/Human2/trial2
the right shoulder is (0, 0, 0) in every row and the right elbow sits 25 cm from the
camera, in front of the table. Its right wrist is left out of every figure."""

JUMP_M = 0.05
"""Two consecutive samples further apart than this cannot both be the wrist. At 30 Hz it
is 1.5 m/s, the top of table-top reaching speeds, and 10 times the median step; 0.1 % of
the clean operator's steps are longer (0.4 % longer than 3 cm)."""

DRIFT_M_PER_FRAME = 0.002
"""6 cm/s at 30 Hz: how far the hand may be taken to have moved per frame set aside.
It is slow because the pose model errs while the hand works in one place (presumably
partly hidden); a fast reach moves in steps below :data:`JUMP_M`, needing no drift."""

LINK_MAX_FRAMES = 45
"""Samples further apart than this (1.5 s at 30 Hz) are never linked by drift."""

RELOCATION_COST = 15
"""What a jump the track keeps costs, in samples: a piece of track bounded by two jumps
is set aside when it is shorter than twice this (1 s at 30 Hz) and the track on both
sides of it joins up, and kept (two jumps: a real move there and back) when longer."""


@dataclass(frozen=True)
class Trial:
    """One recording: ``data`` holds its rows (frames x 18 columns, NaN where lost)."""

    task: int
    human: int
    trial: int
    data: np.ndarray

    @property
    def name(self) -> str:
        return f"Task{self.task}/Human{self.human}/trial{self.trial}"

    @property
    def frames(self) -> int:
        return len(self.data)

    def joint(self, name: str) -> np.ndarray:
        """(frames, 3) positions of one joint, camera frame, metres."""
        first = JOINTS[name]
        return self.data[:, first : first + 3]

    def wrist(self, side: str) -> np.ndarray:
        return self.joint(f"{side}_wrist")

    def usable(self, side: str) -> bool:
        return (side, self.task, self.human, self.trial) not in BROKEN


_NAME = re.compile(r"Task(\d+)/Human(\d+)/trial(\d+)\.txt$")


def load_trials(folder: Path, humans: tuple[int, ...] | None = None) -> list[Trial]:
    """Every ``TaskN/HumanM/trialK.txt`` under ``folder``, sorted by task, human, trial.

    :raises FileNotFoundError: no trial file under ``folder``.
    """
    trials = []
    for path in folder.glob("Task*/Human*/trial*.txt"):
        match = _NAME.search(path.as_posix())
        if match is None:
            continue
        task, human, trial = (int(g) for g in match.groups())
        if humans is not None and human not in humans:
            continue
        data = np.loadtxt(path, dtype=float, ndmin=2)
        if data.shape[1] != 18:
            raise ValueError(f"{path}: {data.shape[1]} columns, expected 18")
        trials.append(Trial(task, human, trial, data))
    if not trials:
        raise FileNotFoundError(f"no TaskN/HumanM/trialK.txt under {folder}")
    return sorted(trials, key=lambda t: (t.task, t.human, t.trial))


def valid(points: np.ndarray) -> np.ndarray:
    """True where a sample has all three coordinates."""
    return ~np.isnan(points).any(axis=1)


def gross_errors(
    points: np.ndarray,
    jump_m: float = JUMP_M,
    drift_m_per_frame: float = DRIFT_M_PER_FRAME,
    max_frames: int = LINK_MAX_FRAMES,
    relocation_cost: int = RELOCATION_COST,
) -> np.ndarray:
    """True for samples that are no part of the wrist's track.

    The pose model's gross errors look like this: the wrist keypoint lands on the
    background (its depth jumps by tens of centimetres), on another body part or on a
    fixed spot of the scene, for one frame or for a second, and it flickers back and
    forth. A threshold on single steps cannot tell which side of a jump is the wrist;
    which side the track goes on with can.

    Two valid samples ``g`` frames apart (``g <= max_frames``) *link* when they are at
    most ``jump_m + drift_m_per_frame · (g - 1)`` apart: the hand can have gone from one
    to the other while the samples between were wrong. Any two samples may also be
    joined by a *jump* (the hand really moved faster than a step allows), at a cost of
    ``relocation_cost`` samples. The track is the chain of samples that keeps the most
    samples less the cost of its jumps (dynamic programming, O(frames · max_frames));
    every valid sample off it is a gross error. So a wrong piece between two jumps is
    set aside when the track around it joins up and it is shorter than two jumps' cost;
    a real move that jumps once is kept. Ties go to the earlier sample: deterministic.
    """
    index = np.flatnonzero(valid(points))
    mask = np.zeros(len(points), dtype=bool)
    if len(index) < 2:
        return mask
    p = points[index]
    n = len(index)
    score = np.ones(n, dtype=int)
    previous = np.full(n, -1)
    best_arg = 0  # the earlier sample with the best score: where a jump comes from
    near_from = 0
    for j in range(1, n):
        if score[j - 1] > score[best_arg]:
            best_arg = j - 1
        score[j], previous[j] = score[best_arg] + 1 - relocation_cost, best_arg
        while index[j] - index[near_from] > max_frames:
            near_from += 1
        near = np.arange(near_from, j)
        gaps = index[j] - index[near]
        reach = jump_m + drift_m_per_frame * (gaps - 1)
        linked = near[np.linalg.norm(p[near] - p[j], axis=1) <= reach]
        if len(linked):
            k = int(linked[np.argmax(score[linked])])
            if score[k] + 1 > score[j]:
                score[j], previous[j] = score[k] + 1, k
        if score[j] < 1:  # starting afresh here beats any chain that leads here
            score[j], previous[j] = 1, -1
    kept = np.zeros(n, dtype=bool)
    j = int(np.argmax(score))
    while j >= 0:
        kept[j] = True
        j = int(previous[j])
    mask[index[~kept]] = True
    return mask


def moving_average(points: np.ndarray, frames: int) -> np.ndarray:
    """Centred mean over ``frames`` samples (odd), ignoring lost ones; NaN where fewer than
    half of the window is valid (a position made up from one or two samples is no mean)."""
    ok = valid(points)
    filled = np.where(ok[:, None], points, 0.0)
    kernel = np.ones(frames)
    total = np.stack([np.convolve(filled[:, k], kernel, "same") for k in range(3)], axis=1)
    count = np.convolve(ok.astype(float), kernel, "same")
    out = total / np.maximum(count, 1.0)[:, None]
    out[count < frames / 2] = np.nan
    return out


def still_runs(
    points: np.ndarray,
    smooth_frames: int,
    span_frames: int,
    still_m_per_frame: float,
    min_frames: int,
) -> list[tuple[int, int]]:
    """(first, last) frames of every spell at least ``min_frames`` long in which the
    wrist is still: its speed, from positions averaged over ``smooth_frames`` and taken
    ``span_frames`` apart (centred), stays below ``still_m_per_frame``.

    Averaging first matters: 2-3 mm of jitter per axis makes the frame-to-frame speed of
    a still wrist several millimetres per frame, as much as a slow reach's.
    """
    smooth = moving_average(points, smooth_frames | 1)
    half = max(1, span_frames // 2)
    speed = np.full(len(points), np.inf)
    step = np.linalg.norm(smooth[2 * half :] - smooth[: -2 * half], axis=1) / (2 * half)
    speed[half:-half] = np.where(np.isnan(step), np.inf, step)
    still = np.r_[0, (speed < still_m_per_frame).astype(int), 0]
    edges = np.flatnonzero(np.diff(still))
    return [
        (int(a), int(b - 1))
        for a, b in zip(edges[::2], edges[1::2], strict=True)
        if b - a >= min_frames
    ]
