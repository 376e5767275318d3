"""Steering weights (paper section 3, eqs. (6), (12), (13)) and the overcast fit v0 (4.4).

A polynomial ``P(t) = sum_l c_l P_l(t)`` of order N in ``t = u . s`` is steerable: there are
weights ``alpha_i(s)`` for K fixed directions ``s_i`` with

    sum_i alpha_i(s) P(u . s_i) = P(u . s)   for all u.

By the addition theorem ``P_l(u . s) = 4 pi/(2l+1) sum_m Y_lm(u) Y_lm(s)`` this holds iff
``sum_i alpha_i Y_lm(s_i) = Y_lm(s)`` for every band ``l`` with ``c_l != 0``: a linear system
``Y alpha = y(s)`` with ``Y[(l, m), i] = Y_lm(s_i)``.  It needs ``rank Y`` = the number of SH
of the active bands (``(N + 1)^2`` when all ``c_l != 0``: the paper's 9 for N = 2, although
its monomial vector (13) has 10 entries, since ``s_x^2 + s_y^2 + s_z^2 = 1``).  A band with
``c_l = 0`` needs no steering.  ``alpha = Y^+ y(s)`` (SVD pseudo-inverse, the minimum-norm
solution when there are more directions than needed).

The basis image i is rendered under ``L2(u) P(u . s_i)`` (eq. (10)); the clear sky for sun
``s`` is then ``L1(s) sum_i alpha_i(s) L2(u) P(u . s_i)`` (eq. (12)).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.polynomial import legendre as npleg

from povsky.errors import RankDeficientError
from povsky.sky.fit import SkyPolynomial, check_order
from povsky.sky.models import CLEAR, CieSky, gradation
from povsky.sky.sh import real_sh, sh_index, unit_vectors

__all__ = [
    "Steering",
    "make_steering",
    "monomial_vector",
    "monomial_weights",
    "OvercastFit",
    "overcast_fit",
]

#: A band ``l`` is active when ``|c_l| > BAND_TOL * max_l |c_l|``.
BAND_TOL = 1e-12


@dataclass(frozen=True, eq=False)
class Steering:
    """Steering of a polynomial ``P`` (Legendre coefficients) onto K fixed directions.

    Build it with :func:`make_steering`.  Attributes: ``legendre`` (c_0..c_N), ``directions``
    (K, 3) unit vectors, ``bands`` (the active degrees), ``singular_values`` of the active
    SH matrix, ``rank``, ``rcond``.
    """

    legendre: np.ndarray
    directions: np.ndarray
    bands: tuple[int, ...]
    singular_values: np.ndarray
    rank: int
    rcond: float
    _rows: np.ndarray
    _pinv: np.ndarray  # (K, n_active)

    @property
    def order(self) -> int:
        return self.legendre.size - 1

    @property
    def n_directions(self) -> int:
        return self.directions.shape[0]

    @property
    def n_active(self) -> int:
        """Number of SH functions to steer: ``sum over active bands of (2l + 1)``."""
        return int(self._rows.size)

    @property
    def condition_number(self) -> float:
        """``sigma_max / sigma_min`` of the active SH matrix (orthonormal real SH)."""
        sv = self.singular_values
        return float(sv[0] / sv[self.n_active - 1])

    @property
    def pinv(self) -> np.ndarray:
        """The pseudo-inverse ``Y^+`` (K, n_active); ``alpha(s) = Y^+ y(s)``."""
        return self._pinv

    def sh_targets(self, s) -> np.ndarray:
        """The active SH at ``s`` (..., n_active)."""
        return real_sh(self.order, s)[..., self._rows]

    def weights(self, s) -> np.ndarray:
        """Steering weights ``alpha(s)`` (..., K) for suns ``s`` (..., 3) (eq. (13))."""
        return self.sh_targets(s) @ self._pinv.T

    def noise_gain(self, s) -> np.ndarray:
        """``sum_i |alpha_i(s)|``: the amplification of per-image noise (...,)."""
        return np.sum(np.abs(self.weights(s)), axis=-1)

    def basis_values(self, u) -> np.ndarray:
        """``P(u . s_i)`` (..., K): the steerable factor of the K basis lights at ``u``."""
        u = unit_vectors(u, "u")
        return npleg.legval(u @ self.directions.T, self.legendre)

    def residual(self, s, u) -> np.ndarray:
        """``|sum_i alpha_i(s) P(u . s_i) - P(u . s)|`` for broadcast ``s`` and ``u`` (..., 3)."""
        s = unit_vectors(s, "s")
        u = unit_vectors(u, "u")
        s, u = np.broadcast_arrays(s, u)
        steered = np.sum(self.weights(s) * self.basis_values(u), axis=-1)
        exact = npleg.legval(np.sum(u * s, axis=-1), self.legendre)
        return np.abs(steered - exact)


def _active_rows(legendre: np.ndarray) -> tuple[tuple[int, ...], np.ndarray]:
    cmax = float(np.max(np.abs(legendre)))
    bands = tuple(
        l for l, c in enumerate(legendre) if cmax > 0 and abs(c) > BAND_TOL * cmax  # noqa: E741
    )
    rows = [sh_index(l, m) for l in bands for m in range(-l, l + 1)]  # noqa: E741
    return bands, np.array(rows, dtype=int)


def _diagnose(dirs: np.ndarray, needed: int, rank: int, bands) -> str:
    K = dirs.shape[0]
    parts = [
        f"the {K} directions span rank {rank} of the {needed} spherical harmonics of "
        f"bands l = {list(bands)}; steering needs at least {needed} well-spread directions"
    ]
    if needed > K:
        parts.append(f"too few directions ({K} < {needed})")
    dist = np.linalg.norm(dirs[:, None, :] - dirs[None, :, :], axis=-1)
    i, j = np.nonzero(np.triu(dist < 1e-6, k=1))
    if i.size:
        pairs = ", ".join(f"{a}={b}" for a, b in zip(i.tolist(), j.tolist(), strict=True))
        parts.append(f"duplicate directions (indices {pairs})")
    sv = np.linalg.svd(dirs, compute_uv=False)
    aff = np.linalg.svd(np.hstack([dirs, np.ones((K, 1))]), compute_uv=False)
    if K >= 3 and sv[-1] < 1e-9 * sv[0]:
        parts.append("the directions are coplanar (on one great circle)")
    elif K >= 4 and aff[-1] < 1e-9 * aff[0]:
        parts.append("the directions lie on one circle of the sphere (e.g. the same elevation)")
    return "; ".join(parts)


def make_steering(poly, directions, rcond: float = 1e-10) -> Steering:
    """Build the steering of ``poly`` onto ``directions`` (section 3, eq. (13) in SH form).

    Parameters
    ----------
    poly : SkyPolynomial or array_like
        The polynomial, or its Legendre coefficients ``c_0..c_N`` (order <= 12).
    directions : array_like (K, 3)
        Basis sun directions (math frame); normalised here.
    rcond : float
        Singular values below ``rcond * sigma_max`` count as zero (rank detection).

    Raises
    ------
    RankDeficientError
        If the directions do not span the active SH (too few, duplicates, coplanar, ...).
    """
    c = poly.legendre if isinstance(poly, SkyPolynomial) else np.asarray(poly, dtype=float)
    c = np.array(c, dtype=float).reshape(-1)
    check_order(c.size - 1)
    dirs = unit_vectors(directions, "basis directions")
    if dirs.ndim != 2 or dirs.shape[0] == 0:
        raise RankDeficientError(f"basis directions must have shape (K, 3), got {dirs.shape}")
    bands, rows = _active_rows(c)
    if not bands:
        raise RankDeficientError("the polynomial is identically zero: nothing to steer")
    Y = real_sh(c.size - 1, dirs)[:, rows].T  # (n_active, K)
    U, sv, Vt = np.linalg.svd(Y, full_matrices=False)
    rank = int(np.sum(sv > rcond * sv[0]))
    needed = rows.size
    if rank < needed:
        raise RankDeficientError(_diagnose(dirs, needed, rank, bands))
    pinv = (Vt.T / sv) @ U.T  # (K, n_active)
    for arr in (c, dirs, sv, pinv, rows):
        arr.setflags(write=False)
    return Steering(c, dirs, bands, sv, rank, float(rcond), rows, pinv)


def monomial_vector(s) -> np.ndarray:
    """``v1(s) = (1, sx, sy, sz, sx^2, sx sy, sx sz, sy^2, sy sz, sz^2)`` (eq. (13)), (..., 10)."""
    s = unit_vectors(s, "s")
    x, y, z = s[..., 0], s[..., 1], s[..., 2]
    return np.stack([np.ones_like(x), x, y, z, x * x, x * y, x * z, y * y, y * z, z * z], axis=-1)


def monomial_weights(directions, s, rcond: float = 1e-10) -> np.ndarray:
    """The paper's own N = 2 steering: ``alpha = v1(s) M9^#`` (eq. (13)).

    ``M9`` (K, 10) has rows ``v1(s_i)``; ``#`` is the least-squares pseudo-inverse.  Exact for
    any polynomial of order <= 2, and equal to the SH path's minimum-norm weights when all
    three bands are active, since both then solve the same (consistent) system.  Returns
    (..., K).
    """
    M = monomial_vector(directions)
    return monomial_vector(s) @ np.linalg.pinv(M, rcond=rcond)


class OvercastFit(NamedTuple):
    """Result of :func:`overcast_fit`: weights ``beta`` (K,) and the relative RMS misfit."""

    beta: np.ndarray
    relative_rms: float


def overcast_fit(steering: Steering, sky: CieSky = CLEAR, n_quad: int = 256) -> OvercastFit:
    """Section 4.4's v0: weights ``beta`` with ``L2(u) sum_i beta_i P(u . s_i) ~ (1+2u_z)/3``.

    Least squares over the upper hemisphere in solid angle.  ``sum_i beta_i P(u . s_i)`` can
    be any combination of the active SH; the target ``(1 + 2 u_z)/3``, the gradation ``L2`` and
    the measure are all symmetric about the zenith, so the optimum is zonal:
    ``Q(u_z) = sum_{l active} q_l P_l(u_z)`` with ``q`` fitted on ``u_z`` in [0, 1].  It is then
    steered like a sun at the zenith band by band: ``sum_i beta_i Y_lm(s_i) = (q_l / c_l)
    Y_lm(z)``, ``beta = Y^+ (...)``.

    The paper writes v0 as a 10-vector ``(beta_0, 0, 0, beta_1, 0, ..., beta_2)`` in the monomial
    space and applies ``M9^#``; that space is not the row space of ``M9`` (it contains the
    direction ``1 - sx^2 - sy^2 - sz^2``, zero on the sphere), so ``v0 M9^#`` does not in general
    reproduce the fitted function.  Working in SH avoids this.

    Returns ``(beta, relative_rms)``: relative RMS = ``||L2 Q - O|| / ||O||`` over the hemisphere.
    """
    x, w = npleg.leggauss(n_quad)
    z = (x + 1.0) / 2.0
    w = w / 2.0
    target = (1.0 + 2.0 * z) / 3.0
    g = gradation(sky, z)
    bands = list(steering.bands)
    basis = npleg.legvander(z, steering.order)[:, bands] * g[:, None]
    sw = np.sqrt(w)
    q = np.linalg.lstsq(basis * sw[:, None], target * sw, rcond=None)[0]
    err = basis @ q - target
    rel = float(np.sqrt(np.sum(w * err * err) / np.sum(w * target * target)))
    coef = {l: q[k] / steering.legendre[l] for k, l in enumerate(bands)}  # noqa: E741
    t = np.zeros(steering.n_active)
    rows = steering._rows
    for l, factor in coef.items():  # noqa: E741
        t[np.nonzero(rows == sh_index(l, 0))[0][0]] = factor * np.sqrt((2 * l + 1) / (4 * np.pi))
    beta = steering.pinv @ t
    return OvercastFit(beta=beta, relative_rms=rel)
