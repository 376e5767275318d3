"""A tokenizer for POV-Ray SDL, and token-level structure helpers.

The tokenizer works on the file's bytes decoded as Latin-1, so that every character is
exactly one byte: a token's ``start``/``end`` are byte offsets into the file, and the
rewriter can splice the original bytes, keeping everything it does not change.

Lexical rules, as measured with POV-Ray 3.7.0.10 (see the report in ``povsky.pov``):

* ``// ...`` runs to the end of the line; a ``/*`` inside it starts nothing.
* ``/* ... */`` block comments **nest**; inside one, ``//`` and ``"`` have no meaning
  (``/* // */ sphere {...}`` renders the sphere).
* Strings are ``"..."`` with backslash escapes (``\\"`` does not end the string); they may
  span lines. An unterminated string or block comment is an error (``PovskyError`` naming
  ``file:line`` of the opening quote or ``/*``).
* ``#`` followed (optionally after blanks) by a word is a directive token (``#declare``).

Everything else is numbers, identifiers/keywords and punctuation. Characters POV-Ray would
reject are returned as single-character punctuation: POV-Ray reports them itself.
"""

from __future__ import annotations

import bisect
import re
from collections import OrderedDict
from collections.abc import Sequence
from enum import StrEnum
from pathlib import Path
from typing import NamedTuple

from povsky.errors import PovskyError

__all__ = [
    "TokenKind",
    "Token",
    "tokenize",
    "clear_token_cache",
    "decode_string",
    "match_braces",
    "eval_literal",
    "is_zero",
    "OPENING_DIRECTIVES",
]


class TokenKind(StrEnum):
    """The lexical class of a token."""

    IDENT = "ident"  # identifiers and keywords
    NUMBER = "number"
    STRING = "string"  # text includes the quotes; Token.value is the decoded string
    DIRECTIVE = "directive"  # '#declare' etc.; Token.value is the lower-case word
    PUNCT = "punct"
    COMMENT = "comment"  # only returned with keep_comments=True
    DATA = "data"  # a run of >= 32 numbers joined by ',', '<', '>' (mesh data), as one token


class _Lines:
    """Byte offset -> (line, column), 1-based; shared by a file's tokens."""

    __slots__ = ("_starts",)

    def __init__(self, text: str) -> None:
        self._starts = [0] + [m.end() for m in re.finditer("\n", text)]

    def at(self, offset: int) -> tuple[int, int]:
        idx = bisect.bisect_right(self._starts, offset) - 1
        return idx + 1, offset - self._starts[idx] + 1


class Token(NamedTuple):
    """One token: its kind, source text, byte span and file; ``line``/``col`` (1-based) are
    computed on demand from the file's line table."""

    kind: TokenKind
    text: str
    start: int
    end: int
    file: Path
    lines: _Lines

    @property
    def line(self) -> int:
        """1-based line of the token's first byte."""
        return self.lines.at(self.start)[0]

    @property
    def col(self) -> int:
        """1-based column (in bytes) of the token's first byte."""
        return self.lines.at(self.start)[1]

    @property
    def value(self) -> str | float:
        """Decoded value: a string's contents, a number, a directive's name, else the text."""
        if self.kind is TokenKind.STRING:
            return decode_string(self.text[1:-1])
        if self.kind is TokenKind.NUMBER:
            return float(self.text)
        if self.kind is TokenKind.DIRECTIVE:
            return self.text[1:].strip().lower()
        return self.text

    @property
    def where(self) -> str:
        """``file:line`` for messages."""
        return f"{self.file}:{self.line}"

    def is_punct(self, text: str) -> bool:
        """True if this token is the punctuation ``text``."""
        return self.kind is TokenKind.PUNCT and self.text == text

    def is_ident(self, *names: str) -> bool:
        """True if this token is an identifier/keyword among ``names``."""
        return self.kind is TokenKind.IDENT and self.text in names

    def is_directive(self, *names: str) -> bool:
        """True if this token is one of the directives ``names`` (without the ``#``)."""
        return self.kind is TokenKind.DIRECTIVE and self.value in names


