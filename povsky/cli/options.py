"""The command line's shared options, parsers and error handling (:mod:`povsky.cli`)."""

from __future__ import annotations

import contextlib
import functools
import math
import sys
from pathlib import Path

import click

from povsky.errors import PovskyError

BUNDLED_SCENES = Path(__file__).resolve().parents[2] / "scenes"
DEFAULT_SCENE = BUNDLED_SCENES / "interior.pov"
MAX_ORDER = 12  # povsky.sky.fit.MAX_ORDER (not imported here: scipy is slow to import)


class _Command(click.Command):
    """click's own option errors (a bad number or choice, a missing option) in one line."""

    def parse_args(self, ctx, args):
        try:
            return super().parse_args(ctx, args)
        except click.UsageError as exc:
            text = f"povsky: error: {exc.format_message().rstrip('.')} ({ctx.command_path} -h)"
            exc.show = lambda file=None: click.echo(text, file=file, err=True)
            raise


class _Finite(click.FloatRange):
    """A number option that refuses nan and inf (and, as a FloatRange, values out of range)."""

    name = "float"

    def _describe_range(self) -> str:
        """No range in --help when there is none (click would print ``x<=None``)."""
        if self.min is None and self.max is None:
            return ""
        return super()._describe_range()

    def convert(self, value, param, ctx):
        number = super().convert(value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return number


FINITE = _Finite()


def _check(option: str, ok: bool, expected: str, got: object = None) -> None:
    """PovskyError ``OPTION: expected ...; got ...`` unless ``ok``."""
    if not ok:
        raise PovskyError(f"{option}: expected {expected}" + (f"; got {got!r}" if got else ""))


def _fail_cleanly(func):
    """Turn a PovskyError into ``povsky: error: ...`` and exit status 2; Ctrl-C into 130,
    SIGTERM / SIGHUP (:class:`povsky.signals.Stopped`) into 128 + the signal's number."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        import contextlib

        from povsky import signals

        try:
            return func(*args, **kwargs)
        except PovskyError as exc:
            signals.stop_children()  # e.g. a failed render: the others need not finish
            click.echo(f"povsky: error: {exc}", err=True)
            sys.exit(2)
        except KeyboardInterrupt as exc:  # Ctrl-C, or a signals.Stopped
            signals.stop_children()  # even if a runner's generator is still alive
            with contextlib.suppress(OSError):  # SIGHUP: the terminal may be gone
                click.echo(signals.stop_message(exc), err=True)
            sys.exit(signals.exit_status(exc))

    return wrapper


def bake_options(func):
    """Options shared by bake, render, animate and the commands built on them."""
    options = [
        click.option("--size", default="320x240", show_default=True, help="Image size WxH."),
        click.option("--quality", default="draft", show_default=True,
                     help="Preset: draft, medium or final."),
        click.option("--radiosity", default=None,
                     help="Radiosity overrides, e.g. count=200,error_bound=0.5."),
        click.option("--supersample", type=click.IntRange(1, 8), default=None,
                     help="Render N times larger and box-filter (linear anti-aliasing)."),
        click.option("--order", type=click.IntRange(0, MAX_ORDER), default=2, show_default=True,
                     help="Order N of the sky polynomial: (N+1)^2 basis lights."),
        click.option("--directions", default=None,
                     help="Basis directions: paper (order 2) or optimal (orders 1-6)."),
        click.option("--fit", default="solid-angle", show_default=True,
                     type=click.Choice(["angle", "solid-angle"]),
                     help="Weighting of the polynomial fit of L3 (angle: the paper's eq. 11)."),
        click.option("--sky-model", "sky_model", default="cie:12", show_default=True,
                     help="Sky model: cie:1 .. cie:15 (12 = the paper's clear sky)."),
        click.option("--overcast", default="image", show_default=True,
                     type=click.Choice(["image", "fit"]),
                     help="Overcast sky as its own image (exact) or the paper's v0 fit."),
        click.option("--out", "out_dir", type=click.Path(path_type=Path), default=None,
                     help="Bake directory (default: SCENE.povsky beside the scene)."),
        click.option("--jobs", type=click.IntRange(1), default=None,
                     help="povray processes in parallel (default: CPU count)."),
        click.option("--lights", default="keep", show_default=True,
                     type=click.Choice(["keep", "drop"]),
                     help="Scene light sources: a separate lamps layer, or removed."),
        click.option("--scene-sun", "scene_sun", default="replace", show_default=True,
                     type=click.Choice(["replace", "keep", "drop"]),
                     help="The scene's own sun (a parallel or very far light_source): replace "
                          "it by povsky's moving sun in its design (tint, softness), keep it "
                          "in the lamps layer, or drop it."),
        click.option("--north", default=None, help="Scene axis pointing north (default +z)."),
        click.option("--up", default=None, help="Scene up axis (default: the camera's sky)."),
        click.option("-L", "--library-path", "library_paths", multiple=True,
                     type=click.Path(path_type=Path), help="Extra include path (like +L)."),
        keep_dome_option(),
        click.option("--quiet", is_flag=True, help="No progress bars."),
    ]
    return farm_options(functools.reduce(lambda f, option: option(f), reversed(options), func))


def keep_dome_option():
    """--keep-dome FILE:LINE (repeatable): a sky dome bake must not remove."""
    return click.option("--keep-dome", "keep_dome", multiple=True, metavar="FILE:LINE",
                        help="Keep this sky dome (a huge glowing or hollow sphere, plane or "
                             "disc around the camera; `povsky inspect` lists them) instead of "
                             "removing it for povsky's sky. Repeatable.")


def farm_options(func):
    """--scheduler and --shared-fs: run the povray jobs on a Dask cluster (README)."""
    func = click.option("--shared-fs", "shared_fs", is_flag=True,
                        help="The Dask workers see the bake directory at the same path: "
                             "send them no files.")(func)
    return click.option("--scheduler", envvar="POVSKY_SCHEDULER", default=None,
                        help="Dask scheduler (tcp://HOST:8786) whose workers run the povray "
                             "jobs (default: $POVSKY_SCHEDULER, else this machine).")(func)


def farm(options, scheduler: str | None, shared_fs: bool):
    """``options`` (BakeOptions) for the cluster at ``scheduler``, connected and checked now."""
    from dataclasses import replace

    from povsky.bake.runners import with_farm

    _check("--scheduler", scheduler is None or bool(scheduler.strip()),
           "a Dask scheduler address such as tcp://HOST:8786")
    if shared_fs and not scheduler:
        raise PovskyError("--shared-fs: only with --scheduler (or POVSKY_SCHEDULER)")
    return with_farm(replace(options, scheduler=scheduler or None, shared_fs=shared_fs))


def make_bake_options(size, quality, radiosity, supersample, order, directions, fit, sky_model,
                      overcast, out_dir, jobs, lights, north, up, library_paths, quiet,
                      scene_sun="replace", scheduler=None, shared_fs=False, keep_dome=()):
    from povsky.bake.context import BakeOptions, parse_size
    from povsky.pov.quality import get_quality

    for option, value in (("--north", north), ("--up", up), ("--radiosity", radiosity)):
        _check(option, value is None or bool(value.strip()), "a value (or leave it out)")
    _check_sky(directions, sky_model)
    _check_radiosity(radiosity or "")
    options = BakeOptions(size=parse_size(size),
                          quality=get_quality(quality, radiosity, supersample),
                          order=order, directions=directions, fit=fit, sky=sky_model,
                          overcast=overcast, lights=lights, scene_sun=scene_sun, north=north,
                          up=up, jobs=jobs, library_paths=_folders(library_paths), out=out_dir,
                          quiet=quiet, **({"keep_dome": tuple(keep_dome)} if keep_dome else {}))
    return farm(options, scheduler, shared_fs)


_BAKE_KEYS = ("size", "quality", "radiosity", "supersample", "order", "directions", "fit",
              "sky_model", "overcast", "out_dir", "jobs", "lights", "north", "up",
              "library_paths", "quiet", "scene_sun", "scheduler", "shared_fs", "keep_dome")


def _split_bake_kwargs(kwargs: dict) -> dict:
    return {key: kwargs.pop(key) for key in _BAKE_KEYS}


def _check_sky(directions: str | None, sky_model: str) -> None:
    """--directions and --sky-model, with errors that name the option."""
    from povsky.sky.directions import available
    from povsky.sky.models import parse_sky_model

    sets = ", ".join(available())
    _check("--directions", directions in (None, *available()), f"one of {sets}", directions)
    try:
        parse_sky_model(sky_model)
    except PovskyError as exc:
        raise PovskyError(f"--sky-model: {exc}") from None


#: --radiosity values POV-Ray 3.7 accepts: key -> (lowest, highest, whole number); the others
#: must be above 0.  count is capped where a render takes hours (POV-Ray has no cap).
_RADIOSITY = {"count": (1, 1e4, 1), "nearest_count": (1, 20, 1), "recursion_limit": (1, 20, 1),
              "gray_threshold": (0, 1, 0), "minimum_reuse": (0, 1, 0),
              "pretrace_start": (1e-9, 1, 0), "pretrace_end": (1e-9, 1, 0)}


def _check_radiosity(text: str) -> None:
    for key, _, value in (item.strip().partition("=") for item in text.split(",")):
        with contextlib.suppress(ValueError):  # get_quality names what is not a number
            v, (low, high, whole) = float(value), _RADIOSITY.get(key, (1e-9, 1e9, 0))
            _check("--radiosity", low <= v <= high and (v.is_integer() or not whole),
                   f"{key} from {low:g} to {high:g}" + (", a whole number" if whole else ""),
                   f"{key}={value}")


def _folders(paths) -> tuple[Path, ...]:
    """-L paths must be folders (POV-Ray ignores a missing one silently)."""
    for path in paths:
        _check("-L", path.is_dir(), "a folder of include files", str(path))
    return tuple(paths)


def _parse_sun(text: str) -> tuple[float, float]:
    try:
        azimuth, elevation = (float(v) for v in text.split(","))
    except ValueError:
        raise PovskyError(f"--sun: expected AZIMUTH,ELEVATION in degrees (azimuth east of "
                          f"north), e.g. 180,45; got {text!r}") from None
    _check("--sun", math.isfinite(azimuth + elevation), "finite degrees AZ,EL", text)
    if not -90 <= elevation <= 90:
        raise PovskyError(f"--sun: elevation {elevation} is outside [-90, 90]")
    return azimuth, elevation


def day_options(func):
    """When and where: date, place, time range, step, cloudiness."""
    options = [
        click.option("--date", default=None, help="Day YYYY-MM-DD (default: today)."),
        click.option("--lat", type=FINITE, default=None,
                     help="Latitude in degrees, north positive; with --lon (default: "
                          "Philadelphia, 39.95)."),
        click.option("--lon", type=FINITE, default=None,
                     help="Longitude in degrees, east positive; with --lat (default: "
                          "Philadelphia, -75.19)."),
        click.option("--tz", default=None,
                     help="Time zone: IANA name or UTC offset, with --lat/--lon (default: "
                          "America/New_York for the default place; with --lat/--lon, the "
                          "longitude's whole-hour UTC offset, without daylight saving time)."),
        click.option("--start", default=None, help="First frame HH:MM (default: sunrise)."),
        click.option("--end", default=None, help="Last frame HH:MM (default: sunset)."),
        click.option("--step", type=FINITE, default=15.0, show_default=True,
                     help="Minutes between frames, on a grid counted from local midnight "
                          "(without --start the first frame is the first grid time after "
                          "sunrise)."),
        click.option("--cloudiness", default="1", show_default=True,
                     help="b in [0,1] (1 clear, 0 overcast) or a CSV of time,b."),
        click.option("--keep-night", is_flag=True,
                     help="Keep frames with the sun below the horizon (dark)."),
        click.option("--place", default=None, help="Place name for the clock label."),
    ]
    return functools.reduce(lambda f, option: option(f), reversed(options), func)


_DAY_KEYS = ("date", "lat", "lon", "tz", "start", "end", "step", "cloudiness", "keep_night",
             "place")


def _timeline(date, lat, lon, tz, start, end, step, cloudiness, keep_night, place, **names):
    """The request's timeline (the place rule: :mod:`povsky.daylight.place`); ``names``
    (start_option, end_option) are the options an error about the start or end names."""
    from povsky.daylight.place import request_timeline

    return request_timeline(date, lat, lon, tz, start, end, step, cloudiness, keep_night,
                            place, say=lambda note: click.echo(f"povsky: note: {note}",
                                                               err=True), **names)


def _day_kwargs(kwargs: dict) -> dict:
    return {key: kwargs.pop(key) for key in _DAY_KEYS}


def plan_options(func):
    """How a bake is planned for a request (``povsky plan``, ``bake``, ``animate``)."""
    options = [
        click.option("--tolerance", type=FINITE, default=None,
                     help="Error allowed against the exact sky (relative RMS of the image, "
                          "e.g. 0.1): a small pilot render picks the lowest order that meets "
                          "it for this scene (instead of --order)."),
        click.option("--full", is_flag=True,
                     help="Bake the paper's complete basis ((N+1)^2 directions, overcast, "
                          "lamps) instead of what the request needs."),
        click.option("--key-tolerance", type=_Finite(1e-11, 1, max_open=True), default=1e-3,
                     show_default=True,
                     help="Relative sky error allowed per requested frame in the key-sun "
                          "least squares."),
        click.option("--max-order", type=click.IntRange(1, MAX_ORDER), default=8,
                     show_default=True,
                     help="Highest order the --tolerance pilot tries."),
        click.option("--no-sun", is_flag=True,
                     help="Leave the sun's beam out (the paper's sky-only basis)."),
        click.option("--sun-key-spacing", type=_Finite(0, 180, min_open=True), default=None,
                     help="Degrees of sun path between the key suns of the sun's bounced "
                          "light (default: the sun pilot chooses them by measured error)."),
        click.option("--sun-tolerance", type=FINITE, default=0.01, show_default=True,
                     help="Relative RMS error the bounced light's interpolation may add to "
                          "a frame (the sun pilot's key choice)."),
        click.option("--sun-fit", type=click.Choice(["nnls", "linear"]), default="nnls",
                     show_default=True,
                     help="Bounced-light weights: fitted to the sun pilot's images (nnls) or "
                          "linear between the keys either side."),
    ]
    return functools.reduce(lambda f, option: option(f), reversed(options), func)


_PLAN_KEYS = ("tolerance", "full", "key_tolerance", "max_order", "no_sun", "sun_key_spacing",
              "sun_tolerance", "sun_fit")


def _plan_kwargs(kwargs: dict) -> dict:
    return {key: kwargs.pop(key) for key in _PLAN_KEYS}


def _given(name: str) -> bool:
    """True when the option ``name`` was given on the command line (not its default)."""
    source = click.get_current_context().get_parameter_source(name)
    return source not in (None, click.core.ParameterSource.DEFAULT,
                          click.core.ParameterSource.DEFAULT_MAP)


def _output_dir_for(output: Path, option: str = "-o", folder: bool = False) -> None:
    """Create the output's folder (with ``folder``: ``output``); a clear error if impossible."""
    _check(option, folder or not output.is_dir(), "a file name, not a folder", str(output))
    target = output if folder else output.parent
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PovskyError(f"{option}: cannot create {target}: {exc.strerror}; choose a "
                          f"writable location") from None


def compose_options(func):
    options = [
        click.option("--exposure", default=None,
                     help="auto-day (one exposure for the day), auto (per frame) or an EV."),
        click.option("--tonemap", default="aces", show_default=True,
                     type=click.Choice(["aces", "hable", "linear"])),
        click.option("--lamps", "lamps_gain", type=_Finite(0), default=1.0, show_default=True,
                     help="Gain of the scene's own lamps layer (0 = off)."),
        click.option("--no-exact-sky", "no_exact_sky", is_flag=True,
                     help="Show the polynomial sky where the camera sees the sky (the paper's "
                          "composite) instead of the exact sky from the bake's escape pass."),
    ]
    return functools.reduce(lambda f, option: option(f), reversed(options), func)


def _exposure(text: str | None, default: str) -> str | float:
    if text is None:
        return default
    mode = {"auto": "frame", "auto-frame": "frame", "frame": "frame", "auto-day": "day",
            "day": "day"}.get(text.lower())
    if mode:
        return mode
    try:
        ev = float(text)
    except ValueError:
        ev = math.nan
    _check("--exposure", abs(ev) <= 64, "auto, auto-day or an EV from -64 to 64", text)
    return ev
