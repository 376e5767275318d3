"""Weather files (povsky.daylight.weather): pvlib's real TMY3/TMY2 files against their raw
text, small EPW files written here, the hour-ending labelling and the half-hour rule, DST,
missing and invalid records naming file:line."""

from __future__ import annotations

import datetime as dt
from pathlib import Path
from zoneinfo import ZoneInfo

import numpy as np
import pvlib
import pytest
from weather_files import EPW_HEADER, EST, epw_record, write_epw

from povsky.daylight.weather import read_weather, sniff_format
from povsky.errors import PovskyError

DATA = Path(pvlib.__file__).parent / "data"
TMY3 = DATA / "723170TYA.CSV"  # Greensboro NC, UTC-5
TMY3_AK = DATA / "703165TY.csv"  # Sand Point AK, UTC-9
TMY2 = DATA / "12839.tm2"  # Miami FL, UTC-5
def june_day(tmp_path: Path, name: str = "day.epw") -> Path:
    """21-22 June, 48 hours: DNI = 10 * hour label + 1000 * (day - 21), DHI = hour label."""
    recs = [epw_record(6, d, h, dni=10.0 * h + 1000 * (d - 21) if d == 21 else 5.0 * h,
                       dhi=float(h) + (100 if d == 22 else 0))
            for d in (21, 22) for h in range(1, 25)]
    return write_epw(tmp_path / name, recs)


@pytest.fixture(scope="module")
def tmy3():
    return read_weather(TMY3)


@pytest.fixture(scope="module")
def tmy2():
    return read_weather(TMY2)  # pvlib's TMY2 reader parses field by field: a few seconds


def head_of(path: Path, lines: int, out: Path) -> Path:
    """The first ``lines`` lines of a weather file (a short file reads fast)."""
    out.write_text("\n".join(path.read_text().split("\n")[:lines]) + "\n")
    return out


def raw_lines(path: Path) -> list[str]:
    return path.read_text(encoding="latin-1").split("\n")


# --------------------------------------------------------------------------------------------
# pvlib's real files against their raw text


def test_tmy3_first_records_match_the_raw_text(tmy3):
    w = tmy3
    assert w.format == "tmy3" and len(w) == 8760 and w.whole_year
    s = w.site
    assert (s.latitude, s.longitude, s.utc_offset, s.elevation) == (36.1, -79.95, -5.0, 273.0)
    assert "GREENSBORO" in s.name and s.tz == EST
    lines = raw_lines(TMY3)
    for i in (0, 1, 9, 10, 11, 4000, 8759):
        cells = lines[w.line[i] - 1].split(",")
        month, day, _year = (int(v) for v in cells[0].split("/"))
        assert (w.month[i], w.day[i], w.hour[i]) == (month, day, int(cells[1][:2]))
        assert (w.ghi[i], w.dni[i], w.dhi[i]) == (float(cells[4]), float(cells[7]),
                                                   float(cells[10]))
        assert (w.temperature[i], w.dew_point[i]) == (float(cells[31]), float(cells[34]))
    assert w.line[0] == 3 and w.hour[0] == 1 and w.hour[-1] == 24  # 01:00 .. 24:00


def test_tmy3_alaska_offset():
    w = read_weather(TMY3_AK)
    assert w.site.utc_offset == -9.0 and w.site.tz.utcoffset(None) == dt.timedelta(hours=-9)
    cells = raw_lines(TMY3_AK)[w.line[12] - 1].split(",")
    assert (w.dni[12], w.dhi[12]) == (float(cells[7]), float(cells[10]))


