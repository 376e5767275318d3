"""The sun pilot (povsky.bake.sunpilot): key choice by measured error, dark frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.bake.bakedir import load_bake
from povsky.bake.baker import render_light
from povsky.bake.context import BakeOptions
from povsky.bake.direct import direct_sky_light
from povsky.bake.execute import execute_plan
from povsky.bake.plan import make_plan
from povsky.bake.request import Request
from povsky.bake.sunpilot import (
    choose_keys,
    choose_keys_fitted,
    fitted_weights,
    frames_between_dark,
)
from povsky.compose.outputs import SunLayer
from povsky.daylight.frames import compass_to_math, math_to_compass
from povsky.daylight.timeline import build_timeline
from povsky.images import read_exr
from povsky.pov.quality import get_quality

REPO = Path(__file__).resolve().parents[2]
SHAFT = REPO / "tests" / "scenes" / "skylight" / "shaft.pov"


def _arc(n: int) -> np.ndarray:
    """n suns evenly along a great circle (the meridian, 10..80 deg high), in path order."""
    return np.array([compass_to_math(180.0, e) for e in np.linspace(10.0, 80.0, n)])


def _images(values: np.ndarray, pixels: int = 5) -> np.ndarray:
    """Images whose pixels are fixed multiples of a per-sun value."""
    return np.outer(values, np.linspace(0.5, 1.5, pixels))


def test_a_bounced_light_linear_along_the_path_needs_only_the_two_ends():
    suns = _arc(9)
    along = np.linspace(0.0, 1.0, 9)
    keys, err = choose_keys(_images(1.0 + along), np.ones(9), np.full(9, 0.5), suns, 1e-3)
    assert keys == [0, 8]
    assert err.max() < 1e-9


def test_a_kink_gets_a_key_and_a_negligible_light_gets_none():
    suns = _arc(11)
    kink = np.abs(np.linspace(-1.0, 1.0, 11))  # V-shaped: the middle must be a key
    keys, err = choose_keys(_images(kink), np.ones(11), np.ones(11), suns, 1e-3)
    assert 5 in keys and err.max() <= 1e-3
    none, share = choose_keys(_images(np.full(11, 1e-4)), np.ones(11), np.ones(11), suns, 1e-2)
    assert none == [] and share.max() < 1e-2


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 10.0), min_size=3, max_size=20),
       st.floats(1e-3, 0.3))
def test_greedy_keys_meet_the_tolerance_at_every_candidate(values, tol):
    n = len(values)
    suns = _arc(n)
    bounced = _images(np.asarray(values))
    truth = np.full(n, 10.0)
    keys, err = choose_keys(bounced, truth, np.ones(n), suns, tol)
    assert err.max() <= tol + 1e-12
    assert keys == sorted(set(keys)) and all(0 <= k < n for k in keys)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.0, 10.0), min_size=3, max_size=16), st.floats(1e-3, 0.3),
       st.integers(0, 2**31 - 1))
def test_fitted_keys_meet_the_tolerance_with_non_negative_weights(values, tol, seed):
    n = len(values)
    rng = np.random.default_rng(seed)
    bounced = _images(np.asarray(values), 6) + rng.uniform(0, 0.2, (n, 6))
    keys, err, w = choose_keys_fitted(bounced, np.full(n, 10.0), np.ones(n), tol)
    if not keys:
        assert np.linalg.norm(bounced, axis=1).max() / 10.0 <= tol
        return
    assert err.max() <= tol + 1e-9 and np.all(w >= 0)
    for j, k in enumerate(keys):  # a key is its own image
        assert w[k].tolist() == [1.0 if i == j else 0.0 for i in range(len(keys))]
    # never worse than interpolating: the fit is the best non-negative combination
    assert np.all(np.linalg.norm(w @ bounced[keys] - bounced, axis=1)
                  <= np.linalg.norm(bounced, axis=1) + 1e-9)


def test_fitted_weights_reproduce_a_mix_of_keys():
    a, b = np.array([1.0, 0, 0, 2]), np.array([0, 1.0, 3, 0])
    bounced = np.stack([a, 0.3 * a + 0.7 * b, b])
    w = fitted_weights(bounced, [0, 2])
    np.testing.assert_allclose(w[1], [0.3, 0.7], atol=1e-12)


def test_frames_between_two_dark_candidates_are_dark():
    cand = np.array([0, 3, 6, 9])
    dark = frames_between_dark(cand, np.array([True, True, False, True]), 10)
    assert dark.tolist() == [True, True, True, True, False, False, False, False, False, True]


@pytest.fixture(scope="module")
def shaft_day(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("shaft")
    tl = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York", step_minutes=40)
    options = BakeOptions(size=(48, 36), quality=get_quality("draft"), out=tmp / "bake",
                          quiet=True, jobs=2)
    plan = make_plan(SHAFT, options, Request.from_timeline(tl), sun=True, sun_tolerance=0.01)
    result = execute_plan(plan)
    return tl, options, plan, result


@pytest.mark.povray
def test_pilot_leaves_out_unseen_beams_and_lists_its_keys(shaft_day):
    tl, _, plan, result = shaft_day
    sp = plan.sun
    lit, dark = np.count_nonzero(sp.lit), np.count_nonzero(sp.dark)
    assert sp.pilot is not None and 0 < dark < lit
    assert sp.n_direct == lit - dark
    _, el = math_to_compass(sp.suns)
    # the sun reaches the floor through the shaft only when high: dark frames are low suns
    assert el[sp.dark].max() < el[sp.lit & ~sp.dark].min()
    text = plan.format()
    assert "sun pilot at" in text and "lights nothing the camera sees" in text
    section = result.manifest["sun"]
    assert len(section["direct"]) == lit - dark and len(section["dark"]) == dark
    assert section["pilot"]["tolerance"] == 0.01
    assert result.manifest["escape"]["sees_sky"] is False  # the camera sees no sky


@pytest.mark.povray
def test_a_dark_frame_composes_like_a_direct_render(shaft_day):
    """Left out is right: at an unseen-beam frame and a lit one the composite (no direct-sun
    image for the first) matches a direct render of the same polynomial sky and the sun."""
    tl, options, plan, _ = shaft_day
    sp = plan.sun
    bake = load_bake(options.out)
    layer = SunLayer(bake, tl.suns, tl.b)
    basis, w = layer.join(bake.load_basis(), bake.weights(tl.suns, tl.b))
    frames = w.astype(np.float32) @ basis
    dark_frame = int(np.nonzero(sp.dark)[0][len(np.nonzero(sp.dark)[0]) // 4])
    lit_frame = int(np.nonzero(sp.lit & ~sp.dark)[0][0])
    assert layer.direct(dark_frame) is None and layer.direct(lit_frame) is not None
    for i in (dark_frame, lit_frame):
        az, el = (float(v) for v in math_to_compass(tl.suns[i]))
        path, _ = render_light(SHAFT, options, direct_sky_light(options, "poly", (az, el), 1.0,
                                                                with_sun=True))
        composite = frames[i] + (layer.direct(i) if layer.direct(i) is not None else 0)
        truth = read_exr(path).reshape(-1)
        assert np.linalg.norm(composite - truth) / np.linalg.norm(truth) < 0.03, i


@pytest.mark.povray
def test_replanning_renders_nothing(shaft_day):
    tl, options, plan, _ = shaft_day
    again = make_plan(SHAFT, options, Request.from_timeline(tl), sun=True, sun_tolerance=0.01)
    assert again.sun.pilot["rendered"] == 0
    est = again.estimate["sun"]  # nothing of the sun is left to render, and the plan says so
    assert est["keys"] == 0 and est["direct_frames"] == 0 and est["wall_seconds"] == 0
    assert plan.estimate["sun"]["direct_frames"] == plan.sun.n_direct
    assert np.array_equal(again.sun.key_suns, plan.sun.key_suns)
    assert execute_plan(again).timings["rendered"] == 0


@pytest.mark.povray
def test_a_still_between_frames_reuses_the_pilots_keys(shaft_day, tmp_path):
    """A sun between two of the day's frames gets its direct-sun image and no new key: the
    pilot's fitted weights hold along its path, and the day still composes."""
    import shutil

    from povsky.bake.sun import extend_sun

    tl, options, plan, _ = shaft_day
    copy = tmp_path / "bake"
    shutil.copytree(options.out, copy)
    i = int(np.nonzero(plan.sun.lit & ~plan.sun.dark)[0][1])
    between = tl.suns[i] + tl.suns[i + 1]
    timings = extend_sun(copy, between[None], [1.0], quiet=True)
    assert timings is not None and timings["rendered"] == 1  # its direct sun only
    bake = load_bake(copy)
    assert bake.sun["pilot"]["key_weights"] is not None
    assert len(bake.sun["indirect"]) == len(plan.sun.key_suns)
    layer = SunLayer(bake, tl.suns, tl.b)  # the day: no frame refused
    assert layer.weights.shape == (len(tl), 2 * len(plan.sun.key_suns))
