"""The sky's part of every hour at every sensor, from a sensor bake (a steerable bake whose
camera is the sensors' hemispheres, :mod:`povsky.pov.sensorcam`).

The frame model composes the hour as for a picture (:class:`povsky.compose.frame.SteerableFrames`,
the sky alone: ``with_sun=False``): the basis weighted for the hour's sky (paper eq. 4 / 12,
a weather hour's Perez sky fitted on the stored images), the constant layer and the exact seen
sky.  A sensor's illuminance is pi times its image row's mean luminance (docs/sensors.md), and
the mean is linear: the basis images are reduced to their rows once (K, S), so an hour costs
K x S multiplications, not a full image; only the exact seen sky, which is per hour and per
pixel, is composed as images, in chunks of hours.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from povsky.bake.bakedir import Bake
from povsky.compose.frame import SteerableFrames
from povsky.sensors.layout import LUMA, row_luminance
from povsky.sensors.rays import hemisphere_rays

__all__ = ["LUX_PER_KCD", "image_illuminance", "ray_directions", "sky_illuminance"]

#: pi x 1000: a row's mean luminance in kcd/m^2 to the sensor's illuminance in lux.
LUX_PER_KCD = np.pi * 1000.0


def image_illuminance(image: np.ndarray, width: int, height: int) -> np.ndarray:
    """(S,) lux per kcd/m^2 of a sensor image (flattened or (H, W, 3)): pi x 1000 x the mean
    luminance of each sensor's row."""
    return LUX_PER_KCD * row_luminance(np.asarray(image).reshape(1, -1), width, height)[0]


def ray_directions(bake: Bake, normals: np.ndarray) -> np.ndarray:
    """(P, 3) the math-frame direction of every pixel of the bake's hemisphere images (row 0,
    POV-Ray's repeated row, is sensor 0's): what the sensors' camera shot."""
    frame = bake.manifest.get("frame") or {}
    east, north, up = (np.asarray(frame[k], dtype=float) for k in ("east", "north", "up"))
    rays = hemisphere_rays(normals, bake.width)  # (S, N, 3) scene frame
    rays = np.concatenate([rays[:1], rays], axis=0).reshape(-1, 3)
    return np.stack([rays @ east, rays @ north, rays @ up], axis=-1)


def sky_illuminance(bake: Bake, suns: np.ndarray, skies, *, exact_sky: bool = True,
                    normals: np.ndarray | None = None, chunk: int = 32,
                    progress: Callable[[int, int], None] | None = None) -> np.ndarray:
    """(F, S) lux: the sky of frames ``suns`` (F, 3) with their own ``skies`` (a
    :class:`povsky.sky.anysky.FrameSkies`, e.g. a weather year's) at every sensor.
    ``normals`` (S, 3) the sensors' (scene frame): the exact seen sky then takes each ray's
    own direction where it escapes unturned (:meth:`Bake.refine_escape`)."""
    suns = np.asarray(suns, dtype=float).reshape(-1, 3)
    f = len(suns)
    w_px, h_px = bake.width, bake.height
    if f == 0:
        return np.zeros((0, h_px - 1))
    if exact_sky and normals is not None:
        bake.refine_escape(ray_directions(bake, normals))
    parts = SteerableFrames(bake).frame_parts(suns, np.ones(f), skies=skies, with_sun=False,
                                             exact_sky=exact_sky)
    basis = np.asarray(parts.basis)
    k = basis.shape[0]
    weights = np.asarray(parts.weights, dtype=np.float64)
    if k:
        rows = basis.reshape(k, h_px, w_px, 3)[:, 1:].mean(axis=2, dtype=np.float64)  # K,S,3
        if weights.ndim == 3:  # per channel (F, 3, K)
            out = np.einsum("fck,ksc,c->fs", weights, rows, LUMA)
        else:
            out = weights @ (rows @ LUMA)
    else:
        out = np.zeros((f, h_px - 1))
    for layer in parts.extras.layers:
        if hasattr(layer, "delta") and hasattr(layer, "index"):
            # the exact seen sky: per frame at its sky pixels only, summed into their rows
            rows_of = np.asarray(layer.index) // w_px
            for i in range(f):
                delta = layer.delta(i)
                if delta is not None:
                    out[i] += (np.bincount(rows_of, weights=np.asarray(delta) @ LUMA,
                                           minlength=h_px) / w_px)[1:]
                if progress is not None and (i + 1) % chunk == 0:
                    progress(i + 1, f)
            continue
        for first in range(0, f, chunk):  # any other per-frame layer: whole images
            m = min(chunk, f - first)
            extra = layer.extra(first, m)
            if extra is not None:
                out[first:first + m] += row_luminance(extra, w_px, h_px)
    return LUX_PER_KCD * out
