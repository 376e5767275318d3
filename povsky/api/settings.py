"""The parameters of povsky's jobs, checked once, each error naming its parameter.

A job (:mod:`povsky.api.jobs`) takes flat keyword arguments; :func:`split` sorts them into
the request's day (:data:`DAY`), the bake's settings (:data:`BAKE`), the plan's settings
(:data:`PLAN`) and the job's own, and refuses any other name.  :func:`bake_options` and
:func:`day_timeline` turn them into the library's :class:`~povsky.bake.context.BakeOptions`
and :class:`~povsky.daylight.timeline.Timeline`.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from povsky import progress as _progress
from povsky.errors import ParameterError, PovskyError, check

#: When and where: the request's day (defaults: today, Philadelphia, sunrise to sunset).
DAY: dict[str, Any] = {"date": None, "lat": None, "lon": None, "tz": None, "start": None,
                       "end": None, "step": 15.0, "cloudiness": 1.0, "keep_night": False,
                       "place": None, "weather": None,
                       # several days (povsky.daylight.days): --dates, --from/--to, --time
                       "dates": None, "date_from": None, "date_to": None, "time": None}
#: How the basis images are rendered (``povsky bake --help``).
BAKE: dict[str, Any] = {"size": "320x240", "quality": "draft", "radiosity": None,
                        "supersample": None, "order": 2, "directions": None,
                        "fit": "solid-angle", "sky_model": "cie:12", "overcast": "image",
                        "out": None, "jobs": None, "lights": "keep", "scene_sun": "replace",
                        "north": None, "up": None, "library_paths": (), "keep_dome": (),
                        "scheduler": None, "shared_fs": False, "force": False}
#: How a bake is planned for a request (``povsky plan --help``).
PLAN: dict[str, Any] = {"tolerance": None, "full": False, "key_tolerance": 1e-3,
                        "max_order": 8, "sun": True, "sun_key_spacing": None,
                        "sun_tolerance": 0.01, "sun_fit": "nnls", "basis": "auto",
                        "sky_colour": "preetham"}

#: The default place: Philadelphia (the bundled scenes' demo day; povsky.daylight.place).
DEFAULT_PLACE = {"lat": 39.95, "lon": -75.19, "tz": "America/New_York", "name": "Philadelphia"}

MAX_ORDER = 12  # povsky.sky.fit.MAX_ORDER (not imported: scipy is slow to import)

#: ``radiosity`` overrides POV-Ray 3.7 accepts: key -> (lowest, highest, whole number); the
#: others must be above 0.  count is capped where a render takes hours (POV-Ray has no cap).
_RADIOSITY = {"count": (1, 1e4, 1), "nearest_count": (1, 20, 1), "recursion_limit": (1, 20, 1),
              "gray_threshold": (0, 1, 0), "minimum_reuse": (0, 1, 0),
              "pretrace_start": (1e-9, 1, 0), "pretrace_end": (1e-9, 1, 0)}


def split(given: Mapping[str, Any], *groups: Mapping[str, Any], own: Iterable[str] = ()
          ) -> list[dict[str, Any]]:
    """``given`` sorted into one dict per group (only the names given); a name in no group
    and not in ``own`` is a :class:`ParameterError`."""
    own = set(own)
    out: list[dict[str, Any]] = [{} for _ in groups]
    for name, value in given.items():
        for i, group in enumerate(groups):
            if name in group:
                out[i][name] = value
                break
        else:
            if name not in own:
                known = sorted({n for g in groups for n in g} | own)
                raise ParameterError(name, "not a parameter of this job (it takes "
                                     + ", ".join(known) + ")")
    return out


def finite(parameter: str, value: object, low: float = -math.inf, high: float = math.inf
           ) -> float:
    """``value`` as a finite float in [low, high], else a ParameterError naming it."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        number = math.nan
    check(parameter, math.isfinite(number) and low <= number <= high,
          "a finite number" + (f" from {low:g} to {high:g}" if math.isfinite(low + high)
                               else f" >= {low:g}" if math.isfinite(low) else ""), value)
    return number


