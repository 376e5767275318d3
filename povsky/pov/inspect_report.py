"""``povsky inspect``: what the analysis found and exactly what ``bake`` will change.

The changes come from :func:`povsky.pov.rewrite.plan`, the same plan ``rewrite`` carries out,
so the report cannot drift from what the bake does.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from povsky.pov.analysis import SceneAnalysis
from povsky.pov.rewrite import Lights, plan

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


def format_inspection(analysis: SceneAnalysis, lights: Lights) -> str:
    """A human-readable report: files, up axis, findings (file:line), changes, warnings."""
    p = plan(analysis, lights)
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
    version = f"{analysis.version:g}" if analysis.version is not None else "none (3.62 mode)"
    legacy = " (legacy ambient)" if analysis.legacy_ambient else ""
    out.append(f"#version: {version}{legacy}")
    gamma = f"{analysis.assumed_gamma:g}" if analysis.assumed_gamma is not None else "not set"
    out.append(f"assumed_gamma: {gamma}")
    out.append(f"Lamps: {_lamps_text(analysis, lights)}")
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
    if analysis.warnings:
        out.append("Warnings:")
        out.extend(f"  - {w}" for w in analysis.warnings)
    else:
        out.append("Warnings: none")
    return "\n".join(out) + "\n"


def inspection_json(analysis: SceneAnalysis, lights: Lights) -> dict:
    """The same report as plain JSON-ready data."""
    p = plan(analysis, lights)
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
        "version": analysis.version,
        "legacy_ambient": analysis.legacy_ambient,
        "assumed_gamma": analysis.assumed_gamma,
        "has_lamps": analysis.has_lamps,
        "lamp_reasons": list(analysis.lamp_reasons),
        "findings": [
            {"kind": f.kind, "file": analysis.rel(f.file), "line": f.line, "text": f.text}
            for f in analysis.findings
        ],
        "changes": [
            {"kind": c.kind, "file": analysis.rel(c.file), "line": c.line, "text": c.text}
            for c in p.changes
        ],
        "warnings": list(analysis.warnings),
    }
