"""Baking on a Dask cluster: the same bits as at home, faults survived, bad workers refused.

A real cluster on this machine: a ``dask scheduler`` and two ``dask worker`` processes (one
thread each, no nanny, so SIGKILL by PID really kills a worker) started here on 127.0.0.1 and
stopped by their PIDs; plus a ``LocalCluster``.  Renders are tiny.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import distributed  # a test extra: `make test` installs it
import pytest
from records import finished_records

from povsky.errors import PovskyError
from povsky.pov.farm import DaskRunner

pytestmark = pytest.mark.povray
SCENES = Path(__file__).resolve().parents[1] / "scenes"
ROOM = SCENES / "basic" / "room.pov"
DASK = Path(sys.executable).with_name("dask")


def _start(args: list[str], env: dict | None = None) -> subprocess.Popen:
    return subprocess.Popen([str(DASK), *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env=env, start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)


def _worker(address: str, name: str, env: dict | None = None) -> subprocess.Popen:
    return _start(["worker", address, "--nthreads", "1", "--no-nanny", "--host", "127.0.0.1",
                   "--no-dashboard", "--name", name], env)


def _wait_workers(address: str, n: int, names: tuple[str, ...] = ()) -> None:
    """Until the cluster has ``n`` workers, among them those ``names``."""
    with distributed.Client(address, timeout=30) as client:
        deadline = time.time() + 60
        while time.time() < deadline:
            workers = client.scheduler_info()["workers"].values()
            if len(workers) == n and set(names) <= {w.get("name") for w in workers}:
                return
            time.sleep(0.1)
    raise AssertionError(f"the cluster did not get {n} workers ({names}) in 60 s")


@pytest.fixture
def cluster(tmp_path):
    """A scheduler and two workers; yields (address, {name: worker process})."""
    file = tmp_path / "scheduler.json"
    scheduler = _start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                        "--scheduler-file", str(file)])
    procs = [scheduler]
    try:
        deadline = time.time() + 60
        while not file.exists() and time.time() < deadline:
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        workers = {name: _worker(address, name) for name in ("w1", "w2")}
        procs += workers.values()
        _wait_workers(address, 2)
        yield address, workers, procs
    finally:
        for proc in reversed(procs):
            _stop(proc)


def _bake(scene: Path, out: Path, *extra: str, timeout: float = 600
          ) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "povsky.cli", "bake", str(scene), "--size", "32x24",
           "--quality", "draft", "--order", "2", "--full", "--out", str(out), *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def _files(out: Path) -> dict[str, str]:
    manifest = json.loads((out / "manifest.json").read_text())
    return {image["file"]: image["sha256"] for image in manifest["images"]}


def _scene_with_data_file(folder: Path) -> Path:
    """The room with an image map read from the scene's folder (sent to the workers)."""
    folder.mkdir(parents=True)
    (folder / "tex.ppm").write_text("P3\n2 2\n255\n255 0 0 0 255 0 0 0 255 255 255 255\n")
    scene = folder / "room.pov"
    scene.write_text(ROOM.read_text().replace(
        "pigment { color White * 0.7 }", 'pigment { image_map { ppm "tex.ppm" } rotate x*90 }'))
    return scene


def test_cluster_bake_is_byte_identical_to_a_local_bake(tmp_path, cluster):
    address, _, _ = cluster
    scene = _scene_with_data_file(tmp_path / "My Scenes")
    local = _bake(scene, tmp_path / "local", "--jobs", "2", "--quiet")
    assert local.returncode == 0, local.stderr
    farm = _bake(scene, tmp_path / "farm", "--scheduler", address)
    assert farm.returncode == 0, farm.stderr
    assert _files(tmp_path / "farm") == _files(tmp_path / "local")
    for name in _files(tmp_path / "local"):
        assert (tmp_path / "farm" / name).read_bytes() == (tmp_path / "local" / name).read_bytes()
    assert " on tcp://127.0.0.1:" in farm.stderr  # progress says which worker
    again = _bake(scene, tmp_path / "farm", "--scheduler", address)
    assert again.returncode == 0 and "0 rendered" in again.stderr  # a re-run renders nothing


def _stalling_povray(folder: Path) -> tuple[Path, Path]:
    """A POV-Ray for one worker that answers ``--version`` as the real one but, given a render,
    marks that it started and never finishes: the worker is killed while it holds a task."""
    marker = folder / "w1-started-a-render"
    script = folder / "stalling-povray"
    real = os.environ.get("POVSKY_POVRAY") or "povray"
    script.write_text("#!/bin/sh\n"
                      f'case "$1" in --version) exec {real} "$@";; esac\n'
                      f'touch "{marker}"\nexec sleep 600\n')
    script.chmod(0o755)
    return script, marker


