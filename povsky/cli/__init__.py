"""The ``povsky`` command line: it parses options, calls one job of :mod:`povsky.api`, prints.

Options whose value the user gave are passed to the job under the library's names
(:func:`povsky.cli.options.given`); the library's defaults apply to the rest.  Progress events
are drawn by :class:`povsky.cli.display.Display`; a bad parameter's error names its flag.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from povsky import __version__, api
from povsky.cli.display import Display
from povsky.cli.options import (
    FINITE,
    MAX_ORDER,
    _Command,
    _fail_cleanly,
    _Finite,
    _Group,
    bake_options,
    compose_options,
    day_options,
    farm_options,
    given,
    keep_dome_option,
    plan_options,
    range_options,
    sky_colour_option,
)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="povsky")
def main():
    """povsky: re-render a POV-Ray scene for any sun and sky from a few basis images."""
    from povsky import signals

    # SIGTERM (timeout, systemd, CI) and SIGHUP stop povsky as Ctrl-C does; undone on exit
    # (for callers that run the command line in-process, e.g. tests)
    click.get_current_context().call_on_close(signals.install())


main.command_class = _Command  # every command's option errors are one line


def _display(kwargs: dict) -> Display:
    return Display(quiet=bool(kwargs.pop("quiet", False)))


@main.command()
@click.option("--order", type=click.IntRange(0, MAX_ORDER), default=2, show_default=True)
@click.option("--directions", default=None, help="paper (order 2) or optimal (orders 1-6).")
@click.option("--fit", default="solid-angle", show_default=True,
              type=click.Choice(["angle", "solid-angle"]),
              help="Weighting of the polynomial fit of L3 (angle: the paper's eq. 11).")
@click.option("--sky-model", "sky_model", default="cie:12", show_default=True)
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@_fail_cleanly
def basis(order, directions, fit, sky_model, as_json):
    """Diagnostics of a steerable basis: polynomial, conditioning, noise gain, residual."""
    report = api.basis(order, directions=directions, fit=fit, sky_model=sky_model)
    text = report.pop("text")
    click.echo(json.dumps(report, indent=2) if as_json else text)


@main.command()
@click.argument("scene", type=click.Path(path_type=Path))
@click.option("--lights", default="keep", type=click.Choice(["keep", "drop"]))
@click.option("--scene-sun", "scene_sun", default="replace", show_default=True,
              type=click.Choice(["replace", "keep", "drop"]),
              help="What bake does with the scene's own sun (see bake --help).")
@click.option("-L", "--library-path", "library_paths", multiple=True,
              type=click.Path(path_type=Path))
@keep_dome_option()
@click.option("--up", default=None,
              help="Scene up axis (default: the ground plane's normal, else the camera's sky).")
@click.option("--json", "as_json", is_flag=True)
@_fail_cleanly
def inspect(scene, as_json, **kwargs):
    """What bake finds in SCENE (file:line) and exactly what it will change."""
    found = api.inspect(scene, **kwargs)
    click.echo(json.dumps(found.data, indent=2, default=str) if as_json else found.text)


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
@sky_colour_option()
@bake_options
@_fail_cleanly
def render(scene, **kwargs):
    """Render SCENE once directly for one sky, with the bake's settings (for checking)."""
    display = _display(kwargs)
    result = api.render(scene, progress=display, **given(kwargs, always=("sun", "output")))
    click.echo(f"rendered {result.path} in {result.seconds:.1f} s "
               f"({'reused' if result.reused else 'rendered'})", err=True)


@main.command()
@click.argument("scene", type=click.Path(path_type=Path))
@day_options
@range_options
@plan_options
@sky_colour_option()
@bake_options
@_fail_cleanly
def bake(scene, **kwargs):
    """Render the basis images of SCENE into SCENE.povsky/ (incremental, resumable).

    Without a request: the paper's complete basis.  With one (--date, --lat, ... as for
    animate, or --cloudiness): only what that request needs (see `povsky plan`).
    """
    display = _display(kwargs)
    job = api.bake(scene, progress=display, **given(kwargs))
    click.echo(job.summary(), err=True)


