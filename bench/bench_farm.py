"""The render farm's overhead: the same bake locally (``--jobs 2``) and on a two-worker Dask
cluster of one thread each, in one run.

The bundled interior, the complete order-2 basis (default 320x240 ``medium``: ~3 s images),
each bake from scratch in its own directory; ``--repeat`` rounds alternate local and cluster
and the fastest of each counts (the machine is noisy).  The cluster (a ``LocalCluster`` of two
worker processes on 127.0.0.1) is started before the timed bakes.  Reported: wall seconds of
each, the cluster's overhead per image ``(cluster wall - local wall) x workers / images`` as
seconds and as a share of the mean image's render time (goal <= 5 % of a 3 s image), and that
the two bakes' image files are byte-identical.  Prints JSON and a table.  ``--quick``: one
round at 32x24 draft, order 1 (a smoke run in seconds: ``make test`` runs it).
"""

from __future__ import annotations

import argparse
import json
import logging
import platform
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
import quick  # noqa: E402  (bench/quick.py: the shared --quick option)

sys.path.insert(0, str(REPO))

from povsky.bake.context import BakeOptions, parse_size  # noqa: E402
from povsky.bake.execute import bake  # noqa: E402
from povsky.pov.quality import get_quality  # noqa: E402

#: --quick: a smoke run (seconds)
QUICK = {"size": "32x24", "quality": "draft", "order": 1, "repeat": 1}


def _bake(scene: Path, options: BakeOptions, out: Path) -> tuple[float, dict]:
    start = time.perf_counter()
    result = bake(scene, replace(options, out=out))
    return time.perf_counter() - start, result.manifest


def main() -> None:
    from distributed import LocalCluster

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scene", default=str(REPO / "scenes" / "interior.pov"))
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--quality", default="medium")
    parser.add_argument("--order", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--out", default=None)
    args = quick.parse_args(parser, QUICK)
    scene = Path(args.scene)
    options = BakeOptions(size=parse_size(args.size), quality=get_quality(args.quality),
                          order=args.order, jobs=2, quiet=True)
    runs: dict[str, list[float]] = {"local": [], "cluster": []}
    manifests: dict[str, dict] = {}
    with tempfile.TemporaryDirectory(prefix="povsky-bench-farm-") as tmp, \
            LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                         dashboard_address=None,
                         # a worker's heartbeat racing the cluster's shutdown under load logs
                         # a traceback (seen once in the suite, 6 workers on 2 cores); the
                         # bench checks its own results (byte-identical images, exit status)
                         silence_logs=logging.CRITICAL) as cluster:
        farm = replace(options, scheduler=cluster.scheduler_address)
        from povsky.bake.runners import farm_runner

        farm_runner(farm.scheduler)  # connect and check the workers before timing
        for i in range(args.repeat):
            for name, opts in (("local", options), ("cluster", farm)):
                wall, manifests[name] = _bake(scene, opts, Path(tmp) / f"{name}{i}")
                runs[name].append(wall)
                print(f"{name} round {i + 1}: {wall:.1f} s", file=sys.stderr)
    images = manifests["local"]["images"]
    n = len(images)
    per_image = sum(im["seconds"] for im in images) / n
    local, cluster = min(runs["local"]), min(runs["cluster"])
    overhead = (cluster - local) * 2 / n
    identical = ([im["sha256"] for im in manifests["cluster"]["images"]]
                 == [im["sha256"] for im in images])
    result = {
        "machine": f"{platform.processor() or platform.machine()}, {platform.system()}",
        "scene": str(scene), "size": args.size, "quality": args.quality, "order": args.order,
        "images": n, "workers": 2, "threads_per_worker": 1, "rounds": args.repeat,
        "local_wall_seconds": [round(w, 2) for w in runs["local"]],
        "cluster_wall_seconds": [round(w, 2) for w in runs["cluster"]],
        "render_seconds_per_image": round(per_image, 2),
        "overhead_seconds_per_image": round(overhead, 3),
        "overhead_share_of_image": round(overhead / per_image, 4),
        "overhead_share_of_3s_image": round(overhead / 3.0, 4),
        "byte_identical": identical,
    }
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")
    print(f"\n| bake | wall s (best of {args.repeat}) |\n|---|---:|\n| local --jobs 2 | "
          f"{local:.1f} |\n| Dask, 2 workers x 1 thread | {cluster:.1f} |\n\n"
          f"{n} images of {per_image:.2f} s: cluster overhead {overhead:.3f} s per image = "
          f"{100 * overhead / per_image:.1f} % of an image ({100 * overhead / 3:.1f} % of a 3 s "
          f"image); files byte-identical: {identical}")


if __name__ == "__main__":
    main()
