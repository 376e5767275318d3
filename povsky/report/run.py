"""``povsky report``: how far a composite is from the truth, why, and what it costs.

For every sky order N and quality preset q the report bakes the scene (reusing finished
images), composes a set of suns under three skies -- the CIE clear sky of eq. (9) (``b = 1``),
a partly cloudy mix (``b = 0.5`` by default, section 4.4) and the overcast sky of eq. (8)
(``b = 0``) -- and compares the composites with direct POV-Ray renders.  The error is split
into its three sources (section names are the JSON key prefixes):

``linearity``
    composite (order N, quality q) vs a direct render of the *same* polynomial sky
    (``poly:N``, quality q): what the weighted sum of images loses against rendering the
    summed light (eqs. 1-4; half-float storage, radiosity decisions).
``sky_fit``
    direct ``poly:N`` render vs direct exact-sky render, both at quality q: the polynomial
    approximation of the indicatrix L3 (eq. 11 and its higher-order analogues).
``noise``
    direct exact render at quality q vs at the best quality of the run: render noise of the
    preset (a lower bound: the best preset is noisy too; 0 at the best quality itself).
``total``
    composite (N, q) vs the direct exact render at the best quality.
``same_quality``
    composite (N, q) vs the direct exact render at quality q (linearity + sky fit).

and separately ``overcast_fit``: the paper's v0 fit of the overcast sky inside the steerable
basis (section 4.4; :func:`povsky.sky.steering.overcast_fit`) against the exact extra overcast
image, from the same basis images, at ``b = 0`` and the partly cloudy ``b``.

With ``options.sun`` (the default) the report also measures the composite **with the sun**
(sky + direct sun + bounced light interpolated between key suns) at every report sun above
the horizon under every sky with a beam (b > 0), against direct renders of the sky + sun:
``sun_linearity``, ``sun_interp``, ``sun_sky_fit`` (and ``sun_sky_fit_sky_only``, the sky-only
sky fit of the same cases), ``sun_noise``, ``sun_total`` (:mod:`povsky.report.sun`).  Without
it (``--no-sun``) the report is the sky-only one, key for key.

With the sun the report's time and its figure ``error_vs_time.png`` are the **planned day**
(:mod:`povsky.report.day`): for every order x quality a clear day planned, baked and composed
as ``povsky animate`` does by default (its sky images, bounced-light keys, batching, sun pass,
exact seen sky, colour), measured in seconds and against direct renders of the exact sky + sun
of a sample of its frames (``report["day"]``, ``day.csv``).  The sky-only sweep's error vs time
is then ``error_vs_time_sky.png``.

Every comparison gives the metrics of :func:`povsky.metrics.compare` (``rel_rms``,
``psnr_db``, ``max_abs``, ``share_over_1pct``, ``share_over_5pct``); JSON keys are
``<source>_<metric>``.  Infinite values (PSNR of identical images) are written as ``null``.

Bake directory layout: one bake directory per quality, ``<out>/bakes/<quality>/``.  Images are
keyed by their light definition (``povsky.bake.baker``), so one directory holds the basis images of
every order, the overcast image (identical for every order, rendered once) and every direct
render at that quality, and re-running renders nothing new.  ``manifest.json`` describes one
bake, so the report bakes the orders one after the other, loads each bake right after baking
it, and keeps a copy ``manifest-o<N>.json`` per order; ``manifest.json`` itself is left at
the last order baked (``povsky bake SCENE --order N --quality q --size WxH --out
<out>/bakes/q`` rewrites it for order N without rendering anything).

Timings: a bake costs the **sum of its images' render seconds** (``seconds`` in each image
record: one single-threaded povray process per image, several in parallel), which is the
same on a re-run that reuses everything; the wall time of this run's bake call is reported
too (``bake_wall_seconds``).  A direct render costs its record's render seconds (the mean
over the exact-sky renders at that quality, rendered under the same parallelism as the basis
images).  Composing is timed here: image weights plus ``weights @ basis`` for a day of
``frames`` suns from the loaded basis (best of three).  The end-to-end day ratio is
``(bake + basis load + frames x compose) / (frames x direct render)``: below 1 the bake wins;
``day_speedup`` is its inverse.  These are the sky-only composites' times; the planned day's
are measured wall seconds (:mod:`povsky.report.day`).
"""

