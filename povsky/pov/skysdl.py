"""SDL for a povsky light: the sky_sphere function pigment, radiosity and background.

The sky is a ``function`` pigment evaluated at the ray direction. POV-Ray wraps function
values modulo 1 before the color_map (``docs/pov-facts.md``), so the function returns the
radiance divided by an upper bound ``K`` of it, clamped into [0, 1], and the color_map ends at
``rgb K``. The
directions of the math frame (x east, y north, z up) are mapped to the scene's axes with the
bake's :class:`~povsky.daylight.frames.SceneFrame`; the sky is zero below the scene's horizon
but for a ``ground`` term (the ground glow, :func:`~povsky.pov.lights.ground_light`): a
constant radiance there, the ``select``'s below-horizon branch.  The bound ``K`` sums every
term's bound, the ground's included, so the function stays in [0, 1] on both sides.

The sun's disc is not sky but a far self-luminous sphere with ``no_radiosity``
(:func:`disc_sdl`): as a sky term its radiance (4.7e4 times the beam's colour) was sampled by
radiosity rays in a radiosity render, a second and very noisy copy of the beam (measured: the
bundled interior's direct render at a 1.5 deg sun was 0.47 relative RMS off).  A sun with a
tint (:class:`~povsky.pov.lights.SunStyle`, the scene's own sun's design) tints its beam and
its disc.  A soft sun
(:class:`~povsky.pov.lights.AreaSun`) gets an ``area_light`` whose axes lie across the sun's
direction (the first horizontal), ``2 D tan(size / 2)`` long at the sun's distance ``D``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from povsky.daylight.frames import SceneFrame
from povsky.pov.lights import ESCAPE_HALF, ESCAPE_MID, Light, SkyTerm
from povsky.pov.quality import Quality
from povsky.pov.templates import fill


def _num(value: float) -> str:
    text = repr(float(value))
    return text if not text.startswith("-") else f"({text})"


#: Distance of the sun's ``parallel`` light source from the origin (scene units): POV-Ray
#: traces shadow rays only as far as the source, so it must lie beyond every object.
SUN_DISTANCE = 1.0e6


def _gradation_sdl(term: SkyTerm) -> str:
    if term.shape == "disc":
        return "1"
    if term.shape == "overcast":
        return "(1 + 2*povsky_up(x, y, z)) / 3"
    a, b = term.gradation
    return f"(1 + {_num(a)}*exp({_num(b)} / max(povsky_up(x, y, z), 1e-9)))"


def _directional_sdl(term: SkyTerm, frame: SceneFrame, index: int) -> tuple[str, str]:
    """(declaration or "", expression) of the term's dependence on ``t = u . direction``."""
    if term.shape == "overcast":
        return "", "1"
    sx, sy, sz = frame.to_scene(term.direction)
    t = f"povsky_dot(x, y, z, {_num(sx)}, {_num(sy)}, {_num(sz)})"
    if term.shape == "disc":
        cos_r = math.cos(math.radians(term.coefficients[0]))
        return "", f"select({t} - {_num(cos_r)}, 0, 1, 1)"
    if term.shape == "poly":
        horner = _num(term.coefficients[-1])
        for coefficient in reversed(term.coefficients[:-1]):
            horner = f"{_num(coefficient)} + povsky_t*({horner})"
        name = f"povsky_poly_{index}"
        return f"#declare {name} = function(povsky_t) {{ {horner} }}", f"{name}({t})"
    c, d, e = term.coefficients
    return "", (f"(1 + {_num(c)}*(exp({_num(d)}*acos(min(max({t}, -1), 1))) - exp({_num(d)}*pi/2))"
                f" + {_num(e)}*pow({t}, 2))")


def _below(light: Light, terms) -> str:
    """The sky's radiance below the horizon (divided by ``light.scale``): the sum of its
    ground terms, "0" without one (the SDL of every other light is unchanged)."""
    weight = sum(t.weight for _, t in terms if t.shape == "ground") / light.scale
    return "0" if weight == 0 else _num(weight)


