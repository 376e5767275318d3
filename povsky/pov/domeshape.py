"""What a shape's block says, and whether it stands for the sky (:mod:`povsky.pov.domes`).

:func:`read_part` reads what one block adds to an object: its transforms (at the block's top
level) and its flags (``hollow``, ``no_shadow``, a glowing finish, interior ``media``, anything
see-through, a declared texture), never looking into the objects a union holds.
:func:`read_shape` reads a sphere's, box's, plane's or disc's literal parameters.
:func:`judge` puts a shape, the parts around it and the camera together: a sky dome, an
object that hides the sky but is not a dome, or neither (the rules: :mod:`povsky.pov.domes`).
:func:`candidate_text` is the analysis' first look at a shape, before the camera is known.
Transforms are POV-Ray's (``rotate <a, b, c>``: about x, then y, then z); only literal ones
are understood.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from povsky.pov.tokenizer import Token, TokenKind, Value, eval_literal, is_zero

__all__ = ["BIG_DOME", "BIG_SKY", "SHAPES", "WRAPPERS", "Cameras", "Flags", "Part", "Shape",
           "Vec", "Verdict", "affine", "candidate_text", "fmt_point", "judge", "literal_size",
           "read_part", "read_shape", "vec3"]

BIG_DOME = 1000.0  #: a sphere this big around the camera is a sky, whatever it is made of
BIG_SKY = 100.0  #: a hollow, no_shadow or glowing sphere/plane this big is a sky
HORIZONTAL = 0.9  #: |cos| between a sky plane's normal and the up axis, at least
GLOW = 0.3  #: an emission/ambient this bright (any channel) makes an object self-lit

SHAPES = ("sphere", "box", "plane", "disc")
WRAPPERS = frozenset({"object", "union", "merge"})
#: blocks that hold other objects (skipped when reading a wrapper's own modifiers)
_OBJECTS = frozenset({
    *SHAPES, *WRAPPERS, "difference", "intersection", "cylinder", "cone", "torus", "mesh",
    "mesh2", "blob", "height_field", "superellipsoid", "sor", "lathe", "prism", "text",
    "isosurface", "parametric", "polygon", "triangle", "smooth_triangle", "bicubic_patch",
    "julia_fractal", "quadric", "cubic", "quartic", "poly", "polynomial", "sphere_sweep",
    "ovus", "lemon", "light_source", "light_group", "bounded_by", "clipped_by",
})
_TRANSFORMS = frozenset({"scale", "translate", "rotate", "matrix", "transform"})
_SEE_THROUGH = frozenset({"filter", "transmit", "rgbf", "rgbt", "rgbft", "srgbf", "srgbt",
                          "srgbft", "Clear"})
#: words that may open a literal pigment/texture/material (else it is a declared one)
_LITERAL_START = frozenset({
    "pigment", "normal", "finish", "texture", "interior", "color", "colour", "rgb", "srgb",
    "red", "green", "blue", "gray", "grey", "image_map", "uv_mapping", "material_map",
    "agate", "aoi", "average", "boxed", "bozo", "brick", "bumps", "cells", "checker",
    "crackle", "cubic", "cylindrical", "dents", "density_file", "facets", "function",
    "gradient", "granite", "hexagon", "julia", "leopard", "mandel", "marble", "object",
    "onion", "pavement", "pigment_pattern", "planar", "quilted", "radial", "ripples", "slope",
    "spherical", "spiral1", "spiral2", "spotted", "square", "tiles", "tiling", "triangular",
    "waves", "wood", "wrinkles", "x", "y", "z", *_SEE_THROUGH,
})

Vec = np.ndarray


# --- what a block says ----------------------------------------------------------------------


@dataclass
class Flags:
    """What makes an object look like a sky (or not), gathered from its blocks."""

    hollow: bool = False
    no_shadow: bool = False
    glow: str = ""  # "emission 1", "ambient <1, 1, 1>", "emission (not a literal)"
    media: bool = False
    see_through: bool = False
    unread_texture: bool = False  # a declared texture/pigment/material: opacity unknown
    cloud: str = ""  # "O_Cloud1 from skies.inc"

    def add(self, other: Flags) -> None:
        for name in ("hollow", "no_shadow", "media", "see_through", "unread_texture"):
            setattr(self, name, getattr(self, name) or getattr(other, name))
        self.glow = self.glow or other.glow
        self.cloud = self.cloud or other.cloud

    @property
    def sky_like(self) -> bool:
        return bool(self.hollow or self.no_shadow or self.glow or self.cloud)

    @property
    def opaque(self) -> bool | None:
        """True: nothing in it lets light through; None: a declared texture, unknown."""
        if self.see_through or self.cloud:
            return False
        return None if self.unread_texture else True

    def marks(self) -> list[str]:
        return [m for m, on in (("hollow", self.hollow), ("no_shadow", self.no_shadow),
                                (self.glow, bool(self.glow)), (self.cloud, bool(self.cloud)))
                if on]


@dataclass(frozen=True)
class Part:
    """What one block adds to the object it makes: its transforms (in order; value None:
    not a literal) and its flags."""

    transforms: tuple[tuple[str, Value | None], ...]
    flags: Flags


def _fmt(value: Value) -> str:
    if isinstance(value, tuple):
        return "<" + ", ".join(f"{v:g}" for v in value) + ">"
    return f"{value:g}"


def read_part(t: Sequence[Token], pairs: dict[int, int], open_: int, close: int) -> Part:
    """A block's own transforms (at its top level) and flags (also in its texture, finish,
    interior...; never in the objects it holds)."""
    flags = Flags()
    transforms: list[tuple[str, Value | None]] = []
    owners: list[str | None] = []
    j = open_ + 1
    while j < close:
        tok = t[j]
        if tok.kind is TokenKind.PUNCT:
            if tok.text == "{":
                owner = t[j - 1].text if t[j - 1].kind is TokenKind.IDENT else None
                end = pairs.get(j)
                if owner in _OBJECTS and end is not None:
                    j = end + 1
                    continue
                owners.append(owner)
            elif tok.text == "}" and owners:
                owners.pop()
            j += 1
            continue
        if tok.kind is TokenKind.IDENT:
            word = tok.text
            nxt = t[j + 1] if j + 1 < close else None
            if word in _TRANSFORMS and not owners:
                value = eval_literal(t, j + 1)[0] if word in ("scale", "translate",
                                                            "rotate") else None
                transforms.append((word, value))
            elif word == "hollow":
                flags.hollow = not (nxt is not None and (
                    nxt.is_ident("off", "false", "no")
                    or (nxt.kind is TokenKind.NUMBER and float(nxt.text) == 0)))
            elif word == "no_shadow":
                flags.no_shadow = True
            elif word in ("emission", "ambient") and owners and owners[-1] == "finish":
                value, _ = eval_literal(t, j + 1, color=True)
                if value is None:
                    flags.glow = flags.glow or f"{word} (not a literal)"
                elif not is_zero(value) and max(_parts3(value)) >= GLOW:
                    flags.glow = flags.glow or f"{word} {_fmt(value)}"
            elif word == "media":
                flags.media = True
            elif word in _SEE_THROUGH:
                flags.see_through = True
            elif (word in ("texture", "pigment", "material") and nxt is not None
                  and nxt.is_punct("{") and j + 2 < close
                  and t[j + 2].kind is TokenKind.IDENT and t[j + 2].text not in _LITERAL_START):
                flags.unread_texture = True
        j += 1
    return Part(tuple(transforms), flags)


def _parts3(value: Value) -> tuple[float, ...]:
    return value[:3] if isinstance(value, tuple) else (value,)


def vec3(value: Value | None) -> Vec | None:
    if isinstance(value, float | int):
        return np.full(3, float(value))
    if isinstance(value, tuple) and len(value) == 3:
        return np.asarray(value, dtype=float)
    return None


_CONTINUATION = frozenset({"+", "-", "*", "/", ".", "?", "(", "[", "=", "!=", "<=", ">=", "&",
                           "|"})


def _literal(t: Sequence[Token], j: int) -> tuple[Value | None, int]:
    """:func:`~povsky.pov.tokenizer.eval_literal`, quicker for a number or ``<a, b, c>``."""
    n = len(t)
    if j < n and t[j].kind is TokenKind.NUMBER:
        end = j + 1
        value: Value = float(t[j].text)
    elif (j + 6 < n and t[j].is_punct("<") and t[j + 6].is_punct(">")
          and t[j + 2].is_punct(",") and t[j + 4].is_punct(",")
          and all(t[j + m].kind is TokenKind.NUMBER for m in (1, 3, 5))):
        end = j + 7
        value = (float(t[j + 1].text), float(t[j + 3].text), float(t[j + 5].text))
    else:
        return eval_literal(t, j)
    if end < n and t[end].kind is TokenKind.PUNCT and t[end].text in _CONTINUATION:
        return eval_literal(t, j)
    return value, end


def _params(t: Sequence[Token], open_: int, close: int, count: int) -> list[Value] | None:
    """The first ``count`` literal parameters of a shape (``sphere { C, R ...``)."""
    out: list[Value] = []
    j = open_ + 1
    while len(out) < count:
        value, k = _literal(t, j)
        if value is None or k > close:
            return None
        out.append(value)
        j = k + 1 if k < close and t[k].is_punct(",") else k
    return out


def _tuple3(value: Value) -> tuple[float, float, float] | None:
    if isinstance(value, tuple):
        return (value[0], value[1], value[2]) if len(value) == 3 else None
    return (value, value, value)


@dataclass(frozen=True)
class Shape:
    """A shape's literal parameters (plain tuples): sphere (centre, radius), box (low
    corner, high corner), plane (normal, distance), disc (centre, normal, radius)."""

    kind: str
    values: tuple
    file: Path
    line: int


def read_shape(t: Sequence[Token], k: int, close: int) -> Shape | None:
    """The shape whose keyword is ``t[k]`` (its block closes at ``close``), or None when its
    parameters are not literals."""
    kind = t[k].text
    got = _params(t, k + 1, close, {"sphere": 2, "box": 2, "plane": 2, "disc": 3}[kind])
    if got is None:
        return None
    if kind == "box":
        a, b = _tuple3(got[0]), _tuple3(got[1])
        if a is None or b is None:
            return None
        values: tuple = (tuple(map(min, a, b)), tuple(map(max, a, b)))
    elif not isinstance(got[-1], float):
        return None
    else:
        vectors = [_tuple3(v) for v in got[:-1]]
        if any(v is None for v in vectors):
            return None
        last = abs(got[-1]) if kind != "plane" else got[-1]
        values = (*vectors, last)
        if kind in ("plane", "disc") and not any(values[-2]):
            return None
    return Shape(kind, values, t[k].file, t[k].line)


def literal_size(shape: Shape, transforms: Iterable[tuple[str, Value | None]]) -> float:
    """A shape's size from its literal parameters and literal scales (no camera needed):
    never below the smallest radius (half-width, distance) after every literal transform."""
    scale = 1.0
    for word, value in transforms:
        if word == "scale" and value is not None:
            scale *= max(abs(v) for v in _parts3(value))
    if shape.kind == "box":
        low, high = shape.values
        return min(h - lo for lo, h in zip(low, high, strict=True)) / 2 * scale
    return abs(shape.values[-1]) * scale


def candidate_text(t: Sequence[Token], pairs: dict[int, int], k: int) -> str | None:
    """What the analysis says of the shape at ``t[k]`` (its block's braces in ``pairs``)
    judged by its own block alone, before the camera is known: "big glowing sphere (size
    5000, hollow)", or None when it cannot be a sky.  :func:`povsky.pov.domes.find_domes`
    decides."""
    close = pairs.get(k + 1)
    shape = read_shape(t, k, close) if close is not None and t[k].text in SHAPES else None
    if shape is None or close is None:
        return None
    part = read_part(t, pairs, k + 1, close)
    size = literal_size(shape, part.transforms)
    flags = part.flags
    closed = shape.kind in ("sphere", "box")
    if flags.media and not flags.glow:
        return None  # a media container
    if not ((closed and size >= BIG_DOME) or (size >= BIG_SKY and flags.sky_like)):
        return None
    glowing = "glowing " if flags.glow else ""
    extra = "".join(f", {m}" for m in ("hollow", "no_shadow") if getattr(flags, m))
    return f"big {glowing}{shape.kind} (size {size:g}{extra})"


# --- geometry ---------------------------------------------------------------------------------


def _rotation(degrees: Vec) -> np.ndarray:
    """POV-Ray's ``rotate <a, b, c>``: about x by a, then y by b, then z by c."""
    out = np.eye(3)
    for axis, angle in enumerate(np.radians(degrees)):
        c, s = math.cos(angle), math.sin(angle)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        r = np.eye(3)
        r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
        out = r @ out
    return out


