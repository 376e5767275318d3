"""The ``povsky`` command line: a thin layer over the library (tests call the library)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import click
import numpy as np

from povsky import __version__
from povsky.cli.options import (
    _DAY_KEYS,
    DEFAULT_SCENE,
    FINITE,
    MAX_ORDER,
    _check,
    _check_sky,
    _Command,
    _day_kwargs,
    _exposure,
    _fail_cleanly,
    _Finite,
    _folders,
    _given,
    _Group,
    _output_dir_for,
    _parse_sun,
    _plan_kwargs,
    _split_bake_kwargs,
    _timeline,
    bake_options,
    compose_options,
    day_options,
    farm,
    farm_options,
    keep_dome_option,
    make_bake_options,
    plan_options,
)
from povsky.errors import PovskyError


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="povsky")
def main():
    """povsky: re-render a POV-Ray scene for any sun and sky from a few basis images."""
    from povsky import signals

    # SIGTERM (timeout, systemd, CI) and SIGHUP stop povsky as Ctrl-C does; undone on exit
    # (for callers that run the command line in-process, e.g. tests)
    click.get_current_context().call_on_close(signals.install())


main.command_class = _Command  # every command's option errors are one line


@main.command()
@click.option("--order", type=click.IntRange(0, MAX_ORDER), default=2, show_default=True)
@click.option("--directions", default=None, help="paper (order 2) or optimal (orders 1-6).")
@click.option("--fit", default="angle", show_default=True,
              type=click.Choice(["angle", "solid-angle"]))
@click.option("--sky-model", "sky_model", default="cie:12", show_default=True)
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@_fail_cleanly
def basis(order, directions, fit, sky_model, as_json):
    """Diagnostics of a steerable basis: polynomial, conditioning, noise gain, residual."""
    from povsky.sky.diagnostics import basis_report, format_basis_report

    _check_sky(directions, sky_model)
    report = basis_report(order, directions or ("paper" if order == 2 else "optimal"), fit,
                          sky=sky_model)
    click.echo(json.dumps(report, indent=2) if as_json else format_basis_report(report))


@main.command()
@click.argument("scene", type=click.Path(path_type=Path))
@click.option("--lights", default="keep", type=click.Choice(["keep", "drop"]))
@click.option("--scene-sun", "scene_sun", default="replace", show_default=True,
              type=click.Choice(["replace", "keep", "drop"]),
              help="What bake does with the scene's own sun (see bake --help).")
@click.option("-L", "--library-path", "library_paths", multiple=True,
              type=click.Path(path_type=Path))
@keep_dome_option()
@click.option("--json", "as_json", is_flag=True)
@_fail_cleanly
def inspect(scene, lights, scene_sun, library_paths, keep_dome, as_json):
    """What bake finds in SCENE (file:line) and exactly what it will change."""
    from povsky.pov.inspect_report import format_inspection, inspection_json
    from povsky.pov.scene import analyze

    if not scene.is_file():
        raise PovskyError(f"{scene}: " + ("a folder, not a" if scene.is_dir() else "no such") +
                          " scene file")
    analysis = analyze(scene, _folders(library_paths))
    if as_json:
        click.echo(json.dumps(inspection_json(analysis, lights, scene_sun=scene_sun,
                                              keep_dome=keep_dome), indent=2, default=str))
    else:
        click.echo(format_inspection(analysis, lights, scene_sun=scene_sun,
                                     keep_dome=keep_dome))


@main.command()
@click.argument("scene", type=click.Path(path_type=Path))
@click.option("--sun", required=True, help="AZIMUTH,ELEVATION in degrees.")
@click.option("--sky", "kind", default="clear", show_default=True,
              help="clear (exact CIE, eq. 9), poly or poly:N (eq. 11), overcast (eq. 8).")
@click.option("--cloudiness", "b", type=_Finite(0, 1), default=1.0, show_default=True,
              help="b in [0,1]: 1 clear, 0 overcast (section 4.4).")
@click.option("--lamps", "lamps_on", is_flag=True, help="Keep the scene's own lamps on.")
@click.option("--with-sun", is_flag=True,
              help="Add the sun's beam and disc (gensky, scaled by b): the ground truth of a "
                   "composite with the sun.")
@click.option("-o", "--output", type=click.Path(path_type=Path), required=True,
              help="Output EXR (linear).")
@bake_options
@_fail_cleanly
def render(scene, sun, kind, b, lamps_on, with_sun, output, **kwargs):
    """Render SCENE once directly for one sky, with the bake's settings (for checking)."""
    from povsky.bake.baker import render_light
    from povsky.bake.direct import direct_sky_light

    options = make_bake_options(**kwargs)
    _check("-o", output.suffix.lower() == ".exr", "a linear .exr file", str(output))
    _output_dir_for(output)
    light = direct_sky_light(options, kind, _parse_sun(sun), b, lamps_on, with_sun=with_sun)
    path, timings = render_light(scene, options, light, output)
    click.echo(f"rendered {path} in {timings['wall_seconds']:.1f} s "
               f"({'reused' if timings['reused'] else 'rendered'})", err=True)


