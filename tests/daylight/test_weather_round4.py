"""Weather-file inputs that never hang, crash or silently mislead (docs/weather.md, "Files
povsky refuses or warns about"): a pipe as --weather or --cloudiness is refused at once and
named as given; a header without records, a bad time-zone field, another place's file are
one line in povsky's words; UTF-16 and UTF-8-with-BOM files are read; a file's years that
are not the frames' years are said once."""

from __future__ import annotations

import codecs
import math
import os
import threading
from pathlib import Path

import pvlib
import pytest
from click.testing import CliRunner
from hypothesis import given
from hypothesis import strategies as st
from synthetic import make_bake
from weather_files import EPW_HEADER, epw_record, write_epw

from povsky.api import settings
from povsky.atomic import read_limited
from povsky.cli import main
from povsky.daylight.weather import read_weather
from povsky.daylight.weathercheck import EARTH_RADIUS_KM, distance_km
from povsky.daylight.weatherframes import weather_timeline
from povsky.errors import ParameterError, PovskyError

TMY3 = Path(pvlib.__file__).parent / "data" / "723170TYA.CSV"  # Greensboro NC, 1980-2003
TMY2 = Path(pvlib.__file__).parent / "data" / "12839.tm2"  # Miami FL, 1961-1990
TOKYO = "LOCATION,Tokyo,JP,JPN,IWEC,476620,35.68,139.77,9.0,35.0"


@pytest.fixture(scope="module")
def bake_dir(tmp_path_factory) -> Path:
    directory, _ = make_bake(tmp_path_factory.mktemp("bake"))
    return directory


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def day_epw(path: Path, year: int = 1999, header: list[str] | None = None) -> Path:
    recs = [epw_record(6, 21, h, dni=500.0 if 6 <= h <= 20 else 0.0, dhi=100.0, year=year)
            for h in range(1, 25)]
    path.write_text("\n".join((header or EPW_HEADER) + recs) + "\n")
    return path


def last_line(result) -> str:
    return result.output.strip().splitlines()[-1]


# --- pipes ----------------------------------------------------------------------------------

@pytest.mark.timeout(30)
@pytest.mark.parametrize("command", ["weights", "still"])
def test_a_fifo_without_a_writer_as_weather_is_refused_at_once(bake_dir, tmp_path, command):
    fifo = tmp_path / "w.epw"
    os.mkfifo(fifo)
    extra = ["--time", "12:00", "-o", str(tmp_path / "o.png")] if command == "still" else []
    result = run(command, str(bake_dir), "--weather", str(fifo), "--date", "2026-06-21",
                 *extra)
    assert result.exit_code == 2, result.output
    assert last_line(result) == (
        f"povsky: error: --weather: {fifo} is a pipe, not a file povsky can read (reading it "
        "could wait for a writer or never end); save it to a file first and give that file")
    assert "Traceback" not in result.output


@pytest.mark.timeout(30)
def test_a_fifo_without_a_writer_as_cloudiness_is_refused_at_once(bake_dir, tmp_path):
    fifo = tmp_path / "b.csv"
    os.mkfifo(fifo)
    result = run("weights", str(bake_dir), "--cloudiness", str(fifo), "--date", "2026-06-21")
    assert result.exit_code == 2, result.output
    assert last_line(result).startswith(f"povsky: error: --cloudiness: {fifo} is a pipe")
    assert "save it to a file first" in result.output and "Traceback" not in result.output


@pytest.mark.timeout(30)
def test_process_substitution_is_named_as_given(bake_dir):
    """``<(cat f.epw)`` gives /dev/fd/N, a link to ``pipe:[...]``: the message names
    /dev/fd/N (never the /proc link's target), and nothing waits for the writer."""
    read_end, write_end = os.pipe()  # the writer stays open: a read would block
    try:
        given = f"/dev/fd/{read_end}"
        result = run("weights", str(bake_dir), "--weather", given, "--date", "2026-06-21")
        assert result.exit_code == 2, result.output
        assert f"--weather: {given} is a pipe" in result.output
        assert "pipe:[" not in result.output and "/proc/" not in result.output
        with pytest.raises(PovskyError, match=f"--cloudiness: /proc/self/fd/{read_end} is a"):
            read_limited(f"/proc/self/fd/{read_end}", "--cloudiness")
    finally:
        os.close(read_end)
        os.close(write_end)


