"""The compositor: frames = weights @ basis (paper eq. 4; eq. 12 with the weights of eq. 13),
exposure, tone mapping.  Pure numpy, bounded memory.

* ``basis`` is ``(K, P)`` float32, one row per basis image (``P = H*W*3``), from
  :meth:`povsky.bake.bakedir.Bake.load_basis`; ``weights`` ``(F, K)`` from
  :func:`povsky.sky.weights.image_weights` (sky images, overcast, lamps with its gain).
* Frames are computed in chunks of ``n`` frames, one float32 GEMM per chunk
  (``(n, K) @ (K, P)``): the basis is streamed from memory once per chunk instead of once per
  frame.  ``n`` comes from a memory budget (default 128 MiB of float32 output), so a video is
  never held in memory (:func:`compose_frames`, linear float32 frames).
* The video path (:func:`render_uint8`) also blocks over pixels: per chunk of 8 frames and
  tile of 65536 values one small GEMM whose output is tone mapped while still in cache, with
  OpenBLAS single-threaded (:func:`blas_threads`); its speed is measured by
  ``bench/bench_compose.py`` (docs/results.md).
* Exposure is a per-frame multiplier folded into the weights (frames are linear).  Automatic
  exposure uses the luminance of a fixed subset of pixels (:func:`luminance_samples`): by
  linearity the subset's luminances for every frame are ``weights @ samples``, a tiny GEMM, so
  per-frame *and* whole-day statistics cost nothing like composing the frames (and the day
  mode needs no second pass over the frames).  Any statistic is exact on the samples this way,
  percentiles included (the mean would also follow from per-image means, but it is a poor
  exposure statistic).  Statistics are over the lit pixels only (above 1e-4 of the
  frame's bright end, :func:`povsky.compose.tonemap.lit_statistic`), so the black around a
  groundless scene's object does not count.  The default is the log-average luminance mapped
  to 0.18 (Reinhard et al. 2002's "key"): robust to a few hot pixels and to a bright window,
  and on the bundled interior it exposed the room well, where the 99th percentile (``p99``,
  mapped to display 0.9, the alternative that avoids clipping) exposed for the sky seen
  through the window and left the room at ~6 % grey.
* **Colour** (:mod:`povsky.sky.colourfit`): weights may be per channel, ``(F, 3, K)``; channel
  c of a frame is then ``weights[:, c] @ basis[:, c::3]`` (:func:`channel_matmul`: one GEMM
  per channel on a contiguous copy of that channel's values; tiles hold whole pixels)
  (its speed against grey weights: docs/results.md, "Measurements behind design
  choices"); exposure statistics take :func:`channel_samples`.
* Negative composite values are clamped at 0; the values below ``-noise_floor`` (exposed
  display-linear units, white = 1) are counted per frame.
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from povsky.compose.tonemap import ToneMapper, display_input, lit_statistic
from povsky.errors import ParameterError, PovskyError

__all__ = [
    "DEFAULT_BUDGET",
    "NOISE_FLOOR",
    "channel_matmul",
    "channel_samples",
    "chunk_size",
    "compose_chunks",
    "compose_frames",
    "luminance_samples",
    "sample_pixels",
    "sample_luminance",
    "frame_statistic",
    "luminance_statistic",
    "exposure_scales",
    "FrameStats",
    "render_uint8",
    "blas_threads",
]

DEFAULT_BUDGET = 128 * 2**20
#: Negative values smaller than this (exposed units, white = 1) are noise: about the half-float
#: precision floor (5e-4 relative) times the steering weights' noise gain (<= 2.5).
NOISE_FLOOR = 1e-3
LUMA = np.array([0.2126, 0.7152, 0.0722], dtype=np.float32)  # Rec. 709 / sRGB luminance


def chunk_size(n_values: int, n_frames: int, memory_budget: int = DEFAULT_BUDGET) -> int:
    """Frames per chunk so that the float32 chunk output ``(n, P)`` fits ``memory_budget``."""
    per = max(1, int(n_values)) * 4
    return int(max(1, min(max(1, n_frames), memory_budget // per)))


def _check(basis: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    b = np.asarray(basis)
    if b.ndim != 2:
        raise ValueError(f"basis must be (K, P), got {b.shape}")
    if b.dtype != np.float32 or not b.flags.c_contiguous:
        b = np.ascontiguousarray(b, dtype=np.float32)
    w = np.asarray(weights, dtype=np.float32)
    if w.ndim == 1:
        w = w[None, :]
    colour = w.ndim == 3 and w.shape[1] == 3
    if not (w.ndim == 2 or colour) or w.shape[-1] != b.shape[0]:
        raise ValueError(f"weights {w.shape} do not match basis {b.shape} (need (F, "
                         f"{b.shape[0]}) or, per channel, (F, 3, {b.shape[0]}))")
    if colour and b.shape[1] % 3:
        raise ValueError(f"per-channel weights need RGB basis rows, got {b.shape[1]} values")
    if not np.all(np.isfinite(w)):
        raise PovskyError("the image weights contain NaN or infinity (check the sun and b values)")
    return b, w


def channel_matmul(w: np.ndarray, b: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``out[f, 3p + c] = sum_k w[f, c, k] b[k, 3p + c]``: per-channel weights (m, 3, K) on
    interleaved RGB rows (K, 3Q) into ``out`` (m, 3Q) float32 (one GEMM per channel on a
    contiguous copy of that channel's values).  Plain ``w @ b`` for weights (m, K)."""
    if w.ndim == 2:
        return np.matmul(w, b, out=out)
    m = w.shape[0]
    o3 = out.reshape(m, -1, 3)
    b3 = b.reshape(b.shape[0], -1, 3)
    for c in range(3):
        o3[:, :, c] = np.ascontiguousarray(w[:, c, :]) @ np.ascontiguousarray(b3[:, :, c])
    return out


