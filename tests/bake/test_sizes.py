"""Sizes and memory (issue 19): pilots and probes stay tiny whatever the bake's size, the
plan states the memory composing needs and refuses what does not fit (naming --size), the
size limit is said, tiny bakes compose with a label, and POV-Ray's progress for a size it
overflows ("0 of 0 pixels") is no ZeroDivisionError.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from povsky.bake.context import BakeOptions
from povsky.bake.estimate import compose_memory, machine_memory
from povsky.bake.pilot import PILOT_MAX_SIDE, PILOT_SCALE, pilot_size
from povsky.bake.plan import make_plan
from povsky.bake.request import Request
from povsky.compose.label import ClockLabel
from povsky.daylight.timeline import build_timeline
from povsky.errors import PovskyError
from povsky.pov.runner import LocalRunner, RenderJob

SCENES = Path(__file__).resolve().parents[1] / "scenes"
ROOM = SCENES / "basic" / "room.pov"
DAY = ["--date", "2026-06-21", "--lat", "39.95", "--lon", "-75.19", "--tz", "America/New_York"]


def _povsky(*args, timeout: int = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "povsky.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("size", [(16384, 16384), (16384, 64), (64, 16384), (4096, 2048)])
def test_pilots_and_probes_have_a_fixed_small_cap(size):
    for scale in (1, 2, 4, PILOT_SCALE):
        w, h = pilot_size(size, scale)
        assert 1 <= w <= PILOT_MAX_SIDE and 1 <= h <= PILOT_MAX_SIDE, (size, scale, w, h)
    assert PILOT_MAX_SIDE <= 256


def test_small_bakes_keep_their_pilot_size():
    assert pilot_size((320, 240)) == (40, 30)  # the keys of existing bakes do not change
    assert pilot_size((2048, 1536)) == (256, 192)


def test_composing_memory_grows_with_size_and_images():
    small = compose_memory((320, 240), 14)
    big = compose_memory((16384, 16384), 14)
    assert small["fits"] and small["bytes"] < 64 << 20
    assert big["bytes"] > 14 * 16384 * 16384 * 12  # every image at least once
    assert big["machine_bytes"] == machine_memory() > 0
    assert not big["fits"] or machine_memory() > 2 * big["bytes"]


@pytest.fixture(scope="module")
def request_day() -> Request:
    timeline = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York", "12:00",
                              "13:00", 30, 1.0, False)
    return Request.from_timeline(timeline)


@pytest.mark.povray
def test_the_plan_states_its_memory(tmp_path, request_day):
    options = BakeOptions(size=(48, 36), out=tmp_path / "b", quiet=True)
    plan = make_plan(ROOM, options, request_day, probe=False)
    memory = plan.estimate["memory"]
    assert memory["fits"] and memory["rows"] >= len(plan.images)
    assert "memory: composing needs about" in plan.format()
    assert plan.to_json()["estimate"]["memory"]["bytes"] == memory["bytes"]


@pytest.mark.povray
def test_a_plan_that_would_not_fit_is_refused_naming_size_before_full_size_renders(tmp_path):
    """--full at 16384x16384 (10 or more images of 3 GB, held twice): refused before the
    probe, so nothing is rendered (today: pilots at 2048x2048 and more, for minutes)."""
    result = _povsky("plan", ROOM, "--size", "16384x16384", "--full", "--out", tmp_path / "b",
                     "--quiet", timeout=120)
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    line = result.stderr.strip().splitlines()[-1]
    assert line.startswith("povsky: error: --size 16384x16384") and "memory" in line
    assert "GB" in line and "smaller --size" in line
    assert not list((tmp_path / "b" / "images").glob("*.exr"))  # not even the probe


def test_the_size_limit_is_stated():
    result = _povsky("plan", ROOM, "--size", "20000x20000")
    assert result.returncode == 2
    assert "at most 16384" in result.stderr and "--size" in result.stderr


def test_size_times_supersample_is_bounded_before_povray(tmp_path):
    result = _povsky("render", ROOM, "--sun", "180,40", "--size", "16384x16384",
                     "--supersample", "8", "--out", tmp_path / "b", "-o", tmp_path / "r.exr",
                     timeout=60)
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    assert "--supersample" in result.stderr and "131072x131072" in result.stderr
    assert not (tmp_path / "b" / "logs").exists()  # no povray started


def test_povrays_zero_of_zero_progress_is_no_zero_division(tmp_path):
    """POV-Ray prints "Rendered N of 0 pixels" when the pixel count overflows: the runner
    reads such a real process's stderr without dividing by it."""
    proc = subprocess.Popen(["printf", r"Rendered 0 of 0 pixels\rRendered 12 of 0 pixels\n"
                             r"POV-Ray finished\n"], stderr=subprocess.STDOUT,
                            stdout=subprocess.PIPE)
    proc.stderr = proc.stdout  # _read_stderr reads the process's stderr pipe
    job = RenderJob(key="k", label="huge", ini=Path("x.ini"), cwd=tmp_path,
                    output=tmp_path / "x.exr", log=tmp_path / "x.log")
    seen = []
    text = LocalRunner(1, binary="printf")._read_stderr(proc, job, lambda *a: seen.append(a))
    proc.wait()
    assert "POV-Ray finished" in text and seen == []


