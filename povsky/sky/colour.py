"""The colour of daylight: the sky's chromaticity and the sun's colour, pure vectorised numpy.

One named model per quantity; luminance is not taken from these models (povsky's sky and sun
keep the luminance of :mod:`povsky.sky.models` and :mod:`povsky.daylight.photometry`), only
the *chromaticity*, as a linear-sRGB factor of luminance 1 per direction.

* **The sky**: Preetham, Shirley & Smits (1999), *A Practical Analytic Model for Daylight*
  (SIGGRAPH 99), section 3 and appendix A.2.  The CIE chromaticities x and y over the sky are
  Perez-type functions of the view's zenith angle ``theta`` and its angle ``gamma`` to the sun,
  normalised at the zenith::

      F(theta, gamma) = (1 + A exp(B / cos theta)) (1 + C exp(D gamma) + E cos^2 gamma)
      x(theta, gamma) = x_z F_x(theta, gamma) / F_x(0, theta_s)          (same for y)

  with the coefficients A..E linear in the turbidity T (:func:`perez_coefficients`) and the
  zenith chromaticities ``x_z, y_z`` cubic polynomials in the sun's zenith angle ``theta_s``
  (radians) and quadratic in T (:func:`zenith_chromaticity`).
* **xyY -> linear sRGB**: ``X = x Y / y``, ``Z = (1 - x - y) Y / y`` and the inverse of the
  IEC 61966-2-1 (sRGB, D65) RGB -> XYZ matrix (:data:`RGB_TO_XYZ`), whose Y row is the Rec. 709
  luminance (0.2126, 0.7152, 0.0722): a colour of luminance ``Y`` stays of luminance ``Y``.
* **The sun**: its spectral direct normal irradiance ``E0(l) tau_R tau_a tau_o`` along the
  relative air mass ``m``, after Preetham et al. appendix A.1, which follows Iqbal (1983),
  *An Introduction to Solar Radiation*, ch. 6 (:func:`sun_transmittance`): Rayleigh
  ``tau_R = exp(-0.008735 l^-4.08 m)``, aerosols by Angstrom's law ``tau_a = exp(-beta l^-alpha
  m)`` with ``alpha = 1.3`` and ``beta = 0.04608 T - 0.04586``, ozone ``tau_o = exp(-k_o(l) L m)``
  with ``L = 0.35`` atm-cm (``l`` in micrometres); ``m`` by Kasten (1966) as Preetham uses it.
  Integrated against the CIE 1931 colour-matching functions it gives the sun's xy
  (:func:`sun_chromaticity`), then its linear sRGB of luminance 1 (:func:`sun_rgb`).

Data (``povsky/sky/data/``, each file names its source): ``cie1931_2deg_5nm.csv`` (CIE
015:2004 Table T.4), ``spectrl2_380_780.csv`` (extraterrestrial spectrum and ozone absorption
of Bird & Riordan 1986, SPCTRAL2).  Gases and water vapour absorb little in 380-780 nm and
are left out (as the brief for the model names: Rayleigh, aerosol, ozone).

**Which skies take the colour** (:func:`cie_colour_share`): Preetham's model is a model of the
*clear* sky (its chromaticity comes from the scattering of a cloudless atmosphere of turbidity
T; Preetham et al. 1999, section 3), and povsky keeps overcast skies neutral.  The
CIE general skies come in three groups of five (CIE S 011/E:2003, Table 1; Kittler, Darula &
Perez 1998): types 1-5 overcast (the sky's luminance from a cloud layer, which scatters all
wavelengths alike: grey), 6-10 partly cloudy, 11-15 cloudless.  A sky's colour factor is
``1 + w (g - 1)`` with the *colour share* ``w``: 0 for types 1-5 (neutral), 1 for 11-15 (the
full Preetham colour) and 0.5 for 6-10 (the blue between the clouds, mixed with the clouds'
grey; the share a Perez sky of clearness ``epsilon = 3.6``, the middle of the partly cloudy
bins 3-6, gets from :func:`povsky.compose.weathersky.colour_share`).  A custom sky not among
the 15 takes the full colour.

Directions are math-frame unit vectors (x east, y north, z up).  Below the horizon the sky is
black in povsky, so its chromaticity there is irrelevant; it is evaluated with ``cos theta``
clamped at 1e-9, which keeps it finite.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources

import numpy as np

from povsky.errors import ParameterError, PovskyError

__all__ = [
    "ANGSTROM_ALPHA",
    "OZONE_ATM_CM",
    "RGB_TO_XYZ",
    "SKY_COLOURS",
    "XYZ_TO_RGB",
    "air_mass",
    "CIE_COLOUR_SHARE",
    "check_sky_colour",
    "cie_colour_share",
    "shared_colour",
    "chromaticity_to_rgb",
    "cmf_table",
    "perez",
    "perez_coefficients",
    "sky_chromaticity",
    "sky_rgb",
    "sky_rgb_grid",
    "solar_table",
    "sun_chromaticity",
    "sun_rgb",
    "sun_transmittance",
    "to_gamut",
    "zenith_chromaticity",
]

#: The colour models of ``--sky-colour``: ``preetham`` (the default) or ``none`` (grey).
SKY_COLOURS = ("preetham", "none")

#: Linear sRGB (IEC 61966-2-1, D65 white) to CIE XYZ; its Y row is the Rec. 709 luminance.
RGB_TO_XYZ = np.array([[0.4124, 0.3576, 0.1805],
                       [0.2126, 0.7152, 0.0722],
                       [0.0193, 0.1192, 0.9505]])
#: CIE XYZ to linear sRGB: the exact inverse of :data:`RGB_TO_XYZ`.
XYZ_TO_RGB = np.linalg.inv(RGB_TO_XYZ)

#: Angstrom's wavelength exponent of the aerosols (Preetham et al. A.1, after Iqbal).
ANGSTROM_ALPHA = 1.3
#: The ozone layer's thickness (atm-cm) of Preetham et al. A.1.
OZONE_ATM_CM = 0.35

# Preetham et al. 1999, appendix A.2: (slope, intercept) in T of the Perez coefficients A..E
_PEREZ_X = np.array([[-0.0193, -0.2592], [-0.0665, 0.0008], [-0.0004, 0.2125],
                     [-0.0641, -0.8989], [-0.0033, 0.0452]])
_PEREZ_Y = np.array([[-0.0167, -0.2608], [-0.0950, 0.0092], [-0.0079, 0.2102],
                     [-0.0441, -1.6537], [-0.0109, 0.0529]])
# zenith chromaticity: [T^2, T, 1] @ M @ [theta_s^3, theta_s^2, theta_s, 1]
_ZENITH_X = np.array([[0.00166, -0.00375, 0.00209, 0.0],
                      [-0.02903, 0.06377, -0.03202, 0.00394],
                      [0.11693, -0.21196, 0.06052, 0.25886]])
_ZENITH_Y = np.array([[0.00275, -0.00610, 0.00317, 0.0],
                      [-0.04214, 0.08970, -0.04153, 0.00516],
                      [0.15346, -0.26756, 0.06670, 0.26688]])

#: Turbidities where Preetham's fit is meant to hold (its figures use 2..10); outside, refused.
TURBIDITY_RANGE = (1.7, 10.0)


#: The colour share of the CIE general sky types (module docstring): overcast 1-5 neutral,
#: partly cloudy 6-10 half, cloudless 11-15 the full Preetham colour.
CIE_COLOUR_SHARE: dict[int, float] = {**{t: 0.0 for t in range(1, 6)},
                                      **{t: 0.5 for t in range(6, 11)},
                                      **{t: 1.0 for t in range(11, 16)}}


def cie_colour_share(sky) -> float:
    """The share ``w`` of Preetham's colour in the clear part of ``sky`` (a
    :class:`povsky.sky.models.CieSky`): :data:`CIE_COLOUR_SHARE` of its CIE type when its
    coefficients are one of the 15 general skies', else 1 (module docstring)."""
    from povsky.sky.models import CIE_SKIES

    key = (sky.a, sky.b, sky.c, sky.d, sky.e)
    for t, cie in CIE_SKIES.items():
        if key == (cie.a, cie.b, cie.c, cie.d, cie.e):
            return CIE_COLOUR_SHARE[t]
    return 1.0


