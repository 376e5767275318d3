"""Baking a plan: the one bake pipeline, for a request's plan and for the complete basis.

:func:`execute_plan` renders the plan's missing images (keyed, incremental,
:func:`povsky.bake.baker.ensure_images`), the escape pass (the exact seen sky) when the plan
has sky images, the constant layer (fog, media glow) when the scene has one, and the sun pass
when the plan has one, then writes the manifest (:mod:`povsky.bake.manifest`) once everything
is there.  :func:`bake` is the paper's complete basis, planned like any other request
(:func:`povsky.bake.plan.make_plan` without a request) and executed the same way.
"""

from __future__ import annotations

from pathlib import Path

from povsky.bake import manifest
from povsky.bake.baker import (
    RADIOSITY_FRAMES_PER_PROCESS,
    BakeResult,
    add_timings,
    ensure_images,
    manifest_data,
)
from povsky.bake.constant import bake_constant
from povsky.bake.context import BakeOptions, acquire_lock
from povsky.bake.escape import bake_escape
from povsky.bake.plan import Plan, make_plan
from povsky.bake.request import Request
from povsky.bake.sun import bake_sun
from povsky.pov.runner import JobRunner

__all__ = ["bake", "execute_plan", "plan_and_bake"]


def _probe_timings(plan: Plan) -> dict:
    """The complete basis counts its sky-visibility probe as rendered or reused (as the
    bake's summary always has); a request's plan reports it in the plan."""
    probe = plan.visibility
    if plan.mode != "full" or not probe or "rendered" not in probe:
        return {}
    return {"rendered": int(probe["rendered"]), "reused": int(not probe["rendered"]),
            "render_seconds": [probe["seconds"]] if probe["rendered"] else [],
            "wall_seconds": 0.0}


def execute_plan(plan: Plan, runner: JobRunner | None = None) -> BakeResult:
    """Render the plan's missing images and write the manifest (atomically, when complete)."""
    ctx = plan.ctx
    lock = acquire_lock(ctx.directory)
    try:
        records, timings = ensure_images(ctx, [im.light for im in plan.images], runner,
                                         frames_per_process=RADIOSITY_FRAMES_PER_PROCESS)
        if probe := _probe_timings(plan):
            timings = add_timings(timings, probe)
        extra = {"plan": plan.manifest_section()}
        if any(im.kind == "sky" for im in plan.images):
            extra["escape"], esc_timings = bake_escape(ctx, runner)
            timings = add_timings(timings, esc_timings)
        constant, constant_timings = bake_constant(ctx, runner)
        if constant is not None:
            extra["constant"] = constant
            timings = add_timings(timings, constant_timings)
        if plan.sun is not None:
            section, sun_timings = bake_sun(ctx, plan.sun, manifest.section(ctx.directory, "sun"),
                                            runner)
            extra["sun"] = section
            timings = add_timings(timings, sun_timings) | {"sun": sun_timings}
        data = manifest_data(ctx, records, sky=plan.sky, extra=extra)
        manifest.write(ctx.directory, data)
    finally:
        lock.release()
    return BakeResult(ctx.directory, data, timings)


def plan_and_bake(scene: Path, options: BakeOptions, request: Request | None = None,
                  runner: JobRunner | None = None, **plan_options) -> tuple[Plan, BakeResult]:
    """:func:`make_plan` then :func:`execute_plan` (what ``povsky bake``/``animate`` run)."""
    plan = make_plan(scene, options, request, runner=runner, **plan_options)
    return plan, execute_plan(plan, runner)


def bake(scene: Path, options: BakeOptions, runner: JobRunner | None = None) -> BakeResult:
    """The paper's complete basis (``povsky bake`` without a request): every missing basis
    image, the escape pass and the constant layer, after a tiny sky-visibility probe (a scene
    the sky cannot reach stops before the full-size renders)."""
    return plan_and_bake(scene, options, None, runner)[1]
