"""Paths POV-Ray can take, whatever the user's folders are called.

POV-Ray 3.7's command line and ini parser do not take every path: a space in the ini file's
name on the command line fails ("Failed to parse command-line option"), and quotes, ``$``,
``;`` and non-ASCII characters in ``Library_Path`` or ``Output_File_Name`` values are
mangled (measured with folders named ``My Scenes``, ``it's``, ``intérieur``, ``$(x)``).  So
povray always runs *inside* the bake's ``sdl/`` folder and every name it reads is relative
and ASCII-safe:

* the ini and the wrapper are given by bare name (cwd = the folder that holds them);
* outputs are relative (``../images/KEY.partial.exr``);
* each directory POV-Ray must search (the scene's folder, the user's ``+L`` paths) is a
  symbolic link ``povsky_lib/N`` in that folder, pointing at the real directory.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path

from povsky.errors import PovskyError

#: what POV-Ray's ini and command-line parser take verbatim in a path
_SAFE = re.compile(r"^[A-Za-z0-9_./+-]+$")
LINK_DIR = "povsky_lib"


def is_safe(text: str) -> bool:
    """True when ``text`` is a path POV-Ray's option parser takes verbatim."""
    return bool(_SAFE.match(text))


def relative_name(path: Path, cwd: Path) -> str:
    """``path`` relative to ``cwd`` (POSIX), refused when POV-Ray could not take it."""
    rel = Path(os.path.relpath(Path(path).absolute(), Path(cwd).absolute())).as_posix()
    if not is_safe(rel):
        raise PovskyError(f"internal: {rel!r} is not a name POV-Ray can take")
    return rel


def _point(link: Path, target: Path) -> None:
    """Make ``link`` a symbolic link to ``target`` (replaced atomically if it points elsewhere)."""
    try:
        if link.is_symlink() and os.readlink(link) == str(target):
            return
        tmp = link.with_name(f".{link.name}.{os.getpid()}.tmp")
        tmp.unlink(missing_ok=True)
        os.symlink(target, tmp, target_is_directory=True)
        os.replace(tmp, link)
    except OSError as exc:
        raise PovskyError(f"cannot link {link} -> {target}: {exc.strerror or exc} (povsky "
                          "needs symbolic links in the bake directory for folders whose names "
                          "POV-Ray cannot take)") from None


def library_links(cwd: Path, directories: Sequence[Path]) -> list[str]:
    """Relative, ASCII-safe names under ``cwd`` for each of ``directories`` (in order), for
    ``Library_Path``/``+L``: the directory itself when its relative name is already safe,
    else a link ``povsky_lib/N``."""
    cwd = Path(cwd).absolute()
    names: list[str] = []
    for i, directory in enumerate(directories):
        target = Path(directory).resolve()
        if is_safe(str(target)):
            names.append(str(target))
            continue
        link_dir = cwd / LINK_DIR
        link_dir.mkdir(parents=True, exist_ok=True)
        _point(link_dir / str(i), target)
        names.append(f"{LINK_DIR}/{i}")
    return names
