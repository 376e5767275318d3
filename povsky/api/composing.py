"""What the composing jobs (weights, still, animate) add to their results and check of their
``sky_model``: each frame's sun and sky illuminance, a weather file's frames, the per-frame sky.
"""

from __future__ import annotations

import os

import povsky.api.settings as _s
from povsky.errors import ParameterError, PovskyError

__all__ = ["add_illuminances", "add_weather", "frame_sky"]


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
