"""povsky.sky.keysuns: request-aware bases (key suns among the requested ones, least squares).

Skies are checked by evaluating ``L2(u) P(u . s)`` directly (povsky.sky.models.gradation and the
fitted polynomial) at random view directions, not through the steering vectors.
"""

import numpy as np
import pandas as pd
import pytest
from strategies import unit

from povsky.daylight.sun import HORIZON_DEG, solar_position, sun_vectors
from povsky.daylight.timeline import build_timeline
from povsky.errors import PovskyError, RankDeficientError
from povsky.sky.directions import get_directions
from povsky.sky.fit import fit_indicatrix
from povsky.sky.keysuns import (
    KeySunBasis,
    extend_key_suns,
    numerical_rank,
    rank_residuals,
    select_key_suns,
    steering_vectors,
)
from povsky.sky.models import CLEAR, gradation, overcast_sky
from povsky.sky.steering import make_steering
from povsky.sky.weights import BasisSpec, basis_spec, image_kinds, image_weights, sky_scales

RNG = np.random.default_rng(7)


def random_upper(n, rng=RNG):
    u = unit(rng.normal(size=(n, 3)))
    u[:, 2] = np.abs(u[:, 2])
    return u


def random_sphere(n, rng=RNG):
    return unit(rng.normal(size=(n, 3)))


def circle(axis, theta, arc, n=64):
    """Suns at angle ``theta`` from ``axis`` over an arc of ``arc`` radians (synthetic day)."""
    a = unit(axis)
    e1 = unit(np.cross(a, [0.3, 0.5, 0.8]))
    e2 = np.cross(a, e1)
    full = arc >= 2 * np.pi - 1e-12
    ph = np.linspace(0.0, arc, n, endpoint=not full)
    return np.cos(theta) * a + np.sin(theta) * (
        np.cos(ph)[:, None] * e1 + np.sin(ph)[:, None] * e2
    )


def day(date, lat, lon=0.0, tz="UTC", geometric=False):
    tl = build_timeline(date, lat, lon, tz, step_minutes=15)
    if not geometric:
        return tl.suns
    pos = solar_position(tl.times, lat, lon)
    return sun_vectors(pos.azimuth, pos.true_elevation)


def sky_rel_error(poly, sky, key_dirs, w, suns, u):
    """Relative RMS over ``u`` of ``sum_k w_k L2 P(u . s_k) - L2 P(u . s_f)``, per frame."""
    g = gradation(sky, u[:, 2]) if sky is not None else np.ones(len(u))
    basis = g[:, None] * poly(u @ key_dirs.T)  # (U, K)
    target = g[None, :] * poly(suns @ u.T)  # (F, U)
    err = w @ basis.T - target
    return np.sqrt(np.mean(err**2, axis=1) / np.mean(target**2, axis=1))


# ---------------------------------------------------------------------------------------------
# rank of day paths


