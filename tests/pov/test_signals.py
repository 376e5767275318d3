"""Stopping povsky with signals, and povray dying of one: clean stops, no orphans, words.

SIGTERM and SIGHUP stop a bake as Ctrl-C does (children stopped, finished images kept, exit
128 + the signal); SIGKILL of povsky takes its povray children with it (PR_SET_PDEATHSIG); a
povray killed by a signal is reported by the signal's name and meaning and its log's end.
"""

from __future__ import annotations

import json
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from records import finished_records
from synthetic import OPEN_SCENE

from povsky import signals
from povsky.pov.runner import LocalRunner, RenderJob, explain_failure

REPO = Path(__file__).resolve().parents[2]
needs_linux = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


# -- processes, from /proc -----------------------------------------------------------------

def _stat(pid: int) -> dict | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    comm = text[text.index("(") + 1: text.rindex(")")]
    fields = text[text.rindex(")") + 2:].split()
    return {"pid": pid, "comm": comm, "state": fields[0], "ppid": int(fields[1]),
            "session": int(fields[3]), "start": int(fields[19])}


def _all_stats() -> list[dict]:
    stats = (_stat(int(p.name)) for p in Path("/proc").iterdir() if p.name.isdigit())
    return [s for s in stats if s is not None]


def _children(pid: int) -> list[dict]:
    return [s for s in _all_stats() if s["ppid"] == pid]


def _alive(child: dict) -> bool:
    """The process (the same one: same start time) exists and is not a zombie."""
    now = _stat(child["pid"])
    return now is not None and now["start"] == child["start"] and now["state"] not in "ZX"


def _survivors(children: list[dict], out: Path) -> list[dict]:
    """Recorded children still running, anything running in their sessions (each povray
    leads its own), and any process whose working directory is inside the bake ``out``."""
    sessions = {c["pid"] for c in children}
    left = [c for c in children if _alive(c)]
    for s in _all_stats():
        if s["state"] in "ZX" or s["pid"] in {c["pid"] for c in left}:
            continue
        try:
            cwd = Path(os.readlink(f"/proc/{s['pid']}/cwd"))
        except OSError:
            cwd = None
        if s["session"] in sessions or (cwd is not None and cwd.is_relative_to(out)):
            left.append(s)
    return left


def _kill_all(children: list[dict]) -> None:
    for c in children:
        if _alive(c):
            os.kill(c["pid"], signal.SIGKILL)


# -- bakes ---------------------------------------------------------------------------------

def _bake_cmd(scene: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "povsky.cli", "bake", str(scene), "--size", "16x12",
            "--jobs", "1", "--out", str(out), "--quiet"]


def _records(out: Path) -> dict[str, str]:
    """key -> pixel_sha256 of every finished image of a bake directory."""
    found = {}
    for f in finished_records(out):
        record = json.loads(f.read_text())
        found[record["key"]] = record["pixel_sha256"]
    return found


