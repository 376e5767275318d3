"""Per-frame weather (povsky.daylight.weatherframes): the file's site as the place, DST
frames on standard-time records, DNI = 0 -> no sun, a night hour -> no sun and no sky."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import numpy as np
import pvlib
import pytest
from weather_files import EST, epw_record, write_epw

from povsky.daylight.timeline import build_timeline
from povsky.daylight.weather import read_weather
from povsky.daylight.weatherframes import weather_frames, weather_timeline
from povsky.errors import PovskyError
from povsky.sky.perez import perez_sky

TMY3 = Path(pvlib.__file__).parent / "data" / "723170TYA.CSV"


def _day(tmp_path: Path, dni_at=None, dhi_at=None) -> Path:
    """21 June at 40 N 75 W, every hour DNI 600 DHI 100 (overrides by hour label)."""
    dni_at, dhi_at = dni_at or {}, dhi_at or {}
    recs = [epw_record(6, 21, h, dni=dni_at.get(h, 600.0), dhi=dhi_at.get(h, 100.0))
            for h in range(1, 25)]
    return write_epw(tmp_path / "day.epw", recs)


def test_the_file_gives_the_place_and_the_clock(tmp_path):
    wf = weather_timeline(_day(tmp_path), "2026-06-21", start="08:00", end="16:00",
                          step_minutes=60, sky_model=perez_sky)
    tl = wf.timeline
    assert (tl.latitude, tl.longitude) == (40.0, -75.0) and tl.place == "Testville"
    assert tl.times[0].utcoffset() == dt.timedelta(hours=-5)  # the file's standard time
    assert len(wf) == 9 and all(f.has_sun and f.sky.sky for f in wf)
    f = wf[4]  # 12:00 EST: between the records "12:00" (line 20) and "13:00" (line 21)
    assert f.lines == (20, 21) and f.dni == 600.0 and f.source("day.epw") == "day.epw:20,21"
    assert f.sky.beam_illuminance == pytest.approx(600.0 * f.sky.direct_efficacy / 1000)
    np.testing.assert_allclose(np.linalg.norm(f.sun), 1.0)


def test_dst_clock_uses_standard_time_records(tmp_path):
    path = _day(tmp_path, dni_at={13: 111.0, 14: 222.0})
    wf = weather_timeline(path, "2026-06-21", start="13:30", end="13:30",
                          tz="America/New_York", sky_model=perez_sky)
    f = wf[0]
    assert f.time.utcoffset() == dt.timedelta(hours=-4)  # EDT on the clock
    assert f.standard_time == dt.datetime(2026, 6, 21, 12, 30, tzinfo=EST)
    assert f.dni == 111.0 and f.lines == (21,)  # the record labelled 13:00 EST


def test_dni_zero_means_no_sun(tmp_path):
    path = _day(tmp_path, dni_at={h: 0.0 for h in range(1, 25)})
    wf = weather_timeline(path, "2026-06-21", start="10:00", end="14:00", step_minutes=60,
                          sky_model=perez_sky)
    assert not wf.has_sun.any() and np.all(wf.beam_illuminance == 0.0)
    assert all(f.sky.sky and f.sky.zenith_luminance > 0 for f in wf)  # the sky stays
    assert all(f.sky.bin == 1 for f in wf)  # epsilon = 1: overcast


def test_a_night_hour_has_no_sun_and_no_sky(tmp_path):
    # a (wrong) record with light at 02:00: the sun is down, so no sun and no sky
    path = _day(tmp_path, dni_at={2: 500.0}, dhi_at={2: 80.0})
    wf = weather_timeline(path, "2026-06-21", start="01:30", end="01:30", keep_night=True,
                          sky_model=perez_sky)
    f = wf[0]
    assert f.elevation < 0 and f.dni == 500.0  # the file's value is kept for the record
    assert f.night and not f.has_sun and not f.sky.sky and f.sky.scale == 0.0
    assert f.sky.beam_illuminance == 0.0 and f.sky.zenith_luminance == 0.0


def test_missing_record_a_frame_needs_names_file_and_line(tmp_path):
    path = _day(tmp_path, dni_at={15: 9999.0})
    with pytest.raises(PovskyError, match=r"day\.epw:23: the record 06-21 15:00 has no valid "
                       "DNI"):
        weather_timeline(path, "2026-06-21", start="13:00", end="15:00", step_minutes=30)
    # frames that do not need line 23 are fine
    assert len(weather_timeline(path, "2026-06-21", start="08:00", end="13:00")) == 6


def test_a_week_of_tmy3_weather():
    """7 days of Greensboro's typical year, hourly: the sky changes with the weather."""
    w = read_weather(TMY3)
    frames = []
    for day in range(1, 8):
        tl = build_timeline(f"2026-07-{day:02d}", w.site.latitude, w.site.longitude,
                            w.site.tz, step_minutes=60, altitude=w.site.elevation)
        frames.extend(weather_frames(tl, w, perez_sky).frames)
    assert len(frames) > 90
    bins = {f.sky.bin for f in frames}
    assert len(bins) >= 4  # clear, intermediate and overcast hours
    lz = np.array([f.sky.zenith_luminance for f in frames])
    assert np.all(np.isfinite(lz)) and np.all(lz > 0)
    noon = [f.sky.zenith_luminance for f in frames if f.standard_time.hour == 12]
    assert len(noon) == 7 and max(noon) > 1.3 * min(noon)  # the weather differs day to day
    # the frame's records are the file's: its DNI lies between its two records'
    f = frames[20]
    vals = [w.dni[np.flatnonzero(w.line == n)[0]] for n in f.lines]
    assert min(vals) - 1e-9 <= f.dni <= max(vals) + 1e-9
