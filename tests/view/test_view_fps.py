"""The view page's moving frames' rate: the page measures it (moving.js, FrameMeter) and, below
its goal (``?fpsgoal=``, 24 by default), shows one line with the rate, the renderer and the
cause (bench/bench_view_fps.py measures the rates themselves)."""

from __future__ import annotations

import time

import pytest
from conftest import PLACE

from povsky import api

pytestmark = [pytest.mark.povray, pytest.mark.timeout(300)]

_NOTICE = """const done = arguments[arguments.length - 1];
import("/static/moving.js").then((m) => done([
  m.fpsNotice({fps: 9.4, frameMs: 106, composeMs: 4.2}, 24, "ANGLE (Google, Vulkan 1.3.0 "
    + "(SwiftShader Device (Subzero)), SwiftShader driver)", true),
  m.fpsNotice({fps: 12, frameMs: 83, composeMs: 70}, 24, "ANGLE (SwiftShader)", true),
  m.fpsNotice({fps: 30, frameMs: 33, composeMs: 4}, 24, "SwiftShader", true),
  m.fpsNotice({fps: 12, frameMs: 83, composeMs: 3}, 24, "NVIDIA GeForce", false),
]), (e) => done("error: " + e.message));"""


def _played(browser, url: str, seconds: float = 30.0) -> dict:
    """Open the page, play the day until the page's meter has a rate; its state."""
    browser.get(url)
    got = browser.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "window.povskyView.waitLoaded(120000).then(() => done('ok'), (e) => done(e.message))")
    assert got == "ok", got
    browser.execute_script("document.getElementById('play').click()")
    end = time.monotonic() + seconds
    state = browser.execute_script("return window.povskyView.state()")
    while time.monotonic() < end:
        state = browser.execute_script("return window.povskyView.state()")
        if state["fps"] is not None:
            break
        time.sleep(0.2)
    return state


def test_slow_moving_frames_say_the_rate_and_why(day_bake, browser):
    """An unreachable goal (?fpsgoal=1000): the line names the measured rate, the goal, the
    software renderer (WEBGL_debug_renderer_info) and what to do; it is visible."""
    server = api.view(day_bake, wait=False, render=False, date=PLACE["date"])
    try:
        state = _played(browser, server.url + "?fpsgoal=1000")
        assert state["fps"] is not None, "the page measured no frame rate in 30 s of play"
        note = state["fpsNote"]
        assert note is not None, state
        assert note.startswith("moving frames: ") and "fps (goal 1000)" in note, note
        assert "software WebGL (SwiftShader)" in note, note
        assert "a frame composes in" in note, note
        assert browser.execute_script(
            "const e = document.getElementById('fpsnote'); return !e.hidden && "
            "e.getBoundingClientRect().height > 0")
    finally:
        server.close()


def test_moving_frames_at_the_goal_show_no_line(day_bake, browser):
    """A goal every browser meets (?fpsgoal=0.5): a rate is measured and no line shows."""
    server = api.view(day_bake, wait=False, render=False, date=PLACE["date"])
    try:
        state = _played(browser, server.url + "?fpsgoal=0.5")
        assert state["fps"] is not None and state["fps"]["fps"] > 0.5, state["fps"]
        assert state["fpsNote"] is None, state["fpsNote"]
        assert browser.execute_script("return document.getElementById('fpsnote').hidden")
    finally:
        server.close()


def test_the_line_names_the_cause(day_bake, browser):
    """moving.js's fpsNotice: the browser's compositing when a frame composes in a small
    share of its interval (software GL: --disable-gpu-compositing), the frame's own cost when
    it is most of it (?movescale=0.5), nothing at or above the goal."""
    server = api.view(day_bake, wait=False, render=False, date=PLACE["date"])
    try:
        browser.get(server.url)
        compositing, composing, fast, gpu = browser.execute_async_script(_NOTICE)
    finally:
        server.close()
    assert compositing == (
        "moving frames: 9.4 fps (goal 24), software WebGL (SwiftShader): a frame composes in "
        "4.2 ms of its 106; the rest is the browser compositing the page in software GL too "
        "— start chromium with --disable-gpu-compositing, or use a browser with a GPU")
    assert "a frame composes in 70.0 ms — lower the moving resolution (?movescale=0.5)" \
        in composing, composing
    assert fast is None
    assert gpu.startswith("moving frames: 12 fps (goal 24), WebGL on NVIDIA GeForce: a frame "
                          "composes in 3.0 ms of its 83; the rest is the browser's"), gpu
