"""The exact sky where the camera sees it (povsky.compose.exactsky, povsky.bake.escape)."""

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
from povsky.compose.exactsky import MIN_THROUGHPUT, ExactSkyLayer, decode_escape
from povsky.daylight.frames import compass_to_math
from povsky.images import read_exr
from povsky.pov.lights import ESCAPE_HALF, ESCAPE_MID
from povsky.pov.quality import get_quality

REPO = Path(__file__).resolve().parents[2]


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1),
                          st.floats(0.01, 1), st.floats(0.01, 1), st.floats(0.01, 1)),
                min_size=1, max_size=30))
def test_escape_directions_decode_back(rows):
    a = np.array(rows)
    keep = np.linalg.norm(a[:, :3], axis=1) > 0.1
    a = a[keep]
    if a.size == 0:
        return
    d, t = _unit(a[:, :3]), a[:, 3:]
    encoded = t * (ESCAPE_MID + ESCAPE_HALF * d)
    index, dd, tt = decode_escape(encoded.astype(np.float32), t.astype(np.float32))
    assert index.tolist() == list(range(len(d)))
    np.testing.assert_allclose(dd, d, atol=1e-4)
    np.testing.assert_allclose(tt, t, rtol=1e-6)


def test_pixels_without_throughput_are_left_alone():
    t = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0], [0.5, MIN_THROUGHPUT / 2, 0.5]])
    enc = t * (ESCAPE_MID + ESCAPE_HALF * np.array([0.0, 0.0, 1.0]))
    index, d, _ = decode_escape(enc, t)
    assert index.tolist() == [0]
    np.testing.assert_allclose(d[0], [0, 0, 1], atol=1e-12)


@pytest.fixture(scope="module")
def outdoor_bake(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("outdoor-exact")
    suns = np.array([compass_to_math(a, e) for a, e in ((100, 20), (180, 60), (260, 35))])
    options = BakeOptions(size=(48, 36), quality=get_quality("draft"), out=tmp / "bake",
                          quiet=True, jobs=2)
    result = execute_plan(make_plan(REPO / "scenes" / "outdoor.pov", options,
                                    Request(suns, 1.0), probe=False))
    return suns, options, result


@pytest.mark.povray
def test_the_exact_sky_seen_directly_cuts_the_error_against_the_exact_sky(outdoor_bake):
    suns, options, result = outdoor_bake
    section = result.manifest["escape"]
    assert section["sees_sky"] and 0.05 < section["sky_pixel_share"] < 0.95
    bake = load_bake(result.directory)
    sky = bake.weights(suns, 1.0).astype(np.float32) @ bake.load_basis()
    layer = ExactSkyLayer.make(bake, suns, np.ones(3), True)
    assert layer is not None and ExactSkyLayer.make(bake, suns, np.ones(3), False) is None
    for i, (az, el) in enumerate(((100, 20), (180, 60), (260, 35))):
        path, _ = render_light(REPO / "scenes" / "outdoor.pov", options,
                               direct_sky_light(options, "clear", (az, el), 1.0))
        exact = read_exr(path).reshape(-1)
        before = np.linalg.norm(sky[i] - exact) / np.linalg.norm(exact)
        after = np.linalg.norm(sky[i] + layer.image(i) - exact) / np.linalg.norm(exact)
        assert after < 0.4 * before, (i, before, after)
