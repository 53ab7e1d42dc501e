"""Where the arm passes: clearance from the arm's surface to each key-area along a motion.

The thesis ties a conflict to the joint state a motion ends in (the critical map). Most
contacts that remain come from elsewhere: the arm is still in a slot it is leaving, or
its forearm sweeps past another station's slot on the way. So conflicts are found from
geometry: the arm's capsules (:class:`reachflow.arm_model.URArm`) at poses along the
straight joint-space line each segment of a motion follows, against each area.

An area is a vertical cylinder (:class:`reachflow.geometry.Area`); here it is taken as
the capsule around its axis (the same radius, rounded ends), slightly larger than the
cylinder, which errs towards seeing a conflict. Clearance is the distance between the
two surfaces: negative when they overlap.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from reachflow.arm_model import URArm
from reachflow.geometry import Area

SAMPLES_PER_RADIAN = 24
"""Poses per radian of the segment's largest joint move (about 2.4 cm of forearm each)."""
MIN_SAMPLES = 8


@dataclass(frozen=True)
class PathClearance:
    """Clearance to every area at poses along a joint-space path, in order."""

    fraction: np.ndarray
    """``(M,)`` where along the path each pose lies, 0 (start) to 1 (end)."""
    clearance: dict[str, np.ndarray]
    """Area name to ``(M,)`` metres from the arm's surface to the area (negative: inside)."""

    def closest(self, area: str, start: float = 0.0, end: float = 1.0) -> float:
        """The smallest clearance to ``area`` between two fractions of the path."""
        keep = (self.fraction >= start - 1e-9) & (self.fraction <= end + 1e-9)
        values = self.clearance[area][keep]
        return float(values.min()) if values.size else float("inf")

    def first_within(self, area: str, margin_m: float, start: float = 0.0) -> float | None:
        """The first fraction from ``start`` on where the arm comes within ``margin_m``."""
        hits = np.nonzero((self.fraction >= start - 1e-9) & (self.clearance[area] < margin_m))[0]
        return float(self.fraction[hits[0]]) if hits.size else None

    def last_within(self, area: str, margin_m: float) -> float | None:
        """The last fraction where the arm is within ``margin_m`` (None: never)."""
        hits = np.nonzero(self.clearance[area] < margin_m)[0]
        return float(self.fraction[hits[-1]]) if hits.size else None


class SweepModel:
    """Clearances of an arm to a workcell's areas at any pose or along any segment."""

    def __init__(self, arm: URArm, areas: Iterable[Area]) -> None:
        self._arm = arm
        self._areas = list(areas)
        self._names = [area.name for area in self._areas]
        self._bottom = np.array(
            [(a.center[0], a.center[1], a.center[2] - a.height) for a in self._areas]
        ).reshape(-1, 3)
        self._top = np.array(
            [(a.center[0], a.center[1], a.center[2] + a.height) for a in self._areas]
        ).reshape(-1, 3)
        self._area_radius = np.array([a.radius for a in self._areas])
        self._segments: dict[tuple[bytes, bytes], PathClearance] = {}

    @property
    def area_names(self) -> list[str]:
        return list(self._names)

    def clearance_at(self, joints: np.ndarray) -> dict[str, np.ndarray]:
        """Area name to ``(N,)`` clearance at each of ``joints`` (``(6,)`` or ``(N, 6)``)."""
        start, end = self._arm.capsule_points(joints)  # (N, K, 3)
        n, k = start.shape[:2]
        a = len(self._names)
        p0 = np.broadcast_to(start[:, :, None], (n, k, a, 3))
        p1 = np.broadcast_to(end[:, :, None], (n, k, a, 3))
        q0 = np.broadcast_to(self._bottom[None, None], (n, k, a, 3))
        q1 = np.broadcast_to(self._top[None, None], (n, k, a, 3))
        gap = segment_distance(p0, p1, q0, q1)
        gap = gap - self._arm.capsule_radius[None, :, None] - self._area_radius[None, None, :]
        nearest = gap.min(axis=1)  # (N, A)
        return {name: nearest[:, i] for i, name in enumerate(self._names)}

    def segment(
        self, start: Sequence[float], end: Sequence[float], *, cache: bool = True
    ) -> PathClearance:
        """Clearances along the straight joint-space line from ``start`` to ``end``
        (what the robot backends move along); cached per pair of poses with ``cache``."""
        q0, q1 = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
        key = (q0.tobytes(), q1.tobytes())
        cached = self._segments.get(key) if cache else None
        if cached is not None:
            return cached
        span = float(np.max(np.abs(q1 - q0))) if q0.size else 0.0
        count = max(MIN_SAMPLES, int(np.ceil(span * SAMPLES_PER_RADIAN)) + 1)
        fraction = np.linspace(0.0, 1.0, count)
        poses = q0[None, :] + fraction[:, None] * (q1 - q0)[None, :]
        result = PathClearance(fraction, self.clearance_at(poses))
        if cache:
            self._segments[key] = result
        return result

    def pose_areas(self, joints: Sequence[float], margin_m: float) -> dict[str, float]:
        """Areas the arm is within ``margin_m`` of at one pose, with their clearance."""
        at = self.clearance_at(np.asarray(joints, dtype=float))
        return {name: float(v[0]) for name, v in at.items() if v[0] < margin_m}


def segment_distance(
    p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray
) -> np.ndarray:
    """Closest distance between segments ``p0–p1`` and ``q0–q1`` (``(..., 3)`` arrays).

    The clamped closed form (Ericson, *Real-Time Collision Detection*, 5.1.9),
    vectorised; degenerate segments (points) are handled.
    """
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    f = np.einsum("...i,...i->...", d2, r)
    c = np.einsum("...i,...i->...", d1, r)
    b = np.einsum("...i,...i->...", d1, d2)
    eps = 1e-12
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        general = np.clip((b * f - c * e) / np.where(denom > eps, denom, 1), 0, 1)
        s = np.where(denom > eps, general, 0.0)
        s = np.where(a <= eps, 0.0, s)
        point_q = np.clip(-c / np.where(a > eps, a, 1), 0, 1)
        s = np.where((e <= eps) & (a > eps), point_q, s)
        t = np.where(e > eps, (b * s + f) / np.where(e > eps, e, 1), 0.0)
        # t outside [0, 1]: clamp it and recompute s for that end of q.
        t_clamped = np.clip(t, 0.0, 1.0)
        s_again = np.clip((t_clamped * b - c) / np.where(a > eps, a, 1), 0, 1)
        s_again = np.where(a > eps, s_again, 0.0)
        s = np.where((t < 0) | (t > 1), s_again, s)
        t = t_clamped
    closest_p = p0 + s[..., None] * d1
    closest_q = q0 + t[..., None] * d2
    return np.linalg.norm(closest_p - closest_q, axis=-1)


def auto_critical_map(
    model: SweepModel, joint_states: Mapping[str, Sequence[float]], margin_m: float
) -> dict[str, str]:
    """Each joint state whose pose brings the arm within ``margin_m`` of an area, mapped
    to the nearest such area (what ``critical_map: auto`` derives)."""
    mapped: dict[str, str] = {}
    for name, joints in joint_states.items():
        near = model.pose_areas(joints, margin_m)
        if near:
            mapped[name] = min(near, key=near.__getitem__)
    return mapped