def _plan_for(scene: Path, options, timeline, plan_kw: dict, *, bake_it: bool):
    """Plan (and with ``bake_it`` bake) ``scene`` for a timeline: the shared plan of
    ``povsky plan``, ``bake`` and ``animate``."""
    from povsky.bake.plan import make_plan, plan_and_bake
    from povsky.bake.request import Request

    if plan_kw["tolerance"] is not None and _given("order"):
        raise PovskyError("give --order N or --tolerance T, not both (the tolerance picks "
                          "the order)")
    kw = {"tolerance": plan_kw["tolerance"], "full": plan_kw["full"],
          "key_tolerance": plan_kw["key_tolerance"], "max_order": plan_kw["max_order"],
          "fits": (options.fit,) if _given("fit") else None,
          "sun": not plan_kw["no_sun"] and timeline is not None,
          "sun_key_spacing": plan_kw["sun_key_spacing"],
          "sun_tolerance": plan_kw["sun_tolerance"], "sun_fit": plan_kw["sun_fit"]}
    request = Request.from_timeline(timeline) if timeline is not None else None
    if bake_it:
        return plan_and_bake(scene, options, request, **kw)
    return make_plan(scene, options, request, **kw), None


@main.command()
@click.argument("scene", type=click.Path(path_type=Path))
@day_options
@plan_options
@bake_options
@_fail_cleanly
def bake(scene, **kwargs):
    """Render the basis images of SCENE into SCENE.povsky/ (incremental, resumable).

    Without a request: the paper's complete basis.  With one (--date, --lat, ... as for
    animate, or --cloudiness): only what that request needs (see `povsky plan`).
    """
    from povsky.bake.full import bake as run_bake
    from povsky.pov.scene import analyze, content_warnings

    planned = any(_given(key) for key in _DAY_KEYS)
    day = _day_kwargs(kwargs)
    plan_kw = _plan_kwargs(kwargs)
    options = make_bake_options(**kwargs)
    if not planned and plan_kw["tolerance"] is not None:
        raise PovskyError("--tolerance plans for a request: give it one (--date, --lat, "
                          "--lon, --tz, --cloudiness ... as for animate)")
    timeline = _timeline(**day) if planned else None
    # what is odd about the scene itself (empty, no SDL, no camera), said before rendering
    for text in content_warnings(analyze(scene, options.library_paths)) if scene.is_file() else ():
        click.echo(f"povsky: warning: {text}", err=True)
    if not planned:
        result = run_bake(scene, options)
    else:
        plan, result = _plan_for(scene, options, timeline, plan_kw, bake_it=True)
        click.echo(plan.summary(), err=True)
    click.echo(result.summary(), err=True)


