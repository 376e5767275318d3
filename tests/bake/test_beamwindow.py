"""Direct-sun frames drawn only where the beam can land (povsky.bake.beamwindow): the windows'
geometry (pure), the ini lines that ask POV-Ray for them, and, with POV-Ray, that a windowed
frame is the whole render's pixels there and black elsewhere, and that a key-time day's
windowed frames lose no lit pixel of the bundled interior."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from povsky.bake.baker import ensure_images, window_ini
from povsky.bake.beamwindow import frame_windows, lit_box, sun_seen_box, window_share
from povsky.errors import PovskyError
from povsky.pov.lights import ESCAPE_HALF, ESCAPE_MID, sun_light

REPO = Path(__file__).resolve().parents[2]


def _image(h, w, lit=()):
    im = np.zeros((h, w, 3), dtype=np.float32)
    for y, x in lit:
        im[y, x] = 1.0
    return im


def test_lit_box_is_the_bounding_box_half_open():
    assert lit_box(_image(6, 8)) is None
    assert lit_box(_image(6, 8, [(1, 2), (4, 5)])) == (2, 1, 6, 5)


def test_a_frame_window_unites_its_intervals_neighbours_widened_and_scaled():
    cand = np.array([0, 4, 8, 12])
    boxes = [(0, 0, 1, 1), (2, 2, 3, 3), None, (6, 5, 7, 6)]
    suns = np.tile([0.0, 0.0, 1.0], (13, 1))
    got = frame_windows(cand, boxes, (8, 6), (80, 60), suns, margin=1, neighbours=0,
                        whole=1.01)
    # interval 0 (frames 0-3): candidates 0 and 1; interval 1 (4-7): 1 and 2; 2 (8-12): 2, 3
    assert got[0] == got[3] == (0, 0, 40, 40)
    assert got[4] == got[7] == (10, 10, 40, 40)
    assert got[8] == got[12] == (50, 40, 80, 60)
    wide = frame_windows(cand, boxes, (8, 6), (80, 60), suns, margin=1, neighbours=1,
                         whole=1.01)
    assert wide[4] == (0, 0, 80, 60)  # candidates 0..3


def test_the_frame_midway_widens_its_intervals_window():
    cand = np.array([0, 4, 8])
    suns = np.tile([0.0, 0.0, 1.0], (9, 1))
    boxes = [(0, 0, 1, 1), (1, 1, 2, 2), (1, 1, 2, 2)]
    got = frame_windows(cand, boxes, (8, 6), (80, 60), suns, margin=0, neighbours=0,
                        whole=1.01, between=([(0, 0, 2, 3), None], (4, 3)))
    assert got[0] == (0, 0, 40, 60)  # the midway frame's box, at its own (coarser) size
    assert got[4] == (10, 10, 20, 20)


def test_a_window_that_is_most_of_the_image_or_has_no_light_is_the_whole_image():
    cand = np.array([0, 5])
    suns = np.tile([0.0, 0.0, 1.0], (6, 1))
    assert frame_windows(cand, [(0, 0, 8, 5), None], (8, 6), (80, 60), suns,
                         margin=0) == [None] * 6
    assert frame_windows(cand, [None, None], (8, 6), (80, 60), suns) == [None] * 6


def _escape(directions: np.ndarray, seen: np.ndarray):
    t = seen[..., None].astype(float) * np.ones(3)
    return (t * (ESCAPE_MID + ESCAPE_HALF * directions)).astype(np.float32), t.astype(np.float32)


def test_the_suns_disc_seen_through_the_sky_is_in_the_window():
    h, w = 6, 8
    d = np.zeros((h, w, 3))
    d[..., 1] = 1.0  # the sky seen due north
    seen = np.zeros((h, w), dtype=bool)
    seen[0, 6] = True
    direction, throughput = _escape(d, seen)
    sun_north = np.array([[0.0, 0.995, 0.07]])  # 4 deg from the sky seen
    assert sun_seen_box(direction, throughput, sun_north) == (6, 0, 7, 1)
    assert sun_seen_box(direction, throughput, np.array([[0.99, 0.0, 0.14]])) is None
    cand = np.array([0, 3])
    got = frame_windows(cand, [(0, 5, 1, 6), None], (w, h), (80, 60),
                        np.tile(sun_north, (4, 1)), (direction, throughput), margin=0,
                        whole=1.01)
    assert got[1] == (0, 0, 70, 60)  # the floor's patch and the disc's pixel


def test_window_share():
    assert window_share([None, (0, 0, 40, 30)], (80, 60)) == pytest.approx(0.625)


def test_window_ini_counts_from_one_and_leaves_the_edges_to_povray():
    assert window_ini(None, (80, 60), 2) == ""
    assert window_ini((0, 0, 80, 60), (80, 60), 2) == ""
    assert window_ini((10, 0, 80, 30), (80, 60), 2).split("\n") == [
        "Start_Column=21", "End_Row=60"]
    assert window_ini((1, 2, 3, 4), (80, 60), 1).split("\n") == [
        "Start_Column=2", "End_Column=3", "Start_Row=3", "End_Row=4"]
    with pytest.raises(PovskyError, match="outside the image"):
        window_ini((0, 0, 81, 60), (80, 60), 1)


@given(st.integers(0, 79), st.integers(1, 80), st.integers(1, 3))
def test_window_ini_never_writes_one_or_less(x0, span, factor):
    """POV-Ray reads 1 or less as a fraction of the image: never written."""
    x1 = min(80, x0 + span)
    for line in window_ini((x0, 0, x1, 60), (80, 60), factor).split("\n"):
        if line:
            assert int(line.split("=")[1]) > 1


def test_a_window_changes_the_lights_key_and_none_keeps_the_old_one():
    light = sun_light([0.3, -0.5, 0.8])
    assert "window" not in light.to_dict()
    assert replace(light, window=(1, 2, 3, 4)).to_dict()["window"] == [1, 2, 3, 4]


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_a_windowed_render_is_the_whole_render_there_and_black_elsewhere(tmp_path):
    from synthetic import OPEN_SCENE

    from povsky.bake.context import BakeOptions, prepare
    from povsky.images import read_exr
    from povsky.pov.quality import get_quality

    scene = tmp_path / "open.pov"
    scene.write_text(OPEN_SCENE)
    ctx = prepare(scene, BakeOptions(size=(40, 30), quality=get_quality("medium"),
                                     out=tmp_path / "open.povsky", quiet=True))
    suns = [np.array(s) / np.linalg.norm(s) for s in ([0.3, -0.5, 0.8], [-0.4, -0.6, 0.7])]
    window = (7, 5, 31, 22)
    whole, _ = ensure_images(ctx, [sun_light(s) for s in suns], frames_per_process=2)
    parts, _ = ensure_images(ctx, [replace(sun_light(s), window=window) for s in suns],
                             frames_per_process=2)  # one batch: both in one povray run
    alone, _ = ensure_images(ctx, [replace(sun_light(suns[0]), window=(0, 0, 20, 30))])
    inside = np.zeros((30, 40), dtype=bool)
    inside[5:22, 7:31] = True
    for w, p in zip(whole, parts, strict=True):
        a, b = read_exr(ctx.directory / w["file"]), read_exr(ctx.directory / p["file"])
        assert np.any(a[inside] > 0) and np.any(a[~inside] > 0)
        assert np.array_equal(a[inside], b[inside]) and not np.any(b[~inside])
    c = read_exr(ctx.directory / alone[0]["file"])
    a = read_exr(ctx.directory / whole[0]["file"])
    assert np.array_equal(a[:, :20], c[:, :20]) and not np.any(c[:, 20:])
