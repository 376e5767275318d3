"""Sky domes: big objects around the camera that stand for the sky; bake removes them.

The common POV-Ray idiom for a radiosity sky is not a ``sky_sphere`` but a huge hollow
sphere with an emissive (or ``ambient 1``) gradient or cloud texture, often ``no_shadow``,
scaled far beyond the scene; big planes and discs high above the camera serve as cloud layers
(skies.inc's ``O_Cloud1`` is a sphere, ``O_Cloud2`` two planes).  Left in, such a dome hides
povsky's sky: every basis image shows the shell (its emission zeroed: black), so the
composite would not change with the sun.  :func:`find_domes` finds them statically, from the
tokens of every file ``analyze`` followed, and says what bake does with each.

What is a sky dome (the camera: the location of every camera statement, when literal; else
the origin stands for it; no camera: POV-Ray's default camera at the origin):

* a ``sphere`` or ``box`` (after its literal transforms, and those of the ``object``/
  ``union``/``merge`` blocks around it and of the ``object { NAME }`` that places a declared
  one) that encloses the camera, whose smallest radius (half-width) is at least 100
  (:data:`~povsky.pov.domeshape.BIG_SKY`) and which is sky-like (``hollow``, ``no_shadow``,
  a finish ``emission``/``ambient`` of 0.3 or more), or at least 1000
  (:data:`~povsky.pov.domeshape.BIG_DOME`) whatever it is made of;
* a ``plane`` nearly perpendicular to the up axis at least 100 above the camera and
  sky-like, or at least 1000 above it; a ``disc`` the same, whose radius is at least its
  height (it covers the sky 45 degrees around the zenith);
* skies.inc's ``O_Cloud1``/``O_Cloud2`` placed with ``object { ... }``.

Not domes: a sphere or plane that does not enclose the camera or is below it (a ground, a
planet), a hollow sphere with interior ``media`` and no glowing finish (a media container:
it must be see-through), anything inside ``difference``, ``intersection``, ``bounded_by``,
``looks_like``...  A transform that is not a literal makes the geometry unknown: the size is
then read from the literal parts and the dome is assumed to enclose the camera.

What bake removes (:meth:`DomeSearch.cuts`, carried out by :func:`povsky.pov.rewrite.rewrite`
in every render; povsky's own sky takes its place, in lighting and in the camera's view): the
statement that places the dome, from its keyword to its closing brace: the shape itself,
widened to the ``object { }`` blocks around it (inside a ``union``/``merge`` only the dome goes:
an emptied union is a warning in POV-Ray, not an error).  A ``#declare``d dome does nothing
until used, like a declared ``sky_sphere``: its ``object { NAME ... }`` statements are removed
(also through further declarations).  A dome inside a ``#macro`` is removed from the macro's
body unless the macro is called where that would leave an empty ``object { }`` or
``#declare``.  ``--keep-dome FILE:LINE`` (the statement's or the shape's line) keeps one.

:func:`check_sky_reachable` stops a bake whose sky would still be hidden: a dome kept by
``--keep-dome`` or one that cannot be removed (an array element, a macro argument), or a
closed sphere, box or plane that is not sky-like (between 100 and 1000 big) around or above
the camera, when nothing in it looks see-through (``filter``, ``transmit``, ``rgbf``...,
``Clear``) and its textures are literal; with a declared texture it is a warning instead
(:meth:`DomeSearch.warnings`).

In a bake: ``search = find_domes(analysis, keep, up=...)``, ``check_sky_reachable(analysis,
search)`` before any render, then rewrite ``search.for_bake(analysis)`` (the blocks and lamp
reasons inside removed domes dropped) with ``cuts=search.cuts()``.  The shapes' own blocks
are read by :mod:`povsky.pov.domeshape`.
"""

from __future__ import annotations

