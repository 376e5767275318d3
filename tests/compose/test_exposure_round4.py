"""Automatic exposure from what is lit, and fixed EVs that do what they say.

* A frame that is mostly black (a groundless scene: an object on black, 75 % of the pixels
  0) exposes its lit part to mid tones, not to a white blob: the statistic is taken over the
  pixels above :data:`povsky.compose.tonemap.LIT_FRACTION` of the lit part's bright end.
* A fixed ``--exposure EV`` is the multiplier ``2**EV`` on the linear composite: one EV more
  doubles every linear value (before clipping), two EVs give two different images; a fixed
  EV that whites out the lit part says so (``clipped`` in the still's summary).
* A real tiny groundless scene (``tests/scenes/groundless/spire.pov``: a gold spire on black,
  no plane) through bake and still at 48x36 is not burnt out.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from povsky.compose.compositor import (
    LUMA,
    exposure_scales,
    frame_statistic,
    luminance_statistic,
    render_uint8,
)
from povsky.compose.tonemap import ToneMapper, lit_mask

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "groundless" / "spire.pov"
PLACE = {"date": "2026-06-21", "lat": 40.0, "lon": -75.19, "tz": "America/New_York"}


def _mostly_black(lit_value: float, black_share: float = 0.75, n: int = 4096,
                  seed: int = 0) -> np.ndarray:
    """Luminances (1, n): ``black_share`` exact zeros, the rest ``lit_value`` times a texture
    in [0.5, 2] (a lit object of known luminance)."""
    rng = np.random.default_rng(seed)
    y = np.zeros(n)
    k = int(round(n * (1 - black_share)))
    y[:k] = lit_value * rng.uniform(0.5, 2.0, k)
    rng.shuffle(y)
    return y[None, :]


@pytest.mark.parametrize("stat", ["logavg", "mean", "p99"])
@pytest.mark.parametrize("lit_value", [1e-3, 1.0, 30.0])
def test_a_mostly_black_frame_exposes_its_lit_part_to_mid_tones(stat, lit_value):
    y = _mostly_black(lit_value)
    scale = exposure_scales(np.ones((1, 1)), y.astype(np.float32), "frame", "aces", 0.0,
                            stat)[0]
    lit = y[y > 0] * scale
    codes = ToneMapper("aces")(lit.astype(np.float32))
    assert np.mean(codes == 255) < 0.05  # not a white blob
    if stat != "p99":  # p99 puts the lit part's top at display 0.9 by design
        assert 60 <= np.median(codes) <= 200  # mid tones
    # the same lit part with no black around it exposes the same way
    alone = exposure_scales(np.ones((1, 1)), y[y > 0][None, :].astype(np.float32), "frame",
                            "aces", 0.0, stat)[0]
    assert scale == pytest.approx(alone, rel=1e-6)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(black=st.floats(0.0, 0.97), lit=st.floats(1e-4, 1e4), noise=st.booleans())
def test_black_pixels_do_not_move_the_statistic(black, lit, noise):
    """The statistic of a frame is that of its lit pixels whatever share of (near) black is
    around them, (near) black being below 1e-4 of the lit part's bright end."""
    y = _mostly_black(lit, black, n=2000)
    alone = y[y > 0][None, :]
    if noise:  # the composite's noise around black: tiny values of both signs
        rng = np.random.default_rng(1)
        y = np.where(y > 0, y, lit * 1e-6 * rng.standard_normal(y.shape))
    for stat in ("logavg", "mean", "p50", "p99"):
        assert luminance_statistic(y, stat)[0] == pytest.approx(
            luminance_statistic(alone, stat)[0], rel=1e-5)


def test_normal_frames_keep_their_statistic():
    """A frame with no (near) black keeps the statistic of all its pixels (the old one)."""
    rng = np.random.default_rng(3)
    y = rng.lognormal(0.0, 1.0, (4, 5000))  # 99 % of it within 9 EV
    assert lit_mask(y).all()
    logavg = np.exp(np.log(y + 1e-4 * y.max(axis=1, keepdims=True)).mean(axis=1))
    np.testing.assert_allclose(luminance_statistic(y, "logavg"), logavg, rtol=1e-6)
    np.testing.assert_allclose(luminance_statistic(y, "mean"), y.mean(axis=1), rtol=1e-6)
    np.testing.assert_allclose(luminance_statistic(y, "p99"), np.percentile(y, 99, axis=1),
                               rtol=1e-6)
    assert np.all(luminance_statistic(np.zeros((2, 10)), "logavg") == 0)


def test_day_exposure_is_still_one_for_all_frames():
    """A video's frames share one exposure, set by its brightest frame's lit part."""
    y = np.concatenate([_mostly_black(v, seed=i) for i, v in enumerate([0.2, 1.0, 0.5])])
    w = np.eye(3)
    scales = exposure_scales(w, y.astype(np.float32), "day", "aces", 0.0, "logavg")
    assert np.all(scales == scales[0])
    assert scales[0] == pytest.approx(0.18 / frame_statistic(w, y, "logavg").max())
    assert scales[0] == pytest.approx(0.18 / luminance_statistic(y[1:2][y[1:2] > 0][None, :],
                                                                 "logavg")[0], rel=1e-6)


