"""A real photograph of a person as Kinect-sized frames, for tests and benchmarks.

The photograph is scikit-image's ``astronaut`` (Eileen Collins, NASA, public domain):
512 × 512 pixels, shipped inside the scikit-image wheel, so nothing is downloaded. She
faces the camera in an orange suit, half-body; her right forearm runs from the elbow
at the photo's left edge down to a purple glove at its bottom edge, and her left hand
is hidden behind a helmet she holds on the right of the photo.

:func:`person_frame` scales the photo to the 480 rows of a 640 × 480 frame and centres
it on a grey background; :data:`PLACEMENT` maps between photo and frame pixels, so a
test can state where a body part is in the photo and check the model's answer in the
frame. scikit-image is a test extra of this plugin (``pip install -e
'plugins/mediapipe[test]'``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from reachflow.api import Frame

FRAME_SIZE = (640, 480)
"""(width, height) of the frames made here: the Kinect v1's colour image."""
PHOTO_SIDE = 512
BACKGROUND_RGB = (128, 128, 128)


@dataclass(frozen=True)
class Placement:
    """Where the photo sits in a frame: a uniform scale, then an offset in pixels.

    Pixel centres are at integer coordinates on both sides (reachflow's convention), so
    photo pixel ``x`` covers ``[x - 0.5, x + 0.5]`` and lands at ``(x + 0.5) * scale - 0.5
    + offset_u``.
    """

    scale: float
    offset_u: float
    offset_v: float

    def to_frame(self, x: float, y: float) -> tuple[float, float]:
        return (
            (x + 0.5) * self.scale - 0.5 + self.offset_u,
            (y + 0.5) * self.scale - 0.5 + self.offset_v,
        )

    def to_photo(self, u: float, v: float) -> tuple[float, float]:
        return (
            (u + 0.5 - self.offset_u) / self.scale - 0.5,
            (v + 0.5 - self.offset_v) / self.scale - 0.5,
        )

    def shifted(self, du: int, dv: int) -> Placement:
        return Placement(self.scale, self.offset_u + du, self.offset_v + dv)


PLACEMENT = Placement(
    scale=FRAME_SIZE[1] / PHOTO_SIDE, offset_u=(FRAME_SIZE[0] - FRAME_SIZE[1]) / 2, offset_v=0.0
)
"""The photo scaled to the frame's height and centred: columns 80 to 559 of the frame."""


@cache
def person_photo() -> np.ndarray:
    """The astronaut photograph, RGB uint8 (512, 512, 3); read-only (it is cached)."""
    try:
        from skimage import data
    except ImportError as exc:
        raise ImportError(
            "the person photograph comes from scikit-image: "
            "pip install -e 'plugins/mediapipe[test]'"
        ) from exc
    photo = np.ascontiguousarray(data.astronaut()[..., :3], dtype=np.uint8)
    photo.setflags(write=False)
    return photo


@cache
def _scaled_photo() -> np.ndarray:
    import cv2

    side = round(PHOTO_SIDE * PLACEMENT.scale)
    scaled = cv2.resize(person_photo(), (side, side), interpolation=cv2.INTER_AREA)
    scaled.setflags(write=False)
    return scaled


def person_rgb(du: int = 0, dv: int = 0, *, mirror: bool = False) -> np.ndarray:
    """A 640 × 480 RGB image of the person, moved ``du`` pixels right and ``dv`` down
    from :data:`PLACEMENT` (what falls outside the frame is cut off); ``mirror`` flips
    the finished frame left to right."""
    width, height = FRAME_SIZE
    rgb = np.empty((height, width, 3), np.uint8)
    rgb[:] = BACKGROUND_RGB
    scaled = _scaled_photo()
    u0, v0 = round(PLACEMENT.offset_u) + du, round(PLACEMENT.offset_v) + dv
    side = scaled.shape[0]
    fu0, fv0 = max(u0, 0), max(v0, 0)
    fu1, fv1 = min(u0 + side, width), min(v0 + side, height)
    if fu1 > fu0 and fv1 > fv0:
        rgb[fv0:fv1, fu0:fu1] = scaled[fv0 - v0 : fv1 - v0, fu0 - u0 : fu1 - u0]
    return np.ascontiguousarray(rgb[:, ::-1]) if mirror else rgb


def person_frame(
    du: int = 0, dv: int = 0, *, t: float = 0.0, seq: int = 0, mirror: bool = False
) -> Frame:
    """:func:`person_rgb` as a :class:`Frame` with no depth readings (zeros)."""
    width, height = FRAME_SIZE
    return Frame(t, person_rgb(du, dv, mirror=mirror), np.zeros((height, width), np.uint16),
                 seq=seq)


def blank_frame(value: int = 0, *, t: float = 0.0, seq: int = 0) -> Frame:
    """A uniform 640 × 480 frame (no person in it)."""
    width, height = FRAME_SIZE
    return Frame(t, np.full((height, width, 3), value, np.uint8),
                 np.zeros((height, width), np.uint16), seq=seq)
