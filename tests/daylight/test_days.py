"""Requests over several days (povsky.daylight.days): ranges, lists, the same time every day,
DST across a range, and the bad combinations, each refused naming its option."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest
from click.testing import CliRunner

from povsky.api.settings import day_timeline
from povsky.cli import main
from povsky.daylight.days import build_days_timeline, request_days
from povsky.daylight.timeline import build_timeline
from povsky.errors import ParameterError, PovskyError

NY = "America/New_York"


def _days(a: str, b: str) -> list[dt.date]:
    d0, d1 = dt.date.fromisoformat(a), dt.date.fromisoformat(b)
    return [d0 + dt.timedelta(days=k) for k in range((d1 - d0).days + 1)]


@pytest.mark.parametrize("span", [("2026-03-06", "2026-03-10"), ("2026-10-30", "2026-11-03")])
@pytest.mark.parametrize("step", [15.0, 45.0])
def test_range_is_each_days_timeline_over_dst(span, step):
    """A range over a DST change is exactly the one-day rule applied to each day in turn."""
    days = _days(*span)
    got = build_days_timeline(days, 39.95, -75.19, NY, step_minutes=step)
    want = [build_timeline(d, 39.95, -75.19, NY, step_minutes=step) for d in days]
    assert got.times == [t for one in want for t in one.times]
    assert [t.utcoffset() for t in got.times] == [t.utcoffset() for one in want
                                                  for t in one.times]
    np.testing.assert_allclose(got.suns, np.vstack([one.suns for one in want]), atol=1e-12)
    offsets = {t.utcoffset() for t in got.times}
    assert len(offsets) == 2  # the range does cross the change
    assert got.multi_day and got.days == tuple(days)


def test_range_with_start_and_end_over_dst():
    days = _days("2026-03-07", "2026-03-09")
    got = build_days_timeline(days, 39.95, -75.19, NY, "09:00", "10:00", 30)
    assert [f"{t:%m-%d %H:%M %Z}" for t in got.times] == [
        "03-07 09:00 EST", "03-07 09:30 EST", "03-07 10:00 EST",
        "03-08 09:00 EDT", "03-08 09:30 EDT", "03-08 10:00 EDT",
        "03-09 09:00 EDT", "03-09 09:30 EDT", "03-09 10:00 EDT"]


def test_same_time_every_day_across_dst():
    tl = day_timeline(date_from="2026-03-06", date_to="2026-03-10", time="12:00")
    assert [f"{t:%d %H:%M%z}" for t in tl.times] == [
        "06 12:00-0500", "07 12:00-0500", "08 12:00-0400", "09 12:00-0400", "10 12:00-0400"]
    # the same wall clock: 23 h of real time across the spring-forward night, so the sun of
    # 12:00 EDT is the sun of 11:00 EST, lower; on other days noon's sun climbs through March
    utc = [t.astimezone(dt.UTC) for t in tl.times]
    hours = [(b - a).total_seconds() / 3600 for a, b in zip(utc, utc[1:], strict=False)]
    assert hours == [24, 23, 24, 24]
    assert [d > 0 for d in np.diff(tl.elevation)] == [True, False, True, True]


def test_dates_list_and_a_year_hourly():
    tl = day_timeline(dates="2026-06-21,2026-12-21", step=60)
    assert {t.date() for t in tl.times} == {dt.date(2026, 6, 21), dt.date(2026, 12, 21)}
    assert tl.describe().startswith("2 days 2026-06-21 to 2026-12-21")
    year = day_timeline(date_from="2026-01-01", date_to="2026-12-31", step=60,
                        keep_night=True)
    assert len(year) == 8760  # 365 x 24 with the 23- and 25-hour DST days
    lit = day_timeline(date_from="2026-01-01", date_to="2026-12-31", step=60)
    assert 4300 < len(lit) < 4600 and np.all(lit.elevation > -1)


def test_a_skipped_time_in_a_range_names_time():
    with pytest.raises(PovskyError, match=r"--time: the local time 02:30 does not exist on "
                       r"2026-03-08"):
        day_timeline(date_from="2026-03-07", date_to="2026-03-09", time="02:30",
                     keep_night=True)


def test_polar_night_days_are_left_out_with_a_note():
    tl = day_timeline(date_from="2026-02-10", date_to="2026-02-20", lat=78.2, lon=15.6,
                      tz="Arctic/Longyearbyen", step=30)
    assert any("have no frame in daylight" in n for n in tl.notes)
    with pytest.raises(PovskyError, match="no daylight in any frame"):
        day_timeline(date_from="2026-12-01", date_to="2026-12-05", lat=78.2, lon=15.6,
                     tz="Arctic/Longyearbyen")


@pytest.mark.parametrize("given, parameter, words", [
    ({"date": "2026-06-01", "date_from": "2026-06-01", "date_to": "2026-06-02"}, "date_from",
     "not both"),
    ({"date": "2026-06-01", "dates": "2026-06-02"}, "dates", "not both"),
    ({"dates": "2026-06-02", "date_from": "2026-06-01"}, "dates", "not both"),
    ({"date_from": "2026-06-07", "date_to": "2026-06-01"}, "date_to", "before"),
    ({"date_from": "2026-01-01", "date_to": "2027-01-02"}, "date_to", "367 days"),
    ({"date_from": "2026-13-01", "date_to": "2026-12-01"}, "date_from", "not a valid date"),
    ({"date_from": "2026-06-01"}, "date_to", "both ends"),
    ({"date_to": "2026-06-01"}, "date_from", "both ends"),
    ({"dates": "2026-06-02,2026-06-01"}, "dates", "must increase"),
    ({"dates": "2026-06-02,,2026-06-04"}, "dates", "separated by commas"),
    ({"dates": "2026-06-02,tomorrow"}, "dates", "not a valid date"),
])
def test_bad_combinations_name_the_option(given, parameter, words):
    with pytest.raises(ParameterError, match=words) as err:
        request_days(**{k: given.get(k) for k in ("date", "dates", "date_from", "date_to")})
    assert err.value.parameter == parameter


def test_time_with_start_is_refused():
    with pytest.raises(ParameterError) as err:
        day_timeline(date_from="2026-06-01", date_to="2026-06-02", time="12:00", start="10:00")
    assert err.value.parameter == "time"


def test_cloudiness_csv_needs_dates_over_several_days(tmp_path):
    csv = tmp_path / "b.csv"
    csv.write_text("time,b\n2026-06-01T06:00,1\n12:00,0.5\n")
    with pytest.raises(PovskyError, match=r"b.csv:3: '12:00' names no day"):
        day_timeline(date_from="2026-06-01", date_to="2026-06-02", cloudiness=str(csv))
    csv.write_text("time,b\n2026-06-01T00:00,1\n2026-06-03T00:00,0\n")
    tl = day_timeline(date_from="2026-06-01", date_to="2026-06-02", cloudiness=str(csv),
                      step=60)
    assert np.all(np.diff(tl.b) < 0) and 0.5 < tl.b[0] <= 1 and 0 <= tl.b[-1] < 0.5


@pytest.mark.parametrize("args, flag", [
    (["--date", "2026-06-01", "--from", "2026-06-01", "--to", "2026-06-03"], "--from"),
    (["--from", "2026-06-09", "--to", "2026-06-01"], "--to"),
    (["--from", "2026-01-01", "--to", "2027-06-01"], "--to"),
    (["--from", "June", "--to", "2026-06-01"], "--from"),
    (["--dates", "2026-06-01", "--time", "12:00", "--start", "10:00"], "--time"),
])
def test_cli_names_the_flag(args, flag, tmp_path):
    result = CliRunner().invoke(main, ["plan", *args])
    assert result.exit_code != 0
    assert result.output.startswith(f"povsky: error: {flag}: "), result.output
    assert "Traceback" not in result.output


def test_still_and_view_refuse_several_days(tmp_path):
    from povsky import api

    with pytest.raises(ParameterError) as err:
        api.still(tmp_path / "x.povsky", output=tmp_path / "a.png", time="12:00",
                  date_from="2026-06-01")
    assert err.value.parameter == "date_from"