import bisect
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from povsky.errors import ParameterError, PovskyError
from povsky.pov.analysis import SceneAnalysis
from povsky.pov.domeshape import (
    SHAPES,
    WRAPPERS,
    Cameras,
    Flags,
    Part,
    Shape,
    Vec,
    affine,
    fmt_point,
    judge,
    read_part,
    read_shape,
    vec3,
)
from povsky.pov.lightbody import Body, camera_body
from povsky.pov.rewrite import Cut
from povsky.pov.tokenizer import (
    OPENING_DIRECTIVES,
    Token,
    TokenKind,
    eval_literal,
    is_zero,
    match_braces,
    tokenize,
)

__all__ = ["Dome", "DomeSearch", "check_sky_reachable", "domes_to_cut", "find_domes"]

#: skies.inc's cloud objects (POV-Ray 3.7's include/skies.inc): kind and literal parameters
_CLOUDS = {"O_Cloud1": ("sphere", ((0.0, 0.0, 0.0), 10000.0)),
           "O_Cloud2": ("plane", ((0.0, 1.0, 0.0), 500.0))}
_WORDS = (b"sphere", b"plane", b"disc", b"box", b"object", b"camera")


# --- the scene's files ------------------------------------------------------------------------


@dataclass(frozen=True)
class _Stmt:
    """A statement bake may remove: bytes ``start:end`` of ``file``, inside ``macro``."""

    file: Path
    line: int
    start: int
    end: int
    macro: str | None


_Open = tuple[int, int, int]  # (owner token index or -1, '{' index, '}' index)


class _File:
    def __init__(self, path: Path, data: bytes) -> None:
        self.path = path
        self.t = tokenize(data, path)
        self.pairs, _ = match_braces(self.t)
        self.data = data
        self.shapes: list[tuple[int, tuple[_Open, ...], str | None]] = []
        self.uses: list[tuple[int, str, tuple[_Open, ...], str | None]] = []
        self.cameras: list[int] = []
        self._parts: dict[int, Part] = {}
        self._sweep()

    def _sweep(self) -> None:
        t, pairs = self.t, self.pairs
        stack: list[_Open] = []
        directives: list[tuple[str, str | None]] = []
        for i, tok in enumerate(t):
            if tok.kind is TokenKind.PUNCT:
                if tok.text == "{" and i in pairs:
                    owner = i - 1 if i and t[i - 1].kind is TokenKind.IDENT else -1
                    stack.append((owner, i, pairs[i]))
                elif tok.text == "}" and stack and stack[-1][2] == i:
                    stack.pop()
            elif tok.kind is TokenKind.DIRECTIVE:
                name = str(tok.value)
                if name in OPENING_DIRECTIVES:
                    macro = t[i + 1].text if name == "macro" and i + 1 < len(t) else None
                    directives.append((name, macro))
                elif name == "end" and directives:
                    directives.pop()
            elif tok.kind is TokenKind.IDENT and i + 1 in pairs and t[i + 1].is_punct("{"):
                macro = next((m for d, m in reversed(directives) if d == "macro"), None)
                if tok.text in SHAPES:
                    self.shapes.append((i, tuple(stack), macro))
                elif tok.text == "object" and t[i + 2].kind is TokenKind.IDENT:
                    self.uses.append((i, t[i + 2].text, tuple(stack), macro))
                elif tok.text == "camera":
                    self.cameras.append(i)

    def part(self, open_: int) -> Part:
        if open_ not in self._parts:
            self._parts[open_] = read_part(self.t, self.pairs, open_, self.pairs[open_])
        return self._parts[open_]

    def declared(self, k: int) -> str | None:
        """NAME when ``t[k]`` starts the value of ``#declare NAME =``; "" for another ``=``
        (an array element); None when it is not after ``=``."""
        t = self.t
        if k < 1 or not t[k - 1].is_punct("="):
            return None
        if k >= 3 and t[k - 3].is_directive("declare", "local") and t[k - 2].kind is \
                TokenKind.IDENT:
            return t[k - 2].text
        return ""


