"""A weather year of illuminance at a work plane, against direct renders of the same hours.

``povsky daylight`` on the bundled interior (a 0.8 m work plane over the camera's room at
``--spacing``, pvlib's TMY3 ``723170TYA.CSV``: Greensboro, NC), timed from scratch in a
directory of its own; then ``--check`` sunlit hours spread evenly over the year rendered
directly: one radiosity render of the hour's own Perez sky and sun (no disc, the sensors'
hemispheres as camera, the same rays, quality and cores) plus the beam on each sensor (the
probe, exact in both).  Per checked hour: the relative RMS over the sensors of composite minus
direct, over the direct's RMS.  The direct year is priced as the checked hours' wall seconds
per hour (rendered two at a time, as the bake's renders run) times the year's sunlit hours.
Memory: the peak resident size of this process and of its largest povray child.  Prints JSON
and a table.  ``--quick``: 2 m spacing, 32 rays, draft, every 1000th hour, 2 x 2 keys, 1 checked.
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
from dataclasses import replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from quick import parse_args  # noqa: E402

from povsky.api.daylight import daylight, year_timeline  # noqa: E402
from povsky.api.daylightrun import year_hour_index  # noqa: E402
from povsky.api.settings import read_weather_file  # noqa: E402
from povsky.bake.baker import ensure_images  # noqa: E402
from povsky.bake.context import prepare  # noqa: E402
from povsky.bake.direct import direct_frame_light  # noqa: E402
from povsky.bake.sensorbake import render_probes, sensor_bakes  # noqa: E402
from povsky.compose.sensorframes import image_illuminance  # noqa: E402
from povsky.images import read_exr  # noqa: E402


def tmy3() -> Path:
    import pvlib

    return Path(pvlib.__file__).parent / "data" / "723170TYA.CSV"


def direct_hours(scene: Path, out: Path, result, timeline, picks: np.ndarray,
                 rays: int, base) -> tuple[np.ndarray, list[float], float]:
    """(len(picks), S) lux of direct renders of the picked frames, their seconds, the wall."""
    sensors_count = result.illuminance.shape[1]
    bakes = sensor_bakes(base, result.sensors, rays, out)
    ctx = prepare(scene, bakes.hemisphere)
    lights = []
    for i in picks:
        light = direct_frame_light(timeline.skies, int(i), timeline.suns[i],
                                   beam=float(timeline.beam[i]))
        lights.append(replace(light, terms=tuple(t for t in light.terms if t.shape != "disc"),
                              label=f"direct hour {timeline.times[i]:%m-%d %H:%M}"))
    start = time.perf_counter()
    try:
        records, _ = ensure_images(ctx, lights, None, "direct hours")
    finally:
        ctx.lock_hold.release()
    wall = time.perf_counter() - start
    sky_sun = np.stack([image_illuminance(read_exr(ctx.directory / r["file"]), ctx.options.size[0],
                                          ctx.options.size[1]) for r in records])
    beam = np.asarray(timeline.beam, float)[picks]
    probe = np.zeros((len(picks), sensors_count))
    lit = beam > 0
    if lit.any():
        probe[lit] = render_probes(scene, bakes, np.asarray(timeline.suns)[picks][lit],
                                   sensors_count)
    return sky_sun + 1000.0 * beam[:, None] * probe, [r["seconds"] for r in records], wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", type=Path, default=REPO / "scenes" / "interior.pov")
    parser.add_argument("--weather", type=Path, default=None)
    parser.add_argument("--spacing", type=float, default=0.2)
    parser.add_argument("--rays", type=int, default=1024)
    parser.add_argument("--quality", default="medium")
    parser.add_argument("--keys", default="11x19")
    parser.add_argument("--hours", type=int, default=None, help="every n-th sunlit hour")
    parser.add_argument("--check", type=int, default=24)
    parser.add_argument("--out", type=Path, default=None)
    args = parse_args(parser, dict(spacing=2.0, rays=32, quality="draft", keys="2x2",
                                   hours=1000, check=1))
    weather = args.weather or tmy3()
    out = args.out or Path(tempfile.mkdtemp(prefix="povsky-bench-daylight-"))
    rows, cols = (int(v) for v in args.keys.lower().split("x"))
    start = time.perf_counter()
    result = daylight(args.scene, weather=weather, out=out, plane=0.8, spacing=args.spacing,
                      rays=args.rays, quality=args.quality, sun_keys=(rows, cols),
                      hours=args.hours)
    year_wall = time.perf_counter() - start
    wx = read_weather_file(weather)
    timeline = year_timeline(wx)
    chosen = np.arange(len(timeline.suns))
    if args.hours:
        chosen = chosen[:: args.hours]
    sunlit = chosen[np.asarray(timeline.beam)[chosen] > 0]
    picks = sunlit[np.linspace(0, len(sunlit) - 1, args.check).round().astype(int)]
    from povsky.api.settings import bake_options

    base = bake_options(quality=args.quality, lights="drop", order=2)
    direct, seconds, direct_wall = direct_hours(args.scene, out, result, timeline, picks,
                                                args.rays, base)
    composed = result.illuminance[year_hour_index([timeline.times[i] for i in picks])]
    rms = np.sqrt(np.mean((composed - direct) ** 2, axis=1)) / \
        np.maximum(np.sqrt(np.mean(direct ** 2, axis=1)), 1e-9)
    per_hour = direct_wall / max(len(picks), 1)
    year_direct = per_hour * len(chosen)
    usage = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    report = {
        "machine": f"{platform.machine()} {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}",
        "scene": str(args.scene.relative_to(REPO)) if args.scene.is_relative_to(REPO)
        else str(args.scene),
        "weather": weather.name, "sensors": int(result.illuminance.shape[1]),
        "rays": args.rays, "quality": args.quality, "keys": args.keys,
        "hours": int(len(chosen)), "year_wall_seconds": round(year_wall, 1),
        "timings": result.summary["timings"],
        "checked_hours": [f"{timeline.times[i]:%m-%d %H:%M}" for i in picks],
        "rel_rms": [round(float(v), 4) for v in rms],
        "rel_rms_worst": round(float(rms.max()), 4), "rel_rms_mean": round(float(rms.mean()), 4),
        "direct_seconds_per_hour": round(per_hour, 2),
        "direct_year_seconds_priced": round(year_direct, 0),
        "speedup": round(year_direct / year_wall, 2),
        "peak_rss_mib": round(usage, 0), "peak_child_rss_mib": round(children, 0),
        "summary": {k: result.summary[k] for k in ("daylight_factor", "annual")},
    }
    print(json.dumps(report, indent=2))
    print(f"{'hour':>12} {'rel RMS':>8}", file=sys.stderr)
    for name, v in zip(report["checked_hours"], report["rel_rms"], strict=True):
        print(f"{name:>12} {v:8.4f}", file=sys.stderr)
    print(f"year {year_wall:.0f} s vs direct {year_direct:.0f} s priced "
          f"({report['speedup']}x); worst {report['rel_rms_worst']}", file=sys.stderr)


if __name__ == "__main__":
    main()
