"""The ``povsky`` command line: a thin layer over the library (tests call the library)."""

from __future__ import annotations

import functools
import json
import sys
from pathlib import Path

import click

from povsky import __version__
from povsky.errors import PovskyError

BUNDLED_SCENES = Path(__file__).resolve().parent.parent / "scenes"
DEFAULT_SCENE = BUNDLED_SCENES / "interior.pov"


def _fail_cleanly(func):
    """Turn a PovskyError into ``povsky: error: ...`` and exit status 2; Ctrl-C into 130."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except PovskyError as exc:
            click.echo(f"povsky: error: {exc}", err=True)
            sys.exit(2)
        except KeyboardInterrupt:
            click.echo("povsky: interrupted; finished images are kept, re-run to resume",
                       err=True)
            sys.exit(130)

    return wrapper


def bake_options(func):
    """Options shared by bake, render, animate and the commands built on them."""
    options = [
        click.option("--size", default="320x240", show_default=True, help="Image size WxH."),
        click.option("--quality", default="draft", show_default=True,
                     help="Preset: draft, medium or final."),
        click.option("--radiosity", default=None,
                     help="Radiosity overrides, e.g. count=200,error_bound=0.5."),
        click.option("--supersample", type=int, default=None,
                     help="Render N times larger and box-filter (linear anti-aliasing)."),
        click.option("--order", type=int, default=2, show_default=True,
                     help="Order N of the sky polynomial: (N+1)^2 basis lights."),
        click.option("--directions", default=None,
                     help="Basis directions: paper (order 2) or optimal (orders 1-6)."),
        click.option("--fit", default="angle", show_default=True,
                     type=click.Choice(["angle", "solid-angle"]),
                     help="Weighting of the polynomial fit of L3."),
        click.option("--sky-model", "sky_model", default="cie:12", show_default=True,
                     help="Sky model: cie:1 .. cie:15 (12 = the paper's clear sky)."),
        click.option("--overcast", default="image", show_default=True,
                     type=click.Choice(["image", "fit"]),
                     help="Overcast sky as its own image (exact) or the paper's v0 fit."),
        click.option("--out", "out_dir", type=click.Path(path_type=Path), default=None,
                     help="Bake directory (default: SCENE.povsky beside the scene)."),
        click.option("--jobs", type=int, default=None,
                     help="povray processes in parallel (default: CPU count)."),
        click.option("--lights", default="keep", show_default=True,
                     type=click.Choice(["keep", "drop"]),
                     help="Scene light sources: a separate lamps layer, or removed."),
        click.option("--north", default=None, help="Scene axis pointing north (default +z)."),
        click.option("--up", default=None, help="Scene up axis (default: the camera's sky)."),
        click.option("-L", "--library-path", "library_paths", multiple=True,
                     type=click.Path(path_type=Path), help="Extra include path (like +L)."),
        click.option("--quiet", is_flag=True, help="No progress bars."),
    ]
    for option in reversed(options):
        func = option(func)
    return func


def make_bake_options(size, quality, radiosity, supersample, order, directions, fit, sky_model,
                      overcast, out_dir, jobs, lights, north, up, library_paths, quiet):
    from povsky.bake import BakeOptions, parse_size
    from povsky.pov.quality import get_quality

    if jobs is not None and jobs < 1:
        raise PovskyError("--jobs: expected a whole number >= 1")
    return BakeOptions(size=parse_size(size), quality=get_quality(quality, radiosity, supersample),
                       order=order, directions=directions, fit=fit, sky=sky_model,
                       overcast=overcast, lights=lights, north=north, up=up, jobs=jobs,
                       library_paths=tuple(library_paths), out=out_dir, quiet=quiet)


_BAKE_KEYS = ("size", "quality", "radiosity", "supersample", "order", "directions", "fit",
              "sky_model", "overcast", "out_dir", "jobs", "lights", "north", "up",
              "library_paths", "quiet")


def _split_bake_kwargs(kwargs: dict) -> dict:
    return {key: kwargs.pop(key) for key in _BAKE_KEYS}


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="povsky")
def main():
    """povsky: re-render a POV-Ray scene for any sun and sky from a few basis images."""


@main.command()
@click.option("--order", type=int, default=2, show_default=True)
@click.option("--directions", default=None, help="paper (order 2) or optimal (orders 1-6).")
@click.option("--fit", default="angle", show_default=True,
              type=click.Choice(["angle", "solid-angle"]))
@click.option("--sky-model", "sky_model", default="cie:12", show_default=True)
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@_fail_cleanly
def basis(order, directions, fit, sky_model, as_json):
    """Diagnostics of a steerable basis: polynomial, conditioning, noise gain, residual."""
    from povsky.diagnostics import basis_report, format_basis_report

    report = basis_report(order, directions or ("paper" if order == 2 else "optimal"), fit,
                          sky=sky_model)
    click.echo(json.dumps(report, indent=2) if as_json else format_basis_report(report))


@main.command()
@click.argument("scene", type=click.Path(path_type=Path))
@click.option("--lights", default="keep", type=click.Choice(["keep", "drop"]))
@click.option("-L", "--library-path", "library_paths", multiple=True,
              type=click.Path(path_type=Path))
@click.option("--json", "as_json", is_flag=True)
@_fail_cleanly
def inspect(scene, lights, library_paths, as_json):
    """What bake finds in SCENE (file:line) and exactly what it will change."""
    from povsky.pov.inspect_report import format_inspection, inspection_json
    from povsky.pov.scene import analyze

    if not scene.is_file():
        raise PovskyError(f"{scene}: no such scene file")
    analysis = analyze(scene, tuple(library_paths))
    if as_json:
        click.echo(json.dumps(inspection_json(analysis, lights), indent=2, default=str))
    else:
        click.echo(format_inspection(analysis, lights))


@main.command()
@click.argument("scene", type=click.Path(path_type=Path))
@bake_options
@_fail_cleanly
def bake(scene, **kwargs):
    """Render the basis images of SCENE into SCENE.povsky/ (incremental, resumable)."""
    from povsky.bake import bake as run_bake

    result = run_bake(scene, make_bake_options(**kwargs))
    click.echo(result.summary(), err=True)


def _parse_sun(text: str) -> tuple[float, float]:
    try:
        azimuth, elevation = (float(v) for v in text.split(","))
    except ValueError:
        raise PovskyError(f"--sun: expected AZIMUTH,ELEVATION in degrees (azimuth east of "
                          f"north), e.g. 180,45; got {text!r}") from None
    if not -90 <= elevation <= 90:
        raise PovskyError(f"--sun: elevation {elevation} is outside [-90, 90]")
    return azimuth, elevation


@main.command()
@click.argument("scene", type=click.Path(path_type=Path))
@click.option("--sun", required=True, help="AZIMUTH,ELEVATION in degrees.")
@click.option("--sky", "kind", default="clear", show_default=True,
              help="clear (exact CIE, eq. 9), poly or poly:N (eq. 11), overcast (eq. 8).")
@click.option("--cloudiness", "b", type=float, default=1.0, show_default=True,
              help="b in [0,1]: 1 clear, 0 overcast (section 4.4).")
@click.option("--lamps", "lamps_on", is_flag=True, help="Keep the scene's own lamps on.")
@click.option("-o", "--output", type=click.Path(path_type=Path), required=True,
              help="Output EXR (linear).")
@bake_options
@_fail_cleanly
def render(scene, sun, kind, b, lamps_on, output, **kwargs):
    """Render SCENE once directly for one sky, with the bake's settings (for checking)."""
    from povsky.bake import render_light
    from povsky.direct import direct_sky_light

    options = make_bake_options(**kwargs)
    light = direct_sky_light(options, kind, _parse_sun(sun), b, lamps_on)
    path, timings = render_light(scene, options, light, output)
    click.echo(f"rendered {path} in {timings['wall_seconds']:.1f} s "
               f"({'reused' if timings['reused'] else 'rendered'})", err=True)


if __name__ == "__main__":  # pragma: no cover
    main()
