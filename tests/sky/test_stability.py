"""povsky.sky.stability: the numbers of ``povsky report --stability``."""

import json

import numpy as np
import pytest

from povsky.errors import PovskyError, RankDeficientError
from povsky.report.stability import format_stability
from povsky.sky.diagnostics import basis_report
from povsky.sky.directions import direction_metrics, fibonacci_sphere, get_directions
from povsky.sky.fit import fit_indicatrix
from povsky.sky.models import CLEAR
from povsky.sky.stability import (
    VISIBILITY_WARN,
    composite_negativity,
    max_abs_weight,
    min_weight,
    nearly_invisible_sky_case,
    poor_directions,
    poor_set_case,
    sky_visibility,
    stability_table,
    sun_sweep,
)
from povsky.sky.steering import make_steering
from povsky.sky.weights import basis_spec, image_weights, sky_scales

SAME_AS_REPORT = ["n_images", "condition_number", "noise_gain_above_horizon",
                  "noise_gain_sphere", "polynomial_min", "max_residual", "rank", "constrained"]


@pytest.fixture(scope="module")
def table():
    return stability_table()


def _row(table, name, order):
    return next(r for r in table if r["directions"] == name and r["order"] == order)


def test_table_rows(table):
    keys = {(r["directions"], r["order"]) for r in table}
    assert keys == {("paper", 2)} | {(s, n) for s in ("optimal", "fekete") for n in range(1, 7)}
    for r in table:
        assert r["n_images"] == (r["order"] + 1) ** 2
        assert r["error"] is None and not r["stiff"]
        assert r["max_weight"] == r["max_weight_above_horizon"]
        assert 1.0 - 1e-12 <= r["max_weight_above_horizon"] <= r["max_weight_sphere"] + 1e-12
        assert r["max_weight_above_horizon"] <= r["noise_gain_above_horizon"]
        assert r["max_weight_sphere"] <= r["noise_gain_sphere"]
        assert r["min_weight_above_horizon"] < 0
    json.dumps(table, allow_nan=False)


def test_table_equals_math_module(table):
    for r in table:
        rep = basis_report(r["order"], r["directions"], r["fit"], r["sky"])
        for k in SAME_AS_REPORT:
            assert r[k] == rep[k], (r["directions"], r["order"], k)
        poly = fit_indicatrix(CLEAR, r["order"], weighting="angle")
        st = make_steering(poly, get_directions(r["directions"], r["order"]))
        assert r["condition_number"] == st.condition_number
        assert r["polynomial_min"] == poly.minimum()
        m = direction_metrics(r["directions"], r["order"])
        assert r["condition_number"] == pytest.approx(m["condition_number"], rel=1e-9)
    paper = _row(table, "paper", 2)
    assert round(paper["condition_number"], 2) == 2.22
    assert round(paper["noise_gain_above_horizon"], 2) == 2.52
    assert round(paper["noise_gain_sphere"], 2) == 5.83


@pytest.mark.parametrize("name,order", [("paper", 2), ("optimal", 4)])
def test_weight_extremes_against_dense_grid(table, name, order):
    st = make_steering(fit_indicatrix(CLEAR, order), get_directions(name, order))
    r = _row(table, name, order)
    for upper, key in ((True, "max_weight_above_horizon"), (False, "max_weight_sphere")):
        brute = np.max(np.abs(st.weights(fibonacci_sphere(200000, upper=upper))))
        assert brute <= r[key] * (1 + 1e-9)
        assert r[key] - brute < 1e-3
    brute_min = np.min(st.weights(fibonacci_sphere(200000, upper=True)))
    assert r["min_weight_above_horizon"] <= brute_min + 1e-12
    assert brute_min - r["min_weight_above_horizon"] < 1e-3
    w, s = max_abs_weight(st, upper=True)
    assert s[2] >= 0 and np.max(np.abs(st.weights(s))) == pytest.approx(w, rel=1e-12)
    w, s = min_weight(st, upper=False)
    assert np.min(st.weights(s)) == pytest.approx(w, rel=1e-12)


@pytest.fixture(scope="module")
def sweeps(table):
    out = {}
    for name, order, overcast in ([("paper", 2, True), ("paper", 2, False)]
                                  + [("optimal", n, True) for n in range(1, 7)]):
        r = _row(table, name, order)
        spec = basis_spec("cie:12", order, "angle", name, overcast_image=overcast)
        out[name, order, overcast] = (spec, sun_sweep(
            spec, noise_gains=(r["noise_gain_above_horizon"], r["noise_gain_sphere"]),
            label=f"{name} N={order}"))
    return out


