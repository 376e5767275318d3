"""Every public call of :mod:`povsky.api` checks its arguments first, from one table.

:data:`KINDS` says what each parameter of any call takes (a path, a callback, a date, a
finite number in a range, a flag, a text ...); :func:`checked` wraps a call so that, before
it creates or reads anything, each argument it was given (its own and the day's, bake's and
plan's keyword arguments) is checked against the table and a wrong one is a
:class:`~povsky.errors.ParameterError` naming it.  The same wrapper refuses a call made from
inside a progress callback of a call on the same bake directory (:mod:`povsky.api.reentry`).
"""

from __future__ import annotations

import contextlib
import datetime as dt
import functools
import inspect as _inspect
import math
import numbers
import os
from collections.abc import Callable, Iterable
from typing import Any, TypeVar

from povsky.errors import ParameterError, PovskyError

__all__ = ["KINDS", "check_argument", "checked"]

F = TypeVar("F", bound=Callable[..., Any])

_PATH = "a file or folder name (str or os.PathLike)"


def _path(name: str, value: object) -> None:
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str) or not value.strip() or "\0" in value:
        raise ParameterError(name, f"expected {_PATH}; got {value!r}")


def _paths(name: str, value: object) -> None:
    if isinstance(value, (str, bytes, os.PathLike)) or not isinstance(value, Iterable):
        raise ParameterError(name, f"expected a list of folder names (str or os.PathLike); "
                             f"got {value!r}")
    for item in value:
        _path(name, item)


def _texts(name: str, value: object) -> None:
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable) \
            or not all(isinstance(v, str) for v in value):
        raise ParameterError(name, f"expected a list of texts; got {value!r}")


def _callback(name: str, value: object) -> None:
    if not callable(value):
        raise ParameterError(name, "expected a function that takes a povsky.progress.Event "
                             f"(or None); got {value!r}")


def _date(name: str, value: object) -> None:
    from povsky.daylight.sun import parse_date

    if not isinstance(value, (str, dt.date)):
        raise ParameterError(name, f"expected a date 'YYYY-MM-DD' or a datetime.date; got "
                             f"{value!r}")
    try:
        parse_date(value, name)
    except PovskyError as exc:
        raise ParameterError(name, str(exc).removeprefix(f"{name}: ")) from None


def _dates(name: str, value: object) -> None:
    if isinstance(value, str):
        return  # "a,b,c": povsky.daylight.days names the bad one
    if not isinstance(value, Iterable):
        raise ParameterError(name, f"expected dates 'YYYY-MM-DD' separated by commas, or a "
                             f"list of them; got {value!r}")
    for item in value:
        _date(name, item)


def _clock(name: str, value: object) -> None:
    if not isinstance(value, (str, dt.time, dt.datetime)):
        raise ParameterError(name, f"expected a time of day 'HH:MM', a datetime.time or a "
                             f"datetime.datetime; got {value!r}")


def _number(low: float = -math.inf, high: float = math.inf, *, open_low: bool = False,
            open_high: bool = False, whole: bool = False, hint: str = ""
            ) -> Callable[[str, object], None]:
    """A finite number (a numeric text too: the command line's) in its range; ``hint`` is
    added to the message (what the number means, an example)."""
    lo = "(" if open_low else "["
    hi = ")" if open_high else "]"
    span = (f" in {lo}{low:g}, {high:g}{hi}" if math.isfinite(low) and math.isfinite(high)
            else f" {'>' if open_low else '>='} {low:g}" if math.isfinite(low) else "")
    what = ("a whole number" if whole else "a finite number") + span

    def check(name: str, value: object) -> None:
        number = math.nan
        if not isinstance(value, bool) and (not whole or isinstance(value, numbers.Integral)):
            with contextlib.suppress(TypeError, ValueError, OverflowError):
                number = float(value)  # type: ignore[arg-type]
        ok = (math.isfinite(number) and (low < number if open_low else low <= number)
              and (number < high if open_high else number <= high)
              and (not whole or number.is_integer()))
        if not ok:
            raise ParameterError(name, f"expected {what}{hint}; got {value!r}")

    return check


def _flag(name: str, value: object) -> None:
    import numpy as np

    if not isinstance(value, (bool, np.bool_)) and not (isinstance(value, int)
                                                      and value in (0, 1)):
        raise ParameterError(name, f"expected True or False; got {value!r}")