def test_tmy2_first_records_match_the_raw_text(tmy2):
    w = tmy2
    assert w.format == "tmy2" and len(w) == 8760
    assert w.site.utc_offset == -5 and w.site.name == "MIAMI"
    assert w.site.latitude == pytest.approx(25.8) and w.site.longitude == pytest.approx(-80.2667,
                                                                                        abs=1e-3)
    lines = raw_lines(TMY2)
    for i in (0, 8, 9, 12, 5000):
        line = lines[w.line[i] - 1]
        # TMY2 fixed columns (NREL TMY2 manual): month 4-5, day 6-7, hour 8-9, GHI 18-21,
        # DNI 24-27, DHI 30-33, dry bulb 68-71 and dew point 74-77 in tenths of deg C
        assert (w.month[i], w.day[i], w.hour[i]) == (int(line[3:5]), int(line[5:7]),
                                                      int(line[7:9]))
        assert (w.ghi[i], w.dni[i], w.dhi[i]) == (int(line[17:21]), int(line[23:27]),
                                                   int(line[29:33]))
        assert w.temperature[i] == pytest.approx(int(line[67:71]) / 10)
        assert w.dew_point[i] == pytest.approx(int(line[73:77]) / 10)
    # the record at line 10 is 1 January, hour 9 (08:00-09:00 EST): GHI 49, DNI 0, DHI 64
    assert w.line[8] == 10 and (w.hour[8], w.ghi[8], w.dni[8], w.dhi[8]) == (9, 49, 0, 64)


def test_pvlib_timestamps_differ_and_povsky_ignores_them(tmp_path):
    """pvlib 0.16 indexes EPW and TMY2 records by the hour's start, TMY3 by its end: the
    reason povsky reads month/day/hour from the columns instead."""
    short3 = head_of(TMY3, 30, tmp_path / "short.csv")
    short2 = head_of(TMY2, 30, tmp_path / "short.tm2")
    d3, _ = pvlib.iotools.read_tmy3(short3, map_variables=True)
    d2, _ = pvlib.iotools.read_tmy2(str(short2))
    assert d3.index[0].hour == 1  # "01:00" -> 01:00
    assert d2.index[0].hour == 0  # hour 1 -> 00:00
    assert read_weather(short3).hour[0] == read_weather(short2).hour[0] == 1


def test_epw_reading_against_the_raw_text(tmp_path):
    path = june_day(tmp_path)
    w = read_weather(path)
    assert w.format == "epw" and len(w) == 48 and not w.whole_year
    assert w.site.name == "Testville" and w.site.utc_offset == -5.0
    assert w.site.elevation == 100.0 and w.site.latitude == 40.0
    lines = raw_lines(path)
    for i in (0, 12, 47):
        cells = lines[w.line[i] - 1].split(",")
        assert (w.month[i], w.day[i], w.hour[i]) == tuple(int(c) for c in cells[1:4])
        assert (w.ghi[i], w.dni[i], w.dhi[i]) == tuple(float(c) for c in cells[13:16])
        assert (w.temperature[i], w.dew_point[i]) == (float(cells[6]), float(cells[7]))
    assert w.line[0] == 9  # 8 header lines
    d, _ = pvlib.iotools.read_epw(str(path))
    assert d.index[0].hour == 0 and w.hour[0] == 1  # pvlib: the hour's start


def test_sniff_format():
    assert sniff_format(TMY3.read_text()) == "tmy3"
    assert sniff_format(TMY2.read_text()) == "tmy2"
    assert sniff_format("\n".join(EPW_HEADER)) == "epw"
    assert sniff_format("time,b\n12:00,1\n") is None


# --------------------------------------------------------------------------------------------
# hour labelling and interpolation


def test_half_hour_rule_on_epw(tmp_path):
    """The record labelled h is the mean over (h-1, h], placed at h-0:30: a frame at 12:30
    LST gets exactly the record labelled 13:00; 13:00 the mean of 13:00 and 14:00."""
    w = read_weather(june_day(tmp_path))
    t = [dt.datetime(2026, 6, 21, 12, 30, tzinfo=EST), dt.datetime(2026, 6, 21, 13, 0,
                                                                      tzinfo=EST),
         dt.datetime(2026, 6, 21, 13, 15, tzinfo=EST)]
    s = w.at(t)
    assert s.dni[0] == 130.0 and s.dhi[0] == 13.0  # exactly the record "13:00"
    assert s.lines[0] == (9 + 12,)
    assert s.dni[1] == pytest.approx(135.0) and s.lines[1] == (21, 22)
    assert s.weights[1] == pytest.approx((0.5, 0.5))
    assert s.dni[2] == pytest.approx(137.5)