@pytest.fixture(scope="module")
def scene(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("scene") / "open.pov"
    path.write_text(OPEN_SCENE)
    return path


@pytest.fixture(scope="module")
def clean_bake(scene, tmp_path_factory) -> tuple[dict, dict[str, str]]:
    """An uninterrupted bake of ``scene``: its manifest and its images' pixel hashes."""
    out = tmp_path_factory.mktemp("clean") / "bake"
    done = subprocess.run(_bake_cmd(scene, out), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return json.loads((out / "manifest.json").read_text()), _records(out)


def _start_and_wait_for_a_child(cmd: list[str], out: Path, min_records: int = 1,
                                comm: str = "povray", env: dict | None = None
                                ) -> tuple[subprocess.Popen, list[dict]]:
    """Start a bake; return once it has finished ``min_records`` images and runs povray."""
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env=env)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        children = [c for c in _children(proc.pid) if c["comm"] == comm]
        if children and len(finished_records(out)) >= min_records:
            return proc, children
        time.sleep(0.01)
    proc.kill()
    _, err = proc.communicate()
    pytest.fail(f"the bake ended (status {proc.returncode}) before it could be stopped: {err}")


@pytest.mark.povray
@needs_linux
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_stop_signal_stops_children_keeps_images_and_resumes(scene, clean_bake, tmp_path, sig):
    out = tmp_path / "bake"
    cmd = _bake_cmd(scene, out)
    proc, children = _start_and_wait_for_a_child(cmd, out)
    try:
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
        left = _survivors(children, out)
    finally:
        _kill_all(children)
    assert proc.returncode == 128 + sig, err
    kept = _records(out)
    assert err.strip().splitlines()[-1] == (
        f"povsky: stopped by {sig.name}; {len(kept)} finished image{'s' * (len(kept) != 1)} "
        "kept, re-run the same command to resume"), err
    assert "Traceback" not in err
    assert left == [], f"povray children left running after {sig.name}: {left}"
    assert not (out / "manifest.json").exists()
    assert not list(out.glob("images/*.partial*"))
    assert len(kept) >= 1

    resumed = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    reused = re.search(r"(\d+) reused", resumed.stderr)  # + the sky probe, when kept
    assert reused and len(kept) <= int(reused.group(1)) <= len(kept) + 1, resumed.stderr
    manifest, hashes = clean_bake
    assert _records(out) == hashes  # every image, the kept ones too, as a clean bake's
    resumed_manifest = json.loads((out / "manifest.json").read_text())
    assert ([im["pixel_sha256"] for im in resumed_manifest["images"]]
            == [im["pixel_sha256"] for im in manifest["images"]])


@pytest.mark.povray
@needs_linux
@pytest.mark.parametrize("silent", [False, True], ids=["povray", "silent-render"])
def test_sigkill_of_povsky_takes_its_povray_children(scene, tmp_path, silent):
    """A killed povsky's children die with it.  A real povray would also die of SIGPIPE at
    its next progress line to the closed pipe; a render that prints nothing (here ``sleep``
    in povray's place, execed as povray would be) is ended by the death signal alone."""
    out = tmp_path / "bake"
    env = None
    if silent:
        wrapper = tmp_path / "povray-silent-renders"
        wrapper.write_text('#!/bin/sh\ncase "$#:$1" in\n  1:*.ini) exec sleep 30;;\nesac\n'
                           f'exec {shutil.which("povray")} "$@"\n')
        wrapper.chmod(0o755)
        env = {**os.environ, "POVSKY_POVRAY": str(wrapper)}
    proc, children = _start_and_wait_for_a_child(_bake_cmd(scene, out), out, min_records=0,
                                                 comm="sleep" if silent else "povray",
                                                 env=env)
    try:
        os.kill(proc.pid, signal.SIGKILL)  # povsky only: nothing of it runs, no clean-up
        proc.communicate(timeout=30)
        deadline = time.time() + 2
        while time.time() < deadline and any(_alive(c) for c in children):
            time.sleep(0.02)
        left = [c for c in children if _alive(c)]
    finally:
        _kill_all(children)
    assert proc.returncode == -signal.SIGKILL
    assert left == [], f"povray children outlived a SIGKILLed povsky: {left}"


@pytest.mark.povray
@needs_linux
@pytest.mark.skipif(shutil.which("timeout") is None, reason="needs coreutils timeout")
def test_timeout_stops_a_bake_cleanly(scene, tmp_path):
    """``timeout`` sends SIGTERM to povsky and then to its process group (a second
    SIGTERM): the clean stop must not be cut short by it."""
    out = tmp_path / "bake"
    cmd = ["timeout", "--preserve-status", "2.5", *_bake_cmd(scene, out)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert done.returncode == 143, done.stderr
    # "; N finished images kept, ..." once it renders; on a loaded machine the 2.5 s may
    # still be in the imports (then just "stopped by SIGTERM": nothing to resume)
    assert re.search(r"^povsky: stopped by SIGTERM(; \d+ finished images? kept|$)",
                     done.stderr, re.MULTILINE), done.stderr
    assert "Traceback" not in done.stderr
    assert _survivors([], out) == []


@pytest.mark.povray
@needs_linux
def test_povray_killed_by_a_signal_is_named_in_words_with_its_log(scene, tmp_path):
    """A file size limit (``ulimit -f``) kills povray with SIGXFSZ as it writes."""
    out = tmp_path / "bake"
    limit = 32768  # povray's trace state outgrows it; povsky's files (log: 4 KB) do not

    def limit_file_size():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    cmd = [sys.executable, "-m", "povsky.cli", "render", str(scene), "--sun", "180,45",
           "--size", "96x72", "--jobs", "1", "--out", str(out), "--quiet",
           "-o", str(tmp_path / "direct.exr")]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120,
                          preexec_fn=limit_file_size)
    err = done.stderr
    assert done.returncode == 2, err
    assert "POV-Ray was killed by signal SIGXFSZ (file size limit exceeded" in err
    assert "status -" not in err and "message above" not in err
    log = Path(err.rsplit("full POV-Ray log: ", 1)[1].strip())
    log_lines = [line.strip() for line in log.read_text().splitlines() if line.strip()]
    quoted = err.split("the end of its log:\n", 1)[1].split("\n  full POV-Ray log:")[0]
    assert [line.strip() for line in quoted.splitlines()] == log_lines[-5:]
    assert not list(out.glob("images/*.partial*"))  # the partial image, the trace state
    assert not (tmp_path / "direct.exr").exists()


# -- the runner and its messages, without povray ---------------------------------------------

def _fake_povray(tmp_path: Path, body: str) -> str:
    script = tmp_path / "fake-povray"
    script.write_text("#!/bin/sh\n" + body)
    script.chmod(0o755)
    return str(script)


def _job(tmp_path: Path) -> RenderJob:
    (tmp_path / "job.ini").write_text("Input_File_Name=x.pov\n")
    return RenderJob(key="k", label="fake", ini=Path("job.ini"), cwd=tmp_path,
                     output=tmp_path / "k.partial.exr", log=tmp_path / "logs" / "k.log")


def test_runner_reports_a_crash_by_signal_and_removes_the_partial_image(tmp_path):
    binary = _fake_povray(tmp_path, (
        "for i in 1 2 3 4 5 6 7; do echo \"line $i\" >&2; echo >&2; done\n"
        "echo partial > k.partial.exr\necho state > k.partial.pov-state\nkill -SEGV $$\n"))
    job = _job(tmp_path)
    (result,) = LocalRunner(1, binary=binary).run([job])
    assert not result.ok
    assert result.message == (
        "POV-Ray was killed by signal SIGSEGV (segmentation fault: POV-Ray crashed); "
        "the end of its log:\n    line 3\n    line 4\n    line 5\n    line 6\n    line 7")
    assert not job.output.exists() and not (tmp_path / "k.partial.pov-state").exists()
    assert job.log.read_text().split() == [w for i in range(1, 8) for w in ("line", str(i))]


def test_runner_reports_a_nonzero_exit_with_its_log(tmp_path):
    binary = _fake_povray(tmp_path, "echo 'Possible memory trouble' >&2\nexit 3\n")
    (result,) = LocalRunner(1, binary=binary).run([_job(tmp_path)])
    assert result.message == ("POV-Ray exited with status 3; the end of its log:\n"
                              "    Possible memory trouble")


def test_explain_failure_in_words():
    assert explain_failure("", -25) == ("POV-Ray was killed by signal SIGXFSZ (file size limit "
                                        "exceeded: see `ulimit -f`); it wrote nothing to its log")
    assert explain_failure("a\nRender failed\n", 1).startswith(
        "POV-Ray exited with status 1: Render failed; the end of its log:\n    a\n")
    assert "probably killed by signal SIGKILL" in explain_failure("x", 137)
    assert explain_failure("File 'a.pov' line 3: Parse Error: Expected 'x'\n", 1) == (
        "a.pov:3: POV-Ray parse error: Expected 'x'")
    assert explain_failure("POV-Ray finished\n", 0, Path("/nonexistent/out.exr")).startswith(
        "POV-Ray exited with status 0 without writing out.exr")


@needs_linux
def test_children_die_with_the_thread_that_started_them(tmp_path):
    """PR_SET_PDEATHSIG: a child started by a worker thread is killed when that thread ends,
    which is why the runner's worker threads never end before their children."""
    code = (
        "import subprocess, threading, time\n"
        "from povsky.pov.runner import die_with_parent\n"
        "def start():\n"
        "    p = subprocess.Popen(['sleep', '30'], preexec_fn=die_with_parent(),\n"
        "                         start_new_session=True)\n"
        "    print(p.pid, flush=True)\n"
        "t = threading.Thread(target=start); t.start(); t.join()\n"
        "time.sleep(30)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        child = _stat(int(proc.stdout.readline()))
        assert child is not None
        deadline = time.time() + 2
        while time.time() < deadline and _alive(child):
            time.sleep(0.02)
        assert not _alive(child), "the death signal did not fire when its thread ended"
    finally:
        proc.kill()
        proc.communicate()


def test_stop_signal_raises_once_and_is_undone():
    if os.name != "posix":
        pytest.skip("POSIX signals")
    before = signal.getsignal(signal.SIGTERM)
    restore = signals.install()
    try:
        with pytest.raises(signals.Stopped) as info:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)  # the handler runs at the next bytecode
        assert isinstance(info.value, KeyboardInterrupt) and info.value.name == "SIGTERM"
        assert signals.exit_status(info.value) == 143
        assert signals.exit_status(KeyboardInterrupt()) == 130
        os.kill(os.getpid(), signal.SIGTERM)  # a second one, while stopping: ignored
        time.sleep(0.05)
        signals.note_finished(3)
        assert signals.stop_message(info.value) == (
            "povsky: stopped by SIGTERM; 3 finished images kept, re-run the same command to "
            "resume")
    finally:
        signals._stopping = False  # as a new process would start
        restore()
    assert signal.getsignal(signal.SIGTERM) == before


def test_ignored_signals_stay_ignored():
    """``nohup povsky ...`` ignores SIGHUP, and so must povsky."""
    before = {s: signal.getsignal(s) for s in (signal.SIGHUP, signal.SIGTERM, signal.SIGINT)}
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        restore = signals.install()
        assert signal.getsignal(signal.SIGHUP) == signal.SIG_IGN
        assert signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, signal.SIG_IGN)
        restore()
        assert signal.getsignal(signal.SIGTERM) == before[signal.SIGTERM]
        assert signal.getsignal(signal.SIGINT) == before[signal.SIGINT]
    finally:
        signal.signal(signal.SIGHUP, before[signal.SIGHUP])


