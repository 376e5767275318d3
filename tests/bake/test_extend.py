"""Extending a bake loses nothing: a December bake into a June bake keeps June's bounced-light
keys and pilot (the June still renders nothing again), two stills at once wait for each other,
and a still run from a subfolder (``../BAKE``) renders its sun.  Real povray, tiny renders."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from filelock import FileLock

pytestmark = pytest.mark.povray
ROOM = Path(__file__).resolve().parents[1] / "scenes" / "basic" / "room.pov"
PLACE = ["--lat", "39.95", "--lon", "-75.19", "--tz", "America/New_York"]
TINY = ["--step", "120", "--size", "32x24", "--quality", "draft", "--order", "1", "--jobs", "1",
        "--quiet"]


def _povsky(*args: str, cwd: Path | None = None, timeout: float = 300
            ) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "povsky.cli", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=cwd)


@pytest.fixture(scope="module")
def june(tmp_path_factory) -> tuple[Path, Path]:
    """A key-sun bake of the room for 2026-06-21 (its sun pilot chose the keys) in
    ``work/``, and a pristine copy of it (image keys hash the scene's path: the bake is
    restored where it was made, not copied elsewhere)."""
    root = tmp_path_factory.mktemp("june")
    work = root / "work"
    work.mkdir()
    shutil.copy(ROOM, work / "room.pov")
    result = _povsky("bake", str(work / "room.pov"), "--date", "2026-06-21", *PLACE, *TINY,
                     "--basis", "steerable", "--out", str(work / "BAKE"))
    assert result.returncode == 0, result.stderr
    assert json.loads((work / "BAKE" / "manifest.json").read_text())["sun"].get("pilot")
    shutil.copytree(work, root / "pristine", symlinks=True)
    return work, root / "pristine"


def _copy(june: tuple[Path, Path], tmp_path: Path) -> Path:
    """The June bake and its scene as the fixture made them, where it made them."""
    work, pristine = june
    shutil.rmtree(work)
    shutil.copytree(pristine, work, symlinks=True)
    return work


def _still(bake: str, date: str, clock: str, out: Path, cwd: Path | None = None,
           *more: str) -> subprocess.CompletedProcess:
    return _povsky("still", bake, "--date", date, *PLACE, "--time", clock, "-o", str(out),
                   *more, cwd=cwd)


def test_a_december_bake_keeps_junes_keys_and_pilot(june, tmp_path):
    root = _copy(june, tmp_path)
    bake = root / "BAKE"
    # grey: the sky's colour fit (povsky.sky.colourfit) spans every sky image of the bake, so
    # a coloured June still may change a little when December adds images; the grey one not
    grey = ("--sky-colour", "none")
    before = _still(str(bake), "2026-06-21", "12:00", tmp_path / "before.png", None, *grey)
    assert before.returncode == 0 and "rendered the sun" not in before.stderr, before.stderr
    june_sun = json.loads((bake / "manifest.json").read_text())["sun"]
    december = _povsky("bake", str(root / "room.pov"), "--date", "2026-12-21", *PLACE, *TINY,
                       "--basis", "steerable", "--out", str(bake))
    assert december.returncode == 0, december.stderr
    sun = json.loads((bake / "manifest.json").read_text())["sun"]
    keys = {e["total"]["key"] for e in sun["indirect"]}
    assert {e["total"]["key"] for e in june_sun["indirect"]} <= keys  # June's keys are kept
    assert len(keys) > len(june_sun["indirect"])  # ... and December's added
    assert any(g["pilot"] == june_sun["pilot"] for g in sun["groups"])  # and June's pilot
    after = _still(str(bake), "2026-06-21", "12:00", tmp_path / "after.png", None, *grey)
    assert after.returncode == 0, after.stderr
    assert "rendered the sun" not in after.stderr  # the June still renders nothing again
    coloured = _still(str(bake), "2026-06-21", "12:00", tmp_path / "colour.png")
    assert coloured.returncode == 0 and "rendered the sun" not in coloured.stderr
    assert (tmp_path / "after.png").read_bytes() == (tmp_path / "before.png").read_bytes()


def test_a_still_from_a_subfolder_renders_its_sun(june, tmp_path):
    """'../BAKE' and the scene's resolved copies compared as paths: a ValueError traceback."""
    root = _copy(june, tmp_path)
    (root / "sub").mkdir()
    result = _still("../BAKE", "2026-06-21", "09:10", Path("s.png"), cwd=root / "sub")
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr
    assert "rendered the sun for this still" in result.stderr
    assert (root / "sub" / "s.png").stat().st_size > 0


def test_two_stills_at_once_wait_for_the_lock_and_both_render(june, tmp_path):
    """Each needs a direct-sun image; while the bake's lock is held (here by the test, so
    both really meet it) they wait, saying so, then both finish and both images stay."""
    root = _copy(june, tmp_path)
    bake = root / "BAKE"
    before = len(json.loads((bake / "manifest.json").read_text())["sun"]["direct"])
    lock = FileLock(str(bake / "lock"), timeout=5)
    procs = []
    with lock:
        for clock in ("09:10", "15:50"):
            err = (tmp_path / f"{clock.replace(':', '')}.err").open("w")
            cmd = [sys.executable, "-m", "povsky.cli", "still", str(bake), "--date",
                   "2026-06-21", *PLACE, "--time", clock, "-o",
                   str(tmp_path / f"{clock.replace(':', '')}.png")]
            procs.append((subprocess.Popen(cmd, stderr=err, text=True), err))
        deadline = time.time() + 120
        errs = [Path(e.name) for _, e in procs]
        while time.time() < deadline and not all("waiting for another povsky" in p.read_text()
                                                  for p in errs):
            assert all(p.poll() is None for p, _ in procs), [e.read_text() for e in errs]
            time.sleep(0.05)
        assert all("waiting for another povsky" in e.read_text() for e in errs)
    for proc, err in procs:
        proc.wait(timeout=300)
        err.close()
    messages = [e.read_text() for e in errs]
    assert [p.returncode for p, _ in procs] == [0, 0], messages
    assert all("Traceback" not in m for m in messages), messages
    direct = json.loads((bake / "manifest.json").read_text())["sun"]["direct"]
    assert len(direct) == before + 2  # the second still kept the first one's image