def compose_chunks(
    basis: np.ndarray,
    weights: np.ndarray,
    chunk: int | None = None,
    memory_budget: int = DEFAULT_BUDGET,
    reuse: bool = True,
) -> Iterator[tuple[int, np.ndarray]]:
    """Yield ``(first frame index, (n, P) float32)`` per chunk: ``weights[i:i+n] @ basis``.

    With ``reuse`` the same output buffer is reused for every chunk (valid until the next
    one is requested): no allocation or page faults per chunk.
    """
    b, w = _check(basis, weights)
    F, P = w.shape[0], b.shape[1]
    n = chunk if chunk is not None else chunk_size(P, F, memory_budget)
    n = max(1, min(int(n), max(F, 1)))
    buf = np.empty((n, P), dtype=np.float32) if reuse else None
    for i in range(0, F, n):
        m = min(n, F - i)
        out = buf[:m] if buf is not None else np.empty((m, P), dtype=np.float32)
        channel_matmul(w[i:i + m], b, out)
        yield i, out


def compose_frames(
    basis: np.ndarray,
    weights: np.ndarray,
    height: int,
    width: int,
    chunk: int | None = None,
    memory_budget: int = DEFAULT_BUDGET,
) -> Iterator[np.ndarray]:
    """Yield linear float32 frames ``(H, W, 3)``, ``sum_k weights[f, k] * basis[k]`` (eq. 4).

    Each chunk gets a fresh buffer, so yielded frames stay valid; memory is bounded as long as
    the caller does not keep them all.
    """
    if basis.shape[1] != height * width * 3:
        raise ValueError(f"basis rows have {basis.shape[1]} values, not {height}x{width}x3")
    for _, block in compose_chunks(basis, weights, chunk, memory_budget, reuse=False):
        for row in block:
            yield row.reshape(height, width, 3)


# --------------------------------------------------------------------------------------------
# exposure


