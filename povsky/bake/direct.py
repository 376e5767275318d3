"""Direct (ground-truth) lights for ``povsky render``: the sky itself for one sun."""

from __future__ import annotations

import numpy as np

from povsky.bake.context import BakeOptions
from povsky.daylight.frames import compass_to_math
from povsky.daylight.photometry import beam_colour
from povsky.errors import ParameterError, PovskyError
from povsky.pov.lights import Light, direct_light
from povsky.sky.fit import fit_indicatrix
from povsky.sky.models import indicatrix, parse_sky_model
from povsky.sky.scales import sky_scales


def direct_sky_light(options: BakeOptions, kind: str, sun: tuple[float, float], b: float,
                     lamps: bool = False, with_sun: bool = False,
                     sky_colour: str = "none") -> Light:
    """The light of a direct render: ``kind`` is clear, overcast, poly, poly:N or cie:N.

    ``cie:N``: the exact CIE general sky N (1..15) whatever the bake's model (the ground truth
    of a frame composed with ``sky_model="cie:N"``, :mod:`povsky.sky.anysky`).

    It is scaled exactly as the compositor scales the basis (``weights.sky_scales``), so a
    composite and a direct render of the same sky are comparable pixel for pixel.
    ``with_sun`` adds the sun's beam (gensky, scaled by b) and its disc: the ground truth of
    a composite with the sun (:mod:`povsky.bake.sun`).  ``sky_colour="preetham"``: the clear
    sky in Preetham's colour and the sun in its own (:mod:`povsky.sky.colour`, at the default
    turbidity the bake's weights use), the overcast part grey: the ground truth of a colour
    composite.  The clear part takes the sky's colour share
    (:func:`povsky.sky.colour.cie_colour_share`): an overcast CIE type (1-5) stays neutral
    (its sun keeps its colour), a partly cloudy one (6-10) takes half of Preetham's colour.
    """
    from povsky.sky.colour import check_sky_colour, cie_colour_share, sun_rgb
    from povsky.sky.scales import DEFAULT_TURBIDITY

    colour = check_sky_colour(sky_colour) != "none"
    sky = parse_sky_model(options.sky)
    sun_vector = compass_to_math(*sun)
    name, _, order_text = kind.partition(":")
    if name == "cie":
        try:
            sky = parse_sky_model(kind)
        except PovskyError as exc:
            raise ParameterError("sky", str(exc)) from None
        name, order_text = "clear", ""
    if name not in ("clear", "overcast", "poly") or (order_text and name != "poly"):
        raise ParameterError("sky", "expected clear, overcast, poly, poly:N or cie:N; got "
                             f"{kind!r}")
    if name == "overcast":
        b = 0.0
    polynomial = None
    if name == "poly":
        try:
            order = int(order_text) if order_text else options.order
        except ValueError:
            raise ParameterError("sky", f"poly:N needs a whole number N; got {kind!r}") from None
        polynomial = fit_indicatrix(lambda t: indicatrix(sky, t), order, options.fit)
    clear, overcast = sky_scales(sky, np.atleast_2d(sun_vector), np.atleast_1d(float(b)))
    beam = float(beam_colour(sun[1], b, sky)) if with_sun else 0.0
    return direct_light(sky, polynomial, sun_vector, float(clear[0]), float(overcast[0]),
                        lamps_gain=int(lamps), beam_colour=beam,
                        sky_colour=DEFAULT_TURBIDITY if colour else None,
                        sun_rgb=sun_rgb(90.0 - sun[1], DEFAULT_TURBIDITY) if colour else None,
                        sky_colour_share=cie_colour_share(sky))


def direct_frame_light(skies, i: int, sun_vector, b: float = 1.0, *, beam: float = 0.0,
                       sky_colour: str = "none", turbidity: float | None = None,
                       lamps: bool = False) -> Light:
    """The direct render of frame ``i`` of ``skies`` (a
    :class:`povsky.sky.anysky.FrameSkies`): exactly the sky the compositor fits for it
    (:func:`povsky.sky.anysky.frame_targets`), in colour or grey, and its sun.

    The sky is the frame's CIE-form sky (a CIE type, or a weather file's Perez sky,
    :attr:`povsky.sky.perez.PerezSky.cie`) with the frame's scales: its absolute
    ``FrameSkies.scales`` (kcd/m^2) when given, else :func:`povsky.sky.scales.sky_scales` of
    the type for the cloudiness ``b``.  ``sky_colour="preetham"``: the clear part in
    Preetham's colour times the frame's colour share (:meth:`FrameSkies.shares`: a weather
    frame's clearness, a CIE type's group), the overcast part grey, and the sun in its own
    colour (:func:`povsky.sky.colour.sun_rgb` at ``turbidity``, default the bake's
    :data:`povsky.sky.scales.DEFAULT_TURBIDITY`), as :meth:`povsky.bake.bakedir.Bake.beam_colours`
    colours the composite's beam.  ``beam``: the direct normal illuminance in klux (a weather
    frame's DNI x efficacy; 0: no sun) drawn as the beam ``E_n / pi`` and its disc.
    ``sun_vector``: the frame's sun, math frame."""
    from povsky.daylight.frames import math_to_compass
    from povsky.sky.colour import check_sky_colour, sun_rgb
    from povsky.sky.scales import DEFAULT_TURBIDITY

    colour = check_sky_colour(sky_colour) != "none"
    t = DEFAULT_TURBIDITY if turbidity is None else float(turbidity)
    s = np.asarray(sun_vector, dtype=float).reshape(3)
    s = s / np.linalg.norm(s)
    sky = skies.sky(i)
    if skies.scales is not None:
        clear, overcast = (float(v) for v in skies.scales[i])
    else:
        c, o = sky_scales(sky, s[None, :], np.atleast_1d(float(b)), turbidity=t)
        clear, overcast = float(c[0]), float(o[0])
    _, elevation = math_to_compass(s)
    beam_c = float(beam) / np.pi if beam > 0 and float(elevation) > 0 else 0.0
    return direct_light(sky, None, s, clear, overcast, lamps_gain=int(lamps),
                        beam_colour=beam_c, sky_colour=t if colour else None,
                        sun_rgb=sun_rgb(90.0 - float(elevation), t) if colour else None,
                        sky_colour_share=float(skies.shares()[i]) if colour else 1.0)
