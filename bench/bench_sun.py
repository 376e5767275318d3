"""Benchmark the sun pass: direct-sun CPU seconds per frame, and bounced-light key spacing.

One run on the bundled interior (default 160x120 ``medium``, 2026-06-21 at Philadelphia, a
frame every 30 minutes):

* the direct-sun frames rendered many per povray process: wall and CPU seconds per frame;
* the bounced light (``sun-total - sun-bare``, :mod:`povsky.bake.sun`) rendered at *every*
  frame, then, for each key spacing, the frames' composite (sky + direct sun + bounced light
  interpolated from the keys) against the same composite with the frame's own bounced light:
  the interpolation's error, relative RMS of the whole frame (the error the spacing costs).

Prints JSON and a table.  ``python bench/bench_sun.py [--size 160x120] [--quality medium]``;
``--quick``: 32x24 draft, a frame every 2 hours (a smoke run: ``make test`` runs it).
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
import quick  # noqa: E402  (bench/quick.py: the shared --quick option)

sys.path.insert(0, str(REPO))

from povsky.bake.baker import ensure_images  # noqa: E402
from povsky.bake.context import BakeOptions, parse_size, prepare  # noqa: E402
from povsky.bake.sun import FRAMES_PER_PROCESS  # noqa: E402
from povsky.daylight.photometry import beam_colour  # noqa: E402
from povsky.daylight.sunpath import interpolation_weights, path_keys  # noqa: E402
from povsky.daylight.timeline import build_timeline  # noqa: E402
from povsky.images import read_exr  # noqa: E402
from povsky.pov.lights import basis_light, sun_light  # noqa: E402
from povsky.pov.quality import get_quality  # noqa: E402
from povsky.sky.keysuns import select_key_suns  # noqa: E402

SPACINGS = (10.0, 15.0, 20.0, 30.0, 45.0, 60.0, 90.0)
#: --quick: a smoke run (tiny renders)
QUICK = {"size": "32x24", "quality": "draft", "step": 120}


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scene", default=str(REPO / "scenes" / "interior.pov"))
    ap.add_argument("--size", default="160x120")
    ap.add_argument("--quality", default="medium")
    ap.add_argument("--step", type=int, default=30, help="minutes between frames")
    ap.add_argument("--out", default=None, help="keep the renders here (default: a temporary "
                    "directory, removed at the end)")
    args = quick.parse_args(ap, QUICK)
    if args.out is None:
        with tempfile.TemporaryDirectory(prefix="povsky-bench-sun-") as tmp:
            run(args, Path(tmp))
    else:
        run(args, Path(args.out))


def run(args: argparse.Namespace, out: Path) -> None:
    """The benchmark, its renders in ``out``."""
    tl = build_timeline(date="2026-06-21", lat=39.95, lon=-75.19, tz="America/New_York",
                        step_minutes=args.step)
    options = BakeOptions(size=parse_size(args.size), quality=get_quality(args.quality),
                          out=out, quiet=True)
    ctx = prepare(Path(args.scene), options)
    suns = np.asarray(tl.suns)
    lit = suns[:, 2] > 0
    suns = suns[lit]
    F = suns.shape[0]

    cpu0, t0 = _children_cpu(), time.perf_counter()
    direct_rec, _ = ensure_images(ctx, [sun_light(s, kind="sun") for s in suns],
                                  what="direct sun", frames_per_process=FRAMES_PER_PROCESS)
    direct_wall, direct_cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    cpu0, t0 = _children_cpu(), time.perf_counter()
    single, _ = ensure_images(ctx, [sun_light(s, kind="sun-bare") for s in suns[:4]],
                              what="bare sun, one per process")
    single_wall = (time.perf_counter() - t0) / 4
    total_rec, _ = ensure_images(ctx, [sun_light(s, kind="sun-total") for s in suns],
                                 what="sun with radiosity at every frame")
    bare_rec, _ = ensure_images(ctx, [sun_light(s, kind="sun-bare") for s in suns],
                                what="bare sun at every frame", frames_per_process=24)
    # the sky of each frame (key-sun basis at order 4, as povsky plan would choose)
    kb = select_key_suns(ctx.polynomial_for(4, "solid-angle"), suns, 1e-3, sky=ctx.sky)
    sky_rec, _ = ensure_images(ctx, [basis_light(ctx.sky, ctx.polynomial_for(4, "solid-angle"),
                                                 d) for d in kb.directions], what="sky")
    from povsky.sky.scales import sky_scales

    clear, _ = sky_scales(ctx.sky, suns, 1.0)
    sky_basis = np.stack([read_exr(out / r["file"]).reshape(-1) for r in sky_rec])
    sky = (clear[:, None] * kb.weights(suns)) @ sky_basis

    def load(records):
        return np.stack([read_exr(out / r["file"]).reshape(-1) for r in records])

    direct, total, bare = load(direct_rec), load(total_rec), load(bare_rec)
    el = np.degrees(np.arcsin(suns[:, 2]))
    colour = beam_colour(el, 1.0)
    bounced = total - bare
    exact = sky + colour[:, None] * (direct + bounced)
    rows = []
    for spacing in SPACINGS:
        keys = path_keys(suns, spacing)
        w, _ = interpolation_weights(suns[keys], suns)
        approx = sky + colour[:, None] * (direct + w @ bounced[keys])
        err = np.linalg.norm(approx - exact, axis=1) / np.linalg.norm(exact, axis=1)
        rows.append({"spacing_deg": spacing, "keys": int(len(keys)),
                     "error_mean": float(err.mean()), "error_max": float(err.max())})
    result = {
        "machine": {"platform": platform.platform(), "cpus": __import__("os").cpu_count()},
        "scene": args.scene, "size": args.size, "quality": args.quality, "frames": F,
        "direct_sun": {"frames": F, "wall_seconds": round(direct_wall, 2),
                       "cpu_seconds_per_frame": round(direct_cpu / F, 4),
                       "wall_seconds_per_frame": round(direct_wall / F, 4),
                       "one_per_process_wall_seconds": round(single_wall, 3)},
        "bounced_light": rows,
        "sun_share_of_frame": float(np.mean(np.linalg.norm(
            colour[:, None] * (direct + bounced), axis=1) / np.linalg.norm(exact, axis=1))),
    }
    print(json.dumps(result, indent=2))
    d = result["direct_sun"]
    print(f"\ndirect sun: {F} frames in {d['wall_seconds']} s wall, "
          f"{d['cpu_seconds_per_frame']} s CPU per frame (one per process: "
          f"{d['one_per_process_wall_seconds']} s wall each)")
    print("| key spacing (deg) | keys | error mean | error max |\n|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['spacing_deg']:g} | {r['keys']} | {r['error_mean']:.4f} | "
              f"{r['error_max']:.4f} |")


if __name__ == "__main__":
    main()