@pytest.mark.parametrize("N", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("theta_deg", [10, 45, 90, 150])
@pytest.mark.parametrize("arc_deg", [360, 120])
def test_synthetic_circle_rank_is_2n_plus_1(N, theta_deg, arc_deg):
    poly = fit_indicatrix(CLEAR, N)
    suns = circle(RNG.normal(size=3), np.radians(theta_deg), np.radians(arc_deg))
    for sky in (None, CLEAR):
        V = steering_vectors(poly, suns, sky=sky)
        assert V.shape == (64, (N + 1) ** 2)
        rank, sv = numerical_rank(V, 1e-10)
        assert rank == 2 * N + 1
        assert sv[2 * N + 1] <= 1e-13 * sv[0]  # exactly 2N+1 dimensions
        assert sv[2 * N] > 1e-9 * sv[0]


DAYS = [(d, lat) for d in ("2024-06-20", "2024-12-21") for lat in (0.0, 40.0, -33.0, 65.0)]


@pytest.mark.parametrize("N", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("date,lat", DAYS)
def test_real_solstice_path_spans_2n_plus_1(N, date, lat):
    """Geometric sun positions on a solstice (declination stationary): a circle.

    The (2N+2)-th direction adds nothing: the best (2N+1)-dimensional subspace leaves every
    frame within 3e-5 and at least 1000 times less than the best 2N-dimensional one.
    """
    poly = fit_indicatrix(CLEAR, N)
    V = steering_vectors(poly, day(date, lat, geometric=True), sky=CLEAR)
    w = rank_residuals(V)
    assert w[2 * N + 1] <= 3e-5
    assert w[2 * N + 1] <= 1e-3 * w[2 * N]


@pytest.mark.parametrize("lat", [0.0, 40.0, -33.0, 65.0])
def test_real_equinox_and_apparent_paths(lat):
    """Near the equinox the declination drifts 0.4 deg a day, and refraction lifts the
    apparent sun near the horizon: the path is a circle only to ~1e-4 .. 3e-3.  At tolerance
    1e-3 a geometric day needs at most 2N + 1 images, an apparent (refracted) one 2N + 3."""
    for N in (1, 2, 3, 4, 5):
        poly = fit_indicatrix(CLEAR, N)
        geo = rank_residuals(steering_vectors(poly, day("2024-03-20", lat, geometric=True)))
        assert geo[2 * N + 1] <= min(3e-4, 0.1 * geo[2 * N])
        for date in ("2024-03-20", "2024-06-20", "2024-12-21"):
            V = steering_vectors(poly, day(date, lat, geometric=True), sky=CLEAR)
            assert numerical_rank(V, 1e-3).rank <= 2 * N + 1
            suns = day(date, lat)
            basis = select_key_suns(poly, suns, 1e-3, sky=CLEAR)
            assert basis.rank <= 2 * N + 3
            assert basis.n_keys <= 2 * N + 3
            assert basis.max_residual <= 1e-3


def test_polar_day_and_zenith_suns():
    tl = build_timeline("2024-06-21", 80.0, 15.0, "Europe/Oslo", step_minutes=15)
    assert tl.sun_times.kind == "polar_day"
    pos = solar_position(tl.times, 80.0, 15.0)
    geo = sun_vectors(pos.azimuth, pos.true_elevation)
    for N in (2, 4):
        poly = fit_indicatrix(CLEAR, N)
        w = rank_residuals(steering_vectors(poly, geo, sky=CLEAR))
        assert w[2 * N + 1] <= 1e-3 * w[2 * N]
        basis = select_key_suns(poly, tl.suns, 1e-3, sky=CLEAR)
        assert basis.n_keys <= 2 * N + 2
        assert np.all(basis.directions[:, 2] > 0)
    # the equator at the equinox: the path is a great circle through the zenith
    poly = fit_indicatrix(CLEAR, 3)
    ph = np.linspace(0.0, np.pi, 49)
    path = np.stack([np.cos(ph), np.zeros_like(ph), np.sin(ph)], axis=-1)
    assert numerical_rank(steering_vectors(poly, path), 1e-10).rank == 7
    # only the zenith, repeated: rank 1, the key is the zenith, its weight 1
    zen = np.tile([0.0, 0.0, 1.0], (5, 1))
    basis = select_key_suns(poly, zen, 1e-6, sky=CLEAR)
    assert basis.rank == basis.n_keys == 1
    np.testing.assert_allclose(basis.directions, [[0.0, 0.0, 1.0]])
    np.testing.assert_allclose(basis.weights(zen), 1.0, atol=1e-12)


def test_single_frame():
    poly = fit_indicatrix(CLEAR, 4)
    s = unit([0.3, -0.4, 0.5])
    basis = select_key_suns(poly, s, 1e-3)
    assert basis.rank == 1 and basis.n_keys == 1
    assert basis.indices.tolist() == [0]
    np.testing.assert_allclose(basis.directions[0], s)
    np.testing.assert_allclose(basis.weights(s[None]), [[1.0]], atol=1e-12)
    assert basis.max_residual < 1e-14
    assert basis.residual(unit([0.0, 1.0, 0.2])) > 0.1  # another sun is not covered


# ---------------------------------------------------------------------------------------------
# key suns reproduce the requested skies


@pytest.mark.parametrize("N", [2, 3, 5])
@pytest.mark.parametrize("sky", [CLEAR, None])
def test_key_suns_reproduce_day_skies(N, sky):
    poly = fit_indicatrix(CLEAR, N)
    suns = day("2024-06-20", 40.0, -75.0, "America/New_York")
    tol = 1e-3
    basis = select_key_suns(poly, suns, tol, sky=sky)
    assert basis.max_residual <= tol
    # the keys are requested suns, in request order, all above the horizon like the request
    assert np.all(np.diff(basis.indices) > 0)
    np.testing.assert_allclose(basis.directions, suns[basis.indices], rtol=0, atol=1e-15)
    assert np.all(suns[:, 2] > 0) and np.all(basis.directions[:, 2] > 0)
    # the composed sky, evaluated directly
    u = random_upper(20000) if sky is not None else random_sphere(20000)
    w = basis.weights(suns)
    rel = sky_rel_error(poly, sky, basis.directions, w, suns, u)
    res = basis.residual(suns)
    np.testing.assert_allclose(res, basis.request_residual, rtol=1e-9, atol=1e-15)
    assert np.all(rel <= 1.15 * res + 1e-12)  # the reported residual is the sky error ...
    assert np.all(rel >= 0.85 * res - 1e-12)  # ... not just a bound
    assert rel.max() <= 1.15 * tol


@pytest.mark.parametrize("N", [2, 4])
def test_exact_day_circle_needs_2n_plus_1_and_is_exact(N):
    poly = fit_indicatrix(CLEAR, N)
    suns = circle([0.0, 0.6, 0.8], np.radians(70.0), np.radians(200.0), n=40)
    basis = select_key_suns(poly, suns, 1e-9, sky=CLEAR)
    assert basis.rank == basis.n_keys == 2 * N + 1
    u = random_upper(5000)
    rel = sky_rel_error(poly, CLEAR, basis.directions, basis.weights(suns), suns, u)
    assert rel.max() < 1e-10
    # a sun off the circle is outside the span: that is how a later request knows
    assert basis.residual(unit([0.0, -0.3, 0.9])) > 1e-2


def test_numerical_rank_definition():
    poly = fit_indicatrix(CLEAR, 4)
    suns = day("2024-06-20", 40.0)
    V = steering_vectors(poly, suns, sky=CLEAR)
    w = rank_residuals(V)
    assert np.all(np.diff(w) <= 1e-15) and w[-1] == 0.0 and abs(w[0] - 1.0) < 1e-12
    for tol in (1e-2, 1e-3, 1e-4):
        r = numerical_rank(V, tol).rank
        assert w[r] <= tol < w[r - 1]  # smallest rank meeting the tolerance
        # the best rank-r subspace meets it frame by frame (check by projection)
        A = V / np.linalg.norm(V, axis=1, keepdims=True)
        Wt = np.linalg.svd(A, full_matrices=False)[2][:r]
        err = np.linalg.norm(A - (A @ Wt.T) @ Wt, axis=1)
        assert err.max() <= tol * (1 + 1e-9)
    # independent of the number of frames: doubling every frame changes nothing
    assert numerical_rank(np.vstack([V, V]), 1e-3).rank == numerical_rank(V, 1e-3).rank
    for bad in (0.0, -1e-3, 1.0, float("nan"), "x"):
        with pytest.raises(PovskyError):
            numerical_rank(V, bad)


def test_frame_weights_absolute_budget():
    poly = fit_indicatrix(CLEAR, 3)
    suns = day("2024-06-20", 40.0)
    far = unit([0.0, -0.9, 0.3])  # not on the path
    req = np.vstack([suns, far])
    clear, _ = sky_scales(CLEAR, req, 1.0)
    a = clear.copy()
    a[-1] = 0.0  # a frame of weight 0 is ignored
    tol = 1e-3
    basis = select_key_suns(poly, req, tol, sky=CLEAR, frame_weights=a)
    assert len(suns) not in basis.indices.tolist()
    V = steering_vectors(poly, req, sky=CLEAR)
    n = np.linalg.norm(V, axis=1)
    assert np.all(a * n * basis.request_residual <= tol * np.max(a * n) * (1 + 1e-9))
    assert basis.request_residual[-1] > 1e-2
    # dim frames (sunrise) get a looser relative budget: never more keys than relative mode
    rel = select_key_suns(poly, suns, tol, sky=CLEAR)
    assert basis.n_keys <= rel.n_keys
    with pytest.raises(PovskyError):
        select_key_suns(poly, suns, tol, frame_weights=np.zeros(len(suns)))
    with pytest.raises(PovskyError):
        select_key_suns(poly, suns, tol, frame_weights=np.ones(3))


def test_refinement_bounds_noise_gain():
    poly = fit_indicatrix(CLEAR, 4)
    suns = day("2024-06-20", 40.0)
    qr = select_key_suns(poly, suns, 1e-3, sky=CLEAR, refine=False)
    mv = select_key_suns(poly, suns, 1e-3, sky=CLEAR, refine=True)
    assert mv.n_keys == qr.n_keys and mv.max_residual <= 1e-3
    assert mv.noise_gain(suns).max() <= qr.noise_gain(suns).max() + 1e-9
    assert mv.noise_gain(suns).max() < 4.0


def test_extend_for_a_later_request():
    poly = fit_indicatrix(CLEAR, 3)
    june = day("2024-06-20", 40.0)
    dec = day("2024-12-21", 40.0)
    basis = select_key_suns(poly, june, 1e-3, sky=CLEAR)
    assert basis.residual(dec).max() > 1e-2  # December is not covered by June's images
    assert np.all(basis.covers(june)) and not np.all(basis.covers(dec))
    ext = extend_key_suns(basis, dec)
    np.testing.assert_array_equal(ext.directions[: basis.n_keys], basis.directions)
    assert np.all(ext.indices[: basis.n_keys] == -1)
    new = ext.indices[basis.n_keys:]
    np.testing.assert_allclose(ext.directions[basis.n_keys:], dec[new], rtol=0, atol=1e-15)
    assert ext.residual(dec).max() <= 1e-3 and ext.residual(june).max() <= 1e-3
    assert ext.n_keys < basis.n_keys + select_key_suns(poly, dec, 1e-3, sky=CLEAR).n_keys + 1
    same = extend_key_suns(basis, june)  # nothing new needed
    assert same.n_keys == basis.n_keys


# ---------------------------------------------------------------------------------------------
# a year


def test_year_at_latitude_40_rank_per_order():
    idx = pd.date_range("2023-01-01 00:30", "2023-12-31 23:30", freq="1h", tz="UTC")
    pos = solar_position(idx, 40.0, -75.0)
    keep = pos.true_elevation > HORIZON_DEG
    suns = pos.vectors[keep]
    assert 4300 < len(suns) < 4600
    tol = 1e-3
    u = random_upper(4000)
    sub = suns[:: 37]
    rows = []
    for N in range(1, 9):
        poly = fit_indicatrix(CLEAR, N)
        basis = select_key_suns(poly, suns, tol, sky=CLEAR)
        full = (N + 1) ** 2
        rows.append((N, full, basis.rank, basis.n_keys, basis.max_residual))
        assert basis.max_residual <= tol
        assert 2 * N + 1 <= basis.rank <= full and basis.n_keys <= full
        if N <= 2:  # the band of sun positions is wide: all (N+1)^2 are needed
            assert basis.rank == full
        if N >= 4:
            assert basis.rank < full
        rel = sky_rel_error(poly, CLEAR, basis.directions, basis.weights(sub), sub, u)
        assert rel.max() <= 1.2 * tol
    fractions = [r[2] / r[1] for r in rows]
    assert fractions[-1] < fractions[3] < 1.0  # the saving grows with the order
    print("\nyear at 40N, 1 h, tol 1e-3 (sky metric): N, (N+1)^2, rank, keys, max residual")
    for r in rows:
        print("  {} {:4d} {:4d} {:4d} {:.2e}".format(*r))


# ---------------------------------------------------------------------------------------------
# compatibility with povsky.sky.weights


def test_basis_spec_rejects_key_directions():
    poly = fit_indicatrix(CLEAR, 2)
    basis = select_key_suns(poly, day("2024-06-20", 40.0), 1e-3, sky=CLEAR)
    assert basis.n_keys < 9
    with pytest.raises(RankDeficientError):
        BasisSpec(CLEAR, poly, basis.directions, True, False)


@pytest.mark.parametrize("overcast_image", [True, False])
@pytest.mark.parametrize("name,N", [("paper", 2), ("optimal", 3)])
def test_full_direction_set_equals_image_weights(overcast_image, name, N):
    """On a spanning set the key-sun least squares is the paper's steering (eq. (13))."""
    spec = basis_spec("cie:12", N, directions=name, overcast_image=overcast_image,
                      lamps_image=True)
    kb = KeySunBasis.from_directions(spec.polynomial, spec.directions, sky=spec.sky)
    suns = random_sphere(300)
    b = RNG.uniform(0, 1, 300)
    np.testing.assert_allclose(kb.weights(suns), spec.steering.weights(suns), atol=1e-10)
    assert kb.residual(suns).max() < 1e-12
    ls = BasisSpec(spec.sky, spec.polynomial, spec.directions, overcast_image, True,
                   spec.turbidity, steering_mode="least-squares")
    got = image_weights(ls, suns, b, lamps_gain=0.7)
    want = image_weights(spec, suns, b, lamps_gain=0.7)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    got_kinds, want_kinds = image_kinds(ls), image_kinds(spec)
    assert [k for k, _ in got_kinds] == [k for k, _ in want_kinds]
    for (_, d1), (_, d2) in zip(got_kinds, want_kinds, strict=True):
        assert (d1 is None) == (d2 is None)
        if d1 is not None:
            np.testing.assert_allclose(d1, d2, atol=1e-15)


def test_key_sun_image_weights_compose_the_sky():
    """The production weights of a key-sun bake (BasisSpec, least squares) against the exact
    sky itself, evaluated on the sphere: the oracle is the sky model, not another solver."""
    N = 3
    spec = basis_spec("cie:12", N, directions="optimal", overcast_image=True, lamps_image=True)
    suns = day("2024-06-20", 40.0, -75.0, "America/New_York")
    basis = select_key_suns(spec.polynomial, suns, 1e-3, sky=spec.sky)
    b = np.linspace(0.0, 1.0, len(suns))
    keyed = BasisSpec(spec.sky, spec.polynomial, basis.directions, True, True,
                      steering_mode="least-squares", tolerance=1e-3)
    W = image_weights(keyed, suns, b, lamps_gain=0.5)
    K = basis.n_keys
    assert W.shape == (len(suns), K + 2)
    np.testing.assert_allclose(W[:, -1], 0.5)
    clear, overcast = sky_scales(spec, suns, b)
    np.testing.assert_allclose(W[:, K], overcast)
    u = random_upper(8000)
    g = gradation(CLEAR, u[:, 2])
    P = spec.polynomial
    composed = W[:, :K] @ (g[:, None] * P(u @ basis.directions.T)).T + W[:, [K]] * overcast_sky(u)
    exact = clear[:, None] * g * P(suns @ u.T) + overcast[:, None] * overcast_sky(u)
    err = np.sqrt(np.mean((composed - exact) ** 2, axis=1) / np.mean(exact**2, axis=1))
    assert err.max() <= 1.15e-3
    # no overcast image: beta on the key suns, whose span misses the zonal overcast sky
    ks = BasisSpec(spec.sky, spec.polynomial, basis.directions, False, False,
                   steering_mode="least-squares", tolerance=1e-3)
    assert ks.overcast_key_residual > 0.05  # reported: bake an overcast image for key suns
    W2 = image_weights(ks, suns, b)
    assert W2.shape == (len(suns), K)
    np.testing.assert_allclose(W2 - clear[:, None] * basis.weights(suns),
                               overcast[:, None] * ks.overcast_beta[None, :], atol=1e-12)


def test_from_directions_matches_steering_and_bad_input():
    poly = fit_indicatrix(CLEAR, 2)
    dirs = get_directions("optimal", 2)
    st_ = make_steering(poly, dirs)
    kb = KeySunBasis.from_directions(poly, dirs)
    s = random_sphere(50)
    np.testing.assert_allclose(kb.weights(s), st_.weights(s), atol=1e-11)
    assert kb.rank == 9
    with pytest.raises(PovskyError):
        select_key_suns(poly, np.zeros((0, 3)), 1e-3)
    with pytest.raises(PovskyError):
        select_key_suns(poly, [[0.0, 0.0, 0.0]], 1e-3)
    with pytest.raises(PovskyError):
        select_key_suns(poly, [[np.nan, 0.0, 1.0]], 1e-3)
