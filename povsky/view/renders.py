"""The queue of direct-sun renders for times the bake has no image of.

The page asks for the frame it shows once the time slider rests; a drag across the day must
not start a render per position, so the queue holds at most :data:`MAX_WAITING` requests
besides the one rendering: a new request goes first and pushes the oldest waiting one out
(``dropped``; the page asks again if it still needs it).  A request for a time already
waiting or rendering is the same request (de-duplicated by its key).  One render at a time,
in one worker thread; ``render(suns)`` (given by :func:`povsky.api.view`) renders the images
into the bake directory, where they stay cached (the same key as ``povsky still``).
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable

import numpy as np

from povsky.errors import PovskyError

__all__ = ["MAX_WAITING", "SunRenders"]

#: Requests that may wait besides the one rendering.
MAX_WAITING = 2


class SunRenders:
    """Renders direct-sun images one at a time; ``done()`` runs after each success."""

    def __init__(self, render: Callable[[np.ndarray], object] | None,
                 done: Callable[[], None] = lambda: None) -> None:
        self._render = render
        self._done = done
        self._cond = threading.Condition()
        self._waiting: OrderedDict[str, np.ndarray] = OrderedDict()
        self._running: str | None = None
        self._state: dict[str, dict] = {}
        self._closed = False
        self.started = 0  # renders started (tests, the benchmark)
        self._thread = threading.Thread(target=self._work, name="povsky-view-renders",
                                        daemon=True)
        if render is not None:
            self._thread.start()

    @property
    def enabled(self) -> bool:
        return self._render is not None

    def request(self, key: str, sun) -> dict:
        """Queue the render of ``sun`` (math-frame 3-vector) under ``key``; its state."""
        with self._cond:
            if self._render is None:
                return {"state": "off", "message": "this server renders nothing (--no-render)"}
            st = self._state.get(key)
            if st is not None and st["state"] in ("done", "rendering", "waiting"):
                return dict(st)
            self._waiting[key] = np.asarray(sun, dtype=float)
            self._waiting.move_to_end(key, last=False)  # newest first
            self._state[key] = {"state": "waiting", "since": time.time()}
            while len(self._waiting) > MAX_WAITING:
                old, _ = self._waiting.popitem(last=True)
                self._state[old] = {"state": "dropped"}
            self._cond.notify_all()
            return dict(self._state[key])

    def status(self, key: str) -> dict:
        with self._cond:
            return dict(self._state.get(key, {"state": "unknown"}))

    def _work(self) -> None:
        while True:
            with self._cond:
                while not self._waiting and not self._closed:
                    self._cond.wait()
                if self._closed:
                    return
                key, sun = self._waiting.popitem(last=False)
                self._running = key
                self._state[key] = {"state": "rendering", "since": time.time()}
                self.started += 1
            t0 = time.perf_counter()
            try:
                self._render(sun[None, :])
                self._done()
                result = {"state": "done", "seconds": round(time.perf_counter() - t0, 3)}
            except PovskyError as exc:
                result = {"state": "failed", "message": str(exc)}
            except Exception as exc:  # noqa: BLE001 - shown on the page, the server goes on
                if self._closed:
                    return
                result = {"state": "failed", "message": f"{type(exc).__name__}: {exc}"}
            with self._cond:
                self._running = None
                self._state[key] = result
                self._cond.notify_all()

    def wait(self, key: str, timeout: float) -> dict:
        """Block until ``key`` is no longer waiting or rendering (tests); its state."""
        end = time.monotonic() + timeout
        with self._cond:
            while self._state.get(key, {}).get("state") in ("waiting", "rendering"):
                left = end - time.monotonic()
                if left <= 0:
                    break
                self._cond.wait(left)
            return dict(self._state.get(key, {"state": "unknown"}))

    def wait_idle(self, timeout: float) -> bool:
        """Block until nothing waits or renders (tests, the benchmark); True if idle."""
        end = time.monotonic() + timeout
        with self._cond:
            while self._waiting or self._running is not None:
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
            return True

    def close(self, timeout: float = 10.0) -> None:
        """Stop: nothing new starts; a render running is stopped (its povray children too,
        :func:`povsky.signals.stop_children`) and the worker joined."""
        from povsky import signals

        with self._cond:
            self._closed = True
            self._waiting.clear()
            busy = self._running is not None
            self._cond.notify_all()
        if busy:
            signals.stop_children()
        if self._thread.is_alive():
            self._thread.join(timeout)
