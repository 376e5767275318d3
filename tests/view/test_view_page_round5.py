"""``povsky view``'s page in a real browser (headless chromium, Selenium): the bugs a browser
run found.  Without ``--date`` the page composes (it used to stay on "composing..."); an
error banner clears once a later request succeeds; the EV box takes typed values ("-3",
"1.5", "-0.5"); "the nearest baked image (HH:MM)" names the image shown; a server that
stops is said at once (a ping while idle), and a pending "rendering..." ends in that."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import PLACE, copy_bake

from povsky import api

pytestmark = pytest.mark.povray

_WAIT = """const done = arguments[arguments.length - 1];
window.povskyView.{what}({ms}).then(() => done("ok"), (e) => done("error: " + e.message));"""


def _call(driver, what: str, ms: int = 60000) -> str:
    return driver.execute_async_script(_WAIT.format(what=what, ms=ms))


def _text(driver, element_id: str) -> str:
    return driver.execute_script(f"return document.getElementById('{element_id}').textContent")


def _banner(driver) -> str | None:
    """The error banner's text, or None while it is hidden."""
    return driver.execute_script("const e = document.getElementById('error');"
                                 "return e.hidden ? null : e.textContent")


def _until(test, seconds: float, step: float = 0.05):
    """test()'s first truthy value within seconds, else its last value."""
    end = time.monotonic() + seconds
    while True:
        got = test()
        if got or time.monotonic() > end:
            return got
        time.sleep(step)


def _open(driver, url: str) -> None:
    driver.get(url)
    got = _call(driver, "waitLoaded")
    assert got == "ok", f"{got}; page says {_banner(driver)!r}, status {_text(driver, 'status')!r}"


@pytest.fixture(scope="module")
def norender(day_bake, tmp_path_factory):
    """The day's bake served for PLACE's date, no renders (the nearest image stays shown)."""
    bake = copy_bake(day_bake, tmp_path_factory.mktemp("round5"))
    server = api.view(bake, wait=False, render=False, date=PLACE["date"])
    yield server
    server.close()


@pytest.mark.timeout(300)
def test_without_a_date_the_page_composes(day_bake, browser, tmp_path):
    """`povsky view BAKE` without --date: the page takes the day the server's table is of
    (today, as /api/info's defaults give no date) and composes it."""
    bake = copy_bake(day_bake, tmp_path)
    server = api.view(bake, wait=False, render=False, lat=PLACE["lat"], lon=PLACE["lon"],
                      tz=PLACE["tz"])
    try:
        browser.get(server.url)
        got = _call(browser, "waitLoaded", 30000)
        assert got == "ok", (got, browser.execute_script(
            "const s = window.povskyView.state(), d = window.povskyView.internals().day;"
            "return [s.date, s.loaded, s.failure, s.status, d && d.date]"))
        # no render: the exact frame with the nearest sun image (today's sun is not baked)
        ready = _until(lambda: _text(browser, "status").startswith("ready"), 30)
        assert ready, _text(browser, "status")
        state = browser.execute_script("return window.povskyView.state()")
        assert state["date"] == browser.find_element("id", "date").get_attribute("value")
        assert state["date"] in _text(browser, "datetext")
    finally:
        server.close()


@pytest.mark.timeout(300)
def test_an_error_banner_clears_when_a_later_request_succeeds(norender, browser):
    _open(browser, norender.url)
    pick = ("const e = document.getElementById('date'); e.value = arguments[0];"
            "e.dispatchEvent(new Event('change', {bubbles: true}));")
    browser.execute_script(pick, "20266-06-21")  # a mistyped year
    shown = _until(lambda: _banner(browser), 30)
    assert shown and "20266-06-21" in shown, shown
    browser.execute_script(pick, "2026-06-22")
    assert _until(lambda: _banner(browser) is None, 30), _banner(browser)
    got = _call(browser, "waitLoaded", 30000)
    assert got == "ok", f"{got}; banner {_banner(browser)!r}"
    assert _banner(browser) is None
    assert _until(lambda: _text(browser, "status").startswith("ready"), 30)
    assert "2026-06-22" in _text(browser, "datetext")


@pytest.mark.timeout(300)
def test_the_ev_box_takes_typed_values(norender, browser):
    from selenium.webdriver.common.keys import Keys

    _open(browser, norender.url)
    box = browser.find_element("id", "ev")
    for typed, value in (("-3", -3.0), ("1.5", 1.5), ("-0.5", -0.5), ("2", 2.0)):
        box.clear()
        box.send_keys(typed)
        state = browser.execute_script("return window.povskyView.state()")
        assert box.get_attribute("value") == typed, (typed, state["ev"], browser.execute_script(
            "return [document.activeElement.id, document.getElementById('ev').value]"))
        assert state["exposure"] == "ev" and state["ev"] == value, (typed, state["ev"])
        label = _until(lambda v=value: _text(browser, "exposure-value") == f"EV {v:.2f}", 5)
        assert label, (typed, _text(browser, "exposure-value"))
    box.send_keys(Keys.ENTER)  # applied as it stands; Enter submits nothing
    assert browser.execute_script("return window.povskyView.state()")["ev"] == 2.0
    box.clear()
    box.send_keys("-")  # not a number yet: nothing applied
    assert browser.execute_script("return window.povskyView.state()")["ev"] == 2.0
    browser.find_element("tag name", "body").click()  # leaving it shows the applied value
    assert _until(lambda: box.get_attribute("value") == "2", 5), box.get_attribute("value")


