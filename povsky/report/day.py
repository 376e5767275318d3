"""The planned day of ``povsky report``: what ``povsky animate`` runs by default, measured.

For every order x quality the report measures (``animate --order N --quality Q``) it plans and
bakes one clear day exactly as ``animate`` does (the planner the API's jobs call,
:attr:`~povsky.report.options.ReportOptions.planner`; the library's
:func:`povsky.bake.plan.make_plan` with its defaults when the report is run without the API),
then :func:`povsky.bake.execute.execute_plan`: the probe and the pilots, the sky images and
bounced-light keys *as planned* (read from the plan, never assumed), their batching, the escape
pass, the sun pass.  It composes the day as ``animate`` does (weights, the constant layer, the
sun's layer, the **exact seen sky**, in colour; :mod:`povsky.compose.outputs`) and compares
``check_frames`` frames spread over the day with direct renders of the exact sky + sun at the
same size, quality and cores.

**The day** (:func:`report_timeline`): ``frames`` frames (b = 1) spread evenly between sunrise
and sunset of ``day_date`` at the report's place, each in the middle of its share of the day
(no frame at the horizon), i.e. ``--start`` = sunrise + step / 2, ``--step`` = day / frames.

**Seconds, measured** (wall clock, this machine, its ``jobs``): ``plan`` (probe, sky pilot,
sun pilot), ``bake`` (:func:`~povsky.bake.execute.execute_plan`: every planned image, the
escape pass, the constant layer, the sun pass), ``compose`` (``animate``'s weights, exposure
and composing + tone mapping of every frame, without the video encoder), and the direct
renders of the checked frames (as POV-Ray animations, :data:`DIRECT_FRAMES_PER_PROCESS` per
process, spread over the cores as a user's batch would be).  A day is always measured from
scratch: its bake directory is the report's own (``days/<quality>/o<N>``), emptied first unless
``timings.json`` in it holds the measurement of the same images (a re-run reuses that
measurement and renders nothing).

**Seconds, extrapolated** (said as such): ``F`` direct renders = ``F`` x the checked frames'
wall seconds per frame; a day of another frame count ``F'`` (:data:`EXTRA_FRAMES`) for povsky =
its measured fixed part (plan + bake - the direct-sun frames) + ``F'`` x (direct-sun seconds
per frame + compose seconds per frame).  The direct-sun frames' share of the sun pass's wall
time is their share of its record seconds (radiosity-off frames run more processes per core,
so the share, and with it the per-frame cost, is an overestimate: the extrapolation is
conservative).
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import json
import shutil
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from povsky import atomic
from povsky.bake.bakedir import Bake
from povsky.bake.baker import ensure_images
from povsky.bake.basis import BasisPlan, plan_request
from povsky.bake.context import BakeOptions, locked, prepare
from povsky.bake.direct import direct_frame_light, direct_sky_light
from povsky.bake.execute import execute_plan
from povsky.bake.keyrecord import KEYTIMES_FILE, read_record
from povsky.bake.request import Request
from povsky.compose.compositor import exposure_scales, render_uint8
from povsky.compose.frame import FrameParts, FrameSource, composite, frame_source
from povsky.compose.keybake import load_frames
from povsky.daylight.timeline import Timeline, build_timeline
from povsky.images import read_exr
from povsky.metrics import compare
from povsky.pov.runner import JobRunner
from povsky.report.common import mean_finite, metrics_of, quality_options
from povsky.report.options import Log, ReportOptions

__all__ = ["DIRECT_FRAMES_PER_PROCESS", "EXTRA_FRAMES", "check_frames",
           "compose_frames_like_animate", "day_plot_rows", "day_request", "default_planner",
           "measure_bake_day", "measure_day", "report_timeline"]

#: Direct renders per povray process, as the benchmark renders its baseline (a user's batch).
DIRECT_FRAMES_PER_PROCESS = 24
#: Frame counts the day's time is extrapolated to besides the measured one.
EXTRA_FRAMES = (48, 180)
#: ``animate``'s composing defaults (``povsky.api.animate``): colour, lamps at gain 1.
SKY_COLOUR = "preetham"
LAMPS_GAIN = 1.0
#: The figure's label of a planned day by its basis (the steerable one's by its order).
_BASIS_LABELS = {"keytimes": "key times {quality}"}
_TIMINGS = "timings.json"
_FORMAT = 1

Planner = Callable[[Path, BakeOptions, Timeline], BasisPlan]


def default_planner(scene: Path, options: BakeOptions, timeline: Timeline
                    ) -> BasisPlan:
    """The library's default plan with the sun (:func:`povsky.bake.basis.plan_request`,
    basis auto: key times for the report's clear day; the API passes its own planner, the
    one ``animate`` calls, :attr:`ReportOptions.planner`)."""
    return plan_request(scene, options, Request.from_timeline(timeline), sun=True,
                        sky_colour=SKY_COLOUR, ahead=True)[0]  # baked next, as animate's


def day_request(options: ReportOptions) -> dict:
    """The day's request as ``povsky.api`` day settings (date, lat, lon, tz, start, end, step,
    place): ``api.plan(scene, **day_request(options), ...)`` plans the same day."""
    d = options.day
    probe = build_timeline(d.date, d.lat, d.lon, d.tz, step_minutes=60.0, place=d.place)
    return {"date": d.date, "lat": d.lat, "lon": d.lon, "tz": d.tz, "place": d.place,
            **day_span(probe, options.frames), "cloudiness": 1.0}


def day_span(probe: Timeline, frames: int) -> dict:
    """``start``, ``end`` and ``step`` of a day of ``frames`` frames between the sunrise and
    sunset of ``probe``'s day, each frame in the middle of its share (no frame at the
    horizon)."""
    st = probe.sun_times
    first, last = st.day_start, st.day_end
    step = (last - first).total_seconds() / 60.0 / frames
    start = first + dt.timedelta(minutes=step / 2.0)
    end = last - dt.timedelta(minutes=step / 4.0)
    return {"start": start.replace(microsecond=0), "end": end.replace(microsecond=0),
            "step": step}


def report_timeline(options: ReportOptions) -> Timeline:
    """The report's day (:func:`day_request`) as a timeline of ``options.frames`` frames."""
    r = day_request(options)
    return build_timeline(r["date"], r["lat"], r["lon"], r["tz"], r["start"], r["end"],
                          r["step"], r["cloudiness"], place=r["place"])


