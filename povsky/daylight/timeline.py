"""A day's frames: times, sun positions, sun vectors and cloudiness ``b`` (paper section 4.4).

:func:`build_timeline` turns a date, a place, a time zone, a time range and a step into the
per-frame inputs of :func:`povsky.sky.weights.image_weights`: sun vectors ``(F, 3)`` in the
math frame (x = east, y = north, z = up) and ``b (F,)`` (1 = clear, 0 = overcast).
:func:`weights_table` and the writers put the resulting weights into JSON/CSV for inspection
or other tools.

Frame times are ``start + k * step`` in absolute time (so a DST change shows as a jump of the
clock, not as a missing or doubled frame).  When ``start`` is not given, the range starts at
sunrise and the first frame is the first whole multiple of the step after local midnight at or
after sunrise, so the clock reads e.g. 05:45, 06:00, ... .  A frame is *daylight* when the
sun's centre is above the almanac horizon (:data:`povsky.daylight.sun.HORIZON_DEG`, the sunrise
definition); others are left out unless ``keep_night``.
"""

from __future__ import annotations

import csv
import datetime as dt
import io
import json
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from povsky import atomic
from povsky.daylight.sun import (
    HORIZON_DEG,
    DaylightTimes,
    check_location,
    local_datetime,
    parse_date,
    parse_timezone,
    solar_position,
    sun_vectors,
    sunrise_sunset,
    timezone_name,
)
from povsky.errors import PovskyError

