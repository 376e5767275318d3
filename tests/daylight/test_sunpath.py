"""povsky.daylight.sunpath: key suns along a path and interpolation between them."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.daylight.frames import compass_to_math
from povsky.daylight.sunpath import angle_between, interpolation_weights, path_keys
from povsky.errors import PovskyError


def _day(n=40):
    t = np.linspace(0, 1, n)
    return compass_to_math(60 + 240 * t, 2 + 70 * np.sin(np.pi * t))


@settings(max_examples=30, deadline=None)
@given(st.floats(2.0, 90.0))
def test_keys_cover_the_path_at_the_spacing(spacing):
    suns = _day()
    keys = path_keys(suns, spacing)
    assert keys[0] == 0 and keys[-1] == len(suns) - 1
    assert np.all(np.diff(keys) > 0)
    steps = np.degrees(angle_between(suns[:-1], suns[1:]))
    along = np.concatenate([[0], np.cumsum(steps)])
    gaps = np.diff(along[keys])
    assert np.all(gaps <= spacing + steps.max() + 1e-9)  # a key at most one frame off


@settings(max_examples=30, deadline=None)
@given(st.floats(5.0, 60.0))
def test_interpolation_is_exact_at_keys_and_sums_to_one(spacing):
    suns = _day()
    keys = suns[path_keys(suns, spacing)]
    w, dist = interpolation_weights(keys, suns)
    assert np.allclose(w.sum(axis=1), 1.0)
    assert np.all(w >= -1e-12)
    wk, dk = interpolation_weights(keys, keys)
    assert np.allclose(wk, np.eye(len(keys)), atol=1e-9)
    assert np.all(dk < 1e-6)
    assert np.all(dist < spacing)  # every frame lies near the interpolated path


def test_midpoint_between_two_keys_gets_half_of_each():
    a, b = compass_to_math(90.0, 30.0), compass_to_math(150.0, 30.0)
    mid = (a + b) / np.linalg.norm(a + b)
    w, dist = interpolation_weights(np.stack([a, b]), mid[None])
    assert w[0] == pytest.approx([0.5, 0.5], abs=1e-9)
    assert dist[0] == pytest.approx(0.0, abs=1e-6)


def test_single_key_and_bad_input():
    w, _ = interpolation_weights(compass_to_math(180.0, 40.0)[None], _day(5))
    assert np.all(w == 1.0)
    with pytest.raises(PovskyError):
        path_keys(_day(), 0.0)
    with pytest.raises(PovskyError):
        interpolation_weights(np.zeros((2, 3)), _day(3))
