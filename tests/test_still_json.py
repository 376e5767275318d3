"""``still --json`` gives the sun exactly, and the summary line to 1e-4 degrees, so a user who
re-renders the frame with ``render --sun AZ,EL`` hits the same sun disc."""

from __future__ import annotations

import json
import re
from pathlib import Path

from click.testing import CliRunner
from synthetic import make_bake

from povsky.cli import main
from povsky.daylight.frames import compass_to_math

PLACE = ["--date", "2026-06-21", "--lat", "39.95", "--lon", "-75.19", "--tz", "America/New_York"]


def test_still_json_has_the_exact_sun(tmp_path: Path):
    directory, _ = make_bake(tmp_path)
    out = tmp_path / "still.png"
    result = CliRunner().invoke(main, ["still", str(directory), *PLACE, "--time", "10:17",
                                       "--no-sun", "--json", "-o", str(out)],
                                catch_exceptions=False)
    assert result.exit_code == 0, result.output
    info = json.loads(result.stdout)
    assert info["path"] == str(out) and out.exists()
    az, el = info["azimuth"], info["elevation"]
    assert isinstance(az, float) and 0 < el < 90
    assert round(az, 1) != az or round(el, 1) != el  # more than the 0.1 degrees once printed
    line = re.search(r"sun az ([\d.]+) el ([\d.]+)", result.stderr)
    assert line and abs(float(line[1]) - az) < 1e-4 and abs(float(line[2]) - el) < 1e-4
    # the printed sun, given back to --sun, is the same direction to a hundredth of a pixel
    # (a 320-pixel-wide 60-degree view: 1 pixel is ~0.19 degrees)
    vec = compass_to_math(float(line[1]), float(line[2]))
    exact = compass_to_math(az, el)
    assert abs(float(vec @ exact) - 1.0) < 1e-11
