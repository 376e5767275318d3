"""``povsky view`` serves any day: a date the bake does not serve (a June request-planned bake
shown on 2026-12-21) is shown approximate, with its estimated error, while the server renders
what the day lacks into the bake in the background (one extension at a time, queued and
de-duplicated); then the page shows the exact frame, what ``povsky still`` writes of the
extended bake.  ``--no-render`` and other machines are refused as for direct-sun renders."""

from __future__ import annotations

import base64
import json
import shutil
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import copy_bake
from PIL import Image

from povsky import api
from povsky.resources import bundled_scene
from povsky.view.renders import MAX_WAITING, Extensions

JUNE = {"date": "2026-06-21", "lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
DECEMBER = "2026-12-21"
PLACE = {k: JUNE[k] for k in ("lat", "lon", "tz")}

_WAIT = """const done = arguments[arguments.length - 1];
window.povskyView.{what}({ms}).then(() => done("ok"), (e) => done("error: " + e.message));"""


@pytest.fixture(scope="module")
def june_bake(tmp_path_factory) -> Path:
    """The bundled interior planned and baked for JUNE's day only: 48x36, draft, b = 0.5."""
    if shutil.which("povray") is None:
        pytest.skip("POV-Ray is not installed (make setup installs it)")
    root = tmp_path_factory.mktemp("anyday")
    scene = root / "interior.pov"
    shutil.copy(bundled_scene(), scene)
    job = api.bake(scene, size="48x36", quality="draft", step=60, cloudiness=0.5,
                   basis="steerable", **JUNE)
    return Path(job.directory)


def _get(server, path: str, method: str = "GET", client: str = "127.0.0.1"):
    status, _, body = server.route(method, path, "127.0.0.1", client)
    return status, json.loads(body)


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_a_day_the_bake_does_not_serve_says_so_and_no_render_refuses(june_bake, tmp_path):
    """The June bake's table of 2026-12-21: not served, with its estimated error; its own day
    is served.  With --no-render the extension is "off" naming the flag; another machine's
    request is refused (403) unless --allow-remote-renders."""
    bake = copy_bake(june_bake, tmp_path)
    server = api.view(bake, wait=False, render=False, date=JUNE["date"], **PLACE)
    try:
        _, june = _get(server, f"/api/day?date={JUNE['date']}&b=0.5")
        assert june["served"] is True and june["error_estimate"] is None
        _, dec = _get(server, f"/api/day?date={DECEMBER}&b=0.5")
        assert dec["served"] is False and 0.01 < dec["error_estimate"] < 10
        _, frame = _get(server, f"/api/frame?date={DECEMBER}&b=0.5&time=12:00")
        assert frame["covered"] is False
        _, st = _get(server, f"/api/extend?date={DECEMBER}&b=0.5", "POST")
        assert st["state"] == "off" and "--no-render" in st["message"]
    finally:
        server.close()
    server = api.view(bake, wait=False, host="127.0.0.1", date=JUNE["date"], **PLACE)
    try:
        with pytest.raises(Exception, match="allow-remote-renders"):
            server.route("POST", f"/api/extend?date={DECEMBER}&b=0.5", "127.0.0.1",
                         "192.0.2.7")
        assert server.extensions.started == 0
    finally:
        server.close()


def test_extensions_run_one_at_a_time_queued_and_deduplicated():
    """Many requests while one day renders: one render at a time, the same day asked again
    is the same request, at most MAX_WAITING wait (the oldest pushed out)."""
    gate = threading.Event()
    calls, running, most = [], [0], [0]

    def render(job):
        running[0] += 1
        most[0] = max(most[0], running[0])
        calls.append(job)
        gate.wait(10)
        running[0] -= 1

    queue = Extensions(render)
    try:
        first = queue.request("2026-12-21", 0.5)
        assert first["state"] == "waiting"
        assert queue.request("2026-12-21", 0.5)["state"] in ("waiting", "rendering")
        time.sleep(0.2)
        states = [queue.request(f"2026-12-{d:02d}", 0.5) for d in range(1, 11)]
        assert all(s["state"] == "waiting" for s in states)
        assert queue.started == 1
        dropped = sum(queue.status(Extensions.key(f"2026-12-{d:02d}", 0.5))["state"]
                      == "dropped" for d in range(1, 11))
        assert dropped == 10 - MAX_WAITING
        gate.set()
        assert queue.wait(Extensions.key("2026-12-21", 0.5), 10)["state"] == "done"
        assert queue.wait_idle(10)
        assert queue.request("2026-12-21", 0.5)["state"] == "done"  # not rendered again
    finally:
        gate.set()
        queue.close()
    assert most[0] == 1 and len(calls) == 1 + MAX_WAITING
    assert calls[0] == ("2026-12-21", 0.5)


def _call(driver, what: str, ms: int) -> str:
    return driver.execute_async_script(_WAIT.format(what=what, ms=ms))


def _state(driver) -> dict:
    return driver.execute_script("return window.povskyView.state()")


@pytest.mark.povray
@pytest.mark.timeout(420)
def test_the_page_extends_a_june_bake_to_december_and_composes_the_still(june_bake, browser,
                                                                         tmp_path):
    """Serve the June bake, set the page's date to 2026-12-21: the page says the frame is
    approximate while the sky basis renders, then shows the exact frame at 12:00, within
    2/255 mean of ``povsky still`` of the extended bake."""
    bake = copy_bake(june_bake, tmp_path)
    server = api.view(bake, wait=False, date=JUNE["date"], cloudiness=0.5, **PLACE)
    try:
        browser.set_script_timeout(300)
        browser.get(server.url)
        assert _call(browser, "waitLoaded", 60000) == "ok"
        browser.execute_script("window.povskyView.set({date: arguments[0]});"
                               "window.povskyView.setTime('12:00')", DECEMBER)
        # meanwhile: approximate, with the render's progress on the page
        end = time.monotonic() + 60
        note = ""
        while time.monotonic() < end and "approximate" not in note:
            note = browser.execute_script("return document.getElementById('warning')"
                                          ".textContent")
            time.sleep(0.05)
        assert "approximate" in note and DECEMBER in note, (note, _state(browser))
        got = _call(browser, "waitSharp", 240000)
        st = _state(browser)
        assert got == "ok", (got, st)
        assert st["served"] is True and st["date"] == DECEMBER and st["minute"] == 720
        # the warning goes with the next frame drawn (the readout follows the state)
        end = time.monotonic() + 10
        while (browser.find_element("id", "warning").get_attribute("hidden") is None
               and time.monotonic() < end):
            time.sleep(0.05)
        assert browser.find_element("id", "warning").get_attribute("hidden") is not None
        raw = base64.b64decode(browser.execute_script("return window.povskyView.pixels()"))
        page = np.frombuffer(raw, np.uint8).reshape(st["height"], st["width"], 3)
        assert server.extensions.started == 1
    finally:
        server.close()
    out = tmp_path / "still.png"
    api.still(bake, time="12:00", output=out, date=DECEMBER, cloudiness=0.5, **PLACE)
    still = np.asarray(Image.open(out).convert("RGB"))
    assert still.mean() > 10
    diff = np.abs(page.astype(int) - still.astype(int)).mean()
    print(f"page vs still at {DECEMBER} 12:00: mean abs {diff:.3f}/255")
    assert diff <= 2.0, (diff, st, page.mean(), still.mean())


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_a_key_time_bake_is_viewed_with_its_days_kept(tmp_path):
    """`povsky view` of a key-time bake (it used to refuse: "the view needs the steerable sky
    basis"): with --no-render one line naming the flag; else the steerable sky basis for the
    view's day is rendered beside its key-time days (kept) and the page's day is served."""
    if shutil.which("povray") is None:
        pytest.skip("POV-Ray is not installed (make setup installs it)")
    scene = tmp_path / "interior.pov"
    shutil.copy(bundled_scene(), scene)
    bake = Path(api.bake(scene, size="48x36", quality="draft", step=60, basis="keytimes",
                         **JUNE).directory)
    from povsky.api.extend import NotRenderedError
    from povsky.bake.manifest import holds

    with pytest.raises(NotRenderedError, match="key-time days only"):
        api.view(bake, wait=False, render=False, **JUNE)
    assert not holds(bake)["steerable"]
    server = api.view(bake, wait=False, **JUNE)
    try:
        _, day = _get(server, f"/api/day?date={JUNE['date']}&b=1")
        assert day["served"] is True and len(day["frames"]) > 100
        _, frame = _get(server, f"/api/frame?date={JUNE['date']}&b=1&time=12:00")
        assert frame["covered"] is True
    finally:
        server.close()
    stored = holds(bake)
    assert stored["steerable"] and stored["keytime_days"] == [JUNE["date"]]
