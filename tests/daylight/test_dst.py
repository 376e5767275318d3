"""Days with a DST change: frames step in real elapsed time from --start to --end, wall-clock
times the change skips are refused naming the option, repeated ones mean the first occurrence.

Expected frames are written out by hand as (wall clock, UTC offset in hours), from the zones'
rules: America/New_York 02:00 EST -> 03:00 EDT on 2026-03-08, 02:00 EDT -> 01:00 EST on
2026-11-01; Europe/Berlin 02:00 CET -> 03:00 CEST on 2026-03-29, 03:00 CEST -> 02:00 CET on
2026-10-25; Australia/Sydney (DST from the first Sunday of October to the first Sunday of April)
02:00 AEST -> 03:00 AEDT on 2026-10-04, 03:00 AEDT -> 02:00 AEST on 2026-04-05.
"""

from __future__ import annotations

import datetime as dt
from zoneinfo import ZoneInfo

import numpy as np
import pytest

from povsky.daylight.sun import solar_position
from povsky.daylight.timeline import build_timeline
from povsky.errors import PovskyError

PLACES = {
    "America/New_York": (39.95, -75.19),
    "Europe/Berlin": (52.52, 13.405),
    "Australia/Sydney": (-33.87, 151.21),
}
SPRING = {"America/New_York": "2026-03-08", "Europe/Berlin": "2026-03-29",
          "Australia/Sydney": "2026-10-04"}
FALL = {"America/New_York": "2026-11-01", "Europe/Berlin": "2026-10-25",
        "Australia/Sydney": "2026-04-05"}


def night(tz: str, date: str, start, end, step=30.0, **kw):
    lat, lon = PLACES[tz]
    return build_timeline(date, lat, lon, tz, start, end, step, keep_night=True, **kw)


def expected(date: str, frames: list[tuple[str, float]]) -> list[dt.datetime]:
    """Aware datetimes from (HH:MM, UTC offset in hours) on ``date``."""
    day = dt.date.fromisoformat(date)
    out = []
    for clock, hours in frames:
        h, m = map(int, clock.split(":"))
        out.append(dt.datetime(day.year, day.month, day.day, h, m,
                               tzinfo=dt.timezone(dt.timedelta(hours=hours))))
    return out


def utc(times: list[dt.datetime]) -> list[dt.datetime]:
    """The instants (aware datetimes in a zone's repeated hour never compare equal to ones in
    another tzinfo, PEP 495, so compare in UTC)."""
    return [t.astimezone(dt.UTC) for t in times]


def shown(times: list[dt.datetime]) -> list[str]:
    """What the user reads: local wall clock with its UTC offset."""
    return [t.isoformat(timespec="minutes") for t in times]


# --------------------------------------------------------------------------------------------
# frames


@pytest.mark.parametrize("tz,start,end,frames", [
    ("America/New_York", "01:30", "03:30", [("01:30", -5), ("03:00", -4), ("03:30", -4)]),
    ("America/New_York", "00:30", "04:00",
     [("00:30", -5), ("01:00", -5), ("01:30", -5), ("03:00", -4), ("03:30", -4),
      ("04:00", -4)]),
    ("Europe/Berlin", "01:30", "03:30", [("01:30", 1), ("03:00", 2), ("03:30", 2)]),
    ("Australia/Sydney", "01:00", "03:30",
     [("01:00", 10), ("01:30", 10), ("03:00", 11), ("03:30", 11)]),
])
def test_spring_forward_frames_step_in_real_time_and_stop_at_end(tz, start, end, frames):
    tl = night(tz, SPRING[tz], start, end)
    want = expected(SPRING[tz], frames)
    assert utc(tl.times) == utc(want)  # equal instants ...
    assert shown(tl.times) == shown(want)  # ... shown with the local clock and its offset
    gaps = {b - a for a, b in zip(utc(tl.times), utc(tl.times)[1:], strict=False)}
    assert gaps == {dt.timedelta(minutes=30)}
    assert all(t.tzinfo is ZoneInfo(tz) for t in tl.times)