def _one_image(H: int = 6, W: int = 8):
    """A basis of one image: a ramp of grey values from 0.001 to 0.2 (linear)."""
    v = np.geomspace(1e-3, 0.2, H * W).astype(np.float32)
    return np.repeat(v, 3)[None, :], H, W


@pytest.mark.parametrize("ev", [-3.0, 0.0, 2.5, 8.0, 16.0])
def test_one_ev_more_doubles_the_linear_value(ev):
    w = np.ones((1, 1))
    lo, hi = exposure_scales(w, None, ev)[0], exposure_scales(w, None, ev + 1)[0]
    assert hi == pytest.approx(2 * lo)
    assert exposure_scales(w, None, str(ev))[0] == lo  # the command line's string
    assert lo == pytest.approx(2.0 ** ev)


def test_two_exposures_give_two_images():
    basis, H, W = _one_image()
    w = np.ones((1, 1), dtype=np.float32)
    frames = {}
    for ev in (-1.0, 0.0, 1.0, 2.0):
        scale = exposure_scales(w, None, ev)
        frame, st_ = next(render_uint8(basis, w, H, W, scale, "linear"))
        frames[ev] = frame.copy()
        assert st_.exposure == pytest.approx(2.0 ** ev)
    for a in frames:
        for b in frames:
            if a < b:
                assert not np.array_equal(frames[a], frames[b])
                assert np.all(frames[a] <= frames[b])
    # linear curve: below white, one EV more is twice the display-linear value
    lin = {ev: (f.reshape(-1, 3)[:, 1].astype(float) / 255.0) for ev, f in frames.items()}
    dec = {ev: np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)
           for ev, v in lin.items()}
    ok = (dec[1.0] < 0.9) & (dec[0.0] > 0.05)
    assert ok.sum() > 10
    np.testing.assert_allclose(dec[1.0][ok], 2 * dec[0.0][ok], rtol=0.05)


def _lit_white_share(path: Path) -> tuple[float, float]:
    a = np.asarray(Image.open(path).convert("RGB")).astype(float)
    lit = a.max(axis=2) > 0
    return float(lit.mean()), float((a[lit].max(axis=1) >= 255).mean())


@pytest.fixture(scope="module")
def groundless(tmp_path_factory):
    """One tiny bake of the groundless scene for its noon."""
    from povsky import api

    root = tmp_path_factory.mktemp("groundless")
    scene = root / "spire.pov"
    shutil.copy(SCENE, scene)
    api.bake(scene, size="48x36", start="12:00", end="12:00", basis="steerable", **PLACE)
    return root / "spire.povsky"


@pytest.mark.povray
@pytest.mark.timeout(240)
def test_groundless_scene_still_is_not_burnt_out(groundless, tmp_path):
    from povsky import api

    info = api.still(groundless, time="12:00", output=tmp_path / "auto.png", **PLACE)
    lit, white = _lit_white_share(tmp_path / "auto.png")
    assert 0.1 < lit < 0.5  # an object on black (the class: a groundless scene)
    assert white < 0.05
    assert info["clipped"] < 0.05
    # fixed EVs: different images, and one that whites out the lit part says so
    outs = {}
    for ev in (-6, -4, 8, 16):
        got = api.still(groundless, time="12:00", output=tmp_path / f"ev{ev}.png",
                        exposure=ev, **PLACE)
        outs[ev] = np.asarray(Image.open(tmp_path / f"ev{ev}.png"))
        assert got["exposure"] == pytest.approx(2.0 ** ev)
    assert not np.array_equal(outs[-6], outs[-4])
    assert outs[-4].astype(int).sum() > outs[-6].astype(int).sum()
    assert got["clipped"] > 0.5  # EV 16: white, and reported


def test_lit_mask_of_luminance_rows():
    y = np.array([[0.0, 0.0, 1e-5, 1.0, 2.0], [0.0] * 5])
    assert lit_mask(y).tolist() == [[False, False, False, True, True], [False] * 5]
    assert LUMA.shape == (3,)


@pytest.mark.povray
@pytest.mark.timeout(240)
def test_a_fixed_ev_that_whites_out_says_so(groundless, tmp_path):
    """A still and a video at a fixed EV that whites out the lit part warn, with the
    automatic EV; at the automatic exposure or a fitting EV nothing is said."""
    from povsky import api

    def warnings_of(call, **kw) -> list[str]:
        said: list[str] = []
        call(groundless, progress=lambda e: said.append(e.message) if e.kind == "warning"
             else None, **kw)
        return said

    day = {**PLACE, "start": "12:00", "end": "12:00"}
    for ev in (8, 30):
        (text,) = warnings_of(api.still, time="12:00", output=tmp_path / "s.png",
                              exposure=ev, **PLACE)
        assert f"--exposure {ev}" in text and "white" in text and "EV -5" in text
        (text,) = warnings_of(api.animate, output=tmp_path / "d.mp4", exposure=ev,
                              plot=False, **day)
        assert f"--exposure {ev}" in text and "auto-day" in text and "EV -5" in text
    assert warnings_of(api.still, time="12:00", output=tmp_path / "a.png", **PLACE) == []
    assert warnings_of(api.animate, output=tmp_path / "a.mp4", exposure=-6, plot=False,
                       **day) == []
