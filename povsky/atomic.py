"""Atomic file writes: a temp file in the same directory, then ``os.replace``."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from povsky.errors import PovskyError


def _current_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: Mode of finished files: what ``open()`` would give (mkstemp alone gives 0600).
_FILE_MODE = 0o666 & ~_current_umask()


def atomic_write(path: Path, write: Callable[[Path], None], suffix: str = "") -> None:
    """Call ``write(tmp)`` for a temp path beside ``path``, then rename it over ``path``.

    ``suffix`` is kept on the temp name (some writers pick the format from the extension).
    On any failure the temp file is removed and ``path`` is untouched.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=suffix or path.suffix,
                                        dir=path.parent)
    except OSError as exc:
        raise PovskyError(f"cannot write {path}: {exc.strerror or exc}; choose a writable "
                          f"location") from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: Path, text: str) -> None:
    atomic_write(Path(path), lambda tmp: tmp.write_text(text))


def write_json(path: Path, data: object) -> None:
    write_text(Path(path), json.dumps(data, indent=2, sort_keys=False) + "\n")
