"""Timelines: frame times, sun vectors, cloudiness, bad input, weights tables."""

from __future__ import annotations

import csv
import datetime as dt
import json

import numpy as np
import pytest

from povsky.compose.weights_table import weights_table, write_weights_csv, write_weights_json
from povsky.daylight.frames import compass_to_math
from povsky.daylight.sun import HORIZON_DEG, parse_timezone, solar_position
from povsky.daylight.timeline import build_timeline
from povsky.errors import PovskyError

PHILLY = dict(date="2026-06-21", lat=39.95, lon=-75.19, tz="America/New_York")


def test_default_day_is_sunrise_to_sunset_on_the_clock_grid():
    tl = build_timeline(**PHILLY)
    st = tl.sun_times
    assert tl.times[0] >= st.sunrise and tl.times[-1] <= st.sunset
    assert (tl.times[0] - st.sunrise) < dt.timedelta(minutes=15)
    assert (st.sunset - tl.times[-1]) < dt.timedelta(minutes=15)
    assert all(t.minute % 15 == 0 and t.second == 0 for t in tl.times)
    assert all(t.utcoffset() == dt.timedelta(hours=-4) for t in tl.times)
    assert len(tl) == 60  # 05:45 .. 20:30
    assert tl.suns.shape == (60, 3) and tl.b.shape == (60,) and np.all(tl.b == 1.0)
    assert np.allclose(tl.suns, compass_to_math(tl.azimuth, tl.elevation))
    assert np.all(tl.elevation > HORIZON_DEG)
    # noon-ish: sun highest and to the south
    k = int(np.argmax(tl.elevation))
    assert tl.suns[k, 1] < 0 and 72 < tl.elevation[k] < 74
    f = tl.frame(3)
    assert f.time == tl.times[3] and np.allclose(f.sun, tl.suns[3]) and f.b == 1.0
    assert len(list(tl)) == len(tl)


def test_explicit_range_and_step():
    tl = build_timeline(**PHILLY, start="07:00", end="11:45", step_minutes=15)
    assert len(tl) == 20  # the paper's Fig. 11
    assert tl.times[0].strftime("%H:%M") == "07:00" and tl.times[-1].strftime("%H:%M") == "11:45"
    tl = build_timeline(**PHILLY, start="12:00", end="12:00")
    assert len(tl) == 1


def test_polar_day_polar_night_and_keep_night():
    tl = build_timeline("2026-06-21", 78.0, 15.0, "Europe/Oslo", step_minutes=30)
    assert len(tl) == 48 and any("polar day" in n for n in tl.notes)
    with pytest.raises(PovskyError, match="no daylight on 2026-12-21 at 78"):
        build_timeline("2026-12-21", 78.0, 15.0, "Europe/Oslo")
    dark = build_timeline("2026-12-21", 78.0, 15.0, "Europe/Oslo", keep_night=True,
                          step_minutes=60)
    assert len(dark) == 24 and not dark.daylight.any()
    full = build_timeline(**PHILLY, start="00:00", end="23:45", keep_night=True)
    day = build_timeline(**PHILLY, start="00:00", end="23:45")
    assert len(full) == 96 and (full.elevation < 0).any()
    assert len(day) == int(full.daylight.sum()) and np.all(day.daylight)
    assert any("left out" in n for n in day.notes)


def test_frames_match_independent_solar_positions():
    tl = build_timeline(**PHILLY, step_minutes=60)
    pos = solar_position(tl.times, PHILLY["lat"], PHILLY["lon"])
    assert np.allclose(tl.azimuth, pos.azimuth) and np.allclose(tl.elevation, pos.elevation)


@pytest.mark.parametrize("kwargs,match", [
    (dict(date="2026-02-30"), "date"),
    (dict(date="yesterday"), "date"),
    (dict(start="25:00"), "--start"),
    (dict(end="12:61"), "--end"),
    (dict(start="noon"), "--start"),
    (dict(step_minutes=0), "step"),
    (dict(step_minutes=-5), "step"),
    (dict(step_minutes="abc"), "step"),
    (dict(start="14:00", end="10:00"), "after"),
    (dict(start="21:30", end="23:30"), "no daylight between"),
    (dict(cloudiness=1.5), r"outside \[0, 1\]"),
    (dict(cloudiness=-0.1), r"outside \[0, 1\]"),
    (dict(cloudiness="cloudy"), "cloudiness"),
    (dict(lat=95), "lat"),
    (dict(lon=200), "lon"),
    (dict(tz="Nowhere/Special"), "tz"),
])
def test_bad_input(kwargs, match):
    with pytest.raises(PovskyError, match=match):
        build_timeline(**{**PHILLY, **kwargs})


def test_cloudiness_csv_interpolated_and_clamped(tmp_path):
    p = tmp_path / "b.csv"
    p.write_text("time,b\n# morning clouds\n06:00,0\n\n12:00,1.0\n")
    tl = build_timeline(**PHILLY, start="05:45", end="13:00", step_minutes=15, cloudiness=p)
    b = dict(zip([t.strftime("%H:%M") for t in tl.times], tl.b, strict=True))
    assert b["05:45"] == 0.0 and b["06:00"] == 0.0
    assert b["09:00"] == pytest.approx(0.5) and b["07:30"] == pytest.approx(0.25)
    assert b["12:00"] == 1.0 and b["13:00"] == 1.0
    # no header, ISO times (one with an offset) give the same
    q = tmp_path / "c.csv"
    q.write_text("2026-06-21T06:00,0\n2026-06-21T16:00:00+00:00,1\n")
    tl2 = build_timeline(**PHILLY, start="05:45", end="13:00", step_minutes=15, cloudiness=q)
    assert np.allclose(tl2.b, tl.b)
    # a numeric string is a constant
    assert np.all(build_timeline(**PHILLY, cloudiness="0.25").b == 0.25)