@main.command()
@click.argument("scene", required=False, type=click.Path(path_type=Path))
@day_options
@plan_options
@click.option("--json", "as_json", is_flag=True, help="Print the plan as JSON.")
@bake_options
@_fail_cleanly
def plan(scene, as_json, **kwargs):
    """What bake/animate would render for a request, why, what is left out, and the cost.

    The request is given as for animate (date, place, times, step, cloudiness).  Renders only
    a tiny probe (and with --tolerance a pilot) into the bake directory, never full size.
    """
    day = _day_kwargs(kwargs)
    plan_kw = _plan_kwargs(kwargs)
    options = make_bake_options(**_split_bake_kwargs(kwargs))
    timeline = _timeline(**day)
    result, _ = _plan_for(scene or DEFAULT_SCENE, options, timeline, plan_kw, bake_it=False)
    if as_json:
        click.echo(json.dumps(result.to_json(), indent=2, default=str))
    else:
        click.echo(result.format())


def _load(bake_dir: Path):
    from povsky.bake.bakedir import load_bake

    return load_bake(bake_dir)


def _with_sun_for(bake_dir: Path, bake, suns, b, what: str):
    """``bake``, after rendering what ``suns``/``b`` need of the sun into it (cached)."""
    from povsky.bake.sun import extend_sun

    timings = extend_sun(bake.path, suns, b, quiet=False)
    if timings is None:
        return bake
    click.echo(f"rendered the sun for {what}: {timings['rendered']} images "
               f"({timings['reused']} reused) in {timings['wall_seconds']:.1f} s", err=True)
    return _load(bake_dir)


