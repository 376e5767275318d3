"""``povsky plan``: leave out what a given request and scene do not need (paper section 6).

The paper bakes the same ``(N + 1)^2`` basis images (9 for N = 2) plus the overcast sky for
every scene and every use.  Its discussion names the open problem: "for most environments,
constructing the approximation of sunlight over the entire sphere is not necessary".  A plan
looks at what is asked for (the frames' suns and cloudiness b) and at the scene, and renders
only what that needs, saying why for each image and why everything else is left out:

1. **Sky terms the request never uses.**  Every frame overcast (b = 0): the overcast image
   alone, no steerable basis.  Every frame clear (b = 1): no overcast image.  No light source
   or emission in the scene (or ``--lights drop``): no lamps layer.
2. **Directions the sun never takes.**  The basis lights ``L2(u) P(u . s_k)`` (eq. (10)) are
   aimed at *key suns* chosen among the requested suns (:func:`povsky.sky.keysuns.select_key_suns`;
   one day needs 2N+1..2N+3 of them, not (N+1)^2), so each is a real, non-negative sky; every
   frame's weights are the least-squares fit of :class:`povsky.sky.keysuns.KeySunBasis`, whose
   residual (the relative error of the frame's rendered sky) is at most ``key_tolerance``
   (default 1e-3) for every requested frame.  When the bake directory already holds a
   compatible bake its images come first and only missing suns are added
   (:func:`povsky.sky.keysuns.extend_key_suns`), so a later request reuses every image rendered.
3. **Orders the scene does not need** (``tolerance``).  A pilot at 1/8 of the size each way and
   draft quality renders the candidate bases (key suns of order 1, 2, ... for the polynomial
   fits ``angle`` and ``solid-angle``) and exact-sky references (the CIE clear sky, eq. (9), at
   a few requested suns) and picks the lowest order whose composite's relative RMS error
   against the exact sky is within ``tolerance`` at every reference.  This is the error of the
   polynomial approximation of the sky (eq. (11)) *as this scene sees it*.
4. **A sky the scene cannot see.**  A probe render of the overcast sky at the pilot size: when
   it is black (:func:`povsky.sky.stability.sky_visibility` ~ 0, a closed room) the plan stops with
   a PovskyError before any full-size render.

The plan's model is :class:`Plan`; :func:`make_plan` returns one (``to_json``, ``format``);
:func:`povsky.bake.execute.execute_plan` renders
it into the bake directory and writes a manifest that :func:`povsky.bake.bakedir.load_bake` reads
(``"directions": "key-suns"``, ``"steering": "least-squares"``, ``"tolerance"``, ``"metric"``).
Pilot and probe renders are keyed images in the same bake directory, so they are reused too.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from povsky.bake import manifest
from povsky.bake.context import (
    BakeContext,
    BakeOptions,
    acquire_lock,
    basis_lights,
    direction_table,
    existing_record,
    prepare,
)
from povsky.bake.estimate import check_memory, estimate, sun_estimate
from povsky.bake.pilot import (
    DEFAULT_MAX_ORDER,
    FITS,
    PILOT_JOBS_FACTOR,
    PILOT_SCALE,
    PILOT_SUNS,
    Pilot,
    pilot_context,
    probe_visibility,
)
from povsky.bake.plantext import format_plan
from povsky.bake.request import Request
from povsky.bake.runners import default_runner
from povsky.bake.skyplan import plan_frame_skies
from povsky.bake.sun import DEFAULT_KEY_SPACING, SunPlan, plan_sun
from povsky.bake.sunpilot import DEFAULT_SUN_TOLERANCE, run_sun_pilot
from povsky.bake.tileweights import end_keys
from povsky.daylight.frames import math_to_compass
from povsky.errors import ParameterError, PovskyError
from povsky.pov.lights import Light, basis_light, lamps_light, overcast_light
from povsky.pov.runner import JobRunner, LocalRunner
from povsky.sky.directions import available, get_directions
from povsky.sky.fit import check_order
from povsky.sky.keysuns import (
    DEFAULT_TOLERANCE,
    KeySunBasis,
    extend_key_suns,
    select_key_suns,
)
from povsky.sky.scales import sky_scales

__all__ = [
    "METRIC",
    "Plan",
    "PlannedImage",
    "Request",
    "format_plan",
    "make_plan",
]

#: The key-sun residual's metric (:func:`povsky.sky.keysuns.steering_vectors` with ``sky``).
METRIC = "sky"
METRIC_TEXT = ("relative L2 error of the rendered sky L2(u) P(u . s) over the upper hemisphere "
               "(solid angle)")

# --------------------------------------------------------------------------------------------
# the plan


@dataclass
class PlannedImage:
    """One image the bake lists: its light, key, why it is needed, and if it is on disk."""

    light: Light
    key: str
    reason: str
    cached: bool
    frame: int | None = None  # the requested frame whose sun a key sun is

    @property
    def kind(self) -> str:
        return self.light.kind

    def to_dict(self, request: Request | None = None) -> dict:
        sun = self.light.direction
        out: dict = {"kind": self.kind, "sun": sun, "reason": self.reason, "key": self.key,
                     "cached": self.cached, "label": self.light.label}
        if sun is not None:
            az, el = math_to_compass(np.asarray(sun))
            out.update(azimuth=round(float(az), 4), elevation=round(float(el), 4))
        if self.frame is not None:
            out["frame"] = int(self.frame)
            if request is not None and request.times is not None:
                out["time"] = request.times[self.frame].isoformat(timespec="minutes")
        return out


@dataclass
class Plan:
    """What a bake of ``scene`` for ``request`` renders, leaves out, and costs.

    ``ctx`` is the bake's context (size, quality, the chosen order and fit); ``images`` are in
    basis order (sky..., overcast, lamps); ``sky`` the manifest's sky-section overrides
    (None: the paper's complete basis as a plain bake writes it); ``key_basis`` the key-sun
    basis (None for a complete or an overcast-only basis).
    """

    scene: Path
    ctx: BakeContext
    request: Request | None
    mode: str  # "full" | "key-suns" | "table" | "overcast-only" | "existing"
    images: list[PlannedImage]
    left_out: list[dict]
    sky: dict | None
    key_basis: KeySunBasis | None = None
    residual: dict | None = None
    estimate: dict = field(default_factory=dict)
    full_basis: dict = field(default_factory=dict)
    pilot: dict | None = None
    visibility: dict | None = None
    tolerance: float | None = None
    key_tolerance: float = DEFAULT_TOLERANCE
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0
    sun: SunPlan | None = None  # the sun pass (None: a sky-only bake)
    frame_skies: dict | None = None  # per-frame skies' fit (povsky.bake.skyplan)
    basis: str = "steerable"  # the other basis is key times (povsky.bake.keyplan)

    @property
    def to_render(self) -> list[PlannedImage]:
        return [im for im in self.images if not im.cached]

    @property
    def order(self) -> int:
        return int(self.ctx.options.order)

    @property
    def fit(self) -> str:
        return str(self.ctx.options.fit)

    def sky_description(self) -> dict:
        """Model, order, fit, directions, steering, tolerance and metric of the planned basis."""
        out = {"model": self.ctx.options.sky, "order": self.order, "fit": self.fit,
               "directions": self.ctx.options.direction_set, "steering": "exact"}
        if self.sky:
            out.update({k: v for k, v in self.sky.items()
                        if k in ("directions", "steering", "tolerance", "metric", "overcast")})
        return out

    def to_json(self) -> dict:
        """The plan as JSON-ready data (``povsky plan --json``)."""
        return {
            "scene": str(self.scene),
            "bake_dir": str(self.ctx.directory),
            "size": list(self.ctx.options.size),
            "quality": self.ctx.options.quality.name,
            "mode": self.mode,
            "basis": {"chosen": "steerable", "why": next(
                (n.partition(", because ")[2] for n in self.notes if n.startswith("basis:")),
                None)},
            "request": self.request.summary() if self.request is not None else None,
            "sky": self.sky_description(),
            "images": [im.to_dict(self.request) for im in self.images],
            "left_out": self.left_out,
            "residual": self.residual,
            "tolerance": self.tolerance,
            "estimate": self.estimate,
            "full_basis": self.full_basis,
            "pilot": self.pilot,
            "visibility": self.visibility,
            "notes": self.notes,
            "plan_seconds": round(self.seconds, 3),
            "frame_skies": self.frame_skies,
            "sun": None if self.sun is None else {
                "direct_frames": self.sun.n_direct,
                "key_suns": [[float(v) for v in s] for s in self.sun.key_suns],
                "key_spacing_deg": self.sun.key_spacing,
                "key_choice": "pilot" if self.sun.pilot is not None else "spacing",
                "pilot": self.sun.pilot},
        }

    def manifest_section(self) -> dict:
        """The ``plan`` section of the manifest: what the basis was planned for."""
        out: dict = {"mode": self.mode, "key_tolerance": self.key_tolerance,
                     "tolerance": self.tolerance,
                     "request": self.request.summary() if self.request is not None else None,
                     "residual_max": (self.residual or {}).get("max"),
                     "left_out": self.left_out, "frame_skies": self.frame_skies}
        if self.pilot is not None:
            out["pilot"] = {k: self.pilot[k] for k in ("size", "quality", "chosen", "orders")
                            if k in self.pilot}
        return out

    def images_to_render(self) -> list[str]:
        """The sky images, the overcast and lamps images to render and the sun keys, in words
        (:class:`povsky.bake.basis.protocol.BasisPlan`)."""
        kinds = [im.kind for im in self.to_render]
        return ([f"{kinds.count('sky')} sky images"]
                + [k + " image" for k in ("overcast", "lamps") if k in kinds]
                + ([f"{len(self.sun.key_suns)} sun keys"] if self.sun is not None else []))

    def needs_rendering(self) -> bool:
        """Whether an image, a sun key or a direct-sun frame is to be rendered."""
        return bool(self.to_render) or any(
            ((self.estimate or {}).get("sun") or {}).get(k) for k in ("keys", "direct_frames"))

    def estimated_seconds(self) -> float:
        """The estimate's wall seconds, the sun pass's included."""
        est = self.estimate or {}
        return float(est.get("wall_seconds", 0)) + float((est.get("sun") or {}).get(
            "wall_seconds", 0))

    def counts(self) -> dict:
        """What the plan renders as numbers (``povsky report``'s day row)."""
        data = self.to_json()
        kinds = [im["kind"] for im in data["images"]]
        sun = data.get("sun") or {}
        keys = len(sun.get("key_suns") or [])
        radiosity = sum(bool(im.light.radiosity) for im in self.images)
        if self.sun is not None:
            radiosity += sum(bool(light.radiosity) for light in self.sun.lights()[1])
        return {"mode": data["mode"], "order": self.order, "fit": self.fit,
                "images": len(kinds), "sky_images": kinds.count("sky"),
                "overcast_images": kinds.count("overcast"), "lamps_images": kinds.count("lamps"),
                "sun_keys": keys, "sun_direct_frames": int(sun.get("direct_frames") or 0),
                "key_choice": sun.get("key_choice"), "radiosity_renders": int(radiosity),
                "basis": "steerable", "summary": self.summary()}

    def sun_pass_timings(self, timings: dict) -> dict:
        """The sun pass's direct-sun frames, its wall seconds and their share of it (their
        share of its record seconds)."""
        sun_t = timings.get("sun") or {}
        direct = [float(s) for s in sun_t.get("direct_seconds", [])]
        records = [float(s) for s in sun_t.get("render_seconds", [])]
        return {"direct": direct, "wall": float(sun_t.get("wall_seconds", 0.0)),
                "share": sum(direct) / sum(records) if sum(records) > 0 else 0.0}

    def format(self) -> str:
        """A human-readable account of the plan (``povsky plan``)."""
        return format_plan(self)

    def summary(self) -> str:
        """One line: how many images, how many to render, against the complete basis."""
        kinds = [im.kind for im in self.images]
        parts = [f"{kinds.count('sky')} sky"] + [k for k in ("overcast", "lamps") if k in kinds]
        order = f"order {self.order} ({self.fit} fit)" if "sky" in kinds else "no sky basis"
        left = "; ".join(item["what"] for item in self.left_out) or "nothing"
        sun = (f" + sun: {self.sun.n_direct} direct frames, {len(self.sun.key_suns)} "
               "bounced-light keys" if self.sun is not None else "")
        return (f"plan ({self.mode}, {order}): {len(self.images)} images ("
                f"{', '.join(parts)}; {len(self.to_render)} to render){sun} instead of the "
                f"complete basis's {self.full_basis.get('images')}; left out: {left}")


# --------------------------------------------------------------------------------------------
# helpers


def _prepare(scene: Path, options: BakeOptions) -> BakeContext:
    """:func:`povsky.bake.context.prepare` for any order 0..MAX_ORDER (key suns need no table)."""
    order = check_order(options.order)
    if direction_table(options.direction_set, order) is not None:
        return prepare(scene, options)
    if options.directions is not None and options.directions not in available():
        get_directions(options.directions, order)  # the error names what is available
    ctx = prepare(scene, replace(options, order=2, directions=None))
    return ctx.with_order(order, options.fit, options.directions)


def _record_cached(ctx: BakeContext, key: str) -> bool:
    return existing_record(ctx, key) is not None


def _planned(ctx: BakeContext, light: Light, reason: str, frame: int | None = None
             ) -> PlannedImage:
    key = ctx.key(light)
    return PlannedImage(light, key, reason, _record_cached(ctx, key), frame)


def _lamps_item(ctx: BakeContext) -> tuple[PlannedImage | None, dict | None]:
    if ctx.options.lights == "keep" and ctx.analysis.has_lamps:
        reasons = ctx.analysis.lamp_reasons
        more = f" and {len(reasons) - 3} more" if len(reasons) > 3 else ""
        text = ("the scene's own lights (" + "; ".join(reasons[:3]) + more + "), with the sky "
                "black: composed with the lamps gain")
        return _planned(ctx, lamps_light(), text), None
    if ctx.options.lights == "drop":
        why = "--lights drop: the scene's light sources are removed"
    else:
        why = "the scene has no light_source and no emission: nothing to light without the sky"
    return None, {"what": "lamps", "images": 1, "reason": why}


def _full_basis_count(ctx: BakeContext, order: int) -> int:
    n = (order + 1) ** 2 + int(ctx.options.overcast == "image")
    return n + int(ctx.options.lights == "keep" and ctx.analysis.has_lamps)


def _full_estimate(ctx: BakeContext) -> dict:
    """The paper's complete basis at the bake's order (what ``--full`` would render)."""
    table = direction_table(ctx.options.direction_set, ctx.options.order)
    if table is None:
        n = _full_basis_count(ctx, ctx.options.order)
        return estimate(ctx, n, n) | {"directions": None}
    lights = basis_lights(replace(ctx, directions=table))
    n_render = sum(not _record_cached(ctx, ctx.key(light)) for light in lights)
    return estimate(ctx, n_render, len(lights)) | {"directions": ctx.options.direction_set}


def _manifest_order_fit(ctx: BakeContext) -> tuple[int, str] | None:
    """(order, fit) of the bake directory's manifest, if it is for this scene and settings."""
    try:
        sky = (manifest.section(ctx.directory, "sky") or {})
        order, fit = int(sky["order"]), str(sky["fit"])
        check_order(order)
    except (OSError, ValueError, KeyError, TypeError, PovskyError):
        return None
    if sky.get("model") != ctx.options.sky or fit not in FITS or order < 1:
        return None
    probe = ctx.with_order(order, fit, None)
    return (order, fit) if _base_manifest(probe) is not None else None


# --------------------------------------------------------------------------------------------
# the plan itself


def _base_manifest(ctx: BakeContext) -> dict | None:
    """The bake directory's manifest if every image in it is intact and would have the same
    key under ``ctx`` (same scene, size, quality, polynomial): its images can be kept."""
    try:
        earlier = manifest.read_if_valid(ctx.directory)
        if earlier is None:
            return None
        sky = earlier["sky"]
        if (sky.get("model") != ctx.options.sky or sky.get("fit") != ctx.options.fit
                or int(sky.get("order")) != ctx.options.order):
            return None
        legendre = np.asarray(sky["legendre"], dtype=float)
        if legendre.shape != ctx.polynomial.legendre.shape or not np.allclose(
                legendre, ctx.polynomial.legendre, rtol=1e-12, atol=1e-14):
            return None
        for image in earlier["images"]:
            kind = image["kind"]
            if kind == "sky":
                light = basis_light(ctx.sky, ctx.polynomial, image["direction"])
            elif kind == "overcast":
                light = overcast_light()
            elif kind == "lamps":
                light = lamps_light()
            else:
                return None
            if ctx.key(light) != image["key"] or not _record_cached(ctx, image["key"]):
                return None
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return earlier


def _key_reason(request: Request, frame: int, k: int, n: int, tol: float) -> str:
    return (f"key sun {k + 1} of {n}: the sun of {request.frame_label(frame)}; with the other "
            f"key suns it reproduces every requested frame's sky to {tol:g}")


def make_plan(scene: Path, options: BakeOptions, request: Request | None = None, *,
              sun: bool = False, sun_key_spacing: float | None = None,
              sun_tolerance: float = DEFAULT_SUN_TOLERANCE, sun_fit: str = "nnls",
              **sky_options) -> Plan:
    """Plan a bake of ``scene`` for ``request`` (see the module docstring).

    The sky's part is :func:`_make_sky_plan` (``sky_options``: ``tolerance``, ``full``,
    ``key_tolerance``, ``fits``, ``max_order``, ``pilot_scale``, ``pilot_suns``, ``probe``,
    ``runner``).  ``sun`` adds the sun pass for the request's frames
    (:func:`povsky.bake.sun.plan_sun`); it needs a request.  Its bounced-light keys are
    ``sun_key_spacing`` degrees of sun path apart when that is given, else the sun pilot
    (:mod:`povsky.bake.sunpilot`, when ``probe`` is on) chooses them for ``sun_tolerance``
    (``sun_fit``: ``"nnls"`` fitted weights, or ``"linear"`` interpolation along the path)
    and leaves out the frames whose beam the camera does not see.
    """
    if sun and request is None:
        raise PovskyError("the sun pass renders the sun of requested frames: give a date and "
                          "a place (--date, --lat, ...) or leave the sun out (--no-sun)")
    plan = _make_sky_plan(scene, options, request, **sky_options)
    plan_frame_skies(plan, request, sky_options.get("tolerance"), _planned)  # frames' skies
    # the sky's images alone may not fit: say so before the sun pilot renders
    sky_rows = len(plan.images) + int(plan.ctx.has_constant)
    check_memory(plan.ctx.options.size, sky_rows)
    if sun:
        spacing = DEFAULT_KEY_SPACING if sun_key_spacing is None else float(sun_key_spacing)
        plan.sun = plan_sun(request.suns, request.b, spacing, plan.ctx.sky)
        if sun_key_spacing is None and sky_options.get("probe", True) \
                and np.any(plan.sun.lit):
            # the fewest keys the pilot can choose (the first and last lit frames') and the
            # direct-sun frames must fit too: say so before the pilot renders for a minute
            fewest = len(end_keys(int(np.count_nonzero(plan.sun.lit))))
            check_memory(plan.ctx.options.size, sky_rows + 2 * fewest, plan.sun.n_direct,
                         likely_rows=sky_rows + 2 * max(fewest, len(plan.sun.key_suns)))
            _run_sun_pilot(plan, sun_tolerance, sky_options.get("runner"), sun_fit)
        plan.left_out.extend(plan.sun.left_out)
        sp = plan.sun
        direct, total, _ = sp.lights()
        missing_keys = sum(not _record_cached(plan.ctx, plan.ctx.key(t)) for t in total)
        missing_direct = sum(not _record_cached(plan.ctx, plan.ctx.key(d)) for d in direct)
        plan.estimate["sun"] = sun_estimate(plan.ctx, missing_keys, missing_direct)
    rows = sky_rows + (2 * len(plan.sun.key_suns) if plan.sun is not None else 0)
    plan.estimate["memory"] = check_memory(plan.ctx.options.size, rows,
                                           plan.sun.n_direct if plan.sun is not None else 0)
    return plan


def pilot_runner(options: BakeOptions) -> JobRunner:
    """The pilots' runner: :data:`PILOT_JOBS_FACTOR` povray processes per job (tiny renders
    are nearly all start-up), or the bake's Dask cluster (``--scheduler``)."""
    if options.scheduler:
        return default_runner(options)
    return LocalRunner(PILOT_JOBS_FACTOR * (options.jobs or os.cpu_count() or 1))


def _run_sun_pilot(plan: Plan, tolerance: float, runner: JobRunner | None,
                   fit: str = "nnls") -> None:
    """The sun pilot on the plan's lit frames (locked bake directory, oversubscribed jobs)."""
    ctx, sp = plan.ctx, plan.sun
    if runner is None:
        runner = pilot_runner(ctx.options)
    lock = acquire_lock(ctx.directory)
    try:
        sp.apply_pilot(run_sun_pilot(ctx, sp.suns[sp.lit], sp.b[sp.lit], runner, tolerance,
                                     fit=fit))
    finally:
        lock.release()


def _make_sky_plan(
    scene: Path,
    options: BakeOptions,
    request: Request | None = None,
    *,
    tolerance: float | None = None,
    full: bool = False,
    key_tolerance: float = DEFAULT_TOLERANCE,
    fits: Sequence[str] | None = None,
    max_order: int = DEFAULT_MAX_ORDER,
    pilot_scale: int = PILOT_SCALE,
    pilot_suns: int = PILOT_SUNS,
    probe: bool = True,
    runner: JobRunner | None = None,
) -> Plan:
    """Plan a bake of ``scene`` for ``request`` (see the module docstring).

    ``request=None`` or ``full``: the paper's complete basis (what ``povsky bake`` renders).
    Otherwise key suns at ``options.order`` (``options.fit``), or, with ``tolerance``, at the
    lowest order (and the better of ``fits``, default both :data:`FITS` with ``options.fit``
    first) whose pilot composite is within ``tolerance`` of the exact sky.  ``key_tolerance``
    bounds every requested frame's least-squares sky residual.  ``probe``: render the small
    overcast probe first (PovskyError for a scene that sees no sky).  The probe and the pilot
    render into the bake directory (locked meanwhile), by default with
    :data:`PILOT_JOBS_FACTOR` processes per job; nothing is rendered at full size.
    """
    start = time.perf_counter()
    if full and tolerance is not None:
        raise PovskyError("--full renders the paper's complete basis; --tolerance chooses an "
                          "order for a request: give one or the other")
    if tolerance is not None:
        try:
            tolerance = float(tolerance)
        except (TypeError, ValueError):
            raise ParameterError("tolerance", f"expected a number, got {tolerance!r}") from None
        if not (math.isfinite(tolerance) and 0 < tolerance < 10):
            raise ParameterError("tolerance", "the relative RMS error against the exact sky must "
                              f"be a number above 0 (e.g. 0.1 for 10 %), got {tolerance}")
        if request is None:
            raise PovskyError("--tolerance needs a request to plan for (--date, --lat, ...)")
    max_order = check_order(max_order)
    if max_order < 1:
        raise ParameterError("max_order", "expected an order from 1 to 12")
    ctx = prepare(scene, options) if full or request is None else _prepare(scene, options)
    pctx = pilot_context(ctx, pilot_scale)
    if runner is None and probe:
        runner = pilot_runner(options)
    notes: list[str] = []
    visibility = None
    pilot = None

    if full or request is None:  # the complete basis: its memory is known before the probe
        check_memory(ctx.options.size, _full_basis_count(ctx, ctx.options.order)
                     + int(ctx.has_constant))
        if probe:
            lock = acquire_lock(ctx.directory)
            try:
                visibility = probe_visibility(pctx, runner)
            finally:
                lock.release()
        return _finish(_full_plan(scene, ctx, request), start, visibility, notes, key_tolerance,
                       None)

    clear, overcast = sky_scales(ctx.sky, request.suns, request.b)
    active = np.nonzero(clear > 0)[0]
    cloudy = np.nonzero(overcast > 0)[0]
    chosen_order, chosen_fit = ctx.options.order, ctx.options.fit
    plan = None
    lock = acquire_lock(ctx.directory)
    try:
        if probe:
            visibility = probe_visibility(pctx, runner)
        if tolerance is not None and active.size:
            use = tuple(fits) if fits is not None else tuple(
                dict.fromkeys((ctx.options.fit, *FITS)))
            run = Pilot(ctx, request, active, clear, key_tolerance, pilot_scale, pilot_suns,
                         runner)
            chosen = run.search(tolerance, use, max_order)
            plan_notes: list[str] = []
            plan = _request_plan(scene, ctx.with_order(chosen["order"], chosen["fit"], None),
                                 request, active, cloudy, key_tolerance, plan_notes)
            # the bake directory's own order, if it also meets the tolerance, when extending
            # it renders fewer images than a fresh bake at the lowest order
            held = _manifest_order_fit(ctx)
            if held is not None and held != (chosen["order"], chosen["fit"]) \
                    and held[1] in use and held[0] <= max_order:
                row = next((r for r in run.rows if (r["order"], r["fit"]) == held), None)
                row = row or run.evaluate(held[0], (held[1],))[0]
                if row["error"] <= tolerance:
                    ext_notes: list[str] = []
                    extended = _request_plan(scene, ctx.with_order(*held, None), request,
                                             active, cloudy, key_tolerance, ext_notes)
                    if len(extended.to_render) <= len(plan.to_render):
                        plan_notes = [
                            f"order {held[0]} ({held[1]}) of the bake in this directory meets "
                            f"the tolerance too (pilot error {row['error']:.3g}) and extending "
                            f"it renders {len(extended.to_render)} images, a fresh order "
                            f"{chosen['order']} bake {len(plan.to_render)}: extending it",
                            *ext_notes]
                        chosen, plan = row, extended
            notes.extend(plan_notes)
            pilot = run.report(tolerance, use, max_order, chosen)
            chosen_order, chosen_fit = chosen["order"], chosen["fit"]
    finally:
        lock.release()
    if visibility and "note" in visibility:
        notes.append(visibility["note"])
    if plan is None:
        directions = ctx.options.directions if chosen_order == ctx.options.order else None
        ctx = ctx.with_order(chosen_order, chosen_fit, directions)
        plan = _request_plan(scene, ctx, request, active, cloudy, key_tolerance, notes)
    if pilot is not None:
        c = pilot["chosen"]
        plan.left_out.append({
            "what": "higher orders", "images": None,
            "reason": (f"the pilot's composite at order {c['order']} (fit {c['fit']}) is within "
                       f"{c['error']:.3g} of the exact sky (--tolerance {tolerance:g}); higher "
                       "orders need more images and this scene does not need them")})
    plan.pilot = pilot
    plan.tolerance = tolerance
    return _finish(plan, start, visibility, notes, key_tolerance, tolerance)


def _finish(plan: Plan, start: float, visibility: dict | None, notes: list[str],
            key_tolerance: float, tolerance: float | None) -> Plan:
    plan.visibility = visibility
    plan.notes = notes
    plan.key_tolerance = key_tolerance
    plan.tolerance = tolerance
    plan.estimate = estimate(plan.ctx, len(plan.to_render), len(plan.images))
    plan.full_basis = _full_estimate(plan.ctx)
    plan.seconds = time.perf_counter() - start
    return plan


def _full_plan(scene: Path, ctx: BakeContext, request: Request | None) -> Plan:
    """The paper's complete basis: (N+1)^2 fixed directions, overcast, lamps."""
    n = len(ctx.directions)
    images = []
    for i, light in enumerate(basis_lights(ctx)):
        if light.kind == "sky":
            why = (f"basis direction {i + 1} of {n} of the {ctx.options.direction_set!r} set "
                   f"(order {ctx.options.order}): the complete steerable basis, exact for "
                   "every sun (eq. 13)")
        elif light.kind == "overcast":
            why = "the overcast sky (eq. 8) as its own image: partly cloudy skies are exact"
        else:
            why = _lamps_item(ctx)[0].reason
        images.append(_planned(ctx, light, why))
    left_out = []
    if ctx.options.overcast != "image":
        left_out.append({"what": "overcast", "images": 1,
                         "reason": "--overcast fit: the overcast sky is the paper's v0 fit "
                                   "inside the steerable basis (section 4.4)"})
    lamps_missing = _lamps_item(ctx)[1]
    if lamps_missing:
        left_out.append(lamps_missing)
    return Plan(scene=Path(scene), ctx=ctx, request=request, mode="full", images=images,
                left_out=left_out, sky=None)


def _request_plan(scene: Path, ctx: BakeContext, request: Request, active: np.ndarray,
                  cloudy: np.ndarray, tol: float, notes: list[str]) -> Plan:
    N = ctx.options.order
    full_count = (N + 1) ** 2
    F = len(request)
    images: list[PlannedImage] = []
    left_out: list[dict] = []
    sky: dict = {"directions": "key-suns", "steering": "least-squares", "tolerance": tol,
                 "metric": METRIC}
    mode = "key-suns"
    key_basis: KeySunBasis | None = None
    residual = None
    base = _base_manifest(ctx)
    base_images = {im["key"] for im in base["images"]} if base else set()

    if active.size == 0:
        mode = "overcast-only"
        left_out.append({"what": "sky basis", "images": full_count,
                         "reason": f"every frame is overcast (b = 0): no clear sky to steer, "
                                   f"so none of the {full_count} steerable basis images "
                                   f"(order {N}) is needed"})
    else:
        suns = request.suns[active]
        base_dirs = np.zeros((0, 3))
        base_exact = None
        if base is not None:
            base_dirs = np.array([im["direction"] for im in base["images"]
                                  if im["kind"] == "sky"], dtype=float).reshape(-1, 3)
            if base["sky"].get("steering", "exact") == "exact" and len(base_dirs):
                base_exact = str(base["sky"].get("directions"))
        if len(base_dirs):
            start_basis = KeySunBasis.from_directions(ctx.polynomial, base_dirs, sky=ctx.sky,
                                                      tolerance=tol)
            before = start_basis.residual(suns)
            key_basis = extend_key_suns(start_basis, suns, tol)
            n_new = key_basis.n_keys - start_basis.n_keys
            for k, d in enumerate(key_basis.directions):
                # kept images by the manifest's own direction: renormalising a unit vector
                # again may move its last bit, and with it the image key
                light = basis_light(ctx.sky, ctx.polynomial,
                                    base_dirs[k] if k < len(base_dirs) else d)
                if k < start_basis.n_keys:
                    dots = suns @ base_dirs[k]
                    j = int(np.argmax(dots))
                    if dots[j] > 1.0 - 1e-12:  # one of this request's suns
                        frame = int(active[j])
                        why = _key_reason(request, frame, k, key_basis.n_keys, tol) + (
                            " (in the bake already)")
                        images.append(_planned(ctx, light, why, frame))
                    else:
                        why = ("kept: a basis image of the earlier bake in this directory, "
                               "for another request (already rendered; it stays in the "
                               "basis and helps the least squares)")
                        images.append(_planned(ctx, light, why))
                else:
                    frame = int(active[key_basis.indices[k]])
                    why = (f"new key sun for this request: the sun of "
                           f"{request.frame_label(frame)}; the earlier images leave up to "
                           f"{before.max():.2g} of some frame's sky unrepresented (> {tol:g})")
                    images.append(_planned(ctx, light, why, frame))
            if base_exact is not None and n_new == 0:
                mode, sky = "existing", {"directions": base_exact}
                key_basis = None
                notes.append(f"the bake directory already holds the complete {base_exact!r} "
                             "basis, which covers every sun: nothing new is needed")
            else:
                notes.append(f"extends the bake in {ctx.directory}: {start_basis.n_keys} sky "
                             f"images kept, {n_new} added")
        else:
            key_basis = select_key_suns(ctx.polynomial, suns, tol, sky=ctx.sky)
            table = direction_table(ctx.options.direction_set, N)
            if key_basis.n_keys >= full_count and table is not None:
                mode, sky = "table", {"directions": ctx.options.direction_set}
                notes.append(f"the request's suns span all {full_count} steerable directions "
                             f"at order {N}: the complete {ctx.options.direction_set!r} set "
                             "costs the same and covers every sun")
                for i, d in enumerate(table):
                    light = basis_light(ctx.sky, ctx.polynomial, d)
                    images.append(_planned(ctx, light, (
                        f"basis direction {i + 1} of {full_count} of the "
                        f"{ctx.options.direction_set!r} set: the request spans every "
                        "direction (exact steering)")))
                key_basis = None
            else:
                for k, d in enumerate(key_basis.directions):
                    frame = int(active[key_basis.indices[k]])
                    images.append(_planned(ctx, basis_light(ctx.sky, ctx.polynomial, d),
                                           _key_reason(request, frame, k, key_basis.n_keys,
                                                       tol), frame))
        if key_basis is not None:
            res = key_basis.residual(suns)
            residual = {"max": float(res.max()), "mean": float(res.mean()),
                        "tolerance": tol, "frames": int(active.size), "metric": METRIC_TEXT,
                        "rank": key_basis.rank, "noise_gain": float(
                            key_basis.noise_gain(suns).max())}
            n_sky = key_basis.n_keys
            if n_sky < full_count:
                left_out.append({
                    "what": "sky basis directions", "images": full_count - n_sky,
                    "reason": (f"the request's {active.size} suns span only {key_basis.rank} "
                               f"of the {full_count} steerable directions at order {N} "
                               f"(tolerance {tol:g}): {n_sky} images aimed at "
                               + ("requested suns and the earlier bake's" if len(base_dirs)
                                  else "requested suns")
                               + f" reproduce every frame, the other {full_count - n_sky} "
                               "images of the complete basis are never used")})
        elif mode in ("table", "existing"):
            residual = {"max": 0.0, "mean": 0.0, "tolerance": tol, "frames": int(active.size),
                        "metric": "exact steering (eq. 13)"}

    # overcast
    overcast_key = overcast_light()
    if cloudy.size:
        why = f"{cloudy.size} of {F} frames have b < 1: the overcast sky (eq. 8), exact"
        if key_basis is not None:
            _, _, key_res = key_basis.overcast_weights(ctx.sky)
            why += (f"; the key suns cannot stand in for it (section 4.4's v0 on them is off "
                    f"by {key_res:.2f})")
            if ctx.options.overcast != "image":
                notes.append("--overcast fit is not used with key suns: they cannot represent "
                             "the overcast sky; the overcast image is rendered instead")
        elif mode == "overcast-only":
            why = "every frame is overcast (b = 0): the overcast sky (eq. 8) is the only sky"
        images.append(_planned(ctx, overcast_key, why))
    elif ctx.key(overcast_key) in base_images:
        images.append(_planned(ctx, overcast_key, "kept: the overcast image of the earlier "
                                                  "bake (already rendered)"))
    else:
        left_out.append({"what": "overcast", "images": 1,
                         "reason": "every frame is clear (b = 1): the overcast sky is never "
                                   "mixed in"})
    if mode != "existing":
        sky["overcast"] = "image" if any(im.kind == "overcast" for im in images) else "none"

    # lamps
    lamps, missing = _lamps_item(ctx)
    if lamps is not None:
        images.append(lamps)
    else:
        left_out.append(missing)
    if not images:  # pragma: no cover - a request has clear or cloudy frames
        raise PovskyError("the request needs no image at all")
    return Plan(scene=Path(scene), ctx=ctx, request=request, mode=mode, images=images,
                left_out=left_out, sky=sky, key_basis=key_basis, residual=residual)
