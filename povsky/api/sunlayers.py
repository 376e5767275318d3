"""What a still or a day needs of the sun, rendered into the bake it composes from.

A steerable bake gets the frames' direct-sun images and, where its keys do not reach,
bounced-light keys (:func:`povsky.bake.sun.extend_sun`).  A key-time bake gets, for the day
whose key times serve the frames, their direct sun and (b < 1) the overcast image
(:func:`povsky.bake.keyplan.extend_keytime_day`); when no day of the bake serves them (a
still on another date) that date's key times are baked into the same bake as a day of its
own, said in one line first, and the other days stay as they are.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable
from typing import Any

from povsky.errors import PovskyError
from povsky.progress import message as _say

__all__ = ["with_sun_for"]

#: The settings of a request's day that a whole day's key times are baked for.
_PLACE = ("date", "lat", "lon", "tz", "place")


def _bake_day(bake, day: dict[str, Any], sky_colour: str) -> dict:
    """Bake the key times of ``day``'s date (sunrise to sunset, clear) into ``bake``'s
    directory as a day of its own; the timings."""
    from povsky.api.settings import day_timeline
    from povsky.bake.context import options_from_record
    from povsky.bake.keyplan import plan_request
    from povsky.bake.provenance import rerun_scene
    from povsky.bake.request import Request

    whole = day_timeline(**{k: day[k] for k in _PLACE if day.get(k) is not None})
    scene = rerun_scene(bake.manifest, bake.path, "the bake's images")
    options = options_from_record(bake.manifest.get("options") or {}, bake.path)
    _say(f"{bake.path} holds no key times for {whole.times[0].date().isoformat()}: baking that "
         f"day's ({len(whole)} frames) into it, as animate would")
    start = _time.perf_counter()
    _, result = plan_request(scene, options, Request.from_timeline(whole), basis="keytimes",
                             sky_colour=sky_colour, bake_it=True, sun=True)
    _say(result.summary())
    return {"wall_seconds": _time.perf_counter() - start}


def with_sun_for(bake, suns, b, what: str, load: Callable, *, day: dict | None = None,
                 sky_colour: str = "none"):
    """``(bake, timings)``: ``bake`` (reloaded by ``load(path, suns)``) after rendering what
    ``suns``/``b`` need of the sun into it (cached).  ``day``: the request's day settings;
    with them a key-time bake without a day serving ``suns`` gets that date's key times,
    without them (a sun position) it is one line why."""
    from povsky.bake.sun import extend_sun

    if getattr(bake, "basis", None) == "keytimes":  # the day serving suns; what it lacks
        from povsky.bake.keyplan import extend_keytime_day

        bake = load(bake.path, suns)
        baked = None
        if (text := bake.uncovered(suns)) is not None:
            if day is None or not day.get("date") or day.get("weather") is not None:
                raise PovskyError(text)
            baked = _bake_day(bake, day, sky_colour)
            bake = load(bake.path, suns)
            if (text := bake.uncovered(suns)) is not None:
                raise PovskyError(text)
        if (t := extend_keytime_day(bake.path, suns, b)) is None:
            return bake, baked
        _say(f"rendered the key times' missing images for {what} (direct sun, overcast): "
             f"{t['rendered']} ({t['reused']} reused) in {t['wall_seconds']:.1f} s")
        return load(bake.path, suns), t

    timings = extend_sun(bake.path, suns, b)
    if timings is None:
        return bake, None
    _say(f"rendered the sun for {what}: {timings['rendered']} images ({timings['reused']} "
         f"reused) in {timings['wall_seconds']:.1f} s")
    return load(bake.path), timings
