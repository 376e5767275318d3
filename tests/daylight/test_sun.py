"""Sun position (NREL SPA), sunrise/sunset, polar day/night, input validation."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pandas as pd
import pvlib
import pytest

from povsky.daylight.frames import compass_to_math
from povsky.daylight.sun import (
    HORIZON_DEG,
    check_location,
    local_datetime,
    parse_timezone,
    solar_position,
    sun_vectors,
    sunrise_sunset,
    timezone_name,
)
from povsky.errors import PovskyError

PHILLY = (39.95, -75.19, "America/New_York")


def test_nrel_spa_test_case():
    """Reda & Andreas (2004) / spa_tester.c: topocentric zenith 50.111622, azimuth 194.340241.

    The topocentric zenith there includes refraction: it is pvlib's ``apparent_zenith``
    (its ``zenith``, 50.127954, is 0.016 deg off and would fail the 0.001 deg tolerance).
    """
    t = dt.datetime(2003, 10, 17, 12, 30, 30, tzinfo=parse_timezone("UTC-7"))
    pos = solar_position([t], 39.742476, -105.1786, altitude=1830.14, pressure=820,
                         temperature=11, delta_t=67)
    assert abs(pos.apparent_zenith[0] - 50.111622) < 1e-3
    assert abs(pos.azimuth[0] - 194.340241) < 1e-3
    assert abs((90 - pos.true_elevation[0]) - 50.111622) > 1e-2  # geometric is the wrong one


def test_solar_position_is_vectorised_and_vectors_match_frames():
    zone = parse_timezone("Europe/Berlin")
    times = [dt.datetime(2026, 6, 21, h, m, tzinfo=zone) for h in range(4, 22) for m in (0, 30)]
    pos = solar_position(times, 52.5, 13.4)
    one = [solar_position(t, 52.5, 13.4) for t in times[::7]]
    assert np.allclose(pos.elevation[::7], [p.elevation[0] for p in one])
    assert np.allclose(pos.azimuth[::7], [p.azimuth[0] for p in one])
    v = pos.vectors
    assert v.shape == (len(times), 3)
    assert np.allclose(np.linalg.norm(v, axis=1), 1)
    assert np.allclose(v, compass_to_math(pos.azimuth, pos.elevation))
    # morning sun in the east (x > 0), noon sun in the south (y < 0) at 52.5 N
    assert v[times.index(dt.datetime(2026, 6, 21, 6, 0, tzinfo=zone)), 0] > 0
    assert v[times.index(dt.datetime(2026, 6, 21, 13, 0, tzinfo=zone)), 1] < 0
    assert np.allclose(sun_vectors(90.0, 0.0), [1, 0, 0], atol=1e-12)


def test_philadelphia_sunrise_sunset_june():
    st = sunrise_sunset("2026-06-21", *PHILLY)
    assert st.kind == "normal"
    rise = dt.datetime(2026, 6, 21, 5, 33, tzinfo=parse_timezone(PHILLY[2]))
    sset = dt.datetime(2026, 6, 21, 20, 33, tzinfo=parse_timezone(PHILLY[2]))
    assert abs((st.sunrise - rise).total_seconds()) < 120
    assert abs((st.sunset - sset).total_seconds()) < 120
    assert st.sunrise.utcoffset() == dt.timedelta(hours=-4)  # EDT
    # the crossings really are at the almanac horizon
    pos = solar_position([st.sunrise, st.sunset], PHILLY[0], PHILLY[1])
    assert np.allclose(pos.true_elevation, HORIZON_DEG, atol=2e-3)
    # and agree with pvlib's closed-form SPA rise/set to within 20 s
    ref = pvlib.solarposition.sun_rise_set_transit_spa(
        pd.DatetimeIndex([pd.Timestamp("2026-06-21 12:00", tz=PHILLY[2])]), PHILLY[0], PHILLY[1])
    assert abs((pd.Timestamp(st.sunrise) - ref["sunrise"].iloc[0]).total_seconds()) < 20
    assert abs((pd.Timestamp(st.sunset) - ref["sunset"].iloc[0]).total_seconds()) < 20


def test_dst_days_have_sunrise_and_sunset():
    for date in ("2026-03-08", "2026-11-01"):  # US DST starts / ends
        st = sunrise_sunset(date, *PHILLY)
        assert st.kind == "normal" and st.sunrise < st.transit < st.sunset
        assert 9 < (st.sunset - st.sunrise).total_seconds() / 3600 < 12


@pytest.mark.parametrize("lat,date,kind", [(78, "2026-06-21", "polar_day"),
                                           (78, "2026-12-21", "polar_night"),
                                           (-78, "2026-06-21", "polar_night"),
                                           (-78, "2026-12-21", "polar_day")])
def test_polar_day_and_night(lat, date, kind):
    st = sunrise_sunset(date, lat, 15.0, "UTC")
    assert st.kind == kind
    assert st.sunrise is None and st.sunset is None
    assert st.has_daylight == (kind == "polar_day")
    assert kind.replace("_", " ") in st.notes[0]


def test_midnight_sun_ending_day_does_not_crash():
    # 68 N in late July: the sun sets after midnight and rises ~1.7 h later
    st = sunrise_sunset("2026-07-20", 68.0, -75.19, "America/New_York")
    assert st.kind == "normal"
    assert st.sunset < st.sunrise  # the last set of the day is the early-morning one
    assert st.day_start == st.midnight and st.day_end == st.next_midnight


@pytest.mark.parametrize("lat,lon,option", [(91, 0, "lat"), (-90.5, 0, "lat"),
                                            (0, 181, "lon"), (0, -180.01, "lon"),
                                            (float("nan"), 0, "lat"), ("x", 0, "lat")])
def test_bad_location(lat, lon, option):
    with pytest.raises(PovskyError, match=option):
        check_location(lat, lon)
    with pytest.raises(PovskyError, match=option):
        sunrise_sunset("2026-06-21", lat, lon, "UTC")


@pytest.mark.parametrize("text", ["Mars/Olympus_Mons", "", "+25:00", "UTC+99", "../etc/passwd"])
def test_bad_timezone(text):
    with pytest.raises(PovskyError, match="tz"):
        parse_timezone(text)


@pytest.mark.parametrize("text,hours", [("+02:00", 2), ("UTC-7", -7), ("GMT+5:30", 5.5),
                                        ("-0330", -3.5), ("UTC", 0), ("Z", 0)])
def test_offset_timezones(text, hours):
    zone = parse_timezone(text)
    assert zone.utcoffset(None) == dt.timedelta(hours=hours)


def test_timezone_names_and_dst():
    assert timezone_name(parse_timezone("+05:30")) == "UTC+05:30"
    assert timezone_name(parse_timezone("Europe/Berlin")) == "Europe/Berlin"
    summer = local_datetime("2026-07-01", "12:00", "Europe/Berlin")
    winter = local_datetime("2026-01-01", "12:00", "Europe/Berlin")
    assert summer.utcoffset() == dt.timedelta(hours=2)
    assert winter.utcoffset() == dt.timedelta(hours=1)
    with pytest.raises(PovskyError, match="does not exist"):  # skipped by the spring change
        local_datetime("2026-03-08", "02:30", "America/New_York", option="--start")
    with pytest.raises(PovskyError, match="date"):
        local_datetime("2026-02-30", "12:00", "UTC")
    with pytest.raises(PovskyError, match="--time"):
        local_datetime("2026-02-03", "24:10", "UTC")
