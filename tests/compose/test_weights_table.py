"""`povsky weights` labels each weight column with its image (kind, key, file, direction), and
the CLI refuses --start/--end/--time in a DST gap naming the option."""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from synthetic import make_bake

from povsky.bake.bakedir import load_bake
from povsky.cli import main
from povsky.compose.weights_table import weight_columns, weights_csv_text, weights_table
from povsky.daylight.timeline import build_timeline

PLACE = ["--date", "2026-06-21", "--lat", "39.95", "--lon", "-75.19", "--tz", "America/New_York",
         "--step", "60"]


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def compass(v) -> tuple[float, float]:
    """Azimuth east of north and elevation (deg) of a math-frame vector, by hand."""
    x, y, z = (float(c) for c in v)
    r = math.sqrt(x * x + y * y + z * z)
    return math.degrees(math.atan2(x, y)) % 360.0, math.degrees(math.asin(z / r))


@pytest.mark.parametrize("order", [None, [10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0]])
def test_weights_json_columns_match_the_manifest(tmp_path, order):
    bdir, _ = make_bake(tmp_path, order=order)
    manifest = json.loads((bdir / "manifest.json").read_text())
    by_key = {e["key"]: e for e in manifest["images"]}
    result = run("weights", str(bdir), *PLACE, "--json")
    assert result.exit_code == 0, result.output
    table = json.loads(result.output)
    cols = table["columns"]
    n = len(table["frames"][0]["weights"])
    assert n == 11 and len(cols) == n
    # weight-column order is the basis order: sky..., overcast, lamps (whatever the manifest's)
    assert [c["kind"] for c in cols] == ["sky"] * 9 + ["overcast", "lamps"]
    assert [c["index"] for c in cols] == list(range(n))
    assert [c["name"] for c in cols] == [f"w_sky{i}" for i in range(9)] + ["w_overcast",
                                                                           "w_lamps"]
    for c in cols:
        entry = by_key[c["key"]]
        assert c["kind"] == entry["kind"] and c["file"] == entry["file"]
        assert (bdir / c["file"]).is_file()
        if entry["direction"] is None:
            assert c["direction"] is None and c["azimuth"] is None and c["elevation"] is None
            assert c["direction_of"] is None
        else:
            assert c["direction"] == pytest.approx(entry["direction"])
            az, el = compass(entry["direction"])
            assert c["azimuth"] == pytest.approx(az, abs=1e-4)
            assert c["elevation"] == pytest.approx(el, abs=1e-4)
            assert c["direction_of"] == "sky basis"
    # the first sky image of make_bake is the zenith, the second due east at 24.5 deg up
    zenith = next(c for c in cols if c["key"] == "sky00")
    east = next(c for c in cols if c["key"] == "sky01")
    assert zenith["elevation"] == pytest.approx(90.0)
    assert east["azimuth"] == pytest.approx(90.0) and east["elevation"] == pytest.approx(24.47,
                                                                                        abs=0.01)
    # the old keys still work, now filled from the manifest
    assert [im["key"] for im in table["images"]] == [c["key"] for c in cols]
    assert [im["kind"] for im in table["images"]] == [c["kind"] for c in cols]
    assert table["bake"] == str(bdir)
    assert set(table["frames"][0]) >= {"time", "azimuth", "elevation", "b", "weights",
                                       "sun_normal_klux", "sky_horizontal_klux"}


def test_weights_columns_follow_the_weights(tmp_path):
    """A column's label names the image its weight multiplies: weights @ images by label ==
    the bake's own weights @ basis."""
    bdir, pixels = make_bake(tmp_path, order=[3, 0, 10, 1, 2, 9, 4, 5, 6, 7, 8])
    table = json.loads(run("weights", str(bdir), *PLACE, "--json").output)
    bake = load_bake(bdir)
    w = np.array(table["frames"][2]["weights"])
    by_label = sum(wj * pixels[c["key"]].reshape(-1) for wj, c in
                   zip(w, table["columns"], strict=True))
    assert np.allclose(by_label, w @ bake.load_basis(), rtol=1e-5, atol=1e-5)


