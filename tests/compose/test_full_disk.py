"""Full disks and partial files (issue 19): a write that does not fit is one clear error that
says the disk is full and where, and never leaves an empty or partial file.

The full disk is a real one: a small tmpfs mounted for the test (the tests run as root, as
CI does), unmounted after it.  The standard output is ``/dev/full``.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from synthetic import make_bake

from povsky import atomic

SCENES = Path(__file__).resolve().parents[1] / "scenes"
ROOM = SCENES / "basic" / "room.pov"
DAY = ["--date", "2026-06-21", "--lat", "39.95", "--lon", "-75.19", "--tz", "America/New_York"]


@contextlib.contextmanager
def _tmpfs(where: Path, size: str):
    where.mkdir(parents=True, exist_ok=True)
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here (needs root): {done.stderr.strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


@pytest.fixture
def small_disk(tmp_path):
    """A 64 KB file system (a random 256x192 image does not fit as PNG, nor as EXR)."""
    with _tmpfs(tmp_path / "disk", "64k") as disk:
        yield disk


@pytest.fixture(scope="module")
def big_bake(tmp_path_factory) -> Path:
    """Random 256x192 images: their PNG (~140 KB) does not fit on the small disk."""
    bake, _ = make_bake(tmp_path_factory.mktemp("fulldisk"), width=256, height=192)
    return bake


def _povsky(*args, stdout=subprocess.PIPE, timeout: int = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "povsky.cli", *map(str, args)],
                          stdout=stdout, stderr=subprocess.PIPE, text=True, timeout=timeout)


def _one_error_line(result: subprocess.CompletedProcess) -> str:
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert len(lines) == 1 and lines[0].startswith("povsky: error: "), result.stderr
    return lines[0]


def _files(folder: Path) -> dict[str, int]:
    return {p.name: p.stat().st_size for p in folder.iterdir()}


@pytest.mark.parametrize("name", ["o.png", "o.exr"])
def test_a_still_on_a_full_disk_is_an_error_not_an_empty_file(big_bake, small_disk, name):
    line = _one_error_line(_povsky("still", big_bake, "--sun", "180,40", "--no-sun", "-o",
                                   small_disk / name))
    assert "the disk is full" in line and str(small_disk) in line
    assert _files(small_disk) == {}  # no 0-byte still, no temp file


def test_frames_on_a_full_disk_are_an_error_not_empty_files(big_bake, small_disk, tmp_path):
    result = _povsky("animate", big_bake, "--no-sun", *DAY, "--start", "12:00", "--end",
                     "12:30", "--frames-dir", small_disk / "frames", "-o", tmp_path / "d.mp4",
                     "--quiet")
    line = _one_error_line(result)
    assert "the disk is full" in line and str(small_disk / "frames") in line
    assert all(size > 0 for size in _files(small_disk / "frames").values())
    assert not (tmp_path / "d.mp4").exists()


def test_a_video_on_a_full_disk_is_one_line_without_ffmpegs_own(big_bake, small_disk):
    """ffmpeg's raw lines never precede povsky's error (ffmpeg's stderr is povsky's)."""
    result = _povsky("animate", big_bake, "--no-sun", *DAY, "--step", "5", "-o",
                     small_disk / "day.mp4", "--quiet")
    line = _one_error_line(result)
    assert "the disk is full" in line and str(small_disk) in line
    assert _files(small_disk) == {}


@pytest.mark.povray
def test_a_bake_on_a_nearly_full_disk_says_the_disk_is_full_and_where(tmp_path):
    """POV-Ray's "Cannot access data in file ... Frontend halted render": the disk is full."""
    with _tmpfs(tmp_path / "disk", "280k") as disk:
        result = _povsky("bake", ROOM, "--size", "48x36", "--jobs", "1", "--out",
                         disk / "room.povsky", "--quiet")
        line = _one_error_line(result)
        assert "the disk is full" in line and str(disk / "room.povsky") in line
        assert "Frontend halted" not in line and "Cannot access data" not in line


@pytest.mark.parametrize("args", [["basis"], ["basis", "--json"], ["--help"],
                                  ["inspect", str(ROOM)], ["weights", "{bake}", *DAY]])
def test_a_full_standard_output_is_one_line(args, big_bake):
    args = [str(big_bake) if a == "{bake}" else a for a in args]
    with open("/dev/full", "w") as full:
        result = _povsky(*args, stdout=full)
    line = _one_error_line(result)
    assert "the standard output" in line and "the disk is full" in line


def test_a_killed_writers_temp_file_goes_with_the_next_success(big_bake, tmp_path):
    """SIGKILL runs no clean-up: the hidden .NAME.xxxxxxxx.tmp.mp4 stays until the next
    successful animate to the same output removes it; a running writer's is left alone."""
    out = tmp_path / "day.mp4"
    code = textwrap.dedent(f"""
        import time
        from povsky.atomic import atomic_output
        with atomic_output({str(out)!r}) as tmp:
            tmp.write_bytes(b"half a video")
            print(tmp, flush=True)
            time.sleep(600)
    """)
    killed = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    stale = Path(killed.stdout.readline().strip())
    os.kill(killed.pid, signal.SIGKILL)
    killed.wait()
    running = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        live = Path(running.stdout.readline().strip())
        assert stale.exists() and live.exists() and stale != live
        result = _povsky("animate", big_bake, "--no-sun", *DAY, "--start", "12:00", "--end",
                         "12:30", "-o", out, "--quiet")
        assert result.returncode == 0, result.stderr
        assert out.stat().st_size > 0
        assert not stale.exists()  # the killed run's
        assert live.exists()  # a writer still at work keeps its file
    finally:
        running.kill()
        running.wait()
    assert atomic.remove_stale_temps(out) == [live]


def test_an_absurd_fps_is_refused_before_ffmpeg_runs(big_bake, tmp_path):
    for fps in ("1e300", "1e-300", "1000000", "0.01"):
        line = _one_error_line(_povsky("animate", big_bake, "--no-sun", *DAY, "--fps", fps,
                                       "-o", tmp_path / "d.mp4", "--quiet"))
        assert "--fps" in line and "0.1" in line and "240" in line
    assert not (tmp_path / "d.mp4").exists()
    start = time.perf_counter()
    ok = _povsky("animate", big_bake, "--no-sun", *DAY, "--fps", "240", "--start", "12:00",
                 "--end", "12:30", "-o", tmp_path / "d.mp4", "--quiet")
    assert ok.returncode == 0 and (tmp_path / "d.mp4").stat().st_size > 0, ok.stderr
    assert time.perf_counter() - start < 120
