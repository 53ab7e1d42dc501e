"""ROS image messages → the arrays a :class:`~reachflow.perception.frames.Frame` holds.

Colour becomes RGB ``uint8`` (H, W, 3); depth becomes ``uint16`` millimetres with 0 where
the sensor had no reading. Works on deserialised ``sensor_msgs/Image`` and
``sensor_msgs/CompressedImage`` messages (any object with their fields), so it does not
care whether they came from a ROS 1 or a ROS 2 bag.

Raw images honour ``step`` (rows padded past ``width × bytes per pixel``) and
``is_bigendian`` (16- and 32-bit pixels written by a big-endian machine). Compressed
depth is either a 16-bit PNG (``png``, ``16UC1; png compressed``) or ROS's
``compressedDepth`` format (a 12-byte header, then a PNG: of millimetres for ``16UC1``,
of quantised inverse depth for ``32FC1``); its RVL variant is refused by name.

Every problem raises :class:`ImageError`; the bag reader adds the topic to the message.
OpenCV is imported on first use.
"""

from __future__ import annotations

import re
import struct
from types import ModuleType
from typing import Any

import numpy as np

from reachflow.api import depth_mm_from_metres

BAYER_PATTERNS = ("rggb", "bggr", "gbrg", "grbg")
COLOR_ENCODINGS = (
    "rgb8",
    "bgr8",
    "rgba8",
    "bgra8",
    "mono8",
    "mono16",
    *(f"bayer_{p}8" for p in BAYER_PATTERNS),
    *(f"bayer_{p}16" for p in BAYER_PATTERNS),
)
"""``sensor_msgs/Image`` encodings accepted for colour."""
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
"""``sensor_msgs/Image`` encodings accepted for depth: 16-bit mm, or float metres."""
COMPRESSED_COLOR_FORMATS = ("jpeg", "png")
COMPRESSED_DEPTH_FORMATS = (
    "png (16-bit)",
    "16UC1; compressedDepth png",
    "32FC1; compressedDepth png",
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
JPEG_MAGIC = b"\xff\xd8"
COMPRESSED_DEPTH_HEADER = struct.Struct("<iff")
"""compressed_depth_image_transport's ConfigHeader: format, depthParam[2] (quantisation)."""

# OpenCV names a Bayer pattern after the second row's second and third pixels, so ROS's
# rggb (R G / G B) is OpenCV's "BG". These legacy codes mean the same in OpenCV 4 and 5.
_BAYER_CODES = {
    "rggb": "COLOR_BayerBG2RGB",
    "bggr": "COLOR_BayerRG2RGB",
    "gbrg": "COLOR_BayerGR2RGB",
    "grbg": "COLOR_BayerGB2RGB",
}

_CHANNELS = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1, "mono16": 1}


class ImageError(ValueError):
    """An image message cannot be turned into a frame; the message says why."""


# --------------------------------------------------------------------------- raw images


def color_from_image(msg: Any) -> np.ndarray:
    """A ``sensor_msgs/Image`` of any of :data:`COLOR_ENCODINGS` as RGB ``uint8``."""
    encoding = str(msg.encoding)
    name = encoding.lower()
    if name.startswith("bayer_") and name[6:10] in BAYER_PATTERNS and name[10:] in ("8", "16"):
        dtype = np.uint8 if name.endswith("8") else np.uint16
        mosaic = pixels(msg, 1, dtype)[:, :, 0]
        rgb = _cv2().cvtColor(mosaic, getattr(_cv2(), _BAYER_CODES[name[6:10]]))
        return _to_8bit(rgb)
    if name not in _CHANNELS:
        raise _unsupported("colour", encoding, COLOR_ENCODINGS)
    data = pixels(msg, _CHANNELS[name], np.uint16 if name == "mono16" else np.uint8)
    if name in ("rgb8", "rgba8"):
        rgb = data[:, :, :3]
    elif name in ("bgr8", "bgra8"):
        rgb = data[:, :, 2::-1]
    else:
        rgb = np.repeat(_to_8bit(data), 3, axis=2)
    return np.ascontiguousarray(rgb)


def depth_from_image(msg: Any) -> np.ndarray:
    """A ``sensor_msgs/Image`` of any of :data:`DEPTH_ENCODINGS` as ``uint16`` millimetres."""
    encoding = str(msg.encoding)
    name = encoding.upper()
    if name in ("16UC1", "MONO16"):
        return np.ascontiguousarray(pixels(msg, 1, np.uint16)[:, :, 0])
    if name == "32FC1":
        return depth_mm_from_metres(pixels(msg, 1, np.float32)[:, :, 0])
    raise _unsupported("depth", encoding, DEPTH_ENCODINGS)


def pixels(msg: Any, channels: int, dtype: type[np.generic]) -> np.ndarray:
    """The (H, W, channels) pixels of a raw image, with row padding and byte order undone."""
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    itemsize = np.dtype(dtype).itemsize
    row_bytes = width * channels * itemsize
    data = np.frombuffer(_bytes(msg.data), dtype=np.uint8)
    if height <= 0 or width <= 0:
        raise ImageError(f"the image is {width}x{height}; expected a positive size")
    if step < row_bytes:
        raise ImageError(
            f"step is {step} bytes but a {width}-pixel row of {msg.encoding} needs {row_bytes}"
        )
    needed = step * (height - 1) + row_bytes
    if data.size < needed:
        raise ImageError(
            f"data has {data.size} bytes; a {width}x{height} {msg.encoding} image with step "
            f"{step} needs {needed}"
        )
    padded = np.zeros(step * height, dtype=np.uint8)
    padded[: min(data.size, padded.size)] = data[: padded.size]
    rows = np.ascontiguousarray(padded.reshape(height, step)[:, :row_bytes])
    order = ">" if int(getattr(msg, "is_bigendian", 0)) else "<"
    values = rows.view(np.dtype(dtype).newbyteorder(order) if itemsize > 1 else dtype)
    return values.reshape(height, width, channels).astype(dtype, copy=False)


