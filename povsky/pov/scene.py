"""Scene analysis: what a user's POV-Ray scene contains that matters to povsky.

``analyze(scene)`` tokenizes the main file and every local ``#include`` it reaches
(recursively, each file once), and records, at any nesting depth and inside ``#if`` and
``#macro`` bodies: sky_sphere, background, global_settings (and radiosity, assumed_gamma,
ambient_light in them), light_source (looks_like), camera (its ``sky`` -> the scene's up
axis), ``#version``, fog, media, emission/ambient in finishes, and big spheres or planes that
look like a sky dome. It is static: macros are not expanded and ``#if`` branches are not
evaluated, so everything in any branch counts.

Includes are followed as POV-Ray resolves them (:mod:`povsky.pov.includes`); povsky assumes
the user renders from the scene's directory, so that is the "current directory";
``library_paths`` are the user's ``+L`` paths. Files found in POV-Ray's own include
directories are *standard*: used as they are, not followed, not copied. What is found is
described by the classes of :mod:`povsky.pov.analysis`.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from povsky.errors import PovskyError
from povsky.pov.analysis import (
    Block,
    FileWrite,
    Finding,
    Include,
    SceneAnalysis,
    Span,
    Vec3,
    relative_to_scene,
)
from povsky.pov.domeshape import SHAPES, candidate_text, read_shape
from povsky.pov.filewrites import fopen_target, save_file_target
from povsky.pov.includes import resolve_include, system_include_dirs
from povsky.pov.sceneaxes import AxesMixin, camera_vector, unit3
from povsky.pov.tokenizer import (
    OPENING_DIRECTIVES,
    Token,
    TokenKind,
    Value,
    eval_literal,
    is_zero,
    match_braces,
    tokenize,
)

__all__ = ["analyze", "content_warnings"]


#: Files larger than this that contain none of these words are copied without tokenizing
#: (exported meshes): no token in them can matter to povsky.
_FAST_PATH_BYTES = 1 << 20
_INTERESTING_WORDS = (
    b"light_source", b"sky_sphere", b"background", b"radiosity", b"global_settings",
    b"camera", b"finish", b"media", b"fog", b"emission", b"ambient", b"looks_like",
    b"include", b"version", b"sphere", b"plane", b"disc", b"box", b"O_Cloud", b"fopen",
    b"save_file", b"Screen_",
)
#: Nested include files POV-Ray 3.7 takes (measured: the 32nd is "Too many nested include
#: files", docs/pov-facts.md); deeper chains are refused before the Python scan recurses.
MAX_INCLUDE_DEPTH = 31
_CONDITIONAL = frozenset({"if", "ifdef", "ifndef", "switch", "while", "for"})
_DOME_PARENTS = frozenset({None, "union", "merge", "object"})


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


# --- the analyser ------------------------------------------------------------------------------


@dataclass
class _Camera:
    file: Path
    line: int
    declared: str | None
    sky: Value | None = None
    sky_text: str = ""
    sky_line: int = 0
    sky_file: Path | None = None
    has_sky: bool = False
    ref: str | None = None  # camera { OtherCam ... }
    transforms: list[str] = field(default_factory=list)  # ones that may tilt the sky
    rotations: list[tuple[tuple[float, ...], int]] = field(default_factory=list)
    #: literal up/right/direction vectors (None: given but not literal); absent keys: default
    axes: dict[str, Vec3 | None] = field(default_factory=dict)
    location: Value | None = None  # literal location / look_at (None: absent or computed)
    look_at: Value | None = None


@dataclass
class _Frame:
    """An open (matched) brace while scanning: its owner keyword and its '}' token index."""

    owner: str | None
    close: int


class _Analyzer(AxesMixin):
    def __init__(self, main: Path, library_paths: Sequence[Path]) -> None:
        self.main = main
        self.scene_dir = main.parent
        self.library_paths = tuple(Path(p).resolve() for p in library_paths)
        self.system_dirs = system_include_dirs()
        self.search_dirs = (self.scene_dir, *self.system_dirs, *self.library_paths)
        self.files: dict[Path, str] = {}
        self.sources: dict[Path, bytes] = {}
        self.visited: set[Path] = set()
        self.findings: list[Finding] = []
        self.includes: list[Include] = []
        self.blocks: list[Block] = []
        self.warnings: list[str] = []
        self.cameras: list[_Camera] = []
        self.declared_cameras: dict[str, _Camera] = {}
        self.version: float | None = None
        self.assumed_gamma: float | None = None
        self.gamma_literal = True
        self.ambient_light: Value | None = 1.0
        self.lamp_reasons: list[str] = []
        self.gamma_spans: list[Span] = []
        self.writes: list[FileWrite] = []
        self.main_tokens: int | None = None  # tokens of the main file (None: not tokenized)
        #: top-level infinite planes whose normal lies along an axis: (normal, file:line)
        self.grounds: list[tuple[Vec3, str]] = []
        self.up_notes: list[str] = []  # the camera's sky overruled, or an ambiguous up axis
        self.depth = 0  # include files between the main file and the one being scanned

    # -- helpers --
    def find(self, kind: str, tok: Token, text: str) -> None:
        self.findings.append(Finding(kind, tok.file, tok.line, text))

    def warn(self, text: str) -> None:
        if text not in self.warnings:
            self.warnings.append(text)

    def rel(self, path: Path) -> str:
        return relative_to_scene(path, self.scene_dir)

    def loc(self, tok: Token) -> str:
        return f"{self.rel(tok.file)}:{tok.line}"

    # -- files --
    def scan(self, path: Path, depth: int = 0) -> None:
        """Tokenize and scan ``path``, an ``#include`` ``depth`` files below the main one."""
        key = path.resolve()
        if key in self.visited:
            return
        self.visited.add(key)
        data = self._read(path)
        self.files[key] = _sha256(data)
        self.sources[key] = data
        if len(data) > _FAST_PATH_BYTES and not any(w in data for w in _INTERESTING_WORDS):
            return
        tokens = tokenize(data, path)
        if len(self.visited) == 1:  # the main file
            self.main_tokens = len(tokens)
        outer, self.depth = self.depth, depth
        try:
            _FileScan(self, path, data, tokens).run()
        finally:
            self.depth = outer

    @staticmethod
    def _read(path: Path) -> bytes:
        try:
            return path.read_bytes()
        except OSError as exc:
            raise PovskyError(f"cannot read {path}: {exc.strerror or exc}") from exc

