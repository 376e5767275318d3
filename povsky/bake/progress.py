"""Progress of a group of renders, as :class:`povsky.progress.Event` s (never printed here).

:class:`RenderProgress` is fed by the runner's progress callback (called from worker
threads); it captures the job's callback when it is made, in the thread that starts the
renders, and sends ``start`` / ``update`` / ``done`` / ``close`` events to it.
"""

from __future__ import annotations

import threading

from povsky import progress as _progress
from povsky.pov.runner import RenderJob


class RenderProgress:
    """Events for ``total`` renders named ``what``."""

    def __init__(self, total: int, what: str):
        self.total = total
        self.what = what
        self.done = 0
        self._lock = threading.Lock()
        self._callback = _progress.current()
        self._send(_progress.Event("start", stage="render", what=what, total=total))

    def _send(self, event: _progress.Event) -> None:
        if self._callback is not None:
            self._callback(event)

    def update(self, job: RenderJob, fraction: float, phase: str) -> None:
        self._send(_progress.Event("update", stage="render", what=self.what, key=job.key,
                                   label=job.label, fraction=fraction, phase=phase,
                                   done=self.done, total=self.total))

    def finished(self, job: RenderJob, seconds: float, worker: str = "") -> None:
        """One job done in ``seconds`` (on Dask ``worker`` when not local)."""
        with self._lock:
            self.done += 1
            done = self.done
        self._send(_progress.Event("done", stage="render", what=self.what, key=job.key,
                                   label=job.label, seconds=seconds, worker=worker, done=done,
                                   total=self.total))

    def close(self) -> None:
        self._send(_progress.Event("close", stage="render", what=self.what, done=self.done,
                                   total=self.total))
