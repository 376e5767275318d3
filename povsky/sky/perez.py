"""The Perez all-weather sky (Perez, Seals & Michalsky 1993) from measured DNI and DHI.

Pure, vectorised numpy functions in pvlib's style, each citing its equation and units, and
one per-frame object, :class:`PerezSky`, that the rest of povsky can use like a CIE general
sky (:class:`povsky.sky.models.CieSky`) plus an absolute scale.

Sources
-------
* [P93] R. Perez, R. Seals, J. Michalsky (1993), "All-weather model for sky luminance
  distribution -- preliminary configuration and validation", Solar Energy 50(3) 235-245,
  with its erratum, Solar Energy 51(5) 423: the relative luminance (eq. 1), the sky
  clearness and brightness and the coefficient table (Table 1) in 8 clearness bins.
* [P90] R. Perez, P. Ineichen, R. Seals, J. Michalsky, R. Stewart (1990), "Modeling daylight
  availability and irradiance components from direct and global irradiance", Solar Energy
  44(5) 271-289: the clearness eq. (1) with kappa = 1.041, the brightness eq. (2), the
  luminous efficacies (Table 4) and the precipitable water from the dew point.
* [KY89] F. Kasten, A. T. Young (1989), "Revised optical air mass tables and approximation
  formula", Applied Optics 28(22) 4735-4738: the relative air mass.
* [S71] J. W. Spencer (1971), "Fourier series representation of the position of the sun",
  Search 2(5) 172: the sun-earth distance correction of the extraterrestrial irradiance.

The same tables are in Radiance's ``gendaylit`` (J. J. Delaunay, Fraunhofer ISE, and later
Radiance releases); where the papers leave a case open, povsky follows gendaylit's practice
and says so below (the clamps).  pvlib's :func:`pvlib.irradiance.perez` (the *irradiance*
model of Perez 1990) uses the same clearness, brightness and bins; the tests cross-check them.

The model
---------
For a sky point at zenith angle ``zeta`` and angle ``gamma`` from the sun, the sun at zenith
angle ``Z`` (radians), [P93] eq. (1)::

    lv = (1 + a exp(b / cos zeta)) * (1 + c exp(d gamma) + e cos^2 gamma)

with the clearness ``epsilon = ((DHI + DNI) / DHI + kappa Z^3) / (1 + kappa Z^3)``
(kappa = 1.041, ``Z`` in radians) and the brightness ``Delta = DHI m / E0`` ([P90] eqs. 1-2).
Each coefficient is ``x1 + x2 Z + Delta (x3 + x4 Z)`` with the bin's four numbers, except in
bin 1 (``epsilon < 1.065``, overcast): ``c = exp((Delta (c1 + c2 Z))^c3) - c4`` and
``d = -exp(Delta (d1 + d2 Z)) + d3 + Delta d4`` ([P93] Table 1 footnote).

The absolute sky: ``L(u) = k lv(u)`` with ``k`` chosen so that the sky's horizontal
illuminance ``integral L u_z d omega`` equals ``DHI`` times the diffuse luminous efficacy of
[P90] (Table 4, ``a + b W + c cos Z + d ln Delta``, lm/W); the beam's direct normal
illuminance is ``DNI`` times the direct efficacy (``a + b W + c exp(5.73 Z - 5) + d Delta``,
clipped at 0).  ``W`` (cm) is the precipitable water, ``exp(0.07 Td - 0.075)`` from the dew
point ``Td`` (deg C) [P90]; without a dew point ``W`` = 2 cm (gendaylit's old default).

Clamps (documented in docs/weather.md; each is reported by :attr:`PerezSky.clamps`)
----------------------------------------------------------------------------------
* ``Delta`` is clipped into [0.01, 0.6] and ``epsilon`` into [1, 12) (gendaylit's
  ``check_parametrization``); in bins 2-5 (1.065 < epsilon < 2.8) the coefficients use
  ``max(Delta, 0.2)`` (gendaylit's "correction du modele de Perez").  The efficacies use the
  clipped values too (``ln Delta`` diverges as Delta -> 0).
* ``b >= 0`` makes the gradation blow up at the horizon (negative or infinite luminance);
  gendaylit then prints a black "error sky".  povsky keeps the frame and clips
  ``b <= B_MAX`` (-0.05; the largest b over the daylight hours of pvlib's two TMY3 years
  is -0.046): a steep gradation that still tends to 1 at the horizon.
* A gradation that goes negative at the zenith (``1 + a exp(b) < 0``) has ``a`` raised to
  ``-exp(-b)`` (gradation 0 at the zenith, positive below).
* An indicatrix ``1 + c exp(d gamma) + e cos^2 gamma`` that goes below ``INDICATRIX_FLOOR``
  (1e-3) somewhere on [0, pi] has ``e`` raised to ``E_MIN`` (-0.9) if it was below, then
  ``c`` raised to the smallest value keeping it >= the floor (so the sky is never negative
  and stays of the CIE form).
* ``DHI = 0`` (or a sun at or below the horizon): no sky (scale 0); ``DNI = 0``: no beam.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from povsky.errors import PovskyError
from povsky.sky.models import CieSky

__all__ = [
    "B_MAX",
    "DELTA_RANGE",
    "EPSILON_BINS",
    "EPSILON_MAX",
    "E_MIN",
    "INDICATRIX_FLOOR",
    "KAPPA",
    "PEREZ_TABLE",
    "PerezSky",
    "SOLAR_CONSTANT",
    "air_mass",
    "clearness_bin",
    "coefficients",
    "diffuse_efficacy",
    "direct_efficacy",
    "extraterrestrial_irradiance",
    "horizontal_integral",
    "perez_sky",
    "perez_skies",
    "precipitable_water",
    "raw_coefficients",
    "relative_luminance",
    "sky_brightness",
    "sky_clearness",
]

#: kappa of the clearness, [P90] eq. (1), for the zenith angle in radians.
KAPPA = 1.041
#: Upper bounds of bins 1..7 of the clearness (bin 8 is epsilon >= 6.2), [P90] Table 1.
EPSILON_BINS = (1.065, 1.230, 1.500, 1.950, 2.800, 4.500, 6.200)
#: gendaylit's range of the clearness and the brightness.
EPSILON_MAX = 12.0
DELTA_RANGE = (0.01, 0.6)
#: Largest gradation coefficient b kept (see the module's clamps).
B_MAX = -0.05
#: Smallest e of the indicatrix kept (see the module's clamps).
E_MIN = -0.9
#: The indicatrix is kept at least this on a 0.25 deg grid of gamma (its true minimum between
#: grid points is then still > 0: the grid misses it by < 1e-4 for the table's c and d).
INDICATRIX_FLOOR = 1e-3
#: Solar constant W/m^2 (the value gendaylit uses with Spencer's correction).
SOLAR_CONSTANT = 1367.0

#: [P93] Table 1: per bin, (a1..a4, b1..b4, c1..c4, d1..d4, e1..e4).
PEREZ_TABLE = np.array([
    [1.3525, -0.2576, -0.2690, -1.4366, -0.7670, 0.0007, 1.2734, -0.1233,
     2.8000, 0.6004, 1.2375, 1.0000, 1.8734, 0.6297, 0.9738, 0.2809,
     0.0356, -0.1246, -0.5718, 0.9938],
    [-1.2219, -0.7730, 1.4148, 1.1016, -0.2054, 0.0367, -3.9128, 0.9156,
     6.9750, 0.1774, 6.4477, -0.1239, -1.5798, -0.5081, -1.7812, 0.1080,
     0.2624, 0.0672, -0.2190, -0.4285],
    [-1.1000, -0.2515, 0.8952, 0.0156, 0.2782, -0.1812, -4.5000, 1.1766,
     24.7219, -13.0812, -37.7000, 34.8438, -5.0000, 1.5218, 3.9229, -2.6204,
     -0.0156, 0.1597, 0.4199, -0.5562],
    [-0.5484, -0.6654, -0.2672, 0.7117, 0.7234, -0.6219, -5.6812, 2.6297,
     33.3389, -18.3000, -62.2500, 52.0781, -3.5000, 0.0016, 1.1477, 0.1062,
     0.4659, -0.3296, -0.0876, -0.0329],
    [-0.6000, -0.3566, -2.5000, 2.3250, 0.2937, 0.0496, -5.6812, 1.8415,
     21.0000, -4.7656, -21.5906, 7.2492, -3.5000, -0.1554, 1.4062, 0.3988,
     0.0032, 0.0766, -0.0656, -0.1294],
    [-1.0156, -0.3670, 1.0078, 1.4051, 0.2875, -0.5328, -3.8500, 3.3750,
     14.0000, -0.9999, -7.1406, 7.5469, -3.4000, -0.1078, -1.0750, 1.5702,
     -0.0672, 0.4016, 0.3017, -0.4844],
    [-1.0000, 0.0211, 0.5025, -0.5119, -0.3000, 0.1922, 0.7023, -1.6317,
     19.0000, -5.0000, 1.2438, -1.9094, -4.0000, 0.0250, 0.3844, 0.2656,
     1.0468, -0.3788, -2.4517, 1.4656],
    [-1.0500, 0.0289, 0.4260, 0.3590, -0.3250, 0.1156, 0.7781, 0.0025,
     31.0625, -14.5000, -46.1148, 55.3750, -7.2312, 0.4050, 13.3500, 0.6234,
     1.5000, -0.6426, 1.8564, 0.5636],
]).reshape(8, 5, 4)

#: [P90] Table 4, diffuse horizontal efficacy (lm/W): a, b, c, d per bin.
_DIFFUSE_EFFICACY = np.array([
    [97.24, 107.22, 104.97, 102.39, 100.71, 106.42, 141.88, 152.23],
    [-0.46, 1.15, 2.96, 5.59, 5.94, 3.83, 1.90, 0.35],
    [12.00, 0.59, -5.53, -13.95, -22.75, -36.15, -53.24, -45.27],
    [-8.91, -3.95, -8.77, -13.90, -23.74, -28.83, -14.03, -7.98],
])
#: [P90] Table 4, direct normal efficacy (lm/W): a, b, c, d per bin.
_DIRECT_EFFICACY = np.array([
    [57.20, 98.99, 109.83, 110.34, 106.36, 107.19, 105.75, 101.18],
    [-4.55, -3.46, -4.90, -5.84, -3.97, -1.25, 0.77, 1.58],
    [-2.98, -1.21, -1.71, -1.99, -1.75, -1.51, -1.26, -1.10],
    [117.12, 12.38, -8.81, -4.56, -6.16, -26.73, -34.44, -8.29],
])


def _arr(x) -> np.ndarray:
    return np.asarray(x, dtype=float)


def air_mass(zenith_deg) -> np.ndarray:
    """Relative optical air mass, Kasten & Young (1989) eq. (3), dimensionless.

    ``m = 1 / (cos Z + 0.50572 (96.07995 - Z)^-1.6364)``, ``Z`` the apparent zenith angle in
    degrees (m = 37.9 at 90 deg).  Zenith angles are clipped into [0, 90] (povsky uses the
    model only for a sun above the horizon).
    """
    z = np.clip(_arr(zenith_deg), 0.0, 90.0)
    return 1.0 / (np.cos(np.radians(z)) + 0.50572 * (96.07995 - z) ** -1.6364)


def extraterrestrial_irradiance(day_of_year) -> np.ndarray:
    """Extraterrestrial normal irradiance E0 (W/m^2) on ``day_of_year`` (1..366).

    ``E0 = 1367 (1.00011 + 0.034221 cos G + 0.00128 sin G + 0.000719 cos 2G + 0.000077
    sin 2G)`` with ``G = 2 pi (doy - 1) / 365`` (Spencer 1971's distance correction).
    """
    g = 2.0 * np.pi * (_arr(day_of_year) - 1.0) / 365.0
    return SOLAR_CONSTANT * (1.00011 + 0.034221 * np.cos(g) + 0.00128 * np.sin(g)
                             + 0.000719 * np.cos(2 * g) + 0.000077 * np.sin(2 * g))


def sky_clearness(dhi, dni, zenith_rad) -> np.ndarray:
    """Perez sky clearness epsilon, [P90] eq. (1), dimensionless (>= 1).

    ``epsilon = ((DHI + DNI) / DHI + kappa Z^3) / (1 + kappa Z^3)``, kappa = 1.041, ``Z`` the
    solar zenith angle in radians, DHI and DNI in W/m^2.  ``DHI <= 0`` gives ``inf`` (a sky
    with no diffuse light; the caller treats it as no sky).
    """
    dhi, dni, z = _arr(dhi), _arr(dni), _arr(zenith_rad)
    k = KAPPA * z**3
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # tiny DHI: inf
        ratio = np.where(dhi > 0, (dhi + dni) / np.where(dhi > 0, dhi, 1.0), np.inf)
    return (ratio + k) / (1.0 + k)


def sky_brightness(dhi, airmass, e0) -> np.ndarray:
    """Perez sky brightness Delta = DHI m / E0, [P90] eq. (2), dimensionless.

    ``DHI`` and ``E0`` (extraterrestrial normal irradiance) in W/m^2, ``m`` the relative air
    mass (:func:`air_mass`).
    """
    return _arr(dhi) * _arr(airmass) / _arr(e0)


def clearness_bin(epsilon) -> np.ndarray:
    """The Perez clearness bin, 0..7 (bin 1..8 of the papers): ``epsilon`` in [1, 1.065) is
    0, ..., [6.2, inf) is 7.  A value on an edge belongs to the upper bin (as in pvlib and
    gendaylit)."""
    return np.digitize(_arr(epsilon), EPSILON_BINS).astype(int)


def raw_coefficients(epsilon, delta, zenith_rad) -> np.ndarray:
    """The coefficients a, b, c, d, e of [P93] Table 1 as published, (..., 5).

    ``x1 + x2 Z + Delta (x3 + x4 Z)`` per coefficient, bin 1's special c and d; ``Z`` in
    radians; no clamps (see :func:`coefficients`).
    """
    eps, dl, z = np.broadcast_arrays(_arr(epsilon), _arr(delta), _arr(zenith_rad))
    x = PEREZ_TABLE[clearness_bin(eps)]  # (..., 5, 4)
    z_, d_ = z[..., None], dl[..., None]
    out = x[..., 0] + x[..., 1] * z_ + d_ * (x[..., 2] + x[..., 3] * z_)
    first = clearness_bin(eps) == 0
    if np.any(first):
        x0 = PEREZ_TABLE[0]
        base = np.maximum(dl * (x0[2, 0] + x0[2, 1] * z), 0.0)
        c1 = np.exp(base ** x0[2, 2]) - x0[2, 3]
        d1 = -np.exp(dl * (x0[3, 0] + x0[3, 1] * z)) + x0[3, 2] + dl * x0[3, 3]
        out[..., 2] = np.where(first, c1, out[..., 2])
        out[..., 3] = np.where(first, d1, out[..., 3])
    return out


def _indicatrix_min(c, d, e, n: int = 721) -> np.ndarray:
    """min over gamma in [0, pi] of 1 + c exp(d gamma) + e cos^2 gamma, (...)."""
    g = np.linspace(0.0, np.pi, n)
    vals = 1.0 + c[..., None] * np.exp(d[..., None] * g) + e[..., None] * np.cos(g) ** 2
    return vals.min(axis=-1)


def coefficients(epsilon, delta, zenith_rad) -> tuple[np.ndarray, np.ndarray]:
    """The clamped coefficients (..., 5) and a bit mask (...) of the clamps applied.

    Bits: 1 Delta clipped into [0.01, 0.6]; 2 Delta raised to 0.2 (bins 2-5); 4 b clipped to
    ``B_MAX``; 8 a raised (gradation >= 0); 16 the indicatrix raised (>= 0).  Epsilon is
    clipped into [1, 12) first (no bit: it changes no coefficient, bin 8 starts at 6.2).
    """
    eps, dl, z = np.broadcast_arrays(_arr(epsilon), _arr(delta), _arr(zenith_rad))
    eps = np.clip(eps, 1.0, EPSILON_MAX)
    lo, hi = DELTA_RANGE
    flags = np.where((dl < lo) | (dl > hi), 1, 0)
    dl = np.clip(dl, lo, hi)
    mid = (eps > EPSILON_BINS[0]) & (eps < EPSILON_BINS[4]) & (dl < 0.2)
    flags = flags | np.where(mid, 2, 0)
    dl = np.where(mid, 0.2, dl)
    co = raw_coefficients(eps, dl, z)
    a, b, c, d, e = (co[..., i] for i in range(5))
    flags = flags | np.where(b > B_MAX, 4, 0)
    b = np.minimum(b, B_MAX)
    amin = -(1.0 - 1e-9) * np.exp(-b)  # gradation >= 1e-9 at the zenith (rounding)
    flags = flags | np.where(a < amin, 8, 0)
    a = np.maximum(a, amin)
    low = _indicatrix_min(c, d, e) < INDICATRIX_FLOOR
    if np.any(low):
        e2 = np.where(low, np.maximum(e, E_MIN), e)
        g = np.linspace(0.0, np.pi, 721)
        # 1 + e cos^2 + c exp(d g) >= floor  <=>  c >= (floor - 1 - e cos^2) / exp(d g)
        need = np.max((INDICATRIX_FLOOR - 1.0 - e2[..., None] * np.cos(g) ** 2)
                      / np.exp(d[..., None] * g), axis=-1)
        c = np.where(low, np.maximum(c, need), c)
        e = e2
        flags = flags | np.where(low, 16, 0)
    return np.stack([a, b, c, d, e], axis=-1), flags


def relative_luminance(cos_zeta, gamma, coeffs) -> np.ndarray:
    """[P93] eq. (1): ``(1 + a exp(b / cos zeta)) (1 + c exp(d gamma) + e cos^2 gamma)``.

    ``cos_zeta`` the cosine of the sky point's zenith angle, ``gamma`` its angle from the sun
    (radians), ``coeffs`` (..., 5) broadcast against them.  0 at and below the horizon
    (``cos_zeta <= 0``); with ``b < 0`` the gradation tends to 1 at the horizon.
    """
    cz, g = _arr(cos_zeta), _arr(gamma)
    co = _arr(coeffs)
    a, b, c, d, e = (co[..., i] for i in range(5))
    above = cz > 0
    safe = np.where(above, cz, 1.0)
    with np.errstate(over="ignore", under="ignore", divide="ignore"):
        grad = 1.0 + a * np.exp(b / safe)
    ind = 1.0 + c * np.exp(d * g) + e * np.cos(g) ** 2
    return np.where(above, grad * ind, 0.0)


def precipitable_water(dew_point_c) -> np.ndarray:
    """Atmospheric precipitable water W (cm) from the dew point Td (deg C), [P90]:
    ``W = exp(0.07 Td - 0.075)``."""
    return np.exp(0.07 * _arr(dew_point_c) - 0.075)


def _efficacy_inputs(epsilon, delta):
    eps = np.clip(_arr(epsilon), 1.0, EPSILON_MAX)
    return clearness_bin(eps), np.clip(_arr(delta), *DELTA_RANGE)


def diffuse_efficacy(epsilon, delta, zenith_rad, water_cm) -> np.ndarray:
    """Diffuse horizontal luminous efficacy (lm/W), [P90] eq. (7) with Table 4:
    ``a + b W + c cos Z + d ln Delta`` per clearness bin (Delta clipped into [0.01, 0.6])."""
    k, dl = _efficacy_inputs(epsilon, delta)
    a, b, c, d = (_DIFFUSE_EFFICACY[i][k] for i in range(4))
    return a + b * _arr(water_cm) + c * np.cos(_arr(zenith_rad)) + d * np.log(dl)


def direct_efficacy(epsilon, delta, zenith_rad, water_cm) -> np.ndarray:
    """Direct normal luminous efficacy (lm/W), [P90] eq. (8) with Table 4:
    ``max(0, a + b W + c exp(5.73 Z - 5) + d Delta)`` per bin (Z in radians)."""
    k, dl = _efficacy_inputs(epsilon, delta)
    a, b, c, d = (_DIRECT_EFFICACY[i][k] for i in range(4))
    val = a + b * _arr(water_cm) + c * np.exp(5.73 * _arr(zenith_rad) - 5.0) + d * dl
    return np.maximum(val, 0.0)


#: Frames integrated at once by :func:`horizontal_integral` (memory: chunk x 3n x n floats).
_INTEGRAL_CHUNK = 16


@functools.lru_cache(maxsize=8)
def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1] (cached: numpy solves an eigenproblem)."""
    return np.polynomial.legendre.leggauss(n)


def _rule(n: int, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    x, w = _gauss(n)
    return lo + (hi - lo) * 0.5 * (x + 1.0), (hi - lo) * 0.5 * w


def horizontal_integral(coeffs, zenith_rad, n: int = 64) -> np.ndarray:
    """``I = integral over the upper hemisphere of lv(u) u_z d omega`` (sr), per frame (...).

    In coordinates centred on the sun: ``gamma`` (angle from the sun) and ``psi`` (azimuth
    about the sun, from the sun's vertical), where ``lv`` is smooth (the kink of
    ``exp(d gamma)`` at the sun is no kink in ``gamma``).  The horizon is the exact limit
    ``|psi| < arccos(-cot Z cot gamma)``; Gauss-Legendre rules of ``n`` points in ``psi``
    and in ``gamma`` on the panels split where the horizon starts and stops cutting the
    circles (``gamma = 90 deg -+ Z``).  ``n`` = 64 agrees with an adaptive quadrature to
    ~1e-8 relative (tests) for any sun from the zenith to the horizon, also with the
    horizon layer of a clipped ``b`` (``B_MAX``).
    """
    co = _arr(coeffs)
    z = np.broadcast_to(_arr(zenith_rad), co.shape[:-1])
    flat_co = co.reshape(-1, 5)
    flat_z = np.clip(z.reshape(-1), 0.0, np.pi / 2)
    out = np.empty(flat_z.shape[0])
    x, w = _gauss(n)
    t, wt = 0.5 * (x + 1.0), 0.5 * w
    # every frame at once (in chunks): the three panels [0, pi/2 - Z], [pi/2 - Z, pi/2 + Z],
    # [pi/2 + Z, pi] (one of zero width, weight 0, for a sun at the zenith or the horizon)
    for i in range(0, flat_z.shape[0], _INTEGRAL_CHUNK):
        zs = flat_z[i:i + _INTEGRAL_CHUNK]
        cf = flat_co[i:i + _INTEGRAL_CHUNK]
        edges = np.stack([np.zeros_like(zs), np.pi / 2 - zs, np.pi / 2 + zs,
                          np.full_like(zs, np.pi)], axis=1)  # (m, 4)
        lo, hi = edges[:, :-1, None], edges[:, 1:, None]  # (m, 3, 1)
        g = (lo + (hi - lo) * 0.5 * (x + 1.0)).reshape(zs.shape[0], -1)  # (m, 3n)
        wg = ((hi - lo) * 0.5 * w).reshape(zs.shape[0], -1)
        cz, sz = np.cos(zs)[:, None], np.sin(zs)[:, None]
        sg, cg = np.sin(g), np.cos(g)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            lim = np.where(sz * sg > 1e-15, -cz * cg / (sz * sg),
                           np.where(cz * cg > 0, -2.0, 2.0))
        psi_max = np.arccos(np.clip(lim, -1.0, 1.0))  # pi: the whole circle is above
        # relative_luminance: its indicatrix is a function of gamma alone (once per gamma);
        # the gradation 1 + a exp(b / mu) at mu = cos(zeta) of every node, in place
        a, b, c, d, e = (cf[:, k][:, None, None] for k in range(5))
        ind = 1.0 + c[:, :, 0] * np.exp(d[:, :, 0] * g) + e[:, :, 0] * np.cos(g) ** 2
        mu = psi_max[:, :, None] * t[None, None, :]  # psi (m, 3n, n), then cos zeta
        np.cos(mu, out=mu)
        mu *= (sz * sg)[:, :, None]
        mu += (cz * cg)[:, :, None]
        above = mu > 0
        lv = np.where(above, mu, 1.0)
        np.divide(b, lv, out=lv)
        with np.errstate(over="ignore", under="ignore"):
            np.exp(lv, out=lv)
        lv *= a
        lv += 1.0
        lv *= ind[:, :, None]
        lv *= np.where(above, mu, 0.0)  # lv(u) u_z, 0 below the horizon
        weights = (wg * sg * psi_max)[:, :, None] * wt[None, None, :]
        lv *= weights
        out[i:i + zs.shape[0]] = 2.0 * np.sum(lv, axis=(1, 2))
    return out.reshape(z.shape)


@dataclass(frozen=True)
class PerezSky:
    """One frame's Perez sky: clamped coefficients, the model's inputs and absolute scale.

    ``cie`` is the same sky in :class:`~povsky.sky.models.CieSky` form (relative to its
    zenith luminance: the indicatrix ``1 + c exp(d g) + e cos^2 g`` is ``K f(g)`` with
    ``K = 1 + c exp(d pi/2)`` and ``f`` the CIE indicatrix of ``(c/K, d, e/K)``), so
    ``L(u) = zenith_luminance * clear_sky(u, s, cie)`` in kcd/m^2.  ``scale`` is ``k`` of
    ``L = k lv`` in kcd/m^2; ``diffuse_illuminance`` and ``beam_illuminance`` are klux
    (horizontal and normal).  ``sky`` False: no sky (DHI = 0 or the sun down); ``sun``
    False: no beam (DNI = 0 or the sun down).
    """

    a: float
    b: float
    c: float
    d: float
    e: float
    epsilon: float
    delta: float
    bin: int
    zenith_deg: float
    water_cm: float
    dhi: float
    dni: float
    diffuse_efficacy: float
    direct_efficacy: float
    scale: float
    zenith_luminance: float
    diffuse_illuminance: float
    beam_illuminance: float
    sky: bool
    sun: bool
    clamps: tuple[str, ...] = ()

    @property
    def coefficients(self) -> np.ndarray:
        return np.array([self.a, self.b, self.c, self.d, self.e])

    @property
    def cie(self) -> CieSky:
        """The sky as a CieSky (relative to the zenith; see the class docstring)."""
        k = 1.0 + self.c * np.exp(self.d * np.pi / 2)
        return CieSky(a=self.a, b=self.b, c=self.c / k, d=self.d, e=self.e / k,
                      name=f"perez eps={self.epsilon:.3f} delta={self.delta:.3f}")

    def luminance(self, u, sun) -> np.ndarray:
        """Absolute luminance (kcd/m^2) in view directions ``u`` (..., 3), math frame, for
        the unit sun vector ``sun`` (3,)."""
        u = _arr(u)
        u = u / np.linalg.norm(u, axis=-1, keepdims=True)
        s = _arr(sun) / np.linalg.norm(sun)
        gamma = np.arccos(np.clip(u @ s, -1.0, 1.0))
        return self.scale * relative_luminance(u[..., 2], gamma, self.coefficients)


_CLAMP_TEXT = {1: "Delta clipped into [0.01, 0.6]", 2: "Delta raised to 0.2 (bins 2-5)",
               4: f"b clipped to {B_MAX}", 8: "a raised (gradation >= 0)",
               16: "indicatrix raised (>= 0)"}


def perez_sky(dni: float, dhi: float, zenith_deg: float, day_of_year: int,
              dew_point_c: float | None = None) -> PerezSky:
    """The Perez sky of one frame from DNI and DHI (W/m^2), the sun's zenith angle (deg),
    the day of the year and the dew point (deg C, or ``None``: W = 2 cm).

    A sun at or below the horizon (``zenith_deg >= 90``) has no sun and no sky (the caller
    applies its twilight rule); ``DHI = 0`` no sky; ``DNI = 0`` no beam.  One frame of
    :func:`perez_skies`.
    """
    return perez_skies([dni], [dhi], [zenith_deg], [day_of_year],
                       None if dew_point_c is None else [dew_point_c])[0]


def perez_skies(dni, dhi, zenith_deg, day_of_year, dew_point_c=None) -> list[PerezSky]:
    """The Perez skies of many frames at once (pvlib's style: arrays (F,) in, every step
    vectorised over the frames, the normalisation integral included), one
    :class:`PerezSky` per frame, each exactly :func:`perez_sky`'s (see there).

    ``dni``, ``dhi`` (W/m^2), ``zenith_deg`` (deg), ``day_of_year`` (1..366) and
    ``dew_point_c`` (deg C; None, or NaN for a frame: W = 2 cm) broadcast against each
    other.  A negative or non-finite DNI/DHI/zenith is a PovskyError naming the first.
    """
    dni_a, dhi_a, z_deg, doy = np.broadcast_arrays(_arr(dni), _arr(dhi), _arr(zenith_deg),
                                                   _arr(day_of_year))
    dni_a, dhi_a, z_deg, doy = (np.atleast_1d(v).reshape(-1) for v in (dni_a, dhi_a, z_deg,
                                                                       doy))
    bad = ~(np.isfinite(dni_a) & np.isfinite(dhi_a) & np.isfinite(z_deg)) | (dni_a < 0) | (
        dhi_a < 0)
    if np.any(bad):
        j = int(np.argmax(bad))
        raise PovskyError("Perez sky: DNI and DHI must be finite and >= 0, got "
                          f"{(float(dni_a[j]), float(dhi_a[j]))}")
    n = dni_a.shape[0]
    dew = np.full(n, np.nan) if dew_point_c is None else np.broadcast_to(
        _arr(dew_point_c), (n,)).astype(float)
    with np.errstate(invalid="ignore"):
        water = np.where(np.isfinite(dew), precipitable_water(np.nan_to_num(dew)), 2.0)
    z = np.radians(np.minimum(z_deg, 90.0))
    up = z_deg < 90.0
    m = air_mass(np.minimum(z_deg, 90.0))
    e0 = extraterrestrial_irradiance(doy)
    eps_raw = np.where(dhi_a > 0, sky_clearness(dhi_a, dni_a, z), EPSILON_MAX)
    delta_raw = sky_brightness(dhi_a, m, e0)
    eps = np.clip(eps_raw, 1.0, EPSILON_MAX)
    co, flags = coefficients(eps, delta_raw, z)
    eff_d = diffuse_efficacy(eps, delta_raw, z, water)
    eff_b = direct_efficacy(eps, delta_raw, z, water)
    sky = up & (dhi_a > 0)
    sun = up & (dni_a > 0)
    diffuse = np.where(sky, dhi_a * eff_d / 1000.0, 0.0)  # klux
    beam = np.where(sun, dni_a * eff_b / 1000.0, 0.0)
    scale = np.zeros(n)
    lit = np.nonzero(sky)[0]
    if lit.size:
        scale[lit] = diffuse[lit] / horizontal_integral(co[lit], z[lit])
    lz = scale * relative_luminance(1.0, z, co)
    bins = clearness_bin(eps) + 1
    out = []
    for i in range(n):
        fl = int(flags[i])
        clamps = tuple(text for bit, text in _CLAMP_TEXT.items() if fl & bit)
        a, b, c, d, e = (float(v) for v in co[i])
        out.append(PerezSky(
            a=a, b=b, c=c, d=d, e=e, epsilon=float(eps_raw[i]), delta=float(delta_raw[i]),
            bin=int(bins[i]), zenith_deg=float(z_deg[i]), water_cm=float(water[i]),
            dhi=float(dhi_a[i]), dni=float(dni_a[i]), diffuse_efficacy=float(eff_d[i]),
            direct_efficacy=float(eff_b[i]), scale=float(scale[i]),
            zenith_luminance=float(lz[i]), diffuse_illuminance=float(diffuse[i]),
            beam_illuminance=float(beam[i]), sky=bool(sky[i]), sun=bool(sun[i]),
            clamps=clamps if sky[i] else ()))
    return out


#: The vectorised form of :func:`perez_sky` (:func:`povsky.daylight.weatherframes
#: .weather_frames` uses a sky model's ``many`` when it has one).
perez_sky.many = perez_skies  # type: ignore[attr-defined]