def check_frames(timeline: Timeline, n: int) -> list[int]:
    """``n`` frames with the sun up spread evenly over the day, first and last included."""
    lit = [i for i in range(len(timeline)) if timeline.elevation[i] > 0]
    if not lit:
        return []
    picks = np.unique(np.linspace(0, len(lit) - 1, max(1, n)).round().astype(int))
    return [lit[int(k)] for k in picks]


# --------------------------------------------------------------------------------------------
# composing as animate does


def _parts(bake: Bake | FrameSource, suns: np.ndarray, b: np.ndarray,
           sky_colour: str = SKY_COLOUR, skies=None, beam=None) -> FrameParts:
    """``animate``'s parts of the frames (:mod:`povsky.compose.frame`): with the sun, the
    exact seen sky, in colour, lamps at gain 1, whichever basis the bake holds (``skies``:
    each frame's own sky, a CIE type or a weather file's Perez sky; ``beam``: a weather
    frame's direct normal klux)."""
    return frame_source(bake).frame_parts(suns, b, lamps_gain=LAMPS_GAIN,
                                          sky_colour=sky_colour, skies=skies, beam=beam)


def _frame_beam(timeline: Timeline, frames=None):
    """A weather day's beam (klux) of ``frames`` (None: all), else None (gensky's b E_n)."""
    beam = getattr(timeline, "beam", None)
    if beam is None:
        return None
    beam = np.asarray(beam, dtype=float)
    return beam if frames is None else beam[frames]


