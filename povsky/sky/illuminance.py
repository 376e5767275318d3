"""Illuminance of the composed sky on a horizontal surface (klux), by quadrature.

The composed sky of a frame (paper eq. 12 and section 4.4, in kcd/m^2) is
``clear_scale L2(u) L3(u . s) + overcast_scale (1 + 2 u_z) / 3`` with the scales of
:func:`povsky.sky.scales.sky_scales`; its horizontal illuminance is
``E_h = integral over the upper hemisphere of L(u) u_z d omega``.  The integral is a product
rule: Gauss-Legendre in ``u_z`` and the periodic trapezoid rule in azimuth, refined until two
resolutions agree (the circumsolar peak ``exp(d gamma)`` has a kink at the sun).
"""

from __future__ import annotations

import numpy as np

from povsky.sky.models import CieSky, gradation, indicatrix
from povsky.sky.scales import DEFAULT_TURBIDITY, as_sun_vectors, sky_scales

__all__ = ["horizontal_illuminance", "overcast_horizontal_factor"]


def _grid(n_mu: int, n_phi: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n_mu)
    mu = 0.5 * (x + 1.0)  # u_z in (0, 1)
    wmu = 0.5 * w
    phi = (np.arange(n_phi) + 0.5) * (2.0 * np.pi / n_phi)
    r = np.sqrt(1.0 - mu**2)
    u = np.stack([r[:, None] * np.cos(phi)[None, :], r[:, None] * np.sin(phi)[None, :],
                  np.broadcast_to(mu[:, None], (n_mu, n_phi))], axis=-1)
    weights = (wmu * mu)[:, None] * np.full(n_phi, 2.0 * np.pi / n_phi)[None, :]
    return u.reshape(-1, 3), weights.reshape(-1)


def _clear_integral(sky: CieSky, suns: np.ndarray, n_mu: int, n_phi: int) -> np.ndarray:
    u, w = _grid(n_mu, n_phi)
    g = gradation(sky, u[:, 2]) * w  # (P,)
    out = np.empty(suns.shape[0])
    for i, s in enumerate(suns):
        out[i] = float(np.dot(g, indicatrix(sky, np.clip(u @ s, -1.0, 1.0))))
    return out


#: ``integral of (1 + 2 u_z)/3 * u_z d omega`` over the upper hemisphere: (pi + 4 pi / 3) / 3.
_OVERCAST_INTEGRAL = (np.pi + 4.0 * np.pi / 3.0) / 3.0


def overcast_horizontal_factor() -> float:
    """Horizontal illuminance of the overcast sky of eq. (8) with zenith luminance 1: 7 pi/9."""
    return float(_OVERCAST_INTEGRAL)


def horizontal_illuminance(sky: CieSky, suns, b=1.0, turbidity: float = DEFAULT_TURBIDITY,
                           rtol: float = 1e-4) -> np.ndarray:
    """Horizontal illuminance (klux) of each frame's composed sky, (F,), sun excluded.

    ``suns`` (F, 3) math frame, ``b`` cloudiness (number or (F,)).  The quadrature is refined
    (doubling both resolutions) until it changes by less than ``rtol`` relative.
    """
    s = as_sun_vectors(suns)
    clear, overcast = sky_scales(sky, s, b, turbidity=turbidity)
    n_mu, n_phi = 48, 96
    prev = _clear_integral(sky, s, n_mu, n_phi)
    for _ in range(4):
        n_mu, n_phi = 2 * n_mu, 2 * n_phi
        cur = _clear_integral(sky, s, n_mu, n_phi)
        done = np.all(np.abs(cur - prev) <= rtol * np.maximum(np.abs(cur), 1e-30))
        prev = cur
        if done:
            break
    return clear * prev + overcast * _OVERCAST_INTEGRAL
