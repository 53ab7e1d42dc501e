"""From heatmaps and part affinity fields to people: the bottom-up parse of Cao et al.

Pure numpy/scipy, on maps of any size (the inference module hands it maps upsampled to
the resized input; tests hand it maps they drew). Coordinates are ``(x, y)`` = (column,
row) of that grid, pixel centres at integers.

1. **Parts.** Each part's heatmap is smoothed (Gaussian, ``sigma`` px); its local maxima
   (3x3) above ``peak_threshold`` are candidates, strongest first, each suppressing the
   weaker ones within ``nms_radius`` px (so a plateau counts once); they are refined to
   sub-pixel by a parabola through the neighbours. A candidate's
   score is the unsmoothed heatmap at its pixel, as in CMU's code.
2. **Limbs.** For each of the 19 limbs and every pair of candidates (a of the limb's
   first part, b of its second), the paper's line integral (eq. 10) is approximated by
   ``paf_samples`` points evenly spaced on the segment a→b: the mean dot product of the
   field with the segment's unit vector. A pair is a candidate connection when more
   than ``min_aligned_fraction`` of the samples have a dot product above
   ``paf_threshold`` and the mean, minus a penalty for limbs longer than half the map
   height, is positive. Connections are then picked greedily, best first, each
   candidate used at most once per limb (the paper's bipartite matching, eqs. 13-14).
3. **People.** Limbs are walked from the neck outwards; a connection extends the person
   that already holds one of its ends, joins two people that share no part, or starts a
   new one. The last two limbs (shoulder → ear) are redundant links: they may complete
   or join people but never start one. People with fewer than ``min_parts`` parts, or
   whose score per part is below ``min_mean_score``, are dropped.

A person's score is the sum of its parts' scores and its connections' scores, so it
grows with both confidence and the number of visible parts. :func:`pick_person` tracks
the person with the highest score: at a workbench the operator is near the sensor and
seen whole, while a passer-by behind is smaller, partly hidden and scores lower.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

PARTS = (
    "nose",
    "neck",
    "right_shoulder",
    "right_elbow",
    "right_wrist",
    "left_shoulder",
    "left_elbow",
    "left_wrist",
    "right_hip",
    "right_knee",
    "right_ankle",
    "left_hip",
    "left_knee",
    "left_ankle",
    "right_eye",
    "left_eye",
    "right_ear",
    "left_ear",
)
"""COCO-18 as OpenPose orders it (``right`` is the person's right); heatmap 18 is background."""

PART_INDEX = {name: index for index, name in enumerate(PARTS)}


class Limb(NamedTuple):
    """A connection between two parts and the PAF channels of its (x, y) field."""

    part_a: int
    part_b: int
    paf_x: int
    paf_y: int


LIMBS = (
    Limb(1, 2, 12, 13),  # neck → right shoulder
    Limb(1, 5, 20, 21),  # neck → left shoulder
    Limb(2, 3, 14, 15),  # right shoulder → right elbow
    Limb(3, 4, 16, 17),  # right elbow → right wrist
    Limb(5, 6, 22, 23),  # left shoulder → left elbow
    Limb(6, 7, 24, 25),  # left elbow → left wrist
    Limb(1, 8, 0, 1),  # neck → right hip
    Limb(8, 9, 2, 3),  # right hip → right knee
    Limb(9, 10, 4, 5),  # right knee → right ankle
    Limb(1, 11, 6, 7),  # neck → left hip
    Limb(11, 12, 8, 9),  # left hip → left knee
    Limb(12, 13, 10, 11),  # left knee → left ankle
    Limb(1, 0, 28, 29),  # neck → nose
    Limb(0, 14, 30, 31),  # nose → right eye
    Limb(14, 16, 34, 35),  # right eye → right ear
    Limb(0, 15, 32, 33),  # nose → left eye
    Limb(15, 17, 36, 37),  # left eye → left ear
    Limb(2, 16, 18, 19),  # right shoulder → right ear (redundant)
    Limb(5, 17, 26, 27),  # left shoulder → left ear (redundant)
)
"""CMU's COCO pairs and their PAF channels (POSE_COCO_PAIRS / POSE_COCO_MAP_IDX - 19)."""

REDUNDANT_LIMBS = 2
"""The last limbs of :data:`LIMBS` that never start a person."""


@dataclass(frozen=True)
class DecodeSettings:
    """Thresholds of the parse; the defaults are CMU's demo values where it has them."""

    peak_threshold: float = 0.1
    sigma: float = 3.0
    """Gaussian smoothing of heatmaps before peak finding, grid pixels (0: none)."""
    nms_radius: int = 3
    """Of local maxima closer than this (px, in x and in y), only the strongest is kept."""
    max_peaks: int = 32
    """Strongest candidates kept per part, bounding the work on noisy maps."""
    paf_samples: int = 10
    paf_threshold: float = 0.05
    min_aligned_fraction: float = 0.8
    min_parts: int = 4
    min_mean_score: float = 0.4


DEFAULT_SETTINGS = DecodeSettings()


class Peak(NamedTuple):
    """A part candidate: position on the grid and heatmap score."""

    x: float
    y: float
    score: float


@dataclass(frozen=True)
class Person:
    """One assembled person: a peak (or None) per COCO-18 part, and the total score."""

    parts: tuple[Peak | None, ...]
    score: float

    @property
    def part_count(self) -> int:
        return sum(part is not None for part in self.parts)

    def part(self, name_or_index: str | int) -> Peak | None:
        index = PART_INDEX[name_or_index] if isinstance(name_or_index, str) else name_or_index
        return self.parts[index]

    def mapped(self, to: Callable[[float, float], tuple[float, float]]) -> Person:
        """The same person with every part moved by ``to(x, y) -> (x', y')``."""
        moved = tuple(
            None if p is None else Peak(*to(p.x, p.y), p.score) for p in self.parts
        )
        return replace(self, parts=moved)


def find_peaks(heatmap: np.ndarray, settings: DecodeSettings = DEFAULT_SETTINGS) -> list[Peak]:
    """Candidates of one part, strongest first (step 1 of the module docstring)."""
    from scipy.ndimage import gaussian_filter, maximum_filter

    raw = np.asarray(heatmap, dtype=np.float32)
    smooth = gaussian_filter(raw, settings.sigma) if settings.sigma > 0 else raw
    local_max = smooth >= maximum_filter(smooth, size=3, mode="constant", cval=-np.inf)
    rows, cols = np.nonzero(local_max & (smooth > settings.peak_threshold))
    if rows.size == 0:
        return []
    scores = raw[rows, cols]
    order = np.argsort(-scores, kind="stable")
    kept: list[tuple[int, int]] = []
    peaks: list[Peak] = []
    for i in order:
        r, c = int(rows[i]), int(cols[i])
        if any(
            abs(r - kr) <= settings.nms_radius and abs(c - kc) <= settings.nms_radius
            for kr, kc in kept
        ):
            continue  # within nms_radius of a stronger peak (or a plateau seen twice)
        kept.append((r, c))
        x, y = _refine(smooth, r, c)
        peaks.append(Peak(x, y, float(scores[i])))
        if len(peaks) == settings.max_peaks:
            break
    return peaks


def _refine(smooth: np.ndarray, r: int, c: int) -> tuple[float, float]:
    """Sub-pixel (x, y) of the maximum at row ``r``, column ``c`` (edges stay put)."""
    height, width = smooth.shape
    dx = dy = 0.0
    if 0 < c < width - 1:
        dx = _parabola_offset(smooth[r, c - 1], smooth[r, c], smooth[r, c + 1])
    if 0 < r < height - 1:
        dy = _parabola_offset(smooth[r - 1, c], smooth[r, c], smooth[r + 1, c])
    return c + dx, r + dy


def _parabola_offset(left: float, centre: float, right: float) -> float:
    """Sub-pixel position of the vertex of the parabola through three samples."""
    curvature = left - 2.0 * centre + right
    if curvature >= 0.0:
        return 0.0
    return float(np.clip(0.5 * (left - right) / curvature, -0.5, 0.5))


@dataclass
class _Candidate:
    """A person while being assembled: a global peak id per part (-1 = none)."""

    ids: np.ndarray
    score: float
    alive: bool = field(default=True)


def score_limb(
    starts: list[Peak],
    ends: list[Peak],
    paf_x: np.ndarray,
    paf_y: np.ndarray,
    settings: DecodeSettings = DEFAULT_SETTINGS,
) -> list[tuple[int, int, float]]:
    """Greedy connections ``(start index, end index, score)`` for one limb, best first."""
    if not starts or not ends:
        return []
    height, width = paf_x.shape
    a = np.array([(p.x, p.y) for p in starts], dtype=np.float64)[:, None, :]
    b = np.array([(p.x, p.y) for p in ends], dtype=np.float64)[None, :, :]
    delta = b - a  # (na, nb, 2)
    length = np.linalg.norm(delta, axis=-1)
    unit = delta / np.maximum(length, 1e-9)[..., None]
    steps = np.linspace(0.0, 1.0, settings.paf_samples)
    points = a[:, :, None, :] + steps[None, None, :, None] * delta[:, :, None, :]
    cols = np.clip(np.rint(points[..., 0]).astype(np.intp), 0, width - 1)
    rows = np.clip(np.rint(points[..., 1]).astype(np.intp), 0, height - 1)
    dots = paf_x[rows, cols] * unit[..., None, 0] + paf_y[rows, cols] * unit[..., None, 1]
    with np.errstate(divide="ignore"):
        prior = np.minimum(0.5 * height / length - 1.0, 0.0)
    score = dots.mean(axis=-1) + prior
    aligned = (dots > settings.paf_threshold).mean(axis=-1) > settings.min_aligned_fraction
    ok = aligned & (score > 0.0) & (length > 1e-9)
    pairs = sorted(
        ((float(score[i, j]), i, j) for i, j in zip(*np.nonzero(ok), strict=True)),
        key=lambda item: -item[0],
    )
    used_a: set[int] = set()
    used_b: set[int] = set()
    chosen: list[tuple[int, int, float]] = []
    for s, i, j in pairs:
        if i in used_a or j in used_b:
            continue
        used_a.add(i)
        used_b.add(j)
        chosen.append((int(i), int(j), s))
        if len(chosen) == min(len(starts), len(ends)):
            break
    return chosen


def decode_people(
    heatmaps: np.ndarray, pafs: np.ndarray, settings: DecodeSettings = DEFAULT_SETTINGS
) -> list[Person]:
    """People in ``heatmaps`` (18 or 19, H, W) and ``pafs`` (38, H, W), best first."""
    heatmaps = np.asarray(heatmaps, dtype=np.float32)
    pafs = np.asarray(pafs, dtype=np.float32)
    if heatmaps.ndim != 3 or heatmaps.shape[0] < len(PARTS):
        raise ValueError(f"heatmaps must be (18 or 19, H, W), got {heatmaps.shape}")
    if pafs.shape != (2 * len(LIMBS), *heatmaps.shape[1:]):
        raise ValueError(f"pafs must be (38, H, W) like the heatmaps, got {pafs.shape}")
    candidates = [find_peaks(heatmaps[part], settings) for part in range(len(PARTS))]
    # Global ids, so a person is an array of ids and a peak belongs to one person.
    first_id = np.cumsum([0] + [len(c) for c in candidates])
    peak_score = np.array([p.score for c in candidates for p in c], dtype=np.float64)

    people: list[_Candidate] = []
    for k, limb in enumerate(LIMBS):
        connections = score_limb(
            candidates[limb.part_a], candidates[limb.part_b], pafs[limb.paf_x],
            pafs[limb.paf_y], settings,
        )
        for i, j, s in connections:
            id_a, id_b = first_id[limb.part_a] + i, first_id[limb.part_b] + j
            holders = [
                p for p in people
                if p.alive and (p.ids[limb.part_a] == id_a or p.ids[limb.part_b] == id_b)
            ]
            if len(holders) == 1:
                _extend(holders[0], limb, id_a, id_b, s, peak_score)
            elif len(holders) == 2:
                _join(holders[0], holders[1], s)
            elif not holders and k < len(LIMBS) - REDUNDANT_LIMBS:
                ids = np.full(len(PARTS), -1, dtype=np.intp)
                ids[limb.part_a], ids[limb.part_b] = id_a, id_b
                people.append(_Candidate(ids, peak_score[id_a] + peak_score[id_b] + s))

    peaks = [p for c in candidates for p in c]
    found: list[Person] = []
    for p in people:
        count = int((p.ids >= 0).sum())
        if not p.alive or count < settings.min_parts or p.score / count < settings.min_mean_score:
            continue
        parts = tuple(peaks[i] if i >= 0 else None for i in p.ids)
        found.append(Person(parts, float(p.score)))
    found.sort(key=lambda person: (-person.score, -person.part_count))
    return found


def _extend(
    person: _Candidate, limb: Limb, id_a: int, id_b: int, score: float, peak_score: np.ndarray
) -> None:
    """Add the connection's missing end to the one person that holds the other end."""
    ends = ((limb.part_a, id_a), (limb.part_b, id_b))
    if any(person.ids[part] >= 0 and person.ids[part] != peak_id for part, peak_id in ends):
        return  # the person has another candidate for one of the parts: not theirs
    missing = [(part, peak_id) for part, peak_id in ends if person.ids[part] < 0]
    for part, peak_id in missing:
        person.ids[part] = peak_id
        person.score += peak_score[peak_id]
    if missing:
        person.score += score


def _join(first: _Candidate, second: _Candidate, score: float) -> None:
    """One end in each of two people: they are one person, unless they share a part."""
    if np.any((first.ids >= 0) & (second.ids >= 0)):
        return
    first.ids = np.where(first.ids >= 0, first.ids, second.ids)
    first.score += second.score + score
    second.alive = False


def pick_person(people: list[Person]) -> Person | None:
    """The person to track: highest score, then most parts (module docstring)."""
    if not people:
        return None
    return max(people, key=lambda person: (person.score, person.part_count))
