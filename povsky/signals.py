"""Stopping povsky cleanly on SIGTERM and SIGHUP, exactly as on Ctrl-C (SIGINT).

``timeout``, systemd and CI runners stop a program with SIGTERM; closing its terminal sends
SIGHUP.  :func:`install` (called by the ``povsky`` command) turns either into a
:class:`Stopped` exception in the main thread.  ``Stopped`` is a :class:`KeyboardInterrupt`,
so every clean-up path written for Ctrl-C runs unchanged: :class:`~povsky.pov.runner.
LocalRunner` stops its povray children and the command line (``_fail_cleanly``) prints
:func:`stop_message` and exits with :func:`exit_status` (130 for Ctrl-C, 128 + the signal's
number otherwise: 143 for SIGTERM, 129 for SIGHUP).

Only the first stop signal raises: ``timeout`` sends SIGTERM to the program and then to its
process group, so a second one usually follows at once and must not cut the clean-up short.

The module also keeps the two facts the message needs: which runners have children now
(:func:`register`, so :func:`stop_children` can stop them even when an exception keeps a
runner's generator alive) and how many images this process has finished
(:func:`note_finished`).
"""

from __future__ import annotations

import contextlib
import signal
import threading
import weakref
from collections.abc import Callable, Iterator
from typing import Protocol

#: The signals that stop povsky as Ctrl-C does (SIGINT stays Python's KeyboardInterrupt).
STOP_SIGNALS: tuple[signal.Signals, ...] = tuple(
    getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))


class Stopped(KeyboardInterrupt):
    """Raised in the main thread by a stop signal (SIGTERM, SIGHUP)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = int(signum)

    @property
    def name(self) -> str:
        return signal_name(self.signum)


class _Cancellable(Protocol):
    def cancel(self) -> None: ...


_lock = threading.Lock()
_runners: weakref.WeakSet = weakref.WeakSet()
_finished = 0
_stopping = False  # a SIGTERM / SIGHUP has been raised as Stopped
_held = 0  # depth of deferred() blocks
_pending: int | None = None  # a signal that came during a deferred() block
_leaving = False  # the command is reporting its stop and exiting: every signal is ignored
_rendered = False  # a runner has been registered since install(): this command renders


def signal_name(signum: int) -> str:
    """``SIGTERM`` for 15; ``signal 99`` for a number without a name."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def _raise(signum: int) -> None:
    global _stopping
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    _stopping = True
    raise Stopped(signum)


def _handler(signum: int, frame) -> None:  # noqa: ARG001 - the signal module's signature
    global _pending
    if _leaving or (signum != signal.SIGINT and _stopping):
        return  # a stop is under way (e.g. timeout's second SIGTERM, to the process group)
    if _held:
        if _pending is None:
            _pending = signum
        return
    _raise(signum)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold stop signals (and Ctrl-C, once :func:`install` has run) until the block ends.

    The runner holds them while its caller takes in a finished result (stores its images),
    so a stop lands between images, never half-way through a batch's, and the count of
    :func:`note_finished` is what is on disk.  A signal that comes meanwhile is raised when
    the block ends, also when it ends by an exception (the stop then wins).
    """
    global _held, _pending
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers run in the main thread only
        return
    _held += 1
    try:
        yield
    finally:
        _held -= 1
        if _held == 0 and _pending is not None:
            signum, _pending = _pending, None
            _raise(signum)


def install() -> Callable[[], None]:
    """Make SIGTERM and SIGHUP raise :class:`Stopped`; return a function that undoes it.

    SIGINT keeps raising a plain KeyboardInterrupt (through the same handler, so that
    :func:`deferred` holds it too).  A signal that is ignored (``nohup``, a background job)
    or has a handler of someone else's stays as it is.  Only the main thread can set signal
    handlers: elsewhere (e.g. a test calling the command line from a worker thread) this does
    nothing.  It also resets the finished-image count.
    """
    global _finished, _stopping, _held, _pending, _leaving, _rendered
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    with _lock:
        _finished, _rendered = 0, False
    _stopping, _held, _pending, _leaving = False, 0, None, False
    previous = {}
    for signum in (*STOP_SIGNALS, signal.SIGINT):
        usual = signal.default_int_handler if signum == signal.SIGINT else signal.SIG_DFL
        if signal.getsignal(signum) == usual:
            previous[signum] = signal.signal(signum, _handler)

    def restore() -> None:
        global _leaving
        if _stopping:  # the process is on its way out: a late signal must not kill it now
            return
        _leaving = False
        for signum, handler in previous.items():
            signal.signal(signum, handler)

    return restore


def leaving() -> None:
    """The command is stopping (it caught a Ctrl-C or :class:`Stopped`) and only reports and
    exits now: ignore every further stop signal, Ctrl-C included, so the clean-up and its one
    line are never cut short by a traceback."""
    global _leaving
    _leaving = True


def stopping() -> bool:
    """True once a stop signal has been received."""
    return _stopping


def register(runner: _Cancellable) -> None:
    """Note a runner that has (or may start) child processes."""
    global _rendered
    with _lock:
        _runners.add(runner)
        _rendered = True


def unregister(runner: _Cancellable) -> None:
    with _lock:
        _runners.discard(runner)


def stop_children() -> None:
    """Cancel every registered runner: their children are stopped (SIGTERM, then SIGKILL)."""
    with _lock:
        runners = list(_runners)
    for runner in runners:
        with contextlib.suppress(Exception):
            runner.cancel()


def note_finished(images: int = 1) -> None:
    """Count images that are finished and kept (a re-run reuses them)."""
    global _finished
    with _lock:
        _finished += images


def finished_images() -> int:
    """Images finished by this process since :func:`install`."""
    return _finished


def exit_status(exc: KeyboardInterrupt) -> int:
    """130 for Ctrl-C, 128 + the signal's number for a :class:`Stopped`."""
    return 128 + (exc.signum if isinstance(exc, Stopped) else int(signal.SIGINT))


def stop_message(exc: KeyboardInterrupt) -> str:
    """``povsky: stopped by SIGTERM; 3 finished images kept, re-run the same command to
    resume`` (``interrupted`` for Ctrl-C); just ``povsky: stopped by SIGTERM`` for a command
    that rendered nothing (no runner registered, no image finished): there is nothing to
    resume."""
    n = finished_images()
    what = f"stopped by {exc.name}" if isinstance(exc, Stopped) else "interrupted"
    if n == 0 and not _rendered:
        return f"povsky: {what}"
    images = f"{n} finished image{'' if n == 1 else 's'} kept"
    return f"povsky: {what}; {images}, re-run the same command to resume"
