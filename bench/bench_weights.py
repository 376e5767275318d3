"""Benchmark: per-frame image weights for 10^5 suns with the paper basis (not a test).

    .venv/bin/python bench/bench_weights.py [--suns 100000] [--repeat 5] [--quick]

``--quick``: 1000 suns, once (a smoke run in about a second: ``make test`` runs it).

Prints one JSON line (suns/s, seconds) and a short table.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import quick  # noqa: E402  (bench/quick.py: the shared --quick option)

from povsky.sky.weights import basis_spec, image_weights

#: --quick: a smoke run (about a second)
QUICK = {"suns": 1000, "repeat": 1}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--suns", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = quick.parse_args(ap, QUICK)
    rng = np.random.default_rng(0)
    suns = rng.normal(size=(args.suns, 3))
    suns /= np.linalg.norm(suns, axis=1, keepdims=True)
    b = rng.uniform(0.0, 1.0, args.suns)
    rows = []
    for label, kwargs in (
        ("paper, overcast image", {"overcast_image": True, "lamps_image": True}),
        ("paper, overcast via v0", {"overcast_image": False, "lamps_image": False}),
        ("optimal N=4", {"order": 4, "directions": "optimal", "overcast_image": True}),
    ):
        t0 = time.perf_counter()
        spec = basis_spec(**kwargs)
        setup = time.perf_counter() - t0
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            w = image_weights(spec, suns, b)
            times.append(time.perf_counter() - t0)
        assert np.all(np.isfinite(w))
        best = min(times)
        rows.append({"basis": label, "images": w.shape[1], "setup_s": setup, "seconds": best,
                     "suns_per_s": args.suns / best})
    main_row = rows[0]
    print(json.dumps({"bench": "weights", "suns": args.suns, "seconds": main_row["seconds"],
                      "suns_per_s": main_row["suns_per_s"], "cases": rows}))
    print(f"{'basis':26s} {'images':>6s} {'setup ms':>9s} {'seconds':>9s} {'suns/s':>12s}")
    for r in rows:
        print(f"{r['basis']:26s} {r['images']:6d} {1e3 * r['setup_s']:9.2f} "
              f"{r['seconds']:9.4f} {r['suns_per_s']:12.3g}")


if __name__ == "__main__":
    main()
