"""libfreenect's raw-disparity → millimetre conversion, for drivers that give raw depth.

A Kinect v1 measures an 11-bit disparity ("shift"), 2047 meaning no reading. For
``FREENECT_DEPTH_MM`` and ``FREENECT_DEPTH_REGISTERED`` libfreenect turns it into
millimetres with a table it builds from constants in the device's firmware
(``complete_tables`` in its ``registration.c``, a port of OpenNI's shift-to-depth)::

    fixed_ref_x = (raw - 4 * const_shift) / 4 - 0.375
    metric      = fixed_ref_x * reference_pixel_size
    mm          = trunc(10 * (metric * reference_distance
                              / (dcmos_emitter_dist - metric) + reference_distance))

(checked against the constants 4, 0.25, -0.375 and 10 in Debian's libfreenect 0.5.3
binary). fakenect, libfreenect's replay library, only plays 11-bit raw depth, so under
fakenect this plugin converts with the same formula and :data:`TYPICAL_KINECT_V1`, the
constants a Kinect v1 typically reports. A real device delivers millimetres itself, with
its own constants; this module is not used then.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

RAW_NO_READING = 2047
"""The 11-bit value libfreenect uses for "no reading" (``FREENECT_DEPTH_RAW_NO_VALUE``)."""
RAW_VALUES = 2048
MM_MAX = 10000
"""libfreenect's largest metric value (``FREENECT_DEPTH_MM_MAX_VALUE``): 10 m."""


@dataclass(frozen=True)
class DepthCalibration:
    """The firmware constants of libfreenect's table (``freenect_zero_plane_info``)."""

    const_shift: float = 200.0
    """Disparity offset (the device's "const shift"); 4 × this is the raw value of a
    point at the reference distance."""
    reference_distance_mm: float = 120.0
    """Zero-plane distance, mm (the IR camera's focal length in libfreenect's words)."""
    reference_pixel_size_mm: float = 0.1042
    """Size of one pixel on the zero plane, mm."""
    dcmos_emitter_dist_cm: float = 7.5
    """Distance between IR camera and IR projector, cm (the formula mixes cm and mm)."""


TYPICAL_KINECT_V1 = DepthCalibration()


@lru_cache(maxsize=8)
def _table(calibration: DepthCalibration) -> np.ndarray:
    raw = np.arange(RAW_VALUES, dtype=np.float64)
    fixed_ref_x = (raw - 4.0 * calibration.const_shift) / 4.0 - 0.375
    metric = fixed_ref_x * calibration.reference_pixel_size_mm
    denominator = calibration.dcmos_emitter_dist_cm - metric
    with np.errstate(divide="ignore", invalid="ignore"):
        mm = 10.0 * (
            metric * calibration.reference_distance_mm / denominator
            + calibration.reference_distance_mm
        )
    mm = np.trunc(mm)
    # Past the projector's distance the formula turns negative (raw > ~1084): no reading,
    # as is anything libfreenect itself would not register (>= 10 m) and the 2047 code.
    valid = (denominator > 0) & (mm > 0) & (mm < MM_MAX)
    valid[RAW_NO_READING] = False
    table = np.where(valid, mm, 0).astype(np.uint16)
    table.setflags(write=False)
    return table


def raw_to_mm_table(calibration: DepthCalibration = TYPICAL_KINECT_V1) -> np.ndarray:
    """The 2048-entry table, ``uint16`` millimetres, 0 = no reading (read-only)."""
    return _table(calibration)


def raw_to_mm(raw: np.ndarray, calibration: DepthCalibration = TYPICAL_KINECT_V1) -> np.ndarray:
    """11-bit raw depth (any shape) → ``uint16`` millimetres, 0 where there is no reading.

    Values above 2047 (bits a raw frame should not have) count as no reading.
    """
    raw = np.asarray(raw)
    index = np.where(raw < RAW_VALUES, raw, RAW_NO_READING).astype(np.intp)
    return _table(calibration)[index]


def mm_to_raw(
    depth_mm: np.ndarray, calibration: DepthCalibration = TYPICAL_KINECT_V1
) -> np.ndarray:
    """Millimetres → the raw value whose table entry is nearest (2047 for 0 / unreachable).

    The inverse a recording generator needs: ``raw_to_mm(mm_to_raw(d))`` differs from
    ``d`` by at most half the table's local step plus the 1 mm of truncation, about 2 mm
    at 0.8 m, 3 mm at 1.2 m and 15 mm at 3 m. Depths outside what the table reaches
    (nearer than about 0.32 m, farther than 10 m) become "no reading".
    """
    depth = np.asarray(depth_mm, dtype=np.float64)
    table = _table(calibration)
    valid_raw = np.flatnonzero(table)
    values = table[valid_raw].astype(np.float64)  # increasing with raw
    position = np.clip(np.searchsorted(values, depth), 1, len(values) - 1)
    lower, upper = values[position - 1], values[position]
    nearest = np.where(depth - lower <= upper - depth, position - 1, position)
    raw = valid_raw[nearest]
    reachable = (depth > 0) & (depth >= values[0] - 0.5) & (depth <= values[-1] + 0.5)
    return np.where(reachable, raw, RAW_NO_READING).astype(np.uint16)