def shared_colour(g, share) -> np.ndarray:
    """The colour factor ``1 + w (g - 1)`` of a sky with colour share ``w`` in [0, 1]
    (broadcast against ``g`` (..., 3) without its last axis): between neutral (w = 0) and the
    full factor ``g`` (w = 1); of luminance 1 when ``g`` is, never negative when ``g`` is
    not (a convex combination of 1 and ``g``)."""
    g = np.asarray(g, dtype=float)
    w = np.asarray(share, dtype=float)
    if w.ndim == 0:
        return g if w == 1.0 else 1.0 + float(w) * (g - 1.0)
    return 1.0 + w[..., None] * (g - 1.0)


def check_sky_colour(name: str) -> str:
    """``name`` as one of :data:`SKY_COLOURS` (PovskyError naming the valid ones)."""
    key = str(name).strip().lower()
    if key not in SKY_COLOURS:
        raise ParameterError("sky_colour", f"unknown colour model {name!r}; use "
                          + " or ".join(SKY_COLOURS))
    return key


def _turbidity(turbidity) -> np.ndarray:
    t = np.asarray(turbidity, dtype=float)
    lo, hi = TURBIDITY_RANGE
    if not np.all(np.isfinite(t)) or np.any(t < lo) or np.any(t > hi):
        raise PovskyError(f"turbidity for the sky's colour must be in [{lo}, {hi}] "
                          f"(Preetham et al. 1999), got {turbidity}")
    return t


