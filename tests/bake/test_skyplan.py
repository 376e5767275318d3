"""povsky.bake.skyplan: the plan adds what the request's per-frame skies need (image counts
without renders; a tiny real bake of such a plan composes a CIE 3 frame like a direct render)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky import api
from povsky.bake.bakedir import load_bake
from povsky.bake.baker import render_light
from povsky.bake.context import BakeOptions
from povsky.bake.direct import direct_sky_light
from povsky.bake.execute import execute_plan
from povsky.bake.plan import make_plan
from povsky.bake.request import Request
from povsky.bake.skyplan import SKY_FIT_TOLERANCE
from povsky.compose.exactsky import ExactSkyLayer
from povsky.daylight.frames import compass_to_math
from povsky.daylight.timeline import build_timeline
from povsky.images import read_exr
from povsky.pov.quality import get_quality
from povsky.sky.anysky import parse_frame_skies

REPO = Path(__file__).resolve().parents[2]
OUTDOOR = REPO / "scenes" / "outdoor.pov"
SUNS = ((120, 25), (200, 50))


def _options(out: Path) -> BakeOptions:
    return BakeOptions(size=(48, 36), quality=get_quality("draft"), out=out, quiet=True, jobs=2)


def _day(model: str | None) -> Request:
    tl = build_timeline("2026-06-21", 40.0, -105.0, "America/Denver", "06:00", "19:00", 30)
    skies = None if model is None else parse_frame_skies(model, len(tl))
    return Request(tl.suns, 1.0, skies=skies)


def _kinds(plan) -> list[str]:
    return [im.kind for im in plan.images]


@pytest.mark.povray  # make_plan asks povray its version (the images' keys)
def test_the_bakes_own_sky_plans_what_it_planned_before(tmp_path):
    plain = make_plan(OUTDOOR, _options(tmp_path / "b"), _day(None), probe=False)
    own = make_plan(OUTDOOR, _options(tmp_path / "b"), _day("cie:12"), probe=False)
    assert [im.key for im in own.images] == [im.key for im in plain.images]
    assert own.frame_skies is None and "overcast" not in _kinds(own)
    assert not any(x["what"] == "gradation images" for x in own.left_out)


@pytest.mark.povray  # make_plan asks povray its version (the images' keys)
def test_a_cie_3_day_adds_one_gradation_image_and_no_new_kind(tmp_path):
    plain = make_plan(OUTDOOR, _options(tmp_path / "b"), _day(None), probe=False)
    plan = make_plan(OUTDOOR, _options(tmp_path / "b"), _day("cie:3"), probe=False)
    assert len(plan.images) == len(plain.images) + 1
    assert set(_kinds(plan)) <= {"sky", "overcast"}
    fs = plan.frame_skies
    assert fs["error_before"]["max"] > 0.1  # the clear day's key suns alone cannot do it
    assert fs["error_after"]["max"] <= SKY_FIT_TOLERANCE
    assert fs["frames_outside"] == 0
    (added,) = fs["added"]  # a function of u_z alone: the overcast sky or the zenith lobe
    assert added["kind"] == "overcast" or added["direction"][2] > 0.999
    assert any(x["what"] == "gradation images" for x in plan.left_out)
    assert plan.estimate["images"] == len(plan.images)
    assert any("another sky" in n for n in plan.notes)


@pytest.mark.povray  # make_plan asks povray its version (the images' keys)
def test_a_cie_15_day_adds_sky_directions_within_tolerance(tmp_path):
    plain = make_plan(OUTDOOR, _options(tmp_path / "b"), _day(None), probe=False)
    plan = make_plan(OUTDOOR, _options(tmp_path / "b"), _day("cie:15"), probe=False)
    n_plain = _kinds(plain).count("sky")
    n_sky = _kinds(plan).count("sky")
    assert n_plain < n_sky <= 9  # more directions, never more than the complete basis
    fs = plan.frame_skies
    assert fs["error_after"]["max"] < fs["error_before"]["max"]
    assert fs["frames_outside"] == 0
    # the basis the plan wrote composes every frame within its limits (the bake's own
    # sky's error where that is larger than 0.02)
    assert fs["error_after"]["max"] <= 0.025


@pytest.fixture(scope="module")
def cie3_bake(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("skyplan")
    suns = np.array([compass_to_math(a, e) for a, e in SUNS])
    options = _options(tmp / "bake")
    request = Request(suns, 1.0, skies=parse_frame_skies("cie:3", len(suns)))
    plan = make_plan(OUTDOOR, options, request, probe=False, sun=False)
    return suns, options, plan, load_bake(execute_plan(plan).directory)


@pytest.mark.povray
@pytest.mark.timeout(600)
def test_a_planned_bake_composes_a_cie_3_frame_like_a_direct_render(cie3_bake):
    suns, options, plan, bake_ = cie3_bake
    assert bake_.planned
    assert plan.frame_skies["error_before"]["max"] > 0.1  # two key suns alone: 0.29
    assert plan.frame_skies["added"]  # what the plan added is in the bake
    assert bake_.n_images == len(plan.images) > 2
    skies = parse_frame_skies("cie:3", len(suns))
    w, errors = bake_.frame_sky_weights(suns, 1.0, skies)
    assert errors["illuminance"].max() <= SKY_FIT_TOLERANCE
    img = w.astype(np.float32) @ bake_.load_basis()
    layer = ExactSkyLayer.make(bake_, suns, np.ones(len(suns)), True, skies=skies, weights=w)
    for i, (az, el) in enumerate(SUNS):
        frame = img[i] + (layer.image(i) if layer.image(i) is not None else 0)
        path, _ = render_light(OUTDOOR, options, direct_sky_light(options, "cie:3", (az, el),
                                                                  1.0))
        exact = read_exr(path).reshape(-1)
        rel = np.linalg.norm(frame - exact) / np.linalg.norm(exact)
        assert rel < 0.03, (i, rel)


@pytest.mark.povray
def test_sky_model_on_a_scene_is_the_bakes_sky_and_costs_nothing_more(tmp_path):
    """``animate scene.pov --sky-model cie:3`` bakes in CIE 3 (the frames' sky, exact): the
    plan has no more images than the CIE 12 day's, and no per-frame sky fit."""
    day = dict(date="2026-06-21", lat=40.0, lon=-105.0, tz="America/Denver", step=30,
               size=(48, 36), quality="draft", sun=False)
    p12 = api.plan(OUTDOOR, out=tmp_path / "a", **day)
    p3 = api.plan(OUTDOOR, out=tmp_path / "b", sky_model="cie:3", **day)
    assert p3.ctx.sky.name.startswith("CIE 3") and p3.frame_skies is None
    # CIE 3 has a uniform indicatrix: one lobe spans every sun, cheaper than a CIE 12 day
    assert len(p3.images) <= len(p12.images)


# --------------------------------------------------------------------------------------------
# the plan's fast fit (normal equations of cached columns) is anysky's least squares


def _ctx_like():
    from types import SimpleNamespace

    from povsky.sky.fit import fit_indicatrix
    from povsky.sky.models import parse_sky_model

    sky = parse_sky_model("cie:12")
    options = SimpleNamespace(order=2, direction_set="paper")
    return SimpleNamespace(sky=sky, polynomial=fit_indicatrix(sky, 2, "solid-angle"),
                           options=options)


@settings(max_examples=25, deadline=None)
@given(st.integers(1, 15), st.floats(0.0, 89.9), st.floats(0, 360), st.integers(1, 9),
       st.booleans())
def test_the_plans_fit_errors_are_anyskys(cie, el, az, n_dirs, overcast):
    """Any CIE type, any sun from the horizon (el 0: stiff, the gradation's steep end) to the
    zenith, any subset of the table's directions with or without the overcast image: the
    plan's errors equal :func:`povsky.sky.anysky.fit_errors` of SkyMetric's weights."""
    from types import SimpleNamespace

    from povsky.bake.skyplan import _candidate_directions, _Columns, _targets
    from povsky.sky.anysky import SkyMetric, fit_errors
    from povsky.sky.colourfit import basis_functions

    ctx = _ctx_like()
    cols = _Columns(ctx)
    dirs = _candidate_directions(ctx)[:n_dirs]
    sun = compass_to_math(az, el)[None, :]
    t = _targets(parse_frame_skies(f"cie:{cie}", 1), sun, 1.0, cols.u, 2.45)
    fast = cols.errors(dirs, overcast, cols.targets(t))
    spec = SimpleNamespace(sky=ctx.sky, polynomial=ctx.polynomial, directions=dirs,
                           overcast_image=overcast)
    basis = basis_functions(spec, cols.u)
    slow = fit_errors(basis, SkyMetric(basis).weights(t), t)["illuminance"]
    assert np.all(np.isfinite(fast))
    np.testing.assert_allclose(fast, slow, rtol=1e-5, atol=1e-8)