@pytest.mark.timeout(300)
def test_the_nearest_baked_image_named_is_the_one_shown(norender, browser):
    _open(browser, norender.url)
    for when in ("10:37", "17:33", "08:12"):
        browser.execute_script("window.povskyView.setTime(arguments[0])", when)
        minute = int(when[:2]) * 60 + int(when[3:])
        # no render: the exact frame with the nearest sun image, said so
        note = _until(lambda m=minute: browser.execute_script(
            "const r = window.povskyView.state().render; return r && r.minute") == m
            and "--no-render" in (n := _text(browser, "sunnote")) and n, 30)
        assert note, _text(browser, "sunnote")
        shown = browser.execute_script(  # the image the canvas draws
            "return window.povskyView.internals().current().direct")
        rows = browser.execute_script(
            "return window.povskyView.internals().day.frames"
            ".filter((r) => r.direct === arguments[0] && r.direct_exact).map((r) => r.clock)",
            shown)
        assert shown is not None and len(rows) == 1, (when, shown, rows)
        assert f"nearest baked image ({rows[0]})" in note, (when, note)
        assert rows[0].endswith(":00")  # the bake has a frame an hour


def _serve(bake: Path, log: Path, *args: str, env: dict | None = None
           ) -> tuple[subprocess.Popen, str]:
    """`povsky view BAKE` in its own process; (the process, its URL)."""
    exe = Path(sys.executable).with_name("povsky")
    with log.open("w") as err:
        proc = subprocess.Popen([str(exe), "view", str(bake), "--date", PLACE["date"], *args],
                                stdout=err, stderr=subprocess.STDOUT, start_new_session=True,
                                env=env)
    url = _until(lambda: next((w for w in log.read_text().split() if w.startswith("http://")),
                              None), 60, 0.1)
    if not url:
        proc.kill()
        pytest.fail(f"povsky view did not start: {log.read_text()}")
    return proc, url


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGKILL)
    proc.wait(10)


@pytest.mark.timeout(300)
def test_a_stopped_server_is_said_at_once_while_idle(day_bake, browser, tmp_path):
    proc, url = _serve(copy_bake(day_bake, tmp_path), tmp_path / "view.log", "--no-render")
    try:
        _open(browser, url)
        assert _until(lambda: "--no-render" in _text(browser, "sunnote"), 30)
        assert _banner(browser) is None
        _stop(proc)
        start = time.monotonic()
        said = _until(lambda: _banner(browser), 10)
        took = time.monotonic() - start
        assert said and "server does not answer" in said, said
        assert took < 3.5, f"said after {took:.1f} s"
        assert _text(browser, "status") == "error"
    finally:
        _stop(proc)


@pytest.mark.timeout(300)
def test_a_pending_render_ends_in_the_server_gone_message(day_bake, browser, tmp_path):
    # the server's povray waits 60 s before it starts, so a render is still pending when the
    # server is killed (a quick render could finish between seeing it and the kill)
    slow = tmp_path / "slow-povray"
    slow.write_text("#!/bin/sh\n"  # renders wait; a version query does not
                    "case \"$*\" in *--version*) ;; *) sleep 60 ;; esac\n"
                    f"exec {shutil.which('povray')} \"$@\"\n")
    slow.chmod(0o755)
    env = {**os.environ, "POVSKY_POVRAY": str(slow)}
    proc, url = _serve(copy_bake(day_bake, tmp_path), tmp_path / "view.log", env=env)
    try:
        _open(browser, url)
        seen = False
        for when in ("10:37", "13:22", "15:41", "16:12"):  # until one is seen rendering
            browser.execute_script("window.povskyView.setTime(arguments[0])", when)
            seen = _until(lambda: "rendering" in _text(browser, "sunnote"), 30, 0.02)
            if seen:
                break
        assert seen, _text(browser, "sunnote")
        _stop(proc)
        start = time.monotonic()
        said = _until(lambda: _banner(browser) and "rendering" not in _text(browser, "sunnote"),
                      10)
        took = time.monotonic() - start
        assert said, (_banner(browser), _text(browser, "sunnote"))
        assert took < 3.5, f"said after {took:.1f} s"
        assert "server does not answer" in _banner(browser)
        # the note no longer promises the render ("rendering ..." forever was the bug); it
        # may say why (" — not rendered: ...") or just show the nearest image meanwhile
        assert "rendering" not in _text(browser, "sunnote")
    finally:
        _stop(proc)
