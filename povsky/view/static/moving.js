// povsky view: moving frames at a lower resolution (WebGL2).
//
// In software GL (SwiftShader) a frame's cost grows faster than its pixel count: at 640x480
// the blend of two key rows and the direct-sun image cost 4x its 320x240 time, the direct-sun
// fetch from its 2.4 MB-a-layer array alone 9x (docs/view.md).  So while the time moves the
// page composes at 1/f of the canvas's size in each direction (f = 2 at 640x480) and scales
// that up once, with linear filtering; at rest it draws the exact full-resolution frame.
//
// The low-resolution inputs are made once on the GPU: every layer, direct-sun image and the
// escape pass averaged over f x f texel boxes (linear in the light: the low-resolution sum of
// the layers is exactly the box average of the full one; the seen sky, evaluated at the
// boxes' mean direction, is not).  Key rows are composed at the low resolution too, a
// quarter of a full sum's cost at f = 2, so a drag just after a change is not slower than
// summing every layer per frame at full resolution.

const VERTEX = `#version 300 es
in vec2 a_pos;
void main() { gl_Position = vec4(a_pos, 0.0, 1.0); }`;

// the mean of the f x f box of texels (those inside the image) of one layer of an array
// (SAMPLER sampler2DArray) or of a plane (sampler2D); with u_weighted (the escape direction)
// the normalised sum over the texels whose u_w (the throughput plane) is not zero
const DOWN = (array) => `#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;
precision highp sampler2DArray;
uniform ${array ? "sampler2DArray" : "sampler2D"} u_src;
uniform sampler2D u_w;
uniform int u_layer;
uniform int u_f;
uniform ivec2 u_size;
uniform int u_weighted;
out vec4 o;
void main() {
  ivec2 q = ivec2(gl_FragCoord.xy);  // texel rows as stored (no flip: both are textures)
  vec4 s = vec4(0.0);
  float n = 0.0;
  for (int j = 0; j < 4; j++) {
    for (int i = 0; i < 4; i++) {
      ivec2 p = q * u_f + ivec2(i, j);
      if (i < u_f && j < u_f && p.x < u_size.x && p.y < u_size.y) {
        vec4 v = texelFetch(u_src, ${array ? "ivec3(p, u_layer)" : "p"}, 0);
        float w = 1.0;
        if (u_weighted != 0) w = texelFetch(u_w, p, 0).rgb != vec3(0.0) ? 1.0 : 0.0;
        s += w * v;
        n += w;
      }
    }
  }
  if (u_weighted != 0) {
    o = length(s.xyz) > 0.0 ? vec4(normalize(s.xyz), 0.0) : vec4(0.0, 0.0, 1.0, 0.0);
  } else {
    o = n > 0.0 ? s / n : vec4(0.0);
  }
}`;

// the low-resolution frame (tone mapped, stored bottom row first like the canvas) scaled up
// to the canvas: each canvas pixel's centre mapped into the low image, bilinear
const UP = `#version 300 es
precision highp float;
precision highp sampler2D;
uniform sampler2D u_img;
uniform vec2 u_low;
uniform float u_fullh;
uniform float u_f;
out vec4 o;
void main() {
  vec2 c = gl_FragCoord.xy;
  // rows counted from the top in both images (the low one covers f rows a row from the top)
  vec2 uv = vec2(c.x / u_f, u_low.y - (u_fullh - c.y) / u_f) / u_low;
  o = vec4(texture(u_img, uv).rgb, 1.0);
}`;

function build(gl, fragment, names) {
  const prog = gl.createProgram();
  for (const [type, src] of [[gl.VERTEX_SHADER, VERTEX], [gl.FRAGMENT_SHADER, fragment]]) {
    const s = gl.createShader(type);
    gl.shaderSource(s, src);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) {
      throw new Error("shader: " + gl.getShaderInfoLog(s));
    }
    gl.attachShader(prog, s);
  }
  gl.linkProgram(prog);
  if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) {
    throw new Error("shader link: " + gl.getProgramInfoLog(prog));
  }
  const u = {};
  for (const name of names) u[name] = gl.getUniformLocation(prog, name);
  return { prog, u, loc: gl.getAttribLocation(prog, "a_pos") };
}

