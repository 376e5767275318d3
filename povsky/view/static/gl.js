// povsky view: the GPU compositor (WebGL2).
//
// One fragment shader composes a frame exactly as `povsky still` does
// (povsky/compose/outputs.py): sum_k w_k L_k (basis images, constant layer, the sun's
// bounced-light keys; a half-float texture array; w_k per channel, a vec3: the coloured sky's
// weights, or the same number thrice for the grey sky) + colour * D (the frame's direct-sun
// image times the beam's colour per channel, blended with the next one while it arrives) + the
// exact seen sky at the escape direction d (povsky/compose/exactsky.py; povsky/view/scene.py's
// docstring): grey, tl2 * clear * (L3(d.s) - P(d.s)); in colour, per channel,
// tl2 (clear L3(d.s) g(d, s) - sum_j W_j P(d.s_j)) + t ovc(d) (overcast - W_ovc) with g
// Preetham's sky chromaticity as linear sRGB (povsky/sky/colour.py: sky_rgb), then exposure,
// the tone curve (ACES / Hable / linear, povsky/compose/tonemap.py) and sRGB.
//
// While the time moves the page does not run that sum per frame: the day table's key rows
// (every few of its rows) are each composed once by the same shader into a linear RGBA16F
// texture (render-to-texture, EXT_color_buffer_float; everything but the direct sun, scaled
// by the row's exposure so half floats neither overflow nor lose precision), kept in an LRU
// cache, and a moving frame is the blend of the two key rows around its time plus the
// (blended) direct-sun image: three texel fetches a pixel instead of 6-11 layers and the sky.
// When the time rests the page draws the exact sum again (main.js).  In software GL a
// moving frame is composed at a lower resolution and scaled up (moving.js: f = 2 at 640x480).

import { LowRes, isSoftware, movingFactor } from "./moving.js";

const MAX_LAYERS = 128;
const MAX_MONOMIAL = 16;
const MAX_SKY = 64;
const KEY_BUDGET = 256 * 2 ** 20; // bytes of precomposed key rows kept (RGBA16F: 8 a pixel)

const VERTEX = `#version 300 es
in vec2 a_pos;
void main() { gl_Position = vec4(a_pos, 0.0, 1.0); }`;

// exposure applied: the tone curve (povsky/compose/tonemap.py), then sRGB
const TONE = `uniform int u_curve;
float hable_raw(float x) {
  const float a = 0.15, b = 0.50, c = 0.10, d = 0.20, e = 0.02, f = 0.30;
  return ((x * (a * x + c * b) + d * e) / (x * (a * x + b) + d * f)) - e / f;
}

vec3 curve(vec3 x) {
  if (u_curve == 1) {  // Narkowicz 2015 ACES fit
    return (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
  }
  if (u_curve == 2) {  // Hable, exposure bias 2, white 11.2
    float w = hable_raw(11.2);
    return vec3(hable_raw(2.0 * x.r), hable_raw(2.0 * x.g), hable_raw(2.0 * x.b)) / w;
  }
  return x;
}

vec3 srgb(vec3 x) {
  x = clamp(x, 0.0, 1.0);
  vec3 lo = 12.92 * x;
  vec3 hi = 1.055 * pow(x, vec3(1.0 / 2.4)) - 0.055;
  return mix(hi, lo, vec3(lessThanEqual(x, vec3(0.0031308))));
}

vec3 tone(vec3 x) {
  return srgb(clamp(curve(max(x, vec3(0.0))), 0.0, 1.0));
}`;

