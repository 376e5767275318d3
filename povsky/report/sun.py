"""The sun as an error source of ``povsky report`` (the default; ``--no-sun`` leaves it out).

A frame's composite with the sun (:mod:`povsky.bake.sun`) is
``sky + C D(s) + C sum_j w_j (T_j - B_j)``: ``D`` the direct-sun image of the frame's own sun
(kind ``sun``: radiosity off, with the disc), ``T_j`` / ``B_j`` the sun-total (radiosity on) and
sun-bare (radiosity off) renders at key suns, ``w_j`` their interpolation weights and
``C = b E_n / pi`` the beam's colour (:func:`povsky.daylight.photometry.beam_colour`).  The
report measures it at every report sun with a beam (above the horizon) under every sky with a
beam (``b > 0``: clear and partly cloudy); the overcast sky has no beam, so its rows are the
sky-only ones.

**Keys.**  A bake spaces its bounced-light keys ``key_spacing`` degrees of sun path apart;
the report puts each of its suns half-way between two keys, the worst place for linear
interpolation: on the sun's own elevation circle, ``key_spacing / 2`` of arc before and after
it (azimuth ``+- key_spacing / (2 cos el)``, at most 90 deg for a sun near the zenith), with
the weights of :func:`~povsky.daylight.sunpath.interpolation_weights` at the sun.

**Renders** per quality, in the quality's bake directory beside the sky's (keyed by light, so
a re-run renders nothing): ``D(s)`` at each lit sun; ``T`` and ``B`` at its two keys and at the
sun itself (for the split); the direct renders with the sun (``exact`` and ``poly:N`` skies
plus the beam and its disc, radiosity on: :func:`povsky.bake.direct.direct_sky_light` with
``with_sun``).

**Error sources** (JSON keys ``<source>_<metric>`` as for the sky, over the lit cases):

``sun_linearity``
    the composite with the bounced light rendered at the sun itself,
    ``sky + C (D + T(s) - B(s))``, vs a direct render of the same polynomial sky + sun
    (``poly:N``, same quality).
``sun_interp``
    the bounced light's interpolation: ``C (sum_j w_j (T_j - B_j) - (T(s) - B(s)))`` against
    the norm of the ground truth (direct exact sky + sun at the best quality).
``sun_sky_fit``
    direct ``poly:N`` + sun vs direct exact sky + sun, same quality; ``sun_sky_fit_sky_only``
    is the sky-only report's sky fit of the same cases, side by side.
``sun_noise``
    direct exact sky + sun at the quality vs at the best quality.
``sun_total``
    composite (interpolated bounced light) vs the ground truth at the best quality.
``sun_total_exact_sky``
    the same with the exact sky where the camera sees it (:mod:`povsky.compose.exactsky`,
    the bake's escape pass), as ``povsky still`` and ``animate`` compose it.
``sun_same_quality``
    the same composite vs the direct exact sky + sun at the same quality.

**Time.**  These renders are the report's own (keys either side of each report sun, to
measure the interpolation); what a day with the sun costs is measured on the planned day,
baked as ``animate`` bakes it (:mod:`povsky.report.day`).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from povsky.bake.bakedir import Bake
from povsky.bake.baker import ensure_images
from povsky.bake.context import locked, prepare
from povsky.bake.direct import direct_sky_light
from povsky.bake.sun import FRAMES_PER_PROCESS, SUN_MODEL
from povsky.compose.exactsky import ExactSkyLayer
from povsky.daylight.frames import compass_to_math
from povsky.daylight.photometry import beam_colour
from povsky.daylight.sunpath import interpolation_weights
from povsky.metrics import compare
from povsky.pov.lights import Light, sun_light
from povsky.pov.runner import JobRunner
from povsky.report.common import RenderSet, aggregate, composite, metrics_of, quality_options
from povsky.report.options import Log, ReportOptions

__all__ = ["SUN_SOURCES", "analyse_sun", "key_suns", "lit_suns", "noise_cases",
           "render_sun", "sun_info", "sun_row", "sun_skies"]

#: Error sources with the sun (JSON key prefixes), in column order.
SUN_SOURCES = ("sun_linearity", "sun_interp", "sun_sky_fit", "sun_sky_fit_sky_only",
               "sun_total", "sun_total_exact_sky", "sun_same_quality")
#: Where the bounced light is rendered around a report sun: the two keys and the sun itself.
_PLACES = ("before", "after", "at")


def lit_suns(options: ReportOptions) -> list[int]:
    """Indices of the report suns that have a beam (above the horizon)."""
    return [i for i, (_az, el) in enumerate(options.suns) if float(beam_colour(el, 1.0)) > 0]


def sun_skies(options: ReportOptions) -> list[tuple[str, float]]:
    """The report's skies with a beam (b > 0)."""
    return [(name, b) for name, b in options.skies if b > 0.0]


