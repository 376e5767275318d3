"""A day of a weather file as per-frame skies and sun beams (Perez frames).

:func:`weather_sky_timeline` turns a day's timeline and its per-frame weather
(:class:`povsky.daylight.weatherframes.WeatherFrames`, each frame's Perez all-weather sky,
:mod:`povsky.sky.perez`) into what the plan and the compositor need (``weather`` of the day:
:func:`povsky.api.settings.day_timeline`); :func:`weather_day` does it from a file's path
(EPW / TMY3 / TMY2, :mod:`povsky.daylight.weather`).  It lives in the compose stage because
it joins the daylight stage's weather to the sky stage's :class:`FrameSkies`:

* **the sky**: a :class:`povsky.sky.anysky.FrameSkies` of each frame's Perez sky in CIE form
  (:attr:`povsky.sky.perez.PerezSky.cie`, relative to the zenith) with the absolute scales
  ``clear = Lz L1(s)``, ``overcast = 0`` (kcd/m^2): ``Lz`` is the zenith luminance of the sky
  normalised so that its horizontal illuminance is DHI x the Perez (1990) diffuse luminous
  efficacy.  The frame's sky is then exactly ``Lz L1(s) phi(u_z) f(u . s)``, the Perez
  luminance, composed by least squares on the bake's images (:mod:`povsky.sky.anysky`) and
  exact where the camera sees it (:mod:`povsky.compose.exactsky`).  Night frames and DHI = 0
  have no sky (scales 0).
* **the sun**: the beam's direct normal illuminance DNI x the Perez direct efficacy (klux),
  as a POV-Ray light colour ``E_n / pi`` next to a sky in kcd/m^2
  (:func:`povsky.daylight.photometry.beam_colour`).  DNI = 0 (or the sun down): no beam, no
  direct-sun image for that frame.  The timeline's ``b`` is 1 for a frame with a beam and 0
  without: for weather frames b only switches the sun pass on and off (the sky's scale is
  the file's, not ``b``'s).
* **colour** (``--sky-colour preetham``): Preetham's chromaticity (the clear sky's model,
  :mod:`povsky.sky.colour`) weighted by the frame's clearness, ``w = clip((epsilon - 1) /
  (6.2 - 1), 0, 1)`` (Perez's clearness: 1 = overcast, 6.2 = the clearest bin's lower
  edge): the frame's colour factor is ``1 + w (g_preetham - 1)``, neutral for an overcast
  sky (overcast skies stay neutral), the full Preetham blue for a clear one.  The
  sun's colour is the bake's (its spectral transmittance at the sun's air mass).

Units: luminance kcd/m^2, illuminance klux, irradiance W/m^2 (the file's).
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass, field

import numpy as np

from povsky.daylight.timeline import Timeline
from povsky.daylight.weatherframes import WeatherFrames, weather_timeline
from povsky.sky.anysky import FrameSkies
from povsky.sky.models import l1
from povsky.sky.perez import perez_sky

__all__ = ["CLEAR_EPSILON", "WeatherTimeline", "colour_share", "frame_skies", "join_days",
           "join_frame_skies", "weather_day", "weather_sky_timeline"]

#: Perez's clearness at the lower edge of the clearest bin (8): full Preetham colour above.
CLEAR_EPSILON = 6.2


def colour_share(epsilon) -> np.ndarray:
    """The share of Preetham's colour in a frame's sky, from its clearness ``epsilon``:
    ``clip((epsilon - 1) / (CLEAR_EPSILON - 1), 0, 1)`` (module docstring)."""
    e = np.asarray(epsilon, dtype=float)
    return np.clip((np.nan_to_num(e, nan=1.0) - 1.0) / (CLEAR_EPSILON - 1.0), 0.0, 1.0)


def frame_skies(weather: WeatherFrames) -> FrameSkies:
    """Each frame's Perez sky as a :class:`FrameSkies` with absolute scales (kcd/m^2) and its
    colour share (module docstring)."""
    skies: list = []
    index = np.zeros(len(weather), dtype=int)
    scales = np.zeros((len(weather), 2))
    share = np.zeros(len(weather))
    where: dict = {}
    for i, f in enumerate(weather):
        cie = f.sky.cie
        key = (cie.a, cie.b, cie.c, cie.d, cie.e)
        if key not in where:
            where[key] = len(skies)
            skies.append(cie)
        index[i] = where[key]
        if f.sky.sky:
            scales[i, 0] = float(f.sky.zenith_luminance) * float(l1(cie, f.sun))
        share[i] = float(colour_share(f.sky.epsilon))
    return FrameSkies(tuple(skies), index, scales, share)


@dataclass
class WeatherTimeline(Timeline):
    """A :class:`Timeline` whose frames carry a weather file's skies and beams: ``skies``
    (:func:`frame_skies`), ``beam`` (F,) the direct normal illuminance in klux (0: no sun),
    ``weather`` the :class:`WeatherFrames` (lines, DNI, DHI) and ``source`` the file."""

    skies: FrameSkies | None = None
    beam: np.ndarray = field(default_factory=lambda: np.zeros(0))
    weather: WeatherFrames | None = None
    source: str = ""

    def frame_sources(self) -> list[str]:
        """``FILE:LINE`` of every frame's records (empty for joined days)."""
        return [] if self.weather is None else [f.source(self.source) for f in self.weather]