const FRAGMENT = (n, nsky, linear) => `#version 300 es
#define N ${n}
#define NSKY ${nsky}
#define LINEAR ${linear ? 1 : 0}
precision highp float;
precision highp int;
precision highp sampler2D;
precision highp sampler2DArray;
uniform sampler2DArray u_layers;
uniform vec3 u_w[N];
uniform int u_idx[N];
uniform sampler2DArray u_direct;
uniform int u_da;
uniform int u_db;
uniform float u_blend;
uniform vec3 u_colour;
uniform sampler2D u_dir;
uniform sampler2D u_tl2;
uniform int u_sky;
uniform float u_clear;
uniform vec3 u_sun;
uniform vec3 u_cde;
uniform float u_mono[${MAX_MONOMIAL}];
uniform int u_nmono;
uniform float u_overcast;
uniform vec2 u_ab;
uniform vec2 u_chroma;
uniform float u_perez_x[5];
uniform float u_perez_y[5];
uniform mat3 u_xyz2rgb;
uniform vec3 u_sdir[NSKY];
uniform vec3 u_skyw[NSKY];
uniform vec3 u_ovcw;
uniform float u_exposure;
uniform int u_height;
uniform sampler2D u_skyimg;
uniform int u_hasskyimg;
out vec4 o_colour;

const float PI = 3.14159265358979323846;

${TONE}
float perez(float ct, float gamma, float cg, float k[5]) {
  return (1.0 + k[0] * exp(k[1] / ct)) * (1.0 + k[2] * exp(k[3] * gamma) + k[4] * cg * cg);
}

float poly(float x) {
  float p = 0.0;
  for (int j = ${MAX_MONOMIAL - 1}; j >= 0; j--) {
    if (j < u_nmono) p = p * x + u_mono[j];
  }
  return p;
}

// Preetham's sky colour at d for the sun s: linear sRGB of luminance 1, in gamut
vec3 sky_rgb(vec3 d, vec3 s, float cs) {
  float ct = max(d.z, 1e-9);
  float gamma = atan(length(cross(d, s)), cs);
  float x = u_chroma.x * perez(ct, gamma, cs, u_perez_x);
  float y = u_chroma.y * perez(ct, gamma, cs, u_perez_y);
  vec3 rgb = u_xyz2rgb * vec3(x / y, 1.0, (1.0 - x - y) / y);
  const vec3 LUM = vec3(0.2126, 0.7152, 0.0722);
  vec3 c = max(rgb, vec3(0.0));
  float cl = dot(c, LUM);
  return cl > 0.0 ? c * (dot(rgb, LUM) / cl) : vec3(0.0);
}

void main() {
  ivec2 p = ivec2(int(gl_FragCoord.x), u_height - 1 - int(gl_FragCoord.y));
  vec3 c = vec3(0.0);
  for (int k = 0; k < N; k++) {
    c += u_w[k] * texelFetch(u_layers, ivec3(p, u_idx[k]), 0).rgb;
  }
  if (u_da >= 0 && u_colour != vec3(0.0)) {
    vec3 d = texelFetch(u_direct, ivec3(p, u_da), 0).rgb;
    if (u_db >= 0 && u_blend > 0.0) {
      d = mix(d, texelFetch(u_direct, ivec3(p, u_db), 0).rgb, u_blend);
    }
    c += u_colour * d;
  }
  if (u_sky != 0) {  // 1: grey, 2: in colour
    vec3 t = texelFetch(u_tl2, p, 0).rgb;
    if (t != vec3(0.0)) {
      vec3 dir = texelFetch(u_dir, p, 0).rgb;
      float cs = clamp(dot(dir, u_sun), -1.0, 1.0);
      float chi = acos(cs);
      float ind = 1.0 + u_cde.x * (exp(u_cde.y * chi) - exp(u_cde.y * PI / 2.0))
                  + u_cde.z * cs * cs;
      if (u_sky == 1) {
        c += t * (u_clear * (ind - poly(cs)));
      } else {
        vec3 fit = vec3(0.0);
        for (int j = 0; j < NSKY; j++) {
          fit += u_skyw[j] * poly(clamp(dot(dir, u_sdir[j]), -1.0, 1.0));
        }
        vec3 e = u_clear * ind * sky_rgb(dir, u_sun, cs) - fit;
        float l2 = 1.0 + u_ab.x * exp(u_ab.y / dir.z);  // t = tl2 / L2 (dir.z > 0 here)
        c += t * e + (t / l2) * ((1.0 + 2.0 * dir.z) / 3.0) * (u_overcast - u_ovcw);
      }
    }
  }
  // a frame's own sky (povsky still --sky-model cie:N): its exact seen sky computed by the
  // server (scene.py sky_image), not the bake's sky above
  if (u_hasskyimg != 0) c += texelFetch(u_skyimg, p, 0).rgb;
#if LINEAR
  o_colour = vec4(c * u_exposure, 1.0);  // a key row: linear, times its own exposure
#else
  o_colour = vec4(tone(c * u_exposure), 1.0);
#endif
}`;

