// povsky view: the page.  Loads the bake's layers once, fetches the day's weights table
// (the same Python steering code as `povsky still`), composes on the GPU (gl.js) while the
// time slider moves (the table interpolated), and when the slider rests fetches that exact
// frame and, if the bake has no direct-sun image for it, asks the server to render one
// (showing the nearest meanwhile) and blends it in when it arrives.
//
// A moving frame (the time between the table's rows) is by default the blend of two
// precomposed key rows (gl.js: every KEY_STEP minutes of the table, each composed exactly
// once, kept in an LRU cache, the missing ones composed while the page idles) plus the
// direct-sun image; ?moving=full sums every layer per frame instead (the exact
// interpolation of the table), ?keystep=N sets the key rows' spacing in minutes.  In
// software GL moving frames are composed at a lower resolution and scaled up (moving.js; at
// most 320x240 pixels: half of 640x480; ?movescale=1 keeps the canvas's own, 0.5 halves).
// After a change the missing key rows are composed as the time reaches them, at most
// motion.keyPixels pixels of them a frame (one 320x240 key row) when that completes the
// frame's pair; a frame whose key rows are not there is summed in full at the moving
// resolution.
//
// A day the bake does not serve (its table says served: false: a request-planned bake off
// its plan) is shown meanwhile as the best composite the bake has, labelled approximate with
// its estimated error, while the server renders what the day lacks into the bake in the
// background (POST /api/extend); when that is done the page fetches the day's table again
// and shows the exact frames.

import { Compositor } from "./gl.js";
import { FrameMeter, fpsNotice, rendererName } from "./moving.js";
import { array, json, ping, query, ServerError, ServerGone } from "./data.js";
import { SunPath } from "./sunpath.js";

const $ = (id) => document.getElementById(id);
const SETTLE_MS = 100; // the slider rests this long: fetch the exact frame
const BLEND_MS = 400; // the sharp sun image fades in over this long
const POLL_MS = 300;
const READOUT_MS = 150; // the readout's refresh while the time moves
const PING_MS = 2000; // how often the page asks whether the server still runs
const PING_TIMEOUT_MS = 5000; // a ping not answered this long (twice running): gone

const state = {
  date: null, minute: 720, b: 1, lamps: 1, exposure: "auto", ev: 0, curve: "aces",
  sun: true, sky: true, colour: "preetham", cie: "", playing: false, speed: 60,
};
let info = null;
let comp = null;
let day = null; // the day's table for dayKey
let dayKey = null;
let exact = null; // the exact frame of {key, minute}
let blend = null; // {from, to, start}
let shown = null; // the direct image id drawn last
let dirty = true;
let settleTimer = null;
let dayTimer = null;
let render = null; // {key, minute, state, message}
let extend = null; // the day's extension: {date, b, state, message}
let failure = null;
let failureGone = false; // the failure shown is the server gone (a ping's answer clears it)
const directClocks = new Map(); // a direct-sun image's id -> the time (HH:MM) it is of
let frameCount = 0;
let lastMove = -Infinity; // when the time last changed
let benchRunning = false;
const meter = new FrameMeter(); // the moving frames' rate (moving.js)
let ready = false; // main() finished: the page answers to its controls
const search = new URLSearchParams(location.search);
// how a moving frame is composed: "blend" (precomposed key rows) or "full" (every layer)
const motion = {
  mode: search.get("moving") === "full" ? "full" : "blend",
  keyStep: Math.max(1, Number(search.get("keystep")) || 60), // most minutes between key rows
  tolerance: Number(search.get("keytol")) || 0.01, // a blend's weight error, of the largest
  idle: true, // compose the missing key rows while the page idles
  // key rows composed at most per moving frame, in pixels (one 320x240 row, as much as the
  // frame's own full sum there; at least one row): the rest summed meanwhile
  keyPixels: Number(search.get("keypixels")) || 320 * 240,
  // moving frames below this many a second: the page says so and why (moving.js)
  fpsGoal: Number(search.get("fpsgoal")) || 24,
};
// frames drawn each way (full: exact, at rest; sum: a moving frame summed in full at the
// moving resolution; blend: of key rows), key rows made
const counts = { full: 0, sum: 0, blend: 0, precomposed: 0 };
let lastFrame = null; // how the frame shown was composed: {how, factor}
// the last new time's way to its sharp sun (performance.now() ms): the time set, the render
// asked, seen done, the exact frame and its image fetched and uploaded, the blend finished
let timing = {};

function clock(minute) {
  const m = Math.round(minute);
  return `${String(Math.floor(m / 60) % 24).padStart(2, "0")}:${String(m % 60).padStart(2, "0")}`;
}

function paramsKey() {
  return [state.date, state.b.toFixed(2), state.lamps.toFixed(2), state.sun, state.sky,
    state.colour, state.cie].join("|");
}

function dayQuery() {
  return query({ date: state.date, b: state.b.toFixed(2), lamps: state.lamps.toFixed(2),
    sun: state.sun ? 1 : 0, sky: state.sky ? 1 : 0, colour: state.colour, cie: state.cie });
}

function showError(message, isGone = false) {
  failure = message;
  failureGone = isGone;
  const box = $("error");
  box.textContent = `povsky view: ${message}`;
  box.hidden = false;
  $("status").textContent = "error";
}