@dataclass
class _Chain:
    parts: list[Part]
    stmt: _Stmt | None  # what to remove for this placement (None: see uncut)
    declared: str | None = None  # the top of the chain is '#declare NAME ='
    inner: _Stmt | None = None  # with declared: a statement inside the declaration
    uncut: str = ""


def _chain(f: _File, k: int, ancestors: tuple[_Open, ...], macro: str | None) -> _Chain | None:
    """The placement of the statement at ``t[k]`` (a shape or ``object``): the parts of the
    wrapper blocks around it, and what bake removes; None if something other than
    object/union/merge holds it."""
    t = f.t
    chain = ancestors[::-1]
    if any(o < 0 or t[o].text not in WRAPPERS for o, _, _ in chain):
        return None
    parts = [f.part(open_) for _, open_, _ in chain]
    s_kw, s_close, n = k, f.pairs[k + 1], 0
    for o, _, close in chain:
        if t[o].text != "object":
            break
        s_kw, s_close, n = o, close, n + 1
    stmt = _Stmt(f.path, t[s_kw].line, t[s_kw].start, t[s_close].end, macro)
    top = chain[-1][0] if chain else k
    name = f.declared(top)
    if name:
        return _Chain(parts, None, declared=name, inner=stmt if n < len(chain) else None)
    if n < len(chain):
        return _Chain(parts, stmt)  # inside a union/merge: only it goes
    prev = t[top - 1] if top else None
    if name == "":
        return _Chain(parts, None, uncut="it is an array element")
    if prev is not None and prev.kind is TokenKind.PUNCT and prev.text in ("(", ",", "?", ":"):
        return _Chain(parts, None, uncut="it is a macro argument or part of an expression")
    return _Chain(parts, stmt)


@dataclass
class _Placement:
    shape: Shape
    parts: list[Part]
    stmt: _Stmt | None
    uncut: str
    where: tuple[Path, int]  # the statement that places it
    keys: frozenset[tuple[Path, int]]
    defined: str = ""


@dataclass
class _Decl:
    shape: Shape
    parts: list[Part]
    inner: _Stmt | None
    keys: frozenset[tuple[Path, int]]
    defined: str


def _files(analysis: SceneAnalysis) -> list[_File]:
    out = []
    for path in analysis.files:
        data = analysis.sources[path]
        if len(data) > (1 << 20) and not any(w in data for w in _WORDS):
            continue  # an exported mesh (as in the analysis)
        out.append(_File(path, data))
    return out


def _placements(analysis: SceneAnalysis, files: list[_File]) -> list[_Placement]:
    decls: dict[str, list[_Decl]] = {}
    finals: list[_Placement] = []
    for f in files:
        for k, ancestors, macro in f.shapes:
            shape = read_shape(f.t, k, f.pairs[k + 1])
            ch = _chain(f, k, ancestors, macro) if shape is not None else None
            if shape is None or ch is None:
                continue
            parts = [f.part(k + 1), *ch.parts]
            keys = frozenset({(f.path, f.t[k].line)})
            if ch.declared:
                decls.setdefault(ch.declared, []).append(_Decl(
                    shape, parts, ch.inner, keys,
                    f"declared as {ch.declared} at {analysis.rel(f.path)}:{f.t[k].line}"))
            else:
                where = (ch.stmt.file, ch.stmt.line) if ch.stmt else (f.path, f.t[k].line)
                finals.append(_Placement(shape, parts, ch.stmt, ch.uncut, where,
                                         keys | {where}))
    for name, (kind, values) in _CLOUDS.items():
        if name not in decls:
            shape = Shape(kind, values, Path("skies.inc"), 0)
            decls[name] = [_Decl(shape, [Part((), Flags(cloud=f"{name} from skies.inc"))],
                                 None, frozenset(), "")]
    done: set[tuple[Path, int, int]] = set()
    for _ in range(8):  # object { A } in '#declare B = ...', B used... (bounded: cycles)
        grown = False
        for f in files:
            for o, name, ancestors, macro in f.uses:
                for n, decl in enumerate(list(decls.get(name, ()))):
                    if (f.path, o, n) in done:
                        continue
                    done.add((f.path, o, n))
                    grown = True
                    ch = _chain(f, o, ancestors, macro)
                    if ch is None:
                        continue
                    parts = [*decl.parts, f.part(o + 1), *ch.parts]
                    keys = decl.keys | {(f.path, f.t[o].line)} | {
                        (f.path, f.t[o + 2].line)}
                    if ch.declared:
                        decls.setdefault(ch.declared, []).append(_Decl(
                            decl.shape, parts, decl.inner or ch.inner, keys,
                            decl.defined))
                        continue
                    stmt = decl.inner or ch.stmt
                    where = (stmt.file, stmt.line) if stmt else (f.path, f.t[o].line)
                    finals.append(_Placement(decl.shape, parts, stmt,
                                             "" if stmt else ch.uncut, where,
                                             keys | {where}, decl.defined))
        if not grown:
            break
    return finals