@pytest.mark.parametrize("tz,start,end,frames", [
    ("America/New_York", "00:30", "03:30",
     [("00:30", -4), ("01:00", -4), ("01:30", -4), ("01:00", -5), ("01:30", -5),
      ("02:00", -5), ("02:30", -5), ("03:00", -5), ("03:30", -5)]),
    ("Europe/Berlin", "01:30", "03:30",
     [("01:30", 2), ("02:00", 2), ("02:30", 2), ("02:00", 1), ("02:30", 1), ("03:00", 1),
      ("03:30", 1)]),
    ("Australia/Sydney", "01:30", "03:30",
     [("01:30", 11), ("02:00", 11), ("02:30", 11), ("02:00", 10), ("02:30", 10),
      ("03:00", 10), ("03:30", 10)]),
])
def test_fall_back_frames_cover_the_repeated_hour_twice_and_reach_end(tz, start, end, frames):
    tl = night(tz, FALL[tz], start, end)
    want = expected(FALL[tz], frames)
    assert utc(tl.times) == utc(want)
    assert shown(tl.times) == shown(want)
    gaps = {b - a for a, b in zip(utc(tl.times), utc(tl.times)[1:], strict=False)}
    assert gaps == {dt.timedelta(minutes=30)}
    # the doubled wall-clock times are told apart by fold and by their abbreviation
    first, second = tl.times[1], tl.times[3] if tz == "America/New_York" else tl.times[4]
    assert (first.fold, second.fold) == (0, 1)
    assert first.tzname() != second.tzname()


@pytest.mark.parametrize("tz", sorted(PLACES))
def test_whole_dst_days_have_23_and_25_hourly_frames_within_the_day(tz):
    spring = night(tz, SPRING[tz], "00:00", "23:45", step=60)
    fall = night(tz, FALL[tz], "00:00", "23:45", step=60)
    assert len(spring) == 23 and len(fall) == 25
    for tl, date in ((spring, SPRING[tz]), (fall, FALL[tz])):
        assert all(t.date() == dt.date.fromisoformat(date) for t in tl.times)
        assert shown(tl.times)[0].startswith(f"{date}T00:00")
        assert shown(tl.times)[-1].startswith(f"{date}T23:00")
    clocks = [t.strftime("%H") for t in spring.times]
    assert "02" not in clocks and len(set(clocks)) == 23  # 02:00-02:59 is skipped
    hours = [t.strftime("%H") for t in fall.times]
    repeated = "01" if tz == "America/New_York" else "02"
    assert hours.count(repeated) == 2 and len(set(hours)) == 24


def test_sun_positions_follow_the_real_instants():
    tl = night("America/New_York", FALL["America/New_York"], "00:30", "03:30")
    pos = solar_position([t.astimezone(dt.UTC) for t in tl.times], *PLACES["America/New_York"])
    assert np.allclose(tl.azimuth, pos.azimuth) and np.allclose(tl.elevation, pos.elevation)
    assert len(set(np.round(tl.azimuth, 6))) == len(tl)  # the two 01:00 are different suns


def test_repeated_wall_time_means_its_first_occurrence():
    tz, date = "America/New_York", FALL["America/New_York"]
    tl = night(tz, date, "01:00", "01:30")
    assert shown(tl.times) == shown(expected(date, [("01:00", -4), ("01:30", -4)]))
    one = night(tz, date, "01:30", "01:30")
    assert shown(one.times) == [f"{date}T01:30-04:00"]
    # an aware end with fold=1 reaches the second 01:30
    second = dt.datetime(2026, 11, 1, 1, 30, tzinfo=ZoneInfo(tz), fold=1)
    tl = night(tz, date, "01:00", second)
    assert shown(tl.times)[-1] == f"{date}T01:30-05:00" and len(tl) == 4
    # "01:30 to 01:10" is backwards (both first occurrences), even though 01:10 EST is later
    with pytest.raises(PovskyError, match="--start 01:30 is after --end 01:10"):
        night(tz, date, "01:30", "01:10")


def test_default_start_is_on_the_clock_grid_on_dst_days():
    for tz in sorted(PLACES):
        for date in (SPRING[tz], FALL[tz]):
            lat, lon = PLACES[tz]
            tl = build_timeline(date, lat, lon, tz, step_minutes=15)
            st = tl.sun_times
            assert tl.times[0] >= st.sunrise and tl.times[-1] <= st.sunset
            assert tl.times[0] - st.sunrise < dt.timedelta(minutes=15)
            assert all(t.minute % 15 == 0 and t.second == 0 for t in tl.times)
            offsets = {t.utcoffset() for t in tl.times}
            assert len(offsets) == 1  # the changes are at night


def test_a_normal_day_is_unchanged():
    tz = ZoneInfo("America/New_York")
    tl = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York", "07:00", "11:45", 15)
    want = [dt.datetime(2026, 6, 21, 7, 0, tzinfo=tz) + dt.timedelta(minutes=15 * i)
            for i in range(20)]
    assert tl.times == want and shown(tl.times) == shown(want)
    assert all(s.endswith("-04:00") for s in shown(tl.times))
    full = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York", "00:00", "23:45",
                          60, keep_night=True)
    assert [t.hour for t in full.times] == list(range(24))
    winter = build_timeline("2026-01-15", 52.52, 13.405, "Europe/Berlin", step_minutes=30)
    assert all(s.endswith("+01:00") for s in shown(winter.times))
    assert winter.times[0].strftime("%H:%M") == "08:30"  # sunrise 08:12 CET


