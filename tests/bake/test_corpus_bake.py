"""Every corpus scene either bakes (real povray, tiny) or fails with a clear message."""

from __future__ import annotations

from pathlib import Path

import pytest

from povsky.bake.context import BakeOptions
from povsky.bake.execute import bake
from povsky.errors import PovskyError
from povsky.images import read_exr
from povsky.pov.quality import get_quality

pytestmark = pytest.mark.povray

CORPUS = Path(__file__).resolve().parents[1] / "scenes"
EXTRA_PATHS = {"ext/scene.pov": (CORPUS / "lib",)}
BAKES = sorted(p for p in CORPUS.rglob("*.pov")
               if "fail" not in p.parts and p.parent.name not in ("lib", "shared")
               and not p.name.startswith("_") and p.parent != CORPUS)
FAILS = sorted((CORPUS / "fail").glob("*.pov"))


def options(tmp: Path, scene: Path) -> BakeOptions:
    rel = scene.relative_to(CORPUS).as_posix()
    return BakeOptions(size=(16, 12), quality=get_quality("draft"), order=1,
                       out=tmp / "bake", quiet=True, library_paths=EXTRA_PATHS.get(rel, ()))


@pytest.mark.parametrize("scene", BAKES, ids=lambda p: p.relative_to(CORPUS).as_posix())
def test_corpus_scene_bakes(tmp_path, scene):
    result = bake(scene, options(tmp_path, scene))
    kinds = [image["kind"] for image in result.manifest["images"]]
    assert kinds[:4] == ["sky"] * 4 and "overcast" in kinds
    for image in result.manifest["images"]:
        assert read_exr(result.directory / image["file"]).shape == (12, 16, 3)


@pytest.mark.parametrize("scene", FAILS, ids=lambda p: p.name)
def test_broken_corpus_scene_fails_clearly(tmp_path, scene):
    with pytest.raises(PovskyError) as info:
        bake(scene, options(tmp_path, scene))
    assert scene.name in str(info.value)
