"""A day with the sun from key times against direct renders, both scenes, both days, one run.

For each bundled scene (``scenes/interior.pov``, ``scenes/outdoor.pov``), each day
(Philadelphia 2026-06-21, Berlin 2026-03-20) and each frame count (``--frames``, default 48
and 180 frames between sunrise and sunset) the bench

* plans and bakes the key times from scratch in a directory of its own
  (:mod:`povsky.bake.keytimes`: pilot, key renders, direct sun per frame, overcast image,
  escape pass) and composes every frame (:mod:`povsky.compose.keytimes`), timing the whole
  (wall seconds);
* renders every frame of a request of at most ``--direct-all`` (48) frames directly, and
  ``--check`` evenly spread frames of a longer one (exact CIE sky + sun at b = 1, radiosity,
  the same size, quality and cores; POV-Ray animations spread over one process per core, as a
  user's direct renders would run) and compares each composite with its direct render
  (relative RMS);
* prices the direct renders of the whole day as the checked frames' wall seconds per frame
  times the frame count (said so in the output: the sample is ``--check`` frames), and the
  same in CPU seconds (``getrusage`` of this process and its povray processes), which a
  machine loaded by other jobs disturbs less than wall seconds;
* renders the first half of the direct frames **before** povsky's run and the rest after it,
  so a machine that speeds up or slows down during the request (measured here: the same
  render's CPU seconds moved by 25 % between runs minutes apart) moves both sides alike
  instead of favouring whichever ran in the faster minutes.

Everything is in colour by default (``--sky-colour preetham``, the product's default: the
keys, the composites and the direct renders in Preetham's sky and the sun's own colour;
``--sky-colour none``: grey).  ``--variants 0.015,0.015:between`` also plans the same request
at those tolerances (``:between``: the pilot also checks the frames midway between its
candidates) in the same directory after the timed run, sharing every render, and reports
their keys and worst checked frame (not their time).

Also: radiosity renders per request (keys + overcast + the pilot's, the pilot's small ones
counted apart), and the seconds per extra frame (the direct sun pass per frame + composing)
against a direct frame.  Prints JSON and a table.  ``--quick``: 48x36 draft, one scene, one
day, 8 frames, 3 checked (seconds; ``make test`` runs it).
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

from povsky.bake.baker import ensure_images  # noqa: E402
from povsky.bake.context import BakeOptions, parse_size, prepare  # noqa: E402
from povsky.bake.direct import direct_sky_light  # noqa: E402
from povsky.bake.keyplan import execute_keytime_plan, make_keytime_plan  # noqa: E402
from povsky.bake.keytimes import (  # noqa: E402
    DEFAULT_BETWEEN,
    DEFAULT_KEY_TOLERANCE,
    bake_keytimes,
    plan_keytimes,
)
from povsky.bake.request import Request  # noqa: E402
from povsky.compose.keytimes import KeyTimeComposer  # noqa: E402
from povsky.daylight.frames import math_to_compass  # noqa: E402
from povsky.daylight.timeline import build_timeline  # noqa: E402
from povsky.images import read_exr  # noqa: E402
from povsky.pov.quality import get_quality  # noqa: E402

DAYS = {"philadelphia-06-21": ("2026-06-21", 39.95, -75.19, "America/New_York"),
        "berlin-03-20": ("2026-03-20", 52.52, 13.405, "Europe/Berlin")}
QUICK = {"size": "48x36", "quality": "draft", "frames": "8", "check": 3, "direct_all": 0,
         "scenes": "interior", "days": "philadelphia-06-21"}


def day_suns(day: str, n: int) -> np.ndarray:
    """About ``n`` lit frames' suns (path order) from sunrise to sunset."""
    date, lat, lon, tz = DAYS[day]
    span = build_timeline(date, lat, lon, tz, step_minutes=1.0)
    minutes = len(span)
    tl = build_timeline(date, lat, lon, tz, step_minutes=max(1.0, minutes / (n + 1)))
    suns = np.array([tl.frame(i).sun for i in range(len(tl))])
    suns = suns[suns[:, 2] > np.sin(np.radians(0.5))]
    return suns[np.unique(np.linspace(0, len(suns) - 1, min(n, len(suns))).round().astype(int))]


