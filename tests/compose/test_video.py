"""MP4 writing (decoded back), the clock label, and the still/animate library API."""

from __future__ import annotations

import datetime as dt
import json

import imageio.v2 as iio
import numpy as np
import pytest
from synthetic import make_bake

from povsky.bake.bakedir import load_bake
from povsky.compose.label import ClockLabel, label_text
from povsky.compose.outputs import animate, still
from povsky.compose.video import VideoWriter, even_size
from povsky.daylight.timeline import build_timeline
from povsky.errors import PovskyError
from povsky.images import read_exr, read_exr_header


def _frames(n, h, w):
    yy, xx = np.mgrid[0:h, 0:w]
    return [np.stack([(xx * 4 + 9 * i) % 256, (yy * 4) % 256, np.full_like(xx, 128)],
                     axis=-1).astype(np.uint8) for i in range(n)]


def _decode(path):
    with iio.get_reader(path, "ffmpeg") as r:
        return [np.asarray(f) for f in r]


def test_video_decodes_with_expected_count_and_size(tmp_path):
    out = tmp_path / "a.mp4"
    frames = _frames(12, 48, 64)
    with VideoWriter(out, 64, 48, fps=12) as vw:
        for f in frames:
            vw.write(f)
        assert not out.exists()  # only the temp file until closed
    assert vw.size_note is None
    back = _decode(out)
    assert len(back) == 12 and back[0].shape == (48, 64, 3)
    assert np.abs(back[5].astype(int) - frames[5]).mean() < 8  # it is the same picture
    assert [p.name for p in tmp_path.iterdir()] == ["a.mp4"]


def test_odd_sizes_are_padded(tmp_path):
    assert even_size(65, 49) == (66, 50) and even_size(64, 48) == (64, 48)
    out = tmp_path / "odd.mp4"
    with VideoWriter(out, 65, 49, fps=10) as vw:
        for f in _frames(3, 49, 65):
            vw.write(f)
    assert "padded to 66x50" in vw.size_note
    back = _decode(out)
    assert len(back) == 3 and back[0].shape == (50, 66, 3)


def test_failed_video_leaves_nothing(tmp_path):
    out = tmp_path / "b.mp4"
    with pytest.raises(RuntimeError), VideoWriter(out, 32, 32) as vw:
        vw.write(_frames(1, 32, 32)[0])
        raise RuntimeError("compositor died")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError), VideoWriter(out, 32, 32) as vw:
        vw.write(np.zeros((16, 16, 3), np.uint8))
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(PovskyError, match="ffmpeg failed"), \
            VideoWriter(out, 32, 32, preset="bogus") as vw:  # the encoder refuses to start
        for _ in range(30):
            vw.write(np.zeros((32, 32, 3), np.uint8))
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(PovskyError, match="does not exist"):
        VideoWriter(tmp_path / "no" / "c.mp4", 32, 32).open()
    with pytest.raises(PovskyError, match="fps"):
        VideoWriter(out, 32, 32, fps=0)
    with pytest.raises(PovskyError, match=".mp4"):
        VideoWriter(tmp_path / "c.avi", 32, 32)


@pytest.mark.parametrize("h,w", [(240, 320), (480, 640)])
def test_label_is_drawn_readably_and_cached(h, w):
    label = ClockLabel(h, w)
    assert label.size >= 14  # ~15 px at 240 lines
    t = dt.datetime(2026, 6, 21, 7, 45, tzinfo=dt.timezone(dt.timedelta(hours=-4)))
    text = label_text(t, show_date=True, place="Philadelphia")
    assert text.startswith("07:45 UTC-04:00") and "2026-06-21" in text
    frame = np.full((h, w, 3), 100, np.uint8)
    label.draw(frame, text)
    changed = np.any(frame != 100, axis=2)
    ys, xs = np.nonzero(changed)
    assert ys.min() > h // 2 and xs.min() < w // 4  # bottom-left
    assert frame.max() >= 240 and frame.min() <= 50  # white text on a darkened box
    assert ys.max() - ys.min() >= 14
    assert xs.max() < w  # fits (shrunk if needed)
    label.draw(np.zeros((h, w, 3), np.uint8), text)
    assert len(label._cache) == 1