@pytest.mark.parametrize("text,line,match", [
    ("time,b\n06:00,0.5\n07:xx,0.5\n", 3, "not a time"),
    ("06:00,0.5\n07:00,abc\n", 2, "not a number"),
    ("06:00,0.5\n07:00,1.5\n", 2, r"outside \[0, 1\]"),
    ("06:00,0.5\n07:00,0.5,3\n", 2, "2 columns"),
    ("06:00,0.5\n05:00,0.5\n", 2, "increase"),
])
def test_malformed_cloudiness_csv(tmp_path, text, line, match):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(PovskyError, match=match) as err:
        build_timeline(**PHILLY, cloudiness=p)
    assert f"{p}:{line}" in str(err.value)


def test_empty_or_missing_csv(tmp_path):
    p = tmp_path / "empty.csv"
    p.write_text("time,b\n")
    with pytest.raises(PovskyError, match="no 'time,b' rows"):
        build_timeline(**PHILLY, cloudiness=p)
    with pytest.raises(PovskyError, match="cloudiness"):
        build_timeline(**PHILLY, cloudiness=str(tmp_path / "nope.csv"))


def test_weights_table_json_and_csv(tmp_path):
    tl = build_timeline(**PHILLY, step_minutes=60, place="Philadelphia")
    w = np.random.default_rng(0).normal(size=(len(tl), 3))
    images = [{"kind": "sky", "direction": [0, 0, 1], "file": "images/a.exr"},
              {"kind": "overcast", "direction": None, "file": "images/b.exr"},
              {"kind": "lamps", "direction": None, "file": "images/c.exr"}]
    table = weights_table(tl, w, images)
    assert table["date"] == "2026-06-21" and table["place"]["name"] == "Philadelphia"
    assert table["place"]["tz"] == "America/New_York" and len(table["images"]) == 3
    fr = table["frames"][0]
    t = dt.datetime.fromisoformat(fr["time"])
    assert t.utcoffset() == dt.timedelta(hours=-4) and fr["time"].endswith("-04:00")
    assert set(fr) == {"time", "azimuth", "elevation", "b", "weights"}
    assert fr["weights"] == pytest.approx(list(w[0]))
    write_weights_json(tmp_path / "w.json", table)
    assert json.loads((tmp_path / "w.json").read_text()) == json.loads(json.dumps(table))
    write_weights_csv(tmp_path / "w.csv", table)
    rows = list(csv.reader((tmp_path / "w.csv").open()))
    assert rows[0] == ["time", "azimuth", "elevation", "b", "w_sky0", "w_overcast", "w_lamps"]
    assert len(rows) == len(tl) + 1
    assert np.allclose([float(v) for v in rows[1][4:]], w[0], rtol=0, atol=1e-15)
    with pytest.raises(ValueError):
        weights_table(tl, w[:-1])


def test_day_weights_equal_the_math_module():
    """The timeline's suns through povsky.sky.weights == the math module on independently
    computed sun vectors (pvlib directly, compass -> math by hand)."""
    import pandas as pd
    import pvlib

    from povsky.sky import fit, weights
    from povsky.sky import models as sky

    tl = build_timeline(**PHILLY, step_minutes=30, cloudiness=0.7, pressure=1000.0,
                        temperature=25.0, delta_t=69.0)
    dirs = np.array([(0, 0, 1), (0.9102, 0, 0.4142), (0, 0.9102, 0.4142), (-0.9102, 0, 0.4142),
                     (0, -0.9102, 0.4142), (0.6436, 0.6436, -0.4142), (-0.6436, 0.6436, -0.4142),
                     (-0.6436, -0.6436, -0.4142), (0.6436, -0.6436, -0.4142)])
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    spec = weights.BasisSpec(
        sky=sky.parse_sky_model("cie:12"),
        polynomial=fit.SkyPolynomial(legendre=np.array([1.6316, 1.9116, 2.2607]),
                                     weighting="angle"),
        directions=dirs, overcast_image=True, lamps_image=False)
    ours = weights.image_weights(spec, tl.suns, tl.b)
    idx = pd.DatetimeIndex([pd.Timestamp(t) for t in tl.times])
    sp = pvlib.solarposition.spa_python(idx, PHILLY["lat"], PHILLY["lon"], pressure=100000.0,
                                        temperature=25.0, delta_t=69.0)
    a = np.radians(sp["azimuth"].to_numpy())
    e = np.radians(sp["apparent_elevation"].to_numpy())
    suns = np.stack([np.sin(a) * np.cos(e), np.cos(a) * np.cos(e), np.sin(e)], axis=1)
    ref = weights.image_weights(spec, suns, np.full(len(tl), 0.7))
    assert ours.shape == (len(tl), 10)
    assert np.allclose(ours, ref, rtol=1e-9, atol=1e-12)


def test_timezone_as_offset_matches_iana_in_summer():
    a = build_timeline(**{**PHILLY, "tz": "-04:00"}, step_minutes=60)
    b = build_timeline(**PHILLY, step_minutes=60)
    assert [t.astimezone(parse_timezone("UTC")) for t in a.times] == \
        [t.astimezone(parse_timezone("UTC")) for t in b.times]
