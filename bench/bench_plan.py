"""Benchmark: what a plan leaves out, what it costs, and how far its images are from the sky.

All in one run, into fresh directories (so nothing is reused between the configurations):

* **a day** (one day's frames at one place, clear) of the bundled interior at each of
  ``--day-tolerances``: the plan (probe + pilot + key-sun bake) against the paper's complete
  basis (order 2, the paper's 9 directions and fit, + overcast: what a plain ``povsky bake``
  renders) and against a complete order-4 basis (25 directions + overcast): images rendered,
  wall time, and the error of the composite against a full-size render of the exact CIE
  clear sky (eq. 9) at evenly spread frames of the day (relative RMS; mean and worst), and at
  the pilot's own reference suns (what the pilot predicted at 1/8 size, draft);
* **interior vs outdoor**: the pilot's error per order on both bundled scenes and the order
  (and images) each tolerance needs, for the day and for its morning (sun in the east, where
  the interior's south and west windows do not let it in);
* **a year** at the same place (hourly, daylight): how many images the tolerance needs;
* **overcast only** (b = 0 all day): images and time, against the paper's basis.

Prints JSON and a short table.  ``--quick``: the same steps at 32x24 draft, one tolerance, two
evaluated frames (a smoke run: ``make test`` runs it so the bench cannot rot).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import quick  # noqa: E402  (bench/quick.py: the shared --quick option)

from povsky.bake.bakedir import load_bake
from povsky.bake.baker import render_light
from povsky.bake.context import BakeOptions
from povsky.bake.direct import direct_sky_light
from povsky.bake.execute import bake, execute_plan
from povsky.bake.plan import make_plan
from povsky.bake.request import Request
from povsky.daylight.frames import math_to_compass
from povsky.daylight.sun import HORIZON_DEG, solar_position
from povsky.daylight.timeline import build_timeline
from povsky.errors import PovskyError
from povsky.images import read_exr
from povsky.metrics import compare
from povsky.pov.quality import get_quality

REPO = Path(__file__).resolve().parent.parent
PLACE = {"lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
#: --quick: a smoke run of every step (tiny renders)
QUICK = {"size": "32x24", "quality": "draft", "day_tolerances": "0.8", "tolerances": "0.8",
         "max_order": 2, "eval_frames": 1, "step": 180, "full_order": 2}


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def options(out: Path, size, quality: str, **kw) -> BakeOptions:
    return BakeOptions(size=size, quality=get_quality(quality), out=out, quiet=True, **kw)


def exact_references(scene: Path, opts: BakeOptions, suns: np.ndarray) -> tuple[list, float]:
    start = time.perf_counter()
    refs = []
    for s in suns:
        az, el = math_to_compass(s)
        light = direct_sky_light(opts, "clear", (float(az), float(el)), 1.0)
        path, _ = render_light(scene, opts, light)
        refs.append(read_exr(path).astype(np.float64))
    return refs, time.perf_counter() - start


def errors_against(bake_dir: Path, suns: np.ndarray, refs: list) -> dict:
    b = load_bake(bake_dir)
    w = b.weights(suns, 1.0).astype(np.float64)
    basis = b.load_basis().astype(np.float64)
    errs = [compare((wi @ basis).reshape(b.height, b.width, 3), ref)["rel_rms"]
            for wi, ref in zip(w, refs, strict=True)]
    return {"mean": round(float(np.mean(errs)), 4), "max": round(float(np.max(errs)), 4),
            "per_frame": [round(float(e), 4) for e in errs]}


def full_bake(scene: Path, opts: BakeOptions) -> dict:
    start = time.perf_counter()
    result = bake(scene, opts)
    return {"images": len(result.manifest["images"]),
            "sky_images": sum(im["kind"] == "sky" for im in result.manifest["images"]),
            "rendered": result.timings["rendered"],
            "wall_seconds": round(time.perf_counter() - start, 2),
            "render_seconds": round(sum(result.timings["render_seconds"]), 2),
            "directory": result.directory}


def planned_bake(scene: Path, opts: BakeOptions, request: Request, **kw) -> dict:
    start = time.perf_counter()
    plan = make_plan(scene, opts, request, **kw)
    plan_seconds = time.perf_counter() - start
    result = execute_plan(plan)
    wall = time.perf_counter() - start
    pilot = plan.pilot or {}
    return {"images": len(result.manifest["images"]),
            "sky_images": sum(im["kind"] == "sky" for im in result.manifest["images"]),
            "rendered": result.timings["rendered"], "order": plan.order, "fit": plan.fit,
            "mode": plan.mode, "wall_seconds": round(wall, 2),
            "plan_seconds": round(plan_seconds, 2),
            "bake_seconds": round(result.timings["wall_seconds"], 2),
            "render_seconds": round(sum(result.timings["render_seconds"]), 2),
            "estimate_wall_seconds": plan.estimate["wall_seconds"],
            "estimate_source": plan.estimate["source"],
            "pilot_renders": pilot.get("renders"),
            "pilot_wall_seconds": pilot.get("wall_seconds"),
            "pilot_error": (pilot.get("chosen") or {}).get("error"),
            "residual_max": (plan.residual or {}).get("max"),
            "left_out": [item["what"] for item in plan.left_out],
            "directory": result.directory, "plan": plan}


def pilot_table(scene: Path, opts: BakeOptions, request: Request, tolerances, max_order: int
                ) -> dict:
    """The pilot's errors per order, and the order/images each tolerance needs."""
    out: dict = {"tolerances": {}}
    for tol in sorted(tolerances):  # tightest first: the looser ones reuse its renders
        start = time.perf_counter()
        try:
            plan = make_plan(scene, opts, request, tolerance=tol, max_order=max_order)
        except PovskyError as exc:
            out["tolerances"][str(tol)] = {"met": False, "message": str(exc)[:200]}
            continue
        p = plan.pilot
        if "orders" not in out or len(p["orders"]) > len(out["orders"]):
            out["orders"] = p["orders"]
            out["references"] = [r["label"] for r in p["references"]]
        out["tolerances"][str(tol)] = {
            "met": True, "order": plan.order, "fit": plan.fit,
            "sky_images": sum(im.kind == "sky" for im in plan.images),
            "images": len(plan.images), "pilot_error": p["chosen"]["error"],
            "pilot_renders": p["renders"], "pilot_rendered": p["rendered"],
            "pilot_wall_seconds": p["wall_seconds"],
            "plan_seconds": round(time.perf_counter() - start, 2)}
    return out