#: A number inside mesh data.  Everything in the data pattern is atomic/possessive: a number
#: or separator run can only end one way, so the regex never backtracks into it.  The
#: backtracking form (``[0-9]+\.?[0-9]*`` etc.) matched the same text but, each time a run of
#: numbers turned out shorter than 32 (every CAD ``cylinder { <...>, <...>, r }``), it retried
#: every way of splitting every digit string: seconds per 100 KB of integer coordinates.
_NUM = r"[-+]?+(?>[0-9]++\.?+[0-9]*+|\.[0-9]++)(?>[eE][+-]?+[0-9]++)?+"
#: A run of >= 32 numbers joined by ',', '<', '>' (and blanks): mesh data, one DATA token.
_DATA = r"(?>" + _NUM + r"(?>[ \t\r\n]*+[,<>])++[ \t\r\n]*+){32,}"
_MASTER = re.compile(
    r"""
     (?P<data>{_DATA})
    |(?P<ws>[ \t\r\n\f\v]+)
    |(?P<ident>[A-Za-z_][A-Za-z0-9_]*)
    |(?P<number>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)
    |(?P<line_comment>//[^\n]*)
    |(?P<block_comment>/\*)
    |(?P<string>"[^"\\]*(?:\\.[^"\\]*)*")
    |(?P<bad_string>")
    |(?P<directive>\#[ \t]*[A-Za-z_][A-Za-z0-9_]*)
    |(?P<punct><=|>=|!=|.)
    """.replace("{_DATA}", _DATA),
    re.VERBOSE | re.DOTALL,
)
_KIND = {
    "ident": TokenKind.IDENT, "number": TokenKind.NUMBER, "punct": TokenKind.PUNCT,
    "directive": TokenKind.DIRECTIVE, "string": TokenKind.STRING, "data": TokenKind.DATA,
}
_COMMENT_MARK = re.compile(r"/\*|\*/")
_ESCAPES = {
    "\\": "\\", '"': '"', "'": "'", "n": "\n", "t": "\t", "r": "\r",
    "a": "\a", "b": "\b", "f": "\f", "v": "\v",
}
_BOM = "\xef\xbb\xbf"


def decode_string(body: str) -> str:
    """Decode a string literal's body (Latin-1 view of the bytes) into text.

    Known backslash escapes are replaced; unknown ones are kept as written (POV-Ray warns
    and keeps them). The bytes are then read as UTF-8 (undecodable bytes kept as surrogate
    escapes), so file names round-trip.
    """
    out: list[str] = []
    i = 0
    while i < len(body):
        ch = body[i]
        if ch == "\\" and i + 1 < len(body):
            nxt = body[i + 1]
            out.append(_ESCAPES.get(nxt, "\\" + nxt))
            i += 2
        else:
            out.append(ch)
            i += 1
    return "".join(out).encode("latin-1", "replace").decode("utf-8", "surrogateescape")


#: Token lists of recently tokenized sources, by (source, file, keep_comments): the analyses
#: of one ``inspect``/``bake`` (scene, domes, scene suns, lights, rewrite) each read every
#: file, and tokenizing a 10 MB include once is enough.  Bounded by the kept tokens (about
#: 180 bytes each: 2M tokens are ~360 MB; a 705 KB CAD include is 210k tokens).
_CACHE: OrderedDict[tuple[bytes | str, Path, bool], list[Token]] = OrderedDict()
_CACHE_TOKENS = 2_000_000
_CACHE_ENTRIES = 64
_cached_tokens = 0


def tokenize(source: bytes | str, file: Path | str, *, keep_comments: bool = False) -> list[Token]:
    """Split SDL source into tokens (whitespace dropped; comments only if ``keep_comments``).

    ``source`` is the file's bytes (or text that is taken as already Latin-1 decoded).
    Raises ``PovskyError`` for an unterminated string or block comment.  The same source
    and file tokenized again costs a copy of the list (recent results are kept).
    """
    global _cached_tokens
    path = Path(file)
    key = (source, path, keep_comments)
    hit = _CACHE.get(key)
    if hit is not None:
        _CACHE.move_to_end(key)
        return list(hit)
    tokens = _tokenize(source, path, keep_comments)
    if len(tokens) <= _CACHE_TOKENS:
        _CACHE[key] = tokens
        _cached_tokens += len(tokens)
        while _cached_tokens > _CACHE_TOKENS or len(_CACHE) > _CACHE_ENTRIES:
            _, dropped = _CACHE.popitem(last=False)
            _cached_tokens -= len(dropped)
    return list(tokens)


