"""Where a sensor's values are in the sensor renders' images (pure; POV-Ray's side of the
cameras is :mod:`povsky.pov.sensorcam`).

The hemisphere image has one row per sensor, one column per ray; the probe image one pixel per
sensor, row by row, :data:`PROBE_WIDTH` a row.  Both have one row more on top: POV-Ray 3.7's
``mesh_camera`` renders, in image row y, the triangles of row y - 1 (row 0 repeats row 0's;
measured, ``tests/pov/test_sensorcam.py``), so row 0 is dropped.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LUMA", "PROBE_WIDTH", "hemisphere_size", "probe_layout", "probe_values",
           "row_luminance", "sensor_rows"]

#: The probe image's width (sensors fill it row by row).
PROBE_WIDTH = 1024
#: Rec. 709 luminance of linear RGB (as the compositor's).
LUMA = np.array([0.2126, 0.7152, 0.0722], dtype=np.float64)


def hemisphere_size(count: int, n_rays: int) -> tuple[int, int]:
    """(width, height) of the hemisphere image of ``count`` sensors: one row each, plus the
    row POV-Ray's offset needs."""
    return int(n_rays), int(count) + 1


def probe_layout(count: int) -> tuple[int, int]:
    """(width, height) of the probe image of ``count`` sensors (row by row, plus the row
    POV-Ray's offset needs)."""
    width = min(int(count), PROBE_WIDTH)
    return width, -(-int(count) // width) + 1


def sensor_rows(image: np.ndarray) -> np.ndarray:
    """A sensor image (H, W, C) without its first row (module docstring)."""
    return np.asarray(image)[1:]


def probe_values(image: np.ndarray, count: int) -> np.ndarray:
    """(count, C) the probe's pixel of each sensor."""
    rows = sensor_rows(image)
    return rows.reshape(-1, rows.shape[-1])[:count]


def row_luminance(images: np.ndarray, width: int, height: int) -> np.ndarray:
    """The mean luminance of every sensor row of flattened images (K, H*W*3) -> (K, H - 1),
    float64 (a sensor's illuminance is pi times it)."""
    a = np.asarray(images, dtype=np.float32).reshape(-1, height, width, 3)[:, 1:]
    return a.mean(axis=2, dtype=np.float64) @ LUMA