@main.command()
@click.argument("bake_dir", type=click.Path(path_type=Path))
@day_options
@click.option("--lamps", "lamps_gain", type=_Finite(0), default=1.0, show_default=True,
              help="Gain of the scene's own lamps layer.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@click.option("--csv", "as_csv", is_flag=True, help="Print CSV.")
@_fail_cleanly
def weights(bake_dir, lamps_gain, as_json, as_csv, **kwargs):
    """Per frame: time, sun azimuth/elevation, b and every basis image's weight.

    --json labels each weight column ("columns": kind, image key, file relative to the bake
    directory, direction as azimuth/elevation); --csv names them in its header."""
    from povsky.daylight.timeline import weights_csv_text, weights_table

    bake = _load(bake_dir)
    timeline = _timeline(**_day_kwargs(kwargs))
    table = weights_table(timeline, bake.weights(timeline.suns, timeline.b, lamps_gain),
                          images=bake.images, root=bake.path)
    _add_illuminances(table, bake, timeline)
    if as_csv:
        click.echo(weights_csv_text(table), nl=False)
    elif as_json:
        click.echo(json.dumps(table, indent=2))
    else:
        for frame in table["frames"]:
            w = " ".join(f"{v:+.4g}" for v in frame["weights"])
            click.echo(f"{frame['time']}  az {frame['azimuth']:6.1f}  el {frame['elevation']:5.1f}"
                       f"  b {frame['b']:.2f}  {w}")


def _add_illuminances(table: dict, bake, timeline) -> None:
    """Each frame's sun (direct normal, klux) and sky (horizontal, klux) illuminance."""
    from povsky.daylight.frames import math_to_compass
    from povsky.daylight.photometry import beam_normal_illuminance
    from povsky.sky.illuminance import horizontal_illuminance

    _, el = math_to_compass(timeline.suns)
    beam = beam_normal_illuminance(el, timeline.b)
    sky = horizontal_illuminance(bake.spec.sky, timeline.suns, timeline.b,
                                 bake.spec.turbidity)
    table["illuminance"] = {"model": "gensky clear sky (CIE sky, eq. 9; gensky sun)",
                            "units": "klux"}
    for frame, e_n, e_s, h in zip(table["frames"], beam, sky, el, strict=True):
        frame["sun_normal_klux"] = round(float(e_n), 4)
        frame["sun_horizontal_klux"] = round(float(e_n * max(np.sin(np.radians(h)), 0.0)), 4)
        frame["sky_horizontal_klux"] = round(float(e_s), 4)


@main.command()
@click.argument("bake_dir", type=click.Path(path_type=Path))
@click.option("--sun", default=None, help="AZIMUTH,ELEVATION in degrees (instead of a time).")
@click.option("--time", "clock", default=None, help="Local time HH:MM (with --date, --lat...).")
@day_options
@compose_options
@click.option("--label", is_flag=True, help="Draw the clock on the PNG.")
@click.option("--no-sun", "compose_no_sun", is_flag=True,
              help="Compose the sky only (the paper's composite), without the sun's beam.")
@click.option("-o", "--output", type=click.Path(path_type=Path), required=True,
              help="out.png (tone mapped) or out.exr (linear, with metadata).")
@_fail_cleanly
def still(bake_dir, sun, clock, exposure, tonemap, lamps_gain, no_exact_sky, label,
          compose_no_sun, output, **kwargs):
    """One re-rendered image for a sun position or a date, time and place.

    With the sun (the default) a sun this bake has not rendered yet gets its direct-sun image
    (and, if the bake's keys do not reach it, its bounced light) rendered now, cached."""
    from povsky.compose.outputs import still as render_still
    from povsky.daylight.frames import compass_to_math

    exposure = _exposure(exposure, "frame")
    bake = _load(bake_dir)
    day = _day_kwargs(kwargs)
    _output_dir_for(output)
    if sun is not None:
        if clock is not None:
            raise PovskyError("give either --sun or --time, not both")
        try:
            b = float(day["cloudiness"])
        except ValueError:
            b = math.nan
        _check("--cloudiness", 0 <= b <= 1, "one number b in [0, 1] with --sun (a CSV of time,b "
               "needs --time)", day["cloudiness"])
        target, when, place = compass_to_math(*_parse_sun(sun)), None, day["place"]
    else:
        if clock is None:
            raise PovskyError("give --sun AZ,EL or --time HH:MM (with --date and --lat)")
        day.update(start=clock, end=clock, keep_night=True)
        timeline = _timeline(**day, start_option="--time", end_option="--time")
        target, b, when, place = timeline.frame(0), None, timeline.times[0], timeline.place
    if not compose_no_sun:
        vec = target.sun if hasattr(target, "sun") else target
        bval = target.b if hasattr(target, "b") else b
        bake = _with_sun_for(bake_dir, bake, [vec], [bval], "this still")
    info = render_still(bake, target, b, out_path=output, exposure=exposure,
                        tonemap=tonemap, lamps_gain=lamps_gain, time=when, place=place,
                        label=label, with_sun=not compose_no_sun,
                        exact_sky=not no_exact_sky)
    click.echo(f"{output}: sun az {info['azimuth']:.1f} el {info['elevation']:.1f}, "
               f"b {info['b']:.2f}, in {info['seconds']:.2f} s", err=True)


@main.command()
@click.argument("scene_or_bake", required=False, type=click.Path(path_type=Path))
@day_options
@compose_options
@click.option("--fps", type=_Finite(0.1, 240), default=12.0, show_default=True)
@click.option("--frames-dir", type=click.Path(path_type=Path), default=None,
              help="Also write numbered PNG frames here.")
@click.option("--show-date", is_flag=True, help="Put the date in the clock label.")
@click.option("-o", "--output", type=click.Path(path_type=Path), default=Path("out/day.mp4"),
              show_default=True, help="The MP4 to write.")
@plan_options
@bake_options
@_fail_cleanly
def animate(scene_or_bake, exposure, tonemap, lamps_gain, no_exact_sky, fps, frames_dir,
            show_date, output, **kwargs):
    """A timed video of a day; given a .pov it first bakes what the day needs (`povsky plan`;
    --full: the complete basis), reusing every image already rendered."""
    import time

    from povsky.compose.outputs import animate as render_animate

    start = time.perf_counter()
    day = _day_kwargs(kwargs)
    plan_kw = _plan_kwargs(kwargs)
    options = make_bake_options(**_split_bake_kwargs(kwargs))
    timeline = _timeline(**day)  # check the request before any render
    source = scene_or_bake or DEFAULT_SCENE
    exposure = _exposure(exposure, "day")
    _output_dir_for(output)
    if frames_dir is not None:
        _output_dir_for(frames_dir, "--frames-dir", folder=True)
    bake_seconds = 0.0
    with_sun = not plan_kw["no_sun"]
    if source.suffix.lower() == ".pov":
        plan, result = _plan_for(source, options, timeline, plan_kw, bake_it=True)
        click.echo(plan.summary(), err=True)
        click.echo(result.summary(), err=True)
        bake_dir, bake_seconds = result.directory, result.timings["wall_seconds"]
        bake = _load(bake_dir)
    else:
        if plan_kw["tolerance"] is not None or plan_kw["full"]:
            raise PovskyError("--tolerance and --full plan a bake: give the scene (.pov), not "
                              "a bake directory")
        bake_dir = source
        bake = _load(bake_dir)
        if with_sun:
            bake = _with_sun_for(bake_dir, bake, timeline.suns, timeline.b, "this day")
    summary = render_animate(bake, timeline, output, fps=fps,
                             exposure=exposure, tonemap=tonemap,
                             lamps_gain=lamps_gain, frames_dir=frames_dir,
                             progress=not options.quiet, show_date=show_date,
                             print_summary=False, with_sun=with_sun,
                             exact_sky=not no_exact_sky)
    for note in summary["notes"]:
        click.echo(f"note: {note}", err=True)
    click.echo(f"{summary['line']}; total {time.perf_counter() - start:.1f} s "
               f"(bake {bake_seconds:.1f} s)", err=True)


@main.command()
@click.argument("scene", required=False, type=click.Path(path_type=Path))
@click.option("--orders", default="1,2,3,4", show_default=True,
              help="Orders N of the sky polynomial to compare.")
@click.option("--qualities", default="draft,medium,final", show_default=True,
              help="Quality presets to compare; the best one is the ground truth.")
@click.option("--suns", default=None,
              help="AZ,EL;AZ,EL... in degrees (default 135,4;200,35;250,65;80,20).")
@click.option("--partly-cloudy", "partly_cloudy", type=FINITE, default=0.5, show_default=True,
              help="b of the partly cloudy sky compared (0 overcast, 1 clear).")
@click.option("--frames", type=int, default=48, show_default=True,
              help="Frames of the day for the end-to-end time ratio.")
@click.option("--size", default="320x240", show_default=True, help="Image size WxH.")
@click.option("--out", "out_dir", type=click.Path(path_type=Path), default=None,
              help="Report directory (default: SCENE.report beside the scene).")
@click.option("--stability", is_flag=True,
              help="Only the numerical stability report (stability.md/.json); with a scene "
                   "or bake directory also the negativity of its real composites.")
@click.option("--fit", default="solid-angle", show_default=True,
              type=click.Choice(["angle", "solid-angle"]),
              help="Weighting of the polynomial fit of L3 (angle: the paper's eq. 11).")
@click.option("--sky-model", "sky_model", default="cie:12", show_default=True,
              help="Sky model: cie:1 .. cie:15 (12 = the paper's clear sky).")
@click.option("--jobs", type=click.IntRange(1), default=None,
              help="povray processes in parallel (default: CPU count).")
@click.option("--lights", default="keep", show_default=True,
              type=click.Choice(["keep", "drop"]),
              help="Scene light sources: a separate lamps layer (off in the report), or removed.")
@click.option("--scene-sun", "scene_sun", default="replace", show_default=True,
              type=click.Choice(["replace", "keep", "drop"]),
              help="The scene's own sun: replaced by povsky's sun in its design, kept in the "
                   "lamps layer, or dropped.")
@click.option("--north", default=None, help="Scene axis pointing north (default +z).")
@click.option("--up", default=None, help="Scene up axis (default: the camera's sky).")
@click.option("-L", "--library-path", "library_paths", multiple=True,
              type=click.Path(path_type=Path), help="Extra include path (like +L).")
@click.option("--no-sun", "no_sun", is_flag=True,
              help="Leave the sun out: the paper's sky-only report (the baseline).")
@click.option("--sun-key-spacing", "sun_key_spacing", type=FINITE, default=None,
              help="Degrees of sun path between the key suns of the sun's bounced light; "
                   "each report sun sits half-way between two keys (default 15).")
@click.option("--quiet", is_flag=True, help="No progress bars or step lines.")
@farm_options
@_fail_cleanly
def report(scene, orders, qualities, suns, partly_cloudy, frames, size, out_dir, stability,
           fit, sky_model, jobs, lights, scene_sun, north, up, library_paths, no_sun,
           sun_key_spacing, quiet, scheduler, shared_fs):
    """Errors (linearity, sky fit, render noise, total; with the sun also its bounced light's
    interpolation) and run times of composites vs direct renders, per order and quality;
    --no-sun for the sky-only report, --stability for the numerical stability report."""
    from povsky.bake.context import BakeOptions, parse_size
    from povsky.bake.sun import DEFAULT_KEY_SPACING
    from povsky.report.options import (
        DEFAULT_SUNS,
        ReportOptions,
        default_report_dir,
        parse_orders,
        parse_qualities,
        parse_suns,
    )
    from povsky.report.run import run_report
    from povsky.report.stability import run_stability

    _check_sky(None, sky_model)
    _check("--suns", not re.search("(?i)nan|inf", suns or ""), "finite degrees AZ,EL;...", suns)
    base = BakeOptions(size=parse_size(size), fit=fit, sky=sky_model, lights=lights,
                       scene_sun=scene_sun, north=north, up=up, jobs=jobs,
                       library_paths=_folders(library_paths), quiet=quiet)
    base = farm(base, scheduler, shared_fs)
    options = ReportOptions(orders=parse_orders(orders), qualities=parse_qualities(qualities),
                            suns=parse_suns(suns) if suns else DEFAULT_SUNS,
                            partly_cloudy=partly_cloudy, frames=frames, out=out_dir, base=base,
                            sun=not no_sun,
                            sun_key_spacing=(DEFAULT_KEY_SPACING if sun_key_spacing is None
                                             else sun_key_spacing))
    if out_dir is not None:
        _output_dir_for(out_dir, "--out", folder=True)
    if stability:
        if out_dir is None:
            out_dir = (default_report_dir(scene) if scene is not None and scene.suffix == ".pov"
                       else Path("povsky-stability"))
        given = click.get_current_context().get_parameter_source("orders")
        stability_orders = (range(1, 7) if given == click.core.ParameterSource.DEFAULT
                            else options.orders)
        data = run_stability(out_dir, stability_orders, scene, options)
        click.echo(data["text"])
        for row in data["scene_stability"]:
            neg = row["negativity"]
            depth = (f"most negative composite {neg['min_relative']:.2e} of the frame level "
                     f"({row['min_relative_over_floor']:.2f} x the half-float floor)"
                     if neg["n_negative"] else "no negative composite pixel")
            click.echo(f"{row['quality']} order {row['order']}: {depth}, "
                       f"sky visibility {row['sky_visibility']:.3g}")
        return
    data = run_report(scene or DEFAULT_SCENE, options)
    click.echo(f"{Path(data['out']) / 'report.md'}: {len(data['rows'])} settings, "
               f"{data['renders']['rendered_total']} images rendered", err=True)