class _FileScan:
    """One pass over one file's tokens, following includes as they come (DFS order)."""

    def __init__(self, an: _Analyzer, path: Path, data: bytes, tokens: list[Token]) -> None:
        self.an = an
        self.path = path
        self.data = data
        self.toks = tokens
        self.pairs, unmatched = match_braces(tokens)
        if unmatched:
            first = unmatched[0]
            an.warn(
                f"{an.loc(first)}: unbalanced '{first.text}' ({len(unmatched)} unmatched braces "
                "in this file, perhaps split across #if branches): blocks around it cannot be "
                "rewritten"
            )
        self.cloud_seen: set[str] = set()
        self.frames: list[_Frame] = []
        self.directives: list[tuple[str, str | None]] = []  # (name, macro name)

    # -- context --
    def parent(self) -> str | None:
        return self.frames[-1].owner if self.frames else None

    def in_macro(self) -> str | None:
        for name, macro in reversed(self.directives):
            if name == "macro":
                return macro or "?"
        return None

    def conditional(self) -> bool:
        """Inside #if/#ifdef/#ifndef/#switch/#while/#for."""
        return any(name in _CONDITIONAL for name, _ in self.directives)

    def may_not_run(self) -> bool:
        """Inside a conditional or a macro body."""
        return any(name in _CONDITIONAL or name == "macro" for name, _ in self.directives)

    def source(self, first: int, stop: int) -> str:
        """The source text of tokens[first:stop]."""
        if first >= stop:
            return ""
        return self.data[self.toks[first].start:self.toks[stop - 1].end].decode("latin-1")

    def block_at(self, i: int) -> tuple[int, int] | None:
        """(open, close) token indices of the block whose keyword is tokens[i]."""
        if i + 1 < len(self.toks) and self.toks[i + 1].is_punct("{"):
            close = self.pairs.get(i + 1)
            if close is not None:
                return i + 1, close
        return None

    def declared(self, i: int) -> str | None:
        """NAME when tokens[i] starts the value of '#declare NAME = ...'."""
        t = self.toks
        if i >= 1 and t[i - 1].is_punct("="):
            if i >= 3 and t[i - 3].is_directive("declare", "local"):
                return t[i - 2].text
            return "(array element)"
        return None

    # -- main loop --
    def run(self) -> None:
        t = self.toks
        for i, tok in enumerate(t):
            if tok.kind is TokenKind.PUNCT:
                if tok.text == "{":
                    owner = t[i - 1].text if i and t[i - 1].kind is TokenKind.IDENT else None
                    close = self.pairs.get(i)
                    if close is not None:  # unmatched braces give no context
                        self.frames.append(_Frame(owner, close))
                elif tok.text == "}" and self.frames and self.frames[-1].close == i:
                    self.frames.pop()
            elif tok.kind is TokenKind.DIRECTIVE:
                self.directive(i, tok)
            elif tok.kind is TokenKind.IDENT:
                handler = _KEYWORDS.get(tok.text)
                if handler is not None:
                    handler(self, i, tok)
                elif tok.text.startswith("O_Cloud") and tok.text not in self.cloud_seen:
                    self.on_skies_inc_cloud(tok)

    def directive(self, i: int, tok: Token) -> None:
        name = str(tok.value)
        if name in OPENING_DIRECTIVES:
            macro = None
            if name == "macro" and i + 1 < len(self.toks):
                macro = self.toks[i + 1].text
            self.directives.append((name, macro))
        elif name == "end":
            if self.directives:
                self.directives.pop()
        elif name == "include":
            self.include(i, tok)
        elif name == "fopen":
            target, mode = fopen_target(self.toks, i)
            if mode in ("write", "append"):
                self.add_write(tok, mode, target)
        elif name == "version":
            value, _ = eval_literal(self.toks, i + 1)
            if isinstance(value, float):
                self.an.version = value
                self.an.find("version", tok, f"#version {value:g}")
            else:
                self.an.find("version", tok, "#version set from an expression (ignored)")

    def include(self, i: int, tok: Token) -> None:
        an = self.an
        nxt = self.toks[i + 1] if i + 1 < len(self.toks) else None
        cond = self.may_not_run()
        if nxt is None or nxt.kind is not TokenKind.STRING:
            an.includes.append(Include(tok.file, tok.line, None, None, "computed", tok.start,
                                       tok.end, cond))
            an.find("include", tok, "#include of a computed file name (not followed)")
            an.warn(
                f"{an.loc(tok)}: #include with a computed file name cannot be followed; the "
                "included file is used unchanged (its lights, sky and radiosity are not "
                "rewritten)"
            )
            return
        name = str(nxt.value)
        found = resolve_include(name, an.search_dirs)
        path = found.resolve() if found is not None else None
        if path is None:
            an.includes.append(Include(tok.file, tok.line, name, None, "missing", nxt.start,
                                       nxt.end, cond))
            searched = ", ".join(str(d) for d in an.search_dirs)
            msg = f"{an.loc(tok)}: #include \"{name}\" not found (searched: {searched})"
            if not cond:
                raise PovskyError(msg)
            an.find("include", tok, f'#include "{name}" (missing, conditional)')
            an.warn(msg + "; it is inside #if/#macro, so it may never be included")
            return
        standard = not path.is_relative_to(an.scene_dir) and any(
            path.is_relative_to(d) for d in an.system_dirs
        ) and not any(path.is_relative_to(d) for d in an.library_paths if d not in an.system_dirs)
        if standard:
            an.includes.append(Include(tok.file, tok.line, name, path, "standard", nxt.start,
                                       nxt.end, cond))
            an.find("include", tok, f'#include "{name}" (standard: {path})')
            return
        depth = an.depth + 1
        if depth > MAX_INCLUDE_DEPTH and path.resolve() not in an.visited:
            msg = (f"{an.loc(tok)}: #include \"{name}\" is the {depth}th nested include file; "
                   f"POV-Ray 3.7 stops at {MAX_INCLUDE_DEPTH} (\"Too many nested include "
                   f"files\"): include fewer files inside one another")
            if not cond:
                raise PovskyError(msg)
            an.warn(msg + "; it is inside #if/#macro, so povsky does not follow it")
            return
        an.includes.append(Include(tok.file, tok.line, name, path, "local", nxt.start, nxt.end,
                                   cond))
        an.find("include", tok, f'#include "{name}" -> {an.rel(path)}')
        an.scan(path, depth)

    def add_write(self, tok: Token, mode: str, name: str | None) -> None:
        write = FileWrite(tok.file, tok.line, mode, name, self.may_not_run())
        self.an.writes.append(write)
        self.an.find("file_write", tok, write.statement)

    def on_save_file(self, i: int, tok: Token) -> None:
        self.add_write(tok, "save_file", save_file_target(self.toks, i))

    def on_screen(self, i: int, tok: Token) -> None:
        """A call of screen.inc's ``Screen_Plane(...)``/``Screen_Object(...)``: something
        fixed in front of the camera (named when the camera turns out to see no sky)."""
        t = self.toks
        if i + 1 < len(t) and t[i + 1].is_punct("(") and not (i and t[i - 1].is_directive("macro")):
            self.an.find("screen", tok, f"{tok.text}(...) (screen.inc): fixed in front of the "
                         "camera")

    # -- keyword handlers --
    def add_block(self, i: int, kind: str, **extra: object) -> Block | None:
        span = self.block_at(i)
        tok = self.toks[i]
        if span is None:
            self.an.warn(f"{self.an.loc(tok)}: '{kind}' without a matching '{{ }}' block; "
                         "left as it is")
            return None
        block = Block(kind, tok.file, tok.line, tok.start, self.toks[span[0]].start,
                      self.toks[span[1]].start, declared=self.declared(i),
                      macro=self.in_macro(), conditional=self.conditional(), **extra)
        self.an.blocks.append(block)
        return block

    def context_text(self, block: Block) -> str:
        parts = []
        if block.declared:
            parts.append(f"declared as {block.declared}")
        if block.macro:
            parts.append(f"in macro {block.macro}")
        if block.conditional:
            parts.append("inside #if/#while/#switch")
        return f" ({', '.join(parts)})" if parts else ""

    def on_sky(self, i: int, tok: Token, kind: str) -> None:
        block = self.add_block(i, kind)
        if block is None:
            return
        what = "declaration kept; only statements are removed" if block.declared else "statement"
        self.an.find(kind, tok, f"{kind}{self.context_text(block)}: {what}")

    def on_global_settings(self, i: int, tok: Token) -> None:
        if self.block_at(i) is not None:
            self.an.find("global_settings", tok, "global_settings block")

    def on_radiosity(self, i: int, tok: Token) -> None:
        parent = self.parent()
        span = self.block_at(i)
        if parent is None and span is not None:
            # a file included inside global_settings { }, unless it is an object's block
            if any(t.is_ident("importance") for t in self.toks[span[0]:span[1]]):
                return
        elif parent != "global_settings":
            return  # e.g. an object's radiosity { importance ... }
        block = self.add_block(i, "radiosity")
        if block is not None:
            text = f"radiosity in global_settings{self.context_text(block)}"
            self.an.find("radiosity", tok, text)

    def on_assumed_gamma(self, i: int, tok: Token) -> None:
        value, end = eval_literal(self.toks, i + 1)
        an = self.an
        if isinstance(value, float):
            an.assumed_gamma, an.gamma_literal = value, True
            an.find("assumed_gamma", tok, f"assumed_gamma {value:g}")
            an.gamma_spans.append(Span(tok.file, tok.line, tok.start, self.toks[end - 1].end,
                                       self.source(i, end)))
            if value != 1.0:
                an.warn(
                    f"{an.loc(tok)}: assumed_gamma {value:g}: the sky images only add up with "
                    "linear colours, so the rewritten scene sets assumed_gamma 1 and your "
                    "colours will look different from your own renders"
                )
        else:
            an.assumed_gamma, an.gamma_literal = None, False
            an.find("assumed_gamma", tok, "assumed_gamma from an expression")
            an.warn(f"{an.loc(tok)}: assumed_gamma is not a literal number; the rewritten "
                    "scene sets assumed_gamma 1")

    def on_ambient_light(self, i: int, tok: Token) -> None:
        if self.parent() == "global_settings":
            value, _ = eval_literal(self.toks, i + 1, color=True)
            self.an.ambient_light = value

    def on_light_source(self, i: int, tok: Token) -> None:
        span = self.block_at(i)
        looks = False
        if span is not None:
            looks = any(t.is_ident("looks_like") for t in self.toks[span[0]:span[1]])
        block = self.add_block(i, "light_source", looks_like=looks)
        if block is None:
            return
        self.an.find("light_source", tok, f"light_source{self.context_text(block)}")
        self.an.lamp_reasons.append(f"light_source at {self.an.loc(tok)}")

    def on_looks_like(self, i: int, tok: Token) -> None:
        if self.parent() != "light_source":
            return
        self.an.find("looks_like", tok, "looks_like object of a light_source")
        self.an.warn(
            f"{self.an.loc(tok)}: a light_source with a looks_like object: povsky switches the "
            "whole light off in the sky renders, so the object is missing from them (it is "
            "visible only in the lamps render)"
        )

    def on_camera(self, i: int, tok: Token) -> None:
        span = self.block_at(i)
        if span is None:
            return
        cam = _Camera(tok.file, tok.line, self.declared(i))
        t = self.toks
        sky_tok = tok
        j = span[0] + 1
        if j < span[1] and t[j].kind is TokenKind.IDENT and t[j].text in self.an.declared_cameras:
            cam.ref = t[j].text
        while j < span[1]:
            tj = t[j]
            if tj.is_punct("{") and j in self.pairs:
                j = self.pairs[j] + 1
                continue
            if tj.is_ident("sky"):
                value, end = eval_literal(t, j + 1)
                cam.has_sky, cam.sky, cam.sky_line, cam.sky_file = True, value, tj.line, tj.file
                stop = end if value is not None else min(j + 6, span[1])
                cam.sky_text = self.source(j + 1, stop)
                sky_tok = tj
            elif tj.is_ident("up", "right", "direction"):
                cam.axes[tj.text] = camera_vector(t, j + 1)
            elif tj.is_ident("location", "look_at"):
                setattr(cam, tj.text, eval_literal(t, j + 1)[0])
            elif tj.is_ident("matrix", "transform"):
                cam.transforms.append(f"'{tj.text}' at line {tj.line}")
            elif tj.is_ident("rotate"):
                value, _ = eval_literal(t, j + 1)
                if isinstance(value, tuple) and len(value) == 3:
                    cam.rotations.append((value, tj.line))
                else:
                    cam.transforms.append(f"'rotate' at line {tj.line}")
            j += 1
        if cam.declared:
            self.an.declared_cameras[cam.declared] = cam
            self.an.find("camera", tok, f"camera declared as {cam.declared}")
        else:
            self.an.cameras.append(cam)
            self.an.find("camera", tok, "camera")
        if cam.has_sky:
            self.an.find("camera_sky", sky_tok, f"camera sky {cam.sky_text}")

    def on_fog(self, i: int, tok: Token) -> None:
        block = self.add_block(i, "fog")
        if block is None:
            return
        self.an.find("fog", tok, f"fog{self.context_text(block)}: its glow is rendered once, as "
                     "the constant layer; it attenuates the sky, sun and lamps layers")

    def on_media(self, i: int, tok: Token) -> None:
        block = self.add_block(i, "media")
        if block is None:
            return
        span = self.block_at(i)
        assert span is not None
        emits = scatters = False
        for j in range(span[0] + 1, span[1]):
            if self.toks[j].is_ident("emission"):
                value, _ = eval_literal(self.toks, j + 1, color=True)
                emits = emits or not is_zero(value)
            scatters = scatters or self.toks[j].is_ident("scattering")
        if scatters:
            self.an.warn(f"{self.an.loc(tok)}: scattering media are lit only by light sources "
                         "in POV-Ray (never by radiosity): povsky's sun beam lights them, its "
                         "sky does not")
        self.an.find("media", tok, "media" + (" with emission (its glow is rendered once, as "
                                              "the constant layer)" if emits else ""))

    def on_finish(self, i: int, tok: Token) -> None:
        self.add_block(i, "finish")

    def on_emission(self, i: int, tok: Token) -> None:
        if self.parent() not in ("finish", None):
            return  # media: handled with its block; sky_sphere: removed anyway
        value, _ = eval_literal(self.toks, i + 1, color=True)
        zero = is_zero(value)
        text = "emission 0" if zero else (
            f"emission {_fmt(value)}" if value is not None else "emission (not a literal)")
        self.an.find("emission", tok, text)
        if not zero:
            self.an.lamp_reasons.append(f"emission at {self.an.loc(tok)}")

    def on_ambient(self, i: int, tok: Token) -> None:
        if self.parent() not in ("finish", None):
            return
        value, _ = eval_literal(self.toks, i + 1, color=True)
        zero = is_zero(value)
        text = "ambient 0" if zero else (
            f"ambient {_fmt(value)}" if value is not None else "ambient (not a literal)")
        self.an.find("ambient", tok, text)

    def on_shape(self, i: int, tok: Token) -> None:
        """A big sphere, box, plane or disc in the scene (or in a union/merge/object) that
        looks like a sky dome; :func:`povsky.pov.domes.find_domes` judges it with the camera
        and decides what bake does."""
        if self.parent() not in _DOME_PARENTS:
            return
        text = candidate_text(self.toks, self.pairs, i)
        if tok.text == "plane" and text is None and self.parent() is None:
            self.on_ground(i, tok)
        if text is not None:
            loc = self.an.loc(tok)
            self.an.find("sky_dome", tok, f"{text} like a sky dome")
            self.an.warn(f"{loc}: a {text} looks like a sky dome: bake removes it if it "
                         "surrounds or hangs over the camera, and povsky's sky takes its place "
                         "(`povsky inspect` lists the sky domes and what bake does with each)")

    def on_ground(self, i: int, tok: Token) -> None:
        """A top-level ``plane { y, 0 }`` (normal along an axis, not a sky dome): the scene's
        ground, evidence of its up axis (:meth:`_Analyzer.up_axis`)."""
        close = self.pairs.get(i + 1)
        shape = read_shape(self.toks, i, close) if close is not None else None
        normal = unit3(shape.values[0]) if shape is not None else None
        if normal is not None and max(abs(c) for c in normal) > 0.999999:
            axis = tuple(float(round(c)) + 0.0 for c in normal)
            self.an.grounds.append((axis, self.an.loc(tok)))  # type: ignore[arg-type]

    def on_skies_inc_cloud(self, tok: Token) -> None:
        """skies.inc's O_Cloud1/O_Cloud2 are big spheres/planes around the scene."""
        self.cloud_seen.add(tok.text)
        loc = self.an.loc(tok)
        self.an.find("sky_dome", tok, f"{tok.text} (a cloud layer object from skies.inc)")
        self.an.warn(f"{loc}: {tok.text} from skies.inc is a cloud layer around the scene: "
                     "bake removes its object { } statement, and povsky's sky takes its place "
                     "(`povsky inspect` lists the sky domes)")


