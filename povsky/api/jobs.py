"""povsky's jobs, one call each: inspect, basis, render, plan, bake, weights, still, animate,
report, stability.

Each takes the scene (a ``.pov``) or a bake directory and flat keyword arguments (the request's
day, the bake's and the plan's settings, :mod:`povsky.api.settings`), does the whole job
(plan -> bake -> the sun's images -> compose) and returns its results.  Progress goes to the
``progress`` callback as :class:`povsky.progress.Event` s; nothing is printed.  Errors are
:class:`povsky.errors.PovskyError`; a bad parameter is a
:class:`~povsky.errors.ParameterError` naming it.
"""

from __future__ import annotations

import os
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import povsky.api.settings as _s
from povsky import progress as _progress
from povsky.api.checks import checked
from povsky.api.composing import add_illuminances as _add_illuminances
from povsky.api.composing import add_weather as _add_weather
from povsky.api.composing import frame_sky as _frame_sky
from povsky.errors import ParameterError, PovskyError, check
from povsky.progress import Callback
from povsky.resources import bundled_scene

PathLike = str | os.PathLike


def _scene_path(scene: PathLike | None) -> Path:
    return bundled_scene() if scene is None else Path(scene)


def _warn(text: str) -> None:
    _progress.emit(_progress.Event("warning", message=text))


def _say(text: str) -> None:
    _progress.message(text)


# --------------------------------------------------------------------------------------------
# inspect, basis


@dataclass(frozen=True)
class Inspection:
    """What bake finds in a scene: ``text`` (for people), ``data`` (JSON-ready), and the
    :class:`~povsky.pov.scene.SceneAnalysis` itself."""

    analysis: Any
    text: str
    data: dict


@checked
def inspect(scene: PathLike, *, lights: str = "keep", scene_sun: str = "replace",
            library_paths=(), keep_dome=(), up: str | None = None) -> Inspection:
    """What bake finds in ``scene`` (file:line) and exactly what it will change (``up``: the
    scene's up axis, as bake's ``up``, instead of the one the analysis infers)."""
    from povsky.pov.inspect_report import format_inspection, inspection_json
    from povsky.pov.scene import analyze

    scene = Path(scene)
    if not scene.is_file():
        raise PovskyError(f"{scene}: " + ("a folder, not a" if scene.is_dir() else "no such")
                          + " scene file")
    analysis = analyze(scene, _s.folders(library_paths))
    if up is not None:
        from dataclasses import replace

        from povsky.daylight.frames import parse_axis

        check("up", bool(str(up).strip()), "an axis such as +y or X,Y,Z (or leave it out)")
        try:
            axis = tuple(float(v) for v in parse_axis(str(up), "--up"))
        except PovskyError as exc:
            raise ParameterError("up", str(exc).removeprefix("--up: ")) from None
        notes = ("up axis ", "the up axis is ambiguous")
        analysis = replace(analysis, up=axis, up_source="given (--up)",
                           warnings=[w for w in analysis.warnings if not w.startswith(notes)])
    return Inspection(analysis,
                      format_inspection(analysis, lights, scene_sun=scene_sun,
                                        keep_dome=keep_dome),
                      inspection_json(analysis, lights, scene_sun=scene_sun,
                                      keep_dome=keep_dome))


@checked
def basis(order: int = 2, *, directions: str | None = None, fit: str = "solid-angle",
          sky_model: str = "cie:12") -> dict:
    """Diagnostics of a steerable basis (polynomial, conditioning, noise gain, residual);
    its text is ``["text"]``."""
    from povsky.sky.diagnostics import basis_report, format_basis_report

    check("order", isinstance(order, int) and 0 <= order <= _s.MAX_ORDER,
          f"a whole number from 0 to {_s.MAX_ORDER}", order)
    check("fit", fit in ("angle", "solid-angle"), "angle or solid-angle", fit)
    _s.check_sky(directions, sky_model)
    report = basis_report(order, directions or ("paper" if order == 2 else "optimal"), fit,
                          sky=sky_model)
    return report | {"text": format_basis_report(report)}


# --------------------------------------------------------------------------------------------
# render, plan, bake


@dataclass(frozen=True)
class RenderResult:
    """One direct render: the EXR written, its wall seconds, whether it was reused."""

    path: Path
    seconds: float
    reused: bool


