"""Benchmark ``povsky view``: frames composed per second while the time slider moves, and the
latency from a new time to its sharp sun image, in headless chromium's software GL.

For each size the bundled interior is baked for a day (draft, a frame an hour; kept in
``--cache`` so a second run renders nothing), served by :func:`povsky.api.view`, and opened in
Debian's chromium (``--headless=new --use-angle=swiftshader``, Selenium + chromium-driver):

* ``modes``: for each way the page composes a moving frame (``povskyView.configure``):
  ``full``, every layer of non-zero weight and the exact sky summed per frame (the table's
  rows interpolated); ``blend-cold``, the blend of the two precomposed key rows around the
  time plus the direct-sun image, with no key row composed yet (each composed when the time
  first reaches it); ``blend-warm``, with every key row composed (``precompose_ms``: all of
  them at once, as the page does while it idles after loading), each with key rows at the
  canvas's resolution (``scale: 1``); where the page's default moving resolution is lower
  (software GL from 640x480: half), ``low-cold`` and ``low-warm``: the same at that
  resolution, as the page composes moving frames (``moving.js``), scaled up by the page:

  * ``fps``: the page's ``povskyView.bench(ms)`` (the modes interleaved, one run of each a
    round, ``--runs`` rounds): for ``ms`` milliseconds, at every
    ``requestAnimationFrame`` the time moves on (sunrise to sunset over the run, as a slider
    drag: the nearest direct-sun image), one frame is composed and one pixel read back (so
    the frame was really composed, not only queued); frames / seconds. Best and median of
    ``--runs`` runs.
  * ``compose_ms``: the page's ``composeMs(20)``: frames drawn back to back, each read back
    (one pixel), median milliseconds: the shader's cost without the page's own compositing.
* ``interpolation_error``: the page's ``interpolationError(stride)``: at every (``--stride``)
  5-minute row of the day's table that is not a key row, the moving frame there
  (the key rows' blend) against that row's exact sum (what the page shows at rest), the same
  direct-sun image and exposure, after tone mapping: the largest per-channel difference over
  the day (of 255), the mean, the share of channels off by more than 2/255; ``low_error``:
  the same for the page's lower moving resolution (scaled up bilinearly in GL).
* ``--profile``: only where a moving frame's time goes, at each size (docs/view.md).
* ``day_tables``: seconds of a new date's day table as the page asks for it (``/api/day``
  through the server's route: computed, cached as JSON), two dates, the first right after the
  server started; ``--day-tables``: only that (no browser), four dates, for both bundled
  scenes (the outdoor one sees much sky: the exact sky's exposure term was what grew with
  the pixels, docs/view.md).
* ``compositing``: chromium composites the page through SwiftShader by default; with
  ``--disable-gpu-compositing`` on the CPU (WebGL itself stays on SwiftShader), which on this
  machine gave about 3x the frame rate (each visible change of the page cost ~60-90 ms of
  SwiftShader compositing).  Both are measured.
* ``latency``: ``setTime`` to a time the bake has no direct-sun image of, until the page shows
  that time's own image (``waitSharp``: the slider's rest delay, the exact frame fetched, the
  render queued, POV-Ray's render, the bake re-read, the image uploaded and blended in);
  ``latency_parts`` splits it on the page's clock, ``render_seconds`` is the render's part
  as the server measured it.  Also ``latency_baked``: to a time the bake has (the exact
  frame and no render).

The machine is shared (2 cores, several agents): numbers are noisy; compare within one run.
Run: ``.venv/bin/python bench/bench_view.py [--quick] [--day-tables] [--sky-colour none]
[--json out.json]``;
``--quick`` (the suite's smoke run): 96x72, software compositing, one 1-second run per mode,
the error at every fourth row.
"""

from __future__ import annotations

import argparse
import atexit
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import quick  # noqa: E402  (bench/quick.py: the shared --quick option)

from povsky import api  # noqa: E402
from povsky.resources import bundled_scene  # noqa: E402