@pytest.mark.parametrize("h, w", [(1, 1), (2, 2), (3, 1), (1, 7)])
def test_the_clock_label_on_frames_smaller_than_its_margin(h, w):
    frame = np.full((h, w, 3), 100, np.uint8)
    ClockLabel(h, w).draw(frame, "12:00 EDT")
    assert frame.shape == (h, w, 3)


@pytest.mark.povray
@pytest.mark.parametrize("size", ["1x1", "2x2"])
def test_a_tiny_bake_then_animate_with_its_label(tmp_path, size):
    bake = _povsky("bake", ROOM, "--size", size, "--jobs", "1", "--out", tmp_path / "b",
                   "--quiet", *DAY, "--start", "12:00", "--end", "13:00", "--step", "30")
    assert bake.returncode == 0, bake.stderr
    day = _povsky("animate", tmp_path / "b", *DAY, "--start", "12:00", "--end", "13:00",
                  "--step", "30", "-o", tmp_path / "day.mp4", "--quiet")
    assert day.returncode == 0 and "Traceback" not in day.stderr, day.stderr
    assert (tmp_path / "day.mp4").stat().st_size > 0


def test_an_input_file_is_read_with_a_size_limit(tmp_path):
    from povsky.daylight.timeline import read_cloudiness_csv

    huge = tmp_path / "huge.csv"
    with open(huge, "wb") as handle:
        handle.truncate(200 << 20)  # sparse
    for path in (huge, Path("/dev/zero")):
        with pytest.raises(PovskyError, match="--cloudiness") as exc:
            read_cloudiness_csv(path, "2026-06-21", "UTC")
        assert str(path) in str(exc.value)


@pytest.mark.povray
@pytest.mark.timeout(180)
def test_a_sun_that_cannot_fit_is_refused_before_the_sun_pilot(tmp_path, monkeypatch,
                                                               request_day):
    """The sky's images fit but not even the fewest sun keys the pilot can choose with the
    direct-sun frames: refused before the sun pilot renders (it used to render ~50 s of
    pilots at 7000x7000 before refusing), and the size it suggests is for the likelier key
    count, not the fewest."""
    import povsky.bake.estimate as estimate

    size = (1000, 1000)
    image = size[0] * size[1] * 12
    options = BakeOptions(size=size, out=tmp_path / "b", quiet=True)
    sky = make_plan(ROOM, options, request_day, probe=False)
    rows = len(sky.images) + int(sky.ctx.has_constant)
    # room for the sky's rows and a little more, not for two keys and the direct frames
    machine = (2 * rows * image + 4 * image + image) / estimate.MEMORY_SHARE
    monkeypatch.setattr(estimate, "machine_memory", lambda: int(machine))
    started = []
    monkeypatch.setattr("povsky.bake.plan._run_sun_pilot", lambda *a, **k: started.append(1))
    with pytest.raises(PovskyError, match=r"--size 1000x1000: .* needs at least about") as e:
        make_plan(ROOM, BakeOptions(size=size, out=tmp_path / "c", quiet=True), request_day,
                  sun=True, probe=True)
    assert not started
    suggested = int(str(e.value).split("about ")[-1].split("x")[0])
    assert suggested < 1000
