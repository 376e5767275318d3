"""Per-frame weather: each frame's sun, DNI, DHI and Perez sky from a weather file.

:func:`weather_frames` maps a request's :class:`~povsky.daylight.timeline.Timeline` (its
frame times and sun positions) onto a :class:`~povsky.daylight.weather.Weather` file's
records by the file's hour labelling (:mod:`povsky.daylight.weather`: hour ending, local
standard time, linear between the hours' centres) and gives per frame the sun vector, the
interpolated DNI/DHI/GHI (W/m^2), the Perez all-weather sky
(:class:`~povsky.sky.perez.PerezSky`: coefficients, the CIE form, the absolute scale in
kcd/m^2), the beam's direct normal illuminance (klux) and the file lines it came from.
:func:`weather_timeline` builds the timeline from the file's site (latitude, longitude,
elevation, its standard-time zone unless ``tz`` is given) first.

The sky model is passed in (``sky_model``, :func:`povsky.sky.perez.perez_sky` from the
library, :func:`povsky.api.settings.day_weather`): the daylight stage does not import the sky
stage (``tests/test_layout.py``).  Without one, frames carry the weather only (``sky`` None).

Night: a frame whose sun is at or below the horizon (apparent elevation <= 0) has no sun and
no sky, whatever the file says (the Perez model is defined for a sun above the horizon;
gendaylit prints a black sky there too); such frames exist only with ``keep_night``.
"""

from __future__ import annotations

import datetime as dt
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from povsky.daylight.timeline import Timeline, build_timeline
from povsky.daylight.weather import Weather, read_weather
from povsky.daylight.weathercheck import site_mismatch, year_note
from povsky.errors import PovskyError

#: ``sky_model(dni, dhi, zenith_deg, day_of_year, dew_point_c_or_None)`` -> a sky object with
#: ``sun``, ``sky``, ``beam_illuminance``, ``zenith_luminance``, ``coefficients`` and
#: ``clamps`` (:class:`povsky.sky.perez.PerezSky`).  A model with a ``many`` attribute
#: (:func:`povsky.sky.perez.perez_skies`: the same arguments as arrays over the frames, the
#: dew point NaN where unknown, a list of skies back) is called once for all frames.
SkyModel = Callable[[float, float, float, int, float | None], Any]

__all__ = ["WeatherFrame", "WeatherFrames", "weather_frames", "weather_timeline"]


@dataclass(frozen=True)
class WeatherFrame:
    """One frame's weather: time (as the timeline shows it), its standard time in the file,
    the math-frame sun vector and elevation (deg), irradiances (W/m^2; as interpolated from
    the file, also at night), dew point (deg C or NaN), the sky (a
    :class:`~povsky.sky.perez.PerezSky`, or None without a sky model), and the file lines of
    the records used.  ``night``: the sun at or below the horizon (no sun, no sky)."""

    index: int
    time: dt.datetime
    standard_time: dt.datetime
    sun: np.ndarray
    elevation: float
    dni: float
    dhi: float
    ghi: float
    dew_point: float
    day_of_year: int
    night: bool
    lines: tuple[int, ...]
    sky: Any = None

    @property
    def has_sun(self) -> bool:
        """False: no sun pass for this frame (DNI = 0 or the sun down)."""
        return self.sky.sun if self.sky is not None else (not self.night and self.dni > 0)

    @property
    def beam_illuminance(self) -> float:
        """Direct normal illuminance of the beam, klux (0 without sun; needs the sky)."""
        return float(self.sky.beam_illuminance) if self.sky is not None else 0.0

    def source(self, path: os.PathLike | str) -> str:
        """``FILE:LINE`` or ``FILE:LINE,LINE`` of the records this frame used."""
        return f"{path}:" + ",".join(str(n) for n in self.lines)


@dataclass
class WeatherFrames:
    """The per-frame weather of a timeline (``frames[i]`` is the timeline's frame i)."""

    weather: Weather
    timeline: Timeline
    frames: list[WeatherFrame]
    notes: list[str] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.frames)

    def __iter__(self) -> Iterator[WeatherFrame]:
        return iter(self.frames)

    def __getitem__(self, i: int) -> WeatherFrame:
        return self.frames[i]

    @property
    def dni(self) -> np.ndarray:
        return np.array([f.dni for f in self.frames])

    @property
    def dhi(self) -> np.ndarray:
        return np.array([f.dhi for f in self.frames])

    @property
    def coefficients(self) -> np.ndarray:
        """(F, 5) Perez a, b, c, d, e (clamped) per frame (needs the sky model)."""
        return np.array([f.sky.coefficients for f in self.frames]).reshape(-1, 5)

    @property
    def zenith_luminance(self) -> np.ndarray:
        """(F,) the sky's zenith luminance, kcd/m^2 (0: no sky; needs the sky model)."""
        return np.array([f.sky.zenith_luminance for f in self.frames])

    @property
    def beam_illuminance(self) -> np.ndarray:
        """(F,) the beam's direct normal illuminance, klux (0: no sun)."""
        return np.array([f.beam_illuminance for f in self.frames])

    @property
    def has_sun(self) -> np.ndarray:
        return np.array([f.has_sun for f in self.frames], dtype=bool)