def test_a_worker_killed_part_way_and_the_bake_completes(tmp_path, cluster):
    """w1 is killed while it renders (its POV-Ray stalls, so the kill always lands mid-task,
    whatever the machine's speed); the bake finishes on w2 within bounded time."""
    address, workers, procs = cluster
    _stop(workers["w1"])
    script, marker = _stalling_povray(tmp_path)
    # unconfined (povsky.pov.confine): the stand-in POV-Ray marks its start outside its folder
    w1 = _worker(address, "w1", os.environ | {"POVSKY_POVRAY": str(script),
                                              "POVSKY_NO_LANDLOCK": "1"})
    procs.append(w1)
    _wait_workers(address, 2, ("w1", "w2"))
    out = tmp_path / "farm"
    cmd = [sys.executable, "-m", "povsky.cli", "bake", str(ROOM), "--size", "32x24",
           "--quality", "draft", "--order", "2", "--full", "--out", str(out),
           "--scheduler", address]
    bake = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not marker.exists() and bake.poll() is None:
            time.sleep(0.02)
        if bake.poll() is not None:
            raise AssertionError(f"the bake ended before w1 rendered: {bake.stderr.read()}")
        assert marker.exists(), "w1 was never given a render"
        os.killpg(w1.pid, signal.SIGKILL)
        _, err = bake.communicate(timeout=240)  # a hang (e.g. a broadcast to the dead) fails
    finally:
        if bake.poll() is None:
            os.killpg(bake.pid, signal.SIGKILL)
            bake.wait(timeout=30)
    assert bake.returncode == 0, err
    local = _bake(ROOM, tmp_path / "local", "--quiet")
    assert local.returncode == 0, local.stderr
    assert _files(out) == _files(tmp_path / "local")


def test_a_worker_that_dies_while_files_are_sent_costs_a_retry_not_a_hang(tmp_path, cluster):
    """w1 stops answering (SIGSTOP: a machine gone without a word) before the first file is
    sent, then dies (SIGKILL).  Replicating a file to every worker (the old broadcast
    scatter) retried the dead worker for ever; now the bake finishes on w2."""
    import threading

    from povsky.bake.baker import ensure_images
    from povsky.bake.context import BakeOptions, basis_lights, prepare
    from povsky.pov.quality import get_quality

    address, workers, _ = cluster
    runner = DaskRunner(address)  # connected and checked while both workers answer
    options = BakeOptions(size=(16, 12), quality=get_quality("draft"), order=1, quiet=True,
                          out=tmp_path / "farm")
    ctx = prepare(ROOM, options)
    done: dict = {}

    def bake() -> None:
        try:
            done["records"] = ensure_images(ctx, basis_lights(ctx), runner)[0]
        except BaseException as exc:  # reported below
            done["error"] = exc

    os.kill(workers["w1"].pid, signal.SIGSTOP)
    thread = threading.Thread(target=bake, daemon=True)
    try:
        thread.start()
        time.sleep(2)  # the client is now sending files / tasks to the frozen w1
        os.kill(workers["w1"].pid, signal.SIGKILL)
        thread.join(timeout=180)
        assert not thread.is_alive(), "the bake hung after a worker died"
        assert "error" not in done, repr(done.get("error"))
    finally:
        runner.close()
    local_ctx = prepare(ROOM, BakeOptions(**{**options.__dict__, "out": tmp_path / "local"}))
    local, _ = ensure_images(local_ctx, basis_lights(local_ctx))
    assert [r["sha256"] for r in done["records"]] == [r["sha256"] for r in local]


