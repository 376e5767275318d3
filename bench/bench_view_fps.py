"""Benchmark the ``povsky view`` page's moving frames: frames per second at 320x240 and 640x480
in headless chromium with software WebGL (SwiftShader), with chromium's default compositing
(the page composited through SwiftShader too: what a user's ``--headless=new
--use-angle=swiftshader --enable-unsafe-swiftshader`` gives) and with
``--disable-gpu-compositing`` (the page composited on the CPU), in one run.

For each size the bundled interior's day bake (``bench_view.py``'s, kept in ``--cache``) is
served and opened in both browsers; the key rows are composed first (the page's state once it
has idled after loading); then, the browsers and sizes interleaved round by round:

* ``bench_fps``: the page's ``povskyView.bench(ms)``: a moving frame at every animation frame
  while the time crosses the day, one pixel read back each (the frame really composed);
* ``play_fps``: the page's own loop playing the day (the play button) for ``ms``: the page's
  frame meter (``moving.js``: FrameMeter, the interval between animation frames that both
  drew a moving frame) and the line the page shows when that is below 24 (``notice``);
* ``compose_ms``: ``povskyView.composeMs(20)``: one moving frame drawn and waited for,
  median milliseconds: the page's own share of a frame;
* ``change_fps``: an animation loop in the same page that only changes a small element's
  colour each frame (no WebGL): what the browser's compositing alone allows;
* ``idle_fps``: an animation loop that changes nothing (the frame pacing).

The machine is shared (2 cores, other agents' tests): numbers move with the load (each row
says its load average); compare within a run.
Run: ``.venv/bin/python bench/bench_view_fps.py [--quick] [--sizes 320x240,640x480]
[--ms 3000] [--runs 2] [--json out.json]``; ``--quick`` (the suite's smoke run): 96x72, one
half-second run of each, one browser (``--disable-gpu-compositing``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import bench_view  # noqa: E402  (the bake, the browser and the page's calls)
import quick  # noqa: E402  (bench/quick.py: the shared --quick option)

from povsky import api  # noqa: E402

QUICK = {"sizes": "96x72", "ms": 500, "runs": 1, "compositing": "software"}
#: the page's goal (main.js motion.fpsGoal)
GOAL = 24

#: an animation loop of ms milliseconds in the page: "change" sets a small element's colour
#: each frame (a visible change, no WebGL), "idle" changes nothing; frames per second
_LOOP = """const done = arguments[arguments.length - 1];
const [ms, what] = [arguments[0], arguments[1]];
const el = document.getElementById("clock");
let n = 0; let start = null;
const step = (now) => {
  if (start === null) start = now;
  if (now - start >= ms) { done(n / ((now - start) / 1000)); return; }
  if (what === "change") el.style.color = n % 2 ? "#ddd" : "#dde";
  n++;
  requestAnimationFrame(step);
};
requestAnimationFrame(step);"""


def play(driver, ms: int) -> dict:
    """The page's own loop playing the day for ``ms``: its frame meter and notice."""
    driver.execute_script("window.povskyView.configure({fpsGoal: arguments[0]});"
                          "document.getElementById('play').click()", GOAL)
    time.sleep(ms / 1000)
    st = driver.execute_script("return window.povskyView.state()")
    driver.execute_script("document.getElementById('play').click()")
    return {"fps": st["fps"] and round(st["fps"]["fps"], 1),
            "compose_ms": st["fps"] and st["fps"]["composeMs"], "notice": st["fpsNote"]}


def open_page(driver, url: str) -> dict:
    driver.get(url)
    assert bench_view.call(driver, "window.povskyView.waitLoaded(300000)") == "ok"
    driver.execute_script("window.povskyView.configure({mode: 'blend', idle: false, "
                          "scale: null})")
    bench_view.call(driver, "window.povskyView.precomposeAll()")
    return driver.execute_script(
        "const gl = window.povskyView.internals().comp.gl;"
        "const e = gl.getExtension('WEBGL_debug_renderer_info');"
        "return {renderer: String(gl.getParameter(e ? e.UNMASKED_RENDERER_WEBGL : gl.RENDERER)),"
        " moving: window.povskyView.state().moving}")