def _fmt(value: Value | None) -> str:
    if isinstance(value, tuple):
        return "<" + ", ".join(f"{v:g}" for v in value) + ">"
    return f"{value:g}" if value is not None else "?"


_KEYWORDS: dict[str, Callable[[_FileScan, int, Token], None]] = {
    "sky_sphere": lambda s, i, t: s.on_sky(i, t, "sky_sphere"),
    "background": lambda s, i, t: s.on_sky(i, t, "background"),
    "global_settings": _FileScan.on_global_settings,
    "radiosity": _FileScan.on_radiosity,
    "assumed_gamma": _FileScan.on_assumed_gamma,
    "ambient_light": _FileScan.on_ambient_light,
    "light_source": _FileScan.on_light_source,
    "looks_like": _FileScan.on_looks_like,
    "camera": _FileScan.on_camera,
    "fog": _FileScan.on_fog,
    "media": _FileScan.on_media,
    "finish": _FileScan.on_finish,
    "emission": _FileScan.on_emission,
    "ambient": _FileScan.on_ambient,
    "save_file": _FileScan.on_save_file,
    "Screen_Plane": _FileScan.on_screen,
    "Screen_Object": _FileScan.on_screen,
    **{shape: _FileScan.on_shape for shape in SHAPES},
}


def _content_warnings(an: _Analyzer) -> list[str]:
    """An empty scene, one without SDL (only comments and blanks), a binary file, a scene
    without a camera: POV-Ray renders them, a user rarely means them."""
    name = an.rel(an.main)
    data = next(iter(an.sources.values()), b"")  # the main file's
    if not data.strip():
        return [f"{name} is empty: POV-Ray renders it as a black image with its default "
                "camera; is it the right file?"]
    if b"\0" in data:
        return [f"{name} is not a text file (it holds NUL bytes); is it the right file?"]
    if an.main_tokens == 0:
        return [f"{name} has no SDL, only comments and blanks: POV-Ray renders it as a black "
                "image with its default camera; is it the right file?"]
    if an.cameras:
        return []
    unseen = [i for i in an.includes if i.status in ("computed", "missing")]
    maybe = (f" (unless one of its {len(unseen)} includes povsky cannot follow has one)"
             if unseen else "")
    return [f"{name} has no camera statement{maybe}: POV-Ray uses its default camera at the "
            "origin looking along +z, which rarely shows the scene; add a camera"]