@main.command()
@click.argument("scene", required=False, type=click.Path(path_type=Path))
@day_options
@range_options
@plan_options
@click.option("--json", "as_json", is_flag=True, help="Print the plan as JSON.")
@sky_colour_option()
@bake_options
@_fail_cleanly
def plan(scene, as_json, **kwargs):
    """What bake/animate would render for a request, why, what is left out, and the cost.

    The request is given as for animate (date, place, times, step, cloudiness).  Renders only
    a tiny probe (and with --tolerance a pilot) into the bake directory, never full size.
    """
    display = _display(kwargs)
    result = api.plan(scene, progress=display, **given(kwargs))
    click.echo(json.dumps(result.to_json(), indent=2, default=str) if as_json
               else result.format())


def _keytime_lines(table: dict) -> list[str]:
    """A key-time bake's weights table for people: its days' keys, then per frame its time,
    sun, b and each key's weights' range over the tiles (``k0 0.12..0.95``), or its note."""
    lines = []
    for d in table["key_days"]:
        keys = ", ".join(f"k{k['index']} az {k['azimuth']:.1f} el {k['elevation']:.1f}"
                         for k in d["keys"])
        lines.append(f"key-time day {d['day']} ({d['date'] or 'date not recorded'}): "
                     f"{len(d['keys'])} keys ({keys}); tiles {d['tiles'][0]} rows x "
                     f"{d['tiles'][1]} columns")
    for f in table["frames"]:
        line = f"{f['time']}  az {f['azimuth']:6.1f}  el {f['elevation']:5.1f}  b {f['b']:.2f}"
        cells = [cell for row in f["key_weights"] or [] for cell in row]
        for k in range(len(cells[0]) if cells else 0):
            values = [v for cell in cells for v in (cell[k] if isinstance(cell[k], list)
                                                     else [cell[k]])]
            line += f"  k{k} {min(values):.3g}..{max(values):.3g}"
        lines.append(line + (f"  ({f['note']})" if f.get("note") else ""))
    return lines


@main.command()
@click.argument("bake_dir", type=click.Path(path_type=Path))
@day_options
@range_options
@click.option("--lamps", "lamps_gain", type=_Finite(0), default=1.0, show_default=True,
              help="Gain of the scene's own lamps layer.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@click.option("--no-render", "no_render", is_flag=True,
              help="Render nothing into the bake: refuse, naming what it lacks, when its "
                   "images do not serve this request (by default what is missing is "
                   "rendered into the bake first, said in one line).")
@click.option("--csv", "as_csv", is_flag=True, help="Print CSV.")
@sky_colour_option()
@click.option("--sky-model", "sky_model", default=None,
              help="Each frame's sky: cie:1 .. cie:15 (default: the bake's own model), "
                   "composed from the same images.")
@_fail_cleanly
def weights(bake_dir, as_json, as_csv, **kwargs):
    """Per frame: time, sun azimuth/elevation, b and every basis image's weight.

    --json labels each weight column ("columns": kind, image key, file relative to the bake
    directory, direction as azimuth/elevation); --csv names them in its header.  A key-time
    bake's frame mixes its keys per tile: each key's weights' range (--json: every tile's,
    --csv: a row per frame, tile and key; docs/reference.md)."""
    table = api.weights(bake_dir, progress=Display(), **given(kwargs))
    if as_csv:
        click.echo(api.weights_csv(table), nl=False)
    elif as_json:
        click.echo(json.dumps(table, indent=2))
    elif "key_days" in table:  # a key-time bake's table: weights per tile and key
        for line in _keytime_lines(table):
            click.echo(line)
    else:
        for frame in table["frames"]:
            w = " ".join(f"{v:+.4g}" for v in frame["weights"])
            click.echo(f"{frame['time']}  az {frame['azimuth']:6.1f}  el {frame['elevation']:5.1f}"
                       f"  b {frame['b']:.2f}  {w}")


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
@click.option("--exr", type=click.Path(path_type=Path), default=None,
              help="Also write the linear composite in absolute units (cd/m^2) as this EXR.")
@click.option("--falsecolor", is_flag=True,
              help="The PNG in log-scale falsecolour of luminance (cd/m^2) with a legend.")
@click.option("--falsecolor-range", "falsecolor_range", default=None, metavar="LO,HI",
              help="The legend's luminances in cd/m^2 (default: 3 decades below the top).")
@click.option("--sky-model", "sky_model", default=None,
              help="Each frame's sky: cie:1 .. cie:15 (default: the bake's own model), "
                   "composed from the same images.")
