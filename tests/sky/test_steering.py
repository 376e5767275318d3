"""povsky.sky.steering: steering weights (section 3, eq. 13), monomial cross-check, overcast v0."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.polynomial import legendre as npleg
from strategies import unit

from povsky.errors import PovskyError, RankDeficientError
from povsky.sky.directions import PAPER_DIRECTIONS, available, fibonacci_sphere, get_directions
from povsky.sky.fit import fit_indicatrix
from povsky.sky.models import CLEAR, gradation
from povsky.sky.steering import make_steering, monomial_vector, monomial_weights, overcast_fit

PAPER = unit(PAPER_DIRECTIONS)
RNG = np.random.default_rng(42)
SUNS = unit(RNG.normal(size=(1000, 3)))
US = unit(RNG.normal(size=(1000, 3)))

unit_vec = st.tuples(*[st.floats(-1, 1, allow_nan=False)] * 3).filter(
    lambda t: np.linalg.norm(t) > 1e-3
).map(unit)

CASES = [(name, n) for name, orders in available().items() for n in orders]


@pytest.mark.parametrize("name,order", CASES)
@pytest.mark.parametrize("weighting", ["angle", "solid-angle"])
def test_residual_1000_random_suns(name, order, weighting):
    st_ = make_steering(fit_indicatrix(CLEAR, order, weighting), get_directions(name, order))
    res = st_.residual(SUNS[:, None, :], US[None, :20, :])  # 1000 suns x 20 u
    assert res.shape == (1000, 20)
    assert res.max() <= 1e-10
    # weights sum to 1 (the constant band), and reproduce P at the sun itself
    assert np.allclose(st_.weights(SUNS).sum(axis=-1), 1.0, atol=1e-12)


def test_all_orders_1_to_6_covered():
    assert {n for name, n in CASES if name == "optimal"} == set(range(1, 7))
    assert ("paper", 2) in CASES


def test_paper_condition_number_and_rank():
    st_ = make_steering(fit_indicatrix(CLEAR, 2), PAPER)
    assert round(st_.condition_number, 2) == 2.22
    assert st_.rank == 9 and st_.n_active == 9 and st_.bands == (0, 1, 2)
    assert st_.singular_values.shape == (9,)


def test_monomial_weights_agree_with_sh():
    s = np.vstack([SUNS, [[0, 0, 1], [0, 0, -1], [1, 0, 0], [1e-300, 1e-300, 1e-300]]])
    for dirs in (PAPER, get_directions("optimal", 2), fibonacci_sphere(14)):
        st_ = make_steering(fit_indicatrix(CLEAR, 2), dirs)
        a_sh = st_.weights(s)
        a_mono = monomial_weights(dirs, s)
        assert a_mono.shape == a_sh.shape == (len(s), len(dirs))
        assert np.max(np.abs(a_mono - a_sh)) <= 1e-10


def test_monomial_formulation_is_exact_eq7():
    """f(u;s) = a0 + a1 (u.s) + a2 (u.s)^2 steered by v1(s) M9^# (eq. 13), paper's directions."""
    a = np.array([0.5012, 1.9116, 3.3911])
    alpha = monomial_weights(PAPER, SUNS)
    f_basis = np.polynomial.polynomial.polyval(US[:, None, :] @ PAPER.T, a)[:, 0, :]
    steered = np.sum(alpha * f_basis, axis=-1)
    exact = np.polynomial.polynomial.polyval(np.sum(US * SUNS, axis=-1), a)
    assert np.max(np.abs(steered - exact)) < 1e-12
    assert monomial_vector([0, 0, 2]).tolist() == [1, 0, 0, 1, 0, 0, 0, 0, 0, 1]


def test_interpolates_at_basis_directions():
    st_ = make_steering(fit_indicatrix(CLEAR, 2), PAPER)
    assert np.allclose(st_.weights(PAPER), np.eye(9), atol=1e-12)


