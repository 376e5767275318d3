"""The coloured sky's SDL (povsky.pov.skysdl): Preetham's colour factor costs two Perez
evaluations per channel and sky lookup, not ~20 (POV-Ray's functions share no
subexpressions: a coloured radiosity render took 22x the CPU of a grey one, 4.3x less now; the
rendered pixels are the same, tests/compose/test_colour_outdoor.py checks them against
Python's colour)."""

from __future__ import annotations

import re
from functools import cache

import numpy as np

from povsky.bake.context import BakeOptions
from povsky.bake.direct import direct_sky_light
from povsky.daylight.frames import SceneFrame
from povsky.pov.skysdl import sky_sphere_sdl


def _evaluations(sdl: str, top: str, target: str) -> int:
    """How often evaluating the SDL function ``top`` once evaluates ``target`` (each call in
    a body evaluates the callee once; arguments are evaluated once, as POV-Ray does)."""
    bodies = dict(re.findall(r"#declare (\w+) = function\([^)]*\) \{(.*?)\}\s*$", sdl,
                             re.MULTILINE))

    @cache
    def count(name: str) -> int:
        if name == target:
            return 1
        return sum(count(c) for c in re.findall(r"\b(povsky_\w+)\(", bodies.get(name, "")))

    return count(top)


def test_each_channel_evaluates_the_chromaticity_once():
    light = direct_sky_light(BakeOptions(size=(8, 6)), "clear", (200.0, 30.0), 1.0,
                             with_sun=True, sky_colour="preetham")
    sdl = sky_sphere_sdl(light, SceneFrame.make(np.array([0.0, 0.0, 1.0])))
    for c in range(3):
        assert len(re.findall(rf"\bpovsky_g{c}\(x, y, z\)", sdl)) == 1  # the channel's pigment
        for f in ("povsky_cx", "povsky_cy", "povsky_gam"):
            assert _evaluations(sdl, f"povsky_g{c}", f) == 1, (c, f)


def test_colour_bounds_on_threads_are_the_bounds_one_at_a_time():
    """:func:`warm_colour_bounds` computes a pilot's bounds on two threads ahead of its SDL:
    the same values, so the same SDL and the same image keys, as one light after another."""
    from povsky.pov import skysdl

    lights = [direct_sky_light(BakeOptions(size=(8, 6)), "clear", (az, el), 1.0,
                               with_sun=True, sky_colour="preetham")
              for az, el in ((90.0, 5.0), (135.0, 30.0), (180.0, 60.0), (250.0, 12.0))]
    frame = SceneFrame.make(np.array([0.0, 0.0, 1.0]))
    skysdl._cached_bounds.cache_clear()
    alone = [sky_sphere_sdl(light, frame) for light in lights]
    skysdl._cached_bounds.cache_clear()
    skysdl.warm_colour_bounds(lights, workers=2)
    assert skysdl._cached_bounds.cache_info().currsize == len(lights)
    assert [sky_sphere_sdl(light, frame) for light in lights] == alone
    # a bound is read-only: a caller cannot change what the next light's SDL gets
    bound = skysdl._colour_bounds(lights[0].sky_colour, lights[0].sky_colour_sun)
    assert not bound.flags.writeable