from __future__ import annotations

import dataclasses
import math
import shutil
import time
from pathlib import Path

import numpy as np

from povsky import atomic
from povsky.bake.bakedir import Bake, load_bake
from povsky.bake.baker import ensure_images
from povsky.bake.context import BakeOptions, locked, prepare
from povsky.bake.direct import direct_sky_light
from povsky.bake.execute import bake
from povsky.compose.compositor import compose_chunks
from povsky.daylight.frames import compass_to_math
from povsky.errors import PovskyError
from povsky.metrics import compare
from povsky.pov.lights import Light
from povsky.pov.runner import JobRunner
from povsky.report.common import (
    RenderSet,
    aggregate,
    composite,
    json_ready,
    machine_info,
    mean_finite,
    metrics_of,
    now_text,
    quality_options,
    step_log,
    write_csv,
)
from povsky.report.day import day_plot_rows, measure_bake_day, measure_day
from povsky.report.figures import error_vs_time_plot, side_by_side
from povsky.report.markdown import format_report_md
from povsky.report.options import (
    COMPOSITE_SOURCES,
    Log,
    ReportOptions,
    day_suns,
    default_report_dir,
)
from povsky.report.stability import scene_stability
from povsky.report.sun import analyse_sun, render_sun, sun_info, sun_row
from povsky.report.sun import noise_cases as sun_noise_cases
from povsky.sky.weights import image_weights

__all__ = ["bake_report_dir", "run_bake_report", "run_report"]


DirectKey = tuple[str, int, float]  # ("exact" | "poly:N", sun index, b)


def _direct_lights(options: ReportOptions, bake_options: BakeOptions, exact_only: bool
                   ) -> dict[DirectKey, Light]:
    """Every direct light of one quality, keyed ``(kind, sun index, b)``.

    ``poly:N`` at ``b = 0`` is the overcast sky alone, the same light (and so the same image)
    as the exact overcast render.
    """
    lights: dict[DirectKey, Light] = {}
    for i, sun in enumerate(options.suns):
        for sky_name, b in options.skies:
            kind = "overcast" if b == 0.0 else "clear"
            light = direct_sky_light(bake_options, kind, sun, b)
            lights[("exact", i, b)] = dataclasses.replace(
                light, label=f"exact {sky_name} sun {sun[0]:g},{sun[1]:g}")
            if exact_only:
                continue
            for n in options.orders:
                if b == 0.0:
                    lights[(f"poly:{n}", i, b)] = lights[("exact", i, b)]
                    continue
                light = direct_sky_light(bake_options, f"poly:{n}", sun, b)
                lights[(f"poly:{n}", i, b)] = dataclasses.replace(
                    light, label=f"poly:{n} {sky_name} sun {sun[0]:g},{sun[1]:g}")
    return lights


def _render_directs(scene: Path, options: ReportOptions, out: Path, quality: str,
                    directs: RenderSet, exact_only: bool, runner: JobRunner | None,
                    log: Log) -> None:
    bake_options = quality_options(options, out, quality, max(options.orders))
    lights = _direct_lights(options, bake_options, exact_only)
    unique = list({id(v): v for v in lights.values()}.values())
    what = "ground truth" if exact_only else "direct renders"
    log(f"{what} at {quality}: {len(unique)} renders "
        f"({len(options.suns)} suns x clear/partly b={options.partly_cloudy:g}/overcast"
        f"{'' if exact_only else ', exact and poly:N'})")
    ctx = prepare(scene, bake_options)
    with locked(ctx.directory):
        records, timings = ensure_images(ctx, unique, runner, what=f"{what} ({quality})")
    by_id = {id(light): rec for light, rec in zip(unique, records, strict=True)}
    directs.add(ctx.directory, list(lights), [by_id[id(v)] for v in lights.values()], timings,
                what, len(unique))
    log(f"{what} at {quality}: {timings['rendered']} rendered, {timings['reused']} reused, "
        f"{timings['wall_seconds']:.1f} s")



