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
   aimed at *key suns* chosen among the requested suns (:func:`povsky.keysuns.select_key_suns`;
   one day needs 2N+1..2N+3 of them, not (N+1)^2), so each is a real, non-negative sky; every
   frame's weights are the least-squares fit of :class:`povsky.keysuns.KeySunBasis`, whose
   residual (the relative error of the frame's rendered sky) is at most ``key_tolerance``
   (default 1e-3) for every requested frame.  When the bake directory already holds a
   compatible bake its images come first and only missing suns are added
   (:func:`povsky.keysuns.extend_key_suns`), so a later request reuses every image rendered.
3. **Orders the scene does not need** (``tolerance``).  A pilot at 1/8 of the size each way and
   draft quality renders the candidate bases (key suns of order 1, 2, ... for the polynomial
   fits ``angle`` and ``solid-angle``) and exact-sky references (the CIE clear sky, eq. (9), at
   a few requested suns) and picks the lowest order whose composite's relative RMS error
   against the exact sky is within ``tolerance`` at every reference.  This is the error of the
   polynomial approximation of the sky (eq. (11)) *as this scene sees it*.
4. **A sky the scene cannot see.**  A probe render of the overcast sky at the pilot size: when
   it is black (:func:`povsky.stability.sky_visibility` ~ 0, a closed room) the plan stops with
   a PovskyError before any full-size render.

:func:`make_plan` returns a :class:`Plan` (``to_json``, ``format``); :func:`execute_plan` renders
it into the bake directory and writes a manifest that :func:`povsky.bakedir.load_bake` reads
(``"directions": "key-suns"``, ``"steering": "least-squares"``, ``"tolerance"``, ``"metric"``).
Pilot and probe renders are keyed images in the same bake directory, so they are reused too.
"""

from __future__ import annotations

import datetime as dt
import json
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from povsky import atomic
from povsky.bake import (
    MANIFEST,
    BakeContext,
    BakeOptions,
    BakeResult,
    _existing_record,
    _lock,
    basis_lights,
    ensure_images,
    manifest_data,
    prepare,
)
from povsky.direct import direct_sky_light
from povsky.directions import available, get_directions
from povsky.errors import PovskyError
from povsky.fit import MAX_ORDER, SkyPolynomial, check_order, fit_indicatrix
from povsky.frames import compass_to_math, math_to_compass
from povsky.images import read_exr
from povsky.keysuns import (
    DEFAULT_TOLERANCE,
    KeySunBasis,
    extend_key_suns,
    select_key_suns,
)
from povsky.lights import Light, basis_light, lamps_light, overcast_light
from povsky.metrics import compare
from povsky.pov.quality import Quality, get_quality
from povsky.pov.runner import JobRunner, LocalRunner
from povsky.sky import indicatrix
from povsky.stability import VISIBILITY_WARN, sky_visibility
from povsky.weights import sky_scales

__all__ = [
    "FITS",
    "INVISIBLE",
    "METRIC",
    "PILOT_QUALITY",
    "PILOT_SCALE",
    "Plan",
    "PlannedImage",
    "Request",
    "estimate_seconds",
    "execute_plan",
    "make_plan",
    "pilot_size",
    "plan_and_bake",
]

#: The pilot renders at 1/PILOT_SCALE of the bake's size each way ...
PILOT_SCALE = 8
#: ... but never narrower than this many pixels.
PILOT_MIN_WIDTH = 16
#: ... at this quality preset (no supersampling).
PILOT_QUALITY = "draft"
#: Exact-sky references of the pilot: this many of the request's suns (one tiny render each;
#: with 3 or 6 the bench missed the worst frame of a day, 11:45, sun through the south window).
PILOT_SUNS = 12
#: Reference suns are taken among frames at least this high (deg) when there are any.
PILOT_MIN_ELEVATION = 5.0
#: Candidate polynomial fits of the pilot (``povsky.fit``): the paper's and the solid-angle one.
FITS = ("angle", "solid-angle")
#: Pilot and probe renders run this many povray processes per job slot: a tiny render is
#: nearly all process start-up, which sleeps (POV-Ray 3.7 on this machine: 0.65 s wall,
#: < 0.02 s CPU), so 4x oversubscription cut the outdoor pilot from 23 s to 7 s wall.
PILOT_JOBS_FACTOR = 4
#: Highest order the pilot tries by default.
DEFAULT_MAX_ORDER = 8
#: A probe whose relative sky visibility is below this sees no sky at all.
INVISIBLE = 1e-6
#: The key-sun residual's metric (:func:`povsky.keysuns.steering_vectors` with ``sky``).
METRIC = "sky"
METRIC_TEXT = ("relative L2 error of the rendered sky L2(u) P(u . s) over the upper hemisphere "
               "(solid angle)")
#: Mean of the overcast light (1 + 2 u_z)/3 over the upper hemisphere in solid angle.
_OVERCAST_LEVEL = 2.0 / 3.0

# Render-time model when nothing comparable was measured: overhead + rate * pixels * cost.
# Measured on this project's 2-core machine (POV-Ray 3.7, bundled interior): a 40x30 draft
# image takes 0.70 s (process start, parse, pretrace), 320x240 draft 0.86 s.
_DEFAULT_OVERHEAD = 0.7
_DEFAULT_RATE = 2.1e-6  # seconds per rendered pixel at draft cost (count 40, recursion 1)
_RATE_MIN_PIXELS = 20000  # smaller renders are all overhead: no rate is measured from them


# --------------------------------------------------------------------------------------------
# the request


@dataclass(frozen=True, eq=False)
class Request:
    """What a bake is for: each frame's sun (F, 3, math frame) and cloudiness b (F,).

    ``times`` (optional, one per frame) and ``description`` only label the plan.
    """

    suns: np.ndarray
    b: np.ndarray
    times: tuple[dt.datetime, ...] | None = None
    description: str = ""

    def __post_init__(self) -> None:
        s = np.asarray(self.suns, dtype=float)
        if s.ndim == 1:
            s = s[None, :]
        if s.ndim != 2 or s.shape[1] != 3 or s.shape[0] == 0:
            raise PovskyError(f"a request needs suns of shape (F, 3), F >= 1; got {s.shape}")
        norms = np.linalg.norm(s, axis=1)
        if not np.all(np.isfinite(norms)) or np.any(norms == 0):
            raise PovskyError("a request's sun vectors must be finite and non-zero")
        s = s / norms[:, None]
        b = np.broadcast_to(np.asarray(self.b, dtype=float), (s.shape[0],)).copy()
        if np.any(~np.isfinite(b)) or np.any(b < 0) or np.any(b > 1):
            raise PovskyError("cloudiness b must be in [0, 1] (1 = clear, 0 = overcast)")
        if self.times is not None and len(self.times) != s.shape[0]:
            raise PovskyError(f"{len(self.times)} times for {s.shape[0]} frames")
        for a in (s, b):
            a.setflags(write=False)
        object.__setattr__(self, "suns", s)
        object.__setattr__(self, "b", b)
        if self.times is not None:
            object.__setattr__(self, "times", tuple(self.times))

    @classmethod
    def from_timeline(cls, timeline) -> Request:
        """The frames of a :class:`povsky.timeline.Timeline` (one day at one place)."""
        where = timeline.place_label()
        first, last = timeline.times[0], timeline.times[-1]
        text = f"{timeline.date} at {where}, {len(timeline)} frames {first:%H:%M}-{last:%H:%M}"
        return cls(timeline.suns, timeline.b, tuple(timeline.times), text)

    def __len__(self) -> int:
        return int(self.suns.shape[0])

    def frame_label(self, i: int) -> str:
        """``HH:MM`` (or ``frame i``) with the sun's azimuth and elevation."""
        az, el = math_to_compass(self.suns[i])
        when = (f"{self.times[i]:%Y-%m-%d %H:%M}" if self.times is not None
                else f"frame {i + 1}")
        return f"{when}, sun az {float(az):.1f} el {float(el):.1f}"

    def summary(self) -> dict:
        b = self.b
        out = {"frames": len(self), "description": self.description,
               "b_min": float(b.min()), "b_max": float(b.max()),
               "clear_frames": int(np.count_nonzero(b > 0)),
               "cloudy_frames": int(np.count_nonzero(b < 1))}
        if self.times is not None:
            out["first"] = self.times[0].isoformat(timespec="minutes")
            out["last"] = self.times[-1].isoformat(timespec="minutes")
        return out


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
        }

    def manifest_section(self) -> dict:
        """The ``plan`` section of the manifest: what the basis was planned for."""
        out: dict = {"mode": self.mode, "key_tolerance": self.key_tolerance,
                     "tolerance": self.tolerance,
                     "request": self.request.summary() if self.request is not None else None,
                     "residual_max": (self.residual or {}).get("max"),
                     "left_out": self.left_out}
        if self.pilot is not None:
            out["pilot"] = {k: self.pilot[k] for k in ("size", "quality", "chosen", "orders")
                            if k in self.pilot}
        return out

    def format(self) -> str:
        """A human-readable account of the plan (``povsky plan``)."""
        return format_plan(self)

    def summary(self) -> str:
        """One line: how many images, how many to render, against the complete basis."""
        kinds = [im.kind for im in self.images]
        parts = [f"{kinds.count('sky')} sky"] + [k for k in ("overcast", "lamps") if k in kinds]
        order = f"order {self.order} ({self.fit} fit)" if "sky" in kinds else "no sky basis"
        left = "; ".join(item["what"] for item in self.left_out) or "nothing"
        return (f"plan ({self.mode}, {order}): {len(self.images)} images ("
                f"{', '.join(parts)}; {len(self.to_render)} to render) instead of the complete "
                f"basis's {self.full_basis.get('images')}; left out: {left}")