function clearError() {
  if (failure == null) return;
  failure = null;
  failureGone = false;
  $("error").hidden = true;
  dirty = true;
}

/** An error of a request: the banner; the server gone also ends a pending render's note. */
function requestFailed(e) {
  const isGone = e instanceof ServerGone;
  if (isGone && render && (render.state === "waiting" || render.state === "rendering")) {
    render = { ...render, state: "gone" };
  }
  if (isGone && extend && (extend.state === "waiting" || extend.state === "rendering")) {
    extend = { ...extend, state: "gone" };
  }
  showError(e.message, isGone);
  dirty = true;
}

/** Every PING_MS: whether the server still answers (a refused connection at once; no
 * answer twice running within PING_TIMEOUT_MS); when it answers again, the banner clears. */
async function pingLoop() {
  let missed = 0;
  for (;;) {
    await new Promise((r) => setTimeout(r, PING_MS));
    try {
      await ping(PING_TIMEOUT_MS);
      missed = 0;
      if (failureGone) { clearError(); scheduleSettle(); }
    } catch (e) {
      if (!(e instanceof ServerGone)) continue; // answered, with an error: not gone
      missed++;
      if (missed >= 2 || !/no answer in/.test(e.message)) requestFailed(e);
    }
  }
}

/** The time (HH:MM) of the direct-sun image id: a row of the day's table or an exact frame
 * that is its own time, else the table's row whose sun is nearest the image's. */
function directClock(id) {
  if (id == null) return null;
  const known = directClocks.get(id);
  if (known) return known;
  const im = info && info.direct && info.direct.find((d) => d.id === id);
  if (!im || !day) return null;
  let best = null;
  let dot = -Infinity;
  for (const r of day.frames) {
    const d = r.sun[0] * im.direction[0] + r.sun[1] * im.direction[1] + r.sun[2] * im.direction[2];
    if (d > dot) { dot = d; best = r; }
  }
  return best ? `~${best.clock}` : null;
}

// -- loading ---------------------------------------------------------------------------------

async function loadLayers() {
  $("status").textContent = `loading ${info.layers.length} layers...`;
  const layers = await Promise.all(info.layers.map((l) => array(`/data/layer/${l.index}?v=${info.version}`)));
  comp.setLayers(layers.map((a) => a.data));
  comp.setSky(info.sky);
  if (info.exact_sky) {
    const [dir, tl2] = await Promise.all([array("/data/escape/direction"), array("/data/escape/tl2")]);
    comp.setEscape(dir.data, tl2.data);
  }
}

async function loadDirect(id) {
  if (id == null || comp.hasDirect(id)) return;
  const a = await array(`/data/direct/${encodeURIComponent(id)}`);
  comp.addDirect(id, a.data);
}

async function reloadInfo() {
  const fresh = await json("/api/info");
  const relayer = !info || fresh.version !== info.version;
  info = fresh;
  if (relayer) await loadLayers();
}

async function loadDay() {
  let key = paramsKey();
  let table;
  // the table's weights are for the layers of the bake it was computed from: when the bake
  // changed meanwhile (an extension or a sun render reloaded it between the table and the
  // info), the layers loaded are newer than the table, so the table is fetched again
  for (let tries = 0; ; tries++) {
    table = await json(`/api/day?${dayQuery()}`);
    if (key !== paramsKey()) return;
    // no date asked (povsky view without --date): the table's day (the server's default) is
    // the page's, before the table is keyed (keyed by no date it never matched the page's)
    if (!state.date) { state.date = table.date; key = paramsKey(); }
    if (table.version !== info.version) await reloadInfo();
    if (key !== paramsKey()) return;
    if (table.version === info.version || tries >= 10) break;
  }
  day = table;
  dayKey = key;
  clearError();
  if (table.served === false) requestExtend(table.date, state.b).catch(requestFailed);
  if (comp) comp.clearKeys();
  for (const r of table.frames) if (r.direct != null && r.direct_exact) directClocks.set(r.direct, r.clock);
  $("date").value = table.date;
  const slider = $("time");
  slider.min = String(table.sunrise_minute);
  slider.max = String(table.sunset_minute);
  state.minute = Math.min(Math.max(state.minute, table.sunrise_minute), table.sunset_minute);
  slider.value = String(state.minute);
  sunpath.setDay(table.frames);
  $("datetext").textContent = `${table.date}, ${table.place || `${table.latitude}, ${table.longitude}`}`;
  // the planned frames' direct-sun images, preloaded
  const ids = [...new Set(table.frames.map((f) => f.direct).filter((id) => id != null))];
  await Promise.all(ids.map(loadDirect));
  dirty = true;
  scheduleSettle();
}

function scheduleDay() {
  clearTimeout(dayTimer);
  dayTimer = setTimeout(() => loadDay().catch(requestFailed), 120);
}

// -- frames ----------------------------------------------------------------------------------

