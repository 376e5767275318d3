"""Split a fog into its glow and its attenuation, so each can go to its own layer.

POV-Ray 3.7 (``Trace::ComputeFog``) applies each fog as::

    att  = max(fog_depth_transmittance, transmit)
    out  = (1 - att) colour_fog  +  att ((1 - filter) + filter colour_fog) in

The first term is the fog's glow (no light needed: the constant layer); the second attenuates
whatever light the ray carries (the sky, sun and lamps layers).  A fog of colour
``rgbft <0, 0, 0, 0, transmit>`` has the same ``att`` and no glow; its filter factor
``(1 - f) + f colour`` is a constant per colour channel, which a second fog of the same colour
and filter, no transmit and an infinite distance (``att`` = 1, so no glow either) multiplies
in.  So a layer without the fog's glow gets, for a literal colour:

* ``color rgbft <0, 0, 0, 0, t>`` at the end of the fog block, and
* with a filter, one more statement ``fog { distance 1e30 color rgbft <r, g, b, f, 0> }``.
"""

from __future__ import annotations

from dataclasses import dataclass

from povsky.pov.tokenizer import TokenKind, eval_literal, tokenize

_WORDS = ("color", "colour")
#: how many components each colour model has and which of them are filter and transmit
_MODELS = {"rgb": (3, None, None), "srgb": (3, None, None), "rgbf": (4, 3, None),
           "srgbf": (4, 3, None), "rgbt": (4, None, 3), "srgbt": (4, None, 3),
           "rgbft": (5, 3, 4), "srgbft": (5, 3, 4)}


@dataclass(frozen=True)
class FogColour:
    """A fog's colour as written: rgb, filter, transmit (None: not a literal)."""

    rgb: tuple[float, float, float] | None
    filter: float
    transmit: float

    @property
    def plain(self) -> bool:
        return self.filter == 0 and self.transmit == 0


def fog_colour(body: bytes) -> FogColour | None:
    """The colour of a fog block's body (the text between its braces); the last colour
    statement wins, as in POV-Ray.  None when it is not a literal that can be read (an
    identifier such as ``Gray50`` is taken as a plain colour: FogColour(None, 0, 0))."""
    toks = tokenize(body, "fog")
    found: FogColour | None = FogColour(None, 0.0, 0.0)
    depth = 0
    i = 0
    while i < len(toks):
        t = toks[i]
        if t.is_punct("{"):
            depth += 1
        elif t.is_punct("}"):
            depth -= 1
        elif depth == 0 and (t.is_ident(*_WORDS) or t.is_ident(*_MODELS)):
            j = i + 1 if t.is_ident(*_WORDS) else i
            model = toks[j].text.lower() if j < len(toks) and toks[j].is_ident(*_MODELS) else None
            value, k = eval_literal(toks, j, color=True)
            if value is None:
                # an identifier (colors.inc names are plain rgb) or an expression
                named = j < len(toks) and toks[j].kind is TokenKind.IDENT and model is None
                found = FogColour(None, 0.0, 0.0) if named else None
                i = max(k, j + 1)
                continue
            comps = value if isinstance(value, tuple) else (value, value, value)
            n, fi, ti = _MODELS.get(model or "rgb", (3, None, None))
            if len(comps) < 3:
                return None
            f = float(comps[fi]) if fi is not None and fi < len(comps) else 0.0
            tr = float(comps[ti]) if ti is not None and ti < len(comps) else 0.0
            found = FogColour((float(comps[0]), float(comps[1]), float(comps[2])), f, tr)
            i = k
            continue
        elif depth == 0 and found is not None and t.is_ident("filter", "transmit"):
            value, k = eval_literal(toks, i + 1)
            if not isinstance(value, float):
                return None
            if t.is_ident("filter"):
                found = FogColour(found.rgb, value, found.transmit)
            else:
                found = FogColour(found.rgb, found.filter, value)
            i = k
            continue
        i += 1
    return found


def glowless(colour: FogColour) -> tuple[str, str]:
    """(text to append inside the fog block, statement to add after it) that keep the fog's
    attenuation and drop its glow (see the module docstring)."""
    inside = f" color rgbft <0, 0, 0, 0, {colour.transmit:.9g}> "
    if colour.filter == 0:
        return inside, ""
    r, g, b = colour.rgb or (0.0, 0.0, 0.0)
    after = (f" fog {{ distance 1e30 color rgbft <{r:.9g}, {g:.9g}, {b:.9g}, "
             f"{colour.filter:.9g}, 0> }} ")
    return inside, after
