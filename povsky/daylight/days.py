"""Requests over several days: ``--dates``, ``--from``/``--to`` ranges, the same time every day.

A request is one day (``--date``), a list of days (``--dates 2026-06-21,2026-12-21``) or a
range of days (``--from 2026-06-01 --to 2026-06-07``, both included, at most
:data:`MAX_DAYS`).  On every day of it the frames follow the one-day rule of
:func:`povsky.daylight.timeline.build_timeline`:

* no ``--start``/``--end``: every ``--step`` on the grid counted from local midnight through
  the day's daylight (the sun's centre above the almanac horizon), so a range of days is each
  day's daylight in turn (a year hourly: ~4400 frames at 40 deg N);
* ``--start``/``--end`` (``HH:MM``, ``sunrise``, ``sunset``): that part of each day;
* ``--time HH:MM``: one frame per day at that local time ("same time every day"; a day whose
  frame is at night is left out unless ``--keep-night``);
* ``--keep-night`` without ``--start``/``--end``: the whole of every day, midnight to midnight,
  so the frames run on across the nights (a year hourly is then 8760 frames).

Days with a DST change follow the per-day rule exactly (steps in real elapsed time from the
day's first frame, a skipped local time refused naming the option, a repeated one its first
occurrence; :mod:`povsky.daylight.timeline`): those days are built by ``build_timeline``
itself.  The other days have one UTC offset all day, where the wall-clock grid and the
elapsed-time grid are the same instants; their frames are made directly and the sun's
positions of all days come from one vectorised NREL SPA call (instead of ~366 sunrise
searches).  ``tests/test_days.py`` checks that both give the same frames.

Cloudiness: a constant, or a ``time,b`` CSV whose rows are ISO 8601 date-times (a bare
``HH:MM`` names no day and is refused in a multi-day request, naming the file and line).
"""

from __future__ import annotations

import datetime as dt
import math
import os
from collections.abc import Sequence

import numpy as np

from povsky.daylight.sun import (
    HORIZON_DEG,
    parse_clock,
    parse_date,
    parse_timezone,
    solar_position,
    sun_vectors,
    sunrise_sunset,
)
from povsky.daylight.timeline import Timeline, build_timeline, parse_cloudiness
from povsky.errors import ParameterError, PovskyError

__all__ = ["MAX_DAYS", "RANGE", "build_days_timeline", "request_days"]

#: The most days one request may span (a leap year).
MAX_DAYS = 366
#: The library parameters of a multi-day request (flags ``--dates``, ``--from``, ``--to``,
#: ``--time``).
RANGE = ("dates", "date_from", "date_to", "time")


def _date(value, parameter: str) -> dt.date:
    text = value if isinstance(value, dt.date) else str(value).strip()
    if not text:
        raise ParameterError(parameter, "expected a date YYYY-MM-DD (or leave it out)")
    try:
        return parse_date(text)
    except PovskyError:
        raise ParameterError(parameter, f"{value!r} is not a valid date; use YYYY-MM-DD, "
                             "e.g. 2026-06-21") from None


def _dates_list(dates) -> list[dt.date]:
    items = dates.split(",") if isinstance(dates, str) else list(dates)
    if not items or any(not str(v).strip() for v in items):
        raise ParameterError("dates", f"expected dates YYYY-MM-DD separated by commas; got "
                             f"{dates!r}")
    out = [_date(v, "dates") for v in items]
    for a, b in zip(out, out[1:], strict=False):
        if b <= a:
            raise ParameterError("dates", f"the dates must increase ({b} is not after {a}); "
                                 "give each day once, in order")
    if len(out) > MAX_DAYS:
        raise ParameterError("dates", f"{len(out)} dates; a request spans at most {MAX_DAYS} "
                             "days")
    return out


