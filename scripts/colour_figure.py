"""The README's colour figure and its numbers: the bundled outdoor scene at 07:00, 12:00 and
19:30 on 21 June at 40 N in colour (``--sky-colour preetham``), side by side, and each frame's
composite against a direct render of the same coloured sky and sun (``povsky render --sky
clear --with-sun --sky-colour preetham``), relative RMS of the image, per channel too.

    python scripts/colour_figure.py [--size 240x180] [--work DIR] [--png docs/outdoor-colour.png]
    python scripts/colour_figure.py --scene interior.pov --lat 39.95 --times 09:00,16:00,18:30 \
        --size 64x48 --png /tmp/interior-colour.png

Prints a JSON line per frame and a markdown table.  Bakes into ``--work`` (default a temporary
folder), never into the repository.
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from povsky import api  # noqa: E402
from povsky.images import read_exr  # noqa: E402
from povsky.resources import bundled_scene  # noqa: E402

PLACE = {"date": "2026-06-21", "lat": 40.0, "lon": -75.19, "tz": "America/New_York"}
TIMES = ("07:00", "12:00", "19:30")


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="240x180")
    ap.add_argument("--quality", default="draft")
    ap.add_argument("--work", type=Path, default=None)
    ap.add_argument("--png", type=Path, default=REPO / "docs" / "outdoor-colour.png")
    ap.add_argument("--scene", default="outdoor.pov", help="a bundled scene")
    ap.add_argument("--lat", type=float, default=PLACE["lat"])
    ap.add_argument("--times", default=",".join(TIMES))
    args = ap.parse_args()
    place = {**PLACE, "lat": args.lat}
    times = args.times.split(",")
    work = args.work or Path(tempfile.mkdtemp(prefix="povsky-colour-"))
    work.mkdir(parents=True, exist_ok=True)
    scene = work / args.scene
    shutil.copy(bundled_scene(args.scene), scene)
    t0 = time.perf_counter()
    api.bake(scene, size=args.size, quality=args.quality, start=times[0], end=times[-1],
             step=30, **place)
    bake_s = time.perf_counter() - t0
    bake_dir = work / f"{Path(args.scene).stem}.povsky"
    rows, tiles = [], []
    for hhmm in times:
        tag = hhmm.replace(":", "")
        info = api.still(bake_dir, time=hhmm, output=work / f"c{tag}.exr", **place)
        api.still(bake_dir, time=hhmm, output=work / f"c{tag}.png", label=True, **place)
        api.still(bake_dir, time=hhmm, output=work / f"g{tag}.exr", sky_colour="none", **place)
        sun = f"{info['azimuth']},{info['elevation']}"
        t1 = time.perf_counter()
        api.render(scene, sun=sun, output=work / f"t{tag}.exr", sky="clear", with_sun=True,
                   size=args.size, quality=args.quality)
        api.render(scene, sun=sun, output=work / f"tg{tag}.exr", sky="clear", with_sun=True,
                   sky_colour="none", size=args.size, quality=args.quality)
        render_s = time.perf_counter() - t1
        comp, truth = read_exr(work / f"c{tag}.exr"), read_exr(work / f"t{tag}.exr")
        grey, grey_truth = read_exr(work / f"g{tag}.exr"), read_exr(work / f"tg{tag}.exr")
        row = {"time": hhmm, "azimuth": round(info["azimuth"], 1),
               "elevation": round(info["elevation"], 1),
               "colour_vs_direct": round(_rel(comp, truth), 4),
               "per_channel": [round(_rel(comp[..., c], truth[..., c]), 4) for c in range(3)],
               "grey_vs_direct_grey": round(_rel(grey, grey_truth), 4),
               "grey_vs_direct_colour": round(_rel(grey, truth), 4),
               "sky_fit_residual_rgb": [round(v, 4) for v in info["sky_colour_residual"]],
               "sun_rgb": [round(v / (np.dot(info["beam_colour"], [0.2126, 0.7152, 0.0722])),
                                 3) for v in info["beam_colour"]],
               "direct_renders_s": round(render_s, 1)}
        rows.append(row)
        print(json.dumps(row), flush=True)
        tiles.append(np.asarray(Image.open(work / f"c{tag}.png").convert("RGB")))
    args.png.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.concatenate(tiles, axis=1)).save(args.png, optimize=True)
    print(f"\nmachine: {platform.node()} {platform.machine()}, {platform.processor() or ''}; "
          f"size {args.size} {args.quality}; bake {bake_s:.0f} s; {args.png}")
    print("\n| time | sun az, el | colour composite vs direct | R, G, B | grey vs grey direct |"
          " sky-colour fit residual R, G, B | sun rgb |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['time']} | {r['azimuth']}, {r['elevation']} | {r['colour_vs_direct']} | "
              f"{', '.join(map(str, r['per_channel']))} | {r['grey_vs_direct_grey']} | "
              f"{', '.join(map(str, r['sky_fit_residual_rgb']))} | "
              f"{', '.join(map(str, r['sun_rgb']))} |")


if __name__ == "__main__":
    main()
