"""Does a fixed exposure white out the lit part of a video?  Checked on a few frames' samples.

A fixed ``--exposure EV`` multiplies the linear frames (kcd/m^2) by ``2**EV``; EV 8 to 30
all whited out a sunlit scene alike, silently.  Before composing a video at a fixed EV,
:func:`white_share` takes up to :data:`CHECK_FRAMES` frames spread over the request and,
at the exposure's sample pixels (:func:`povsky.compose.streams.sample_luminances`), the share
of their lit pixels (:func:`povsky.compose.tonemap.lit_mask`) whose exposed luminance reaches
the tone curve's white; the largest share over those frames, and the automatic ``auto-day``
exposure of the same frames, for the warning.
"""

from __future__ import annotations

import numpy as np

from povsky.compose.streams import sample_luminances
from povsky.compose.tonemap import lit_mask, lit_statistic

__all__ = ["CHECK_FRAMES", "white_share"]

#: Frames checked, spread evenly over the request.
CHECK_FRAMES = 16


def white_share(weights: np.ndarray, samples: np.ndarray, extra, n_pix: int,
                scales: np.ndarray, x_white: float, stat: str = "logavg"
                ) -> tuple[float, np.ndarray]:
    """``(largest share of lit sample pixels at white, statistic of each checked frame)``
    over up to :data:`CHECK_FRAMES` frames (``extra(i, m)``: per-frame images, as for
    :func:`~povsky.compose.streams.sample_luminances`)."""
    w = np.asarray(weights)
    F = w.shape[0]
    idx = np.unique(np.linspace(0, F - 1, min(F, CHECK_FRAMES)).round().astype(int))

    def sub_extra(i: int, m: int):
        if extra is None:
            return None
        rows = [extra(int(k), 1) for k in idx[i:i + m]]
        if all(r is None for r in rows):
            return None
        size = next(r.shape[1] for r in rows if r is not None)
        return np.concatenate([r if r is not None else np.zeros((1, size), np.float32)
                               for r in rows])

    share = 0.0
    stats = np.zeros(idx.size)
    for i, y in sample_luminances(w[idx], samples, sub_extra, n_pix):
        m = y.shape[0]
        lit = lit_mask(y)
        white = lit & (y * np.asarray(scales, dtype=float)[idx[i:i + m], None] >= x_white)
        counts = np.maximum(lit.sum(axis=1), 1)
        share = max(share, float((white.sum(axis=1) / counts).max()))
        stats[i:i + m] = lit_statistic(y, stat)
    return share, stats
