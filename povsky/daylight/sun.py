"""Sun position (NREL SPA through pvlib), sunrise and sunset, polar day and night.

Conventions (``docs/design.md``): azimuth in degrees **east of north** (compass), elevation in
degrees above the horizon. :func:`solar_position` reports the **apparent** (refraction-corrected)
elevation: that is NREL SPA's "topocentric zenith angle" (Reda & Andreas 2004, eq. 42-43), which
the SPA test case in ``docs/pov-facts.md`` checks (50.111622 deg = pvlib's ``apparent_zenith``;
pvlib's ``zenith`` is the geometric one).  Unit sun vectors in the math frame (x = east, y = north,
z = up) come from :func:`povsky.daylight.frames.compass_to_math`.

Sunrise and sunset follow the usual almanac definition (NREL SPA, NOAA, USNO): the moment the
**geometric** centre of the sun is at ``-0.8333`` deg (34' of refraction plus 16' of
semi-diameter: the upper limb touches a sea-level horizon).  They are found by scanning the
local calendar day on a 1-minute grid of SPA positions and interpolating the crossings, which
handles polar day and night, days of the midnight sun's beginning and end (a sunset before a
sunrise), DST days of 23 or 25 hours and time zones that do not match the longitude, where
closed-form rise/set formulas would pick the wrong day or fail.

All functions are pure: no I/O, vectorised over times.
"""

from __future__ import annotations

import datetime as dt
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

import numpy as np
import pandas as pd
import pvlib

from povsky.daylight.frames import compass_to_math
from povsky.errors import ParameterError, PovskyError

__all__ = [
    "HORIZON_DEG",
    "SolarPosition",
    "DaylightTimes",
    "parse_timezone",
    "timezone_name",
    "parse_date",
    "parse_clock",
    "check_location",
    "check_date",
    "local_datetime",
    "solar_position",
    "sun_vectors",
    "sunrise_sunset",
]

#: Geometric elevation of the sun's centre at sunrise/sunset (degrees): refraction 34' + radius 16'.
HORIZON_DEG = -0.8333

_OFFSET_RE = re.compile(
    r"^(?:UTC|GMT)?\s*(?P<sign>[+-])(?P<h>\d{1,2})(?::?(?P<m>\d{2}))?$", re.IGNORECASE
)


# --------------------------------------------------------------------------------------------
# Parsing and validation of user input


def parse_timezone(tz: str | dt.tzinfo) -> dt.tzinfo:
    """An IANA zone (``Europe/Berlin``, DST-aware) or a fixed offset (``+02:00``, ``UTC-7``).

    ``UTC``, ``GMT`` and ``Z`` mean UTC.  Raises :class:`PovskyError` naming ``--tz``.
    """
    if isinstance(tz, dt.tzinfo):
        return tz
    text = str(tz).strip()
    if text.upper() in ("UTC", "GMT", "Z", "UTC+0", "UTC-0", "+00:00", "-00:00"):
        return dt.UTC
    m = _OFFSET_RE.match(text)
    if m:
        hours, minutes = int(m["h"]), int(m["m"] or 0)
        limit = 14 * 60 if m["sign"] == "+" else 12 * 60
        if minutes >= 60 or hours * 60 + minutes > limit:
            raise ParameterError(
                "tz", f"UTC offset {text!r} is out of range; offsets go from -12:00 to +14:00"
            )
        delta = dt.timedelta(hours=hours, minutes=minutes)
        return dt.timezone(-delta if m["sign"] == "-" else delta)
    try:
        if not text or ".." in text or text.startswith("/"):
            raise ValueError(text)
        return ZoneInfo(text)
    except (ZoneInfoNotFoundError, ValueError, OSError):
        raise ParameterError(
            "tz", f"unknown time zone {text!r}; give an IANA name such as 'America/New_York' "
            "or 'Europe/Berlin', or a UTC offset such as '+02:00' or 'UTC-7'"
        ) from None


def timezone_name(tz: dt.tzinfo) -> str:
    """A printable name: the IANA key, or the offset as ``UTC+02:00``."""
    key = getattr(tz, "key", None)
    if key:
        return str(key)
    off = tz.utcoffset(None) if not isinstance(tz, ZoneInfo) else None
    if off is None:
        return str(tz)
    if off == dt.timedelta(0):
        return "UTC"
    sign = "+" if off >= dt.timedelta(0) else "-"
    minutes = abs(int(off.total_seconds())) // 60
    return f"UTC{sign}{minutes // 60:02d}:{minutes % 60:02d}"


