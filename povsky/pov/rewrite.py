"""Rewrite a user's scene for povsky: the scene's own sky out, lamps behind a switch.

``rewrite(analysis, out_dir, lights)`` writes changed copies of the main file and of every
local include that ``analyze`` followed into ``out_dir`` (the user's files are only read). It
splices the original bytes: everything it does not change is kept byte for byte, and removed
text is replaced by a comment plus as many newlines as it spanned, so POV-Ray's line numbers
in the copies match the user's files.

Contract with the render driver
-------------------------------
The driver writes, in ``out_dir``, a file like::

    #declare POVSKY_LAMPS = 0;      // 0: a sky layer, 1: the lamps layer
    #include "<RewrittenScene.main, relative to out_dir>"
    #include "<povsky's sky, radiosity and background { rgb 0 }>"

and runs povray with **cwd = out_dir** and ``+L`` (``Library_Path``) for each of
``RewrittenScene.library_paths`` (the scene's directory, then the user's library paths), so
that image maps, fonts and computed includes still resolve. POV-Ray resolves ``#include``
names relative to the current directory, then its library paths, so the copies are laid out
like the originals: files in the scene's directory keep their relative paths; files from
elsewhere (``../x.inc``, absolute names, user library paths) go to ``povsky_ext/<n>/`` and
the ``#include`` strings naming them are rewritten. A ``#version`` the driver puts before the
include does not change the scene: a main file that does not start with ``#version`` gets
``#version 3.62;`` (what POV-Ray 3.7 assumes for such a scene, measured) at its top.

The changes
-----------
* ``sky_sphere { ... }`` and ``background { ... }`` statements are removed (povsky owns
  the sky). ``#declare S = sky_sphere { ... }`` is kept: a declared sky_sphere does nothing
  until a ``sky_sphere { S }`` statement uses it, and that statement is removed.
* ``radiosity { ... }`` inside ``global_settings`` is removed (an object's
  ``radiosity { importance ... }`` is kept); povsky adds its own.
* ``light_source { BODY }`` becomes ``light_source { #if (POVSKY_LAMPS) BODY #else <0,0,0>
  color rgb 0 #end }`` (lights ``keep``), or the black ``light_source { <0,0,0> color rgb 0
  }`` (``drop``), so a ``#declare``d light used in a union still parses. The lights in
  ``removed`` (the scene's own sun, :mod:`povsky.pov.scenesun`) become the black light in
  every mode.
* every ``finish { ... }`` and ``media { ... }`` gets ``#if (!POVSKY_LAMPS) emission 0
  #end`` before its closing brace (``drop``: ``emission 0``); a later ``emission`` overrides
  an earlier one (measured).
* the main file ends with ``#if (!POVSKY_LAMPS) global_settings { ambient_light 0 } #end``
  (``drop``: always ``ambient_light 0``). Under radiosity, finish ``ambient`` is ignored
  when the scene's (last) ``#version`` is >= 3.7, but lights surfaces in legacy scenes
  (``#version`` < 3.7, or none), default ambient 0.1 included; ``emission 0`` does not stop
  it, ``ambient_light 0`` does, and the last ``ambient_light`` wins (all measured).
* right after a leading ``#version ...;`` (else at the top, after ``#version 3.62;``):
  ``#ifndef (POVSKY_LAMPS) #declare POVSKY_LAMPS = 1; #end`` (so the copy also renders on
  its own, as the lamps-on scene) and ``global_settings { assumed_gamma 1 }``. An
  ``assumed_gamma`` other than 1, or legacy "gamma off", makes the image a non-linear
  function of the sky, so the basis images would not add up. POV-Ray keeps the *first*
  ``assumed_gamma`` and ignores later ones with a warning (measured), so it must come first;
  the scene's own literal ``assumed_gamma N`` statements are turned into comments.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from povsky import atomic
from povsky.errors import PovskyError
from povsky.pov.analysis import Block, SceneAnalysis
from povsky.pov.includes import resolve_include
from povsky.pov.safepaths import is_safe
from povsky.pov.tokenizer import eval_literal, tokenize

__all__ = ["Change", "Plan", "RewrittenScene", "rewrite", "plan", "block_key", "LAMPS_SWITCH"]

Lights = Literal["keep", "drop"]

#: The identifier the driver declares: 0 in sky layers, 1 in the lamps layer.
LAMPS_SWITCH = "POVSKY_LAMPS"
EXT_DIR = "povsky_ext"
#: the main file's copy when its own name is not one POV-Ray can take in an #include
MAIN_COPY = "povsky_main.pov"

_LAMP_ON = f" #if ({LAMPS_SWITCH}) "
_LAMP_OFF = " #else <0,0,0> color rgb 0 #end "
_BLACK_LAMP = " <0,0,0> color rgb 0 "
_NO_EMISSION = {"keep": f" #if (!{LAMPS_SWITCH}) emission 0 #end ", "drop": " emission 0 "}
_PROLOGUE = (
    f" #ifndef ({LAMPS_SWITCH}) #declare {LAMPS_SWITCH} = 1; #end"
    " global_settings { assumed_gamma 1 } "
)
_LEGACY_VERSION = "#version 3.62;"
_EPILOGUE = {
    "keep": (
        "\n// povsky: added by the rewrite (see povsky.pov.rewrite)\n"
        f"#if (!{LAMPS_SWITCH}) global_settings {{ ambient_light 0 }} #end\n"
    ),
    "drop": (
        "\n// povsky: added by the rewrite (see povsky.pov.rewrite)\n"
        "global_settings { ambient_light 0 }\n"
    ),
}


@dataclass(frozen=True)
class Change:
    """One change the rewrite makes: a kind, where, and what (for ``povsky inspect``)."""

    kind: str  # remove, lamp, emission, include, prologue, epilogue
    file: Path
    line: int
    text: str


@dataclass(frozen=True)
class _Edit:
    start: int
    end: int
    text: str
    order: int = 0  # among insertions at the same offset


@dataclass
class Plan:
    """What ``rewrite`` will do: edits per source file, destinations, changes."""

    lights: Lights
    dest: dict[Path, str] = field(default_factory=dict)  # source -> path relative to out_dir
    edits: dict[Path, list[_Edit]] = field(default_factory=dict)
    changes: list[Change] = field(default_factory=list)

    def add(self, path: Path, edit: _Edit) -> None:
        self.edits.setdefault(path, []).append(edit)


@dataclass(frozen=True)
class RewrittenScene:
    """The rewritten copy: ``main`` to include from the driver, every file written, the
    directories the driver passes as ``+L``, and the list of changes."""

    main: Path
    files: list[Path]
    out_dir: Path
    library_paths: tuple[Path, ...]
    changes: list[Change]
    #: each copy's name relative to ``out_dir`` -> the user's file it copies (same lines)
    copies: dict[str, Path] = field(default_factory=dict)


def _removed(kind: str, original: bytes) -> str:
    return f"/* povsky: removed {kind} */" + "\n" * original.count(b"\n")


def _string_literal(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _destinations(analysis: SceneAnalysis) -> dict[Path, str]:
    dest: dict[Path, str] = {}
    ext_dirs: dict[Path, int] = {}
    main_key = analysis.main.resolve()
    for path in analysis.files:
        if path == main_key:
            # the driver's wrapper #includes the main copy by name: POV-Ray takes only
            # ASCII names there (povsky.pov.safepaths)
            name = analysis.main.name
            dest[path] = name if is_safe(name) and not name.startswith(EXT_DIR) else MAIN_COPY
        elif path.is_relative_to(analysis.scene_dir):
            dest[path] = path.relative_to(analysis.scene_dir).as_posix()
        else:
            n = ext_dirs.setdefault(path.parent, len(ext_dirs))
            dest[path] = f"{EXT_DIR}/{n}/{path.name}"
    return dest


def block_key(block: Block) -> tuple[Path, int]:
    """How ``removed`` names a block: its file (resolved) and byte offset."""
    return block.file.resolve(), block.start


def plan(analysis: SceneAnalysis, lights: Lights, out_dir: Path | None = None, *,
         removed: Mapping[tuple[Path, int], str] | None = None,
         extra: Mapping[Path, Sequence[tuple[int, str]]] | None = None) -> Plan:
    """Decide every edit (also used by ``povsky inspect``); ``out_dir`` only matters for
    deciding which ``#include`` strings need rewriting (default: a placeholder).

    ``removed``: light_source blocks (:func:`block_key`) to replace by a black light, with
    the reason shown by ``inspect``.  ``extra``: text to insert per file (resolved path) at
    byte offsets, before any other insertion there (the scene-sun probe's ``#debug`` lines).
    """
    if lights not in ("keep", "drop"):
        raise PovskyError(f"--lights must be 'keep' or 'drop', not {lights!r}")
    p = Plan(lights)
    p.dest = _destinations(analysis)
    for block in analysis.blocks:
        _plan_block(p, analysis, block, removed or {})
    for path, inserts in (extra or {}).items():
        for offset, text in inserts:
            p.add(path, _Edit(offset, offset, text, order=0))
    for span in analysis.gamma_spans:
        key = span.file.resolve()
        text = " ".join(span.text.split())
        newlines = "\n" * span.text.count("\n")
        p.add(key, _Edit(span.start, span.end, f"/* povsky: {text} */{newlines}"))
        p.changes.append(Change("remove", span.file, span.line,
                                f"remove {text} (povsky sets assumed_gamma 1 first)"))
    _plan_includes(p, analysis, out_dir or Path("/nonexistent-povsky-out"))
    main = analysis.main.resolve()
    data = analysis.sources[main]
    at, line = _after_leading_version(data)
    prologue = _PROLOGUE
    if at is None:
        at = 3 if data.startswith(b"\xef\xbb\xbf") else 0
        prologue = _LEGACY_VERSION + prologue
        p.changes.append(Change("prologue", analysis.main, 1,
                                "insert '#version 3.62;' at the top: the file does not start "
                                "with #version, and that is what POV-Ray assumes then"))
    p.add(main, _Edit(at, at, prologue, order=-1))
    p.changes.append(Change("prologue", analysis.main, line,
                            "insert global_settings { assumed_gamma 1 } first (POV-Ray keeps the "
                            "first assumed_gamma and ignores later ones), and a default "
                            f"{LAMPS_SWITCH} = 1 so the copy renders on its own"))
    p.add(main, _Edit(len(data), len(data), _EPILOGUE[lights], order=9))
    when = "in the sky renders" if lights == "keep" else "in every render (lights=drop)"
    p.changes.append(Change("epilogue", analysis.main, data.count(b"\n") + 1,
                            f"append global_settings {{ ambient_light 0 }} {when}"))
    return p


def _after_leading_version(data: bytes) -> tuple[int | None, int]:
    """Offset just after a leading '#version N;' statement (None if the file does not start
    with #version), and its line."""
    tokens = tokenize(data, "main")
    if not tokens or not tokens[0].is_directive("version"):
        return None, 1
    value, k = eval_literal(tokens, 1)
    if value is None:
        return None, 1
    last = tokens[k] if k < len(tokens) and tokens[k].is_punct(";") else tokens[k - 1]
    return last.end, last.line


def _plan_block(p: Plan, analysis: SceneAnalysis, block: Block,
                removed: Mapping[tuple[Path, int], str]) -> None:
    key = block.file.resolve()
    data = analysis.sources[key]
    where = block.file
    if block.kind in ("sky_sphere", "background", "radiosity"):
        if block.declared and block.kind != "radiosity":
            p.changes.append(Change("keep", where, block.line,
                                    f"keep the declaration {block.declared} = {block.kind} "
                                    "(it does nothing until used)"))
            return
        end = block.close + 1
        p.add(key, _Edit(block.start, end, _removed(block.kind, data[block.start:end])))
        p.changes.append(Change("remove", where, block.line, f"remove {block.kind}"))
    elif block.kind == "light_source":
        reason = removed.get(block_key(block))
        if reason is not None:
            body = data[block.open + 1:block.close]
            p.add(key, _Edit(block.open + 1, block.close,
                             _BLACK_LAMP + "\n" * body.count(b"\n")))
            text = f"light_source replaced by a black light: {reason}"
        elif p.lights == "keep":
            p.add(key, _Edit(block.open + 1, block.open + 1, _LAMP_ON))
            p.add(key, _Edit(block.close, block.close, _LAMP_OFF, order=1))
            text = f"light_source on only when {LAMPS_SWITCH} (the lamps render)"
        else:
            body = data[block.open + 1:block.close]
            p.add(key, _Edit(block.open + 1, block.close,
                             _BLACK_LAMP + "\n" * body.count(b"\n")))
            text = "light_source replaced by a black light (lights=drop)"
        p.changes.append(Change("lamp", where, block.line, text))
    elif block.kind in ("finish", "media"):
        p.add(key, _Edit(block.close, block.close, _NO_EMISSION[p.lights]))
        when = "in the sky renders" if p.lights == "keep" else "always (lights=drop)"
        p.changes.append(Change("emission", where, block.line,
                                f"{block.kind}: emission 0 {when}"))


def _plan_includes(p: Plan, analysis: SceneAnalysis, out_dir: Path) -> None:
    written = {Path(os.path.normpath(out_dir / rel)) for rel in p.dest.values()}

    def exists(path: Path) -> bool:
        if path.is_relative_to(out_dir):
            return path in written
        return path.is_file()

    dirs = (out_dir, *analysis.system_dirs, *analysis.library_paths)
    for inc in analysis.includes:
        if inc.status != "local" or inc.resolved is None or inc.name is None:
            continue
        target = p.dest[inc.resolved]
        found = resolve_include(inc.name, dirs, exists)
        if found == Path(os.path.normpath(out_dir / target)):
            continue
        p.add(inc.file.resolve(), _Edit(inc.start, inc.end, _string_literal(target)))
        p.changes.append(Change("include", inc.file, inc.line,
                                f'#include "{inc.name}" -> "{target}"'))


def _apply(data: bytes, edits: Iterable[_Edit]) -> bytes:
    """Splice edits into data; edits inside a replaced span are dropped."""
    ordered = sorted(edits, key=lambda e: (e.start, e.order, -e.end))
    out: list[bytes] = []
    pos = 0
    for e in ordered:
        if e.start < pos:
            continue  # inside a span already replaced
        out.append(data[pos:e.start])
        out.append(e.text.encode("latin-1"))
        pos = e.end
    out.append(data[pos:])
    return b"".join(out)


def rewrite(analysis: SceneAnalysis, out_dir: Path, lights: Lights, *,
            removed: Mapping[tuple[Path, int], str] | None = None,
            extra: Mapping[Path, Sequence[tuple[int, str]]] | None = None) -> RewrittenScene:
    """Write the rewritten scene into ``out_dir`` (see the module docstring for the changes
    and the driver contract; ``removed`` and ``extra`` as for :func:`plan`). The user's files
    are never written; a file that changed since ``analyze`` read it is an error (analyse
    again)."""
    out_dir = Path(out_dir).absolute()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PovskyError(f"cannot create {out_dir}: {exc.strerror or exc}") from exc
    out_dir = out_dir.resolve()
    p = plan(analysis, lights, out_dir, removed=removed, extra=extra)
    sources = set(analysis.files)
    for src, rel in p.dest.items():
        dest = (out_dir / rel).resolve()
        if dest in sources:
            raise PovskyError(
                f"refusing to write {dest}: it is one of the scene's own files; choose an "
                "output directory outside the scene's directory layout"
            )
        try:
            current = hashlib.sha256(src.read_bytes()).hexdigest()
        except OSError as exc:
            raise PovskyError(f"cannot read {src}: {exc.strerror or exc}") from exc
        if current != analysis.files[src]:
            raise PovskyError(f"{src} changed since it was analysed; run povsky again")
    written: list[Path] = []
    for src, rel in p.dest.items():
        dest = out_dir / rel
        atomic.write_bytes(dest, _apply(analysis.sources[src], p.edits.get(src, [])))
        written.append(dest)
    return RewrittenScene(
        main=out_dir / p.dest[analysis.main.resolve()],
        files=written,
        out_dir=out_dir,
        library_paths=(analysis.scene_dir, *analysis.library_paths),
        changes=p.changes,
        copies={rel: src for src, rel in p.dest.items()},
    )