def content_warnings(analysis: SceneAnalysis, up_given: bool = False) -> list[str]:
    """The warnings of :func:`analyze` about the scene itself (empty, no SDL, not text, no
    camera), which ``bake`` prints before it renders; they come first in ``warnings``.  Then,
    unless ``up_given`` (``--up``), the note that the camera's sky was overruled by the
    ground, or that the up axis is ambiguous."""
    marks = (" is empty: ", " is not a text file ", " has no SDL, ", " has no camera statement")
    odd = [w for w in analysis.warnings[:1] if any(m in w for m in marks)]
    ups = [] if up_given else [w for w in analysis.warnings if w.startswith(_UP_NOTES)]
    return odd + ups


#: How :meth:`_Analyzer.up_axis`'s notes begin.
_UP_NOTES = ("up axis ", "the up axis is ambiguous")


def analyze(scene: Path, library_paths: Sequence[Path] = ()) -> SceneAnalysis:
    """Analyse a POV-Ray scene and the local files it includes (see the module docstring).

    Raises ``PovskyError`` for a missing scene, a lexical error (unterminated string or
    comment) or an unconditional ``#include`` that cannot be found.
    """
    given = Path(scene)
    if not given.is_file():
        raise PovskyError(f"scene file not found: {scene}")
    main = given.absolute().parent.resolve() / given.name
    an = _Analyzer(main, library_paths)
    try:
        an.scan(main)
    except PovskyError as exc:
        if b"\0" in next(iter(an.sources.values()), b""):  # a binary file, not SDL
            raise PovskyError(f"{main} is not a text scene file (it holds NUL bytes): "
                              f"{exc}") from None
        raise
    odd = _content_warnings(an)
    up, up_source = an.up_axis()
    for note in an.up_notes:
        an.warn(note)
    handedness, handedness_source = an.camera_handedness()
    legacy = an.version is None or an.version < 3.7
    if an.version is None:
        an.warn(
            "the scene has no #version: POV-Ray runs it in 3.62 compatibility mode, where "
            "finish ambient (default 0.1) lights surfaces even with radiosity; povsky puts "
            "that light in the lamps render"
        )
    if legacy and not is_zero(an.ambient_light):
        why = "no #version" if an.version is None else f"#version {an.version:g}"
        an.lamp_reasons.append(f"ambient ({why}: legacy ambient lights surfaces)")
    if an.assumed_gamma is None and an.gamma_literal and legacy:
        an.warn(
            "assumed_gamma is not set and the scene is in legacy (< 3.7) mode, where gamma "
            "handling is off; the sky images only add up with linear colours, so the rewritten "
            "scene sets assumed_gamma 1 and colours will look different from your own renders"
        )
    an.warnings[:0] = odd  # what is odd about the scene itself comes first
    return SceneAnalysis(
        main=main,
        scene_dir=an.scene_dir,
        library_paths=an.library_paths,
        system_dirs=an.system_dirs,
        files=an.files,
        findings=an.findings,
        includes=an.includes,
        blocks=an.blocks,
        up=up,
        up_source=up_source,
        has_lamps=bool(an.lamp_reasons),
        lamp_reasons=an.lamp_reasons,
        version=an.version,
        legacy_ambient=legacy,
        assumed_gamma=an.assumed_gamma,
        warnings=an.warnings,
        gamma_spans=an.gamma_spans,
        handedness=handedness,
        handedness_source=handedness_source,
        sources=an.sources,
        writes=an.writes,
    )