@click.option("--no-render", "no_render", is_flag=True,
              help="Render nothing into the bake: refuse, naming what it lacks, when its "
                   "images do not serve this request (by default what is missing is "
                   "rendered into the bake first, said in one line).")
@click.option("--json", "as_json", is_flag=True,
              help="Print the still's summary as JSON (the sun's exact azimuth and elevation, "
                   "for `povsky render --sun`).")
@_fail_cleanly
def still(bake_dir, as_json, **kwargs):
    """One re-rendered image for a sun position or a date, time and place.

    With the sun (the default) a sun this bake has not rendered yet gets its direct-sun image
    (and, if the bake's keys do not reach it, its bounced light) rendered now, cached."""
    info = api.still(bake_dir, progress=Display(), **given(kwargs, always=("output",)))
    if as_json:
        click.echo(json.dumps(info, indent=2, default=str))
    # the sun to 1e-4 degrees: `render --sun AZ,EL` with these values hits the same disc
    # (rounded to 0.1 degrees the disc moved by a pixel: 0.04 relative RMS from it alone)
    click.echo(f"{info['path']}: sun az {info['azimuth']:.4f} el {info['elevation']:.4f}, "
               f"b {info['b']:.2f}, in {info['seconds']:.2f} s", err=True)


@main.command()
@click.argument("scene_or_bake", required=False, type=click.Path(path_type=Path))
@day_options
@range_options
@compose_options
@click.option("--fps", type=_Finite(0.1, 240), default=12.0, show_default=True)
@click.option("--frames-dir", type=click.Path(path_type=Path), default=None,
              help="Also write numbered frames here (PNG; EXR with --frames-format exr).")
@click.option("--frames-format", "frames_format", default="png", show_default=True,
              type=click.Choice(["png", "exr"]),
              help="exr: each frame's linear composite in absolute units (cd/m^2).")
@click.option("--falsecolor", is_flag=True,
              help="The video in log-scale falsecolour of luminance (cd/m^2) with a legend.")
@click.option("--falsecolor-range", "falsecolor_range", default=None, metavar="LO,HI",
              help="The legend's luminances in cd/m^2 (default: 3 decades below the request's "
                   "top).")
@click.option("--no-plot", "no_plot", is_flag=True,
              help="Do not write the sun and sky illuminance plot (VIDEO-illuminance.png).")
@click.option("--no-render", "no_render", is_flag=True,
              help="Render nothing into the bake: refuse, naming what it lacks, when its "
                   "images do not serve this request (by default what is missing is "
                   "rendered into the bake first, said in one line).")
@click.option("--show-date", is_flag=True, help="Put the date in the clock label.")
@click.option("-o", "--output", type=click.Path(path_type=Path), default=Path("out/day.mp4"),
              show_default=True, help="The MP4 to write.")
@plan_options
@bake_options
@_fail_cleanly
def animate(scene_or_bake, **kwargs):
    """A timed video of a day; given a .pov it first bakes what the day needs (`povsky plan`;
    --full: the complete basis), reusing every image already rendered."""
    display = _display(kwargs)
    summary = api.animate(scene_or_bake, progress=display, **given(kwargs))
    for note in summary["notes"]:
        click.echo(f"note: {note}", err=True)
    click.echo(summary["line"], err=True)


@main.command()
@click.argument("bake_or_scene", required=False, type=click.Path(path_type=Path))
@click.option("--host", default="127.0.0.1", show_default=True,
              help="Address to listen on (another than this machine's is warned about; "
                   "others may not start renders without --allow-remote-renders).")
@click.option("--port", type=click.IntRange(0, 65535), default=0, show_default=True,
              help="Port (0: any free one).")
@click.option("--open", "open_browser", is_flag=True, help="Open the page in the browser.")
@click.option("--render/--no-render", default=True, show_default=True,
              help="Render the direct sun of times the bake lacks (cached in the bake), or "
                   "show the nearest direct-sun image.")
@click.option("--allow-remote-renders", "allow_remote_renders", is_flag=True,
              help="With --host: let other machines start renders (they write into the "
                   "bake); refused by default.")
