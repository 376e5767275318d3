"""What the view renders into its bake for a day the bake does not serve yet.

The page asks for a day (a date, a cloudiness) by its table (``/api/day``); when the bake's
stored images do not compose that day (a request-planned steerable bake off its plan: its
key-sun basis misses the day's sky; a key-time bake without that date's key times), the
server queues :func:`serve_day` (:class:`povsky.view.renders.Extensions`, one at a time, in
the background), which renders what is missing into the same bake through
:func:`povsky.api.extend.ensure_served` (the same code as every other command), then reloads
the bake; the page meanwhile shows the best composite it has, labelled approximate.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["add_steerable", "serve_day", "sky_served"]


def serve_day(bake_dir: str | Path, timeline, day: dict[str, Any], *,
              sky_model: str | None = None, render: bool = True) -> None:
    """Render into ``bake_dir`` what ``timeline``'s frames (one day) need of the sky that it
    lacks (said in one line first by :func:`~povsky.api.extend.ensure_served`).

    ``day``: the request's day settings (place, date, cloudiness); ``sky_model``
    ``"cie:N"``: the frames' own sky (None: the bake's).  Planned in the steerable sky
    basis, though a key-time day of that date is stored (the page composes the steerable
    basis).  The frames' direct sun is not rendered here: the page asks for the time it
    rests on (:class:`povsky.view.renders.SunRenders`), as on any day.  ``render`` False:
    :class:`~povsky.api.extend.NotRenderedError` naming what is missing and the flag."""
    from povsky.api.extend import ensure_served
    from povsky.sky.anysky import parse_frame_skies

    what = f"the view's {timeline.times[0].date().isoformat()}"
    skies = None if sky_model is None else parse_frame_skies(sky_model, len(timeline.suns))
    # no times: planned in the steerable basis (the page composes that on the GPU at any
    # time of the day; a key-time day serves only its own frames)
    ensure_served(bake_dir, suns=timeline.suns, b=timeline.b, day=day, what=what,
                  render=render, with_sun=False, times=None, skies=skies, basis="steerable")


def sky_served(path: Path, served, sky_model: str) -> dict:
    """Whether the stored images fit the day's frames (``served``) in their own sky
    ``sky_model`` within the plan's sky tolerance (:func:`povsky.api.extend.serves`)."""
    from povsky.api.extend import serves
    from povsky.sky.anysky import parse_frame_skies

    missing = serves(path, suns=served.suns, b=served.b, basis="steerable",
                     skies=parse_frame_skies(sky_model, len(served.suns)))
    return {"served": missing is None, "error_estimate": None,
            "missing": missing}


def add_steerable(bake_dir: str | Path, timeline, *, render: bool) -> bool:
    """A directory of key-time days alone gets the steerable sky basis for ``timeline``'s
    day (one line first), beside its days: the page composes that basis on the GPU at any
    time, cloudiness and date (a key-time day composes its own frames only, one whole image
    each on the CPU).  True when it rendered; False when the directory holds a steerable
    basis already.  ``render`` False: :class:`~povsky.api.extend.NotRenderedError` naming
    what is missing and the flag.  ``timeline``: a callable giving the day's frames."""
    from povsky.api.extend import NotRenderedError
    from povsky.bake.manifest import holds

    stored = holds(bake_dir)
    if stored["steerable"] or not stored["keytime_days"]:  # nothing to add (or no bake: said
        return False                                      # when it is read)
    timeline = timeline()
    date = timeline.times[0].date().isoformat()
    if not render:
        raise NotRenderedError(f"{bake_dir} holds key-time days only, and the view composes "
                               f"the steerable sky basis (for {date}, to render into it)")
    _plan_steerable(Path(bake_dir), timeline)
    return True


def _plan_steerable(bake_dir: Path, timeline) -> None:
    """Plan and bake ``timeline``'s day in the steerable basis into ``bake_dir`` (its recorded
    scene and options; the key-time days stay), sky only."""
    from povsky.bake import manifest
    from povsky.bake.context import options_from_record
    from povsky.bake.keyplan import plan_request
    from povsky.bake.provenance import rerun_scene
    from povsky.bake.request import Request
    from povsky.progress import message

    _, record = manifest.read(bake_dir)
    scene = rerun_scene(record, bake_dir, "the bake's images")
    options = options_from_record(record.get("options") or {}, bake_dir)
    message(f"{bake_dir} holds key-time days only: rendering the steerable sky basis for "
            f"{timeline.times[0].date().isoformat()} into it, for the view")
    plan_request(scene, options, Request.from_timeline(timeline), basis="steerable",
                 bake_it=True, sun=False)
