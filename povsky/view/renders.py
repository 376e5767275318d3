"""The view's background renders: direct-sun images, and the sky basis of days the bake
cannot serve yet.

**Direct sun** (:class:`SunRenders`).  The page asks for the frame it shows once the time
slider rests; a drag across the day must not start a render per position, so the queue holds
at most :data:`MAX_WAITING` requests besides the one rendering: a new request goes first and
pushes the oldest waiting one out (``dropped``; the page asks again if it still needs it).  A
request for a time already waiting or rendering is the same request (de-duplicated by its
key).  One render at a time, in one worker thread; ``render(suns)`` (given by
:func:`povsky.api.view`) renders the images into the bake directory, where they stay cached
(the same key as ``povsky still``).

**Extensions** (:class:`Extensions`).  A date (or cloudiness) whose day the bake does not
serve (a request-planned bake off its plan, a key-time bake without that day) gets what is
missing rendered into the same bake (``render(payload)``, :func:`povsky.api.viewdays.serve_day`),
queued the same way (one at a time, de-duplicated by ``"DATE b=B"``, the oldest waiting pushed
out).  Both queues write into the bake directory, so they share one lock: a sun render and an
extension never run at once.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable

import numpy as np

from povsky.errors import PovskyError

__all__ = ["MAX_WAITING", "Extensions", "RenderQueue", "SunRenders"]

#: Requests that may wait besides the one rendering.
MAX_WAITING = 2


class RenderQueue:
    """Runs ``render(payload)`` for queued keys one at a time; ``done()`` after each success.

    ``lock``: held while a render runs (queues that write into the same bake share one)."""

    #: What the state says with ``render`` None.
    OFF = "this server renders nothing (--no-render)"

    def __init__(self, render: Callable[[object], object] | None,
                 done: Callable[[], None] = lambda: None, *,
                 lock: threading.Lock | None = None, name: str = "povsky-view-renders",
                 max_waiting: int = MAX_WAITING) -> None:
        self._render = render
        self._done = done
        self._lock = lock or threading.Lock()
        self.max_waiting = int(max_waiting)
        self._cond = threading.Condition()
        self._waiting: OrderedDict[str, object] = OrderedDict()
        self._running: str | None = None
        self._state: dict[str, dict] = {}
        self._closed = False
        self.started = 0  # renders started (tests, the benchmark)
        self._thread = threading.Thread(target=self._work, name=name, daemon=True)
        if render is not None:
            self._thread.start()

    @property
    def enabled(self) -> bool:
        return self._render is not None

    def _queue(self, key: str, payload: object) -> dict:
        """Queue ``payload`` under ``key`` (newest first); its state."""
        with self._cond:
            if self._render is None:
                return {"state": "off", "message": self.OFF}
            st = self._state.get(key)
            if st is not None and st["state"] in ("done", "rendering", "waiting"):
                return dict(st)
            self._waiting[key] = payload
            self._waiting.move_to_end(key, last=False)  # newest first
            self._state[key] = {"state": "waiting", "since": time.time()}
            while len(self._waiting) > self.max_waiting:
                old, _ = self._waiting.popitem(last=True)
                self._state[old] = {"state": "dropped"}
            self._cond.notify_all()
            return dict(self._state[key])

    def status(self, key: str) -> dict:
        with self._cond:
            return dict(self._state.get(key, {"state": "unknown"}))

    def forget(self, key: str) -> None:
        """Drop a finished key's state (asked again, it renders again)."""
        with self._cond:
            if self._state.get(key, {}).get("state") not in ("waiting", "rendering"):
                self._state.pop(key, None)

    def _work(self) -> None:
        while True:
            with self._cond:
                while not self._waiting and not self._closed:
                    self._cond.wait()
                if self._closed:
                    return
                key, payload = self._waiting.popitem(last=False)
                self._running = key
                self._state[key] = {"state": "rendering", "since": time.time()}
                self.started += 1
            t0 = time.perf_counter()
            try:
                with self._lock:
                    self._render(payload)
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


class SunRenders(RenderQueue):
    """Renders direct-sun images one at a time: ``render(suns)`` with suns (1, 3)."""

    def request(self, key: str, sun) -> dict:
        """Queue the render of ``sun`` (math-frame 3-vector) under ``key``; its state."""
        return self._queue(key, np.asarray(sun, dtype=float).reshape(1, 3))


class Extensions(RenderQueue):
    """Renders what a day the bake does not serve needs, one day at a time:
    ``render((date, b))``, or ``render((date, b, sky_model))`` for a frame's own sky
    (``"cie:N"``); keyed ``"DATE b=B"`` (and ``" cie:N"``)."""

    OFF = ("this server renders nothing (--no-render): bake the scene for this date "
           "(povsky bake SCENE.pov --date ...) and start the view again")

    def __init__(self, render: Callable[[object], object] | None,
                 done: Callable[[], None] = lambda: None, *,
                 lock: threading.Lock | None = None) -> None:
        super().__init__(render, done, lock=lock, name="povsky-view-extensions")

    @staticmethod
    def key(date: str, b: float, sky_model: str | None = None) -> str:
        return f"{date} b={b:.2f}" + ("" if sky_model is None else f" {sky_model}")

    def request(self, date: str, b: float, sky_model: str | None = None) -> dict:
        """Queue the extension of the bake to ``date`` at cloudiness ``b`` (``sky_model``:
        the frames' own sky, None the bake's); its state."""
        job = (date, float(b)) if sky_model is None else (date, float(b), sky_model)
        return self._queue(self.key(date, b, sky_model), job)
