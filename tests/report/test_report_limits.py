"""``report --frames`` beyond one frame a minute of the day is refused before anything is
planned, rendered or written (100000 frames wrote ~259 MB a minute with no estimate)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from povsky.cli import main
from povsky.errors import ParameterError
from povsky.report.options import MAX_FRAMES, ReportOptions

ROOM = Path(__file__).resolve().parents[1] / "scenes" / "basic" / "room.pov"


@pytest.mark.parametrize("frames", [MAX_FRAMES + 1, 100000, 0])
def test_too_many_frames_is_refused_naming_the_flag(tmp_path, frames):
    scene = tmp_path / "room.pov"
    shutil.copy(ROOM, scene)
    out = tmp_path / "report"
    result = CliRunner().invoke(main, ["report", str(scene), "--frames", str(frames), "--out",
                                       str(out), "--quiet"], catch_exceptions=False)
    assert result.exit_code == 2, result.output
    assert "povsky: error: --frames" in result.stderr
    assert frames == 0 or str(MAX_FRAMES) in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["room.pov"]


def test_the_library_names_the_parameter():
    with pytest.raises(ParameterError) as info:
        ReportOptions(frames=MAX_FRAMES + 1)
    assert info.value.parameter == "frames"
    assert ReportOptions(frames=MAX_FRAMES).frames == MAX_FRAMES
