"""``povsky view`` in a real browser (Debian's chromium, headless, software GL through
SwiftShader, driven by Selenium and chromium-driver): the page composes on the GPU what
``povsky still`` writes for the same time and cloudiness, within 2/255 per channel after tone
mapping; two browsers at once; a bake that breaks under the page is a clear message on it;
the arrow keys step the time."""

from __future__ import annotations

import base64
import json

import numpy as np
import pytest
from conftest import PLACE, browser_or_skip, copy_bake
from PIL import Image

from povsky import api

pytestmark = pytest.mark.povray

_WAIT = """const done = arguments[arguments.length - 1];
window.povskyView.{what}({ms}).then(() => done("ok"), (e) => done("error: " + e.message));"""


def _call(driver, what: str, ms: int = 300000) -> str:
    return driver.execute_async_script(_WAIT.format(what=what, ms=ms))


def _open(driver, url: str) -> None:
    driver.get(url)
    driver.execute_script("return 1")
    got = _call(driver, "waitLoaded")
    assert got == "ok", f"{got}; page says: {driver.find_element('id', 'error').text}"


def _pixels(driver) -> np.ndarray:
    st = driver.execute_script("return window.povskyView.state()")
    raw = base64.b64decode(driver.execute_script("return window.povskyView.pixels()"))
    return np.frombuffer(raw, np.uint8).reshape(st["height"], st["width"], 3)


def _show(driver, time: str, **settings) -> np.ndarray:
    driver.execute_script("window.povskyView.set(arguments[0]);"
                          "window.povskyView.setTime(arguments[1])", settings, time)
    got = _call(driver, "waitSharp")
    assert got == "ok", _why(driver, got)
    return _pixels(driver)


def _why(driver, got: str) -> str:
    state = driver.execute_script("return window.povskyView.state()")
    return (f"{got}; page says: {driver.find_element('id', 'error').text!r}, "
            f"{driver.find_element('id', 'sunnote').text!r}; state {state}")


def _still(bake, tmp_path, time: str, **settings) -> np.ndarray:
    """``povsky still`` (by default in colour, as the page)."""
    out = tmp_path / f"still-{time.replace(':', '')}-{abs(hash(str(settings)))}.png"
    api.still(bake, time=time, output=out, **PLACE, **settings)
    return np.asarray(Image.open(out).convert("RGB"))


@pytest.fixture(scope="module")
def served(day_bake, tmp_path_factory):
    bake = copy_bake(day_bake, tmp_path_factory.mktemp("browser"))
    server = api.view(bake, wait=False, date=PLACE["date"])
    yield server
    server.close()


@pytest.mark.parametrize(("time", "page", "still"), [
    # a time the bake has (a planned frame), clear
    ("15:00", {"b": 1.0}, {"cloudiness": 1.0}),
    # a time it lacks: the server renders its direct sun, the page blends it in; partly cloudy
    ("10:37", {"b": 0.5}, {"cloudiness": 0.5}),
    # the same dimmer, where the exact seen sky changes the window by up to 25/255
    ("10:37", {"b": 0.5, "exposure": "ev", "ev": -4}, {"cloudiness": 0.5, "exposure": -4}),
    # the sun off, the polynomial sky, another tone curve and lamps gain, fixed exposure
    ("17:00", {"b": 0.3, "sun": False, "sky": False, "curve": "hable", "exposure": "ev",
               "ev": 1.5},
     {"cloudiness": 0.3, "with_sun": False, "exact_sky": False, "tonemap": "hable",
      "exposure": 1.5}),
    # the grey sky on both (--sky-colour none)
    ("10:37", {"b": 0.5, "colour": "none"}, {"cloudiness": 0.5, "sky_colour": "none"}),
])
def test_the_page_composes_what_povsky_still_writes(served, browser, tmp_path, time, page,
                                                   still):
    _open(browser, served.url)
    shown = _show(browser, time, **page)
    expected = _still(served.scene.path, tmp_path, time, **still)
    assert shown.shape == expected.shape == (48, 64, 3)
    diff = np.abs(shown.astype(int) - expected.astype(int))
    assert diff.max() <= 2, f"max {diff.max()}/255 at {np.unravel_index(diff.argmax(), diff.shape)}"
    assert expected.mean() > 10  # not two black images
    # the other colour model is another image: the comparison tells them apart
    other = _still(served.scene.path, tmp_path, time, **(still | {"sky_colour": "preetham"
                   if still.get("sky_colour") == "none" else "none"}))
    assert np.abs(other.astype(int) - expected.astype(int)).max() > 2
    note = browser.find_element("id", "sunnote").text
    assert ("sharp" in note) if page.get("sun", True) else "sharp" not in note