/** The factor f (1-4) for a width x height canvas: `scale` ("1", "0.5", "2", ...: the
 * moving frame's share of the canvas's size, or its divisor) if given, else in software GL
 * the least f whose moving frame has at most `budget` pixels (SwiftShader's 320x240 ran at
 * ~58 frames a second), on a real GPU 1. */
export function movingFactor(width, height, software, scale = null, budget = 320 * 240) {
  const v = Number(scale);
  if (scale != null && scale !== "" && Number.isFinite(v) && v > 0) {
    return Math.min(4, Math.max(1, Math.round(v >= 1 ? v : 1 / v)));
  }
  if (!software) return 1;
  let f = 1;
  while (f < 4 && Math.ceil(width / f) * Math.ceil(height / f) > budget) f++;
  return f;
}

/** Whether the context renders in software (SwiftShader, llvmpipe, ...). */
export function isSoftware(gl) {
  const ext = gl.getExtension("WEBGL_debug_renderer_info");
  const name = String(gl.getParameter(ext ? ext.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
  return /swiftshader|llvmpipe|softpipe|software/i.test(name);
}

/** The low-resolution side of a compositor: f, the sizes, the box-averaged copies of its
 * textures and the target a moving frame is composed into before it is scaled up. */
export class LowRes {
  constructor(gl, width, height, f) {
    this.gl = gl;
    this.f = f;
    this.width = Math.ceil(width / f);
    this.height = Math.ceil(height / f);
    this.fullWidth = width;
    this.fullHeight = height;
    const names = ["u_src", "u_w", "u_layer", "u_f", "u_size", "u_weighted"];
    this.downArray = build(gl, DOWN(true), names);
    this.downPlane = build(gl, DOWN(false), names);
    this.up = build(gl, UP, ["u_img", "u_low", "u_fullh", "u_f"]);
    this.fbo = gl.createFramebuffer();
    // the moving frame, tone mapped (8 bits as the canvas), scaled up with linear filtering
    this.image = gl.createTexture();
    gl.activeTexture(gl.TEXTURE6);
    gl.bindTexture(gl.TEXTURE_2D, this.image);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.LINEAR);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA8, this.width, this.height);
    this.imageFbo = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.imageFbo);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, this.image, 0);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  }

  _texture(target, internal, depth) {
    const gl = this.gl;
    const tex = gl.createTexture();
    gl.activeTexture(gl.TEXTURE7);
    gl.bindTexture(target, tex);
    gl.texParameteri(target, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(target, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    if (target === gl.TEXTURE_2D) gl.texStorage2D(target, 1, internal, this.width, this.height);
    else gl.texStorage3D(target, 1, internal, this.width, this.height, depth);
    gl.bindTexture(target, null);
    return tex;
  }

  _run(entry, src, target, weight, layers, attach) {
    const gl = this.gl;
    const { prog, u, loc } = entry;
    gl.useProgram(prog);
    gl.enableVertexAttribArray(loc);
    gl.vertexAttribPointer(loc, 2, gl.FLOAT, false, 0, 0);
    gl.activeTexture(gl.TEXTURE6);
    gl.bindTexture(target, src);
    gl.uniform1i(u.u_src, 6);
    gl.activeTexture(gl.TEXTURE7);
    gl.bindTexture(gl.TEXTURE_2D, weight);
    gl.uniform1i(u.u_w, 7);
    gl.uniform1i(u.u_f, this.f);
    gl.uniform2i(u.u_size, this.fullWidth, this.fullHeight);
    gl.uniform1i(u.u_weighted, weight ? 1 : 0);
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.fbo);
    gl.viewport(0, 0, this.width, this.height);
    for (const k of layers) {
      attach(k);
      gl.uniform1i(u.u_layer, k);
      gl.drawArrays(gl.TRIANGLES, 0, 3);
    }
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.activeTexture(gl.TEXTURE6);
    gl.bindTexture(target, null);
    gl.activeTexture(gl.TEXTURE7);
    gl.bindTexture(gl.TEXTURE_2D, null);
    gl.viewport(0, 0, this.fullWidth, this.fullHeight);
  }

  /** Box-average layers [first, end) of the full-resolution array texture `src` into `dst`
   * (a low-resolution array of `depth` layers; a new one if null). Returns dst. */
  downsampleArray(src, depth, internal, dst = null, first = 0, end = depth) {
    const gl = this.gl;
    const out = dst || this._texture(gl.TEXTURE_2D_ARRAY, internal, depth);
    const layers = [];
    for (let k = first; k < end; k++) layers.push(k);
    this._run(this.downArray, src, gl.TEXTURE_2D_ARRAY, null, layers, (k) =>
      gl.framebufferTextureLayer(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, out, 0, k));
    return out;
  }

  /** Box-average the plane texture `src` (RGBA32F) into a new low-resolution one; with
   * `weight` (the throughput plane) the escape direction's normalised mean over the texels
   * that see the sky. */
  downsamplePlane(src, weight = null) {
    const gl = this.gl;
    const out = this._texture(gl.TEXTURE_2D, gl.RGBA32F, 1);
    this._run(this.downPlane, src, gl.TEXTURE_2D, weight, [0], () =>
      gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, out, 0));
    return out;
  }

  /** Bind the moving frame's target (the low-resolution image) and its viewport. */
  begin() {
    const gl = this.gl;
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.imageFbo);
    gl.viewport(0, 0, this.width, this.height);
  }

  /** Scale the moving frame up to the canvas (bilinear): the one full-resolution pass. */
  finish() {
    const gl = this.gl;
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, this.fullWidth, this.fullHeight);
    const { prog, u, loc } = this.up;
    gl.useProgram(prog);
    gl.enableVertexAttribArray(loc);
    gl.vertexAttribPointer(loc, 2, gl.FLOAT, false, 0, 0);
    gl.activeTexture(gl.TEXTURE6);
    gl.bindTexture(gl.TEXTURE_2D, this.image);
    gl.uniform1i(u.u_img, 6);
    gl.uniform2f(u.u_low, this.width, this.height);
    gl.uniform1f(u.u_fullh, this.fullHeight);
    gl.uniform1f(u.u_f, this.f);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
  }

  dispose(...textures) {
    const gl = this.gl;
    for (const t of textures) if (t) gl.deleteTexture(t);
    gl.deleteTexture(this.image);
    gl.deleteFramebuffer(this.fbo);
    gl.deleteFramebuffer(this.imageFbo);
    gl.deleteProgram(this.downArray.prog);
    gl.deleteProgram(this.downPlane.prog);
    gl.deleteProgram(this.up.prog);
  }
}