def _macro_calls_unsafe(files: list[_File], name: str) -> str:
    """Where a call of macro ``name`` would be left empty by removing what it makes."""
    for f in files:
        t = f.t
        for i, tok in enumerate(t):
            if not (tok.is_ident(name) and i + 1 < len(t) and t[i + 1].is_punct("(")):
                continue
            if i and t[i - 1].is_directive("macro"):
                continue
            prev = t[i - 1] if i else None
            if prev is not None and prev.kind is TokenKind.PUNCT and prev.text in ("=", "(", ","):
                return f"{f.path.name}:{tok.line}"
            depth, j = 0, i - 1
            while j >= 0:
                if t[j].is_punct("}"):
                    depth += 1
                elif t[j].is_punct("{"):
                    if depth == 0:
                        if j and t[j - 1].is_ident("object"):
                            return f"{f.path.name}:{tok.line}"
                        break
                    depth -= 1
                j -= 1
    return ""


def _cameras(analysis: SceneAnalysis, files: list[_File]) -> Cameras:
    declared: dict[str, tuple[_File, Body]] = {}
    statements: list[tuple[_File, int, Body]] = []
    for f in files:
        for k in f.cameras:
            name = f.declared(k)
            body = camera_body(f.t, f.data, k + 1, f.pairs[k + 1], frozenset(declared))
            if name:
                declared[name] = (f, body)
            elif name is None:
                statements.append((f, k, body))
    if not statements:
        return Cameras((np.zeros(3),), "POV-Ray's default camera at the origin")
    points = []
    for f, _, body in statements:
        p = _camera_location(f, body, declared, 0)
        if p is not None:
            points.append(p)
    if not points:
        return Cameras((np.zeros(3),), "the origin (the camera's location is not a literal)")
    unread = len(statements) - len(points)
    text = ("the camera at " if len(points) == 1 else "the cameras at ") + ", ".join(
        fmt_point(p) for p in points) + (f" ({unread} more not literal)" if unread else "")
    return Cameras(tuple(points), text)


def _camera_location(f: _File, body: Body, declared: dict[str, tuple[_File, Body]],
                     depth: int) -> Vec | None:
    if body.problem or depth > 4:
        return None
    point: Vec | None = np.zeros(3)
    if body.reference:
        ref = declared.get(body.reference)
        point = None if ref is None else _camera_location(*ref, declared, depth + 1)
    after = -1
    if body.location is not None:
        point = vec3(body.location.value)
        after = body.items["location"][0]
    if point is None:
        return None
    transforms = [(f.t[tr.index].text, eval_literal(f.t, tr.index + 1)[0] if tr.literal else None)
                  for tr in body.after(after)]
    aff = affine(transforms)
    return None if aff is None else aff[0] @ point + aff[1]


