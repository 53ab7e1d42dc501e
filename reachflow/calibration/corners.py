"""A marker's corners to a few hundredths of a pixel, from its four straight edges.

OpenCV's corner refinements each leave a bias of a few tenths of a pixel on a blurred
square (measured on rendered markers: ``SUBPIX`` pulls the corners about 0.3 px towards
the inside, ``CONTOUR`` up to 0.8 px, ``APRILTAG`` shifts all of them by half a pixel).
A third of a pixel on a 15 cm marker at 1.5 m is 1 % of its apparent size, so the
distance comes out 15 mm long: three times the frame's error budget, and no averaging
over frames removes a bias.

An edge is better measured than a corner: perspective keeps the black square's sides
straight, blur is symmetric across a straight edge, so the point where the intensity
crosses halfway from black to white is on the true edge. Along the middle of each side
(away from the corners, where the two edges' blur mixes) the crossing is found on short
profiles across the edge; a line is fitted to those points, and each corner is where two
neighbouring lines meet. Dozens of profiles per side also average the sensor noise down.
"""

from __future__ import annotations

import numpy as np

ALONG = (0.15, 0.85)
"""The part of each side that is sampled: its middle 70 %, clear of the corners' blur."""
ACROSS_MODULES = 0.7
"""Profiles reach this far to each side of the edge, in marker modules: inside the
one-module black border on one side and the one-module quiet zone on the other."""


def refine_corners(grey: np.ndarray, corners: np.ndarray, modules: int) -> np.ndarray | None:
    """The corners (4×2, the order given) moved onto the intersections of the four edge
    lines, or None when an edge cannot be measured (too small, cut off, no contrast).

    ``modules`` is the marker's width in modules, black border included (6 for 4X4).
    """
    import cv2

    c = np.asarray(corners, dtype=np.float64).reshape(4, 2)
    image = np.asarray(grey, dtype=np.float32)
    lines = []
    for i, module in enumerate(modules_across(c, modules)):
        start, end = c[i], c[(i + 1) % 4]
        length = float(np.linalg.norm(end - start))
        reach = ACROSS_MODULES * module
        if length < 8.0 or reach < 1.5:
            return None
        along = (end - start) / length
        normal = _outward(c, i)
        ts = np.linspace(ALONG[0], ALONG[1], max(8, int(length * (ALONG[1] - ALONG[0]))))
        offsets = np.arange(-reach, reach + 1e-9, 0.25)
        points = start + np.outer(ts * length, along)
        grid = points[:, None, :] + offsets[None, :, None] * normal
        profiles = cv2.remap(
            image,
            grid[:, :, 0].astype(np.float32),
            grid[:, :, 1].astype(np.float32),
            interpolation=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=float("nan"),
        )
        edge = [_crossing(profile, offsets) for profile in profiles]
        found = [(p + e * normal) for p, e in zip(points, edge, strict=True) if e is not None]
        if len(found) < max(5, len(points) // 2):
            return None
        lines.append(_fit_line(np.asarray(found)))
    refined = np.array([_intersect(lines[(i - 1) % 4], lines[i]) for i in range(4)])
    if not np.isfinite(refined).all() or np.abs(refined - c).max() > 2.0:
        return None  # the lines disagree with the detection: trust neither
    return refined


def modules_across(corners: np.ndarray, modules: int) -> list[float]:
    """How many pixels one module spans across each edge (edge i runs from corner i to
    i + 1): the marker's width across that edge over its modules. Perspective
    foreshortens it differently from the edge's own length; at a grazing view it is
    what runs out first."""
    c = np.asarray(corners, dtype=np.float64).reshape(4, 2)
    widths = []
    for i in range(4):
        opposite = (c[(i + 2) % 4] + c[(i + 3) % 4]) / 2.0
        widths.append(float(np.dot(c[i] - opposite, _outward(c, i))) / modules)
    return widths


def _outward(c: np.ndarray, i: int) -> np.ndarray:
    """The unit normal of edge i pointing out of the marker (from black to white)."""
    along = c[(i + 1) % 4] - c[i]
    normal = np.array([-along[1], along[0]]) / np.linalg.norm(along)
    middle = (c[i] + c[(i + 1) % 4]) / 2.0
    return normal if np.dot(normal, middle - c.mean(axis=0)) >= 0.0 else -normal


def _crossing(profile: np.ndarray, offsets: np.ndarray) -> float | None:
    """Where ``profile`` (dark to bright along ``offsets``) crosses halfway between its
    dark end and its bright end; None without a clear step."""
    if not np.isfinite(profile).all():
        return None
    quarter = max(2, len(profile) // 4)
    dark, bright = float(profile[:quarter].mean()), float(profile[-quarter:].mean())
    if bright - dark < 20.0:
        return None
    half = (dark + bright) / 2.0
    above = np.nonzero(profile >= half)[0]
    if not len(above) or above[0] == 0:
        return None
    j = int(above[0])
    a, b = float(profile[j - 1]), float(profile[j])
    return float(offsets[j - 1] + (half - a) / (b - a) * (offsets[j] - offsets[j - 1]))


def _fit_line(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(a point on it, its direction): the total-least-squares line through ``points``."""
    mean = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - mean)
    return mean, vt[0]


def _intersect(
    a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]
) -> np.ndarray:
    (pa, da), (pb, db) = a, b
    matrix = np.column_stack([da, -db])
    if abs(np.linalg.det(matrix)) < 1e-9:
        return np.array([np.nan, np.nan])
    s, _ = np.linalg.solve(matrix, pb - pa)
    return pa + s * da
