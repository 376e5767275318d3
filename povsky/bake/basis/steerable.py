"""The steerable sky basis and the sun's keys as a basis (:class:`SteerableBasis`).

Its plan is :class:`povsky.bake.plan.Plan` (:func:`povsky.bake.plan.make_plan`); baking it
(:func:`execute_steerable`) renders the plan's missing images (keyed, incremental,
:func:`povsky.bake.baker.ensure_images`), the escape pass (the exact seen sky) when the plan
has sky images, the constant layer (fog, media glow) when the scene has one, and the sun pass
when the plan has one, then writes the manifest (:mod:`povsky.bake.manifest`) once everything
is there.  The directory is a store: the manifest keeps the key times baked into it, and a
planned basis keeps listing the earlier steerable images of the same options (the union), so
every request baked into the directory before still composes with nothing rendered.  It
serves any request (:meth:`SteerableBasis.why_not` is always None): any sun, day and sky.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from povsky.bake import manifest
from povsky.bake.bakedir import KIND_ORDER, holds
from povsky.bake.baker import (
    RADIOSITY_FRAMES_PER_PROCESS,
    BakeResult,
    add_timings,
    ensure_images,
    manifest_data,
)
from povsky.bake.basis.protocol import BasisPlan
from povsky.bake.constant import bake_constant
from povsky.bake.context import BakeOptions, acquire_lock, existing_record
from povsky.bake.escape import bake_escape
from povsky.bake.plan import Plan, make_plan
from povsky.bake.request import Request
from povsky.bake.sun import bake_sun, extend_sun, sun_needs
from povsky.errors import PovskyError
from povsky.pov.runner import JobRunner

__all__ = ["STEERABLE", "SteerableBasis", "execute_steerable"]


def _probe_timings(plan: Plan) -> dict:
    """The complete basis counts its sky-visibility probe as rendered or reused (as the
    bake's summary always has); a request's plan reports it in the plan."""
    probe = plan.visibility
    if plan.mode != "full" or not probe or "rendered" not in probe:
        return {}
    return {"rendered": int(probe["rendered"]), "reused": int(not probe["rendered"]),
            "render_seconds": [probe["seconds"]] if probe["rendered"] else [],
            "wall_seconds": 0.0}


def _same_options(ctx, previous: dict | None) -> bool:
    """Whether the directory's earlier steerable basis (``previous``, its manifest) was baked
    with this bake's size, quality, sky model, order, fit and polynomial: its images then stay
    in the basis (another size or sky replaces it, as a new bake)."""
    if not manifest.has_steerable(previous):
        return False
    sky, render = previous.get("sky") or {}, previous.get("render") or {}
    try:
        legendre = np.asarray(sky.get("legendre"), dtype=float)
        same_poly = legendre.shape == ctx.polynomial.legendre.shape and bool(np.allclose(
            legendre, ctx.polynomial.legendre, rtol=1e-12, atol=1e-14))
        return (same_poly and sky.get("model") == ctx.options.sky
                and sky.get("fit") == ctx.options.fit
                and int(sky.get("order")) == ctx.options.order
                and [render.get("width"), render.get("height")] == list(ctx.options.size)
                and render.get("quality") == ctx.options.quality.name)
    except (TypeError, ValueError):
        return False


def _kept_images(ctx, plan: Plan, previous: dict, records: list[dict]) -> list[dict]:
    """The earlier steerable images a planned (least-squares) bake keeps listed besides its
    own (the union: the requests baked before still compose with nothing rendered): each one
    intact (its record this key's own, the same file and hash) and not already the plan's; at
    most one overcast and one lamps image.  A complete (exact) basis keeps nothing: it serves
    every sun alone."""
    if (plan.sky or {}).get("steering") != "least-squares":
        return []
    have = {r["key"] for r in records}
    kinds = {r["kind"] for r in records}
    kept: list[dict] = []
    for e in previous.get("images", []):
        if not isinstance(e, dict) or e.get("key") in have:
            continue
        kind = e.get("kind")
        if kind not in KIND_ORDER or (kind != "sky" and kind in kinds):
            continue
        record = existing_record(ctx, str(e.get("key")))
        if record is None or record.get("file") != e.get("file") \
                or record.get("sha256") != e.get("sha256"):
            continue
        kept.append(e)
        have.add(e["key"])
        kinds.add(kind)
    return kept


def execute_steerable(plan: Plan, runner: JobRunner | None = None) -> BakeResult:
    """Render the plan's missing images and write the manifest (atomically, when complete,
    under the bake's lock): a planned basis lists the earlier steerable images of the same
    options too (:func:`_kept_images`), key times the directory holds stay, and the request
    joins the manifest's ``plan`` list (:func:`povsky.bake.manifest.merge`)."""
    ctx = plan.ctx
    lock = acquire_lock(ctx.directory)
    try:
        records, timings = ensure_images(ctx, [im.light for im in plan.images], runner,
                                         frames_per_process=RADIOSITY_FRAMES_PER_PROCESS)
        if probe := _probe_timings(plan):
            timings = add_timings(timings, probe)
        previous = manifest.read_if_valid(ctx.directory)
        same = _same_options(ctx, previous)
        kept = _kept_images(ctx, plan, previous, records) if same else []
        extra = {"plan": plan.manifest_section()}
        if any(r["kind"] == "sky" for r in records + kept):
            extra["escape"], esc_timings = bake_escape(ctx, runner)  # keyed: reused
            timings = add_timings(timings, esc_timings)
        constant, constant_timings = bake_constant(ctx, runner)
        if constant is not None:
            extra["constant"] = constant
            timings = add_timings(timings, constant_timings)
        if plan.sun is not None:
            section, sun_timings = bake_sun(ctx, plan.sun, (previous or {}).get("sun"),
                                            runner)
            extra["sun"] = section
            timings = add_timings(timings, sun_timings) | {"sun": sun_timings}
        elif same and isinstance(previous.get("sun"), dict):
            extra["sun"] = previous["sun"]  # the earlier requests' sun stays theirs
        data = manifest_data(ctx, records + kept, sky=plan.sky, extra=extra)
        if any(r["kind"] == "overcast" for r in kept):
            data["sky"]["overcast"] = "image"
        data = manifest.merge(previous, data, "steerable",
                              keep_steerable=same or not manifest.has_steerable(previous))
        manifest.write(ctx.directory, data)
    finally:
        lock.release()
    return BakeResult(ctx.directory, data, timings)



class SteerableBasis:
    """The steerable sky basis and sun keys as a :class:`povsky.bake.basis.protocol.Basis`."""

    name = "steerable"

    def why_not(self, request: Request | None, options: BakeOptions, *, sun: bool,
                full: bool, tolerance: float | None, sun_key_spacing: float | None,
                has_constant: bool | None = None) -> str | None:
        """None: the steerable basis serves any request."""
        return None

    def plan(self, scene: Path, options: BakeOptions, request: Request | None, *, why: str,
             runner: JobRunner | None = None, sky_colour: str = "none", ahead: bool = False,
             **plan_options: Any) -> BasisPlan:
        """:func:`povsky.bake.plan.make_plan`, its notes starting with why this basis
        (``sky_colour`` and ``ahead`` are the key times'; a steerable plan needs neither)."""
        plan = make_plan(scene, options, request, runner=runner, **plan_options)
        plan.basis = self.name
        plan.notes.insert(0, f"basis: the steerable sky basis"
                             f"{' and sun keys' if plan.sun else ''}, because {why}")
        return plan

    def execute(self, plan: BasisPlan, runner: JobRunner | None = None) -> BakeResult:
        """:func:`execute_steerable`."""
        if not isinstance(plan, Plan):
            raise PovskyError(f"{plan.ctx.directory}: a {plan.basis} plan is not a steerable "
                              "plan")
        return execute_steerable(plan, runner)

    def holds(self, bake_dir: str | Path) -> bool:
        """Whether ``bake_dir`` lists steerable images (:func:`povsky.bake.bakedir.holds`)."""
        return bool(holds(Path(bake_dir))["steerable"])

    def extend(self, bake_dir: str | Path, suns, b, runner: JobRunner | None = None,
               quiet: bool = False) -> dict | None:
        """:func:`povsky.bake.sun.extend_sun`: the frames' direct sun and bounced-light keys
        where the bake's keys do not reach them."""
        return extend_sun(Path(bake_dir), suns, b, runner, quiet=quiet)

    def extension_missing(self, source: Any, bake_dir: Path, suns, b, what: str
                          ) -> str | None:
        """:func:`povsky.bake.sun.sun_needs`, in one line."""
        if sun_needs(Path(bake_dir).resolve(), suns, b, None) is None:
            return None
        return (f"{bake_dir}: the sun of {what} (its direct-sun images or bounced-light keys) "
                "is not rendered yet")

    def extended(self, what: str, timings: dict) -> str:
        return (f"rendered the sun for {what}: {timings['rendered']} images "
                f"({timings['reused']} reused) in {timings['wall_seconds']:.1f} s")


#: The steerable basis (:func:`povsky.bake.basis.choose.basis_named`).
STEERABLE = SteerableBasis()