def parse_date(date: str | dt.date, option: str = "--date") -> dt.date:
    """``YYYY-MM-DD`` (or a :class:`datetime.date`) -> date; :class:`PovskyError` otherwise."""
    if isinstance(date, dt.datetime):
        return date.date()
    if isinstance(date, dt.date):
        return date
    try:
        day = dt.date.fromisoformat(str(date).strip())
    except ValueError:
        raise PovskyError(
            f"{option}: {date!r} is not a valid date; use YYYY-MM-DD, e.g. 2026-06-21"
        ) from None
    return check_date(day, option)


#: the last year of the sun's position model (NREL SPA's Delta T table; pvlib warns after it)
LAST_YEAR = 3000


def check_date(day: dt.date, option: str = "--date") -> dt.date:
    """``day``, or :class:`PovskyError` naming ``option`` when the sun model does not reach it."""
    if day.year > LAST_YEAR:
        raise PovskyError(f"{option}: {day} is after {LAST_YEAR}-12-31, the last year the sun's "
                          f"position model (NREL SPA) is made for; give an earlier date")
    return day


def parse_clock(text: str | dt.time, option: str = "--time") -> dt.time:
    """``HH:MM`` or ``HH:MM:SS`` (24-hour clock) -> :class:`datetime.time`."""
    if isinstance(text, dt.time):
        return text
    s = str(text).strip()
    m = re.fullmatch(r"(\d{1,2}):(\d{2})(?::(\d{2}(?:\.\d+)?))?", s)
    if m:
        h, mi = int(m[1]), int(m[2])
        sec = float(m[3]) if m[3] else 0.0
        if h <= 23 and mi <= 59 and sec < 60:
            whole = int(sec)
            return dt.time(h, mi, whole, int(round((sec - whole) * 1e6)) % 1000000)
    raise PovskyError(f"{option}: {text!r} is not a valid time of day; use HH:MM, e.g. 07:30")


def check_location(latitude: float, longitude: float) -> None:
    """Raise :class:`PovskyError` naming ``--lat``/``--lon`` for values outside the globe."""
    try:
        lat = float(latitude)
    except (TypeError, ValueError):
        raise ParameterError("lat", f"{latitude!r} is not a number; give degrees north") from None
    try:
        lon = float(longitude)
    except (TypeError, ValueError):
        raise ParameterError("lon", f"{longitude!r} is not a number; give degrees east") from None
    if not (np.isfinite(lat) and -90.0 <= lat <= 90.0):
        raise ParameterError(
            "lat", f"latitude {latitude} is outside [-90, 90]; give degrees north "
            "(south negative), e.g. --lat 39.95"
        )
    if not (np.isfinite(lon) and -180.0 <= lon <= 180.0):
        raise ParameterError(
            "lon", f"longitude {longitude} is outside [-180, 180]; give degrees east "
            "(west negative), e.g. --lon -75.19"
        )


def local_datetime(
    date: str | dt.date, clock: str | dt.time, tz: str | dt.tzinfo, option: str = "--time"
) -> dt.datetime:
    """The aware datetime of wall-clock ``clock`` on ``date`` in ``tz``.

    A wall time skipped by a DST change (e.g. 02:30 when clocks jump to 03:00) is an error;
    a repeated one (clocks going back) means its first occurrence.
    """
    day = parse_date(date)
    t = parse_clock(clock, option)
    zone = parse_timezone(tz)
    local = dt.datetime.combine(day, t, tzinfo=zone)
    back = local.astimezone(dt.UTC).astimezone(zone)
    if back.replace(tzinfo=None) != local.replace(tzinfo=None):
        raise PovskyError(
            f"{option}: {t.strftime('%H:%M')} does not exist on {day} in {timezone_name(zone)} "
            "(the clocks jump forward); choose another time"
        )
    return local


# --------------------------------------------------------------------------------------------
# Sun position


