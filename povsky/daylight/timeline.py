"""A day's frames: times, sun positions, sun vectors and cloudiness ``b`` (paper section 4.4).

:func:`build_timeline` turns a date, a place, a time zone, a time range and a step into the
per-frame inputs of :func:`povsky.sky.weights.image_weights`: sun vectors ``(F, 3)`` in the
math frame (x = east, y = north, z = up) and ``b (F,)`` (1 = clear, 0 = overcast).
:func:`povsky.compose.weights_table.weights_table` puts a bake's weights for them into
JSON/CSV for inspection or other tools.

Frame times, and days with a DST change.  ``start`` and ``end`` are read as the local wall
clock shows them on that date, each turned into one instant; frames are then ``start + k *
step`` in **real elapsed time** up to the ``end`` instant, and are shown as local wall-clock
times with that moment's UTC offset.  So a DST change shows as a jump of the clock, never as
a missing, doubled or extra frame, and the same rule holds for both changes (America/New_York,
``--start 01:30 --end 03:30 --step 30`` on the spring-forward day: 01:30 EST, 03:00 EDT,
03:30 EDT; ``--start 00:30 --end 03:30`` on the fall-back day: 00:30, 01:00, 01:30 EDT, 01:00,
01:30, 02:00, 02:30, 03:00, 03:30 EST).  The frames are evenly spaced in time, which is what
the sun's motion and a video's frame rate follow.

* A wall-clock time the DST change skips (02:30 on the spring-forward day in New York) does
  not exist: it is refused with a :class:`PovskyError` naming the option (``--start``,
  ``--end``; ``--time`` for a still).
* A wall-clock time the change repeats (01:30 on the fall-back day) means its **first**
  occurrence (``fold=0``, still on summer time).  Give an aware datetime (e.g. ``01:30-05:00``
  in a cloudiness CSV, or a ``datetime`` with ``fold=1``) for the second one.

When ``start`` is not given, the range starts at sunrise and the first frame is the first whole
multiple of the step on the local clock after midnight at or after sunrise, so the clock reads
e.g. 05:45, 06:00, ... .  A frame is *daylight* when the sun's centre is above the almanac
horizon (:data:`povsky.daylight.sun.HORIZON_DEG`, the sunrise definition); others are left out
unless ``keep_night``.
"""

from __future__ import annotations

import csv
import datetime as dt
import io
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from povsky.atomic import read_limited
from povsky.daylight.sun import (
    HORIZON_DEG,
    DaylightTimes,
    check_location,
    parse_clock,
    parse_date,
    parse_timezone,
    solar_position,
    sun_vectors,
    sunrise_sunset,
    timezone_name,
)
from povsky.errors import ParameterError, PovskyError

__all__ = [
    "Timeline",
    "TimelineFrame",
    "build_timeline",
    "local_time",
    "parse_cloudiness",
    "read_cloudiness_csv",
]


@dataclass(frozen=True)
class TimelineFrame:
    """One frame: local aware time, sun azimuth/elevation (deg), math-frame sun vector, b."""

    index: int
    time: dt.datetime
    azimuth: float
    elevation: float
    sun: np.ndarray
    b: float
    daylight: bool = True


@dataclass
class Timeline:
    """Per-frame sun and cloudiness for one day at one place (arrays have length F)."""

    date: dt.date
    latitude: float
    longitude: float
    tz: dt.tzinfo
    times: list[dt.datetime]
    azimuth: np.ndarray
    elevation: np.ndarray
    suns: np.ndarray
    b: np.ndarray
    daylight: np.ndarray
    sun_times: DaylightTimes
    step_minutes: float
    place: str | None = None
    notes: list[str] = field(default_factory=list)
    #: what the step did to the day's first frame when no start was given (said at once)
    step_note: str | None = None
    #: the request's days when it spans several (:mod:`povsky.daylight.days`), else ()
    days: tuple[dt.date, ...] = ()

    @property
    def multi_day(self) -> bool:
        """True for a request over several days (labels then show the date)."""
        return len(self.days) > 1

    def describe(self) -> str:
        """``2026-06-21 at PLACE, 52 frames 05:45-20:30`` (a range: its first and last day)."""
        where = self.place_label()
        if not self.times:
            return f"{self.date} at {where}, no frames"
        first, last = self.times[0], self.times[-1]
        if self.multi_day:
            return (f"{len(self.days)} days {self.days[0]} to {self.days[-1]} at {where}, "
                    f"{len(self)} frames {first:%Y-%m-%d %H:%M}-{last:%Y-%m-%d %H:%M}")
        return f"{self.date} at {where}, {len(self)} frames {first:%H:%M}-{last:%H:%M}"

    @property
    def tz_name(self) -> str:
        return timezone_name(self.tz)

    def __len__(self) -> int:
        return len(self.times)

    def frame(self, i: int) -> TimelineFrame:
        return TimelineFrame(
            index=i, time=self.times[i], azimuth=float(self.azimuth[i]),
            elevation=float(self.elevation[i]), sun=self.suns[i].copy(), b=float(self.b[i]),
            daylight=bool(self.daylight[i]),
        )

    def __iter__(self) -> Iterator[TimelineFrame]:
        return (self.frame(i) for i in range(len(self)))

    def place_label(self) -> str:
        """``place`` if given, else ``39.95N 75.19W``."""
        if self.place:
            return self.place
        ns = "N" if self.latitude >= 0 else "S"
        ew = "E" if self.longitude >= 0 else "W"
        return f"{abs(self.latitude):.2f}{ns} {abs(self.longitude):.2f}{ew}"


