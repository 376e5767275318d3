"""The year's sun keys and the hourly sum (povsky.sensors.annual): geometry, interpolation,
the units of each part."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from povsky.errors import ParameterError
from povsky.sensors.annual import (
    EDGE,
    MIN_KEY_ELEVATION,
    annual_illuminance,
    declination_hour_angle,
    interpolate_keys,
    key_grid,
    sun_from_declination,
)

latitudes = st.floats(-66.0, 66.0)


def _year_suns(latitude: float, n: int = 400, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    d = np.radians(rng.uniform(-23.44, 23.44, n))
    h0 = np.arccos(np.clip(-np.tan(np.radians(latitude)) * np.tan(d), -1, 1))
    s = sun_from_declination(d, rng.uniform(-0.95, 0.95, n) * h0, latitude)
    return s[s[:, 2] > 0.02]


@settings(max_examples=50, deadline=None)
@given(latitudes, st.floats(-0.41, 0.41), st.floats(-3.0, 3.0))
def test_declination_and_hour_angle_round_trip(lat, delta, h):
    s = sun_from_declination(np.array([delta]), np.array([h]), lat)
    assert np.allclose(np.linalg.norm(s, axis=1), 1.0)
    d2, h2 = declination_hour_angle(s, lat)
    assert d2[0] == pytest.approx(delta, abs=1e-9)
    assert np.cos(h2[0] - h) == pytest.approx(1.0, abs=1e-9)


def test_noon_sun_is_due_south_at_the_complement_of_latitude_minus_declination():
    s = sun_from_declination(np.array([0.0]), np.array([0.0]), 40.0)[0]
    assert s[0] == pytest.approx(0.0) and s[1] < 0  # south (y north)
    assert np.degrees(np.arcsin(s[2])) == pytest.approx(50.0)


@settings(max_examples=25, deadline=None)
@given(latitudes, st.integers(1, 7), st.integers(2, 19))
def test_every_key_is_above_the_horizon_and_rows_run_from_morning_to_evening(lat, rows, cols):
    grid = key_grid(_year_suns(lat), lat, rows, cols)
    assert grid.shape == (rows, cols) and grid.suns.shape == (rows, cols, 3)
    el = np.degrees(np.arcsin(grid.suns[..., 2]))
    assert np.all(el >= MIN_KEY_ELEVATION - 1e-6)
    assert np.all(np.diff(grid.shares, axis=1) >= 0)
    assert np.all(np.abs(grid.shares) <= EDGE + 1e-12)


def test_keys_crowd_where_the_sun_is_low():
    """Along a row the elevation steps are smaller near the horizon than near noon."""
    grid = key_grid(_year_suns(36.0), 36.0, 5, 17)
    el = np.degrees(np.arcsin(grid.suns[2, :, 2]))
    steps = np.diff(el[:9])  # morning to noon
    assert steps[0] < steps[-1] / 2


@settings(max_examples=25, deadline=None)
@given(latitudes, st.floats(-2, 2), st.floats(-2, 2), st.floats(-1, 1))
@example(65.0, 0.0, 1.0, 0.0)  # winter rows whose noon sun is low: no key may need lifting
def test_interpolation_is_exact_for_what_is_linear_in_declination_and_share(lat, a, b, c):
    suns = _year_suns(lat)
    grid = key_grid(suns, lat, 5, 13)
    dk, uk = grid.coordinates(grid.suns.reshape(-1, 3))
    values = (a * dk + b * uk + c).reshape(5, 13, 1)
    d, u = grid.coordinates(suns)
    d = np.clip(d, grid.deltas[0], grid.deltas[-1])
    got = interpolate_keys(grid, values, suns)[:, 0]
    # inside the grid (every frame's share within its rows' keys) the result is exact
    inside = np.abs(u) <= np.min(np.abs(grid.shares[:, [0, -1]]))
    assert np.allclose(got[inside], (a * d + b * u + c)[inside], atol=1e-9)


def test_interpolation_gives_each_key_back_and_stays_within_the_keys():
    suns = _year_suns(50.0)
    grid = key_grid(suns, 50.0, 4, 9)
    rng = np.random.default_rng(3)
    values = rng.uniform(0, 10, (4, 9, 6))
    assert np.allclose(interpolate_keys(grid, values, grid.suns.reshape(-1, 3)),
                       values.reshape(-1, 6))
    got = interpolate_keys(grid, values, suns)
    assert got.min() >= values.min() - 1e-9 and got.max() <= values.max() + 1e-9


def test_annual_illuminance_adds_its_parts_in_lux():
    sky = np.array([[100.0, 200.0]])
    beam = np.array([50.0])  # klux
    probe = np.array([[0.5, 0.0]])  # cos x visibility
    bounced = np.array([[2.0, 3.0]])  # lux per klux of beam
    ground = np.array([10.0, 20.0])  # lux per kcd/m^2
    total, direct = annual_illuminance(sky, beam, probe, bounced, ground, np.array([2.0]))
    assert np.allclose(direct, [[25000.0, 0.0]])
    assert np.allclose(total, [[100 + 100 + 25000 + 20, 200 + 150 + 0 + 40]])


def test_bad_key_counts_and_shapes_are_named():
    with pytest.raises(ParameterError, match="sun_keys"):
        key_grid(_year_suns(40.0), 40.0, 0, 5)
    with pytest.raises(ParameterError, match="sun_keys"):
        key_grid(np.zeros((0, 3)), 40.0, 3, 5)
    grid = key_grid(_year_suns(40.0), 40.0, 3, 5)
    with pytest.raises(ParameterError, match="keys"):
        interpolate_keys(grid, np.zeros((2, 5, 1)), grid.suns[0])
    with pytest.raises(ParameterError, match="frames"):
        annual_illuminance(np.zeros((2, 3)), np.zeros(1), np.zeros((2, 3)), np.zeros((2, 3)))
