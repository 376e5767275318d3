"""Whole composite with the sun against direct renders, and the day's speed-up, in one run.

The bundled interior (default 320x240 ``medium``, the plan's default order) on 2026-06-21 at
Philadelphia, a frame every ``--step`` minutes (18.5: 48 frames with the sun up).  For each
variant of the sun pass (the sun pilot at ``--sun-tolerances``, and fixed key spacings
``--spacings``) povsky plans and bakes the day from scratch in its own directory (sky key suns
+ the sun pass) and composes every frame; then for ``--check`` evenly spread frames the bench
compares

* the composite against a direct radiosity render of the same polynomial sky and sun
  (``povsky render --sky poly --with-sun``): linearity + the bounced light's interpolation
  (the issue's <= 0.02 at every frame);
* the composite against a direct render of the *exact* CIE sky and the sun, and the sky-only
  composite against the exact sky alone, each without and with the exact sky where the
  camera sees it (the escape pass, :mod:`povsky.compose.exactsky`).

The baseline is what a user would run instead: a direct render of every frame with the
exact sky and the sun at the same quality, as POV-Ray animations (24 frames per povray
process, one process per core, so start-up is paid once per core, not per frame).  Also: the
sun pass's CPU seconds per direct-sun frame (getrusage of the povray processes), and longer
days (``--long-steps``) against the baseline's measured per-frame time.  Prints JSON and a
table.  ``--quick``: 32x24 draft, a frame every 2 hours, one variant, two checked frames (a
smoke run: ``make test`` runs it so the bench cannot rot).
"""

from __future__ import annotations

import argparse
import json
import os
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

from povsky.bake.bakedir import load_bake  # noqa: E402
from povsky.bake.baker import ensure_images  # noqa: E402
from povsky.bake.context import BakeOptions, parse_size, prepare  # noqa: E402
from povsky.bake.direct import direct_sky_light  # noqa: E402
from povsky.bake.execute import execute_plan  # noqa: E402
from povsky.bake.plan import make_plan  # noqa: E402
from povsky.bake.request import Request  # noqa: E402
from povsky.bake.sun import FRAMES_PER_PROCESS  # noqa: E402
from povsky.compose.exactsky import ExactSkyLayer  # noqa: E402
from povsky.compose.outputs import SunLayer  # noqa: E402
from povsky.daylight.frames import math_to_compass  # noqa: E402
from povsky.daylight.timeline import build_timeline  # noqa: E402
from povsky.images import read_exr  # noqa: E402
from povsky.pov.lights import sun_light  # noqa: E402
from povsky.pov.quality import get_quality  # noqa: E402

#: --quick: a smoke run of every step (tiny renders)
QUICK = {"size": "32x24", "quality": "draft", "step": 120.0, "check": 2,
         "sun_tolerances": "0.05", "spacings": "", "long_steps": "90"}


def _rel(a, b) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _compose(bake_dir: Path, tl):
    """(frames with the sun, their exact-sky corrections, sky-only frames, wall seconds of
    composing the frames with the sun and the exact sky)."""
    t0 = time.perf_counter()
    bake = load_bake(bake_dir)
    layer = SunLayer(bake, tl.suns, tl.b)
    basis, w = layer.join(bake.load_basis(), bake.weights(tl.suns, tl.b))
    frames = w.astype(np.float32) @ basis
    exact = ExactSkyLayer.make(bake, tl.suns, tl.b, True)
    corrections = np.zeros_like(frames)
    for i in range(len(tl)):
        if (d := layer.direct(i)) is not None:
            frames[i] += d
        if exact is not None and (c := exact.image(i)) is not None:
            corrections[i] = c
    wall = time.perf_counter() - t0
    sky_only = bake.weights(tl.suns, tl.b).astype(np.float32) @ bake.load_basis()
    return frames, corrections, sky_only, wall