def _time_compose(bake_: Bake, basis: np.ndarray, frames: int, repeats: int = 3) -> float:
    """Seconds per frame: weights + ``weights @ basis`` for a day of ``frames``.

    The best of ``repeats`` timed runs after one untimed warm-up (BLAS start-up, page faults).
    """
    suns = day_suns(frames)
    best = math.inf
    for _first, _block in compose_chunks(basis, bake_.weights(suns[:1], 1.0, lamps_gain=0.0)):
        pass
    for _ in range(repeats):
        start = time.perf_counter()
        w = bake_.weights(suns, 1.0, lamps_gain=0.0)
        for _first, _block in compose_chunks(basis, w):
            pass
        best = min(best, time.perf_counter() - start)
    return best / frames



def _analyse(options: ReportOptions, quality: str, order: int, bake_: Bake,
             directs: dict[str, RenderSet], best: str) -> tuple[list[dict], list[dict], dict]:
    """Cases (composite errors) and overcast-fit cases of one bake, and the worst clear sun."""
    basis = bake_.load_basis()
    here, truth = directs[quality], directs[best]
    cases: list[dict] = []
    for i, sun in enumerate(options.suns):
        s = compass_to_math(*sun)[None]
        for sky_name, b in options.skies:
            comp = composite(bake_, basis, bake_.weights(s, b, lamps_gain=0.0))
            poly = here.image((f"poly:{order}", i, b))
            exact = here.image(("exact", i, b))
            case = {"quality": quality, "order": order, "sun": i, "azimuth": sun[0],
                    "elevation": sun[1], "sky": sky_name, "b": b}
            case |= metrics_of("linearity", compare(comp, poly))
            case |= metrics_of("sky_fit", compare(poly, exact))
            case |= metrics_of("total", compare(comp, truth.image(("exact", i, b))))
            case |= metrics_of("same_quality", compare(comp, exact))
            cases.append(case)
    # the paper's v0: the overcast sky fitted inside the steerable basis (no overcast column)
    spec_v0 = dataclasses.replace(bake_.spec, overcast_image=False)
    keep = [k for k, kind in enumerate(bake_.kinds) if kind != "overcast"]
    basis_v0 = np.ascontiguousarray(basis[keep])
    fit_cases: list[dict] = []
    for i, sun in enumerate(options.suns):
        s = compass_to_math(*sun)[None]
        for sky_name, b in options.skies:
            if b == 1.0:
                continue
            comp = composite(bake_, basis, bake_.weights(s, b, lamps_gain=0.0))
            comp_v0 = composite(bake_, basis_v0, image_weights(spec_v0, s, b, lamps_gain=0.0))
            exact = here.image(("exact", i, b))
            case = {"quality": quality, "order": order, "sun": i, "azimuth": sun[0],
                    "elevation": sun[1], "sky": sky_name, "b": b}
            case |= metrics_of("overcast_fit", compare(comp_v0, comp))
            case |= metrics_of("overcast_fit_vs_direct", compare(comp_v0, exact))
            case |= metrics_of("overcast_image_vs_direct", compare(comp, exact))
            fit_cases.append(case)
    clear = [c for c in cases if c["sky"] == "clear"]
    worst = max(clear, key=lambda c: c["total_rel_rms"])
    return cases, fit_cases, {"worst_clear_sun": worst["sun"],
                              "overcast_fit_sky_rel_rms": spec_v0.overcast_relative_rms}


def _side_by_side(options: ReportOptions, out: Path, bake_: Bake, order: int, sun_index: int,
                  truth: RenderSet, scene: Path) -> Path:
    sun = options.suns[sun_index]
    s = compass_to_math(*sun)[None]
    comp = composite(bake_, bake_.load_basis(), bake_.weights(s, 1.0, lamps_gain=0.0))
    direct = truth.image(("exact", sun_index, 1.0))
    path = out / f"side_by_side_o{order}.png"
    side_by_side(direct, comp, path,
                 f"{scene.name}: order {order}, {options.best_quality}, clear sky, sun "
                 f"az {sun[0]:g} el {sun[1]:g} (worst of the suns)")
    return path