# --------------------------------------------------------------------------------------------
# helpers


def pilot_size(size: tuple[int, int], scale: int = PILOT_SCALE) -> tuple[int, int]:
    """The pilot's image size: ``size / scale`` each way, at least PILOT_MIN_WIDTH wide."""
    if scale < 1:
        raise PovskyError(f"the pilot scale must be a whole number >= 1, got {scale}")
    width, height = size
    w = max(PILOT_MIN_WIDTH, round(width / scale))
    w = min(w, width)
    h = max(1, round(w * height / width))
    return int(w), int(h)


def _polynomial(ctx: BakeContext, order: int, fit: str) -> SkyPolynomial:
    return fit_indicatrix(lambda t: indicatrix(ctx.sky, t), order, fit)


def _table(direction_set: str, order: int) -> np.ndarray | None:
    if order not in available().get(direction_set, ()):
        return None
    return get_directions(direction_set, order)


def _with_order(ctx: BakeContext, order: int, fit: str, directions: str | None) -> BakeContext:
    """``ctx`` for another order and fit (the image keys do not depend on either)."""
    options = replace(ctx.options, order=order, fit=fit, directions=directions)
    table = _table(options.direction_set, order)
    return replace(ctx, options=options, polynomial=_polynomial(ctx, order, fit),
                   directions=np.zeros((0, 3)) if table is None else table)