@sky_colour_option()
@day_options
@plan_options
@bake_options
@_fail_cleanly
def view(bake_or_scene, **kwargs):
    """Relight a bake live in the browser: drag the sun through the day (a local web page
    composing on the GPU); given a .pov it first bakes what the day needs."""
    display = _display(kwargs)
    done = api.view(bake_or_scene, progress=display, **given(kwargs))
    click.echo(f"povsky view: stopped ({done['stopped_by'] or 'closed'}); {done['requests']} "
               f"requests, {done['renders']} sun renders", err=True)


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
              help="Sky model: cie:1 .. cie:15 (12 = the paper's clear sky); with a bake "
                   "directory each frame's sky of the day, composed from the bake.")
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
@click.option("--date", default="2026-06-21", show_default=True,
              help="Day of the planned day (the day animate would run, measured).")
@click.option("--lat", type=FINITE, default=None,
              help="Latitude of the planned day, with --lon (default: Philadelphia).")
@click.option("--lon", type=FINITE, default=None, help="Longitude of the planned day.")
@click.option("--tz", default=None, help="Time zone of the planned day, with --lat/--lon.")
@click.option("--place", default=None, help="Place name of the planned day.")
@click.option("--check-frames", "check_frames", type=click.IntRange(1), default=12,
              show_default=True,
              help="Frames of the planned day compared with direct renders (each one "
                   "direct render per quality).")
@click.option("--cloudiness", default=None,
              help="With a bake directory: the day's cloudiness b, a number or a CSV of "
                   "time,b (as animate --cloudiness; default 1).")
@click.option("--weather", default=None, metavar="FILE",
              help="With a bake directory: the day's skies are the Perez skies of this "
                   "EPW/TMY3/TMY2 file's hours (its site and clock unless --lat/--lon/--tz).")
@click.option("--no-render", "no_render", is_flag=True,
              help="With a bake directory: render nothing into it; refuse, naming what it "
                   "lacks, when its images do not serve the day (by default what is missing "
                   "is rendered into the bake first, said in one line).")
@click.option("--quiet", is_flag=True, help="No progress bars or step lines.")
@farm_options
@_fail_cleanly
def report(scene, stability, **kwargs):
    """Errors (linearity, sky fit, render noise, total; with the sun also its bounced light's
    interpolation) and run times of composites vs direct renders, per order and quality;
    --no-sun for the sky-only report, --stability for the numerical stability report."""
    display = _display(kwargs)
    settings = given(kwargs)
    if stability:  # renders nothing into a bake: --no-render changes nothing
        settings.pop("render", None)
        data = api.stability(scene, orders=settings.pop("orders", None), progress=display,
                             **settings)
        click.echo(data["text"])
        for row in data["scene_stability"]:
            neg = row["negativity"]
            depth = (f"most negative composite {neg['min_relative']:.2e} of the frame level "
                     f"({row['min_relative_over_floor']:.2f} x the half-float floor)"
                     if neg["n_negative"] else "no negative composite pixel")
            click.echo(f"{row['quality']} order {row['order']}: {depth}, "
                       f"sky visibility {row['sky_visibility']:.3g}")
        return
    data = api.report(scene, progress=display, **settings)
    what = (f"{len(data['day']['checked'])} checked frames of the day" if data.get("kind")
            == "bake" else f"{len(data['rows'])} settings")
    click.echo(f"{Path(data['out']) / 'report.md'}: {what}, "
               f"{data['renders']['rendered_total']} images rendered", err=True)


def _sun_keys(ctx, param, value):
    """``ROWSxCOLS`` -> (rows, cols); the library checks their range."""
    if value is None:
        return None
    rows, sep, cols = value.lower().partition("x")
    if not sep or not rows.strip().isdigit() or not cols.strip().isdigit():
        raise click.BadParameter(f"expected ROWSxCOLS, e.g. 5x13; got {value!r}")
    return int(rows), int(cols)


@main.command()
@click.argument("scene", type=click.Path(path_type=Path))
@click.option("--weather", required=True, metavar="FILE",
              help="The climate year: an EnergyPlus EPW or TMY3/TMY2 file (hourly direct "
                   "normal and diffuse horizontal irradiance, the site and its standard time).")
@click.option("--plane", type=FINITE, default=None, metavar="HEIGHT",
              help="A horizontal work plane (e.g. 0.8 for desks, scene units): HEIGHT above "
                   "the floor of the room the camera stands in, over that room's floor area "
                   "(measured by a probe render); with --plane-rect, the plane's coordinate "
                   "along the up axis.")
