"""Absolute units of a composite: luminance in cd/m^2, and each frame's illuminances in lux.

The chain of units (every link is a module of povsky's own):

1. **The sky** of a frame is gensky's CIE sky in **kcd/m^2**: zenith luminance
   (:func:`povsky.sky.models.zenith_luminance_clear`, gensky's formula) times the CIE
   gradation and indicatrix; the frame's clear and overcast scales
   (:func:`povsky.sky.scales.sky_scales`) are in kcd/m^2.
2. **The basis images are relative**: each is rendered under a basis light of unit scale
   (``L2(u) P(u . s_i)``, the overcast ``(1 + 2 u_z)/3``).  A frame's weights
   (:func:`povsky.sky.weights.image_weights`) carry the scales, so ``weights @ basis`` is the
   frame in the sky's units.  With colour (:mod:`povsky.sky.colourfit`) each channel's
   weights are fitted to the sky's linear-sRGB radiance whose Rec. 709 luminance
   ``Y = 0.2126 R + 0.7152 G + 0.0722 B`` is the grey sky's (Preetham's chromaticity at the
   CIE luminance).
3. **The sun** is gensky's: direct normal illuminance ``E_n`` (klux,
   :func:`povsky.daylight.photometry.beam_normal_illuminance`), drawn as a POV-Ray light of
   colour ``E_n / pi`` (:func:`~povsky.daylight.photometry.beam_colour`): in POV-Ray a light
   of colour ``C`` lights a white diffuse surface as a sky of radiance ``C`` does, i.e. it is
   an irradiance ``pi C`` in the sky's units (measured, :mod:`povsky.daylight.photometry`).
4. **A pixel** then is the radiance the camera sees in the sky's units: a white Lambertian
   surface (POV-Ray ``diffuse 1``) under a sky of radiance ``L`` shows ``L``; under the beam
   ``E_n cos(i) / pi``; the sky seen directly (exact, :mod:`povsky.compose.exactsky`) shows
   its model luminance.  So a composite is luminance in **kcd/m^2** and
   ``Y * LUMINANCE_SCALE`` is cd/m^2 (:data:`LUMINANCE_SCALE` = 1000).

An absolute EXR (``still --exr``, ``animate --frames-format exr``) stores
``rgb * LUMINANCE_SCALE`` (float32: the sun's disc, ~1e9 cd/m^2, would overflow half
float) with the header attributes ``povsky:units`` (``cd/m^2``), ``povsky:luminance_scale``
(cd/m^2 per pixel value: 1 here; 1000 in the composite's own ``still -o x.exr``, whose pixels
stay in the direct renders' units for comparison) and ``povsky:luminance`` (the Y weights).
``tests/compose/test_daylighting.py`` reads them back and checks that the pixels where the
camera sees the sky carry the model sky's luminance in cd/m^2.

:func:`frame_illuminances`: each frame's sun and sky illuminances (lux) for the plot beside a
video (:mod:`povsky.compose.plot`) and the weights table.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LUMINANCE_SCALE", "LUMA_TEXT", "UNITS", "absolute_metadata", "frame_illuminances",
           "weather_illuminances",
           "luminance_cd"]

#: cd/m^2 per composite unit (the composite is in kcd/m^2).
LUMINANCE_SCALE = 1000.0
#: What the absolute EXR's pixels are.
UNITS = "cd/m^2"
#: How luminance is taken from linear sRGB.
LUMA_TEXT = "Y = 0.2126 R + 0.7152 G + 0.0722 B (Rec. 709, linear sRGB primaries)"
_LUMA = np.array([0.2126, 0.7152, 0.0722])


def luminance_cd(rgb: np.ndarray) -> np.ndarray:
    """Luminance in cd/m^2 of a composite's linear RGB (..., 3) in the composite's units."""
    return (np.asarray(rgb, dtype=np.float64) @ _LUMA) * LUMINANCE_SCALE


def absolute_metadata(scale: float = 1.0) -> dict:
    """EXR header attributes of an image whose pixel value times ``scale`` is cd/m^2
    (1: cd/m^2; :data:`LUMINANCE_SCALE`: the composite's own kcd/m^2)."""
    units = {1.0: UNITS, LUMINANCE_SCALE: "kcd/m^2"}.get(float(scale), f"{scale:g} {UNITS}")
    return {"units": units, "luminance_scale": float(scale), "luminance": LUMA_TEXT,
            "units_chain": ("gensky CIE sky (kcd/m^2) x relative basis images x gensky sun "
                            "(E_n/pi) -> composite in kcd/m^2; x luminance_scale -> cd/m^2")}


#: The sky's horizontal illuminance depends on the sun's elevation alone (the sky turns with
#: the sun's azimuth): it is tabulated on this grid (deg) and interpolated (cubic).
#: Below it (frames at night with ``keep_night``; gensky's zenith luminance reaches 0 at about
#: -14 deg) the quadrature itself is used.
_ELEVATION_GRID = np.concatenate([np.arange(-1.0, 10.0, 0.25), np.arange(10.0, 90.01, 1.0)])


def weather_illuminances(timeline) -> dict[str, np.ndarray]:
    """:func:`frame_illuminances` of a weather file's day (a
    :class:`povsky.compose.weathersky.WeatherTimeline`): the file's beam (DNI x the Perez
    direct efficacy) and each frame's Perez sky (DHI x the diffuse efficacy), in lux."""
    from povsky.daylight.frames import math_to_compass

    _, el = math_to_compass(np.asarray(timeline.suns, dtype=float).reshape(-1, 3))
    el = np.atleast_1d(np.asarray(el, dtype=float))
    normal = np.asarray(timeline.beam, dtype=float).reshape(-1) * 1000.0
    sky = np.array([f.sky.diffuse_illuminance if f.sky is not None else 0.0
                    for f in timeline.weather], dtype=float) * 1000.0
    horizontal = normal * np.maximum(np.sin(np.radians(el)), 0.0)
    return {"sun_normal": normal, "sun_horizontal": horizontal, "sky_horizontal": sky,
            "global_horizontal": horizontal + sky, "elevation": el}


def frame_illuminances(bake, suns, b, sky=None) -> dict[str, np.ndarray]:
    """Per frame (F,): ``sun_normal``, ``sun_horizontal``, ``sky_horizontal`` and
    ``global_horizontal`` illuminance in lux (gensky's clear-sky sun and the bake's CIE sky
    scaled by b, :func:`povsky.sky.illuminance.horizontal_illuminance`), and ``elevation``.
    ``sky``: the frames' own CIE sky (a ``CieSky``) instead of the bake's; an overcast type
    (1-5) has no sun and the overcast zenith luminance.

    The sky's integral is tabulated over elevation (a quadrature per frame would dominate a
    year) and interpolated: within 1e-4 of the quadrature per frame
    (tested)."""
    from scipy.interpolate import CubicSpline

    from povsky.daylight.frames import compass_to_math, math_to_compass
    from povsky.daylight.photometry import beam_normal_illuminance
    from povsky.sky.illuminance import horizontal_illuminance, overcast_horizontal_factor
    from povsky.sky.scales import sky_scales

    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    bb = np.broadcast_to(np.asarray(b, dtype=float), (s.shape[0],))
    _, el = math_to_compass(s)
    el = np.atleast_1d(np.asarray(el, dtype=float))
    spec = bake.spec
    model = spec.sky if sky is None else sky
    grid = np.stack([compass_to_math(180.0, float(e)) for e in _ELEVATION_GRID])
    clear_g, _ = sky_scales(model, grid, 1.0, turbidity=spec.turbidity)
    e_g = horizontal_illuminance(model, grid, 1.0, spec.turbidity)
    unit = np.where(clear_g > 0, e_g / np.where(clear_g > 0, clear_g, 1.0), 0.0)
    ok = clear_g > 0
    spline = CubicSpline(_ELEVATION_GRID[ok], unit[ok])
    clear, overcast = sky_scales(model, s, bb, turbidity=spec.turbidity)
    lo = float(_ELEVATION_GRID[ok][0])
    integral = spline(np.clip(el, lo, 90.0))
    sky = (clear * integral + overcast * overcast_horizontal_factor()) * 1000.0
    low = (el < lo) & (clear > 0)
    if low.any():
        sky[low] = horizontal_illuminance(model, s[low], bb[low], spec.turbidity) * 1000.0
    normal = beam_normal_illuminance(el, bb, model) * 1000.0
    horizontal = normal * np.maximum(np.sin(np.radians(el)), 0.0)
    return {"elevation": el, "sun_normal": normal, "sun_horizontal": horizontal,
            "sky_horizontal": sky, "global_horizontal": horizontal + sky}
