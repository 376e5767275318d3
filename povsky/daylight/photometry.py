"""The sun's beam in photometric units: Radiance gensky's clear-sky sun, pure numpy.

povsky's clear sky is the CIE clear sky (eq. 9) with gensky's zenith luminance (kcd/m^2, see
:func:`povsky.sky.models.zenith_luminance_clear`); the sun is gensky's too, so sun and sky
come from one named model ("gensky clear sky"):

* solar luminance ``L_sun = 1.5e9 * (1.147 - 0.147 / max(sin(el), 0.16))`` cd/m^2 for a sun
  above the horizon, 0 below it (gensky's ``solarbr`` times its ``SUNEFFICACY``);
* over gensky's sun solid angle of 6e-5 sr that is a direct normal illuminance
  ``E_n = 90 (1.147 - 0.147 / max(sin(el), 0.16))`` klux: 90 klux at the zenith, 76.7 klux at
  30 deg, 20.5 klux at and below 9.2 deg (gensky's floor), 0 at and below the horizon;
* cloudiness b (1 = clear, 0 = overcast, paper section 4.4) scales the beam as it scales the
  clear sky: ``b E_n``; b = 0 has no sun;
* a CIE overcast sky (types 1-5, ``CieSky.overcast``) has no beam whatever b: the sun is
  hidden (``sky=``); the partly cloudy types 6-10 and the clear 11-15 keep ``b E_n``.

Luminous efficacy: gensky's formulas are photometric already (cd/m^2, lux); Radiance itself
stores them as radiance with ``SUNEFFICACY`` = 208 lm/W for the sun and ``SKYEFFICACY`` = 179
lm/W for the sky, which :data:`SUN_EFFICACY` and :data:`SKY_EFFICACY` document for anyone who
needs W/m^2 in Radiance's convention.

Units in a POV-Ray render (measured, POV-Ray 3.7.0.10): a ``sky_sphere`` of radiance ``L``
(emission 1) and a light source of colour ``C`` light a white diffuse surface alike when
``C = L``, i.e. a light of colour ``C`` is an irradiance of ``pi C`` in the sky's units.  So a
beam of ``E_n`` klux is a ``parallel`` light of colour ``E_n / pi`` next to a sky in kcd/m^2
(:func:`beam_colour`), and the sun's disc seen by the camera has the radiance
``E_n / Omega`` over its solid angle ``Omega`` (0.53 deg across, :data:`SUN_DIAMETER_DEG`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from povsky.errors import PovskyError

if TYPE_CHECKING:
    from povsky.sky.models import CieSky

__all__ = [
    "GENSKY_SUN_SOLID_ANGLE",
    "SKY_EFFICACY",
    "SUN_DIAMETER_DEG",
    "SUN_EFFICACY",
    "beam_colour",
    "beam_normal_illuminance",
    "disc_radiance_per_colour",
    "sun_solid_angle",
]

#: The sun's apparent diameter (deg) for its disc in renders.
SUN_DIAMETER_DEG = 0.53
#: gensky's solar solid angle (sr) in its ground illuminance: E_n = L_sun * 6e-5.
GENSKY_SUN_SOLID_ANGLE = 6e-5
#: gensky's solar luminance at the zenith, cd/m^2 (``1.5e9`` in ``solarbr * SUNEFFICACY``).
_GENSKY_SUN_LUMINANCE = 1.5e9
#: Radiance's luminous efficacies (lm/W) of its sun and sky radiance units (gensky.c).
SUN_EFFICACY = 208.0
SKY_EFFICACY = 179.0


def _elevations(elevation_deg) -> np.ndarray:
    el = np.asarray(elevation_deg, dtype=float)
    if not np.all(np.isfinite(el)):
        raise PovskyError("sun elevations must be finite numbers (degrees)")
    return el


def beam_normal_illuminance(elevation_deg, b=1.0, sky: CieSky | None = None) -> np.ndarray:
    """Direct normal illuminance of the sun (klux) at ``elevation_deg``, scaled by b.

    gensky's clear-sky sun: ``90 (1.147 - 0.147 / max(sin el, 0.16))`` klux above the horizon,
    0 at and below it; ``b`` (number or array in [0, 1]) multiplies it.  Under an overcast
    ``sky`` (CIE types 1-5) it is 0 whatever b.
    """
    el = _elevations(elevation_deg)
    bb = np.asarray(b, dtype=float)
    if not np.all(np.isfinite(bb)) or np.any(bb < 0) or np.any(bb > 1):
        raise PovskyError("b (1 = clear, 0 = overcast) must be in [0, 1]")
    sz = np.sin(np.radians(el))
    f = 1.147 - 0.147 / np.maximum(sz, 0.16)
    lum = _GENSKY_SUN_LUMINANCE * GENSKY_SUN_SOLID_ANGLE / 1000.0 * f  # klux
    lit = sz > 0 if sky is None or not sky.overcast else np.zeros_like(sz, dtype=bool)
    return np.where(lit, lum, 0.0) * bb


def beam_colour(elevation_deg, b=1.0, sky: CieSky | None = None) -> np.ndarray:
    """The POV-Ray light colour of the beam next to a sky in kcd/m^2: ``E_n / pi`` (0 under
    an overcast ``sky``)."""
    return beam_normal_illuminance(elevation_deg, b, sky) / np.pi


def sun_solid_angle(diameter_deg: float = SUN_DIAMETER_DEG) -> float:
    """Solid angle (sr) of a disc ``diameter_deg`` across: ``2 pi (1 - cos(d / 2))``."""
    if not (0 < diameter_deg < 90):
        raise PovskyError(f"the sun's diameter must be in (0, 90) degrees, got {diameter_deg}")
    return float(2.0 * np.pi * (1.0 - np.cos(np.radians(diameter_deg) / 2.0)))


def disc_radiance_per_colour(diameter_deg: float = SUN_DIAMETER_DEG) -> float:
    """Radiance of the sun's disc for a light of colour 1 (irradiance pi): ``pi / Omega``.

    For 0.53 deg it is 4.67e4, below half float's largest value (65504), so a unit-colour
    render of the disc stores it exactly enough (the compositor scales it by the colour).
    """
    return float(np.pi / sun_solid_angle(diameter_deg))