def _fake_bake(tmp_path, width=40, height=30):
    bdir, _ = make_bake(tmp_path, width=width, height=height, n_sky=4, lamps=True,
                        overcast=True)
    bake = load_bake(bdir)
    k = bake.n_images

    def weights(suns, b, lamps_gain=1.0):
        suns = np.atleast_2d(suns)
        w = np.zeros((len(suns), k))
        w[:, :4] = 0.2 * np.maximum(suns[:, 2:3], 0) * np.asarray(b).reshape(-1, 1)
        w[:, 4] = 0.1
        w[:, 5] = lamps_gain * 0.05
        return w

    bake.weights = weights
    return bake


def test_animate_writes_video_pngs_and_summary(tmp_path, capsys):
    bake = _fake_bake(tmp_path / "bake")
    tl = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York", step_minutes=60,
                        place="Philadelphia")
    out = tmp_path / "day.mp4"
    s = animate(bake, tl, out, fps=8, frames_dir=tmp_path / "frames",
                show_date=True)
    assert s["frames"] == len(tl) == 15
    assert s["fps_rendered"] > 0 and "frames/s" in s["line"]
    assert capsys.readouterr().out == ""  # the library prints nothing
    assert s["exposure_min"] == s["exposure_max"]  # one exposure for the day
    back = _decode(out)
    assert len(back) == 15 and back[0].shape == (30, 40, 3)
    pngs = sorted((tmp_path / "frames").glob("frame_*.png"))
    assert len(pngs) == 15 and pngs[0].name == "frame_00001.png"
    # brightness follows the sun: noon brighter than the first frame
    first, noon = read_exr(pngs[0]).mean(), read_exr(pngs[7]).mean()
    assert noon > first
    s2 = animate(bake, tl, tmp_path / "frame.mp4", exposure="frame", tonemap="linear",
                 label=False)
    assert s2["exposure_min"] < s2["exposure_max"]
    with pytest.raises(PovskyError, match=".mp4"):
        animate(bake, tl, tmp_path / "x.gif")


def test_still_png_and_exr(tmp_path):
    bake = _fake_bake(tmp_path / "bake", width=20, height=10)
    tl = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York", start="12:00",
                        end="12:00", cloudiness=0.5)
    info = still(bake, tl.frame(0), out_path=tmp_path / "s.png", label=True, place="Philly")
    assert info["b"] == 0.5 and info["time"].startswith("2026-06-21T12:00:00-04:00")
    png = read_exr(tmp_path / "s.png")
    assert png.shape == (10, 20, 3)
    info = still(bake, tl.frame(0), out_path=tmp_path / "s.exr", place="Philly")
    img = read_exr(tmp_path / "s.exr")
    ref = (np.asarray(info["weights"], np.float32) @ bake.load_basis()).reshape(10, 20, 3)
    assert np.allclose(img, ref, rtol=2e-3, atol=1e-4)  # linear, half float
    meta = read_exr_header(tmp_path / "s.exr").metadata
    assert meta["povsky:time"] == info["time"] and meta["povsky:place"] == "Philly"
    assert json.loads(meta["povsky:weights"]) == pytest.approx(info["weights"])
    assert float(meta["povsky:elevation"]) == pytest.approx(tl.elevation[0], abs=1e-6)
    v = np.array([0.0, -0.5, 0.8])
    info = still(bake, v, 1.0, out_path=tmp_path / "v.png", exposure=0.0)
    assert info["exposure"] == 1.0
    with pytest.raises(PovskyError, match=".png or .exr"):
        still(bake, v, out_path=tmp_path / "v.jpg")
    with pytest.raises(PovskyError, match=r"\[0, 1\]"):
        still(bake, v, 2.0, out_path=tmp_path / "v.png")
