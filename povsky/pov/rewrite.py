"""Rewrite a user's scene for povsky: the scene's own sky out, one copy per layer.

``rewrite(analysis, out_dir, lights, layer=...)`` writes changed copies of the main file and of
every local include that ``analyze`` followed into ``out_dir`` (the user's files are only read). It
splices the original bytes: everything it does not change is kept byte for byte, and removed
text is replaced by a comment plus as many newlines as it spanned, so POV-Ray's line numbers
in the copies match the user's files.

Contract with the render driver
-------------------------------
The driver writes, in ``out_dir``, a file like::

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

Layers: one copy each, literal edits only
-----------------------------------------
Each layer of the composite renders its own copy (``layer``, :data:`LAYERS`), so the copies
hold only literal edits: a directive inside a block (``#if (...) emission 0 #end``) breaks
POV-Ray's parser in real scenes (the last ``texture`` of a layered texture in a ``#declare``:
"No matching } in 'finish', # found instead", measured), a literal never does, and
``emission`` parses under every ``#version`` (3.1 to 3.7, measured), so version switches need
nothing special.

* ``sky`` (sky, overcast, sun and escape renders): every light source black, every finish and
  media ``emission 0``, fog colour black (it still attenuates), ``ambient_light 0``.
* ``lamps``: the scene's lights and glow on; media emission 0 and fog black.
* ``constant`` (the fog's and emitting media's glow, weight 1 in every frame, and direct
  renders without lamps): lights black, finishes ``emission 0``, media and fog as written.
* ``full`` (direct renders with the lamps): the scene as written (its own sun still removed).

The sum of the layers is the scene: fog blends ``colour (1 - T) + object T``, so its glow
(constant layer) and its attenuation of the light (every other layer) add up; media emission
adds; absorbing and scattering media are linear in the light and stay everywhere (POV-Ray
lights scattering media with light sources only, never radiosity).

The changes
-----------
* ``sky_sphere { ... }`` and ``background { ... }`` statements are removed (povsky owns
  the sky). ``#declare S = sky_sphere { ... }`` is kept: a declared sky_sphere does nothing
  until a ``sky_sphere { S }`` statement uses it, and that statement is removed.
* ``radiosity { ... }`` inside ``global_settings`` is removed (an object's
  ``radiosity { importance ... }`` is kept); povsky adds its own.
* ``light_source { BODY }`` becomes the black ``light_source { <0,0,0> color rgb 0 }`` where
  the layer has no lights (so a ``#declare``d light used in a union still parses); the lights
  in ``removed`` (the scene's own sun, :mod:`povsky.pov.scenesun`) are black in every layer.
* ``finish { ... }`` and ``media { ... }`` get `` emission 0 `` before their closing brace
  where the layer has no glow / media: a later ``emission`` overrides an earlier one
  (measured). ``fog { ... }`` gets a black colour with the fog's transmit (and, for a filtering
  fog, one more glowless fog that filters, :mod:`povsky.pov.fogsplit`) where the layer has no
  fog: it attenuates exactly as before and adds no glow. A filter or transmit that is not a
  literal is refused, naming the fog.
* the main file ends with ``global_settings { ambient_light 0 }`` where the layer has no
  glow: under radiosity, finish ``ambient`` is ignored when the scene's (last) ``#version``
  is >= 3.7, but lights surfaces in legacy scenes (``#version`` < 3.7, or none), default
  ambient 0.1 included; ``emission 0`` does not stop it, ``ambient_light 0`` does, and the
  last ``ambient_light`` wins (all measured).
* right after a leading ``#version ...;`` (else at the top, after ``#version 3.62;``):
  ``global_settings { assumed_gamma 1 }``. An ``assumed_gamma`` other than 1, or legacy
  "gamma off", makes the image a non-linear function of the sky, so the basis images would
  not add up. POV-Ray keeps the *first* ``assumed_gamma`` and ignores later ones with a
  warning (measured), so it must come first; the scene's own literal ``assumed_gamma N``
  statements are turned into comments.
* ``cuts`` (sky domes, :mod:`povsky.pov.domes`) are removed like ``sky_sphere``.
* the main file's ``#local`` statements outside every macro become ``#declare``: that is
  what they mean in a main file, but the driver includes the copy, where a ``#local`` would
  make a new identifier local to it (:mod:`povsky.pov.toplocals`).
"""

