"""Light definitions: what one render is lit by, as plain data (no POV-Ray here).

A basis light is ``L2(u) * P(u . s_i)`` (eq. 10): the sky model's gradation times the fitted
polynomial aimed at a basis direction. A direct light is the sky itself for one sun: the exact
clear sky (eq. 9), its polynomial approximation (eq. 11), the overcast sky (eq. 8) or their
mix for a cloudiness b (section 4.4), scaled as ``povsky.sky.scales.sky_scales`` says, so a
composite and a direct render of the same sky agree pixel for pixel.

The sun (:class:`SunBeam`) is a ``parallel`` light source of a given colour from a direction,
optionally with its disc drawn in the sky (a ``disc`` sky term the camera and mirrors see, a
light source itself being invisible).  A :class:`SunStyle` gives it the design of the scene's
own sun (:mod:`povsky.pov.scenesun`, ``--scene-sun replace``): an RGB tint of luminance 1 that
multiplies the beam and its disc, and an :class:`AreaSun` (a soft sun of a given angular
size).  Sun renders come in three kinds: ``sun`` (radiosity
off, with the disc: the direct sun of one frame, exact), ``sun-bare`` (radiosity off, no disc)
and ``sun-total`` (radiosity on, no disc); ``sun-total - sun-bare`` is the light the sun's
beam bounces into the scene (:mod:`povsky.bake.sun`).

Directions are in the math frame (x east, y north, z up). ``Light.to_dict`` is canonical: the
bake keys each image by it, so any later request reuses an image already rendered.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from povsky.daylight.photometry import SUN_DIAMETER_DEG, disc_radiance_per_colour
from povsky.sky import models as sky_models
from povsky.sky.fit import SkyPolynomial

_T_GRID = np.linspace(-1.0, 1.0, 20001)


def _floats(values) -> list[float] | None:
    return None if values is None else [float(v) for v in values]


@dataclass(frozen=True)
class SkyTerm:
    """``weight * gradation(u_z) * directional(u . direction)``, zero below the horizon.

    ``shape``: ``"poly"`` (``coefficients`` = monomial, lowest power first), ``"cie"`` (the CIE
    indicatrix, ``coefficients`` = (c, d, e)), ``"overcast"`` (``(1 + 2 u_z) / 3``, eq. 8;
    no gradation, no direction), ``"disc"`` (the sun's disc: ``weight`` inside the cone of
    half-angle ``coefficients[0]`` degrees around ``direction``, 0 outside; no gradation) or
    ``"ground"`` (the ground glow: ``weight`` for every direction below the horizon,
    ``u_z < 0``, and 0 above; the one term that is not zero below the horizon).
    """

    weight: float
    shape: str
    coefficients: tuple[float, ...] = ()
    direction: tuple[float, float, float] | None = None
    gradation: tuple[float, float] | None = None  # CIE (a, b): phi = 1 + a exp(b / u_z)

    def to_dict(self) -> dict:
        out = {"weight": float(self.weight), "shape": self.shape,
               "coefficients": [float(c) for c in self.coefficients],
               "direction": _floats(self.direction), "gradation": _floats(self.gradation)}
        if self.shape == "disc":  # drawn as an object radiosity does not see (pov.skysdl)
            out["drawn"] = "no_radiosity object"
        return out

    def _sky(self) -> sky_models.CieSky:
        """The term's CIE sky: its gradation (a, b) and, for ``cie`` terms, its indicatrix."""
        a, b = self.gradation
        c, d, e = self.coefficients if self.shape == "cie" else (0.0, -1.0, 0.0)
        return sky_models.CieSky(a=a, b=b, c=c, d=d, e=e, name="term")

    def _directional(self, t: np.ndarray) -> np.ndarray:
        if self.shape == "poly":
            return np.polynomial.polynomial.polyval(t, self.coefficients)
        return sky_models.indicatrix(self._sky(), t)

    def bound(self) -> float:
        """An upper bound of the term's radiance over the upper hemisphere."""
        if self.shape in ("overcast", "disc", "ground"):
            return abs(self.weight)
        directional = np.max(np.abs(self._directional(_T_GRID)))
        return abs(self.weight) * sky_models.gradation_max(self._sky()) * float(directional)

    def evaluate(self, u: np.ndarray) -> np.ndarray:
        """The term's radiance at unit directions ``u`` (..., 3), math frame (for tests)."""
        if self.shape == "overcast":
            return self.weight * sky_models.overcast_sky(u)
        if self.shape == "ground":
            return np.where(np.asarray(u)[..., 2] < 0, float(self.weight), 0.0)
        if self.shape == "disc":
            cos_r = np.cos(np.radians(self.coefficients[0]))
            inside = (u @ np.asarray(self.direction)) >= cos_r
            return np.where(inside & (u[..., 2] > 0), self.weight, 0.0)
        t = np.clip(u @ np.asarray(self.direction), -1.0, 1.0)
        return self.weight * sky_models.gradation(self._sky(), u[..., 2]) * self._directional(t)


