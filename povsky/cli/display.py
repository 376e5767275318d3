"""The command line's view of a job's progress events (:mod:`povsky.progress`).

On a terminal, render groups are an overall bar plus one bar per image being rendered, and a
video is a frame bar, all redrawn in place; in a log (stderr not a terminal: CI, ``make demo``
piped to a file) live bars would be a stream of carriage returns, so only one line per
finished image is printed there.  The report's steps are lines either way.
"""

from __future__ import annotations

import sys
import threading

from tqdm import tqdm

from povsky.progress import Event


class Display:
    """A progress callback that draws on stderr.  ``quiet``: no bars, no per-image lines and
    no report steps; a job's summary lines and warnings are shown all the same."""

    def __init__(self, quiet: bool = False, stream=None):
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self.live = not quiet and self.stream.isatty()
        self._lock = threading.Lock()
        self._overall: dict[str, tqdm] = {}
        self._bars: dict[str, tqdm] = {}
        self._slots: dict[str, int] = {}
        self._free: list[int] = []
        self._next = 1
        self._frames: tqdm | None = None

    def __call__(self, event: Event) -> None:
        if self.quiet and (event.kind not in ("message", "warning") or event.stage == "report"):
            return
        with self._lock:
            handler = getattr(self, "_" + event.kind, None)
            if handler is not None:
                handler(event)

    def _bar(self, **kw) -> tqdm:
        return tqdm(file=self.stream, dynamic_ncols=True, disable=not self.live, **kw)

    def _start(self, event: Event) -> None:
        self._overall[event.what] = self._bar(total=event.total, desc=event.what, unit="img",
                                              position=0, leave=True)

    def _update(self, event: Event) -> None:
        if not self.live:
            return
        bar = self._bars.get(event.key)
        if bar is None:
            slot = self._free.pop(0) if self._free else self._next
            self._next = max(self._next, slot + 1)
            bar = self._bar(total=100, desc=f"  {event.label[:38]}", position=slot,
                            leave=False, unit="%", bar_format="{desc} {bar} {n_fmt}% {postfix}")
            self._bars[event.key], self._slots[event.key] = bar, slot
        bar.n = int(round(100 * (event.fraction or 0.0)))
        bar.set_postfix_str(event.phase, refresh=False)
        bar.refresh()

    def _done(self, event: Event) -> None:
        bar = self._bars.pop(event.key, None)
        if bar is not None:
            self._free.append(self._slots.pop(event.key))
            bar.close()
        where = f" on {event.worker}" if event.worker else ""
        overall = self._overall.get(event.what)
        if overall is not None:
            overall.update(1)
        if self.live and overall is not None:
            overall.write(f"  {event.label}: {event.seconds:.1f} s{where}", file=self.stream)
        elif not self.live:
            print(f"{event.what} [{event.done}/{event.total}] {event.label}: "
                  f"{event.seconds:.1f} s{where}", file=self.stream, flush=True)

    def _close(self, event: Event) -> None:
        for key in [k for k in self._bars]:
            self._bars.pop(key).close()
            self._free.append(self._slots.pop(key))
        overall = self._overall.pop(event.what, None)
        if overall is not None:
            overall.close()

    def _frame(self, event: Event) -> None:
        if not self.live:
            return
        if self._frames is None:
            self._frames = self._bar(total=event.total, unit="frame", desc=event.what,
                                     leave=False)
        self._frames.update(1)
        if event.done >= event.total:
            self._frames.close()
            self._frames = None

    def _message(self, event: Event) -> None:
        prefix = "povsky report: " if event.stage == "report" else ""
        print(prefix + event.message, file=self.stream, flush=True)

    def _warning(self, event: Event) -> None:
        print(f"povsky: warning: {event.message}", file=self.stream, flush=True)