def compose_frames_like_animate(bake: Bake | FrameSource, timeline: Timeline,
                                frames: list[int], sky_colour: str = SKY_COLOUR, skies=None
                                ) -> list[np.ndarray]:
    """The linear ``(H, W, 3)`` frames ``frames`` of the day as ``animate`` composes them
    (before exposure and tone mapping): with the sun, the exact seen sky, in colour
    (``skies``: each frame of the day's own sky, :class:`povsky.sky.anysky.FrameSkies`)."""
    sub = None if skies is None else skies.subset(np.asarray(frames, dtype=int))
    parts = _parts(bake, timeline.suns[frames], timeline.b[frames], sky_colour, sub,
                   _frame_beam(timeline, frames))
    return [composite(parts, i).reshape(bake.height, bake.width, 3)
            for i in range(len(frames))]


def time_animate_compose(bake: Bake, timeline: Timeline, sky_colour: str = SKY_COLOUR,
                         skies=None) -> float:
    """Wall seconds of ``animate``'s composing of the whole day: weights, the day's exposure,
    composing and tone mapping every frame (ACES), without the clock label and the encoder."""
    t0 = time.perf_counter()
    parts = _parts(bake, timeline.suns, timeline.b, sky_colour, skies, _frame_beam(timeline))
    scales = exposure_scales(parts.weights, parts.samples(), "day", "aces", 0.0, "logavg",
                             parts.extras.samples())
    gen = render_uint8(parts.basis, parts.weights, bake.height, bake.width, scales, "aces",
                       extra=parts.extras.callback)
    try:
        for _frame in gen:
            pass
    finally:
        gen.close()
    return time.perf_counter() - t0


# --------------------------------------------------------------------------------------------
# measured once, reused while the images are the same


