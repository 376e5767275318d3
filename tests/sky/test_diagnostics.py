"""povsky.sky.diagnostics: the figures of ``povsky basis``."""

import json

import numpy as np
import pytest

from povsky.errors import PovskyError
from povsky.sky.diagnostics import (
    basis_report,
    format_basis_report,
    log_abs_det,
    max_noise_gain,
    max_residual,
)
from povsky.sky.directions import direction_metrics
from povsky.sky.steering import make_steering

REQUIRED = ["order", "directions", "polynomial", "polynomial_min", "condition_number",
            "noise_gain_above_horizon", "noise_gain_sphere", "max_residual"]


@pytest.fixture(scope="module")
def paper_report():
    return basis_report(2, "paper", "angle", "cie:12")


def test_paper_figures(paper_report):
    r = paper_report
    assert all(k in r for k in REQUIRED)
    assert r["order"] == 2 and len(r["directions"]) == 9
    assert np.all(np.abs(np.array(r["polynomial"]) - [0.5012, 1.9116, 3.3911]) <= 4e-3)
    assert r["polynomial_min"] == pytest.approx(0.5021 - 1.9100**2 / (4 * 3.3880), abs=1e-3)
    assert round(r["condition_number"], 2) == 2.22
    assert round(r["noise_gain_above_horizon"], 2) == 2.52
    assert round(r["noise_gain_sphere"], 2) == 5.83
    assert r["max_residual"] < 1e-10
    assert r["noise_gain_sphere_sun"] == pytest.approx([0, 0, -1], abs=1e-4)  # at the nadir
    assert r["noise_gain_above_horizon_sun"][2] >= 0
    assert r["constrained"] is False and r["n_images"] == 9
    json.dumps(r)  # JSON-ready


def test_format(paper_report):
    text = format_basis_report(paper_report)
    for needle in ["order 2", "0.5021 + 1.9100 t + 3.3880 t^2", "2.2200", "2.5222", "5.8286",
                   "( 0.9102,  0.0000,  0.4142)"]:
        assert needle in text, needle


@pytest.mark.parametrize("order", [1, 3, 6])
def test_optimal_reports(order):
    r = basis_report(order, "optimal", "solid-angle", "cie:12", n_random=2000)
    m = direction_metrics("optimal", order)
    assert r["condition_number"] == pytest.approx(m["condition_number"], rel=1e-9)
    assert r["noise_gain_above_horizon"] == pytest.approx(m["noise_gain_above_horizon"], rel=2e-3)
    assert r["noise_gain_sphere"] == pytest.approx(m["noise_gain_sphere"], rel=2e-3)
    assert r["max_residual"] < 1e-10
    assert r["polynomial_min"] >= 0
    assert len(r["polynomial"]) == order + 1


def test_constrained_fit_reported():
    r = basis_report(1, "optimal", "angle", "cie:15", n_random=100)
    assert r["constrained"] is True and r["polynomial_min"] >= 0
    assert "constraint active" in format_basis_report(r)


def test_custom_directions():
    d = np.array(direction_metrics("paper", 2) and [[0, 0, 1], [1, 0, 0], [0, 1, 0], [-1, -1, -1]])
    r = basis_report(1, d, n_random=100)
    assert r["direction_set"] == "custom" and r["n_images"] == 4


def test_tetrahedron_noise_gain_is_two():
    """N = 1, regular tetrahedron: alpha_i = 1/4 + 3/4 s.s_i, max sum |alpha_i| = 2 at -s_i."""
    r8, r2, r6 = np.sqrt(8 / 9), np.sqrt(2 / 9), np.sqrt(2 / 3)
    tet = np.array([[0, 0, -1.0], [r8, 0, 1 / 3], [-r2, r6, 1 / 3], [-r2, -r6, 1 / 3]])
    st = make_steering([1.0, 1.0], tet)
    g, s = max_noise_gain(st, upper=True)
    assert g == pytest.approx(2.0, abs=1e-9)
    assert s == pytest.approx([0, 0, 1], abs=1e-4)
    assert max_noise_gain(st, upper=False)[0] == pytest.approx(2.0, abs=1e-9)
    assert log_abs_det(st) == pytest.approx(np.log(abs(np.linalg.det(
        np.column_stack([np.full(4, 0.5 / np.sqrt(np.pi)),
                         np.sqrt(3 / (4 * np.pi)) * tet[:, [1, 2, 0]]])))))


def test_search_beats_random_sampling():
    st = make_steering([1.0, 1.0, 1.0], np.array(
        [[0, 0, 1], [0.9, 0, 0.4], [0, 0.9, 0.4], [-0.9, 0, 0.4], [0, -0.9, 0.4],
         [0.6, 0.6, -0.4], [-0.6, 0.6, -0.4], [-0.6, -0.6, -0.4], [0.7, -0.5, -0.4]]))
    rng = np.random.default_rng(0)
    s = rng.normal(size=(10000, 3))
    s /= np.linalg.norm(s, axis=1, keepdims=True)
    up = s[s[:, 2] >= 0]
    assert max_noise_gain(st, upper=True)[0] >= st.noise_gain(up).max()
    assert max_noise_gain(st, upper=False)[0] >= st.noise_gain(s).max()


def test_max_residual_detects_a_wrong_steering():
    st = make_steering([1.0, 2.0, 3.0], direction_metrics("paper", 2) and np.eye(3).tolist()
                       + [[0.6, 0.8, 0], [0, 0.6, 0.8], [0.8, 0, 0.6], [-0.6, 0.8, 0],
                          [0, -0.6, 0.8], [0.8, 0, -0.6]])
    assert max_residual(st, 1000) < 1e-10
    broken = make_steering([1.0, 2.0, 3.0], st.directions)
    object.__setattr__(broken, "_pinv", broken.pinv * 1.001)
    assert max_residual(broken, 1000) > 1e-4


@pytest.mark.parametrize("kwargs", [{"order": 3, "directions": "paper"},
                                    {"order": 2, "sky": "cie:99"},
                                    {"order": 2, "fit": "uniform"},
                                    {"order": 7, "directions": "optimal"},
                                    {"order": -1}])
def test_errors(kwargs):
    with pytest.raises(PovskyError):
        basis_report(**kwargs)
