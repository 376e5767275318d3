"""Per-frame image weights for a bake (paper eqs. (12), (13) and section 4.4), pure numpy.

A bake renders one image per basis direction ``s_i`` under the basis light
``L2(u) P(u . s_i)`` (eq. (10)), optionally an overcast image under ``(1 + 2 u_z)/3`` (eq. (8))
and a lamps image.  For a frame with sun ``s`` and brightness ``b`` (1 = clear, 0 = overcast)
the composed sky is (section 4.4's mix done in radiance, kcd/m^2)::

    clear_scale(s) * L2(u) * P(u . s)  +  overcast_scale(s) * (1 + 2 u_z) / 3
    clear_scale    = b * Lz_clear(elevation) * L1(s)        (L1 = povsky.sky.l1)
    overcast_scale = (1 - b) * Lz_overcast(elevation)

and ``P(u . s) = sum_i alpha_i(s) P(u . s_i)`` (eq. (13)).  Without an overcast image the
overcast term is represented inside the steerable basis by :func:`povsky.steering.overcast_fit`
(the paper's v0), approximately (relative RMS ~1 % for the paper's basis).

Suns below the horizon are allowed (the zenith luminances go to 0, see :mod:`povsky.sky`);
every weight is finite for any finite non-zero sun vector.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from povsky.directions import get_directions
from povsky.errors import PovskyError
from povsky.fit import SkyPolynomial, fit_indicatrix
from povsky.sh import unit_vectors
from povsky.sky import (
    CieSky,
    l1,
    parse_sky_model,
    zenith_luminance_clear,
    zenith_luminance_overcast,
)
from povsky.steering import Steering, make_steering, overcast_fit

__all__ = ["BasisSpec", "basis_spec", "image_kinds", "sky_scales", "image_weights"]


@dataclass(frozen=True, eq=False)
class BasisSpec:
    """What a bake rendered: sky model, fitted polynomial, directions (K, 3), extra images.

    The steering (and, without an overcast image, the overcast fit) is computed once here;
    a direction set that cannot steer the polynomial raises RankDeficientError.
    """

    sky: CieSky
    polynomial: SkyPolynomial
    directions: np.ndarray
    overcast_image: bool
    lamps_image: bool
    turbidity: float = 2.45
    steering: Steering = field(init=False, repr=False)
    overcast_beta: np.ndarray | None = field(init=False, repr=False)
    overcast_relative_rms: float | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        dirs = np.array(unit_vectors(self.directions, "basis directions"))
        dirs.setflags(write=False)
        object.__setattr__(self, "directions", dirs)
        zenith_luminance_clear(45.0, self.turbidity)  # validates the turbidity
        st = make_steering(self.polynomial, dirs)
        object.__setattr__(self, "steering", st)
        beta, rel = None, None
        if not self.overcast_image:
            beta, rel = overcast_fit(st, self.sky)
            beta.setflags(write=False)
        object.__setattr__(self, "overcast_beta", beta)
        object.__setattr__(self, "overcast_relative_rms", rel)

    @property
    def n_sky_images(self) -> int:
        return int(self.directions.shape[0])

    @property
    def n_images(self) -> int:
        return self.n_sky_images + int(bool(self.overcast_image)) + int(bool(self.lamps_image))


def basis_spec(
    sky: str | CieSky = "cie:12",
    order: int = 2,
    fit: str = "angle",
    directions: str | np.ndarray = "paper",
    overcast_image: bool = True,
    lamps_image: bool = False,
    turbidity: float = 2.45,
) -> BasisSpec:
    """Convenience: a :class:`BasisSpec` from names (sky ``"cie:N"``, set ``"paper"``...)."""
    sky_model = parse_sky_model(sky) if isinstance(sky, str) else sky
    poly = fit_indicatrix(sky_model, order, weighting=fit)
    dirs = get_directions(directions, order) if isinstance(directions, str) else directions
    return BasisSpec(sky_model, poly, dirs, overcast_image, lamps_image, turbidity)


def image_kinds(spec: BasisSpec) -> list[tuple[str, list[float] | None]]:
    """``(kind, direction)`` per image column: sky images in direction order, then
    ``("overcast", None)`` and ``("lamps", None)`` if present."""
    out: list[tuple[str, list[float] | None]] = [("sky", d.tolist()) for d in spec.directions]
    if spec.overcast_image:
        out.append(("overcast", None))
    if spec.lamps_image:
        out.append(("lamps", None))
    return out


def _suns(suns) -> np.ndarray:
    s = np.asarray(suns, dtype=float)
    if s.ndim == 1:
        s = s[None, :]
    if s.ndim != 2 or s.shape[1] != 3:
        raise PovskyError(f"suns must have shape (F, 3), got {np.shape(suns)}")
    return unit_vectors(s, "sun vectors")


def _brightness(b, n: int) -> np.ndarray:
    arr = np.asarray(b, dtype=float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.size not in (1, n)):
        raise PovskyError(f"b must be a number or one per frame ({n}), got shape {arr.shape}")
    if np.any(np.isnan(arr)) or np.any(arr < 0) or np.any(arr > 1):
        raise PovskyError("b (sky brightness, 1 = clear, 0 = overcast) must be in [0, 1]")
    return np.broadcast_to(arr, (n,)).astype(float)


def sky_scales(
    spec: BasisSpec | CieSky, suns, b, turbidity: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(clear_scale, overcast_scale)`` per frame (F,) in kcd/m^2 (eq. (12), section 4.4).

    ``clear_scale = b Lz_clear(el) L1(s)``, ``overcast_scale = (1 - b) Lz_overcast(el)``,
    ``el`` the sun elevation from ``s_z``.  ``b`` is a number or (F,) in [0, 1]
    (PovskyError otherwise, also for NaN).  ``spec`` may also be a bare :class:`CieSky`
    (for direct renders); ``turbidity`` then defaults to 2.45, else to ``spec.turbidity``.
    """
    if isinstance(spec, CieSky):
        sky, turb = spec, 2.45
    else:
        sky, turb = spec.sky, spec.turbidity
    if turbidity is not None:
        turb = turbidity
    s = _suns(suns)
    bb = _brightness(b, s.shape[0])
    el = np.degrees(np.arcsin(np.clip(s[:, 2], -1.0, 1.0)))
    clear = bb * zenith_luminance_clear(el, turb) * l1(sky, s)
    overcast = (1.0 - bb) * zenith_luminance_overcast(el)
    return clear, overcast


def image_weights(spec: BasisSpec, suns, b, lamps_gain=1.0) -> np.ndarray:
    """Weights (F, n_images) for the basis images: composed = weights @ images.

    Columns: the K sky images in direction order, then the overcast image (if
    ``spec.overcast_image``), then the lamps image (if ``spec.lamps_image``, weight
    ``lamps_gain``, a number or (F,)).  Without an overcast image the overcast part is
    ``overcast_scale * beta`` on the sky images (section 4.4's v0).
    """
    s = _suns(suns)
    F = s.shape[0]
    clear, overcast = sky_scales(spec, s, b)
    cols = [clear[:, None] * spec.steering.weights(s)]
    if spec.overcast_image:
        cols.append(overcast[:, None])
    else:
        cols[0] = cols[0] + overcast[:, None] * spec.overcast_beta[None, :]
    if spec.lamps_image:
        gain = np.asarray(lamps_gain, dtype=float)
        if not np.all(np.isfinite(gain)) or gain.ndim > 1 or gain.size not in (1, F):
            raise PovskyError("lamps_gain must be a finite number or one per frame")
        cols.append(np.broadcast_to(gain.reshape(-1), (F,))[:, None])
    return np.hstack(cols)
