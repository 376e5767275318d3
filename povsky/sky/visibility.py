"""How much of the sky a scene's basis images see (the bake's sky-visibility probe, the
report's stability check).

A property of the scene, not a numerical failure: a closed room sees none of the sky and its
bake is useless; one that sees very little still composes exactly (float32 arithmetic is
relative), but deserves a warning.
"""

from __future__ import annotations

import numpy as np

from povsky.errors import PovskyError
from povsky.sky.directions import fibonacci_sphere
from povsky.sky.models import gradation
from povsky.sky.weights import BasisSpec

__all__ = ["VISIBILITY_WARN", "basis_light_level", "sky_visibility"]

#: :func:`sky_visibility` below this: the scene barely sees the sky (a warning, not an error).
VISIBILITY_WARN = 1e-3


def basis_light_level(spec: BasisSpec, n: int = 4096) -> float:
    """Mean radiance of the basis lights ``L2(u) P(u . s_i)`` over the upper hemisphere
    (uniform in solid angle), averaged over the K sky images: what a camera looking straight
    at the sky would see on average in a basis image (Lz = 1 units, like the renders)."""
    u = fibonacci_sphere(n, upper=True)
    vals = gradation(spec.sky, u[:, 2])[:, None] * spec.steering.basis_values(u)
    return float(np.mean(vals))


def sky_visibility(basis: np.ndarray, spec: BasisSpec | None = None) -> float:
    """How much of the sky a scene's basis images see.

    Without ``spec``: the mean absolute level of ``basis`` (K, P) (the sky images only; drop
    overcast and lamps rows first).  With ``spec``: that level divided by
    :func:`basis_light_level`, using the first ``spec.n_sky_images`` rows: ~1 for a camera
    that sees open sky, ~albedo x window fraction indoors, 0 when no sky is visible.

    How the report and the plan should use it: below :data:`VISIBILITY_WARN` (1e-3) say that
    the scene barely sees the sky (check the openings, or that the sky is the only light
    meant to be steered); this is a property of the scene, not a numerical failure — float32
    composition is relative and unaffected (:func:`nearly_invisible_sky_case`).  Exactly 0:
    the bake is useless (the sky is not seen at all).  Separately, when the *absolute* mean
    level (no ``spec``) is below ~``100 * HALF_MIN_NORMAL`` (6e-3), many pixels of the
    half-float EXR files are subnormal and lose relative precision: raise the basis lights'
    magnitude for the render and divide the weights by the same factor (rendering is linear).
    """
    B = np.asarray(basis, dtype=np.float64)
    if B.ndim != 2 or B.size == 0:
        raise PovskyError(f"basis must be a non-empty (K, P) array, got shape {B.shape}")
    if spec is not None:
        B = B[: spec.n_sky_images]
    level = float(np.mean(np.abs(B)))
    if spec is None:
        return level
    return level / basis_light_level(spec)