def test_weights_csv_header_names_the_columns(tmp_path):
    bdir, _ = make_bake(tmp_path, lamps=False)
    table = json.loads(run("weights", str(bdir), *PLACE, "--json").output)
    rows = list(csv.reader(io.StringIO(run("weights", str(bdir), *PLACE, "--csv").output)))
    assert rows[0] == ["time", "azimuth", "elevation", "b",
                       *[c["name"] for c in table["columns"]]]
    assert rows[0][-1] == "w_overcast" and rows[0][4] == "w_sky0"
    assert len(rows) == len(table["frames"]) + 1


def test_weight_columns_sun_kinds_absolute_files_and_bare_kinds(tmp_path):
    root = tmp_path / "scene.povsky"
    images = [
        {"kind": "sky", "direction": [0, 0, 1], "key": "s0", "file": "images/s0.exr"},
        {"kind": "sun-total", "direction": [0, -1, 1], "key": "t0",
         "file": str(root / "sun" / "t0.exr")},
        {"kind": "sun-total", "direction": [-1, 0, 0], "key": "t1", "file": "sun/t1.exr"},
        {"kind": "sun-bare", "direction": [0, -1, 1], "key": "b0", "file": "sun/b0.exr"},
        {"kind": "lamps", "direction": None, "key": "l", "file": "images/l.exr"},
    ]
    cols = weight_columns(images, root)
    assert [c["name"] for c in cols] == ["w_sky0", "w_sun_total0", "w_sun_total1",
                                         "w_sun_bare", "w_lamps"]
    assert cols[1]["file"] == "sun/t0.exr"  # relative to the bake directory
    assert cols[1]["direction_of"] == "key sun" and cols[0]["direction_of"] == "sky basis"
    assert (cols[1]["azimuth"], cols[1]["elevation"]) == (180.0, 45.0)  # south, 45 deg up
    assert (cols[2]["azimuth"], cols[2]["elevation"]) == (270.0, 0.0)  # west, on the horizon
    assert cols[4]["direction"] is None
    # kinds only (older callers), or nothing at all
    assert [c["name"] for c in weight_columns(["sky", "sky", "overcast"])] == [
        "w_sky0", "w_sky1", "w_overcast"]
    tl = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York", "12:00", "13:00", 30)
    table = weights_table(tl, np.zeros((len(tl), 2)))
    assert [c["name"] for c in table["columns"]] == ["w0", "w1"]
    assert weights_csv_text(table).splitlines()[0] == "time,azimuth,elevation,b,w0,w1"


def test_csv_of_an_old_table_without_columns(tmp_path):
    tl = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York", "12:00", "13:00", 30)
    table = weights_table(tl, np.ones((len(tl), 3)), [{"kind": "sky"}, {"kind": "sky"},
                                                      {"kind": "lamps"}])
    del table["columns"]
    assert weights_csv_text(table).splitlines()[0].endswith(",w_sky0,w_sky1,w_lamps")


# --------------------------------------------------------------------------------------------
# the CLI on a DST day


DST = ["--date", "2026-03-08", "--lat", "39.95", "--lon", "-75.19", "--tz", "America/New_York"]


def test_cli_weights_on_a_dst_day(tmp_path):
    bdir, _ = make_bake(tmp_path)
    result = run("weights", str(bdir), *DST, "--start", "01:30", "--end", "03:30", "--step",
                 "30", "--keep-night", "--json")
    assert result.exit_code == 0, result.output
    times = [f["time"] for f in json.loads(result.output)["frames"]]
    assert times == ["2026-03-08T01:30:00-05:00", "2026-03-08T03:00:00-04:00",
                     "2026-03-08T03:30:00-04:00"]


@pytest.mark.parametrize("option", ["--start", "--end"])
def test_cli_refuses_a_bound_in_the_dst_gap_naming_it(tmp_path, option):
    bdir, _ = make_bake(tmp_path)
    bounds = {"--start": "01:00", "--end": "04:00", option: "02:30"}
    result = run("weights", str(bdir), *DST, *[x for kv in bounds.items() for x in kv],
                 "--keep-night")
    assert result.exit_code == 2
    assert f"{option}: the local time 02:30 does not exist on 2026-03-08" in result.output
    assert "DST change" in result.output


def test_cli_still_refuses_a_time_in_the_dst_gap_naming_time(tmp_path):
    bdir, _ = make_bake(tmp_path)
    out = tmp_path / "still.png"
    result = run("still", str(bdir), *DST, "--time", "02:30", "-o", str(out))
    assert result.exit_code == 2
    assert "--time: the local time 02:30 does not exist on 2026-03-08" in result.output
    assert not Path(out).exists()
