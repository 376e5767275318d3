"""Running povray: one single-threaded process per image, several in parallel.

The :class:`JobRunner` interface is what the bake needs from an execution engine; the
:class:`LocalRunner` runs jobs as local processes (a cluster engine can implement the same
``run``). Children run in their own session, so Ctrl-C reaches povsky only: it terminates
the children and re-raises, and images that finished before are kept by the caller.  SIGTERM
and SIGHUP do the same once :func:`povsky.signals.install` has run (the command line does).

If povsky itself is killed outright (SIGKILL, the out-of-memory killer) nothing of it runs,
so on Linux every child is started with ``prctl(PR_SET_PDEATHSIG, SIGKILL)``: the kernel
kills it when the *thread* that started it ends, which, for a killed process, is at once.
That is a thread, not the process: children are started from the runner's worker threads,
and a worker thread leaves :meth:`LocalRunner._run_one` only after its child is reaped (a
``finally`` kills and waits for it on any error), while a ``ThreadPoolExecutor`` worker ends
only between work items (at ``shutdown`` or interpreter exit) -- so no worker thread ends
while its child runs, and the death signal fires only when povsky is gone.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from povsky import signals
from povsky.errors import PovskyError
from povsky.pov import confine

INSTALL_HINT = ("POV-Ray was not found. Install it with `sudo apt-get install povray "
                "povray-includes` (Debian/Ubuntu), or set POVSKY_POVRAY to the povray binary.")

_PROGRESS = re.compile(rb"Rendered (\d+) of (\d+) pixels")
_PARSE_ERROR = re.compile(r"File '([^']+)' line (\d+): (?:Parse Error|Possible Parse Error): ?(.*)")
_FATAL = re.compile(r"(Fatal error.*|Render failed.*|Parse Error.*|.*[Ee]rror: .*)")
_REFUSED_WRITE = re.compile(r"Cannot open user file\s.+\s\((write|append)\)", re.S)
_INI_FRAME = re.compile(r"^\s*(Initial|Final)_Frame\s*=\s*(-?\d+)", re.IGNORECASE | re.MULTILINE)

#: Lines of povray's log quoted in a failure message (the whole log is in ``job.log``).
LOG_TAIL_LINES = 5
#: What a signal that killed povray usually means, beyond :func:`signal.strsignal`.
_SIGNAL_WORDS = {
    "SIGKILL": "killed: by the kernel's out-of-memory killer, or by another program",
    "SIGXFSZ": "file size limit exceeded: see `ulimit -f`",
    "SIGXCPU": "CPU time limit exceeded: see `ulimit -t`",
    "SIGSEGV": "segmentation fault: POV-Ray crashed",
    "SIGBUS": "bus error: POV-Ray crashed",
    "SIGABRT": "aborted: POV-Ray crashed",
    "SIGTERM": "terminated by another program",
}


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
    #: The share of one job slot it occupies (:class:`LocalRunner`): a radiosity render keeps
    #: a core busy (1), a batch of radiosity-off frames idles between frames and runs several
    #: to a core (e.g. 0.25).  Other runners may ignore it.
    weight: float = 1.0


@dataclass(frozen=True)
class RenderResult:
    job: RenderJob
    ok: bool
    seconds: float
    message: str = ""  # for a failed job: what happened, in words, and the end of its log
    worker: str = ""  # where it ran, when not on this machine (povsky.pov.farm)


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


def signal_words(signum: int) -> str:
    """``SIGXFSZ (file size limit exceeded: see `ulimit -f`)`` for 25."""
    name = signals.signal_name(signum)
    words = _SIGNAL_WORDS.get(name)
    if words is None:
        try:
            text = signal.strsignal(signum) or ""
        except ValueError:
            text = ""
        words = text[:1].lower() + text[1:] if text else "unknown signal"
    return f"{name} ({words})"


def describe_exit(returncode: int) -> str:
    """How povray ended, in words: ``POV-Ray was killed by signal SIGXFSZ (...)``."""
    if returncode < 0:
        return f"POV-Ray was killed by signal {signal_words(-returncode)}"
    if returncode > 128 and returncode - 128 in set(signal.Signals):  # a wrapper script's $?
        return (f"POV-Ray exited with status {returncode} (128 + {returncode - 128}: probably "
                f"killed by signal {signal_words(returncode - 128)})")
    return f"POV-Ray exited with status {returncode}"


def log_tail(log_text: str, lines: int = LOG_TAIL_LINES) -> list[str]:
    """The last ``lines`` non-empty lines of a log, stripped and cut to 300 characters."""
    kept = [line.strip() for line in log_text.splitlines() if line.strip()]
    return [line if len(line) <= 300 else line[:297] + "..." for line in kept[-lines:]]


def explain_failure(log_text: str, returncode: int, output: Path | None = None) -> str:
    """What went wrong with a povray run, in words.

    A parse error gives its file and line; otherwise how povray ended (its exit status, or
    the signal that killed it, named and explained), the error lines of its log, and the
    last :data:`LOG_TAIL_LINES` lines of the log.
    """
    match = _PARSE_ERROR.search(log_text)
    if match:
        file, line, what = match.groups()
        lines = log_text[match.end():].splitlines()
        extra = lines[0].strip() if lines and lines[0].strip() else ""
        text = f"{file}:{line}: POV-Ray parse error: {what} {extra}".strip()
        if _REFUSED_WRITE.search(f"{what} {extra}"):
            text += f" ({confine.WRITE_HINT})"
        return text
    head = describe_exit(returncode)
    fatal = [m.group(1).strip() for m in _FATAL.finditer(log_text)]
    if fatal:
        head += ": " + "; ".join(dict.fromkeys(fatal))
    elif returncode == 0 and output is not None and not output.exists():
        head += f" without writing {output.name}"
    elif returncode == 0:
        head += " without reporting 'POV-Ray finished'"
    tail = log_tail(log_text)
    if not tail:
        return head + "; it wrote nothing to its log"
    return head + "; the end of its log:\n" + "\n".join(f"    {line}" for line in tail)


def _ini_images(job: RenderJob) -> int:
    """Images a job writes: the frames of an animation ini (``Initial_Frame``..
    ``Final_Frame``), else 1."""
    ini = job.ini if job.ini.is_absolute() else job.cwd / job.ini
    try:
        frames = {k.lower(): int(v) for k, v in _INI_FRAME.findall(ini.read_text(errors="replace"))}
    except OSError:
        return 1
    if "final" not in frames:
        return 1
    return max(1, frames["final"] - frames.get("initial", 1) + 1)


def _weight(job: RenderJob) -> float:
    return min(1.0, max(0.01, float(getattr(job, "weight", 1.0))))


#: Niceness of a job lighter than a slot (:attr:`RenderJob.weight` < 1): such jobs share
#: cores several to one, so they run at a lower priority and fill what the full-slot jobs
#: (radiosity renders, the long poles of a pass) leave idle rather than slow them down
#: (measured: docs/results.md, "Measurements behind design choices").
LIGHT_JOB_NICENESS = 10


def _niced(setup: Callable[[], None] | None, light: bool) -> Callable[[], None] | None:
    """``setup`` (a ``preexec_fn``) that first lowers the child's priority when ``light``."""
    if not light:
        return setup

    def niced() -> None:
        os.nice(LIGHT_JOB_NICENESS)
        if setup is not None:
            setup()

    return niced