def affine(transforms: Iterable[tuple[str, Value | None]]) -> tuple[np.ndarray, Vec] | None:
    """The transforms as ``p -> A p + t``; None when one is not a literal."""
    a, t = np.eye(3), np.zeros(3)
    for word, value in transforms:
        v = vec3(value)
        if v is None or word not in ("scale", "translate", "rotate"):
            return None
        if word == "translate":
            t = t + v
            continue
        m = np.diag(v) if word == "scale" else _rotation(v)
        if word == "scale" and not np.all(v != 0):
            return None
        a, t = m @ a, m @ t
    return a, t


def fmt_point(v: Vec) -> str:
    return "<" + ", ".join(f"{c:.6g}" for c in v + 0.0) + ">"


@dataclass(frozen=True)
class Cameras:
    points: tuple[Vec, ...]
    text: str  # "the camera at <0, 1, -4>"


@dataclass(frozen=True)
class Verdict:
    status: str  # "dome": a sky dome; "stays": hides the sky, not a dome; "no": not a dome
    shape: str  # "sphere radius 5000 (scaled)"
    why: str  # "hollow, emission 1: encloses the camera at <0, 1, -4>"


def judge(shape: Shape, parts: Sequence[Part], cams: Cameras, up: Vec) -> Verdict | None:
    """``shape`` with the ``parts`` around it (its own block first, then outwards) as seen
    from ``cams`` with the unit ``up`` axis: a sky dome, an object that hides the sky but
    is not a dome ("stays"), a near miss worth a word ("no"), or None."""
    flags = Flags()
    transforms: list[tuple[str, Value | None]] = []
    for part in parts:
        flags.add(part.flags)
        transforms.extend(part.transforms)
    if shape.kind in ("sphere", "box") and literal_size(shape, transforms) < BIG_SKY:
        return None  # the common case, decided without numpy
    marks = flags.marks()
    sky = (", ".join(marks) + ": ") if marks else ""
    if flags.media and not flags.glow:
        size = literal_size(shape, transforms)
        if size >= BIG_SKY:
            return Verdict("no", f"{shape.kind} (size {size:g})",
                            "a container of interior media (no glowing finish): it stays, and "
                            "povsky's sky must shine through it")
        return None
    aff = affine(transforms)
    if aff is None:
        size = literal_size(shape, transforms)
        big = size >= BIG_DOME if shape.kind in ("sphere", "box") else False
        if not (big or (size >= BIG_SKY and flags.sky_like)):
            return None
        return Verdict("dome", f"{shape.kind} (size {size:g} from its literal parts)",
                        f"{sky}its transforms are not all literal, so povsky assumes it "
                        "encloses the camera")
    a, t = aff
    scaled = not _is_rotation(a)
    smallest = float(np.linalg.svd(a, compute_uv=False).min())
    if shape.kind in ("sphere", "box"):
        return _judge_closed(shape, a, t, smallest, scaled, flags, sky, cams)
    return _judge_open(shape, a, t, smallest, flags, sky, cams, up)


