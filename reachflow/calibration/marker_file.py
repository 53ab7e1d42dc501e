"""A printable ArUco marker at true size: a PNG that says its resolution, or a PDF.

What a printer makes of an image depends on the resolution the file claims, so the PNG
carries a ``pHYs`` chunk (pixels per metre) and prints at the marker's size with
"actual size" / 100 % scaling; a PDF (through matplotlib, when installed) places it on
an A4 page in physical units, which print dialogs scale less often. Printers still
scale sometimes, so the page says to measure the black square and pass that as
``--marker-size``.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

from reachflow.calibration.synthetic import marker_bitmap
from reachflow.files import atomic_write

DPI = 600
A4_M = (0.210, 0.297)
CAPTION_M = 0.012
"""Height of the caption strip under the marker: text about 4 mm high when printed."""


def marker_page(dictionary: str, marker_id: int, size_m: float, dpi: int = DPI) -> np.ndarray:
    """The marker with its white border and a caption below, grey ``uint8``, at
    ``dpi`` dots per inch: the black square is ``size_m`` wide at that resolution."""
    import cv2

    from reachflow.calibration.aruco import marker_dictionary

    modules = int(marker_dictionary(dictionary).markerSize) + 2
    module_px = max(1, round(size_m / modules * dpi / 0.0254))
    image = marker_bitmap(dictionary, marker_id, module_px)
    height = round(CAPTION_M * dpi / 0.0254)
    caption = np.full((height, image.shape[1]), 255, dtype=np.uint8)
    text = (f"ArUco {dictionary} id {marker_id}: black square {1000 * size_m:.0f} mm. "
            "Measure it; pass --marker-size if it differs.")
    font = cv2.FONT_HERSHEY_SIMPLEX
    (width, tall), _ = cv2.getTextSize(text, font, 1.0, 1)
    scale = min(0.9 * image.shape[1] / width, 0.35 * height / tall)
    thickness = max(1, round(2 * scale))
    width = cv2.getTextSize(text, font, scale, thickness)[0][0]
    cv2.putText(caption, text, ((image.shape[1] - width) // 2, height // 2), font, scale, 0,
                thickness, cv2.LINE_AA)
    return np.vstack([image, caption])


def write_marker(path: Path, dictionary: str, marker_id: int, size_m: float) -> str:
    """Write the marker to ``path`` (``.png`` or ``.pdf``); returns what was written."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".png", ".pdf"):
        raise ValueError(f"{path}: give a .png or .pdf file name for the marker")
    page = marker_page(dictionary, marker_id, size_m)
    if suffix == ".pdf":
        _write_pdf(path, page, DPI)
    else:
        _write_png(path, page, DPI)
    return (
        f"wrote {path}: ArUco {dictionary} id {marker_id}, black square "
        f"{1000 * size_m:.0f} mm; print it at 100 % (actual size), glue it flat"
    )


def _write_png(path: Path, image: np.ndarray, dpi: int) -> None:
    import cv2

    ok, encoded = cv2.imencode(".png", image)
    if not ok:
        raise OSError(f"{path}: could not encode the marker as PNG")
    data = encoded.tobytes()
    per_metre = round(dpi / 0.0254)
    body = b"pHYs" + struct.pack(">IIB", per_metre, per_metre, 1)
    chunk = struct.pack(">I", 9) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)
    at = 8 + 25  # after the signature and the IHDR chunk, as the format requires
    with atomic_write(path) as stream:
        stream.write(data[:at] + chunk + data[at:])


def _write_pdf(path: Path, image: np.ndarray, dpi: int) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.figure import Figure
    except ImportError:
        raise ValueError(
            f"{path}: writing a PDF needs matplotlib (pip install matplotlib, or install "
            "the reachflow-plot plugin); write a .png instead"
        ) from None
    inch = 0.0254
    height_m, width_m = (n / dpi * inch for n in image.shape)
    page_w, page_h = max(A4_M[0], width_m + 0.02), max(A4_M[1], height_m + 0.02)
    figure = Figure(figsize=(page_w / inch, page_h / inch))
    left, bottom = (page_w - width_m) / 2 / page_w, (page_h - height_m) / 2 / page_h
    axes = figure.add_axes((left, bottom, width_m / page_w, height_m / page_h))
    axes.imshow(image, cmap="gray", vmin=0, vmax=255, interpolation="nearest")
    axes.set_axis_off()
    with atomic_write(path) as stream:
        figure.savefig(stream, format="pdf")
