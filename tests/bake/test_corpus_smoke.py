"""A smoke subset of the real-scene corpus (scripts/corpus.py, docs/corpus.md).

Six of POV-Ray's own example scenes, one per folder, go through the script's own
:func:`run_corpus` (plain POV-Ray at 16x12, then a tiny povsky bake and two opposite suns):
each must bake and respond to the sky, or be refused naming its file:line.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.povray

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "corpus.py"

#: fast (a few seconds each) and varied: one scene of each example folder
SMOKE = (
    "examples/templates/Basic_Scenes/Squared_plane_XZ_3D_near.pov",
    "examples/textures/patterns/onion.pov",
    "examples/objects/blob1b.pov",
    "examples/interior/media/galaxy.pov",
    "examples/lights/spotlite.pov",
    "examples/camera/omnimax.pov",
)


def load_corpus():
    spec = importlib.util.spec_from_file_location("povsky_corpus_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


corpus = load_corpus()


@pytest.fixture(scope="module")
def results() -> dict[str, dict] | None:
    """The smoke scenes' records (run once, two at a time); None without povray-examples."""
    if not corpus.EXAMPLES.is_dir():
        return None
    scenes = {s.name: s for s in corpus.example_scenes()}
    missing = [name for name in SMOKE if name not in scenes]
    assert not missing, f"smoke scenes missing from {corpus.EXAMPLES}: {missing}"
    records = corpus.run_corpus([scenes[name] for name in SMOKE], jobs=2)
    return {r["scene"]: r for r in records}


@pytest.mark.parametrize("name", SMOKE, ids=lambda n: n.split("/", 2)[1])
def test_smoke_scene_passes(results, name):
    if results is None:  # a failure, not a skip: the corpus is part of the test suite
        pytest.fail(corpus.INSTALL_HINT.format(corpus.EXAMPLES), pytrace=False)
    record = results[name]
    assert corpus.counted(record), f"{name}: plain POV-Ray: {record['message']}"
    assert corpus.passed(record), (f"{name}: {corpus.result_text(record)}: "
                                   f"{record['message']}")
    if record["kind"] == "responds":
        assert record["difference"] > corpus.RESPONSE_THRESHOLD
        assert record["images"][:4] == ["sky"] * 4


def test_refusal_counts_only_with_file_line():
    assert corpus.classify_povsky_error("scene.pov:12: cannot bake X") == "refused"
    assert corpus.classify_povsky_error("something went wrong") == "refused-unclear"
    assert corpus.classify_povsky_error(
        "rendering sky 1 failed: povsky's rewritten copy of the scene does not parse, though "
        "the scene itself does: scene.pov:3: Parse Error ... this is a povsky bug") == "error"


def test_relative_rms():
    import numpy as np

    a = np.ones((12, 16, 3))
    assert corpus.relative_rms(a, a) == 0.0
    assert corpus.relative_rms(a * 0, a * 0) == 0.0
    assert corpus.relative_rms(a, 2 * a) == pytest.approx(1 / 1.5)
