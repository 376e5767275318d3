"""povsky.sky.weights: per-frame image weights (eq. 12, section 4.4)."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import legendre as npleg

from povsky.errors import PovskyError, RankDeficientError
from povsky.sky.directions import fibonacci_sphere, get_directions
from povsky.sky.fit import fit_indicatrix
from povsky.sky.models import (
    CIE_SKIES,
    CLEAR,
    clear_sky,
    gradation,
    indicatrix,
    l1,
    zenith_luminance_clear,
    zenith_luminance_overcast,
)
from povsky.sky.steering import monomial_weights
from povsky.sky.weights import BasisSpec, basis_spec, image_kinds, image_weights, sky_scales


def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def compass(az_deg, el_deg):
    a, e = np.radians(az_deg), np.radians(el_deg)
    return np.stack([np.sin(a) * np.cos(e), np.cos(a) * np.cos(e), np.sin(e)], axis=-1)


def clear_l3(t):
    return indicatrix(CLEAR, t)


SPEC_FULL = basis_spec(overcast_image=True, lamps_image=True)
SPEC_V0 = basis_spec(overcast_image=False, lamps_image=False)
U = fibonacci_sphere(4000, upper=True)[1:]  # strictly above the horizon
EXTREME = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0], [0, 0, -1], [0.2, 0.3, -0.1],
                    [1e-300, 0, 0], [1e-300, 1e-300, 1e-300], [0, 1e-300, -1e-300],
                    [1e300, 1e300, 1e300]], dtype=float)

finite_sun = st.tuples(*[st.floats(-1e6, 1e6, allow_nan=False)] * 3).filter(
    lambda t: max(abs(x) for x in t) > 1e-300
)


def composed(spec, w, u):
    """The sky the weights compose: sum_i w_i L2(u) P(u.s_i) + w_ov (1+2u_z)/3."""
    K = spec.n_sky_images
    basis = gradation(spec.sky, u[:, 2])[:, None] * npleg.legval(u @ spec.directions.T,
                                                                  spec.polynomial.legendre)
    out = basis @ w[:K]
    if spec.overcast_image:
        out = out + w[K] * (1 + 2 * u[:, 2]) / 3
    return out


def test_columns_and_kinds():
    assert SPEC_FULL.n_images == 11 and SPEC_V0.n_images == 9
    suns = compass([90, 180], [30, 60])
    assert image_weights(SPEC_FULL, suns, 0.5).shape == (2, 11)
    assert image_weights(SPEC_V0, suns, 0.5).shape == (2, 9)
    kinds = image_kinds(SPEC_FULL)
    assert [k for k, _ in kinds] == ["sky"] * 9 + ["overcast", "lamps"]
    assert np.allclose([d for _, d in kinds[:9]], SPEC_FULL.directions)
    w = image_weights(SPEC_FULL, suns, 0.5, lamps_gain=np.array([2.0, 3.0]))
    assert np.array_equal(w[:, -1], [2.0, 3.0])


def test_sky_scales_formulas():
    s = compass(np.array([135.0, 10.0]), np.array([30.0, 5.0]))
    b = np.array([0.7, 0.2])
    clear, overcast = sky_scales(SPEC_FULL, s, b)
    el = np.array([30.0, 5.0])
    assert np.allclose(clear, b * ((1.376 * 2.45 - 1.81) * np.tan(np.radians(el)) + 0.38)
                       * l1(CLEAR, s))
    assert np.allclose(overcast, (1 - b) * (8.6 * np.sin(np.radians(el)) + 0.123))
    c2, o2 = sky_scales(CLEAR, s, b)  # a bare sky, as for direct renders
    assert np.allclose(c2, clear) and np.allclose(o2, overcast)
    c3, _ = sky_scales(CLEAR, s, b, turbidity=4.0)
    assert np.allclose(c3, b * zenith_luminance_clear(el, 4.0) * l1(CLEAR, s))


@pytest.mark.parametrize("spec", [SPEC_FULL, SPEC_V0], ids=["overcast-image", "v0"])
def test_composed_sky_is_eq12_mix(spec):
    rng = np.random.default_rng(3)
    suns = compass(rng.uniform(0, 360, 20), rng.uniform(-5, 89, 20))
    b = rng.uniform(0, 1, 20)
    w = image_weights(spec, suns, b)
    clear, overcast = sky_scales(spec, suns, b)
    for k in range(20):
        target_clear = clear[k] * gradation(CLEAR, U[:, 2]) * spec.polynomial(U @ suns[k])
        target_over = overcast[k] * (1 + 2 * U[:, 2]) / 3
        got = composed(spec, w[k], U)
        if spec.overcast_image:
            assert np.allclose(got, target_clear + target_over, rtol=1e-10, atol=1e-12)
        else:
            err = got - target_clear - target_over
            norm = np.linalg.norm(target_over)
            assert np.linalg.norm(err) <= 1.1 * SPEC_V0.overcast_relative_rms * norm + 1e-12


def test_composed_clear_sky_approximates_cie():
    """b = 1: the composed sky is Lz * eq. (9) with L3 replaced by P, pointwise."""
    s = compass(200.0, 40.0)
    lz = zenith_luminance_clear(40.0)
    exact = lz * clear_sky(U, s)
    errors = []
    for spec in [SPEC_FULL, basis_spec(order=6, directions="optimal")]:
        w = image_weights(spec, s, 1.0)[0]
        assert w[spec.n_sky_images] == 0.0  # no overcast at b = 1
        got = composed(spec, w, U)
        t = U @ s
        assert np.allclose(got, exact * spec.polynomial(t) / clear_l3(t), rtol=1e-10)
        errors.append(np.linalg.norm(got - exact) / np.linalg.norm(exact))
    assert errors[1] < errors[0] / 3  # higher order: closer to the CIE sky


def test_uses_paper_eq13_monomial_weights():
    suns = compass(np.linspace(0, 360, 7), np.linspace(-10, 80, 7))
    w = image_weights(SPEC_FULL, suns, 1.0)
    clear, _ = sky_scales(SPEC_FULL, suns, 1.0)
    assert np.allclose(w[:, :9], clear[:, None] * monomial_weights(SPEC_FULL.directions, suns),
                       atol=1e-12)


def test_b_zero_and_one():
    s = compass(120.0, 35.0)
    w0 = image_weights(SPEC_FULL, s, 0.0)[0]
    assert np.all(w0[:9] == 0) and w0[9] == pytest.approx(float(zenith_luminance_overcast(35)))
    w1 = image_weights(SPEC_FULL, s, 1.0)[0]
    assert w1[9] == 0 and np.any(w1[:9] != 0)
    v0 = image_weights(SPEC_V0, s, 0.0)[0]
    assert np.allclose(v0, float(zenith_luminance_overcast(35)) * SPEC_V0.overcast_beta)


@pytest.mark.parametrize("b", [-0.1, 1.0000001, np.nan, np.inf, [0.5, 2.0]])
def test_b_out_of_range(b):
    with pytest.raises(PovskyError, match=r"\[0, 1\]"):
        image_weights(SPEC_FULL, compass([0, 90], [10, 20]), b)


def test_bad_shapes():
    with pytest.raises(PovskyError):
        image_weights(SPEC_FULL, compass([0, 90], [10, 20]), [0.5, 0.5, 0.5])
    with pytest.raises(PovskyError):
        image_weights(SPEC_FULL, np.zeros((2, 2)), 0.5)
    with pytest.raises(PovskyError):
        image_weights(SPEC_FULL, [[0.0, 0.0, 0.0]], 0.5)
    with pytest.raises(PovskyError):
        image_weights(SPEC_FULL, [[np.nan, 0.0, 1.0]], 0.5)
    with pytest.raises(PovskyError, match="lamps_gain"):
        image_weights(SPEC_FULL, [[0.0, 0.0, 1.0]], 0.5, lamps_gain=np.nan)


@pytest.mark.parametrize("spec", [SPEC_FULL, SPEC_V0], ids=["overcast-image", "v0"])
def test_extreme_suns_finite(spec):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        w = image_weights(spec, EXTREME, 0.5)
    assert np.all(np.isfinite(w))
    # at the nadir (and deep below the horizon) the sky is dark
    assert np.all(w[3, : spec.n_sky_images + int(spec.overcast_image)] == 0)
    assert np.all(w[4, : spec.n_sky_images + int(spec.overcast_image)] == 0)
    # 1-D sun is one frame
    assert image_weights(spec, [0, 0, 1], 0.5).shape == (1, spec.n_images)


def test_continuous_across_the_horizon():
    s = compass(np.array([100.0, 100.0]), np.array([1e-7, -1e-7]))
    w = image_weights(SPEC_FULL, s, 0.6)
    assert np.allclose(w[0], w[1], atol=1e-6)


def test_duplicate_directions_in_spec():
    d = get_directions("paper", 2).copy()
    d[3] = d[2]
    with pytest.raises(RankDeficientError):
        BasisSpec(CLEAR, fit_indicatrix(CLEAR, 2), d, True, False)


def test_other_orders_sets_and_skies():
    for order in (1, 4, 6):
        spec = basis_spec("cie:15", order, "solid-angle", "optimal", overcast_image=False)
        assert spec.polynomial.minimum() >= 0
        w = image_weights(spec, EXTREME, 0.3)
        assert w.shape == (len(EXTREME), (order + 1) ** 2) and np.all(np.isfinite(w))
    spec = basis_spec(CIE_SKIES[1], 2, directions=get_directions("paper", 2), turbidity=3.0)
    assert spec.turbidity == 3.0
    with pytest.raises(PovskyError, match="turbidity"):
        basis_spec(turbidity=1.0)


@settings(max_examples=200, deadline=None)
@given(finite_sun, st.floats(0, 1), st.floats(-10, 10, allow_nan=False))
def test_property_finite_and_linear_in_b(s, b, gain):
    for spec in (SPEC_FULL, SPEC_V0):
        w = image_weights(spec, [s], b, lamps_gain=gain)
        assert np.all(np.isfinite(w))
        w0 = image_weights(spec, [s], 0.0, lamps_gain=gain)
        w1 = image_weights(spec, [s], 1.0, lamps_gain=gain)
        assert np.allclose(w, (1 - b) * w0 + b * w1, rtol=1e-12, atol=1e-12)
    assert w.shape == (1, 9)
