"""Key times (povsky.bake.keytimes, povsky.compose.keytimes, povsky.bake.tileweights): a day
with the sun from one radiosity render per key time, against direct renders."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.bake.baker import ensure_images
from povsky.bake.context import BakeOptions, parse_size, prepare
from povsky.bake.direct import direct_sky_light
from povsky.bake.keyrecord import read_record
from povsky.bake.keytimes import bake_keytimes, plan_keytimes
from povsky.bake.tileweights import (
    channel_planes,
    composite,
    composite_rgb,
    fit_tiles,
    fit_tiles_rgb,
    tile_axes,
    weight_maps,
)
from povsky.compose.keytimes import KeyTimeComposer
from povsky.daylight.frames import compass_to_math, math_to_compass
from povsky.daylight.timeline import build_timeline
from povsky.errors import PovskyError
from povsky.images import read_exr
from povsky.pov.quality import get_quality

REPO = Path(__file__).resolve().parents[2]
SCENE = REPO / "scenes" / "interior.pov"


def _rel(a, b) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _bake_and_check_frames(out, suns, sky_colour: str = "none") -> dict:
    """Plan and bake ``suns``'s key times in ``out`` (48x36 draft, in ``sky_colour``) and
    render three frames that are no key directly, in the same colour."""
    ctx = prepare(SCENE, BakeOptions(size=parse_size("48x36"), quality=get_quality("draft"),
                                     out=out, quiet=True))
    kt = plan_keytimes(ctx, suns, tolerance=0.015, sky_colour=sky_colour)
    timings = bake_keytimes(ctx, kt)
    keyed = {tuple(np.round(s, 9)) for s in kt.key_suns}
    others = [i for i in range(len(suns)) if tuple(np.round(suns[i], 9)) not in keyed]
    picks = [others[0], others[len(others) // 2], others[-1]]
    lights = [direct_sky_light(ctx.options, "clear",
                               tuple(float(v) for v in math_to_compass(suns[i])), 1.0,
                               with_sun=True, sky_colour=sky_colour) for i in picks]
    records, _ = ensure_images(ctx, lights, None, frames_per_process=3)
    truth = [read_exr(out / r["file"]).reshape(-1) for r in records]
    return {"out": out, "ctx": ctx, "kt": kt, "picks": picks, "truth": truth,
            "timings": timings}


@pytest.fixture(scope="module")
def day(tmp_path_factory):
    """A tiny key-time bake of the interior's June day (48x36 draft, a frame every 40 min),
    and direct renders (exact sky + sun) of three frames that are no key."""
    out = tmp_path_factory.mktemp("keytimes")
    tl = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York", step_minutes=40)
    suns = np.array([tl.frame(i).sun for i in range(len(tl))])
    suns = suns[suns[:, 2] > 0.01]
    return {**_bake_and_check_frames(out, suns), "suns": suns}


@pytest.fixture(scope="module")
def colour_day(day, tmp_path_factory):
    """The same day planned and baked in colour (Preetham's sky, the sun in its own colour)
    in a copy of the grey bake's directory (its direct-sun frames, escape pass and the pilot's
    white renders are reused: only the coloured pilot renders and keys are new), and coloured
    direct renders of the grey test's three frames."""
    import shutil

    out = tmp_path_factory.mktemp("keytimes-colour") / "bake"
    shutil.copytree(day["out"], out)
    return _bake_and_check_frames(out, day["suns"], sky_colour="preetham")


@pytest.mark.povray
def test_frames_within_tolerance_of_direct_renders(day):
    comp = KeyTimeComposer(day["out"])
    frames = list(comp.frames(day["suns"][day["picks"]]))
    errors = [_rel(f, g) for f, g in zip(frames, day["truth"], strict=True)]
    assert max(errors) <= 0.02, errors  # 48x36 draft (a 16x12 pilot); 320x240: bench_day


