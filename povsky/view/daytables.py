"""The day tables the page asks for (``/api/day``), computed one at a time and cached.

A day table costs ~0.1-1 s and a few MB while it is computed.  Before, every request
computed its own on its own thread: 200 requests of distinct dates ran 200 computations at
once (their arrays all alive together, fighting over the scene's lock) and most clients
timed out.  Now:

* **one at a time**, first come first served: one request computes (on its own thread)
  while at most ``max_waiting`` others wait for their turn; one more gets a 503 with
  ``Retry-After`` (the page, or a script, asks again), as does one that waited ``wait``
  seconds without its turn;
* **de-duplicated**: a request for a table already being computed or waiting waits for that
  one (it takes no place in the queue);
* **cached** as the JSON the server sends, least recently used first out, at most
  ``cache_bytes`` in all (a table larger than that is sent, not kept).  A key carries the
  scene's :attr:`~povsky.view.scene.ViewScene.generation`: a reload (a new direct-sun image)
  makes the old tables unreachable and they are dropped.
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict, deque
from collections.abc import Callable, Hashable

from povsky.view.limits import RefusedError

__all__ = ["CACHE_BYTES", "MAX_WAITING", "DayTables"]

#: Requests that may wait for their turn besides the one computing.
MAX_WAITING = 4
#: The cache's size: the JSON of the tables kept (bytes).
CACHE_BYTES = 32 * 1024 * 1024
#: Seconds a request waits for its turn before a 503 (well under a browser's timeout).
WAIT = 20.0


class _Job:
    def __init__(self) -> None:
        self.done = threading.Event()
        self.body: bytes | None = None
        self.error: BaseException | None = None


class DayTables:
    """``get(key, compute)``: the table's JSON, from the cache or ``compute()`` (one at a time)."""

    def __init__(self, *, max_waiting: int = MAX_WAITING, cache_bytes: int = CACHE_BYTES,
                 wait: float = WAIT) -> None:
        self.max_waiting = int(max_waiting)
        self.cache_bytes = int(cache_bytes)
        self.wait = float(wait)
        self._lock = threading.Condition()
        self._queue: deque[_Job] = deque()  # waiting for their turn, first first
        self._computing = False
        self._cache: OrderedDict[Hashable, bytes] = OrderedDict()
        self._size = 0
        self._jobs: dict[Hashable, _Job] = {}
        self._seconds = 1.0  # the last computation's, for Retry-After
        self.computed = 0  # tables computed (tests, the benchmark)
        self.busy = 0  # 503 replies
        self.peak_bytes = 0  # the cache's largest size so far

    @property
    def size(self) -> int:
        """Bytes of JSON in the cache now."""
        with self._lock:
            return self._size

    def _busy(self, why: str) -> RefusedError:
        self.busy += 1
        wait = max(1, math.ceil(self._seconds * (len(self._queue) + 1)))
        return RefusedError(503, f"the server is computing other day tables ({why}): ask again in "
                       f"{wait} s", headers={"Retry-After": str(wait)})

    def get(self, key: Hashable, compute: Callable[[], bytes]) -> bytes:
        """The JSON of ``key``'s table; :class:`~povsky.view.limits.RefusedError` 503 if busy."""
        with self._lock:
            body = self._cache.get(key)
            if body is not None:
                self._cache.move_to_end(key)
                return body
            job = self._jobs.get(key)
            if job is None:
                if len(self._queue) >= self.max_waiting:
                    raise self._busy(f"{self.max_waiting} waiting")
                job = self._jobs[key] = _Job()
                self._queue.append(job)
                lead = True
            else:
                lead = False
        if not lead:  # the same table asked for again: wait for that one
            if not job.done.wait(self.wait + 2 * self._seconds):
                raise self._busy("waited too long")
            if job.error is not None:
                raise job.error
            return job.body  # type: ignore[return-value]
        try:
            self._take_turn(job)
            try:
                t0 = time.perf_counter()
                job.body = compute()
                self._seconds = time.perf_counter() - t0
                self.computed += 1
            finally:
                with self._lock:
                    self._computing = False
                    self._lock.notify_all()
            self._keep(key, job.body)
            return job.body
        except BaseException as exc:
            job.error = exc
            raise
        finally:
            with self._lock:
                self._jobs.pop(key, None)
            job.done.set()

    def _take_turn(self, job: _Job) -> None:
        """Wait until ``job`` is first in the queue and nothing computes; then it computes."""
        end = time.monotonic() + self.wait
        with self._lock:
            while self._computing or self._queue[0] is not job:
                left = end - time.monotonic()
                if left <= 0:
                    self._queue.remove(job)
                    self._lock.notify_all()
                    raise self._busy("waited too long")
                self._lock.wait(left)
            self._queue.popleft()
            self._computing = True

    def _keep(self, key: Hashable, body: bytes) -> None:
        if len(body) > self.cache_bytes:
            return
        with self._lock:
            old = self._cache.pop(key, None)
            if old is not None:
                self._size -= len(old)
            self._cache[key] = body
            self._size += len(body)
            while self._size > self.cache_bytes:
                _, out = self._cache.popitem(last=False)
                self._size -= len(out)
            self.peak_bytes = max(self.peak_bytes, self._size)

    def drop_older(self, generation: int) -> None:
        """Forget the tables of scene generations before ``generation`` (keys ``(gen, ...)``)."""
        with self._lock:
            for key in [k for k in self._cache if isinstance(k, tuple) and k[0] < generation]:
                self._size -= len(self._cache.pop(key))
