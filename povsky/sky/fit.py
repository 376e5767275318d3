"""Polynomial approximation of the indicatrix ``L3(t)``, ``t = u . s`` (paper section 4.3).

The paper fits a second-order polynomial, eq. (11)::

    L3(t) ~ 0.5012 + 1.9116 t + 3.3911 t^2

which is reproduced by a least-squares fit **uniform in the angle** gamma = arccos t on
[0, pi] (``weighting="angle"``).  The alternative ``weighting="solid-angle"`` is uniform in
``t`` (i.e. in solid angle around the sun).  Any order ``0 <= N <= MAX_ORDER`` is supported.

Both integrals are evaluated by Gauss-Legendre quadrature **in gamma** (with the extra factor
``sin gamma`` for the solid-angle measure, since ``dt = sin gamma d gamma``): the CIE
indicatrix ``f(gamma)`` is smooth in gamma but has a square-root singularity in ``t`` at
``t = 1``, which would make quadrature in ``t`` converge slowly.

A basis light must be a physical (non-negative) sky, so with ``nonnegative=True`` a fit that
dips below 0 on [-1, 1] is replaced by the constrained least-squares fit with ``P(t_j) >= 0``
on a dense grid, solved exactly as a least-distance problem by non-negative least squares
(Lawson & Hanson), with the grid refined at any remaining dip (an exchange method).
"""

from __future__ import annotations

import numbers
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre as npleg
from scipy.optimize import minimize_scalar, nnls

from povsky.errors import PovskyError
from povsky.sky.models import CieSky, indicatrix

__all__ = [
    "MAX_ORDER",
    "WEIGHTINGS",
    "SkyPolynomial",
    "fit_indicatrix",
    "fit_rms",
    "check_order",
]

#: Largest supported polynomial order.  Order N needs (N+1)^2 basis images; 12 means 169
#: renders, far beyond any practical bake, and keeps the Legendre least squares well posed.
MAX_ORDER = 12

WEIGHTINGS = ("angle", "solid-angle")

_N_QUAD = 256
_N_GRID = 2001


def check_order(order) -> int:
    """Validate a polynomial order: an integer in [0, MAX_ORDER]; PovskyError otherwise."""
    if isinstance(order, bool):
        raise PovskyError(f"order must be an integer 0..{MAX_ORDER}, got {order!r}")
    if not isinstance(order, numbers.Integral):
        if isinstance(order, numbers.Real) and float(order).is_integer():
            order = int(order)
        else:
            raise PovskyError(f"order must be an integer 0..{MAX_ORDER}, got {order!r}")
    order = int(order)
    if not 0 <= order <= MAX_ORDER:
        raise PovskyError(f"order must be an integer 0..{MAX_ORDER}, got {order}")
    return order


def _check_weighting(weighting: str) -> str:
    if weighting not in WEIGHTINGS:
        raise PovskyError(f"weighting must be one of {', '.join(WEIGHTINGS)}; got {weighting!r}")
    return weighting


@lru_cache(maxsize=8)
def _quadrature(weighting: str, n: int = _N_QUAD) -> tuple[np.ndarray, np.ndarray]:
    """Nodes ``t`` and weights for the fit's measure (Gauss-Legendre in gamma on [0, pi])."""
    x, w = npleg.leggauss(n)
    gamma = (x + 1.0) * (np.pi / 2)
    w = w * (np.pi / 2)
    if weighting == "solid-angle":
        w = w * np.sin(gamma)
    t = np.cos(gamma)
    t.setflags(write=False)
    w.setflags(write=False)
    return t, w


def _as_function(f) -> Callable[[np.ndarray], np.ndarray]:
    if isinstance(f, CieSky):
        sky = f
        return lambda t: indicatrix(sky, t)
    if not callable(f):
        raise PovskyError("f must be a CieSky or a callable L3(t)")
    return f


