"""Progress display for renders: an overall bar, and one bar per image being rendered.

On a terminal the bars redraw in place; in a log (stderr not a terminal: CI, ``make demo``
piped to a file) live bars would be a stream of carriage returns, so only one line per
finished image is printed there.
"""

from __future__ import annotations

import sys
import threading

from tqdm import tqdm

from povsky.pov.runner import RenderJob


class RenderProgress:
    """tqdm bars fed by the runner's progress callback (called from worker threads)."""

    def __init__(self, total: int, what: str, quiet: bool = False):
        self.quiet = quiet
        self.live = not quiet and sys.stderr.isatty()
        self.total = total
        self.what = what
        self.done = 0
        self._lock = threading.Lock()
        self._bars: dict[str, tqdm] = {}
        self._free_positions: list[int] = []
        self._next_position = 1
        self.overall = tqdm(total=total, desc=what, unit="img", position=0, leave=True,
                            disable=not self.live, file=sys.stderr, dynamic_ncols=True)

    def update(self, job: RenderJob, fraction: float, phase: str) -> None:
        if not self.live:
            return
        with self._lock:
            bar = self._bars.get(job.key)
            if bar is None:
                position = (self._free_positions.pop(0) if self._free_positions
                            else self._next_position)
                self._next_position = max(self._next_position, position + 1)
                bar = tqdm(total=100, desc=f"  {job.label[:38]}", position=position, leave=False,
                           file=sys.stderr, dynamic_ncols=True, unit="%",
                           bar_format="{desc} {bar} {n_fmt}% {postfix}")
                bar.position_slot = position  # type: ignore[attr-defined]
                self._bars[job.key] = bar
            bar.n = int(round(100 * fraction))
            bar.set_postfix_str(phase, refresh=False)
            bar.refresh()

    def finished(self, job: RenderJob, seconds: float, worker: str = "") -> None:
        """One job done in ``seconds`` (on Dask ``worker`` when not local)."""
        where = f" on {worker}" if worker else ""
        with self._lock:
            bar = self._bars.pop(job.key, None)
            if bar is not None:
                self._free_positions.append(bar.position_slot)  # type: ignore[attr-defined]
                bar.close()
            self.overall.update(1)
            self.done += 1
            if self.live:
                self.overall.write(f"  {job.label}: {seconds:.1f} s{where}", file=sys.stderr)
            elif not self.quiet:
                print(f"{self.what} [{self.done}/{self.total}] {job.label}: {seconds:.1f} s"
                      f"{where}",
                      file=sys.stderr, flush=True)

    def close(self) -> None:
        with self._lock:
            for bar in self._bars.values():
                bar.close()
            self._bars.clear()
            self.overall.close()