from __future__ import annotations

import hashlib
import os
import re
import stat
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from povsky import atomic
from povsky.errors import PovskyError
from povsky.pov.analysis import Block, SceneAnalysis
from povsky.pov.fogsplit import fog_colour, glowless
from povsky.pov.includes import resolve_include
from povsky.pov.safepaths import is_safe
from povsky.pov.tokenizer import eval_literal, tokenize
from povsky.pov.toplocals import main_file_locals

__all__ = ["Change", "Cut", "LAYERS", "Plan", "RewrittenScene", "block_key", "needs_constant_layer",
           "plan", "rewrite"]

Lights = Literal["keep", "drop"]

EXT_DIR = "povsky_ext"
#: the main file's copy when its own name is not one POV-Ray can take in an #include
MAIN_COPY = "povsky_main.pov"

_BLACK_LAMP = " <0,0,0> color rgb 0 "
_NO_EMISSION = " emission 0 "
_PROLOGUE = " global_settings { assumed_gamma 1 } "
_LEGACY_VERSION = "#version 3.62;"
_EPILOGUE = (
    "\n// povsky: added by the rewrite (see povsky.pov.rewrite)\n"
    "global_settings { ambient_light 0 }\n"
)

#: What each layer's copy keeps of the scene (see the module docstring): its light sources,
#: the glow of its finishes (emission; legacy ambient), the emission of its media, its fog.
Layer = Literal["sky", "lamps", "constant", "full"]
LAYERS: dict[str, dict[str, bool]] = {
    "sky": {"lights": False, "glow": False, "media": False, "fog": False},
    "lamps": {"lights": True, "glow": True, "media": False, "fog": False},
    "constant": {"lights": False, "glow": False, "media": True, "fog": True},
    "full": {"lights": True, "glow": True, "media": True, "fog": True},
}
_FOG_FILTER = re.compile(rb"\b(rgbf|rgbt|rgbft|filter|transmit)\b")
_MEDIA_EMISSION = re.compile(rb"\bemission\b")


def _keeps(layer: str, lights: str) -> dict[str, bool]:
    """What ``layer``'s copy keeps; ``lights="drop"`` keeps no light and no glow anywhere."""
    if layer not in LAYERS:
        raise PovskyError(f"internal: unknown layer {layer!r}")
    keeps = dict(LAYERS[layer])
    if lights == "drop":
        keeps["lights"] = keeps["glow"] = False
    return keeps


@dataclass(frozen=True)
class Change:
    """One change the rewrite makes: a kind, where, and what (for ``povsky inspect``)."""

    kind: str  # remove, lamp, emission, include, prologue, epilogue, local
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
    layer: str = "sky"
    keeps: dict[str, bool] = field(default_factory=lambda: dict(LAYERS["sky"]))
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


@dataclass(frozen=True)
class Cut:
    """A span of a file the rewrite removes entirely (e.g. a sky dome object), with what it
    is for ``inspect``: bytes ``start:end`` of ``file`` (line ``line``)."""

    file: Path
    line: int
    start: int
    end: int
    what: str


