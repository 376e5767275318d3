"""Real POV-Ray scenes as they are: bake each one tiny and check that the sky reaches it.

    .venv/bin/python scripts/corpus.py --out out/corpus [--only GLOB] [--jobs N]
        [--timeout S] [--bake-timeout S] [--keep] [--povsky-source DIR] [--list]

The corpus is POV-Ray's own shipped examples (Debian's ``povray-examples``:
/usr/share/doc/povray/examples/{templates,textures,objects,interior,portfolio,camera,lights})
and the project's test scenes (tests/scenes, without tests/scenes/fail).  Each scene, in a
copy of its folder (the examples folder stays untouched):

1. plain POV-Ray renders it at 16x12 (``-D -F Work_Threads=1``, --timeout, default 60 s).  A
   scene it cannot render is listed as "POV-Ray itself fails: <first error line>", one it
   cannot render in time as "too slow for the corpus"; neither is counted.
2. povsky bakes it (order 1, draft, 16x12, one povray at a time) and composes two opposite
   clear-sky suns (az 90 / az 270, el 30, b = 1, no sun pass, no exact-sky layer, lamps off,
   so only the sky's basis images count) with :func:`povsky.compose.outputs.still`.
   Results:

   * ``baked, responds`` (pass): the two stills differ (relative RMS difference > 1e-3);
   * ``baked, does not respond`` (FAIL): the basis ignores the sky - a silently wrong bake
     (``..., warned`` when povsky's analysis warned at a file:line about what hides the
     sky: a sky dome, fog, media);
   * ``refused: <message>``: a :class:`PovskyError` naming a construct; a pass when the
     message names the user's file:line, else a FAIL;
   * ``error: <message>`` (FAIL): a povray run of povsky's copy failed, any other exception,
     or the bake ran longer than --bake-timeout (default 600 s).

Every scene runs in its own worker process (this script with ``--worker``), ``--jobs`` at a
time (default 2), so a bake that hangs can be stopped.  Output: ``OUT/corpus.json``,
``OUT/corpus.md`` and, for a run of the whole corpus, ``docs/corpus.md``.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime as dt
import fnmatch
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from collections import Counter, defaultdict
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = Path("/usr/share/doc/povray/examples")
EXAMPLE_FOLDERS = ("templates", "textures", "objects", "interior", "portfolio", "camera",
                   "lights")
PROJECT = REPO / "tests" / "scenes"
#: project scenes that need a library path (as tests/bake/test_corpus_bake.py bakes them)
PROJECT_LIBRARY = {"ext/scene.pov": ("lib",)}
DOC = REPO / "docs" / "corpus.md"
INSTALL_HINT = ("POV-Ray's example scenes are missing ({}): install them with "
                "`sudo apt-get install povray-examples`")

SIZE = (16, 12)
SUNS = ((90.0, 30.0), (270.0, 30.0))  # compass azimuth, elevation (degrees)
RESPONSE_THRESHOLD = 1e-3
DEFAULT_TIMEOUT = 60.0
DEFAULT_BAKE_TIMEOUT = 600.0

#: result kinds: (label, counted, passed)
KINDS = {
    "responds": ("baked, responds", True, True),
    "silent": ("baked, does not respond", True, False),
    "warned": ("baked, does not respond, warned", True, False),
    "refused": ("refused", True, True),
    "refused-unclear": ("refused, no file:line", True, False),
    "error": ("error", True, False),
    "timeout": ("error: bake too slow", True, False),
    "povray-fails": ("POV-Ray itself fails", False, False),
    "too-slow": ("too slow for the corpus", False, False),
}

_FILE_LINE = re.compile(r"[\w.+-]+\.\w+:\d+")
#: a real POV-Ray error ("Possible Parse Error" is a warning)
_POV_ERROR = re.compile(r"(?<!Possible )(?<!Possible)\b(Parse|Render|Fatal|I/O|Shutdown) Error\b"
                        r"|^Error\b")
#: warnings that may explain why the sky does not reach a scene (most telling first)
_SKY_WARNINGS = ("hide povsky's sky", "sky dome", "see the sky", "sees the sky", "fog",
                 "media")


# -- the scene list ------------------------------------------------------------------------
@dataclass(frozen=True)
class Scene:
    """One corpus scene: ``name`` (examples/... or tests/scenes/...), its file, the folder
    copied for it (``root``) and library folders (relative to ``root``)."""

    name: str
    path: Path
    root: Path
    library: tuple[str, ...] = ()

    @property
    def folder(self) -> str:
        return self.name.rsplit("/", 1)[0]

    @property
    def rel(self) -> Path:
        return self.path.relative_to(self.root)


def example_scenes(examples: Path = EXAMPLES) -> list[Scene]:
    """POV-Ray's shipped example scenes (each copied with its own folder)."""
    scenes = []
    for folder in EXAMPLE_FOLDERS:
        for path in sorted((examples / folder).rglob("*.pov")):
            name = "examples/" + path.relative_to(examples).as_posix()
            scenes.append(Scene(name, path, path.parent))
    return scenes