def perez(cos_theta, gamma, coefficients) -> np.ndarray:
    """The Perez function ``(1 + A exp(B / cos theta)) (1 + C exp(D gamma) + E cos^2 gamma)``.

    Preetham et al. 1999, section 3 (after Perez, Seals & Michalsky 1993).  ``cos_theta``:
    cosine of the zenith angle, clamped at 1e-9 (finite at and below the horizon); ``gamma``:
    angle to the sun (radians); ``coefficients``: (A, B, C, D, E), each a number or an array
    broadcasting with the angles.  Dimensionless.
    """
    a, b, c, d, e = coefficients
    ct = np.maximum(np.asarray(cos_theta, dtype=float), 1e-9)
    g = np.asarray(gamma, dtype=float)
    with np.errstate(under="ignore"):
        return (1.0 + a * np.exp(b / ct)) * (1.0 + c * np.exp(d * g) + e * np.cos(g) ** 2)


def perez_coefficients(turbidity) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """The Perez coefficients (A, B, C, D, E) of x and of y for turbidity T (Preetham et al.
    1999, appendix A.2: ``A_x = -0.0193 T - 0.2592``, ... ``E_y = -0.0109 T + 0.0529``)."""
    t = _turbidity(turbidity)
    cx = tuple(s * t + i for s, i in _PEREZ_X)
    cy = tuple(s * t + i for s, i in _PEREZ_Y)
    return cx, cy


def zenith_chromaticity(turbidity, sun_zenith) -> tuple[np.ndarray, np.ndarray]:
    """The zenith's CIE chromaticity ``(x_z, y_z)`` (Preetham et al. 1999, appendix A.2).

    ``x_z = [T^2 T 1] M_x [theta_s^3 theta_s^2 theta_s 1]^T`` (and ``y_z`` with ``M_y``),
    ``theta_s`` the sun's zenith angle in **radians** (clipped into [0, pi/2]: the fit is for
    a sun above the horizon), T the turbidity.  Broadcasts over both.
    """
    t = _turbidity(turbidity)
    th = np.clip(np.asarray(sun_zenith, dtype=float), 0.0, np.pi / 2)
    tp = (t * t, t, 1.0)
    thp = (th ** 3, th ** 2, th, 1.0)
    x = sum(_ZENITH_X[i, j] * tp[i] * thp[j] for i in range(3) for j in range(4))
    y = sum(_ZENITH_Y[i, j] * tp[i] * thp[j] for i in range(3) for j in range(4))
    return x, y


