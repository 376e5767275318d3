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


def _long_set(tmp_path: Path, name: str) -> ImageSet:
    """One radiosity render (the clear sky and sun) at 256x192 ``medium``: seconds, where
    the 32x24 radiosity-off frames of the other sets take POV-Ray's start-up."""
    from povsky.bake.direct import direct_sky_light

    ctx = prepare(tmp_path / "open.pov", BakeOptions(size=(256, 192), quality=get_quality(
        "medium"), out=tmp_path / name, quiet=True))
    return ImageSet(ctx, [direct_sky_light(ctx.options, "clear", (200.0, 40.0), 1.0,
                                           with_sun=True)], 1)


def test_early_sets_are_handed_over_while_the_first_set_still_renders(tmp_path):
    """``early=(1, ready)``: ``ready`` gets the later sets' records as soon as those are
    stored, while the first set's long run goes on; the pass still returns everything."""
    from povsky.bake.context import existing_record

    ctx = _ctx(tmp_path, "early.povsky")
    long_set = _long_set(tmp_path, "early.povsky")
    handed = []

    def ready(done):
        light = long_set.ctx.styled(long_set.lights[0])
        handed.append((done, existing_record(long_set.ctx, long_set.ctx.key(light))))

    suns = [sun_light(s / np.linalg.norm(s), kind="sun") for s in SUNS]
    done = ensure_sets([long_set, ImageSet(ctx, suns, 24)], early=(1, ready))
    assert len(handed) == 1
    (records, _), = handed[0][0]
    assert handed[0][1] is None, "ready came after the first set had finished"
    assert [r["key"] for r in records] == [r["key"] for r in done[1][0]]
    assert len(done[0][0]) == 1


def test_an_error_in_ready_ends_the_pass(tmp_path):
    ctx = _ctx(tmp_path, "early-error.povsky")
    long_set = _long_set(tmp_path, "early-error.povsky")

    def ready(done):
        raise RuntimeError("the fit failed")

    with pytest.raises(RuntimeError, match="the fit failed"):
        ensure_sets([long_set, ImageSet(ctx, escape_lights()[:1], 1)], early=(1, ready))
    # the long run was stopped, not left behind: none of its frames was stored
    from povsky.bake.context import existing_record

    lctx = long_set.ctx
    assert all(existing_record(lctx, lctx.key(lctx.styled(light))) is None
               for light in long_set.lights)
