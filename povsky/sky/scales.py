"""Each frame's clear-sky and overcast scales (paper eq. (12) and section 4.4), pure numpy.

For a frame with sun ``s`` and brightness ``b`` (1 = clear, 0 = overcast) the composed sky is
``clear_scale(s) L2(u) P(u . s) + overcast_scale(s) (1 + 2 u_z) / 3`` with::

    clear_scale    = b * Lz_clear(elevation) * L1(s)        (L1 = povsky.sky.models.l1)
    overcast_scale = (1 - b) * Lz_overcast(elevation)

For the CIE overcast types 1-5 (``CieSky.overcast``) the "clear" part is that overcast type,
and its zenith luminance is the overcast one (``Lz_overcast``) too: such a sky has no clear
zenith and no sun's beam (:mod:`povsky.daylight.photometry`).

Both the complete bases (:mod:`povsky.sky.weights`) and the key-sun bases
(:mod:`povsky.sky.keysuns`) scale their steering weights by these.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from povsky.errors import PovskyError
from povsky.sky.models import CieSky, l1, zenith_luminance, zenith_luminance_overcast
from povsky.sky.sh import unit_vectors

__all__ = ["DEFAULT_TURBIDITY", "as_brightness", "as_sun_vectors", "sky_scales"]

#: Linke turbidity of the clear sky's zenith luminance when none is given (gensky's default).
DEFAULT_TURBIDITY = 2.45


class _SkyAndTurbidity(Protocol):
    sky: CieSky
    turbidity: float


def as_sun_vectors(suns) -> np.ndarray:
    """Sun vectors as an (F, 3) array of unit vectors (one vector may be given as (3,))."""
    s = np.asarray(suns, dtype=float)
    if s.ndim == 1:
        s = s[None, :]
    if s.ndim != 2 or s.shape[1] != 3:
        raise PovskyError(f"suns must have shape (F, 3), got {np.shape(suns)}")
    return unit_vectors(s, "sun vectors")


def as_brightness(b, n: int) -> np.ndarray:
    """Brightness b (a number or one per frame) as (n,) floats in [0, 1]."""
    arr = np.asarray(b, dtype=float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.size not in (1, n)):
        raise PovskyError(f"b must be a number or one per frame ({n}), got shape {arr.shape}")
    if np.any(np.isnan(arr)) or np.any(arr < 0) or np.any(arr > 1):
        raise PovskyError("b (sky brightness, 1 = clear, 0 = overcast) must be in [0, 1]")
    return np.broadcast_to(arr, (n,)).astype(float)


def sky_scales(
    spec: _SkyAndTurbidity | CieSky, suns, b, turbidity: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(clear_scale, overcast_scale)`` per frame (F,) in kcd/m^2 (eq. (12), section 4.4).

    ``clear_scale = b Lz_clear(el) L1(s)`` (``Lz_overcast`` for an overcast CIE type 1-5),
    ``overcast_scale = (1 - b) Lz_overcast(el)``,
    ``el`` the sun elevation from ``s_z``.  ``b`` is a number or (F,) in [0, 1]
    (PovskyError otherwise, also for NaN).  ``spec`` is anything with ``sky`` and
    ``turbidity`` (a :class:`povsky.sky.weights.BasisSpec`) or a bare :class:`CieSky` (for
    direct renders; ``turbidity`` then defaults to :data:`DEFAULT_TURBIDITY`).
    """
    if isinstance(spec, CieSky):
        sky, turb = spec, DEFAULT_TURBIDITY
    else:
        sky, turb = spec.sky, spec.turbidity
    if turbidity is not None:
        turb = turbidity
    s = as_sun_vectors(suns)
    bb = as_brightness(b, s.shape[0])
    el = np.degrees(np.arcsin(np.clip(s[:, 2], -1.0, 1.0)))
    clear = bb * zenith_luminance(sky, el, turb) * l1(sky, s)
    overcast = (1.0 - bb) * zenith_luminance_overcast(el)
    return clear, overcast