// a moving frame: the blend of two key rows (linear, each times its exposure: u_inv undoes
// it) plus the beam's colour times the direct-sun image (two blended while one arrives)
const BLEND = `#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;
precision highp sampler2DArray;
uniform sampler2D u_ka;
uniform sampler2D u_kb;
uniform vec2 u_inv;
uniform float u_t;
uniform sampler2DArray u_direct;
uniform int u_da;
uniform int u_db;
uniform float u_blend;
uniform vec3 u_colour;
uniform float u_exposure;
uniform int u_height;
out vec4 o_colour;
${TONE}

void main() {
  ivec2 q = ivec2(gl_FragCoord.xy);  // the key rows are stored as the canvas shows them
  vec3 c = texelFetch(u_ka, q, 0).rgb * u_inv.x;
  if (u_t > 0.0) c = mix(c, texelFetch(u_kb, q, 0).rgb * u_inv.y, u_t);
  if (u_da >= 0) {
    ivec2 p = ivec2(q.x, u_height - 1 - q.y);
    vec3 d = texelFetch(u_direct, ivec3(p, u_da), 0).rgb;
    if (u_db >= 0 && u_blend > 0.0) {
      d = mix(d, texelFetch(u_direct, ivec3(p, u_db), 0).rgb, u_blend);
    }
    c += u_colour * d;
  }
  o_colour = vec4(tone(c * u_exposure), 1.0);
}`;

function compile(gl, type, source) {
  const s = gl.createShader(type);
  gl.shaderSource(s, source);
  gl.compileShader(s);
  if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) {
    throw new Error("shader: " + gl.getShaderInfoLog(s));
  }
  return s;
}

/** RGB data as RGBA (alpha 0): four-channel textures, which SwiftShader fetches several
 * times faster than three-channel ones (an RGB16F direct-sun array cost a moving frame at
 * 640x480 more than its two RGBA16F key rows together). */
function rgba(data) {
  const out = new data.constructor((data.length / 3) * 4);
  for (let i = 0, j = 0; i < data.length; i += 3, j += 4) {
    out[j] = data[i]; out[j + 1] = data[i + 1]; out[j + 2] = data[i + 2];
  }
  return out;
}

function arrayTexture(gl, unit, internal, type, width, height, depth, data) {
  const tex = gl.createTexture();
  gl.activeTexture(gl.TEXTURE0 + unit);
  gl.bindTexture(gl.TEXTURE_2D_ARRAY, tex);
  gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D_ARRAY, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texImage3D(gl.TEXTURE_2D_ARRAY, 0, internal, width, height, depth, 0, gl.RGBA, type, data);
  return tex;
}

function planeTexture(gl, unit, width, height, data) {
  const tex = gl.createTexture();
  gl.activeTexture(gl.TEXTURE0 + unit);
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, width, height, 0, gl.RGBA, gl.FLOAT, rgba(data));
  return tex;
}

export const CURVES = { linear: 0, aces: 1, hable: 2 };