@checked
def render(scene: PathLike, *, sun, output: PathLike, sky: str = "clear",
           cloudiness: float = 1.0, lamps: bool = False, with_sun: bool = False,
           sky_colour: str = "preetham", progress: Callback | None = None,
           **bake_settings: Any) -> RenderResult:
    """Render ``scene`` once directly for one sky (``sky``: clear, poly, poly:N, overcast),
    with the bake's settings: the ground truth a composite is checked against.
    ``sun``: ``"AZ,EL"`` or ``(az, el)`` in degrees; ``output``: a linear ``.exr``;
    ``sky_colour``: ``preetham`` (the sky's and sun's colour, :mod:`povsky.sky.colour`) or
    ``none`` (grey sky, white sun)."""
    from povsky.bake.baker import render_light
    from povsky.bake.direct import direct_sky_light

    (settings,) = _s.split(bake_settings, _s.BAKE)
    with _progress.reporting(progress):
        options = _s.bake_options(**settings)
        output = Path(output)
        check("output", output.suffix.lower() == ".exr", "a linear .exr file", str(output))
        _s.output_dir_for(output)
        b = _s.finite("cloudiness", cloudiness, 0, 1)
        light = direct_sky_light(options, sky, _s.parse_sun(sun), b, lamps, with_sun=with_sun,
                                 sky_colour=_sky_colour(sky_colour))
        path, timings = render_light(Path(scene), options, light, output)
    return RenderResult(Path(path), float(timings["wall_seconds"]), bool(timings["reused"]))


@dataclass
class _Job:
    """A request's parts: the bake's options, the timeline (None: no request), the plan's."""

    options: Any
    timeline: Any
    plan: dict
    fit_given: bool
    order_given: bool


def _job(given: dict, *, own: tuple[str, ...] = (), need_day: bool = True,
         start_option: str = "--start", end_option: str = "--end") -> tuple[_Job, dict]:
    day, bake_s, plan_s = _s.split(given, _s.DAY, _s.BAKE, _s.PLAN, own=own)
    _s.check_sky_with_weather(bake_s.get("sky_model"), day.get("weather"))
    rest = {k: v for k, v in given.items() if k in own}
    timeline = (_s.day_timeline(start_option=start_option, end_option=end_option, **day)
                if need_day or day else None)
    if plan_s.get("tolerance") is not None and "order" in bake_s:
        raise ParameterError("tolerance", "give {order} N or {tolerance} T, not both (the "
                             "tolerance picks the order)", refs=("order", "tolerance"))
    options = _s.bake_options(**bake_s)
    return _Job(options, timeline, {**_s.PLAN, **plan_s}, "fit" in bake_s,
                "order" in bake_s), rest


def _plan(scene: Path, job: _Job, *, bake_it: bool, sky_colour: str | None = None,
          ahead: bool | None = None):
    """Plan (and with ``bake_it`` bake) ``scene`` for the job's request, in the basis
    :func:`povsky.bake.keyplan.choose_basis` picks (``basis``: auto, keytimes, steerable;
    ``sky_colour``: what it will be composed in, default the plan settings'; ``ahead``:
    the plan is baked next, None: ``bake_it``)."""
    from povsky.bake.keyplan import plan_request
    from povsky.bake.request import Request

    p = job.plan
    tol = p["tolerance"]
    if tol is not None:
        _s.finite("tolerance", tol, 0)
    kw = {"tolerance": tol, "full": bool(p["full"]),
          "key_tolerance": _s.finite("key_tolerance", p["key_tolerance"], 1e-11, 1),
          "max_order": p["max_order"], "fits": (job.options.fit,) if job.fit_given else None,
          "sun": bool(p["sun"]) and job.timeline is not None,
          "sun_key_spacing": (None if p["sun_key_spacing"] is None else
                              _s.finite("sun_key_spacing", p["sun_key_spacing"], 1e-9, 180)),
          "sun_tolerance": _s.finite("sun_tolerance", p["sun_tolerance"]),
          "sun_fit": p["sun_fit"]}
    check("sun_fit", kw["sun_fit"] in ("nnls", "linear"), "nnls or linear", kw["sun_fit"])
    check("max_order", isinstance(kw["max_order"], int) and 1 <= kw["max_order"] <= _s.MAX_ORDER,
          f"a whole number from 1 to {_s.MAX_ORDER}", kw["max_order"])
    request = Request.from_timeline(job.timeline) if job.timeline is not None else None
    colour = _sky_colour(sky_colour if sky_colour is not None else p["sky_colour"])
    return plan_request(scene, job.options, request, basis=p["basis"], sky_colour=colour,
                        bake_it=bake_it, ahead=ahead, **kw)


@checked
def plan(scene: PathLike | None = None, *, progress: Callback | None = None,
         **request: Any):
    """What a bake for a request needs, why, what is left out, and the cost
    (:class:`povsky.bake.plan.Plan`; ``.format()`` for people, ``.to_json()``).  Renders only
    tiny probes and pilots into the bake directory, never full size.  ``request``: the day
    (date, lat, lon, tz, start, end, step, cloudiness, keep_night, place), the bake's
    settings (size, quality, order, ...) and the plan's (tolerance, full, sun, ...)."""
    with _progress.reporting(progress):
        job, _ = _job(request)
        result, _ = _plan(_scene_path(scene), job, bake_it=False)
    return result


@dataclass
class BakeJob:
    """A finished bake: its directory, the plan (None for the complete basis), the
    :class:`~povsky.bake.baker.BakeResult` (manifest, timings) and the scene's warnings."""

    directory: Path
    plan: Any
    result: Any
    warnings: list[str] = field(default_factory=list)

    def summary(self) -> str:
        return self.result.summary()