@dataclass(frozen=True)
class SolarPosition:
    """Sun positions for F times (all arrays (F,), degrees).

    ``elevation`` is apparent (refraction-corrected, NREL SPA's topocentric elevation),
    ``true_elevation`` geometric; ``azimuth`` east of north in [0, 360).
    """

    azimuth: np.ndarray
    elevation: np.ndarray
    true_elevation: np.ndarray

    @property
    def apparent_zenith(self) -> np.ndarray:
        return 90.0 - self.elevation

    @property
    def vectors(self) -> np.ndarray:
        """Unit vectors to the sun (F, 3) in the math frame (apparent elevation)."""
        return sun_vectors(self.azimuth, self.elevation)


def _to_index(times) -> pd.DatetimeIndex:
    """Aware datetimes / DatetimeIndex / one datetime -> a UTC DatetimeIndex."""
    if isinstance(times, pd.DatetimeIndex):
        idx = times
    elif isinstance(times, dt.datetime | pd.Timestamp):
        idx = pd.DatetimeIndex([times])
    else:
        items = list(times)
        if any(getattr(t, "tzinfo", None) is None for t in items):
            raise ValueError("solar_position needs time-zone-aware datetimes")
        idx = pd.DatetimeIndex([pd.Timestamp(t).tz_convert("UTC") for t in items])
    if idx.tz is None:
        raise ValueError("solar_position needs time-zone-aware datetimes")
    return idx.tz_convert("UTC")


def solar_position(
    times: Sequence[dt.datetime] | pd.DatetimeIndex | dt.datetime,
    latitude: float,
    longitude: float,
    *,
    altitude: float = 0.0,
    pressure: float | None = None,
    temperature: float | None = None,
    delta_t: float | None = None,
) -> SolarPosition:
    """Sun azimuth and elevation by NREL SPA (``pvlib.solarposition.spa_python``).

    ``times`` are aware datetimes; ``altitude`` metres above sea level; ``pressure`` in
    **hPa (mbar)** (default: standard atmosphere at ``altitude``); ``temperature`` deg C
    (default 12); ``delta_t`` = TT - UT1 in seconds (default: pvlib's estimate for the date).
    """
    check_location(latitude, longitude)
    idx = _to_index(times)
    if pressure is None:
        pressure_pa = float(pvlib.atmosphere.alt2pres(altitude))
    else:
        pressure_pa = float(pressure) * 100.0
    temp = 12.0 if temperature is None else float(temperature)
    if len(idx) == 0:
        empty = np.zeros(0)
        return SolarPosition(empty, empty, empty)
    sp = pvlib.solarposition.spa_python(
        idx, float(latitude), float(longitude), altitude=float(altitude),
        pressure=pressure_pa, temperature=temp, delta_t=delta_t,
    )
    return SolarPosition(
        azimuth=sp["azimuth"].to_numpy(dtype=float) % 360.0,
        elevation=sp["apparent_elevation"].to_numpy(dtype=float),
        true_elevation=sp["elevation"].to_numpy(dtype=float),
    )


def sun_vectors(azimuth_deg, elevation_deg) -> np.ndarray:
    """Unit vectors to the sun, math frame (..., 3): ``(sin A cos E, cos A cos E, sin E)``."""
    return compass_to_math(azimuth_deg, elevation_deg)


# --------------------------------------------------------------------------------------------
# Sunrise, sunset


@dataclass(frozen=True)
class DaylightTimes:
    """Daylight on one local calendar day.

    ``kind`` is ``"normal"``, ``"polar_day"`` (the sun never sets: ``sunrise``/``sunset``
    None, the day is all daylight) or ``"polar_night"`` (it never rises: no daylight).
    ``sunrise`` is the first rise and ``sunset`` the last set of the day (either may be None on
    the days the midnight sun begins or ends).  ``day_start``/``day_end`` bound the daylight
    (local midnight when the sun is up then); None in polar night.  ``transit`` is the time of
    the highest (geometric) elevation ``max_elevation``.
    """

    date: dt.date
    kind: str
    sunrise: dt.datetime | None
    sunset: dt.datetime | None
    day_start: dt.datetime | None
    day_end: dt.datetime | None
    transit: dt.datetime
    max_elevation: float
    midnight: dt.datetime
    next_midnight: dt.datetime
    notes: tuple[str, ...] = field(default=())

    @property
    def has_daylight(self) -> bool:
        return self.kind != "polar_night"


