"""Where and when a request is: a place is whole or refused, the help tells the truth, dates
the sun model does not reach and steps that move the day are said (povsky.daylight.place)."""

from __future__ import annotations

import datetime as dt
import re

import click
import pytest
from click.testing import CliRunner
from synthetic import make_bake

from povsky.cli import main
from povsky.daylight.place import DEFAULT_PLACE, request_timeline, resolve_place
from povsky.daylight.sun import parse_timezone
from povsky.errors import PovskyError

DAY = dict(date="2026-06-21", lat=None, lon=None, tz=None, start=None, end=None, step=15.0,
           cloudiness="1", keep_night=False, place=None)


def _timeline(**given):
    said: list[str] = []
    return request_timeline(**{**DAY, **given}, say=said.append), said


@pytest.mark.parametrize("given, missing", [(dict(lat=27.7, tz="Asia/Kathmandu"), "lon"),
                                            (dict(lon=85.3), "lat"),
                                            (dict(tz="Asia/Kathmandu"), "--lat and --lon")])
def test_a_place_is_whole_or_refused(given, missing):
    """--lat without --lon kept Philadelphia's longitude (a day in two pieces); now refused."""
    with pytest.raises(PovskyError, match=f"without .*give .*{missing}"):
        _timeline(**given)


def test_the_default_place_and_its_own_zone():
    timeline, said = _timeline()
    assert (timeline.latitude, timeline.longitude) == (DEFAULT_PLACE.lat, DEFAULT_PLACE.lon)
    assert timeline.tz_name == "America/New_York" and timeline.place == "Philadelphia"
    assert said == []
    assert _timeline(tz="America/New_York")[0].tz_name == "America/New_York"
    assert _timeline(lat=39.95, lon=-75.19)[0].tz_name == "America/New_York"


def test_lat_lon_without_tz_take_the_longitudes_zone_and_say_so():
    """Frames were in UTC although the help said otherwise; now the help's rule, said."""
    timeline, said = _timeline(lat=52.5, lon=13.4)
    assert timeline.tz_name == "UTC+01:00"
    assert timeline.times[0].utcoffset() == dt.timedelta(hours=1)
    assert len(said) == 1 and "no --tz" in said[0] and "UTC+01:00" in said[0]
    assert resolve_place(-33.9, 151.2, None).tz == dt.timezone(dt.timedelta(hours=10))
    assert resolve_place(0, -179.9, None).tz == dt.timezone(dt.timedelta(hours=-12))


def test_the_cli_prints_the_zone_note_in_one_line(tmp_path):
    bake, _ = make_bake(tmp_path)
    result = CliRunner().invoke(main, ["weights", str(bake), "--date", "2026-06-21", "--lat",
                                       "52.5", "--lon", "13.4", "--csv"])
    assert result.exit_code == 0, result.output
    notes = [line for line in result.output.splitlines() if line.startswith("povsky: note:")]
    assert len(notes) == 1 and "UTC+01:00" in notes[0]
    assert "+01:00" in result.output.splitlines()[-1]


def _helps() -> dict[str, str]:
    helps = {}
    for name, command in main.commands.items():
        with click.Context(command, info_name=name) as ctx:
            helps[name] = command.get_help(ctx)
    return helps


def test_help_shows_no_empty_ranges_and_states_the_place_rule():
    for name, text in _helps().items():
        assert "None]" not in text and "None;" not in text, (name, re.findall(r"\[.*?None.*", text))
    weights = _helps()["weights"]
    flat = " ".join(weights.split())
    assert "with --lon" in flat and "with --lat" in flat
    assert "longitude's whole-hour UTC offset" in flat


@pytest.mark.parametrize("text", ["UTC-12:01", "-12:30", "UTC+14:01", "UTC-13"])
def test_offsets_outside_minus_12_to_plus_14_are_refused(text):
    with pytest.raises(PovskyError, match="tz: UTC offset .* out of range"):
        parse_timezone(text)


def test_offsets_at_the_limits_are_accepted():
    assert parse_timezone("UTC-12:00").utcoffset(None) == dt.timedelta(hours=-12)
    assert parse_timezone("+14:00").utcoffset(None) == dt.timedelta(hours=14)


@pytest.mark.parametrize("date, tz, words", [("9999-12-31", None, "after 3000-12-31"),
                                             ("3001-01-01", None, "after 3000-12-31"),
                                             ("0001-01-01", "UTC+14", "before 0001-01-01")])
def test_dates_the_sun_cannot_reach_are_a_clear_error(date, tz, words):
    """An OverflowError traceback in sunrise_sunset before."""
    given = dict(date=date) | (dict(lat=0.0, lon=170.0, tz=tz) if tz else {})
    with pytest.raises(PovskyError, match=f"date: .*{words}"):
        _timeline(**given)


def test_a_step_longer_than_the_day_names_the_step_not_a_start_never_given():
    with pytest.raises(PovskyError) as err:
        _timeline(step=2000)
    message = str(err.value)
    assert message.startswith("--step 2000:") and "sunrise" in message and "sunset" in message
    assert "--start 09:20" not in message and "is after" not in message


def test_what_a_long_step_does_to_the_day_is_said():
    """--step 600 started at 10:00, 4.5 h after sunrise, without a word."""
    timeline, said = _timeline(step=600)
    assert f"{timeline.times[0]:%H:%M}" == "10:00"
    assert len(said) == 1 and "10:00" in said[0] and "after sunrise" in said[0]
    assert "--start HH:MM" in said[0]
    start, said = _timeline(step=600, start="06:00")
    assert f"{start.times[0]:%H:%M}" == "06:00" and said == []
    assert _timeline(step=15)[1] == []
