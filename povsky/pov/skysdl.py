"""SDL for a povsky light: the sky_sphere function pigment, radiosity and background.

The sky is a ``function`` pigment evaluated at the ray direction. POV-Ray wraps function
values modulo 1 before the color_map (FACTS.md), so the function returns the radiance divided
by an upper bound ``K`` of it, clamped into [0, 1], and the color_map ends at ``rgb K``. The
directions of the math frame (x east, y north, z up) are mapped to the scene's axes with the
bake's :class:`~povsky.daylight.frames.SceneFrame`; the sky is zero below the scene's horizon.
"""

from __future__ import annotations

import math

from povsky.daylight.frames import SceneFrame
from povsky.pov.lights import Light, SkyTerm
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


def sky_sphere_sdl(light: Light, frame: SceneFrame) -> str:
    """The ``sky_sphere`` (and the functions it uses) for a light with sky terms."""
    declarations: list[str] = []
    products: list[str] = []
    for index, term in enumerate(light.terms):
        declaration, directional = _directional_sdl(term, frame, index)
        if declaration:
            declarations.append(declaration)
        weight = term.weight / light.scale
        products.append(f"    {_num(weight)} * {_gradation_sdl(term)} * {directional}")
    scale = 1.0001 * light.bound() / light.scale
    ux, uy, uz = frame.up
    body = fill("sky_sphere.inc", scale=repr(scale), up_x=_num(ux), up_y=_num(uy), up_z=_num(uz),
                terms="\n  + ".join(products))
    return "\n".join([*declarations, body])


def light_include_sdl(light: Light, frame: SceneFrame, quality: Quality, key: str) -> str:
    """The include that follows the rewritten scene: radiosity, black background, the sky.

    In sky layers ``ambient_light 0`` removes the scene's ambient term (a light of its own);
    the lamps layer keeps the scene's ambient_light and has no sky at all.
    """
    sky = sky_sphere_sdl(light, frame) if light.terms else "// no sky: black"
    ambient = "" if light.lamps else "  ambient_light 0"
    radiosity = (f"  radiosity {{\n{quality.sdl()}\n  }}" if light.radiosity
                 else "  // radiosity off: direct light only")
    return fill("sky_light.inc", description=light.label or light.kind, key=key,
                ambient_light=ambient, radiosity=radiosity, sky_sphere=sky,
                sun=sun_sdl(light, frame))


def sun_sdl(light: Light, frame: SceneFrame) -> str:
    """The sun's ``parallel`` light source (empty for a light without the sun)."""
    if light.sun is None:
        return ""
    sx, sy, sz = (SUN_DISTANCE * v for v in frame.to_scene(light.sun.direction))
    colour = light.sun.colour / light.scale
    return (f"\nlight_source {{ <{_num(sx)}, {_num(sy)}, {_num(sz)}> color rgb {_num(colour)}\n"
            f"  parallel point_at <0, 0, 0>\n}}")