#: new dates for the day tables (none is the bake's own, PLACE's)
DAY_DATES = ("2026-03-10", "2026-09-02", "2026-12-01", "2026-04-15")
#: --day-tables: the bundled scenes (the outdoor one sees much more sky)
DAY_SCENES = ("interior.pov", "outdoor.pov")
#: --quick: a smoke run (a tiny bake, kept in --cache; one short run per mode)
QUICK = {"sizes": "96x72", "compositing": "software", "ms": 1000, "runs": 1, "stride": 4}
PLACE = {"date": "2026-06-21", "lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
_ASYNC = """const done = arguments[arguments.length - 1];
{call}.then((r) => done(r === true ? "ok" : r), (e) => done("error: " + e.message));"""


#: chromium's own compositing of the page through SwiftShader (its default with
#: --use-angle=swiftshader), or in software (Skia on the CPU; WebGL stays on SwiftShader)
COMPOSITING = {"gpu": (), "software": ("--disable-gpu-compositing",)}


def browser(compositing: str = "gpu"):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1400,1000",
                *COMPOSITING[compositing]):
        options.add_argument(arg)
    options.binary_location = shutil.which("chromium") or "/usr/bin/chromium"
    # chromium keeps unix sockets in its profile and TMPDIR, whose paths must stay under ~108
    # bytes: a long TMPDIR (the suite gives each bench its own) made it exit at start-up
    profile = tempfile.mkdtemp(prefix="povsky-chrome-", dir="/tmp")
    atexit.register(shutil.rmtree, profile, True)
    options.add_argument(f"--user-data-dir={profile}")
    for attempt in range(3):  # a loaded machine sometimes loses a chromium start-up
        try:
            driver = webdriver.Chrome(
                options=options, service=Service(shutil.which("chromedriver") or "chromedriver",
                                                 env={**os.environ, "TMPDIR": "/tmp"}))
            break
        except Exception:
            if attempt == 2:
                raise
            time.sleep(2.0)
    driver.set_script_timeout(600)
    return driver


def call(driver, js: str):
    return driver.execute_async_script(_ASYNC.format(call=js))


def baked(cache: Path, size: str, name: str = "interior.pov") -> tuple[Path, float]:
    folder = cache / (size if name == "interior.pov" else f"{size}-{Path(name).stem}")
    folder.mkdir(parents=True, exist_ok=True)
    scene = folder / name
    if not scene.exists():
        shutil.copy(bundled_scene(name), scene)
    t = time.perf_counter()
    job = api.bake(scene, size=size, step=60, basis="steerable", **PLACE)  # the view's basis
    return Path(job.directory), time.perf_counter() - t


def day_tables(bake_dir: Path, sky_colour: str, dates=DAY_DATES) -> dict:
    """Seconds of each new date's day table as the page asks for it (``/api/day``, the
    server's route: computed, cached, JSON), the first right after the server started (its
    direct-sun images' samples read then), then the others."""
    server = api.view(bake_dir, wait=False, render=False, date=PLACE["date"],
                      sky_colour=sky_colour)
    seconds = []
    try:
        for date in dates:
            t = time.perf_counter()
            status, _, body = server.route("GET", f"/api/day?date={date}&b=0.5", None,
                                           "127.0.0.1")
            seconds.append(time.perf_counter() - t)
            if status != 200:
                raise SystemExit(f"bench_view: /api/day?date={date}: {status} {body[:200]!r}")
        rows = len(json.loads(body)["frames"])
    finally:
        server.close()
    return {"dates": list(dates), "rows": rows, "seconds": [round(v, 3) for v in seconds],
            "first": round(seconds[0], 3), "median": round(statistics.median(seconds), 3),
            "max": round(max(seconds), 3), "load_average": round(os.getloadavg()[0], 2)}


def day_table_rows(sizes: list[str], cache: Path, sky_colour: str) -> list[dict]:
    """``--day-tables``: :func:`day_tables` of both bundled scenes at each size (no browser)."""
    rows = []
    for size in sizes:
        for name in DAY_SCENES:
            bake_dir, bake_seconds = baked(cache, size, name)
            rows.append({"size": size, "scene": name, "bake_seconds": round(bake_seconds, 2)}
                        | day_tables(bake_dir, sky_colour))
    return rows