def _content_warnings(scene: Path, options) -> list[str]:
    from povsky.pov.scene import analyze, content_warnings

    if not scene.is_file():
        return []
    found = content_warnings(analyze(scene, options.library_paths), bool(options.up))
    for text in found:  # what is odd about the scene itself, said before rendering
        _warn(text)
    return found


@checked
def bake(scene: PathLike, *, progress: Callback | None = None, **request: Any) -> BakeJob:
    """Render the basis images of ``scene`` into its bake directory (incremental, resumable).

    Without a day (date, lat, ...; or cloudiness): the paper's complete basis.  With one, only
    what that request needs (:func:`plan`); ``full=True`` bakes the complete basis for it."""
    scene = Path(scene)
    planned = any(k in request for k in _s.DAY)
    with _progress.reporting(progress):
        job, _ = _job(request, need_day=planned)
        if not planned and job.plan["tolerance"] is not None:
            raise ParameterError("tolerance", "plans for a request: give it one (date, lat, "
                                 "lon, tz, cloudiness ... as for animate)")
        warnings = _content_warnings(scene, job.options)
        the_plan, result = _plan(scene, job, bake_it=True)
        _say(the_plan.summary())
    return BakeJob(Path(result.directory), the_plan if planned or job.plan["full"] else None,
                   result, warnings)


# --------------------------------------------------------------------------------------------
# composing: weights, still, animate


def _load(bake_dir: PathLike, suns=None):
    """The bake directory: a steerable :class:`~povsky.bake.bakedir.Bake`, or the
    :class:`~povsky.compose.keybake.KeyTimeBake` it holds (its day serving ``suns``)."""
    from povsky.compose.keybake import load_frames

    return load_frames(bake_dir, suns)


def _say_if_scene_changed(bake, output: str) -> None:
    """Warn when the bake's scene was edited since it was baked (:mod:`povsky.bake.provenance`):
    the composite is the old scene's."""
    from povsky.bake.provenance import scene_change

    if (text := scene_change(bake.manifest, bake.path, output)) is not None:
        _warn(text)


def _served(bake_dir, suns, b, what: str, render: bool, *, skies=None, **kw):
    """:func:`povsky.api.extend.ensure_served` for frames ``suns``/``b``; ``skies`` a
    ``sky_model`` text ("cie:N"), the frames' :class:`~povsky.sky.anysky.FrameSkies` or None."""
    from povsky.api.extend import ensure_served

    if isinstance(skies, str):
        from povsky.compose.outputs import _frame_skies

        skies = _frame_skies(skies, len(suns))
    return ensure_served(bake_dir, suns=suns, b=b, skies=skies, what=what,
                         render=bool(render), **kw)


def _sky_colour(value: str) -> str:
    from povsky.sky.colour import SKY_COLOURS

    check("sky_colour", isinstance(value, str) and value.strip().lower() in SKY_COLOURS,
          " or ".join(SKY_COLOURS), value)
    return value.strip().lower()