def request_days(date=None, dates=None, date_from=None, date_to=None) -> list[dt.date] | None:
    """The request's days, or None for a one-day request (``date`` alone or nothing).

    ``dates``: ``"a,b,c"`` or a sequence; ``date_from``/``date_to``: a range, both included.
    Combinations that contradict are a :class:`ParameterError` naming the option.
    """
    ranged = date_from is not None or date_to is not None
    if date is not None and (dates is not None or ranged):
        other = "dates" if dates is not None else "date_from" if date_from is not None \
            else "date_to"
        raise ParameterError(other, "give {date} for one day, or {dates}, or {date_from} and "
                             "{date_to} for several, not both",
                             refs=("date", "dates", "date_from", "date_to"))
    if dates is not None and ranged:
        raise ParameterError("dates", "give {dates} or a range {date_from}/{date_to}, not "
                             "both", refs=("dates", "date_from", "date_to"))
    if dates is not None:
        return _dates_list(dates)
    if not ranged:
        return None
    if date_from is None or date_to is None:
        missing = "date_from" if date_from is None else "date_to"
        given = "date_to" if date_from is None else "date_from"
        raise ParameterError(missing, "a range needs both ends: {date_from} FIRST-DAY "
                             "{date_to} LAST-DAY (given only {" + given + "})",
                             refs=("date_from", "date_to"))
    first, last = _date(date_from, "date_from"), _date(date_to, "date_to")
    if last < first:
        raise ParameterError("date_to", f"{last} is before {{date_from}} {first}; the range "
                             "must run forwards", refs=("date_from",))
    n = (last - first).days + 1
    if n > MAX_DAYS:
        raise ParameterError("date_to", f"the range {first} to {last} is {n} days; a request "
                             f"spans at most {MAX_DAYS} days (split it into several)")
    return [first + dt.timedelta(days=k) for k in range(n)]


def _one_offset(day: dt.date, zone: dt.tzinfo) -> bool:
    """True when ``zone`` keeps one UTC offset through the whole local day ``day``."""
    a = dt.datetime.combine(day, dt.time(0), tzinfo=zone)
    b = dt.datetime.combine(day + dt.timedelta(days=1), dt.time(0), tzinfo=zone)
    hours = (b.astimezone(dt.UTC) - a.astimezone(dt.UTC)).total_seconds() / 3600.0
    return hours == 24.0 and a.utcoffset() == (b - dt.timedelta(seconds=1)).utcoffset()


def _is_clock(value) -> bool:
    return value is None or isinstance(value, dt.time) or (
        isinstance(value, str) and value.strip().lower() not in ("sunrise", "sunset"))


def _direct_times(day: dt.date, zone: dt.tzinfo, start, end, step: float,
                  start_option: str, end_option: str) -> list[dt.datetime]:
    """A one-offset day's frame instants: ``start``..``end`` (clock times; None: the day's
    midnight, its end) every ``step`` minutes from ``start`` (else from midnight)."""
    midnight = dt.datetime.combine(day, dt.time(0), tzinfo=zone)
    t0 = midnight if start is None else dt.datetime.combine(
        day, parse_clock(start, start_option).replace(tzinfo=None), tzinfo=zone)
    if end is None:
        t1 = midnight + dt.timedelta(days=1) - dt.timedelta(seconds=1)
    else:
        t1 = dt.datetime.combine(day, parse_clock(end, end_option).replace(tzinfo=None),
                                 tzinfo=zone)
    if t0 > t1:
        raise PovskyError(f"{start_option} {t0:%H:%M} is after {end_option} {t1:%H:%M}; the "
                          "start must come before the end")
    n = int(math.floor((t1 - t0).total_seconds() / (step * 60.0) + 1e-9)) + 1
    return [t0 + dt.timedelta(minutes=step * k) for k in range(n)]


