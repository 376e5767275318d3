"""Real spherical harmonics (orthonormal on the unit sphere), vectorised.

Used by :mod:`povsky.sky.steering` through the addition theorem

    P_l(u . s) = 4 pi / (2l + 1) * sum_m Y_lm(u) Y_lm(s),

which turns the steerability of a polynomial in ``u . s`` (paper section 3.2) into a linear
system for the real SH of degree ``l <= N``.

Conventions: ``Y_l0 = K_l0 P_l(z)``, ``Y_lm = sqrt(2) K_lm P_l^m(z) cos(m phi)`` and
``Y_l,-m = sqrt(2) K_lm P_l^m(z) sin(m phi)`` for ``m > 0``, without the Condon-Shortley phase.
The column of ``(l, m)`` is ``l^2 + l + m`` (order ``m = -l..l`` within a band).

The angles are never formed: ``sin^m(theta) cos(m phi)`` and ``sin^m(theta) sin(m phi)`` are the
real and imaginary parts of ``(x + i y)^m`` (a stable two-term recurrence), and the remaining
polynomial part of the normalised associated Legendre function obeys the standard three-term
recurrence in ``z``.  This is exact at the poles and for tiny components.
"""

from __future__ import annotations

import numpy as np

from povsky.errors import PovskyError

__all__ = ["real_sh", "sh_index", "n_sh", "unit_vectors"]


def n_sh(l_max: int) -> int:
    """Number of real SH of degree ``<= l_max``: ``(l_max + 1)^2``."""
    return (l_max + 1) ** 2


def sh_index(l: int, m: int) -> int:  # noqa: E741 - l is the standard name
    """Column of ``Y_lm`` in :func:`real_sh`'s output."""
    return l * l + l + m


def unit_vectors(v, what: str = "direction vectors") -> np.ndarray:
    """Normalise vectors (..., 3) robustly (scaled by the largest component first).

    Raises PovskyError for a wrong shape, a non-finite or a zero vector.
    """
    v = np.asarray(v, dtype=float)
    if v.ndim == 0 or v.shape[-1] != 3:
        raise PovskyError(f"{what} must have shape (..., 3), got {v.shape}")
    scale = np.max(np.abs(v), axis=-1, keepdims=True)
    if not np.all(np.isfinite(scale)):
        raise PovskyError(f"{what} must be finite")
    if np.any(scale == 0):
        raise PovskyError(f"{what} must be non-zero")
    w = v / scale
    return w / np.linalg.norm(w, axis=-1, keepdims=True)


def real_sh(l_max: int, v) -> np.ndarray:
    """Orthonormal real spherical harmonics of degree ``<= l_max`` at directions ``v``.

    Parameters
    ----------
    l_max : int
        Largest degree, ``>= 0``.
    v : array_like (..., 3)
        Directions; normalised here (need not be unit).

    Returns
    -------
    ndarray (..., (l_max + 1)^2), columns ordered ``(l, m = -l..l)``.
    """
    if isinstance(l_max, bool) or int(l_max) != l_max or l_max < 0:
        raise PovskyError(f"the spherical-harmonic degree must be a whole number >= 0, got "
                          f"{l_max!r}")
    l_max = int(l_max)
    u = unit_vectors(v)
    x, y, z = u[..., 0], u[..., 1], u[..., 2]
    out = np.empty(u.shape[:-1] + (n_sh(l_max),))

    # Re/Im of (x + i y)^m for m = 0..l_max
    cm = [np.ones_like(x)]
    sm = [np.zeros_like(x)]
    for _ in range(l_max):
        c, s = cm[-1], sm[-1]
        cm.append(x * c - y * s)
        sm.append(x * s + y * c)

    q_mm = np.full_like(z, 1.0 / np.sqrt(4.0 * np.pi))  # polynomial part of Y_mm
    sqrt2 = np.sqrt(2.0)
    for m in range(l_max + 1):
        if m > 0:
            q_mm = q_mm * np.sqrt((2.0 * m + 1.0) / (2.0 * m))
        q_prev2 = None
        q_prev = q_mm
        for l in range(m, l_max + 1):  # noqa: E741
            if l == m:
                q = q_mm
            elif l == m + 1:
                q = np.sqrt(2.0 * m + 3.0) * z * q_mm
            else:
                a = np.sqrt((4.0 * l * l - 1.0) / (l * l - m * m))
                b = np.sqrt(((l - 1.0) ** 2 - m * m) / (4.0 * (l - 1.0) ** 2 - 1.0))
                q = a * (z * q_prev - b * q_prev2)
            if l > m:
                q_prev2, q_prev = q_prev, q
            if m == 0:
                out[..., sh_index(l, 0)] = q
            else:
                out[..., sh_index(l, m)] = sqrt2 * q * cm[m]
                out[..., sh_index(l, -m)] = sqrt2 * q * sm[m]
    return out
