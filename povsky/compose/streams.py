"""Frames in bounded memory for requests of thousands of frames (a year hourly: ~4400).

Nothing here holds an array over all frames bigger than their weights (F, 3, K):

* :func:`chunked_weights`: the frames' image weights computed :data:`WEIGHT_CHUNK` frames at a
  time (the coloured sky's fit integrates each frame's sky on a quadrature grid; all of a
  year's frames at once held ~300 MB of temporaries);
* :func:`sample_luminances`: the frames' luminances at the exposure's sample pixels
  (:func:`povsky.compose.compositor.sample_pixels`), chunk by chunk, the per-frame images
  (direct sun, exact sky) included -- by linearity ``weights @ samples`` plus those images at
  the same pixels; :func:`frame_statistics` reduces them to the exposure statistic (F,) and
  the luminance top a falsecolour legend needs, so no (F, S) array is kept (a year at
  320x240 would be 290 MB per layer);
* :func:`linear_frames`: linear float32 frames ``(H, W, 3)`` one at a time (a chunk of
  frames' GEMM at once, then each frame with its per-frame images added), for the absolute
  EXR frames and falsecolour video; the 8-bit video path is
  :func:`povsky.compose.compositor.render_uint8`, already streamed.

The bake's images are loaded once (:meth:`povsky.bake.bakedir.Bake.load_basis`), the frames
are written to the video as they are made.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

from povsky.compose.compositor import (
    LUMA,
    channel_matmul,
    chunk_size,
    luminance_statistic,
    sample_pixels,
)

__all__ = ["WEIGHT_CHUNK", "chunked_weights", "frame_statistics", "linear_frames",
           "sample_luminances"]

#: Frames whose weights are computed together.
WEIGHT_CHUNK = 128
#: Bytes of per-frame images (m, P) float32 made at once for the statistics.
_SAMPLE_BUDGET = 64 * 2**20


def chunked_weights(weights_for: Callable[[np.ndarray, np.ndarray], tuple], suns, b,
                    chunk: int = WEIGHT_CHUNK) -> tuple[np.ndarray, np.ndarray | None]:
    """``weights_for(suns[i:j], b[i:j]) -> (weights, residual or None)`` over chunks of
    frames, joined."""
    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    bb = np.broadcast_to(np.asarray(b, dtype=float), (s.shape[0],))
    parts, residuals = [], []
    for i in range(0, s.shape[0], chunk):
        w, r = weights_for(s[i:i + chunk], bb[i:i + chunk])
        parts.append(np.asarray(w))
        residuals.append(r)
    if not parts:
        return weights_for(s, bb)
    res = None if residuals[0] is None else np.concatenate(residuals, axis=0)
    return np.concatenate(parts, axis=0), res


def sample_luminances(weights: np.ndarray, samples: np.ndarray, extra, n_pix: int,
                      chunk: int | None = None) -> Iterator[tuple[int, np.ndarray]]:
    """Yield ``(first frame, (m, S) luminance)`` at the sample pixels, chunk by chunk:
    ``weights @ samples`` (grey (K, S) or per channel (3, K, S)) plus ``extra(i, m)``'s
    per-frame images (m, P) at the same pixels (``extra`` None: none)."""
    w = np.asarray(weights, dtype=np.float32)
    F = w.shape[0]
    pix = sample_pixels(n_pix, samples.shape[-1] if samples.shape[-1] < n_pix else n_pix)
    n = chunk or max(1, min(WEIGHT_CHUNK, chunk_size(n_pix * 3, F, _SAMPLE_BUDGET)))
    smp = np.asarray(samples, dtype=np.float32)
    for i in range(0, F, n):
        m = min(n, F - i)
        wi = w[i:i + m]
        y = (sum(LUMA[c] * (wi[:, c, :] @ smp[c]) for c in range(3)) if wi.ndim == 3
             else wi @ smp)
        more = extra(i, m) if extra is not None else None
        if more is not None:
            y = y + np.asarray(more, dtype=np.float32).reshape(m, n_pix, 3)[:, pix] @ LUMA
        yield i, np.asarray(y, dtype=np.float32)


def frame_statistics(weights: np.ndarray, samples: np.ndarray, extra, n_pix: int,
                     stat: str = "logavg", chunk: int | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Per frame (F,): the exposure statistic
    (:func:`~povsky.compose.compositor.luminance_statistic` of the chunk's luminances) and
    the 99.9th percentile of the luminance (the composite's units) at the sample pixels."""
    F = np.asarray(weights).shape[0]
    stats = np.zeros(F)
    tops = np.zeros(F)
    for i, y in sample_luminances(weights, samples, extra, n_pix, chunk):
        m = y.shape[0]
        stats[i:i + m] = luminance_statistic(y, stat)
        tops[i:i + m] = np.percentile(np.maximum(y, 0.0), 99.9, axis=1)
    return stats, tops


def linear_frames(basis: np.ndarray, weights: np.ndarray, height: int, width: int,
                  extra=None, chunk: int | None = None) -> Iterator[tuple[int, np.ndarray]]:
    """Yield ``(frame index, linear float32 (H, W, 3))`` one at a time (the array is reused:
    copy it to keep it); ``extra(i, m)``: per-frame images added (None: none)."""
    b = np.ascontiguousarray(basis, dtype=np.float32)
    w = np.asarray(weights, dtype=np.float32)
    F, P = w.shape[0], b.shape[1]
    n = chunk or max(1, min(64, chunk_size(P, F, _SAMPLE_BUDGET)))
    buf = np.empty((n, P), dtype=np.float32)
    for i in range(0, F, n):
        m = min(n, F - i)
        out = buf[:m]
        channel_matmul(w[i:i + m], b, out)
        more = extra(i, m) if extra is not None else None
        if more is not None:
            out += np.asarray(more, dtype=np.float32)
        for j in range(m):
            yield i + j, out[j].reshape(height, width, 3)
