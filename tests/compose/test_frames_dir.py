"""``animate --frames-dir`` into a folder that holds a longer earlier run: its stale frames
are removed (only povsky's own numbered names, in the format written) and the run says so."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner
from synthetic import make_bake

from povsky.cli import main
from povsky.compose.framefiles import stale_frames

PLACE = ["--date", "2026-06-21", "--lat", "39.95", "--lon", "-75.19", "--tz", "America/New_York"]


def _animate(bake: Path, frames: Path, out: Path, end: str):
    return CliRunner().invoke(main, ["animate", str(bake), *PLACE, "--start", "10:00", "--end",
                                     end, "--step", "30", "--no-sun", "--no-plot", "--quiet",
                                     "--frames-dir", str(frames), "-o", str(out)],
                              catch_exceptions=False)


def test_a_shorter_run_leaves_no_stale_frames(tmp_path: Path):
    bake, _ = make_bake(tmp_path)
    frames = tmp_path / "frames"
    long = _animate(bake, frames, tmp_path / "long.mp4", "15:00")
    assert long.exit_code == 0, long.output
    assert len(list(frames.glob("frame_*.png"))) == 11
    mine = [frames / "notes.txt", frames / "frame_00099.exr", frames / "frame_7.png"]
    for path in mine:  # the user's own files, and names povsky does not write
        path.write_text("keep me")
    short = _animate(bake, frames, tmp_path / "short.mp4", "12:00")
    assert short.exit_code == 0, short.output
    assert sorted(p.name for p in frames.glob("frame_?????.png")) == [
        f"frame_{i:05d}.png" for i in range(1, 6)]
    assert all(path.read_text() == "keep me" for path in mine)
    assert "removed 6 frames of an earlier, longer run" in short.stderr
    assert "frame_00006.png .. frame_00011.png" in short.stderr


def test_stale_frames_are_only_povsky_names_past_the_run(tmp_path: Path):
    for name in ("frame_00001.png", "frame_00003.png", "frame_00004.png", "frame_00010.exr",
                 "frame_0004.png", "xframe_00005.png"):
        (tmp_path / name).write_bytes(b"")
    assert [p.name for p in stale_frames(tmp_path, 2, "png")] == ["frame_00003.png",
                                                                  "frame_00004.png"]
