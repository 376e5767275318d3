"""Benchmark the compositor against this machine's memory bandwidth, and MP4 end to end.

All numbers come from one run (ratios are never mixed across runs):

* ``bandwidth``: a streaming read (``sum``) of a basis-sized float32 array, best of several;
  also a 4x larger array (beyond the last-level cache) for reference.
* the bound: ``bandwidth / bytes of basis per frame`` frames/s, i.e. what a compositor that
  reads the whole basis once per frame could at best do.  Chunking reads the basis once per
  chunk of frames, so the compositor can beat it.
* ``compose``: weights -> tone-mapped 8-bit frames (:func:`povsky.compose.compositor.render_uint8`),
  640x480, 9 basis images, plus its parts (GEMM alone, table tone map alone, label).
* ``mp4``: :func:`povsky.compose.outputs.animate` end to end (weights, exposure, compose, tone
  map, label, H.264 encode through ffmpeg) for two x264 presets, best of 2 runs each.

Run: ``.venv/bin/python bench/bench_compose.py [--frames N] [--size WxH] [--json out.json]``;
``--quick`` (tiny sizes, a few seconds: ``make test`` runs it so the bench cannot rot).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import quick  # noqa: E402  (bench/quick.py: the shared --quick option)

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from povsky.bake.bakedir import Bake  # noqa: E402
from povsky.compose.compositor import (  # noqa: E402
    FAST_CHUNK,
    FAST_TILE,
    blas_threads,
    exposure_scales,
    luminance_samples,
    render_uint8,
)
from povsky.compose.label import ClockLabel  # noqa: E402
from povsky.compose.outputs import animate  # noqa: E402
from povsky.compose.tonemap import ToneMapper  # noqa: E402
from povsky.daylight.timeline import build_timeline  # noqa: E402

K = 9
#: --quick: a smoke run of every step at a tiny size (seconds)
QUICK = {"frames": 12, "size": "64x48", "repeat": 1, "presets": "ultrafast"}


def best_of(fn, n=7) -> float:
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return min(ts)


def synthetic_basis(k: int, h: int, w: int, seed: int = 0) -> np.ndarray:
    """Smooth, render-like images (low-frequency shading, a few edges, 0.5 % noise)."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    yy /= h
    xx /= w
    out = np.empty((k, h * w * 3), dtype=np.float32)
    for i in range(k):
        a, b, c = rng.uniform(0.5, 3, 3)
        base = 0.6 + 0.4 * np.sin(a * xx * 3 + i) * np.cos(b * yy * 2 + c)
        base *= 1 + 0.5 * ((xx > 0.3) & (xx < 0.6) & (yy > 0.2) & (yy < 0.7))  # a "window"
        img = base[:, :, None] * np.array(rng.uniform(0.6, 1.0, 3), np.float32)
        img *= 1 + 0.005 * rng.standard_normal(img.shape).astype(np.float32)
        out[i] = img.reshape(-1)
    return out


