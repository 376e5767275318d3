"""Sky models of the separable form ``phi(u_z) * f(u . s)`` (paper section 4).

A sky model is data (:class:`CieSky`, the five CIE coefficients) plus two functions:
the gradation ``L2(u_z) = phi(Z)`` and the indicatrix ``L3(t) = f(arccos t)`` (section 4.3).
The paper's clear sky, eq. (9), is CIE general sky type 12; its overcast sky is eq. (8).

Frames and conventions: math frame (x = east, y = north, z = up); ``u`` is the viewing
direction on the sky, ``s`` the unit vector to the sun; all skies are returned **relative to
their zenith luminance** (``Lz = 1``), zenith luminances in kcd/m^2 are separate functions.

Below the horizon (``u_z <= 0``) every sky is 0 (black): the CIE gradation diverges there for
``a < 0`` (``docs/pov-facts.md``), so it is defined as 0 instead.  A sun below the horizon
(``s_z < 0``) is allowed everywhere: the CIE formulas stay finite (``f`` is positive on the
whole sphere for all 15 types, so :func:`l1` is finite), and the zenith luminances fall to 0 as
documented below.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from povsky.errors import PovskyError

__all__ = [
    "CieSky",
    "CIE_SKIES",
    "CLEAR",
    "gradation",
    "gradation_max",
    "indicatrix",
    "l1",
    "clear_sky",
    "overcast_sky",
    "zenith_luminance_clear",
    "zenith_luminance_overcast",
    "parse_sky_model",
    "CLEAR_ZENITH_MAX_ELEVATION_DEG",
    "OVERCAST_TWILIGHT_DEG",
    "OVERCAST_TYPES",
    "zenith_luminance",
]


@dataclass(frozen=True)
class CieSky:
    """CIE general sky (ISO 15469:2004 / CIE S 011/E:2003) coefficients.

    ``phi(Z) = 1 + a exp(b / cos Z)`` (gradation) and
    ``f(chi) = 1 + c (exp(d chi) - exp(d pi/2)) + e cos^2 chi`` (indicatrix).
    ``b`` must be negative (so that ``phi = 1`` at the horizon) and ``phi`` must be
    non-negative on the upper hemisphere.

    ``overcast``: one of the overcast types 1-5 (ISO 15469 groups 1-5 as overcast skies,
    6-10 partly cloudy, 11-15 clear): such a sky has no sun's beam (whatever the cloudiness b)
    and the overcast zenith luminance (:func:`zenith_luminance_overcast`), not the clear one.
    """

    a: float
    b: float
    c: float
    d: float
    e: float
    name: str = "custom"
    overcast: bool = False

    def __post_init__(self) -> None:
        vals = (self.a, self.b, self.c, self.d, self.e)
        if not all(np.isfinite(v) for v in vals):
            raise PovskyError(f"sky {self.name!r}: coefficients must be finite, got {vals}")
        if not self.b < 0:
            raise PovskyError(
                f"sky {self.name!r}: gradation coefficient b must be negative, got {self.b}"
            )
        if 1.0 + self.a * np.exp(self.b) < 0:
            raise PovskyError(f"sky {self.name!r}: gradation 1 + a exp(b/u_z) goes negative")


_CIE_TABLE = {
    # type: (a, b, c, d, e, description)
    1: (4.0, -0.7, 0.0, -1.0, 0.0, "CIE 1: overcast, steep gradation, uniform azimuth"),
    2: (4.0, -0.7, 2.0, -1.5, 0.15, "CIE 2: overcast, steep gradation, slight brightening to sun"),
    3: (1.1, -0.8, 0.0, -1.0, 0.0, "CIE 3: overcast, moderate gradation, uniform azimuth"),
    4: (1.1, -0.8, 2.0, -1.5, 0.15, "CIE 4: overcast, moderate gradation, slight brightening"),
    5: (0.0, -1.0, 0.0, -1.0, 0.0, "CIE 5: sky of uniform luminance"),
    6: (0.0, -1.0, 2.0, -1.5, 0.15, "CIE 6: partly cloudy, no gradation, slight brightening"),
    7: (0.0, -1.0, 5.0, -2.5, 0.3, "CIE 7: partly cloudy, no gradation, brighter circumsolar"),
    8: (0.0, -1.0, 10.0, -3.0, 0.45, "CIE 8: partly cloudy, no gradation, distinct solar corona"),
    9: (-1.0, -0.55, 2.0, -1.5, 0.15, "CIE 9: partly cloudy, obscured sun"),
    10: (-1.0, -0.55, 5.0, -2.5, 0.3, "CIE 10: partly cloudy, brighter circumsolar region"),
    11: (-1.0, -0.55, 10.0, -3.0, 0.45, "CIE 11: white-blue sky, distinct solar corona"),
    12: (-1.0, -0.32, 10.0, -3.0, 0.45, "CIE 12: standard clear sky, low turbidity"),
    13: (-1.0, -0.32, 16.0, -3.0, 0.3, "CIE 13: standard clear sky, polluted atmosphere"),
    14: (-1.0, -0.15, 16.0, -3.0, 0.3, "CIE 14: cloudless turbid sky, broad solar corona"),
    15: (-1.0, -0.15, 24.0, -2.8, 0.15, "CIE 15: white-blue turbid sky, broad solar corona"),
}

#: CIE types 1 to this one are overcast skies (ISO 15469:2004): no beam, overcast zenith.
OVERCAST_TYPES = 5

#: The 15 CIE general sky types, keyed by type number.
CIE_SKIES: dict[int, CieSky] = {
    k: CieSky(a=v[0], b=v[1], c=v[2], d=v[3], e=v[4], name=v[5], overcast=k <= OVERCAST_TYPES)
    for k, v in _CIE_TABLE.items()
}

#: The paper's clear sky, eq. (9): CIE type 12.  ``1 + c(exp(d pi/2)...)`` gives the printed
#: 0.91 (0.9102) and ``phi(zenith) = 1 - exp(-0.32)`` the printed 0.274 (0.2739).
CLEAR: CieSky = CIE_SKIES[12]

#: Above this sun elevation the clear-sky zenith luminance is held constant (see
#: :func:`zenith_luminance_clear`).
CLEAR_ZENITH_MAX_ELEVATION_DEG = 85.0

#: The overcast zenith luminance falls linearly from its horizon value to 0 at this elevation
#: (civil twilight; see :func:`zenith_luminance_overcast`).
OVERCAST_TWILIGHT_DEG = -6.0


def gradation(sky: CieSky, uz) -> np.ndarray:
    """Gradation ``L2 = phi(Z) = 1 + a exp(b / u_z)`` (section 4.3; eq. (9)'s second factor).

    Defined as 0 for ``u_z <= 0`` (below the horizon, and exactly on it); never NaN/Inf.
    ``b < 0``, so ``exp(b / u_z)`` underflows harmlessly to 0 for tiny positive ``u_z``
    and ``phi -> 1`` at the horizon.  NaN inputs give 0.
    """
    uz = np.asarray(uz, dtype=float)
    above = uz > 0
    safe = np.where(above, uz, 1.0)
    with np.errstate(over="ignore", divide="ignore", under="ignore"):
        ratio = sky.b / safe  # -> -inf for subnormal u_z, exp gives 0
        val = 1.0 + sky.a * np.exp(ratio)
    return np.where(above, val, 0.0)


def gradation_max(sky: CieSky) -> float:
    """``sup phi(u_z)`` over ``u_z`` in (0, 1].

    With ``b < 0``, ``exp(b/u_z)`` increases with ``u_z``, so ``phi`` is monotone: for
    ``a <= 0`` the sup is the horizon limit 1, for ``a > 0`` it is the zenith value
    ``1 + a exp(b)``.  Computed as ``max(1, phi(1))``.
    """
    return float(max(1.0, 1.0 + sky.a * np.exp(sky.b)))


def _f_of_chi(sky: CieSky, chi: np.ndarray, t: np.ndarray) -> np.ndarray:
    return 1.0 + sky.c * (np.exp(sky.d * chi) - np.exp(sky.d * np.pi / 2)) + sky.e * t * t


def indicatrix(sky: CieSky, t) -> np.ndarray:
    """Indicatrix ``L3(t) = f(arccos t) = 1 + c(exp(d chi) - exp(d pi/2)) + e t^2``.

    Section 4.3 / eq. (9)'s third factor, ``t = u . s`` the cosine of the angle to the sun,
    clamped into [-1, 1] before ``arccos`` (rounding of unit vectors).
    """
    t = np.clip(np.asarray(t, dtype=float), -1.0, 1.0)
    return _f_of_chi(sky, np.arccos(t), t)


def _unit(s, what: str) -> np.ndarray:
    s = np.asarray(s, dtype=float)
    if s.ndim == 0 or s.shape[-1] != 3:
        raise PovskyError(f"{what} must have shape (..., 3), got {s.shape}")
    scale = np.max(np.abs(s), axis=-1, keepdims=True)
    if not np.all(np.isfinite(scale)) or np.any(scale == 0):
        raise PovskyError(f"{what} must be finite and non-zero")
    n = s / scale
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def _angle(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angle between unit vectors, accurate also near 0 and pi (atan2 form), and its cosine."""
    cos = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    sin = np.linalg.norm(np.cross(a, b), axis=-1)
    return np.arctan2(sin, cos), cos


def _l1_unit(sky: CieSky, s: np.ndarray) -> np.ndarray:
    chi, sz = _angle(s, np.array([0.0, 0.0, 1.0]))
    return 1.0 / (gradation(sky, 1.0) * _f_of_chi(sky, chi, sz))


def l1(sky: CieSky, s) -> np.ndarray:
    """``L1(s) = 1 / (L2(zenith) L3(s_z))``: the paper's L1 (section 4.3) without ``Lz``.

    With it ``l1(s) * L2(u_z) * L3(u . s)`` is 1 at the zenith, the CIE normalisation
    ``f(chi) phi(Z) / (f(Zs) phi(0))``.  Vectorised over ``s`` (..., 3), which need not be unit.
    Finite for suns below the horizon (``f > 0`` on the whole sphere).
    """
    return _l1_unit(sky, _unit(s, "sun vectors"))


def clear_sky(u, s, sky: CieSky = CLEAR) -> np.ndarray:
    """Sky luminance relative to the zenith: ``l1(s) L2(u_z) L3(u . s)`` (eq. (9), ``Lz = 1``).

    ``u`` and ``s`` (..., 3) are broadcast against each other and normalised; the angle
    between them is computed in the atan2 form (accurate close to the sun).  0 below the
    horizon (``u_z <= 0``).
    """
    u = _unit(u, "view vectors")
    s = _unit(s, "sun vectors")
    chi, t = _angle(u, s)
    return _l1_unit(sky, s) * gradation(sky, u[..., 2]) * _f_of_chi(sky, chi, t)


def overcast_sky(u) -> np.ndarray:
    """Overcast sky, eq. (8) with ``Lz = 1``: ``(1 + 2 u_z) / 3`` for ``u_z > 0``, else 0."""
    uz = np.asarray(u, dtype=float)[..., 2]
    return np.where(uz > 0, (1.0 + 2.0 * uz) / 3.0, 0.0)


def zenith_luminance_clear(elevation_deg, turbidity: float = 2.45) -> np.ndarray:
    """Clear-sky zenith luminance in kcd/m^2 (Radiance gensky).

    ``max(0, (1.376 T - 1.81) tan(alt) + 0.38)``.  ``tan`` diverges at the zenith and the
    fit is not meant for a sun overhead, so the elevation is clipped into
    [-90, ``CLEAR_ZENITH_MAX_ELEVATION_DEG``] (85 deg: 18.2 kcd/m^2 at T = 2.45), constant
    (and continuous) above it.  Below the horizon the formula is kept (gensky's "negative
    results set to 0"): it reaches 0 at ``tan(alt) = -0.38 / (1.376 T - 1.81)``, -13.7 deg for
    T = 2.45.  Vectorised; NaN elevations give 0.  ``turbidity`` must exceed 1.81/1.376 (1.315),
    below which the formula would darken the zenith as the sun rises.
    """
    if not np.isfinite(turbidity) or not turbidity > 1.81 / 1.376:
        raise PovskyError(f"turbidity must be a finite number > 1.316, got {turbidity}")
    el = np.asarray(elevation_deg, dtype=float)
    el = np.clip(np.nan_to_num(el, nan=-90.0), -90.0, CLEAR_ZENITH_MAX_ELEVATION_DEG)
    val = (1.376 * turbidity - 1.81) * np.tan(np.radians(el)) + 0.38
    return np.maximum(0.0, val)


def zenith_luminance_overcast(elevation_deg) -> np.ndarray:
    """Overcast zenith luminance in kcd/m^2 (Radiance gensky): ``8.6 sin(alt) + 0.123``.

    For ``alt >= 0`` the gensky formula.  Below the horizon (our choice; gensky's formula would
    hit 0 already at -0.8 deg): a linear fall from the horizon value 0.123 to 0 at
    ``OVERCAST_TWILIGHT_DEG`` (-6 deg, end of civil twilight), 0 below.  Continuous,
    never negative; elevations are clipped into [-90, 90]; NaN gives 0.
    """
    el = np.asarray(elevation_deg, dtype=float)
    el = np.clip(np.nan_to_num(el, nan=-90.0), -90.0, 90.0)
    day = 8.6 * np.sin(np.radians(np.maximum(el, 0.0))) + 0.123
    twilight = 0.123 * np.clip(1.0 - el / OVERCAST_TWILIGHT_DEG, 0.0, 1.0)
    return np.where(el >= 0, day, twilight)


def zenith_luminance(sky: CieSky, elevation_deg, turbidity: float = 2.45) -> np.ndarray:
    """The zenith luminance (kcd/m^2) of ``sky``'s own part of a frame: the overcast one
    (:func:`zenith_luminance_overcast`) for an overcast type (1-5), else gensky's clear one
    (:func:`zenith_luminance_clear`)."""
    if sky.overcast:
        return zenith_luminance_overcast(elevation_deg)
    return zenith_luminance_clear(elevation_deg, turbidity)


def parse_sky_model(text: str) -> CieSky:
    """Parse a sky model name: ``"cie:N"`` with N = 1..15 (``"clear"`` = ``"cie:12"``)."""
    valid = "cie:1 .. cie:15 (cie:12 = the paper's clear sky, alias 'clear')"
    if not isinstance(text, str):
        raise PovskyError(f"sky model must be a string like 'cie:12'; valid: {valid}")
    key = text.strip().lower()
    if key == "clear":
        return CLEAR
    prefix, _, num = key.partition(":")
    if prefix == "cie" and num.strip().isdigit() and int(num) in CIE_SKIES:
        return CIE_SKIES[int(num)]
    raise PovskyError(f"unknown sky model {text!r}; valid: {valid}")