def folders(paths: Iterable[str | os.PathLike], parameter: str = "library_paths"
            ) -> tuple[Path, ...]:
    """Library paths must be folders (POV-Ray ignores a missing one silently)."""
    out = tuple(Path(p) for p in paths)
    for path in out:
        check(parameter, path.is_dir(), "a folder of include files", str(path))
    return out


def check_sky(directions: str | None, sky_model: str) -> None:
    """``directions`` and ``sky_model``, with errors that name them."""
    from povsky.sky.directions import available
    from povsky.sky.models import parse_sky_model

    sets = ", ".join(available())
    check("directions", directions in (None, *available()), f"one of {sets}", directions)
    try:
        parse_sky_model(sky_model)
    except ParameterError:
        raise
    except PovskyError as exc:
        raise ParameterError("sky_model", str(exc)) from None


def check_sky_with_weather(sky_model: str | None, weather: object) -> None:
    """A weather file gives each frame's sky (its Perez all-weather sky) and sun: a
    ``sky_model`` other than the default (None or cie:12) beside it would silently replace the
    file's sky (or plan for a sky the frames never have), so it is refused."""
    if weather is None or sky_model is None:
        return
    from povsky.sky.models import CLEAR, parse_sky_model

    try:
        default = parse_sky_model(sky_model) == CLEAR
    except PovskyError as exc:
        raise ParameterError("sky_model", str(exc)) from None
    if not default:
        raise ParameterError("sky_model", f"{sky_model!r} with {{weather}}: the weather file's "
                             "Perez sky decides each frame's sky; leave {sky_model} out with "
                             "{weather} (or leave {weather} out to use the CIE sky)",
                             refs=("sky_model", "weather"))


def _check_radiosity(text: str) -> None:
    for key, _, value in (item.strip().partition("=") for item in text.split(",")):
        with contextlib.suppress(ValueError):  # get_quality names what is not a number
            v, (low, high, whole) = float(value), _RADIOSITY.get(key, (1e-9, 1e9, 0))
            check("radiosity", low <= v <= high and (v.is_integer() or not whole),
                  f"{key} from {low:g} to {high:g}" + (", a whole number" if whole else ""),
                  f"{key}={value}")


def _size_text(size: str | tuple[int, int]) -> str:
    return size if isinstance(size, str) else "x".join(str(int(v)) for v in size)


def bake_options(**settings: Any):
    """:class:`~povsky.bake.context.BakeOptions` from :data:`BAKE` settings (checked; with
    ``scheduler`` the cluster is connected and checked now)."""
    from dataclasses import replace

    from povsky.bake.context import BakeOptions, parse_size
    from povsky.bake.runners import with_farm
    from povsky.pov.quality import get_quality

    s = {**BAKE, **settings}
    for name in ("north", "up", "radiosity"):
        check(name, s[name] is None or bool(str(s[name]).strip()), "a value (or leave it out)")
    check("order", isinstance(s["order"], int) and 0 <= s["order"] <= MAX_ORDER,
          f"a whole number from 0 to {MAX_ORDER}", s["order"])
    check("fit", s["fit"] in ("angle", "solid-angle"), "angle or solid-angle", s["fit"])
    check("overcast", s["overcast"] in ("image", "fit"), "image or fit", s["overcast"])
    check("lights", s["lights"] in ("keep", "drop"), "keep or drop", s["lights"])
    check("scene_sun", s["scene_sun"] in ("replace", "keep", "drop"),
          "replace, keep or drop", s["scene_sun"])
    check("jobs", s["jobs"] is None or (isinstance(s["jobs"], int) and s["jobs"] >= 1),
          "a whole number >= 1", s["jobs"])
    check("supersample", s["supersample"] is None
          or (isinstance(s["supersample"], int) and 1 <= s["supersample"] <= 8),
          "a whole number from 1 to 8", s["supersample"])
    check_sky(s["directions"], s["sky_model"])
    _check_radiosity(s["radiosity"] or "")
    scheduler = s["scheduler"]
    check("scheduler", scheduler is None or bool(str(scheduler).strip()),
          "a Dask scheduler address such as tcp://HOST:8786")
    if s["shared_fs"] and not scheduler:
        raise ParameterError("shared_fs", "only with a scheduler (or POVSKY_SCHEDULER)")
    options = BakeOptions(
        size=parse_size(_size_text(s["size"])),
        quality=get_quality(s["quality"], s["radiosity"], s["supersample"]),
        order=s["order"], directions=s["directions"], fit=s["fit"], sky=s["sky_model"],
        overcast=s["overcast"], lights=s["lights"], scene_sun=s["scene_sun"], north=s["north"],
        up=s["up"], jobs=s["jobs"], library_paths=folders(s["library_paths"]),
        out=Path(s["out"]) if s["out"] is not None else None,
        keep_dome=tuple(s["keep_dome"]), force=bool(s["force"]))
    return with_farm(replace(options, scheduler=scheduler or None, shared_fs=bool(s["shared_fs"])))