function interpolated(minute) {
  const rows = day.frames;
  let i = 0;
  while (i + 1 < rows.length && rows[i + 1].minute <= minute) i++;
  const a = rows[i];
  const b = rows[Math.min(i + 1, rows.length - 1)];
  const t = b.minute > a.minute ? Math.min(1, Math.max(0, (minute - a.minute) / (b.minute - a.minute))) : 0;
  const lerp = (x, y) => x + (y - x) * t;
  // a number, or per channel (rows of numbers)
  const lerpAll = (x, y) => (Array.isArray(x) ? x.map((v, k) => lerpAll(v, y[k])) : lerp(x, y));
  const s = a.sun.map((v, k) => lerp(v, b.sun[k]));
  const n = Math.hypot(...s);
  const sun = s.map((v) => v / n);
  const near = t < 0.5 ? a : b;
  return {
    minute, sun, weights: lerpAll(a.weights, b.weights),
    colour: lerpAll(a.colour, b.colour), clear: lerp(a.clear, b.clear),
    overcast: lerp(a.overcast, b.overcast), chroma: lerpAll(a.chroma, b.chroma),
    sky_fix: a.sky_fix || b.sky_fix,
    exposure: lerp(a.exposure, b.exposure),
    azimuth: (Math.atan2(sun[0], sun[1]) * 180 / Math.PI + 360) % 360,
    elevation: Math.asin(sun[2]) * 180 / Math.PI,
    direct: near.direct, direct_exact: near.direct_exact && Math.abs(near.minute - minute) < 1e-6,
    sun_normal_klux: lerp(a.sun_normal_klux, b.sun_normal_klux),
    sun_horizontal_klux: lerp(a.sun_horizontal_klux, b.sun_horizontal_klux),
    sky_horizontal_klux: lerp(a.sky_horizontal_klux, b.sky_horizontal_klux),
    covered: a.covered && b.covered, interpolated: true,
  };
}

function current() {
  if (exact && exact.key === paramsKey() && exact.minute === state.minute) return exact;
  return interpolated(state.minute);
}

/** Whether the frame's beam lights anything (its colour a number or per channel). */
function beamOn(f) {
  return Array.isArray(f.colour) ? f.colour.some((v) => v > 0) : f.colour > 0;
}

function exposureOf(f) {
  if (state.exposure === "auto-day") return day.day_exposure;
  if (state.exposure === "ev") return 2 ** state.ev;
  return f.exposure;
}

function isSharp() {
  if (!day || dayKey !== paramsKey() || failure) return false;
  const f = current();
  if (f.interpolated) return false;
  if (blend) return false;
  if (day.served === false && extendPending()) return false; // approximate meanwhile
  if (!state.sun || !beamOn(f) || f.direct == null) return true;
  return f.direct_exact && comp.hasDirect(f.direct) && shown === f.direct;
}

function draw(now) {
  if (!day) return;
  const f = current();
  let directA = f.direct;
  let directB = null;
  let mix = 0;
  if (blend) {
    mix = Math.min(1, (now - blend.start) / BLEND_MS);
    directA = blend.from;
    directB = blend.to;
    if (mix >= 1) {
      directA = blend.to; directB = null; mix = 0; blend = null;
      if (timing.minute === state.minute) timing.blended = now;
    }
  } else if (f.direct != null && !comp.hasDirect(f.direct)) {
    directA = shown; // not loaded yet: keep what was shown
  }
  const frame = { weights: f.weights, colour: state.sun ? f.colour : 0, directA, directB,
    blend: mix, sun: f.sun, clear: f.clear, overcast: f.overcast, chroma: f.chroma,
    sky_fix: f.sky_fix, exposure: exposureOf(f), curve: state.curve, sky: state.sky,
    sky_image: f.sky_image };
  const keys = f.interpolated && blending() ? keyRows(f.minute) : null;
  if (keys) {
    // the missing key rows, composed now only if they fit in motion.keyPixels (a key row
    // costs a full sum: composing one and summing the frame too would cost more than
    // summing alone; at 320x240 and up one row: the one that completes the pair)
    const [mw, mh] = comp.movingSize;
    const budget = Math.max(1, Math.floor(motion.keyPixels / (mw * mh)));
    const missing = [...new Set([keys.a, keys.b])].filter((i) => !comp.hasKey(keyId(i)));
    if (missing.length <= budget) missing.forEach(ensureKey);
    if (comp.hasKey(keyId(keys.a)) && comp.hasKey(keyId(keys.b))) {
      comp.drawBlend(keyId(keys.a), keyId(keys.b), keys.t, frame);
      counts.blend++;
      lastFrame = { how: "blend", factor: comp.movingFactor };
    } else {
      comp.drawMoving(frame);
      counts.sum++;
      lastFrame = { how: "sum", factor: comp.movingFactor };
    }
  } else {
    comp.draw(frame);
    counts.full++;
    lastFrame = { how: "full", factor: 1 };
  }
  shown = directB == null ? directA : shown;
  frameCount++;
  // the text and the sun-path diagram at most every READOUT_MS while the time moves: in
  // software GL the page's own repaint costs more than composing a frame
  if (now - (draw.readAt ?? -Infinity) >= READOUT_MS || !moving()) {
    draw.readAt = now;
    readout(f);
  } else {
    clearTimeout(draw.late);
    draw.late = setTimeout(() => readout(current()), READOUT_MS);
  }
}

// -- the key rows (precomposed) -------------------------------------------------------------

function blending() {
  return motion.mode === "blend" && comp && comp.canPrecompose && day && dayKey === paramsKey();
}