def project_scenes(corpus: Path = PROJECT) -> list[Scene]:
    """tests/scenes as tests/bake/test_corpus_bake.py bakes them (the tree is copied whole:
    some scenes include ``../shared``, ``ext`` needs ``lib`` as a library path)."""
    paths = sorted(p for p in corpus.rglob("*.pov")
                   if "fail" not in p.relative_to(corpus).parts
                   and p.parent.name not in ("lib", "shared")
                   and not p.name.startswith("_") and p.parent != corpus)
    return [Scene("tests/scenes/" + p.relative_to(corpus).as_posix(), p, corpus,
                  PROJECT_LIBRARY.get(p.relative_to(corpus).as_posix(), ()))
            for p in paths]


def all_scenes(examples: Path = EXAMPLES) -> list[Scene]:
    """Every corpus scene; a missing examples folder is an error (install povray-examples)."""
    if not examples.is_dir():
        raise SystemExit(INSTALL_HINT.format(examples))
    return example_scenes(examples) + project_scenes()


def select(scenes: Iterable[Scene], patterns: Sequence[str] | None) -> list[Scene]:
    """The scenes whose name matches any glob of ``patterns`` (all when there are none);
    a pattern without a ``/`` also matches the file name alone."""
    if not patterns:
        return list(scenes)
    return [s for s in scenes
            if any(fnmatch.fnmatch(s.name, p) or fnmatch.fnmatch(s.name, f"*/{p}")
                   for p in patterns)]


# -- one scene (in a worker process) -------------------------------------------------------
def first_error_line(log: str) -> str:
    """The first line of a POV-Ray log that reports an error (else its last line)."""
    lines = [ln.strip() for ln in log.splitlines() if ln.strip()]
    for i, line in enumerate(lines):
        if _POV_ERROR.search(line):
            if re.search(r"Error:?$", line) and i + 1 < len(lines):  # the text is on the next
                return f"{line} {lines[i + 1]}"
            return line
    return lines[-1] if lines else "no output"


def plain_failed(returncode: int, log: str) -> bool:
    """Whether a plain POV-Ray run failed (its warnings, even "Possible Parse Error", not)."""
    return (returncode != 0 or "POV-Ray finished" not in log or "Render failed" in log
            or any(_POV_ERROR.search(line.strip()) for line in log.splitlines()))


def plain_render(scene: Scene, work: Path, timeout: float) -> tuple[str | None, str, float]:
    """Render the scene's copy with plain POV-Ray: (kind or None when it rendered, reason,
    seconds)."""
    cmd = ["povray", f"+I{scene.path.name}", f"+W{SIZE[0]}", f"+H{SIZE[1]}", "-D", "-F",
           f"+O{work / 'x.png'}", "Work_Threads=1",
           *(f"+L{work / 'scene' / lib}" for lib in scene.library)]
    start = time.perf_counter()
    # in the worker's process group: stopping the worker stops it too
    proc = subprocess.Popen(cmd, cwd=work / "scene" / scene.rel.parent,
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        return "too-slow", f"plain POV-Ray needs more than {timeout:g} s at 16x12", timeout
    seconds = time.perf_counter() - start
    log = out.decode("utf-8", "replace")
    if plain_failed(proc.returncode, log):
        return "povray-fails", first_error_line(log), seconds
    return None, "", seconds


def _kill_group(proc: subprocess.Popen) -> None:
    """Stop a child started in its own session (SIGTERM, then SIGKILL) and reap it."""
    for signum, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, None)):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signum)
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def classify_povsky_error(message: str) -> str:
    """``refused`` (names the user's file:line), ``refused-unclear`` or ``error`` (a povray
    run of povsky's copy failed: not a refusal of a construct)."""
    names_construct = bool(re.match(r"\S+\.\w+:\d+: ", message))  # "FILE:LINE: what" first
    if ("povsky bug" in message or message.startswith("rendering ")
            or "does not parse in POV-Ray itself" in message or "POV-Ray wrote" in message
            or ("non-finite" in message and not names_construct)):
        return "error"
    return "refused" if _FILE_LINE.search(message) else "refused-unclear"