def _prepare(scene: Path, options: BakeOptions) -> BakeContext:
    """:func:`povsky.bake.prepare` for any order 0..MAX_ORDER (key suns need no table)."""
    order = check_order(options.order)
    if _table(options.direction_set, order) is not None:
        return prepare(scene, options)
    if options.directions is not None and options.directions not in available():
        get_directions(options.directions, order)  # the error names what is available
    ctx = prepare(scene, replace(options, order=2, directions=None))
    return _with_order(ctx, order, options.fit, options.directions)


def _pilot_context(ctx: BakeContext, scale: int) -> BakeContext:
    """The bake's context at the pilot's size and quality (same directory and SDL)."""
    options = replace(ctx.options, size=pilot_size(ctx.options.size, scale),
                      quality=get_quality(PILOT_QUALITY))
    return replace(ctx, options=options)


def _load_images(ctx: BakeContext, records: Sequence[dict]) -> np.ndarray:
    return np.stack([read_exr(ctx.directory / r["file"]) for r in records]).astype(np.float64)


def _cost_factor(quality: Quality) -> float:
    """Relative cost of a pixel: radiosity count x recursion (draft = 1)."""
    r = quality.radiosity
    return max(float(r.get("count", 40)), 1.0) * max(float(r.get("recursion_limit", 1)), 1.0) \
        / 40.0


