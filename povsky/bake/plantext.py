"""``povsky plan``'s text: images and reasons, what is left out, residual, cost, pilots."""

from __future__ import annotations

from typing import TYPE_CHECKING

from povsky.pov.groundcheck import find_ground

if TYPE_CHECKING:
    from povsky.bake.plan import Plan

__all__ = ["format_plan"]


def _fmt_seconds(s: float) -> str:
    return f"{s:.1f} s" if s < 120 else f"{s / 60:.1f} min"


def format_plan(plan: Plan) -> str:
    """The plan as text: images and reasons, what is left out, residual, cost, pilot."""
    lines = []
    req = plan.request
    head = f"plan for {plan.scene}"
    if req is not None and req.description:
        head += f": {req.description}"
    lines.append(head)
    sky = plan.sky_description()
    w, h = plan.ctx.options.size
    lines.append(f"  bake {plan.ctx.directory} at {w}x{h} {plan.ctx.options.quality.name}; "
                 f"sky {sky['model']} order {sky['order']} fit {sky['fit']}, directions "
                 f"{sky['directions']}, steering {sky['steering']}")
    lines.append(f"  ground: {find_ground(plan.ctx.analysis).line()}")
    est = plan.estimate
    lines.append(f"images ({len(plan.images)}: {est['to_render']} to render, {est['reused']} "
                 "already rendered):")
    for im in plan.images:
        d = im.to_dict(req)
        where = (f"az {d['azimuth']:6.1f} el {d['elevation']:5.1f}" if im.kind == "sky"
                 else " " * 19)
        state = "reuse " if im.cached else "render"
        lines.append(f"  {im.kind:8s} {where}  {state}  {im.reason}")
    if any(im.kind == "sky" for im in plan.images):
        lines.append("escape pass: 2 radiosity-off renders (one povray process) of where camera "
                     "rays reach the sky, so every frame shows the exact sky there")
    if plan.ctx.has_constant:
        lines.append("constant layer: 1 radiosity render of the fog's and emitting media's glow "
                     "(every light off), added once to every frame")
    if plan.sun is not None:
        sp = plan.sun
        how = (f"{sp.key_spacing:g} deg of sun path apart" if sp.pilot is None else
               f"chosen by the sun pilot for --sun-tolerance {sp.pilot['tolerance']:g}")
        lines.append(f"sun (gensky beam, exact per frame): {sp.n_direct} direct-sun frames "
                     f"(radiosity off, many per povray process) and {len(sp.key_suns)} key "
                     f"suns of its bounced light, {how} (each: one radiosity render + one "
                     "without)")
        if sp.pilot is not None:
            p = sp.pilot
            pw, ph = p["size"]
            lines.append(f"  sun pilot at {pw}x{ph} {p['quality']}: {p['candidates']} suns "
                         f"{p['candidate_spacing_deg']:g} deg apart, bounced light up to "
                         f"{p['bounced_share_max']:.3g} of a frame, interpolation error "
                         f"{p['error_max']:.3g}; {p['dark_check']['dark']} of "
                         f"{p['dark_check']['frames']} beams unseen; {p['renders']} renders "
                         f"({p['rendered']} new), {p['wall_seconds']:.1f} s wall")
    if plan.left_out:
        lines.append("left out:")
        for item in plan.left_out:
            n = item.get("images")
            count = f"{n} " if n else ""
            lines.append(f"  {count}{item['what']}: {item['reason']}")
    if plan.residual:
        r = plan.residual
        lines.append(f"residual: max {r['max']:.2g} <= {r['tolerance']:g} over "
                     f"{r['frames']} frames ({r['metric']})")
    full = plan.full_basis
    lines.append(f"estimate: {est['to_render']} images x {est['seconds_per_image']:.2f} s "
                 f"({est['source']}) = {_fmt_seconds(est['wall_seconds'])} wall on "
                 f"{est['jobs']} jobs; the complete basis: {full['images']} images, "
                 f"{full['to_render']} to render, {_fmt_seconds(full['wall_seconds'])}")
    if "sun" in est:
        se = est["sun"]
        lines.append(f"  sun: {se['keys']} keys to render (radiosity on + off) and "
                     f"{se['direct_frames']} direct-sun frames x "
                     f"{se['seconds_per_direct_frame']:.2f} s ({se['direct_source']}) = "
                     f"{_fmt_seconds(se['wall_seconds'])} wall more")
    if "memory" in est:
        from povsky.bake.estimate import memory_text

        lines.append(memory_text(est["memory"]))
    if plan.pilot:
        p = plan.pilot
        pw, ph = p["size"]
        lines.append(f"pilot at {pw}x{ph} {p['quality']}: error against the exact sky "
                     f"(worst of {len(p['references'])} suns), --tolerance {p['tolerance']:g}")
        for row in p["orders"]:
            mark = " <- chosen" if row is p["chosen"] or row == p["chosen"] else ""
            lines.append(f"  order {row['order']} {row['fit']:11s} {row['images']:3d} images  "
                         f"error {row['error']:.4f}{mark}")
        lines.append(f"  pilot cost: {p['renders']} renders ({p['rendered']} new), "
                     f"{p['render_seconds']:.1f} s CPU, {p['wall_seconds']:.1f} s wall")
    if plan.visibility:
        v = plan.visibility
        lines.append(f"sky visibility: {v['relative']:.3g} ({v['probe']})")
    for note in plan.notes:
        lines.append(f"note: {note}")
    return "\n".join(lines)