@dataclass(frozen=True, eq=False)
class SkyPolynomial:
    """A polynomial ``P(t) = sum_l c_l P_l(t)`` on [-1, 1] in the Legendre basis.

    ``legendre`` holds ``c_0 .. c_N``; ``weighting`` names the fit that produced it;
    ``constrained`` is True when the non-negativity constraint was active.
    """

    legendre: np.ndarray
    weighting: str = "angle"
    constrained: bool = False
    _monomial: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        c = np.array(self.legendre, dtype=float).reshape(-1)
        if c.size == 0 or not np.all(np.isfinite(c)):
            raise PovskyError("polynomial coefficients must be finite and non-empty")
        check_order(c.size - 1)
        c.setflags(write=False)
        mono = npleg.leg2poly(c).astype(float)
        mono.setflags(write=False)
        object.__setattr__(self, "legendre", c)
        object.__setattr__(self, "_monomial", mono)

    def __eq__(self, other) -> bool:
        if not isinstance(other, SkyPolynomial):
            return NotImplemented
        return (
            np.array_equal(self.legendre, other.legendre)
            and self.weighting == other.weighting
            and self.constrained == other.constrained
        )

    __hash__ = None  # type: ignore[assignment]

    @classmethod
    def from_monomial(cls, coeffs, weighting: str = "custom") -> SkyPolynomial:
        """Build from monomial coefficients, lowest power first (e.g. eq. (11))."""
        return cls(npleg.poly2leg(np.asarray(coeffs, dtype=float)), weighting=weighting)

    @property
    def order(self) -> int:
        return self.legendre.size - 1

    @property
    def monomial(self) -> np.ndarray:
        """Monomial coefficients, lowest power first (eq. (11)'s form)."""
        return self._monomial

    def __call__(self, t) -> np.ndarray:
        return npleg.legval(np.asarray(t, dtype=float), self.legendre)

    def _candidates(self) -> np.ndarray:
        cands = [np.array([-1.0, 1.0]), np.cos(np.linspace(0.0, np.pi, 513))]
        # drop negligible leading coefficients: they would throw the companion roots off
        c = npleg.legtrim(self.legendre, tol=1e-13 * float(np.max(np.abs(self.legendre))))
        if c.size >= 3:
            roots = npleg.legroots(npleg.legder(c))
            real = roots[np.abs(np.imag(roots)) < 1e-6].real
            cands.append(np.clip(real, -1.0, 1.0))
        return np.concatenate(cands)

    def _extremum(self, sign: float) -> tuple[float, float]:
        t = self._candidates()
        vals = sign * self(t)
        k = int(np.argmin(vals))
        t0, best = float(t[k]), float(vals[k])
        # polish: bounded 1-D search around the best candidate (guards against a missed root)
        h = 2.0 * np.pi / 512
        lo, hi = max(-1.0, t0 - h), min(1.0, t0 + h)
        if hi > lo:
            res = minimize_scalar(
                lambda x: sign * float(self(x)), bounds=(lo, hi), method="bounded",
                options={"xatol": 1e-14},
            )
            if res.fun < best:
                t0, best = float(res.x), float(res.fun)
        return t0, sign * best

    def argmin(self) -> float:
        """Location of the minimum on [-1, 1]."""
        return self._extremum(1.0)[0]

    def minimum(self) -> float:
        """Minimum on [-1, 1]: endpoints, real roots of P', a 513-point check grid, polished."""
        return self._extremum(1.0)[1]

    def maximum(self) -> float:
        """Maximum on [-1, 1] (same method as :meth:`minimum`)."""
        return self._extremum(-1.0)[1]


