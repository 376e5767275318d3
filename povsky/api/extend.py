"""One bake serves every request: what a bake directory stores, and rendering what it lacks.

:func:`serves` says (cheaply, nothing rendered) whether the directory's stored images compose
the frames: a key-time day whose key times cover their suns, in the bake's own sky; or the
steerable sky basis (:meth:`povsky.bake.bakedir.Bake.coverage`: a planned bake's key-sun
basis reaches every frame's sky, and each frame's own sky -- another CIE type, a weather
file's Perez sky -- fits its images within the plan's sky tolerance,
:mod:`povsky.bake.skyplan`).  Otherwise it is one line naming what is missing.

:func:`ensure_served` composes from what is stored when it serves, and otherwise plans what is
missing (:func:`povsky.bake.basis.plan_request`, basis ``auto``: key times for one clear
day, the steerable basis for other skies, weather hours, other days), says one line first
(what it renders and the plan's estimate) and renders it into the same bake, reusing every
image already there.  Then the frames' own sun images (their direct sun, bounced-light keys
where a steerable bake's keys do not reach, a key-time day's overcast image for b < 1) are
rendered as :func:`povsky.bake.sun.extend_sun` and
:func:`povsky.bake.basis.keytimes.extend_keytime_day` do (the basis's
:meth:`~povsky.bake.basis.protocol.Basis.extend`).  With ``render=False`` (the command line's
``--no-render``) nothing is rendered: what is missing is refused in one line naming the flag.
"""

from __future__ import annotations

import time as _time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from povsky.errors import ParameterError, PovskyError
from povsky.progress import message as _say

__all__ = ["NotRenderedError", "ensure_served", "serves"]

#: The settings of a request's day that a whole day's frames are planned for.
_PLACE = ("date", "lat", "lon", "tz", "place")


class NotRenderedError(ParameterError):
    """What a bake lacks for a request made with ``render=False`` (``--no-render``)."""

    def __init__(self, missing: str, seconds: float | None = None) -> None:
        self.missing = missing
        self.seconds = seconds
        super().__init__("render", missing)

    def text(self, name_of) -> str:
        flag = name_of("render")
        cli = flag.startswith("-")
        cost = f" (~{self.seconds:.0f} s)" if self.seconds is not None else ""
        how = (f"leave {flag} out" if cli else "call it with render=True")
        return (f"{flag if cli else 'render=False'}: {self.missing}; nothing was rendered: "
                f"{how} to render it into the bake{cost}")


# --------------------------------------------------------------------------------------------
# what the directory stores


def _manifest(bake_dir: Path) -> dict:
    from povsky.bake import manifest

    return manifest.read(bake_dir)[1]


def _days(bake_dir: Path) -> list[dict]:
    from povsky.bake.keyrecord import KEYTIMES_FILE, read_days

    return read_days(bake_dir) if (bake_dir / KEYTIMES_FILE).is_file() else []


def _has_steerable(record: dict) -> bool:
    images = record.get("images")
    return isinstance(images, list) and bool(images) and isinstance(record.get("sky"), dict)


def _own_sky(record: dict):
    from povsky.sky.models import parse_sky_model

    return parse_sky_model(str((record.get("options") or {}).get("sky") or "cie:12"))


def _lit(suns: np.ndarray) -> np.ndarray:
    return suns[suns[:, 2] > 0]


def _when(times, suns: np.ndarray) -> str:
    from povsky.daylight.frames import math_to_compass

    if times:
        dates = sorted({t.date().isoformat() for t in times})
        return dates[0] if len(dates) == 1 else f"{dates[0]} to {dates[-1]} ({len(dates)} days)"
    az, el = math_to_compass(suns[0])
    return f"the sun at az {float(az):.1f}, el {float(el):.1f}"


def _keytime_day(days: list[dict], suns: np.ndarray) -> int | None:
    """The index of a key-time day whose key times cover every lit sun, else None."""
    from povsky.bake.keyrecord import key_times, pick_day

    if not days:
        return None
    i = pick_day(days, suns)
    lit = _lit(suns)
    return i if not len(lit) or bool(np.all(key_times(days[i]).covers(lit))) else None


def _steerable_missing(bake_dir: Path, suns, b, skies) -> str | None:
    """What the steerable basis of ``bake_dir`` lacks for the frames (None: nothing)."""
    from povsky.bake.bakedir import load_bake
    from povsky.daylight.frames import math_to_compass

    bake = load_bake(bake_dir, verify_pixels=False)
    cov = bake.coverage(suns, b)
    if not np.all(cov["ok"]):
        bad = np.nonzero(~cov["ok"])[0]
        worst = int(bad[np.argmax(np.maximum(cov["residual"], cov["overcast_residual"])[bad])])
        az, el = math_to_compass(suns[worst])
        part = ("overcast part (it has no overcast image)" if cov["overcast_residual"][worst]
                > cov["residual"][worst] else "clear sky")
        return (f"{len(bad)} of {len(suns)} frames lie outside its steerable key-sun basis "
                f"(the sun at az {float(az):.1f}, el {float(el):.1f}: its {part} is off by "
                f"{max(cov['residual'][worst], cov['overcast_residual'][worst]):.2g} > "
                f"{cov['tolerance']:g})")
    if skies is None or not bake.planned:  # the complete basis fits any sky as well as it can
        return None
    return _sky_fit_missing(bake, suns, b, skies)


