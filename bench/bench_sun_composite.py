"""Whole composite with the sun against direct renders, and the day's speed-up, in one run.

The bundled interior (default 160x120 ``medium``) on 2026-06-21 at Philadelphia, a frame
every ``--step`` minutes.  povsky plans and bakes the day (sky key suns + the sun pass), then
for ``--check`` evenly spread frames compares

* the composite (polynomial sky + direct sun + interpolated bounced light) against a direct
  radiosity render of the same polynomial sky and sun (``povsky render --sky poly
  --with-sun``): linearity + the bounced light's interpolation (the issue's <= 0.02);
* the same composite against a direct render of the *exact* CIE sky and the sun: what the
  polynomial sky still costs, with and without the sun.

and times ``--frames`` direct renders with sun and sky against bake + composing the same
frames.  Prints JSON and a table.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from povsky.bake.bakedir import load_bake  # noqa: E402
from povsky.bake.baker import render_light  # noqa: E402
from povsky.bake.context import BakeOptions, parse_size  # noqa: E402
from povsky.bake.direct import direct_sky_light  # noqa: E402
from povsky.bake.plan import execute_plan, make_plan  # noqa: E402
from povsky.bake.request import Request  # noqa: E402
from povsky.compose.outputs import SunLayer  # noqa: E402
from povsky.daylight.frames import math_to_compass  # noqa: E402
from povsky.daylight.timeline import build_timeline  # noqa: E402
from povsky.images import read_exr  # noqa: E402
from povsky.pov.quality import get_quality  # noqa: E402


def _rel(a, b) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scene", default=str(REPO / "scenes" / "interior.pov"))
    ap.add_argument("--size", default="160x120")
    ap.add_argument("--quality", default="medium")
    ap.add_argument("--step", type=float, default=18.0)
    ap.add_argument("--check", type=int, default=12)
    ap.add_argument("--order", type=int, default=4)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    scene = Path(args.scene)
    tl = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York",
                        step_minutes=args.step)
    out = Path(args.out or tempfile.mkdtemp(prefix="povsky-bench-suncomp-"))
    options = BakeOptions(size=parse_size(args.size), quality=get_quality(args.quality),
                          order=args.order, out=out / "bake", quiet=True)
    t0 = time.perf_counter()
    plan = make_plan(scene, options, Request.from_timeline(tl), sun=True)
    result = execute_plan(plan)
    bake_wall = time.perf_counter() - t0
    bake = load_bake(out / "bake")
    t0 = time.perf_counter()
    layer = SunLayer(bake, tl.suns, tl.b)
    basis, w = layer.join(bake.load_basis(), bake.weights(tl.suns, tl.b))
    frames = (w.astype(np.float32) @ basis)
    for i in range(len(tl)):
        if (d := layer.direct(i)) is not None:
            frames[i] += d
    compose_wall = time.perf_counter() - t0
    sky_only = bake.weights(tl.suns, tl.b).astype(np.float32) @ bake.load_basis()

    picks = np.unique(np.linspace(1, len(tl) - 2, args.check).round().astype(int))
    rows, direct_seconds = [], []
    for i in picks:
        f = tl.frame(int(i))
        az, el = (float(v) for v in math_to_compass(f.sun))
        t1 = time.perf_counter()
        poly_path, _ = render_light(scene, options, direct_sky_light(
            options, "poly", (az, el), 1.0, with_sun=True))
        direct_seconds.append(time.perf_counter() - t1)
        exact_path, _ = render_light(scene, options, direct_sky_light(
            options, "clear", (az, el), 1.0, with_sun=True))
        exact_sky_path, _ = render_light(scene, options, direct_sky_light(
            options, "clear", (az, el), 1.0))
        poly = read_exr(poly_path).reshape(-1)
        exact = read_exr(exact_path).reshape(-1)
        exact_sky = read_exr(exact_sky_path).reshape(-1)
        rows.append({"time": f.time.strftime("%H:%M"), "azimuth": round(az, 1),
                     "elevation": round(el, 1),
                     "vs_direct_same_sky": _rel(frames[i], poly),
                     "vs_exact_sky_with_sun": _rel(frames[i], exact),
                     "sky_only_vs_exact_sky": _rel(sky_only[i], exact_sky)})
    n = len(tl)
    per_direct = float(np.mean(direct_seconds))
    cpus = __import__("os").cpu_count() or 1
    data = {
        "machine": {"platform": platform.platform(), "cpus": __import__("os").cpu_count()},
        "scene": str(scene), "size": args.size, "quality": args.quality, "order": args.order,
        "frames": n, "plan": plan.summary(),
        "bake_wall_seconds": round(bake_wall, 1),
        "sun_render_seconds": round(sum(result.timings["sun"]["render_seconds"]), 1),
        "compose_wall_seconds": round(compose_wall, 2),
        "direct_render_seconds_mean": round(per_direct, 2),
        # direct renders run one per core too, so they get the same parallelism
        "speedup_same_frames": round(n * per_direct / cpus / (bake_wall + compose_wall), 2),
        "rows": rows,
    }
    print(json.dumps(data, indent=2))
    print(f"\n{n} frames; bake {bake_wall:.1f} s wall + compose {compose_wall:.2f} s vs "
          f"{n} x {per_direct:.2f} s direct / {cpus} cores = {data['speedup_same_frames']}x")
    print("| time | sun az, el | vs direct (same poly sky + sun) | vs exact sky + sun | "
          "sky only vs exact sky |\n|---|---|---:|---:|---:|")
    for r in rows:
        print(f"| {r['time']} | {r['azimuth']:g}, {r['elevation']:g} | "
              f"{r['vs_direct_same_sky']:.4f} | {r['vs_exact_sky_with_sun']:.3f} | "
              f"{r['sky_only_vs_exact_sky']:.3f} |")


if __name__ == "__main__":
    main()