@checked
def weights(bake_dir: PathLike, *, lamps_gain: float = 1.0, sky_colour: str = "preetham",
            sky_model: str | None = None, render: bool = True,
            progress: Callback | None = None, **day: Any) -> dict:
    """Per frame of the day: time, sun azimuth/elevation, b, every image's weight (columns
    labelled by kind, key, file and direction) and the sun's and sky's illuminance.  With
    ``sky_colour="preetham"`` each frame also has ``weights_rgb`` (per channel: the coloured
    sky's weights, :mod:`povsky.sky.colourfit`), ``sky_colour_residual`` (the fit's relative
    error per channel) and ``sun_rgb`` (the beam's colour of luminance 1).  ``sky_model``
    ``"cie:N"``: each frame's sky is that CIE general sky (default: the bake's own), fitted on
    the bake's images (:mod:`povsky.sky.anysky`); each frame then has ``sky_fit_error``."""
    from povsky.compose.outputs import _frame_skies, frame_weights
    from povsky.compose.weights_table import weights_table

    (day,) = _s.split(day, _s.DAY)
    lamps_gain = _s.finite("lamps_gain", lamps_gain, 0)
    sky_colour = _sky_colour(sky_colour)
    _frame_sky(sky_model)
    _s.check_sky_with_weather(sky_model, day.get("weather"))
    with _progress.reporting(progress):  # what the day needs, rendered into the bake first
        tl = _s.day_timeline(**day)
        served = {"skies": sky_model or getattr(tl, "skies", None), "times": tl.times,
                  "day": day, "sky_colour": sky_colour}
        bake_, _ = _served(bake_dir, tl.suns, tl.b, "this day", render, **served,
                           with_sun=False)
        if getattr(bake_, "weights_table", None) is not None:  # a key-time day's table
            bake_.weights_table(tl, sky_colour=sky_colour, sky_model=sky_model,
                                check_only=True)  # a request it cannot take: before renders
            bake_, _ = _served(bake_dir, tl.suns, tl.b, "this day", render, **served,
                               with_sun=True)  # weighs its frames' direct sun and overcast
    if (own_table := getattr(bake_, "weights_table", None)) is not None:  # a source's own
        return own_table(tl, lamps_gain=lamps_gain, sky_colour=sky_colour,  # (per tile, key)
                         sky_model=sky_model)
    timeline = tl  # built once: its notes (no --tz, another year's file) are said once
    skies = _frame_skies(sky_model, len(timeline))
    if skies is None:  # a weather file's day: its Perez skies
        skies = getattr(timeline, "skies", None)
    grey, fit = (bake_.weights(timeline.suns, timeline.b, lamps_gain), None) if skies is None \
        else bake_.frame_sky_weights(timeline.suns, timeline.b, skies, lamps_gain)
    table = weights_table(timeline, grey, images=bake_.images, root=bake_.path)
    if fit is not None:
        table["sky_model"] = sky_model if sky_model is not None else "perez"
        for i, frame in enumerate(table["frames"]):
            frame["sky_fit_error"] = {k: round(float(v[i]), 6) for k, v in fit.items()}
    _add_illuminances(table, bake_, timeline,
                      sky_model if isinstance(sky_model, str) else None)
    _add_weather(table, timeline, day.get("weather"))
    if timeline.multi_day:  # "date" and "sunrise"/"sunset" are the first day's
        table["days"] = [d.isoformat() for d in timeline.days]
    table["sky_colour"] = sky_colour
    if sky_colour != "none":
        from povsky.daylight.frames import math_to_compass
        from povsky.sky.colour import sun_rgb

        w, res = frame_weights(bake_, timeline.suns, timeline.b, lamps_gain, sky_colour)
        if skies is not None:
            w, _ = frame_weights(bake_, timeline.suns, timeline.b, lamps_gain, sky_colour,
                                 skies)
        _, el = math_to_compass(timeline.suns)
        rgb = sun_rgb(90.0 - np.atleast_1d(el), bake_.spec.turbidity)
        for frame, wf, rf, sf in zip(table["frames"], w, res, rgb, strict=True):
            frame["weights_rgb"] = [[float(v) for v in row] for row in wf]
            frame["sky_colour_residual"] = [round(float(v), 6) for v in rf]
            frame["sun_rgb"] = [round(float(v), 6) for v in sf]
    return table


@checked
def weights_csv(table: dict) -> str:
    """The frames of a :func:`weights` table as CSV (time, azimuth, elevation, b, weights)."""
    from povsky.compose.keyweights import is_keytime_table, keytime_weights_csv
    from povsky.compose.weights_table import weights_csv_text

    return keytime_weights_csv(table) if is_keytime_table(table) else weights_csv_text(table)


@checked
def still(bake_dir: PathLike, *, output: PathLike, sun=None, time: str | None = None,
          exposure: str | float | None = None, tonemap: str = "aces", lamps_gain: float = 1.0,
          exact_sky: bool = True, with_sun: bool = True, label: bool = False,
          sky_colour: str = "preetham", sky_model: str | None = None,
          exr: PathLike | None = None, falsecolor: bool = False,
          falsecolor_range: str | None = None, render: bool = True,
          progress: Callback | None = None, **day: Any) -> dict:
    """One re-rendered image (``output``: ``.png`` tone mapped, ``.exr`` linear) for a sun
    position (``sun="AZ,EL"`` with a constant ``cloudiness``) or a local ``time`` ``"HH:MM"``
    of a day (date, lat, lon, tz, cloudiness ...).  With the sun (the default) a sun the bake
    has not rendered yet gets its direct-sun image (and, where the bake's keys do not reach it,
    its bounced light) rendered now, cached in the bake.  ``sky_colour``: ``preetham`` (blue
    sky, the sun's colour; per-channel weights of the same images) or ``none`` (grey sky,
    white sun).  ``sky_model`` ``"cie:N"``: the frame's sky is that CIE general sky (default:
    the bake's own), composed from the same images (:mod:`povsky.sky.anysky`; the summary's
    ``sky_fit_error``).  ``exr``: also the linear composite in absolute units (cd/m^2, units
    in its header; :mod:`povsky.compose.units`); ``falsecolor``: the PNG in log-scale
    falsecolour of luminance with a cd/m^2 legend (``falsecolor_range`` ``"LO,HI"``).
    Returns the still's summary."""
    from povsky.compose.outputs import still as compose_still
    from povsky.daylight.frames import compass_to_math

    (day,) = _s.split(day, _s.DAY)
    _s.one_day(day, "a still")
    check("tonemap", tonemap in ("aces", "hable", "linear"), "aces, hable or linear", tonemap)
    lamps_gain = _s.finite("lamps_gain", lamps_gain, 0)
    sky_colour = _sky_colour(sky_colour)
    _frame_sky(sky_model)
    with _progress.reporting(progress):
        mode = _s.exposure_mode(exposure, "frame")
        bake_ = _load(bake_dir)
        _say_if_scene_changed(bake_, "still")
        beam = None
        if sun is not None:
            if day.get("weather") is not None:
                raise ParameterError("sun", "a {weather} file's sky is for a {time} of its "
                                     "day, not for a sun position", refs=("weather", "time"))
            if time is not None:
                raise ParameterError("sun", "give either {sun} or {time}, not both",
                                     refs=("sun", "time"))
            try:
                b = float(day.get("cloudiness", 1.0))
            except (TypeError, ValueError):
                b = float("nan")
            check("cloudiness", 0 <= b <= 1, "one number b in [0, 1] with a sun position (a "
                  "CSV of time,b needs a time)", day.get("cloudiness"))
            vec = compass_to_math(*_s.parse_sun(sun))
            target, when, place, bval = vec, None, day.get("place"), b
        else:
            if time is None:
                raise ParameterError("time", "give {sun} AZ,EL or {time} HH:MM (with {date} and "
                                     "{lat}/{lon})", refs=("sun", "time", "date", "lat", "lon"))
            timeline = _s.day_timeline(**{**day, "start": time, "end": time,
                                          "keep_night": True},
                                       start_option="--time", end_option="--time")
            target, b, when, place = timeline.frame(0), None, timeline.times[0], timeline.place
            vec, bval = target.sun, target.b
            if getattr(timeline, "skies", None) is not None:  # a weather file's hour
                if sky_model is not None:
                    raise ParameterError("sky_model", "the weather file gives the frame's sky: "
                                         "leave {sky_model} out with {weather}",
                                         refs=("sky_model", "weather"))
                sky_model, beam = timeline.skies, float(timeline.beam[0])
        output = _s.output_dir_for(output)  # the request checked: now its folders
        if exr is not None:
            exr = _s.output_dir_for(exr, "exr")
        bake_, sun_timings = _served(bake_dir, [vec], [bval], "this still", render,
                                     skies=sky_model, times=None if when is None else [when],
                                     day=None if sun is not None else day,
                                     sky_colour=sky_colour, with_sun=with_sun)
        extra = {} if beam is None else {"beam": beam}
        info = compose_still(bake_, target, b, out_path=output, exposure=mode, tonemap=tonemap,
                             lamps_gain=lamps_gain, time=when, place=place, label=label,
                             with_sun=with_sun, exact_sky=exact_sky, sky_colour=sky_colour,
                             exr_path=exr, falsecolor=bool(falsecolor),
                             falsecolor_range=falsecolor_range, sky_model=sky_model, **extra)
    return info | {"sun_render": sun_timings}


