"""The command line's shared options, parsers and error handling (:mod:`povsky.cli`)."""

from __future__ import annotations

import contextlib
import functools
import math
import sys
from pathlib import Path

import click

from povsky import api
from povsky.errors import ParameterError, PovskyError

MAX_ORDER = api.MAX_ORDER


class _Command(click.Command):
    """click's own option errors (a bad number or choice, a missing option) in one line."""

    def parse_args(self, ctx, args):
        try:
            return super().parse_args(ctx, args)
        except click.UsageError as exc:
            text = f"povsky: error: {exc.format_message().rstrip('.')} ({ctx.command_path} -h)"
            exc.show = lambda file=None: click.echo(text, file=file, err=True)
            raise


class _Group(click.Group):
    """The ``povsky`` group: a standard output that cannot be written (``> /dev/full``, a full
    disk) is one line on stderr and exit status 2, not a traceback."""

    def main(self, *args, **kwargs):
        try:
            return super().main(*args, **kwargs)
        except OSError as exc:
            from povsky.atomic import stdout_failure

            message = stdout_failure(exc)
            if message is None:
                raise
            with contextlib.suppress(OSError):
                click.echo(f"povsky: error: {message}", err=True)
            sys.exit(2)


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


def _fail_cleanly(func):
    """Turn a PovskyError into ``povsky: error: ...`` and exit status 2; Ctrl-C into 130,
    SIGTERM / SIGHUP (:class:`povsky.signals.Stopped`) into 128 + the signal's number."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):

        from povsky import signals

        # A stop signal can come while an error is being reported (``timeout`` signals the
        # whole process group: povray dies of the same SIGTERM, its render fails, and the
        # signal reaches povsky inside the PovskyError branch): the outer ``except`` takes
        # it, so the stop wins and prints its one line instead of a traceback.
        try:
            try:
                return func(*args, **kwargs)
            except ParameterError as exc:  # the library names its parameter; show the flag
                signals.stop_children()
                click.echo(f"povsky: error: {exc.text(flag_of)}", err=True)
                sys.exit(2)
            except PovskyError as exc:
                signals.stop_children()  # e.g. a failed render: the others need not finish
                click.echo(f"povsky: error: {exc}", err=True)
                sys.exit(2)
            except Exception as exc:  # a stop that came inside an import (ImportError) or a
                stop = _stop_behind(exc)  # library that wrapped it is still the stop
                if stop is None:
                    raise
                raise stop from None
        except KeyboardInterrupt as exc:  # Ctrl-C, or a signals.Stopped
            signals.leaving()  # from here on every stop signal is ignored: we are leaving
            signals.stop_children()  # even if a runner's generator is still alive
            with contextlib.suppress(OSError):  # SIGHUP: the terminal may be gone
                click.echo(signals.stop_message(exc), err=True)
            sys.exit(signals.exit_status(exc))

    return wrapper


def _stop_behind(exc: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl-C or stop signal an exception was raised from (``__cause__`` /
    ``__context__``), if any: a SIGTERM during ``import scipy`` surfaces as the extension's
    ``ImportError: initialization failed``."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if isinstance(exc, KeyboardInterrupt):
            return exc
        exc = exc.__cause__ or exc.__context__
    return None


#: Library parameters whose flag is not ``--`` + the name with dashes.
_FLAGS = {"output": "-o", "library_paths": "-L", "lamps_gain": "--lamps", "out": "--out",
          "exact_sky": "--no-exact-sky", "with_sun": "--no-sun", "lamps": "--lamps",
          "sky": "--sky", "date_from": "--from", "date_to": "--to", "plot": "--no-plot",
          "render": "--no-render"}


def flag_of(parameter: str) -> str:
    """The command-line flag of a library parameter (``sun_tolerance`` -> ``--sun-tolerance``)."""
    return _FLAGS.get(parameter, "--" + parameter.replace("_", "-"))


#: Command-line names that differ from the library's: CLI name -> (library name, convert).
_RENAMES = {"out_dir": ("out", None), "no_sun": ("sun", lambda v: not v),
            "no_exact_sky": ("exact_sky", lambda v: not v),
            "compose_no_sun": ("with_sun", lambda v: not v), "clock": ("time", None),
            "kind": ("sky", None), "b": ("cloudiness", None), "lamps_on": ("lamps", None),
            "no_plot": ("plot", lambda v: not v), "no_render": ("render", lambda v: not v)}


def given(kwargs: dict, always: tuple[str, ...] = ()) -> dict:
    """The options given on the command line (not defaulted), renamed for the library;
    ``always`` are passed even when defaulted."""
    out = {}
    for name, value in kwargs.items():
        if name in always or _given(name):
            new, convert = _RENAMES.get(name, (name, None))
            out[new] = convert(value) if convert else value
    return out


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
        click.option("--force", is_flag=True,
                     help="Bake into a --out that holds a finished bake of another scene."),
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
        click.option("--weather", default=None, metavar="FILE",
                     help="EnergyPlus EPW or TMY3/TMY2 weather file: hourly DNI/DHI for the "
                          "Perez all-weather sky of each frame; its site and standard time "
                          "are the place and clock unless --lat/--lon/--tz are given "
                          "(docs/weather.md)."),
    ]
    return functools.reduce(lambda f, option: option(f), reversed(options), func)


def range_options(func):
    """Several days (``povsky.daylight.days``): --dates, --from/--to, --time."""
    options = [
        click.option("--dates", default=None,
                     help="Several days YYYY-MM-DD,YYYY-MM-DD,... (instead of --date)."),
        click.option("--from", "date_from", default=None,
                     help="First day of a range YYYY-MM-DD (with --to; at most 366 days)."),
        click.option("--to", "date_to", default=None, help="Last day of a range (included)."),
        click.option("--time", "time", default=None,
                     help="One frame a day at local time HH:MM (the same time every day)."),
    ]
    return functools.reduce(lambda f, option: option(f), reversed(options), func)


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
        click.option("--basis", type=click.Choice(["auto", "keytimes", "steerable"]),
                     default="auto", show_default=True,
                     help="keytimes: one radiosity render per key time of the clear sky and "
                          "sun (one day with the sun); steerable: the sky basis and sun keys "
                          "(any day, --full, --weather, the view); auto: key times where "
                          "they serve the request (the plan says which and why)."),
    ]
    return functools.reduce(lambda f, option: option(f), reversed(options), func)


def _given(name: str) -> bool:
    """True when the option ``name`` was given on the command line (not its default)."""
    source = click.get_current_context().get_parameter_source(name)
    return source not in (None, click.core.ParameterSource.DEFAULT,
                          click.core.ParameterSource.DEFAULT_MAP)


def sky_colour_option():
    """--sky-colour preetham|none: the sky's and the sun's colour, or today's grey sky."""
    return click.option("--sky-colour", "sky_colour", default="preetham", show_default=True,
                        type=click.Choice(["preetham", "none"]),
                        help="Colour of daylight: preetham (blue sky by Preetham et al. 1999, "
                             "the sun reddening along its air mass) or none (grey sky, white "
                             "sun).")


def compose_options(func):
    options = [
        sky_colour_option(),
        click.option("--exposure", default=None,
                     help="auto-day (one exposure for the day), auto (per frame) or an EV: "
                          "2^EV times the linear image in kcd/m^2, so EV 0 puts 1000 cd/m^2 "
                          "near white and a sunlit scene wants a negative EV."),
        click.option("--tonemap", default="aces", show_default=True,
                     type=click.Choice(["aces", "hable", "linear"])),
        click.option("--lamps", "lamps_gain", type=_Finite(0), default=1.0, show_default=True,
                     help="Gain of the scene's own lamps layer (0 = off)."),
        click.option("--no-exact-sky", "no_exact_sky", is_flag=True,
                     help="Show the polynomial sky where the camera sees the sky (the paper's "
                          "composite) instead of the exact sky from the bake's escape pass."),
    ]
    return functools.reduce(lambda f, option: option(f), reversed(options), func)