# --- the search -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Dome:
    """One object that stands for the sky (or hides it), and what bake does with it.

    ``action``: ``remove`` (bake cuts ``start:end`` of ``file``), ``keep`` (kept by
    ``--keep-dome``), ``stays`` (hides the sky but is not removed: ``uncut`` says why),
    ``ignore`` (looks big, but is not a sky dome: ``why`` says why).
    """

    file: Path  # the statement that places it
    line: int
    where: str  # file:line as the analysis names files
    shape: str
    why: str
    status: str  # dome, stays, no (see Verdict)
    action: str
    start: int | None = None
    end: int | None = None
    uncut: str = ""
    defined: str = ""  # "declared as SkyDome at sky.inc:3"
    opaque: bool | None = True
    keys: frozenset[tuple[Path, int]] = field(default_factory=frozenset, repr=False)

    @property
    def reason(self) -> str:
        return f"{self.shape}, {self.why}" if self.why else self.shape

    @property
    def is_dome(self) -> bool:
        return self.status == "dome"

    def cut(self) -> Cut:
        """The rewrite's cut of this dome's statement (only for ``action == "remove"``)."""
        if self.start is None or self.end is None:
            raise PovskyError(f"{self.where}: {self.shape} cannot be removed ({self.uncut})")
        what = f"sky dome ({self.shape})".replace("*/", "* /").replace("/*", "/ *")
        return Cut(self.file, self.line, self.start, self.end, what)

    def describe(self) -> str:
        """One line for inspect: what it is, why, and what bake does."""
        defined = f" ({self.defined})" if self.defined else ""
        text = f"{self.reason}{defined}"
        if self.action == "remove":
            return f"removed: {text}; povsky's sky takes its place"
        if self.action == "keep":
            return f"kept (--keep-dome): {text}"
        if self.action == "stays":
            why = self.uncut or "it is not a sky dome, so povsky does not remove it"
            return f"stays ({why}): {text}"
        return f"not a sky dome: {text}"

    def to_dict(self, analysis: SceneAnalysis) -> dict:
        return {"file": analysis.rel(self.file), "line": self.line, "where": self.where,
                "shape": self.shape, "reason": self.why, "status": self.status,
                "action": self.action, "defined": self.defined or None,
                "uncut": self.uncut or None, "opaque": self.opaque,
                "span": None if self.start is None else [self.start, self.end]}


@dataclass
class DomeSearch:
    """Every sky dome (and near miss) of a scene, and what bake does with each."""

    items: list[Dome]
    camera: str  # where the camera is, as used ("the camera at <0, 1, -4>")

    @property
    def domes(self) -> list[Dome]:
        return [d for d in self.items if d.is_dome]

    def cuts(self) -> list[Cut]:
        """What the rewrite removes (``rewrite(..., cuts=...)``)."""
        return [d.cut() for d in self.items if d.action == "remove"]

    def hiding(self) -> list[Dome]:
        """What still hides povsky's sky after the cuts: kept or unremovable domes and
        closed objects around the camera that are not domes (``opaque`` True or None)."""
        return [d for d in self.items if d.action in ("keep", "stays") and d.opaque is not False]

    def warnings(self) -> list[str]:
        """Objects that stay and may hide the sky (their texture is declared)."""
        return [f"{d.where}: {d.reason}; it stays in the renders ({_stays(d)}) and its "
                "texture is declared elsewhere, so povsky cannot tell whether its sky shows "
                "through it" for d in self.hiding() if d.opaque is None]

    def for_bake(self, analysis: SceneAnalysis) -> SceneAnalysis:
        """``analysis`` as the bake sees it once the domes are cut: without the blocks inside
        them (their finishes, media...: nothing to edit or render) and without their lamp
        reasons (finish emission), so a scene lit only by its dome's glow has no lamps layer."""
        spans = [(d.file.resolve(), d.start, d.end) for d in self.items
                 if d.action == "remove" and d.start is not None and d.end is not None]
        if not spans:
            return analysis
        drop: Counter[str] = Counter()
        tokens: dict[Path, list[Token]] = {}
        for file, start, end in spans:
            if file not in tokens:
                tokens[file] = tokenize(analysis.sources[file], file)
            drop.update(_lamp_reasons(analysis, file, tokens[file], start, end))
        reasons = []
        for text in analysis.lamp_reasons:  # each reason gone once per time it is gone
            if drop[text] > 0:
                drop[text] -= 1
            else:
                reasons.append(text)
        cut = _Covered(spans)
        resolved = {f: f.resolve() for f in {b.file for b in analysis.blocks}}
        blocks = [b for b in analysis.blocks if not cut.covers(resolved[b.file], b.start)]
        return replace(analysis, lamp_reasons=reasons, has_lamps=bool(reasons), blocks=blocks)