def test_workers_without_povray_or_with_another_are_refused(tmp_path, cluster):
    address, _, procs = cluster
    procs.append(_worker(address, "third"))  # the plan's estimate counts the cluster's threads
    _wait_workers(address, 3, ("third",))
    plan = subprocess.run([sys.executable, "-m", "povsky.cli", "plan", str(ROOM), "--size",
                           "16x12", "--json", "--quiet", "--out", str(tmp_path / "p"),
                           "--scheduler", address], capture_output=True, text=True, timeout=300)
    assert plan.returncode == 0, plan.stderr
    assert json.loads(plan.stdout)["estimate"]["jobs"] == 3
    _stop(procs.pop())
    fake = tmp_path / "povray"
    fake.write_text("#!/bin/sh\necho 'POV-Ray 3.8.0-beta.2'\n")
    fake.chmod(0o755)
    procs.append(_worker(address, "other-povray", os.environ | {"POVSKY_POVRAY": str(fake)}))
    _wait_workers(address, 3, ("other-povray",))
    with pytest.raises(PovskyError, match=r"Dask worker .* has POV-Ray 3\.8\.0-beta\.2"):
        DaskRunner(address)
    _stop(procs.pop())
    procs.append(_worker(address, "no-povray",
                         os.environ | {"POVSKY_POVRAY": str(tmp_path / "missing")}))
    _wait_workers(address, 3, ("no-povray",))
    result = _bake(ROOM, tmp_path / "b", "--scheduler", address)
    assert result.returncode != 0 and "Traceback" not in result.stderr
    assert "cannot run POV-Ray" in result.stderr and not (tmp_path / "b" / "images").exists()


def test_a_local_cluster_and_a_missing_scheduler(tmp_path):
    from povsky.bake.baker import ensure_images
    from povsky.bake.context import BakeOptions, basis_lights, prepare
    from povsky.pov.quality import get_quality

    options = BakeOptions(size=(16, 12), quality=get_quality("draft"), order=1, quiet=True)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None) as lc, distributed.Client(lc) as client:
        runner = DaskRunner(client=client)
        assert runner.jobs == 2
        ctx = prepare(ROOM, options.__class__(**{**options.__dict__, "out": tmp_path / "f"}))
        farm, _ = ensure_images(ctx, basis_lights(ctx), runner)
    ctx = prepare(ROOM, options.__class__(**{**options.__dict__, "out": tmp_path / "l"}))
    local, _ = ensure_images(ctx, basis_lights(ctx))
    assert [r["sha256"] for r in farm] == [r["sha256"] for r in local]
    result = _bake(ROOM, tmp_path / "x", "--scheduler", "tcp://127.0.0.1:9")
    assert result.returncode != 0 and "Traceback" not in result.stderr
    assert "cannot reach the Dask scheduler" in result.stderr


@pytest.mark.parametrize("kind", ["drops-connections", "never-speaks"])
def test_a_scheduler_address_that_never_answers_is_one_line_soon(tmp_path, kind):
    """On 127.0.0.1 only: a listener whose queue is full drops new connections unanswered (as
    a firewalled host does), or one that accepts and never speaks; one line, in seconds."""
    import socket

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(0)
    held = [socket.create_connection(server.getsockname(), timeout=5)]  # fills its queue
    if kind == "never-speaks":
        held.append(server)
        server = socket.socket()
        server.bind(("127.0.0.1", 0))
        server.listen(8)
    port = server.getsockname()[1]
    try:
        start = time.monotonic()
        result = _bake(ROOM, tmp_path / "x", "--scheduler", f"tcp://127.0.0.1:{port}",
                       timeout=60)  # the old client waited for ever on the silent one
        seconds = time.monotonic() - start
    finally:
        for sock in (server, *held):
            sock.close()
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("povsky: error: --scheduler tcp://127.0.0.1:"), lines
    assert "within 5 s" in lines[0] and seconds < 20, (seconds, lines)
    assert not (tmp_path / "x").exists()


def test_the_client_killed_part_way_and_a_rerun_reuses_what_it_wrote(tmp_path, cluster):
    address, _, _ = cluster
    out = tmp_path / "farm"
    cmd = [sys.executable, "-m", "povsky.cli", "bake", str(ROOM), "--size", "32x24",
           "--quality", "draft", "--order", "2", "--full", "--out", str(out),
           "--scheduler", address, "--quiet"]
    client = subprocess.Popen(cmd, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and not finished_records(out):
        time.sleep(0.01)
    assert client.poll() is None, "the bake finished before its client could be killed"
    os.killpg(client.pid, signal.SIGKILL)
    client.wait(timeout=30)
    kept = len(finished_records(out))
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    reused = re.search(r"(\d+) reused", again.stderr)  # + the sky probe, when kept
    assert kept >= 1 and reused and kept <= int(reused.group(1)) <= kept + 1, again.stderr
    local = _bake(ROOM, tmp_path / "local", "--quiet")
    assert local.returncode == 0, local.stderr
    assert _files(out) == _files(tmp_path / "local")
