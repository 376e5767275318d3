"""Killing a bake with the sun part-way, then running it again: complete, correct frames."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from records import finished_records

from povsky.bake.bakedir import load_bake
from povsky.bake.baker import render_light
from povsky.bake.context import BakeOptions
from povsky.images import read_exr
from povsky.pov.lights import sun_light
from povsky.pov.quality import get_quality

pytestmark = pytest.mark.povray
REPO = Path(__file__).resolve().parents[2]
INTERIOR = REPO / "scenes" / "interior.pov"


def _sun_records(out: Path) -> list[dict]:
    records = []
    for f in finished_records(out):
        try:
            r = json.loads(f.read_text())
        except ValueError:  # pragma: no cover - records are written atomically
            continue
        if r.get("light", {}).get("kind") == "sun":
            records.append(r)
    return records


def test_killed_sun_pass_resumes_to_complete_correct_frames(tmp_path):
    out = tmp_path / "bake"
    cmd = [sys.executable, "-m", "povsky.cli", "bake", str(INTERIOR), "--date", "2026-06-21",
           "--lat", "39.95", "--lon", "-75.19", "--tz", "America/New_York", "--step", "30",
           "--size", "96x72", "--quality", "draft", "--jobs", "2", "--out", str(out),
           "--quiet", "--sun-key-spacing", "30"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and not _sun_records(out) and proc.poll() is None:
        time.sleep(0.02)
    assert proc.poll() is None, "the bake finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)  # the bake and its povray children, no clean-up
    proc.communicate(timeout=30)
    assert not (out / "manifest.json").exists()
    killed_with = len(_sun_records(out))

    resumed = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    direct = manifest["sun"]["direct"]
    assert len(direct) >= killed_with >= 1
    bake = load_bake(out)
    lit = np.array([e["direction"] for e in direct])
    # every direct-sun frame is there, whole, and what a fresh render of its sun gives
    files = bake.direct_sun_files(lit, 1.0)
    assert all(f is not None and f.is_file() for f in files)
    options = BakeOptions(size=(96, 72), quality=get_quality("draft"), out=tmp_path / "fresh",
                          quiet=True, jobs=2)
    for k in (0, len(direct) // 2, len(direct) - 1):
        fresh, _ = render_light(INTERIOR, options, sun_light(lit[k], kind="sun"))
        assert np.array_equal(read_exr(files[k]), read_exr(fresh))
    assert not list(out.glob("images/*.partial*"))
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0 and "0 rendered" in again.stderr, again.stderr