def test_sweeps_finite_and_bounded(sweeps):
    for key, (_, sw) in sweeps.items():
        assert sw["all_finite"], key
        assert sw["alpha_within_bound"], key
        assert sw["weights_within_bound"], key
        assert len(sw["rows"]) == 7 * 3
        assert {r["elevation"] for r in sw["rows"]} == {90, 45, 10, 2, 0.5, 0, -5}
        for r in sw["rows"]:
            assert r["n_suns"] == 24
            assert r["alpha_max_sum_abs"] <= r["alpha_bound"] * (1 + 1e-6)
            assert r["weight_bound_ratio"] <= 1 + 1e-6
            assert r["weight_max_abs"] <= r["weight_max_sum_abs"] + 1e-15
        below = [r for r in sw["rows"] if r["elevation"] < 0]
        assert all(r["alpha_bound"] == sw["noise_gain_sphere"] for r in below)
        assert 0 < sw["max_abs_weight_below_horizon"] < 2
        json.dumps(sw, allow_nan=False)


def test_sweep_scaled_weights_recomputed(sweeps):
    """The bound, recomputed independently: |w| <= clear * G + overcast * |beta|_1."""
    spec, sw = sweeps["paper", 2, False]
    az = np.radians(np.arange(0, 360, 7.0))
    for el in (60.0, 3.0, -4.0):
        s = np.stack([np.cos(np.radians(el)) * np.cos(az), np.cos(np.radians(el)) * np.sin(az),
                      np.full_like(az, np.sin(np.radians(el)))], axis=-1)
        g = sw["noise_gain_above_horizon"] if el >= 0 else sw["noise_gain_sphere"]
        for b in (0.0, 0.3, 1.0):
            w = image_weights(spec, s, b)
            clear, over = sky_scales(spec, s, b)
            bound = clear * g + over * np.sum(np.abs(spec.overcast_beta))
            assert np.all(np.sum(np.abs(w), axis=1) <= bound * (1 + 1e-6))


def test_sun_at_basis_directions_gives_unit_vectors(sweeps):
    spec, sw = sweeps["paper", 2, True]
    bd = sw["basis_direction_suns"]
    assert bd["square"] and bd["all_finite"] and bd["max_deviation"] < 1e-10
    dirs = get_directions("paper", 2)
    alpha = spec.steering.weights(dirs)
    np.testing.assert_allclose(alpha, np.eye(9), rtol=0, atol=1e-10)
    w = image_weights(spec, dirs, 1.0)
    clear, _ = sky_scales(spec, dirs, 1.0)
    np.testing.assert_allclose(w[:, :9], np.diag(clear), rtol=0, atol=1e-10)
    for key, (_, other) in sweeps.items():
        assert other["basis_direction_suns"]["max_deviation"] < 1e-10, key


def test_zenith_sweep_is_one_sun(sweeps):
    _, sw = sweeps["paper", 2, True]
    z = [r for r in sw["rows"] if r["elevation"] == 90]
    # the zenith is the paper's first direction: alpha = e_0, gain 1
    assert all(r["alpha_max_sum_abs"] == pytest.approx(1.0, abs=1e-12) for r in z)


def test_poor_set_is_flagged():
    case = poor_set_case(5, (30.0, 75.0))
    ref, (cap30, cap75) = case["reference"], case["cases"]
    assert not ref["stiff"] and ref["condition_number"] < 3
    assert cap30["stiff"] and not cap30["rank_deficient"] and cap30["weights_finite"]
    assert cap30["condition_number"] > 1e5
    assert cap30["noise_gain_above_horizon"] > 1e4 > 1e3 * ref["noise_gain_above_horizon"]
    assert cap30["noise_gain_sphere"] > 1e5
    assert cap30["max_residual"] < 1e-6  # finite and still exact up to rounding
    assert any("condition number" in s for s in cap30["stiff_reasons"])
    assert cap75["rank_deficient"] and cap75["stiff"] and "rank 33 of the 36" in cap75["error"]
    assert cap75["condition_number"] is None
    with pytest.raises(RankDeficientError):
        make_steering(fit_indicatrix(CLEAR, 5), poor_directions(5, 75.0))
    json.dumps(case, allow_nan=False)