@pytest.mark.povray
def test_a_key_time_composes_to_its_own_render(day):
    """At a key's own sun the weights pick that key alone: the composite is its render."""
    comp = KeyTimeComposer(day["out"])
    data = read_record(day["out"])
    key = data["keys"][len(data["keys"]) // 2]
    (frame,) = comp.frames(np.array([key["direction"]]))
    g = read_exr(day["out"] / key["total"]["file"]).reshape(-1)
    assert _rel(frame, g) < 1e-3


@pytest.mark.povray
def test_windowed_direct_sun_frames_lose_no_lit_pixel(day):
    """Each direct-sun frame drawn in its window (povsky.bake.beamwindow) is, pixel for
    pixel, the whole-image render of its sun: the beam lands nowhere outside the window."""
    from povsky.pov.lights import sun_light

    data = read_record(day["out"])
    assert day["kt"].report["beam_window_share"] < 0.9  # windows were drawn
    lights = [sun_light(np.array(e["direction"])) for e in data["direct"]]
    whole, _ = ensure_images(day["ctx"], lights, None, frames_per_process=24)
    windowed = 0
    for entry, record in zip(data["direct"], whole, strict=True):
        assert record["key"] != entry["key"] or "window" not in record["light"]
        got = read_exr(day["out"] / entry["file"])
        want = read_exr(day["out"] / record["file"])
        assert np.array_equal(got, want), entry["direction"]
        windowed += record["key"] != entry["key"]
    assert windowed > len(data["direct"]) // 2


@pytest.mark.povray
def test_image_count_of_the_plan(day):
    """Keys (radiosity, sky + sun) are few and among the candidates; one direct-sun render
    per frame whose beam the camera sees (and per key); the escape pass; no overcast image
    for a clear request; nothing else."""
    kt, data = day["kt"], read_record(day["out"])
    n_keys = len(kt.key_suns)
    assert 2 <= n_keys < len(kt.candidate_suns)
    n_direct = len(data["direct"])
    assert len(data["keys"]) == n_keys and n_direct + len(data["dark"]) == len(day["suns"])
    assert n_direct >= n_keys
    assert data["overcast"] is None and data["lamps"] is None  # clear; the interior: no lamps
    assert data["pilot"]["error_max"] <= 0.015
    assert data["pilot"]["budget"]["interpolation"] == 0.015
    assert day["timings"]["rendered"] == n_keys + n_direct + 2  # + the escape pass
    # a second bake of the same plan renders nothing
    assert bake_keytimes(day["ctx"], kt)["rendered"] == 0


@pytest.mark.povray
def test_unplanned_time_falls_back(day):
    """A sun off the day's path (a December noon) is not covered: composing it says to plan
    it with the steerable sky and sun keys."""
    comp = KeyTimeComposer(day["out"])
    december = compass_to_math(180.0, 26.0)
    assert comp.covers(day["suns"]).all()
    assert not comp.covers(np.array([december]))[0]
    with pytest.raises(PovskyError, match="steerable sky"):
        list(comp.frames(np.array([december])))


@pytest.mark.povray
def test_cloudiness_needs_the_overcast_image(day, tmp_path):
    """A clear request's bake has no overcast image: a frame at b < 1 is refused, naming it;
    baking the overcast image then composes it as clear part + overcast part."""
    comp = KeyTimeComposer(day["out"])
    s = day["suns"][day["picks"][1]]
    with pytest.raises(PovskyError, match="overcast image"):
        list(comp.frames(np.array([s]), b=0.5))
    import shutil

    out = tmp_path / "cloudy"  # a copy: the module's bake stays the clear request's
    shutil.copytree(day["out"], out)
    ctx = prepare(SCENE, BakeOptions(size=parse_size("48x36"), quality=get_quality("draft"),
                                     out=out, quiet=True))
    assert bake_keytimes(ctx, day["kt"], overcast=True)["rendered"] == 1
    comp = KeyTimeComposer(out)
    (half,) = comp.frames(np.array([s]), b=0.5)
    (clear,) = comp.frames(np.array([s]), b=1.0)
    (dull,) = comp.frames(np.array([s]), b=0.0)
    over = read_exr(out / read_record(out)[
        "overcast"]["file"]).reshape(-1)
    assert np.linalg.norm(dull) > 0 and _rel(dull, over * (dull @ over) / (over @ over)) < 1e-5
    # b = 0.5: half the clear part plus the overcast part at b = 0.5
    from povsky.sky.models import parse_sky_model
    from povsky.sky.scales import sky_scales

    _, o_half = sky_scales(parse_sky_model("cie:12"), s[None], 0.5)
    _, o_zero = sky_scales(parse_sky_model("cie:12"), s[None], 0.0)
    want = 0.5 * clear + (dull * float(o_half[0] / o_zero[0]))
    assert _rel(half, want) < 1e-5


@pytest.mark.povray  # prepare() reads POV-Ray's version
def test_bad_tolerance_is_a_parameter_error(tmp_path):
    from povsky.errors import ParameterError

    ctx = prepare(SCENE, BakeOptions(size=(48, 36), quality=get_quality("draft"),
                                     out=tmp_path, quiet=True))
    with pytest.raises(ParameterError, match="key_tolerance"):
        plan_keytimes(ctx, np.array([[0.0, 0.0, 1.0]]), tolerance=2.0)


@pytest.mark.povray
def test_grey_key_times_stay_grey(day):
    """``sky_colour="none"`` (the default) is the grey model as before: one mix per tile for
    all three channels, no colour in the record, and asking for it explicitly composes the
    same frames bit for bit; a grey bake refuses to compose in colour."""
    from povsky.errors import ParameterError

    kt, data = day["kt"], read_record(day["out"])
    assert kt.sky_colour == "none" and not kt.coloured and kt.key_weights.ndim == 4
    assert "sky_colour" not in data and all(isinstance(k["beam"], float) for k in data["keys"])
    comp = KeyTimeComposer(day["out"])
    suns = day["suns"][day["picks"]]
    for a, b in zip(comp.frames(suns), comp.frames(suns, sky_colour="none"), strict=True):
        assert np.array_equal(a, b)
    with pytest.raises(ParameterError, match="sky_colour"):
        list(comp.frames(suns, sky_colour="preetham"))


@pytest.mark.povray
def test_colour_frames_within_tolerance_of_coloured_direct_renders(colour_day, day):
    """In colour, frames that are no key are within 0.02 (relative RMS over R, G, B) of their
    coloured direct renders (Preetham's sky, the sun's colour), as the grey ones of theirs;
    a key's own frame is its coloured render; the colour is no extra render (as many keys at
    the same tolerance, give or take one, and nothing but the coloured pilot and keys new)."""
    comp = KeyTimeComposer(colour_day["out"])
    assert comp.sky_colour == "preetham"
    suns = day["suns"][colour_day["picks"]]
    errors = [_rel(f, g) for f, g in zip(comp.frames(suns), colour_day["truth"], strict=True)]
    assert max(errors) <= 0.02, errors
    # the grey composite is far from the coloured truth: the colour is what matches
    grey = list(KeyTimeComposer(day["out"]).frames(suns))
    assert min(_rel(f, g) for f, g in zip(grey, colour_day["truth"], strict=True)) > 0.03
    data = read_record(colour_day["out"])
    key = data["keys"][len(data["keys"]) // 2]
    (frame,) = comp.frames(np.array([key["direction"]]))
    assert _rel(frame, read_exr(colour_day["out"] / key["total"]["file"]).reshape(-1)) < 1e-3
    n_keys = len(colour_day["kt"].key_suns)
    assert abs(n_keys - len(day["kt"].key_suns)) <= 1
    assert colour_day["timings"]["rendered"] == n_keys  # D_f, escape: the grey bake's


@pytest.mark.povray
def test_colour_weights_are_per_channel(colour_day):
    """Coloured key times fit one mix per channel: at the lowest sun that is no key (reddest
    beam, bluest sky against it) the red weights differ from the blue; at a key they are 1 on
    itself in every channel.  Asking the coloured bake for grey is refused, naming the
    parameter."""
    from povsky.errors import ParameterError

    kt = colour_day["kt"]
    assert kt.coloured and kt.key_weights.shape[1] == 3
    keys = kt.report["keys"]
    cand = [c for c in range(len(kt.candidate_suns)) if c not in keys]
    low = min(cand, key=lambda c: kt.candidate_suns[c, 2])
    w = kt.key_weights[low]  # (3, K, ny, nx)
    assert np.abs(w[0] - w[2]).max() > 0.05
    first = kt.key_weights[keys[0]]
    assert np.allclose(first[0], first[2])
    comp = KeyTimeComposer(colour_day["out"])
    with pytest.raises(ParameterError, match="sky_colour"):
        list(comp.frames(kt.key_suns[:1], sky_colour="none"))
    with pytest.raises(ParameterError, match="sky_colour"):
        bake_keytimes(colour_day["ctx"], kt, sky_colour="none")


# --- the per-tile weights' math -------------------------------------------------------------

@settings(max_examples=40, deadline=None)
@given(w=st.integers(1, 40), h=st.integers(1, 30), nx=st.integers(1, 8), ny=st.integers(1, 8))
def test_tile_axes_are_a_partition_of_unity(w, h, nx, ny):
    my, mx = tile_axes(w, h, (nx, ny))
    for m in (my, mx):
        assert np.all(m >= 0) and np.allclose(m.sum(axis=1), 1.0)
    # equal weights in every tile give those weights at every pixel
    k = 3
    tiles = np.broadcast_to(np.array([0.2, 1.5, 0.0])[:, None, None], (k, ny, nx))
    maps = weight_maps(tiles, (my, mx))
    assert np.allclose(maps, np.array([0.2, 1.5, 0.0])[:, None])


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), scale=st.sampled_from([1e-12, 1.0, 1e6]))
def test_fit_tiles_reproduces_a_mix_of_the_keys(seed, scale):
    """A candidate that is a non-negative mix of the keys is fitted exactly in every tile,
    at any brightness (tiny, unit, huge): the composite is the candidate."""
    rng = np.random.default_rng(seed)
    w_, h_ = 12, 8
    keys_img = rng.random((3, w_ * h_ * 3)) * scale
    mix = np.array([0.3, 0.0, 1.7])
    images = np.vstack([keys_img, mix @ keys_img])
    weights = fit_tiles(images, [0, 1, 2], w_, h_, (3, 2))
    maps = weight_maps(weights[3], tile_axes(w_, h_, (3, 2)))
    assert np.all(np.isfinite(weights))
    assert _rel(composite(images[:3], maps), images[3]) < 1e-6
    # a key is itself
    assert np.allclose(weights[1], np.array([0, 1, 0])[:, None, None])


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), scale=st.sampled_from([1e-12, 1.0, 1e6]))
def test_fit_tiles_rgb_reproduces_a_mix_per_channel(seed, scale):
    """A candidate whose red, green and blue are different non-negative mixes of the keys'
    channels is fitted exactly per channel at any brightness; one mix for all channels (the
    grey fit) cannot reproduce it."""
    rng = np.random.default_rng(seed)
    w_, h_ = 12, 8
    keys_img = rng.random((3, w_ * h_ * 3)) * scale
    mixes = np.array([[1.2, 0.1, 0.0], [0.3, 0.5, 0.4], [0.0, 0.2, 1.6]])  # (channel, key)
    cand = np.stack([mixes[c] @ keys_img.reshape(3, -1, 3)[:, :, c] for c in range(3)], axis=1)
    images = np.vstack([keys_img, cand.reshape(1, -1)])
    weights = fit_tiles_rgb(images, [0, 1, 2], w_, h_, (3, 2))
    assert weights.shape == (4, 3, 3, 2, 3) and np.all(np.isfinite(weights))
    axes = tile_axes(w_, h_, (3, 2))
    maps = weight_maps(weights[3], axes)  # (3, K, P)
    got = composite_rgb(channel_planes(images[:3]), maps)
    assert _rel(got, images[3]) < 1e-6
    grey = weight_maps(fit_tiles(images, [0, 1, 2], w_, h_, (3, 2))[3], axes)
    assert _rel(composite(images[:3], grey), images[3]) > 1e-3


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), factor=st.integers(1, 5),
       exponent=st.integers(-30, 30))