def clear_token_cache() -> None:
    """Forget the kept token lists (benchmarks time tokenizing from cold)."""
    global _cached_tokens
    _CACHE.clear()
    _cached_tokens = 0


def _tokenize(source: bytes | str, path: Path, keep_comments: bool) -> list[Token]:
    text = source.decode("latin-1") if isinstance(source, bytes) else source
    lines = _Lines(text)
    tokens: list[Token] = []
    append = tokens.append
    kinds = _KIND
    pos = 3 if text.startswith(_BOM) else 0
    while True:
        for m in _MASTER.finditer(text, pos):
            group = m.lastgroup
            kind = kinds.get(group)  # type: ignore[arg-type]
            if kind is not None:
                append(Token(kind, m.group(), m.start(), m.end(), path, lines))
            elif group == "ws":
                continue
            elif group == "line_comment":
                if keep_comments:
                    append(Token(TokenKind.COMMENT, m.group(), m.start(), m.end(), path, lines))
            elif group == "block_comment":
                pos = _skip_block_comment(text, m.start(), path, lines)
                if keep_comments:
                    append(Token(TokenKind.COMMENT, text[m.start():pos], m.start(), pos, path,
                                 lines))
                break  # restart the scan after the comment
            else:  # bad_string
                line, _ = lines.at(m.start())
                raise PovskyError(
                    f"{path}:{line}: unterminated string (the quote opened here is never "
                    "closed)"
                )
        else:
            return tokens


def _skip_block_comment(text: str, start: int, path: Path, lines: _Lines) -> int:
    """Return the offset just past the (nested) block comment opened at ``start``."""
    depth = 0
    for m in _COMMENT_MARK.finditer(text, start):
        depth += 1 if m.group() == "/*" else -1
        if depth == 0:
            return m.end()
    line, _ = lines.at(start)
    raise PovskyError(
        f"{path}:{line}: unterminated block comment ('/*' opened here has no matching '*/'; "
        "POV-Ray block comments nest, so every '/*' inside needs its own '*/')"
    )


# --- structure over a token list ---------------------------------------------------------

#: Directives that open a section closed by ``#end``.
OPENING_DIRECTIVES = frozenset({"if", "ifdef", "ifndef", "while", "for", "switch", "macro"})


def match_braces(tokens: Sequence[Token]) -> tuple[dict[int, int], list[Token]]:
    """Pair every ``{`` with its ``}`` by index.

    Returns (open index -> close index, unmatched brace tokens). Directives are ignored, so
    a block whose braces are split across ``#if``/``#else`` branches is not paired sensibly;
    callers treat unmatched braces as a warning.
    """
    pairs: dict[int, int] = {}
    stack: list[int] = []
    unmatched: list[Token] = []
    for i, tok in enumerate(tokens):
        if tok.kind is not TokenKind.PUNCT:
            continue
        if tok.text == "{":
            stack.append(i)
        elif tok.text == "}":
            if stack:
                pairs[stack.pop()] = i
            else:
                unmatched.append(tok)
    unmatched.extend(tokens[i] for i in stack)
    return pairs, unmatched


_AXIS_VECTORS = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
_COLOR_WORDS = ("color", "colour")
_COLOR_MODELS = ("rgb", "srgb", "rgbf", "rgbt", "rgbft", "srgbf", "srgbt", "srgbft")
_CONTINUATION = frozenset({"+", "-", "*", "/", ".", "?", "(", "[", "=", "!=", "<=", ">=", "&", "|"})

Value = float | tuple[float, ...]


