"""Light definitions: what one render is lit by, as plain data (no POV-Ray here).

A basis light is ``L2(u) * P(u . s_i)`` (eq. 10): the sky model's gradation times the fitted
polynomial aimed at a basis direction. A direct light is the sky itself for one sun: the exact
clear sky (eq. 9), its polynomial approximation (eq. 11), the overcast sky (eq. 8) or their
mix for a cloudiness b (section 4.4), scaled as ``povsky.sky.scales.sky_scales`` says, so a
composite and a direct render of the same sky agree pixel for pixel.

The sun (:class:`SunBeam`) is a ``parallel`` light source of a given colour from a direction,
optionally with its disc drawn in the sky (a ``disc`` sky term the camera and mirrors see, a
light source itself being invisible).  Sun renders come in three kinds: ``sun`` (radiosity
off, with the disc: the direct sun of one frame, exact), ``sun-bare`` (radiosity off, no disc)
and ``sun-total`` (radiosity on, no disc); ``sun-total - sun-bare`` is the light the sun's
beam bounces into the scene (:mod:`povsky.bake.sun`).

Directions are in the math frame (x east, y north, z up). ``Light.to_dict`` is canonical: the
bake keys each image by it, so any later request reuses an image already rendered.
"""

from __future__ import annotations

from dataclasses import dataclass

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
    no gradation, no direction) or ``"disc"`` (the sun's disc: ``weight`` inside the cone of
    half-angle ``coefficients[0]`` degrees around ``direction``, 0 outside; no gradation).
    """

    weight: float
    shape: str
    coefficients: tuple[float, ...] = ()
    direction: tuple[float, float, float] | None = None
    gradation: tuple[float, float] | None = None  # CIE (a, b): phi = 1 + a exp(b / u_z)

    def to_dict(self) -> dict:
        return {"weight": float(self.weight), "shape": self.shape,
                "coefficients": [float(c) for c in self.coefficients],
                "direction": _floats(self.direction), "gradation": _floats(self.gradation)}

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
        if self.shape in ("overcast", "disc"):
            return abs(self.weight)
        directional = np.max(np.abs(self._directional(_T_GRID)))
        return abs(self.weight) * sky_models.gradation_max(self._sky()) * float(directional)

    def evaluate(self, u: np.ndarray) -> np.ndarray:
        """The term's radiance at unit directions ``u`` (..., 3), math frame (for tests)."""
        if self.shape == "overcast":
            return self.weight * sky_models.overcast_sky(u)
        if self.shape == "disc":
            cos_r = np.cos(np.radians(self.coefficients[0]))
            inside = (u @ np.asarray(self.direction)) >= cos_r
            return np.where(inside & (u[..., 2] > 0), self.weight, 0.0)
        t = np.clip(u @ np.asarray(self.direction), -1.0, 1.0)
        return self.weight * sky_models.gradation(self._sky(), u[..., 2]) * self._directional(t)


@dataclass(frozen=True)
class SunBeam:
    """The sun's beam: a ``parallel`` light of ``colour`` shining from ``direction``."""

    direction: tuple[float, float, float]  # towards the sun, math frame
    colour: float = 1.0

    def to_dict(self) -> dict:
        return {"direction": [float(v) for v in self.direction], "colour": float(self.colour)}


@dataclass(frozen=True)
class Light:
    """What one render is lit by: sky terms, the sun's beam, and whether the lamps are on.

    ``radiosity=False`` renders without radiosity (direct light only).  ``scale`` > 1 renders
    every light divided by ``scale`` and multiplies the image back (keeps the sun's disc in
    a direct render below half float's largest value).
    """

    kind: str  # "sky" | "overcast" | "lamps" | "direct" | "sun" | "sun-bare" | "sun-total"
    terms: tuple[SkyTerm, ...]
    lamps: bool = False
    label: str = ""
    sun: SunBeam | None = None
    radiosity: bool = True
    scale: float = 1.0

    def to_dict(self) -> dict:
        out = {"kind": self.kind, "lamps": self.lamps,
               "terms": [t.to_dict() for t in self.terms]}
        if self.sun is not None:  # sky-only lights keep the keys they always had
            out["sun"] = self.sun.to_dict()
        if not self.radiosity:
            out["radiosity"] = False
        if self.scale != 1.0:
            out["scale"] = float(self.scale)
        return out

    def bound(self) -> float:
        return float(sum(t.bound() for t in self.terms))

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


def lamps_light() -> Light:
    """The scene's own light sources and emission, the sky black."""
    return Light("lamps", (), lamps=True, label="scene lamps")


#: A direct render with the sun's disc is scaled down by a power of two until the disc's
#: radiance is below this (half float's largest value is 65504).
_HALF_SAFE = 3.0e4


def direct_light(sky: sky_models.CieSky, polynomial: SkyPolynomial | None, sun,
                 clear_scale: float, overcast_scale: float, lamps_gain: float = 0.0,
                 beam_colour: float = 0.0) -> Light:
    """The sky for one sun: ``clear_scale * L2 * (P or L3)(u . s) + overcast_scale * (1+2u_z)/3``.

    ``polynomial=None`` gives the exact CIE sky (eq. 9); otherwise its approximation (eq. 11).
    The scales come from ``povsky.sky.scales.sky_scales`` (zenith luminance, L1, cloudiness b).
    ``beam_colour`` > 0 adds the sun's beam of that colour (``E_n / pi``,
    :func:`povsky.daylight.photometry.beam_colour`) and its disc: the ground truth of a
    composite with the sun.
    """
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
    if beam_colour <= 0:
        return Light("direct", tuple(terms), lamps=bool(lamps_gain), label="direct sky")
    disc = float(beam_colour) * disc_radiance_per_colour()
    scale = 1.0
    while disc / scale > _HALF_SAFE:
        scale *= 2.0
    terms.append(sun_disc_term(sun, disc))
    return Light("direct", tuple(terms), lamps=bool(lamps_gain), label="direct sky and sun",
                 sun=SunBeam(_unit(sun), float(beam_colour)), scale=scale)


def sun_disc_term(direction, radiance: float, diameter_deg: float = SUN_DIAMETER_DEG) -> SkyTerm:
    """The sun's disc as a sky term of ``radiance`` (what the camera and mirrors see)."""
    return SkyTerm(float(radiance), "disc", (diameter_deg / 2.0,), _unit(direction))


def sun_light(direction, *, kind: str = "sun") -> Light:
    """A unit sun (colour 1, irradiance pi in sky units) from ``direction``, sky black.

    ``kind``: ``"sun"`` radiosity off with the disc (the direct sun of a frame),
    ``"sun-bare"`` radiosity off without the disc, ``"sun-total"`` radiosity on without the
    disc (direct + bounced light).
    """
    d = _unit(direction)
    beam = SunBeam(d, 1.0)
    where = "({:+.4f}, {:+.4f}, {:+.4f})".format(*d)
    if kind == "sun":
        return Light("sun", (sun_disc_term(d, disc_radiance_per_colour()),), sun=beam,
                     radiosity=False, label=f"direct sun at {where}")
    if kind == "sun-bare":
        return Light("sun-bare", (), sun=beam, radiosity=False, label=f"bare sun at {where}")
    if kind == "sun-total":
        return Light("sun-total", (), sun=beam, radiosity=True,
                     label=f"sun with radiosity at {where}")
    raise ValueError(f"unknown sun light kind {kind!r}")