def weather_frames(timeline: Timeline, weather: Weather,
                   sky_model: SkyModel | None = None) -> WeatherFrames:
    """The per-frame weather of ``timeline`` from ``weather`` and, with ``sky_model``, each
    frame's sky from its DNI, DHI (0 at night), sun zenith, day and dew point.

    A frame that needs a missing or invalid record, or lies outside the file, is a
    :class:`PovskyError` naming the file and line.
    """
    sample = weather.at(timeline.times)
    frames = []
    notes = list(weather.notes)
    years = year_note(weather, timeline.times, sample)
    if years:
        notes.append(years)
    el_all = np.asarray(timeline.elevation, dtype=float).reshape(-1)
    night_all = el_all <= 0.0  # no sun and no sky (module docstring)
    doy_all = np.array([t.timetuple().tm_yday for t in sample.standard_times], dtype=int)
    skies = None
    many = getattr(sky_model, "many", None)
    if many is not None and len(timeline.times):  # every frame at once (vectorised)
        skies = many(np.where(night_all, 0.0, np.asarray(sample.dni, dtype=float)),
                     np.where(night_all, 0.0, np.asarray(sample.dhi, dtype=float)),
                     90.0 - el_all, doy_all, np.asarray(sample.dew_point, dtype=float))
    for i, t in enumerate(timeline.times):
        el = float(el_all[i])
        std = sample.standard_times[i]
        dew = float(sample.dew_point[i])
        dni, dhi = float(sample.dni[i]), float(sample.dhi[i])
        night = bool(night_all[i])
        doy = int(doy_all[i])
        sky = None
        if skies is not None:
            sky = skies[i]
        elif sky_model is not None:
            sky = sky_model(0.0 if night else dni, 0.0 if night else dhi, 90.0 - el, doy,
                            None if not np.isfinite(dew) else dew)
        frames.append(WeatherFrame(
            index=i, time=t, standard_time=std, sun=timeline.suns[i].copy(), elevation=el,
            dni=dni, dhi=dhi, ghi=float(sample.ghi[i]), dew_point=dew, day_of_year=doy,
            night=night, lines=sample.lines[i], sky=sky))
    clamped = [f for f in frames if f.sky is not None and f.sky.clamps]
    if clamped:
        kinds = sorted({c for f in clamped for c in f.sky.clamps})
        notes.append(f"Perez sky clamps at {len(clamped)} of {len(frames)} frames: "
                     + "; ".join(kinds) + " (docs/weather.md)")
    return WeatherFrames(weather=weather, timeline=timeline, frames=frames, notes=notes)


def weather_timeline(
    weather: Weather | str | os.PathLike,
    date: str | dt.date,
    start=None,
    end=None,
    step_minutes: float = 60.0,
    keep_night: bool = False,
    *,
    tz: str | dt.tzinfo | None = None,
    lat: float | None = None,
    lon: float | None = None,
    place: str | None = None,
    sky_model: SkyModel | None = None,
) -> WeatherFrames:
    """The timeline of ``date`` at the weather file's site, and its per-frame weather.

    The place is the file's (latitude, longitude, elevation; the clock its standard time)
    unless ``lat``/``lon``/``tz`` are given; ``start``/``end``/``step_minutes``/
    ``keep_night`` as in :func:`~povsky.daylight.timeline.build_timeline`.  A ``lat``/``lon``
    far from the file's site is refused (:mod:`povsky.daylight.weathercheck`).
    """
    w = weather if isinstance(weather, Weather) else read_weather(weather)
    if (lat is None) != (lon is None):
        raise PovskyError("weather: give both lat and lon (or neither, for the file's site)")
    site = w.site
    if lat is not None and lon is not None:
        far = site_mismatch(w, lat, lon, ("lat", "lon"))
        if far:
            raise PovskyError(f"weather: {far}")
    timeline = build_timeline(
        date, site.latitude if lat is None else lat, site.longitude if lon is None else lon,
        site.tz if tz is None else tz, start, end, step_minutes, 1.0, keep_night,
        place=place or site.name, altitude=site.elevation)
    return weather_frames(timeline, w, sky_model)
