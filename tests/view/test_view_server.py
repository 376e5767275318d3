"""``povsky view``'s server without a browser: it serves only the page's files and the bake's
images (traversal, encoded traversal, absolute paths, symlinks out of the bake refused), the
same frame as ``povsky still``, a render queue that does not start a render per slider
position, a clear error for a missing or half-written bake, and a clean stop on SIGTERM."""

from __future__ import annotations

import http.client
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import PLACE, copy_bake

from povsky import api
from povsky.cli import main
from povsky.view import arrays
from povsky.view.renders import MAX_WAITING, SunRenders

pytestmark = pytest.mark.povray


def _get(url: str, path: str, method: str = "GET", host: str | None = None):
    """(status, body) of a request sent exactly as written (no client-side normalising)."""
    m = re.match(r"http://([^:/]+):(\d+)/", url)
    conn = http.client.HTTPConnection(m.group(1), int(m.group(2)), timeout=60)
    try:
        conn.putrequest(method, path, skip_host=host is not None)
        if host is not None:
            conn.putheader("Host", host)
        conn.endheaders()
        response = conn.getresponse()
        return response.status, response.read()
    finally:
        conn.close()


@pytest.fixture(scope="module")
def served(day_bake):
    server = api.view(day_bake, wait=False, date=PLACE["date"])
    yield server
    server.close()


TRAVERSALS = [
    "/static/../server.py", "/static/%2e%2e/server.py", "/static/..%2fserver.py",
    "/static/%2E%2E%2Fserver.py", "/static/..%5cserver.py", "/static/..\\server.py",
    "/../../../../etc/passwd", "/%2e%2e/%2e%2e/%2e%2e/etc/passwd", "//etc/passwd",
    "/static//etc/passwd", "/static/%2fetc%2fpasswd", "/etc/passwd", "/static/",
    "/static/main.js%00.html", "/static/./main.js", "/data/direct/..%2fmanifest.json",
    "/data/direct/../manifest.json", "/data/layer/../../manifest.json", "/data/layer/999",
    "/data/layer/-1", "/data/layer/%31", "/manifest.json", "/images/", "/data/escape/x",
    "/static/__init__.py", "/static/../../scene.py", "/api/../static/main.js",
    "http://127.0.0.1/etc/passwd",
]


@pytest.mark.parametrize("path", TRAVERSALS)
def test_only_the_page_and_the_bake_images_are_served(served, path):
    status, body = _get(served.url, path)
    assert 400 <= status < 500, (path, status, body[:200])
    assert b"root:" not in body and b"import " not in body
    assert json.loads(body)["error"]


def test_the_page_and_the_images_it_needs_are_served(served, day_bake):
    status, page = _get(served.url, "/")
    assert status == 200 and b'<script type="module" src="/static/main.js">' in page
    for name in ("main.js", "gl.js", "moving.js", "data.js", "sunpath.js", "style.css"):
        assert _get(served.url, f"/static/{name}")[0] == 200
    status, body = _get(served.url, "/api/info")
    info = json.loads(body)
    assert status == 200 and (info["width"], info["height"]) == (64, 48)
    status, raw = _get(served.url, "/data/layer/0")
    layer = arrays.decode(raw)
    assert layer.shape == (48, 64, 3) and layer.dtype == np.float16
    manifest = json.loads((day_bake / "manifest.json").read_text())
    key = manifest["sun"]["direct"][0]["key"]
    assert arrays.decode(_get(served.url, f"/data/direct/{key}")[1]).shape == (48, 64, 3)
    assert _get(served.url, "/", host="evil.example:80")[0] == 403  # DNS rebinding


def test_a_symlink_out_of_the_bake_is_refused(day_bake, tmp_path):
    bake = copy_bake(day_bake, tmp_path / "copy")
    manifest = json.loads((bake / "manifest.json").read_text())
    entry = manifest["sun"]["direct"][0]
    inside = bake / entry["file"]
    outside = tmp_path / "elsewhere.exr"
    inside.rename(outside)
    inside.symlink_to(outside)  # the same pixels, but outside the bake directory
    server = api.view(bake, wait=False, render=False, date=PLACE["date"])
    try:
        status, body = _get(server.url, f"/data/direct/{entry['key']}")
        assert status == 403 and "outside the bake directory" in json.loads(body)["error"]
        other = manifest["sun"]["direct"][1]["key"]
        assert _get(server.url, f"/data/direct/{other}")[0] == 200
    finally:
        server.close()