def test_two_browsers_at_once(served, browser, tmp_path):
    other = browser_or_skip()
    try:
        _open(browser, served.url)
        _open(other, served.url)
        browser.execute_script("window.povskyView.set({b: 0.8}); "
                               "window.povskyView.setTime('09:00')")
        other.execute_script("window.povskyView.set({b: 0.2}); "
                             "window.povskyView.setTime('16:00')")
        for driver in (browser, other):
            got = _call(driver, "waitSharp")
            assert got == "ok", _why(driver, got)
        for driver, time, b in ((browser, "09:00", 0.8), (other, "16:00", 0.2)):
            diff = np.abs(_pixels(driver).astype(int)
                          - _still(served.scene.path, tmp_path, time, cloudiness=b).astype(int))
            assert diff.max() <= 2
    finally:
        other.quit()


def test_arrow_keys_step_the_time(served, browser):
    from selenium.webdriver.common.keys import Keys

    _open(browser, served.url)
    browser.execute_script("window.povskyView.setTime('12:00')")
    body = browser.find_element("tag name", "body")
    body.send_keys(Keys.ARROW_RIGHT)
    body.send_keys(Keys.ARROW_RIGHT)
    body.send_keys(Keys.SHIFT, Keys.ARROW_LEFT)
    state = browser.execute_script("return window.povskyView.state()")
    assert state["minute"] == 12 * 60 + 9
    got = _call(browser, "waitSharp")
    assert got == "ok", _why(browser, got)
    assert browser.find_element("id", "clock").text == "12:09"


def test_a_bake_broken_under_the_page_is_a_clear_message(day_bake, browser, tmp_path):
    bake = copy_bake(day_bake, tmp_path)
    server = api.view(bake, wait=False, render=False, date=PLACE["date"])
    try:
        manifest = json.loads((bake / "manifest.json").read_text())
        (bake / manifest["sun"]["direct"][0]["file"]).unlink()  # deleted while serving
        browser.get(server.url)
        assert _call(browser, "waitLoaded").startswith("error")
        text = browser.find_element("id", "error").text
        assert text.startswith("povsky view: ") and "is missing" in text
        assert "povsky bake" in text  # says what to do
    finally:
        server.close()


_DRAG = """const done = arguments[arguments.length - 1];
const times = arguments[0];
const before = window.povskyView.state().counts;
let i = 0;
const step = () => {
  if (i < times.length) {
    window.povskyView.setTime(times[i++]);
    requestAnimationFrame(step);
    return;
  }
  const canvas = document.getElementById("canvas");
  const buffer = [canvas.width, canvas.height, canvas.getBoundingClientRect().width];
  const state = window.povskyView.state();
  const moving = window.povskyView.pixels();  // the frame shown as the drag ends
  done({before, after: window.povskyView.state().counts, moving, state, buffer});
};
requestAnimationFrame(step);"""


def test_a_moving_slider_blends_key_rows_and_rests_on_the_exact_still(served, browser,
                                                                      tmp_path):
    """While the time moves the page blends two precomposed key rows (not the full sum);
    once it rests it shows the exact frame, what ``povsky still`` writes, within 2/255; and
    the blends miss the exact sums of the day's table by a few 255ths at most."""
    _open(browser, served.url)
    browser.execute_script("window.povskyView.set({b: 0.5})")
    assert _call(browser, "waitLoaded") == "ok"
    # the day's key rows, as the page composes them while it idles (a drag that jumps from
    # one pair of key rows to the next sums the frames whose rows are missing instead)
    assert _call(browser, "precomposeAll") == "ok"
    # the rest frame of the change drawn before the drag starts (its exact frame is fetched
    # asynchronously: drawn during the drag it would count as a full sum there)
    assert _call(browser, "waitSharp") == "ok", _why(browser, "waitSharp")
    browser.execute_async_script("const done = arguments[arguments.length - 1];"
                                 "requestAnimationFrame(() => requestAnimationFrame(done));")
    # a drag over the late morning, ending at a time the bake has no direct-sun image of
    got = browser.execute_async_script(_DRAG, ["10:05", "10:40", "11:15", "11:50", "12:25",
                                               "12:55", "13:20", "13:22"])
    state = got["state"]
    assert state["canPrecompose"] and state["motion"]["mode"] == "blend"
    assert got["after"]["blend"] - got["before"]["blend"] >= 6  # the moving frames blended
    assert got["after"]["full"] == got["before"]["full"]  # and not summed in full
    assert not state["sharp"]
    moving = np.frombuffer(base64.b64decode(got["moving"]), np.uint8).reshape(48, 64, 3)
    assert _call(browser, "waitSharp") == "ok", _why(browser, "waitSharp")
    rested = _pixels(browser)
    expected = _still(served.scene.path, tmp_path, "13:22", cloudiness=0.5)
    diff = np.abs(rested.astype(int) - expected.astype(int))
    assert diff.max() <= 2, f"max {diff.max()}/255"
    # the moving frame had the nearest baked sun (13:00): not yet the exact still
    assert np.abs(moving.astype(int) - expected.astype(int)).max() > 2
    # the blends against the exact sums at every 5-minute row of the day
    error = browser.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "window.povskyView.interpolationError(1).then(done, (e) => done(String(e)));")
    assert isinstance(error, dict), error
    assert error["rows"] > 50 and error["keys"] < error["rows"]
    assert error["max"] <= 6 and error["over2"] < 1e-3, error
    # the same drag with moving frames at half resolution (software GL's default from
    # 640x480; ?movescale=0.5): said on the status line while moving, not at rest
    _half_resolution_moves_and_rests_exact(browser)