def cloudiness_value(value: float | str | os.PathLike) -> float | str | os.PathLike:
    """A constant b (a number, or a number's text) or the path of a ``time,b`` CSV (the
    timeline checks the range and reads the file)."""
    if isinstance(value, (int, float)):
        return float(value)
    try:
        return float(str(value))
    except ValueError:
        return value


def day_timeline(*, start_option: str = "--start", end_option: str = "--end", **day: Any):
    """The request's :class:`~povsky.daylight.timeline.Timeline` from :data:`DAY` settings.

    The place is whole or refused (:mod:`povsky.daylight.place`: none given is Philadelphia;
    a latitude needs its longitude; a longitude without a zone gets its whole-hour offset,
    said as a note).  ``start_option``/``end_option`` name the parameters an error about the
    first or last frame names (``--time`` for a still at one time)."""
    from povsky.daylight.place import request_timeline

    d = {**DAY, **day}
    lat = None if d["lat"] is None else finite("lat", d["lat"])
    lon = None if d["lon"] is None else finite("lon", d["lon"])
    step = finite("step", d["step"])
    if d["weather"] is not None and str(d["cloudiness"]).strip() not in ("1", "1.0"):
        raise ParameterError("cloudiness", "the weather file gives each frame's sky and sun: "
                             "leave {cloudiness} out with {weather}",
                             refs=("cloudiness", "weather"))
    b = cloudiness_value(d["cloudiness"])
    tz, place, weather = d["tz"], d["place"], None
    if d["weather"] is not None:  # the file's site and standard time fill what is not given
        weather = read_weather_file(d["weather"])
        site = weather.site
        if lat is None and lon is None:
            lat, lon = site.latitude, site.longitude
            place = place if place is not None else site.name
        elif lat is not None and lon is not None:
            from povsky.daylight.weathercheck import site_mismatch

            far = site_mismatch(weather, lat, lon, ("{lat}", "{lon}"))  # another place's
            if far:
                raise ParameterError("weather", far, refs=("lat", "lon"))
        tz_given = tz
        if tz is None:
            tz = site.tz
        _progress.message(f"povsky: note: --weather: {weather.describe()}; the place and "
                          "clock are the file's unless --lat/--lon/--tz are given")
    timeline = request_timeline(d["date"], lat, lon, tz, d["start"], d["end"], step, b,
                                bool(d["keep_night"]), place,
                                say=lambda note: _progress.message(f"povsky: note: {note}"),
                                start_option=start_option, end_option=end_option,
                                dates=d["dates"], date_from=d["date_from"], date_to=d["date_to"],
                                time=d["time"])
    if weather is not None:
        try:
            weather.at(timeline.times)  # every record a frame needs exists and is valid
        except PovskyError as exc:
            raise ParameterError("weather", str(exc).removeprefix("weather: ")) from None
        from povsky.daylight.weathercheck import clock_note, year_note

        for note in (clock_note(weather, timeline.times, tz_given) if tz_given else None,
                     year_note(weather, timeline.times)):
            if note:
                _progress.message(f"povsky: note: --weather: {note}")
        # each frame's Perez sky and beam, for the plan and the compositor
        from povsky.compose.weathersky import weather_sky_timeline

        timeline = weather_sky_timeline(timeline, day_weather(timeline, d["weather"]),
                                        str(d["weather"]))
    return timeline