def _read_records(ctx: BakeContext) -> list[dict]:
    out = []
    if not ctx.image_dir.is_dir():
        return out
    for path in ctx.image_dir.glob("*.json"):
        try:
            rec = json.loads(path.read_text())
            seconds = float(rec["seconds"])
        except (OSError, ValueError, KeyError, TypeError):
            continue
        if seconds > 0 and isinstance(rec.get("size"), list) and isinstance(
                rec.get("quality"), dict):
            out.append(rec)
    return out


def _pixels(size, quality: dict) -> float:
    return float(size[0]) * float(size[1]) * float(quality.get("supersample", 1)) ** 2


def estimate_seconds(ctx: BakeContext) -> tuple[float, str]:
    """Seconds per image at the context's size and quality, and where the figure comes from.

    Measured records (``images/*.json``) at this size and quality: their median.  Otherwise
    ``overhead + rate * pixels``: the overhead from the quickest render recorded (a pilot
    image is nearly all overhead), the rate from records of at least 20000 pixels (at this
    quality, else scaled by radiosity count x recursion), else this project's 2-core default.
    """
    quality = ctx.options.quality.as_dict()
    size = list(ctx.options.size)
    records = _read_records(ctx)
    same = [r["seconds"] for r in records if r["size"] == size and r["quality"] == quality]
    if same:
        return float(np.median(same)), (f"measured: median of {len(same)} renders at "
                                        f"{size[0]}x{size[1]} {ctx.options.quality.name}")
    pixels = _pixels(size, quality)
    factor = _cost_factor(ctx.options.quality)
    overhead = min((r["seconds"] for r in records), default=_DEFAULT_OVERHEAD)
    rates, source = [], ""
    big = [r for r in records if _pixels(r["size"], r["quality"]) >= _RATE_MIN_PIXELS]
    for r in big:
        if r["quality"] != quality:
            continue
        rates.append(max(r["seconds"] - overhead, 0.0) / _pixels(r["size"], r["quality"]))
    if rates:
        source = f"scaled by pixel count from {len(rates)} renders at {ctx.options.quality.name}"
    else:
        for r in big:
            q = Quality(str(r["quality"].get("name")), dict(r["quality"].get("radiosity", {})),
                        int(r["quality"].get("supersample", 1)))
            rate = max(r["seconds"] - overhead, 0.0) / _pixels(r["size"], r["quality"])
            rates.append(rate * factor / _cost_factor(q))
        if rates:
            source = f"rough: scaled from {len(rates)} renders at other settings"
    if rates:
        rate = float(np.median(rates))
    else:
        rate = _DEFAULT_RATE * factor
        source = ("rough: overhead of the pilot renders + a default rate" if records
                  else "rough default (nothing rendered yet in this bake directory)")
    return overhead + rate * pixels, source


def _estimate(ctx: BakeContext, n_render: int, n_total: int) -> dict:
    per, source = estimate_seconds(ctx)
    jobs = max(1, ctx.options.jobs or os.cpu_count() or 1)
    waves = math.ceil(n_render / jobs) if n_render else 0
    return {"images": n_total, "to_render": n_render, "reused": n_total - n_render,
            "seconds_per_image": round(per, 3), "source": source, "jobs": jobs,
            "cpu_seconds": round(per * n_render, 2), "wall_seconds": round(per * waves, 2)}


def _record_cached(ctx: BakeContext, key: str) -> bool:
    return _existing_record(ctx, key) is not None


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
    table = _table(ctx.options.direction_set, ctx.options.order)
    if table is None:
        n = _full_basis_count(ctx, ctx.options.order)
        return _estimate(ctx, n, n) | {"directions": None}
    lights = basis_lights(replace(ctx, directions=table))
    n_render = sum(not _record_cached(ctx, ctx.key(light)) for light in lights)
    return _estimate(ctx, n_render, len(lights)) | {"directions": ctx.options.direction_set}


