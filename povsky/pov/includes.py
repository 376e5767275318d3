"""Where POV-Ray 3.7 finds an ``#include`` (and so where povsky follows it).

Measured on POV-Ray 3.7.0.10: a name is looked up relative to the **current directory** (not
the including file's directory, also for nested includes), then POV-Ray's ini
``Library_Path`` directories, then ``+L`` paths. ``name.inc`` is tried in every directory
before the bare ``name`` (unless the name already ends in ``.inc``).
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Sequence
from pathlib import Path

__all__ = ["include_candidates", "resolve_include", "system_include_dirs"]

_INI_FILES = (Path("/etc/povray/3.7/povray.ini"), Path.home() / ".povray/3.7/povray.ini")
_KNOWN_SYSTEM_DIRS = (
    Path("/usr/share/povray-3.7"),
    Path("/usr/share/povray-3.7/ini"),
    Path("/usr/share/povray-3.7/include"),
    Path("/usr/local/share/povray-3.7"),
    Path("/usr/local/share/povray-3.7/ini"),
    Path("/usr/local/share/povray-3.7/include"),
)
_LIBRARY_PATH_LINE = re.compile(r'^\s*Library_Path\s*=\s*"?([^";\r\n]+?)"?\s*(?:;.*)?$', re.I)


def system_include_dirs() -> tuple[Path, ...]:
    """POV-Ray's own library directories: the ini files' ``Library_Path`` entries that exist,
    then the usual install locations."""
    found: list[Path] = []
    for ini in _INI_FILES:
        try:
            lines = ini.read_text(encoding="utf-8", errors="replace").splitlines()
        except OSError:
            continue
        for line in lines:
            m = _LIBRARY_PATH_LINE.match(line)
            if m:
                found.append(Path(m.group(1).strip()).expanduser())
    found.extend(_KNOWN_SYSTEM_DIRS)
    unique: list[Path] = []
    for d in found:
        if d.is_dir() and d.resolve() not in unique:
            unique.append(d.resolve())
    return tuple(unique)


def include_candidates(name: str) -> list[str]:
    """Names POV-Ray tries, in order: ``name.inc`` first unless ``name`` ends in ``.inc``."""
    return [name] if name.lower().endswith(".inc") else [name + ".inc", name]


def resolve_include(
    name: str,
    dirs: Sequence[Path],
    exists: Callable[[Path], bool] = Path.is_file,
) -> Path | None:
    """Resolve an include name like POV-Ray: each candidate name over all ``dirs`` in order."""
    for cand in include_candidates(name):
        if os.path.isabs(cand):
            path = Path(os.path.normpath(cand))
            if exists(path):
                return path
            continue
        for d in dirs:
            path = Path(os.path.normpath(d / cand))
            if exists(path):
                return path
    return None