@pytest.mark.timeout(30)
def test_library_refuses_a_fifo_without_opening_it(tmp_path):
    fifo = tmp_path / "w.epw"
    os.mkfifo(fifo)
    errors: list[BaseException] = []

    def call() -> None:
        try:
            settings.read_weather_file(str(fifo))
        except BaseException as exc:  # noqa: BLE001 - the thread hands it back
            errors.append(exc)

    worker = threading.Thread(target=call, daemon=True)
    worker.start()
    worker.join(10)
    if worker.is_alive():  # unblock the open so the thread can end, then fail
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        pytest.fail("read_weather_file waited on a named pipe")
    assert isinstance(errors[0], ParameterError) and errors[0].parameter == "weather"
    assert "is a pipe" in str(errors[0])


# --- files without records, bad header fields ------------------------------------------------

def test_header_without_records_is_named(bake_dir, tmp_path):
    path = write_epw(tmp_path / "empty.epw", [])
    with pytest.raises(PovskyError, match=r"empty\.epw: has no hourly records"):
        read_weather(path)
    result = run("weights", str(bake_dir), "--weather", str(path), "--date", "2026-06-21")
    assert result.exit_code == 2, result.output
    assert last_line(result).startswith(f"povsky: error: --weather: {path}: has no hourly "
                                        "records")
    assert "Traceback" not in result.output


@pytest.mark.parametrize("tz", ["99", "abc", "", "nan"])
def test_a_bad_time_zone_field_is_in_our_words(bake_dir, tmp_path, tz):
    header = [f"LOCATION,Testville,ST,USA,TMY3,999999,40.00,-75.00,{tz},100.0", *EPW_HEADER[1:]]
    path = day_epw(tmp_path / "tz.epw", header=header)
    result = run("weights", str(bake_dir), "--weather", str(path), "--date", "2026-06-21")
    assert result.exit_code == 2, result.output
    line = last_line(result)
    assert line.startswith(f"povsky: error: --weather: {path}:1: the header's time zone "
                           f"(field 9) is {tz!r}; expected the site's standard time as hours "
                           "from UTC, -12 to +14")
    assert "pvlib" not in line and "convert" not in line and "Traceback" not in result.output


def test_a_bad_tmy3_time_zone_field_names_its_field(tmp_path):
    lines = TMY3.read_text().split("\n")[:30]
    lines[0] = lines[0].replace(",-5.0,", ",abc,")
    path = tmp_path / "tz.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(PovskyError, match=r"tz\.csv:1: the header's time zone \(field 4\) is "
                       r"'abc'; expected"):
        read_weather(path)


# --- encodings ------------------------------------------------------------------------------

@pytest.mark.parametrize("codec", ["utf-16", "utf-16-be", "utf-8-sig"])
def test_bom_encoded_epw_is_read_like_utf8(tmp_path, codec):
    plain = day_epw(tmp_path / "plain.epw")
    text = plain.read_text()
    path = tmp_path / f"{codec}.epw"
    if codec == "utf-16-be":
        path.write_bytes(codecs.BOM_UTF16_BE + text.encode("utf-16-be"))
    else:
        path.write_bytes(text.encode(codec))
    a, b = read_weather(plain), read_weather(path)
    assert b.format == "epw" and b.site == a.site and len(b) == len(a) == 24
    assert (b.dni == a.dni).all() and (b.line == a.line).all()


def test_utf16_tmy2_is_read_like_the_plain_file(tmp_path):
    lines = TMY2.read_text().split("\n")[:40]
    plain, wide = tmp_path / "plain.tm2", tmp_path / "wide.tm2"
    plain.write_text("\n".join(lines) + "\n")
    wide.write_bytes(("\n".join(lines) + "\n").encode("utf-16"))
    a, b = read_weather(plain), read_weather(wide)
    assert b.format == "tmy2" and b.site == a.site and len(b) == len(a) == 39
    assert (b.dni == a.dni).all() and (b.year == a.year).all()


@pytest.mark.parametrize("path", ["/dev/null", "/dev/zero"])
def test_a_device_is_refused_naming_it(path):
    with pytest.raises(PovskyError, match=f"^--cloudiness: {path} is a character device"):
        read_limited(path, "--cloudiness")


def test_utf16_tmy3_is_read(tmp_path):
    lines = TMY3.read_text().split("\n")[:50]
    path = tmp_path / "u16.csv"
    path.write_bytes("\r\n".join(lines).encode("utf-16"))
    w = read_weather(path)
    assert w.format == "tmy3" and len(w) == 48 and w.site.utc_offset == -5.0


# --- another place's file -------------------------------------------------------------------

