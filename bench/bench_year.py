"""A long request's cost and memory: plan, weights and a video of a year hourly (4448 daylight
frames at Philadelphia in 2026) from a tiny bake of the bundled interior.

Each step runs in its own Python process (``povsky.api``) and reports its wall seconds and
peak memory (``resource.getrusage(RUSAGE_SELF).ru_maxrss`` of that process, MB; a bare
``import povsky.api`` with numpy, scipy and pvlib loaded is ~175 MB of it):

* ``plan``: the plan for the request (key suns, the sun pilot with ``--sun``; renders only
  the plan's tiny probes and pilots), its image counts and estimate;
* ``weights``: every frame's weights (with ``--sky-colour preetham`` the per-channel fit) and
  illuminances, as ``povsky weights --json``;
* ``animate``: the video from the complete-basis bake, sky only (``sun=False``; a year with
  the sun needs a direct-sun render per frame, ``povsky plan`` says how many).

``--weather FILE`` (``tmy3``: pvlib's ``723170TYA.CSV``): the year's frames take the file's
Perez skies (the place and clock the file's), so ``weights`` includes every frame's Perez
sky (:func:`povsky.sky.perez.perez_skies`) and its fit on the bake (:mod:`povsky.sky.anysky`).

``--quick``: two days at 48x36, the weights only (the suite runs it as a smoke test).
Prints the JSON result first.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from quick import parse_args  # noqa: E402

_STEP = r"""
import json, resource, sys, time
from povsky import api
what, bake, scene, out, request = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4], \
    json.loads(sys.argv[5])
colour = request.pop("sky_colour")
t = time.perf_counter()
if what == "plan":
    plan = api.plan(scene, out=bake + ".plan", size=request.pop("size"), **request).to_json()
    sun = plan["sun"] or {}
    pilot = sun.get("pilot") or {}
    info = {"frames": plan["request"]["frames"], "images": len(plan["images"]),
            "estimate": plan["estimate"], "direct_sun_frames": sun.get("direct_frames"),
            "key_suns": len(sun.get("key_suns", [])),
            "pilot_renders": pilot.get("renders"), "pilot_seconds": pilot.get("wall_seconds")}
elif what == "weights":
    request.pop("size"); request.pop("sun")
    table = api.weights(bake, sky_colour=colour, **request)
    info = {"frames": len(table["frames"])}
else:
    request.pop("size"); request.pop("sun")
    s = api.animate(bake, output=out, sun=False, sky_colour=colour, **request)
    info = {"frames": s["frames"], "timings": s["timings"]}
info.update(seconds=round(time.perf_counter() - t, 1),
            maxrss_mb=round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024))
print(json.dumps(info))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--from", dest="date_from", default="2026-01-01")
    parser.add_argument("--to", dest="date_to", default="2026-12-31")
    parser.add_argument("--step", type=float, default=60.0)
    parser.add_argument("--size", default="48x36")
    parser.add_argument("--sky-colour", dest="sky_colour", default="preetham")
    parser.add_argument("--sun", action="store_true", help="plan the sun too (its pilot)")
    parser.add_argument("--steps", default="plan,weights,animate")
    parser.add_argument("--weather", default=None,
                        help="a weather file (EPW/TMY3/TMY2; 'tmy3': pvlib's 723170TYA.CSV): "
                             "every frame's Perez sky and beam from it (docs/weather.md)")
    args = parse_args(parser, {"date_from": "2026-06-01", "date_to": "2026-06-02",
                               "steps": "weights"}, "two days, weights only")
    from povsky import api
    from povsky.resources import bundled_scene

    work = Path(tempfile.mkdtemp(prefix="povsky-year-"))
    scene = work / "interior.pov"
    scene.write_bytes(bundled_scene("interior.pov").read_bytes())
    bake_dir = work / "interior.povsky"
    api.bake(scene, size=args.size, progress=lambda event: None)  # the complete basis
    request = {"date_from": args.date_from, "date_to": args.date_to, "step": args.step,
               "size": args.size, "sun": bool(args.sun), "sky_colour": args.sky_colour}
    if args.weather:
        request["weather"] = str(_weather_file(args.weather))
    result = {"request": {k: v for k, v in request.items()}, "machine": _machine()}
    for what in args.steps.split(","):
        proc = subprocess.run([sys.executable, "-c", _STEP, what, str(bake_dir), str(scene),
                               str(work / "year.mp4"), json.dumps(request)],
                              capture_output=True, text=True, stdin=subprocess.DEVNULL)
        if proc.returncode:
            sys.exit(f"bench_year {what} failed:\n{proc.stderr[-3000:]}")
        result[what] = json.loads(proc.stdout.strip().splitlines()[-1])
    print(json.dumps(result, indent=2))


def _weather_file(name: str) -> Path:
    if name == "tmy3":
        import pvlib

        return Path(pvlib.__file__).parent / "data" / "723170TYA.CSV"
    return Path(name)


def _machine() -> str:
    import os
    import platform

    return f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs"


if __name__ == "__main__":
    main()