def unbaked_time(server, start_minute: int) -> str:
    """A time of the afternoon whose direct sun the bake has not rendered yet."""
    for m in range(start_minute, 17 * 60):
        t = f"{m // 60:02d}:{m % 60:02d}"
        _, known = server.scene.sun_at(date=PLACE["date"], time=t)
        if not known:
            return t
    raise SystemExit("bench_view: no unbaked time left in the afternoon; clear --cache")


#: how the page composes a moving frame (``povskyView.configure``): every layer per frame
#: (``full``), or the blend of two precomposed key rows, first with none composed yet (``cold``:
#: each composed as the time reaches it) and then with all of them (``warm``, the page's state
#: once it has idled after loading or a change)
MODES = {"full": {"mode": "full", "scale": 1},
         "blend-cold": {"mode": "blend", "idle": False, "clear": True, "scale": 1},
         "blend-warm": {"mode": "blend", "idle": False, "scale": 1}}
#: the page's default moving frames where they are not the canvas's own size (software GL
#: from 640x480: half resolution, scaled up): cold and warm as above
LOW = {"low-cold": {"mode": "blend", "idle": False, "clear": True, "scale": None},
       "low-warm": {"mode": "blend", "idle": False, "scale": None}}


#: ``--profile``: where a moving frame's time goes, in the page (its compositor and table
#: through ``povskyView.internals()``): each GL step drawn back to back and read back (one
#: pixel), the least of n milliseconds; then frames per second of requestAnimationFrame loops
#: drawing one thing a frame (the time moving over the day, one pixel read back a frame)
_PROFILE = """const done = arguments[arguments.length - 1];
const V = window.povskyView;
const I = V.internals();
(async () => {
  const comp = I.comp, day = I.day, gl = comp.gl;
  V.configure({ idle: false, scale: 1 });
  const out = { size: [comp.width, comp.height], renderer: comp.software ? "software" : "gpu" };
  const px = new Uint8Array(4);
  const sync = () => gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
  const frameAt = (m) => { const r = I.interpolated(m); return { weights: r.weights,
    colour: r.colour, directA: r.direct, directB: null, blend: 0, sun: r.sun, clear: r.clear,
    overcast: r.overcast, chroma: r.chroma, sky_fix: r.sky_fix, exposure: r.exposure,
    curve: "aces", sky: true, minute: m }; };
  const least = (fn, n = 9) => { const ts = []; for (let i = 0; i < n; i++) {
    const t = performance.now(); fn(); sync(); ts.push(performance.now() - t); }
    return +Math.min(...ts).toFixed(2); };
  const mid = (day.sunrise_minute + day.sunset_minute) / 2 + 2.5;
  const f = frameAt(mid);
  const blend = (g, scaled = true) => { const k = I.keyRows(g.minute);
    const [a, b] = [I.ensureKey(k.a), I.ensureKey(k.b)];
    if (scaled) comp.drawBlend(a, b, k.t, g);
    else { comp.low.finish = () => gl.viewport(0, 0, comp.width, comp.height);
      comp.drawBlend(a, b, k.t, g); delete comp.low.finish; } };
  const ms = {};
  ms.readback_1px = least(() => {});
  ms.clear = least(() => gl.clear(gl.COLOR_BUFFER_BIT));
  ms.full_sum = least(() => comp.draw(f), 5);
  ms.key_row = least(() => { comp.clearKeys(); I.ensureKey(I.keyRows(mid).a); }, 5);
  ms.blend = least(() => blend(f));
  ms.blend_no_sun = least(() => blend({ ...f, colour: 0 }));
  ms.blend_one_key = least(() => comp.drawBlend(I.ensureKey(I.keyRows(mid).a),
    I.ensureKey(I.keyRows(mid).a), 0, { ...f, colour: 0 }));
  V.configure({ scale: 0.5 });
  comp.cssUpscale = false;
  ms.half_key_row = least(() => { comp.clearKeys(); I.ensureKey(I.keyRows(mid).a); }, 5);
  ms.half_sum = least(() => comp.drawMoving(f), 5);
  ms.half_blend_gl_upscaled = least(() => blend(f));
  ms.half_blend_not_upscaled = least(() => blend(f, false));
  ms.gl_upscale = least(() => comp.low.finish());
  out.ms = ms;
  const loop = (body, ms = 2500) => new Promise((res) => {
    let n = 0; let start = null;
    const step = (now) => {
      if (start === null) start = now;
      if (now - start >= ms) { res(+(n / ((now - start) / 1000)).toFixed(1)); return; }
      body(frameAt(day.sunrise_minute + (day.sunset_minute - day.sunrise_minute)
        * ((now - start) / ms)), n); sync(); n++;
      requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  });
  await V.precomposeAll();
  const fps = {};
  for (let rep = 0; rep < 2; rep++) {
    const r = (k, v) => { fps[k] = Math.max(fps[k] || 0, v); };
    V.configure({ scale: 1 });
    await V.precomposeAll();
    r("clear", await loop((g, n) => { gl.clearColor(n % 2 ? 0.1 : 0.2, 0.2, 0.3, 1);
      gl.clear(gl.COLOR_BUFFER_BIT); }));
    r("blend", await loop((g) => blend(g)));
    V.configure({ scale: 0.5 });
    await V.precomposeAll();
    comp.cssUpscale = false;
    r("half_blend_gl_upscale", await loop((g) => blend(g)));
    comp.cssUpscale = true;
    r("half_blend_css_upscale", await loop((g) => blend(g)));
  }
  out.fps_best_of_2 = fps;
  V.configure({ scale: null });
  done(out);
})().catch((e) => done("error: " + e.message));"""


