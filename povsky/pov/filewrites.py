"""The files a scene writes itself, and which of them povsky lets it write.

POV-Ray runs the scene's ``#fopen F NAME write`` / ``append`` (and ``photons { save_file NAME
}``) on every render; povsky renders a scene many times (each basis image, probes, parse
checks), from the bake's ``sdl/`` folder (or a layer's folder under it), never from the
scene's own folder.  So:

* a **bare file name** (``"log.txt"``, ``"./log.txt"``) is allowed: it lands in the folder
  povray runs in, inside the bake directory (``sdl/log.txt``), rewritten by every render;
* any other literal name (absolute, ``../``, a sub-folder) is refused before any render,
  naming its file:line: it would write outside the bake directory (or into a folder that
  does not exist there);
* a **computed** name (``concat(...)``, a variable) cannot be read before POV-Ray runs: it is
  allowed when povray is confined (:mod:`povsky.pov.confine`: the kernel refuses a write
  outside the run's folder, and the render fails at that line), refused otherwise.  So is a
  literal write inside ``#if``/``#macro`` (it may never run): with confinement povsky warns,
  without it povsky refuses.

``povsky inspect`` lists every write with its file:line and verdict.
"""

from __future__ import annotations

import posixpath
import re
from collections.abc import Sequence

from povsky.pov import confine
from povsky.pov.analysis import FileWrite, SceneAnalysis
from povsky.pov.tokenizer import Token, TokenKind

__all__ = ["check_writes", "fopen_target", "is_bare_name", "refusal", "save_file_target",
           "verdict", "write_failure"]

_MODES = ("read", "write", "append")
_REFUSED_WRITE = re.compile(r"Cannot open user file\s+(.+?)\s+\((write|append)\)", re.S)


def fopen_target(tokens: Sequence[Token], i: int) -> tuple[str | None, str | None]:
    """For ``#fopen`` at ``tokens[i]``: (the literal file name or None when computed, the mode
    ``read``/``write``/``append`` or None when povsky cannot find it)."""
    depth, j = 0, i + 2  # after '#fopen IDENT'
    while j < len(tokens) and j < i + 400:
        tok = tokens[j]
        if tok.kind is TokenKind.PUNCT and tok.text in "([{<":
            depth += 1
        elif tok.kind is TokenKind.PUNCT and tok.text in ")]}>":
            depth -= 1
        elif depth == 0 and tok.kind is TokenKind.IDENT and tok.text in _MODES:
            name = tokens[i + 2] if j == i + 3 else None
            literal = name is not None and name.kind is TokenKind.STRING
            return (str(name.value) if literal else None), tok.text
        elif tok.kind is TokenKind.DIRECTIVE:
            break
        j += 1
    return None, None


def save_file_target(tokens: Sequence[Token], i: int) -> str | None:
    """The literal name after ``save_file`` at ``tokens[i]`` (None when computed)."""
    nxt = tokens[i + 1] if i + 1 < len(tokens) else None
    return str(nxt.value) if nxt is not None and nxt.kind is TokenKind.STRING else None


def is_bare_name(name: str) -> bool:
    """True for a file name without a folder (``log.txt``, ``./log.txt``)."""
    norm = posixpath.normpath(name.replace("\\", "/"))
    return bool(name.strip()) and "/" not in norm and norm not in (".", "..")


def verdict(write: FileWrite, confined: bool | None = None) -> tuple[bool, str]:
    """(allowed, why) for one write; ``confined`` defaults to :func:`confine.available`."""
    confined = confine.available() if confined is None else confined
    if write.name is not None and is_bare_name(write.name):
        return True, "allowed: a bare file name, written in the bake's sdl/ folder"
    if write.name is None:
        if confined:
            return True, ("allowed: a computed name; povray may write only inside the bake "
                          "directory (a write elsewhere fails at this line)")
        return False, ("refused: a computed file name, and povsky cannot confine POV-Ray's "
                       "file writes on this system (no Landlock), so it cannot check it")
    if write.conditional and confined:
        return True, ("warning: writes outside the bake directory if it runs (it is inside "
                      "#if/#macro); povray may write only inside the bake directory, so the "
                      "render then fails at this line")
    return False, "refused: writes outside the bake directory"


def _advice(write: FileWrite) -> str:
    if write.name is not None:
        base = posixpath.basename(write.name.replace("\\", "/").rstrip("/")) or "log.txt"
        return (f'write a bare file name instead (e.g. "{base}": it lands in the bake\'s sdl/ '
                "folder), or remove the statement")
    return 'give it a literal bare file name (e.g. "log.txt"), or remove the statement'


def check_writes(analysis: SceneAnalysis, confined: bool | None = None) -> list[str]:
    """Warnings for the writes povsky lets through with a doubt; PovskyError (raised by the
    caller's :func:`refusal`) is built from the first refused write."""
    return [f"{analysis.rel(w.file)}:{w.line}: {w.statement}: {why}"
            for w in analysis.writes
            for ok, why in [verdict(w, confined)] if ok and why.startswith("warning")]


def refusal(analysis: SceneAnalysis, confined: bool | None = None) -> str | None:
    """The message refusing the scene's first write povsky does not allow, or None."""
    for w in analysis.writes:
        ok, why = verdict(w, confined)
        if ok:
            continue
        what = "photon map" if w.mode == "save_file" else "file"
        if w.name is None:
            return (f"{w.file}:{w.line}: {w.statement}: the scene writes a {what} whose name "
                    "povsky cannot check, and POV-Ray's file writes cannot be confined to the "
                    "bake directory on this system (Linux Landlock is not available): "
                    f"{_advice(w)}")
        return (f"{w.file}:{w.line}: {w.statement}: the scene writes a {what} outside the bake "
                "directory (povsky runs the scene many times, from the bake's sdl/ folder, "
                f"and lets it write only there): {_advice(w)}")
    return None


def write_failure(text: str) -> str | None:
    """When POV-Ray's message is a refused write (``Cannot open user file X (append)``): the
    file it tried, else None."""
    m = _REFUSED_WRITE.search(text)
    return re.sub(r"\s*\n\s*", "", m.group(1)) if m else None  # POV-Ray wraps at 80 columns
