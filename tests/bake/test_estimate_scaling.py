"""povsky.bake.estimate: the per-image time grows with the requested pixels and quality
whatever was measured (a pilot probe, a big draft, a big final render, nothing)."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import pytest

from povsky.bake.context import BakeOptions
from povsky.bake.estimate import estimate, estimate_seconds
from povsky.pov.quality import get_quality

SKY = {"kind": "sky", "radiosity": True}


def _ctx(tmp: Path, size, quality, records=()):
    """A context with ``records`` ((size, quality, seconds[, light]) in ``images/``."""
    images = tmp / "images"
    images.mkdir(exist_ok=True)
    for old in images.glob("*.json"):
        old.unlink()
    for i, (rec_size, rec_quality, seconds, *light) in enumerate(records):
        (images / f"r{i}.json").write_text(json.dumps({
            "seconds": seconds, "size": list(rec_size),
            "quality": get_quality(rec_quality).as_dict(), "light": light[0] if light else SKY}))
    return SimpleNamespace(options=BakeOptions(size=size, quality=get_quality(quality), jobs=1),
                           image_dir=images)


MEASURED = {
    "nothing": [],
    "a 40x30 draft probe": [((40, 30), "draft", 0.7)],
    "an 80x60 final probe": [((80, 60), "final", 3.0)],
    "a big draft render": [((320, 240), "draft", 0.86)],
    "a 200x150 draft pilot": [((200, 150), "draft", 0.9)],
    "a big final render": [((320, 240), "final", 30.0)],
    "a probe and a big draft": [((40, 30), "draft", 0.7), ((320, 240), "draft", 0.86)],
    "a probe and a direct sun frame": [((40, 30), "draft", 0.7),
                                       ((640, 480), "draft", 0.2,
                                        {"kind": "sun", "radiosity": False})],
}
#: requests in increasing cost: pixels first, then quality at the same size
LADDER = [((160, 120), "draft"), ((640, 480), "draft"), ((640, 480), "medium"),
          ((640, 480), "final"), ((1280, 960), "final")]


@pytest.mark.parametrize("what", sorted(MEASURED))
def test_the_estimate_grows_with_pixels_and_quality(tmp_path, what):
    records = MEASURED[what]
    seconds = [estimate_seconds(_ctx(tmp_path, size, q, records))[0] for size, q in LADDER]
    assert all(a < b for a, b in zip(seconds, seconds[1:], strict=False)), (what, seconds)
    # 640x480 final (9x supersampled, 22.5x the draft cost per pixel) is dearer than every
    # render measured here, all at fewer pixels or a cheaper quality
    final = seconds[LADDER.index(((640, 480), "final"))]
    assert final > 3 * max((r[2] for r in records), default=1.0), (what, final)


def test_a_probe_is_not_reported_as_the_cost_of_a_big_final_image(tmp_path):
    ctx = _ctx(tmp_path, (640, 480), "final", [((40, 30), "draft", 0.7)])
    per, source = estimate_seconds(ctx)
    assert per > 50 and "measured" not in source
    plan = estimate(ctx, n_render=9, n_total=9)
    assert plan["seconds_per_image"] == pytest.approx(per, rel=1e-3)
    assert plan["cpu_seconds"] == pytest.approx(9 * per, rel=1e-3)


def test_one_big_record_still_leaves_a_rate(tmp_path):
    """The only record has at least 20000 pixels: not all of it is overhead (taken so, every
    size and quality would cost that one render's seconds)."""
    small = estimate_seconds(_ctx(tmp_path, (320, 240), "final", [((320, 240), "draft", 0.86)]))
    big = estimate_seconds(_ctx(tmp_path, (640, 480), "final", [((320, 240), "draft", 0.86)]))
    assert small[0] > 5 * 0.86 and big[0] == pytest.approx(4 * small[0], rel=0.05)


def test_a_render_at_the_requested_settings_is_used_as_measured(tmp_path):
    records = [((640, 480), "final", 120.0), ((640, 480), "final", 130.0),
               ((40, 30), "draft", 0.7)]
    per, source = estimate_seconds(_ctx(tmp_path, (640, 480), "final", records))
    assert per == 125.0 and source.startswith("measured: median of 2 renders at 640x480")


def test_the_default_model_matches_the_measured_interior(tmp_path):
    """The measured times of povsky/bake/estimate.py's default model: a 40x30 draft image
    of the interior takes 0.70 s, 320x240 draft 0.86 s on 2 cores."""
    assert estimate_seconds(_ctx(tmp_path, (40, 30), "draft"))[0] == pytest.approx(0.70, 0.02)
    assert estimate_seconds(_ctx(tmp_path, (320, 240), "draft"))[0] == pytest.approx(0.86, 0.02)
