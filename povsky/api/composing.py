"""What the composing jobs (weights, still, animate, report of a bake) add to their results and
check of their ``sky_model``: each frame's sun and sky illuminance, a weather file's frames, the
per-frame sky; the report of a bake directory (:func:`report_bake`).
"""

from __future__ import annotations

import os
from pathlib import Path

import povsky.api.settings as _s
from povsky.errors import ParameterError, PovskyError

__all__ = ["add_illuminances", "add_weather", "frame_sky", "report_bake"]


def add_illuminances(table: dict, bake, timeline, sky_model: str | None = None) -> None:
    """Each frame's sun (direct normal, klux) and sky (horizontal, klux) illuminance
    (``sky_model`` "cie:N": of that sky, else of the bake's own)."""
    from povsky.compose.units import frame_illuminances, weather_illuminances

    if getattr(timeline, "weather", None) is not None:  # a weather file's day
        lux = weather_illuminances(timeline)
        model = (f"Perez all-weather sky and beam of {timeline.source} (DHI, DNI x Perez 1990 "
                 "efficacies)")
    else:  # the sky's integral tabulated over elevation (povsky.compose.units)
        from povsky.sky.models import parse_sky_model

        sky = None if sky_model is None else parse_sky_model(sky_model)
        lux = frame_illuminances(bake, timeline.suns, timeline.b, sky)
        model = ("gensky clear sky (CIE sky, eq. 9; gensky sun)" if sky is None or not sky.overcast
                 else f"{sky.name} (gensky's overcast zenith luminance, no sun)")
    table["illuminance"] = {"model": model, "units": "klux"}
    for i, frame in enumerate(table["frames"]):
        frame["sun_normal_klux"] = round(float(lux["sun_normal"][i]) / 1000.0, 4)
        frame["sun_horizontal_klux"] = round(float(lux["sun_horizontal"][i]) / 1000.0, 4)
        frame["sky_horizontal_klux"] = round(float(lux["sky_horizontal"][i]) / 1000.0, 4)


def add_weather(table: dict, timeline, weather: str | os.PathLike | None) -> None:
    """With a weather file: each frame's weather and Perez sky (docs/weather.md) as data."""
    frames = _s.day_weather(timeline, weather)
    if frames is None:
        return
    table["weather"] = {"file": str(frames.weather.path), "format": frames.weather.format,
                        "notes": frames.notes}
    for row, f in zip(table["frames"], frames, strict=True):
        sky = f.sky
        row["weather"] = {
            "standard_time": f.standard_time.isoformat(), "lines": list(f.lines),
            "dni": f.dni, "dhi": f.dhi, "ghi": f.ghi, "night": f.night,
            "perez": {"epsilon": sky.epsilon, "delta": sky.delta, "bin": sky.bin,
                      "coefficients": [float(v) for v in sky.coefficients],
                      "zenith_luminance_kcd": sky.zenith_luminance,
                      "diffuse_illuminance_klux": sky.diffuse_illuminance,
                      "beam_illuminance_klux": sky.beam_illuminance,
                      "sun": sky.sun, "sky": sky.sky, "clamps": list(sky.clamps)}}


def frame_sky(value) -> None:
    """A per-frame ``sky_model`` ("cie:N" or None), with its error naming the parameter."""
    if value is None:
        return
    from povsky.sky.models import parse_sky_model

    try:
        parse_sky_model(value)
    except PovskyError as exc:
        raise ParameterError("sky_model", str(exc)) from None


def report_bake(bake_dir: str | os.PathLike, options, render: bool = True,
                sky: dict | None = None, place: dict | None = None) -> dict:
    """``povsky report BAKE``: the report's day (``options.day``, ``frames``,
    ``check_frames``) composed from the bake directory's images against direct renders of
    its scene (:func:`povsky.report.run.run_bake_report`).  What the directory lacks for the
    day is rendered into it first, said in one line (:func:`povsky.api.extend.ensure_served`),
    or with ``render=False`` refused naming it.  Composed in the colour of its key-time days
    (the one they were baked in), else ``animate``'s ``preetham``.  ``sky``: the request's
    ``cloudiness`` (a number or a CSV of time,b), ``sky_model`` ("cie:N": each frame's sky)
    and ``weather`` (a file: each frame's Perez sky and beam, its site and clock unless
    ``place`` gives lat/lon/tz), as given; the day is composed and checked in that sky."""
    from povsky.api.extend import ensure_served
    from povsky.bake import manifest
    from povsky.bake.context import options_from_record
    from povsky.bake.keyrecord import KEYTIMES_FILE, read_days
    from povsky.bake.provenance import rerun_scene
    from povsky.report.day import SKY_COLOUR
    from povsky.report.run import run_bake_report

    path = Path(bake_dir)
    days = read_days(path) if (path / KEYTIMES_FILE).is_file() else []
    colour = str(days[-1].get("sky_colour", "none")) if days else SKY_COLOUR
    sky = {k: v for k, v in (sky or {}).items() if v is not None}
    tl, skies = _report_day(options, sky, place or {})
    d = options.day
    day = {"date": d.date, "lat": d.lat, "lon": d.lon, "tz": d.tz, "place": d.place, **sky}
    source, served = ensure_served(path, suns=tl.suns, b=tl.b, skies=skies, times=tl.times,
                                   day=day, what="the report's day", render=render,
                                   sky_colour=colour)
    record = manifest.read(path)[1]
    scene = rerun_scene(record, path, "the bake's images")
    bake_options = options_from_record(record.get("options") or {}, path)
    return run_bake_report(source, scene, options, bake_options, served, colour,
                           timeline=tl, skies=skies, sky=sky)


def _report_day(options, sky: dict, place: dict):
    """``(timeline, skies)`` of the report's day in the request's sky: the report's frames
    (:func:`povsky.report.day.report_timeline`) at its cloudiness; a weather file's day (its
    Perez skies, the file's site and clock unless ``place`` gives them) spread the same way
    between that site's sunrise and sunset; ``skies`` each frame's own sky or None."""
    from povsky.api.settings import check_sky_with_weather, day_timeline
    from povsky.compose.outputs import _frame_skies
    from povsky.report.day import day_request, day_span, report_timeline

    check_sky_with_weather(sky.get("sky_model"), sky.get("weather"))
    frame_sky(sky.get("sky_model"))
    if not sky.keys() & {"cloudiness", "weather"}:
        tl = report_timeline(options)
    elif sky.get("weather") is not None:
        given = {k: v for k, v in place.items() if v is not None}
        if "cloudiness" in sky:
            given["cloudiness"] = sky["cloudiness"]  # refused with a weather file, naming both
        probe = day_timeline(date=options.day.date, weather=sky["weather"], step=60.0,
                                **given)
        tl = day_timeline(date=options.day.date, weather=sky["weather"], **given,
                             **day_span(probe, options.frames))
    else:
        r = day_request(options) | {"cloudiness": sky["cloudiness"]}
        tl = day_timeline(**r)
    skies = _frame_skies(sky.get("sky_model"), len(tl)) if sky.get("sky_model") else None
    return tl, skies if skies is not None else getattr(tl, "skies", None)