def weather_sky_timeline(timeline: Timeline, frames: WeatherFrames,
                         source: str = "") -> WeatherTimeline:
    """``timeline`` with its frames' Perez skies and beams (module docstring): ``b`` is 1
    for a frame with a beam, 0 without."""
    beam = np.asarray(frames.beam_illuminance, dtype=float).reshape(-1)
    has_sun = (beam > 0) & np.asarray(frames.has_sun, dtype=bool).reshape(-1)
    base = {k: getattr(timeline, k) for k in Timeline.__dataclass_fields__}
    base.update(b=has_sun.astype(float), notes=[*timeline.notes, *frames.notes])
    return WeatherTimeline(**base, skies=frame_skies(frames), beam=np.where(has_sun, beam, 0.0),
                           weather=frames, source=str(source))


def weather_day(path, date: str | dt.date | None, start=None, end=None,
                step_minutes: float = 60.0, keep_night: bool = False, *,
                tz=None, lat: float | None = None, lon: float | None = None,
                place: str | None = None) -> WeatherTimeline:
    """The day ``date`` of the weather file ``path`` as a :class:`WeatherTimeline` (module
    docstring); ``path`` may also be a :class:`~povsky.daylight.weather.Weather` read
    once.  The place is the file's unless ``lat``/``lon``/``tz`` are given.  A frame
    that needs a missing or invalid record is a PovskyError naming the file and line."""
    if date is None:
        date = dt.date.today()
    wf = weather_timeline(path, date, start, end, step_minutes, keep_night, tz=tz, lat=lat,
                          lon=lon, place=place, sky_model=perez_sky)
    return weather_sky_timeline(wf.timeline, wf, str(getattr(path, "path", path)))


def join_frame_skies(parts: list[FrameSkies]) -> FrameSkies:
    """One :class:`FrameSkies` of several, frames in order (every part with absolute scales,
    or none); each frame keeps its colour share (:meth:`FrameSkies.shares`)."""
    skies: list = []
    index, scales, colour = [], [], []
    absolute = parts[0].scales is not None
    for p in parts:
        if (p.scales is not None) != absolute:
            raise ValueError("join_frame_skies: mixed absolute and gensky-scaled skies")
        where = []
        for s in p.skies:
            if s not in skies:
                skies.append(s)
            where.append(skies.index(s))
        index.append(np.asarray(where, dtype=int)[p.index])
        if absolute:
            scales.append(p.scales)
        colour.append(p.shares())  # a CIE part's own (overcast types neutral)
    return FrameSkies(tuple(skies), np.concatenate(index),
                      np.vstack(scales) if absolute else None, np.concatenate(colour))


def join_days(days: list[WeatherTimeline]) -> WeatherTimeline:
    """Several days of a weather file as one request (a week's video, one plan and one bake):
    frames in order; the first day's date, place, zone and sun times label it."""
    first = days[0]
    base = {k: getattr(first, k) for k in Timeline.__dataclass_fields__}
    base.update(times=[t for d in days for t in d.times],
                azimuth=np.concatenate([d.azimuth for d in days]),
                elevation=np.concatenate([d.elevation for d in days]),
                suns=np.vstack([d.suns for d in days]), b=np.concatenate([d.b for d in days]),
                daylight=np.concatenate([d.daylight for d in days]),
                notes=list(dict.fromkeys(n for d in days for n in d.notes)))
    return WeatherTimeline(**base, skies=join_frame_skies([d.skies for d in days]),
                           beam=np.concatenate([d.beam for d in days]), weather=None,
                           source=first.source)