@checked
def animate(scene_or_bake: PathLike | None = None, *, output: PathLike = "out/day.mp4",
            fps: float = 12.0, exposure: str | float | None = None, tonemap: str = "aces",
            lamps_gain: float = 1.0, exact_sky: bool = True,
            frames_dir: PathLike | None = None, show_date: bool = False,
            sky_colour: str = "preetham", frames_format: str = "png",
            falsecolor: bool = False, falsecolor_range: str | None = None, plot: bool = True,
            render: bool = True, progress: Callback | None = None, **request: Any) -> dict:
    """A timed MP4 of a day.  Given a ``.pov`` (default: the bundled interior) it first bakes
    what the day needs (:func:`plan`; ``full=True``: the complete basis), reusing every image
    already rendered; given a bake directory it renders only the sun's missing images.
    ``request``: the day, the bake's and the plan's settings as for :func:`plan`.  Returns the
    video's summary with ``total_seconds``, ``bake_seconds`` and the ``plan`` (None for a
    bake directory).  ``sky_colour`` as for :func:`still`.  The request may span days
    (``dates``, ``date_from``/``date_to``, ``time``: :mod:`povsky.daylight.days`; frames
    stream, a year hourly fits in memory).  ``frames_format="exr"``: ``frames_dir`` gets
    each frame's linear composite in cd/m^2; ``falsecolor``: the video in falsecolour of
    luminance with a legend; ``plot``: the sun's and sky's illuminances over the request as
    ``VIDEO-illuminance.png`` beside the video.  Given a bake
    directory, ``sky_model`` ``"cie:N"`` is each frame's sky, composed from the bake's images
    as for :func:`still` (given a scene it is the sky the bake is planned in, exact)."""
    from povsky.compose.outputs import animate as compose_animate

    start = _time.perf_counter()
    check("tonemap", tonemap in ("aces", "hable", "linear"), "aces, hable or linear", tonemap)
    check("frames_format", frames_format in ("png", "exr"), "png or exr", frames_format)
    if frames_format != "png" and frames_dir is None:
        raise ParameterError("frames_format", "writes frames into {frames_dir}: give it too",
                             refs=("frames_dir",))
    fps = _s.finite("fps", fps, 0.1, 240)
    lamps_gain = _s.finite("lamps_gain", lamps_gain, 0)
    sky_colour = _sky_colour(sky_colour)
    source = _scene_path(scene_or_bake)
    with _progress.reporting(progress):
        job, _ = _job(request)  # check the request before any render
        mode = _s.exposure_mode(exposure, "day")
        output = _s.output_dir_for(output)
        if frames_dir is not None:
            frames_dir = _s.output_dir_for(frames_dir, "frames_dir", folder=True)
        bake_seconds, the_plan, frame_sky = 0.0, None, None
        with_sun = bool(job.plan["sun"])
        if source.suffix.lower() == ".pov":
            _content_warnings(source, job.options)
            the_plan, result = _plan(source, job, bake_it=True, sky_colour=sky_colour)
            _say(the_plan.summary())
            _say(result.summary())
            bake_seconds = float(result.timings["wall_seconds"])
            bake_ = _load(result.directory, getattr(job.timeline, "suns", None))
        else:
            if job.plan["tolerance"] is not None or job.plan["full"]:
                raise ParameterError("tolerance" if job.plan["tolerance"] is not None else "full",
                                     "plans a bake: give the scene (.pov), not a bake directory")
            bake_ = _load(source)
            frame_sky = request.get("sky_model")
            _say_if_scene_changed(bake_, "video")
            tl = job.timeline
            bake_, _ = _served(source, tl.suns, tl.b, "this day", render,
                               skies=frame_sky if frame_sky is not None
                               else getattr(tl, "skies", None), times=tl.times, day=request,
                               sky_colour=sky_colour, with_sun=with_sun)
        summary = compose_animate(bake_, job.timeline, output, fps=fps, exposure=mode,
                                  tonemap=tonemap, lamps_gain=lamps_gain, frames_dir=frames_dir,
                                  show_date=show_date, with_sun=with_sun, exact_sky=exact_sky,
                                  sky_colour=sky_colour, frames_format=frames_format,
                                  falsecolor=bool(falsecolor),
                                  falsecolor_range=falsecolor_range, plot=bool(plot),
                                  sky_model=frame_sky)
    total = _time.perf_counter() - start
    return summary | {"total_seconds": round(total, 3), "bake_seconds": round(bake_seconds, 3),
                      "plan": the_plan,
                      "line": f"{summary['line']}; total {total:.1f} s (bake {bake_seconds:.1f} s)"}