def traceback_summary(exc: BaseException) -> str:
    """``Type: message (at file:line in function)``, the innermost frame in povsky if any."""
    frames = traceback.extract_tb(exc.__traceback__)
    ours = [f for f in frames if "/povsky/" in f.filename] or frames
    where = ""
    if ours:
        f = ours[-1]
        name = f.filename.split("/povsky/", 1)[-1] if "/povsky/" in f.filename else f.filename
        where = f" (at povsky/{name}:{f.lineno} in {f.name})" if "/povsky/" in f.filename \
            else f" (at {name}:{f.lineno} in {f.name})"
    text = " ".join(str(exc).split()) or "-"
    return f"{type(exc).__name__}: {text}{where}"


def relative_rms(a, b) -> float:
    """RMS of a - b over the RMS of their mean (0 when both are black)."""
    import numpy as np

    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        return float("nan")
    scale = float(np.sqrt(np.mean(((a + b) / 2) ** 2)))
    return float(np.sqrt(np.mean((a - b) ** 2)) / scale) if scale > 0 else 0.0


def bake_and_compare(scene_file: Path, library: Sequence[Path], work: Path) -> dict:
    """Bake ``scene_file`` tiny and compose the two suns: the result's fields."""
    from povsky.bake.bakedir import load_bake
    from povsky.bake.context import BakeOptions
    from povsky.bake.execute import bake
    from povsky.compose.outputs import still
    from povsky.daylight.frames import compass_to_math
    from povsky.errors import PovskyError
    from povsky.images import read_exr
    from povsky.pov.quality import get_quality

    options = BakeOptions(size=SIZE, quality=get_quality("draft"), order=1, out=work / "bake",
                          quiet=True, jobs=1, library_paths=tuple(library))
    start = time.perf_counter()
    try:
        result = bake(scene_file, options)
    except PovskyError as exc:
        message = str(exc)
        return {"kind": classify_povsky_error(message), "message": message,
                "bake_seconds": time.perf_counter() - start}
    except Exception as exc:  # noqa: BLE001 - every other failure is the finding
        return {"kind": "error", "message": traceback_summary(exc),
                "bake_seconds": time.perf_counter() - start}
    fields: dict = {"bake_seconds": time.perf_counter() - start,
                    "images": [im["kind"] for im in result.manifest["images"]],
                    "warnings": analysis_warnings(scene_file, library)}
    start = time.perf_counter()
    try:
        baked = load_bake(result.directory)
        fields.update(basis_peaks(baked))
        images = []
        for k, (az, el) in enumerate(SUNS):
            path = work / f"sun{k}.exr"
            still(baked, compass_to_math(az, el), 1.0, out_path=path, with_sun=False,
                  exact_sky=False, lamps_gain=0.0)
            images.append(read_exr(path))
    except Exception as exc:  # noqa: BLE001
        fields.update(kind="error", message="composing: " + traceback_summary(exc))
        return fields
    finally:
        fields["compose_seconds"] = time.perf_counter() - start
    diff = relative_rms(*images)
    fields["difference"] = diff
    if diff > RESPONSE_THRESHOLD:
        fields.update(kind="responds", message="")
    elif diff != diff:  # NaN
        fields.update(kind="error", message="the stills hold non-finite pixels")
    else:
        if fields["sky_peak"] == 0:
            what = "every sky image of the basis is black"
        else:
            what = (f"the stills for suns at az {SUNS[0][0]:g} and az {SUNS[1][0]:g} differ "
                    f"by a relative RMS of {diff:.2g} <= {RESPONSE_THRESHOLD:g}")
        warned = sorted((w for w in fields["warnings"] if _FILE_LINE.search(w)
                         and any(m in w for m in _SKY_WARNINGS)),
                        key=lambda w: next(k for k, m in enumerate(_SKY_WARNINGS) if m in w))
        fields.update(kind="warned" if warned else "silent", message=(
            f"{what}: the sky does not reach the scene; "
            + (f"povsky warned: {warned[0]}" if warned else "povsky gave no warning")))
    return fields