def sample_pixels(n_pix: int, n_samples: int = 16384, seed: int = 0) -> np.ndarray:
    """The fixed random subset of pixel indices that :func:`luminance_samples` uses."""
    s = min(int(n_samples), int(n_pix))
    rng = np.random.default_rng(seed)
    return np.sort(rng.choice(n_pix, size=s, replace=False)) if s < n_pix else np.arange(n_pix)


def luminance_samples(basis: np.ndarray, n_samples: int = 16384, seed: int = 0) -> np.ndarray:
    """Luminance (Rec. 709) of a fixed random subset of pixels of every basis image, (K, S).

    The frames' luminances at those pixels are then ``weights @ samples`` (linearity); a
    per-frame image (the direct sun) adds its own row of samples at the same pixels.
    """
    b = np.asarray(basis)
    n_pix = b.shape[1] // 3
    pix = sample_pixels(n_pix, n_samples, seed)
    rgb = b.reshape(b.shape[0], n_pix, 3)[:, pix, :]
    return (rgb.astype(np.float32) @ LUMA).astype(np.float32)


sample_luminance = luminance_samples


def channel_samples(basis: np.ndarray, n_samples: int = 16384, seed: int = 0) -> np.ndarray:
    """Each channel of every basis image at :func:`luminance_samples`' pixels, (3, K, S): for
    per-channel weights (F, 3, K) the frames' luminances there are
    ``sum_c LUMA_c weights[:, c] @ samples[c]``."""
    b = np.asarray(basis)
    n_pix = b.shape[1] // 3
    pix = sample_pixels(n_pix, n_samples, seed)
    rgb = b.reshape(b.shape[0], n_pix, 3)[:, pix, :].astype(np.float32)
    return np.ascontiguousarray(rgb.transpose(2, 0, 1))


def frame_statistic(
    weights: np.ndarray, samples: np.ndarray, stat: str = "logavg",
    extra_samples: np.ndarray | None = None,
) -> np.ndarray:
    """Per-frame luminance statistic from :func:`luminance_samples` (F,): ``p99`` (or any
    ``pNN``) percentile, ``mean``, or ``logavg`` (log-average, Reinhard 2002).
    ``extra_samples`` (F, S): per-frame images' luminances at the same pixels, added.
    Per-channel weights (F, 3, K) take :func:`channel_samples` (3, K, S)."""
    w = np.asarray(weights, dtype=np.float32)
    if w.ndim == 3:
        smp = np.asarray(samples, dtype=np.float32)
        y = sum(LUMA[c] * (w[:, c, :] @ smp[c]) for c in range(3))
    else:
        y = np.atleast_2d(w) @ np.asarray(samples, dtype=np.float32)
    if extra_samples is not None:
        y = y + np.asarray(extra_samples, dtype=np.float32)
    return luminance_statistic(y, stat)


def luminance_statistic(y: np.ndarray, stat: str = "logavg") -> np.ndarray:
    """:func:`frame_statistic` of the frames' luminances ``y`` (F, S) at the sample pixels,
    over each frame's lit pixels (:func:`povsky.compose.tonemap.lit_statistic`: the black
    of a groundless scene does not count)."""
    return lit_statistic(y, stat)