def year_request(year: int) -> Request:
    idx = pd.date_range(f"{year}-01-01 00:30", f"{year}-12-31 23:30", freq="1h", tz="UTC")
    pos = solar_position(idx, PLACE["lat"], PLACE["lon"])
    keep = pos.true_elevation > HORIZON_DEG
    suns = pos.vectors[keep]
    return Request(suns, 1.0, None, f"{year}, hourly, daylight ({len(suns)} frames)")


def pilot_reference_errors(plan, scene: Path, opts: BakeOptions, refs_dir: Path) -> dict:
    """The full-size error at the pilot's own reference suns (what the pilot predicted)."""
    suns = np.array([r["sun"] for r in plan.pilot["references"]])
    refs, _ = exact_references(scene, options(refs_dir, opts.size, opts.quality.name), suns)
    return errors_against(plan.ctx.directory, suns, refs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--quality", default="medium")
    parser.add_argument("--date", default="2026-06-21")
    parser.add_argument("--day-tolerances", default="0.3,0.15",
                        help="Tolerances of the planned day bakes (each baked from scratch).")
    parser.add_argument("--tolerances", default="0.3,0.2,0.15",
                        help="Tolerances of the interior/outdoor pilot comparison.")
    parser.add_argument("--max-order", type=int, default=10)
    parser.add_argument("--eval-frames", type=int, default=6)
    parser.add_argument("--step", type=float, default=15, help="minutes between the day's frames")
    parser.add_argument("--full-order", type=int, default=4,
                        help="order of the second complete basis the plan is compared with")
    parser.add_argument("--keep", type=Path, default=None,
                        help="Keep the bake directories here (default: a temporary one).")
    args = quick.parse_args(parser, QUICK)
    size = tuple(int(v) for v in args.size.split("x"))
    q = args.quality
    interior, outdoor = REPO / "scenes" / "interior.pov", REPO / "scenes" / "outdoor.pov"
    day_tols = [float(v) for v in args.day_tolerances.split(",")]
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp_name:
        root = args.keep or Path(tmp_name)
        request = Request.from_timeline(build_timeline(args.date, step_minutes=args.step, **PLACE))
        n = len(request)
        eval_idx = np.unique(np.linspace(2, n - 3, args.eval_frames).round().astype(int))
        eval_suns = request.suns[eval_idx]
        refs, ref_seconds = exact_references(interior, options(root / "refs", size, q),
                                             eval_suns)

        planned: dict = {}
        for tol in day_tols:
            row = planned_bake(interior, options(root / f"plan_{tol:g}", size, q), request,
                               tolerance=tol, max_order=args.max_order)
            row["error"] = errors_against(row["directory"], eval_suns, refs)
            row["error_at_pilot_suns"] = pilot_reference_errors(row["plan"], interior,
                                                                row["plan"].ctx.options,
                                                                root / "refs")
            row["pilot_orders"] = [{k: r[k] for k in ("order", "fit", "images", "error")}
                                   for r in row["plan"].pilot["orders"]]
            planned[str(tol)] = row
        fo = args.full_order
        fits4 = [r["fit"] for r in planned.values() if r["order"] == fo] or ["solid-angle"]
        paper = full_bake(interior, options(root / "paper", size, q, order=2))
        paper["error"] = errors_against(paper["directory"], eval_suns, refs)
        order4 = full_bake(interior, options(root / "order4", size, q, order=fo, fit=fits4[0]))
        order4["fit"] = fits4[0]
        order4["error"] = errors_against(order4["directory"], eval_suns, refs)

        tolerances = [float(v) for v in args.tolerances.split(",")]
        morning = Request.from_timeline(build_timeline(args.date, start="06:00", end="09:30",
                                                       step_minutes=args.step, **PLACE))
        scenes: dict = {}
        for label, req in (("day", request), ("morning 06:00-09:30", morning)):
            for scene in (interior, outdoor):
                opts = options(root / f"pilot_{scene.stem}", size, q)
                scenes[f"{scene.stem}, {label}"] = pilot_table(scene, opts, req, tolerances,
                                                               args.max_order)

        year = year_request(int(args.date[:4]))
        year_rows = {}
        for tol in day_tols:
            start = time.perf_counter()
            try:
                yplan = make_plan(interior, options(root / f"plan_{tol:g}", size, q), year,
                                  tolerance=tol, max_order=args.max_order)
                year_rows[str(tol)] = {
                    "frames": len(year), "order": yplan.order, "fit": yplan.fit,
                    "sky_images": sum(im.kind == "sky" for im in yplan.images),
                    "complete": (yplan.order + 1) ** 2, "mode": yplan.mode,
                    "to_render": len(yplan.to_render),
                    "reused_from_the_day": len(yplan.images) - len(yplan.to_render),
                    "pilot_error": yplan.pilot["chosen"]["error"],
                    "pilot_renders": yplan.pilot["renders"],
                    "residual_max": (yplan.residual or {}).get("max"),
                    "estimate_wall_seconds": yplan.estimate["wall_seconds"],
                    "plan_seconds": round(time.perf_counter() - start, 2)}
            except PovskyError as exc:
                year_rows[str(tol)] = {"frames": len(year), "met": False,
                                       "message": str(exc)[:300]}

        cloudy = Request.from_timeline(build_timeline(args.date, step_minutes=args.step,
                                                      cloudiness=0.0, **PLACE))
        oopts = options(root / "overcast", size, q)
        overcast = planned_bake(interior, oopts, cloudy)
        overcast.pop("plan")
        ob = load_bake(overcast["directory"])
        az, el = math_to_compass(cloudy.suns[n // 2])
        path, _ = render_light(interior, oopts, direct_sky_light(
            oopts, "overcast", (float(az), float(el)), 0.0))
        w = ob.weights(cloudy.suns[n // 2: n // 2 + 1], 0.0)
        comp = (w @ ob.load_basis()).reshape(ob.height, ob.width, 3)
        overcast["error_noon"] = compare(comp, read_exr(path))["rel_rms"]

    for row in (*planned.values(), paper, order4, overcast):
        row.pop("directory", None)
        row.pop("plan", None)
    report = {
        "benchmark": "plan", "machine": machine(), "size": args.size, "quality": q,
        "date": args.date, "place": PLACE, "frames": n,
        "eval_frames": [request.frame_label(int(i)) for i in eval_idx],
        "exact_reference_seconds": round(ref_seconds, 2),
        "day": {"planned": planned, "paper_full": paper, "order4_full": order4,
                "full_order": args.full_order},
        "scenes": scenes, "year": year_rows, "overcast_only": overcast,
        "total_seconds": round(time.perf_counter() - t0, 1),
    }
    print(json.dumps(report, indent=2, default=str))

    w_, h_ = size
    print(f"\n{machine()}\ninterior {w_}x{h_} {q}, {args.date} at Philadelphia, {n} frames; "
          f"error = relative RMS against the exact clear sky at {len(eval_idx)} frames")
    print(f"{'basis':40s} {'images':>6} {'wall s':>7} {'err mean':>9} {'err max':>8}")
    rows = [(f"plan --tolerance {tol}: order {r['order']} {r['fit']}", r)
            for tol, r in planned.items()]
    rows += [("paper: order 2 angle, 9 dirs + overcast", paper),
             (f"full order {args.full_order} {order4['fit']}, "
              f"{(args.full_order + 1) ** 2} + overcast", order4)]
    for label, row in rows:
        print(f"{label:40s} {row['images']:>6} {row['wall_seconds']:>7.1f} "
              f"{row['error']['mean']:>9.4f} {row['error']['max']:>8.4f}")
    for tol, r in planned.items():
        print(f"  plan {tol}: wall {r['wall_seconds']:.1f} s = probe+pilot {r['plan_seconds']:.1f}"
              f" s ({r['pilot_renders']} renders at 1/8 size) + bake {r['bake_seconds']:.1f} s "
              f"(estimated {r['estimate_wall_seconds']:.1f} s); pilot predicted "
              f"{r['pilot_error']:.4f}, full size at the pilot's suns "
              f"{r['error_at_pilot_suns']['max']:.4f}")
    print("\npilot: order / images needed per tolerance")
    for name, data in scenes.items():
        cells = []
        for tol, row in data["tolerances"].items():
            cells.append(f"{tol}: " + (f"order {row['order']} {row['fit']} "
                                       f"({row['sky_images']} sky)" if row["met"]
                                       else "not met"))
        print(f"  {name:28s} " + "; ".join(cells))
    for tol, yr in year_rows.items():
        if yr.get("order") is not None:
            print(f"year ({yr['frames']} hourly suns) at {tol}: order {yr['order']} {yr['fit']}:"
                  f" {yr['sky_images']} sky images of {yr['complete']} ({yr['mode']}), "
                  f"{yr['reused_from_the_day']} reused from the day")
        else:
            print(f"year at {tol}: {yr.get('message')}")
    print(f"overcast only: {overcast['images']} image, {overcast['wall_seconds']:.1f} s "
          f"(paper basis {paper['images']} images, {paper['wall_seconds']:.1f} s), error "
          f"{overcast['error_noon']:.2g}")
    print(f"total {report['total_seconds']:.0f} s")


if __name__ == "__main__":
    main()