def _half_up(img: np.ndarray, shift: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """The image box-averaged over 2x2 pixels and scaled up again bilinearly (pixel centres
    mapped, edges clamped), optionally shifted by ``shift`` low pixels (rows, columns)."""
    h, w = img.shape[0] // 2, img.shape[1] // 2
    low = img[:2 * h, :2 * w].astype(float).reshape(h, 2, w, 2, 3).mean((1, 3))

    def axis(n, m, s):
        x = (np.arange(n) + 0.5) / 2 - 0.5 + s
        lo = np.clip(np.floor(x).astype(int), 0, m - 1)
        return lo, np.clip(lo + 1, 0, m - 1), np.clip(x - np.floor(x), 0, 1)

    y0, y1, fy = axis(img.shape[0], h, shift[0])
    x0, x1, fx = axis(img.shape[1], w, shift[1])
    fx = fx[None, :, None]
    top = low[y0][:, x0] * (1 - fx) + low[y0][:, x1] * fx
    bottom = low[y1][:, x0] * (1 - fx) + low[y1][:, x1] * fx
    return top * (1 - fy)[:, None, None] + bottom * fy[:, None, None]


def _half_resolution_moves_and_rests_exact(browser) -> None:
    """Moving frames at half resolution say so while the time moves and not once it rests
    (then drawn into the full-size buffer again); the moving frame is the rest frame at half
    resolution scaled up, aligned (not shifted by a pixel)."""
    browser.execute_script("window.povskyView.configure({scale: 0.5})")
    assert _call(browser, "precomposeAll") == "ok"
    got = browser.execute_async_script(_DRAG, ["10:05", "11:30", "12:40", "13:55", "15:00"])
    state = got["state"]
    assert state["moving"]["factor"] == 2 and state["moving"]["size"] == [32, 24]
    assert state["lastFrame"] == {"how": "blend", "factor": 2}, state["lastFrame"]
    assert "half resolution (32x24)" in state["status"], state["status"]
    # drawn into a 32x24 drawing buffer the page shows as large as the rest frame (CSS)
    assert got["buffer"][:2] == [32, 24], got["buffer"]
    moving = np.frombuffer(base64.b64decode(got["moving"]), np.uint8).reshape(48, 64, 3)
    assert _call(browser, "waitSharp") == "ok", _why(browser, "waitSharp")
    shown = _pixels(browser)  # the frame drawn at rest (15:00: a baked time)
    rested = browser.execute_script("return window.povskyView.state()")
    assert rested["lastFrame"] == {"how": "full", "factor": 1}
    assert "half resolution" not in rested["status"], rested["status"]
    assert browser.execute_script(
        "const c = document.getElementById('canvas');"
        "return [c.width, c.height, c.getBoundingClientRect().width]") == [64, 48, got["buffer"][2]]
    # the moving frame (15:00's own sun) is the rest frame at half resolution: closer to it
    # than the same shifted half a low pixel any way, and closer than to the full frame
    err = {sh: np.abs(moving - _half_up(shown, sh)).mean()
           for sh in [(0, 0), (0.5, 0), (-0.5, 0), (0, 0.5), (0, -0.5)]}
    shifted = min(v for sh, v in err.items() if sh != (0, 0))
    assert err[(0, 0)] < 0.7 * shifted and err[(0, 0)] < 8, err  # 64x48: 4.8 against 9.3
    assert np.abs(moving.astype(int) - shown.astype(int)).mean() > err[(0, 0)]