class _Covered:
    """Byte spans per file, merged, for "is this offset inside one of them" by bisection
    (was a scan of every span for every block: quadratic in a scene of many domes)."""

    def __init__(self, spans: Sequence[tuple[Path, int, int]]) -> None:
        merged: dict[Path, list[list[int]]] = {}
        for file, start, end in sorted(spans):
            runs = merged.setdefault(file, [])
            if runs and start <= runs[-1][1]:
                runs[-1][1] = max(runs[-1][1], end)
            elif start < end:
                runs.append([start, end])
        self._starts = {f: [r[0] for r in runs] for f, runs in merged.items()}
        self._ends = {f: [r[1] for r in runs] for f, runs in merged.items()}

    def covers(self, file: Path, offset: int) -> bool:
        """True when ``start <= offset < end`` for one of ``file``'s spans."""
        starts = self._starts.get(file)
        if not starts:
            return False
        k = bisect.bisect_right(starts, offset) - 1
        return k >= 0 and offset < self._ends[file][k]


def _stays(d: Dome) -> str:
    if d.is_dome and d.start is None:
        return f"povsky cannot remove it: {d.uncut}"
    return "kept by --keep-dome" if d.action == "keep" else "not a sky dome"


def _start(tok: Token) -> int:
    return tok.start


def _lamp_reasons(analysis: SceneAnalysis, file: Path, tokens: Sequence[Token], start: int,
                  end: int) -> list[str]:
    """The lamp reasons ``analyze`` gave for finish emission in ``start:end`` of ``file``
    (``tokens``: the file's, in order of start, so the span's tokens are one slice)."""
    t = tokens[bisect.bisect_left(tokens, start, key=_start):
               bisect.bisect_left(tokens, end, key=_start)]
    owners: list[str | None] = []
    out = []
    for j, tok in enumerate(t):
        if tok.is_punct("{"):
            owners.append(t[j - 1].text if j and t[j - 1].kind is TokenKind.IDENT else None)
        elif tok.is_punct("}") and owners:
            owners.pop()
        elif (tok.is_ident("emission") and owners and owners[-1] == "finish"
              and not is_zero(eval_literal(t, j + 1, color=True)[0])):
            out.append(f"emission at {analysis.rel(file)}:{tok.line}")
    return out