def measure(sizes: list[str], compositings: list[str], cache: Path, ms: int,
            runs: int) -> list[dict]:
    servers = {}
    drivers = {}
    rows: dict[tuple[str, str], dict] = {}
    try:
        for size in sizes:
            bake_dir, _ = bench_view.baked(cache, size)
            servers[size] = api.view(bake_dir, wait=False, render=False,
                                     date=bench_view.PLACE["date"])
        for comp in compositings:
            drivers[comp] = bench_view.browser(comp)
        for _ in range(runs):
            for size in sizes:
                for comp, driver in drivers.items():
                    row = rows.setdefault((size, comp), {
                        "size": size, "compositing": comp,
                        "flags": " ".join(bench_view.COMPOSITING[comp]) or "(default)",
                        "bench_fps": [], "play_fps": [], "compose_ms": [], "change_fps": [],
                        "idle_fps": [], "load_average": []})
                    row |= open_page(driver, servers[size].url)
                    row["bench_fps"].append(round(bench_view.call(
                        driver, f"window.povskyView.bench({ms})")["fps"], 1))
                    got = play(driver, ms)
                    row["play_fps"].append(got["fps"])
                    row["notice"] = got["notice"]
                    row["compose_ms"].append(round(bench_view.call(
                        driver, "window.povskyView.composeMs(20)"), 1))
                    for what in ("change", "idle"):
                        row[f"{what}_fps"].append(round(
                            driver.execute_async_script(_LOOP, ms, what), 1))
                    row["load_average"].append(round(os.getloadavg()[0], 2))
    finally:
        for driver in drivers.values():
            driver.quit()
        for server in servers.values():
            server.close()
    out = []
    for row in rows.values():
        for key in ("bench_fps", "play_fps", "compose_ms", "change_fps", "idle_fps"):
            vals = [v for v in row[key] if v is not None]
            row[f"{key}_median"] = round(statistics.median(vals), 1) if vals else None
        row["bench_fps_best"] = max(row["bench_fps"])
        row["goal_met"] = row["bench_fps_median"] >= GOAL
        out.append(row)
    return out


def table(rows: list[dict]) -> str:
    lines = ["| size | compositing | bench fps (median, best) | play fps (page's meter) | "
             "compose ms | page change only fps | idle fps | load | the page's line |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['size']} | {r['flags']} | {r['bench_fps_median']}, {r['bench_fps_best']} | "
            f"{r['play_fps_median']} | {r['compose_ms_median']} | {r['change_fps_median']} | "
            f"{r['idle_fps_median']} | {max(r['load_average'])} | {r['notice'] or '-'} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", default="320x240,640x480")
    parser.add_argument("--compositing", default="gpu,software",
                        help="gpu (chromium's default: SwiftShader), software "
                             "(--disable-gpu-compositing), or both")
    parser.add_argument("--cache", type=Path, default=Path("out/bench_view"),
                        help="where the bakes are kept between runs (bench_view.py's)")
    parser.add_argument("--ms", type=int, default=3000, help="milliseconds of each run")
    parser.add_argument("--runs", type=int, default=2, help="rounds (sizes, browsers)")
    parser.add_argument("--json", type=Path, help="also write the result here")
    args = quick.parse_args(parser, QUICK)
    compositings = [c for c in args.compositing.split(",") if c]
    for c in compositings:
        if c not in bench_view.COMPOSITING:
            raise SystemExit(f"bench_view_fps: --compositing {c!r}: say gpu or software")
    t = time.perf_counter()
    rows = measure(args.sizes.split(","), compositings, args.cache, args.ms, args.runs)
    result = {"bench": "view_fps", "goal_fps": GOAL, "ms": args.ms, "runs": args.runs,
              "cores": os.cpu_count(), "seconds": round(time.perf_counter() - t, 1),
              "rows": rows}
    print(json.dumps(result, indent=1))
    print()
    print(table(rows))
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
