"""A povsky call made from inside a progress callback of a call on the same bake is refused.

A call's progress callback runs in the middle of the call's work: between two renders, or in
the thread of a render that is still writing its image (``images/KEY.partial.exr``).  A call
on the same bake directory made from there would find the bake half written, and the bake's
lock would not keep it out (the lock is re-entrant within a process, and a worker thread's
call on it would wait forever for the call it interrupts).  :func:`guard` refuses it with
one line; calls on other bake directories, and calls after the outer one returns, are fine.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from povsky import progress as _progress
from povsky.errors import PovskyError
from povsky.progress import Callback

__all__ = ["bake_directories", "guard"]

#: The bake directories of the calls whose progress callback is running in this thread.
_inside: contextvars.ContextVar[frozenset[Path]] = contextvars.ContextVar(
    "povsky_inside_progress", default=frozenset())

#: The parameters that name a scene (``.pov``) or a bake directory, per call.
_SOURCES = ("scene", "bake_dir", "scene_or_bake", "bake_or_scene", "target")
#: Calls whose scene defaults to the bundled one when not given.
_BUNDLED_DEFAULT = ("plan", "animate", "view", "report")


def bake_directories(call: str, given: Mapping[str, Any]) -> frozenset[Path]:
    """The bake directories the call reads or writes (a scene's: ``out`` or its default)."""
    from povsky.bake.context import default_bake_dir
    from povsky.resources import bundled_scene

    found: set[Path] = set()
    for name in _SOURCES:
        value = given.get(name)
        if value is None and not (name in ("scene", "scene_or_bake", "bake_or_scene")
                                  and call in _BUNDLED_DEFAULT):
            continue
        path = bundled_scene() if value is None else Path(os.fspath(value))
        if path.suffix.lower() == ".pov":
            out = given.get("out")
            path = Path(os.fspath(out)) if out is not None and call != "report" \
                else default_bake_dir(path)
        found.add(path.resolve())
    return frozenset(found)


@contextlib.contextmanager
def guard(call: str, given: Mapping[str, Any]) -> Iterator[Callback | None]:
    """Refuse ``call`` when it is made from inside a progress callback of a call on one of
    its bake directories; yield the progress callback the call should use (the given or
    current one, marked so that a call from inside it on these directories is refused)."""
    directories = bake_directories(call, given)
    busy = sorted(_inside.get() & directories)
    if busy:
        raise PovskyError(f"{busy[0]}: povsky.api.{call} was called from inside a progress "
                          "callback of a call on the same bake, which is still writing it; "
                          "make this call after that call returns")
    callback = given.get("progress") or _progress.current()
    if callback is None or not directories:
        yield given.get("progress")
        return
    yield _guarded(callback, _inside.get() | directories)


def _guarded(callback: Callback, held: frozenset[Path]) -> Callback:
    """``callback``, run with ``held`` marked as the directories of the calls it is inside."""

    def guarded(event: _progress.Event) -> None:
        token = _inside.set(_inside.get() | held)
        try:
            callback(event)
        finally:
            _inside.reset(token)

    return guarded

