"""Shared helpers for the math tests: unit vectors, and a hypothesis strategy for them."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st


def unit(v):
    """``v`` (..., 3) normalised to unit length."""
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


#: Random unit vectors (rejecting near-zero draws before normalising).
unit_vec = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3).filter(
    lambda t: np.linalg.norm(t) > 1e-3
).map(unit)