def test_half_hour_rule_on_tmy3(tmy3):
    w = tmy3
    # 1 January: records 01:00.. at lines 3..; 12:30 EST is exactly the record "13:00"
    s = w.at([dt.datetime(2026, 1, 1, 12, 30, tzinfo=EST)])
    i = 12  # hour label 13
    assert w.hour[i] == 13 and s.lines[0] == (int(w.line[i]),)
    assert s.dni[0] == w.dni[i] and s.dhi[0] == w.dhi[i]


def test_midnight_and_the_year_wrap(tmy3):
    w = tmy3
    # 23:45 on 31 December: between 31 Dec "24:00" (23:30) and 1 Jan "01:00" (00:30, wrap)
    s = w.at([dt.datetime(2026, 12, 31, 23, 45, tzinfo=EST)])
    assert s.lines[0] == (int(w.line[-1]), int(w.line[0]))
    assert s.weights[0] == pytest.approx((0.75, 0.25))
    # 00:15 on 1 January: 0.75 of the way from 31 Dec 24:00 to 1 Jan 01:00
    s = w.at([dt.datetime(2026, 1, 1, 0, 15, tzinfo=EST)])
    assert s.lines[0] == (int(w.line[-1]), int(w.line[0]))
    assert s.weights[0] == pytest.approx((0.25, 0.75))


def test_dst_frames_convert_to_standard_time(tmp_path):
    """13:30 EDT (America/New_York in June) is 12:30 EST: the record labelled 13:00."""
    w = read_weather(june_day(tmp_path))
    ny = ZoneInfo("America/New_York")
    s = w.at([dt.datetime(2026, 6, 21, 13, 30, tzinfo=ny)])
    assert s.standard_times[0] == dt.datetime(2026, 6, 21, 12, 30, tzinfo=EST)
    assert s.dni[0] == 130.0 and s.lines[0] == (21,)
    # the same wall clock read as standard time would take the record labelled 14:00
    assert w.at([dt.datetime(2026, 6, 21, 13, 30, tzinfo=EST)]).dni[0] == 140.0


def test_edges_of_a_short_file(tmp_path):
    w = read_weather(june_day(tmp_path))
    first = w.at([dt.datetime(2026, 6, 21, 0, 10, tzinfo=EST)])
    assert first.lines[0] == (9,) and first.dni[0] == 10.0  # held within its own hour
    with pytest.raises(PovskyError, match=r"day\.epw has no record for 2026-06-20 23:00"):
        w.at([dt.datetime(2026, 6, 20, 23, 0, tzinfo=EST)])
    with pytest.raises(PovskyError, match="06-21 01:00 to 06-22 24:00"):
        w.at([dt.datetime(2026, 6, 23, 1, 0, tzinfo=EST)])


def test_feb_29_uses_feb_28(tmp_path):
    recs = [epw_record(2, 28, h, dni=float(h), dhi=1.0) for h in range(1, 25)]
    w = read_weather(write_epw(tmp_path / "feb.epw", recs))
    s = w.at([dt.datetime(2028, 2, 29, 12, 30, tzinfo=EST)])
    assert s.dni[0] == 13.0


def test_gap_in_the_records_is_named(tmp_path):
    recs = [epw_record(6, 21, h, dni=1.0, dhi=1.0) for h in (10, 11, 14, 15)]
    w = read_weather(write_epw(tmp_path / "gap.epw", recs))
    assert w.at([dt.datetime(2026, 6, 21, 10, 0, tzinfo=EST)]).dni[0] == 1.0
    with pytest.raises(PovskyError, match=r"gap\.epw:11: the record 06-21 14:00 does not "
                       r"follow 06-21 11:00 \(line 10\)"):
        w.at([dt.datetime(2026, 6, 21, 12, 0, tzinfo=EST)])