def _sky_fit_missing(bake, suns, b, skies) -> str | None:
    """The frames' own skies checked as the plan checks them
    (:func:`povsky.bake.skyplan.choose_sky_images`, starting from the stored sky images):
    missing is what a plan would add, so a frame that no image of this order brings within
    the tolerance (the plan said so, "stay outside") is served by what is stored."""
    from povsky.bake import skyplan
    from povsky.bake.context import options_from_record
    from povsky.bake.manifest import plans as plans_of

    options = options_from_record(bake.manifest.get("options") or {}, bake.path)
    ctx = SimpleNamespace(sky=bake.spec.sky, polynomial=bake.spec.polynomial, options=options)
    given = [p.get("tolerance") for p in plans_of(bake.manifest)
             if isinstance(p, dict) and p.get("tolerance")]
    tol = float(min(given)) if given else skyplan.SKY_FIT_TOLERANCE
    choice = skyplan.choose_sky_images(ctx, bake.directions, bake.has_overcast, suns, b,
                                       skies, tol)
    if choice is None or not choice.added:
        return None
    names = sorted({skies.sky(int(i)).name for i in choice.other})
    kinds = [a[0] for a in choice.added]
    images = ", ".join(([] if "overcast" not in kinds else ["the overcast image"])
                       + ([f"{kinds.count('direction')} sky directions"]
                          if "direction" in kinds else []))
    return (f"{int(np.count_nonzero(choice.before > tol))} frames have their own sky "
            f"({', '.join(names[:3])}) that its steerable images fit to "
            f"{float(choice.before.max()):.2g} only (the sky tolerance is {tol:g}): they need "
            f"{images}")


def serves(bake_dir, *, suns, b, skies=None, day: dict | None = None,
           times=None, basis: str = "auto") -> str | None:
    """None when what ``bake_dir`` stores composes the frames (``suns`` (F, 3) math frame,
    ``b`` a number or (F,), ``skies`` each frame's own sky or None: the bake's), else one
    line naming the directory and what is missing.  Nothing is rendered and no image is
    read, only the records.  ``day``: the request's day settings (unused here: the frames
    say what they need; :func:`ensure_served` plans that day); ``times``: the frames' local
    times (the line names their date), None for sun positions.  ``basis``: ``"auto"``
    (whatever is stored serves) or ``"steerable"``: only the steerable basis serves (the view
    composes it at any time; a key-time day serves its own frames only)."""
    del day
    path = Path(bake_dir)
    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    record = _manifest(path)
    days = _days(path)
    own_sky = _own_sky(record)
    own = skies is None or bool(np.all(skies.is_own(own_sky)))
    if basis == "auto" and own and _keytime_day(days, s) is not None:
        return None
    if _steerable(record):
        text = _steerable_missing(path, s, b, skies)
        return None if text is None else f"{path}: {text}"
    if days and not own:
        names = (["a weather file's Perez sky"] if skies.scales is not None else sorted(
            {skies.sky(int(i)).name for i in np.nonzero(~skies.is_own(own_sky))[0]}))
        return (f"{path} holds key times of the bake's own sky ({own_sky.name}) only: frames "
                f"of another sky ({', '.join(names[:3])}) need the steerable sky basis")
    if days:
        return f"{path}: {_uncovered(days, s, times)}"
    return f"{path} holds no images that compose these frames"


def _uncovered(days: list[dict], suns: np.ndarray, times) -> str:
    """Which sunlit frames no key-time day covers, in words."""
    from povsky.bake.keyrecord import key_times, pick_day
    from povsky.daylight.frames import math_to_compass

    up = np.nonzero(suns[:, 2] > 0)[0]
    if not len(up):
        return f"none of its key-time days serves {_when(times, suns)}"
    out = up[~np.asarray(key_times(days[pick_day(days, suns)]).covers(suns[up]), dtype=bool)]
    out = out if len(out) else up
    az, el = math_to_compass(suns[out[0]])
    where = f"the sun at az {float(az):.1f}, el {float(el):.1f}"
    if times is None or len(up) == 1:
        return f"none of its key-time days serves {where}" + (
            f" ({_when(times, suns)})" if times is not None else "")
    return (f"none of its key-time days covers {len(out)} of the {len(up)} sunlit frames of "
            f"{_when(times, suns)} (the first: {where})")


def _steerable(record: dict) -> bool:
    """Whether the directory holds a steerable basis (alone, or beside key-time days)."""
    return _has_steerable(record)


# --------------------------------------------------------------------------------------------
# rendering what is missing