def analysis_warnings(scene_file: Path, library: Sequence[Path]) -> list[str]:
    """What povsky's analysis of the scene warns about (as `povsky inspect` lists it)."""
    from povsky.pov.scene import analyze

    try:
        return [" ".join(str(w).split()) for w in analyze(scene_file, tuple(library)).warnings]
    except Exception as exc:  # noqa: BLE001 - the bake itself went through
        return [f"(the analysis failed again: {traceback_summary(exc)})"]


def basis_peaks(baked) -> dict:
    """The largest pixel of the sky images (sky and overcast) and of the lamps image."""
    import numpy as np

    basis = baked.load_basis()
    kinds = np.array(baked.kinds)
    peak = lambda rows: float(np.abs(rows).max()) if rows.size else 0.0  # noqa: E731
    return {"sky_peak": peak(basis[np.isin(kinds, ("sky", "overcast"))]),
            "lamps_peak": peak(basis[kinds == "lamps"])}


def check_scene(scene: Scene, work: Path, timeout: float = DEFAULT_TIMEOUT,
                status: Path | None = None) -> dict:
    """Run one scene in ``work`` (an empty folder): plain POV-Ray, then povsky.  ``status``,
    if given, gets the record after the plain render (read when the worker is killed)."""
    start = time.perf_counter()
    shutil.copytree(scene.root, work / "scene", symlinks=True)
    record: dict = {"scene": scene.name, "folder": scene.folder}
    kind, reason, plain = plain_render(scene, work, timeout)
    record["plain_seconds"] = round(plain, 3)
    if kind is not None:
        record.update(kind=kind, message=reason, seconds=round(time.perf_counter() - start, 3))
        return record
    if status is not None:
        status.write_text(json.dumps(record))
    copy = work / "scene"
    fields = bake_and_compare(copy / scene.rel, [copy / lib for lib in scene.library], work)
    fields["message"] = user_paths(fields.get("message", ""), copy, scene.root, work)
    for key in ("bake_seconds", "compose_seconds"):
        if key in fields:
            fields[key] = round(fields[key], 3)
    record.update(fields)
    record["seconds"] = round(time.perf_counter() - start, 3)
    return record


def user_paths(text: str, copy: Path, root: Path, work: Path) -> str:
    """Messages name the copy: name the original folder (and the work folder as WORK)."""
    for c in {str(copy), str(copy.resolve())}:
        text = text.replace(c, str(root))
    for w in {str(work), str(work.resolve())}:
        text = text.replace(w, "WORK")
    return text


# -- the corpus (worker processes, --jobs at a time) ---------------------------------------
class _Workers:
    """The running worker processes, so that an interrupted run stops every one."""

    def __init__(self) -> None:
        self.procs: set[subprocess.Popen] = set()
        self.lock = threading.Lock()
        self.stopping = threading.Event()

    def start(self, cmd: list[str], env: dict) -> subprocess.Popen | None:
        with self.lock:
            if self.stopping.is_set():
                return None
            proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                    stderr=subprocess.PIPE, start_new_session=True, env=env)
            self.procs.add(proc)
            return proc

    def done(self, proc: subprocess.Popen) -> None:
        with self.lock:
            self.procs.discard(proc)

    def stop_all(self) -> None:
        with self.lock:
            self.stopping.set()
            procs = list(self.procs)
        for proc in procs:
            _kill_group(proc)


_WORKERS = _Workers()


def worker_env(source: Path | None = None) -> dict:
    """The workers' environment: one BLAS thread; ``source``: import povsky from there."""
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    if source is not None:
        env["PYTHONPATH"] = os.pathsep.join(
            [str(Path(source).resolve()), *filter(None, [os.environ.get("PYTHONPATH")])])
    return env