/** The key rows: the fewest rows of the table such that every row between two of them is
 * their linear blend within motion.tolerance (the largest weight's error over the row's
 * largest weight: the blend then misses a row by about that share of its light), at most
 * motion.keyStep minutes apart, the first and last rows included (greedy, cached per table).
 * Where a weight turns (the sun's bounced-light keys peak at their own times) a key row
 * falls on the turn; where the weights change fast (sunrise, sunset) they come closer. */
function keyList() {
  const tag = `${motion.keyStep}|${motion.tolerance}`;
  if (day.keys && day.keys.tag === tag) return day.keys.list;
  const rows = day.frames;
  const last = rows.length - 1;
  const flat = rows.map((r) => (Array.isArray(r.weights[0]) ? r.weights.flat() : r.weights));
  const size = flat.map((w) => Math.max(...w.map(Math.abs)));
  const fits = (a, b) => {
    for (let i = a + 1; i < b; i++) {
      const t = (rows[i].minute - rows[a].minute) / (rows[b].minute - rows[a].minute);
      const tol = motion.tolerance * size[i];
      for (let k = 0; k < flat[i].length; k++) {
        if (Math.abs(flat[a][k] + t * (flat[b][k] - flat[a][k]) - flat[i][k]) > tol) return false;
      }
    }
    return true;
  };
  const list = [0];
  let a = 0;
  while (a < last) {
    let b = a + 1;
    while (b < last && rows[b + 1].minute - rows[a].minute <= motion.keyStep + 1e-6
           && fits(a, b + 1)) b++;
    list.push(b);
    a = b;
  }
  day.keys = { tag, list };
  return list;
}

/** The key rows around minute: their indices in the table and the blend between them. */
function keyRows(minute) {
  const rows = day.frames;
  const keys = keyList();
  let j = 0;
  while (j + 1 < keys.length && rows[keys[j + 1]].minute <= minute) j++;
  const a = keys[j];
  const b = keys[Math.min(j + 1, keys.length - 1)];
  const span = rows[b].minute - rows[a].minute;
  const t = span > 0 ? Math.min(1, Math.max(0, (minute - rows[a].minute) / span)) : 0;
  return { a, b, t };
}

function keyId(i) {
  return `${dayKey}|${info.version}|${i}`;
}

/** The key row i, composed now if it is not in the cache. */
function ensureKey(i) {
  const id = keyId(i);
  if (!comp.hasKey(id)) {
    const r = day.frames[i];
    comp.precompose(id, { weights: r.weights, sun: r.sun, clear: r.clear,
      overcast: r.overcast, chroma: r.chroma, sky_fix: r.sky_fix, exposure: r.exposure,
      sky: state.sky, curve: state.curve });
    counts.precomposed++;
  }
  return id;
}

/** Every key row of the day, nearest the current time first (up to the cache's size). */
function keyOrder() {
  const all = [...keyList()];
  const at = keyRows(state.minute).a;
  all.sort((x, y) => Math.abs(x - at) - Math.abs(y - at));
  return all.slice(0, comp.keyCapacity);
}

/** While the page idles: compose one missing key row. */
function idleKey() {
  if (!motion.idle || !blending() || moving()) return false;
  const missing = keyOrder().find((i) => !comp.hasKey(keyId(i)));
  if (missing == null) return false;
  ensureKey(missing);
  return true;
}

function moving() {
  return state.playing || benchRunning || performance.now() - lastMove < READOUT_MS;
}

function readout(f) {
  $("clock").textContent = clock(f.minute);
  $("azimuth").textContent = `${f.azimuth.toFixed(1)}°`;
  $("elevation").textContent = `${f.elevation.toFixed(1)}°`;
  $("sun-normal").textContent = `${f.sun_normal_klux.toFixed(1)} klux`;
  $("sun-horizontal").textContent = `${f.sun_horizontal_klux.toFixed(1)} klux`;
  $("sky-horizontal").textContent = f.sky_horizontal_klux == null ? "-" : `${f.sky_horizontal_klux.toFixed(1)} klux`;
  $("exposure-value").textContent = `EV ${Math.log2(exposureOf(f)).toFixed(2)}`;
  sunpath.setSun(f.azimuth, f.elevation);
  let note = "";
  if (state.sun && beamOn(f) && f.direct != null) {
    if (f.direct_exact && !blend) note = "sun: sharp (this time's own direct-sun image)";
    else if (blend) note = "sun: the new image blending in";
    else {
      // the image drawn (the one shown until the frame's own is loaded), by its own time
      const drawn = shown ?? f.direct;
      note = `sun: the nearest baked image (${directClock(drawn) || "another time"}) meanwhile`;
      if (render && render.minute === state.minute) {
        note += render.state === "gone" ? " — not rendered: the povsky view server does not answer"
          : render.state === "failed" ? ` — its render failed: ${render.message}`
          : render.state === "off" ? " — this server does not render (--no-render)"
            : render.state === "dropped" ? "" : ` — rendering ${clock(state.minute)}...`;
      }
    }
  } else if (state.sun && !beamOn(f)) note = "sun: no beam (below the horizon or overcast)";
  $("sunnote").textContent = note;
  const warn = $("warning");
  const approx = day && day.served === false ? approximateNote() : "";
  warn.hidden = !approx;
  warn.textContent = approx;
  $("status").textContent = failure ? "error" : isSharp() ? "ready" : movingNote(f);
}