def plan(analysis: SceneAnalysis, lights: Lights, out_dir: Path | None = None, *,
         removed: Mapping[tuple[Path, int], str] | None = None,
         extra: Mapping[Path, Sequence[tuple[int, str]]] | None = None,
         cuts: Sequence[Cut] = (), layer: Layer = "sky") -> Plan:
    """Decide every edit (also used by ``povsky inspect``); ``out_dir`` only matters for
    deciding which ``#include`` strings need rewriting (default: a placeholder).

    ``removed``: light_source blocks (:func:`block_key`) to replace by a black light, with
    the reason shown by ``inspect``.  ``extra``: text to insert per file (resolved path) at
    byte offsets, before any other insertion there (the scene-sun probe's ``#debug`` lines).
    ``cuts``: spans removed entirely (sky domes, :mod:`povsky.pov.domes`); edits inside them
    are dropped.  ``layer``: which copy (:data:`LAYERS`).
    """
    if lights not in ("keep", "drop"):
        raise PovskyError(f"--lights must be 'keep' or 'drop', not {lights!r}")
    p = Plan(lights, layer, _keeps(layer, lights))
    p.dest = _destinations(analysis)
    for block in analysis.blocks:
        _plan_block(p, analysis, block, removed or {})
    for cut in cuts:
        key = cut.file.resolve()
        original = analysis.sources[key][cut.start:cut.end]
        p.add(key, _Edit(cut.start, cut.end, _removed(cut.what, original), order=5))
        p.changes.append(Change("remove", cut.file, cut.line, f"remove {cut.what}"))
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
    at, line = _after_leading_version(data, analysis.main)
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
                            "first assumed_gamma and ignores later ones)"))
    for tok in main_file_locals(tokenize(data, analysis.main)):
        p.add(main, _Edit(tok.start, tok.end, "#declare"))
        p.changes.append(Change("local", analysis.main, tok.line,
                                "#local -> #declare (what it means outside a macro of the main "
                                "file; the driver includes the copy, see povsky.pov.toplocals)"))
    if not p.keeps["glow"]:
        p.add(main, _Edit(len(data), len(data), _EPILOGUE, order=9))
        p.changes.append(Change("epilogue", analysis.main, data.count(b"\n") + 1,
                                f"append global_settings {{ ambient_light 0 }} {_when(p)}"))
    return p


def _when(p: Plan) -> str:
    """Which renders a change of the sky layer's copy applies to, for ``inspect``."""
    if p.layer != "sky":
        return f"(the {p.layer} layer)"
    return "in the sky renders" if p.lights == "keep" else "in every render (lights=drop)"


def _after_leading_version(data: bytes, path: Path) -> tuple[int | None, int]:
    """Offset just after a leading '#version N;' statement (None if the file does not start
    with #version), and its line.  (Tokenized as ``path``, as the analysis did: the tokenizer
    keeps that list, a 10 MB scene is not tokenized again.)"""
    tokens = tokenize(data, path)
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
        body = data[block.open + 1:block.close]
        black = _Edit(block.open + 1, block.close, _BLACK_LAMP + "\n" * body.count(b"\n"))
        if reason is not None:
            p.add(key, black)
            text = f"light_source replaced by a black light: {reason}"
        elif p.keeps["lights"]:
            text = "light_source kept (the lamps layer)"
        elif p.lights == "drop":
            p.add(key, black)
            text = "light_source replaced by a black light (lights=drop)"
        else:
            p.add(key, black)
            text = f"light_source replaced by a black light {_when(p)} (on in the lamps layer)"
        p.changes.append(Change("lamp", where, block.line, text))
    elif block.kind == "finish" and not p.keeps["glow"]:
        p.add(key, _Edit(block.close, block.close, _NO_EMISSION))
        p.changes.append(Change("emission", where, block.line, f"finish: emission 0 {_when(p)}"))
    elif block.kind == "media" and not p.keeps["media"]:
        p.add(key, _Edit(block.close, block.close, _NO_EMISSION))
        p.changes.append(Change("emission", where, block.line,
                                f"media: emission 0 {_when(p)} (its glow is the constant layer)"))
    elif block.kind == "fog":
        body = data[block.open + 1:block.close]
        colour = fog_colour(body)
        if colour is None or (colour.rgb is None and _FOG_FILTER.search(body)):
            raise PovskyError(
                f"{block.where}: fog whose colour is not a literal but has a filter or transmit "
                "part: povsky splits fog into its glow (a constant layer) and its attenuation "
                "of the light (the other layers) from the colour's values; write the fog's "
                "colour as a literal (e.g. color rgbft <0.3, 0.5, 0.2, 1, 0>)")
        if not p.keeps["fog"]:
            inside, after = glowless(colour)
            if after and (block.declared or block.macro or block.conditional):
                raise PovskyError(
                    f"{block.where}: a filtering fog inside #declare/#macro/#if: povsky adds "
                    "a second fog after it for the filter (see povsky.pov.fogsplit); write it "
                    "as a plain fog statement")
            p.add(key, _Edit(block.close, block.close, inside))
            if after:
                p.add(key, _Edit(block.close + 1, block.close + 1, after))
            p.changes.append(Change("fog", where, block.line,
                                    f"fog: colour black {_when(p)} (it still attenuates"
                                    f"{', and filters' if after else ''}; its glow is the "
                                    "constant layer)"))