def _plain_fit(B: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.linalg.lstsq(B, b, rcond=None)[0]


def _nonneg_fit(B: np.ndarray, b: np.ndarray, order: int, margin: float) -> np.ndarray:
    """``min ||B c - b||`` s.t. ``P(t_j) >= margin`` on a grid, by least distance + NNLS.

    With ``B = Q R`` and ``z = R c - Q^T b`` the problem is ``min ||z||`` subject to
    ``E z >= f`` (``E = G R^-1``, ``f = margin - E Q^T b``), which Lawson & Hanson solve by
    the NNLS problem ``min ||[E^T; f^T] w - e_{n+1}||, w >= 0``.  Points where the solution
    still dips below 0 between grid points are added and the problem is solved again.
    """
    Q, R = np.linalg.qr(B)
    qb = Q.T @ b
    grid = np.cos(np.linspace(0.0, np.pi, _N_GRID))
    for _ in range(20):
        G = npleg.legvander(grid, order)
        E = np.linalg.solve(R.T, G.T).T  # G R^-1
        f = margin - E @ qb
        M = np.vstack([E.T, f[None, :]])
        rhs = np.zeros(order + 2)
        rhs[-1] = 1.0
        w, _ = nnls(M, rhs, maxiter=50 * M.shape[1])
        r = M @ w - rhs
        if abs(r[-1]) < 1e-300:  # pragma: no cover - constraints are always feasible
            raise PovskyError("non-negative polynomial fit is infeasible")
        z = -r[:-1] / r[-1]
        c = np.linalg.solve(R, z + qb)
        poly = SkyPolynomial(c)
        if poly.minimum() >= 0.0:
            return c
        grid = np.concatenate([grid, [poly.argmin()]])
    raise PovskyError(  # pragma: no cover - the exchange converges in a few steps
        f"could not make the order-{order} fit non-negative on [-1, 1]"
    )


def fit_indicatrix(
    f, order: int, weighting: str = "angle", nonnegative: bool = True
) -> SkyPolynomial:
    """Least-squares Legendre fit of ``L3(t)`` of order ``order`` (section 4.3, eq. (11)).

    Parameters
    ----------
    f : CieSky or callable
        The indicatrix to fit: a sky (its :func:`povsky.sky.models.indicatrix`) or a function
        of ``t``.
    order : int
        Polynomial order N, ``0 <= N <= MAX_ORDER`` (12).  Other values raise PovskyError.
    weighting : {"angle", "solid-angle"}
        ``"angle"``: uniform in gamma = arccos t on [0, pi] (reproduces eq. (11): for CIE 12,
        0.5021 + 1.9100 t + 3.3880 t^2); ``"solid-angle"``: uniform in ``t``
        (0.7852 + 1.1538 t + 2.3252 t^2).
    nonnegative : bool
        If True and the plain fit is negative somewhere on [-1, 1], return the constrained
        least-squares fit (``constrained=True``) whose minimum is >= 0.  If False return the
        plain fit.
    """
    order = check_order(order)
    weighting = _check_weighting(weighting)
    func = _as_function(f)
    t, w = _quadrature(weighting)
    y = np.asarray(func(t), dtype=float)
    if y.shape != t.shape or not np.all(np.isfinite(y)):
        raise PovskyError("the function to fit must return finite values of the shape of t")
    sw = np.sqrt(w)
    B = npleg.legvander(t, order) * sw[:, None]
    b = y * sw
    c = _plain_fit(B, b)
    poly = SkyPolynomial(c, weighting=weighting, constrained=False)
    if not nonnegative or poly.minimum() >= 0.0:
        return poly
    margin = 1e-9 * max(1.0, float(np.max(np.abs(y))))
    c = _nonneg_fit(B, b, order, margin)
    return SkyPolynomial(c, weighting=weighting, constrained=True)


def fit_rms(poly: SkyPolynomial, f, weighting: str | None = None) -> float:
    """RMS misfit ``sqrt(mean((P - f)^2))`` under the measure of ``weighting``.

    ``weighting`` defaults to the polynomial's own (``"angle"``: mean over gamma in [0, pi];
    ``"solid-angle"``: mean over ``t`` in [-1, 1]).
    """
    if weighting is None:
        weighting = poly.weighting if poly.weighting in WEIGHTINGS else "solid-angle"
    weighting = _check_weighting(weighting)
    func = _as_function(f)
    t, w = _quadrature(weighting)
    err = poly(t) - np.asarray(func(t), dtype=float)
    return float(np.sqrt(np.sum(w * err * err) / np.sum(w)))
