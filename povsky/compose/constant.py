"""The constant layer in the composite: the fog's and emitting media's glow, weight 1.

:mod:`povsky.bake.constant` renders it once per bake; every frame adds it unchanged, as one
more basis row with weight 1 (so exposure and tone mapping see it like any other light).
"""

from __future__ import annotations

import numpy as np

from povsky.bake.bakedir import Bake

__all__ = ["join_constant"]


def join_constant(bake: Bake, basis: np.ndarray, weights: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``basis`` (K, N) and ``weights`` (F, K), or per channel (F, 3, K), with the constant
    layer appended (weight 1 in every frame and channel); unchanged when the bake has none."""
    image = bake.load_constant()
    if image is None:
        return basis, weights
    ones = np.ones((*weights.shape[:-1], 1), dtype=weights.dtype)
    return (np.vstack([basis, image[None, :].astype(basis.dtype)]),
            np.concatenate([weights, ones], axis=-1))
