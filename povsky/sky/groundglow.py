"""The ground glow's weight per frame: ``rho_g E_h / pi`` (kcd/m^2), as Radiance's gensky.

A scene without a ground of its own sees povsky's sky as black below the horizon.  gensky
lights that half with a uniform "ground glow" of luminance ``rho_g E_h / pi``: the light a
diffuse ground of reflectance ``rho_g`` (default 0.2) would reflect under the sky and sun,
``E_h`` their global horizontal illuminance.  The glow is linear in the sky, so the basis takes
it exactly: one extra image (:func:`povsky.pov.lights.ground_light`, radiance 1 below the
horizon) weighted per frame by this module's weight.

``E_h = E_h,sky + E_n max(sin(elevation), 0)``: the sky's part from
:func:`povsky.sky.illuminance.horizontal_illuminance` (or a weather hour's own diffuse
horizontal illuminance), the beam's normal illuminance ``E_n`` (klux) projected on the
horizontal.  Units: klux in, kcd/m^2 out (the sky's units).  Pure numpy.
"""

from __future__ import annotations

import numpy as np

from povsky.errors import ParameterError
from povsky.sky.illuminance import horizontal_illuminance
from povsky.sky.models import CieSky
from povsky.sky.scales import DEFAULT_TURBIDITY, as_sun_vectors

__all__ = ["DEFAULT_GROUND_REFLECTANCE", "check_reflectance", "frame_ground_weights",
           "ground_weight"]

#: gensky's default ground reflectance.
DEFAULT_GROUND_REFLECTANCE = 0.2


def check_reflectance(reflectance: float, parameter: str = "ground_reflectance") -> float:
    """``reflectance`` as a float in [0, 1] (ParameterError naming ``parameter`` otherwise)."""
    try:
        rho = float(reflectance)
    except (TypeError, ValueError):
        raise ParameterError(parameter, "expected a ground reflectance from 0 to 1 (0.2 as "
                                        f"gensky); got {reflectance!r}") from None
    if not np.isfinite(rho) or not 0.0 <= rho <= 1.0:
        raise ParameterError(parameter, "expected a ground reflectance from 0 to 1 (0.2 as "
                                        f"gensky); got {reflectance!r}")
    return rho


def _array(name: str, value, shape: tuple[int, ...] | None = None) -> np.ndarray:
    a = np.atleast_1d(np.asarray(value, dtype=float))
    if shape is not None:
        a = np.broadcast_to(a, shape)
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ParameterError(name, "expected illuminances (klux) that are finite and >= 0")
    return a


def ground_weight(sky_horizontal, beam_normal=0.0, suns=None,
                  reflectance: float = DEFAULT_GROUND_REFLECTANCE) -> np.ndarray:
    """The ground image's weight per frame, (F,): ``rho (E_h,sky + E_n max(s_z, 0)) / pi``.

    ``sky_horizontal`` (F,) the sky's horizontal illuminance (klux, sun excluded);
    ``beam_normal`` (F,) or a number, the beam's normal illuminance (klux); ``suns`` (F, 3)
    math-frame sun directions (needed when any beam is non-zero: its projection ``s_z``, 0 for a
    sun below the horizon).  ``reflectance`` in [0, 1].
    """
    rho = check_reflectance(reflectance)
    e_sky = _array("sky_horizontal", sky_horizontal)
    e_n = _array("beam_normal", beam_normal, e_sky.shape)
    if suns is None:
        if np.any(e_n > 0):
            raise ParameterError("suns", "a beam needs the sun's directions (its elevation)")
        sin_el = np.zeros_like(e_sky)
    else:
        s = as_sun_vectors(suns)
        if s.shape[0] != e_sky.shape[0]:
            raise ParameterError("suns", f"expected {e_sky.shape[0]} sun directions, one per "
                                         f"frame; got {s.shape[0]}")
        sin_el = np.maximum(s[:, 2] / np.linalg.norm(s, axis=1), 0.0)
    return rho * (e_sky + e_n * sin_el) / np.pi


def frame_ground_weights(sky: CieSky, suns, b=1.0, beam_normal=0.0,
                         reflectance: float = DEFAULT_GROUND_REFLECTANCE,
                         turbidity: float = DEFAULT_TURBIDITY) -> np.ndarray:
    """:func:`ground_weight` of povsky's composed sky (``sky`` at cloudiness ``b``, the
    scales of :func:`povsky.sky.scales.sky_scales`) and the beam ``beam_normal`` (klux,
    :func:`povsky.daylight.photometry.beam_normal_illuminance`), per frame (F,)."""
    rho = check_reflectance(reflectance)
    s = as_sun_vectors(suns)
    e_sky = horizontal_illuminance(sky, s, b, turbidity=turbidity)
    return ground_weight(e_sky, beam_normal, s, rho)