def run_isolated(scene: Scene, timeout: float = DEFAULT_TIMEOUT,
                 bake_timeout: float = DEFAULT_BAKE_TIMEOUT, keep: Path | None = None,
                 source: Path | None = None) -> dict:
    """:func:`check_scene` in a worker process that is stopped after ``timeout`` +
    ``bake_timeout`` seconds; ``keep``: where to leave the work folder of a FAIL;
    ``source``: a folder holding the povsky package (and templates/) to test instead."""
    work = Path(tempfile.mkdtemp(prefix="povsky-corpus-"))
    status, result = work / "status.json", work / "result.json"
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", scene.name,
           "--work", str(work / "w"), "--timeout", str(timeout), "--status", str(status),
           "--result", str(result)]
    start = time.perf_counter()
    proc = _WORKERS.start(cmd, worker_env(source))
    if proc is None:
        shutil.rmtree(work, ignore_errors=True)
        return {"scene": scene.name, "folder": scene.folder, "kind": "error",
                "message": "not run (the corpus run was stopped)", "seconds": 0.0}
    timed_out = False
    try:
        _, err = proc.communicate(timeout=timeout + bake_timeout + 30)
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        timed_out, err = True, b""
    finally:
        _WORKERS.done(proc)
    try:
        record = json.loads(result.read_text())
    except (OSError, ValueError):
        try:
            record = json.loads(status.read_text())
        except (OSError, ValueError):
            record = {"scene": scene.name, "folder": scene.folder}
        seconds = time.perf_counter() - start
        if timed_out and "plain_seconds" in record:
            record.update(kind="timeout", message=f"the bake took longer than {bake_timeout:g} s")
        elif proc.returncode is not None and proc.returncode < 0:
            why = f"the worker died ({signal.Signals(-proc.returncode).name})"
            record.update(kind="error", message=why)
        else:
            tail = err.decode("utf-8", "replace").strip().splitlines()[-1:] or ["no output"]
            record.update(kind="error", message=f"the worker failed (exit {proc.returncode}): "
                                                f"{tail[0]}")
        record["seconds"] = round(seconds, 3)
    if keep is not None and not KINDS[record["kind"]][2] and KINDS[record["kind"]][1]:
        target = keep / scene.name.replace("/", "__")
        shutil.rmtree(target, ignore_errors=True)
        shutil.move(str(work), target)
        record["work"] = str(target)
    else:
        shutil.rmtree(work, ignore_errors=True)
    return record


def run_corpus(scenes: Sequence[Scene], jobs: int = 2, timeout: float = DEFAULT_TIMEOUT,
               bake_timeout: float = DEFAULT_BAKE_TIMEOUT, keep: Path | None = None,
               progress: Callable[[int, int, dict], None] | None = None,
               source: Path | None = None) -> list[dict]:
    """Every scene through :func:`run_isolated`, ``jobs`` at a time; records in scene order.
    An interrupt (KeyboardInterrupt, SIGTERM in :func:`main`) stops every running worker."""
    records: dict[str, dict] = {}
    pool = ThreadPoolExecutor(max_workers=max(1, jobs))
    try:
        futures = {pool.submit(run_isolated, s, timeout, bake_timeout, keep, source): s
                   for s in scenes}
        for done, future in enumerate(as_completed(futures), 1):
            record = future.result()
            records[futures[future].name] = record
            if progress:
                progress(done, len(scenes), record)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        _WORKERS.stop_all()
        raise
    finally:
        pool.shutdown(wait=True)
    return [records[s.name] for s in scenes]


def passed(record: dict) -> bool:
    return KINDS[record["kind"]][2]


def counted(record: dict) -> bool:
    return KINDS[record["kind"]][1]


def result_text(record: dict) -> str:
    label = KINDS[record["kind"]][0]
    return label + (" (FAIL)" if counted(record) and not passed(record) else "")


def short_reason(record: dict, width: int = 220) -> str:
    """The record's message on one line, cut to ``width``."""
    text = " ".join(record.get("message", "").split())
    text = re.sub(r"\s*full POV-Ray log: \S+", "", text)
    return text if len(text) <= width else text[: width - 3] + "..."


def cause(record: dict) -> str:
    """A FAIL's message with paths, numbers and names abstracted (to group FAILs)."""
    text = short_reason(record, 10_000)
    text = re.sub(r"(/[\w.+-]+)+/?", "PATH", text)
    text = re.sub(r"'[^']*\.(pov|inc)'", "'FILE'", text)
    text = re.sub(r"[\w.+-]+\.(pov|inc|mcr|ini)\b", "FILE", text)
    text = re.sub(r"\d+(\.\d+)?(e-?\d+)?", "N", text)
    return text[:200]