def needs_constant_layer(analysis: SceneAnalysis) -> bool:
    """True when the scene has fog or media that emit: their glow is a constant layer."""
    for block in analysis.blocks:
        if block.kind == "fog":
            return True
        if block.kind == "media":
            body = analysis.sources[block.file.resolve()][block.open:block.close]
            if _MEDIA_EMISSION.search(body):
                return True
    return False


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


def _private_mode(mode: int, folder_mode: int) -> int:
    """``mode`` without the group/other bits that ``folder_mode`` (the folder holding the
    file) keeps from them (no search bit: they cannot reach the file)."""
    if not folder_mode & stat.S_IXOTH:
        mode &= ~0o007
    if not folder_mode & stat.S_IXGRP:
        mode &= ~0o070
    return mode


def copy_modes(src: Path, dest: Path, out_dir: Path) -> int:
    """The permission bits of ``src``'s copy ``dest``, and its folders under ``out_dir`` made
    (or narrowed) to no more than the source's: a copy is never readable by anyone who could
    not read the original (a 0600 file, or one in a 0700 folder, stays the owner's).  The
    copy keeps the source's read/write bits (never execute, setuid or sticky; always the
    owner's read and write, for povray and the next bake)."""
    try:
        folder = os.stat(src.parent).st_mode
        mode = _private_mode(stat.S_IMODE(os.stat(src).st_mode) & 0o666 | 0o600, folder)
    except OSError:
        return 0o600
    ancestors = [src.parent, *src.parent.parents]
    folders = [d for d in [dest.parent, *dest.parent.parents] if d.is_relative_to(out_dir)
               and d != out_dir]
    for depth, made in reversed(list(enumerate(folders))):
        source = ancestors[min(depth, len(ancestors) - 1)]
        try:
            wanted = stat.S_IMODE(os.stat(source).st_mode) & 0o777 | 0o700
            made.mkdir(exist_ok=True)
            current = stat.S_IMODE(os.stat(made).st_mode)
            if current & ~wanted:
                os.chmod(made, current & wanted)
        except OSError as exc:
            raise PovskyError(f"cannot create {made}: {exc.strerror or exc}") from None
    return mode


def rewrite(analysis: SceneAnalysis, out_dir: Path, lights: Lights, *,
            removed: Mapping[tuple[Path, int], str] | None = None,
            extra: Mapping[Path, Sequence[tuple[int, str]]] | None = None,
            cuts: Sequence[Cut] = (), layer: Layer = "sky") -> RewrittenScene:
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
    p = plan(analysis, lights, out_dir, removed=removed, extra=extra, cuts=cuts, layer=layer)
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
        file_mode = copy_modes(src, dest, out_dir)
        atomic.write_bytes(dest, _apply(analysis.sources[src], p.edits.get(src, [])),
                           mode=file_mode)
        written.append(dest)
    return RewrittenScene(
        main=out_dir / p.dest[analysis.main.resolve()],
        files=written,
        out_dir=out_dir,
        library_paths=(analysis.scene_dir, *analysis.library_paths),
        changes=p.changes,
        copies={rel: src for src, rel in p.dest.items()},
    )