def profile(size: str, cache: Path, driver) -> dict:
    """``--profile``: the page's GL steps (ms) and animation loops (frames/s) at ``size``."""
    bake_dir, _ = baked(cache, size)
    server = api.view(bake_dir, wait=False, date=PLACE["date"])
    try:
        driver.get(server.url)
        assert call(driver, "window.povskyView.waitLoaded(300000)") == "ok"
        got = driver.execute_async_script(_PROFILE)
    finally:
        server.close()
    if isinstance(got, str):
        raise SystemExit(f"bench_view --profile: {got}")
    return got | {"load_average": os.getloadavg()[0]}


def interpolation_error(driver, stride: int, chunk: int = 12) -> dict:
    """The page's ``interpolationError`` over the day's table, ``chunk`` rows a call (a call
    must answer within the driver's two minutes on a loaded machine), merged."""
    parts = []
    first = 0
    while True:
        got = call(driver, f"window.povskyView.interpolationError({stride}, {first}, "
                           f"{first + chunk * stride})")
        parts.append(got)
        first += chunk * stride
        if first >= got["tableRows"]:
            break
    rows = sum(p["rows"] for p in parts)
    worst = max(parts, key=lambda p: p["max"])
    return {"max": worst["max"], "worst": worst["worst"], "where": worst["where"],
            "mean": sum(p["mean"] * p["rows"] for p in parts) / max(rows, 1),
            "over2": sum(p["over2"] * p["rows"] for p in parts) / max(rows, 1), "rows": rows,
            "keys": parts[0]["keys"], "table_rows": parts[0]["tableRows"],
            "key_step_max": parts[0]["keyStep"], "tolerance": parts[0]["tolerance"]}