class FakeBake(Bake):
    """A real :class:`povsky.bake.bakedir.Bake` of ``basis`` (in memory: no files, no sun,
    escape or constant layer), with smooth positive weights (what povsky.sky.weights would
    give for a day is similar in magnitude).  Everything else ``animate`` asks of a bake is
    the real class's, so the bench follows the compositor as it grows."""

    def __init__(self, basis: np.ndarray, h: int, w: int) -> None:
        images = [{"kind": "sky", "direction": [0.0, 0.0, 1.0], "key": f"sky{i:02d}",
                   "file": f"images/sky{i:02d}.exr"} for i in range(basis.shape[0])]
        super().__init__(path=Path("synthetic.povsky"), manifest={"images": images},
                         images=images, files=[], width=w, height=h, _basis=basis)

    def weights(self, suns, b, lamps_gain=1.0, *, check=True):
        suns = np.atleast_2d(suns)
        k = self.n_images
        phase = np.linspace(0, np.pi, k)
        w = 0.1 + np.maximum(suns[:, 2:3], 0) * (1 + 0.3 * np.cos(phase[None, :]
                                                                  + suns[:, :1] * 3))
        return w / k


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=240)
    ap.add_argument("--size", default="640x480", help="WxH of the synthetic basis images")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many timed runs")
    ap.add_argument("--presets", default="ultrafast,veryfast", help="x264 presets of the MP4s")
    ap.add_argument("--json", type=Path, default=None)
    args = quick.parse_args(ap, QUICK, "a smoke run in seconds")
    F = args.frames
    W, H = (int(v) for v in args.size.lower().split("x"))
    R = max(1, args.repeat)

    basis = synthetic_basis(K, H, W)
    P = basis.shape[1]
    basis_bytes = basis.nbytes
    big = np.concatenate([basis] * 4)

    # --- memory bandwidth -------------------------------------------------------------
    t_sum = best_of(lambda: basis.sum(), 3 * R)
    bw = basis_bytes / t_sum
    t_big = best_of(lambda: big.sum(), 2 * R - 1)
    bw_big = big.nbytes / t_big
    big = None  # free it
    bound_fps = bw / basis_bytes  # reading the whole basis once per frame
    # with chunks of FAST_CHUNK frames the least traffic per frame is basis/chunk + 8-bit out
    bound_chunk_fps = bw / (basis_bytes / FAST_CHUNK + P)

    # --- compositor: weights -> 8-bit frames -------------------------------------------
    rng = np.random.default_rng(1)
    weights = np.abs(rng.normal(0.1, 0.05, size=(F, K))).astype(np.float32)
    samples = luminance_samples(basis)
    tm = ToneMapper("aces")

    def run_compose():
        scales = exposure_scales(weights, samples, "day", "aces")
        for _frame, _st in render_uint8(basis, weights, H, W, scales, tm):
            pass

    run_compose()  # warm up (page faults, BLAS threads)
    t_compose = best_of(run_compose, R)
    compose_fps = F / t_compose

    def run_gemm():  # the fast path's GEMMs alone (same blocking, one BLAS thread)
        buf = np.empty((FAST_CHUNK, FAST_TILE), np.float32)
        with blas_threads(1):
            for i in range(0, F, FAST_CHUNK):
                wi = weights[i:i + FAST_CHUNK]
                for p0 in range(0, P, FAST_TILE):
                    p1 = min(P, p0 + FAST_TILE)
                    np.matmul(wi, basis[:, p0:p1], out=buf[: wi.shape[0], : p1 - p0])

    t_gemm = best_of(run_gemm, R)
    row = (weights[:1] @ basis)[0] * np.float32(tm.index_scale * 0.3)
    out8 = np.empty(P, np.uint8)
    work = np.empty_like(row)

    def run_tm():
        np.copyto(work, row)
        tm.map_indices(work, out=out8)

    t_tm = best_of(run_tm, 20) - best_of(lambda: np.copyto(work, row), 20)  # minus the refill
    label = ClockLabel(H, W)
    frame = out8.reshape(H, W, 3)
    label.draw(frame, "12:00 EDT")
    t_label = best_of(lambda: label.draw(frame, "12:00 EDT"), 50)
    texts = iter([f"{h:02d}:{m:02d} EDT" for h in range(24) for m in range(60)])
    t_label_new = best_of(lambda: label.draw(frame, next(texts)), 50)
    t_samples = best_of(lambda: luminance_samples(basis), R)

    # --- MP4 end to end ----------------------------------------------------------------
    bake = FakeBake(basis, H, W)
    step = (15 * 60) / F  # ~F frames over the day
    tl = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York", step_minutes=step)
    mp4 = {}
    with tempfile.TemporaryDirectory() as tmp:
        for preset in args.presets.split(","):
            out = Path(tmp) / f"{preset}.mp4"
            runs = [animate(bake, tl, out, fps=30, preset=preset)
                    for _ in range(min(2, R))]  # best of 2
            s = min(runs, key=lambda r: r["seconds"])
            mp4[preset] = {"frames": s["frames"], "seconds": s["seconds"],
                           "fps": s["frames"] / s["seconds"], "timings": s["timings"],
                           "fps_runs": [r["frames"] / r["seconds"] for r in runs],
                           "bytes": os.path.getsize(out)}

    result = {
        "machine": {"cpus": os.cpu_count()},
        "size": [W, H], "n_basis": K, "frames": F,
        "basis_bytes": basis_bytes,
        "bandwidth_GBps": bw / 1e9,
        "bandwidth_4x_GBps": bw_big / 1e9,
        "bound_fps": bound_fps,
        "compose_fps": compose_fps,
        "compose_ratio_to_bound": compose_fps / bound_fps,
        "bound_chunked_fps": bound_chunk_fps,
        "compose_ratio_to_chunked_bound": compose_fps / bound_chunk_fps,
        "chunk_frames": FAST_CHUNK, "tile_values": FAST_TILE,
        "parts_ms_per_frame": {
            "gemm": 1e3 * t_gemm / F, "tonemap_lut": 1e3 * t_tm, "label_cached": 1e3 * t_label,
            "label_new_text": 1e3 * t_label_new,
        },
        "luminance_samples_ms_once": 1e3 * t_samples,
        "mp4": mp4,
    }
    print(json.dumps(result, indent=1))
    print()
    print(f"{'quantity':44s} {'value':>12s}")
    print(f"{'memory bandwidth (basis-sized sum)':44s} {bw / 1e9:9.1f} GB/s")
    print(f"{'memory bandwidth (4x basis, beyond L3)':44s} {bw_big / 1e9:9.1f} GB/s")
    print(f"{'bound: bandwidth / basis bytes per frame':44s} {bound_fps:9.0f} f/s")
    print(f"{f'compositor {W}x{H}x{K} -> uint8 (aces)':44s} {compose_fps:9.0f} f/s")
    print(f"{'  ratio to bound (goal >= 0.5)':44s} {compose_fps / bound_fps:9.2f}")
    print(f"{'  bound if the basis is read once per chunk':44s} {bound_chunk_fps:9.0f} f/s")
    print(f"{'  ratio to that (compute-bound)':44s} {compose_fps / bound_chunk_fps:9.2f}")
    print(f"{'  GEMM per frame (blocked, 1 BLAS thread)':44s} {1e3 * t_gemm / F:9.2f} ms")
    print(f"{'  tone map (LUT) per frame':44s} {1e3 * t_tm:9.2f} ms")
    print(f"{'  label per frame (cached / new text)':44s} {1e3 * t_label:5.3f} / "
          f"{1e3 * t_label_new:.3f} ms")
    for preset, m in mp4.items():
        print(f"{'MP4 end to end, x264 ' + preset + ' (goal >= 150)':44s} {m['fps']:9.0f} f/s"
              f"  ({m['bytes'] / 1024:.0f} KiB)")
    if args.json:
        args.json.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
