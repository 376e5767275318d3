"""``povsky bake`` without a request: the paper's complete basis, the escape pass and the
constant layer (fog, media)."""

from __future__ import annotations

from pathlib import Path

from povsky import atomic
from povsky.bake.baker import (
    RADIOSITY_FRAMES_PER_PROCESS,
    BakeResult,
    add_timings,
    ensure_images,
    manifest_data,
)
from povsky.bake.constant import bake_constant
from povsky.bake.context import MANIFEST, BakeOptions, acquire_lock, basis_lights, prepare
from povsky.bake.escape import bake_escape
from povsky.bake.estimate import check_memory
from povsky.bake.pilot import PILOT_SCALE, pilot_context, probe_visibility
from povsky.bake.plan import pilot_runner
from povsky.pov.runner import JobRunner

__all__ = ["bake"]


def bake(scene: Path, options: BakeOptions, runner: JobRunner | None = None) -> BakeResult:
    """``povsky bake``: render every missing basis image and write the manifest."""
    ctx = prepare(scene, options)
    lights = basis_lights(ctx)
    check_memory(options.size, len(lights) + int(ctx.has_constant))  # before any render
    lock = acquire_lock(ctx.directory)
    try:
        # a tiny probe first: a scene the sky cannot reach stops before the full-size renders
        probe = probe_visibility(pilot_context(ctx, PILOT_SCALE),
                                 runner or pilot_runner(options))
        records, timings = ensure_images(ctx, lights, runner,
                                         frames_per_process=RADIOSITY_FRAMES_PER_PROCESS)
        timings = add_timings(timings, {  # the probe counts as rendered or reused too
            "rendered": int(probe["rendered"]), "reused": int(not probe["rendered"]),
            "render_seconds": [probe["seconds"]] if probe["rendered"] else [],
            "wall_seconds": 0.0})
        section, esc_timings = bake_escape(ctx, runner)
        timings = add_timings(timings, esc_timings)
        extra = {"escape": section}
        constant, constant_timings = bake_constant(ctx, runner)
        if constant is not None:
            extra["constant"] = constant
            timings = add_timings(timings, constant_timings)
        manifest = manifest_data(ctx, records, extra=extra)
        atomic.write_json(ctx.directory / MANIFEST, manifest)
    finally:
        lock.release()
    return BakeResult(ctx.directory, manifest, timings)
