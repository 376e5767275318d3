"""Per-frame image weights for a bake (paper eqs. (12), (13) and section 4.4), pure numpy.

A bake renders one image per basis direction ``s_i`` under the basis light
``L2(u) P(u . s_i)`` (eq. (10)), optionally an overcast image under ``(1 + 2 u_z)/3`` (eq. (8))
and a lamps image.  For a frame with sun ``s`` and brightness ``b`` (1 = clear, 0 = overcast)
the composed sky is (section 4.4's mix done in radiance, kcd/m^2)::

    clear_scale(s) * L2(u) * P(u . s)  +  overcast_scale(s) * (1 + 2 u_z) / 3
    clear_scale    = b * Lz_clear(elevation) * L1(s)        (L1 = povsky.sky.models.l1)
    overcast_scale = (1 - b) * Lz_overcast(elevation)

and ``P(u . s) = sum_i alpha_i(s) P(u . s_i)`` (eq. (13)).  Without an overcast image the
overcast term is represented inside the steerable basis by :func:`povsky.sky.steering.overcast_fit`
(the paper's v0), approximately (relative RMS ~1 % for the paper's basis).

Suns below the horizon are allowed (the zenith luminances go to 0, see :mod:`povsky.sky.models`);
every weight is finite for any finite non-zero sun vector.

A *request-aware* bake (``povsky plan``) renders basis lights at key suns chosen among the
requested ones (:mod:`povsky.sky.keysuns`); they do not span all ``(N+1)^2`` harmonics, so its
:class:`BasisSpec` has ``steering_mode="least-squares"``: the weights are the least-squares fit
of :class:`povsky.sky.keysuns.KeySunBasis` (exact for the requested suns to ``tolerance``, its
``residual`` says by how much for any other sun).  A bake of an all-overcast request has no sky
images at all (``directions`` of shape (0, 3)): its clear-sky weights are an empty block.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from povsky.errors import PovskyError
from povsky.sky.directions import get_directions
from povsky.sky.fit import SkyPolynomial, fit_indicatrix
from povsky.sky.keysuns import KeySunBasis
from povsky.sky.models import CieSky, parse_sky_model, zenith_luminance_clear
from povsky.sky.scales import as_sun_vectors, sky_scales
from povsky.sky.sh import unit_vectors
from povsky.sky.steering import Steering, make_steering, overcast_fit

__all__ = ["BasisSpec", "NoSkySteering", "STEERING_MODES", "basis_spec", "image_kinds",
           "sky_scales", "image_weights"]


#: The steering modes of :class:`BasisSpec`.
STEERING_MODES = ("exact", "least-squares")


class NoSkySteering:
    """The steering of a bake without sky images (every requested frame overcast, b = 0).

    Quacks like :class:`povsky.sky.keysuns.KeySunBasis` for what the weights need: no weight
    columns, and a residual of 1 (nothing of a clear sky is represented) for every sun.
    """

    n_keys = 0

    def __init__(self, tolerance: float) -> None:
        self.tolerance = float(tolerance)

    def weights(self, suns) -> np.ndarray:
        s = np.asarray(suns, dtype=float)
        return np.zeros(s.shape[:-1] + (0,))

    def residual(self, suns) -> np.ndarray:
        return np.ones(np.asarray(suns, dtype=float).shape[:-1])

    def noise_gain(self, suns) -> np.ndarray:
        return np.zeros(np.asarray(suns, dtype=float).shape[:-1])


@dataclass(frozen=True, eq=False)
class BasisSpec:
    """What a bake rendered: sky model, fitted polynomial, directions (K, 3), extra images.

    The steering (and, without an overcast image, the overcast fit) is computed once here.
    ``steering_mode="exact"`` (the paper's fixed direction sets): a direction set that cannot
    steer the polynomial raises RankDeficientError.  ``"least-squares"`` (key suns of a
    request-aware bake, :mod:`povsky.sky.keysuns`): ``steering`` is a
    :class:`~povsky.sky.keysuns.KeySunBasis` (weights by least squares in the rendered-sky metric,
    ``steering.residual(suns)`` the relative sky error per sun, ``tolerance`` the error the
    bake was planned for), or :class:`NoSkySteering` when there are no sky images;
    ``overcast_key_residual`` is the key suns' error for the overcast sky (section 4.4's v0)
    when there is no overcast image.
    """

    sky: CieSky
    polynomial: SkyPolynomial
    directions: np.ndarray
    overcast_image: bool
    lamps_image: bool
    turbidity: float = 2.45
    steering_mode: str = "exact"
    tolerance: float = 1e-3
    steering: Steering | KeySunBasis | NoSkySteering = field(init=False, repr=False)
    overcast_beta: np.ndarray | None = field(init=False, repr=False)
    overcast_relative_rms: float | None = field(init=False, repr=False)
    overcast_key_residual: float | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.steering_mode not in STEERING_MODES:
            raise PovskyError(f"steering mode must be one of {STEERING_MODES}, "
                              f"got {self.steering_mode!r}")
        dirs = np.array(unit_vectors(np.asarray(self.directions, dtype=float).reshape(-1, 3),
                                     "basis directions"))
        dirs.setflags(write=False)
        object.__setattr__(self, "directions", dirs)
        zenith_luminance_clear(45.0, self.turbidity)  # validates the turbidity
        beta, rel, key_res = None, None, None
        if self.steering_mode == "exact":
            st = make_steering(self.polynomial, dirs)
            if not self.overcast_image:
                beta, rel = overcast_fit(st, self.sky)
        elif dirs.shape[0] == 0:
            st = NoSkySteering(self.tolerance)
            if not self.overcast_image:
                beta, rel, key_res = np.zeros(0), None, 1.0
        else:
            st = KeySunBasis.from_directions(self.polynomial, dirs, sky=self.sky,
                                             tolerance=self.tolerance)
            if not self.overcast_image:
                beta, rel, key_res = st.overcast_weights(self.sky)
        if beta is not None:
            beta = np.array(beta, dtype=float)
            beta.setflags(write=False)
        object.__setattr__(self, "steering", st)
        object.__setattr__(self, "overcast_beta", beta)
        object.__setattr__(self, "overcast_relative_rms", rel)
        object.__setattr__(self, "overcast_key_residual", key_res)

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


def image_weights(spec: BasisSpec, suns, b, lamps_gain=1.0) -> np.ndarray:
    """Weights (F, n_images) for the basis images: composed = weights @ images.

    Columns: the K sky images in direction order, then the overcast image (if
    ``spec.overcast_image``), then the lamps image (if ``spec.lamps_image``, weight
    ``lamps_gain``, a number or (F,)).  Without an overcast image the overcast part is
    ``overcast_scale * beta`` on the sky images (section 4.4's v0).
    """
    s = as_sun_vectors(suns)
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
