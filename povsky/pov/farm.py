"""Run povray jobs on a Dask cluster (``dask.distributed``): the render farm runner.

:class:`DaskRunner` implements :class:`povsky.pov.runner.JobRunner`, so everything that renders
(basis images, the sun pass, pilots, direct renders) goes to the cluster unchanged.  Each job
becomes one task:

* **What it needs travels with it, content-addressed.**  The client follows the job's files
  from its ini (``Input_File_Name``, every ``"string"`` that names a file of the bake's
  ``sdl/`` folder: the wrapper, the light includes, the rewritten scene and its includes) and
  every string that names a file in one of the ini's ``Library_Path`` folders (image maps,
  height fields, fonts, ``#read`` data).  Each file is sent once per bake as a task that
  returns its bytes, keyed by its sha256; Dask moves it to a worker once and keeps it there,
  not once per task, and runs it again elsewhere when the worker holding it dies.
* **The worker** lays the files out in a fresh folder like the bake's (``sdl/``, ``images/``,
  ``lib/N/``), runs single-threaded povray there and returns the output files' bytes, their
  sha256 and POV-Ray's log.  The client checks each file's hash before it writes it
  (atomically) where the local runner would have, so the bake stores it exactly as a local
  render.  POV-Ray 3.7 single-threaded is bit-exact (``docs/pov-facts.md``), so a cluster bake is
  byte-identical to a local one when the POV-Ray versions agree; :meth:`DaskRunner.check`
  refuses workers whose POV-Ray differs from the client's (or is missing), naming them.
* ``shared_fs=True`` sends nothing: workers that see the bake directory at the same path run
  povray in it directly.

Faults are Dask's: a worker that dies mid-render, or while it holds a file, has its tasks run
again elsewhere (the scheduler's ``allowed-failures``): nothing waits on a dead worker.  A
task's files are written by the client only, so a killed client leaves at most ``.partial``
files that the next run removes.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import socket
import subprocess
import tempfile
import time
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from povsky import atomic
from povsky.errors import PovskyError
from povsky.pov import confine
from povsky.pov.runner import (
    ProgressFn,
    RenderJob,
    RenderResult,
    explain_failure,
    job_writable,
    povray_binary,
    povray_version,
)

_STRING = re.compile(r'"([^"\r\n]{1,400})"')
_LIBRARY = re.compile(r'^\s*Library_Path\s*=\s*"?([^"\r\n]+?)"?\s*$', re.M | re.I)
_INPUT = re.compile(r'^\s*Input_File_Name\s*=\s*"?([^"\r\n]+?)"?\s*$', re.M | re.I)
_PROGRESS = re.compile(r"Rendered \d+ of \d+ pixels")
#: a task that fails on the cluster (not povray: a lost worker's files) is submitted again
RESUBMIT = 2
#: files larger than this are not followed for further names (images, meshes: data, not SDL)
_SCAN_LIMIT = 4 << 20


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


# -- the worker's side ------------------------------------------------------------------------

def worker_povray() -> dict:
    """Run on each worker by :meth:`DaskRunner.check`: its host, POV-Ray binary and version."""
    try:
        version = povray_version()
        binary = povray_binary()
    except PovskyError as exc:
        return {"host": socket.gethostname(), "error": str(exc)}
    return {"host": socket.gethostname(), "binary": binary, "version": version}


def render_task(spec: dict, blobs: dict[str, bytes]) -> dict:
    """One povray run on a worker (module level: workers import it by name).

    ``spec``: ``ini`` (the ini's name in ``work``, the folder povray runs in, relative to the
    task folder), ``files`` ([(path relative to the task folder, sha256)]), ``ini_text`` (the
    ini with the worker's library folders), or
    ``shared`` with ``cwd``: run in place.  Returns returncode, log, seconds, the worker's
    address, and (not shared) ``outputs`` {name in images/: bytes} with their ``sha256``.
    """
    try:
        from distributed import get_worker

        address = get_worker().address
    except (ImportError, ValueError):  # pragma: no cover - run outside a worker
        address = socket.gethostname()
    binary = povray_binary()
    start = time.perf_counter()
    if spec.get("shared"):
        proc = subprocess.run([binary, spec["ini"]], cwd=spec["cwd"], capture_output=True,
                              stdin=subprocess.DEVNULL, check=False,
                              preexec_fn=confine.child_setup(spec.get("writable")
                                                             or [spec["cwd"]]))
        return {"returncode": proc.returncode, "log": _log_text(proc.stderr),
                "seconds": time.perf_counter() - start, "worker": address}
    with tempfile.TemporaryDirectory(prefix="povsky-task-") as tmp:
        root = Path(tmp)
        for rel, sha in spec["files"]:
            data = blobs[sha]
            if _sha256(data) != sha:  # pragma: no cover - Dask moves bytes intact
                raise RuntimeError(f"file {rel} arrived damaged on {address}")
            dest = root / rel
            dest.parent.mkdir(parents=True, exist_ok=True)
            dest.write_bytes(data)
        (root / "images").mkdir(exist_ok=True)
        work = root / spec.get("work", "sdl")
        work.mkdir(parents=True, exist_ok=True)
        (work / spec["ini"]).write_text(spec["ini_text"])
        proc = subprocess.run([binary, spec["ini"]], cwd=work, capture_output=True,
                              stdin=subprocess.DEVNULL, check=False,
                              preexec_fn=confine.child_setup([root]))
        outputs = {p.name: p.read_bytes() for p in sorted((root / "images").iterdir())
                   if p.is_file() and p.suffix == ".exr"}
    return {"returncode": proc.returncode, "log": _log_text(proc.stderr),
            "seconds": time.perf_counter() - start, "worker": address, "outputs": outputs,
            "sha256": {name: _sha256(data) for name, data in outputs.items()}}


def file_bytes(data: bytes) -> bytes:
    """A file's bytes as a task's result (module level: workers import it by name)."""
    return data


def _log_text(stderr: bytes) -> str:
    """POV-Ray's stderr without its progress lines (as the local runner keeps it)."""
    pieces = re.split(r"[\r\n]", stderr.decode("utf-8", "replace"))
    return "\n".join(p for p in pieces if p.strip() and not _PROGRESS.match(p))


# -- the client's side ------------------------------------------------------------------------

@dataclass
class _Bundle:
    """What one job's task needs: files (task-relative path -> sha256) and the worker's ini."""

    files: dict[str, str] = field(default_factory=dict)
    ini_text: str = ""


class DaskRunner:
    """Run render jobs as tasks on the Dask cluster at ``address`` (``tcp://host:8786``), or
    on an existing ``client``.  ``jobs`` is the cluster's thread count (povsky plans batches
    and estimates time with it)."""

    def __init__(self, address: str | None = None, *, client=None, shared_fs: bool = False,
                 timeout: float = 30.0):
        try:
            from distributed import Client
        except ImportError:
            raise PovskyError("--scheduler needs Dask: pip install 'povsky[farm]' (or "
                              "pip install distributed)") from None
        if client is None:
            _reachable(address)
            try:
                client = Client(address, timeout=timeout, set_as_default=False)
            except (OSError, TimeoutError) as exc:  # it went away since _reachable
                raise PovskyError(f"--scheduler {address}: cannot reach the Dask scheduler "
                                  f"({exc}); start one with `dask scheduler` (README)") from None
        self.client = client
        self.address = address or client.scheduler.address
        self.shared_fs = shared_fs
        self._blobs: dict[str, object] = {}  # sha256 -> the scattered bytes' future
        self._scanned: dict[tuple[Path, int, int], list[str]] = {}
        self.workers = self.check()

    @property
    def jobs(self) -> int:
        """Threads across the cluster's workers (at least 1)."""
        info = self.client.scheduler_info()["workers"]
        return max(1, sum(int(w.get("nthreads", 1)) for w in info.values()))

    def check(self) -> dict[str, dict]:
        """Every worker's POV-Ray, which must be the client's (a different POV-Ray gives other
        pixels): PovskyError naming a worker without POV-Ray or with another version."""
        info = self.client.run(worker_povray)
        if not info:
            raise PovskyError(f"--scheduler {self.address}: the cluster has no workers; start "
                              "some with `dask worker ADDRESS --nthreads 1` (README)")
        mine = povray_version()
        for address, w in sorted(info.items()):
            if "error" in w:
                raise PovskyError(f"Dask worker {address} (host {w['host']}) cannot run "
                                  f"POV-Ray: {w['error']}")
            if w["version"] != mine:
                raise PovskyError(
                    f"Dask worker {address} (host {w['host']}) has POV-Ray {w['version']}, this "
                    f"machine {mine}: a different POV-Ray renders different pixels, so povsky "
                    "refuses to mix them; install the same POV-Ray on every worker")
        return info

    # -- what a job needs ---------------------------------------------------------------------
    def _names_in(self, path: Path) -> list[str]:
        """The string literals of a text file (cached by path, size and mtime)."""
        st = path.stat()
        key = (path, st.st_size, st.st_mtime_ns)
        if key not in self._scanned:
            if st.st_size > _SCAN_LIMIT:
                self._scanned[key] = []
            else:
                text = path.read_bytes().decode("latin-1")
                self._scanned[key] = _STRING.findall(text)
        return self._scanned[key]

    def _bundle(self, job: RenderJob) -> _Bundle:
        cwd = Path(job.cwd)
        work = _work_dir(job)
        up = "../" * len(Path(work).parts)
        ini = cwd / job.ini
        ini_text = ini.read_text()
        libraries: list[Path] = []
        for name in _LIBRARY.findall(ini_text):
            real = (cwd / name).resolve()
            if real.is_dir() and real not in libraries:
                libraries.append(real)
        remote_ini = _LIBRARY.sub("", ini_text).rstrip("\n") + "\n" + "".join(
            f'Library_Path="{up}lib/{i}"\n' for i in range(len(libraries)))
        bundle = _Bundle(ini_text=remote_ini)
        todo = list(_INPUT.findall(ini_text))
        seen: set[str] = set()
        while todo:
            name = todo.pop()
            if name in seen or name.startswith("/") or ".." in Path(name).parts:
                continue
            seen.add(name)
            for base, prefix in [(cwd, work), *((d, f"lib/{i}") for i, d in
                                                enumerate(libraries))]:
                path = base / name
                if path.is_file():
                    data_key = f"{prefix}/{Path(name).as_posix()}"
                    if data_key not in bundle.files:
                        bundle.files[data_key] = self._scatter(path)
                        todo.extend(self._names_in(path))
                    break
        return bundle

    def _scatter(self, path: Path) -> str:
        """Send ``path``'s bytes to the cluster once per bake, as a task that returns them.

        Not ``Client.scatter``: scattered data lives only on the workers that hold it, and a
        broadcast scatter replicates to a worker list fixed when it starts, retrying a worker
        that died meanwhile for ever (the bake hung).  A task's bytes stay in its spec on the
        scheduler, so when the worker holding them dies the scheduler runs it again on a
        living one: a dead worker costs a retry, never a hang or a lost file."""
        data = path.read_bytes()
        sha = _sha256(data)
        if sha not in self._blobs:
            with warnings.catch_warnings():  # an image map is big; that is its job
                warnings.filterwarnings("ignore", message=".*[Ll]arge object")
                self._blobs[sha] = self.client.submit(file_bytes, data, pure=False,
                                                      key=f"povsky-file-{sha}")
        return sha

    def _submit(self, job: RenderJob):
        if self.shared_fs:
            spec = {"shared": True, "ini": str(job.ini), "cwd": str(Path(job.cwd).absolute()),
                    "writable": [str(p) for p in job_writable(job)]}
            return self.client.submit(render_task, spec, {}, pure=False, key=_task_key(job))
        bundle = self._bundle(job)
        work = _work_dir(job)
        bundle.files.pop(f"{work}/{job.ini}", None)  # the worker writes its own ini
        spec = {"ini": str(job.ini), "ini_text": bundle.ini_text, "work": work,
                "files": sorted(bundle.files.items())}
        blobs = {sha: self._blobs[sha] for sha in set(bundle.files.values())}
        return self.client.submit(render_task, spec, blobs, pure=False, key=_task_key(job))

    def _result(self, job: RenderJob, reply: dict) -> RenderResult:
        log = reply["log"]
        Path(job.log).parent.mkdir(parents=True, exist_ok=True)
        atomic.write_text(job.log, f"(rendered on Dask worker {reply['worker']})\n{log}\n")
        outputs = reply.get("outputs", {})
        for name, data in outputs.items():
            if _sha256(data) != reply["sha256"][name]:
                return RenderResult(job, False, reply["seconds"],
                                    f"{name} from Dask worker {reply['worker']} does not match "
                                    "its hash (damaged in transit); run again")
            atomic.write_bytes(Path(job.output).parent / name, data)
        ok = (reply["returncode"] == 0 and "POV-Ray finished" in log
              and "Render failed" not in log and Path(job.output).exists())
        message = "" if ok else (f"on Dask worker {reply['worker']}: "
                                 + explain_failure(log, reply["returncode"]))
        return RenderResult(job, ok, reply["seconds"], message, worker=reply["worker"])

    def run(self, jobs: Sequence[RenderJob], progress: ProgressFn | None = None
            ) -> Iterator[RenderResult]:
        from distributed import as_completed

        futures = {}
        tries: dict[str, int] = {}
        for job in jobs:
            futures[self._submit(job)] = job
        pending = as_completed(list(futures), loop=self.client.loop)
        try:
            for future in pending:
                job = futures.pop(future)
                try:
                    reply = future.result()
                except Exception as exc:  # e.g. its files were lost with a dead worker
                    tries[job.key] = tries.get(job.key, 0) + 1
                    if tries[job.key] <= RESUBMIT:
                        self._blobs.clear()  # scatter the files again
                        retry = self._submit(job)
                        futures[retry] = job
                        pending.add(retry)
                        continue
                    yield RenderResult(job, False, 0.0, f"the Dask task failed {tries[job.key]}"
                                       f" times, last: {exc!r}")
                    continue
                result = self._result(job, reply)
                if result.ok and progress:
                    progress(job, 1.0, f"done on {reply['worker']}")
                yield result
        except BaseException:
            self.client.cancel(list(futures))
            raise

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.client.close()


def _work_dir(job: RenderJob) -> str:
    """Where the job runs relative to the bake directory (``sdl``, or a layer's folder under
    it): the folder that holds ``images/`` is the task folder's root on the worker."""
    rel = Path(os.path.relpath(Path(job.cwd).absolute(), Path(job.output).absolute().parent.parent))
    if not rel.parts or rel.parts[0] == "..":
        raise PovskyError(f"internal: {job.cwd} is not inside the bake directory of {job.output}")
    return rel.as_posix()


#: seconds a scheduler has to accept a connection and greet it (a LAN or WAN answers in far
#: less; an address where nothing answers, e.g. a firewalled host, fails this soon)
CONNECT_TIMEOUT = 5.0


def _reachable(address: str, timeout: float = CONNECT_TIMEOUT) -> None:
    """Fail in one line within ``timeout`` s (not after Dask's retries, or never: a listener
    that does not speak Dask's protocol keeps a Dask client waiting for ever) unless a Dask
    scheduler answers at ``address``: it accepts the connection and greets first."""
    m = re.fullmatch(r"(?:tcp://)?\[?([^\]/]+?)\]?:(\d+)/?", address.strip())
    if m is None:
        raise PovskyError(f"--scheduler {address!r}: expected tcp://HOST:PORT, e.g. "
                          "tcp://127.0.0.1:8786")
    hint = "start one with `dask scheduler` (README), or check the address"
    try:
        with socket.create_connection((m.group(1), int(m.group(2))), timeout=timeout) as conn:
            conn.settimeout(timeout)
            greeting = conn.recv(1)
    except TimeoutError:
        raise PovskyError(f"--scheduler {address}: no Dask scheduler answered within "
                          f"{timeout:g} s; {hint}") from None
    except OSError as exc:
        raise PovskyError(f"--scheduler {address}: cannot reach the Dask scheduler "
                          f"({exc.strerror or exc}); {hint}") from None
    if not greeting:
        raise PovskyError(f"--scheduler {address}: something there closed the connection "
                          f"without a word: not a Dask scheduler; {hint}")


def _task_key(job: RenderJob) -> str:
    return f"povsky-{job.key}-{os.getpid()}-{time.monotonic_ns()}"

