"""Atomic file writes: a temp file in the same directory, then ``os.replace``.

A reader never sees a half-written file, and a failed write leaves the old file untouched.
A full disk, an exceeded quota, a file too large for its file system or a read-only file
system while writing (or renaming) becomes a :class:`PovskyError` naming the file and what to
do, for every output: images, manifests, reports and the rewritten scene.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import re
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


def disk_full(path: str | os.PathLike, slack: int = 1 << 20) -> bool:
    """True when the file system holding ``path`` (a file or folder, existing or not: its
    nearest existing parent) has less than ``slack`` bytes left for this user."""
    where = Path(path)
    while not where.exists() and where != where.parent:
        where = where.parent
    try:
        info = os.statvfs(where)
    except OSError:
        return False
    return info.f_bavail * info.f_frsize < slack


def full_disk_error(dest: str | os.PathLike, detail: str = "") -> PovskyError:
    """The error for a write to ``dest`` that failed because its disk is full (as a
    program other than Python, e.g. POV-Ray or an image library, reported it)."""
    where = Path(dest).parent if str(Path(dest).parent) else Path(".")
    more = f"; {detail}" if detail else ""
    return PovskyError(f"cannot write {dest}: the disk is full (the file system of "
                       f"{where.absolute()} has no space left{more}); free some space or "
                       "write to another disk")


def disk_error(dest: str | os.PathLike, exc: OSError) -> PovskyError | None:
    """The user-facing error for an ``OSError`` that hit writing ``dest`` (full disk, too
    large a file, read-only file system...), or None for other errors (bugs propagate)."""
    known = _DISK_ERRORS.get(exc.errno or 0)
    if known is None:
        return None
    what, todo = known
    return PovskyError(f"cannot write {dest}: {what} ({exc.strerror or exc}); {todo}")


def _temp_pattern(dest: Path) -> re.Pattern:
    """The names :func:`atomic_output` gives its temp files for ``dest`` (mkstemp's 8
    random characters between ``.STEM.`` and ``.tmpSUFFIX``)."""
    return re.compile(rf"\.{re.escape(dest.stem)}\.[a-z0-9_]{{8}}\.tmp{re.escape(dest.suffix)}")


def remove_stale_temps(dest: str | os.PathLike) -> list[Path]:
    """Remove the temp files of ``dest`` that a killed writer left beside it (SIGKILL runs no
    clean-up): only names :func:`atomic_output` gives, and only those no running writer holds
    (each writer keeps an exclusive ``flock`` on its temp file while it writes).  Returns
    what was removed."""
    dest = Path(dest)
    directory = dest.parent if str(dest.parent) else Path(".")
    pattern = _temp_pattern(dest)
    removed = []
    try:
        names = [e.name for e in os.scandir(directory) if pattern.fullmatch(e.name)]
    except OSError:
        return removed
    for name in names:
        path = directory / name
        try:
            fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
        except OSError:
            continue
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                continue
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                continue  # a running writer's
            with contextlib.suppress(OSError):
                path.unlink()
                removed.append(path)
        finally:
            os.close(fd)
    return removed


def _from_echo(exc: BaseException) -> bool:
    """True when ``exc`` was raised writing a standard stream (``click.echo``, innermost)."""
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    code = tb.tb_frame.f_code if tb is not None else None
    return code is not None and code.co_name == "echo" and "click" in code.co_filename


def stdout_failure(exc: OSError) -> str | None:
    """The one-line message for an ``OSError`` no other part of povsky turned into a
    PovskyError: the standard output could not be written (a full disk, ``/dev/full``; the
    standard output is then pointed at ``/dev/null`` so nothing fails again at exit), or a
    full disk (or another :func:`disk_error`) under another file.  None for other errors."""
    import sys

    if _from_echo(exc):
        with contextlib.suppress(OSError, ValueError, AttributeError):
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, sys.stdout.fileno())
            os.close(null)
        error = disk_error("the standard output", exc)
        return str(error) if error is not None else (
            f"cannot write the standard output ({exc.strerror or exc})")
    error = disk_error(exc.filename or "a file", exc)
    return None if error is None else str(error)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, make_dirs: bool = False,
                  mode: int | None = None, clean_stale: bool = False) -> Iterator[Path]:
    """Yield a temp path beside ``path`` (same suffix); on success rename it over ``path``
    with permission bits ``mode`` (default: what ``open()`` gives under the umask).

    On an exception the temp file is removed and the exception propagates. A missing (unless
    ``make_dirs``) or unwritable directory, or a target that is not a regular file (a device,
    say), raises :class:`PovskyError`; so does a full disk (or too large a file, see
    :func:`disk_error`) while the caller writes the temp file or while it is renamed.  The
    temp file is ``flock``-ed while in use; with ``clean_stale`` a success also removes the
    temp files of ``path`` that killed writers left (:func:`remove_stale_temps`).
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
    with contextlib.suppress(OSError):  # marks it in use for remove_stale_temps
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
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
    finally:
        os.close(fd)
    if clean_stale:
        remove_stale_temps(dest)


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


#: The largest input file povsky reads whole (a cloudiness CSV, a manifest, an image
#: record): far above any real one, far below what would exhaust the memory.
MAX_INPUT_BYTES = 64 << 20


def _file_kind(mode: int) -> str | None:
    """``None`` for a regular file, else what it is ("a pipe", "a character device", ...)."""
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISFIFO(mode):
        return "a pipe"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def not_a_file(path: str | os.PathLike, what: str) -> PovskyError | None:
    """The error for an input ``path`` that is not a regular file (a pipe such as ``/dev/fd/63``
    from ``<(...)``, ``/dev/stdin``, a device), naming ``path`` as given; ``None`` for a
    regular file, a folder or one that cannot be stat'ed (opening it then says why).
    ``stat`` never blocks, where opening a named pipe without a writer waits for one."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return None
    if stat.S_ISDIR(mode):
        return None
    kind = _file_kind(mode)
    if kind is None:
        return None
    return PovskyError(f"{what}: {path} is {kind}, not a file povsky can read (reading it "
                       "could wait for a writer or never end); save it to a file first and "
                       "give that file")


def read_limited(path: str | os.PathLike, what: str, limit: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of the input file ``path``, refused (PovskyError naming ``what`` and the file)
    when it is not a regular file or holds more than ``limit`` bytes: ``/dev/zero`` or a
    huge file is never read whole, and a named pipe (``<(...)``, ``/dev/stdin``) is refused
    before it is opened, so nothing waits for a writer."""
    p = Path(path)
    refused = not_a_file(path, what)
    if refused is not None:
        raise refused
    try:
        # O_NONBLOCK: a pipe swapped in after the stat does not block the open either
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as handle:
            kind = _file_kind(os.fstat(handle.fileno()).st_mode)
            if kind is not None:
                raise PovskyError(f"{what}: {path} is {kind}, not a file povsky can read; "
                                  "save it to a file first and give that file")
            data = handle.read(limit + 1)
    except OSError as exc:
        raise PovskyError(f"{what}: cannot read {p}: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise PovskyError(f"{what}: {p} is larger than {limit >> 20} MiB, far more than a "
                          "povsky input holds; give the right file")
    return data