# --------------------------------------------------------------------------------------------
# local wall-clock times on DST days


def _wall(t: dt.datetime, day: dt.date) -> str:
    return f"{t:%H:%M}" if t.date() == day else f"{t:%Y-%m-%d %H:%M}"


def _gap_error(local: dt.datetime, option: str) -> PovskyError:
    """The error for a wall-clock time ``local`` (aware, ``fold=0``) skipped by the zone."""
    zone = local.tzinfo
    before, after = local.replace(fold=0).utcoffset(), local.replace(fold=1).utcoffset()
    naive = local.replace(tzinfo=None)
    # the transition instant, in (naive - after, naive - before] UTC: bisect on the offset
    lo = (naive - after).replace(tzinfo=dt.UTC)
    hi = (naive - before).replace(tzinfo=dt.UTC)
    while (hi - lo) > dt.timedelta(seconds=1):
        mid = lo + (hi - lo) / 2
        if mid.astimezone(zone).utcoffset() == before:
            lo = mid
        else:
            hi = mid
    hi = hi.replace(microsecond=0)
    jump_from = (hi + before).replace(tzinfo=None)
    jump_to = (hi + after).replace(tzinfo=None)
    day = naive.date()
    dst_change = local.replace(fold=0).dst() != local.replace(fold=1).dst()
    why = ("because of the DST change" if dst_change
           else "because of a change of the time zone's UTC offset")
    return PovskyError(
        f"{option}: the local time {naive:%H:%M} does not exist on {day} in "
        f"{timezone_name(zone)} {why}: the clocks jump from {_wall(jump_from, day)} to "
        f"{_wall(jump_to, day)}; choose a time before {_wall(jump_from, day)} or from "
        f"{_wall(jump_to, day)} on"
    )


def _existing(local: dt.datetime, option: str) -> dt.datetime:
    """``local`` (aware) if its wall-clock time exists in its zone, else the gap error."""
    back = local.astimezone(dt.UTC).astimezone(local.tzinfo)
    if back.replace(tzinfo=None) != local.replace(tzinfo=None):
        raise _gap_error(local.replace(fold=0), option)
    return local


def local_time(
    date: str | dt.date, clock: str | dt.time, tz: str | dt.tzinfo, option: str = "--time"
) -> dt.datetime:
    """The aware datetime of wall-clock ``clock`` (``HH:MM[:SS]``) on ``date`` in ``tz``.

    A time skipped by a DST change is a :class:`PovskyError` naming ``option`` and the jump of
    the clocks; a repeated one is its first occurrence (``fold=0``, before the clocks go back;
    a :class:`datetime.time` with ``fold=1`` means the second).
    """
    day = parse_date(date)
    t = parse_clock(clock, option)
    zone = parse_timezone(tz)
    return _existing(dt.datetime.combine(day, t.replace(tzinfo=None), tzinfo=zone), option)


def _aware(value: dt.datetime, zone: dt.tzinfo, option: str) -> dt.datetime:
    """A datetime bound: naive ones are wall-clock times in ``zone`` (checked like
    :func:`local_time`); aware ones keep their instant (and ``fold``), checked in their zone."""
    local = value.replace(tzinfo=zone) if value.tzinfo is None else value
    return _existing(local, option)


# --------------------------------------------------------------------------------------------
# cloudiness


def _check_b(value: float, what: str) -> float:
    if not (math.isfinite(value) and 0.0 <= value <= 1.0):
        raise PovskyError(
            f"{what}: cloudiness b = {value} is outside [0, 1] (1 = clear sky, 0 = overcast)"
        )
    return value


