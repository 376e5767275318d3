"""Progress display for renders: an overall bar, and one bar per image being rendered."""

from __future__ import annotations

import sys
import threading

from tqdm import tqdm

from povsky.pov.runner import RenderJob


class RenderProgress:
    """tqdm bars fed by the runner's progress callback (called from worker threads)."""

    def __init__(self, total: int, what: str, quiet: bool = False):
        self.quiet = quiet
        self._lock = threading.Lock()
        self._bars: dict[str, tqdm] = {}
        self._free_positions: list[int] = []
        self._next_position = 1
        self.overall = tqdm(total=total, desc=what, unit="img", position=0, leave=True,
                            disable=quiet, file=sys.stderr, dynamic_ncols=True)

    def update(self, job: RenderJob, fraction: float, phase: str) -> None:
        if self.quiet:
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

    def finished(self, job: RenderJob, seconds: float) -> None:
        with self._lock:
            bar = self._bars.pop(job.key, None)
            if bar is not None:
                self._free_positions.append(bar.position_slot)  # type: ignore[attr-defined]
                bar.close()
            self.overall.update(1)
            if not self.quiet:
                self.overall.write(f"  {job.label}: {seconds:.1f} s", file=sys.stderr)

    def close(self) -> None:
        with self._lock:
            for bar in self._bars.values():
                bar.close()
            self._bars.clear()
            self.overall.close()