def key_suns(sun: tuple[float, float], spacing: float
             ) -> tuple[tuple[float, float], tuple[float, float]]:
    """The two keys ``spacing / 2`` of arc before and after ``sun`` (azimuth, elevation) on
    its elevation circle: azimuth ``-+ spacing / (2 cos el)``, at most 90 deg."""
    az, el = sun
    c = math.cos(math.radians(el))
    half = spacing / 2.0
    d = 90.0 if c * 90.0 <= half else half / c
    return ((az - d) % 360.0, el), ((az + d) % 360.0, el)


SunKey = tuple  # ("D", i) | ("T" | "B", i, place) | ("exact" | "poly:N", i, b)


def _lights(options: ReportOptions, bake_options, exact_only: bool) -> dict[SunKey, Light]:
    lights: dict[SunKey, Light] = {}
    for i in lit_suns(options):
        sun = options.suns[i]
        where = f"sun {sun[0]:g},{sun[1]:g}"
        if not exact_only:
            lights[("D", i)] = sun_light(compass_to_math(*sun), kind="sun")
            for place, (az, el) in zip(_PLACES, (*key_suns(sun, options.sun_key_spacing), sun),
                                       strict=True):
                v = compass_to_math(az, el)
                lights[("T", i, place)] = sun_light(v, kind="sun-total")
                lights[("B", i, place)] = sun_light(v, kind="sun-bare")
        for sky_name, b in sun_skies(options):
            kinds = ["exact"] + ([] if exact_only else [f"poly:{n}" for n in options.orders])
            for kind in kinds:
                light = direct_sky_light(bake_options, "clear" if kind == "exact" else kind,
                                         sun, b, with_sun=True)
                lights[(kind, i, b)] = dataclasses.replace(
                    light, label=f"{kind} {sky_name} + beam, {where}")
    return lights


def render_sun(scene: Path, options: ReportOptions, out: Path, quality: str,
               renders: RenderSet, exact_only: bool, runner: JobRunner | None,
               log: Log) -> None:
    """Render (or reuse) the sun's images of one quality into ``renders``; ``exact_only``:
    only the ground truth (direct exact sky + sun)."""
    bake_options = quality_options(options, out, quality, max(options.orders))
    lights = _lights(options, bake_options, exact_only)
    if not lights:
        return
    items = list(lights.items())
    bare = [(k, v) for k, v in items if not v.radiosity]
    rest = [(k, v) for k, v in items if v.radiosity]
    what = "sun ground truth" if exact_only else "sun renders"
    log(f"{what} at {quality}: {len(items)} images ({len(lit_suns(options))} lit suns x "
        f"{len(sun_skies(options))} skies with a beam"
        f"{'' if exact_only else '; direct sun, bounced-light keys, poly:N + sun'})")
    ctx = prepare(scene, bake_options)
    with locked(ctx.directory):
        for group, label, per_process in ((bare, "radiosity off", FRAMES_PER_PROCESS),
                                          (rest, "radiosity on", 1)):
            if not group:
                continue
            records, timings = ensure_images(ctx, [v for _, v in group], runner,
                                             what=f"{what} ({quality}, {label})",
                                             frames_per_process=per_process)
            renders.add(ctx.directory, [k for k, _ in group], records, timings,
                        f"{what}, {label}", len({r["key"] for r in records}))
            log(f"{what} at {quality}, {label}: {timings['rendered']} rendered, "
                f"{timings['reused']} reused, {timings['wall_seconds']:.1f} s")


def _case_head(options: ReportOptions, quality: str, i: int, sky_name: str, b: float) -> dict:
    az, el = options.suns[i]
    return {"quality": quality, "sun": i, "azimuth": az, "elevation": el, "sky": sky_name,
            "b": b}


def noise_cases(options: ReportOptions, quality: str, renders: dict[str, RenderSet],
                best: str) -> list[dict]:
    """``sun_noise``: direct exact sky + sun at ``quality`` vs at ``best``, per lit case."""
    cases = []
    for i in lit_suns(options):
        for sky_name, b in sun_skies(options):
            key = ("exact", i, b)
            cases.append(_case_head(options, quality, i, sky_name, b)
                         | metrics_of("sun_noise", compare(renders[quality].image(key),
                                                           renders[best].image(key))))
    return cases