def _products(light: Light, frame: SceneFrame, terms, declarations: list[str]) -> str:
    products: list[str] = []
    terms = [(i, t) for i, t in terms if t.shape != "ground"]  # below the horizon: _below
    if not terms:
        return "    0"
    for index, term in terms:
        declaration, directional = _directional_sdl(term, frame, index)
        if declaration:
            declarations.append(declaration)
        weight = term.weight / light.scale
        products.append(f"    {_num(weight)} * {_gradation_sdl(term)} * {directional}")
    return "\n  + ".join(products)


def _rgb(value: float, tint) -> str:
    return "<" + ", ".join(_num(value * t) for t in tint) + ">"


def _sun_rgb(value: float, sun) -> str:
    """The colour of a sun of magnitude ``value``: its tint times its own rgb (either may be
    None: a grey ``value`` when both are)."""
    if sun is None or (sun.tint is None and sun.rgb is None):
        return _num(value)
    tint = np.ones(3) if sun.tint is None else np.asarray(sun.tint, dtype=float)
    rgb = np.ones(3) if sun.rgb is None else np.asarray(sun.rgb, dtype=float)
    return _rgb(value, tint * rgb)


#: Directions sampled for the bound of a coloured sky's channels (a Fibonacci sphere's upper
#: half); the bound is their maximum times :data:`_COLOUR_MARGIN`.
_COLOUR_SAMPLES = 40000
_COLOUR_MARGIN = 1.05


@functools.lru_cache(maxsize=1)
def _colour_directions() -> np.ndarray:
    """The :data:`_COLOUR_SAMPLES` directions of :func:`_colour_bounds` (read-only)."""
    n = _COLOUR_SAMPLES
    i = np.arange(n) + 0.5
    z = i / n
    phi = np.pi * (1 + 5 ** 0.5) * i
    r = np.sqrt(1 - z * z)
    u = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)
    u.setflags(write=False)
    return u


@functools.lru_cache(maxsize=512)
def _cached_bounds(turbidity: float, sun: tuple[float, float, float]) -> np.ndarray:
    from povsky.sky.colour import sky_rgb

    g = sky_rgb(_colour_directions(), np.asarray(sun, dtype=float)[None, :], turbidity)
    bounds = _COLOUR_MARGIN * g.max(axis=0)
    bounds.setflags(write=False)
    return bounds


def _colour_bounds(turbidity: float, sun) -> np.ndarray:
    """An upper bound per channel of Preetham's colour factor over the upper hemisphere
    (kept per (turbidity, sun), so a key time the pilot rendered
    small costs nothing again; :func:`warm_colour_bounds` computes many at once)."""
    return _cached_bounds(float(turbidity), tuple(float(v) for v in sun))


def warm_colour_bounds(lights: Sequence[Light], workers: int = 2) -> None:
    """Compute the colour bounds of the coloured ``lights`` on ``workers`` threads ahead of
    writing their SDL (numpy releases the GIL in the bounds' array arithmetic).  The same values
    as one at a time."""
    wanted = list(dict.fromkeys(
        (light.sky_colour, tuple(light.sky_colour_sun)) for light in lights
        if light.sky_colour is not None and light.sky_colour_sun is not None))
    if len(wanted) < 2 or workers < 2:
        return
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=workers) as pool:
        list(pool.map(lambda args: _colour_bounds(*args), wanted))


