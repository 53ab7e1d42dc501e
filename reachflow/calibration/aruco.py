"""ArUco markers with OpenCV's ``aruco`` module: find them in a colour image, and the
marker's pose in the camera from its four corners.

The marker frame is OpenCV's: origin at the centre of the black square, x towards its
right edge, y towards its top edge, z out of the printed face. The detector refines the
corners to a fraction of a pixel (``CORNER_REFINE_SUBPIX``): a corner error of 0.1 px
moves a 15 cm marker at 1.5 m by about a millimetre sideways and 3 mm in depth, so the
refinement is what makes a millimetre frame possible at all. The pose comes from
``solvePnP`` with ``SOLVEPNP_IPPE_SQUARE``, the solver made for the four corners of one
square.

Pixel coordinates are reachflow's and OpenCV's alike: u right, v down, pixel (0, 0)'s
centre at (0, 0). The camera frame of a pose here is OpenCV's (x right, y down, z
along the optical axis); :data:`SENSOR_FROM_OPENCV` turns it into reachflow's sensor
frame (x forward, y left, z up).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from reachflow.calibration.rigid import RigidTransform
from reachflow.perception.projection import PinholeIntrinsics
from reachflow.workcell.errors import did_you_mean

DEFAULT_DICTIONARY = "4X4_50"
"""Few, large bits: found from farther away and with fewer false detections than the
bigger dictionaries, and 50 ids are more than a workcell needs."""

SENSOR_FROM_OPENCV = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
"""Turns OpenCV camera coordinates (x right, y down, z forward) into reachflow sensor
coordinates (x forward, y left, z up)."""


class MarkerError(Exception):
    """A marker cannot be looked for as asked (an unknown dictionary, an id it lacks)."""


@dataclass(frozen=True)
class Sighting:
    """One marker found in one image: its id and its four corners in pixels, in the
    order of the printed marker's top-left, top-right, bottom-right, bottom-left."""

    id: int
    corners: np.ndarray
    refined: bool = True
    """Whether the corners come from the four edge lines (:mod:`.corners`); False when
    an edge could not be measured and they are OpenCV's, a few tenths of a pixel off."""
    module_px: float = math.inf
    """Pixels one module spans across the marker's narrowest edge (foreshortened)."""

    def touches_border(self, width: int, height: int, margin_px: float = 2.0) -> bool:
        """Whether a corner lies within ``margin_px`` of the image edge, where the
        marker may be cut off and the corner refinement has no room."""
        u, v = self.corners[:, 0], self.corners[:, 1]
        return bool(
            (u < margin_px).any() or (v < margin_px).any()
            or (u > width - 1 - margin_px).any() or (v > height - 1 - margin_px).any()
        )


def dictionary_names() -> list[str]:
    """The predefined dictionaries by the names ``--dictionary`` takes (``4X4_50`` ...)."""
    import cv2

    return sorted(name[5:] for name in dir(cv2.aruco) if name.startswith("DICT_"))


@functools.cache
def _dictionary(name: str) -> Any:
    import cv2

    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, f"DICT_{name}"))


def marker_dictionary(name: str) -> Any:
    """OpenCV's predefined dictionary called ``name`` (``4X4_50``, ``DICT_4X4_50`` or
    ``4x4_50``)."""
    key = name.upper().removeprefix("DICT_")
    names = dictionary_names()
    if key not in names:
        raise MarkerError(
            f"--dictionary: no ArUco dictionary {name!r}{did_you_mean(key, names)} "
            f"(OpenCV has {', '.join(names)})"
        )
    return _dictionary(key)


def dictionary_size(name: str) -> int:
    """How many markers (ids 0 to size - 1) the dictionary holds."""
    return int(marker_dictionary(name).bytesList.shape[0])


@functools.cache
def _detector(name: str) -> Any:
    import cv2

    parameters = cv2.aruco.DetectorParameters()
    parameters.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    parameters.cornerRefinementMinAccuracy = 0.01
    parameters.cornerRefinementMaxIterations = 100
    return cv2.aruco.ArucoDetector(marker_dictionary(name), parameters)


