"""Atomic file writes: a temp file in the same directory, then ``os.replace``.

A reader never sees a half-written file, and a failed write leaves the old file untouched.
"""

from __future__ import annotations

import contextlib
import json
import os
import stat
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from povsky.errors import PovskyError


def _current_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: Mode of finished files: what ``open()`` would give (mkstemp alone gives 0600).
_FILE_MODE = 0o666 & ~_current_umask()


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, make_dirs: bool = False) -> Iterator[Path]:
    """Yield a temp path beside ``path`` (same suffix); on success rename it over ``path``.

    On an exception the temp file is removed and the exception propagates. A missing (unless
    ``make_dirs``) or unwritable directory, or a target that is not a regular file (a device,
    say), raises :class:`PovskyError`.
    """
    dest = Path(path)
    directory = dest.parent if str(dest.parent) else Path(".")
    if make_dirs:
        with contextlib.suppress(OSError):
            directory.mkdir(parents=True, exist_ok=True)
    if not directory.is_dir():
        raise PovskyError(f"cannot write {dest}: directory {directory} does not exist; "
                          "create it first")
    with contextlib.suppress(FileNotFoundError):
        if not stat.S_ISREG(os.stat(dest).st_mode):
            raise PovskyError(f"cannot write {dest}: it is not a regular file")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{dest.stem}.", suffix=f".tmp{dest.suffix}",
                                   dir=directory)
    except OSError as exc:
        raise PovskyError(f"cannot write {dest}: directory {directory} is not writable "
                          f"({exc.strerror}); choose another output path or fix its "
                          "permissions") from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, _FILE_MODE)
        os.replace(tmp_path, dest)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise


def atomic_write(path: str | os.PathLike, write: Callable[[Path], None], suffix: str = "",
                 make_dirs: bool = True) -> None:
    """Call ``write(tmp)`` for a temp path beside ``path``, then rename it over ``path``.

    ``suffix`` is accepted for callers that name the format by extension; the temp file keeps
    the target's suffix either way.
    """
    del suffix
    with atomic_output(path, make_dirs=make_dirs) as tmp:
        write(tmp)


def write_text(path: str | os.PathLike, text: str) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    atomic_write(path, lambda tmp: tmp.write_bytes(data))


def write_json(path: str | os.PathLike, data: object) -> None:
    write_text(path, json.dumps(data, indent=2) + "\n")
