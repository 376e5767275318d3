"""The command line: bad input gets a clear message, exit status 2, and nothing written."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from synthetic import make_bake

from povsky.cli import main


@pytest.fixture
def bake_dir(tmp_path: Path) -> Path:
    directory, _ = make_bake(tmp_path)
    return directory


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


PLACE = ["--date", "2026-06-21", "--lat", "39.95", "--lon", "-75.19", "--tz", "America/New_York"]


def test_weights_json_shape(bake_dir):
    result = run("weights", str(bake_dir), *PLACE, "--json")
    assert result.exit_code == 0, result.output
    table = json.loads(result.output)
    frame = table["frames"][0]
    assert set(frame) >= {"time", "azimuth", "elevation", "b", "weights"}
    assert frame["time"].endswith("-04:00") and len(frame["weights"]) == 11


def test_weights_csv_has_a_row_per_frame(bake_dir):
    json_frames = json.loads(run("weights", str(bake_dir), *PLACE, "--json").output)["frames"]
    rows = run("weights", str(bake_dir), *PLACE, "--csv").output.strip().splitlines()
    assert len(rows) == len(json_frames) + 1


@pytest.mark.parametrize("change, words", [
    (["--date", "2026-13-45"], "--date"),
    (["--lat", "95"], "--lat"),
    (["--lon", "200"], "--lon"),
    (["--tz", "Mars/Olympus_Mons"], "--tz"),
    (["--step", "0"], "--step"),
    (["--start", "15:00", "--end", "09:00"], "--start"),
    (["--start", "25:61"], "--start"),
    (["--cloudiness", "1.5"], "[0, 1]"),
    (["--lat", "80", "--date", "2026-12-21", "--lon", "0", "--tz", "UTC"], "no daylight"),
    (["--start", "00:30", "--end", "02:00"], "daylight"),
])
def test_bad_day_input_is_a_clear_error_and_writes_nothing(bake_dir, tmp_path, change, words):
    out = tmp_path / "out" / "day.mp4"
    args = dict(zip(PLACE[::2], PLACE[1::2], strict=True))
    for option, value in zip(change[::2], change[1::2], strict=True):
        args[option] = value
    flat = [item for pair in args.items() for item in pair]
    result = run("animate", str(bake_dir), *flat, "-o", str(out), "--quiet")
    assert result.exit_code == 2, result.output
    assert "povsky: error:" in result.output and words in result.output
    assert not out.exists()


def test_malformed_cloudiness_csv_names_file_and_line(bake_dir, tmp_path):
    csv = tmp_path / "b.csv"
    csv.write_text("time,b\n08:00,0.5\n09:00,lots\n")
    out = tmp_path / "still.png"
    result = run("still", str(bake_dir), *PLACE, "--time", "08:30", "--cloudiness", str(csv),
                 "-o", str(out))
    assert result.exit_code == 2
    assert "b.csv:3" in result.output
    assert not out.exists()


@pytest.mark.parametrize("damage", ["missing", "truncated", "mixed"])
def test_damaged_bake_is_a_clear_error(tmp_path, damage):
    sizes = {"sky03": (20, 10)} if damage == "mixed" else None
    directory, _ = make_bake(tmp_path, sizes=sizes)
    image = directory / "images" / "sky03.exr"
    if damage == "missing":
        image.unlink()
    elif damage == "truncated":
        image.write_bytes(image.read_bytes()[:300])
    out = tmp_path / "still.png"
    result = run("still", str(directory), "--sun", "180,40", "-o", str(out))
    assert result.exit_code == 2, result.output
    assert "sky03" in result.output and "povsky bake" in result.output
    assert not out.exists()


def test_unwritable_output_is_a_clear_error(bake_dir):
    result = run("still", str(bake_dir), "--sun", "180,40", "-o", "/proc/povsky/still.png")
    assert result.exit_code == 2
    assert "/proc/povsky" in result.output


def test_still_needs_a_sun_or_a_time(bake_dir, tmp_path):
    result = run("still", str(bake_dir), "-o", str(tmp_path / "x.png"))
    assert result.exit_code == 2 and "--sun" in result.output


def test_bad_sun_and_size_options(bake_dir, tmp_path):
    assert "AZIMUTH,ELEVATION" in run("still", str(bake_dir), "--sun", "south",
                                      "-o", str(tmp_path / "x.png")).output
    result = run("bake", str(tmp_path / "none.pov"), "--size", "big")
    assert result.exit_code == 2


def test_basis_json_keys():
    result = run("basis", "--order", "2", "--directions", "paper", "--json")
    report = json.loads(result.output)
    for key in ("order", "directions", "polynomial", "polynomial_min", "condition_number",
                "noise_gain_above_horizon", "noise_gain_sphere", "max_residual"):
        assert key in report
    assert round(report["condition_number"], 2) == 2.22
    assert round(report["noise_gain_above_horizon"], 2) == 2.52