def _colour_sdl(light: Light, frame: SceneFrame) -> str:
    """The declarations of ``povsky_g0..2(x, y, z)``: Preetham's colour factor per channel
    (:func:`povsky.sky.colour.sky_rgb`, in gamut and of luminance 1) for the light's sun."""
    from povsky.sky.colour import (
        RGB_TO_XYZ,
        XYZ_TO_RGB,
        perez,
        perez_coefficients,
        zenith_chromaticity,
    )

    turbidity = float(light.sky_colour)
    sun = np.asarray(light.sky_colour_sun, dtype=float)
    sun_zenith = float(np.arccos(np.clip(sun[2], -1.0, 1.0)))
    cx, cy = perez_coefficients(turbidity)
    xz, yz = zenith_chromaticity(turbidity, sun_zenith)
    kx = float(xz / perez(1.0, sun_zenith, cx))
    ky = float(yz / perez(1.0, sun_zenith, cy))
    sx, sy, sz = frame.to_scene(tuple(sun))
    gamma = (f"acos(min(max(povsky_dot(x, y, z, {_num(sx)}, {_num(sy)}, {_num(sz)}), -1), 1))")

    # Each quantity is computed once per sky lookup and passed on as an argument (POV-Ray's
    # functions do not share subexpressions): written as nested calls of the functions of
    # (x, y, z) alone, one channel cost ~20 Perez evaluations and a coloured radiosity
    # render 22x the CPU of a grey one (outdoor scene, 80x60 medium); now 2 per channel.
    def perez_sdl(c) -> str:
        a, b, cc, d, e = (float(v) for v in c)
        return (f"(1 + {_num(a)}*exp({_num(b)} / max(PvU, 1e-9)))"
                f" * (1 + {_num(cc)}*exp({_num(d)}*PvG)"
                f" + {_num(e)}*pow(cos(PvG), 2))")

    lines = [f"#declare povsky_gam = function(x, y, z) {{ {gamma} }}",
             f"#declare povsky_cx = function(PvU, PvG) {{ {_num(kx)} * {perez_sdl(cx)} }}",
             f"#declare povsky_cy = function(PvU, PvG) {{ {_num(ky)} * {perez_sdl(cy)} }}"]
    # channel c of X/Y = PvX, Y/Y = 1, Z/Y = PvZ in linear sRGB, clipped at 0
    for c in range(3):
        m0, m1, m2 = (float(v) for v in XYZ_TO_RGB[c])
        lines.append(f"#declare povsky_lin{c} = function(PvX, PvZ) {{ max({_num(m0)}*PvX + "
                     f"{_num(m1)} + {_num(m2)}*PvZ, 0) }}")
    luma = " + ".join(f"{_num(float(RGB_TO_XYZ[1, c]))}*povsky_lin{c}(PvX, PvZ)"
                      for c in range(3))
    lines.append(f"#declare povsky_luma = function(PvX, PvZ) {{ max({luma}, 1e-12) }}")
    share = float(light.sky_colour_share)  # 1 + w (g - 1), w the colour's share

    def shared(c: int) -> str:
        g = f"povsky_gug{c}(povsky_up(x, y, z), povsky_gam(x, y, z))"
        return g if share == 1.0 else f"1 + {_num(share)} * ({g} - 1)"

    for c in range(3):
        lines += [f"#declare povsky_gxz{c} = function(PvX, PvZ) "
                  f"{{ povsky_lin{c}(PvX, PvZ) / povsky_luma(PvX, PvZ) }}",
                  # (x, y) chromaticity -> X/Y, Z/Y
                  f"#declare povsky_gxy{c} = function(PvA, PvB) "
                  f"{{ povsky_gxz{c}(PvA / PvB, (1 - PvA - PvB) / PvB) }}",
                  f"#declare povsky_gug{c} = function(PvU, PvG) "
                  f"{{ povsky_gxy{c}(povsky_cx(PvU, PvG), povsky_cy(PvU, PvG)) }}",
                  f"#declare povsky_g{c} = function(x, y, z) {{ {shared(c)} }}"]
    return "\n".join(lines)


