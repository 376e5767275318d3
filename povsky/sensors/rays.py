"""A sensor's hemisphere: N cosine-weighted directions about its normal.

The illuminance of a point with unit normal n is ``E = integral L(u) (u . n) du`` over the
hemisphere.  With N directions drawn from the density ``(u . n) / pi`` the estimate is
``E = pi * mean(L(u_i))``: every ray has the same weight, so a sensor's image row is averaged
as it is (docs/sensors.md measured it against view factors: within 0.3 % at N = 4096 for
openings a/h >= 0.5).  The directions are a fixed, deterministic set (the renders are keyed by
them): a golden-angle (Vogel) spiral on the unit disc, lifted to the hemisphere (Malley's
method: a point at radius r on the disc becomes the direction at sin(theta) = r).
"""

from __future__ import annotations

import numpy as np

from povsky.errors import ParameterError

__all__ = ["MAX_RAYS", "cosine_directions", "hemisphere_rays", "tangent_frames"]

#: More rays than this per sensor make the camera's mesh larger than POV-Ray parses quickly
#: (a ray is a triangle of ~100 bytes of SDL: 400 sensors x 1024 rays is 46 MB, 2.8 s to parse).
MAX_RAYS = 65536

_GOLDEN = np.pi * (3.0 - np.sqrt(5.0))


def cosine_directions(n: int) -> np.ndarray:
    """(n, 3) unit directions in the local frame (z = the normal), cosine-distributed:
    r_i = sqrt((i + 1/2) / n), phi_i = i * pi (3 - sqrt 5), u = (r cos phi, r sin phi,
    sqrt(1 - r^2))."""
    if int(n) != n or n < 1 or n > MAX_RAYS:
        raise ParameterError("rays", f"expected a whole number of rays from 1 to {MAX_RAYS}; "
                                     f"got {n!r}")
    i = np.arange(int(n), dtype=float)
    r = np.sqrt((i + 0.5) / n)
    phi = i * _GOLDEN
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(0.0, 1.0 - r * r))],
                    axis=-1)


def tangent_frames(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (S, 3) each, orthogonal to ``normals`` (S, 3) and to each other."""
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    helper = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]),
                      np.array([[0.0, 1.0, 0.0]]))
    t1 = np.cross(n, helper)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    return t1, np.cross(n, t1)


def hemisphere_rays(normals: np.ndarray, n: int) -> np.ndarray:
    """(S, n, 3) the cosine-weighted directions of every sensor, in the normals' frame."""
    normals = np.asarray(normals, dtype=float).reshape(-1, 3)
    normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    local = cosine_directions(n)
    t1, t2 = tangent_frames(normals)
    return (local[None, :, 0:1] * t1[:, None, :] + local[None, :, 1:2] * t2[:, None, :]
            + local[None, :, 2:3] * normals[:, None, :])