def eval_literal(
    tokens: Sequence[Token], i: int, *, color: bool = False
) -> tuple[Value | None, int]:
    """Evaluate the literal expression starting at ``tokens[i]``.

    Understands numbers, ``x``/``y``/``z``, ``<a, b, c>``, unary ``+``/``-``, ``*`` and ``/``
    by a number, ``+``/``-`` of like values and parentheses; with ``color=True`` a leading
    ``color``/``rgb``/``srgb``... is skipped. Returns (value, index after the expression), or
    (None, i) when the expression is not such a literal (an identifier, a function call...).
    The expression must end there: a following operator makes it non-literal.
    """
    j = i
    if color:
        if j < len(tokens) and tokens[j].is_ident(*_COLOR_WORDS):
            j += 1
        if j < len(tokens) and tokens[j].is_ident(*_COLOR_MODELS):
            j += 1
    parser = _LiteralParser(tokens, j)
    try:
        value = parser.sum()
    except _NotLiteralError:
        return None, i
    k = parser.pos
    if k < len(tokens) and tokens[k].kind is TokenKind.PUNCT and tokens[k].text in _CONTINUATION:
        return None, i
    return value, k


def is_zero(value: Value | None) -> bool:
    """True for a literal 0 or an all-zero vector (only the first 3 components of a color)."""
    if value is None:
        return False
    if isinstance(value, tuple):
        return all(v == 0 for v in value[:3])
    return value == 0


class _NotLiteralError(Exception):
    pass


class _LiteralParser:
    """Recursive descent over a tiny literal subset of SDL expressions."""

    def __init__(self, tokens: Sequence[Token], pos: int) -> None:
        self.tokens = tokens
        self.pos = pos

    def _peek(self) -> Token | None:
        return self.tokens[self.pos] if self.pos < len(self.tokens) else None

    def _punct(self, *texts: str) -> str | None:
        tok = self._peek()
        if tok is not None and tok.kind is TokenKind.PUNCT and tok.text in texts:
            self.pos += 1
            return tok.text
        return None

    def sum(self) -> Value:
        value = self.product()
        while (op := self._punct("+", "-")) is not None:
            value = _combine(value, self.product(), op)
        return value

    def product(self) -> Value:
        value = self.unary()
        while (op := self._punct("*", "/")) is not None:
            value = _combine(value, self.unary(), op)
        return value

    def unary(self) -> Value:
        op = self._punct("+", "-")
        value = self.atom()
        return _scale(value, -1.0) if op == "-" else value

    def atom(self) -> Value:
        tok = self._peek()
        if tok is None:
            raise _NotLiteralError
        if tok.kind is TokenKind.NUMBER:
            self.pos += 1
            return float(tok.text)
        if tok.kind is TokenKind.IDENT and tok.text in _AXIS_VECTORS:
            self.pos += 1
            return _AXIS_VECTORS[tok.text]
        if self._punct("("):
            value = self.sum()
            if not self._punct(")"):
                raise _NotLiteralError
            return value
        if self._punct("<"):
            parts = [self._component()]
            while self._punct(","):
                parts.append(self._component())
            if not self._punct(">"):
                raise _NotLiteralError
            return tuple(parts)
        raise _NotLiteralError

    def _component(self) -> float:
        value = self.sum()
        if isinstance(value, tuple):
            raise _NotLiteralError
        return value


def _scale(value: Value, factor: float) -> Value:
    if isinstance(value, tuple):
        return tuple(v * factor for v in value)
    return value * factor


def _combine(a: Value, b: Value, op: str) -> Value:
    if op in "*/":
        if isinstance(a, tuple) and isinstance(b, tuple):
            if op == "/" or len(a) != len(b):
                raise _NotLiteralError
            return tuple(p * q for p, q in zip(a, b, strict=True))
        if isinstance(b, tuple):
            if op == "/":
                raise _NotLiteralError
            return _scale(b, a)  # number * vector
        if op == "/":
            if b == 0:
                raise _NotLiteralError
            return _scale(a, 1.0 / b)
        return _scale(a, b)
    sign = 1.0 if op == "+" else -1.0
    if not isinstance(a, tuple) and not isinstance(b, tuple):
        return a + sign * b
    # POV-Ray promotes a number to a vector
    va = a if isinstance(a, tuple) else (a,) * len(b)  # type: ignore[arg-type]
    vb = b if isinstance(b, tuple) else (b,) * len(va)
    if len(va) != len(vb):
        raise _NotLiteralError
    return tuple(p + sign * q for p, q in zip(va, vb, strict=True))
