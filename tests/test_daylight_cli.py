"""`povsky daylight`: its bad inputs (one line naming the input, non-zero exit, nothing written
outside the output folder) and one tiny run on the bundled interior (docs/bad-inputs.md)."""

from __future__ import annotations

import datetime as dt
import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner
from weather_files import epw_record, write_epw

from povsky.cli import main

REPO = Path(__file__).resolve().parent.parent
TINY = ["--rays", "64", "--quality", "draft", "--spacing", "2", "--sun-keys", "2x3",
        "--hours", "500"]
FILES = ["points.csv", "illuminance.ill", "direct.ill", "daylight.json", "report.html",
         "report.md", "bake", "probe", "probe-room"]


def _year(path: Path, dni: float = 600.0, dhi: float = 100.0) -> Path:
    """A whole-year EPW: DNI 08-17 h and DHI 07-18 h (or every record ``dni``/``dhi`` when
    they are the missing-value code)."""
    missing = dni >= 9999
    records = []
    for k in range(365):
        day = dt.date(1999, 1, 1) + dt.timedelta(days=k)
        for h in range(1, 25):
            b = dni if missing or 8 <= h <= 17 else 0.0
            d = dhi if missing or 7 <= h <= 18 else 0.0
            records.append(epw_record(day.month, day.day, h, b, d, ghi=9999 if missing
                                      else None))
    return write_epw(path, records)


@pytest.fixture(scope="module")
def weather(tmp_path_factory) -> Path:
    return _year(tmp_path_factory.mktemp("wx") / "year.epw")


@pytest.fixture
def place(tmp_path, monkeypatch):
    """The interior and the outdoor scene in their own folder, a separate cwd, an output
    folder; returns (scene folder, cwd, out)."""
    src = tmp_path / "src"
    src.mkdir()
    for name in ("interior.pov", "outdoor.pov"):
        shutil.copy(REPO / "scenes" / name, src / name)
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    return src, cwd, tmp_path / "out"


def _run(*args):
    return CliRunner().invoke(main, ["daylight", *map(str, args)], catch_exceptions=False)


def _refused(result, *words: str) -> str:
    """The one-line message of a refused run, containing ``words``."""
    assert result.exit_code != 0, result.output
    lines = [line for line in result.output.splitlines() if line.startswith("povsky: error:")]
    assert len(lines) == 1, result.output
    assert "Traceback" not in result.output
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


def _untouched(src: Path, cwd: Path) -> None:
    assert sorted(p.name for p in src.iterdir()) == ["interior.pov", "outdoor.pov"]
    assert list(cwd.iterdir()) == []


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_a_plane_above_the_ceiling_names_plane_and_the_room(place, weather):
    src, cwd, out = place
    line = _refused(_run(src / "interior.pov", "--weather", weather, "--plane", 5, *TINY,
                         "--out", out), "--plane", "2.8", "interior.pov")
    assert "outside the camera's room" in line
    _untouched(src, cwd)


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_a_rectangle_outside_the_room_names_plane_rect_and_the_room(place, weather):
    """Failed before: a rectangle was never checked against the room (a plane of sensors in
    the garden, silently)."""
    src, cwd, out = place
    line = _refused(_run(src / "interior.pov", "--weather", weather, "--plane", 0.8,
                         "--plane-rect", "100,100,110,110", *TINY, "--out", out),
                    "--plane-rect", "100,100,110,110", "outside the camera's room")
    assert "x -0.001..5.001 by z -0.001..4.001" in line
    _untouched(src, cwd)


def test_a_points_file_with_nan_names_file_and_line(place, weather, tmp_path):
    src, cwd, out = place
    pts = tmp_path / "sensors.pts"
    pts.write_text("1 0.8 1 0 1 0\n2 0.8 nan 0 1 0\n")
    _refused(_run(src / "interior.pov", "--weather", weather, "--points", pts, *TINY,
                  "--out", out), f"{pts}:2")
    _untouched(src, cwd)


@pytest.mark.timeout(60)
def test_a_points_file_of_ten_million_lines_is_refused_at_the_limit(place, weather,
                                                                     tmp_path):
    src, cwd, out = place
    pts = tmp_path / "huge.pts"
    pts.write_bytes(b"1 0.8 1 0 1 0\n" * 10**7)
    try:
        line = _refused(_run(src / "interior.pov", "--weather", weather, "--points", pts,
                             *TINY, "--out", out), f"{pts}:100001", "limit")
    finally:
        pts.unlink()
    assert "100,000" in line
    _untouched(src, cwd)