def _angles(u, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    u = np.asarray(u, dtype=float)
    s = np.asarray(s, dtype=float)
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    s = s / np.linalg.norm(s, axis=-1, keepdims=True)
    cos_gamma = np.clip(np.sum(u * s, axis=-1), -1.0, 1.0)
    sin_gamma = np.linalg.norm(np.cross(u, s), axis=-1)
    gamma = np.arctan2(sin_gamma, cos_gamma)
    sun_zenith = np.arccos(np.clip(s[..., 2], -1.0, 1.0))
    return u[..., 2], gamma, sun_zenith


def sky_chromaticity(u, s, turbidity) -> tuple[np.ndarray, np.ndarray]:
    """CIE 1931 chromaticity ``(x, y)`` of the clear sky at view directions ``u`` for the sun
    ``s`` (both (..., 3), broadcast; math frame) and turbidity T (Preetham et al. 1999:
    ``x = x_z F_x(theta, gamma) / F_x(0, theta_s)``, likewise y).  Dimensionless."""
    cos_theta, gamma, sun_zenith = _angles(u, s)
    cx, cy = perez_coefficients(turbidity)
    xz, yz = zenith_chromaticity(turbidity, sun_zenith)
    x = xz * perez(cos_theta, gamma, cx) / perez(1.0, sun_zenith, cx)
    y = yz * perez(cos_theta, gamma, cy) / perez(1.0, sun_zenith, cy)
    return x, y


def to_gamut(rgb) -> np.ndarray:
    """``rgb`` (..., 3) clipped into the sRGB gamut at 0 per channel and scaled back to its
    Rec. 709 luminance (a light cannot be negative; the colour keeps its luminance).  Only
    chromaticities at the sunrise/sunset edge of Preetham's fit leave the gamut (blue <= -0.09
    for a sun on the horizon)."""
    rgb = np.asarray(rgb, dtype=float)
    luma = rgb @ RGB_TO_XYZ[1]
    clipped = np.maximum(rgb, 0.0)
    cl = clipped @ RGB_TO_XYZ[1]
    return clipped * np.where(cl > 0, luma / np.where(cl > 0, cl, 1.0), 0.0)[..., None]


def chromaticity_to_rgb(x, y, luminance=1.0) -> np.ndarray:
    """Linear sRGB (..., 3) of the CIE xyY colour (``X = x Y / y``, ``Z = (1 - x - y) Y / y``,
    then :data:`XYZ_TO_RGB`).  Its Rec. 709 luminance is ``Y`` exactly; a chromaticity outside
    the sRGB gamut gives a negative channel (not clipped here)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if np.any(y <= 0):
        raise PovskyError("chromaticity y must be positive")
    big_y = np.asarray(luminance, dtype=float)
    xyz = np.stack(np.broadcast_arrays(x * big_y / y, big_y * np.ones_like(x),
                                       (1.0 - x - y) * big_y / y), axis=-1)
    return xyz @ XYZ_TO_RGB.T


def sky_rgb(u, s, turbidity) -> np.ndarray:
    """The sky's colour factor (..., 3): linear sRGB of luminance 1 of
    :func:`sky_chromaticity` at ``u`` for the sun ``s``, in gamut (:func:`to_gamut`).  A
    channel of the coloured sky is its luminance times this factor; luminance-weighted, the
    three channels sum to 1."""
    x, y = sky_chromaticity(u, s, turbidity)
    return to_gamut(chromaticity_to_rgb(x, y))


#: Frames :func:`sky_rgb_grid` evaluates at once (measured fastest of 8-256 for 4608
#: directions: its (frames, directions) temporaries then stay in the cache).
_GRID_CHUNK = 32


def sky_rgb_grid(u, suns, turbidity) -> np.ndarray:
    """:func:`sky_rgb` of every view direction ``u`` (Q, 3) for every sun ``suns`` (F, 3):
    (F, Q, 3), the same function vectorised over frames (pvlib's style) for a fixed grid of
    directions (a quadrature's nodes, a bake's sky pixels).  The parts that depend on ``u``
    alone (the gradation ``1 + A exp(B / cos theta)`` of x and y, the turbidity being one
    number) are computed once, not per frame; per frame and direction remain the angle to the
    sun (atan2 form), two exponentials and the conversion to linear sRGB.  Agrees with
    :func:`sky_rgb` to rounding (tested to 1e-12)."""
    u = np.asarray(u, dtype=float).reshape(-1, 3)
    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    if s.shape[0] > _GRID_CHUNK:  # in chunks of frames: the temporaries stay in cache
        return np.concatenate([sky_rgb_grid(u, s[i:i + _GRID_CHUNK], turbidity)
                               for i in range(0, s.shape[0], _GRID_CHUNK)])
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    s = s / np.linalg.norm(s, axis=-1, keepdims=True)
    t = float(_turbidity(turbidity))
    cx, cy = perez_coefficients(t)
    ct = np.maximum(u[:, 2], 1e-9)
    with np.errstate(under="ignore"):
        grad_x = 1.0 + cx[0] * np.exp(cx[1] / ct)  # (Q,)
        grad_y = 1.0 + cy[0] * np.exp(cy[1] / ct)
    cos_g = np.clip(s @ u.T, -1.0, 1.0)  # (F, Q)
    ux, uy, uz = u[:, 0][None, :], u[:, 1][None, :], u[:, 2][None, :]
    sx, sy, sz = s[:, 0][:, None], s[:, 1][:, None], s[:, 2][:, None]
    sin_g = np.sqrt((uy * sz - uz * sy) ** 2 + (uz * sx - ux * sz) ** 2
                    + (ux * sy - uy * sx) ** 2)
    gamma = np.arctan2(sin_g, cos_g)
    cos2 = np.cos(gamma) ** 2
    sun_zenith = np.arccos(np.clip(s[:, 2], -1.0, 1.0))  # (F,)
    xz, yz = zenith_chromaticity(t, sun_zenith)
    kx = (xz / perez(1.0, sun_zenith, cx))[:, None]
    ky = (yz / perez(1.0, sun_zenith, cy))[:, None]
    with np.errstate(under="ignore"):
        x = kx * grad_x[None, :] * (1.0 + cx[2] * np.exp(cx[3] * gamma) + cx[4] * cos2)
        y = ky * grad_y[None, :] * (1.0 + cy[2] * np.exp(cy[3] * gamma) + cy[4] * cos2)
    # chromaticity_to_rgb (Y = 1) and to_gamut, fused channel by channel (no (F, Q, 3) temps)
    if np.any(y <= 0):
        raise PovskyError("chromaticity y must be positive")
    big_x = x / y
    big_z = (1.0 - x - y) / y
    out = np.empty((*x.shape, 3))
    for c in range(3):
        m0, m1, m2 = XYZ_TO_RGB[c]
        out[..., c] = big_x * m0 + m1 + big_z * m2
    # to_gamut where a channel is negative (elsewhere its factor is exactly 1)
    bad = np.nonzero(np.any(out < 0.0, axis=(1, 2)))[0]
    if bad.size:
        out[bad] = to_gamut(out[bad])
    return out


# --------------------------------------------------------------------------------------------
# the sun


def _csv(name: str) -> np.ndarray:
    text = resources.files("povsky.sky").joinpath(f"data/{name}").read_text("utf-8")
    rows = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    return np.array([[float(v) for v in ln.split(",")] for ln in rows[1:]])


@lru_cache(maxsize=1)
def cmf_table() -> np.ndarray:
    """CIE 1931 2-degree colour-matching functions (81, 4): wavelength (nm), x, y, z bar at
    5 nm from 380 to 780 nm (CIE 015:2004 Table T.4; ``data/cie1931_2deg_5nm.csv``)."""
    table = _csv("cie1931_2deg_5nm.csv")
    table.setflags(write=False)
    return table


@lru_cache(maxsize=1)
def solar_table() -> np.ndarray:
    """(N, 3): wavelength (nm), extraterrestrial spectral irradiance (W m^-2 nm^-1) and ozone
    absorption coefficient (cm^-1) from 380 to 780 nm (Bird & Riordan 1986, SPCTRAL2;
    ``data/spectrl2_380_780.csv``)."""
    table = _csv("spectrl2_380_780.csv")
    table.setflags(write=False)
    return table


def air_mass(zenith_deg) -> np.ndarray:
    """Relative optical air mass ``1 / (cos z + 0.15 (93.885 - z)^-1.253)`` (Kasten 1966, as in
    Preetham et al. 1999 A.1), ``z`` the sun's zenith angle in degrees, clipped into [0, 90]
    (36.5 at the horizon).  Dimensionless."""
    z = np.clip(np.asarray(zenith_deg, dtype=float), 0.0, 90.0)
    return 1.0 / (np.cos(np.radians(z)) + 0.15 * (93.885 - z) ** -1.253)


def sun_transmittance(wavelength_nm, air_mass_value, turbidity,
                      ozone_atm_cm: float = OZONE_ATM_CM) -> np.ndarray:
    """Spectral transmittance of the direct beam ``tau_R tau_a tau_o`` (Preetham et al. 1999
    A.1, after Iqbal 1983), shape ``air_mass.shape + wavelength.shape``.

    ``tau_R = exp(-0.008735 l^-4.08 m)`` (Rayleigh), ``tau_a = exp(-beta l^-1.3 m)`` with
    ``beta = 0.04608 T - 0.04586`` (aerosols, Angstrom), ``tau_o = exp(-k_o(l) L m)`` (ozone,
    ``k_o`` interpolated in :func:`solar_table`, ``L`` atm-cm); ``l`` in micrometres.
    """
    lam = np.asarray(wavelength_nm, dtype=float)
    m = np.asarray(air_mass_value, dtype=float)[..., None]
    t = _turbidity(turbidity)
    beta = 0.04608 * t - 0.04586
    table = solar_table()
    k_o = np.interp(lam, table[:, 0], table[:, 2])
    mu = lam / 1000.0
    optical = 0.008735 * mu ** -4.08 + beta[..., None] * mu ** -ANGSTROM_ALPHA + (
        k_o * ozone_atm_cm)
    return np.exp(-optical * m)


def sun_chromaticity(zenith_deg, turbidity) -> tuple[np.ndarray, np.ndarray]:
    """CIE 1931 chromaticity (x, y) of the direct sun at zenith angle ``zenith_deg`` (degrees,
    clipped into [0, 90]) for turbidity T: ``XYZ = sum E0(l) tau(l) cmf(l) dl`` over 380-780
    nm (5 nm; the extraterrestrial spectrum interpolated linearly onto the CMF grid)."""
    cmf = cmf_table()
    lam = cmf[:, 0]
    e0 = np.interp(lam, solar_table()[:, 0], solar_table()[:, 1])
    tau = sun_transmittance(lam, air_mass(zenith_deg), turbidity)
    xyz = (e0 * tau) @ cmf[:, 1:]
    total = xyz.sum(axis=-1)
    return xyz[..., 0] / total, xyz[..., 1] / total


def sun_rgb(zenith_deg, turbidity) -> np.ndarray:
    """The sun's colour (..., 3): linear sRGB of luminance 1 of :func:`sun_chromaticity`.  The
    beam's luminance stays gensky's (:mod:`povsky.daylight.photometry`); this only tints it:
    white-ish and slightly warm overhead, orange-red on the horizon (in gamut,
    :func:`to_gamut`)."""
    x, y = sun_chromaticity(zenith_deg, turbidity)
    return to_gamut(chromaticity_to_rgb(x, y))
