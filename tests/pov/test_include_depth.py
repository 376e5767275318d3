"""A chain of nested ``#include`` files deeper than POV-Ray takes (31; the 32nd is POV-Ray's
"Too many nested include files") is one line naming file:line, never a RecursionError; a
chain POV-Ray takes is followed to its end."""

from __future__ import annotations

from pathlib import Path

import pytest

from povsky.errors import PovskyError
from povsky.pov.scene import MAX_INCLUDE_DEPTH, analyze


def _chain(folder: Path, n: int, guard: str = "") -> Path:
    for i in range(1, n + 1):
        (folder / f"f{i}.inc").write_text(f'{guard}#include "f{i + 1}.inc"\n'
                                          + ("#end\n" if guard else ""))
    (folder / f"f{n + 1}.inc").write_text("light_source { <1, 5, -3> rgb 1 }\n")
    scene = folder / "scene.pov"
    scene.write_text('camera { location <0, 1, -3> look_at 0 }\n#include "f1.inc"\n'
                     "sphere { 0, 1 pigment { rgb 1 } }\n")
    return scene


def test_the_deepest_chain_povray_takes_is_followed(tmp_path):
    analysis = analyze(_chain(tmp_path, MAX_INCLUDE_DEPTH - 1))
    assert len([i for i in analysis.includes if i.status == "local"]) == MAX_INCLUDE_DEPTH
    assert any(f.kind == "light_source" for f in analysis.findings)


@pytest.mark.parametrize("n", [MAX_INCLUDE_DEPTH, 400])
def test_a_deeper_chain_is_one_line_naming_file_and_line(tmp_path, n):
    with pytest.raises(PovskyError, match=rf"f{MAX_INCLUDE_DEPTH}\.inc:1: #include "
                                          rf"\"f{MAX_INCLUDE_DEPTH + 1}\.inc\" is the "
                                          rf"{MAX_INCLUDE_DEPTH + 1}th nested include file"):
        analyze(_chain(tmp_path, n))


def test_a_guarded_deep_include_is_warned_about_not_followed(tmp_path):
    analysis = analyze(_chain(tmp_path, 40, guard="#if (1)\n"))
    assert any("nested include file" in w and "does not follow" in w
               for w in analysis.warnings)