# --------------------------------------------------------------------------------------------
# missing and invalid records, files that are no weather file


@pytest.mark.parametrize(("dni", "dhi", "why"), [
    (9999, 100, "DNI: it is 9999, the missing-value code"),
    (-5, 100, "DNI: it is -5, negative"),
    (300, 99999, "DHI: it is 99999, the missing-value code"),
    (300, float("nan"), "DHI: it is not a number"),
    (3000, 100, "more than the sun gives"),
])
def test_invalid_record_names_file_and_line(tmp_path, dni, dhi, why):
    recs = [epw_record(6, 21, h, dni=100.0, dhi=50.0) for h in range(10, 16)]
    recs[2] = epw_record(6, 21, 12, dni=dni, dhi=dhi, ghi=100.0)  # line 8 + 3 = 11
    w = read_weather(write_epw(tmp_path / "bad.epw", recs))
    ok = w.at([dt.datetime(2026, 6, 21, 10, 0, tzinfo=EST)])  # does not need line 11
    assert ok.dni[0] == 100.0
    with pytest.raises(PovskyError) as err:
        w.at([dt.datetime(2026, 6, 21, 11, 30, tzinfo=EST)])
    text = str(err.value)
    assert f"{tmp_path / 'bad.epw'}:11:" in text and "06-21 12:00" in text and why in text
    assert "fill it in" in text


def test_unparsable_line_is_named_at_read(tmp_path):
    recs = [epw_record(6, 21, h, dni=1.0, dhi=1.0) for h in range(1, 5)]
    recs[1] = recs[1].replace(",1.0,1.0,0,0,0,0,180", ",abc,1.0,0,0,0,0,180")
    with pytest.raises(PovskyError, match=r"x\.epw:10: DNI 'abc' is not a number"):
        read_weather(write_epw(tmp_path / "x.epw", recs))
    recs = [epw_record(6, 21, h, dni=1.0, dhi=1.0) for h in range(1, 5)]
    recs[3] = ",".join(recs[3].split(",")[:20])
    with pytest.raises(PovskyError, match=r"y\.epw:12: an EPW record has 35 .*this line has 20"):
        read_weather(write_epw(tmp_path / "y.epw", recs))


def test_records_out_of_order(tmp_path):
    recs = [epw_record(6, 21, h, dni=1.0, dhi=1.0) for h in (3, 2)]
    with pytest.raises(PovskyError, match=r"o\.epw:10: the record 06-21 02:00 does not come "
                       "after 06-21 03:00"):
        read_weather(write_epw(tmp_path / "o.epw", recs))


def test_tmy2_unparsable_line(tmp_path):
    lines = TMY2.read_text().split("\n")[:40]
    lines[5] = lines[5][:17] + "00x9" + lines[5][21:]
    bad = tmp_path / "bad.tm2"
    bad.write_text("\n".join(lines))
    with pytest.raises(PovskyError, match=r"bad\.tm2:6: GHI '00x9' is not a number"):
        read_weather(bad)


def test_tmy3_missing_dew_point_is_a_note_not_an_error(tmp_path):
    lines = TMY3.read_text().split("\n")[:50]
    cells = lines[2].split(",")
    cells[34] = "-9900"
    lines[2] = ",".join(cells)
    path = tmp_path / "dew.csv"
    path.write_text("\n".join(lines))
    w = read_weather(path)
    assert np.isnan(w.dew_point[0]) and w.notes and "2 cm" in w.notes[0]


@pytest.mark.parametrize("content", ["", "time,b\n12:00,1\n", "LOCATION,x,y\n"])
def test_not_a_weather_file(tmp_path, content):
    path = tmp_path / "w.txt"
    path.write_text(content)
    with pytest.raises(PovskyError, match=r"weather: .*w\.txt"):
        read_weather(path)


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(PovskyError, match="cannot read"):
        read_weather(tmp_path / "none.epw")
    with pytest.raises(PovskyError, match="weather"):
        read_weather(tmp_path)