@dataclass(frozen=True)
class AreaSun:
    """A soft sun: POV-Ray's ``area_light`` with these options, of angular size ``size_deg``
    (the full angle each axis spans, seen from the scene), its axes across the sun's direction."""

    size_deg: tuple[float, float]
    samples: tuple[int, int]
    adaptive: int | None = None
    circular: bool = False
    orient: bool = False

    def to_dict(self) -> dict:
        return {"size_deg": [float(v) for v in self.size_deg],
                "samples": [int(v) for v in self.samples], "adaptive": self.adaptive,
                "circular": bool(self.circular), "orient": bool(self.orient)}


@dataclass(frozen=True)
class SunStyle:
    """The design povsky's sun takes from the scene's own sun: ``tint`` (rgb of luminance 1,
    ``0.2126 r + 0.7152 g + 0.0722 b = 1``) and ``area``; ``source`` is where it was found."""

    tint: tuple[float, float, float] | None = None
    area: AreaSun | None = None
    source: str = ""

    def to_dict(self) -> dict:
        return {"tint": _floats(self.tint), "area": self.area.to_dict() if self.area else None,
                "source": self.source}


@dataclass(frozen=True)
class SunBeam:
    """The sun's beam: a ``parallel`` light of ``colour`` shining from ``direction``,
    optionally tinted (``tint``, luminance 1) and soft (``area``)."""

    direction: tuple[float, float, float]  # towards the sun, math frame
    colour: float = 1.0
    tint: tuple[float, float, float] | None = None
    area: AreaSun | None = None
    #: the sun's own colour (linear sRGB of luminance 1, :func:`povsky.sky.colour.sun_rgb`),
    #: multiplying the beam and its disc besides ``tint`` (None: white)
    rgb: tuple[float, float, float] | None = None

    def to_dict(self) -> dict:
        out = {"direction": [float(v) for v in self.direction], "colour": float(self.colour)}
        if self.tint is not None:  # the plain sun keeps the keys it always had
            out["tint"] = [float(v) for v in self.tint]
        if self.rgb is not None:
            out["rgb"] = [float(v) for v in self.rgb]
        if self.area is not None:
            out["area"] = self.area.to_dict()
        return out

    def styled(self, style: SunStyle | None) -> SunBeam:
        """This beam with ``style``'s tint and area (itself for None)."""
        if style is None:
            return self
        return replace(self, tint=style.tint, area=style.area)


