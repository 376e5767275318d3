"""povsky.sky.sh: orthonormal real spherical harmonics."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import legendre as npleg
from scipy.special import sph_harm_y
from strategies import unit, unit_vec

from povsky.errors import PovskyError
from povsky.sky.sh import n_sh, real_sh, sh_index

L_MAX = 12


def sphere_quadrature(n):
    """Gauss-Legendre in z times the trapezoid rule in phi: exact for degree <= 2n - 1."""
    z, wz = npleg.leggauss(n)
    phi = np.arange(2 * n) * np.pi / n
    Z, P = np.meshgrid(z, phi, indexing="ij")
    W = np.repeat(wz[:, None], phi.size, axis=1) * (np.pi / n)
    r = np.sqrt(1 - Z**2)
    v = np.stack([r * np.cos(P), r * np.sin(P), Z], axis=-1)
    return v.reshape(-1, 3), W.reshape(-1)


def test_orthonormal_by_quadrature():
    v, w = sphere_quadrature(L_MAX + 2)
    Y = real_sh(L_MAX, v)
    assert Y.shape == (len(v), n_sh(L_MAX)) == (len(v), 169)
    G = Y.T @ (Y * w[:, None])
    assert np.max(np.abs(G - np.eye(169))) < 1e-12


def test_addition_theorem():
    rng = np.random.default_rng(0)
    u = unit(rng.normal(size=(300, 3)))
    s = unit(rng.normal(size=(300, 3)))
    Yu, Ys = real_sh(L_MAX, u), real_sh(L_MAX, s)
    t = np.sum(u * s, axis=-1)
    for l in range(L_MAX + 1):  # noqa: E741
        band = slice(l * l, (l + 1) ** 2)
        lhs = npleg.legval(t, npleg.Legendre.basis(l).coef)
        rhs = 4 * np.pi / (2 * l + 1) * np.sum(Yu[:, band] * Ys[:, band], axis=-1)
        assert np.max(np.abs(lhs - rhs)) < 1e-12, l


def test_matches_scipy_complex_harmonics():
    rng = np.random.default_rng(1)
    v = unit(rng.normal(size=(50, 3)))
    theta = np.arccos(v[:, 2])
    phi = np.arctan2(v[:, 1], v[:, 0]) % (2 * np.pi)
    Y = real_sh(6, v)
    for l in range(7):  # noqa: E741
        for m in range(-l, l + 1):
            c = sph_harm_y(l, abs(m), theta, phi)
            # scipy includes the Condon-Shortley phase (-1)^m; povsky does not
            if m == 0:
                ref = c.real
            elif m > 0:
                ref = np.sqrt(2) * (-1) ** m * c.real
            else:
                ref = np.sqrt(2) * (-1) ** m * c.imag
            assert np.allclose(Y[:, sh_index(l, m)], ref, atol=1e-12), (l, m)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_poles(sign):
    Y = real_sh(L_MAX, [0.0, 0.0, sign])
    for l in range(L_MAX + 1):  # noqa: E741
        for m in range(-l, l + 1):
            expected = sign**l * np.sqrt((2 * l + 1) / (4 * np.pi)) if m == 0 else 0.0
            assert Y[sh_index(l, m)] == pytest.approx(expected, abs=1e-14)


def test_tiny_components_and_scaling():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        a = real_sh(L_MAX, [1e-300, -1e-300, 1.0])
        b = real_sh(L_MAX, [0.0, 0.0, 1.0])
        c = real_sh(L_MAX, [1e-300, 1e-300, 1e-300])
        d = real_sh(L_MAX, [5e-324, 0.0, 0.0])
        e = real_sh(L_MAX, [1e300, 1e300, -1e300])
    assert np.allclose(a, b, atol=1e-14)
    assert np.allclose(c, real_sh(L_MAX, [1.0, 1.0, 1.0]), atol=1e-14)
    assert np.allclose(d, real_sh(L_MAX, [1.0, 0.0, 0.0]), atol=1e-14)
    assert np.allclose(e, real_sh(L_MAX, [1.0, 1.0, -1.0]), atol=1e-14)
    assert np.all(np.isfinite(np.vstack([a, c, d, e])))


def test_shapes():
    v = np.random.default_rng(2).normal(size=(2, 5, 3))
    assert real_sh(3, v).shape == (2, 5, 16)
    assert real_sh(0, [1.0, 2.0, 3.0]).shape == (1,)
    assert real_sh(0, [1.0, 2.0, 3.0])[0] == pytest.approx(1 / np.sqrt(4 * np.pi))


@pytest.mark.parametrize("bad", [[0.0, 0.0, 0.0], [np.nan, 0, 1], [np.inf, 0, 1], [1.0, 2.0]])
def test_bad_vectors(bad):
    with pytest.raises(PovskyError):
        real_sh(2, bad)


@pytest.mark.parametrize("l_max", [-1, 1.5, True])
def test_bad_degree(l_max):
    with pytest.raises(PovskyError):
        real_sh(l_max, [0.0, 0.0, 1.0])


@settings(max_examples=200, deadline=None)
@given(unit_vec, unit_vec, st.floats(0, 2 * np.pi))
def test_band_energy_is_rotation_invariant(u, s, angle):
    """sum_m Y_lm(u) Y_lm(s) depends only on u . s: rotate both about z (and check > poles)."""
    c, sn = np.cos(angle), np.sin(angle)
    R = np.array([[c, -sn, 0], [sn, c, 0], [0, 0, 1]])
    Y1 = real_sh(6, u) * real_sh(6, s)
    Y2 = real_sh(6, R @ u) * real_sh(6, R @ s)
    for l in range(7):  # noqa: E741
        band = slice(l * l, (l + 1) ** 2)
        assert np.sum(Y1[band]) == pytest.approx(np.sum(Y2[band]), abs=1e-12)
        assert np.sum(real_sh(6, u)[band] ** 2) == pytest.approx((2 * l + 1) / (4 * np.pi))