// -- the moving frames' rate, and the page's line when it is too slow -------------------------
//
// Measured (bench/bench_view_fps.py, docs/results.md): in headless chromium with software GL
// (SwiftShader) and chromium's default GPU compositing, every visible change of the page costs
// the browser's own compositing through SwiftShader, whatever the page draws: a loop that only
// changes a div's colour ran at 10-20 frames/s on a busy 2-core machine, the same with
// --disable-gpu-compositing at 60; the page's own moving frame composes in 3-5 ms.  So the
// page cannot reach 24 frames/s there by drawing less: it measures its rate and says why.

/** The WebGL renderer's name (WEBGL_debug_renderer_info's unmasked one where given). */
export function rendererName(gl) {
  const ext = gl.getExtension("WEBGL_debug_renderer_info");
  return String(gl.getParameter(ext ? ext.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
}

/** The renderer's short name: "SwiftShader", "llvmpipe", ... or its whole name. */
export function shortRenderer(name) {
  const m = /swiftshader|llvmpipe|softpipe|lavapipe/i.exec(name);
  return m ? { swiftshader: "SwiftShader", llvmpipe: "llvmpipe", softpipe: "softpipe",
    lavapipe: "lavapipe" }[m[0].toLowerCase()] : name;
}

/**
 * The frame rate of moving frames drawn back to back: the interval between two animation
 * frames that both drew one (so a slow drag's pauses are not counted, only how fast the
 * browser shows frames when the page has one every tick), over the last `spanMs` of them,
 * and now and then one frame's own composing time (drawn and waited for: the page's part of
 * the interval; the rest is the browser's).  A rate once `minMs` of intervals were measured.
 */
export class FrameMeter {
  constructor(spanMs = 2000, minMs = 1000, sampleEvery = 10) {
    this.spanMs = spanMs;
    this.minMs = minMs;
    this.sampleEvery = sampleEvery;
    this.intervals = [];
    this.total = 0;
    this.composeMs = [];
    this.lastTick = null;
    this.lastDrew = false;
    this.drawn = 0;
  }

  /** One animation frame at `now` (ms) that drew a moving frame (`drew`) or not. */
  tick(now, drew) {
    if (drew && this.lastDrew && this.lastTick != null) {
      const dt = now - this.lastTick;
      this.intervals.push(dt);
      this.total += dt;
      while (this.intervals.length > 2 && this.total - this.intervals[0] >= this.spanMs) {
        this.total -= this.intervals.shift();
      }
    }
    if (drew) this.drawn++;
    this.lastTick = now;
    this.lastDrew = drew;
  }

  /** Whether this frame should be timed (drawn and waited for): every sampleEvery-th. */
  sampleDue() { return this.drawn % this.sampleEvery === 0; }

  /** A timed frame's milliseconds (its JS and GL work, waited for). */
  composed(ms) {
    this.composeMs.push(ms);
    if (this.composeMs.length > 5) this.composeMs.shift();
  }

  /** {fps, frameMs, composeMs} once minMs of intervals were measured (at least 3), else null. */
  result() {
    if (this.intervals.length < 3 || this.total < this.minMs) return null;
    const ms = this.total / this.intervals.length;
    const compose = this.composeMs.length ? Math.min(...this.composeMs) : null;
    return { fps: 1000 / ms, frameMs: ms, composeMs: compose };
  }
}

/**
 * The page's one line when moving frames run below `goal` frames/s (null when they do not):
 * the rate measured, the renderer, where the time goes and what to do.
 */
export function fpsNotice(r, goal, renderer, software) {
  if (!r || r.fps >= goal) return null;
  const fps = r.fps < 10 ? r.fps.toFixed(1) : Math.round(r.fps);
  const gl = software ? `software WebGL (${shortRenderer(renderer)})` : `WebGL on ${renderer}`;
  const head = `moving frames: ${fps} fps (goal ${goal}), ${gl}`;
  const own = r.composeMs;
  if (own != null && own < 0.5 * r.frameMs) {
    const part = `a frame composes in ${own.toFixed(1)} ms of its ${Math.round(r.frameMs)}`;
    return software
      ? `${head}: ${part}; the rest is the browser compositing the page in software GL too` +
        " — start chromium with --disable-gpu-compositing, or use a browser with a GPU"
      : `${head}: ${part}; the rest is the browser's (a busy machine or a background tab)`;
  }
  const part = own != null ? `a frame composes in ${own.toFixed(1)} ms` : "composing is slow";
  return `${head}: ${part} — lower the moving resolution (?movescale=0.5)` +
    (software ? ", or use a browser with a GPU" : "");
}