@dataclass(frozen=True)
class Light:
    """What one render is lit by: sky terms, the sun's beam, and whether the lamps are on.

    ``radiosity=False`` renders without radiosity (direct light only).  ``scale`` > 1 renders
    every light divided by ``scale`` and multiplies the image back (keeps the sun's disc in
    a direct render below half float's largest value).
    """

    # sky | overcast | ground | lamps | constant | direct | sun | sun-bare | sun-total | escape
    kind: str
    terms: tuple[SkyTerm, ...]
    lamps: bool = False
    label: str = ""
    sun: SunBeam | None = None
    radiosity: bool = True
    scale: float = 1.0
    #: kind ``escape``: what the sky encodes, ``"direction"`` or ``"throughput"``
    escape: str | None = None
    #: a coloured sky: the clear terms (``cie``, ``poly``) times Preetham's colour factor
    #: (:func:`povsky.sky.colour.sky_rgb`) at this turbidity for the sun ``sky_colour_sun``;
    #: overcast terms stay grey (None: every term grey)
    sky_colour: float | None = None
    sky_colour_sun: tuple[float, float, float] | None = None
    #: the share w of that colour: the clear terms times ``1 + w (g - 1)`` (1: the full
    #: colour; a weather frame's clearness share, :func:`povsky.sky.colour.shared_colour`)
    sky_colour_share: float = 1.0
    #: render only this part of the image, ``(x0, y0, x1, y1)`` in the bake's pixels
    #: (half-open), black elsewhere: a direct-sun frame's beam lights only part of an
    #: interior (:mod:`povsky.bake.beamwindow`); None: the whole image
    window: tuple[int, int, int, int] | None = None

    def to_dict(self) -> dict:
        out = {"kind": self.kind, "lamps": self.lamps,
               "terms": [t.to_dict() for t in self.terms]}
        if self.escape is not None:
            out["escape"] = self.escape
        if self.sky_colour is not None:  # grey skies keep the keys they always had
            out["sky_colour"] = {"model": "preetham", "turbidity": float(self.sky_colour),
                                 "sun": _floats(self.sky_colour_sun)}
            if self.sky_colour_share != 1.0:  # the full colour keeps the keys it always had
                out["sky_colour"]["share"] = float(self.sky_colour_share)
        if self.sun is not None:  # sky-only lights keep the keys they always had
            out["sun"] = self.sun.to_dict()
        if not self.radiosity:
            out["radiosity"] = False
        if self.scale != 1.0:
            out["scale"] = float(self.scale)
        if self.window is not None:  # whole-image lights keep the keys they always had
            out["window"] = [int(v) for v in self.window]
        return out

    def bound(self) -> float:
        return float(sum(t.bound() for t in self.terms))

    def with_sun_style(self, style: SunStyle | None) -> Light:
        """This light with its sun in ``style`` (unchanged without a sun or a style)."""
        if self.sun is None or style is None:
            return self
        label = f"{self.label} in the design of the scene's sun at {style.source}".strip()
        return replace(self, sun=self.sun.styled(style), label=label)

    @property
    def direction(self) -> list[float] | None:
        if self.kind == "sky":
            return list(self.terms[0].direction)
        if self.kind.startswith("sun"):
            return list(self.sun.direction)
        return None


def _unit(v) -> tuple[float, float, float]:
    v = np.asarray(v, dtype=float)
    v = v / np.linalg.norm(v)
    return (float(v[0]), float(v[1]), float(v[2]))


def basis_light(sky: sky_models.CieSky, polynomial: SkyPolynomial, direction) -> Light:
    """Basis light ``L2(u) P(u . s_i)`` of eq. (10)."""
    term = SkyTerm(1.0, "poly", tuple(float(c) for c in polynomial.monomial),
                   _unit(direction), (sky.a, sky.b))
    return Light("sky", (term,), label="basis light at ({:+.4f}, {:+.4f}, {:+.4f})".format(
        *_unit(direction)))


def overcast_light() -> Light:
    """The overcast sky of eq. (8) with Lz = 1, rendered as its own image."""
    return Light("overcast", (SkyTerm(1.0, "overcast"),), label="overcast sky")


def ground_light() -> Light:
    """The ground glow's layer: radiance 1 below the horizon, 0 above, rendered as its own
    image (radiosity on, as the sky images).  A frame weights it ``rho_g E_h / pi``
    (:func:`povsky.sky.groundglow.ground_weight`): exact, the glow being linear in the sky."""
    return Light("ground", (ground_term(1.0),), label="ground glow below the horizon")