def _coloured_sky_sdl(light: Light, frame: SceneFrame, terms) -> str:
    """A coloured sky: channel c is the clear terms times ``povsky_g<c>`` plus the grey
    (overcast) terms, an ``average`` of three function pigments (so each is scaled by 3),
    each channel divided by its own bound into [0, 1] as the grey sky is."""
    declarations: list[str] = []
    clear = [(i, t) for i, t in terms if t.shape in ("cie", "poly")]
    grey = [(i, t) for i, t in terms if t.shape not in ("cie", "poly")]
    share = float(light.sky_colour_share)  # the factor 1 + w (g - 1): bound 1 + w (max g - 1)
    bounds = 1.0 + share * (_colour_bounds(float(light.sky_colour), light.sky_colour_sun) - 1.0)
    clear_bound = sum(t.bound() for _, t in clear) / light.scale
    grey_bound = sum(t.bound() for _, t in grey) / light.scale
    ux, uy, uz = frame.up
    parts = [f"#declare povsky_up = function(x, y, z) {{ (x*({_num(ux)}) + y*({_num(uy)}) + "
             f"z*({_num(uz)})) / sqrt(x*x + y*y + z*z) }}",
             "#declare povsky_dot = function(x, y, z, sx, sy, sz) "
             "{ (x*sx + y*sy + z*sz) / sqrt(x*x + y*y + z*z) }",
             _colour_sdl(light, frame)]
    for name, group in (("povsky_clear", clear), ("povsky_grey", grey)):
        body = _products(light, frame, group, declarations)
        parts.append(f"#declare {name} = function(x, y, z) {{\n  select(povsky_up(x, y, z), "
                     f"{_below(light, group)}, 0,\n{body}\n  )\n}}")
    entries = []
    for c, channel in enumerate(("<3, 0, 0>", "<0, 3, 0>", "<0, 0, 3>")):
        k = 1.0001 * (clear_bound * float(bounds[c]) + grey_bound)
        k = k if k > 0 else 1.0
        top = channel.replace("3", repr(3 * k))
        entries.append(
            f"    [1 function {{ min(max((povsky_clear(x, y, z) * povsky_g{c}(x, y, z)"
            f" + povsky_grey(x, y, z)) / {k!r}, 0), 1) }}\n"
            f"       color_map {{ [0 rgb 0] [1 rgb {top}] }}]")
    return "\n".join([*parts[:2], *declarations, *parts[2:],
                      "sky_sphere {\n  pigment { average pigment_map {\n" + "\n".join(entries)
                      + "\n  } }\n  emission rgb 1\n}"])


def sky_sphere_sdl(light: Light, frame: SceneFrame) -> str:
    """The ``sky_sphere`` (and the functions it uses) for a light's sky terms; the sun's disc
    terms are objects (:func:`disc_sdl`), not sky."""
    declarations: list[str] = []
    terms = [(i, t) for i, t in enumerate(light.terms) if t.shape != "disc"]
    if not terms:
        return "// no sky: black"
    if light.sky_colour is not None:
        return _coloured_sky_sdl(light, frame, terms)
    products = _products(light, frame, terms, declarations)
    scale = 1.0001 * sum(t.bound() for _, t in terms) / light.scale
    ux, uy, uz = frame.up
    body = fill("sky_sphere.inc", scale=repr(scale), top=repr(scale), up_x=_num(ux),
                up_y=_num(uy), up_z=_num(uz), terms=products, below=_below(light, terms))
    return "\n".join([*declarations, body])


def disc_sdl(light: Light, frame: SceneFrame) -> str:
    """The sun's disc terms as far, self-luminous spheres that camera rays, mirrors and glass
    see but radiosity does not (``no_radiosity``; in a radiosity render a sky term this
    bright would be sampled by radiosity rays as a second, noisy copy of the beam) and that
    cast no shadow (the ``parallel`` light sits at their centre).  A tinted sun tints them."""
    out = []
    for term in light.terms:
        if term.shape != "disc":
            continue
        d = np.asarray(frame.to_scene(term.direction), dtype=float)
        d = d / np.linalg.norm(d)
        cx, cy, cz = (SUN_DISTANCE * float(v) for v in d)
        radius = SUN_DISTANCE * math.tan(math.radians(term.coefficients[0]))
        value = term.weight / light.scale
        rgb = _sun_rgb(value, light.sun)
        out.append(f"sphere {{ <{_num(cx)}, {_num(cy)}, {_num(cz)}>, {_num(radius)}\n"
                   f"  pigment {{ rgb 1 }}\n"
                   f"  finish {{ ambient 0 diffuse 0 specular 0 phong 0 reflection 0 "
                   f"emission rgb {rgb} }}\n"
                   "  no_shadow no_radiosity\n}")
    return ("\n// the sun's disc\n" + "\n".join(out)) if out else ""


