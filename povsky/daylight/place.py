"""Where and when a request is: the place rule and the request's timeline.

A place is whole or refused:

* nothing given: the default place, Philadelphia (39.95 N, 75.19 W, ``America/New_York``);
* ``--lat`` and ``--lon`` come together; one without the other is refused, naming the
  missing one (the other would silently stay Philadelphia's);
* ``--tz`` alone is refused (the default place's day on another clock falls apart in two
  pieces), unless it names the default place's own zone;
* ``--lat``/``--lon`` without ``--tz``: the clock is the longitude's whole-hour UTC offset
  (``round(lon / 15)`` hours, no daylight saving time), and povsky says so; the default place's
  own coordinates keep its zone.

The command line's ``--help`` states this rule (:mod:`povsky.cli.options`).
"""

from __future__ import annotations

import datetime as dt
import math
from collections.abc import Callable
from dataclasses import dataclass

from povsky.daylight.sun import check_location, parse_timezone, timezone_name
from povsky.daylight.timeline import Timeline, build_timeline
from povsky.errors import ParameterError, PovskyError

__all__ = ["DEFAULT_PLACE", "Place", "resolve_place", "request_timeline"]


@dataclass(frozen=True)
class Place:
    """A whole place: latitude, longitude (degrees), time zone, a name for the clock label,
    and a note that must be said (how a missing part was filled in), or ``None``."""

    lat: float
    lon: float
    tz: str | dt.tzinfo
    name: str | None = None
    note: str | None = None


DEFAULT_PLACE = Place(39.95, -75.19, "America/New_York", "Philadelphia")


def longitude_zone(lon: float) -> dt.timezone:
    """The whole-hour UTC offset of a longitude (15 degrees an hour, -12 to +12)."""
    hours = max(-12, min(12, int(math.floor(lon / 15.0 + 0.5))))
    return dt.timezone(dt.timedelta(hours=hours))


def resolve_place(lat: float | None, lon: float | None, tz: str | None,
                  name: str | None = None) -> Place:
    """The place of ``--lat``/``--lon``/``--tz`` (``None``: not given) by the module's rule;
    :class:`PovskyError` naming the option for a part that is missing or wrong."""
    if tz is not None and not str(tz).strip():
        raise ParameterError("tz", "expected a value (or leave it out)")
    if tz is not None:
        parse_timezone(tz)  # an unknown zone or an offset out of range first
    if lat is not None:
        check_location(lat, 0.0)
    if lon is not None:
        check_location(0.0, lon)
    if (lat is None) != (lon is None):
        given, missing = ("--lat", "--lon") if lon is None else ("--lon", "--lat")
        value = lat if lon is None else lon
        raise PovskyError(f"{given} {value:g} without {missing}: a place needs both; give "
                          f"{missing} too (or neither, for the default place "
                          f"{DEFAULT_PLACE.name})")
    if lat is None or lon is None:
        if tz is not None and str(tz).strip() != DEFAULT_PLACE.tz:
            raise PovskyError(f"--tz {tz} without --lat/--lon: the day would be "
                              f"{DEFAULT_PLACE.name}'s on another clock; give the place's --lat "
                              "and --lon too (or no --tz, for the default place)")
        return Place(DEFAULT_PLACE.lat, DEFAULT_PLACE.lon, DEFAULT_PLACE.tz,
                     name if name is not None else DEFAULT_PLACE.name)
    if tz is not None:
        return Place(float(lat), float(lon), tz, name)
    if (lat, lon) == (DEFAULT_PLACE.lat, DEFAULT_PLACE.lon):
        return Place(float(lat), float(lon), DEFAULT_PLACE.tz, name)
    zone = longitude_zone(lon)
    note = (f"no --tz: the clock is {timezone_name(zone)}, longitude {lon:g}'s whole-hour "
            "offset, without daylight saving time; give --tz (e.g. Europe/Berlin) for the "
            "local clock")
    return Place(float(lat), float(lon), zone, name, note)


def request_timeline(date: str | None, lat: float | None, lon: float | None, tz: str | None,
                     start: str | None, end: str | None, step: float, cloudiness: str,
                     keep_night: bool, place: str | None, *,
                     say: Callable[[str], None] | None = None, start_option: str = "--start",
                     end_option: str = "--end", dates=None, date_from=None, date_to=None,
                     time=None) -> Timeline:
    """The timeline of a request as the command line gives it (``None``: not given; ``date``
    defaults to today, the place by :func:`resolve_place`).  ``dates``, ``date_from``/
    ``date_to`` and ``time`` make it a request over several days, or one frame a day
    (:mod:`povsky.daylight.days`).  ``say`` is told what must be said before anything runs:
    how the place was completed, what the step does to the day."""
    from povsky.daylight.days import build_days_timeline, request_days

    if date is not None and not str(date).strip():
        raise ParameterError("date", "expected a value (or leave it out)")
    days = request_days(date, dates, date_from, date_to)
    where = resolve_place(lat, lon, tz, place)
    try:
        b: float | str = float(cloudiness)
    except (TypeError, ValueError):  # a path of a time,b CSV
        b = cloudiness
    try:
        if days is not None or time is not None:
            if days is None:
                from povsky.daylight.sun import parse_date

                days = [parse_date(date) if date else dt.date.today()]
            timeline = build_days_timeline(days, where.lat, where.lon, where.tz, start, end,
                                           step, b, keep_night, time=time, place=where.name,
                                           start_option=start_option, end_option=end_option)
        else:
            timeline = build_timeline(date or dt.date.today().isoformat(), where.lat,
                                      where.lon, where.tz, start, end, step, b, keep_night,
                                      place=where.name, start_option=start_option,
                                      end_option=end_option)
    except UnicodeDecodeError as exc:  # only the CSV is read as text
        raise ParameterError("cloudiness", f"{cloudiness} is not UTF-8 text (byte {exc.start}); "
                          "give a CSV of time,b rows") from None
    if say is not None:
        for note in (where.note, timeline.step_note):
            if note:
                say(note)
    return timeline