def _parse_csv_time(text: str, date: dt.date, tz: dt.tzinfo, where: str) -> dt.datetime:
    """A CSV row's time; ValueError when it is not a time, PovskyError (naming ``where``) when
    the DST change skips it."""
    s = text.strip()
    if "T" in s or (len(s) > 8 and "-" in s[:10]):
        return _aware(dt.datetime.fromisoformat(s), tz, where)
    try:
        clock = parse_clock(s)
    except PovskyError:
        raise ValueError(s) from None
    return local_time(date, clock, tz, option=where)


#: The largest cloudiness CSV read (a day of rows each second is ~2 MB).
CSV_MAX_BYTES = 16 << 20

def read_cloudiness_csv(
    path: str | os.PathLike, date: str | dt.date, tz: str | dt.tzinfo, *, dated: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Read ``time,b`` rows (header optional, ``#`` comments) -> (epoch seconds, b).

    Times are ``HH:MM[:SS]`` on ``date`` in ``tz``, or ISO 8601 datetimes (naive ones in
    ``tz``); they must increase.  With ``dated`` (a request over several days) every time
    must be a date-time.  Errors name the file and line.
    """
    p = Path(path)
    day = parse_date(date)
    zone = parse_timezone(tz)
    # a size limit: /dev/zero or a huge file is refused, never read whole
    text = read_limited(p, "--cloudiness", CSV_MAX_BYTES).decode("utf-8-sig")
    secs: list[float] = []
    vals: list[float] = []
    first = True
    for lineno, row in enumerate(csv.reader(io.StringIO(text)), start=1):
        cells = [c.strip() for c in row]
        if not cells or all(not c for c in cells) or cells[0].startswith("#"):
            continue
        where = f"{p}:{lineno}"
        if len(cells) != 2:
            raise PovskyError(
                f"{where}: expected 2 columns 'time,b', got {len(cells)}: {','.join(cells)!r}"
            )
        if first and not any(ch.isdigit() for ch in cells[1]):
            first = False  # header such as "time,b"
            continue
        first = False
        if dated and not ("T" in cells[0] or (len(cells[0]) > 8 and "-" in cells[0][:10])):
            raise PovskyError(
                f"{where}: {cells[0]!r} names no day; a request over several days needs ISO "
                "8601 date-times in the cloudiness CSV (e.g. 2026-06-21T12:00)")
        try:
            t = _parse_csv_time(cells[0], day, zone, where)
        except ValueError:
            raise PovskyError(
                f"{where}: {cells[0]!r} is not a time; use HH:MM or an ISO 8601 date-time"
            ) from None
        try:
            b = float(cells[1])
        except ValueError:
            raise PovskyError(f"{where}: {cells[1]!r} is not a number (b in [0, 1])") from None
        _check_b(b, where)
        s = t.timestamp()
        if secs and s <= secs[-1]:
            repeated = t.replace(fold=1 - t.fold).utcoffset() != t.utcoffset()
            hint = ("; a wall-clock time the DST change repeats means its first occurrence, "
                    "give the second one with its UTC offset (ISO 8601, e.g. "
                    f"{t.replace(fold=1).isoformat(timespec='minutes')})" if repeated else "")
            raise PovskyError(
                f"{where}: times must increase ({cells[0]} is not after the row before){hint}"
            )
        secs.append(s)
        vals.append(b)
    if not secs:
        raise PovskyError(f"{p}: no 'time,b' rows found")
    return np.asarray(secs), np.asarray(vals)


def parse_cloudiness(
    cloudiness: float | str | os.PathLike,
    times: Sequence[dt.datetime],
    date: str | dt.date,
    tz: str | dt.tzinfo,
    *,
    dated: bool = False,
) -> np.ndarray:
    """b for each frame time: a constant in [0, 1] or a ``time,b`` CSV, linearly interpolated
    in time and held constant beyond the first and last rows (``dated``: see
    :func:`read_cloudiness_csv`)."""
    value: float | None = None
    if isinstance(cloudiness, int | float):
        value = float(cloudiness)
    elif isinstance(cloudiness, str) and not os.path.exists(cloudiness):
        try:
            value = float(cloudiness)
        except ValueError:
            raise ParameterError(
                "cloudiness", f"{cloudiness!r} is neither a number in [0, 1] nor an existing "
                "CSV file of 'time,b' rows"
            ) from None
    if value is not None:
        _check_b(value, "--cloudiness")
        return np.full(len(times), value)
    secs, vals = read_cloudiness_csv(cloudiness, date, tz, dated=dated)
    frame_secs = np.array([t.timestamp() for t in times], dtype=float)
    return np.interp(frame_secs, secs, vals)


# --------------------------------------------------------------------------------------------
# the timeline


def _resolve_bound(
    value, day: dt.date, zone: dt.tzinfo, option: str, sun_times: DaylightTimes
) -> dt.datetime | None:
    if value is None:
        return None
    if isinstance(value, dt.datetime):
        return _aware(value, zone, option)
    if isinstance(value, str) and value.strip().lower() in ("sunrise", "sunset"):
        t = sun_times.sunrise if value.strip().lower() == "sunrise" else sun_times.sunset
        if t is None:
            raise PovskyError(f"{option}: there is no {value.strip().lower()} on {day}")
        return t
    return local_time(day, value, zone, option=option)


def _first_on_grid(lo: dt.datetime, midnight: dt.datetime, step: float,
                   zone: dt.tzinfo) -> dt.datetime:
    """The first instant at or after ``lo`` whose local clock reads a whole multiple of
    ``step`` minutes after ``midnight`` (counted on the wall clock, so 05:45, 06:00 on a DST
    day too); a multiple the DST change skips moves on with the clock, a repeated one is taken
    in whichever occurrence is not before ``lo``."""
    lo_wall = lo.astimezone(zone).replace(tzinfo=None)
    mid_wall = midnight.astimezone(zone).replace(tzinfo=None)
    step_td = dt.timedelta(minutes=step)
    k = math.ceil((lo_wall - mid_wall).total_seconds() / (step * 60.0) - 1e-9)
    lo_utc = lo.astimezone(dt.UTC)
    while True:
        wall = mid_wall + k * step_td
        for fold in (0, 1):
            t = wall.replace(tzinfo=zone, fold=fold).astimezone(dt.UTC)
            if t >= lo_utc - dt.timedelta(microseconds=1):
                return t.astimezone(zone)
        k += 1


def build_timeline(
    date: str | dt.date,
    lat: float,
    lon: float,
    tz: str | dt.tzinfo,
    start: str | dt.time | dt.datetime | None = None,
    end: str | dt.time | dt.datetime | None = None,
    step_minutes: float = 15.0,
    cloudiness: float | str | os.PathLike = 1.0,
    keep_night: bool = False,
    *,
    place: str | None = None,
    altitude: float = 0.0,
    pressure: float | None = None,
    temperature: float | None = None,
    delta_t: float | None = None,
    start_option: str = "--start",
    end_option: str = "--end",
) -> Timeline:
    """Frames from ``start`` to ``end`` (default sunrise to sunset) every ``step_minutes``.

    ``start``/``end`` are ``HH:MM`` local times, ``"sunrise"``/``"sunset"``, or datetimes
    (naive ones in ``tz``).  Frames step in real elapsed time from the ``start`` instant to
    the ``end`` instant; a local time skipped by a DST change is refused, a repeated one is
    its first occurrence (see the module docstring).  Errors about them name
    ``start_option``/``end_option`` (``--time`` for a still at one time).
    Polar day: the whole local day (with a note).  Polar night: :class:`PovskyError`
    ("no daylight ..."), unless ``keep_night`` (then the whole, dark day).
    ``cloudiness``: a constant b in [0, 1] or a path to a ``time,b`` CSV.
    ``altitude`` (m), ``pressure`` (hPa), ``temperature`` (C), ``delta_t`` (s) go to NREL SPA.
    """
    check_location(lat, lon)
    day = parse_date(date)
    zone = parse_timezone(tz)
    try:
        step = float(step_minutes)
    except (TypeError, ValueError):
        raise ParameterError("step", f"{step_minutes!r} is not a number of minutes") from None
    if not (math.isfinite(step) and step > 0):
        raise ParameterError(
            "step", f"the step must be a positive number of minutes, got {step_minutes}"
        )
    spa = dict(altitude=altitude, pressure=pressure, temperature=temperature, delta_t=delta_t)
    sun_times = sunrise_sunset(day, lat, lon, zone, **spa)
    notes = list(sun_times.notes)
    where = f"{lat:g}, {lon:g}"

    t_start = _resolve_bound(start, day, zone, start_option, sun_times)
    t_end = _resolve_bound(end, day, zone, end_option, sun_times)
    if sun_times.kind == "polar_night" and not keep_night:
        raise PovskyError(
            f"no daylight on {day} at {where}: the sun stays below the horizon all day "
            f"(polar night; highest elevation {sun_times.max_elevation:.1f} deg at "
            f"{sun_times.transit:%H:%M}). Choose another date or place, or keep night frames"
        )
    step_td = dt.timedelta(minutes=step)
    grid_from: dt.datetime | None = None  # the day's start that the step's grid moved on
    if t_start is None:
        lo = sun_times.day_start if sun_times.day_start is not None else sun_times.midnight
        t_start = _first_on_grid(lo, sun_times.midnight, step, zone)
        grid_from = lo
    if t_end is None:
        t_end = sun_times.day_end if sun_times.day_end is not None else sun_times.next_midnight
        if t_end == sun_times.next_midnight:
            t_end = t_end - dt.timedelta(seconds=1)  # the next midnight belongs to the next day
        if sun_times.kind == "polar_day":
            notes.append("polar day: using the whole day")
    # real elapsed time: compare and subtract in UTC (aware datetimes of one zone compare and
    # subtract by their wall clocks, which is off by the DST jump on a DST day)
    t0 = t_start.astimezone(dt.UTC)
    t1 = t_end.astimezone(dt.UTC)
    if t0 > t1 and grid_from is not None:
        first = "sunrise" if grid_from == sun_times.sunrise else "the day's start"
        last = (end_option if end is not None else
                "sunset" if t_end == sun_times.sunset else "the day's end")
        raise PovskyError(
            f"--step {step_minutes:g}: frames fall on a {step:g}-minute grid counted from "
            f"local midnight, and none falls between {first} "
            f"{grid_from.astimezone(zone):%H:%M} and {last} "
            f"{t_end.astimezone(zone):%H:%M} on {day}; give a smaller --step, or "
            f"{start_option} HH:MM for the first frame")
    if t0 > t1:
        a, b_ = t_start.astimezone(zone), t_end.astimezone(zone)
        tag = a.tzname() != b_.tzname() or a.utcoffset() != b_.utcoffset()
        fmt = "%H:%M %Z" if tag else "%H:%M"
        raise PovskyError(
            f"{start_option} {a.strftime(fmt)} is after {end_option} {b_.strftime(fmt)}; "
            "the start must come before the end"
        )
    span = (t1 - t0).total_seconds()
    n = int(math.floor(span / (step * 60.0) + 1e-9)) + 1
    if n > 1_000_000:
        raise ParameterError("step", f"{step_minutes} minutes gives {n} frames; use a larger step")
    times = [(t0 + i * step_td).astimezone(zone) for i in range(n)]
    step_note = _step_note(step, grid_from, t_start, sun_times, zone, start_option)

    pos = solar_position(times, lat, lon, **spa)
    daylight = pos.true_elevation > HORIZON_DEG
    if not daylight.any() and not keep_night:
        rise = f"{sun_times.sunrise:%H:%M}" if sun_times.sunrise else "none"
        sset = f"{sun_times.sunset:%H:%M}" if sun_times.sunset else "none"
        raise PovskyError(
            f"no daylight between {times[0]:%H:%M} and {times[-1]:%H:%M} on {day} at {where} "
            f"(sunrise {rise}, sunset {sset}); choose --start/--end within daylight, "
            "or keep night frames"
        )
    keep = np.ones(n, dtype=bool) if keep_night else daylight
    if not keep_night and not daylight.all():
        notes.append(f"left out {int((~daylight).sum())} frames with the sun below the horizon")
    times = [t for t, k in zip(times, keep, strict=True) if k]
    b = parse_cloudiness(cloudiness, times, day, zone)
    return Timeline(
        date=day, latitude=float(lat), longitude=float(lon), tz=zone, times=times,
        azimuth=pos.azimuth[keep], elevation=pos.elevation[keep],
        suns=sun_vectors(pos.azimuth[keep], pos.elevation[keep]), b=b,
        daylight=daylight[keep], sun_times=sun_times, step_minutes=step, place=place,
        notes=notes, step_note=step_note,
    )


#: a default start moved this far past the day's start by the step's grid is said
_GRID_DELAY_NOTE = dt.timedelta(minutes=30)


def _step_note(step: float, grid_from: dt.datetime | None, first: dt.datetime,
               sun_times: DaylightTimes, zone: dt.tzinfo, start_option: str) -> str | None:
    """What the step did to the day when no start was given and the grid moved the first
    frame well past sunrise (``None`` otherwise)."""
    if grid_from is None or first - grid_from < _GRID_DELAY_NOTE:
        return None
    what = "sunrise" if grid_from == sun_times.sunrise else "the day's start"
    delay = (first - grid_from).total_seconds() / 3600.0
    return (f"--step {step:g}: frames fall on a {step:g}-minute grid counted from local "
            f"midnight, so the first is {first.astimezone(zone):%H:%M}, {delay:.1f} h after "
            f"{what} {grid_from.astimezone(zone):%H:%M}; give {start_option} HH:MM to choose "
            "the first frame")