def exposure_scales(
    weights: np.ndarray,
    samples: np.ndarray | None,
    exposure: str | float = "day",
    curve: str = "aces",
    ev: float = 0.0,
    stat: str = "logavg",
    extra_samples: np.ndarray | None = None,
    statistic: np.ndarray | None = None,
) -> np.ndarray:
    """Exposure multiplier per frame (F,).

    ``statistic``: the frames' statistic (F,) when the caller has computed it already (in
    chunks of frames, :mod:`povsky.compose.streams`); ``samples`` are then not needed.

    ``exposure``: a number = fixed EV (multiplier ``2**EV``); ``"frame"`` = automatic per
    frame; ``"day"`` = one automatic exposure for all frames, set by the brightest frame (so
    the day's brightening and dimming shows).  Automatic: the statistic (default ``logavg``,
    and ``mean``, -> 0.18; ``pNN`` -> display 0.9 through the tone curve) is scaled to its
    target, then ``ev`` is added.
    """
    F = np.asarray(weights).shape[0] if np.ndim(weights) > 1 else 1
    if not isinstance(exposure, str):
        return np.full(F, 2.0 ** (float(exposure) + ev))
    mode = exposure.strip().lower()
    if mode in ("auto", "auto-day"):
        mode = "day"
    if mode == "auto-frame":
        mode = "frame"
    if mode not in ("day", "frame"):
        try:
            return np.full(F, 2.0 ** (float(mode) + ev))
        except ValueError:
            raise ParameterError(
                "exposure", f"{exposure!r} is not 'day', 'frame' or a number of EV"
            ) from None
    if statistic is not None:
        s = np.asarray(statistic, dtype=float)
    elif samples is None:
        raise ValueError("automatic exposure needs luminance samples")
    else:
        s = frame_statistic(weights, samples, stat, extra_samples)
    target = display_input(curve, 0.9) if stat.startswith("p") else 0.18
    top = float(np.max(s)) if len(s) else 0.0
    if top <= 0 or not np.isfinite(top):
        return np.full(F, 2.0**ev)
    if mode == "day":
        return np.full(F, target / top * 2.0**ev)
    # per frame; frames far darker than the brightest (night) are not blown up to white
    return target / np.maximum(s, 1e-3 * top) * 2.0**ev


# --------------------------------------------------------------------------------------------
# BLAS threads


def _openblas():
    """(get, set) of the OpenBLAS that numpy loaded, or None (not Linux, not OpenBLAS)."""
    global _BLAS
    if _BLAS is not None:
        return _BLAS or None
    _BLAS = False
    try:
        with open("/proc/self/maps", encoding="utf-8") as fh:
            paths = {ln.split()[-1] for ln in fh if "openblas" in ln.lower() and "/" in ln}
        for path in sorted(paths):
            lib = ctypes.CDLL(path)
            for suffix in ("scipy_openblas_{}_num_threads64_", "openblas_{}_num_threads64_",
                           "openblas_{}_num_threads"):
                get = getattr(lib, suffix.format("get"), None)
                put = getattr(lib, suffix.format("set"), None)
                if get is not None and put is not None:
                    get.restype = ctypes.c_int
                    put.argtypes = [ctypes.c_int]
                    _BLAS = (get, put)
                    return _BLAS
    except (OSError, AttributeError):
        pass
    return None


_BLAS: tuple | bool | None = None


@contextlib.contextmanager
def blas_threads(n: int) -> Iterator[None]:
    """Run the block with OpenBLAS limited to ``n`` threads (no-op if it cannot be found).

    Small GEMMs interleaved with other numpy work run slower with several OpenBLAS threads
    (worker wake-up and spinning) than with one, and the spinning workers also steal the core
    that ffmpeg needs (measured: docs/results.md, "Measurements behind design choices").
    """
    blas = _openblas()
    if blas is None:
        yield
        return
    get, put = blas
    before = int(get())
    put(int(n))
    try:
        yield
    finally:
        put(before)


# --------------------------------------------------------------------------------------------
# the fast path: weights -> 8-bit frames


@dataclass
class FrameStats:
    """Per-frame numbers from :func:`render_uint8`."""

    index: int
    exposure: float
    negative: int  # values (pixel channels) below -noise_floor before clamping


#: Fast-path blocking: frames per chunk and values per pixel tile, so that a tile's float32
#: output (8 x 65536 x 4 B = 2 MiB) stays in cache between the GEMM and the table lookup.
FAST_CHUNK = 8
FAST_TILE = 65536