def ground_term(weight: float) -> SkyTerm:
    """The ground glow as a sky term: radiance ``weight`` below the horizon, 0 above."""
    weight = float(weight)
    if not np.isfinite(weight) or weight < 0:
        raise ValueError(f"a ground glow's radiance is finite and >= 0, got {weight}")
    return SkyTerm(weight, "ground")


def with_ground(light: Light, weight: float) -> Light:
    """``light`` plus a ground glow of radiance ``weight`` below the horizon (itself for 0):
    a direct render of an hour with the same glow the composite gives it."""
    if float(weight) == 0.0:
        return light
    label = f"{light.label} with a ground glow".strip()
    return replace(light, terms=(*light.terms, ground_term(weight)), label=label)


def constant_light() -> Light:
    """The constant layer: no light at all, sky black; the scene's fog and emitting media glow
    (its own copy, :data:`povsky.pov.rewrite.LAYERS`).  Weight 1 in every frame."""
    return Light("constant", (), label="fog and media glow (constant layer)")


def lamps_light() -> Light:
    """The scene's own light sources and emission, the sky black."""
    return Light("lamps", (), lamps=True, label="scene lamps")


#: A direct render with the sun's disc is scaled down by a power of two until the disc's
#: radiance is below this (half float's largest value is 65504).
_HALF_SAFE = 3.0e4


def direct_light(sky: sky_models.CieSky, polynomial: SkyPolynomial | None, sun,
                 clear_scale: float, overcast_scale: float, lamps_gain: float = 0.0,
                 beam_colour: float = 0.0, style: SunStyle | None = None,
                 sky_colour: float | None = None, sun_rgb=None,
                 sky_colour_share: float = 1.0, ground: float = 0.0) -> Light:
    """The sky for one sun: ``clear_scale * L2 * (P or L3)(u . s) + overcast_scale * (1+2u_z)/3``.

    ``polynomial=None`` gives the exact CIE sky (eq. 9); otherwise its approximation (eq. 11).
    The scales come from ``povsky.sky.scales.sky_scales`` (zenith luminance, L1, cloudiness b).
    ``beam_colour`` > 0 adds the sun's beam of that colour (``E_n / pi``,
    :func:`povsky.daylight.photometry.beam_colour`) and its disc: the ground truth of a
    composite with the sun; ``style`` gives that sun the scene's sun's design.
    ``sky_colour``: a turbidity colours the clear sky (Preetham, :class:`Light`);
    ``sun_rgb``: the sun's colour of luminance 1 on its beam and disc.
    ``sky_colour_share``: the share w in [0, 1] of that colour (``1 + w (g - 1)``; 0: grey).
    ``ground`` > 0: a ground glow of that radiance below the horizon (``rho_g E_h / pi``,
    :func:`povsky.sky.groundglow.ground_weight`; 0: none, the keys as they always were).
    """
    if float(ground) != 0.0:
        return with_ground(direct_light(
            sky, polynomial, sun, clear_scale, overcast_scale, lamps_gain, beam_colour, style,
            sky_colour, sun_rgb, sky_colour_share), ground)
    terms = []
    if clear_scale != 0:
        if polynomial is None:
            terms.append(SkyTerm(clear_scale, "cie", (sky.c, sky.d, sky.e), _unit(sun),
                                 (sky.a, sky.b)))
        else:
            terms.append(SkyTerm(clear_scale, "poly",
                                 tuple(float(c) for c in polynomial.monomial), _unit(sun),
                                 (sky.a, sky.b)))
    if overcast_scale != 0:
        terms.append(SkyTerm(overcast_scale, "overcast"))
    if lamps_gain not in (0, 1):
        raise ValueError("a direct render has the lamps on (1) or off (0)")
    if not 0.0 <= float(sky_colour_share) <= 1.0:
        raise ValueError(f"a sky's colour share is in [0, 1], got {sky_colour_share}")
    colour = {} if sky_colour is None or clear_scale == 0 or sky_colour_share == 0 else {
        "sky_colour": float(sky_colour), "sky_colour_sun": _unit(sun),  # overcast: grey
        "sky_colour_share": float(sky_colour_share)}
    if beam_colour <= 0:
        return Light("direct", tuple(terms), lamps=bool(lamps_gain), label="direct sky",
                     **colour)
    disc = float(beam_colour) * disc_radiance_per_colour()
    scale = 1.0
    peak = disc * (max(1.0, *(float(v) for v in sun_rgb)) if sun_rgb is not None else 1.0)
    while peak / scale > _HALF_SAFE:
        scale *= 2.0
    terms.append(sun_disc_term(sun, disc))
    rgb = None if sun_rgb is None else tuple(float(v) for v in sun_rgb)
    return Light("direct", tuple(terms), lamps=bool(lamps_gain), label="direct sky and sun",
                 sun=SunBeam(_unit(sun), float(beam_colour), rgb=rgb), scale=scale, **colour
                 ).with_sun_style(style)