def find_domes(analysis: SceneAnalysis, keep: Sequence[str] = (), *,
               up: Sequence[float] | None = None) -> DomeSearch:
    """The scene's sky domes and what bake does with them (see the module docstring).

    ``keep``: ``--keep-dome`` values, ``FILE:LINE`` (FILE as given, relative to the scene's
    directory, or its base name; LINE the statement's or the shape's line); one that names
    no dome is a PovskyError listing the domes found.  ``up``: the scene's up axis (default
    ``analysis.up``).
    """
    files = _files(analysis)
    cams = _cameras(analysis, files)
    axis = np.asarray(up if up is not None else analysis.up, dtype=float)
    axis = axis / np.linalg.norm(axis)
    found: dict[tuple, Dome] = {}
    rank = {"dome": 0, "stays": 1, "no": 2}
    for pl in _placements(analysis, files):
        verdict = judge(pl.shape, pl.parts, cams, axis)
        if verdict is None:
            continue
        stmt, uncut = pl.stmt, pl.uncut
        if stmt is not None and stmt.macro:
            call = _macro_calls_unsafe(files, stmt.macro)
            if call:
                stmt, uncut = None, (f"it is made by macro {stmt.macro}, called at {call} "
                                     "where removing it would leave an empty statement")
        flags = Flags()
        for part in pl.parts:
            flags.add(part.flags)
        file, line = pl.where
        action = {"dome": "remove" if stmt else "stays", "stays": "stays", "no": "ignore"}
        dome = Dome(file, line, f"{analysis.rel(file)}:{line}", verdict.shape, verdict.why,
                    verdict.status, action[verdict.status],
                    stmt.start if stmt else None, stmt.end if stmt else None,
                    "" if stmt else uncut, pl.defined, flags.opaque, pl.keys)
        key = (file, stmt.start) if stmt else (file, line, len(found))
        if key not in found or rank[verdict.status] < rank[found[key].status]:
            found[key] = dome
    order = {f: k for k, f in enumerate(analysis.files)}
    items = sorted(found.values(), key=lambda d: (order.get(d.file, 0), d.line))
    items = _apply_keep(analysis, items, keep)
    return DomeSearch(items, cams.text)


def _apply_keep(analysis: SceneAnalysis, items: list[Dome], keep: Sequence[str]) -> list[Dome]:
    domes = [d for d in items if d.is_dome]
    for spec in keep:
        file, sep, line = str(spec).rpartition(":")
        if not sep or not file or not line.strip().isdigit():
            raise ParameterError("keep_dome", f"expected FILE:LINE (as `povsky inspect` lists "
                              f"the sky domes); got {spec!r}")
        hits = [d for d in domes if any(_same_file(analysis, file, path) and n == int(line)
                                        for path, n in d.keys)]
        if not hits:
            listed = (", ".join(d.where for d in domes) if domes
                      else f"none in {analysis.rel(analysis.main)}")
            raise PovskyError(f"--keep-dome {spec}: no sky dome there; the sky domes povsky "
                              f"found: {listed}")
        items = [replace(d, action="keep") if d in hits else d for d in items]
        domes = [d for d in items if d.is_dome]
    return items


def _same_file(analysis: SceneAnalysis, given: str, path: Path) -> bool:
    resolved = path.resolve()
    if given in (path.name, analysis.rel(path)):
        return True
    for base in (Path.cwd(), analysis.scene_dir):
        try:
            if (base / given).resolve() == resolved:
                return True
        except OSError:
            continue
    return False


def domes_to_cut(analysis: SceneAnalysis, keep: Sequence[str] = (), *,
                 up: Sequence[float] | None = None) -> list[Cut]:
    """The cuts of :func:`find_domes` (what ``rewrite(..., cuts=...)`` removes)."""
    return find_domes(analysis, keep, up=up).cuts()


def check_sky_reachable(analysis: SceneAnalysis, search: DomeSearch) -> None:
    """PovskyError, naming each object, when povsky's sky would still be hidden from the
    camera after the domes are removed (see the module docstring); nothing otherwise."""
    hidden = [d for d in search.hiding() if d.opaque]
    if not hidden:
        return
    lines = []
    for d in hidden:
        defined = f" ({d.defined})" if d.defined else ""
        if d.is_dome and d.start is None:
            todo = (f"povsky cannot remove it ({d.uncut}): take it out of the scene for the "
                    "bake, or make it see-through")
        elif d.action == "keep":
            todo = (f"kept by --keep-dome: drop --keep-dome {d.where} (povsky then removes "
                    "it) or make it see-through (filter/transmit)")
        else:
            todo = ("if it is your sky, mark it hollow or no_shadow (povsky then removes it); "
                    "else take it out for the bake or make it see-through")
        lines.append(f"{d.where}: {d.reason}{defined}; {todo}")
    raise PovskyError(
        f"{analysis.rel(analysis.main)}: povsky's sky cannot reach the camera (every sky image "
        "would be the same, and the composite would not change with the sun): "
        + "; and ".join(lines))