def _is_rotation(a: np.ndarray) -> bool:
    return bool(np.allclose(a @ a.T, np.eye(3)))


def _judge_closed(shape: Shape, a: np.ndarray, t: Vec, smallest: float, scaled: bool,
                  flags: Flags, sky: str, cams: Cameras) -> Verdict | None:
    inv = np.linalg.inv(a)
    local = [inv @ (p - t) for p in cams.points]
    if shape.kind == "sphere":
        centre, radius = np.asarray(shape.values[0]), shape.values[1]
        size = radius * smallest
        inside = all(np.linalg.norm(q - centre) < radius for q in local)
        text = f"sphere radius {radius:g}" + (f" scaled to {size:g}" if scaled else "")
    else:
        lo, hi = np.asarray(shape.values[0]), np.asarray(shape.values[1])
        size = float(np.min(hi - lo)) / 2 * smallest
        inside = all(bool(np.all((lo < q) & (q < hi))) for q in local)
        text = f"box half-width {size:g}" + (" (scaled)" if scaled else "")
    if size < BIG_SKY or not (inside or size >= BIG_DOME or flags.sky_like):
        return None
    if not inside:
        return Verdict("no", text, f"{sky}does not enclose {cams.text}")
    if flags.sky_like or size >= BIG_DOME:
        return Verdict("dome", text, f"{sky}encloses {cams.text}")
    return Verdict("stays", text, f"encloses {cams.text} but does not look like a sky dome "
                    "(not hollow, no_shadow or glowing)")