/** The extension of the day shown (its date and cloudiness), or null. */
function thisExtend() {
  const same = extend && day && extend.date === day.date && extend.b.toFixed(2) === state.b.toFixed(2)
    && extend.cie === state.cie;
  return same ? extend : null;
}

/** Whether the exact frames of a day the bake does not serve may still come: its
 * extension not asked yet, waiting or rendering. */
function extendPending() {
  const e = thisExtend();
  return !e || e.state === "waiting" || e.state === "rendering";
}

/** The warning of a day the bake does not serve: approximate, and how its render goes. */
function approximateNote() {
  const err = day.error_estimate == null ? "" : ` (its sky off by up to ${(100 * day.error_estimate).toPrecision(2)}%)`;
  let note = `approximate: the bake's sky basis does not serve ${day.date}${err}`;
  const e = thisExtend();
  if (!e || e.state === "waiting" || e.state === "rendering") {
    note += ` — rendering the sky basis for ${day.date} ...`;
  } else if (e.state === "off") note += " — this server does not render (--no-render)";
  else if (e.state === "failed") note += ` — its render failed: ${e.message}`;
  else if (e.state === "gone") note += " — not rendered: the povsky view server does not answer";
  else if (e.state === "dropped") note += " — its render was pushed out by a newer day";
  return note;
}

/** What the status line says of the frame shown while it is not the sharp one. */
function movingNote(f) {
  if (!f.interpolated && !blend && lastFrame && lastFrame.how === "full") {
    // the exact frame is shown; only its sun is not this time's own image
    const pending = render && render.minute === state.minute
      && (render.state === "waiting" || render.state === "rendering");
    if (day && day.served === false) {
      return extendPending() ? `approximate (rendering the sky basis for ${day.date} ...)`
        : "ready (approximate: the bake does not serve this day)";
    }
    return pending ? "composing... (rendering the sun)" : "ready (the sun: the nearest baked image)";
  }
  if (!f.interpolated || !lastFrame || lastFrame.how === "full") return "composing...";
  const [w, h] = comp.movingSize;
  const res = lastFrame.factor === 2 ? `half resolution (${w}x${h})`
    : lastFrame.factor > 1 ? `1/${lastFrame.factor} resolution (${w}x${h})` : "";
  const how = lastFrame.how === "blend" ? "blended from precomposed frames"
    : "summed while its precomposed frames are made";
  return `moving: ${res ? `${res}, ` : ""}${how} (exact when the time rests)`;
}

function tick(now) {
  if (state.playing && day) {
    const last = tick.last ?? now;
    let m = state.minute + state.speed * (now - last) / 1000;
    if (m > day.sunset_minute) m = day.sunrise_minute;
    state.minute = Math.round(m * 1000) / 1000;
    $("time").value = String(Math.round(state.minute));
    dirty = true;
  }
  tick.last = now;
  if ((dirty || blend) && !tick.paused) {
    dirty = false;
    const movingFrame = moving() && !document.hidden;
    const timed = movingFrame && meter.sampleDue();
    if (timed) comp.sync(); // the GL work queued before (the browser's too) not counted
    const t0 = performance.now();
    draw(now);
    if (timed) { comp.sync(); meter.composed(performance.now() - t0); }
    meter.tick(now, movingFrame);
    if (movingFrame) showFps();
  } else if (!tick.paused) {
    meter.tick(now, false);
    idleKey();
  }
  requestAnimationFrame(tick);
}

/** The moving frames' rate (FrameMeter): below motion.fpsGoal, one line saying why. */
function showFps() {
  showFps.renderer ??= rendererName(comp.gl);
  const text = fpsNotice(meter.result(), motion.fpsGoal, showFps.renderer, comp.software);
  const note = $("fpsnote");
  if (!note || meter.result() == null) return;
  if ((text ?? "") !== note.textContent) note.textContent = text ?? "";
  note.hidden = text == null;
}

// -- the exact frame and its sun render ------------------------------------------------------

function scheduleSettle() {
  clearTimeout(settleTimer);
  exact = exact && exact.minute === state.minute && exact.key === paramsKey() ? exact : null;
  if (state.playing) return;
  settleTimer = setTimeout(() => settle().catch(requestFailed), SETTLE_MS);
}

async function settle() {
  if (!day || dayKey !== paramsKey()) return;
  const key = paramsKey();
  const minute = state.minute;
  const time = clock(minute);
  if (Math.abs(minute - Math.round(minute)) > 1e-9) { state.minute = Math.round(minute); }
  const f = await json(`/api/frame?${dayQuery()}&time=${time}`);
  if (key !== paramsKey() || minute !== state.minute) return;
  if (f.version !== info.version) await reloadInfo();
  await loadDirect(f.direct);
  if (f.sky_image != null && comp.skyImgKey !== f.sky_image) {  // its own sky, exact
    const img = await array(f.sky_image);
    if (key !== paramsKey() || minute !== state.minute) return;
    comp.setSkyImage(f.sky_image, img.data);
  }
  if (key !== paramsKey() || minute !== state.minute) return;
  f.key = key;
  f.minute = minute;
  clearError();
  if (f.direct != null && f.direct_exact) directClocks.set(f.direct, time);
  if (timing.minute === minute) timing[f.direct_exact ? "uploaded" : "exact"] = performance.now();
  const old = shown;
  exact = f;
  if (f.direct != null && old != null && f.direct !== old && f.direct_exact) {
    blend = { from: old, to: f.direct, start: performance.now() };
  }
  dirty = true;
  if (state.sun && beamOn(f) && !f.direct_exact) requestRender(minute, time).catch(requestFailed);
}

