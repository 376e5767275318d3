"""The parts of a ``light_source`` or ``camera`` block, read from its tokens (no evaluation).

:func:`light_body` splits a light's body into its location expression, its colour, its
modifiers (``parallel``, ``point_at``, ``area_light`` and its options...) and its transforms,
each with its token span and source text, so that :mod:`povsky.pov.scenesun` can evaluate
them: literals in Python, anything else by POV-Ray itself (the probe).  :func:`camera_body`
does the same for a camera's ``location``, ``look_at`` and transforms.

POV-Ray's rules these follow (measured with POV-Ray 3.7.0.10):

* a transform in a light_source applies to what has been parsed before it: the location
  always (it comes first), ``point_at`` and ``area_light`` axes only when they come before
  the transform;
* a ``parallel`` light without ``point_at`` points at ``<0, 0, 1>`` (transformed by every
  transform of the block).

The expression reader only finds where an expression ends (operands, ``+ - * /``,
``? :``, calls, ``[]`` and ``.x``, vectors ``< >``, parentheses); POV-Ray evaluates it.
A body with directives (``#if`` ... inside the block) is not read (:attr:`Body.problem`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from povsky.pov.tokenizer import Token, TokenKind, Value, eval_literal

__all__ = ["Body", "Expr", "Transform", "camera_body", "expression_end", "light_body"]

#: Keywords of a light_source body after its colour (POV-Ray 3.7 documentation).
LIGHT_KEYWORDS = frozenset({
    "parallel", "spotlight", "cylinder", "shadowless", "point_at", "radius", "falloff",
    "tightness", "area_light", "adaptive", "jitter", "circular", "orient", "area_illumination",
    "fade_distance", "fade_power", "media_interaction", "media_attenuation", "looks_like",
    "projected_through", "photons", "translate", "rotate", "scale", "matrix", "transform",
    "inverse",
})
_TRANSFORMS = frozenset({"translate", "rotate", "scale", "matrix", "transform"})
#: Light keywords followed by one expression.
_ONE_EXPR = frozenset({"point_at", "radius", "falloff", "tightness", "adaptive",
                       "fade_distance", "fade_power"})
#: Light keywords followed by an optional boolean.
_OPTIONAL_BOOL = frozenset({"media_interaction", "media_attenuation", "area_illumination"})
_BOOL_WORDS = frozenset({"on", "off", "true", "false", "yes", "no"})
_BINARY = frozenset({"+", "-", "*", "/", "?", ":", "&", "|", "=", "!=", "<=", ">="})
_COLOR_WORDS = ("color", "colour")


class NotExpressionError(Exception):
    """The tokens at a position do not start an expression this reader understands."""


def _matching(tokens: Sequence[Token], i: int, stop: int, opening: str, closing: str) -> int:
    """Index after the ``closing`` that matches the ``opening`` at ``tokens[i]``."""
    depth = 0
    for j in range(i, stop):
        if tokens[j].is_punct(opening):
            depth += 1
        elif tokens[j].is_punct(closing):
            depth -= 1
            if depth == 0:
                return j + 1
    raise NotExpressionError


def _postfix(tokens: Sequence[Token], i: int, stop: int) -> int:
    while i < stop:
        if tokens[i].is_punct("["):
            i = _matching(tokens, i, stop, "[", "]")
        elif tokens[i].is_punct(".") and i + 1 < stop and tokens[i + 1].kind is TokenKind.IDENT:
            i += 2
        else:
            return i
    return i


def _operand(tokens: Sequence[Token], i: int, stop: int) -> int:
    if i >= stop:
        raise NotExpressionError
    tok = tokens[i]
    if tok.kind is TokenKind.PUNCT and tok.text in ("+", "-", "!"):
        return _operand(tokens, i + 1, stop)
    if tok.kind in (TokenKind.NUMBER, TokenKind.STRING):
        return i + 1
    if tok.is_punct("("):
        return _postfix(tokens, _matching(tokens, i, stop, "(", ")"), stop)
    if tok.is_punct("<"):
        j = i + 1
        while True:
            j = _expression(tokens, j, stop)
            if j < stop and tokens[j].is_punct(","):
                j += 1
                continue
            if j < stop and tokens[j].is_punct(">"):
                return _postfix(tokens, j + 1, stop)
            raise NotExpressionError
    if tok.kind is TokenKind.IDENT and tok.text not in LIGHT_KEYWORDS:
        j = i + 1
        if j < stop and tokens[j].is_punct("("):
            j = _matching(tokens, j, stop, "(", ")")
        return _postfix(tokens, j, stop)
    raise NotExpressionError


def _expression(tokens: Sequence[Token], i: int, stop: int) -> int:
    j = _operand(tokens, i, stop)
    while j < stop and tokens[j].kind is TokenKind.PUNCT and tokens[j].text in _BINARY:
        j = _operand(tokens, j + 1, stop)
    return j


def expression_end(tokens: Sequence[Token], i: int, stop: int) -> int:
    """Index after the expression that starts at ``tokens[i]`` (NotExpressionError if none)."""
    return _expression(tokens, i, stop)


@dataclass(frozen=True)
class Expr:
    """An expression of the block: tokens ``[first, stop)``, its source text, and its value
    when it is a literal (:func:`povsky.pov.tokenizer.eval_literal`)."""

    first: int
    stop: int
    text: str
    value: Value | None


@dataclass(frozen=True)
class Transform:
    """A transform of the block (``translate V``, ``rotate V``, ... as source text)."""

    index: int  # token index of its keyword
    text: str
    literal: bool


@dataclass
class Body:
    """What :func:`light_body` / :func:`camera_body` read from a block."""

    location: Expr | None = None
    colour: str = ""  # the colour's source text, without a leading color/colour keyword
    colour_value: Value | None = None  # when a literal rgb colour
    colour_literal: bool = False
    flags: set[str] = field(default_factory=set)
    #: keyword -> (its token index, its expressions)
    items: dict[str, tuple[int, tuple[Expr, ...]]] = field(default_factory=dict)
    transforms: list[Transform] = field(default_factory=list)
    reference: str | None = None  # ``light_source { Name ... }``: a declared light
    problem: str | None = None  # why the body could not be read

    def after(self, index: int) -> list[Transform]:
        """The transforms that follow token ``index`` (they apply to what it set)."""
        return [t for t in self.transforms if t.index > index]


class _Reader:
    def __init__(self, tokens: Sequence[Token], data: bytes, open_: int, close: int):
        self.t = tokens
        self.data = data
        self.first = open_ + 1
        self.stop = close

    def text(self, first: int, stop: int) -> str:
        if first >= stop:
            return ""
        return self.data[self.t[first].start:self.t[stop - 1].end].decode("latin-1")

    def expr(self, i: int) -> Expr:
        end = expression_end(self.t, i, self.stop)
        value, k = eval_literal(self.t, i)
        return Expr(i, end, self.text(i, end), value if k == end else None)

    def skip_block(self, i: int) -> int:
        """Index after a ``{ ... }`` starting at ``i`` (or ``i`` when there is none)."""
        if i < self.stop and self.t[i].is_punct("{"):
            return _matching(self.t, i, self.stop, "{", "}")
        return i

    def transform(self, body: Body, i: int) -> int:
        """Read the transform whose keyword is at ``i``; return the index after it."""
        word = self.t[i].text
        if word == "transform":
            j = i + 1
            if j < self.stop and self.t[j].is_punct("{"):
                end = self.skip_block(j)
            elif j < self.stop and self.t[j].kind is TokenKind.IDENT:
                end = j + 1
            else:
                raise NotExpressionError
            body.transforms.append(Transform(i, self.text(i, end), False))
            return end
        e = self.expr(i + 1)
        body.transforms.append(Transform(i, f"{word} {e.text}", e.value is not None))
        return e.stop


def _has_directive(tokens: Sequence[Token], first: int, stop: int) -> bool:
    return any(tokens[j].kind is TokenKind.DIRECTIVE for j in range(first, stop))


def light_body(tokens: Sequence[Token], data: bytes, open_: int, close: int,
               declared_lights: frozenset[str] = frozenset()) -> Body:
    """Read the light_source body between the braces at token indices ``open_``/``close``.

    ``declared_lights``: names of ``#declare``d light_sources; a body starting with one of
    them (or with a lone identifier followed by a transform) is a :attr:`Body.reference`.
    """
    r = _Reader(tokens, data, open_, close)
    body = Body()
    t, i, stop = tokens, r.first, r.stop
    if _has_directive(t, i, stop):
        body.problem = "directives inside the light_source block"
        return body
    if i >= stop:
        body.problem = "an empty light_source block"
        return body
    if t[i].kind is TokenKind.IDENT and (
            t[i].text in declared_lights
            or i + 1 == stop or t[i + 1].is_ident(*_TRANSFORMS, *LIGHT_KEYWORDS)):
        body.reference = t[i].text
        i += 1
    else:
        try:
            body.location = r.expr(i)
        except NotExpressionError:
            body.problem = "its location is not an expression povsky can read"
            return body
        i = body.location.stop
        if i < stop and t[i].is_punct(","):
            i += 1
        j = i
        while j < stop and not t[j].is_ident(*LIGHT_KEYWORDS):
            if t[j].is_punct("{"):
                break
            j += 1
        colour = i + 1 if i < j and t[i].is_ident(*_COLOR_WORDS) else i
        body.colour = r.text(colour, j)
        model = t[colour].text if colour < j and t[colour].kind is TokenKind.IDENT else ""
        if model in ("", "rgb", "rgbf", "rgbt", "rgbft"):
            value, k = eval_literal(t, colour, color=True)
            if value is not None and k == j:
                body.colour_value, body.colour_literal = value, True
        i = j
    try:
        _modifiers(r, body, i)
    except NotExpressionError:
        body.problem = "a modifier povsky cannot read"
    return body


def _modifiers(r: _Reader, body: Body, i: int) -> None:
    t, stop = r.t, r.stop
    while i < stop:
        tok = t[i]
        if tok.is_punct("{"):
            i = r.skip_block(i)
            continue
        if tok.kind is not TokenKind.IDENT:
            i += 1
            continue
        word = tok.text
        if word in _TRANSFORMS:
            i = r.transform(body, i)
        elif word == "area_light":
            exprs, j = [], i + 1
            for n in range(4):
                e = r.expr(j)
                exprs.append(e)
                j = e.stop
                if n < 3 and j < stop and t[j].is_punct(","):
                    j += 1
            body.items[word] = (i, tuple(exprs))
            i = j
        elif word in _ONE_EXPR:
            e = r.expr(i + 1)
            body.items[word] = (i, (e,))
            i = e.stop
        elif word in _OPTIONAL_BOOL:
            body.flags.add(word)
            j = i + 1
            if j < stop and (t[j].is_ident(*_BOOL_WORDS) or t[j].kind is TokenKind.NUMBER):
                body.items[word] = (i, (r.expr(j),) if t[j].kind is TokenKind.NUMBER
                                    else (Expr(j, j + 1, t[j].text, None),))
                j += 1
            i = j
        elif word in ("looks_like", "projected_through", "photons"):
            body.flags.add(word)
            i = r.skip_block(i + 1)
        else:
            if word in LIGHT_KEYWORDS:
                body.flags.add(word)
            i += 1


def camera_body(tokens: Sequence[Token], data: bytes, open_: int, close: int,
                declared_cameras: frozenset[str] = frozenset()) -> Body:
    """Read a camera's ``location``, ``look_at`` and transforms (other items are skipped);
    a body starting with a declared camera's name is a :attr:`Body.reference`."""
    r = _Reader(tokens, data, open_, close)
    body = Body()
    t, i, stop = tokens, r.first, r.stop
    if _has_directive(t, i, stop):
        body.problem = "directives inside the camera block"
        return body
    if i < stop and t[i].kind is TokenKind.IDENT and t[i].text in declared_cameras:
        body.reference = t[i].text
    try:
        while i < stop:
            tok = t[i]
            if tok.is_punct("{"):
                i = r.skip_block(i)
            elif tok.is_ident("location", "look_at"):
                e = r.expr(i + 1)
                body.items[tok.text] = (i, (e,))
                if tok.text == "location":
                    body.location = e
                i = e.stop
            elif tok.is_ident(*_TRANSFORMS):
                i = r.transform(body, i)
            else:
                i += 1
    except NotExpressionError:
        body.problem = "a camera item povsky cannot read"
    return body
