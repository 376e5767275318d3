"""A weather file against the request: is it the request's place, and which years serve it.

* :func:`site_mismatch` -- a file whose site (its header's latitude and longitude) is more
  than :data:`MAX_SITE_KM` from the ``--lat``/``--lon`` asked is refused: its records would
  be matched by absolute time, so Philadelphia's noon would take Tokyo's night.  The message
  names both places and what to do (omit ``--lat``/``--lon`` for the file's site).
* :func:`clock_note` -- a ``--tz`` whose standard offset is not the file's: said once (each
  frame takes the record of the same instant, labelled in the file's own clock).
* :func:`year_note` -- the file's years of the records the frames use, when they are not the
  frames' years (a typical-year file mixes years; any year's date is served by month, day and
  hour): said once, never an error.

docs/weather.md ("Files povsky refuses or warns about").
"""

from __future__ import annotations

import datetime as dt
import math
from collections.abc import Sequence

from povsky.daylight.weather import Weather, WeatherSample

__all__ = ["MAX_SITE_KM", "clock_note", "distance_km", "site_mismatch", "year_note"]

#: A file's site farther than this from the place asked is another place's weather.
MAX_SITE_KM = 200.0
#: The mean Earth radius, km.
EARTH_RADIUS_KM = 6371.0


def distance_km(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Great-circle distance (km) between two points in degrees (haversine)."""
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dp, dl = p2 - p1, math.radians(lon2 - lon1)
    h = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * EARTH_RADIUS_KM * math.asin(min(1.0, math.sqrt(h)))


def site_mismatch(weather: Weather, lat: float, lon: float, names: tuple[str, str] = (
        "--lat", "--lon")) -> str | None:
    """The reason to refuse ``weather`` for the place ``lat``/``lon`` (no option prefix;
    the place's parameters called ``names``), or ``None`` when the file's site is within
    :data:`MAX_SITE_KM` of it."""
    s = weather.site
    km = distance_km(s.latitude, s.longitude, lat, lon)
    if km <= MAX_SITE_KM:
        return None
    return (f"{weather.path} is the weather of {s.name} ({s.latitude:.2f}, {s.longitude:.2f}), "
            f"{km:,.0f} km from {names[0]} {lat:g} {names[1]} {lon:g} (more than "
            f"{MAX_SITE_KM:g} km): its hours would be another place's sky; omit "
            f"{names[0]}/{names[1]} to use the file's site, or give a weather file for that "
            "place")


def _standard_offset(when: dt.datetime) -> dt.timedelta | None:
    off, dst = when.utcoffset(), when.dst()
    if off is None:
        return None
    return off - (dst or dt.timedelta(0))


def clock_note(weather: Weather, times: Sequence[dt.datetime], zone: object) -> str | None:
    """A note when the frames' clock ``zone`` (as given) keeps another standard time than
    the file's: each frame then takes the record of the same instant."""
    if not times:
        return None
    std = _standard_offset(times[0])
    file_offset = dt.timedelta(hours=weather.site.utc_offset)
    if std is None or std == file_offset:
        return None
    first = times[0].astimezone(weather.site.tz)
    hours = std.total_seconds() / 3600.0
    return (f"the frames' clock ({zone}, UTC{hours:+g} standard time) is not the file's "
            f"(UTC{weather.site.utc_offset:+g}): each frame takes the file's record of the "
            f"same instant, e.g. {times[0]:%H:%M} = {first:%H:%M} in the file")


def year_note(weather: Weather, times: Sequence[dt.datetime],
              sample: WeatherSample | None = None) -> str | None:
    """Which of the file's years serve the frames' dates, when they are not those dates'
    years (a typical-year file, or another year's file): ``None`` when they are, or when
    the file's years are unknown.  ``sample``: ``weather.at(times)`` if already taken."""
    if weather.year is None or not times or not len(weather):
        return None
    if sample is None or not sample.records:
        sample = weather.at(times)
    used = sorted({int(weather.year[i]) for group in sample.records for i in group})
    asked = sorted({t.year for t in sample.standard_times})
    if used == asked:
        return None
    days = sorted({t.date() for t in sample.standard_times})
    when = (f"{days[0]}" if len(days) == 1 else f"{days[0]} to {days[-1]}")
    all_years = sorted({int(y) for y in weather.year})
    kind = ("a typical-year file (its months come from different years)" if len(all_years) > 1
            else f"a file of {all_years[0]}")
    return (f"{weather.path} is {kind}: the frames of {when} take its records of "
            f"{', '.join(str(y) for y in used)} (matched by month, day and hour)")
