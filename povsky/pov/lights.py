"""Light definitions: what one render is lit by, as plain data (no POV-Ray here).

A basis light is ``L2(u) * P(u . s_i)`` (eq. 10): the sky model's gradation times the fitted
polynomial aimed at a basis direction. A direct light is the sky itself for one sun: the exact
clear sky (eq. 9), its polynomial approximation (eq. 11), the overcast sky (eq. 8) or their
mix for a cloudiness b (section 4.4), scaled as ``povsky.sky.scales.sky_scales`` says, so a
composite and a direct render of the same sky agree pixel for pixel.

Directions are in the math frame (x east, y north, z up). ``Light.to_dict`` is canonical: the
bake keys each image by it, so any later request reuses an image already rendered.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from povsky.sky import models as sky_models
from povsky.sky.fit import SkyPolynomial

_T_GRID = np.linspace(-1.0, 1.0, 20001)


def _floats(values) -> list[float] | None:
    return None if values is None else [float(v) for v in values]


@dataclass(frozen=True)
class SkyTerm:
    """``weight * gradation(u_z) * directional(u . direction)``, zero below the horizon.

    ``shape``: ``"poly"`` (``coefficients`` = monomial, lowest power first), ``"cie"`` (the CIE
    indicatrix, ``coefficients`` = (c, d, e)) or ``"overcast"`` (``(1 + 2 u_z) / 3``, eq. 8;
    no gradation, no direction).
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
        if self.shape == "overcast":
            return abs(self.weight)
        directional = np.max(np.abs(self._directional(_T_GRID)))
        return abs(self.weight) * sky_models.gradation_max(self._sky()) * float(directional)

    def evaluate(self, u: np.ndarray) -> np.ndarray:
        """The term's radiance at unit directions ``u`` (..., 3), math frame (for tests)."""
        if self.shape == "overcast":
            return self.weight * sky_models.overcast_sky(u)
        t = np.clip(u @ np.asarray(self.direction), -1.0, 1.0)
        return self.weight * sky_models.gradation(self._sky(), u[..., 2]) * self._directional(t)


@dataclass(frozen=True)
class Light:
    """What one render is lit by: sky terms, and whether the scene's own lamps are on."""

    kind: str  # "sky" | "overcast" | "lamps" | "direct"
    terms: tuple[SkyTerm, ...]
    lamps: bool = False
    label: str = ""

    def to_dict(self) -> dict:
        return {"kind": self.kind, "lamps": self.lamps,
                "terms": [t.to_dict() for t in self.terms]}

    def bound(self) -> float:
        return float(sum(t.bound() for t in self.terms))

    @property
    def direction(self) -> list[float] | None:
        if self.kind == "sky":
            return list(self.terms[0].direction)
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


def direct_light(sky: sky_models.CieSky, polynomial: SkyPolynomial | None, sun,
                 clear_scale: float, overcast_scale: float, lamps_gain: float = 0.0) -> Light:
    """The sky for one sun: ``clear_scale * L2 * (P or L3)(u . s) + overcast_scale * (1+2u_z)/3``.

    ``polynomial=None`` gives the exact CIE sky (eq. 9); otherwise its approximation (eq. 11).
    The scales come from ``povsky.sky.scales.sky_scales`` (zenith luminance, L1, cloudiness b).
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
    return Light("direct", tuple(terms), lamps=bool(lamps_gain), label="direct sky")