@pytest.mark.parametrize("colour", [None, "none"])  # the default (preetham), and grey
def test_the_frame_is_the_one_povsky_still_composes(served, day_bake, tmp_path, colour):
    query = "" if colour is None else f"&colour={colour}"
    status, body = _get(served.url, f"/api/frame?time=15:00&b=0.5{query}")
    frame = json.loads(body)
    settings = {} if colour is None else {"sky_colour": colour}
    still = api.still(day_bake, time="15:00", cloudiness=0.5, output=tmp_path / "s.exr",
                      **settings, **PLACE)
    assert status == 200 and frame["direct_exact"]
    assert frame["sky_colour"] == (colour or "preetham")
    assert frame["azimuth"] == pytest.approx(still["azimuth"], abs=1e-3)
    keys = served.scene.n_sun_keys  # the still's T_j and B_j columns are one T_j - B_j here
    weights = np.asarray(still["weights"])  # (K,) grey, (3, K) per channel in colour
    assert weights.ndim == (1 if colour == "none" else 2)
    assert keys > 0 and weights[..., -keys:] == pytest.approx(-weights[..., -2 * keys:-keys])
    assert np.asarray(frame["weights"]) == pytest.approx(weights[..., :-keys], rel=1e-9,
                                                         abs=1e-12)
    assert np.asarray(frame["colour"]) == pytest.approx(np.asarray(still["beam_colour"]))


def test_bad_query_values_are_named(served):
    for path, word in (("/api/frame?time=25h", "time"), ("/api/day?b=2", "b=")
                       , ("/api/day?date=June", "date"), ("/api/day?lamps=nan", "lamps"),
                       ("/api/frame?time=12:00&colour=blue", "colour=")):
        status, body = _get(served.url, path)
        assert status == 400 and word in json.loads(body)["error"], path


def test_a_drag_does_not_start_a_render_per_position():
    gate = threading.Event()
    calls = []

    def render(suns):
        calls.append(suns)
        gate.wait(10)

    queue = SunRenders(render)
    try:
        states = [queue.request(f"t{i}", [0.0, 0.0, 1.0]) for i in range(100)]
        assert queue.request("t99", [0.0, 0.0, 1.0])["state"] in ("waiting", "rendering")
        time.sleep(0.2)
        assert queue.started == 1  # the first, while the rest wait or are dropped
        dropped = sum(queue.status(f"t{i}")["state"] == "dropped" for i in range(100))
        assert dropped >= 100 - 1 - MAX_WAITING
        assert states[0]["state"] == "waiting"
        gate.set()
        assert queue.wait("t99", 10)["state"] == "done"  # the newest goes first
        deadline = time.time() + 10
        while queue.started < 1 + MAX_WAITING and time.time() < deadline:
            time.sleep(0.05)
    finally:
        gate.set()
        queue.close()
    assert len(calls) <= 1 + MAX_WAITING


def test_a_missing_time_is_rendered_once_and_cached_in_the_bake(day_bake, tmp_path):
    bake = copy_bake(day_bake, tmp_path / "copy")
    server = api.view(bake, wait=False, date=PLACE["date"])
    try:
        before = len(json.loads((bake / "manifest.json").read_text())["sun"]["direct"])
        frame = json.loads(_get(server.url, "/api/frame?time=13:21")[1])
        assert not frame["direct_exact"] and frame["direct"] is not None  # the nearest
        for minute in range(21, 41):  # a drag: 20 positions while the first renders
            _get(server.url, f"/api/render?time=13:{minute}", "POST")
        during = server.renders.started  # 1 unless a render is faster than a few requests
        assert server.renders.wait("2026-06-21 13:40", 120)["state"] == "done"
        assert during < 10 and server.renders.started <= during + MAX_WAITING
        assert server.renders.wait_idle(120)
        dropped = [m for m in range(21, 41)
                   if server.renders.status(f"2026-06-21 13:{m}")["state"] == "dropped"]
        assert len(dropped) == 20 - server.renders.started
        after = json.loads((bake / "manifest.json").read_text())["sun"]["direct"]
        assert len(after) == before + server.renders.started  # cached in the bake
        frame = json.loads(_get(server.url, "/api/frame?time=13:40")[1])
        assert frame["direct_exact"]
        again = json.loads(_get(server.url, "/api/render?time=13:40", "POST")[1])
        assert again["state"] == "done" and again.get("cached")
    finally:
        server.close()