def detect_markers(rgb: np.ndarray, dictionary: str = DEFAULT_DICTIONARY) -> list[Sighting]:
    """Every marker of ``dictionary`` in an RGB (or grey) image, in id order, its
    corners refined on its edges (:func:`reachflow.calibration.corners.refine_corners`)."""
    import cv2

    from reachflow.calibration.corners import modules_across, refine_corners

    name = dictionary.upper().removeprefix("DICT_")
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY) if rgb.ndim == 3 else rgb
    corners, ids, _ = _detector(name).detectMarkers(grey)
    if ids is None:
        return []
    modules = int(marker_dictionary(name).markerSize) + 2
    found = []
    for marker_id, detected in zip(ids.ravel(), corners, strict=True):
        rough = np.asarray(detected, dtype=float).reshape(4, 2)
        refined = refine_corners(grey, rough, modules)
        corners = rough if refined is None else refined
        found.append(Sighting(int(marker_id), corners, refined is not None,
                              min(modules_across(corners, modules))))
    return sorted(found, key=lambda s: s.id)


def markers_of_other_dictionaries(
    rgb: np.ndarray, but: str, candidates: tuple[str, ...] | None = None
) -> dict[str, list[int]]:
    """The markers of other common dictionaries in the image, by dictionary, for the
    advice "you printed a 6X6_250 marker": the family names, smallest dictionary each,
    since a marker of 4X4_50 is also one of 4X4_100 and up."""
    chosen = but.upper().removeprefix("DICT_")
    families = candidates or ("4X4_50", "5X5_50", "6X6_250", "7X7_50", "ARUCO_ORIGINAL",
                              "APRILTAG_36H11")
    found: dict[str, list[int]] = {}
    for name in families:
        if name.split("_")[0] == chosen.split("_")[0]:
            continue
        ids = sorted({s.id for s in detect_markers(rgb, name)})
        if ids:
            found[name] = ids
    return found


def marker_corners_3d(size_m: float) -> np.ndarray:
    """The black square's corners in the marker frame, in :class:`Sighting` order (the
    order ``SOLVEPNP_IPPE_SQUARE`` requires)."""
    h = size_m / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


def camera_matrix(k: PinholeIntrinsics) -> np.ndarray:
    return np.array([[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])


def solve_marker_pose(
    corners: np.ndarray, size_m: float, intrinsics: PinholeIntrinsics
) -> RigidTransform:
    """The marker's pose in the OpenCV camera frame from its four corners (pixels).

    Of the two poses a square seen from afar can have (IPPE's ambiguity), the one that
    reprojects better.
    """
    import cv2

    image_points = np.asarray(corners, dtype=np.float64).reshape(4, 1, 2)
    count, rvecs, tvecs, errors = cv2.solvePnPGeneric(
        marker_corners_3d(size_m).reshape(4, 1, 3),
        image_points,
        camera_matrix(intrinsics),
        None,
        flags=cv2.SOLVEPNP_IPPE_SQUARE,
    )
    if not count:
        raise MarkerError("solvePnP found no pose for the marker's corners")
    best = int(np.argmin(np.asarray(errors).ravel())) if errors is not None else 0
    rotation, _ = cv2.Rodrigues(rvecs[best])
    return RigidTransform(rotation, np.asarray(tvecs[best], dtype=float).ravel())


def project(
    pose: RigidTransform, points: np.ndarray, intrinsics: PinholeIntrinsics
) -> np.ndarray:
    """Pixels of marker-frame points seen by a camera with the marker at ``pose``
    (OpenCV camera frame)."""
    camera = pose.apply(points)
    k = intrinsics
    return np.column_stack(
        [k.fx * camera[:, 0] / camera[:, 2] + k.cx, k.fy * camera[:, 1] / camera[:, 2] + k.cy]
    )


def reprojection_px(
    pose: RigidTransform, corners: np.ndarray, size_m: float, intrinsics: PinholeIntrinsics
) -> np.ndarray:
    """Distance in pixels between each detected corner and where ``pose`` puts it."""
    predicted = project(pose, marker_corners_3d(size_m), intrinsics)
    return np.linalg.norm(predicted - np.asarray(corners, dtype=float), axis=1)


def in_sensor_frame(pose_opencv: RigidTransform) -> RigidTransform:
    """A pose in the OpenCV camera frame, expressed in reachflow's sensor frame."""
    return RigidTransform(
        SENSOR_FROM_OPENCV @ pose_opencv.rotation, SENSOR_FROM_OPENCV @ pose_opencv.translation
    )


def side_px(corners: np.ndarray) -> float:
    """The mean length of the marker's four sides in the image, pixels."""
    c = np.asarray(corners, dtype=float)
    return float(np.mean([math.dist(c[i], c[(i + 1) % 4]) for i in range(4)]))