# --------------------------------------------------------------------------------------------
# view


def _day_factory(base: dict):
    """``timeline(**day)`` for the view: ``base`` (the view's place and day) updated with the
    page's date, time and cloudiness (None values keep ``base``'s)."""

    def timeline(start_option: str = "--start", end_option: str = "--end", **day: Any):
        given = {k: v for k, v in day.items() if v is not None}
        return _s.day_timeline(start_option=start_option, end_option=end_option,
                               **{**base, **given})

    return timeline


@checked
def view(bake_or_scene: PathLike | None = None, *, host: str = "127.0.0.1", port: int = 0,
         open_browser: bool = False, render: bool = True, wait: bool = True,
         sky_colour: str = "preetham", allow_remote_renders: bool = False,
         progress: Callback | None = None, **request: Any):
    """Serve the live relighting page (:mod:`povsky.view`) for a bake directory, or for a
    ``.pov`` (default: the bundled interior) after baking what the day's request needs.

    ``host``/``port``: where to listen (127.0.0.1 and a free port by default; another host
    is warned about).  ``render``: render the direct sun of times the bake lacks (cached in
    the bake directory); asked for by another machine only with ``allow_remote_renders``.
    ``sky_colour``: the page's colour model at start (``preetham`` as :func:`still`, or
    ``none``; the page can switch).  With ``wait`` (the command line) it
    serves until Ctrl-C or SIGTERM and returns ``{"url", "requests", "renders",
    "stopped_by"}``; without, it returns the started
    :class:`~povsky.view.server.ViewServer` (``.url``, ``.close()``).
    ``request``: the day (date, lat, lon, tz, cloudiness, place, ...) and, for a scene, the
    bake's and plan's settings as for :func:`bake`.  For a bake directory, ``sky_model``
    ``"cie:N"`` is the page's sky at start (each frame that CIE general sky, as
    :func:`still` with ``sky_model``; the page can switch): what the bake lacks to fit it
    for the day is rendered first (one line), or with ``render=False`` refused naming it."""
    import threading
    import webbrowser

    from povsky import signals
    from povsky.api.viewdays import add_steerable, serve_day, sky_served
    from povsky.bake.basis.choose import require_basis
    from povsky.bake.sun import extend_sun
    from povsky.view.renders import Extensions, SunRenders
    from povsky.view.scene import ViewScene, frame_skies, serve_timeline
    from povsky.view.server import ViewServer, exposure_warning

    check("port", isinstance(port, int) and 0 <= port <= 65535, "a port number 0-65535", port)
    check("host", isinstance(host, str) and bool(host.strip()), "a host name or address", host)
    sky_colour = _sky_colour(sky_colour)
    source = _scene_path(bake_or_scene)
    day, _bake_s, _plan_s = _s.split(request, _s.DAY, _s.BAKE, _s.PLAN)
    _s.one_day(day, "the view")
    require_basis(request.get("basis", "steerable"), "steerable", "the view needs the "
                  "steerable sky basis (its date control serves any day)")
    with _progress.reporting(progress):
        if source.suffix.lower() == ".pov":
            bake_dir = bake(source, **{**request, "basis": "steerable"}).directory
            page_sky = None
        else:
            page_sky = request.pop("sky_model", None)  # the page's sky, not the bake's
            if page_sky is not None:
                _frame_sky(page_sky)
            if set(request) - set(day):
                extra = sorted(set(request) - set(day))[0]
                raise ParameterError(extra, "bakes a scene: give the scene (.pov), not a bake "
                                     "directory")
            bake_dir = source
        day_timeline = _day_factory(day)
        if source.suffix.lower() != ".pov":  # key-time days alone: the steerable basis too
            add_steerable(bake_dir, lambda: serve_timeline(day_timeline, None, None),
                          render=render)
        scene = ViewScene(bake_dir, day_timeline, sky_served=sky_served)  # a broken bake: said
        if page_sky is not None:  # the day in that sky: fitted, or rendered first
            start = serve_timeline(day_timeline, None, None)
            serve_day(scene.path, start, day, sky_model=page_sky, render=render)
            scene.reload()
        with _progress.reporting(lambda event: None):  # the page's own steps need no notes
            day_timeline(step=60)  # the place and day checked before serving

        def render_sun(suns):
            extend_sun(scene.path, suns, [1.0] * len(suns), quiet=True)

        def extend_day(job):  # a day the bake does not serve: its missing images
            date, b, *sky = job  # (date, b) or (date, b, "cie:N")
            sky_model = sky[0] if sky else None
            serve_day(scene.path, serve_timeline(day_timeline, date, b),
                      {**day, "date": date, "cloudiness": b}, sky_model=sky_model)

        writing = threading.Lock()  # one render into the bake at a time
        renders = SunRenders(render_sun if render else None, done=scene.reload, lock=writing)
        extensions = Extensions(extend_day if render else None, done=scene.reload, lock=writing)
        defaults = {k: day[k] for k in ("date", "place") if day.get(k) is not None}
        defaults["sky_colour"] = sky_colour
        if page_sky is not None:
            defaults["sky_model"] = (None if frame_skies(scene.bake, page_sky, 1) is None
                                     else page_sky)
        try:
            defaults["cloudiness"] = float(day.get("cloudiness", 1.0))
        except (TypeError, ValueError):  # a CSV of time,b: the page starts clear
            defaults["cloudiness"] = 1.0
        server = ViewServer(scene, renders, host=host, port=port, defaults=defaults,
                            allow_remote_renders=allow_remote_renders, extensions=extensions)
        if not server.loopback:
            _warn(exposure_warning(server.host, server.port, renders.enabled,
                                   server.allow_remote_renders))
        _progress.emit(_progress.Event("message", stage="view",
                                       message=f"povsky view: {server.url} (Ctrl-C stops)"))
        if not wait:
            return server.start()
        if open_browser:
            webbrowser.open(server.url)
        stopped_by = None
        try:
            server.serve()
        except KeyboardInterrupt as exc:
            stopped_by = exc.name if isinstance(exc, signals.Stopped) else "Ctrl-C"
        finally:
            server.close()
    return {"url": server.url, "requests": server.requests, "renders": renders.started,
            "stopped_by": stopped_by}