@pytest.mark.parametrize("damage", ["missing", "no-manifest", "incomplete", "truncated"])
def test_a_missing_or_half_written_bake_is_one_clear_line(day_bake, tmp_path, damage):
    if damage == "missing":
        bake = tmp_path / "nothing.povsky"
    else:
        bake = copy_bake(day_bake, tmp_path / "copy")
        manifest = json.loads((bake / "manifest.json").read_text())
        if damage == "no-manifest":
            (bake / "manifest.json").unlink()
        elif damage == "incomplete":
            manifest["complete"] = False
            (bake / "manifest.json").write_text(json.dumps(manifest))
        else:
            image = bake / manifest["images"][0]["file"]
            image.write_bytes(image.read_bytes()[:300])
    result = CliRunner().invoke(main, ["view", str(bake), "--port", "0"])
    assert result.exit_code != 0
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("povsky: error: "), result.output
    assert "Traceback" not in result.output and str(bake) in lines[0]


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry.name))
    out, todo = set(), [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.add(c)
            todo.append(c)
    return out


def _alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_sigterm_stops_the_server_and_its_renders(day_bake, tmp_path):
    bake = copy_bake(day_bake, tmp_path / "copy")
    povsky = Path(sys.executable).parent / "povsky"
    proc = subprocess.Popen([str(povsky), "view", str(bake),
                             "--date", PLACE["date"]], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        url = None
        while url is None:
            line = proc.stdout.readline()
            assert line, "the server exited before printing its URL"
            found = re.search(r"http://\S+/", line)
            url = found.group(0) if found else None
        assert url.startswith("http://127.0.0.1:")
        for minute in (5, 6, 7):  # renders queued and running
            _get(url, f"/api/render?time=11:0{minute}", "POST")
        deadline = time.time() + 60
        seen: set[int] = set()
        while time.time() < deadline and not seen:
            seen = {p for p in _descendants(proc.pid) if _alive(p)}
            time.sleep(0.05)
        assert seen, "no render was running to stop"
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, out
    assert "stopped (SIGTERM)" in out and "Traceback" not in out
    time.sleep(0.5)
    assert not [p for p in seen if _alive(p)], "a povray child outlived the server"
    with pytest.raises(OSError):
        _get(url, "/api/info")


def test_a_scene_is_baked_first_and_another_host_is_warned_about(day_bake):
    events: list[api.Event] = []
    scene = day_bake.parent / "interior.pov"  # the fixture's bake is this scene's
    server = api.view(scene, wait=False, host="0.0.0.0", progress=events.append,
                      size="64x48", step=60, cloudiness=0.5, **PLACE)
    try:
        assert server.scene.path == day_bake.absolute()
        warnings = [e.message for e in events if e.kind == "warning"]
        assert any("not only this machine" in w for w in warnings), warnings
        assert any(server.url in e.message for e in events if e.kind == "message")
        status, _ = _get(f"http://127.0.0.1:{server.port}/", "/api/info")
        assert status == 200  # any Host is answered once serving others was asked for
    finally:
        server.close()
    with pytest.raises(api.ParameterError) as info:
        api.view(day_bake, wait=False, size="64x48")
    assert info.value.parameter == "size"
    with pytest.raises(api.ParameterError) as info:
        api.view(day_bake, wait=False, sky_colour="sepia")
    assert info.value.parameter == "sky_colour"