def render_uint8(
    basis: np.ndarray,
    weights: np.ndarray,
    height: int,
    width: int,
    scales: np.ndarray | float = 1.0,
    tonemapper: ToneMapper | str = "aces",
    chunk: int | None = None,
    memory_budget: int = DEFAULT_BUDGET,
    noise_floor: float = NOISE_FLOOR,
    tile: int = FAST_TILE,
    extra: Callable[[int, int], np.ndarray | None] | None = None,
) -> Iterator[tuple[np.ndarray, FrameStats]]:
    """Yield ``(uint8 (H, W, 3) sRGB frame, FrameStats)`` per frame (eq. 4 + tone mapping).

    The exposure ``scales`` and the tone mapper's index scale are folded into the weights, so
    the GEMM produces table indices directly.  Work is blocked: for a chunk of ``chunk``
    frames (default :data:`FAST_CHUNK`, capped by ``memory_budget``) and each tile of ``tile``
    pixel values, one GEMM ``(n, K) @ (K, tile)`` whose output is still in cache when it is
    counted (negatives), clipped, cast and looked up; the basis is read once per chunk.
    OpenBLAS runs single-threaded meanwhile (:func:`blas_threads`).  The yielded frame
    arrays are reused: copy one to keep it.  ``extra(i, m)``, if given, returns per-frame
    linear images (m, P) float32 for frames i..i+m (already weighted; the direct sun), added
    to the composite before exposure, or None when those frames have none.
    """
    tm = tonemapper if isinstance(tonemapper, ToneMapper) else ToneMapper(tonemapper)
    b, w = _check(basis, weights)
    nv = b.shape[1]
    if nv != height * width * 3:
        raise ValueError(f"basis rows have {nv} values, not {height}x{width}x3")
    F = w.shape[0]
    sc = np.broadcast_to(np.asarray(scales, dtype=np.float64), (F,))
    fold = (sc * tm.index_scale).reshape((F,) + (1,) * (w.ndim - 1))
    ws = (w.astype(np.float64) * fold).astype(np.float32)
    n = chunk if chunk is not None else FAST_CHUNK
    n = max(1, min(int(n), max(F, 1), memory_budget // max(1, nv + 6 * int(tile))))
    T = max(1, min(int(tile), nv))
    if w.ndim == 3:  # per-channel weights: whole pixels per tile
        T = max(3, T - T % 3)
    out8 = np.empty((n, nv), dtype=np.uint8)
    fbuf = np.empty((n, T), dtype=np.float32)
    ibuf = np.empty((n, T), dtype=np.uint16)
    neg = np.zeros(n, dtype=np.int64)
    floor = np.float32(-noise_floor * tm.index_scale)  # exposed units -> table index units
    top = np.float32(tm.N - 1)
    lut = tm.lut
    with blas_threads(1):
        for i in range(0, F, n):
            m = min(n, F - i)
            wi = ws[i:i + m]
            neg[:] = 0
            more = extra(i, m) if extra is not None else None
            if more is not None:
                more = np.asarray(more, dtype=np.float32) * (
                    sc[i:i + m] * tm.index_scale).astype(np.float32)[:, None]
            for p0 in range(0, nv, T):
                p1 = min(nv, p0 + T)
                o = fbuf[:m, : p1 - p0]
                if wi.ndim == 2:
                    np.matmul(wi, b[:, p0:p1], out=o)
                else:
                    channel_matmul(wi, b[:, p0:p1], o)
                if more is not None:
                    o += more[:, p0:p1]
                lows = np.nonzero(np.minimum.reduce(o, axis=1) < floor)[0]
                for r in lows:  # rare: count only rows that dip below the floor
                    neg[r] += np.count_nonzero(o[r] < floor)
                np.clip(o, 0.0, top, out=o)
                ix = ibuf[:m, : p1 - p0]
                np.copyto(ix, o, casting="unsafe")
                np.take(lut, ix, out=out8[:m, p0:p1])
            for j in range(m):
                yield (out8[j].reshape(height, width, 3),
                       FrameStats(index=i + j, exposure=float(sc[i + j]), negative=int(neg[j])))
