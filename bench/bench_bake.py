"""Benchmark: bake of the bundled interior at 320x240 draft with --jobs 1 and --jobs 2.

Both bakes run in one process, one after the other, into fresh directories, so the ratio is
measured on the same machine state. Prints JSON and a short table. Goal: ratio >= 1.8.
``--quick``: the same at 32x24, order 1 (a smoke run in seconds: ``make test`` runs it).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
from pathlib import Path

import quick  # noqa: E402  (bench/quick.py: the shared --quick option)

from povsky.bake.context import BakeOptions
from povsky.bake.execute import bake
from povsky.pov.quality import get_quality

REPO = Path(__file__).resolve().parent.parent
#: --quick: a smoke run (seconds)
QUICK = {"size": "32x24", "order": 1}


def run(scene: Path, size: tuple[int, int], quality: str, jobs: int, out: Path,
        order: int = 2) -> dict:
    options = BakeOptions(size=size, quality=get_quality(quality), order=order, jobs=jobs,
                          out=out, quiet=True)
    result = bake(scene, options)
    per_image = result.timings["render_seconds"]
    return {"jobs": jobs, "wall_seconds": round(result.timings["wall_seconds"], 2),
            "images": len(per_image),
            "seconds_per_image": round(sum(per_image) / len(per_image), 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scene", type=Path, default=REPO / "scenes" / "interior.pov")
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--quality", default="draft")
    parser.add_argument("--order", type=int, default=2)
    args = quick.parse_args(parser, QUICK)
    size = tuple(int(v) for v in args.size.split("x"))
    with tempfile.TemporaryDirectory() as tmp:
        one = run(args.scene, size, args.quality, 1, Path(tmp) / "j1", args.order)
        two = run(args.scene, size, args.quality, 2, Path(tmp) / "j2", args.order)
    ratio = one["wall_seconds"] / two["wall_seconds"]
    report = {"benchmark": "bake", "scene": args.scene.name, "size": args.size,
              "quality": args.quality, "order": args.order,
              "machine": f"{platform.machine()}, {os.cpu_count()} cores",
              "jobs_1": one, "jobs_2": two, "ratio_jobs2_over_jobs1": round(ratio, 3),
              "goal_ratio": 1.8, "goal_met": ratio >= 1.8}
    print(json.dumps(report, indent=2))
    print(f"\n{'jobs':>5} {'wall s':>8} {'s/image':>8}")
    for row in (one, two):
        print(f"{row['jobs']:>5} {row['wall_seconds']:>8.2f} {row['seconds_per_image']:>8.3f}")
    print(f"speed-up with 2 jobs: {ratio:.2f}x (goal >= 1.8x)")


if __name__ == "__main__":
    main()