def test_absent_band_needs_no_steering():
    """c_1 = 0: bands 0 and 2 only, 6 SH; 6 directions (icosahedron axes) suffice."""
    phi = (1 + np.sqrt(5)) / 2
    ico6 = unit([[0, 1, phi], [0, -1, phi], [1, phi, 0], [-1, phi, 0], [phi, 0, 1], [-phi, 0, 1]])
    c = np.array([1.0, 0.0, 2.0])
    st_ = make_steering(c, ico6)
    assert st_.bands == (0, 2) and st_.n_active == 6
    assert st_.residual(SUNS, US).max() < 1e-12
    with pytest.raises(RankDeficientError):
        make_steering([1.0, 1.0, 2.0], ico6)
    # with more directions than needed: the minimum-norm weights
    st9 = make_steering(c, PAPER)
    assert st9.residual(SUNS, US).max() < 1e-12
    w = st9.weights(SUNS[:5])
    Y = st9.pinv
    assert np.allclose(Y @ np.linalg.pinv(Y) @ w.T, w.T)  # in the row space: minimum norm


def test_duplicate_directions():
    dirs = PAPER.copy()
    dirs[8] = dirs[1]
    with pytest.raises(RankDeficientError, match=r"duplicate directions \(indices 1=8\)"):
        make_steering(fit_indicatrix(CLEAR, 2), dirs)
    near = PAPER.copy()
    near[8] = unit(dirs[1] + 1e-13)
    with pytest.raises(RankDeficientError, match="rank 8 of the 9"):
        make_steering(fit_indicatrix(CLEAR, 2), near)


def test_coplanar_and_circle_and_too_few():
    ang = np.linspace(0, 2 * np.pi, 9, endpoint=False)
    great = np.stack([np.cos(ang), np.sin(ang), 0 * ang], axis=-1)
    with pytest.raises(RankDeficientError, match="coplanar"):
        make_steering(fit_indicatrix(CLEAR, 2), great)
    with pytest.raises(RankDeficientError, match="coplanar"):
        make_steering([1.0, 1.0], great[:4])
    circle = unit(np.stack([np.cos(ang), np.sin(ang), 0 * ang + 0.5], axis=-1))
    with pytest.raises(RankDeficientError, match="one circle"):
        make_steering(fit_indicatrix(CLEAR, 2), circle)
    with pytest.raises(RankDeficientError, match=r"too few directions \(8 < 9\)"):
        make_steering(fit_indicatrix(CLEAR, 2), PAPER[:8])
    assert issubclass(RankDeficientError, PovskyError)


def test_order_zero_and_order_twelve():
    st0 = make_steering(fit_indicatrix(CLEAR, 0), PAPER)
    assert np.allclose(st0.weights(SUNS), 1 / 9)
    assert st0.residual(SUNS, US).max() < 1e-12
    st1 = make_steering([2.0], [[0.0, 0.0, 1.0]])
    assert np.allclose(st1.weights(SUNS), 1.0)
    dirs = fibonacci_sphere(169)
    st12 = make_steering(fit_indicatrix(CLEAR, 12), dirs)
    assert st12.rank == 169
    w = st12.weights(SUNS[:100])
    assert np.all(np.isfinite(w))
    assert st12.residual(SUNS[:100], US[:100]).max() < 1e-8
    with pytest.raises(PovskyError, match="order"):
        make_steering(np.ones(14), fibonacci_sphere(196))