def _cpu() -> float:
    """CPU seconds so far of this process and its finished children (the povray processes)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _rel(a, b) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def direct_renders(ctx, suns, cpus: int, sky_colour: str = "preetham"):
    """Direct renders of ``suns`` (exact sky + sun, b = 1, in ``sky_colour``): images, wall
    seconds."""
    lights = [direct_sky_light(ctx.options, "clear",
                               tuple(float(v) for v in math_to_compass(s)), 1.0, with_sun=True,
                               sky_colour=sky_colour)
              for s in suns]
    t0 = time.perf_counter()
    records, _ = ensure_images(ctx, lights, None, what="direct renders",
                               frames_per_process=max(1, -(-len(lights) // cpus)))
    wall = time.perf_counter() - t0
    return [read_exr(ctx.directory / r["file"]).reshape(-1) for r in records], wall


def product_path(args) -> bool:
    """Whether the timed run is the product's own calls (the defaults: no --key-radiosity,
    the between checks as the product's), else the bench's own plan_keytimes/bake_keytimes."""
    return not args.key_radiosity and args.between == DEFAULT_BETWEEN


def run_case(scene: Path, day: str, n: int, args, out: Path, cpus: int) -> dict:
    suns = day_suns(day, n)
    name = f"{scene.stem}-{day}-{n}"

    def options(sub: str) -> BakeOptions:
        return BakeOptions(size=parse_size(args.size), quality=get_quality(args.quality),
                           out=out / name / sub, quiet=True)

    n_check = len(suns) if len(suns) <= args.direct_all else args.check
    picks = np.unique(np.linspace(0, len(suns) - 1, n_check).round().astype(int))
    gctx = prepare(scene, options("direct"))
    # half the direct renders before povsky's run, half after (see the module's docstring)
    before, after = picks[0::2], picks[1::2]
    c1 = _cpu()
    truth_before, wall_before = direct_renders(gctx, suns[before], cpus, args.sky_colour)
    cpu_before = _cpu() - c1
    c0 = _cpu()
    t0 = time.perf_counter()
    if product_path(args):
        # what `povsky bake` / `animate` run: the sky-visibility probe, the pilot on the
        # pilots' runner, the bake and its manifest
        plan = make_keytime_plan(scene, options("keytimes"), Request(suns, 1.0), "bench_day",
                                 sky_colour=args.sky_colour, tolerance=args.tolerance,
                                 ahead=True)
        ctx, kt = plan.ctx, plan.keytimes
    else:
        ctx = prepare(scene, options("keytimes"))
        kt = plan_keytimes(ctx, suns, tolerance=args.tolerance, sky_colour=args.sky_colour,
                           between=args.between)
    t_pilot = time.perf_counter() - t0
    cpu_pilot = _cpu() - c0
    if product_path(args):
        timings = execute_keytime_plan(plan).timings
    else:
        timings = bake_keytimes(ctx, kt, key_radiosity=args.key_radiosity or None)
    t_bake = time.perf_counter() - t0 - t_pilot
    cpu_bake = _cpu() - c0 - cpu_pilot
    t1 = time.perf_counter()
    comp = KeyTimeComposer(ctx.directory)
    t_load = time.perf_counter() - t1
    frames = list(comp.frames(suns))
    t_compose = time.perf_counter() - t1
    total = time.perf_counter() - t0
    cpu_total = _cpu() - c0
    c1 = _cpu()
    truth_after, wall_after = direct_renders(gctx, suns[after], cpus, args.sky_colour)
    per_direct_cpu = (cpu_before + _cpu() - c1) / len(picks)
    per_direct = (wall_before + wall_after) / len(picks)
    rendered = truth_before + truth_after  # in the order of before, then after
    truth = [rendered[i] for i in np.argsort(np.concatenate([before, after]), kind="stable")]
    variants = []
    for v in filter(None, args.variants.split(",")):
        # the same request at another tolerance / with the checks between candidates, in the
        # same directory after the timed run (the pilot's renders, D_f, the escape pass and
        # the direct renders shared; only keys it lacks rendered): keys and accuracy only
        tol, _, mode = v.partition(":")
        vkt = plan_keytimes(ctx, suns, tolerance=float(tol), sky_colour=args.sky_colour,
                            between=mode == "between")
        bake_keytimes(ctx, vkt, key_radiosity=args.key_radiosity or None)
        vcomp = KeyTimeComposer(ctx.directory)
        errs = [_rel(f, g) for f, g in zip(vcomp.frames(suns[picks]), truth, strict=True)]
        variants.append({"tolerance": float(tol), "between": mode == "between",
                         "keys": int(len(vkt.key_suns)),
                         "pilot_renders": int(vkt.report["renders"]),
                         "pilot_error_max": round(vkt.report["error_max"], 5),
                         "worst_vs_direct": round(max(errs), 5)})
    rows = []
    for i, g in zip(picks, truth, strict=True):
        az, el = (float(v) for v in math_to_compass(suns[i]))
        rows.append({"frame": int(i), "azimuth": round(az, 1), "elevation": round(el, 1),
                     "vs_direct": round(_rel(frames[i], g), 5)})
    # an extra frame costs its direct-sun render (the sun pass's wall seconds per frame, its
    # renders spread over the cores) and its share of composing
    extra = (timings["direct_wall_seconds"] + t_compose) / len(suns)
    baseline = per_direct * len(suns)
    return {"scene": scene.stem, "day": day, "frames": int(len(suns)),
            "sky_colour": args.sky_colour,
            "timed": ("the product's make_keytime_plan + execute_keytime_plan"
                      if product_path(args) else "plan_keytimes + bake_keytimes"),
            "plan": kt.format(), "keys": int(len(kt.key_suns)),
            "candidates": int(len(kt.candidate_suns)),
            "pilot_error_max": round(kt.report["error_max"], 5),
            "radiosity_renders": int(len(kt.key_suns)) + int(comp.overcast is not None),
            "pilot_radiosity_renders": int(len(kt.candidate_suns)),
            "pilot_seconds": round(t_pilot, 1), "bake_seconds": round(t_bake, 1),
            "pilot_cpu_seconds": round(cpu_pilot, 1), "bake_cpu_seconds": round(cpu_bake, 1),
            "key_seconds_wall": round(timings["wall_seconds"] - timings["direct_wall_seconds"],
                                      1),
            "direct_sun_seconds_wall": round(timings["direct_wall_seconds"], 1),
            "direct_sun_cpu_seconds": round(sum(timings["direct_seconds"]), 1),
            "compose_load_seconds": round(t_load, 2),
            "compose_seconds": round(t_compose, 2), "total_seconds": round(total, 1),
            "direct_seconds_per_frame": round(per_direct, 2),
            "direct_seconds_day": round(baseline, 1),
            "direct_priced_from": f"{len(picks)} direct renders x {len(suns)} / {len(picks)}",
            "direct_before_after": [int(len(before)), int(len(after))],
            "speedup": round(baseline / total, 2),
            "cpu_seconds": round(cpu_total, 1),
            "direct_cpu_seconds_per_frame": round(per_direct_cpu, 2),
            "speedup_cpu": round(per_direct_cpu * len(suns) / cpu_total, 2),
            "seconds_per_extra_frame": round(extra, 3),
            "extra_frame_vs_direct": round(extra / per_direct, 3),
            "worst_vs_direct": max(r["vs_direct"] for r in rows), "rows": rows,
            "variants": variants}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenes", default="interior,outdoor")
    ap.add_argument("--days", default=",".join(DAYS))
    ap.add_argument("--frames", default="48,180")
    ap.add_argument("--size", default="320x240")
    ap.add_argument("--quality", default="medium")
    ap.add_argument("--check", type=int, default=12)
    ap.add_argument("--direct-all", type=int, default=48,
                    help="a request of at most this many frames renders every frame directly "
                         "(the day's direct time measured, not priced; every frame checked); "
                         "longer ones render --check frames (default 48)")
    ap.add_argument("--tolerance", type=float, default=DEFAULT_KEY_TOLERANCE)
    ap.add_argument("--key-radiosity", default="",
                    help="coarser radiosity for the keys, e.g. count=60,error_bound=1.2")
    ap.add_argument("--sky-colour", default="preetham", choices=("preetham", "none"),
                    help="the colour model of the keys, the composites and the direct renders "
                         "(default preetham, the product's; none: grey)")
    ap.add_argument("--between", action=argparse.BooleanOptionalAction, default=DEFAULT_BETWEEN,
                    help="the pilot also checks the frames midway between its candidates "
                         "(default: the product's, on)")
    ap.add_argument("--variants", default="",
                    help="also measure these plans' keys and accuracy in the same run, e.g. "
                         "0.015,0.015:between (tolerance[:between]), sharing the renders")
    ap.add_argument("--json", default=None, help="also write the JSON here")
    args = quick.parse_args(ap, QUICK)
    cpus = os.cpu_count() or 1
    cases = []
    with tempfile.TemporaryDirectory(prefix="povsky-bench-day-") as tmp:
        for s in args.scenes.split(","):
            for day in args.days.split(","):
                for n in (int(v) for v in args.frames.split(",")):
                    cases.append(run_case(REPO / "scenes" / f"{s}.pov", day, n, args,
                                          Path(tmp), cpus))
                    c = cases[-1]
                    print(f"# {c['scene']} {day} {n} ({args.sky_colour}): {c['keys']} keys, "
                          f"pilot {c['pilot_seconds']} s ({c['pilot_cpu_seconds']} CPU), bake "
                          f"{c['bake_seconds']} s ({c['bake_cpu_seconds']} CPU; direct sun "
                          f"{c['direct_sun_seconds_wall']} s), compose "
                          f"{c['compose_seconds']} s, direct {c['direct_seconds_per_frame']} s a "
                          f"frame: {c['speedup']}x wall, {c['speedup_cpu']}x CPU, worst "
                          f"{c['worst_vs_direct']}", file=sys.stderr, flush=True)
    data = {"machine": {"platform": platform.platform(), "cpus": cpus,
                        "processor": platform.processor() or platform.machine()},
            "size": args.size, "quality": args.quality, "tolerance": args.tolerance,
            "sky_colour": args.sky_colour, "between": args.between,
            "load_average": list(os.getloadavg()),
            "key_radiosity": args.key_radiosity, "check": args.check,
            "direct_all": args.direct_all, "cases": cases}
    print(json.dumps(data, indent=2))
    if args.json:
        Path(args.json).write_text(json.dumps(data, indent=2) + "\n")
    print(f"\n{args.size} {args.quality}, sky colour {args.sky_colour}, {cpus} cores, load "
          f"average {os.getloadavg()[0]:.1f} at the end; direct renders priced as "
          f"{args.check} direct renders' wall seconds per frame x frames (every frame rendered "
          f"and checked up to {args.direct_all} frames), half of them rendered before "
          f"povsky's run and half after it")
    print("| scene | day | frames | radiosity renders | pilot s | bake s | compose s | "
          "povsky s | direct s | speed-up (wall) | speed-up (CPU) | worst vs direct | "
          "s per extra frame (vs direct) |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for c in cases:
        print(f"| {c['scene']} | {c['day']} | {c['frames']} | {c['radiosity_renders']} | "
              f"{c['pilot_seconds']} | {c['bake_seconds']} | {c['compose_seconds']} | "
              f"{c['total_seconds']} | {c['direct_seconds_day']} | {c['speedup']}x | "
              f"{c['speedup_cpu']}x | "
              f"{c['worst_vs_direct']:.4f} | {c['seconds_per_extra_frame']} "
              f"({c['extra_frame_vs_direct']:.2f}) |")
    if any(c["variants"] for c in cases):
        print("\nvariants (same run, renders shared; keys and the worst checked frame):")
        print("| scene | day | frames | tolerance | between | keys | worst vs direct |")
        print("|---|---|---:|---:|---|---:|---:|")
        for c in cases:
            rows = [{"tolerance": args.tolerance, "between": args.between, "keys": c["keys"],
                     "worst_vs_direct": c["worst_vs_direct"]}, *c["variants"]]
            for v in rows:
                print(f"| {c['scene']} | {c['day']} | {c['frames']} | {v['tolerance']} | "
                      f"{'yes' if v['between'] else 'no'} | {v['keys']} | "
                      f"{v['worst_vs_direct']:.4f} |")


if __name__ == "__main__":
    main()
