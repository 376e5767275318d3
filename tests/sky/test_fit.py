"""povsky.sky.fit: Legendre least-squares fits of the indicatrix (eq. 11), non-negativity."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import legendre as npleg
from scipy.integrate import quad
from scipy.optimize import minimize

from povsky.errors import PovskyError
from povsky.sky.fit import MAX_ORDER, SkyPolynomial, fit_indicatrix, fit_rms
from povsky.sky.models import CIE_SKIES, CLEAR, indicatrix

EQ11 = np.array([0.5012, 1.9116, 3.3911])
DENSE = np.linspace(-1.0, 1.0, 200001)


def printed_l3(t):
    """Eq. (9)/(11)'s L3 with the printed constant 0.91."""
    t = np.clip(t, -1, 1)
    return 0.91 + 10 * np.exp(-3 * np.arccos(t)) + 0.45 * t * t


def test_eq11_reproduced_by_angle_fit():
    p = fit_indicatrix(CLEAR, 2, "angle")
    assert np.all(np.abs(p.monomial - EQ11) <= 4e-3), p.monomial
    assert np.allclose(p.monomial, [0.50211, 1.91001, 3.38801], atol=1e-5)
    assert not p.constrained and p.weighting == "angle"
    # with the printed 0.91 in place of 1 - 10 exp(-3 pi/2) = 0.91017: the digits in
    # docs/pov-facts.md
    q = fit_indicatrix(printed_l3, 2, "angle")
    assert np.allclose(q.monomial, [0.5019, 1.9100, 3.3880], atol=6e-5)
    # the solid-angle fit does not reproduce eq. (11)
    assert np.max(np.abs(fit_indicatrix(CLEAR, 2, "solid-angle").monomial - EQ11)) > 0.2


def test_solid_angle_fit_is_the_legendre_projection():
    """Uniform in t: c_l = (2l+1)/2 int f P_l dt, computed independently by adaptive quad."""
    p = fit_indicatrix(CLEAR, 4, "solid-angle")
    for l in range(5):  # noqa: E741
        Pl = npleg.Legendre.basis(l)
        ref = (2 * l + 1) / 2 * quad(lambda t, Pl=Pl: indicatrix(CLEAR, t) * Pl(t), -1, 1,
                                     limit=400, epsabs=1e-13, epsrel=1e-13)[0]
        assert p.legendre[l] == pytest.approx(ref, abs=1e-10)
    # a coarser quadrature in t gave 0.7847 + 1.1543 t + 2.3264 t^2 (docs/pov-facts.md)
    assert np.allclose(fit_indicatrix(CLEAR, 2, "solid-angle").monomial,
                       [0.7852, 1.1538, 2.3252], atol=1e-4)


def test_angle_fit_is_least_squares_in_gamma():
    p = fit_indicatrix(CLEAR, 3, "angle")

    def obj(c):
        return quad(lambda g: (npleg.legval(np.cos(g), c) - indicatrix(CLEAR, np.cos(g))) ** 2,
                    0, np.pi, limit=200)[0]

    grad = [(obj(p.legendre + h) - obj(p.legendre - h)) / 2e-6 for h in np.eye(4) * 1e-6]
    assert np.max(np.abs(grad)) < 1e-6


@pytest.mark.parametrize("order,rms", [(1, 0.91), (2, 0.59), (3, 0.42), (4, 0.31), (6, 0.18),
                                       (8, 0.12)])
def test_rms_misfits_of_facts(order, rms):
    p = fit_indicatrix(CLEAR, order, "solid-angle")
    assert round(fit_rms(p, CLEAR, "solid-angle"), 2) == rms


def test_rms_decreases_with_order():
    for w in ("angle", "solid-angle"):
        r = [fit_rms(fit_indicatrix(CLEAR, n, w), CLEAR, w) for n in range(MAX_ORDER + 1)]
        assert np.all(np.diff(r) < 0)


def test_polynomials_are_reproduced_exactly():
    for w in ("angle", "solid-angle"):
        p = fit_indicatrix(lambda t: 1 + 2 * t + 3 * t**2 - 0.5 * t**5, 6, w)
        assert np.allclose(p.monomial, [1, 2, 3, 0, 0, -0.5, 0], atol=1e-11)


@pytest.mark.parametrize("weighting", ["angle", "solid-angle"])
@pytest.mark.parametrize("k", sorted(CIE_SKIES))
def test_every_fit_is_nonnegative(k, weighting):
    """A basis light is a physical sky: P >= 0 on [-1, 1], orders 0..12, all 15 sky types."""
    sky = CIE_SKIES[k]
    for n in range(MAX_ORDER + 1):
        p = fit_indicatrix(sky, n, weighting)
        assert p.order == n
        assert p.minimum() >= 0.0
        assert p(DENSE).min() >= 0.0, (k, weighting, n)
        plain = fit_indicatrix(sky, n, weighting, nonnegative=False)
        assert p.constrained == (plain(DENSE).min() < 0)
        if k == 12:
            assert not p.constrained  # the paper's sky never needs the constraint


