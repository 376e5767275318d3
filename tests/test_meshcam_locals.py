"""A main file's ``#local`` outside macros survives povsky's rewrite (the driver includes the
copy, where ``#local`` would mean something else): POV-Ray's meshcam_persp_demo.pov idiom."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from povsky.bake.context import BakeOptions
from povsky.bake.execute import bake
from povsky.images import read_exr
from povsky.pov.quality import get_quality
from povsky.pov.tokenizer import tokenize
from povsky.pov.toplocals import main_file_locals

SCENE = Path(__file__).resolve().parent / "scenes" / "meshcam_locals" / "locals.pov"


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_main_file_local_counter_bakes(tmp_path: Path) -> None:
    options = BakeOptions(size=(16, 12), quality=get_quality("draft"), order=1,
                          out=tmp_path / "bake", quiet=True)
    result = bake(SCENE, options)
    kinds = [image["kind"] for image in result.manifest["images"]]
    assert "overcast" in kinds
    for image in result.manifest["images"]:
        assert read_exr(result.directory / image["file"]).shape == (12, 16, 3)


def test_only_main_file_locals_outside_macros_are_found() -> None:
    tokens = tokenize(SCENE.read_bytes(), SCENE)
    lines = [tok.line for tok in main_file_locals(tokens)]
    text = SCENE.read_text().splitlines()
    assert lines == [n for n, row in enumerate(text, 1)
                     if row.lstrip().startswith("#local") and n > 14]


_SECTION = st.sampled_from(["if (1)", "ifdef (x)", "while (0)", "for (j, 0, 1)", "switch (1)"])


@given(st.lists(st.tuples(st.booleans(), _SECTION), max_size=6))
def test_a_local_inside_any_nesting_of_a_macro_is_kept(nesting: list[tuple[bool, str]]) -> None:
    opens = "".join(("#macro M()\n" if macro else f"#{section}\n") for macro, section in nesting)
    ends = "#end\n" * len(nesting)
    source = f"{opens}#local a = 1;\n{ends}#local b = 2;\n"
    found = main_file_locals(tokenize(source, "t.pov"))
    inside_macro = any(macro for macro, _ in nesting)
    assert [tok.line for tok in found] == ([] if inside_macro else [len(nesting) + 1]) + [
        2 * len(nesting) + 2]