def test_tokyo_file_for_philadelphia_is_refused(bake_dir, tmp_path):
    path = day_epw(tmp_path / "tokyo.epw", header=[TOKYO, *EPW_HEADER[1:]])
    result = run("weights", str(bake_dir), "--weather", str(path), "--date", "2026-06-21",
                 "--lat", "39.95", "--lon", "-75.19", "--tz", "America/New_York")
    assert result.exit_code == 2, result.output
    line = last_line(result)
    assert line.startswith(f"povsky: error: --weather: {path} is the weather of Tokyo (35.68, "
                           "139.77), 10,8")
    assert "km from --lat 39.95 --lon -75.19" in line
    assert "omit --lat/--lon to use the file's site" in line
    # the library names its own parameters; weather_timeline refuses the same
    with pytest.raises(ParameterError, match="omit lat/lon") as err:
        settings.day_timeline(date="2026-06-21", lat=39.95, lon=-75.19, weather=str(path))
    assert err.value.parameter == "weather"
    with pytest.raises(PovskyError, match="is the weather of Tokyo"):
        weather_timeline(path, "2026-06-21", lat=39.95, lon=-75.19)
    # without --lat/--lon it is Tokyo's day on Tokyo's clock
    tl = settings.day_timeline(date="2026-06-21", start="12:00", end="12:00", weather=str(path))
    assert (tl.latitude, tl.longitude) == (35.68, 139.77)


def test_a_place_near_the_file_is_accepted_and_another_clock_is_said(bake_dir, tmp_path):
    path = day_epw(tmp_path / "site.epw")  # Testville 40.00, -75.00, UTC-5
    result = run("weights", str(bake_dir), "--weather", str(path), "--date", "1999-06-21",
                 "--lat", "39.95", "--lon", "-75.19", "--tz", "Asia/Tokyo", "--start",
                 "22:00", "--end", "23:00", "--json")
    assert result.exit_code == 0, result.output
    assert ("povsky: note: --weather: the frames' clock (Asia/Tokyo, UTC+9 standard time) is "
            "not the file's (UTC-5): each frame takes the file's record of the same instant, "
            "e.g. 22:00 = 08:00 in the file") in result.stderr


@given(st.floats(-90, 90), st.floats(-180, 180), st.floats(-90, 90), st.floats(-180, 180),
       st.floats(-90, 90), st.floats(-180, 180))
def test_distance_is_a_metric_on_the_sphere(la1, lo1, la2, lo2, la3, lo3):
    d12 = distance_km(la1, lo1, la2, lo2)
    assert d12 == pytest.approx(distance_km(la2, lo2, la1, lo1), abs=1e-6)
    assert 0.0 <= d12 <= math.pi * EARTH_RADIUS_KM + 1e-6
    assert distance_km(la1, lo1, la1, lo1) == pytest.approx(0.0, abs=1e-6)
    d13, d23 = distance_km(la1, lo1, la3, lo3), distance_km(la2, lo2, la3, lo3)
    assert d13 <= d12 + d23 + 1e-3


def test_distance_known_values():
    # a degree of latitude is 111.2 km; Philadelphia-Tokyo ~10,870 km on a 6371 km sphere
    assert distance_km(0, 0, 1, 0) == pytest.approx(111.19, abs=0.01)
    assert distance_km(39.95, -75.19, 35.68, 139.77) == pytest.approx(10_870, rel=0.01)


# --- years ----------------------------------------------------------------------------------

@pytest.mark.parametrize("date", ["2999-06-21", "1901-06-21"])
def test_a_file_of_another_year_is_said_once(bake_dir, tmp_path, date):
    path = day_epw(tmp_path / "y2005.epw", year=2005)
    result = run("weights", str(bake_dir), "--weather", str(path), "--date", date,
                 "--start", "10:00", "--end", "12:00", "--json")
    assert result.exit_code == 0, result.output
    note = (f"povsky: note: --weather: {path} is a file of 2005: the frames of {date} take "
            "its records of 2005 (matched by month, day and hour)")
    assert result.stderr.count(note) == 1


def test_a_typical_year_names_the_years_used(tmp_path):
    tl = settings.day_timeline(date="2999-01-01", start="10:00", end="12:00",
                               weather=str(TMY3))
    frames = settings.day_weather(tl, str(TMY3))
    years = {int(frames.weather.year[i]) for i in range(len(frames.weather))
             if frames.weather.month[i] == 1}
    assert len(years) == 1  # a TMY's January is one year's
    (year,) = years
    assert (f"{TMY3} is a typical-year file (its months come from different years): the "
            f"frames of 2999-01-01 take its records of {year}") in " ".join(frames.notes)


def test_no_year_note_when_the_years_agree(bake_dir, tmp_path):
    path = day_epw(tmp_path / "y1999.epw", year=1999)
    result = run("weights", str(bake_dir), "--weather", str(path), "--date", "1999-06-21",
                 "--start", "10:00", "--end", "12:00", "--json")
    assert result.exit_code == 0, result.output
    assert "matched by month, day and hour" not in result.stderr