# --------------------------------------------------------------------------------------------
# the report
# --------------------------------------------------------------------------------------------


def run_report(scene: Path, options: ReportOptions, runner: JobRunner | None = None,
               log: Log | None = None) -> dict:
    """Run ``povsky report`` on ``scene`` and write its files; return the report (JSON-ready).

    Writes into ``options.out`` (default ``SCENE.report/``): ``report.md``, ``report.json``,
    ``report.csv`` (one row per order x quality), ``cases.csv`` (one row per comparison),
    ``error_vs_time.png``, ``side_by_side_o<N>.png``; bakes and direct renders live in
    ``bakes/<quality>/``.  Every finished render is reused on a re-run.
    """
    scene = Path(scene)
    if not scene.is_file():
        raise PovskyError(f"{scene}: no such scene file")
    out = Path(options.out or default_report_dir(scene)).absolute()
    log = log or step_log(options.base.quiet)
    start = time.perf_counter()
    best = options.best_quality
    size = options.base.size
    log(f"{scene} at {size[0]}x{size[1]}: orders {','.join(map(str, options.orders))}, "
        f"qualities {','.join(options.qualities)} (ground truth: {best}), "
        f"{len(options.suns)} suns; writing {out}")

    directs = {q: RenderSet("direct render") for q in options.qualities}
    _render_directs(scene, options, out, best, directs[best], True, runner, log)
    suns = {q: RenderSet("sun render") for q in options.qualities}
    if options.sun:
        render_sun(scene, options, out, best, suns[best], True, runner, log)

    rows: list[dict] = []
    cases: list[dict] = []
    fit_cases: list[dict] = []
    noise_cases: list[dict] = []
    sun_cases: list[dict] = []
    sun_noise: list[dict] = []
    stability_rows: list[dict] = []
    bakes_info: list[dict] = []
    figures: dict[str, str] = {}
    for quality in options.qualities:
        _render_directs(scene, options, out, quality, directs[quality], False, runner, log)
        for i, sun in enumerate(options.suns):
            for sky_name, b in options.skies:
                key = ("exact", i, b)
                noise_cases.append({"quality": quality, "sun": i, "azimuth": sun[0],
                                    "elevation": sun[1], "sky": sky_name, "b": b}
                                   | metrics_of("noise", compare(directs[quality].image(key),
                                                               directs[best].image(key))))
        q_noise = [c for c in noise_cases if c["quality"] == quality]
        if options.sun:
            render_sun(scene, options, out, quality, suns[quality], False, runner, log)
            sun_noise += sun_noise_cases(options, quality, suns, best)
        direct_seconds = directs[quality].seconds("exact")
        for order in options.orders:
            bake_options = quality_options(options, out, quality, order)
            log(f"bake {quality} order {order}: {(order + 1) ** 2} sky images + overcast")
            result = bake(scene, bake_options, runner)
            log(result.summary())
            atomic.atomic_write(result.directory / f"manifest-o{order}.json",
                                lambda tmp, d=result.directory: shutil.copyfile(
                                    d / "manifest.json", tmp))
            t0 = time.perf_counter()
            bake_ = load_bake(result.directory)
            load_seconds = time.perf_counter() - t0
            images = result.manifest["images"]
            bake_seconds = float(sum(im["seconds"] for im in images))
            log(f"compare {quality} order {order}: "
                f"{len(options.suns) * len(options.skies)} composites")
            c, f, extra = _analyse(options, quality, order, bake_, directs, best)
            cases += c
            fit_cases += f
            per_frame = _time_compose(bake_, bake_.load_basis(), options.frames)
            day_povsky = bake_seconds + load_seconds + options.frames * per_frame
            day_direct = options.frames * direct_seconds
            row = {"order": order, "quality": quality, "images": len(images),
                   "directions": bake_options.direction_set,
                   "bake_render_seconds": bake_seconds,
                   "bake_wall_seconds": float(result.timings["wall_seconds"]),
                   "bake_rendered": result.timings["rendered"],
                   "bake_reused": result.timings["reused"],
                   "basis_load_seconds": load_seconds,
                   "compose_seconds_per_frame": per_frame,
                   "direct_seconds": direct_seconds,
                   "day_frames": options.frames,
                   "day_povsky_seconds": day_povsky,
                   "day_direct_seconds": day_direct,
                   "day_time_ratio": day_povsky / day_direct if day_direct > 0 else None,
                   "day_speedup": day_direct / day_povsky if day_povsky > 0 else None,
                   "cases": len(c)}
            row |= aggregate(c, COMPOSITE_SOURCES)
            row |= aggregate(q_noise, ("noise",))
            for sky_name, _b in options.skies:
                sub = aggregate([x for x in c if x["sky"] == sky_name], ("total", "sky_fit",
                                                                          "linearity"))
                row |= {f"{sky_name}_{k}": v for k, v in sub.items()
                        if k.endswith(("_rel_rms", "_rel_rms_max", "_psnr_db"))}
            row |= aggregate(f, ("overcast_fit", "overcast_fit_vs_direct",
                                  "overcast_image_vs_direct"))
            for sky_name, _b in options.skies[1:]:
                sub = [x for x in f if x["sky"] == sky_name]
                row[f"overcast_fit_{sky_name}_rel_rms"] = mean_finite(
                    [x["overcast_fit_rel_rms"] for x in sub])
                row[f"overcast_fit_vs_direct_{sky_name}_rel_rms"] = mean_finite(
                    [x["overcast_fit_vs_direct_rel_rms"] for x in sub])
                row[f"overcast_image_vs_direct_{sky_name}_rel_rms"] = mean_finite(
                    [x["overcast_image_vs_direct_rel_rms"] for x in sub])
            row["overcast_fit_sky_rel_rms"] = extra["overcast_fit_sky_rel_rms"]
            if options.sun:
                sc = analyse_sun(options, quality, order, bake_, bake_.load_basis(), suns, best,
                                 c)
                sun_cases += sc
                row |= sun_row(options, sc, [x for x in sun_noise if x["quality"] == quality],
                               suns[quality])
            rows.append(row)
            stab = scene_stability(bake_)
            stability_rows.append({"quality": quality, "order": order} | stab)
            bakes_info.append({"quality": quality, "order": order,
                               "directory": str(result.directory),
                               "manifest": f"manifest-o{order}.json",
                               "rendered": result.timings["rendered"],
                               "reused": result.timings["reused"],
                               "wall_seconds": float(result.timings["wall_seconds"])})
            log(f"{quality} order {order}: linearity {row['linearity_rel_rms']:.2e}, sky fit "
                f"{row['sky_fit_rel_rms']:.2e}, total {row['total_rel_rms']:.2e}; "
                f"{per_frame * 1e3:.2f} ms/frame; day speed-up {row['day_speedup']:.3g}x")
            if options.sun and row.get("sun_cases"):
                log(f"{quality} order {order} with the sun: linearity "
                    f"{row['sun_linearity_rel_rms']:.2e}, bounced-light interpolation "
                    f"{row['sun_interp_rel_rms']:.2e}, sky fit {row['sun_sky_fit_rel_rms']:.2e} "
                    f"(sky only {row['sun_sky_fit_sky_only_rel_rms']:.2e}), total "
                    f"{row['sun_total_rel_rms']:.2e}, with the exact sky seen "
                    f"{row['sun_total_exact_sky_rel_rms']:.2e}")
            if quality == best:
                path = _side_by_side(options, out, bake_, order, extra["worst_clear_sun"],
                                     directs[best], scene)
                figures[f"side_by_side_o{order}"] = path.name
            del bake_

    plot_rows = [{"label": f"N={r['order']} {r['quality']}", "order": r["order"],
                  "quality": r["quality"], "seconds": r["day_povsky_seconds"],
                  "error": r["total_rel_rms"], "kind": "composite"} for r in rows]
    for quality in options.qualities:
        r = next(x for x in rows if x["quality"] == quality)
        plot_rows.append({"label": f"direct {quality}", "order": None, "quality": quality,
                          "seconds": r["day_direct_seconds"], "error": r["noise_rel_rms"] or 0.0,
                          "kind": "direct"})
    day = None
    sky_png = "error_vs_time_sky.png" if options.sun else "error_vs_time.png"
    error_vs_time_plot(plot_rows, out / sky_png,
                       f"{scene.name} {size[0]}x{size[1]}: sky only, a {options.frames}-frame "
                       "day", error_label=f"total relative RMS error (vs direct {best})")
    figures["error_vs_time_sky" if options.sun else "error_vs_time"] = sky_png
    if options.sun:
        day = measure_day(scene, options, out, runner, log)
        day["plot"] = day_plot_rows(day, best)
        place = day["request"]["place"] or f"{day['request']['lat']:g}, {day['request']['lon']:g}"
        error_vs_time_plot(day["plot"], out / "error_vs_time.png",
                           f"{scene.name} {size[0]}x{size[1]}: the planned day, "
                           f"{day['frames']} frames, {place} {day['request']['date']}",
                           error_label=f"relative RMS error vs direct {best} (exact sky + sun)",
                           default_label="default (animate)")
        figures["error_vs_time"] = "error_vs_time.png"

    renders = {q: directs[q].steps for q in options.qualities}
    rendered_total = (sum(s["rendered"] for q in renders for s in renders[q])
                      + sum(b["rendered"] for b in bakes_info))
    sun_renders = {q: suns[q].steps for q in options.qualities}
    if options.sun:
        rendered_total += sum(s["rendered"] for q in sun_renders for s in sun_renders[q])
    report = {
        "format": 1,
        "date": now_text(),
        "machine": machine_info(options.base.jobs),
        "scene": str(scene.resolve()),
        "out": str(out),
        "size": list(size),
        "orders": list(options.orders),
        "qualities": list(options.qualities),
        "best_quality": best,
        "suns": [{"azimuth": a, "elevation": e} for a, e in options.suns],
        "skies": [{"sky": n, "b": b} for n, b in options.skies],
        "partly_cloudy_b": options.partly_cloudy,
        "day_frames": options.frames,
        "sky_model": options.base.sky,
        "fit": options.base.fit,
        "bake_layout": "one bake directory per quality: images keyed by light, shared by "
                       "every order and the direct renders; manifest-o<N>.json per order",
        "rows": rows,
        "cases": cases,
        "noise_cases": noise_cases,
        "overcast_fit_cases": fit_cases,
        "scene_stability": stability_rows,
        "renders": {"direct": renders, "bakes": bakes_info, "rendered_total": rendered_total},
        "figures": figures,
        "wall_seconds": time.perf_counter() - start,
    }
    if options.sun:
        report["sun"] = sun_info(options)
        report["sun_cases"] = sun_cases
        report["sun_noise_cases"] = sun_noise
        report["renders"]["sun"] = sun_renders
        report["day"] = day
        report["renders"]["day"] = day["rendered_now"]
        rendered_total += day["rendered_now"]
        report["renders"]["rendered_total"] = rendered_total
    report = json_ready(report)
    atomic.write_json(out / "report.json", report)
    write_csv(out / "report.csv", report["rows"])
    write_csv(out / "cases.csv", report["cases"] + report["noise_cases"]
               + report["overcast_fit_cases"] + report.get("sun_cases", [])
               + report.get("sun_noise_cases", []))
    if day is not None:
        write_csv(out / "day.csv", report["day"]["cases"])
    atomic.write_text(out / "report.md", format_report_md(report))
    log(f"wrote {out / 'report.md'} ({rendered_total} images rendered, "
        f"{report['wall_seconds']:.1f} s)")
    return report


