"""Every povray povsky starts may write only into the folders povsky gives it.

povsky runs a user's scene many times where the user ran it once (every basis image, the
probes, the parse checks), so a scene's own file writes (``#fopen ... write``/``append``,
``photons { save_file ... }``) must land inside the bake directory, never elsewhere.

**POV-Ray's own I/O restrictions do not do it** (measured on POV-Ray 3.7.0.10, Debian 12):
``/etc/povray/3.7/povray.conf`` says ``[File I/O Security] restricted`` and permits writes to
``/tmp`` and ``.`` only, yet a scene in ``/work/s`` writes ``/work/out/x.txt`` through
``#fopen``; a private ``HOME`` with its own ``.povray/3.7/povray.conf`` (``restricted``, one
``read+write*`` folder) changes nothing either.  POV-Ray's Unix front end parses the
``[File I/O Security]`` value with an inverted comparison (``if (line != label) break`` in
``vfe/unix/unixoptions.cpp``, still so on its master branch), so every value there reads as
"unset" and the restrictions are never on.  ``docs/confinement.md`` has the measurements.

So povsky confines povray with the kernel: on Linux (5.13 or later, Landlock enabled) each
povray child, between ``fork`` and ``exec``, restricts itself with a Landlock ruleset that
handles every file-system *write* right (write, truncate, create, remove, rename, link) and
allows them only beneath the given folders.  Reading stays as it is (scenes read textures,
fonts and includes anywhere the user can); file descriptors already open (its stdout,
stderr) are not affected.  A write elsewhere then fails in POV-Ray as "Cannot open user
file ..." at the scene's line, whatever the file name's expression.

Where Landlock is missing (older kernels, other systems) :func:`available` is False and the
static check (:mod:`povsky.pov.filewrites`) is the only guard: it refuses any write whose
name povsky cannot read as a literal inside the run's folder.
"""

from __future__ import annotations

import ctypes
import functools
import os
import signal
import struct
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

__all__ = ["available", "child_setup", "landlock_abi", "WRITE_HINT"]

#: appended to POV-Ray's "Cannot open user file" when a confined write failed
WRITE_HINT = ("povsky lets a scene write files only into the folder its povray runs in "
              "(inside the bake directory): give #fopen a bare file name such as \"log.txt\", "
              "or remove the #fopen/#write")

_SYS_CREATE_RULESET, _SYS_ADD_RULE, _SYS_RESTRICT_SELF = 444, 445, 446  # every Linux arch
_CREATE_RULESET_VERSION = 1
_RULE_PATH_BENEATH = 1
_PR_SET_NO_NEW_PRIVS = 38
_PR_SET_PDEATHSIG = 1

# LANDLOCK_ACCESS_FS_*: WRITE_FILE, REMOVE_DIR, REMOVE_FILE, MAKE_CHAR, MAKE_DIR, MAKE_REG,
# MAKE_SOCK, MAKE_FIFO, MAKE_BLOCK, MAKE_SYM (ABI 1); REFER (ABI 2); TRUNCATE (ABI 3)
_WRITE_ABI1 = (1 << 1) | (1 << 4) | (1 << 5) | sum(1 << bit for bit in range(6, 13))
_REFER, _TRUNCATE = 1 << 13, 1 << 14
#: confinement refused by the kernel in the child: it exits with this status, saying why
EXIT_NOT_CONFINED = 125


def _libc() -> ctypes.CDLL | None:
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.syscall.restype = ctypes.c_long
        return libc
    except (OSError, AttributeError):  # pragma: no cover - every Linux libc has syscall
        return None


_LIBC = _libc()


@functools.cache
def landlock_abi() -> int:
    """The kernel's Landlock ABI version (0: none, or not Linux)."""
    if _LIBC is None or os.environ.get("POVSKY_NO_LANDLOCK"):
        return 0
    abi = _LIBC.syscall(_SYS_CREATE_RULESET, None, ctypes.c_size_t(0),
                        ctypes.c_uint32(_CREATE_RULESET_VERSION))
    return max(0, int(abi))


def available() -> bool:
    """True when povray children can be confined (Landlock)."""
    return landlock_abi() >= 1


def _write_rights(abi: int) -> int:
    rights = _WRITE_ABI1
    if abi >= 2:
        rights |= _REFER
    if abi >= 3:
        rights |= _TRUNCATE
    return rights


def child_setup(writable: Sequence[Path], die_with_parent: bool = True
                ) -> Callable[[], None] | None:
    """A ``preexec_fn`` for a povray child: the kernel SIGKILLs it when the thread that
    started it ends (``PR_SET_PDEATHSIG``, see :mod:`povsky.pov.runner`), and it may write
    only beneath ``writable`` (Landlock, when :func:`available`).  ``None`` off Linux.

    The buffers and folder names are prepared here, in the parent; the child only opens the
    folders and makes the system calls, and exits with :data:`EXIT_NOT_CONFINED` and a line
    on its stderr if the kernel refuses."""
    if _LIBC is None:
        return None
    libc, parent = _LIBC, os.getpid()
    abi = landlock_abi()
    rights = _write_rights(abi)
    attr = ctypes.create_string_buffer(struct.pack("=Q", rights), 8)
    folders = [os.fsencode(str(Path(p).absolute())) for p in dict.fromkeys(writable)]
    rules = [ctypes.create_string_buffer(12) for _ in folders]

    def fail(what: bytes) -> None:
        os.write(2, b"povsky: cannot confine POV-Ray's file writes: " + what + b"\n")
        os._exit(EXIT_NOT_CONFINED)

    def setup() -> None:
        if die_with_parent:
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
            if os.getppid() != parent:
                os._exit(1)
        if abi < 1:
            return
        ruleset = libc.syscall(_SYS_CREATE_RULESET, attr, ctypes.c_size_t(8), ctypes.c_uint32(0))
        if ruleset < 0:
            fail(b"landlock_create_ruleset failed")
        for folder, rule in zip(folders, rules, strict=True):
            try:
                fd = os.open(folder, os.O_PATH | os.O_CLOEXEC)
            except OSError:
                fail(b"cannot open " + folder)
            struct.pack_into("=Qi", rule, 0, rights, fd)
            if libc.syscall(_SYS_ADD_RULE, ctypes.c_int(ruleset), ctypes.c_int(_RULE_PATH_BENEATH),
                            rule, ctypes.c_uint32(0)) != 0:
                fail(b"landlock_add_rule failed for " + folder)
            os.close(fd)
        if libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
            fail(b"PR_SET_NO_NEW_PRIVS failed")
        if libc.syscall(_SYS_RESTRICT_SELF, ctypes.c_int(ruleset), ctypes.c_uint32(0)) != 0:
            fail(b"landlock_restrict_self failed")
        os.close(ruleset)

    return setup
