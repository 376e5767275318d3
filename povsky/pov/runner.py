"""Running povray: one single-threaded process per image, several in parallel.

The :class:`JobRunner` interface is what the bake needs from an execution engine; the
:class:`LocalRunner` runs jobs as local processes (a cluster engine can implement the same
``run``). Children run in their own session, so Ctrl-C reaches povsky only: it terminates
the children and re-raises, and images that finished before are kept by the caller.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import subprocess
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from povsky.errors import PovskyError

INSTALL_HINT = ("POV-Ray was not found. Install it with `sudo apt-get install povray "
                "povray-includes` (Debian/Ubuntu), or set POVSKY_POVRAY to the povray binary.")

_PROGRESS = re.compile(rb"Rendered (\d+) of (\d+) pixels")
_PARSE_ERROR = re.compile(r"File '([^']+)' line (\d+): (?:Parse Error|Possible Parse Error): ?(.*)")
_FATAL = re.compile(r"(Fatal error.*|Render failed.*|Parse Error.*|.*[Ee]rror: .*)")


@dataclass(frozen=True)
class RenderJob:
    """One povray run: ``povray ini`` in ``cwd``, writing ``output``; stderr kept in ``log``."""

    key: str
    label: str
    ini: Path
    cwd: Path
    output: Path
    log: Path
    passes: int = 1  # pretrace passes + the final pass, for progress


@dataclass(frozen=True)
class RenderResult:
    job: RenderJob
    ok: bool
    seconds: float
    message: str = ""


#: progress(job, fraction in [0, 1], phase text)
ProgressFn = Callable[[RenderJob, float, str], None]


class JobRunner(Protocol):
    """An engine that runs render jobs and yields results as they finish."""

    def run(self, jobs: Sequence[RenderJob], progress: ProgressFn | None = None
            ) -> Iterator[RenderResult]: ...


def povray_binary() -> str:
    """The povray executable, or a PovskyError saying how to install it."""
    binary = os.environ.get("POVSKY_POVRAY") or shutil.which("povray")
    if not binary or not Path(binary).exists():
        raise PovskyError(INSTALL_HINT)
    return binary


def povray_version() -> str:
    """POV-Ray's version string, e.g. ``3.7.0.10.unofficial``."""
    out = subprocess.run([povray_binary(), "--version"], capture_output=True, text=True,
                         check=False)
    match = re.search(r"POV-Ray (\S+)", out.stdout + out.stderr)
    return match.group(1) if match else "unknown"


def explain_failure(log_text: str, returncode: int) -> str:
    """A one-paragraph message from povray's output: file and line of a parse error if any."""
    match = _PARSE_ERROR.search(log_text)
    if match:
        file, line, what = match.groups()
        lines = log_text[match.end():].splitlines()
        extra = lines[0].strip() if lines and lines[0].strip() else ""
        return f"{file}:{line}: POV-Ray parse error: {what} {extra}".strip()
    fatal = [m.group(1).strip() for m in _FATAL.finditer(log_text)]
    if fatal:
        return "POV-Ray failed: " + "; ".join(dict.fromkeys(fatal))
    return f"POV-Ray exited with status {returncode}"


class LocalRunner:
    """Run jobs as local povray processes, ``jobs`` at a time (default: the CPU count)."""

    def __init__(self, jobs: int | None = None, binary: str | None = None):
        self.jobs = max(1, jobs or os.cpu_count() or 1)
        self.binary = binary or povray_binary()
        self._children: set[subprocess.Popen] = set()
        self._lock = threading.Lock()
        self._cancelled = threading.Event()

    def _run_one(self, job: RenderJob, progress: ProgressFn | None) -> RenderResult:
        if self._cancelled.is_set():
            return RenderResult(job, False, 0.0, "cancelled")
        start = time.perf_counter()
        job.log.parent.mkdir(parents=True, exist_ok=True)
        proc = subprocess.Popen([self.binary, str(job.ini)], cwd=job.cwd,
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, start_new_session=True)
        with self._lock:
            self._children.add(proc)
        kept: list[bytes] = []
        pass_index, last_total, buffer = 0, None, b""
        assert proc.stderr is not None
        while chunk := proc.stderr.read1(65536):
            buffer += chunk
            *pieces, buffer = re.split(rb"[\r\n]", buffer)
            for piece in pieces:
                match = _PROGRESS.match(piece)
                if not match:
                    kept.append(piece)
                    continue
                done, total = int(match.group(1)), int(match.group(2))
                if last_total is not None and done < last_total:
                    pass_index += 1
                last_total = done
                if progress:
                    passes = max(job.passes, pass_index + 1)
                    phase = "render" if pass_index == passes - 1 else f"pretrace {pass_index + 1}"
                    progress(job, min(1.0, (pass_index + done / total) / passes), phase)
        kept.append(buffer)
        returncode = proc.wait()
        with self._lock:
            self._children.discard(proc)
        text = b"\n".join(p for p in kept if p.strip()).decode("utf-8", "replace")
        job.log.write_text(text + "\n")
        seconds = time.perf_counter() - start
        ok = (returncode == 0 and "POV-Ray finished" in text and "Render failed" not in text
              and job.output.exists())
        if ok and progress:
            progress(job, 1.0, "done")
        return RenderResult(job, ok, seconds, "" if ok else explain_failure(text, returncode))

    def cancel(self) -> None:
        """Stop every running child (SIGTERM, then SIGKILL after 3 s)."""
        self._cancelled.set()
        with self._lock:
            children = list(self._children)
        for proc in children:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGTERM)
        deadline = time.monotonic() + 3
        for proc in children:
            try:
                proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(proc.pid, signal.SIGKILL)

    def run(self, jobs: Sequence[RenderJob], progress: ProgressFn | None = None
            ) -> Iterator[RenderResult]:
        pool = ThreadPoolExecutor(max_workers=self.jobs, thread_name_prefix="povray")
        futures: set[Future] = {pool.submit(self._run_one, job, progress) for job in jobs}
        try:
            while futures:
                finished, futures = wait(futures, return_when=FIRST_COMPLETED)
                for future in finished:
                    yield future.result()
        except BaseException:
            self.cancel()
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
