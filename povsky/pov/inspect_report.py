"""``povsky inspect``: what the analysis found and exactly what ``bake`` will change.

The changes come from :func:`povsky.pov.rewrite.plan`, the same plan ``rewrite`` carries out,
so the report cannot drift from what the bake does.  The scene's own sun and what
``--scene-sun`` does with it come from :func:`povsky.pov.scenesun.find_scene_suns`, as in
the bake; the sky domes bake removes, and what still hides the sky, from
:func:`povsky.pov.domes.find_domes` (``--keep-dome``).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from povsky.daylight.frames import SceneFrame, math_to_compass
from povsky.errors import PovskyError
from povsky.pov.analysis import SceneAnalysis
from povsky.pov.domes import DomeSearch, check_sky_reachable, find_domes
from povsky.pov.filewrites import refusal, verdict
from povsky.pov.groundcheck import find_ground
from povsky.pov.rewrite import Lights, plan
from povsky.pov.scenesun import (
    FAR_FACTOR,
    LightFinding,
    SunSearch,
    check_mode,
    find_scene_suns,
)

__all__ = ["format_inspection", "inspection_json"]


def _fmt_vec(v: tuple[float, float, float]) -> str:
    names = {(1.0, 0.0, 0.0): "+x", (0.0, 1.0, 0.0): "+y", (0.0, 0.0, 1.0): "+z",
             (-1.0, 0.0, 0.0): "-x", (0.0, -1.0, 0.0): "-y", (0.0, 0.0, -1.0): "-z"}
    key = tuple(round(c, 9) + 0.0 for c in v)
    text = "<" + ", ".join(f"{c:g}" for c in v) + ">"
    return f"{names[key]} {text}" if key in names else text


def _lamps_text(analysis: SceneAnalysis, lights: Lights) -> str:
    if not analysis.has_lamps:
        return "none (no light_source, no emission): no lamps render"
    reasons = "; ".join(analysis.lamp_reasons[:6])
    more = len(analysis.lamp_reasons) - 6
    if more > 0:
        reasons += f"; and {more} more"
    if lights == "keep":
        return f"yes, rendered as their own layer (POVSKY_LAMPS = 1): {reasons}"
    return f"dropped (--lights drop): {reasons}"


def _order(analysis: SceneAnalysis, file: Path, line: int) -> tuple[int, int]:
    files = list(analysis.files)
    key = file.resolve()
    return (files.index(key) if key in files else len(files), line)


def _loc(analysis: SceneAnalysis, file: Path, line: int) -> str:
    return f"{analysis.rel(file)}:{line}"


def _compass(analysis: SceneAnalysis, sun: LightFinding) -> tuple[float, float] | None:
    """(azimuth, elevation) of a sun's direction with the scene's up axis and default north."""
    if sun.direction is None:
        return None
    frame = SceneFrame.make(np.asarray(analysis.up), None, analysis.handedness)
    az, el = math_to_compass(frame.to_math(np.asarray(sun.direction)))
    return float(az), float(el)


def _sun_lines(analysis: SceneAnalysis, suns: SunSearch, mode: str) -> list[str]:
    out = [f"Scene's sun (--scene-sun {mode}):"]
    sun = suns.sun
    if sun is None:
        far = FAR_FACTOR * suns.scale
        out.append(f"  none: no light_source is parallel or farther than {far:.4g} from the "
                   f"origin ({FAR_FACTOR:g} R; R = {suns.scale:.4g}, {suns.scale_source})")
    else:
        compass = _compass(analysis, sun)
        where = ("" if compass is None else
                 f" (azimuth {compass[0]:.1f}°, elevation {compass[1]:.1f}° with the default "
                 "north)")
        out.append(f"  {sun.where:<28} {sun.describe()}{where}")
        out.append(f"  {suns.action(mode)}")
        out.extend(f"  note: {n}" for n in sun.notes)
    others = [f for f in suns.lights if f is not sun]
    for f in others:
        out.append(f"  {f.where:<28} {f.status}: {f.reason}")
    if suns.probe is not None:
        cached = ", cached" if suns.probe.get("cached") else ""
        out.append(f"  (positions evaluated by a POV-Ray parse-only probe: "
                   f"{suns.probe.get('seconds', 0):.2f} s{cached})")
    return out


def _sky_stop(analysis: SceneAnalysis, domes: DomeSearch) -> str | None:
    """Why bake would stop because the sky stays hidden (None: it would not)."""
    try:
        check_sky_reachable(analysis, domes)
    except PovskyError as exc:
        return str(exc)
    return None


def _dome_lines(analysis: SceneAnalysis, domes: DomeSearch) -> list[str]:
    out = ["Sky domes (removed from every render, povsky's sky takes their place; "
           "--keep-dome FILE:LINE keeps one):"]
    if not domes.items:
        out.append(f"  none (the camera: {domes.camera})")
    for d in domes.items:
        out.append(f"  {d.where:<28} {d.describe()}")
    return out


def format_inspection(analysis: SceneAnalysis, lights: Lights, suns: SunSearch | None = None,
                      scene_sun: str = "replace", keep_dome: Sequence[str] = (),
                      domes: DomeSearch | None = None) -> str:
    """A human-readable report: files, up axis, findings (file:line), the scene's sun, the
    sky domes, changes, warnings.  ``suns``/``domes``: the scene-sun and dome searches (run
    here when not given; ``keep_dome``: the ``--keep-dome`` values)."""
    mode = check_mode(scene_sun)
    suns = suns if suns is not None else find_scene_suns(analysis)
    domes = domes if domes is not None else find_domes(analysis, keep_dome)
    p = plan(domes.for_bake(analysis), lights, removed=suns.removed(mode), cuts=domes.cuts())
    out: list[str] = [f"povsky inspect: {analysis.main}", ""]
    out.append(f"Files followed ({len(analysis.files)}):")
    for path, digest in analysis.files.items():
        out.append(f"  {analysis.rel(path)}  sha256 {digest[:12]}")
    std = sorted({str(i.resolved) for i in analysis.includes if i.status == "standard"})
    if std:
        out.append("Standard includes, used as they are: " + ", ".join(Path(s).name for s in std))
    out.append("")
    out.append(f"Up axis: {_fmt_vec(analysis.up)}, {analysis.up_source}")
    out.append(f"Camera: {analysis.handedness_source}")
    out.append(f"Ground: {find_ground(analysis).line()}")
    version = f"{analysis.version:g}" if analysis.version is not None else "none (3.62 mode)"
    legacy = " (legacy ambient)" if analysis.legacy_ambient else ""
    out.append(f"#version: {version}{legacy}")
    gamma = f"{analysis.assumed_gamma:g}" if analysis.assumed_gamma is not None else "not set"
    out.append(f"assumed_gamma: {gamma}")
    bake_view = suns.for_bake(domes.for_bake(analysis), mode)
    lamps = _lamps_text(bake_view, lights)
    if suns.removed(mode) and not bake_view.has_lamps:
        lamps = "none besides the scene's sun (removed, see below): no lamps render"
    out.append(f"Lamps: {lamps}")
    out.append("")
    out.extend(_sun_lines(analysis, suns, mode))
    out.append("")
    out.extend(_dome_lines(analysis, domes))
    out.append("")
    out.extend(_write_lines(analysis))
    out.append("")
    out.append("Found:")
    findings = sorted(analysis.findings, key=lambda f: _order(analysis, f.file, f.line))
    if not findings:
        out.append("  nothing povsky cares about")
    for f in findings:
        out.append(f"  {_loc(analysis, f.file, f.line):<28} {f.kind:<15} {f.text}")
    out.append("")
    out.append(f"Bake will change (lights={lights}; copies only, your files are not touched):")
    counts = Counter(c.kind for c in p.changes)
    for c in sorted(p.changes, key=lambda c: _order(analysis, c.file, c.line)):
        if c.kind == "emission" and counts["emission"] > 8:
            continue
        out.append(f"  {_loc(analysis, c.file, c.line):<28} {c.text}")
    if counts["emission"] > 8:
        out.append(f"  {counts['emission']} finish/media blocks: emission 0 "
                   + ("in the sky renders" if lights == "keep" else "always"))
    out.append("  povsky then adds its own sky_sphere, background { rgb 0 } and radiosity.")
    out.append("")
    stop = _sky_stop(analysis, domes)
    refused = refusal(analysis)
    warnings = [*analysis.warnings, *suns.warnings, *domes.warnings(),
                *([f"bake will stop: {stop}"] if stop else []),
                *([f"bake will refuse the scene: {refused}"] if refused else [])]
    if warnings:
        out.append("Warnings:")
        out.extend(f"  - {w}" for w in warnings)
    else:
        out.append("Warnings: none")
    return "\n".join(out) + "\n"


def _write_lines(analysis: SceneAnalysis) -> list[str]:
    """``Files the scene writes:`` each #fopen write/append and save_file, with its verdict."""
    if not analysis.writes:
        return ["Files the scene writes: none"]
    out = [f"Files the scene writes ({len(analysis.writes)}; povray runs it from the bake's "
           "sdl/ folder, many times):"]
    for w in sorted(analysis.writes, key=lambda w: _order(analysis, w.file, w.line)):
        out.append(f"  {_loc(analysis, w.file, w.line):<28} {w.statement}: {verdict(w)[1]}")
    return out