def analyse_sun(options: ReportOptions, quality: str, order: int, bake_: Bake,
                basis: np.ndarray, renders: dict[str, RenderSet], best: str,
                sky_cases: list[dict]) -> list[dict]:
    """The sun's cases of one bake (order, quality): every lit sun x sky with a beam."""
    here, truth = renders[quality], renders[best]
    cases = []
    for i in lit_suns(options):
        sun = options.suns[i]
        s = compass_to_math(*sun)[None]
        keys = key_suns(sun, options.sun_key_spacing)
        w, dist = interpolation_weights(np.array([compass_to_math(*k) for k in keys]), s)
        direct = here.image(("D", i))
        bounce = {p: here.image(("T", i, p)) - here.image(("B", i, p)) for p in _PLACES}
        interp = w[0, 0] * bounce["before"] + w[0, 1] * bounce["after"]
        for sky_name, b in sun_skies(options):
            c = float(beam_colour(sun[1], b))
            sky = composite(bake_, basis, bake_.weights(s, b, lamps_gain=0.0))
            at_sun = sky + c * (direct + bounce["at"])
            comp = sky + c * (direct + interp)
            poly = here.image((f"poly:{order}", i, b))
            exact = here.image(("exact", i, b))
            gt = truth.image(("exact", i, b))
            sky_case = next(x for x in sky_cases if x["sun"] == i and x["b"] == b)
            case = _case_head(options, quality, i, sky_name, b) | {
                "order": order, "beam_colour": c,
                "key_azimuths": [keys[0][0], keys[1][0]],
                "key_weights": [float(w[0, 0]), float(w[0, 1])],
                "key_path_distance_deg": float(dist[0])}
            case |= metrics_of("sun_linearity", compare(at_sun, poly))
            case |= metrics_of("sun_interp", compare(gt + c * (interp - bounce["at"]), gt))
            case |= metrics_of("sun_sky_fit", compare(poly, exact))
            case |= {k.replace("sky_fit_", "sun_sky_fit_sky_only_", 1): v
                     for k, v in sky_case.items() if k.startswith("sky_fit_")}
            case |= metrics_of("sun_total", compare(comp, gt))
            # ... and with the exact sky where the camera sees it (the bake's escape pass)
            seen = ExactSkyLayer.make(bake_, s, np.array([b]), True)
            fixed = comp if seen is None or (d := seen.image(0)) is None else \
                comp + d.reshape(comp.shape)
            case |= metrics_of("sun_total_exact_sky", compare(fixed, gt))
            case |= metrics_of("sun_same_quality", compare(comp, exact))
            cases.append(case)
    return cases


def sun_row(options: ReportOptions, cases: list[dict], noise: list[dict],
            renders: RenderSet) -> dict:
    """The sun's part of one order x quality row: mean errors and the report's own sun
    renders' seconds (the day's cost is the planned day's, :mod:`povsky.report.day`)."""
    row = aggregate(cases, SUN_SOURCES) | aggregate(noise, ("sun_noise",))
    for sky_name, _b in sun_skies(options):
        sub = aggregate([x for x in cases if x["sky"] == sky_name],
                        ("sun_total", "sun_sky_fit", "sun_linearity", "sun_interp"))
        row |= {f"{sky_name}_{k}": v for k, v in sub.items()
                if k.endswith(("_rel_rms", "_rel_rms_max", "_psnr_db"))}
    if not cases:
        return row | {"sun_cases": 0}
    records = renders.unique_records(exclude=("exact",) + tuple(
        f"poly:{n}" for n in options.orders))
    return row | {
        "sun_cases": len(cases),
        "sun_renders": len(records),
        "sun_render_seconds": float(sum(r["seconds"] for r in records)),
        "sun_direct_seconds_per_frame": renders.seconds("D"),
        "sun_key_seconds": renders.seconds("T") + renders.seconds("B"),
        "sun_exact_direct_seconds": renders.seconds("exact"),
    }


def sun_info(options: ReportOptions) -> dict:
    """The report's ``sun`` section: what the sun's rows measure."""
    keys = []
    for i in lit_suns(options):
        before, after = key_suns(options.suns[i], options.sun_key_spacing)
        keys.append({"sun": i, "azimuth": options.suns[i][0], "elevation": options.suns[i][1],
                     "keys": [{"azimuth": a, "elevation": e} for a, e in (before, after)]})
    return {"model": SUN_MODEL, "key_spacing_deg": options.sun_key_spacing,
            "lit_suns": lit_suns(options),
            "skies": [{"sky": n, "b": b} for n, b in sun_skies(options)],
            "keys": keys}
