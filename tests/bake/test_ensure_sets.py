"""Several image sets in one pass over the job slots (:func:`povsky.bake.baker.ensure_sets`):
the same images, bit for bit, as one :func:`~povsky.bake.baker.ensure_images` call per set,
each set's records in its own order, and a re-run renders nothing."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from synthetic import OPEN_SCENE

from povsky.bake.baker import ImageSet, ensure_images, ensure_sets
from povsky.bake.context import BakeOptions, prepare
from povsky.bake.escape import escape_lights
from povsky.pov.lights import overcast_light, sun_light
from povsky.pov.quality import get_quality

pytestmark = [pytest.mark.povray, pytest.mark.timeout(300)]

SUNS = np.array([[0.3, -0.5, 0.81], [0.6, -0.2, 0.77], [-0.4, -0.6, 0.69]])


def _sets(ctx) -> list[ImageSet]:
    return [ImageSet(ctx, [overcast_light()], 4),
            ImageSet(ctx, [sun_light(s / np.linalg.norm(s), kind="sun") for s in SUNS], 24),
            ImageSet(ctx, escape_lights(), 2)]


def _ctx(tmp_path: Path, name: str):
    scene = tmp_path / "open.pov"
    if not scene.exists():
        scene.write_text(OPEN_SCENE)
    return prepare(scene, BakeOptions(size=(32, 24), quality=get_quality("draft"),
                                      out=tmp_path / name, quiet=True))


def test_one_pass_renders_what_one_call_per_set_renders(tmp_path):
    together = _ctx(tmp_path, "together.povsky")
    apart = _ctx(tmp_path, "apart.povsky")
    done = ensure_sets(_sets(together))
    alone = [ensure_images(apart, s.lights, frames_per_process=s.frames_per_process)
             for s in _sets(apart)]
    assert [len(records) for records, _ in done] == [1, 3, 2]
    for (records, timings), (own, _) in zip(done, alone, strict=True):
        assert [r["pixel_sha256"] for r in records] == [r["pixel_sha256"] for r in own]
        assert [r["light"] for r in records] == [r["light"] for r in own]
        assert timings["rendered"] == len(records) and timings["reused"] == 0
        assert timings["slot_seconds"] > 0
        for r in records:
            assert (together.directory / r["file"]).is_file()
            assert json.loads(together.record_path(r["key"]).read_text())["key"] == r["key"]
    # one pass: every set's wall is the pass's
    assert len({t["wall_seconds"] for _, t in done}) == 1
    again = ensure_sets(_sets(together))
    assert all(t["rendered"] == 0 for _, t in again)
    assert [[r["key"] for r in rec] for rec, _ in again] == \
        [[r["key"] for r in rec] for rec, _ in done]


def test_an_empty_set_and_no_sets(tmp_path):
    ctx = _ctx(tmp_path, "empty.povsky")
    assert ensure_sets([]) == []
    ((records, timings),) = ensure_sets([ImageSet(ctx, [])])
    assert records == [] and timings["rendered"] == 0


def test_an_image_two_sets_ask_for_renders_once(tmp_path):
    ctx = _ctx(tmp_path, "shared.povsky")
    light = sun_light(SUNS[0] / np.linalg.norm(SUNS[0]), kind="sun")
    (a, ta), (b, tb) = ensure_sets([ImageSet(ctx, [light]), ImageSet(ctx, [light], 2)])
    assert a == b and ta["rendered"] + tb["rendered"] == 1