async function requestRender(minute, time) {
  if (!info.renders) { render = { minute, state: "off" }; dirty = true; return; }
  const q = `${query({ date: state.date })}&time=${time}`;
  if (timing.minute === minute) timing.asked = performance.now();
  let st = await json(`/api/render?${q}`, { method: "POST" });
  render = { minute, ...st };
  dirty = true;
  while (st.state === "waiting" || st.state === "rendering") {
    await new Promise((r) => setTimeout(r, POLL_MS));
    if (state.minute !== minute) return; // the page moved on; the server keeps it cached
    st = await json(`/api/render?${q}`);
    render = { minute, ...st };
  }
  dirty = true;
  if (timing.minute === minute) timing.rendered = performance.now();
  if (st.state === "done" && state.minute === minute) {
    exact = null;
    await settle();
  }
}

/** Render what the day (date, b) lacks into the bake (the server's queue); when done, the
 * day's table again.  A day already extended that still does not serve is not asked again. */
async function requestExtend(date, b) {
  const cie = state.cie; // the frames' own sky (empty: the bake's)
  const mine = () => state.date === date && state.b.toFixed(2) === b.toFixed(2)
    && state.cie === cie;
  if (!info.renders) { extend = { date, b, cie, state: "off" }; dirty = true; return; }
  if (extend && extend.date === date && extend.b === b && extend.cie === cie
    && extend.state === "done") return;
  const q = query({ date, b: b.toFixed(2), cie });
  let st = await json(`/api/extend?${q}`, { method: "POST" });
  const already = st.state === "done";
  extend = { date, b, cie, ...st };
  dirty = true;
  while (st.state === "waiting" || st.state === "rendering") {
    await new Promise((r) => setTimeout(r, 2 * POLL_MS));
    if (!mine()) return; // the page moved on; the server finishes it (queued, cached)
    st = await json(`/api/extend?${q}`);
    extend = { date, b, cie, ...st };
    dirty = true;
  }
  if (st.state === "done" && mine() && !already) {
    dayKey = null;
    await loadDay();
  }
}

// -- controls --------------------------------------------------------------------------------

function setMinute(m) {
  if (!day) return;
  lastMove = performance.now();
  state.minute = Math.min(Math.max(Math.round(m), day.sunrise_minute), day.sunset_minute);
  timing = { minute: state.minute, set: lastMove };
  $("time").value = String(state.minute);
  dirty = true;
  scheduleSettle();
}

function setParams(changes) {
  Object.assign(state, changes);
  syncControls();
  dirty = true;
  if (paramsKey() !== dayKey) scheduleDay();
  scheduleSettle();
}

function syncControls() {
  $("cloudiness").value = String(state.b);
  $("b-value").textContent = state.b.toFixed(2);
  $("lamps").value = String(state.lamps);
  $("lamps-value").textContent = state.lamps.toFixed(2);
  $("sun").checked = state.sun;
  $("sky").checked = state.sky;
  $("colour").value = state.colour;
  $("cie").value = state.cie;
  $("exposure").value = state.exposure;
  if (document.activeElement !== $("ev")) $("ev").value = String(state.ev);
  $("curve").value = state.curve;
  if (state.date) $("date").value = state.date;
}

/** The canvas shown at its own size, twice that, or fitted to the page (scaling the canvas
 * costs frames in software GL: 1x is the default from 320 pixels wide). */
function zoom(how) {
  const canvas = $("canvas");
  $("zoom").value = how;
  canvas.classList.toggle("fit", how === "fit");
  canvas.style.width = how === "fit" ? "" : `${comp.width * Number(how)}px`;
}

function play(on) {
  state.playing = on;
  $("play").textContent = on ? "pause" : "play";
  if (!on) setMinute(state.minute);
}