def _request(s: np.ndarray, b, skies, times, day: dict | None):
    """``(Request, basis)``: what to plan for the frames.  One frame of a day in the bake's
    own sky widens to that whole day (sunrise to sunset, as animate would bake it); a sun
    position without a day is planned steerable (no day's key times to follow)."""
    from povsky.api.settings import day_timeline
    from povsky.bake.request import Request

    bb = np.broadcast_to(np.asarray(b, dtype=float), s.shape[:1])
    if skies is None and len(s) == 1 and day and day.get("date") and day.get("weather") is None:
        whole = day_timeline(**{k: day[k] for k in _PLACE if day.get(k) is not None})
        return Request(whole.suns, np.full(len(whole), float(bb.min())), tuple(whole.times),
                       whole.describe()), "auto"
    if times is None:
        return Request(s, bb, None, _when(None, s), skies), "steerable"
    return Request(s, bb, tuple(times), f"{len(s)} frames of {_when(times, s)}", skies), "auto"


def _what_renders(plan) -> tuple[str, float]:
    """The plan's renders in words and its estimated wall seconds."""
    parts = plan.images_to_render()
    return (", ".join(parts[:-1]) + (" and " if len(parts) > 1 else "") + parts[-1],
            plan.estimated_seconds())


def _render_missing(path: Path, s, b, skies, times, day, sky_colour: str) -> dict:
    """Plan what the frames need (:func:`_request`), say it in one line, render it into
    ``path``; the timings."""
    from povsky.bake.basis import plan_request
    from povsky.bake.context import options_from_record
    from povsky.bake.execute import execute_plan
    from povsky.bake.provenance import rerun_scene

    start = _time.perf_counter()
    record = _manifest(path)
    scene = rerun_scene(record, path, "the bake's images")
    options = options_from_record(record.get("options") or {}, path)
    request, basis = _request(s, b, skies, times, day)
    plan, _ = plan_request(scene, options, request, basis=basis, sky_colour=sky_colour,
                           bake_it=False, ahead=True, sun=True)
    if not plan.needs_rendering():
        return None  # stored already: a frame's own sky fits as well as this order can
    words, seconds = _what_renders(plan)
    when = _when(request.times, request.suns)
    _say(f"{path}: rendering {words} for {when} (~{seconds:.0f} s)")
    result = execute_plan(plan)
    _say(result.summary())
    return {"wall_seconds": _time.perf_counter() - start, "planned": plan.basis,
            "rendered": int((getattr(result, "timings", None) or {}).get("rendered", 0))}


def _load(path: Path, s: np.ndarray, keytimes: bool):
    """The frame source (the one loader, :func:`povsky.compose.keybake.load_frames`)."""
    from povsky.compose.keybake import load_frames

    return load_frames(path, s, keytimes=keytimes)


def _with_sun(bake, path: Path, s, b, what: str, render: bool, keytimes: bool):
    """``(bake, timings)`` after rendering the frames' own sun images into ``path``, as the
    basis of the frame source ``bake`` extends a bake it holds
    (:meth:`povsky.bake.basis.protocol.Basis.extend`)."""
    from povsky.bake.basis import basis_named
    from povsky.compose.frame import frame_source

    basis = basis_named(frame_source(bake).name)
    if not render:
        if (text := basis.extension_missing(bake, path, s, b, what)) is not None:
            raise NotRenderedError(text)
        return bake, None
    if (timings := basis.extend(path, s, b)) is None:
        return bake, None
    _say(basis.extended(what, timings))
    return _load(path, s, keytimes), timings


def ensure_served(bake_dir, *, suns, b, skies=None, day: dict | None = None, what: str,
                  render: bool = True, sky_colour: str = "none", with_sun: bool = True,
                  times=None, basis: str = "auto") -> tuple[Any, dict | None]:
    """``(frame source, timings or None)`` for frames ``suns``/``b`` (``skies``: each
    frame's own sky, None: the bake's; ``times``: the frames' local times, None for a sun
    position; ``day``: the request's day settings, with which one frame on a date no key-time
    day serves gets that whole day planned).  The source is the key-time day serving the
    frames, else the steerable :class:`~povsky.bake.bakedir.Bake`.  What the directory lacks
    (:func:`serves`) is planned, said in one line and rendered into it first, then (with
    ``with_sun``) the frames' own sun images; ``render=False`` refuses instead, naming what
    is missing (:class:`NotRenderedError`).  ``what`` names the frames in the steps said.
    ``basis`` ``"steerable"``: what the steerable basis lacks, though a key-time day serves
    the frames (the view's page composes the steerable basis)."""
    path = Path(bake_dir)
    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    timings = None
    if (missing := serves(path, suns=s, b=b, skies=skies, times=times, basis=basis)) is not None:
        if not render:
            raise NotRenderedError(missing)
        timings = _render_missing(path, s, b, skies, times, day, sky_colour)
        if (still := serves(path, suns=s, b=b, basis=basis)) is not None:  # its sky fits as
            # well as this order can
            raise PovskyError(still)
    record = _manifest(path)
    own = skies is None or bool(np.all(skies.is_own(_own_sky(record))))
    keytimes = basis == "auto" and own and _keytime_day(_days(path), s) is not None
    bake = _load(path, s, keytimes)
    if with_sun:
        bake, sun = _with_sun(bake, path, s, b, what, render, keytimes)
        timings = sun if timings is None else timings | {"sun": sun}
    return bake, timings