# --------------------------------------------------------------------------------------------
# the report


#: The report's own parameters and their defaults (``povsky report --help``).
REPORT: dict[str, Any] = {"orders": "1,2,3,4", "qualities": "draft,medium,final", "suns": None,
                          "partly_cloudy": 0.5, "frames": 48, "out": None,
                          "sun": True, "sun_key_spacing": None, "check_frames": 12,
                          "date": "2026-06-21", "lat": None, "lon": None, "tz": None,
                          "place": None}
#: The bake settings a report takes (it bakes every order and quality itself).
REPORT_BAKE = ("size", "fit", "sky_model", "jobs", "lights", "scene_sun", "north", "up",
               "library_paths", "scheduler", "shared_fs")


#: The sky of the day of a bake directory's report (``sky_model`` there is the frames' sky).
REPORT_SKY = ("cloudiness", "weather", "sky_model")


def _report_planner(fit_given: bool):
    """The report's planner: a day planned exactly as :func:`animate` plans it (its default
    plan settings, the order and quality the report gives)."""

    def planner(scene: Path, options, timeline):
        job = _Job(options, timeline, {**_s.PLAN}, fit_given, True)
        return _plan(scene, job, bake_it=False, ahead=True)[0]  # the report bakes it next

    return planner


def _report_options(given: dict):
    import re

    from povsky.bake.sun import DEFAULT_KEY_SPACING
    from povsky.daylight.place import resolve_place
    from povsky.daylight.sun import parse_date
    from povsky.report.options import (
        DEFAULT_SUNS,
        ReportDay,
        ReportOptions,
        parse_orders,
        parse_qualities,
        parse_suns,
    )

    own, bake_s = _s.split(given, REPORT, {k: None for k in REPORT_BAKE})
    r = {**REPORT, **own}
    suns = r["suns"]
    check("suns", not re.search("(?i)nan|inf", suns or ""), "finite degrees AZ,EL;...", suns)
    base = _s.bake_options(**bake_s)
    spacing = r["sun_key_spacing"]
    lat = None if r["lat"] is None else _s.finite("lat", r["lat"])
    lon = None if r["lon"] is None else _s.finite("lon", r["lon"])
    where = resolve_place(lat, lon, r["tz"], r["place"])
    if where.note:
        _say(f"povsky: note: {where.note}")
    parse_date(str(r["date"]))  # a clear error for a bad date, before any render
    check("check_frames", isinstance(r["check_frames"], int) and r["check_frames"] >= 1,
          "a whole number >= 1", r["check_frames"])
    check("frames", isinstance(r["frames"], int) and r["frames"] >= 1, "a whole number >= 1",
          r["frames"])
    return ReportOptions(orders=parse_orders(str(r["orders"])),
                         qualities=parse_qualities(str(r["qualities"])),
                         suns=parse_suns(suns) if suns else DEFAULT_SUNS,
                         partly_cloudy=_s.finite("partly_cloudy", r["partly_cloudy"], 0, 1),
                         frames=int(r["frames"]),
                         out=Path(r["out"]) if r["out"] is not None else None, base=base,
                         sun=bool(r["sun"]),
                         sun_key_spacing=(DEFAULT_KEY_SPACING if spacing is None
                                          else _s.finite("sun_key_spacing", spacing, 1e-9, 180)),
                         day=ReportDay(str(r["date"]), where.lat, where.lon, where.tz,
                                       where.name),
                         check_frames=r["check_frames"],
                         planner=_report_planner("fit" in bake_s),
                         default_variant=(int(_s.BAKE["order"]), str(_s.BAKE["quality"])))