def inspection_json(analysis: SceneAnalysis, lights: Lights, suns: SunSearch | None = None,
                    scene_sun: str = "replace", keep_dome: Sequence[str] = (),
                    domes: DomeSearch | None = None) -> dict:
    """The same report as plain JSON-ready data."""
    mode = check_mode(scene_sun)
    suns = suns if suns is not None else find_scene_suns(analysis)
    domes = domes if domes is not None else find_domes(analysis, keep_dome)
    p = plan(domes.for_bake(analysis), lights, removed=suns.removed(mode), cuts=domes.cuts())
    bake_view = suns.for_bake(domes.for_bake(analysis), mode)
    scene_sun_data = suns.to_dict(mode)
    if suns.sun is not None:
        compass = _compass(analysis, suns.sun)
        scene_sun_data["compass"] = (None if compass is None else
                                     {"azimuth": compass[0], "elevation": compass[1],
                                      "north": "default"})
    return {
        "scene": str(analysis.main),
        "lights": lights,
        "files": {analysis.rel(path): digest for path, digest in analysis.files.items()},
        "includes": [
            {"from": _loc(analysis, i.file, i.line), "name": i.name, "status": i.status,
             "resolved": str(i.resolved) if i.resolved else None}
            for i in analysis.includes
        ],
        "up": list(analysis.up),
        "up_source": analysis.up_source,
        "handedness": analysis.handedness,
        "handedness_source": analysis.handedness_source,
        "ground": find_ground(analysis).to_dict(),
        "version": analysis.version,
        "legacy_ambient": analysis.legacy_ambient,
        "assumed_gamma": analysis.assumed_gamma,
        "has_lamps": bake_view.has_lamps,
        "lamp_reasons": list(bake_view.lamp_reasons),
        "scene_sun": scene_sun_data,
        "sky_domes": [d.to_dict(analysis) for d in domes.items],
        "sky_domes_camera": domes.camera,
        "sky_hidden": _sky_stop(analysis, domes),
        "findings": [
            {"kind": f.kind, "file": analysis.rel(f.file), "line": f.line, "text": f.text}
            for f in analysis.findings
        ],
        "changes": [
            {"kind": c.kind, "file": analysis.rel(c.file), "line": c.line, "text": c.text}
            for c in p.changes
        ],
        "writes": [
            {"file": analysis.rel(w.file), "line": w.line, "mode": w.mode, "name": w.name,
             "conditional": w.conditional, "allowed": verdict(w)[0], "verdict": verdict(w)[1]}
            for w in analysis.writes
        ],
        "warnings": [*analysis.warnings, *suns.warnings, *domes.warnings()],
    }