def escape_sky_sdl(what: str, frame: SceneFrame) -> str:
    """The sky of an escape render (:func:`povsky.pov.lights.escape_light`): white, or the
    ray's direction in the math frame encoded as ``ESCAPE_MID + ESCAPE_HALF * d`` per channel
    (an ``average`` of three function pigments, so each is scaled by 3)."""
    if what == "throughput":
        return "sky_sphere { pigment { rgb 1 } emission rgb 1 }"
    entries = []
    for axis, channel in zip((frame.east, frame.north, frame.up),
                             ("<3, 0, 0>", "<0, 3, 0>", "<0, 0, 3>"), strict=True):
        ax, ay, az = (float(v) for v in axis)
        entries.append(
            f"    [1 function {{ min(max({ESCAPE_MID!r} + {ESCAPE_HALF!r} * povsky_dot(x, y, z, "
            f"{_num(ax)}, {_num(ay)}, {_num(az)}), 0), 1) }}\n"
            f"       color_map {{ [0 rgb 0] [1 rgb {channel}] }}]")
    return ("#declare povsky_dot = function(x, y, z, sx, sy, sz) "
            "{ (x*sx + y*sy + z*sz) / sqrt(x*x + y*y + z*z) }\n"
            "sky_sphere {\n  pigment { average pigment_map {\n" + "\n".join(entries)
            + "\n  } }\n  emission rgb 1\n}")


def light_include_sdl(light: Light, frame: SceneFrame, quality: Quality, key: str) -> str:
    """The include that follows the rewritten scene: radiosity, black background, the sky.

    In sky layers ``ambient_light 0`` removes the scene's ambient term (a light of its own);
    the lamps layer keeps the scene's ambient_light and has no sky at all.
    """
    if light.escape is not None:
        sky = escape_sky_sdl(light.escape, frame)
    else:
        sky = sky_sphere_sdl(light, frame) if light.terms else "// no sky: black"
    ambient = "" if light.lamps else "  ambient_light 0"
    radiosity = (f"  radiosity {{\n{quality.sdl()}\n  }}" if light.radiosity
                 else "  // radiosity off: direct light only")
    return fill("sky_light.inc", description=light.label or light.kind, key=key,
                ambient_light=ambient, radiosity=radiosity, sky_sphere=sky,
                sun=sun_sdl(light, frame) + disc_sdl(light, frame))


def sun_sdl(light: Light, frame: SceneFrame) -> str:
    """The sun's ``parallel`` light source (empty for a light without the sun)."""
    if light.sun is None:
        return ""
    d = np.asarray(frame.to_scene(light.sun.direction), dtype=float)
    sx, sy, sz = (SUN_DISTANCE * v for v in d)
    colour = light.sun.colour / light.scale
    rgb = _sun_rgb(colour, light.sun)
    area = ("" if light.sun.area is None
            else "\n  " + _area_sdl(light.sun.area, d / np.linalg.norm(d), frame))
    return (f"\nlight_source {{ <{_num(sx)}, {_num(sy)}, {_num(sz)}> color rgb {rgb}\n"
            f"  parallel point_at <0, 0, 0>{area}\n}}")


def _area_sdl(area, d: np.ndarray, frame: SceneFrame) -> str:
    """The ``area_light`` of a soft sun shining from scene direction ``d`` (unit)."""
    e1 = np.cross(frame.up, d)
    if np.linalg.norm(e1) < 1e-9:  # the sun at the zenith
        e1 = np.asarray(frame.east, dtype=float)
    e1 = e1 / np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    e2 = e2 / np.linalg.norm(e2)
    axes = []
    for e, size in zip((e1, e2), area.size_deg, strict=True):
        length = 2.0 * SUN_DISTANCE * math.tan(math.radians(size) / 2.0)
        axes.append("<" + ", ".join(_num(length * float(c)) for c in e) + ">")
    text = f"area_light {axes[0]}, {axes[1]}, {int(area.samples[0])}, {int(area.samples[1])}"
    if area.adaptive is not None:
        text += f" adaptive {int(area.adaptive)}"
    if area.circular:
        text += " circular"
    if area.orient:
        text += " orient"
    return text