# -- reports -------------------------------------------------------------------------------
def machine() -> str:
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return f"{line.split(':', 1)[1].strip()} ({os.cpu_count()} cores)"
    return f"unknown CPU ({os.cpu_count()} cores)"


def povray_version() -> str:
    try:
        out = subprocess.run(["povray", "--version"], capture_output=True, text=True,
                             timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    text = out.stdout + out.stderr
    m = re.search(r"POV-Ray\s+(\d[\w.+~-]*)", text)
    return m.group(1) if m else "unknown"


@dataclass
class Summary:
    records: list[dict]
    counts: Counter = field(init=False)

    def __post_init__(self):
        self.counts = Counter(r["kind"] for r in self.records)

    @property
    def counted(self) -> list[dict]:
        return [r for r in self.records if counted(r)]

    @property
    def failures(self) -> list[dict]:
        return [r for r in self.counted if not passed(r)]

    def rate(self, kinds: Iterable[str]) -> float:
        n = len(self.counted)
        return 100.0 * sum(self.counts[k] for k in kinds) / n if n else 0.0

    def line(self) -> str:
        n = len(self.counted)
        ok = self.rate(("responds", "refused"))
        baked = self.rate(("responds", "silent", "warned"))
        return (f"{n - len(self.failures)}/{n} pass ({ok:.1f} %) of the {n} scenes plain "
                f"POV-Ray renders; baked: {baked:.1f} % ({self.counts['responds']} respond, "
                f"{self.counts['silent'] + self.counts['warned']} do not, "
                f"{self.counts['warned']} of them warned about); refused "
                f"with file:line: {self.counts['refused']}; FAIL: {len(self.failures)}. "
                f"Not counted: {self.counts['povray-fails']} POV-Ray itself fails, "
                f"{self.counts['too-slow']} too slow.")


def markdown(records: Sequence[dict], meta: dict) -> str:
    s = Summary(list(records))
    lines = [
        "# Corpus: real POV-Ray scenes as they are",
        "",
        "Generated by `scripts/corpus.py` (`make corpus`); do not edit by hand.  Each scene is "
        "rendered with plain POV-Ray at 16x12 in a copy of its folder, then baked by povsky "
        "(order 1, draft, 16x12) and composed for two opposite clear-sky suns (az 90 and "
        "az 270, el 30, no sun pass, lamps off): the bake passes when the two stills differ "
        "(relative "
        f"RMS > {RESPONSE_THRESHOLD:g}, the sky reaches the scene) or when povsky refuses "
        "the scene naming the file:line of the construct.  Scenes plain POV-Ray cannot render "
        f"(or not within {meta['timeout']:g} s) are listed but not counted.  Goal: 100 % pass, "
        ">= 95 % baked.",
        "",
        f"**Summary:** {s.line()}",
        "",
        f"Machine: {meta['machine']}; POV-Ray {meta['povray']}; povsky {meta['povsky']}; "
        f"{meta['jobs']} scenes at a "
        f"time, single-threaded povray; {meta['date']}; {meta['seconds']:.0f} s in all.",
        "",
    ]
    if s.failures:
        lines += ["## FAIL, by cause", ""]
        groups: dict[str, list[str]] = defaultdict(list)
        for r in s.failures:
            groups[f"{KINDS[r['kind']][0]}: {cause(r)}"].append(r["scene"])
        for text, names in sorted(groups.items(), key=lambda kv: (-len(kv[1]), kv[0])):
            lines.append(f"* {len(names)} x {_md(text)}: " + ", ".join(f"`{n}`" for n in names))
        lines.append("")
    lines += ["## Scenes", "", "| scene | result | seconds | reason |", "|---|---|---:|---|"]
    for r in sorted(records, key=lambda r: (r["folder"], r["scene"])):
        lines.append(f"| `{r['scene']}` | {result_text(r)} | {r.get('seconds', 0):.1f} | "
                     f"{_md(short_reason(r))} |")
    return "\n".join(lines) + "\n"


def _md(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


# -- command line --------------------------------------------------------------------------
def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", action="append", metavar="GLOB",
                    help="scenes whose name (examples/FOLDER/..., tests/scenes/...) or file "
                         "name matches GLOB; repeatable")
    ap.add_argument("--jobs", type=int, default=2, help="scenes at a time (default 2)")
    ap.add_argument("--out", type=Path, default=REPO / "out" / "corpus",
                    help="folder for corpus.json and corpus.md (default out/corpus)")
    ap.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT,
                    help="seconds plain POV-Ray may take for one scene (default 60)")
    ap.add_argument("--bake-timeout", type=float, default=DEFAULT_BAKE_TIMEOUT,
                    help="seconds povsky may take for one scene (default 600)")
    ap.add_argument("--keep", action="store_true",
                    help="keep the work folders of FAIL scenes in OUT/work")
    ap.add_argument("--doc", type=Path, default=None,
                    help="also write the table here (default: docs/corpus.md for a run of "
                         "the whole corpus, none with --only)")
    ap.add_argument("--povsky-source", type=Path, default=None, metavar="DIR",
                    help="test the povsky package in DIR (e.g. `git archive HEAD povsky "
                         "templates` unpacked there) instead of the installed one")
    ap.add_argument("--list", action="store_true", help="print the scene list and exit")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--work", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--status", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--result", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.jobs < 1 or args.timeout <= 0 or args.bake_timeout <= 0:
        ap.error("--jobs, --timeout and --bake-timeout must be positive")
    return args


