"""The plan's small renders: the sky-visibility probe and the pilot that measures each order.

The probe renders the overcast sky at the pilot size and stops a plan whose scene sees no sky
at all (a closed room).  The pilot renders, at 1/8 of the size each way and draft quality,
exact-sky references (the CIE clear sky, eq. (9)) at a few requested suns and key-sun bases of
order 1, 2, ... and measures each order's composite against them (``povsky plan --tolerance``).
Both render keyed images into the bake directory, so they are reused.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from povsky.bake.baker import ImageSet, ensure_images
from povsky.bake.context import BakeContext
from povsky.bake.direct import direct_sky_light
from povsky.bake.request import Request
from povsky.daylight.frames import compass_to_math, math_to_compass
from povsky.errors import PovskyError
from povsky.images import read_exr
from povsky.metrics import compare
from povsky.pov.lights import Light, basis_light, overcast_light
from povsky.pov.quality import get_quality
from povsky.pov.runner import JobRunner
from povsky.pov.screens import screen_hint
from povsky.sky.fit import MAX_ORDER
from povsky.sky.keysuns import select_key_suns
from povsky.sky.scales import sky_scales
from povsky.sky.visibility import VISIBILITY_WARN, sky_visibility

__all__ = ["DEFAULT_MAX_ORDER", "FITS", "INVISIBLE", "PILOT_JOBS_FACTOR", "PILOT_QUALITY",
           "PILOT_SCALE", "PILOT_SUNS", "CountedRenders", "Pilot", "load_images",
           "judge_visibility", "pilot_context", "pilot_size", "probe_set",
           "probe_visibility"]

#: The pilot renders at 1/PILOT_SCALE of the bake's size each way ...
PILOT_SCALE = 8
#: ... but never narrower than this many pixels.
PILOT_MIN_WIDTH = 16
#: ... nor larger than this many pixels either way, whatever the bake's size: pilots and
#: probes stay tiny renders (a 16384x16384 bake's pilots were 2048x2048 and more, and the plan
#: held them all in memory).
PILOT_MAX_SIDE = 256
#: ... at this quality preset (no supersampling).
PILOT_QUALITY = "draft"
#: Exact-sky references of the pilot: this many of the request's suns (one tiny render each;
#: with 3 or 6 the bench missed the worst frame of a day, 11:45, sun through the south window).
PILOT_SUNS = 12
#: Reference suns are taken among frames at least this high (deg) when there are any.
PILOT_MIN_ELEVATION = 5.0
#: Candidate polynomial fits of the pilot (``povsky.sky.fit``): the paper's and the solid-angle one.
FITS = ("angle", "solid-angle")
#: Pilot and probe renders run this many povray processes per job slot: a tiny render is
#: nearly all process start-up, which sleeps, so oversubscribing the cores finishes a pilot
#: sooner (measured: docs/results.md, "Measurements behind design choices").
PILOT_JOBS_FACTOR = 4
#: Highest order the pilot tries by default.
DEFAULT_MAX_ORDER = 8
#: A probe whose relative sky visibility is below this sees no sky at all.
INVISIBLE = 1e-6
#: Mean of the overcast light (1 + 2 u_z)/3 over the upper hemisphere in solid angle.
_OVERCAST_LEVEL = 2.0 / 3.0


def pilot_size(size: tuple[int, int], scale: int = PILOT_SCALE) -> tuple[int, int]:
    """The pilot's image size: ``size / scale`` each way, at least PILOT_MIN_WIDTH wide and at
    most PILOT_MAX_SIDE either way (the aspect ratio kept)."""
    if scale < 1:
        raise PovskyError(f"the pilot scale must be a whole number >= 1, got {scale}")
    width, height = size
    w = max(PILOT_MIN_WIDTH, round(width / scale))
    w = min(w, width)
    h = max(1, round(w * height / width))
    if max(w, h) > PILOT_MAX_SIDE:
        shrink = PILOT_MAX_SIDE / max(w, h)
        w, h = max(1, round(w * shrink)), max(1, round(h * shrink))
    return int(w), int(h)


def pilot_context(ctx: BakeContext, scale: int) -> BakeContext:
    """The bake's context at the pilot's size and quality (same directory and SDL).  A bake
    whose camera replaces the scene's (``BakeOptions.camera``: each pixel one ray of a sensor)
    keeps its size: a smaller image would be other rays."""
    size = ctx.options.size if ctx.camera_sha256 is not None else \
        pilot_size(ctx.options.size, scale)
    options = replace(ctx.options, size=size, quality=get_quality(PILOT_QUALITY))
    return replace(ctx, options=options)


def load_images(ctx: BakeContext, records: Sequence[dict]) -> np.ndarray:
    return np.stack([read_exr(ctx.directory / r["file"]) for r in records]).astype(np.float64)


class CountedRenders:
    """A pilot's renders: :func:`~povsky.bake.baker.ensure_images` of some lights, loaded as
    flat rows (one a light), with what they cost summed in :attr:`cost` (``renders``,
    ``rendered``, ``render_seconds``)."""

    def __init__(self, runner: JobRunner | None) -> None:
        self.runner = runner
        self.cost: dict = {"renders": 0, "rendered": 0, "render_seconds": 0.0}

    def __call__(self, ctx: BakeContext, lights: Sequence[Light], what: str,
                 per_process: int = 1) -> np.ndarray:
        records, timings = ensure_images(ctx, lights, self.runner, what=what,
                                         frames_per_process=per_process)
        self.cost["renders"] += len(records)
        self.cost["rendered"] += timings["rendered"]
        self.cost["render_seconds"] += sum(timings["render_seconds"])
        return load_images(ctx, records).reshape(len(records), -1)


def probe_set(pctx: BakeContext) -> ImageSet:
    """The sky-visibility probe's render (the overcast sky at the pilot size), for a pass of
    :func:`~povsky.bake.baker.ensure_sets`; :func:`judge_visibility` checks it."""
    return ImageSet(pctx, [overcast_light()])


def probe_visibility(pctx: BakeContext, runner: JobRunner | None) -> dict:
    """Render the overcast sky at the pilot size; stop when the scene sees no sky at all."""
    (record,), timings = ensure_images(pctx, [overcast_light()], runner,
                                       what="sky visibility probe")
    return judge_visibility(pctx, record, timings)


def judge_visibility(pctx: BakeContext, record: dict, timings: dict) -> dict:
    """The probe's verdict on its rendered ``record``: a PovskyError naming the camera when
    the scene sees no sky at all, else what it saw (and a note when it barely does)."""
    image = read_exr(pctx.directory / record["file"])
    level = sky_visibility(image.reshape(1, -1))
    relative = level / _OVERCAST_LEVEL
    width, height = pctx.options.size
    out = {"probe": f"overcast sky at {width}x{height} {pctx.options.quality.name}",
           "mean_level": level, "relative": relative, "key": record["key"],
           "rendered": bool(timings["rendered"]), "seconds": float(record["seconds"])}
    if relative < INVISIBLE:
        cameras = pctx.analysis.of_kind("camera")
        where = cameras[-1].where if cameras else str(pctx.scene)
        why = ("Is the room closed (no window, or glass that blocks radiosity), or do its "
               "surfaces only glow (diffuse 0, ambient or emission)?")
        screen = screen_hint(pctx.analysis)
        if screen is not None:
            where, why = screen[0].where, screen[1]
        raise PovskyError(
            f"{where}: what this camera sees cannot see the sky at all: a {width}x{height} "
            f"probe lit by the overcast sky is black (sky visibility {relative:.2g}, "
            f"below {INVISIBLE:g}), so every basis image would be black too. {why} "
            "Nothing was rendered at full "
            f"size; the probe's log: {pctx.directory / 'logs' / (record['key'] + '.log')}")
    if relative < VISIBILITY_WARN:
        out["note"] = (f"the scene barely sees the sky (visibility {relative:.2g} < "
                       f"{VISIBILITY_WARN:g}); check its openings")
    return out


def _reference_frames(suns: np.ndarray, clear: np.ndarray, k: int) -> list[int]:
    """``k`` requested frames for the pilot's exact-sky references: the brightest, then the
    ones farthest (in angle) from those chosen, among frames at least 5 deg high if any."""
    el = np.degrees(np.arcsin(np.clip(suns[:, 2], -1.0, 1.0)))
    cand = np.nonzero((clear > 0) & (el >= PILOT_MIN_ELEVATION))[0]
    if cand.size == 0:
        cand = np.nonzero(clear > 0)[0]
    chosen = [int(cand[np.argmax(clear[cand])])]
    dist = np.arccos(np.clip(suns[cand] @ suns[chosen[0]], -1.0, 1.0))
    while len(chosen) < k:
        j = int(np.argmax(dist))
        if dist[j] < 1e-6:
            break
        chosen.append(int(cand[j]))
        dist = np.minimum(dist, np.arccos(np.clip(suns[cand] @ suns[cand[j]], -1.0, 1.0)))
    return sorted(chosen)


class Pilot:
    """The pilot: exact-sky references and candidate bases rendered small (keyed, reused)."""

    def __init__(self, ctx: BakeContext, request: Request, active: np.ndarray,
                 clear: np.ndarray, key_tolerance: float, scale: int, n_suns: int,
                 runner: JobRunner | None) -> None:
        self.start = time.perf_counter()
        self.ctx, self.request, self.runner = ctx, request, runner
        self.key_tolerance = key_tolerance
        self.pctx = pilot_context(ctx, scale)
        self.suns = request.suns[active]
        self.refs = _reference_frames(request.suns, clear, n_suns)
        lights, suns = [], []
        for i in self.refs:
            az, el = math_to_compass(request.suns[i])
            lights.append(direct_sky_light(self.pctx.options, "clear", (float(az), float(el)),
                                           1.0))
            suns.append(compass_to_math(float(az), float(el)))
        self.ref_suns = np.array(suns)
        self.ref_scale, _ = sky_scales(ctx.sky, self.ref_suns, 1.0)
        self.cost = {"renders": 0, "rendered": 0, "render_seconds": 0.0}
        records = self._render(lights, "pilot: exact-sky references")
        self.reference = load_images(self.pctx, records)
        self.rows: list[dict] = []

    def _render(self, lights: list[Light], what: str) -> list[dict]:
        records, timings = ensure_images(self.pctx, lights, self.runner, what=what)
        self.cost["renders"] += len(records)
        self.cost["rendered"] += timings["rendered"]
        self.cost["render_seconds"] += sum(timings["render_seconds"])
        return records

    def evaluate(self, order: int, fits: Sequence[str]) -> list[dict]:
        """Rows (order, fit, images, error = the worst reference's relative RMS) per fit."""
        candidates = []
        for fit in fits:
            poly = self.ctx.polynomial_for(order, fit)
            kb = select_key_suns(poly, self.suns, self.key_tolerance, sky=self.ctx.sky)
            candidates.append((fit, kb, [basis_light(self.ctx.sky, poly, d)
                                         for d in kb.directions]))
        records = self._render([light for c in candidates for light in c[2]],
                               f"pilot: order {order} bases")
        images = load_images(self.pctx, records)
        rows, first = [], 0
        for fit, kb, lights in candidates:
            basis = images[first:first + len(lights)]
            first += len(lights)
            weights = self.ref_scale[:, None] * kb.weights(self.ref_suns)
            errors = [compare(np.tensordot(w, basis, axes=1), ref)["rel_rms"]
                      for w, ref in zip(weights, self.reference, strict=True)]
            rows.append({"order": order, "fit": fit, "images": kb.n_keys,
                         "error": float(max(errors)), "errors": [float(e) for e in errors],
                         "residual": kb.max_residual})
        self.rows.extend(rows)
        return rows

    def search(self, tolerance: float, fits: Sequence[str], max_order: int) -> dict:
        """The lowest order whose best fit meets ``tolerance`` (PovskyError if none does)."""
        for order in range(1, max_order + 1):
            best = min(self.evaluate(order, fits), key=lambda r: r["error"])
            if best["error"] <= tolerance:
                return best
        best = min(self.rows, key=lambda r: r["error"])
        raise PovskyError(
            f"no order up to {max_order} meets --tolerance {tolerance:g} for this scene: the "
            f"pilot's lowest error is {best['error']:.3g} (order {best['order']}, fit "
            f"{best['fit']}); raise --tolerance or --max-order (up to {MAX_ORDER}). Pilot "
            "errors per order: " + ", ".join(f"{r['order']}/{r['fit']} {r['error']:.3g}"
                                             for r in self.rows))

    def report(self, tolerance: float, fits: Sequence[str], max_order: int,
               chosen: dict) -> dict:
        width, height = self.pctx.options.size
        return {"size": [width, height], "quality": self.pctx.options.quality.name,
                "tolerance": tolerance, "fits": list(fits), "max_order": max_order,
                "references": [{"frame": i, "label": self.request.frame_label(i),
                                "sun": [float(v) for v in self.request.suns[i]]}
                               for i in self.refs],
                "orders": self.rows, "chosen": chosen,
                "renders": self.cost["renders"], "rendered": self.cost["rendered"],
                "render_seconds": round(self.cost["render_seconds"], 2),
                "wall_seconds": round(time.perf_counter() - self.start, 2),
                "error": ("relative RMS of the composite against a render of the exact CIE "
                          "clear sky (eq. 9), the worst of the reference suns, at b = 1 (the "
                          "overcast part is its own exact image)")}