def build_days_timeline(
    days: Sequence[dt.date],
    lat: float,
    lon: float,
    tz: str | dt.tzinfo,
    start=None,
    end=None,
    step_minutes: float = 15.0,
    cloudiness: float | str | os.PathLike = 1.0,
    keep_night: bool = False,
    *,
    time=None,
    place: str | None = None,
    start_option: str = "--start",
    end_option: str = "--end",
    max_frames: int = 1_000_000,
) -> Timeline:
    """The frames of every day of ``days`` (see the module docstring), as one
    :class:`Timeline` (``days`` set; ``date`` and ``sun_times`` are the first day's)."""
    zone = parse_timezone(tz)
    if time is not None:
        if start is not None or end is not None:
            raise ParameterError("time", "give {time} (one frame a day) or {start}/{end}, "
                                 "not both", refs=("time", "start", "end"))
        start = end = time
        start_option = end_option = "--time"
    try:
        step = float(step_minutes)
    except (TypeError, ValueError):
        raise ParameterError("step", f"{step_minutes!r} is not a number of minutes") from None
    if not (math.isfinite(step) and step > 0):
        raise ParameterError("step", f"the step must be a positive number of minutes, got "
                             f"{step_minutes}")
    whole_day = keep_night and start is None and end is None
    # the one-day rule's default bounds are sunrise and sunset: made directly only where the
    # daylight filter removes what lies beyond them (no night kept, or both bounds given)
    direct_ok = (_is_clock(start) and _is_clock(end)
                 and (not keep_night or whole_day or (start is not None and end is not None)))
    times: list[dt.datetime] = []
    for day in days:
        if whole_day and not _one_offset(day, zone):
            part = _dst_whole_day(day, zone, step)
        elif direct_ok and _one_offset(day, zone):
            part = _direct_times(day, zone, start, end, step, start_option, end_option)
        else:  # a DST day, or sunrise/sunset bounds: the one-day rule itself
            part = build_timeline(day, lat, lon, zone, start, end, step, 1.0, True,
                                  start_option=start_option, end_option=end_option).times
        times.extend(part)
        if len(times) > max_frames:
            raise ParameterError("step", f"{step:g} minutes gives over {max_frames} frames "
                                 "for these days; use a larger step or fewer days")
    pos = solar_position(times, lat, lon)
    daylight = pos.true_elevation > HORIZON_DEG
    keep = np.ones(len(times), dtype=bool) if keep_night else daylight
    notes: list[str] = []
    if not keep.any():
        raise PovskyError(f"no daylight in any frame from {days[0]} to {days[-1]} at "
                          f"{lat:g}, {lon:g}; choose other days, times or place, or keep "
                          "night frames")
    if not keep_night and not daylight.all():
        notes.append(f"left out {int((~daylight).sum())} frames with the sun below the "
                     "horizon")
    kept_days = {t.date() for t, k in zip(times, keep, strict=True) if k}
    empty = [d for d in days if d not in kept_days]
    if empty:
        notes.append(f"{len(empty)} of {len(days)} days have no frame in daylight (first "
                     f"{empty[0]})")
    times = [t for t, k in zip(times, keep, strict=True) if k]
    b = parse_cloudiness(cloudiness, times, days[0], zone, dated=len(days) > 1)
    first = sunrise_sunset(days[0], lat, lon, zone)
    return Timeline(
        date=days[0], latitude=float(lat), longitude=float(lon), tz=zone, times=times,
        azimuth=pos.azimuth[keep], elevation=pos.elevation[keep],
        suns=sun_vectors(pos.azimuth[keep], pos.elevation[keep]), b=b,
        daylight=daylight[keep], sun_times=first, step_minutes=step, place=place,
        notes=notes, days=tuple(days))


def _dst_whole_day(day: dt.date, zone: dt.tzinfo, step: float) -> list[dt.datetime]:
    """A DST day's whole-day frames (``--keep-night`` without bounds): every ``step`` of
    elapsed time from local midnight to the next."""
    t0 = dt.datetime.combine(day, dt.time(0), tzinfo=zone).astimezone(dt.UTC)
    t1 = dt.datetime.combine(day + dt.timedelta(days=1), dt.time(0),
                             tzinfo=zone).astimezone(dt.UTC)
    n = int(math.ceil((t1 - t0).total_seconds() / (step * 60.0) - 1e-9))
    return [(t0 + dt.timedelta(minutes=step * k)).astimezone(zone) for k in range(n)]