def worker(args: argparse.Namespace) -> int:
    scene = {s.name: s for s in all_scenes()}[args.worker]
    args.work.mkdir(parents=True)
    record = check_scene(scene, args.work, args.timeout, args.status)
    tmp = args.result.with_suffix(".tmp")
    tmp.write_text(json.dumps(record))
    tmp.replace(args.result)
    return 0


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def povsky_source(source: Path | None) -> str:
    """Which povsky the workers ran: the repository's commit (and whether povsky/ or
    templates/ had uncommitted changes), or the --povsky-source folder."""
    try:
        commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True, timeout=30).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--",
                                "povsky", "templates"], capture_output=True, text=True,
                               timeout=30).stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    here = (commit or "unknown") + (" + uncommitted changes to povsky/templates" if dirty
                                    else "")
    return here if source is None else f"from {source} (--povsky-source; repository at {here})"


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    if args.worker:
        return worker(args)
    scenes = select(all_scenes(), args.only)
    if args.list:
        for s in scenes:
            print(s.name)
        return 0
    if not scenes:
        print(f"corpus: no scene matches {args.only}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    keep = args.out / "work" if args.keep else None
    start = time.perf_counter()
    source = povsky_source(args.povsky_source)  # before the run: the repository may move on

    def progress(done: int, total: int, r: dict) -> None:
        print(f"[{done:3d}/{total}] {r.get('seconds', 0):6.1f} s  {r['scene']}: "
              f"{result_text(r)} {short_reason(r, 160)}", flush=True)

    signal.signal(signal.SIGTERM, _interrupt)
    try:
        records = run_corpus(scenes, args.jobs, args.timeout, args.bake_timeout, keep,
                             progress, args.povsky_source)
    except KeyboardInterrupt:
        print("corpus: stopped; nothing written", file=sys.stderr)
        return 130
    meta = {"machine": machine(), "povray": povray_version(), "jobs": args.jobs,
            "povsky": source,
            "timeout": args.timeout, "bake_timeout": args.bake_timeout,
            "date": dt.datetime.now().astimezone().isoformat(timespec="seconds"),
            "seconds": time.perf_counter() - start, "only": args.only}
    summary = Summary(records)
    data = {"meta": meta, "summary": summary.line(), "records": records}
    (args.out / "corpus.json").write_text(json.dumps(data, indent=1) + "\n")
    text = markdown(records, meta)
    (args.out / "corpus.md").write_text(text)
    doc = args.doc if args.doc is not None else (None if args.only else DOC)
    if doc is not None:
        doc.parent.mkdir(parents=True, exist_ok=True)
        doc.write_text(text)
    print(summary.line())
    print(f"corpus: {args.out / 'corpus.json'}, {args.out / 'corpus.md'}"
          + (f", {doc}" if doc is not None else ""))
    return 1 if summary.failures else 0


if __name__ == "__main__":
    sys.exit(main())
