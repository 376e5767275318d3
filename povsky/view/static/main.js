// povsky view: the page.  Loads the bake's layers once, fetches the day's weights table
// (the same Python steering code as `povsky still`), composes on the GPU (gl.js) while the
// time slider moves (the table interpolated), and when the slider rests fetches that exact
// frame and, if the bake has no direct-sun image for it, asks the server to render one
// (showing the nearest meanwhile) and blends it in when it arrives.

import { Compositor } from "./gl.js";
import { array, json, query, ServerError } from "./data.js";
import { SunPath } from "./sunpath.js";

const $ = (id) => document.getElementById(id);
const SETTLE_MS = 180; // the slider rests this long: fetch the exact frame
const BLEND_MS = 400; // the sharp sun image fades in over this long
const POLL_MS = 300;
const READOUT_MS = 150; // the readout's refresh while the time moves

const state = {
  date: null, minute: 720, b: 1, lamps: 1, exposure: "auto", ev: 0, curve: "aces",
  sun: true, sky: true, colour: "preetham", playing: false, speed: 60,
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
let failure = null;
let frameCount = 0;
let lastMove = -Infinity; // when the time last changed
let benchRunning = false;
let ready = false; // main() finished: the page answers to its controls

function clock(minute) {
  const m = Math.round(minute);
  return `${String(Math.floor(m / 60) % 24).padStart(2, "0")}:${String(m % 60).padStart(2, "0")}`;
}

function paramsKey() {
  return [state.date, state.b.toFixed(2), state.lamps.toFixed(2), state.sun, state.sky,
    state.colour].join("|");
}

function dayQuery() {
  return query({ date: state.date, b: state.b.toFixed(2), lamps: state.lamps.toFixed(2),
    sun: state.sun ? 1 : 0, sky: state.sky ? 1 : 0, colour: state.colour });
}

function showError(message) {
  failure = message;
  const box = $("error");
  box.textContent = `povsky view: ${message}`;
  box.hidden = false;
  $("status").textContent = "error";
}

function clearError() {
  failure = null;
  $("error").hidden = true;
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
  const key = paramsKey();
  const table = await json(`/api/day?${dayQuery()}`);
  if (key !== paramsKey()) return;
  if (table.version !== info.version) await reloadInfo();
  day = table;
  dayKey = key;
  if (!state.date) state.date = table.date;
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
  dayTimer = setTimeout(() => loadDay().catch((e) => showError(e.message)), 120);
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
    nearest: near.clock,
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
    if (mix >= 1) { directA = blend.to; directB = null; mix = 0; blend = null; }
  } else if (f.direct != null && !comp.hasDirect(f.direct)) {
    directA = shown; // not loaded yet: keep what was shown
  }
  comp.draw({ weights: f.weights, colour: state.sun ? f.colour : 0, directA, directB,
    blend: mix, sun: f.sun, clear: f.clear, overcast: f.overcast, chroma: f.chroma,
    sky_fix: f.sky_fix, exposure: exposureOf(f), curve: state.curve, sky: state.sky });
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
      note = `sun: the nearest baked image (${f.nearest || "another time"}) meanwhile`;
      if (render && render.minute === state.minute) {
        note += render.state === "failed" ? ` — its render failed: ${render.message}`
          : render.state === "off" ? " — this server does not render (--no-render)"
            : render.state === "dropped" ? "" : ` — rendering ${clock(state.minute)}...`;
      }
    }
  } else if (state.sun && !beamOn(f)) note = "sun: no beam (below the horizon or overcast)";
  $("sunnote").textContent = note;
  const warn = $("warning");
  warn.hidden = f.covered !== false;
  warn.textContent = f.covered === false ? "this frame lies outside the bake's planned basis " +
    "(`povsky still` refuses it): bake for this request, or with --full" : "";
  $("status").textContent = failure ? "error" : isSharp() ? "ready" : "composing...";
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
    draw(now);
  }
  requestAnimationFrame(tick);
}

// -- the exact frame and its sun render ------------------------------------------------------

function scheduleSettle() {
  clearTimeout(settleTimer);
  exact = exact && exact.minute === state.minute && exact.key === paramsKey() ? exact : null;
  if (state.playing) return;
  settleTimer = setTimeout(() => settle().catch((e) => showError(e.message)), SETTLE_MS);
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
  if (key !== paramsKey() || minute !== state.minute) return;
  f.key = key;
  f.minute = minute;
  f.nearest = f.direct_exact ? null : nearestClock(minute);
  const old = shown;
  exact = f;
  if (f.direct != null && old != null && f.direct !== old && f.direct_exact) {
    blend = { from: old, to: f.direct, start: performance.now() };
  }
  dirty = true;
  if (state.sun && beamOn(f) && !f.direct_exact) requestRender(minute, time);
}

function nearestClock(minute) {
  const f = interpolated(minute);
  return f.nearest;
}

async function requestRender(minute, time) {
  if (!info.renders) { render = { minute, state: "off" }; dirty = true; return; }
  const q = `${query({ date: state.date })}&time=${time}`;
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
  if (st.state === "done" && state.minute === minute) {
    exact = null;
    await settle();
  }
}

// -- controls --------------------------------------------------------------------------------

function setMinute(m) {
  if (!day) return;
  lastMove = performance.now();
  state.minute = Math.min(Math.max(Math.round(m), day.sunrise_minute), day.sunset_minute);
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
  $("exposure").value = state.exposure;
  $("ev").value = String(state.ev);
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
  $("exposure").addEventListener("change", (e) => setParams({ exposure: e.target.value }));
  $("ev").addEventListener("input", (e) => {
    const v = Number(e.target.value);
    if (Number.isFinite(v)) setParams({ ev: v, exposure: "ev" });
  });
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

function toBase64(bytes) {
  let s = "";
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

const sunpath = new SunPath($("sunpath"), (minute) => { if (state.playing) play(false); setMinute(minute); });

window.povskyView = {
  state: () => ({ ...state, sharp: isSharp(), failure, frames: frameCount, width: comp && comp.width,
    height: comp && comp.height, render, loaded: ready && !!day }),
  setTime(hhmm) { const [h, m] = hhmm.split(":").map(Number); setMinute(h * 60 + m); },
  set: setParams,
  waitSharp: (timeoutMs = 60000) => waitFor(isSharp, timeoutMs),
  waitLoaded: (timeoutMs = 60000) => waitFor(() => ready && !!day && dayKey === paramsKey(), timeoutMs),
  pixels() { draw(performance.now()); return toBase64(comp.pixels()); },
  /** Milliseconds per composed frame drawn back to back (no animation frames), median of n. */
  composeMs(n = 20) {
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
    return Promise.resolve(times[Math.floor(n / 2)]);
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
  $("bake").textContent = info.bake;
  const d = info.defaults || {};
  state.date = d.date || null;
  state.b = d.cloudiness ?? 1;
  state.colour = d.sky_colour || "preetham";
  try {
    comp = new Compositor($("canvas"), info.width, info.height);
    zoom(info.width >= 320 ? "1" : "fit");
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