# --------------------------------------------------------------------------- compressed


def color_from_compressed(msg: Any) -> np.ndarray:
    """A ``sensor_msgs/CompressedImage`` (JPEG or PNG) as RGB ``uint8``.

    ROS's compressed transport encodes colour as BGR (``rgb8; jpeg compressed bgr8``), which
    is what OpenCV decodes; a publisher that says ``compressed rgb8`` stored RGB as is.
    """
    fmt = str(msg.format)
    if "compresseddepth" in fmt.lower():
        raise ImageError(
            f"format {fmt!r} is compressed depth, not colour; supported colour formats: "
            + ", ".join(COMPRESSED_COLOR_FORMATS)
        )
    data = _bytes(msg.data)
    if not (data.startswith(PNG_MAGIC) or data.startswith(JPEG_MAGIC)):
        raise _unsupported("compressed colour", fmt, COMPRESSED_COLOR_FORMATS)
    cv2 = _cv2()
    image = _imdecode(data, fmt)
    stored_rgb = re.search(r"compressed\s+rgb", fmt, re.IGNORECASE) is not None
    if image.ndim == 2:
        return np.repeat(_to_8bit(image)[:, :, None], 3, axis=2)
    if image.shape[2] == 4:
        image = image[:, :, :3]
    image = _to_8bit(image)
    return np.ascontiguousarray(image if stored_rgb else cv2.cvtColor(image, cv2.COLOR_BGR2RGB))


def depth_from_compressed(msg: Any) -> np.ndarray:
    """A ``sensor_msgs/CompressedImage`` of depth as ``uint16`` millimetres."""
    fmt = str(msg.format)
    data = _bytes(msg.data)
    if "compresseddepth" in fmt.lower():
        return _compressed_depth(fmt, data)
    if not data.startswith(PNG_MAGIC):
        raise _unsupported("compressed depth", fmt, COMPRESSED_DEPTH_FORMATS, lossy=True)
    image = _imdecode(data, fmt)
    if image.dtype != np.uint16 or image.ndim != 2:
        raise ImageError(
            f"format {fmt!r} holds an {image.dtype.itemsize * 8}-bit image with "
            f"{1 if image.ndim == 2 else image.shape[2]} channel(s); depth needs a 16-bit "
            "single-channel PNG of millimetres"
        )
    return image


def _compressed_depth(fmt: str, data: bytes) -> np.ndarray:
    """compressed_depth_image_transport's format: header, then a 16-bit PNG."""
    original = fmt.split(";", 1)[0].strip().upper()
    if original not in ("16UC1", "32FC1"):
        raise ImageError(
            f"format {fmt!r}: compressedDepth of {original!r} is not supported; "
            "supported: " + ", ".join(COMPRESSED_DEPTH_FORMATS)
        )
    payload = data[COMPRESSED_DEPTH_HEADER.size :]
    if not payload.startswith(PNG_MAGIC):
        kind = "RVL" if "rvl" in fmt.lower() else "not PNG"
        raise ImageError(
            f"format {fmt!r}: the compressedDepth payload is {kind}, which is not supported; "
            "supported: "
            + ", ".join(COMPRESSED_DEPTH_FORMATS)
            + " (republish with the png compressedDepth codec, or record raw depth)"
        )
    _, quant_a, quant_b = COMPRESSED_DEPTH_HEADER.unpack_from(data)
    image = _imdecode(payload, fmt)
    if image.dtype != np.uint16 or image.ndim != 2:
        raise ImageError(f"format {fmt!r}: the PNG inside is not 16-bit single-channel")
    if original == "16UC1":
        return image
    # 32FC1: the PNG holds inverse depth, inv = A / depth + B; 0 means no reading.
    inverse = image.astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        metres = np.where(image > 0, quant_a / (inverse - quant_b), np.nan)
    return depth_mm_from_metres(metres)


# --------------------------------------------------------------------------- helpers


def _imdecode(data: bytes, fmt: str) -> np.ndarray:
    cv2 = _cv2()
    image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise ImageError(f"format {fmt!r}: the image data cannot be decoded (damaged?)")
    return image


def _to_8bit(image: np.ndarray) -> np.ndarray:
    return (image >> 8).astype(np.uint8) if image.dtype == np.uint16 else image


def _bytes(data: Any) -> bytes:
    if isinstance(data, np.ndarray):
        return data.tobytes()
    return bytes(data)


def _unsupported(
    what: str, name: str, supported: tuple[str, ...], *, lossy: bool = False
) -> ImageError:
    note = " (JPEG and 8-bit images cannot hold millimetres)" if lossy else ""
    return ImageError(
        f"{what} encoding {name!r} is not supported; supported: {', '.join(supported)}{note}"
    )


def _cv2() -> ModuleType:
    import cv2

    return cv2
