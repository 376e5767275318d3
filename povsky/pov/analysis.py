"""What a scene analysis finds: findings, includes, rewritable blocks, and their file:line.

:func:`povsky.pov.scene.analyze` fills a :class:`SceneAnalysis`; the rewriter
(:mod:`povsky.pov.rewrite`) and ``povsky inspect`` read it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

__all__ = ["Block", "FileWrite", "Finding", "Include", "IncludeStatus", "SceneAnalysis", "Span",
           "Vec3", "relative_to_scene"]

Vec3 = tuple[float, float, float]
IncludeStatus = Literal["local", "standard", "computed", "missing"]


@dataclass(frozen=True)
class Finding:
    """Something povsky found: ``kind`` (e.g. "sky_sphere"), where, and a short text."""

    kind: str
    file: Path
    line: int
    text: str

    @property
    def where(self) -> str:
        """``file:line``."""
        return f"{self.file}:{self.line}"


@dataclass(frozen=True)
class Include:
    """One ``#include`` directive and how it resolved."""

    file: Path  # the including file
    line: int
    name: str | None  # the literal file name; None when computed
    resolved: Path | None
    status: IncludeStatus
    start: int  # byte span of the name's string token (or of the directive, if computed)
    end: int
    conditional: bool  # inside #if/#macro/#while...: it may never run


@dataclass(frozen=True)
class FileWrite:
    """A file the scene itself writes: ``#fopen ID NAME write|append`` or ``save_file NAME``
    (photons); ``name`` is the literal file name, None when computed."""

    file: Path  # the file that holds the statement
    line: int
    mode: str  # "write", "append" or "save_file"
    name: str | None
    conditional: bool  # inside #if/#macro/#while...: it may never run

    @property
    def statement(self) -> str:
        """The statement as the user wrote it, roughly: ``#fopen ... "x.txt" append``."""
        shown = f'"{self.name}"' if self.name is not None else "(a computed name)"
        if self.mode == "save_file":
            return f"save_file {shown}"
        return f"#fopen ... {shown} {self.mode}"


@dataclass(frozen=True)
class Block:
    """A ``keyword { ... }`` block the rewriter may change, with byte offsets in ``file``."""

    kind: str  # light_source, sky_sphere, background, radiosity, finish, media
    file: Path
    line: int
    start: int  # the keyword
    open: int  # the '{'
    close: int  # the '}'
    declared: str | None = None  # NAME in '#declare NAME = kind {...}'
    macro: str | None = None  # enclosing #macro, if any
    conditional: bool = False  # inside #if/#switch/#while/#for
    looks_like: bool = False  # a light_source with a looks_like object

    @property
    def where(self) -> str:
        """``file:line``."""
        return f"{self.file}:{self.line}"


@dataclass(frozen=True)
class Span:
    """A byte span of source text, e.g. a literal ``assumed_gamma 2.2`` statement."""

    file: Path
    line: int
    start: int
    end: int
    text: str


@dataclass
class SceneAnalysis:
    """Everything ``analyze`` found.

    ``main`` is the scene file (absolute, in the resolved scene directory); ``files`` maps each
    followed file, main first, by its resolved path to its sha256; ``sources`` keeps the bytes
    that were analysed (same keys). Findings name files by these paths.
    """

    main: Path
    scene_dir: Path
    library_paths: tuple[Path, ...]
    system_dirs: tuple[Path, ...]  # POV-Ray's own include directories (standard includes)
    files: dict[Path, str]
    findings: list[Finding]
    includes: list[Include]
    blocks: list[Block]
    up: Vec3
    up_source: str
    has_lamps: bool
    lamp_reasons: list[str]
    version: float | None  # the last literal #version (None: no #version, POV-Ray 3.62 mode)
    legacy_ambient: bool  # version < 3.7: finish ambient lights surfaces under radiosity
    assumed_gamma: float | None  # the last literal assumed_gamma; None when absent/computed
    warnings: list[str]
    gamma_spans: list[Span] = field(default_factory=list)  # literal assumed_gamma statements
    #: +1: POV-Ray's usual left-handed camera; -1: a mirrored (right-handed) camera
    handedness: int = 1
    handedness_source: str = "default"
    sources: dict[Path, bytes] = field(repr=False, default_factory=dict)
    #: every file write of the scene's own (``#fopen ... write/append``, ``save_file``)
    writes: list[FileWrite] = field(default_factory=list)

    def of_kind(self, kind: str) -> list[Finding]:
        """Findings of one kind, in scene order."""
        return [f for f in self.findings if f.kind == kind]

    def blocks_of(self, kind: str) -> list[Block]:
        """Rewrite blocks of one kind, in scene order."""
        return [b for b in self.blocks if b.kind == kind]

    def rel(self, path: Path) -> str:
        """``path`` relative to the scene directory when inside it, else absolute."""
        return relative_to_scene(path, self.scene_dir)


def relative_to_scene(path: Path, root: Path) -> str:
    """``path`` relative to ``root`` when inside it, else absolute (as findings name files)."""
    if path.is_relative_to(root):
        return path.relative_to(root).as_posix()
    return str(path)