def _judge_open(shape: Shape, a: np.ndarray, t: Vec, smallest: float, flags: Flags,
                sky: str, cams: Cameras, up: Vec) -> Verdict | None:
    inv_t = np.linalg.inv(a).T
    if shape.kind == "plane":
        normal, distance = np.asarray(shape.values[0]), shape.values[1]
        m = inv_t @ (normal / np.linalg.norm(normal))
        n_w = m / np.linalg.norm(m)
        d_w = (distance + float(m @ t)) / float(np.linalg.norm(m))
        cos = float(n_w @ up)
        if abs(cos) < HORIZONTAL:
            return None
        height = min((d_w - float(n_w @ p)) / cos for p in cams.points)
        text = f"plane {height:g} above the camera"
    else:
        centre, normal, radius = (np.asarray(shape.values[0]), np.asarray(shape.values[1]),
                                  shape.values[2])
        n_w = inv_t @ normal
        if abs(float(n_w @ up)) < HORIZONTAL * float(np.linalg.norm(n_w)):
            return None
        world = a @ centre + t
        height = min(float((world - p) @ up) for p in cams.points)
        size = radius * smallest
        if size < height:
            return None  # too small to stand for the sky
        text = f"disc radius {size:g}, {height:g} above the camera"
    if height < BIG_SKY:
        return None
    where = f"hangs over {cams.text}"
    if flags.sky_like or height >= BIG_DOME:
        return Verdict("dome", text, f"{sky}{where}")
    if shape.kind == "disc":
        return None
    return Verdict("stays", text, f"{where} but does not look like a sky (not hollow, "
                    "no_shadow or glowing)")
