"""povsky.sky.directions: the paper's and the optimised direction sets and their stored metrics."""

import json
from importlib import resources

import numpy as np
import pytest

from povsky.errors import PovskyError
from povsky.sky.diagnostics import log_abs_det, max_noise_gain
from povsky.sky.directions import (
    PAPER_DIRECTIONS,
    available,
    direction_metrics,
    fibonacci_sphere,
    get_directions,
)
from povsky.sky.sh import real_sh
from povsky.sky.steering import make_steering

PRINTED = np.array([
    (0.0000, 0.0000, 1.0000), (0.9102, 0.0000, 0.4142), (0.0000, 0.9102, 0.4142),
    (-0.9102, 0.0000, 0.4142), (0.0000, -0.9102, 0.4142), (0.6436, 0.6436, -0.4142),
    (-0.6436, 0.6436, -0.4142), (-0.6436, -0.6436, -0.4142), (0.6436, -0.6436, -0.4142),
])


def test_available():
    av = available()
    assert av["paper"] == [2]
    assert av["optimal"] == [1, 2, 3, 4, 5, 6]
    assert av["fekete"] == [1, 2, 3, 4, 5, 6]


def test_paper_directions():
    d = get_directions("paper", 2)
    assert d.shape == (9, 3)
    assert np.allclose(np.linalg.norm(d, axis=1), 1, atol=1e-15)
    assert np.allclose(d, PRINTED, atol=1e-4)  # the printed digits are unit to 4 digits
    assert np.array_equal(PAPER_DIRECTIONS, PRINTED)


@pytest.mark.parametrize("name", ["optimal", "fekete"])
@pytest.mark.parametrize("order", range(1, 7))
def test_stored_sets(name, order):
    d = get_directions(name, order)
    K = (order + 1) ** 2
    assert d.shape == (K, 3)
    assert np.allclose(np.linalg.norm(d, axis=1), 1, atol=1e-14)
    m = direction_metrics(name, order)
    st = make_steering(np.ones(order + 1), d)
    assert st.condition_number == pytest.approx(m["condition_number"], rel=1e-9)
    assert log_abs_det(st) == pytest.approx(m["log_det"], abs=1e-9)
    assert m["condition_number"] < 3.0
    up = max_noise_gain(st, upper=True, n_grid=20000)[0]
    assert up == pytest.approx(m["noise_gain_above_horizon"], rel=2e-3)
    assert up <= m["noise_gain_above_horizon"] + 1e-9  # stored from a finer search
    assert m["noise_gain_sphere"] >= m["noise_gain_above_horizon"] * (1 - 1e-8)


@pytest.mark.parametrize("order", range(1, 7))
def test_optimal_beats_fekete_above_horizon(order):
    opt, fek = direction_metrics("optimal", order), direction_metrics("fekete", order)
    assert opt["noise_gain_above_horizon"] < fek["noise_gain_above_horizon"]
    assert fek["log_det"] >= opt["log_det"]


def test_paper_reference_metrics():
    m = direction_metrics("paper", 2)
    assert round(m["condition_number"], 2) == 2.22
    assert round(m["noise_gain_above_horizon"], 2) == 2.52
    assert round(m["noise_gain_sphere"], 2) == 5.83
    assert direction_metrics("optimal", 2)["noise_gain_sphere"] < m["noise_gain_sphere"]


@pytest.mark.parametrize("order", [1, 2, 4])
def test_fekete_is_a_local_maximum_of_the_determinant(order):
    d = get_directions("fekete", order)
    base = np.linalg.slogdet(real_sh(order, d))[1]
    rng = np.random.default_rng(order)
    for _ in range(20):
        moved = d + 1e-3 * rng.normal(size=d.shape)
        assert np.linalg.slogdet(real_sh(order, moved))[1] < base


def test_returns_a_fresh_copy():
    a = get_directions("optimal", 2)
    a[:] = 0
    assert np.allclose(np.linalg.norm(get_directions("optimal", 2), axis=1), 1)
    p = get_directions("paper", 2)
    p[:] = 0
    assert np.allclose(np.linalg.norm(get_directions("paper", 2), axis=1), 1)


@pytest.mark.parametrize("name,order", [("paper", 1), ("paper", 3), ("optimal", 0),
                                        ("optimal", 7), ("fekete", 12), ("nope", 2),
                                        ("optimal", "x"), ("optimal", 2.5), ("optimal", None)])
def test_undefined_combinations(name, order):
    with pytest.raises(PovskyError, match="available: paper: orders 2; optimal: orders 1, 2"):
        get_directions(name, order)


def test_json_is_well_formed():
    text = resources.files("povsky.sky").joinpath("data/directions.json").read_text("utf-8")
    data = json.loads(text)
    assert data["format"] == 1
    for name in ("optimal", "fekete"):
        for key, entry in data[name].items():
            assert len(entry["directions"]) == (int(key) + 1) ** 2
            for k in ("log_det", "condition_number", "noise_gain_above_horizon",
                      "noise_gain_sphere"):
                assert np.isfinite(entry[k])


def test_fibonacci_sphere():
    p = fibonacci_sphere(1000)
    assert np.allclose(np.linalg.norm(p, axis=1), 1)
    assert abs(p.mean(axis=0)).max() < 2e-3
    h = fibonacci_sphere(500, upper=True)
    assert np.all(h[:, 2] >= 0)