# --------------------------------------------------------------------------------------------
# wall-clock times the change skips


@pytest.mark.parametrize("tz,clock", [
    ("America/New_York", "02:30"), ("America/New_York", "02:00"),
    ("America/New_York", "02:59"), ("Europe/Berlin", "02:15"), ("Australia/Sydney", "02:45"),
])
def test_time_in_the_gap_is_refused_naming_start(tz, clock):
    with pytest.raises(PovskyError) as err:
        night(tz, SPRING[tz], clock, "05:00")
    msg = str(err.value)
    assert msg.startswith("--start: ")
    assert f"{clock} does not exist on {SPRING[tz]}" in msg and tz in msg
    assert "because of the DST change" in msg
    assert "the clocks jump from 02:00 to 03:00" in msg


def test_end_in_the_gap_is_refused_naming_end():
    with pytest.raises(PovskyError, match=r"^--end: the local time 02:30 does not exist on "
                       r"2026-03-08 in America/New_York because of the DST change"):
        night("America/New_York", "2026-03-08", "01:00", "02:30")


def test_still_time_in_the_gap_is_refused_naming_time():
    with pytest.raises(PovskyError, match=r"^--time: the local time 02:30 does not exist on "
                       r"2026-03-08 in America/New_York because of the DST change"):
        night("America/New_York", "2026-03-08", "02:30", "02:30", start_option="--time",
              end_option="--time")


def test_naive_or_aware_datetime_in_the_gap_is_refused():
    zone = ZoneInfo("America/New_York")
    with pytest.raises(PovskyError, match="^--start: .*02:30 does not exist"):
        night("America/New_York", "2026-03-08", dt.datetime(2026, 3, 8, 2, 30), "05:00")
    with pytest.raises(PovskyError, match="^--end: .*02:10 does not exist"):
        night("America/New_York", "2026-03-08", "01:00",
              dt.datetime(2026, 3, 8, 2, 10, tzinfo=zone, fold=1))


def test_the_edges_of_the_gap_exist():
    tl = night("America/New_York", "2026-03-08", "01:59", "03:00", step=1)
    assert shown(tl.times) == ["2026-03-08T01:59-05:00", "2026-03-08T03:00-04:00"]


def test_fall_back_day_has_no_gap():
    tl = night("Europe/Berlin", FALL["Europe/Berlin"], "02:30", "02:30")
    assert shown(tl.times) == ["2026-10-25T02:30+02:00"]


def test_cloudiness_csv_row_in_the_gap_names_file_and_line(tmp_path):
    p = tmp_path / "b.csv"
    p.write_text("time,b\n01:00,0.5\n02:30,0.7\n")
    with pytest.raises(PovskyError) as err:
        night("America/New_York", "2026-03-08", "01:00", "04:00", cloudiness=p)
    assert str(err.value).startswith(f"{p}:3: the local time 02:30 does not exist")
    assert "DST change" in str(err.value)


def test_cloudiness_csv_across_the_repeated_hour(tmp_path):
    p = tmp_path / "b.csv"
    p.write_text("01:00,0\n01:30,0.5\n01:00,1\n")
    with pytest.raises(PovskyError, match=r"b.csv:3: times must increase.*first occurrence.*"
                       r"2026-11-01T01:00-05:00"):
        night("America/New_York", "2026-11-01", "00:30", "03:30", cloudiness=p)
    p.write_text("01:00,0\n2026-11-01T01:00-05:00,1\n")
    tl = night("America/New_York", "2026-11-01", "00:30", "03:30", cloudiness=p)
    b = dict(zip(shown(tl.times), tl.b, strict=True))
    assert b["2026-11-01T01:00-04:00"] == 0 and b["2026-11-01T01:30-04:00"] == 0.5
    assert b["2026-11-01T01:00-05:00"] == 1 and b["2026-11-01T03:30-05:00"] == 1


def test_clock_labels_show_the_local_time_and_zone():
    from povsky.compose.label import label_text

    tl = night("America/New_York", FALL["America/New_York"], "00:30", "02:00")
    assert [label_text(t) for t in tl.times] == [
        "00:30 EDT", "01:00 EDT", "01:30 EDT", "01:00 EST", "01:30 EST", "02:00 EST"]