def _local_midnight(day: dt.date, zone: dt.tzinfo) -> dt.datetime:
    """Aware local midnight; if midnight is skipped by DST, the first instant of the day."""
    m = dt.datetime.combine(day, dt.time(0), tzinfo=zone)
    back = m.astimezone(dt.UTC).astimezone(zone)
    if back.date() != day:  # nonexistent midnight -> it maps into the day (later); use it
        return back
    return m


def sunrise_sunset(
    date: str | dt.date,
    latitude: float,
    longitude: float,
    tz: str | dt.tzinfo,
    *,
    altitude: float = 0.0,
    pressure: float | None = None,
    temperature: float | None = None,
    delta_t: float | None = None,
    step_seconds: float = 60.0,
) -> DaylightTimes:
    """Sunrise, sunset and polar day/night for a local calendar day (see module docstring).

    The day is sampled every ``step_seconds`` (default 1 min) from local midnight to the next
    local midnight; crossings of the geometric elevation ``HORIZON_DEG`` are interpolated
    linearly between samples (error well under a second), the transit parabolically.
    """
    check_location(latitude, longitude)
    day = parse_date(date)
    zone = parse_timezone(tz)
    try:
        start = _local_midnight(day, zone)
        stop = _local_midnight(day + dt.timedelta(days=1), zone)
        t0 = start.astimezone(dt.UTC)
    except OverflowError:  # 0001-01-01 east of Greenwich begins before year 1 in UTC
        raise ParameterError("date", f"{day} in {timezone_name(zone)} begins before "
                          "0001-01-01 00:00 UTC, the earliest time povsky can count; give a "
                          "later date") from None
    span = (stop - start).total_seconds()
    n = int(np.ceil(span / step_seconds)) + 1
    secs = np.minimum(np.arange(n) * float(step_seconds), span)
    idx = pd.Timestamp(t0) + pd.to_timedelta(secs, unit="s")
    pos = solar_position(
        idx, latitude, longitude, altitude=altitude, pressure=pressure,
        temperature=temperature, delta_t=delta_t,
    )
    h = pos.true_elevation - HORIZON_DEG

    def at(sec: float) -> dt.datetime:
        return (t0 + dt.timedelta(seconds=float(sec))).astimezone(zone)

    # transit: highest sample, refined by a parabola through its neighbours
    k = int(np.argmax(h))
    tk = secs[k]
    if 0 < k < n - 1:
        y0, y1, y2 = h[k - 1], h[k], h[k + 1]
        denom = y0 - 2 * y1 + y2
        if denom < 0:
            tk = secs[k] + 0.5 * (y0 - y2) / denom * step_seconds
    transit = at(tk)
    max_el = float(pos.true_elevation[k])

    up = h > 0
    i = np.nonzero(up[:-1] != up[1:])[0]
    frac = h[i] / (h[i] - h[i + 1])
    cross = secs[i] + frac * (secs[i + 1] - secs[i])
    rising = ~up[i]
    rises = cross[rising]
    sets = cross[~rising]
    notes: list[str] = []
    where = f"{latitude:.4g}, {longitude:.4g}"
    if not up.any():
        return DaylightTimes(
            day, "polar_night", None, None, None, None, transit, max_el, start, stop,
            (f"polar night: the sun stays below the horizon all day on {day} at {where} "
             f"(highest elevation {max_el:.1f} deg at {transit:%H:%M})",),
        )
    if up.all():
        return DaylightTimes(
            day, "polar_day", None, None, start, stop, transit, max_el, start, stop,
            (f"polar day: the sun does not set on {day} at {where} "
             f"(lowest elevation {float(pos.true_elevation.min()):.1f} deg)",),
        )
    sunrise = at(rises[0]) if len(rises) else None
    sunset = at(sets[-1]) if len(sets) else None
    day_start = start if up[0] else sunrise
    day_end = stop if up[-1] else sunset
    if up[0]:
        notes.append(f"the sun is already up at 00:00 local time on {day}")
    if up[-1]:
        notes.append(f"the sun is still up at 24:00 local time on {day}")
    if len(rises) + len(sets) > 2:
        notes.append("the sun sets and rises more than once on this day; night frames are left out")
    return DaylightTimes(
        day, "normal", sunrise, sunset, day_start, day_end, transit, max_el, start, stop,
        tuple(notes),
    )