@needs_linux
def test_a_stop_waits_until_a_finished_result_is_stored_then_stops_the_rest(tmp_path):
    """SIGTERM while the caller stores a result: raised when it asks for the next one, the
    stored images counted, the still running child stopped."""
    binary = _fake_povray(tmp_path, (
        'case "$1" in\n'
        "  fast.ini) echo done > fast.exr; echo 'POV-Ray finished' >&2;;\n"
        "  *) exec sleep 30;;\n"
        "esac\n"))
    jobs = []
    for name in ("fast", "slow"):
        (tmp_path / f"{name}.ini").write_text("Initial_Frame=1\nFinal_Frame=3\n"
                                              if name == "fast" else "\n")
        jobs.append(RenderJob(key=name, label=name, ini=Path(f"{name}.ini"), cwd=tmp_path,
                              output=tmp_path / f"{name}.exr", log=tmp_path / f"{name}.log"))
    restore = signals.install()
    try:
        results = LocalRunner(2, binary=binary).run(jobs)
        first = next(results)
        assert first.ok and first.job.key == "fast"
        deadline = time.time() + 5
        while not (slow := [c for c in _children(os.getpid()) if c["comm"] == "sleep"]):
            assert time.time() < deadline, "the slow job did not start"
            time.sleep(0.01)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.2)  # "storing" the result: the signal is held meanwhile
        with pytest.raises(signals.Stopped):
            next(results)
        assert signals.finished_images() == 3  # the three frames of fast.ini
        assert not _alive(slow[0])
    finally:
        signals._stopping = False  # as a new process would start
        restore()