@click.option("--plane-rect", "plane_rect", default=None, metavar="A0,B0,A1,B1",
              help="The work plane's rectangle: two opposite corners in the two scene axes "
                   "other than up (x,z for a y-up scene); needed outdoors.")
@click.option("--spacing", type=FINITE, default=None,
              help="Distance between the work plane's sensors, scene units (default 0.5).")
@click.option("--points", type=click.Path(path_type=Path), default=None, metavar="FILE",
              help="Sensor points instead of a plane: a Radiance .pts file, 'x y z nx ny nz' "
                   "a line (position and the direction the sensor faces).")
@click.option("--rays", type=int, default=None,
              help="Rays per sensor's hemisphere, 16..16384 (default 1024; 4096 tightens "
                   "small openings).")
@click.option("--quality", default=None, type=click.Choice(["draft", "medium", "final"]),
              help="Radiosity preset of the renders: how well light bounced off walls and "
                   "ceiling is counted (default medium).")
@click.option("--ground-reflectance", "ground_reflectance", type=_Finite(0, 1), default=None,
              help="Reflectance of the ground glow below the horizon (default 0.2 when the "
                   "scene has no ground of its own, off when it has; see `povsky inspect`).")
@click.option("--sun-keys", "sun_keys", callback=_sun_keys, default=None, metavar="ROWSxCOLS",
              help="Renders of the sun's light bounced off the room over the year's sun "
                   "paths: declinations x keys along each day, crowded at low sun (default "
                   "11x19; 13x25 is finer).")
@click.option("--udi-high", "udi_high", type=click.Choice(["2000", "3000"]), default=None,
              help="UDI's upper limit in lux (default 2000).")
@click.option("--up", default=None, help="Scene up axis (default: the camera's sky).")
@click.option("--north", default=None, help="Scene axis pointing north (default +z).")
@click.option("--jobs", type=click.IntRange(1), default=None,
              help="povray processes in parallel (default: CPU count).")
@click.option("-L", "--library-path", "library_paths", multiple=True,
              type=click.Path(path_type=Path), help="Extra include path (like +L).")
@click.option("--out", type=click.Path(path_type=Path), default=None, metavar="DIR",
              help="Output folder (default: SCENE.daylight beside the scene); nothing is "
                   "written anywhere else.")
@click.option("--hours", type=click.IntRange(1), default=None, metavar="N",
              help="A quick look: compose only every N-th sunlit hour (the metrics then "
                   "describe those hours).")
@click.option("--plan", is_flag=True, help="Say what would be rendered and the expected sensor "
              "error, then stop (renders nothing but the room probe).")
@click.option("--quiet", is_flag=True, help="No progress bars or step lines.")
@_fail_cleanly
def daylight(scene, **kwargs):
    """Daylighting of SCENE: illuminance where people work and its climate-based year.

    Sensors are a work plane (--plane) or points (--points).  Their illuminance (lux) comes
    from POV-Ray renders of the room from each sensor under a sky basis, the sun and a ground
    glow; every daylit hour of the --weather year is then composed from them.  Written into
    --out: daylight.json (the summary), report.html and report.md (a page for the client),
    map-*.png (plan-view maps with a legend), points.csv (each sensor's metrics),
    illuminance.ill and direct.ill (8760 hours x sensors, lux, as Radiance's .ill) and the
    renders (bake/, probe/, probe-room/; a second run reuses them).

    \b
    Metrics (IES LM-83, occupied hours 08:00-18:00 local standard time):
      DF     daylight factor: % of the outdoor horizontal illuminance under the CIE
             overcast sky (mean, median, min, uniformity)
      DA300  daylight autonomy: share of occupied hours with >= 300 lux
      sDA    spatial DA (sDA300/50%): share of sensors with DA300 >= 50 %
      ASE    annual sunlight exposure (ASE1000,250h): share of sensors receiving > 1000 lux
             of direct sun for more than 250 occupied hours (blinds open)
      UDI    useful daylight illuminance: share of hours < 100, 100..2000 (or 3000), above
      cDA    continuous DA: partial credit below 300 lux
    """
    from povsky.api.daylight import daylight as run

    display = _display(kwargs)
    settings = given(kwargs)
    if "udi_high" in settings:
        settings["udi_high"] = float(settings["udi_high"])
    result = run(scene, progress=display, **settings)
    click.echo(result.line(), err=True)