def test_extreme_suns():
    st_ = make_steering(fit_indicatrix(CLEAR, 2), PAPER)
    suns = np.array([[0, 0, 1], [1, 0, 0], [0, 0, -1], [0.3, 0.2, -0.5], [1e-300, 0, 0],
                     [1e-300, 1e-300, 1e-300], [0, 0, -1e-300], [1e300, -1e300, 1e300]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        w = st_.weights(suns)
        res = st_.residual(suns[:, None, :], US[None, :50, :])
    assert np.all(np.isfinite(w))
    assert res.max() < 1e-12
    # u exactly on the horizon and at the nadir
    u = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    assert st_.residual(suns[:, None, :], u[None]).max() < 1e-12
    with pytest.raises(PovskyError):
        st_.weights([0.0, 0.0, 0.0])


def test_weights_vectorised_and_scale_invariant():
    st_ = make_steering(fit_indicatrix(CLEAR, 3), get_directions("optimal", 3))
    s = SUNS[:12].reshape(3, 4, 3)
    w = st_.weights(s)
    assert w.shape == (3, 4, 16)
    assert np.allclose(w, st_.weights(7.5 * s))
    assert np.allclose(w.reshape(12, 16), st_.weights(SUNS[:12]))


def test_noise_gain_definition():
    st_ = make_steering(fit_indicatrix(CLEAR, 2), PAPER)
    assert np.allclose(st_.noise_gain(SUNS), np.abs(st_.weights(SUNS)).sum(-1))
    assert np.all(st_.noise_gain(SUNS) >= 1 - 1e-12)


def _hemisphere_brute_force(st_, n=40000):
    """Least squares over beta directly on a hemisphere grid (independent of the zonal trick)."""
    u = fibonacci_sphere(n, upper=True)
    A = gradation(CLEAR, u[:, 2])[:, None] * st_.basis_values(u)
    target = (1 + 2 * u[:, 2]) / 3
    beta = np.linalg.lstsq(A, target, rcond=None)[0]
    return np.linalg.norm(A @ beta - target) / np.linalg.norm(target), u, A, target


@pytest.mark.parametrize("name,order", [("paper", 2), ("optimal", 1), ("optimal", 4)])
def test_overcast_fit(name, order):
    st_ = make_steering(fit_indicatrix(CLEAR, order), get_directions(name, order))
    beta, rel = overcast_fit(st_)
    assert beta.shape == (st_.n_directions,)
    ref, u, A, target = _hemisphere_brute_force(st_)
    assert rel == pytest.approx(ref, rel=2e-3, abs=2e-5)
    ours = np.linalg.norm(A @ beta - target) / np.linalg.norm(target)
    assert ours == pytest.approx(rel, rel=2e-3, abs=2e-5)
    # the fitted sky is zonal: invariant under rotations about the zenith
    R = np.array([[0.6, -0.8, 0], [0.8, 0.6, 0], [0, 0, 1.0]])
    assert np.allclose(st_.basis_values(u[:200]) @ beta, st_.basis_values(u[:200] @ R.T) @ beta)
    if name == "paper":
        assert round(rel, 4) == 0.0109


def test_overcast_fit_band_skipping():
    """c_1 = 0 (bands 0, 2): the zonal fit only uses the active bands."""
    st_ = make_steering([1.0, 0.0, 2.0], PAPER)
    beta, rel = overcast_fit(st_)
    ref = _hemisphere_brute_force(st_)[0]
    assert rel == pytest.approx(ref, rel=2e-3)
    full = overcast_fit(make_steering([1.0, 1.0, 2.0], PAPER)).relative_rms
    assert rel > full  # dropping the linear band makes the fit worse


@settings(max_examples=200, deadline=None)
@given(unit_vec, unit_vec)
def test_residual_property_paper(s, u):
    st_ = _PAPER_STEERING
    assert float(st_.residual(s, u)) <= 1e-10


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-5, 5, allow_nan=False), min_size=4, max_size=4), unit_vec, unit_vec)
def test_residual_property_any_polynomial(coeffs, s, u):
    c = np.asarray(coeffs)
    if np.max(np.abs(c)) < 1e-6:
        return
    st_ = make_steering(c, _OPT3)
    scale = 1 + np.abs(c).sum()
    assert float(st_.residual(s, u)) <= 1e-10 * scale
    exact = npleg.legval(np.dot(s, u), c)
    assert float(np.sum(st_.weights(s) * st_.basis_values(u))) == pytest.approx(
        exact, abs=1e-10 * scale
    )


_PAPER_STEERING = make_steering(fit_indicatrix(CLEAR, 2), PAPER)
_OPT3 = get_directions("optimal", 3)