@checked
def report(scene: PathLike | None = None, *, render: bool = True,
           progress: Callback | None = None, **settings: Any) -> dict:
    """Errors (linearity, sky fit, render noise, total; with the sun also its bounced light's
    interpolation) and run times of composites against direct renders, per order and quality,
    written as ``report.md``/``report.json`` and figures into ``out`` (default SCENE.report).
    ``settings``: orders, qualities, suns, partly_cloudy, frames, out, sun, sun_key_spacing,
    the planned day's date, lat, lon, tz, place and check_frames (the day ``animate`` would
    run, planned, baked and timed as it does, :mod:`povsky.report.day`), and the bake settings
    size, fit, sky_model, jobs, lights, scene_sun, north, up,
    library_paths, scheduler, shared_fs.  Returns the report's data.  Given a bake directory,
    the day composed from its images against direct renders (``out``: BAKE.report), what it
    lacks for the day rendered into it first (``render=False``: refused, naming it); there
    ``cloudiness`` (a number or a CSV of time,b), ``sky_model`` ("cie:N") and ``weather``
    (a file: its hours' Perez skies) are the day's sky, composed and checked in it."""
    from povsky.report.run import run_report

    bake_dir = scene is not None and Path(scene).is_dir()
    sky = {k: settings.pop(k) for k in REPORT_SKY if k in settings and (
        bake_dir or k != "sky_model")}
    with _progress.reporting(progress):
        if not bake_dir and sky:
            raise ParameterError(next(iter(sky)), "applies to the day of a bake directory "
                                 "only (povsky report BAKE): the report of a scene measures "
                                 "its own clear, partly cloudy and overcast skies")
        options = _report_options(settings)
        if options.out is not None:
            _s.output_dir_for(options.out, "out", folder=True)
        if bake_dir:  # a bake directory: its day, in the request's sky
            from povsky.api.composing import report_bake

            place = {k: settings.get(k) for k in ("lat", "lon", "tz", "place")}
            return report_bake(scene, options, render, sky, place)
        if not render:
            raise ParameterError("render", "applies to a bake directory only: the "
                                 "report of a scene bakes its own variants")
        return run_report(_scene_path(scene), options)


@checked
def stability(target: PathLike | None = None, *, orders=None,
              progress: Callback | None = None, **settings: Any) -> dict:
    """The numerical stability report (``stability.md``/``.json`` in ``out``): steering
    conditioning and sun sweeps for ``orders`` (default 1-6); with a scene or bake directory
    also the negativity of its real composites.  Returns its data (``["text"]``)."""
    from povsky.report.options import default_report_dir
    from povsky.report.stability import run_stability

    with _progress.reporting(progress):
        options = _report_options(settings if orders is None else {**settings, "orders": orders})
        out = options.out
        if out is None:
            out = (default_report_dir(Path(target)) if target is not None
                   and Path(target).suffix == ".pov" else Path("povsky-stability"))
        else:
            _s.output_dir_for(out, "out", folder=True)
        return run_stability(out, range(1, 7) if orders is None else options.orders,
                             Path(target) if target is not None else None, options)


__all__ = ["BakeJob", "Inspection", "RenderResult", "animate", "bake", "basis", "inspect",
           "plan", "render", "report", "stability", "still", "view", "weights", "weights_csv"]