# --------------------------------------------------------------------------------------------
# the report of a bake directory


def bake_report_dir(bake_dir: Path) -> Path:
    """``BAKE.report/`` beside the bake directory (``interior.povsky.report``)."""
    bake_dir = Path(bake_dir)
    return bake_dir.with_name(bake_dir.name + ".report")


def run_bake_report(bake, scene: Path, options: ReportOptions, bake_options: BakeOptions,
                    served: dict | None, sky_colour: str, runner: JobRunner | None = None,
                    log: Log | None = None, *, timeline=None, skies=None,
                    sky: dict | None = None) -> dict:
    """``povsky report BAKE``: the report's day composed from what the bake directory stores
    (``bake``, its frame source serving the day; ``served``: the timings of what was
    rendered into it first, None when it served the day as it was) against direct renders
    of its ``scene`` at its own settings (:func:`povsky.report.day.measure_bake_day`).
    Writes ``report.json``, ``report.md`` and ``day.csv`` into ``options.out`` (default
    :func:`bake_report_dir`); returns the report (JSON-ready).  ``timeline``, ``skies``,
    ``sky``: the request's day, each frame's own sky and the sky as given (cloudiness,
    ``sky_model``, ``weather``; :func:`povsky.report.day.measure_bake_day`)."""
    out = Path(options.out or bake_report_dir(bake.path)).absolute()
    log = log or step_log(options.base.quiet)
    start = time.perf_counter()
    day = measure_bake_day(bake, scene, options, bake_options, out, runner, log, sky_colour,
                           timeline, skies, sky)
    served_now = 0 if served is None else int(served.get("rendered", 0) or 0) + int(
        (served.get("sun") or {}).get("rendered", 0) or 0)
    report = json_ready({
        "format": 1, "kind": "bake", "date": now_text(),
        "machine": machine_info(options.base.jobs), "bake": str(Path(bake.path).resolve()),
        "scene": str(Path(scene).resolve()), "out": str(out),
        "size": [int(bake.width), int(bake.height)], "day": day, "served": served,
        "renders": {"bake": served_now, "direct": day["rendered_now"],
                    "rendered_total": served_now + day["rendered_now"]},
        "wall_seconds": time.perf_counter() - start})
    atomic.write_json(out / "report.json", report)
    write_csv(out / "day.csv", report["day"]["cases"])
    atomic.write_text(out / "report.md", _bake_report_md(report))
    log(f"wrote {out / 'report.md'} ({report['renders']['rendered_total']} images rendered, "
        f"{report['wall_seconds']:.1f} s)")
    return report