def test_downsample_is_the_box_mean_bit_for_bit(seed, factor, exponent):
    """The direct-sun pass's box filter (:func:`povsky.bake.baker.downsample`, a quarter of
    a radiosity-off frame's CPU as a strided mean) gives the mean's float32 values exactly,
    at any brightness, with ragged edges cropped."""
    from povsky.bake.baker import downsample

    rng = np.random.default_rng(seed)
    h, w = 7 * factor + int(rng.integers(0, factor)), 5 * factor + 1
    raw = (rng.random((h, w, 3)) * 2.0 ** exponent).astype(np.float32)
    raw[rng.random((h, w)) < 0.2] = 0.0
    hh, ww = h // factor, w // factor
    want = raw[: hh * factor, : ww * factor].reshape(hh, factor, ww, factor, 3).mean(axis=(1, 3))
    got = downsample(raw, factor)
    assert got.dtype == np.float32 and got.shape == want.shape
    assert np.array_equal(got, want)


@pytest.mark.povray
@pytest.mark.timeout(240)
def test_ahead_renders_the_end_keys_and_the_escape_pass_once_in_the_pilot(day, tmp_path):
    """``ahead`` (a plan baked next): the first and last keys and the escape pass render at
    full size in the pilot's pass; the bake reuses them, and its keys are the day's without
    ahead, image for image."""
    from povsky.bake.context import existing_record
    from povsky.bake.escape import escape_lights
    from povsky.bake.keytimes import _frame_light

    ctx = prepare(SCENE, BakeOptions(size=parse_size("48x36"), quality=get_quality("draft"),
                                     out=tmp_path / "bake", quiet=True))
    kt = plan_keytimes(ctx, day["suns"], tolerance=0.015, ahead=True)
    ahead = [_frame_light(ctx.options, s) for s in kt.key_suns[[0, -1]]] + escape_lights()
    for light in ahead:
        assert existing_record(ctx, ctx.key(ctx.styled(light))) is not None, light.label
    timings = bake_keytimes(ctx, kt)
    assert timings["reused"] == len(ahead) == 4
    mine = read_record(tmp_path / "bake")["keys"]
    theirs = read_record(day["out"])["keys"]
    assert [(k["total"]["key"], k["total"]["sha256"]) for k in mine] == \
        [(k["total"]["key"], k["total"]["sha256"]) for k in theirs]