export class Compositor {
  /** `scale`: the moving frames' resolution (moving.js, movingFactor): null for the default
   * (in software GL at most 320x240 pixels, else the canvas's own). */
  constructor(canvas, width, height, scale = null) {
    const gl = canvas.getContext("webgl2", {
      antialias: false, alpha: false, depth: false, stencil: false,
      premultipliedAlpha: false, preserveDrawingBuffer: false,
    });
    if (!gl) throw new Error("this browser has no WebGL2: the page cannot compose");
    canvas.width = width;
    canvas.height = height;
    // shown at the frame's own proportions whatever size its drawing buffer has (moving
    // frames at a lower resolution are drawn into a smaller buffer the page scales up)
    canvas.style.aspectRatio = `${width} / ${height}`;
    this.canvas = canvas;
    this.canvasLow = false; // the drawing buffer at the moving size (scaled up by the page)
    // moving frames at a lower resolution: scaled up by the page (CSS, bilinear: no
    // full-resolution pass in software GL) or, false, by a GL pass (the measured error)
    this.cssUpscale = true;
    this.gl = gl;
    this.width = width;
    this.height = height;
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    const buf = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, buf);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 3, -1, -1, 3]), gl.STATIC_DRAW);
    this.programs = new Map();
    gl.viewport(0, 0, width, height);
    this.nLayers = 0;
    this.directSlots = new Map(); // id -> layer of the direct texture array
    this.directData = [];
    this.directCapacity = 0;
    this.hasSky = false;
    this.nSky = 0; // the bake's sky images (the coloured exact sky's fitted part)
    // empty placeholders so every sampler is complete
    const one = new Uint16Array(4);
    this.layerTex = arrayTexture(gl, 0, gl.RGBA16F, gl.HALF_FLOAT, 1, 1, 1, one);
    this.directTex = arrayTexture(gl, 1, gl.RGBA16F, gl.HALF_FLOAT, 1, 1, 1, one);
    this.dirTex = planeTexture(gl, 2, 1, 1, new Float32Array(3));
    this.tl2Tex = planeTexture(gl, 3, 1, 1, new Float32Array(3));
    this.skyImgTex = planeTexture(gl, 5, 1, 1, new Float32Array(3));
    this.skyImgKey = null; // the frame whose own exact seen sky skyImgTex holds
    // the key rows (precomposed): id -> {tex, inv}, least recently used first
    this.canPrecompose = !!gl.getExtension("EXT_color_buffer_float");
    this.keys = new Map();
    this.spare = []; // evicted keys' textures, reused
    this.keyCapacity = Math.max(4, Math.floor(KEY_BUDGET / (8 * width * height)));
    this.fbo = this.canPrecompose ? gl.createFramebuffer() : null;
    this.blendProgram = null;
    this.software = isSoftware(gl);
    this.low = null; // the moving frames' side at 1/f of the size (LowRes), or none
    this.setMovingScale(scale);
  }

  /** The canvas's drawing buffer at the moving size (low) or its own; its CSS class
   * "moving" scales it up smoothly. */
  _canvasSize(low) {
    if (low === this.canvasLow) return;
    const [w, h] = low ? this.movingSize : [this.width, this.height];
    this.canvas.width = w;
    this.canvas.height = h;
    this.canvas.classList.toggle("moving", low);
    this.canvasLow = low;
  }

  /** Bind where a moving frame at the lower resolution is drawn: the canvas itself (made
   * that small) or the low image a GL pass scales up (finishLow). */
  _beginLow() {
    if (this.cssUpscale) {
      this._canvasSize(true);
      this.gl.bindFramebuffer(this.gl.FRAMEBUFFER, null);
      this.gl.viewport(0, 0, ...this.movingSize);
    } else {
      this._canvasSize(false);
      this.low.begin();
    }
  }

  _finishLow() {
    if (this.cssUpscale) this.gl.viewport(0, 0, this.width, this.height);
    else this.low.finish();
  }

  /** The moving frames' factor f: composed at 1/f of the canvas's width and height. */
  get movingFactor() { return this.low ? this.low.f : 1; }

  /** The moving frames' size [width, height]. */
  get movingSize() { return this.low ? [this.low.width, this.low.height] : [this.width, this.height]; }

  /** Compose moving frames at 1/f of the size (`scale` as movingFactor takes it); the key
   * rows are forgotten, the low-resolution copies of the textures made from the full ones. */
  setMovingScale(scale = null) {
    const f = this.canPrecompose ? movingFactor(this.width, this.height, this.software, scale) : 1;
    if (f === this.movingFactor) return f;
    this._canvasSize(false);
    this.clearKeys();
    this.spare = [];
    if (this.low) {
      this.low.dispose(this.lowLayers, this.lowDirect, this.lowDir, this.lowTl2);
      this.low = null;
      this.lowLayers = this.lowDirect = this.lowDir = this.lowTl2 = null;
    }
    if (f > 1) {
      this.low = new LowRes(this.gl, this.width, this.height, f);
      this._lowLayers();
      this._lowEscape();
      this._lowDirect(0, this.directData.length);
    }
    this.keyCapacity = Math.max(4, Math.floor(KEY_BUDGET / (8 * this.movingSize[0] * this.movingSize[1])));
    return f;
  }

  _lowLayers() {
    if (!this.low) return;
    const gl = this.gl;
    if (this.lowLayers) gl.deleteTexture(this.lowLayers);
    this.lowLayers = this.low.downsampleArray(this.layerTex, Math.max(1, this.nLayers), gl.RGBA16F);
  }

  _lowEscape() {
    if (!this.low) return;
    const gl = this.gl;
    if (this.lowDir) gl.deleteTexture(this.lowDir);
    if (this.lowTl2) gl.deleteTexture(this.lowTl2);
    this.lowTl2 = this.low.downsamplePlane(this.tl2Tex);
    this.lowDir = this.hasSky ? this.low.downsamplePlane(this.dirTex, this.tl2Tex)
      : this.low.downsamplePlane(this.dirTex);
  }

  /** The low-resolution direct-sun array: slots [first, end) box-averaged (all of it anew
   * when the full array was reallocated). */
  _lowDirect(first, end) {
    if (!this.low) return;
    const gl = this.gl;
    const depth = Math.max(1, this.directCapacity);
    if (!this.lowDirect || this.lowDirectDepth !== depth) {
      if (this.lowDirect) gl.deleteTexture(this.lowDirect);
      this.lowDirect = null;
      this.lowDirectDepth = depth;
      first = 0;
    }
    this.lowDirect = this.low.downsampleArray(this.directTex, depth, gl.RGBA16F,
      this.lowDirect, first, Math.max(first, end));
  }

  /** The shader summing n layers (the loop's length a constant, so it is unrolled), built
   * once per n: a frame sums only its layers of non-zero weight (on the bundled interior
   * 6-11 of 14: the sun's bounced light needs only the keys near the sun). */
  program(n, linear = false) {
    n = Math.max(1, n);
    const nsky = Math.max(1, this.nSky);
    const key = `${n}|${nsky}|${linear}`;
    const known = this.programs.get(key);
    if (known) return known;
    const gl = this.gl;
    const prog = gl.createProgram();
    gl.attachShader(prog, compile(gl, gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(prog, compile(gl, gl.FRAGMENT_SHADER, FRAGMENT(n, nsky, linear)));
    gl.linkProgram(prog);
    if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) {
      throw new Error("shader link: " + gl.getProgramInfoLog(prog));
    }
    gl.useProgram(prog);
    const u = {};
    for (const name of ["u_layers", "u_w", "u_idx", "u_direct", "u_da", "u_db", "u_blend",
      "u_colour", "u_dir", "u_tl2", "u_sky", "u_clear", "u_sun", "u_cde", "u_mono", "u_nmono",
      "u_overcast", "u_ab", "u_chroma", "u_perez_x", "u_perez_y", "u_xyz2rgb", "u_sdir",
      "u_skyw", "u_ovcw", "u_exposure", "u_curve", "u_height", "u_skyimg", "u_hasskyimg"]) {
      u[name] = gl.getUniformLocation(prog, name);
    }
    gl.uniform1i(u.u_layers, 0);
    gl.uniform1i(u.u_direct, 1);
    gl.uniform1i(u.u_dir, 2);
    gl.uniform1i(u.u_tl2, 3);
    if (u.u_skyimg) gl.uniform1i(u.u_skyimg, 5);
    gl.uniform1i(u.u_height, this.height);
    const entry = { prog, u, loc: gl.getAttribLocation(prog, "a_pos") };
    this.programs.set(key, entry);
    return entry;
  }

  /** The layers (each a Uint16Array of H*W*3 half floats), uploaded once. */
  setLayers(layers) {
    const gl = this.gl;
    if (layers.length > MAX_LAYERS) throw new Error(`more than ${MAX_LAYERS} layers`);
    const n = this.width * this.height * 3;
    const n4 = this.width * this.height * 4;
    const all = new Uint16Array(n4 * Math.max(1, layers.length));
    layers.forEach((a, k) => all.set(rgba(a), k * n4));
    gl.deleteTexture(this.layerTex);
    this.layerTex = arrayTexture(gl, 0, gl.RGBA16F, gl.HALF_FLOAT, this.width, this.height,
      Math.max(1, layers.length), all);
    this.nLayers = layers.length;
    this.clearKeys();
    this._lowLayers();
  }

  /** The decoded escape pass: directions and throughput x gradation (Float32Array each). */
  setEscape(direction, tl2) {
    const gl = this.gl;
    gl.deleteTexture(this.dirTex);
    gl.deleteTexture(this.tl2Tex);
    this.dirTex = planeTexture(gl, 2, this.width, this.height, direction);
    this.tl2Tex = planeTexture(gl, 3, this.width, this.height, tl2);
    this.hasSky = true;
    this._lowEscape();
  }

  hasDirect(id) { return this.directSlots.has(id); }

  /** The exact seen sky of the frame `key` whose sky is its own (a CIE type, not the
   * bake's): a Float32Array of H*W*3, added as it is (one frame at a time). */
  setSkyImage(key, data) {
    const gl = this.gl;
    gl.deleteTexture(this.skyImgTex);
    this.skyImgTex = planeTexture(gl, 5, this.width, this.height, data);
    this.skyImgKey = key;
  }

  /** Add a direct-sun image (Uint16Array, RGB); the texture array grows by doubling. */
  addDirect(id, data) {
    if (this.directSlots.has(id)) return this.directSlots.get(id);
    const gl = this.gl;
    const slot = this.directData.length;
    data = rgba(data);
    this.directData.push(data);
    this.directSlots.set(id, slot);
    const n = this.width * this.height * 4;
    if (slot >= this.directCapacity) {
      this.directCapacity = Math.max(8, 2 * this.directCapacity, slot + 1);
      const all = new Uint16Array(n * this.directCapacity);
      this.directData.forEach((a, k) => all.set(a, k * n));
      gl.deleteTexture(this.directTex);
      this.directTex = arrayTexture(gl, 1, gl.RGBA16F, gl.HALF_FLOAT, this.width, this.height,
        this.directCapacity, all);
    } else {
      gl.activeTexture(gl.TEXTURE1);
      gl.bindTexture(gl.TEXTURE_2D_ARRAY, this.directTex);
      gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, slot, this.width, this.height, 1,
        gl.RGBA, gl.HALF_FLOAT, data);
    }
    this._lowDirect(slot, slot + 1);
    return slot;
  }

  /** The sky's constants (info.sky: a..e, monomial, directions, perez_x/y, xyz_to_rgb). */
  setSky(sky) {
    this.sky = sky;
    this.nSky = Math.min(MAX_SKY, sky.directions.length);
    const dirs = new Float32Array(3 * Math.max(1, this.nSky));
    sky.directions.slice(0, this.nSky).forEach((d, j) => dirs.set(d, 3 * j));
    this.skyDirs = dirs;
    this.mono = new Float32Array(MAX_MONOMIAL);
    sky.monomial.slice(0, MAX_MONOMIAL).forEach((v, j) => { this.mono[j] = v; });
    // column-major for uniformMatrix3fv: the transpose of the rows
    const m = sky.xyz_to_rgb;
    this.xyz2rgb = new Float32Array([m[0][0], m[1][0], m[2][0], m[0][1], m[1][1], m[2][1],
      m[0][2], m[1][2], m[2][2]]);
  }

  /**
   * Compose one frame.  f: {weights (K numbers, or 3 rows of K: per channel), colour (a
   * number or [r, g, b]), directA, directB (ids or null), blend, sun [x,y,z], clear, overcast,
   * chroma [kx, ky], sky_fix (bool), exposure, curve ("aces"...), sky (bool)}; the sky's
   * constants from setSky.  Coloured when the weights are per channel.
   */
  draw(f) {
    this._canvasSize(false);
    this._compose(f, false);
  }

  /** A moving frame summed in full (no key rows yet) at the moving resolution, scaled up. */
  drawMoving(f) {
    if (!this.low) { this._compose(f, false); return; }
    this._beginLow();
    this._compose(f, false, true);
    this._finishLow();
  }

  /** The frame f's exact sum: tone mapped to the canvas, or (linear) its linear radiance
   * times f.exposure, without the direct sun, to the framebuffer bound (a key row); `low`:
   * from the low-resolution textures, into the bound framebuffer at the moving size. */
  _compose(f, linear, low = false) {
    const gl = this.gl;
    const sky = this.sky;
    const rgb = Array.isArray(f.weights[0]);
    const rows = rgb ? f.weights : [f.weights, f.weights, f.weights];
    const idx = [];
    const wts = [];
    for (let k = 0; k < Math.min(this.nLayers, rows[0].length); k++) {
      if (rows[0][k] !== 0 || rows[1][k] !== 0 || rows[2][k] !== 0) {
        idx.push(k);
        wts.push(rows[0][k], rows[1][k], rows[2][k]);
      }
    }
    if (idx.length === 0) { idx.push(0); wts.push(0, 0, 0); }
    const { prog, u, loc } = this.program(idx.length, linear);
    gl.useProgram(prog);
    gl.enableVertexAttribArray(loc);
    gl.vertexAttribPointer(loc, 2, gl.FLOAT, false, 0, 0);
    low = low && !!this.low;
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, low ? this.lowLayers : this.layerTex);
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, low ? this.lowDirect : this.directTex);
    gl.activeTexture(gl.TEXTURE2);
    gl.bindTexture(gl.TEXTURE_2D, low ? this.lowDir : this.dirTex);
    gl.activeTexture(gl.TEXTURE3);
    gl.bindTexture(gl.TEXTURE_2D, low ? this.lowTl2 : this.tl2Tex);
    const ownSky = !linear && !low && !!f.sky && f.sky_image != null
      && f.sky_image === this.skyImgKey;
    gl.activeTexture(gl.TEXTURE5);
    gl.bindTexture(gl.TEXTURE_2D, this.skyImgTex);
    const [w, h] = low ? this.movingSize : [this.width, this.height];
    gl.viewport(0, 0, w, h);
    gl.uniform1i(u.u_height, h);
    gl.uniform3fv(u.u_w, new Float32Array(wts));
    gl.uniform1iv(u.u_idx, new Int32Array(idx));
    const slot = (id) => (id != null && this.directSlots.has(id) ? this.directSlots.get(id) : -1);
    gl.uniform1i(u.u_da, linear ? -1 : slot(f.directA));
    gl.uniform1i(u.u_db, linear ? -1 : slot(f.directB));
    gl.uniform1f(u.u_blend, f.blend || 0);
    const colour = Array.isArray(f.colour) ? f.colour : [f.colour || 0, f.colour || 0,
      f.colour || 0];
    gl.uniform3fv(u.u_colour, new Float32Array(colour));
    // the correction's frames (scene.py: sky_fix): grey, a clear sky; in colour also an
    // overcast one the bake has no overcast image of
    const skyOn = f.sky && this.hasSky && (rgb ? !!f.sky_fix : (f.clear || 0) !== 0);
    gl.uniform1i(u.u_sky, skyOn ? (rgb ? 2 : 1) : 0);
    gl.uniform1f(u.u_clear, f.clear || 0);
    gl.uniform3fv(u.u_sun, f.sun);
    gl.uniform3f(u.u_cde, sky.c, sky.d, sky.e);
    gl.uniform1fv(u.u_mono, this.mono);
    gl.uniform1i(u.u_nmono, Math.min(MAX_MONOMIAL, sky.monomial.length));
    if (rgb && skyOn) {
      const nsky = Math.max(1, this.nSky);
      const sw = new Float32Array(3 * nsky);
      for (let j = 0; j < this.nSky; j++) {
        sw[3 * j] = rows[0][j]; sw[3 * j + 1] = rows[1][j]; sw[3 * j + 2] = rows[2][j];
      }
      const o = this.nSky; // the overcast image follows the sky images
      const ovc = sky.overcast_image ? [rows[0][o], rows[1][o], rows[2][o]] : [0, 0, 0];
      gl.uniform3fv(u.u_sdir, this.skyDirs);
      gl.uniform3fv(u.u_skyw, sw);
      gl.uniform3fv(u.u_ovcw, new Float32Array(ovc));
      gl.uniform1f(u.u_overcast, f.overcast || 0);
      gl.uniform2f(u.u_ab, sky.a, sky.b);
      gl.uniform2fv(u.u_chroma, new Float32Array(f.chroma));
      gl.uniform1fv(u.u_perez_x, new Float32Array(sky.perez_x));
      gl.uniform1fv(u.u_perez_y, new Float32Array(sky.perez_y));
      gl.uniformMatrix3fv(u.u_xyz2rgb, false, this.xyz2rgb);
    }
    if (u.u_hasskyimg) gl.uniform1i(u.u_hasskyimg, ownSky ? 1 : 0);
    gl.uniform1f(u.u_exposure, f.exposure);
    gl.uniform1i(u.u_curve, CURVES[f.curve] ?? 1);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    if (low) gl.viewport(0, 0, this.width, this.height);
  }

  // -- the key rows ------------------------------------------------------------------------

  hasKey(id) { return this.keys.has(id); }

  /** Forget every key row (the day's table changed). */
  clearKeys() {
    for (const k of this.keys.values()) this.spare.push(k.tex);
    this.keys.clear();
  }

  /** Compose the table row f (its exact weights and sky, no direct sun) once into a linear
   * RGBA16F texture under id (at the moving resolution), evicting the least recently used
   * key beyond the capacity. */
  precompose(id, f) {
    if (this.keys.has(id)) return;
    const gl = this.gl;
    while (this.keys.size >= this.keyCapacity) {
      const [old, k] = this.keys.entries().next().value;
      this.keys.delete(old);
      this.spare.push(k.tex);
    }
    let tex = this.spare.pop();
    if (!tex) {
      tex = gl.createTexture();
      gl.activeTexture(gl.TEXTURE4);
      gl.bindTexture(gl.TEXTURE_2D, tex);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
      gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
      gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA16F, ...this.movingSize);
      gl.bindTexture(gl.TEXTURE_2D, null);
    }
    gl.bindFramebuffer(gl.FRAMEBUFFER, this.fbo);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
    // the row's own exposure keeps its values near 0.18: in half float's range and precision
    const scale = f.exposure > 0 && Number.isFinite(f.exposure) ? f.exposure : 1;
    this._compose({ ...f, exposure: scale, directA: null, directB: null }, true, !!this.low);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    this.keys.set(id, { tex, inv: 1 / scale });
  }

  _blendProgram() {
    if (this.blendProgram) return this.blendProgram;
    const gl = this.gl;
    const prog = gl.createProgram();
    gl.attachShader(prog, compile(gl, gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(prog, compile(gl, gl.FRAGMENT_SHADER, BLEND));
    gl.linkProgram(prog);
    if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) {
      throw new Error("shader link: " + gl.getProgramInfoLog(prog));
    }
    gl.useProgram(prog);
    const u = {};
    for (const name of ["u_ka", "u_kb", "u_inv", "u_t", "u_direct", "u_da", "u_db", "u_blend",
      "u_colour", "u_exposure", "u_curve", "u_height"]) {
      u[name] = gl.getUniformLocation(prog, name);
    }
    gl.uniform1i(u.u_ka, 4);
    gl.uniform1i(u.u_kb, 5);
    gl.uniform1i(u.u_direct, 1);
    this.blendProgram = { prog, u, loc: gl.getAttribLocation(prog, "a_pos") };
    return this.blendProgram;
  }

  /** A moving frame: key rows a and b (precomposed) blended by t, plus colour times the
   * direct-sun image (f.directA, blended with f.directB by f.blend), exposure, tone curve;
   * at the moving resolution, scaled up. */
  drawBlend(a, b, t, f) {
    const gl = this.gl;
    const ka = this.keys.get(a);
    const kb = this.keys.get(b) || ka;
    // most recently used last
    this.keys.delete(a); this.keys.set(a, ka);
    if (b !== a && this.keys.has(b)) { this.keys.delete(b); this.keys.set(b, kb); }
    const { prog, u, loc } = this._blendProgram();
    gl.useProgram(prog);
    gl.enableVertexAttribArray(loc);
    gl.vertexAttribPointer(loc, 2, gl.FLOAT, false, 0, 0);
    gl.activeTexture(gl.TEXTURE4);
    gl.bindTexture(gl.TEXTURE_2D, ka.tex);
    gl.activeTexture(gl.TEXTURE5);
    gl.bindTexture(gl.TEXTURE_2D, kb.tex);
    gl.activeTexture(gl.TEXTURE1);
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, this.low ? this.lowDirect : this.directTex);
    if (this.low) this._beginLow();
    gl.uniform1i(u.u_height, this.movingSize[1]);
    gl.uniform2f(u.u_inv, ka.inv, kb.inv);
    gl.uniform1f(u.u_t, b === a ? 0 : t);
    const colour = Array.isArray(f.colour) ? f.colour : [f.colour || 0, f.colour || 0,
      f.colour || 0];
    const slot = (id) => (id != null && this.directSlots.has(id) ? this.directSlots.get(id) : -1);
    const on = colour.some((v) => v !== 0);
    gl.uniform1i(u.u_da, on ? slot(f.directA) : -1);
    gl.uniform1i(u.u_db, on ? slot(f.directB) : -1);
    gl.uniform1f(u.u_blend, f.blend || 0);
    gl.uniform3fv(u.u_colour, new Float32Array(colour));
    gl.uniform1f(u.u_exposure, f.exposure);
    gl.uniform1i(u.u_curve, CURVES[f.curve] ?? 1);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
    if (this.low) this._finishLow();
  }

  /** The canvas as RGBA bytes, bottom row first (as GL reads it): a moving frame at the
   * lower resolution must have been drawn with cssUpscale false (scaled up in GL). */
  rawPixels() {
    const gl = this.gl;
    if (this.canvasLow) throw new Error("the canvas holds a low-resolution moving frame");
    const rgba = new Uint8Array(this.width * this.height * 4);
    gl.readPixels(0, 0, this.width, this.height, gl.RGBA, gl.UNSIGNED_BYTE, rgba);
    return rgba;
  }

  /** The canvas as RGB bytes, top row first (for tests). */
  pixels() {
    const { width, height } = this;
    const rgba = this.rawPixels();
    const rgb = new Uint8Array(width * height * 3);
    for (let y = 0; y < height; y++) {
      const src = (height - 1 - y) * width * 4;
      for (let x = 0; x < width; x++) {
        rgb.set(rgba.subarray(src + 4 * x, src + 4 * x + 3), (y * width + x) * 3);
      }
    }
    return rgb;
  }

  /** Wait until the GPU has composed what was drawn (one pixel read back). */
  sync() {
    const px = new Uint8Array(4);
    this.gl.readPixels(0, 0, 1, 1, this.gl.RGBA, this.gl.UNSIGNED_BYTE, px);
  }
}