def _bake_report_md(report: dict) -> str:
    """The bake's report as Markdown: the day, its error per checked frame, the times."""
    day = report["day"]
    r = day["request"]
    place = r.get("place") or f"{r['lat']:g}, {r['lon']:g}"
    lines = [f"# povsky report: {report['bake']}", "",
             f"The day of {r['date']} at {place}: {day['frames']} frames composed from the "
             f"bake's stored images ({day['basis']}) as `povsky animate` composes them, "
             f"{len(day['checked'])} of them against direct renders of the same sky + sun "
             f"at the bake's settings ({report['size'][0]}x{report['size'][1]}).", "",
             f"- sky: {day.get('sky', 'the exact sky')}",
             f"- relative RMS error: mean {_num(day['rel_rms'])}, max {_num(day['rel_rms_max'])}",
             f"- composing the day: {day['compose_seconds']:.2f} s "
             f"({day['compose_seconds_per_frame'] * 1e3:.2f} ms per frame)",
             f"- direct renders of the checked frames: {day['direct']['wall_seconds']:.1f} s",
             f"- rendered into the bake first: {report['renders']['bake']} images", "",
             "| frame | time | azimuth | elevation | rel. RMS | PSNR dB |",
             "|---:|---|---:|---:|---:|---:|"]
    for c in day["cases"]:
        lines.append(f"| {c['frame']} | {c['time']} | {c['azimuth']:.1f} | "
                     f"{c['elevation']:.1f} | {_num(c['day_rel_rms'])} | "
                     f"{_num(c['day_psnr_db'])} |")
    return "\n".join(lines) + "\n"


def _num(value) -> str:
    return "-" if value is None else f"{float(value):.3g}"