PR_SET_PDEATHSIG = 1


def _load_prctl() -> Callable[..., int] | None:
    if not sys.platform.startswith("linux"):
        return None
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):  # pragma: no cover - every Linux libc has prctl
        return None
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong,
                      ctypes.c_ulong]
    prctl.restype = ctypes.c_int
    return prctl


_PRCTL = _load_prctl()


def die_with_parent() -> Callable[[], None] | None:
    """A ``preexec_fn`` that has the kernel SIGKILL the child when its parent thread ends
    (Linux; ``None`` elsewhere).  If the parent died between ``fork`` and the ``prctl`` the
    death signal would never come, so the child then exits at once instead."""
    if _PRCTL is None:
        return None
    prctl, parent = _PRCTL, os.getpid()

    def setup() -> None:
        prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent:
            os._exit(1)

    return setup


def job_writable(job: RenderJob) -> list[Path]:
    """The folders a job's povray may write into: the one it runs in, its output's."""
    cwd = Path(job.cwd).absolute()
    output = Path(job.output) if Path(job.output).is_absolute() else cwd / job.output
    return [cwd, output.parent]


def _signal_group(proc: subprocess.Popen, signum: int) -> None:
    """Signal a child's process group (it leads its own session)."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signum)


def _remove_outputs(job: RenderJob) -> None:
    """What a render stopped half way leaves: its image (a batch's frames ``NAME-NN.exr``
    beside ``NAME-.exr``) and POV-Ray's trace state."""
    out = job.output
    stem = out.name[: -len(out.suffix)] if out.suffix else out.name
    frames = list(out.parent.glob(f"{stem}[0-9]*{out.suffix}")) if stem.endswith(
        ".partial-") else []  # only a batch's own numbered frames, never another file
    for path in [out, out.with_suffix(".pov-state"), *frames]:
        with contextlib.suppress(OSError):
            path.unlink(missing_ok=True)


