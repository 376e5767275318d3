"""Any sky from one bake: CIE general skies and a week of a TMY3 file against direct renders.

For each bundled scene (``--scenes``) povsky plans and bakes, from scratch in its own bake
directory, one request of

* a week (``--days`` from ``--date``) of pvlib's TMY3 file ``723170TYA.CSV`` (Greensboro NC),
  a frame every ``--step`` minutes with the sun up: each frame's Perez all-weather sky
  (absolute, DHI x diffuse efficacy) and the beam of its DNI x direct efficacy
  (:mod:`povsky.compose.weathersky`);
* frames of the CIE general skies ``--cie`` at two of the week's suns (sky only),

(the plan adds what the frames' skies need, :mod:`povsky.bake.skyplan`; the sun pass with
bounced-light keys every ``--spacing`` degrees), composes every frame (``--colour``, default in
colour: Preetham times each frame's colour share, the sun's colour; the sky weights by
:mod:`povsky.sky.anysky`, the exact sky where the camera sees it, the file's beam), and for
``--check`` evenly spread week frames and every CIE frame compares the composite with a direct
render of the exact sky the compose claims (Perez or CIE, in CIE form with its absolute scale,
in the same colour: :func:`povsky.bake.direct.direct_frame_light`) and the sun:
relative RMS, with and without the exact seen sky, and the fit's illuminance error.  It
reports the images the plan rendered, the bake's and the composite's seconds, the direct
renders' seconds per frame (what rendering every frame would cost), prints JSON then a table.
``--video``: also writes the week as an MP4 (coloured: Preetham weighted by clearness) from
the first scene's bake.  ``--quick``: the outdoor scene at 32x24 draft, one day, two CIE
types, two checked frames (a smoke run: the suite runs it).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
import quick  # noqa: E402  (bench/quick.py: the shared --quick option)

sys.path.insert(0, str(REPO))

import pvlib  # noqa: E402

from povsky.bake.bakedir import load_bake  # noqa: E402
from povsky.bake.baker import ensure_images  # noqa: E402
from povsky.bake.context import BakeOptions, parse_size, prepare  # noqa: E402
from povsky.bake.direct import direct_frame_light  # noqa: E402
from povsky.bake.execute import execute_plan  # noqa: E402
from povsky.bake.plan import make_plan  # noqa: E402
from povsky.bake.request import Request  # noqa: E402
from povsky.compose.compositor import channel_matmul  # noqa: E402
from povsky.compose.exactsky import ExactSkyLayer  # noqa: E402
from povsky.compose.outputs import SunLayer  # noqa: E402
from povsky.compose.outputs import animate as compose_animate  # noqa: E402
from povsky.compose.weathersky import join_days, join_frame_skies, weather_day  # noqa: E402
from povsky.daylight.weather import read_weather  # noqa: E402
from povsky.images import read_exr  # noqa: E402
from povsky.pov.quality import get_quality  # noqa: E402
from povsky.sky.anysky import FrameSkies  # noqa: E402
from povsky.sky.models import parse_sky_model  # noqa: E402
from povsky.sky.scales import sky_scales  # noqa: E402

TMY3 = Path(pvlib.__file__).parent / "data" / "723170TYA.CSV"
QUICK = {"scenes": "outdoor", "size": "32x24", "quality": "draft", "days": 1, "cie": "3,15",
         "check": 2, "video": False, "spacing": 45.0, "step": 120.0}


def _rel(a, b) -> float:
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def _request(weather, date: str, days: int, step: float, cie: list[int]):
    """(the week's timeline, the request of the week + the CIE frames, the CIE frames' rows,
    their names)."""
    start = np.datetime64(date)
    week = join_days([weather_day(weather, str(start + d), None, None, step)
                      for d in range(days)])
    n = len(week)
    lit = np.nonzero(week.skies.scales[:, 0] > 0)[0]
    at = lit[[len(lit) // 4, len(lit) // 2]] if len(lit) > 1 else lit[:1]
    suns, names, parts = [], [], [week.skies]
    for t in cie:
        sky = parse_sky_model(f"cie:{t}")
        s = week.suns[at]
        c, o = sky_scales(sky, s, 1.0)
        parts.append(FrameSkies((sky,), np.zeros(len(at), dtype=int), np.stack([c, o], 1)))
        suns.append(s)
        names += [f"CIE {t} at {week.times[i]:%m-%d %H:%M}" for i in at]
    all_suns = np.vstack([week.suns, *suns])
    b = np.concatenate([week.b, np.zeros(len(names))])  # CIE frames: sky only, no sun pass
    req = Request(all_suns, b, None, f"{days} days of {TMY3.name} + CIE {cie}",
                  join_frame_skies(parts))
    return week, req, np.arange(n, n + len(names)), names, np.concatenate(
        [week.beam, np.zeros(len(names))])


def _scene(name: str, args, weather) -> dict:
    scene = REPO / "scenes" / f"{name}.pov"
    out = Path(tempfile.mkdtemp(prefix=f"anysky-{name}-"))
    options = BakeOptions(size=parse_size(args.size), quality=get_quality(args.quality),
                          out=out / "bake", quiet=True, jobs=args.jobs, order=args.order)
    cie = [int(v) for v in args.cie.split(",") if v.strip()]
    week, req, cie_rows, cie_names, beam = _request(weather, args.date, args.days, args.step,
                                                    cie)
    t0 = time.perf_counter()
    plan = make_plan(scene, options, req, sun=True, sun_key_spacing=args.spacing)
    t_plan = time.perf_counter() - t0
    result = execute_plan(plan)
    t_bake = time.perf_counter() - t0
    bake = load_bake(result.directory)

    t1 = time.perf_counter()
    skies, suns, b = req.skies, req.suns, req.b
    colour = args.colour
    w, errors = bake.frame_sky_weights(suns, b, skies, colour=colour != "none")
    layer = SunLayer(bake, suns, b, colour, beam)
    basis, wj = layer.join(bake.load_basis(), w)
    if colour == "none":
        frames = wj.astype(np.float32) @ basis
    else:  # each channel its own weights (exact by linearity, no extra renders)
        frames = np.empty((len(req), basis.shape[1]), dtype=np.float32)
        channel_matmul(wj.astype(np.float32), np.ascontiguousarray(basis, np.float32), frames)
    sky_layer = ExactSkyLayer.make(bake, suns, b, True, skies=skies, weights=w)
    for i in range(len(req)):
        if (d := layer.direct(i)) is not None:
            frames[i] += d
    t_compose = time.perf_counter() - t1

    lit = np.nonzero(week.skies.scales[:, 0] > 0)[0]
    pick = lit[np.unique(np.linspace(0, len(lit) - 1, min(args.check, len(lit))).astype(int))]
    rows = [*pick.tolist(), *cie_rows.tolist()]
    # the exact sky and sun the compose claims for each frame (Perez or CIE, absolute scale;
    # in colour: Preetham times the frame's colour share, the sun's colour)
    lights = [direct_frame_light(skies, i, suns[i], beam=float(beam[i]), sky_colour=colour,
                                 turbidity=bake.spec.turbidity) for i in rows]
    t2 = time.perf_counter()
    records, timings = ensure_images(prepare(scene, options), lights, what="direct render")
    t_direct = time.perf_counter() - t2
    checked = []
    for i, rec in zip(rows, records, strict=True):
        exact = read_exr(result.directory / rec["file"]).reshape(-1)
        corr = sky_layer.image(i) if sky_layer is not None else None
        with_exact = frames[i] + (corr if corr is not None else 0)
        is_cie = i >= len(week)
        label = cie_names[i - len(week)] if is_cie else (
            f"Perez {week.times[i]:%m-%d %H:%M} beam {beam[i]:.1f} klux")
        share = float(skies.shares()[i]) if colour != "none" else 0.0
        checked.append({"frame": label, "kind": "cie" if is_cie else "perez",
                        "colour_share": round(share, 3),
                        "rgb_balance": [round(float(v), 4) for v in (
                            with_exact.reshape(-1, 3).sum(0) / exact.reshape(-1, 3).sum(0))],
                        "rel_rms": round(_rel(with_exact, exact), 5),
                        "rel_rms_no_exact_sky": round(_rel(frames[i], exact), 5),
                        "fit_illuminance_error": round(float(errors["illuminance"][i]), 5),
                        "sun": bool(beam[i] > 0)})
    per_direct = t_direct / max(1, len(rows))

    def stats(kind: str) -> dict:
        v = [c["rel_rms"] for c in checked if c["kind"] == kind]
        return {"n": len(v), "mean": round(float(np.mean(v)), 5) if v else None,
                "max": round(float(np.max(v)), 5) if v else None}

    kinds = [im.kind for im in plan.images]
    out_row = {
        "scene": name, "frames": len(req), "week_frames": len(week),
        "week_frames_with_sun": int(np.count_nonzero(week.beam > 0)),
        "images": {"sky": kinds.count("sky"), "overcast": kinds.count("overcast"),
                   "sun_direct": plan.sun.n_direct if plan.sun else 0,
                   "sun_keys": len(plan.sun.key_suns) if plan.sun else 0},
        "rendered": int(result.timings["rendered"]), "plan_seconds": round(t_plan, 2),
        "bake_seconds": round(t_bake, 2), "compose_seconds": round(t_compose, 3),
        "direct_seconds_per_frame": round(per_direct, 2),
        "direct_all_frames_seconds": round(per_direct * len(week), 1),
        "frame_skies": plan.frame_skies, "perez": stats("perez"), "cie": stats("cie"),
        "checked": checked, "bake_dir": str(result.directory),
    }
    if args.video and name == args.scenes.split(",")[0]:
        t3 = time.perf_counter()
        video = compose_animate(bake, week, out / "week.mp4", fps=args.fps, exposure="day",
                                show_date=True, sky_colour="preetham")
        out_row["video"] = {"path": video["out"], "frames": video["frames"],
                            "seconds": round(time.perf_counter() - t3, 2),
                            "images_needed": len(plan.images) + (
                                plan.sun.n_direct + 2 * len(plan.sun.key_suns)
                                if plan.sun else 0)}
    return out_row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenes", default="outdoor,interior")
    parser.add_argument("--size", default="160x120")
    parser.add_argument("--quality", default="medium")
    parser.add_argument("--date", default="2026-05-01", help="first day of the week")
    parser.add_argument("--days", type=int, default=7)
    parser.add_argument("--step", type=float, default=60.0, help="minutes between frames")
    parser.add_argument("--cie", default="1,3,8,12,15", help="CIE general sky types")
    parser.add_argument("--check", type=int, default=12, help="week frames checked")
    parser.add_argument("--spacing", type=float, default=15.0,
                        help="bounced-light key spacing (deg of sun path)")
    parser.add_argument("--jobs", type=int, default=None)
    parser.add_argument("--order", type=int, default=2,
                        help="the bake's order (an interior sees the sky through a window: "
                             "the circumsolar detail needs a higher order, docs/anysky.md)")
    parser.add_argument("--colour", default="preetham", choices=("preetham", "none"),
                        help="composites and direct renders in colour (the frames' Preetham "
                             "colour times their colour share, the sun's colour) or grey")
    parser.add_argument("--fps", type=float, default=12.0)
    parser.add_argument("--video", action=argparse.BooleanOptionalAction, default=True)
    parser.add_argument("--json", type=Path, default=None, help="also write the JSON here")
    args = quick.parse_args(parser, QUICK)
    weather = read_weather(TMY3)
    t0 = time.perf_counter()
    rows = [_scene(s.strip(), args, weather) for s in args.scenes.split(",") if s.strip()]
    result = {"machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                          "python": platform.python_version()},
              "settings": {k: v for k, v in vars(args).items() if k != "json"} | {
                  "json": None, "weather": TMY3.name},
              "scenes": rows, "seconds": round(time.perf_counter() - t0, 1)}
    text = json.dumps(result, indent=1, default=str)
    print(text)
    if args.json is not None:
        args.json.write_text(text + "\n")
    print("\nscene     frames images(sky+ov, sun direct+keys) rendered  bake s  compose s  "
          "perez mean/max       cie mean/max         direct s/frame", file=sys.stderr)
    for r in rows:
        im = r["images"]
        print(f"{r['scene']:9s} {r['frames']:6d} {im['sky']}+{im['overcast']}, "
              f"{im['sun_direct']}+{im['sun_keys']}x2{'':14s} {r['rendered']:8d} "
              f"{r['bake_seconds']:7.1f} {r['compose_seconds']:9.2f}  "
              f"{r['perez']['mean']}/{r['perez']['max']}  {r['cie']['mean']}/{r['cie']['max']}"
              f"  {r['direct_seconds_per_frame']:.2f}", file=sys.stderr)


if __name__ == "__main__":
    main()
