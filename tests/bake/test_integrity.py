"""A bake directory never holds, or composes from, an image that does not match its key.

Real povray, tiny renders: a second bake of *another* scene with the same file name into a
running bake's directory waits for the lock, writes nothing meanwhile and is then refused;
the running bake's images equal a clean bake's pixel for pixel, and an image replaced by
another valid file is refused when the bake is loaded (pixel hashes).
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from records import finished_records

from povsky.bake.bakedir import load_bake
from povsky.bake.context import BakeOptions, prepare
from povsky.errors import PovskyError
from povsky.images import read_exr, write_exr
from povsky.pov.quality import get_quality

pytestmark = pytest.mark.povray
SCENES = Path(__file__).resolve().parents[1] / "scenes"
ROOM = SCENES / "basic" / "room.pov"


def _other_room(folder: Path) -> Path:
    """A different scene with the same file name as ``ROOM`` (a red floor)."""
    folder.mkdir(parents=True, exist_ok=True)
    text = ROOM.read_text().replace("pigment { color White * 0.7 }", "pigment { rgb <0.9,0,0> }")
    assert text != ROOM.read_text()
    (folder / ROOM.name).write_text(text)
    return folder / ROOM.name


def _bake_cmd(scene: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "povsky.cli", "bake", str(scene), "--size", "32x24",
            "--quality", "draft", "--order", "2", "--full", "--jobs", "1", "--out", str(out),
            "--quiet"]


def _baked(cmd: list[str]) -> None:
    """Run a bake; a failure shows its message (``check=True`` hid it)."""
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr


def _pixel_hashes(out: Path) -> dict[str, tuple[str, str]]:
    """Each image's pixel hash and file hash: a re-bake gives byte-identical files too (no
    write time in the EXR header)."""
    manifest = json.loads((out / "manifest.json").read_text())
    return {image["key"]: (image["pixel_sha256"], image["sha256"])
            for image in manifest["images"]}


def test_a_locked_directory_gets_nothing_written_until_it_is_free(tmp_path):
    """A second povsky waits for the lock (it used to be refused) and writes nothing while
    it waits; it goes on when the holder lets go."""
    import threading

    out = tmp_path / "bake"
    out.mkdir()
    holder = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(f"""
            import sys, time
            from filelock import FileLock
            lock = FileLock({str(out / 'lock')!r}); lock.acquire()
            print('held', flush=True); sys.stdin.readline()""")],
        stdout=subprocess.PIPE, stdin=subprocess.PIPE, text=True)
    outcome: list = []
    try:
        assert holder.stdout.readline().strip() == "held"
        options = BakeOptions(size=(16, 12), quality=get_quality("draft"), order=1, out=out,
                              quiet=True)

        def second() -> None:
            try:
                outcome.append(prepare(_other_room(tmp_path / "other"), options))
            except BaseException as exc:  # noqa: BLE001 - reported by the assertion below
                outcome.append(exc)

        waiter = threading.Thread(target=second, daemon=True)
        waiter.start()
        waiter.join(2.0)
        assert waiter.is_alive() and not outcome, outcome  # waiting, not refused
        assert sorted(p.name for p in out.iterdir()) == ["lock"]  # no sdl/, images/, logs/
        holder.stdin.write("\n")
        holder.stdin.flush()
        waiter.join(60)
        assert not waiter.is_alive()
        assert not isinstance(outcome[0], BaseException), outcome[0]
        outcome[0].lock_hold.release()
        assert (out / "sdl").is_dir()
    finally:
        holder.kill()
        holder.wait()


def test_second_bake_of_another_scene_waits_is_refused_and_the_first_stays_right(tmp_path):
    shared, clean = tmp_path / "shared", tmp_path / "clean"
    _baked(_bake_cmd(ROOM, clean))
    first = subprocess.Popen(_bake_cmd(ROOM, shared), stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not list((shared / "logs").glob("*.log")):
        time.sleep(0.01)  # the first bake is rendering
    def copies() -> dict[str, bytes]:  # the rewritten scene (the first bake adds wrappers)
        return {p.name: p.read_bytes() for p in (shared / "sdl").glob("*.pov")
                if not p.name.startswith("render_")}

    sdl_before = copies()
    assert sdl_before
    second = subprocess.run(_bake_cmd(_other_room(tmp_path / "other"), shared),
                            capture_output=True, text=True, timeout=300)
    assert first.wait(timeout=300) == 0, first.stderr.read()
    assert second.returncode != 0
    assert "holds a finished bake of" in second.stderr, second.stderr  # after waiting
    assert copies() == sdl_before
    assert _pixel_hashes(shared) == _pixel_hashes(clean)
    load_bake(shared)  # every image matches its recorded pixels


def test_a_replaced_image_is_refused_on_load(tmp_path):
    out = tmp_path / "bake"
    _baked(_bake_cmd(ROOM, out))
    manifest = json.loads((out / "manifest.json").read_text())
    victim = out / manifest["images"][0]["file"]
    other = out / manifest["images"][1]["file"]
    # another valid EXR of the right size: the neighbour's pixels, or the same ones brighter
    write_exr(victim, read_exr(other), half=False)
    with pytest.raises(PovskyError, match=r"does not hold the pixels.*re-run `povsky bake`") as e:
        load_bake(out)
    assert str(victim) in str(e.value)
    write_exr(victim, np.ones_like(read_exr(other)) * 0.5, half=False)
    result = subprocess.run([sys.executable, "-m", "povsky.cli", "still", str(out), "--sun",
                             "180,40", "-o", str(tmp_path / "s.png")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode != 0 and "Traceback" not in result.stderr
    assert victim.name in result.stderr and not (tmp_path / "s.png").exists()
    # a re-run of the bake renders the replaced image again and the bake loads
    _baked(_bake_cmd(ROOM, out))
    load_bake(out)


def test_sigkill_part_way_then_resume_gives_a_clean_bakes_pixels(tmp_path):
    """povsky and its povray children killed (SIGKILL, no clean-up) while images are being
    stored; the re-run finishes and every image equals a clean bake's, pixel for pixel."""
    import os
    import signal

    killed, clean = tmp_path / "killed", tmp_path / "clean"
    _baked(_bake_cmd(ROOM, clean))
    proc = subprocess.Popen(_bake_cmd(ROOM, killed), stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and not finished_records(killed):
        time.sleep(0.01)
    assert proc.poll() is None, "the bake finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    assert not (killed / "manifest.json").exists()
    resumed = subprocess.run(_bake_cmd(ROOM, killed), capture_output=True, text=True,
                             timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert " reused" in resumed.stderr and not list(killed.glob("images/*.partial*"))
    assert _pixel_hashes(killed) == _pixel_hashes(clean)
    load_bake(killed)


def test_two_renders_of_one_scene_at_once_both_finish(tmp_path):
    """The second ``povsky render`` waits for the first's lock instead of being refused."""
    out = tmp_path / "bake"

    def cmd(name: str) -> list[str]:
        return [sys.executable, "-m", "povsky.cli", "render", str(ROOM), "--sun", "180,40",
                "--size", "32x24", "--quality", "draft", "--out", str(out), "-o",
                str(tmp_path / name)]

    first = subprocess.Popen(cmd("a.exr"), stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not (out / "lock").exists():
        time.sleep(0.01)
    second = subprocess.run(cmd("b.exr"), capture_output=True, text=True, timeout=300)
    assert first.wait(timeout=300) == 0, first.stderr.read()
    assert second.returncode == 0, second.stderr
    assert "another povsky bake is running" not in second.stderr
    np.testing.assert_array_equal(read_exr(tmp_path / "a.exr"), read_exr(tmp_path / "b.exr"))
