"""Progress of long jobs as events for a callback: the library never prints.

A job (``povsky.api.bake``, ``animate``, ``report`` ...) takes ``progress=callback``; while it
runs, :func:`reporting` makes the callback the current one and every stage :func:`emit` s
:class:`Event` s to it: a render group starting, a render's progress, an image finished, a video
frame composed, a step of the report.  The command line turns them into bars and lines
(:mod:`povsky.cli.display`); a Python user may log them, drive a GUI, or pass nothing.

Render jobs report from worker threads: :func:`current` captures the callback in the thread
that starts them (a new thread does not inherit the context).
"""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Callable, Iterator
from dataclasses import dataclass

__all__ = ["Event", "Callback", "current", "emit", "reporting"]


@dataclass(frozen=True)
class Event:
    """One thing that happened in a job.

    ``kind``: ``"start"`` (a group of ``total`` renders named ``what`` begins), ``"update"``
    (render ``key``/``label`` is ``fraction`` done, in ``phase``), ``"done"`` (render ``label``
    finished in ``seconds``, on Dask ``worker`` if any; ``done`` of ``total``), ``"close"``
    (the group ends), ``"frame"`` (video frame ``done`` of ``total`` composed), ``"message"``
    (a step: ``message``).  ``stage``: ``"render"``, ``"compose"``, ``"report"``, ``"sun"``...
    """

    kind: str
    stage: str = ""
    what: str = ""
    message: str = ""
    key: str = ""
    label: str = ""
    done: int = 0
    total: int = 0
    fraction: float | None = None
    phase: str = ""
    seconds: float | None = None
    worker: str = ""


Callback = Callable[[Event], None]

_callback: contextvars.ContextVar[Callback | None] = contextvars.ContextVar(
    "povsky_progress", default=None)


def current() -> Callback | None:
    """The callback of the job running in this context (None: nobody listens)."""
    return _callback.get()


def emit(event: Event) -> None:
    """Send ``event`` to the current job's callback, if any."""
    callback = _callback.get()
    if callback is not None:
        callback(event)


def message(text: str, stage: str = "") -> None:
    """Emit a ``"message"`` event (a step of a job)."""
    emit(Event("message", stage=stage, message=text))


@contextlib.contextmanager
def reporting(callback: Callback | None) -> Iterator[None]:
    """Within the block, :func:`emit` sends to ``callback`` (None keeps the current one)."""
    if callback is None:
        yield
        return
    token = _callback.set(callback)
    try:
        yield
    finally:
        _callback.reset(token)