def measure(size: str, cache: Path, ms: int, runs: int, driver,
            sky_colour: str = "preetham", stride: int = 1) -> dict:
    bake_dir, bake_seconds = baked(cache, size)
    tables = day_tables(bake_dir, sky_colour, DAY_DATES[:2])
    server = api.view(bake_dir, wait=False, date=PLACE["date"], sky_colour=sky_colour)
    rows = {}
    try:
        t = time.perf_counter()
        driver.get(server.url)
        assert call(driver, "window.povskyView.waitLoaded(300000)") == "ok"
        load = time.perf_counter() - t
        st = driver.execute_script("return window.povskyView.state()")
        default_factor = st["moving"]["factor"]
        modes = MODES | (LOW if default_factor > 1 else {})
        errors = {}
        # the modes interleaved, one run of each a round (the machine's load changes by the
        # minute: each mode sees the same), best and median over the rounds
        fps: dict[str, list[float]] = {mode: [] for mode in modes}
        compose: dict[str, list[float]] = {mode: [] for mode in modes}
        for _ in range(runs):
            for mode, config in modes.items():
                driver.execute_script("window.povskyView.configure(arguments[0])", config)
                row = rows.setdefault(mode, {})
                if mode.endswith("-warm"):
                    row["precompose_ms"] = round(
                        call(driver, "window.povskyView.precomposeAll()"), 1)
                fps[mode].append(call(driver, f"window.povskyView.bench({ms})")["fps"])
                compose[mode].append(call(driver, "window.povskyView.composeMs(20)"))
        for mode in modes:
            driver.execute_script("window.povskyView.configure(arguments[0])", modes[mode])
            st = driver.execute_script("return window.povskyView.state()")
            rows[mode] |= {"fps_runs": [round(v, 1) for v in fps[mode]],
                           "fps_best": round(max(fps[mode]), 1),
                           "fps_median": round(statistics.median(fps[mode]), 1),
                           "compose_ms_median": round(statistics.median(compose[mode]), 1),
                           "factor": st["moving"]["factor"], "moving_size": st["moving"]["size"]}
            if mode.endswith("-warm"):
                call(driver, "window.povskyView.precomposeAll()")
                rows[mode]["keys"] = driver.execute_script(
                    "return window.povskyView.state()")["keys"]
                errors[mode.split("-")[0]] = interpolation_error(driver, stride)
        driver.execute_script("window.povskyView.configure({mode: 'blend', idle: true, "
                              "scale: null})")
        # latency to a time the bake has (no render), then to one it lacks
        driver.execute_script("window.povskyView.setTime('15:00')")
        t = time.perf_counter()
        assert call(driver, "window.povskyView.waitSharp(300000)") == "ok"
        latency_baked = time.perf_counter() - t
        when = unbaked_time(server, 14 * 60 + 1)
        t = time.perf_counter()
        driver.execute_script("window.povskyView.setTime(arguments[0])", when)
        got = call(driver, "window.povskyView.waitSharp(300000)")
        latency = time.perf_counter() - t
        assert got == "ok", got
        render = server.renders.status(f"{PLACE['date']} {when}")
        state = driver.execute_script("return window.povskyView.state()")
    finally:
        server.close()
    tm = state["timing"]

    def part(a: str, b: str) -> float | None:
        return round((tm[b] - tm[a]) / 1000, 3) if a in tm and b in tm else None

    return {"size": size, "width": state["width"], "height": state["height"],
            "layers": len(server.scene.layer_names), "bake_seconds": round(bake_seconds, 2),
            "page_load_seconds": round(load, 2), "default_moving_factor": default_factor,
            "modes": rows, "interpolation_error": errors["blend"],
            "low_error": errors.get("low"),
            "latency_baked_seconds": round(latency_baked, 3), "unbaked_time": when,
            "latency_seconds": round(latency, 3),
            # the page's own clock: slider rest + exact frame, the render (queued, POV-Ray,
            # the bake re-read, seen by the page's poll), the image fetched and uploaded, the
            # blend in
            "latency_parts": {"to_render_request": part("set", "asked"),
                              "render_seen_done": part("asked", "rendered"),
                              "fetch_upload": part("rendered", "uploaded"),
                              "blend_in": part("uploaded", "blended")},
            "render_seconds": render.get("seconds"), "render_state": render.get("state"),
            "day_tables": tables}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", default="320x240,640x480")
    parser.add_argument("--cache", type=Path, default=Path("out/bench_view"),
                        help="where the bakes are kept between runs")
    parser.add_argument("--sky-colour", default="preetham", choices=("preetham", "none"),
                        help="the page's colour model (per-channel weights and the coloured "
                             "exact sky, or the grey sky)")
    parser.add_argument("--compositing", default="software,gpu",
                        help="chromium's page compositing: software (--disable-gpu-compositing)"
                             ", gpu (SwiftShader, chromium's default) or both")
    parser.add_argument("--ms", type=int, default=5000, help="milliseconds of a frame-rate run")
    parser.add_argument("--runs", type=int, default=3, help="frame-rate runs per size and mode")
    parser.add_argument("--stride", type=int, default=1,
                        help="the blends' error at every stride-th row of the day's table")
    parser.add_argument("--json", type=Path, default=None, help="also write the JSON here")
    parser.add_argument("--profile", action="store_true",
                        help="only where a moving frame's time goes (GL steps in ms, animation "
                             "loops in frames/s) at each size, software compositing")
    parser.add_argument("--day-tables", action="store_true",
                        help="only the day tables' seconds for new dates (/api/day, no "
                             "browser), of both bundled scenes at each size")
    args = quick.parse_args(parser, QUICK)
    if args.day_tables:
        out = day_table_rows(args.sizes.split(","), args.cache, args.sky_colour)
        print(json.dumps(out, indent=1))
        if args.json:
            args.json.write_text(json.dumps(out, indent=1) + "\n")
        print(f"\n{'size':>8} {'scene':>12} {'rows':>5} {'first s':>8} {'median s':>9} "
              f"{'max s':>6} {'load':>5}")
        for r in out:
            print(f"{r['size']:>8} {r['scene']:>12} {r['rows']:>5} {r['first']:>8} "
                  f"{r['median']:>9} {r['max']:>6} {r['load_average']:>5}")
        return
    if args.profile:
        driver = browser("software")
        try:
            out = {size: profile(size, args.cache, driver) for size in args.sizes.split(",")}
        finally:
            driver.quit()
        print(json.dumps(out, indent=1))
        if args.json:
            args.json.write_text(json.dumps(out, indent=1) + "\n")
        sizes = list(out)
        for part in ("ms", "fps_best_of_2"):
            print(f"\n{part:>24} " + " ".join(f"{s:>9}" for s in sizes))
            for k in out[sizes[0]][part]:
                print(f"{k:>24} " + " ".join(f"{out[s][part][k]:>9}" for s in sizes))
        return
    ms, runs = args.ms, args.runs
    rows = []
    version = None
    for compositing in args.compositing.split(","):
        driver = browser(compositing)
        try:
            version = driver.capabilities.get("browserVersion")
            for size in args.sizes.split(","):
                rows.append(measure(size, args.cache, ms, runs, driver, args.sky_colour,
                                    args.stride)
                            | {"compositing": compositing, "sky_colour": args.sky_colour})
        finally:
            driver.quit()
    result = {"benchmark": "povsky view", "browser": f"chromium {version} headless, "
              "SwiftShader (software GL)", "quick": args.quick, "run_ms": ms, "runs": runs,
              "note": "shared 2-core machine: noisy", "rows": rows}
    print(json.dumps(result, indent=2))
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    print(f"\n{'compositing':>11} {'size':>8} {'moving frame':>12} {'fps best':>9} "
          f"{'fps median':>11} {'compose ms':>11}")
    for r in rows:
        for mode, m in r["modes"].items():
            print(f"{r['compositing']:>11} {r['size']:>8} {mode:>12} {m['fps_best']:>9} "
                  f"{m['fps_median']:>11} {m['compose_ms_median']:>11}")
    print(f"\n{'compositing':>11} {'size':>8} {'moving':>7} {'keys':>5} "
          f"{'err max/255':>11} {'mean':>6} {'>2/255':>8}")
    for r in rows:
        for name in ("interpolation_error", "low_error"):
            e = r[name]
            if e is None:
                continue
            how = "blend" if name == "interpolation_error" else f"1/{r['default_moving_factor']}"
            print(f"{r['compositing']:>11} {r['size']:>8} {how:>7} {e['keys']:>5} "
                  f"{e['max']:>11} {e['mean']:>6.3f} {e['over2']:>8.1e}")
    print(f"\n{'compositing':>11} {'size':>8} {'sharp sun s':>12} {'(render s)':>10} "
          f"{'baked time s':>13} {'day table s':>12}")
    for r in rows:
        print(f"{r['compositing']:>11} {r['size']:>8} {r['latency_seconds']:>12} "
              f"{r['render_seconds'] or '-':>10} {r['latency_baked_seconds']:>13} "
              f"{r['day_tables']['max']:>12}")


if __name__ == "__main__":
    main()