def sun_disc_term(direction, radiance: float, diameter_deg: float = SUN_DIAMETER_DEG) -> SkyTerm:
    """The sun's disc as a sky term of ``radiance`` (what the camera and mirrors see)."""
    return SkyTerm(float(radiance), "disc", (diameter_deg / 2.0,), _unit(direction))


def sun_light(direction, *, kind: str = "sun", style: SunStyle | None = None,
              disc_deg: float = SUN_DIAMETER_DEG, label: str = "direct sun") -> Light:
    """A unit sun (colour 1, irradiance pi in sky units) from ``direction``, sky black.

    ``kind``: ``"sun"`` radiosity off with the disc (the direct sun of a frame; ``disc_deg``
    its diameter), ``"sun-bare"`` radiosity off without the disc, ``"sun-total"`` radiosity
    on without the disc (direct + bounced light).  ``style``: the scene's sun's tint and
    softness (None: the plain white, sharp sun, whose definition and keys are unchanged).
    """
    d = _unit(direction)
    where = "({:+.4f}, {:+.4f}, {:+.4f})".format(*d)
    if kind == "sun":
        light = Light("sun", (sun_disc_term(d, disc_radiance_per_colour(), disc_deg),),
                      sun=SunBeam(d, 1.0), radiosity=False, label=f"{label} at {where}")
    elif kind == "sun-bare":
        light = Light("sun-bare", (), sun=SunBeam(d, 1.0), radiosity=False,
                      label=f"bare sun at {where}")
    elif kind == "sun-total":
        light = Light("sun-total", (), sun=SunBeam(d, 1.0), radiosity=True,
                      label=f"sun with radiosity at {where}")
    else:
        raise ValueError(f"unknown sun light kind {kind!r}")
    return light.with_sun_style(style)


#: The direction encoding of the escape renders: channel c holds ``t_c (ESCAPE_MID +
#: ESCAPE_HALF d_c)`` for the escape direction's math-frame component d_c (east, north, up),
#: inside (0, 1) where POV-Ray's function pattern neither wraps nor clamps.
ESCAPE_MID = 0.5
ESCAPE_HALF = 0.45


def escape_light(what: str) -> Light:
    """A radiosity-off render whose sky encodes where camera rays escape to it.

    ``"direction"``: the sky's colour is the encoded direction (:data:`ESCAPE_MID`,
    :data:`ESCAPE_HALF`); ``"throughput"``: the sky is white, so a pixel holds the
    throughput of its escaping paths (1 where the camera sees the sky, a mirror's or glass's
    colour through them, 0 on every surface: no light, no ambient, no radiosity).
    """
    if what not in ("direction", "throughput"):
        raise ValueError(f"unknown escape render {what!r}")
    return Light("escape", (), radiosity=False, escape=what,
                 label=f"where rays escape to the sky ({what})")