# --------------------------------------------------------------------------------------------
# probe and pilot


def _probe(pctx: BakeContext, runner: JobRunner | None) -> dict:
    """Render the overcast sky at the pilot size; stop when the scene sees no sky at all."""
    (record,), timings = ensure_images(pctx, [overcast_light()], runner,
                                       what="sky visibility probe")
    image = read_exr(pctx.directory / record["file"])
    level = sky_visibility(image.reshape(1, -1))
    relative = level / _OVERCAST_LEVEL
    width, height = pctx.options.size
    out = {"probe": f"overcast sky at {width}x{height} {pctx.options.quality.name}",
           "mean_level": level, "relative": relative, "key": record["key"],
           "rendered": bool(timings["rendered"]), "seconds": float(record["seconds"])}
    if relative < INVISIBLE:
        raise PovskyError(
            f"{pctx.scene}: the camera's scene cannot see the sky at all: a {width}x{height} "
            f"probe lit by the overcast sky is black (sky visibility {relative:.2g}, "
            f"below {INVISIBLE:g}), so every basis image would be black too. Is the room "
            "closed (no window, or glass that blocks radiosity)? Nothing was rendered at full "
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


class _Pilot:
    """The pilot: exact-sky references and candidate bases rendered small (keyed, reused)."""

    def __init__(self, ctx: BakeContext, request: Request, active: np.ndarray,
                 clear: np.ndarray, key_tolerance: float, scale: int, n_suns: int,
                 runner: JobRunner | None) -> None:
        self.start = time.perf_counter()
        self.ctx, self.request, self.runner = ctx, request, runner
        self.key_tolerance = key_tolerance
        self.pctx = _pilot_context(ctx, scale)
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
        self.reference = _load_images(self.pctx, records)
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
            poly = _polynomial(self.ctx, order, fit)
            kb = select_key_suns(poly, self.suns, self.key_tolerance, sky=self.ctx.sky)
            candidates.append((fit, kb, [basis_light(self.ctx.sky, poly, d)
                                         for d in kb.directions]))
        records = self._render([light for c in candidates for light in c[2]],
                               f"pilot: order {order} bases")
        images = _load_images(self.pctx, records)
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


def _manifest_order_fit(ctx: BakeContext) -> tuple[int, str] | None:
    """(order, fit) of the bake directory's manifest, if it is for this scene and settings."""
    try:
        sky = json.loads((ctx.directory / MANIFEST).read_text())["sky"]
        order, fit = int(sky["order"]), str(sky["fit"])
        check_order(order)
    except (OSError, ValueError, KeyError, TypeError, PovskyError):
        return None
    if sky.get("model") != ctx.options.sky or fit not in FITS or order < 1:
        return None
    probe = _with_order(ctx, order, fit, None)
    return (order, fit) if _base_manifest(probe) is not None else None


# --------------------------------------------------------------------------------------------
# the plan itself


def _base_manifest(ctx: BakeContext) -> dict | None:
    """The bake directory's manifest if every image in it is intact and would have the same
    key under ``ctx`` (same scene, size, quality, polynomial): its images can be kept."""
    try:
        manifest = json.loads((ctx.directory / MANIFEST).read_text())
        sky = manifest["sky"]
        if (sky.get("model") != ctx.options.sky or sky.get("fit") != ctx.options.fit
                or int(sky.get("order")) != ctx.options.order):
            return None
        legendre = np.asarray(sky["legendre"], dtype=float)
        if legendre.shape != ctx.polynomial.legendre.shape or not np.allclose(
                legendre, ctx.polynomial.legendre, rtol=1e-12, atol=1e-14):
            return None
        for image in manifest["images"]:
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
    return manifest


def _key_reason(request: Request, frame: int, k: int, n: int, tol: float) -> str:
    return (f"key sun {k + 1} of {n}: the sun of {request.frame_label(frame)}; with the other "
            f"key suns it reproduces every requested frame's sky to {tol:g}")


def make_plan(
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
            raise PovskyError(f"--tolerance: expected a number, got {tolerance!r}") from None
        if not (math.isfinite(tolerance) and 0 < tolerance < 10):
            raise PovskyError("--tolerance: the relative RMS error against the exact sky must "
                              f"be a number above 0 (e.g. 0.1 for 10 %), got {tolerance}")
        if request is None:
            raise PovskyError("--tolerance needs a request to plan for (--date, --lat, ...)")
    max_order = check_order(max_order)
    if max_order < 1:
        raise PovskyError("--max-order: expected an order from 1 to 12")
    ctx = prepare(scene, options) if full or request is None else _prepare(scene, options)
    pctx = _pilot_context(ctx, pilot_scale)
    if runner is None and probe:
        runner = LocalRunner(PILOT_JOBS_FACTOR * (options.jobs or os.cpu_count() or 1))
    notes: list[str] = []
    visibility = None
    pilot = None

    if full or request is None:
        if probe:
            lock = _lock(ctx.directory)
            try:
                visibility = _probe(pctx, runner)
            finally:
                lock.release()
        return _finish(_full_plan(scene, ctx, request), start, visibility, notes, key_tolerance,
                       None)

    clear, overcast = sky_scales(ctx.sky, request.suns, request.b)
    active = np.nonzero(clear > 0)[0]
    cloudy = np.nonzero(overcast > 0)[0]
    chosen_order, chosen_fit = ctx.options.order, ctx.options.fit
    plan = None
    lock = _lock(ctx.directory)
    try:
        if probe:
            visibility = _probe(pctx, runner)
        if tolerance is not None and active.size:
            use = tuple(fits) if fits is not None else tuple(
                dict.fromkeys((ctx.options.fit, *FITS)))
            run = _Pilot(ctx, request, active, clear, key_tolerance, pilot_scale, pilot_suns,
                         runner)
            chosen = run.search(tolerance, use, max_order)
            plan_notes: list[str] = []
            plan = _request_plan(scene, _with_order(ctx, chosen["order"], chosen["fit"], None),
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
                    extended = _request_plan(scene, _with_order(ctx, *held, None), request,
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
        ctx = _with_order(ctx, chosen_order, chosen_fit, directions)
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
    plan.estimate = _estimate(plan.ctx, len(plan.to_render), len(plan.images))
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
            table = _table(ctx.options.direction_set, N)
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


# --------------------------------------------------------------------------------------------
# baking a plan


def execute_plan(plan: Plan, runner: JobRunner | None = None) -> BakeResult:
    """Render the plan's missing images and write the manifest (atomically, when complete)."""
    ctx = plan.ctx
    lock = _lock(ctx.directory)
    try:
        records, timings = ensure_images(ctx, [im.light for im in plan.images], runner)
        manifest = manifest_data(ctx, records, sky=plan.sky,
                                 extra={"plan": plan.manifest_section()})
        atomic.write_json(ctx.directory / MANIFEST, manifest)
    finally:
        lock.release()
    return BakeResult(ctx.directory, manifest, timings)


def plan_and_bake(scene: Path, options: BakeOptions, request: Request | None = None,
                  runner: JobRunner | None = None, **plan_options) -> tuple[Plan, BakeResult]:
    """:func:`make_plan` then :func:`execute_plan` (what ``povsky bake``/``animate`` run)."""
    plan = make_plan(scene, options, request, runner=runner, **plan_options)
    return plan, execute_plan(plan, runner)


# --------------------------------------------------------------------------------------------
# text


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
    est = plan.estimate
    lines.append(f"images ({len(plan.images)}: {est['to_render']} to render, {est['reused']} "
                 "already rendered):")
    for im in plan.images:
        d = im.to_dict(req)
        where = (f"az {d['azimuth']:6.1f} el {d['elevation']:5.1f}" if im.kind == "sky"
                 else " " * 19)
        state = "reuse " if im.cached else "render"
        lines.append(f"  {im.kind:8s} {where}  {state}  {im.reason}")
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