class LocalRunner:
    """Run jobs as local povray processes, ``jobs`` at a time (default: the CPU count)."""

    def __init__(self, jobs: int | None = None, binary: str | None = None):
        self.jobs = max(1, jobs or os.cpu_count() or 1)
        self.binary = binary or povray_binary()
        self._children: set[subprocess.Popen] = set()
        self._lock = threading.Lock()
        self._cancelled = threading.Event()

    def _read_stderr(self, proc: subprocess.Popen, job: RenderJob,
                     progress: ProgressFn | None) -> str:
        """povray's stderr without its progress lines (which drive ``progress``)."""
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
                if progress and total > 0:  # POV-Ray prints 0 of 0 for a size it overflows
                    passes = max(job.passes, pass_index + 1)
                    phase = "render" if pass_index == passes - 1 else f"pretrace {pass_index + 1}"
                    progress(job, min(1.0, (pass_index + done / total) / passes), phase)
        kept.append(buffer)
        return b"\n".join(p for p in kept if p.strip()).decode("utf-8", "replace")

    def _run_one(self, job: RenderJob, progress: ProgressFn | None) -> RenderResult:
        if self._cancelled.is_set():
            return RenderResult(job, False, 0.0, "cancelled")
        start = time.perf_counter()
        job.log.parent.mkdir(parents=True, exist_ok=True)
        # povray may write only into its own folder and its output's (povsky.pov.confine)
        setup = _niced(confine.child_setup(job_writable(job)), _weight(job) < 1.0)
        proc = subprocess.Popen([self.binary, str(job.ini)], cwd=job.cwd,
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, start_new_session=True,
                                preexec_fn=setup)
        with self._lock:  # cancel() either sees this child or has set the flag before
            self._children.add(proc)
            cancelled = self._cancelled.is_set()
        try:
            if cancelled:
                _signal_group(proc, signal.SIGTERM)
            text = self._read_stderr(proc, job, progress)
            returncode = proc.wait()
        except BaseException:  # e.g. a failing progress callback: never leave the child
            _signal_group(proc, signal.SIGKILL)
            proc.wait()
            _remove_outputs(job)  # nor its half-written image
            raise
        finally:
            if proc.stderr is not None:
                proc.stderr.close()
            with self._lock:
                self._children.discard(proc)
        seconds = time.perf_counter() - start
        ok = (returncode == 0 and "POV-Ray finished" in text and "Render failed" not in text
              and job.output.exists())
        if ok:
            message = ""
        elif self._cancelled.is_set():
            message = "cancelled (povsky is stopping)"
        else:
            message = explain_failure(text, returncode, job.output)
        try:
            job.log.write_text(text + "\n")
        except OSError as exc:
            if ok:
                raise
            message += f"\n  (its log could not be written: {exc})"
        if ok:
            if progress:
                progress(job, 1.0, "done")
        else:
            for partial in (job.output, job.output.with_suffix(".pov-state")):
                with contextlib.suppress(OSError):  # a partial image, POV-Ray's trace state
                    partial.unlink(missing_ok=True)
        return RenderResult(job, ok, seconds, message)

    def cancel(self) -> None:
        """Stop every running child (SIGTERM, then SIGKILL after 3 s); start no more."""
        with self._lock:
            self._cancelled.set()
            children = list(self._children)
        for proc in children:
            _signal_group(proc, signal.SIGTERM)
        deadline = time.monotonic() + 3
        for proc in children:
            try:
                proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                _signal_group(proc, signal.SIGKILL)

    def _threads(self, jobs: Sequence[RenderJob]) -> int:
        """Worker threads enough for the most jobs that can run at once."""
        lightest = min((_weight(job) for job in jobs), default=1.0)
        return max(1, min(len(jobs), math.floor(self.jobs / lightest + 1e-9)))

    def _start_fitting(self, pool: ThreadPoolExecutor, pending: list[RenderJob],
                       running: dict[Future, float], progress: ProgressFn | None) -> None:
        """Start pending jobs, in order, while their weights fit in the free job slots (the
        first that fits, so lighter jobs fill what a heavy one leaves; one job always runs)."""
        while pending:
            free = self.jobs - sum(running.values())
            pick = next((i for i, job in enumerate(pending) if _weight(job) <= free + 1e-9),
                        None if running else 0)
            if pick is None:
                return
            job = pending.pop(pick)
            running[pool.submit(self._run_one, job, progress)] = _weight(job)

    def run(self, jobs: Sequence[RenderJob], progress: ProgressFn | None = None
            ) -> Iterator[RenderResult]:
        """Yield results as jobs finish.

        Jobs start in order as their :attr:`~RenderJob.weight` fits in the ``jobs`` slots
        (weight 1 each by default: ``jobs`` at a time).

        Stop signals are held from a finished result's ``yield`` until the caller asks for
        the next one (:func:`povsky.signals.deferred`): the caller stores the result's images whole,
        and they count as finished and kept (:func:`povsky.signals.note_finished`).  On any
        exception, or when the caller stops early, the children are stopped; the pool's
        shutdown then waits for the worker threads, each of which has reaped its child."""
        pool = ThreadPoolExecutor(max_workers=self._threads(jobs), thread_name_prefix="povray")
        signals.register(self)
        pending = list(jobs)
        running: dict[Future, float] = {}
        try:
            # one job always starts while any is pending, so running is empty only at the end
            self._start_fitting(pool, pending, running, progress)
            while running:
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in finished:
                    running.pop(future)
                # the freed slots start their next jobs before the caller stores these
                # results (storing a full-size image takes this thread a while)
                self._start_fitting(pool, pending, running, progress)
                for future in finished:
                    result = future.result()
                    if not result.ok:  # nothing to store (the caller may raise on it)
                        yield result
                        continue
                    with signals.deferred():  # a stop lands before or after this result
                        yield result
                        signals.note_finished(_ini_images(result.job))
        except BaseException:
            self.cancel()
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
            signals.unregister(self)