def test_constrained_cases_recorded():
    got = {(k, w, n) for k in (13, 14, 15) for w in ("angle", "solid-angle")
           for n in range(MAX_ORDER + 1) if fit_indicatrix(CIE_SKIES[k], n, w).constrained}
    assert got == {(13, "angle", 1), (13, "angle", 2), (13, "solid-angle", 1),
                   (14, "angle", 1), (14, "angle", 2), (14, "solid-angle", 1),
                   (15, "angle", 1), (15, "angle", 2), (15, "angle", 3),
                   (15, "solid-angle", 1), (15, "solid-angle", 3)}


def test_nonnegative_false_returns_the_plain_fit():
    p = fit_indicatrix(CIE_SKIES[15], 1, "angle", nonnegative=False)
    assert not p.constrained and p.minimum() < -1.0


def test_constrained_fit_is_optimal():
    """Against an independent solver (SLSQP on a grid) and the naive shifted fit."""
    sky = CIE_SKIES[15]
    for n, w in [(1, "angle"), (3, "angle"), (3, "solid-angle")]:
        p = fit_indicatrix(sky, n, w)
        plain = fit_indicatrix(sky, n, w, nonnegative=False)
        assert p.constrained
        assert p.minimum() == pytest.approx(0.0, abs=1e-6)  # the constraint is active
        r = fit_rms(p, sky, w)
        assert r >= fit_rms(plain, sky, w)
        shifted = SkyPolynomial(plain.legendre - np.r_[plain.minimum(), np.zeros(n)], w)
        assert r < fit_rms(shifted, sky, w)
        grid = np.linspace(-1, 1, 801)
        res = minimize(lambda c, w=w: fit_rms(SkyPolynomial(c, w), sky, w) ** 2, plain.legendre,
                       method="SLSQP",
                       constraints=[{"type": "ineq",
                                     "fun": lambda c, grid=grid: npleg.legval(grid, c)}],
                       options={"ftol": 1e-14, "maxiter": 500})
        assert r**2 <= res.fun * (1 + 1e-6)


def test_order_zero_is_the_mean():
    p = fit_indicatrix(CLEAR, 0, "solid-angle")
    mean = quad(lambda t: indicatrix(CLEAR, t), -1, 1, limit=200)[0] / 2
    assert p.legendre[0] == pytest.approx(mean, rel=1e-10)
    q = fit_indicatrix(CLEAR, 0, "angle")
    mean_g = quad(lambda g: indicatrix(CLEAR, np.cos(g)), 0, np.pi)[0] / np.pi
    assert q.legendre[0] == pytest.approx(mean_g, rel=1e-10)


@pytest.mark.parametrize("order", [-1, 13, 100, 1.5, "2", None, True, np.nan])
def test_bad_orders(order):
    with pytest.raises(PovskyError, match="order"):
        fit_indicatrix(CLEAR, order)


def test_order_12_supported_and_float_integral_accepted():
    p = fit_indicatrix(CLEAR, 12)
    assert p.order == 12 and np.all(np.isfinite(p.legendre))
    assert fit_indicatrix(CLEAR, 2.0) == fit_indicatrix(CLEAR, 2)


def test_bad_weighting_and_function():
    with pytest.raises(PovskyError, match="weighting"):
        fit_indicatrix(CLEAR, 2, "uniform")
    with pytest.raises(PovskyError):
        fit_indicatrix(lambda t: np.full_like(t, np.nan), 2)
    with pytest.raises(PovskyError):
        fit_indicatrix(42, 2)


def test_sky_polynomial_basics():
    p = SkyPolynomial.from_monomial(EQ11)
    assert np.allclose(p.monomial, EQ11)
    t = np.linspace(-1, 1, 7)
    assert np.allclose(p(t), EQ11[0] + EQ11[1] * t + EQ11[2] * t**2)
    tmin = -EQ11[1] / (2 * EQ11[2])
    assert p.minimum() == pytest.approx(EQ11[0] + EQ11[1] * tmin + EQ11[2] * tmin**2, rel=1e-12)
    assert p.argmin() == pytest.approx(tmin, abs=1e-9)
    assert p.maximum() == pytest.approx(EQ11.sum())
    assert p == SkyPolynomial.from_monomial(EQ11) and p != SkyPolynomial([1.0])
    with pytest.raises((AttributeError, TypeError)):
        p.legendre = np.zeros(3)
    with pytest.raises(ValueError):
        p.legendre[0] = 5.0
    with pytest.raises(PovskyError):
        SkyPolynomial([])
    with pytest.raises(PovskyError):
        SkyPolynomial([1.0, np.inf])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-10, 10, allow_nan=False), min_size=1, max_size=13))
def test_minimum_maximum_match_dense_grid(coeffs):
    p = SkyPolynomial(coeffs)
    vals = p(DENSE)
    scale = 1 + np.abs(coeffs).sum()
    assert p.minimum() <= vals.min() + 1e-12 * scale
    assert p.minimum() >= vals.min() - 1e-6 * scale
    assert p.maximum() >= vals.max() - 1e-12 * scale
    assert p.maximum() <= vals.max() + 1e-6 * scale
