"""Request-aware bases: key suns chosen among the requested frames (paper sections 3, 4.3, 4.4).

The paper steers ``P(u . s)`` exactly for *every* sun with ``(N + 1)^2`` fixed directions
(eqs. (6), (13); 9 for N = 2).  A given request does not need every sun.  By the addition
theorem the steerable factor of the basis light of eq. (10) is

    P(u . s) = sum_lm q_lm(s) Y_lm(u),      q_lm(s) = c_l 4 pi / (2l + 1) Y_lm(s),

so the sky of sun ``s`` is fixed by its *steering vector* ``q(s)`` (the SH targets of
:meth:`povsky.sky.steering.Steering.sh_targets`, band ``l`` scaled by ``c_l 4 pi / (2l + 1)``).  One
day's suns lie on a circle of the sphere (constant declination), and the ``Y_lm`` of degree
``<= N`` restricted to a circle are trigonometric polynomials of degree ``N`` in the hour angle:
they span ``2N + 1`` dimensions, not ``(N + 1)^2``.  A day animation of order N then needs only
``2N + 1`` basis images.  Real sun paths are circles only approximately (the declination drifts
up to 0.4 deg a day near the equinoxes and refraction lifts the sun near the horizon), so the
rank is decided numerically, at a tolerance on the sky error (measured: geometric solstice
paths leave < 3e-5 beyond 2N + 1 directions; refracted paths ~1e-3, so at tolerance 1e-3 a
day takes up to 2N + 3 images, fewer on short winter arcs; a year at 40 deg latitude takes
all ``(N + 1)^2`` for N <= 2 and e.g. 22 of 25 for N = 4, 50 of 81 for N = 8):

* :func:`steering_vectors` gives ``v(s) = T q(s)`` in a *metric* in which the Euclidean norm is
  the L2 norm of the light: ``sky=None`` (``T = I``) the norm of ``P(u . s)`` on the whole
  sphere (rotation-invariant); ``sky=CieSky`` the norm of the basis light ``L2(u) P(u . s)`` on
  the upper hemisphere in solid angle (``T^T T`` = the Gram matrix of ``L2 Y_lm`` there), i.e.
  of the sky that is actually rendered (0 below the horizon, :mod:`povsky.sky.models`).
* **Tolerance.**  A set of basis lights reproduces frame ``f`` with relative sky error
  ``rho_f = ||v(s_f) - sum_k w_k v(s_k)|| / ||v(s_f)||`` (least-squares ``w``, the best possible
  weights in this metric).  ``tolerance = 1e-3`` means: **every** requested frame has
  ``rho_f <= 1e-3``.  With ``frame_weights`` ``a_f`` (e.g. the frame's clear-sky scale from
  :func:`povsky.sky.scales.sky_scales`) the budget is absolute instead: ``a_f ||v_f|| rho_f <=
  tolerance * max_g a_g ||v_g||`` (frames with ``a_f = 0`` are ignored).
* :func:`numerical_rank` counts the directions of the best (SVD) subspace needed for that
  guarantee; :func:`select_key_suns` picks as many **requested suns** as needed by
  column-pivoted QR (greedy: each step takes the frame worst represented so far), refined by a
  maximum-volume swap pass (which bounds the weights), so every basis light is a real sky
  ``L2(u) P(u . s_k)`` aimed at a real sun (non-negative when ``P >= 0`` on [-1, 1], as
  :func:`povsky.sky.fit.fit_indicatrix` ensures by default).

Frame weights are least squares onto the span of the key suns' vectors (the paper's
``M^#`` of eq. (13), restricted to the span); :meth:`KeySunBasis.residual` reports each frame's
``rho``, large for suns outside the request's span (a later request learns that it needs more
images: :func:`extend_key_suns`).  A bake on key suns is a
:class:`povsky.sky.weights.BasisSpec` with ``steering_mode="least-squares"``, whose
:func:`~povsky.sky.weights.image_weights` are the columns (sky images, overcast, lamps; eq. (12)
and section 4.4).

All functions are pure numpy/scipy; vectors in the math frame (x = east, y = north, z = up).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import NamedTuple

import numpy as np
import scipy.linalg
from numpy.polynomial import legendre as npleg

from povsky.errors import PovskyError
from povsky.sky.fit import SkyPolynomial, check_order
from povsky.sky.models import CieSky, gradation
from povsky.sky.sh import real_sh, sh_index, unit_vectors
from povsky.sky.steering import BAND_TOL

__all__ = [
    "DEFAULT_TOLERANCE",
    "NumericalRank",
    "KeySunBasis",
    "steering_vectors",
    "sky_metric",
    "rank_residuals",
    "numerical_rank",
    "select_key_suns",
    "extend_key_suns",
]

#: Default relative sky error per frame.
DEFAULT_TOLERANCE = 1e-3

#: Smallest accepted tolerance: below it rounding in the SVD/QR (~1e-15) would decide.
MIN_TOLERANCE = 1e-11

#: The maximum-volume pass stops when no swap grows the volume by more than this factor.
MAXVOL_SLACK = 0.01

_N_QUAD_Z = 200


# --------------------------------------------------------------------------------------------
# steering vectors and metrics


def _legendre(poly) -> np.ndarray:
    c = poly.legendre if isinstance(poly, SkyPolynomial) else poly
    c = np.array(c, dtype=float).reshape(-1)
    if c.size == 0 or not np.all(np.isfinite(c)):
        raise PovskyError("polynomial coefficients must be finite and non-empty")
    check_order(c.size - 1)
    return c


def _active(c: np.ndarray) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    """Active bands (as :mod:`povsky.sky.steering`), their SH columns, and the band gains per
    row."""
    cmax = float(np.max(np.abs(c)))
    bands = tuple(
        l for l, cl in enumerate(c) if cmax > 0 and abs(cl) > BAND_TOL * cmax  # noqa: E741
    )
    if not bands:
        raise PovskyError("the polynomial is identically zero: nothing to steer")
    rows = np.array([sh_index(l, m) for l in bands for m in range(-l, l + 1)], dtype=int)  # noqa: E741
    gain = np.concatenate([np.full(2 * l + 1, c[l] * 4.0 * np.pi / (2 * l + 1)) for l in bands])  # noqa: E741
    return bands, rows, gain


@lru_cache(maxsize=32)
def _sky_metric_cached(coeffs: tuple[float, ...], sky: CieSky) -> np.ndarray:
    c = np.array(coeffs)
    _, rows, _ = _active(c)
    N = c.size - 1
    x, wz = npleg.leggauss(_N_QUAD_Z)
    z = (x + 1.0) / 2.0
    wz = wz / 2.0
    n_phi = 4 * N + 8  # trapezoid: exact for trigonometric degree < n_phi (here <= 2N)
    phi = 2.0 * np.pi * np.arange(n_phi) / n_phi
    r = np.sqrt(1.0 - z * z)
    u = np.stack(
        [r[:, None] * np.cos(phi)[None, :], r[:, None] * np.sin(phi)[None, :],
         np.broadcast_to(z[:, None], (z.size, n_phi))], axis=-1,
    ).reshape(-1, 3)
    w = (wz[:, None] * gradation(sky, z)[:, None] ** 2 * (2.0 * np.pi / n_phi)).repeat(
        n_phi, axis=1
    ).reshape(-1)
    Y = real_sh(N, u)[:, rows]
    G = (Y * w[:, None]).T @ Y
    lam, E = np.linalg.eigh(0.5 * (G + G.T))
    T = np.sqrt(np.clip(lam, 0.0, None))[:, None] * E.T
    T.setflags(write=False)
    return T


def sky_metric(poly, sky: CieSky) -> np.ndarray:
    """``T`` (M, M) with ``||T q||`` = the upper-hemisphere L2 norm of ``L2(u) sum q_lm Y_lm(u)``.

    ``T^T T = G``, ``G_ij = int_{u_z > 0} L2(u_z)^2 Y_i(u) Y_j(u) dOmega`` over the active SH
    (Gauss-Legendre in ``u_z``, exact trapezoid in azimuth), from the eigen-decomposition of G.
    """
    if not isinstance(sky, CieSky):
        raise PovskyError(f"sky must be a CieSky, got {type(sky).__name__}")
    c = _legendre(poly)
    return _sky_metric_cached(tuple(float(v) for v in c), sky)


def _transform(c: np.ndarray, sky: CieSky | None) -> np.ndarray | None:
    return None if sky is None else _sky_metric_cached(tuple(float(v) for v in c), sky)


def _vectors(c: np.ndarray, suns: np.ndarray, T: np.ndarray | None) -> np.ndarray:
    _, rows, gain = _active(c)
    q = real_sh(c.size - 1, suns)[..., rows] * gain
    return q if T is None else q @ T.T


def steering_vectors(poly, suns, sky: CieSky | None = None) -> np.ndarray:
    """Steering vectors ``v(s)`` (..., M) of the active bands for suns (..., 3).

    ``v = T q``, ``q_lm(s) = c_l 4 pi/(2l+1) Y_lm(s)`` (addition theorem: ``P(u . s) =
    sum_lm q_lm(s) Y_lm(u)``; ``q`` is :meth:`povsky.sky.steering.Steering.sh_targets` scaled per
    band).  ``sky=None``: ``T = I``, ``||v(s) - v(s')||`` is the L2 norm of ``P(u . s) -
    P(u . s')`` over the whole sphere.  ``sky`` given: ``T`` = :func:`sky_metric`, the norm of
    ``L2(u) (P(u . s) - P(u . s'))`` over the upper hemisphere (the rendered sky, eq. (10)).
    Linear: the light ``sum_k w_k L2 P(u . s_k)`` has the vector ``sum_k w_k v(s_k)``.
    """
    c = _legendre(poly)
    return _vectors(c, unit_vectors(suns, "sun vectors"), _transform(c, sky))


# --------------------------------------------------------------------------------------------
# numerical rank


def _check_tolerance(tolerance) -> float:
    try:
        tol = float(tolerance)
    except (TypeError, ValueError):
        raise PovskyError(f"tolerance must be a number, got {tolerance!r}") from None
    if not (np.isfinite(tol) and MIN_TOLERANCE <= tol < 1.0):
        raise PovskyError(
            f"tolerance (relative sky error per frame) must be in [{MIN_TOLERANCE:g}, 1), "
            f"got {tolerance!r}"
        )
    return tol


def _budget_scale(V: np.ndarray, frame_weights) -> np.ndarray:
    """Row scales ``e_f`` with ``e_f ||v_f|| <= 1``: ``1/||v_f||`` or ``a_f / max a_g||v_g||``."""
    norms = np.linalg.norm(V, axis=1)
    if frame_weights is None:
        if np.any(norms == 0):  # pragma: no cover - a non-zero polynomial has no zero vector
            raise PovskyError("a steering vector is zero")
        return 1.0 / norms
    a = np.asarray(frame_weights, dtype=float).reshape(-1)
    if a.size == 1:
        a = np.full(V.shape[0], float(a[0]))
    if a.shape != (V.shape[0],) or not np.all(np.isfinite(a)) or np.any(a < 0):
        raise PovskyError(
            f"the frames' weights must be {V.shape[0]} finite non-negative numbers, got "
            f"shape {a.shape}"
        )
    top = float(np.max(a * norms))
    if top <= 0:
        raise PovskyError("the frames' weights are all zero: no frame to represent")
    return a / top


def _as_matrix(vectors) -> np.ndarray:
    V = np.asarray(vectors, dtype=float)
    if V.ndim != 2 or V.shape[0] == 0 or V.shape[1] == 0 or not np.all(np.isfinite(V)):
        raise PovskyError(f"vectors must be a finite (F, M) array with F, M > 0, got {V.shape}")
    return V


def _svd_worst(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    coords2 = (U * s) ** 2  # (F, p)
    tail = np.cumsum(coords2[:, ::-1], axis=1)[:, ::-1]  # tail[f, r] = sum_{j >= r}
    worst = np.sqrt(np.concatenate([np.max(tail, axis=0), [0.0]]))
    return worst, s, Vt


def rank_residuals(vectors, frame_weights=None) -> np.ndarray:
    """Worst frame error of the best rank-r subspace, ``r = 0 .. min(F, M)`` (length p + 1).

    The rows ``v_f`` are scaled to their budget (``v_f / ||v_f||``, or with ``frame_weights``
    ``a_f v_f / max_g a_g ||v_g||``) and projected onto the leading r right singular vectors;
    entry r is ``max_f`` of the scaled residual norm, i.e. the worst relative sky error (without
    weights).  Non-increasing, ends in 0.
    """
    V = _as_matrix(vectors)
    A = V * _budget_scale(V, frame_weights)[:, None]
    return _svd_worst(A)[0]


class NumericalRank(NamedTuple):
    """``rank`` and the ``singular_values`` of the budget-scaled vector matrix."""

    rank: int
    singular_values: np.ndarray


def numerical_rank(vectors, tolerance: float = DEFAULT_TOLERANCE, frame_weights=None):
    """Smallest r whose best rank-r subspace keeps every frame within ``tolerance``.

    With the unit-scaled rows ``a_f = v_f / ||v_f||`` (see :func:`rank_residuals` for
    ``frame_weights``) and their SVD ``A = U S W^T``: ``rank = min {r : max_f ||a_f - W_r W_r^T
    a_f|| <= tolerance}``.  For the vectors of :func:`steering_vectors` this is the number of
    basis lights (in the best, generally not physical, combinations) needed for a worst
    relative sky error of ``tolerance``; it is *not* ``sigma_r > tolerance sigma_max`` (which
    depends on the number of frames).  Returns ``NumericalRank(rank, singular_values)``.
    """
    tol = _check_tolerance(tolerance)
    V = _as_matrix(vectors)
    A = V * _budget_scale(V, frame_weights)[:, None]
    worst, s, _ = _svd_worst(A)
    rank = int(np.nonzero(worst <= tol)[0][0])
    s.setflags(write=False)
    return NumericalRank(rank, s)


# --------------------------------------------------------------------------------------------
# the key-sun basis


@dataclass(frozen=True, eq=False)
class KeySunBasis:
    """Basis lights ``L2(u) P(u . s_k)`` at K key suns and least-squares frame weights.

    Attributes: ``legendre`` (c_0..c_N of P), ``sky`` (the metric's sky, None = whole sphere),
    ``directions`` (K, 3), ``indices`` (K,) into the request (-1 for a key inherited by
    :func:`extend_key_suns`), ``rank`` (:func:`numerical_rank` of the request),
    ``singular_values`` (of the request's budget-scaled vectors), ``tolerance``,
    ``request_residual`` (F,) relative sky error of every requested frame.
    """

    legendre: np.ndarray
    sky: CieSky | None
    directions: np.ndarray
    indices: np.ndarray
    rank: int
    singular_values: np.ndarray
    tolerance: float
    request_residual: np.ndarray
    _key_vectors: np.ndarray = field(repr=False)  # (K, M)
    _pinv: np.ndarray = field(repr=False)  # (M, K): w = v @ _pinv

    @property
    def order(self) -> int:
        return self.legendre.size - 1

    @property
    def n_keys(self) -> int:
        return int(self.directions.shape[0])

    @property
    def metric(self) -> str:
        """``"sky"`` (upper hemisphere, L2-weighted) or ``"sphere"``."""
        return "sphere" if self.sky is None else "sky"

    @property
    def max_residual(self) -> float:
        """Worst relative sky error over the requested frames."""
        r = self.request_residual
        return float(np.max(r)) if r.size else 0.0

    def vectors(self, suns) -> np.ndarray:
        """:func:`steering_vectors` in this basis's metric (..., M)."""
        s = unit_vectors(suns, "sun vectors")
        return _vectors(self.legendre, s, _transform(self.legendre, self.sky))

    def weights(self, suns) -> np.ndarray:
        """Least-squares weights (..., K): ``sum_k w_k L2 P(u . s_k) ~ L2 P(u . s)`` (eq. (12))."""
        return self.vectors(suns) @ self._pinv

    def residual(self, suns) -> np.ndarray:
        """Relative sky error ``||V_key^T w - v(s)|| / ||v(s)||`` (...,) in this metric."""
        v = self.vectors(suns)
        err = (v @ self._pinv) @ self._key_vectors - v
        return np.linalg.norm(err, axis=-1) / np.linalg.norm(v, axis=-1)

    def noise_gain(self, suns) -> np.ndarray:
        """``sum_k |w_k(s)|``: the amplification of per-image noise (...,)."""
        return np.sum(np.abs(self.weights(suns)), axis=-1)

    def covers(self, suns, tolerance: float | None = None) -> np.ndarray:
        """True where :meth:`residual` <= ``tolerance`` (default: this basis's tolerance)."""
        tol = self.tolerance if tolerance is None else _check_tolerance(tolerance)
        return self.residual(suns) <= tol

    def overcast_weights(self, sky: CieSky, n_quad: int = 256) -> tuple[np.ndarray, float, float]:
        """Section 4.4's v0 on the key suns: ``(beta (K,), fit_rms, key_residual)``.

        The zonal fit ``L2(u) Q(u_z) ~ (1 + 2 u_z)/3`` of :func:`povsky.sky.steering.overcast_fit`
        (``fit_rms`` its relative RMS misfit), then least squares of ``Q``'s vector
        (``P_l(u_z) = sqrt(4 pi/(2l+1)) Y_l0(u)``) onto the key suns' span; ``key_residual``
        is that fit's relative error in this metric.  A day's key suns do not span the
        zenith-symmetric ``Q``: bake an overcast image instead.
        """
        c = self.legendre
        bands, rows, _ = _active(c)
        x, w = npleg.leggauss(n_quad)
        z = (x + 1.0) / 2.0
        w = w / 2.0
        target = (1.0 + 2.0 * z) / 3.0
        basis = npleg.legvander(z, self.order)[:, list(bands)] * gradation(sky, z)[:, None]
        sw = np.sqrt(w)
        qz = np.linalg.lstsq(basis * sw[:, None], target * sw, rcond=None)[0]
        err = basis @ qz - target
        fit_rms = float(np.sqrt(np.sum(w * err * err) / np.sum(w * target * target)))
        e = np.zeros(rows.size)
        for k, l in enumerate(bands):  # noqa: E741
            e[int(np.nonzero(rows == sh_index(l, 0))[0][0])] = qz[k] * np.sqrt(
                4.0 * np.pi / (2 * l + 1)
            )
        T = _transform(c, self.sky)
        v = e if T is None else T @ e
        beta = v @ self._pinv
        res = float(np.linalg.norm(beta @ self._key_vectors - v) / np.linalg.norm(v))
        return beta, fit_rms, res

    @classmethod
    def from_directions(
        cls, poly, directions, sky: CieSky | None = None, tolerance: float = DEFAULT_TOLERANCE
    ) -> KeySunBasis:
        """A basis on given directions (e.g. a manifest's), weights by least squares.

        With directions that span the active SH (``(N+1)^2`` well spread) the weights equal
        :meth:`povsky.sky.steering.Steering.weights` (the unique minimum-norm exact solution);
        otherwise they are the least-squares fit and :meth:`residual` says how well each sun is
        represented.  ``rank``/``singular_values`` describe the directions themselves.
        """
        c = _legendre(poly)
        tol = _check_tolerance(tolerance)
        dirs = unit_vectors(directions, "key directions")
        if dirs.ndim != 2 or dirs.shape[0] == 0:
            raise PovskyError(f"key directions must have shape (K, 3), got {dirs.shape}")
        V = _vectors(c, dirs, _transform(c, sky))
        rank, sv = numerical_rank(V, tol)
        idx = np.arange(dirs.shape[0])
        return _make_basis(c, sky, dirs, V, idx, rank, sv, tol, V)


def _make_basis(c, sky, dirs, key_vectors, indices, rank, sv, tol, request_vectors) -> KeySunBasis:
    Yk = np.array(key_vectors, dtype=float)  # (K, M)
    pinv = np.linalg.pinv(Yk, rcond=1e-13)  # (M, K): least squares onto the span
    err = (request_vectors @ pinv) @ Yk - request_vectors
    res = np.linalg.norm(err, axis=1) / np.linalg.norm(request_vectors, axis=1)
    arrays = (c, dirs, Yk, pinv, res, sv)
    c, dirs, Yk, pinv, res, sv = (np.array(a, dtype=float) for a in arrays)
    idx = np.array(indices, dtype=int)
    for a in (c, dirs, Yk, pinv, res, sv, idx):
        a.setflags(write=False)
    return KeySunBasis(c, sky, dirs, idx, int(rank), sv, float(tol), res, Yk, pinv)


def _pivots(A: np.ndarray, tol: float, kmin: int) -> tuple[np.ndarray, int]:
    """Column-pivoted QR of ``A^T``; the smallest ``k >= kmin`` whose first k pivots leave every
    (scaled) row within ``tol``: ``||R[k:, p]||`` is the residual of pivoted column p."""
    _, R, P = scipy.linalg.qr(A.T, mode="economic", pivoting=True)
    tail = np.sqrt(np.cumsum((R * R)[::-1], axis=0)[::-1])  # (p, F)
    worst = np.concatenate([np.max(tail, axis=1), [0.0]])
    ok = np.nonzero(worst[kmin:] <= tol)[0]
    k = kmin + int(ok[0]) if ok.size else R.shape[0]
    return np.asarray(P, dtype=int), k


def _maxvol(C: np.ndarray, sel: np.ndarray, slack: float = MAXVOL_SLACK) -> np.ndarray:
    """Swap rows into ``sel`` while one grows ``|det C[sel]|`` by more than ``1 + slack``.

    ``B = C C[sel]^-1`` holds every row's coefficients on the selected rows; a swap of row i
    into slot j multiplies the volume by ``|B_ij|`` (Goreinov et al., maxvol) and updates B by a
    rank-one correction.  On exit ``|B| <= 1 + slack``.
    """
    sel = sel.copy()
    K = sel.size
    try:
        B = np.linalg.solve(C[sel].T, C.T).T
    except np.linalg.LinAlgError:  # pragma: no cover - the QR pivots are independent
        return sel
    for it in range(50 * K + 50):
        i, j = np.unravel_index(int(np.argmax(np.abs(B))), B.shape)
        if abs(B[i, j]) <= 1.0 + slack:
            break
        row = B[i, :].copy()
        row[j] -= 1.0
        B -= np.outer(B[:, j], row) / B[i, j]
        sel[j] = i
        if it % 16 == 15:  # refresh against drift of the rank-one updates
            B = np.linalg.solve(C[sel].T, C.T).T
    return sel


def _errors(V: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """Residual norms ``||v_f - proj_span(keys) v_f||`` (F,)."""
    Q, _ = np.linalg.qr(V[keys].T)
    return np.linalg.norm(V - (V @ Q) @ Q.T, axis=1)


def select_key_suns(
    poly,
    suns,
    tolerance: float = DEFAULT_TOLERANCE,
    *,
    sky: CieSky | None = None,
    frame_weights=None,
    refine: bool = True,
) -> KeySunBasis:
    """Key suns among the requested ones so every frame's sky is within ``tolerance``.

    Parameters
    ----------
    poly : SkyPolynomial or array_like
        ``P`` of the basis lights ``L2(u) P(u . s_k)`` (eq. (10)).
    suns : array_like (F, 3)
        The request's sun vectors (math frame).
    tolerance : float
        Worst relative sky error per frame (module docstring), in [1e-11, 1).
    sky : CieSky, optional
        Measure the error on the rendered sky ``L2 P`` over the upper hemisphere (recommended:
        the bake's sky); None measures ``P`` over the whole sphere.
    frame_weights : array_like (F,), optional
        Absolute budget instead of a relative one (e.g. the frames' clear-sky scales).
    refine : bool
        Run the maximum-volume swap pass after the pivoted QR (kept only if the tolerance
        still holds); it bounds the weights' noise gain.

    The count K is the smallest number of leading QR pivots meeting the tolerance
    (usually ``rank``, see :func:`numerical_rank`; a day of order N: ``2N + 1``); the keys are
    requested suns, so a request above the horizon gets key suns above the horizon.
    """
    c = _legendre(poly)
    tol = _check_tolerance(tolerance)
    s = unit_vectors(suns, "sun vectors")
    if s.ndim == 1:
        s = s[None, :]
    if s.ndim != 2 or s.shape[0] == 0:
        raise PovskyError(f"suns must have shape (F, 3) with F >= 1, got {np.shape(suns)}")
    V = _vectors(c, s, _transform(c, sky))
    scale = _budget_scale(V, frame_weights)
    A = V * scale[:, None]
    worst_svd, sv, Wt = _svd_worst(A)
    rank = int(np.nonzero(worst_svd <= tol)[0][0])
    P, K = _pivots(A, tol, 1)
    keys = P[:K]
    if refine and K > 1:
        C = A @ Wt[:K].T
        cand = _maxvol(C, keys)
        if not np.array_equal(np.sort(cand), np.sort(keys)):
            limit = max(tol, float(np.max(scale * _errors(V, keys))))
            if float(np.max(scale * _errors(V, cand))) <= limit * (1.0 + 1e-9):
                keys = cand
    keys = np.sort(keys)
    sv = np.array(sv)
    return _make_basis(c, sky, s[keys], V[keys], keys, rank, sv, tol, V)


def extend_key_suns(
    basis: KeySunBasis, suns, tolerance: float | None = None, *, frame_weights=None
) -> KeySunBasis:
    """Add key suns from a new request so that it, too, is within ``tolerance``.

    The existing keys come first, unchanged (their images are reused; ``indices`` -1); the
    new request's vectors are deflated by their span and pivoted QR picks the fewest new suns
    (possibly none).  ``rank``/``singular_values`` describe the new request alone.
    """
    tol = basis.tolerance if tolerance is None else _check_tolerance(tolerance)
    s = unit_vectors(suns, "sun vectors").reshape(-1, 3)
    c = basis.legendre
    V = _vectors(c, s, _transform(c, basis.sky))
    scale = _budget_scale(V, frame_weights)
    A = V * scale[:, None]
    rank, sv = numerical_rank(V, tol, frame_weights)
    Q, _ = np.linalg.qr(basis._key_vectors.T)
    D = A - (A @ Q) @ Q.T
    P, K = _pivots(D, tol, 0)
    new = np.sort(P[:K])
    dirs = np.vstack([basis.directions, s[new]])
    Yk = np.vstack([basis._key_vectors, V[new]])
    idx = np.concatenate([np.full(basis.n_keys, -1), new])
    return _make_basis(c, basis.sky, dirs, Yk, idx, rank, sv, tol, V)