def read_weather_file(path: str | os.PathLike):
    """The :class:`~povsky.daylight.weather.Weather` of ``weather`` (an EPW, TMY3 or TMY2
    file), read once per file version; any problem is a ParameterError naming ``weather``."""
    check("weather", bool(str(path).strip()), "an EPW, TMY3 or TMY2 file")
    p = Path(path)
    try:
        st = p.stat()
    except OSError as exc:
        raise ParameterError("weather", f"cannot read {p}: {exc.strerror or exc}; give an "
                             "EPW, TMY3 or TMY2 weather file") from None
    check("weather", not p.is_dir(), "an EPW, TMY3 or TMY2 file, not a folder", str(p))
    from povsky.atomic import not_a_file

    refused = not_a_file(p, "weather")  # a pipe (<(...), /dev/stdin): named as given
    try:
        if refused is not None:
            raise refused
        return _read_weather(str(p), str(p.resolve()), st.st_mtime_ns, st.st_size)
    except PovskyError as exc:
        raise ParameterError("weather", str(exc).removeprefix("weather: ")) from None


@functools.lru_cache(maxsize=4)
def _read_weather(path: str, _resolved: str, _mtime_ns: int, _size: int):
    from povsky.daylight.weather import read_weather

    return read_weather(path)


def day_weather(timeline, weather: str | os.PathLike | None):
    """The per-frame weather (:class:`~povsky.daylight.weatherframes.WeatherFrames`: sun,
    DNI, DHI, Perez sky, beam illuminance, file lines) of a :func:`day_timeline` built with
    ``weather``; ``None`` without a weather file."""
    if weather is None:
        return None
    from povsky.daylight.weatherframes import weather_frames
    from povsky.sky.perez import perez_sky

    try:
        return weather_frames(timeline, read_weather_file(weather), perez_sky)
    except ParameterError:
        raise
    except PovskyError as exc:
        raise ParameterError("weather", str(exc).removeprefix("weather: ")) from None


def one_day(day: Mapping[str, Any], job: str) -> None:
    """A :class:`ParameterError` when ``day`` has a multi-day parameter (``dates``,
    ``date_from``, ``date_to``, ``time``) that ``job`` (one day's job) does not take."""
    for name in ("dates", "date_from", "date_to", "time"):
        if day.get(name) is not None:
            raise ParameterError(name, f"{job} is for one day: give {{date}} (animate, weights "
                                 "and plan take several days)", refs=("date",))


def parse_sun(value: str | tuple[float, float]) -> tuple[float, float]:
    """``"AZ,EL"`` or ``(az, el)`` in degrees (azimuth east of north) -> (az, el)."""
    try:
        if isinstance(value, str):
            azimuth, elevation = (float(v) for v in value.split(","))
        else:
            azimuth, elevation = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ParameterError("sun", "expected AZIMUTH,ELEVATION in degrees (azimuth east of "
                             f"north), e.g. 180,45; got {value!r}") from None
    check("sun", math.isfinite(azimuth + elevation), "finite degrees AZ,EL", value)
    if not -90 <= elevation <= 90:
        raise ParameterError("sun", f"elevation {elevation} is outside [-90, 90]")
    return azimuth, elevation


def exposure_mode(value: str | float | None, default: str) -> str | float:
    """``"auto"``/``"frame"``, ``"auto-day"``/``"day"`` or an EV from -64 to 64."""
    if value is None:
        return default
    if isinstance(value, str):
        mode = {"auto": "frame", "auto-frame": "frame", "frame": "frame", "auto-day": "day",
                "day": "day"}.get(value.lower())
        if mode:
            return mode
    try:
        ev = float(value)
    except (TypeError, ValueError):
        ev = math.nan
    check("exposure", abs(ev) <= 64, "auto, auto-day or an EV from -64 to 64", value)
    return ev


def output_dir_for(output: str | os.PathLike, parameter: str = "output",
                   folder: bool = False) -> Path:
    """Create the output's folder (with ``folder``: ``output`` itself); a clear error if
    impossible.  Returns ``output`` as a Path."""
    output = Path(output)
    check(parameter, folder or not output.is_dir(), "a file name, not a folder", str(output))
    target = output if folder else output.parent
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(parameter, f"cannot create {target}: {exc.strerror}; choose a "
                             "writable location") from None
    return output
