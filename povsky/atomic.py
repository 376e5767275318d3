"""Atomic file writes: a temp file in the same directory, then ``os.replace``.

A reader never sees a half-written file, and a failed write leaves the old file untouched.
A full disk, an exceeded quota, a file too large for its file system or a read-only file
system while writing (or renaming) becomes a :class:`PovskyError` naming the file and what to
do, for every output: images, manifests, reports and the rewritten scene.
"""

from __future__ import annotations

import contextlib
import errno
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


#: errno -> (what happened, what to do) for the write failures a user can fix.
_DISK_ERRORS: dict[int, tuple[str, str]] = {
    errno.ENOSPC: ("the disk is full", "free some space or write to another disk"),
    errno.EDQUOT: ("the disk quota is exceeded", "free some space or write to another disk"),
    errno.EFBIG: ("the file is too large for its file system (or for the file size limit, "
                  "ulimit -f)", "write to another file system or make the output smaller"),
    errno.EROFS: ("the file system is read-only", "choose a writable location"),
    errno.EIO: ("the disk reported an I/O error", "check the disk, or write to another one"),
}


def disk_error(dest: str | os.PathLike, exc: OSError) -> PovskyError | None:
    """The user-facing error for an ``OSError`` that hit writing ``dest`` (full disk, too
    large a file, read-only file system...), or None for other errors (bugs propagate)."""
    known = _DISK_ERRORS.get(exc.errno or 0)
    if known is None:
        return None
    what, todo = known
    return PovskyError(f"cannot write {dest}: {what} ({exc.strerror or exc}); {todo}")


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, make_dirs: bool = False,
                  mode: int | None = None) -> Iterator[Path]:
    """Yield a temp path beside ``path`` (same suffix); on success rename it over ``path``
    with permission bits ``mode`` (default: what ``open()`` gives under the umask).

    On an exception the temp file is removed and the exception propagates. A missing (unless
    ``make_dirs``) or unwritable directory, or a target that is not a regular file (a device,
    say), raises :class:`PovskyError`; so does a full disk (or too large a file, see
    :func:`disk_error`) while the caller writes the temp file or while it is renamed.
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
        full = disk_error(dest, exc)
        if full is not None:
            raise full from None
        raise PovskyError(f"cannot write {dest}: directory {directory} is not writable "
                          f"({exc.strerror}); choose another output path or fix its "
                          "permissions") from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, _FILE_MODE if mode is None else mode)
        os.replace(tmp_path, dest)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        full = disk_error(dest, exc) if isinstance(exc, OSError) else None
        if full is not None:
            raise full from None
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


def write_bytes(path: str | os.PathLike, data: bytes, mode: int | None = None) -> None:
    """Write ``data`` atomically; ``mode``: the file's permission bits (default as ``open()``)."""
    with atomic_output(path, make_dirs=True, mode=mode) as tmp:
        tmp.write_bytes(data)


def write_json(path: str | os.PathLike, data: object) -> None:
    write_text(path, json.dumps(data, indent=2) + "\n")