def _read_timings(directory: Path) -> dict | None:
    try:
        data = json.loads((directory / _TIMINGS).read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("format") == _FORMAT else None


def _write_timings(directory: Path, data: dict) -> None:
    atomic.write_json(directory / _TIMINGS, {"format": _FORMAT, "measured": _now()} | data)


def _now() -> str:
    return dt.datetime.now().astimezone().isoformat(timespec="seconds")


def _wipe(directory: Path, root: Path) -> None:
    """Empty one of the report's own day directories (never anything outside ``root``).

    Only while this process holds no lock on it (:func:`_release` every context of it
    first): a directory wiped under a held lock loses its lock file and marker, and the
    re-entrant lock taken next does not write them again, so the next run refused it as "not
    a povsky bake directory"."""
    directory, root = directory.resolve(), root.resolve()
    if root not in directory.parents:  # pragma: no cover - a programming error
        raise RuntimeError(f"refusing to remove {directory}: not under {root}")
    shutil.rmtree(directory, ignore_errors=True)


def _release(ctx) -> None:
    """Let go of the bake directory lock a prepared context holds (its ``lock_hold``)."""
    hold = getattr(ctx, "lock_hold", None)
    if hold is not None:
        hold.release()


def _image_keys(manifest: dict, directory: Path | None = None) -> list[str]:
    """Every image the bake composes: its manifest's (basis, escape, constant, sun) and, when
    it holds key times (its ``keytimes.json``), their keys, direct-sun frames, overcast and
    lamps."""
    keys = [im["key"] for im in manifest.get("images", [])]
    sun = manifest.get("sun") or {}
    keys += [e["key"] for e in sun.get("direct", [])]
    keys += [e[k]["key"] for e in sun.get("indirect", []) for k in ("total", "bare") if k in e]
    if directory is not None and (directory / KEYTIMES_FILE).is_file():
        kt = read_record(directory)  # checked: a broken record is said, naming the file
        keys += [e[k]["key"] for e in kt.get("keys", []) for k in ("total", "direct")]
        keys += [e["key"] for e in kt.get("direct", [])]
        keys += [kt[k]["key"] for k in ("overcast", "lamps") if kt.get(k)]
        return sorted(set(keys))
    return sorted(keys)


def _bake_day(scene: Path, options: BakeOptions, timeline: Timeline, planner: Planner,
              runner: JobRunner | None, root: Path, log: Log) -> tuple[BasisPlan, dict]:
    """Plan and bake the day in ``options.out``; the measured seconds (fresh or stored)."""
    directory = Path(options.out)
    stored = _read_timings(directory)
    for attempt in range(2):
        fresh = stored is None or attempt == 1
        if fresh:
            _wipe(directory, root)
        t0 = time.perf_counter()
        plan = planner(scene, options, timeline)
        t1 = time.perf_counter()
        result = execute_plan(plan, runner)  # as animate bakes it, in its basis
        t2 = time.perf_counter()
        keys = _image_keys(result.manifest, directory)
        if not fresh and stored.get("keys") == keys and not result.timings["rendered"]:
            return plan, stored | {"reused": True, "rendered_now": 0}
        if fresh:
            sun_t = plan.sun_pass_timings(result.timings)
            direct, sun_wall, share = sun_t["direct"], sun_t["wall"], sun_t["share"]
            measured = {"keys": keys, "plan_seconds": t1 - t0, "bake_seconds": t2 - t1,
                        "rendered": int(result.timings["rendered"]),
                        "sun_pass_seconds": sun_wall,
                        "sun_direct_frames_rendered": len(direct),
                        "sun_direct_seconds": sun_wall * share}
            _write_timings(directory, measured)
            return plan, measured | {"reused": False,
                                     "rendered_now": int(result.timings["rendered"])}
        log(f"{directory}: its images changed since they were timed; baking the day afresh")
        _release(plan.ctx)  # wiped next: not under this process's own lock
        stored = None
    raise AssertionError("unreachable")  # pragma: no cover


def _direct_light(options: BakeOptions, timeline: Timeline, i: int, sky_colour: str,
                  frame_sky: str | None = None):
    """The direct render of frame ``i``: the exact sky + sun, colour, lamps as ``animate``
    composes it.  ``frame_sky`` ``"cie:N"``: that CIE general sky (as ``povsky render
    --sky cie:N``); a weather file's day (its ``skies`` and ``beam``): the frame's Perez sky
    and beam exactly as the compositor fits them (:func:`povsky.bake.direct.direct_frame_light`);
    else the bake's own clear sky at the frame's cloudiness."""
    if getattr(timeline, "skies", None) is not None and getattr(timeline, "beam", None) \
            is not None:
        return direct_frame_light(timeline.skies, i, timeline.suns[i], float(timeline.b[i]),
                                  beam=float(timeline.beam[i]), sky_colour=sky_colour,
                                  lamps=LAMPS_GAIN > 0)
    return direct_sky_light(options, frame_sky or "clear",
                            (float(timeline.azimuth[i]), float(timeline.elevation[i])),
                            float(timeline.b[i]), lamps=LAMPS_GAIN > 0, with_sun=True,
                            sky_colour=sky_colour)


def _direct_renders(scene: Path, options: BakeOptions, timeline: Timeline, frames: list[int],
                    runner: JobRunner | None, root: Path, sky_colour: str = SKY_COLOUR,
                    frame_sky: str | None = None) -> tuple[list[np.ndarray], dict]:
    """The checked frames rendered directly (:func:`_direct_light`), and the measured wall
    seconds of rendering them (stored beside them)."""
    directory = Path(options.out)
    lights = [_direct_light(options, timeline, i, sky_colour, frame_sky) for i in frames]
    stored = _read_timings(directory)
    for attempt in range(2):
        fresh = stored is None or attempt == 1
        if fresh:
            _wipe(directory, root)
        ctx = prepare(scene, options)
        with locked(ctx.directory):
            keys = sorted(ctx.key(light) for light in lights)
            t0 = time.perf_counter()
            records, timings = ensure_images(ctx, lights, runner,
                                             what="direct renders of the day",
                                             frames_per_process=DIRECT_FRAMES_PER_PROCESS)
            wall = time.perf_counter() - t0
        _release(ctx)  # a retry wipes the directory: not under this process's own lock
        images = [read_exr(ctx.directory / r["file"], what="direct render") for r in records]
        if not fresh and stored.get("keys") == keys and not timings["rendered"]:
            return images, stored | {"reused": True, "rendered_now": 0}
        if fresh:
            measured = {"keys": keys, "frames": len(frames), "wall_seconds": wall,
                        "record_seconds": float(sum(r["seconds"] for r in records))}
            _write_timings(directory, measured)
            return images, measured | {"reused": False,
                                       "rendered_now": int(timings["rendered"])}
        stored = None
    raise AssertionError("unreachable")  # pragma: no cover


# --------------------------------------------------------------------------------------------
# the measurement


def measure_day(scene: Path, options: ReportOptions, out: Path, runner: JobRunner | None,
                log: Log) -> dict:
    """The planned day of every order x quality, its errors and times (``report["day"]``)."""
    timeline = report_timeline(options)
    request = day_request(options)
    frames = check_frames(timeline, options.check_frames)
    planner = options.planner or default_planner
    root = out / "days"
    best = options.best_quality
    directs: dict[str, list[np.ndarray]] = {}
    direct_t: dict[str, dict] = {}
    for quality in dict.fromkeys((best, *options.qualities)):
        o = dataclasses.replace(quality_options(options, out, quality, 2),
                                out=root / quality / "direct")
        log(f"the day at {quality}: {len(frames)} checked frames rendered directly "
            "(exact sky + sun)")
        directs[quality], direct_t[quality] = _direct_renders(scene, o, timeline, frames,
                                                              runner, root)
    F = len(timeline)
    variants = []
    cases = []
    for quality in options.qualities:
        per_direct = direct_t[quality]["wall_seconds"] / max(1, len(frames))
        keyed = False  # key times have no order: one day per quality
        for order in options.orders:
            if keyed:
                continue
            o = dataclasses.replace(quality_options(options, out, quality, order),
                                    out=root / quality / f"o{order}")
            log(f"the day at {quality}, order {order}: plan and bake as animate does")
            plan, measured = _bake_day(scene, o, timeline, planner, runner, root, log)
            counts = plan.counts()
            keyed = counts["order"] is None  # key times: one day per quality
            if keyed:
                counts["order"] = order  # the row's order: what the request asked
            bake = load_frames(plan.ctx.directory)
            compose = time_animate_compose(bake, timeline)
            comps = compose_frames_like_animate(bake, timeline, frames)
            vcases = []
            for n, i in enumerate(frames):
                case = {"quality": quality, "order": order, "frame": i,
                        "time": timeline.times[i].isoformat(timespec="seconds"),
                        "azimuth": float(timeline.azimuth[i]),
                        "elevation": float(timeline.elevation[i])}
                case |= metrics_of("day", compare(comps[n], directs[quality][n]))
                case |= metrics_of("day_vs_best", compare(comps[n], directs[best][n]))
                case |= metrics_of("day_direct_noise", compare(directs[quality][n],
                                                               directs[best][n]))
                vcases.append(case)
            cases += vcases
            fixed = (measured["plan_seconds"] + measured["bake_seconds"]
                     - measured["sun_direct_seconds"])
            n_direct = max(1, measured["sun_direct_frames_rendered"])
            sun_per_frame = measured["sun_direct_seconds"] / n_direct
            compose_per_frame = compose / F
            povsky_seconds = measured["plan_seconds"] + measured["bake_seconds"] + compose
            rel = [c["day_rel_rms"] for c in vcases]
            variant = {
                "order": order, "quality": quality,
                "default": (order, quality) == tuple(options.default_variant) or (
                    keyed and quality == options.default_variant[1]),
                "bake_dir": str(plan.ctx.directory), **counts,
                "frames": F, "checked_frames": len(frames),
                "measured_at": measured.get("measured"), "timings_reused": measured["reused"],
                "rendered_now": measured["rendered_now"],
                "plan_seconds": measured["plan_seconds"],
                "bake_seconds": measured["bake_seconds"],
                "sun_pass_seconds": measured["sun_pass_seconds"],
                "sun_direct_seconds_per_frame": sun_per_frame,
                "compose_seconds": compose, "compose_seconds_per_frame": compose_per_frame,
                "povsky_seconds": povsky_seconds,
                "direct_seconds_per_frame": per_direct,
                "direct_seconds": F * per_direct, "speedup": (F * per_direct / povsky_seconds
                                                              if povsky_seconds > 0 else None),
                "fixed_seconds": fixed,
                "seconds_per_extra_frame": sun_per_frame + compose_per_frame,
                "rel_rms": mean_finite(rel), "rel_rms_max": max(rel) if rel else None,
                "vs_best_rel_rms": mean_finite([c["day_vs_best_rel_rms"] for c in vcases]),
                "direct_noise_rel_rms": mean_finite([c["day_direct_noise_rel_rms"]
                                                     for c in vcases]),
                "extrapolated": {}}
            for f in dict.fromkeys((*EXTRA_FRAMES, F)):
                if f == F:
                    continue
                p = fixed + f * (sun_per_frame + compose_per_frame)
                variant["extrapolated"][str(f)] = {
                    "povsky_seconds": p, "direct_seconds": f * per_direct,
                    "speedup": f * per_direct / p if p > 0 else None}
            variants.append(variant)
            log(f"the day at {quality}, order {order}: {counts['summary']}; "
                f"{variant['povsky_seconds']:.1f} s vs {variant['direct_seconds']:.1f} s of "
                f"direct renders ({variant['speedup']:.3g}x); error {variant['rel_rms']:.3g} "
                f"(max {variant['rel_rms_max']:.3g})")
            del bake
    return {"request": {k: (v.isoformat() if isinstance(v, dt.datetime) else
                            str(v) if isinstance(v, dt.tzinfo) else v)
                        for k, v in request.items()},
            "frames": F, "first": timeline.times[0].isoformat(timespec="seconds"),
            "last": timeline.times[-1].isoformat(timespec="seconds"),
            "checked": frames, "sky_colour": SKY_COLOUR, "lamps_gain": LAMPS_GAIN,
            "default_variant": {"order": options.default_variant[0],
                                "quality": options.default_variant[1]},
            "direct": {q: {k: v for k, v in t.items() if k != "keys"}
                       for q, t in direct_t.items()},
            "direct_frames_per_process": DIRECT_FRAMES_PER_PROCESS,
            "variants": variants, "cases": cases,
            "rendered_now": (sum(v["rendered_now"] for v in variants)
                             + sum(t["rendered_now"] for t in direct_t.values()))}


def measure_bake_day(bake: Bake | FrameSource, scene: Path, options: ReportOptions,
                     bake_options: BakeOptions, out: Path, runner: JobRunner | None, log: Log,
                     sky_colour: str = SKY_COLOUR, timeline: Timeline | None = None,
                     skies=None, sky: dict | None = None) -> dict:
    """The report's day (``timeline``, default :func:`report_timeline`) composed from a bake
    directory's stored images (``bake``: its frame source serving the day, loaded by the
    caller after rendering what was missing) as ``animate`` composes it, against direct
    renders of the same sky + sun of ``scene`` at the bake's own settings (``bake_options``:
    size, quality, sky; into ``out/days/direct``, reused on a re-run), and the composing's
    wall seconds.  ``skies``: each frame's own sky (a CIE type, a weather file's Perez
    skies), None: the bake's own; ``sky``: the request's sky as given (``cloudiness``,
    ``sky_model``, ``weather``), recorded in the day's ``request`` and said in ``sky``."""
    timeline = report_timeline(options) if timeline is None else timeline
    sky = dict(sky or {})
    frames = check_frames(timeline, options.check_frames)
    root = out / "days"
    o = dataclasses.replace(bake_options, out=root / "direct")
    said = sky_words(sky, bake_options.sky)
    log(f"the day from {bake.path}: {len(frames)} checked frames rendered directly "
        f"({said} + sun)")
    directs, direct_t = _direct_renders(scene, o, timeline, frames, runner, root, sky_colour,
                                        sky.get("sky_model"))
    compose = time_animate_compose(bake, timeline, sky_colour, skies)
    comps = compose_frames_like_animate(bake, timeline, frames, sky_colour, skies)
    cases = []
    for n, i in enumerate(frames):
        case = {"frame": i, "time": timeline.times[i].isoformat(timespec="seconds"),
                "azimuth": float(timeline.azimuth[i]),
                "elevation": float(timeline.elevation[i])}
        cases.append(case | metrics_of("day", compare(comps[n], directs[n])))
    rel = [c["day_rel_rms"] for c in cases]
    request = day_request(options) | {k: str(v) if k == "weather" else v
                                      for k, v in sky.items()}
    if sky.get("weather") is not None:  # the file's site and clock
        request |= {"lat": timeline.latitude, "lon": timeline.longitude, "tz": timeline.tz,
                    "place": timeline.place, "start": timeline.times[0],
                    "end": timeline.times[-1], "step": timeline.step_minutes}
    return {"bake_dir": str(bake.path), "basis": frame_source(bake).name, "sky": said,
            "request": {k: (v.isoformat() if isinstance(v, dt.datetime) else
                            str(v) if isinstance(v, dt.tzinfo) else v)
                        for k, v in request.items()},
            "frames": len(timeline), "checked": frames, "sky_colour": sky_colour,
            "lamps_gain": LAMPS_GAIN, "compose_seconds": compose,
            "compose_seconds_per_frame": compose / max(1, len(timeline)),
            "direct": {k: v for k, v in direct_t.items() if k != "keys"},
            "rel_rms": mean_finite(rel), "rel_rms_max": max(rel) if rel else None,
            "cases": cases, "rendered_now": int(direct_t["rendered_now"])}


def sky_words(sky: dict, own: str) -> str:
    """The request's sky in words: a weather file's Perez skies, a CIE type, or the bake's own
    sky (``own``) at the cloudiness given (a number, or a CSV file of time,b)."""
    if sky.get("weather") is not None:
        return f"the Perez skies of {sky['weather']}"
    name = sky.get("sky_model") or own
    b = sky.get("cloudiness", 1.0)
    try:
        at = f"b = {float(b):g}"
    except (TypeError, ValueError):
        at = f"b of {b}"
    return f"the exact sky {name} at {at}"


def day_plot_rows(day: dict, best: str) -> list[dict]:
    """The figure's points: each planned day (error vs the best quality's direct renders
    against its measured seconds), the default marked, and the direct renders per quality."""
    rows = [{"label": _BASIS_LABELS.get(v.get("basis"), "N={order} {quality}").format(**v),
             "order": v["order"],
             "quality": v["quality"], "seconds": v["povsky_seconds"],
             "error": v["vs_best_rel_rms"], "kind": "composite", "default": v["default"]}
            for v in day["variants"]]
    for quality in dict.fromkeys(v["quality"] for v in day["variants"]):
        v = next(x for x in day["variants"] if x["quality"] == quality)
        rows.append({"label": f"direct {quality}" + (" (ref)" if quality == best else ""),
                     "order": None, "quality": quality, "seconds": v["direct_seconds"],
                     "error": v["direct_noise_rel_rms"] or 0.0, "kind": "direct",
                     "default": False})
    return rows