__all__ = [
    "Timeline",
    "TimelineFrame",
    "build_timeline",
    "parse_cloudiness",
    "read_cloudiness_csv",
    "weights_table",
    "write_weights_json",
    "write_weights_csv",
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
# cloudiness


def _check_b(value: float, what: str) -> float:
    if not (math.isfinite(value) and 0.0 <= value <= 1.0):
        raise PovskyError(
            f"{what}: cloudiness b = {value} is outside [0, 1] (1 = clear sky, 0 = overcast)"
        )
    return value


def _parse_csv_time(text: str, date: dt.date, tz: dt.tzinfo) -> dt.datetime:
    s = text.strip()
    if "T" in s or (len(s) > 8 and "-" in s[:10]):
        t = dt.datetime.fromisoformat(s)
        return t.replace(tzinfo=tz) if t.tzinfo is None else t
    return local_datetime(date, s, tz, option="time")


def read_cloudiness_csv(
    path: str | os.PathLike, date: str | dt.date, tz: str | dt.tzinfo
) -> tuple[np.ndarray, np.ndarray]:
    """Read ``time,b`` rows (header optional, ``#`` comments) -> (epoch seconds, b).

    Times are ``HH:MM[:SS]`` on ``date`` in ``tz``, or ISO 8601 datetimes (naive ones in
    ``tz``); they must increase.  Errors name the file and line.
    """
    p = Path(path)
    day = parse_date(date)
    zone = parse_timezone(tz)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise PovskyError(f"--cloudiness: cannot read {p}: {exc.strerror or exc}") from None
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
        try:
            t = _parse_csv_time(cells[0], day, zone)
        except (ValueError, PovskyError):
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
            raise PovskyError(
                f"{where}: times must increase ({cells[0]} is not after the row before)"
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
) -> np.ndarray:
    """b for each frame time: a constant in [0, 1] or a ``time,b`` CSV, linearly interpolated
    in time and held constant beyond the first and last rows."""
    value: float | None = None
    if isinstance(cloudiness, int | float):
        value = float(cloudiness)
    elif isinstance(cloudiness, str) and not os.path.exists(cloudiness):
        try:
            value = float(cloudiness)
        except ValueError:
            raise PovskyError(
                f"--cloudiness: {cloudiness!r} is neither a number in [0, 1] nor an existing "
                "CSV file of 'time,b' rows"
            ) from None
    if value is not None:
        _check_b(value, "--cloudiness")
        return np.full(len(times), value)
    secs, vals = read_cloudiness_csv(cloudiness, date, tz)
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
        return value.replace(tzinfo=zone) if value.tzinfo is None else value
    if isinstance(value, str) and value.strip().lower() in ("sunrise", "sunset"):
        t = sun_times.sunrise if value.strip().lower() == "sunrise" else sun_times.sunset
        if t is None:
            raise PovskyError(f"{option}: there is no {value.strip().lower()} on {day}")
        return t
    return local_datetime(day, value, zone, option=option)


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
) -> Timeline:
    """Frames from ``start`` to ``end`` (default sunrise to sunset) every ``step_minutes``.

    ``start``/``end`` are ``HH:MM`` local times, ``"sunrise"``/``"sunset"``, or datetimes.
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
        raise PovskyError(f"--step: {step_minutes!r} is not a number of minutes") from None
    if not (math.isfinite(step) and step > 0):
        raise PovskyError(
            f"--step: the step must be a positive number of minutes, got {step_minutes}"
        )
    spa = dict(altitude=altitude, pressure=pressure, temperature=temperature, delta_t=delta_t)
    sun_times = sunrise_sunset(day, lat, lon, zone, **spa)
    notes = list(sun_times.notes)
    where = f"{lat:g}, {lon:g}"

    t_start = _resolve_bound(start, day, zone, "--start", sun_times)
    t_end = _resolve_bound(end, day, zone, "--end", sun_times)
    if sun_times.kind == "polar_night" and not keep_night:
        raise PovskyError(
            f"no daylight on {day} at {where}: the sun stays below the horizon all day "
            f"(polar night; highest elevation {sun_times.max_elevation:.1f} deg at "
            f"{sun_times.transit:%H:%M}). Choose another date or place, or keep night frames"
        )
    step_td = dt.timedelta(minutes=step)
    if t_start is None:
        lo = sun_times.day_start if sun_times.day_start is not None else sun_times.midnight
        # first whole multiple of the step after local midnight at or after `lo`
        since = (lo - sun_times.midnight).total_seconds()
        k = math.ceil(since / (step * 60.0) - 1e-9)
        t_start = sun_times.midnight + k * step_td
    if t_end is None:
        t_end = sun_times.day_end if sun_times.day_end is not None else sun_times.next_midnight
        if t_end == sun_times.next_midnight:
            t_end = t_end - dt.timedelta(seconds=1)  # the next midnight belongs to the next day
        if sun_times.kind == "polar_day":
            notes.append("polar day: using the whole day")
    if t_start > t_end:
        raise PovskyError(
            f"--start {t_start.astimezone(zone):%H:%M} is after --end "
            f"{t_end.astimezone(zone):%H:%M}; the start must come before the end"
        )
    span = (t_end - t_start).total_seconds()
    n = int(math.floor(span / (step * 60.0) + 1e-9)) + 1
    if n > 1_000_000:
        raise PovskyError(f"--step: {step_minutes} minutes gives {n} frames; use a larger step")
    t0 = t_start.astimezone(dt.UTC)
    times = [(t0 + i * step_td).astimezone(zone) for i in range(n)]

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
        notes=notes,
    )


# --------------------------------------------------------------------------------------------
# weights tables


def _iso(t: dt.datetime | None) -> str | None:
    return None if t is None else t.isoformat(timespec="seconds")


def weights_table(
    timeline: Timeline,
    weights: np.ndarray,
    images: Sequence[dict] | None = None,
    **extra,
) -> dict:
    """The per-frame weights as a JSON-ready dict.

    ``{"date", "place": {...}, "sunrise", "sunset", "images": [...], "frames": [{"time": ISO
    8601 with UTC offset, "azimuth": deg east of north, "elevation": apparent deg, "b",
    "weights": [...]}]}``; ``images`` (e.g. the manifest's entries) label the weight columns.
    """
    w = np.asarray(weights, dtype=float)
    if w.ndim != 2 or w.shape[0] != len(timeline):
        raise ValueError(f"weights must be (F={len(timeline)}, n_images), got {w.shape}")
    cols: list[dict] = []
    if images is not None:
        if len(images) != w.shape[1]:
            raise ValueError(f"{len(images)} images for {w.shape[1]} weight columns")
        for im in images:
            cols.append({k: im.get(k) for k in ("kind", "direction", "key", "file") if k in im})
    st = timeline.sun_times
    table = {
        "date": timeline.date.isoformat(),
        "place": {
            "name": timeline.place, "latitude": timeline.latitude,
            "longitude": timeline.longitude, "tz": timeline.tz_name,
        },
        "sunrise": _iso(st.sunrise),
        "sunset": _iso(st.sunset),
        "daylight": st.kind,
        "step_minutes": timeline.step_minutes,
        "images": cols,
        "frames": [
            {
                "time": _iso(t),
                "azimuth": round(float(timeline.azimuth[i]), 6),
                "elevation": round(float(timeline.elevation[i]), 6),
                "b": float(timeline.b[i]),
                "weights": [float(v) for v in w[i]],
            }
            for i, t in enumerate(timeline.times)
        ],
    }
    table.update(extra)
    return table


def _column_names(table: dict, n: int) -> list[str]:
    names = []
    sky = 0
    for j in range(n):
        im = table["images"][j] if j < len(table.get("images", [])) else {}
        kind = im.get("kind")
        if kind == "sky":
            names.append(f"w_sky{sky}")
            sky += 1
        elif kind:
            names.append(f"w_{kind}")
        else:
            names.append(f"w{j}")
    return names


def write_weights_json(path: str | os.PathLike, table: dict) -> None:
    """Write :func:`weights_table` output as JSON, atomically."""
    atomic.write_text(path, json.dumps(table, indent=1) + "\n")


def weights_csv_text(table: dict) -> str:
    """The frames of :func:`weights_table` as CSV (time, azimuth, elevation, b, weights)."""
    frames = table["frames"]
    n = len(frames[0]["weights"]) if frames else len(table.get("images", []))
    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(["time", "azimuth", "elevation", "b", *_column_names(table, n)])
    for f in frames:
        wr.writerow([f["time"], f["azimuth"], f["elevation"], f["b"],
                     *(repr(float(v)) for v in f["weights"])])
    return buf.getvalue()


def write_weights_csv(path: str | os.PathLike, table: dict) -> None:
    """Write :func:`weights_csv_text` to ``path``, atomically."""
    atomic.write_text(path, weights_csv_text(table))