def test_poor_directions():
    d = poor_directions(5, 30.0)
    assert d.shape == (36, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    assert np.all(d[:, 2] >= np.sin(np.radians(30)) - 1e-12)
    r = poor_directions(3, 40.0, kind="random", seed=1)
    assert r.shape == (16, 3) and np.all(r[:, 2] >= np.sin(np.radians(40)))
    rows = stability_table([2], ("poor",))
    assert len(rows) == 1 and rows[0]["stiff"] and rows[0]["directions"] == "poor"
    with pytest.raises(PovskyError):
        poor_directions(2, kind="ring")


def test_composite_negativity_planted_pixel():
    rng = np.random.default_rng(0)
    P = 100
    basis = np.empty((3, P), dtype=np.float32)
    basis[0] = 1.0
    basis[1] = 0.1
    basis[1, 17] = 2.0
    basis[2] = rng.uniform(0, 1, P)
    w = np.array([[1.0, -1.0, 0.0], [1.0, 0.5, 2.0]])
    res = composite_negativity(basis, w)
    level = (99 * 0.9 + 1.0) / 100
    assert res["most_negative"] == pytest.approx(-1.0, rel=1e-6)
    assert res["min_relative"] == pytest.approx(-1.0 / level, rel=1e-6)
    assert res["worst_frame"] == 0 and res["worst_pixel"] == 17
    assert res["n_negative"] == res["n_below_floor"] == 1
    assert res["share_below_floor"] == pytest.approx(1 / 200)
    assert res["min_noise_ratio"] == pytest.approx(-1 / 3, rel=1e-6)  # -1 / (1 + 2)


def test_composite_negativity_nonnegative_and_floor():
    rng = np.random.default_rng(1)
    basis = rng.uniform(0, 1, (5, 1000)).astype(np.float32)
    res = composite_negativity(basis, rng.uniform(0, 1, (4, 5)))
    assert res["n_negative"] == 0 and res["n_below_floor"] == 0
    assert res["share_below_floor"] == 0.0 and res["most_negative"] == 0.0
    assert res["min_relative"] > 0
    # a dip within the floor is negative but not below the floor
    basis = np.ones((2, 10), dtype=np.float32)
    basis[1] = 0.0
    basis[1, 3] = 1.0 + 2e-4  # composite -2e-4 there, level 0.9: -2.2e-4 relative
    res = composite_negativity(basis, np.array([1.0, -1.0]), floor=5e-4)
    assert res["n_negative"] == 1 and res["n_below_floor"] == 0
    assert res["min_relative"] == pytest.approx(-2e-4 / 0.9, rel=1e-3)
    res = composite_negativity(basis, np.array([1.0, -1.0]), floor=1e-4)
    assert res["n_below_floor"] == 1
    res = composite_negativity(np.zeros((2, 4), np.float32), np.array([1.0, -1.0]))
    assert res["min_relative"] == 0.0 and res["n_negative"] == 0
    with pytest.raises(PovskyError):
        composite_negativity(basis, np.ones((3, 3)))
    with pytest.raises(PovskyError):
        composite_negativity(basis, np.array([np.nan, 1.0]))


def test_nearly_invisible_sky():
    res = nearly_invisible_sky_case(scale=1e-6)
    assert res["float32_relative_error_unit"] < 1e-6
    assert res["float32_relative_error_scaled"] < 1e-6
    assert 0.5 <= res["float32_error_ratio"] <= 2.0
    assert res["level_scaled"] / res["level_unit"] == pytest.approx(1e-6, rel=1e-5)
    assert res["visibility_unit"] > 0.1
    assert res["visibility_scaled"] < VISIBILITY_WARN
    assert res["detected_by_level"]
    assert res["composite_min_scaled"] > 0
    # half-float storage, unlike float32, is not scale-free: subnormals below 6.1e-5
    assert res["half_relative_error_unit"] < 1e-3
    assert res["half_subnormal_share_scaled"] == 1.0
    assert res["half_relative_error_scaled"] > 10 * res["half_relative_error_unit"]
    json.dumps(res, allow_nan=False)


def test_sky_visibility():
    spec = basis_spec("cie:12", 2, "angle", "paper")
    basis = np.full((10, 50), 0.25, dtype=np.float32)  # 9 sky rows + overcast
    basis[9] = 100.0
    assert sky_visibility(basis) == pytest.approx(np.mean(basis))
    v = sky_visibility(basis, spec)
    assert sky_visibility(basis * 1e-6, spec) == pytest.approx(v * 1e-6, rel=1e-5)
    assert sky_visibility(np.zeros((9, 4)), spec) == 0.0
    with pytest.raises(PovskyError):
        sky_visibility(np.zeros(4))


def test_format(table, sweeps):
    text = format_stability(table, [sw for _, sw in sweeps.values()][:2])
    assert "paper" in text and "fekete" in text and "2.22" in text and "2.522" in text
    assert "Sun sweep paper N=2" in text and "-5.0" in text
    poor = stability_table([5], (("cap", lambda n: poor_directions(n, 30.0)),))
    assert "STIFF" in format_stability(poor)
    assert "RANK DEFICIENT" in format_stability(
        stability_table([5], (("cap75", lambda n: poor_directions(n, 75.0)),)))