def _text(name: str, value: object) -> None:
    if not isinstance(value, str):
        raise ParameterError(name, f"expected a text (str); got {value!r}")


def _text_or_number(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise ParameterError(name, f"expected a text or a number; got {value!r}")


def _size(name: str, value: object) -> None:
    if isinstance(value, str):
        return  # "WxH": povsky.bake.context.parse_size says what is wrong
    if not (isinstance(value, (tuple, list)) and len(value) == 2
            and all(isinstance(v, numbers.Integral) and not isinstance(v, bool)
                    for v in value)):
        raise ParameterError(name, f"expected 'WIDTHxHEIGHT' or (width, height) in whole "
                             f"pixels; got {value!r}")


def _sun(name: str, value: object) -> None:
    from povsky.api.settings import parse_sun

    parse_sun(value)  # type: ignore[arg-type]


def _exposure(name: str, value: object) -> None:
    from povsky.api.settings import exposure_mode

    exposure_mode(value, "frame")  # type: ignore[arg-type]


def _cloudiness(name: str, value: object) -> None:
    """A constant b in [0, 1] (a number or its text) or a CSV file's path."""
    if isinstance(value, bool):
        raise ParameterError(name, f"expected b from 0 to 1 or a CSV of time,b; got {value!r}")
    if isinstance(value, numbers.Real):  # numpy's numbers too
        _number(0, 1)(name, value)
        return
    if isinstance(value, str):
        with contextlib.suppress(ValueError):
            float(value)
            _number(0, 1)(name, value)
            return
    text = os.fspath(value) if isinstance(value, os.PathLike) else value
    if not isinstance(text, str) or not text.strip() or "\0" in text:
        raise ParameterError(name, f"expected b from 0 to 1 (1 = clear sky, 0 = overcast) or "
                             f"the path of a CSV of time,b; got {value!r}")


def _timezone(name: str, value: object) -> None:
    if not isinstance(value, (str, dt.tzinfo)):
        raise ParameterError(name, f"expected a time zone name such as 'America/New_York' "
                             f"(or a datetime.tzinfo); got {value!r}")


def _table(name: str, value: object) -> None:
    if not (isinstance(value, dict) and isinstance(value.get("frames"), list)):
        raise ParameterError(name, f"expected the table povsky.api.weights returns; got "
                             f"{type(value).__name__}")


def _orders(name: str, value: object) -> None:
    if isinstance(value, str):
        return  # "1,2,3": povsky.report.options names the bad one
    if not (isinstance(value, Iterable)
            and all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
        raise ParameterError(name, f"expected orders '1,2,3' or a list of whole numbers; got "
                             f"{value!r}")


def _rect(name: str, value: object) -> None:
    """A work plane's rectangle: ``"a0,b0,a1,b1"`` or four finite numbers."""
    items = str(value).split(",") if isinstance(value, str) else value
    try:
        numbers = [float(v) for v in items]  # type: ignore[union-attr]
    except (TypeError, ValueError):
        numbers = []
    if len(numbers) != 4 or not all(math.isfinite(v) for v in numbers):
        raise ParameterError(name, f"expected a rectangle 'a0,b0,a1,b1' (four numbers, scene "
                             f"units); got {value!r}")


def _key_grid(name: str, value: object) -> None:
    """The sun keys' (rows, columns): two whole numbers."""
    ok = (isinstance(value, (tuple, list)) and len(value) == 2
          and all(isinstance(v, int) and not isinstance(v, bool) for v in value))
    if not ok:
        raise ParameterError(name, f"expected (rows, columns), two whole numbers such as "
                             f"(5, 13); got {value!r}")


def _udi_high(name: str, value: object) -> None:
    if isinstance(value, bool) or value not in (2000, 3000):
        raise ParameterError(name, f"expected 2000 or 3000 (lux); got {value!r}")


#: What each parameter of a public call takes (None is accepted where it is the default).
KINDS: dict[str, Callable[[str, object], None]] = {
    # the scene or the bake directory, and what is written
    **dict.fromkeys(("scene", "bake_dir", "scene_or_bake", "bake_or_scene", "target",
                     "output", "exr", "frames_dir", "out", "weather"), _path),
    "library_paths": _paths, "keep_dome": _texts, "progress": _callback,
    # the day
    "date": _date, "date_from": _date, "date_to": _date, "dates": _dates,
    "start": _clock, "end": _clock, "time": _clock, "tz": _timezone, "place": _text,
    "lat": _number(-90, 90, hint=" (degrees north, south negative; e.g. 39.95)"),
    "lon": _number(-180, 180, hint=" (degrees east, west negative; e.g. -75.19)"),
    "step": _number(0, open_low=True, hint=" (minutes between frames)"),
    "cloudiness": _cloudiness, "keep_night": _flag,
    # the bake's settings
    "size": _size, "quality": _text, "radiosity": _text, "fit": _text, "sky_model": _text,
    "overcast": _text, "lights": _text, "scene_sun": _text, "north": _text_or_number,
    "up": _text_or_number, "directions": _text, "scheduler": _text,
    "order": _number(0, 12, whole=True), "supersample": _number(1, 8, whole=True),
    "jobs": _number(1, whole=True), "shared_fs": _flag, "force": _flag,
    # the plan's
    "tolerance": _number(0), "key_tolerance": _number(1e-11, 1),
    "max_order": _number(1, 12, whole=True), "sun": _sun,
    "sun_key_spacing": _number(1e-9, 180),
    # a relative RMS error, for the steerable plan's sun pilot and the key times alike
    "sun_tolerance": _number(0, 1, open_low=True, open_high=True),
    "sun_fit": _text, "basis": _text, "sky_colour": _text, "full": _flag,
    # composing
    "exposure": _exposure, "tonemap": _text, "lamps_gain": _number(0),
    "fps": _number(0.1, 240), "frames_format": _text, "falsecolor_range": _text,
    **dict.fromkeys(("exact_sky", "with_sun", "label", "falsecolor", "show_date", "plot",
                     "lamps", "open_browser", "render", "wait", "allow_remote_renders"), _flag),
    "sky": _text, "host": _text, "port": _number(0, 65535, whole=True),
    # the report's
    "partly_cloudy": _number(0, 1), "frames": _number(1, whole=True),
    "check_frames": _number(1, whole=True), "suns": _text, "qualities": _text,
    "orders": _orders, "table": _table,
    # daylighting (povsky.api.daylight)
    "plane": _number(), "plane_rect": _rect, "spacing": _number(0, open_low=True),
    "points": _path, "rays": _number(16, 16384, whole=True),
    "ground_reflectance": _number(0, 1), "sun_keys": _key_grid, "udi_high": _udi_high,
    "hours": _number(1, whole=True), "plan": _flag,
}

#: Parameters whose sun is ``"AZ,EL"``; the plan's ``sun`` is a flag (with the sun or not).
_SUN_POSITION_CALLS = ("render", "still")


def check_argument(name: str, value: object, *, call: str = "") -> None:
    """ParameterError naming ``name`` unless ``value`` is what the table says it takes
    (a name not in the table is checked by the call itself)."""
    if value is None:
        return
    kind = KINDS.get(name)
    if name == "sun" and call not in _SUN_POSITION_CALLS:
        kind = _flag
    if kind is not None:
        kind(name, value)


def _arguments(signature: _inspect.Signature, args: tuple, kwargs: dict
               ) -> dict[str, Any]:
    """The call's arguments by name, its ``**request`` ones flattened in."""
    try:
        bound = signature.bind(*args, **kwargs)
    except TypeError as exc:  # a missing or doubled argument: name it without a traceback
        raise PovskyError(f"povsky.api: {exc}") from None
    out: dict[str, Any] = {}
    for name, value in bound.arguments.items():
        kind = signature.parameters[name].kind
        if kind is _inspect.Parameter.VAR_KEYWORD:
            out.update(value)
        else:
            out[name] = value
    return out


def checked(func: F) -> F:
    """``func`` with its arguments checked (:data:`KINDS`) before it runs, and refused from
    inside a progress callback of a call on the same bake (:mod:`povsky.api.reentry`)."""
    from povsky.api.reentry import guard

    signature = _inspect.signature(func)
    name = func.__name__

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        given = _arguments(signature, args, kwargs)
        for parameter, value in given.items():
            check_argument(parameter, value, call=name)
        with guard(name, given) as progress:
            if "progress" in signature.parameters:  # keyword-only in every call
                kwargs = {**kwargs, "progress": progress}
            return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