function bindControls() {
  $("time").addEventListener("input", (e) => setMinute(Number(e.target.value)));
  $("cloudiness").addEventListener("input", (e) => setParams({ b: Number(e.target.value) }));
  $("lamps").addEventListener("input", (e) => setParams({ lamps: Number(e.target.value) }));
  $("date").addEventListener("change", (e) => { if (e.target.value) setParams({ date: e.target.value }); });
  $("sun").addEventListener("change", (e) => setParams({ sun: e.target.checked }));
  $("sky").addEventListener("change", (e) => setParams({ sky: e.target.checked }));
  $("colour").addEventListener("change", (e) => setParams({ colour: e.target.value }));
  $("cie").addEventListener("change", (e) => setParams({ cie: e.target.value }));
  $("exposure").addEventListener("change", (e) => setParams({ exposure: e.target.value }));
  // the EV box: applied while typed only when its text is a whole number ("-" or "1." read
  // "" and wait), never re-written while it has the focus
  const ev = $("ev");
  const applyEv = () => {
    const text = ev.value.trim();
    const v = text === "" ? NaN : Number(text);
    if (Number.isFinite(v) && Math.abs(v) <= 64 && v !== (state.exposure === "ev" ? state.ev : NaN)) {
      setParams({ ev: v, exposure: "ev" });
    }
  };
  ev.addEventListener("input", applyEv);
  ev.addEventListener("change", applyEv);
  ev.addEventListener("keydown", (e) => { if (e.key === "Enter") { e.preventDefault(); applyEv(); } });
  // left with text that is no number ("-"): the value applied again (an emptied box stays
  // empty, to be typed into)
  ev.addEventListener("blur", () => { if (ev.validity.badInput) ev.value = String(state.ev); });
  $("controls").addEventListener("submit", (e) => e.preventDefault());
  $("curve").addEventListener("change", (e) => setParams({ curve: e.target.value }));
  $("zoom").addEventListener("change", (e) => zoom(e.target.value));
  $("play").addEventListener("click", () => play(!state.playing));
  $("speed").addEventListener("change", (e) => { state.speed = Number(e.target.value); });
  document.addEventListener("keydown", (e) => {
    const t = e.target;
    if (t && t.tagName === "INPUT" && t.type !== "range" && t.type !== "checkbox") return;
    if (t && t.tagName === "SELECT") return;
    const steps = { ArrowLeft: -5, ArrowRight: 5, ArrowDown: -5, ArrowUp: 5, PageDown: -60, PageUp: 60 };
    if (e.key in steps) {
      e.preventDefault();
      const step = e.shiftKey && Math.abs(steps[e.key]) === 5 ? Math.sign(steps[e.key]) : steps[e.key];
      if (state.playing) play(false);
      setMinute(state.minute + step);
    } else if (e.key === " " && (!t || t.tagName !== "BUTTON")) {
      e.preventDefault();
      play(!state.playing);
    }
  });
}

// -- the page's API (tests, the benchmark) ---------------------------------------------------

function waitFor(test, timeoutMs) {
  return new Promise((resolve, reject) => {
    const start = performance.now();
    const check = () => {
      if (failure) { reject(new Error(failure)); return; }
      if (test()) { resolve(true); return; }
      if (performance.now() - start > timeoutMs) { reject(new Error("timed out")); return; }
      setTimeout(check, 25);
    };
    check();
  });
}

/** fn() with moving frames scaled up by a GL pass into the full-size canvas (so that they
 * can be read back and compared), not by the page. */
function upscaledInGL(fn) {
  const css = comp.cssUpscale;
  comp.cssUpscale = false;
  try { return fn(); } finally { comp.cssUpscale = css; }
}