def _direct(ctx, tl, frames, kind: str, with_sun: bool, per_process: int = 1):
    lights = []
    for i in frames:
        az, el = (float(v) for v in math_to_compass(tl.frame(int(i)).sun))
        lights.append(direct_sky_light(ctx.options, kind, (az, el), 1.0, with_sun=with_sun))
    t0 = time.perf_counter()
    records, timings = ensure_images(ctx, lights, None, what=f"direct {kind}",
                                     frames_per_process=per_process)
    wall = time.perf_counter() - t0
    imgs = [read_exr(ctx.directory / r["file"]).reshape(-1) for r in records]
    return imgs, wall, sum(timings["render_seconds"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scene", default=str(REPO / "scenes" / "interior.pov"))
    ap.add_argument("--size", default="320x240")
    ap.add_argument("--quality", default="medium")
    ap.add_argument("--step", type=float, default=18.5)
    ap.add_argument("--check", type=int, default=12)
    ap.add_argument("--order", type=int, default=2)
    ap.add_argument("--sun-tolerances", default="0.01,0.02",
                    help="Sun pilot variants (fitted weights, the default)")
    ap.add_argument("--linear-tolerances", default="",
                    help="Sun pilot variants with linear interpolation instead of fitted weights")
    ap.add_argument("--spacings", default="15")
    ap.add_argument("--long-steps", default="5",
                    help="Minutes between frames of longer days baked with the first variant")
    ap.add_argument("--out", default=None, help="keep the bakes here (default: a temporary "
                    "directory, removed at the end)")
    args = quick.parse_args(ap, QUICK)
    if args.out is None:
        with tempfile.TemporaryDirectory(prefix="povsky-bench-suncomp-") as tmp:
            run(args, Path(tmp))
    else:
        run(args, Path(args.out))


def run(args: argparse.Namespace, out: Path) -> None:
    """The benchmark, its bakes in ``out``."""
    scene = Path(args.scene)
    tl = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York",
                        step_minutes=args.step)
    cpus = os.cpu_count() or 1

    def options(name: str) -> BakeOptions:
        return BakeOptions(size=parse_size(args.size), quality=get_quality(args.quality),
                           order=args.order, out=out / name, quiet=True)

    lit = [i for i in range(len(tl)) if tl.frame(i).sun[2] > 0]
    # the baseline: every lit frame rendered directly, exact sky + sun, as animations
    gt_ctx = prepare(scene, options("direct"))
    _, baseline_wall, baseline_cpu = _direct(gt_ctx, tl, lit, "clear", True, per_process=24)
    picks = [lit[int(k)] for k in np.unique(np.linspace(0, len(lit) - 1, args.check)
                                            .round().astype(int))]
    exact, _, _ = _direct(gt_ctx, tl, picks, "clear", True, per_process=24)
    exact_sky, _, _ = _direct(gt_ctx, tl, picks, "clear", False, per_process=24)
    poly, _, _ = _direct(gt_ctx, tl, picks, "poly", True, per_process=24)

    variants = [("pilot", float(t)) for t in args.sun_tolerances.split(",") if t] + \
               [("linear", float(t)) for t in args.linear_tolerances.split(",") if t] + \
               [("spacing", float(s)) for s in args.spacings.split(",") if s]
    results = []
    for how, value in variants:
        name = f"{how}-{value:g}"
        t0 = time.perf_counter()
        kw = ({"sun_tolerance": value} if how == "pilot" else
              {"sun_tolerance": value, "sun_fit": "linear"} if how == "linear" else
              {"sun_key_spacing": value})
        plan = make_plan(scene, options(name), Request.from_timeline(tl), sun=True, **kw)
        result = execute_plan(plan)
        bake_wall = time.perf_counter() - t0
        frames, corrections, sky_only, compose_wall = _compose(out / name, tl)
        rows = []
        for n, i in enumerate(picks):
            f = tl.frame(int(i))
            az, el = (float(v) for v in math_to_compass(f.sun))
            rows.append({"time": f.time.strftime("%H:%M"), "azimuth": round(az, 1),
                         "elevation": round(el, 1),
                         "vs_direct_same_sky": _rel(frames[i], poly[n]),
                         "vs_exact_sky_with_sun": _rel(frames[i], exact[n]),
                         "exact_sky_seen_vs_exact_sky_with_sun":
                             _rel(frames[i] + corrections[i], exact[n]),
                         "sky_only_vs_exact_sky": _rel(sky_only[i], exact_sky[n]),
                         "sky_only_exact_seen_vs_exact_sky":
                             _rel(sky_only[i] + corrections[i], exact_sky[n])})
        sun_t = result.timings["sun"]
        direct_cpu = sum(sun_t["direct_seconds"])
        sp = plan.sun
        results.append({
            "variant": name, "plan": plan.summary(),
            "sky_images": len(plan.images), "sun_keys": len(sp.key_suns),
            "direct_frames": sp.n_direct,
            "pilot_wall_seconds": (sp.pilot or {}).get("wall_seconds", 0.0),
            "bake_wall_seconds": round(bake_wall, 1),
            "compose_wall_seconds": round(compose_wall, 2),
            "sun_direct_cpu_seconds_per_frame": round(direct_cpu / max(1, sp.n_direct), 3),
            "speedup": round(baseline_wall / (bake_wall + compose_wall), 2),
            "max_vs_direct_same_sky": max(r["vs_direct_same_sky"] for r in rows),
            "rows": rows})
    # the sun pass's CPU per frame: the lit frames' direct sun alone, in a fresh directory
    sun_ctx = prepare(scene, options("sun-cpu"))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    ensure_images(sun_ctx, [sun_light(tl.frame(i).sun, kind="sun") for i in lit], None,
                  what="direct sun", frames_per_process=FRAMES_PER_PROCESS)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    sun_cpu = (after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime) / len(lit)

    # a longer day: frames every --long-step minutes, the first pilot variant; the baseline
    # is the per-frame wall time measured above times the frame count (independent renders)
    long_rows = []
    for step in [float(v) for v in args.long_steps.split(",") if v]:
        ltl = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York",
                             step_minutes=step)
        n_lit = sum(1 for i in range(len(ltl)) if ltl.frame(i).sun[2] > 0)
        name = f"long-{step:g}"
        t0 = time.perf_counter()
        plan = make_plan(scene, options(name), Request.from_timeline(ltl), sun=True,
                         sun_tolerance=variants[0][1] if variants[0][0] == "pilot" else 0.01)
        execute_plan(plan)
        wall = time.perf_counter() - t0
        _, _, _, compose_wall = _compose(out / name, ltl)
        baseline = baseline_wall / len(lit) * n_lit
        long_rows.append({"step_minutes": step, "frames": n_lit, "sun_keys": len(plan.sun.key_suns),
                          "bake_compose_wall_seconds": round(wall + compose_wall, 1),
                          "baseline_wall_seconds_extrapolated": round(baseline, 1),
                          "speedup": round(baseline / (wall + compose_wall), 2)})

    data = {"machine": {"platform": platform.platform(), "cpus": cpus},
            "scene": str(scene), "size": args.size, "quality": args.quality,
            "order": args.order, "frames": len(lit),
            "baseline_wall_seconds": round(baseline_wall, 1),
            "baseline_cpu_seconds_per_frame": round(baseline_cpu / len(lit), 2),
            "sun_pass_cpu_seconds_per_frame": round(sun_cpu, 3),
            "variants": results, "longer_days": long_rows}
    print(json.dumps(data, indent=2))
    print(f"\n{len(lit)} frames at {args.size} {args.quality}; baseline: direct renders "
          f"{baseline_wall:.1f} s wall ({baseline_cpu / len(lit):.2f} s CPU per frame)")
    print("| variant | sky images | sun keys | pilot s | bake + compose s | speed-up | "
          "sun CPU s/frame | max vs direct (same sky) |\n|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in results:
        print(f"| {r['variant']} | {r['sky_images']} | {r['sun_keys']} | "
              f"{r['pilot_wall_seconds']:.1f} | "
              f"{r['bake_wall_seconds'] + r['compose_wall_seconds']:.1f} | {r['speedup']}x | "
              f"{r['sun_direct_cpu_seconds_per_frame']:.3f} | "
              f"{r['max_vs_direct_same_sky']:.4f} |")
    print(f"\nsun pass: {sun_cpu:.3f} s CPU per direct-sun frame (povray processes, "
          "getrusage)")
    for r in long_rows:
        print(f"a day every {r['step_minutes']:g} min: {r['frames']} frames, "
              f"{r['sun_keys']} keys, {r['bake_compose_wall_seconds']} s against "
              f"{r['baseline_wall_seconds_extrapolated']} s of direct renders (measured per "
              f"frame x frames): {r['speedup']}x")
    for r in results:
        print(f"\n{r['variant']}:\n| time | sun az, el | vs direct (same poly sky + sun) | "
              "vs exact sky + sun | ... exact sky seen | sky only vs exact sky | ... exact "
              "sky seen |\n|---|---|---:|---:|---:|---:|---:|")
        for row in r["rows"]:
            print(f"| {row['time']} | {row['azimuth']:g}, {row['elevation']:g} | "
                  f"{row['vs_direct_same_sky']:.4f} | {row['vs_exact_sky_with_sun']:.3f} | "
                  f"{row['exact_sky_seen_vs_exact_sky_with_sun']:.3f} | "
                  f"{row['sky_only_vs_exact_sky']:.3f} | "
                  f"{row['sky_only_exact_seen_vs_exact_sky']:.3f} |")


if __name__ == "__main__":
    main()