def test_a_weather_file_without_irradiance_names_it_and_what_is_missing(place, tmp_path):
    """Failed before: the message named one December record's DNI and said to choose
    other times (there are none: the whole year is missing)."""
    src, cwd, out = place
    wx = _year(tmp_path / "empty.epw", dni=9999, dhi=9999)
    line = _refused(_run(src / "interior.pov", "--weather", wx, "--plane", 0.8, *TINY,
                         "--out", out), "--weather", str(wx), "DNI or DHI", "9999")
    assert "all 8760 records" in line
    _untouched(src, cwd)


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_an_outdoor_plane_without_a_rectangle_says_there_is_no_room(place, weather):
    src, cwd, out = place
    line = _refused(_run(src / "outdoor.pov", "--weather", weather, "--plane", 0.8, *TINY,
                         "--out", out), "no room around its camera", "--plane-rect",
                    "open site")
    assert "outdoor.pov" in line
    _untouched(src, cwd)


@pytest.mark.parametrize(("args", "words"), [
    (["--plane", "0.8", "--spacing", "0"], ["--spacing", "> 0", "0.0"]),
    (["--plane", "0.8", "--rays", "3"], ["--rays", "[16, 16384]", "3"]),
    (["--plane", "0.8", "--udi-high", "2500"], ["--udi-high", "2500", "2000", "3000"]),
    (["--plane", "0.8", "--sun-keys", "0x0"], ["--sun-keys", "0x0", "1x2"]),
    (["--plane", "0.8", "--sun-keys", "five"], ["--sun-keys", "ROWSxCOLS"]),
    (["--plane", "0.8", "--plane-rect", "1,2,3"], ["--plane-rect", "a0,b0,a1,b1", "1,2,3"]),
    ([], ["--plane", "--points"]),
], ids=["spacing-0", "rays-3", "udi-2500", "keys-0x0", "keys-text", "rect-3", "no-sensors"])
def test_bad_options_are_one_line_naming_the_option(place, weather, args, words):
    src, cwd, out = place
    tiny = _without(TINY, args)  # the option under test given once
    _refused(_run(src / "interior.pov", "--weather", weather, *tiny, *args, "--out", out),
             *words)
    _untouched(src, cwd)


def _without(options: list[str], given: list[str]) -> list[str]:
    """``options`` (flag, value pairs) without the flags in ``given``."""
    pairs = list(zip(options[::2], options[1::2], strict=True))
    return [v for flag, value in pairs if flag not in given for v in (flag, value)]


def test_a_missing_scene_and_a_folder_as_weather(place, weather):
    src, cwd, out = place
    _refused(_run(src / "nope.pov", "--weather", weather, "--plane", 0.8, "--out", out),
             "nope.pov", "no such scene file")
    _refused(_run(src / "interior.pov", "--weather", src, "--plane", 0.8, "--out", out),
             "--weather", "not a folder")
    _untouched(src, cwd)
    assert not out.exists()


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_the_interior_at_tiny_settings_writes_every_file(place, weather):
    src, cwd, out = place
    result = _run(src / "interior.pov", "--weather", weather, "--plane", 0.8, *TINY,
                  "--out", out)
    assert result.exit_code == 0, result.output
    last = result.output.strip().splitlines()[-1]
    assert last.startswith("povsky daylight: ") and "sensors" in last and "DF mean" in last
    assert "sDA300/50%" in last and f"-> {out}" in last
    for name in FILES:
        assert (out / name).exists(), name
    assert list(out.glob("map-*.png"))
    summary = json.loads((out / "daylight.json").read_text())
    assert summary["sensors"]["count"] >= 1 and summary["outdoor"] is False
    _untouched(src, cwd)


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_an_outdoor_plane_with_a_rectangle_runs(place, weather):
    src, cwd, out = place
    result = _run(src / "outdoor.pov", "--weather", weather, "--plane", 0.8,
                  "--plane-rect", "-2,4,2,8", *TINY, "--out", out)
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "daylight.json").read_text())
    assert summary["room"] is None
    _untouched(src, cwd)
    assert summary["outdoor"] is True  # a rectangle where the camera has no room


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_plan_says_what_it_would_render_and_the_expected_error_and_renders_nothing(place,
                                                                                   weather):
    src, cwd, out = place
    result = _run(src / "interior.pov", "--weather", weather, "--plane", 0.8, "--spacing", 1,
                  "--plan", "--out", out)
    assert result.exit_code == 0, result.output
    assert "povsky daylight plan: 20 sensors x 1024 rays" in result.output
    assert "11x19 sun keys" in result.output and "To tighten: --rays 4096" in result.output
    assert sorted(p.name for p in out.iterdir()) == ["probe-room"]  # no bake, no outputs
    _untouched(src, cwd)