function toBase64(bytes) {
  let s = "";
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

const sunpath = new SunPath($("sunpath"), (minute) => { if (state.playing) play(false); setMinute(minute); });

window.povskyView = {
  state: () => ({ ...state, sharp: isSharp(), failure, shown, frames: frameCount, width: comp && comp.width,
    height: comp && comp.height, render, extend, served: day ? day.served !== false : null,
    loaded: ready && !!day, motion: { ...motion },
    counts: { ...counts }, keys: comp ? comp.keys.size : 0, timing: { ...timing },
    canPrecompose: !!(comp && comp.canPrecompose), lastFrame: lastFrame && { ...lastFrame },
    moving: comp ? { factor: comp.movingFactor, size: comp.movingSize, software: comp.software }
      : null, status: $("status").textContent, fps: meter.result(),
    fpsNote: $("fpsnote") && !$("fpsnote").hidden ? $("fpsnote").textContent : null }),
  /** The compositor and the page's internals (the benchmark's profile only). */
  internals: () => ({ comp, day, keyRows, ensureKey, keyList, draw, current, interpolated }),
  /** How moving frames are composed: {mode: "blend" | "full", keyStep: minutes, idle,
   * keyPixels, scale (the moving resolution: 1, 0.5, ...; null the default)}. */
  configure(changes) {
    const tag = `${motion.keyStep}|${motion.tolerance}`;
    const { scale, ...rest } = changes;
    if ("scale" in changes && comp) comp.setMovingScale(scale);
    Object.assign(motion, rest);
    if (comp && `${motion.keyStep}|${motion.tolerance}` !== tag) comp.clearKeys();
    if (changes.clear && comp) comp.clearKeys();
    dirty = true;
    return { ...motion };
  },
  /** Compose every key row of the day now; milliseconds taken (GPU work included). */
  precomposeAll() {
    const t = performance.now();
    if (blending()) for (const i of keyOrder()) ensureKey(i);
    comp.sync();
    return Promise.resolve(performance.now() - t);
  },
  /**
   * The moving frames' error against the exact sum: at every stride-th row of the day's
   * table that is not a key row, the blend of the key rows around it (what the page shows
   * while the time moves there) against that row's exact sum (what it shows when the time
   * rests), the same direct-sun image and exposure in both, after tone mapping: the largest
   * per-channel difference over the day (of 255), its mean, the share of channels off by
   * more than 2/255 and the minute of the worst.
   */
  interpolationError(stride = 1, first = 0, end = Infinity) {
    if (!blending()) return Promise.reject(new Error("moving frames are not blended here"));
    const keys = new Set(keyList());
    const stop = Math.min(end, day.frames.length);
    let max = 0; let sum = 0; let over = 0; let count = 0; let worst = null; let rows = 0;
    let where = null; // the worst row's channels off by more than 2/255: their bounding box
    for (let i = first; i < stop; i += stride) {
      if (keys.has(i)) continue;
      const r = day.frames[i];
      const f = { weights: r.weights, colour: state.sun ? r.colour : 0, directA: r.direct,
        directB: null, blend: 0, sun: r.sun, clear: r.clear, overcast: r.overcast,
        chroma: r.chroma, sky_fix: r.sky_fix, exposure: exposureOf(r), curve: state.curve,
        sky: state.sky };
      comp.draw(f);
      const exactPx = comp.rawPixels();
      const k = keyRows(r.minute);
      const movingPx = upscaledInGL(() => {
        comp.drawBlend(ensureKey(k.a), ensureKey(k.b), k.t, f);
        return comp.rawPixels();
      });
      let rowMax = 0;
      const box = { x0: Infinity, y0: Infinity, x1: -1, y1: -1, n: 0 };
      for (let j = 0; j < exactPx.length; j++) {
        if ((j & 3) === 3) continue; // alpha
        const d = Math.abs(exactPx[j] - movingPx[j]);
        sum += d;
        if (d > 2) {
          over++;
          const px = j >> 2;
          const x = px % comp.width;
          const y = comp.height - 1 - Math.floor(px / comp.width);
          box.x0 = Math.min(box.x0, x); box.x1 = Math.max(box.x1, x);
          box.y0 = Math.min(box.y0, y); box.y1 = Math.max(box.y1, y); box.n++;
        }
        if (d > rowMax) rowMax = d;
      }
      count += (exactPx.length / 4) * 3;
      rows++;
      if (rowMax > max) { max = rowMax; worst = r.clock; where = box; }
    }
    dirty = true;
    return Promise.resolve({ max, mean: count ? sum / count : 0, over2: count ? over / count : 0,
      worst, where, rows, keys: keys.size, keyStep: motion.keyStep, tableRows: day.frames.length,
      tolerance: motion.tolerance, tableStep: day.step });
  },
  setTime(hhmm) { const [h, m] = hhmm.split(":").map(Number); setMinute(h * 60 + m); },
  set: setParams,
  waitSharp: (timeoutMs = 60000) => waitFor(isSharp, timeoutMs),
  waitLoaded: (timeoutMs = 60000) => waitFor(() => ready && !!day && dayKey === paramsKey(), timeoutMs),
  /** The frame shown now, RGB top row first: a moving frame at a lower resolution scaled up
   * in GL (bilinear, as the page's CSS scales it on screen). */
  pixels() { return toBase64(upscaledInGL(() => { draw(performance.now()); return comp.pixels(); })); },
  /** Milliseconds per composed frame drawn back to back (no animation frames): the median
   * of n (stat "min": the least, the steadiest on a shared machine). */
  composeMs(n = 20, stat = "median") {
    const times = [];
    for (let i = 0; i < n; i++) {
      const t = performance.now();
      state.minute = day.sunrise_minute + (day.sunset_minute - day.sunrise_minute) * (i / n);
      exact = null;
      draw(t);
      comp.sync();
      times.push(performance.now() - t);
    }
    times.sort((a, b) => a - b);
    return Promise.resolve(times[stat === "min" ? 0 : Math.floor(n / 2)]);
  },
  /** Frames composed per second while the time moves across the day (one per animation frame). */
  bench(ms = 3000) {
    return new Promise((resolve) => {
      tick.paused = true;
      benchRunning = true;
      const start = performance.now();
      let n = 0;
      const step = (now) => {
        const t = (now - start) / ms;
        if (t >= 1) {
          tick.paused = false;
          benchRunning = false;
          resolve({ frames: n, seconds: (now - start) / 1000, fps: n / ((now - start) / 1000),
            width: comp.width, height: comp.height });
          return;
        }
        state.minute = day.sunrise_minute + (day.sunset_minute - day.sunrise_minute) * t;
        $("time").value = String(Math.round(state.minute));
        exact = null;
        draw(now);
        if (!window.NOSYNC) comp.sync();
        n++;
        requestAnimationFrame(step);
      };
      requestAnimationFrame(step);
    });
  },
};

async function main() {
  bindControls();
  try {
    info = await json("/api/info");
  } catch (e) {
    showError(`cannot show this bake: ${e.message}`);
    return;
  }
  pingLoop();
  $("bake").textContent = info.bake;
  const d = info.defaults || {};
  state.date = d.date || null;
  state.b = d.cloudiness ?? 1;
  state.colour = d.sky_colour || "preetham";
  state.cie = (d.sky_model || "").replace(/^cie:/i, "");
  try {
    comp = new Compositor($("canvas"), info.width, info.height, search.get("movescale"));
    zoom(info.width >= 320 ? "1" : "fit");
    const fpsLine = Object.assign(document.createElement("div"), { id: "fpsnote", hidden: true });
    fpsLine.setAttribute("role", "status");
    $("sunnote").after(fpsLine);
    await loadLayers();
    syncControls();
    await loadDay();
  } catch (e) {
    showError(e instanceof ServerError ? e.message : `${e.name}: ${e.message}`);
    return;
  }
  state.minute = Math.round((day.sunrise_minute + day.sunset_minute) / 2);
  setMinute(state.minute);
  ready = true;
  requestAnimationFrame(tick);
}

main();
