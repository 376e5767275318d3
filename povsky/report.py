"""``povsky report``: how far a composite is from the truth, why, and what it costs.

For every sky order N and quality preset q the report bakes the scene (reusing finished
images), composes a set of suns under three skies -- the CIE clear sky of eq. (9) (``b = 1``),
a partly cloudy mix (``b = 0.5`` by default, section 4.4) and the overcast sky of eq. (8)
(``b = 0``) -- and compares the composites with direct POV-Ray renders.  The error is split
into its three sources (section names are the JSON key prefixes):

``linearity``
    composite (order N, quality q) vs a direct render of the *same* polynomial sky
    (``poly:N``, quality q): what the weighted sum of images loses against rendering the
    summed light (eqs. 1-4; half-float storage, radiosity decisions).
``sky_fit``
    direct ``poly:N`` render vs direct exact-sky render, both at quality q: the polynomial
    approximation of the indicatrix L3 (eq. 11 and its higher-order analogues).
``noise``
    direct exact render at quality q vs at the best quality of the run: render noise of the
    preset (a lower bound: the best preset is noisy too; 0 at the best quality itself).
``total``
    composite (N, q) vs the direct exact render at the best quality.
``same_quality``
    composite (N, q) vs the direct exact render at quality q (linearity + sky fit).

and separately ``overcast_fit``: the paper's v0 fit of the overcast sky inside the steerable
basis (section 4.4; :func:`povsky.steering.overcast_fit`) against the exact extra overcast
image, from the same basis images, at ``b = 0`` and the partly cloudy ``b``.

Every comparison gives the metrics of :func:`povsky.metrics.compare` (``rel_rms``,
``psnr_db``, ``max_abs``, ``share_over_1pct``, ``share_over_5pct``); JSON keys are
``<source>_<metric>``.  Infinite values (PSNR of identical images) are written as ``null``.

Bake directory layout: one bake directory per quality, ``<out>/bakes/<quality>/``.  Images are
keyed by their light definition (``povsky.bake``), so one directory holds the basis images of
every order, the overcast image (identical for every order, rendered once) and every direct
render at that quality, and re-running renders nothing new.  ``manifest.json`` describes one
bake, so the report bakes the orders one after the other, loads each bake right after baking
it, and keeps a copy ``manifest-o<N>.json`` per order; ``manifest.json`` itself is left at
the last order baked (``povsky bake SCENE --order N --quality q --size WxH --out
<out>/bakes/q`` rewrites it for order N without rendering anything).

Timings: a bake costs the **sum of its images' render seconds** (``seconds`` in each image
record: one single-threaded povray process per image, several in parallel), which is the
same on a re-run that reuses everything; the wall time of this run's bake call is reported
too (``bake_wall_seconds``).  A direct render costs its record's render seconds (the mean
over the exact-sky renders at that quality, rendered under the same parallelism as the basis
images).  Composing is timed here: image weights plus ``weights @ basis`` for a day of
``frames`` suns from the loaded basis (best of three).  The end-to-end day ratio is
``(bake + basis load + frames x compose) / (frames x direct render)``: below 1 the bake wins;
``day_speedup`` is its inverse.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime as dt
import io
import math
import os
import platform
import shutil
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from povsky import __version__, atomic
from povsky.bake import BakeOptions, bake, ensure_images, locked, prepare
from povsky.bakedir import Bake, load_bake
from povsky.compose import compose_chunks, compose_frames
from povsky.direct import direct_sky_light
from povsky.errors import PovskyError
from povsky.frames import compass_to_math
from povsky.images import read_exr
from povsky.lights import Light
from povsky.metrics import compare
from povsky.pov.quality import PRESETS, get_quality
from povsky.pov.runner import JobRunner, povray_version
from povsky.report_figures import error_vs_time_plot, side_by_side
from povsky.stability import (
    HALF_EPS,
    HALF_MIN_NORMAL,
    NOISE_FLOOR,
    SWEEP_ELEVATIONS,
    VISIBILITY_WARN,
    composite_negativity,
    format_stability,
    sky_visibility,
    stability_report,
)
from povsky.weights import image_weights

__all__ = [
    "DEFAULT_SUNS",
    "METRICS",
    "SOURCES",
    "ReportOptions",
    "default_report_dir",
    "parse_orders",
    "parse_qualities",
    "parse_suns",
    "day_suns",
    "negativity_sweep",
    "scene_stability",
    "run_report",
    "run_stability",
    "format_report_md",
    "format_stability_md",
]

#: Default suns (compass azimuth east of north, elevation), degrees: a low sun in the south-east,
#: a mid sun south-south-west, a high sun in the west-south-west, a morning sun in the east.
DEFAULT_SUNS: tuple[tuple[float, float], ...] = ((135.0, 4.0), (200.0, 35.0), (250.0, 65.0),
                                                 (80.0, 20.0))
#: The metrics of :func:`povsky.metrics.compare` that the report keeps, in column order.
METRICS = ("rel_rms", "psnr_db", "max_abs", "share_over_1pct", "share_over_5pct")
#: Error sources of a composite (JSON key prefixes), in column order.
SOURCES = ("linearity", "sky_fit", "noise", "total", "same_quality")
_COMPOSITE_SOURCES = ("linearity", "sky_fit", "total", "same_quality")
#: Azimuth step (deg) and cloudiness values of the negativity sweep over the real basis.
SWEEP_AZIMUTH_STEP = 15.0
SWEEP_BS = (0.0, 0.5, 1.0)
_QUALITY_RANK = {name: i for i, name in enumerate(PRESETS)}

Log = Callable[[str], None]


# --------------------------------------------------------------------------------------------
# options and parsing
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ReportOptions:
    """What ``povsky report`` measures.

    ``base`` carries the render settings shared by every bake and direct render (size, sky
    model, fit, lights, frame axes, jobs, library paths, quiet); its ``quality``, ``order``,
    ``overcast`` and ``out`` are set by the report (``overcast`` is always ``"image"``: the
    v0 fit is evaluated from the same images by dropping the overcast column).
    """

    orders: tuple[int, ...] = (1, 2, 3, 4)
    qualities: tuple[str, ...] = ("draft", "medium", "final")
    suns: tuple[tuple[float, float], ...] = DEFAULT_SUNS
    partly_cloudy: float = 0.5
    frames: int = 48
    out: Path | None = None
    base: BakeOptions = field(default_factory=BakeOptions)

    def __post_init__(self) -> None:
        if not self.orders:
            raise PovskyError("--orders: give at least one order")
        if not self.qualities:
            raise PovskyError("--qualities: give at least one quality preset")
        if not self.suns:
            raise PovskyError("--suns: give at least one sun")
        for q in self.qualities:
            get_quality(q)  # a clear error for an unknown preset
        if not 0.0 < self.partly_cloudy < 1.0:
            raise PovskyError(f"--partly-cloudy: b must be strictly between 0 and 1, got "
                              f"{self.partly_cloudy}")
        if self.frames < 1:
            raise PovskyError("--frames: expected a whole number >= 1")

    @property
    def best_quality(self) -> str:
        """The best preset of the run (``final`` > ``medium`` > ``draft``)."""
        return max(self.qualities, key=lambda q: _QUALITY_RANK.get(q, -1))

    @property
    def skies(self) -> tuple[tuple[str, float], ...]:
        """``(name, b)`` of the three skies compared: clear, partly cloudy, overcast."""
        return (("clear", 1.0), ("partly", float(self.partly_cloudy)), ("overcast", 0.0))


def default_report_dir(scene: Path) -> Path:
    """``SCENE.report/`` beside the scene."""
    scene = Path(scene)
    return scene.with_name(scene.stem + ".report")


def parse_orders(text: str) -> tuple[int, ...]:
    """``"1,2,3,4"`` -> (1, 2, 3, 4); orders 1..6, no duplicates."""
    try:
        orders = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise PovskyError(f"--orders: expected whole numbers such as 1,2,3,4; got {text!r}"
                          ) from None
    if not orders or any(not 1 <= o <= 6 for o in orders) or len(set(orders)) != len(orders):
        raise PovskyError(f"--orders: expected distinct orders from 1 to 6; got {text!r}")
    return orders


def parse_qualities(text: str) -> tuple[str, ...]:
    """``"draft,medium"`` -> ("draft", "medium"), each a known preset, no duplicates."""
    names = tuple(v.strip() for v in text.split(",") if v.strip())
    bad = [n for n in names if n not in PRESETS]
    if not names or bad or len(set(names)) != len(names):
        raise PovskyError(f"--qualities: expected distinct presets from {', '.join(PRESETS)}; "
                          f"got {text!r}")
    return names


def parse_suns(text: str) -> tuple[tuple[float, float], ...]:
    """``"135,4;200,35"`` -> ((135, 4), (200, 35)): azimuth east of north, elevation 0..90."""
    suns = []
    for item in (v.strip() for v in text.split(";")):
        if not item:
            continue
        try:
            az, el = (float(v) for v in item.split(","))
        except ValueError:
            raise PovskyError(f"--suns: expected AZ,EL;AZ,EL... in degrees, e.g. "
                              f"135,4;250,65; got {item!r}") from None
        if not (math.isfinite(az) and math.isfinite(el) and 0.0 <= el <= 90.0):
            raise PovskyError(f"--suns: elevation {el} is outside [0, 90] (a sun below the "
                              f"horizon has a black sky to compare)")
        suns.append((az % 360.0, el))
    if not suns:
        raise PovskyError(f"--suns: no sun in {text!r}")
    return tuple(suns)


def day_suns(frames: int) -> np.ndarray:
    """A synthetic day of ``frames`` suns (math frame): azimuth 60 -> 300 deg, elevation
    ``2 + 63 sin(pi t)`` deg; used to time the compositor."""
    t = (np.arange(frames) + 0.5) / frames
    return compass_to_math(60.0 + 240.0 * t, 2.0 + 63.0 * np.sin(np.pi * t))


def negativity_sweep(elevations: Sequence[float] = SWEEP_ELEVATIONS,
                     azimuth_step: float = SWEEP_AZIMUTH_STEP,
                     bs: Sequence[float] = SWEEP_BS) -> tuple[np.ndarray, np.ndarray, list]:
    """Suns (F, 3), b (F,) and ``(elevation, azimuth, b)`` per frame of the negativity sweep:
    every elevation x every azimuth step x every b (b outermost)."""
    azimuths = np.arange(0.0, 360.0, float(azimuth_step))
    labels = [(float(el), float(az), float(b)) for b in bs for el in elevations
              for az in azimuths]
    el = np.array([x[0] for x in labels])
    az = np.array([x[1] for x in labels])
    return compass_to_math(az, el), np.array([x[2] for x in labels]), labels


# --------------------------------------------------------------------------------------------
# small helpers
# --------------------------------------------------------------------------------------------


def _stderr_log(quiet: bool) -> Log:
    def log(message: str) -> None:
        if not quiet:
            print(f"povsky report: {message}", file=sys.stderr, flush=True)

    return log


def _clean(value: object) -> object:
    """JSON-ready: numpy scalars to Python, non-finite floats to None, recursively."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, Path):
        return str(value)
    return value


def _metrics(prefix: str, stats: dict) -> dict:
    return {f"{prefix}_{m}": float(stats[m]) for m in METRICS}


def _mean(values: Sequence[float]) -> float | None:
    """Mean of the finite values (None if there are none)."""
    vals = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    return float(np.mean(vals)) if vals else None


def _aggregate(cases: Sequence[dict], prefixes: Sequence[str]) -> dict:
    """Mean over the cases of every ``<prefix>_<metric>``, and ``<prefix>_rel_rms_max``.

    PSNR is averaged over the cases whose images differ (identical images: infinite PSNR).
    """
    out: dict = {}
    for p in prefixes:
        for m in METRICS:
            out[f"{p}_{m}"] = _mean([c.get(f"{p}_{m}") for c in cases])
        rel = [c[f"{p}_rel_rms"] for c in cases if c.get(f"{p}_rel_rms") is not None]
        out[f"{p}_rel_rms_max"] = max(rel) if rel else None
    return out


def _machine(jobs: int | None) -> dict:
    return {"platform": platform.platform(), "machine": platform.machine(),
            "processor": platform.processor() or None, "cpu_count": os.cpu_count(),
            "python": platform.python_version(), "povray_version": povray_version(),
            "povsky_version": __version__, "jobs": jobs or os.cpu_count()}


def _now() -> str:
    return dt.datetime.now().astimezone().isoformat(timespec="seconds")


def _write_csv(path: Path, rows: Sequence[dict]) -> None:
    keys: list[str] = []
    for row in rows:
        keys.extend(k for k in row if k not in keys)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=keys, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in keys})
    atomic.write_text(path, buffer.getvalue())


def _quality_options(options: ReportOptions, out: Path, quality: str, order: int) -> BakeOptions:
    return dataclasses.replace(options.base, quality=get_quality(quality), order=order,
                               overcast="image", out=out / "bakes" / quality)


# --------------------------------------------------------------------------------------------
# direct renders
# --------------------------------------------------------------------------------------------

DirectKey = tuple[str, int, float]  # ("exact" | "poly:N", sun index, b)


def _direct_lights(options: ReportOptions, bake_options: BakeOptions, exact_only: bool
                   ) -> dict[DirectKey, Light]:
    """Every direct light of one quality, keyed ``(kind, sun index, b)``.

    ``poly:N`` at ``b = 0`` is the overcast sky alone, the same light (and so the same image)
    as the exact overcast render.
    """
    lights: dict[DirectKey, Light] = {}
    for i, sun in enumerate(options.suns):
        for sky_name, b in options.skies:
            kind = "overcast" if b == 0.0 else "clear"
            light = direct_sky_light(bake_options, kind, sun, b)
            lights[("exact", i, b)] = dataclasses.replace(
                light, label=f"exact {sky_name} sun {sun[0]:g},{sun[1]:g}")
            if exact_only:
                continue
            for n in options.orders:
                if b == 0.0:
                    lights[(f"poly:{n}", i, b)] = lights[("exact", i, b)]
                    continue
                light = direct_sky_light(bake_options, f"poly:{n}", sun, b)
                lights[(f"poly:{n}", i, b)] = dataclasses.replace(
                    light, label=f"poly:{n} {sky_name} sun {sun[0]:g},{sun[1]:g}")
    return lights


@dataclass
class _Directs:
    """The direct renders of one quality: image paths and records by key, and timings."""

    paths: dict[DirectKey, Path] = field(default_factory=dict)
    records: dict[DirectKey, dict] = field(default_factory=dict)
    steps: list[dict] = field(default_factory=list)
    _cache: dict[Path, np.ndarray] = field(default_factory=dict)

    def image(self, key: DirectKey) -> np.ndarray:
        path = self.paths[key]
        if path not in self._cache:
            self._cache[path] = read_exr(path, what="direct render")
        return self._cache[path]

    def exact_seconds(self) -> float:
        secs = [r["seconds"] for k, r in self.records.items() if k[0] == "exact"]
        return float(np.mean(secs)) if secs else float("nan")


def _render_directs(scene: Path, options: ReportOptions, out: Path, quality: str,
                    directs: _Directs, exact_only: bool, runner: JobRunner | None,
                    log: Log) -> None:
    bake_options = _quality_options(options, out, quality, max(options.orders))
    lights = _direct_lights(options, bake_options, exact_only)
    unique = list({id(v): v for v in lights.values()}.values())
    what = "ground truth" if exact_only else "direct renders"
    log(f"{what} at {quality}: {len(unique)} renders "
        f"({len(options.suns)} suns x clear/partly b={options.partly_cloudy:g}/overcast"
        f"{'' if exact_only else ', exact and poly:N'})")
    ctx = prepare(scene, bake_options)
    with locked(ctx.directory):
        records, timings = ensure_images(ctx, unique, runner, what=f"{what} ({quality})")
    by_id = {id(light): rec for light, rec in zip(unique, records, strict=True)}
    for key, light in lights.items():
        rec = by_id[id(light)]
        directs.records[key] = rec
        directs.paths[key] = ctx.directory / rec["file"]
    directs.steps.append({"what": what, "renders": len(unique), "rendered": timings["rendered"],
                          "reused": timings["reused"],
                          "wall_seconds": float(timings["wall_seconds"])})
    log(f"{what} at {quality}: {timings['rendered']} rendered, {timings['reused']} reused, "
        f"{timings['wall_seconds']:.1f} s")


# --------------------------------------------------------------------------------------------
# one bake: compose, compare, time
# --------------------------------------------------------------------------------------------


def _composite(bake_: Bake, basis: np.ndarray, weights: np.ndarray) -> np.ndarray:
    return next(compose_frames(basis, weights, bake_.height, bake_.width))


def _time_compose(bake_: Bake, basis: np.ndarray, frames: int, repeats: int = 3) -> float:
    """Seconds per frame: weights + ``weights @ basis`` for a day of ``frames``.

    The best of ``repeats`` timed runs after one untimed warm-up (BLAS start-up, page faults).
    """
    suns = day_suns(frames)
    best = math.inf
    for _first, _block in compose_chunks(basis, bake_.weights(suns[:1], 1.0, lamps_gain=0.0)):
        pass
    for _ in range(repeats):
        start = time.perf_counter()
        w = bake_.weights(suns, 1.0, lamps_gain=0.0)
        for _first, _block in compose_chunks(basis, w):
            pass
        best = min(best, time.perf_counter() - start)
    return best / frames


def scene_stability(bake_: Bake, basis: np.ndarray | None = None) -> dict:
    """Negative composites of the real basis over :func:`negativity_sweep`, and
    :func:`povsky.stability.sky_visibility`.

    Composed sky-only (lamps gain 0).  ``min_relative_over_floor`` is how deep the most
    negative pixel goes in units of the half-float floor (``max(0, -min_relative) /
    NOISE_FLOOR``: 0 when no pixel is negative, above 1 deeper than half-float noise
    explains); ``min_noise_ratio_over_half_eps`` likewise for :func:`composite_negativity`'s
    ``min_noise_ratio`` and ``HALF_EPS``.  ``worst_sun`` is the sweep frame of
    ``min_relative`` (the darkest pixel relative to its frame when none is negative).  A
    planned (key-sun) bake is swept only over the frames it represents (its coverage).
    """
    basis = bake_.load_basis() if basis is None else basis
    suns, bs, labels = negativity_sweep()
    covered = len(labels)
    if getattr(bake_, "planned", False):  # a key-sun bake: only the frames it represents
        ok = np.asarray(bake_.coverage(suns, bs)["ok"], dtype=bool)
        suns, bs = suns[ok], bs[ok]
        labels = [x for x, keep in zip(labels, ok, strict=True) if keep]
        covered = len(labels)
    weights = (bake_.weights(suns, bs, lamps_gain=0.0) if covered
               else np.zeros((0, bake_.n_images)))
    neg = composite_negativity(basis, weights)
    worst = labels[neg["worst_frame"]] if neg["worst_frame"] >= 0 else None
    spec = bake_.spec
    visibility = sky_visibility(basis, spec)
    level = sky_visibility(basis[: spec.n_sky_images])
    notes = []
    if visibility < VISIBILITY_WARN:
        notes.append(f"the scene barely sees the sky (visibility {visibility:.2g} < "
                     f"{VISIBILITY_WARN:g})")
    if level < 100 * HALF_MIN_NORMAL:
        notes.append(f"mean basis level {level:.2g} is near the half-float subnormal range")
    return {
        "negativity": neg,
        "worst_sun": None if worst is None else {"elevation": worst[0], "azimuth": worst[1],
                                                 "b": worst[2]},
        "min_relative_over_floor": max(0.0, -neg["min_relative"]) / NOISE_FLOOR,
        "min_noise_ratio_over_half_eps": max(0.0, -neg["min_noise_ratio"]) / HALF_EPS,
        "sweep": {"elevations": list(SWEEP_ELEVATIONS), "azimuth_step": SWEEP_AZIMUTH_STEP,
                  "b": list(SWEEP_BS), "frames": covered},
        "sky_visibility": visibility,
        "basis_level": level,
        "notes": notes,
    }


def _analyse(options: ReportOptions, quality: str, order: int, bake_: Bake,
             directs: dict[str, _Directs], best: str) -> tuple[list[dict], list[dict], dict]:
    """Cases (composite errors) and overcast-fit cases of one bake, and the worst clear sun."""
    basis = bake_.load_basis()
    here, truth = directs[quality], directs[best]
    cases: list[dict] = []
    for i, sun in enumerate(options.suns):
        s = compass_to_math(*sun)[None]
        for sky_name, b in options.skies:
            comp = _composite(bake_, basis, bake_.weights(s, b, lamps_gain=0.0))
            poly = here.image((f"poly:{order}", i, b))
            exact = here.image(("exact", i, b))
            case = {"quality": quality, "order": order, "sun": i, "azimuth": sun[0],
                    "elevation": sun[1], "sky": sky_name, "b": b}
            case |= _metrics("linearity", compare(comp, poly))
            case |= _metrics("sky_fit", compare(poly, exact))
            case |= _metrics("total", compare(comp, truth.image(("exact", i, b))))
            case |= _metrics("same_quality", compare(comp, exact))
            cases.append(case)
    # the paper's v0: the overcast sky fitted inside the steerable basis (no overcast column)
    spec_v0 = dataclasses.replace(bake_.spec, overcast_image=False)
    keep = [k for k, kind in enumerate(bake_.kinds) if kind != "overcast"]
    basis_v0 = np.ascontiguousarray(basis[keep])
    fit_cases: list[dict] = []
    for i, sun in enumerate(options.suns):
        s = compass_to_math(*sun)[None]
        for sky_name, b in options.skies:
            if b == 1.0:
                continue
            comp = _composite(bake_, basis, bake_.weights(s, b, lamps_gain=0.0))
            comp_v0 = _composite(bake_, basis_v0, image_weights(spec_v0, s, b, lamps_gain=0.0))
            exact = here.image(("exact", i, b))
            case = {"quality": quality, "order": order, "sun": i, "azimuth": sun[0],
                    "elevation": sun[1], "sky": sky_name, "b": b}
            case |= _metrics("overcast_fit", compare(comp_v0, comp))
            case |= _metrics("overcast_fit_vs_direct", compare(comp_v0, exact))
            case |= _metrics("overcast_image_vs_direct", compare(comp, exact))
            fit_cases.append(case)
    clear = [c for c in cases if c["sky"] == "clear"]
    worst = max(clear, key=lambda c: c["total_rel_rms"])
    return cases, fit_cases, {"worst_clear_sun": worst["sun"],
                              "overcast_fit_sky_rel_rms": spec_v0.overcast_relative_rms}


def _side_by_side(options: ReportOptions, out: Path, bake_: Bake, order: int, sun_index: int,
                  truth: _Directs, scene: Path) -> Path:
    sun = options.suns[sun_index]
    s = compass_to_math(*sun)[None]
    comp = _composite(bake_, bake_.load_basis(), bake_.weights(s, 1.0, lamps_gain=0.0))
    direct = truth.image(("exact", sun_index, 1.0))
    path = out / f"side_by_side_o{order}.png"
    side_by_side(direct, comp, path,
                 f"{scene.name}: order {order}, {options.best_quality}, clear sky, sun "
                 f"az {sun[0]:g} el {sun[1]:g} (worst of the suns)")
    return path


# --------------------------------------------------------------------------------------------
# the report
# --------------------------------------------------------------------------------------------


def run_report(scene: Path, options: ReportOptions, runner: JobRunner | None = None,
               log: Log | None = None) -> dict:
    """Run ``povsky report`` on ``scene`` and write its files; return the report (JSON-ready).

    Writes into ``options.out`` (default ``SCENE.report/``): ``report.md``, ``report.json``,
    ``report.csv`` (one row per order x quality), ``cases.csv`` (one row per comparison),
    ``error_vs_time.png``, ``side_by_side_o<N>.png``; bakes and direct renders live in
    ``bakes/<quality>/``.  Every finished render is reused on a re-run.
    """
    scene = Path(scene)
    if not scene.is_file():
        raise PovskyError(f"{scene}: no such scene file")
    out = Path(options.out or default_report_dir(scene)).absolute()
    log = log or _stderr_log(options.base.quiet)
    start = time.perf_counter()
    best = options.best_quality
    size = options.base.size
    log(f"{scene} at {size[0]}x{size[1]}: orders {','.join(map(str, options.orders))}, "
        f"qualities {','.join(options.qualities)} (ground truth: {best}), "
        f"{len(options.suns)} suns; writing {out}")

    directs = {q: _Directs() for q in options.qualities}
    _render_directs(scene, options, out, best, directs[best], True, runner, log)

    rows: list[dict] = []
    cases: list[dict] = []
    fit_cases: list[dict] = []
    noise_cases: list[dict] = []
    stability_rows: list[dict] = []
    bakes_info: list[dict] = []
    figures: dict[str, str] = {}
    for quality in options.qualities:
        _render_directs(scene, options, out, quality, directs[quality], False, runner, log)
        for i, sun in enumerate(options.suns):
            for sky_name, b in options.skies:
                key = ("exact", i, b)
                noise_cases.append({"quality": quality, "sun": i, "azimuth": sun[0],
                                    "elevation": sun[1], "sky": sky_name, "b": b}
                                   | _metrics("noise", compare(directs[quality].image(key),
                                                               directs[best].image(key))))
        q_noise = [c for c in noise_cases if c["quality"] == quality]
        direct_seconds = directs[quality].exact_seconds()
        for order in options.orders:
            bake_options = _quality_options(options, out, quality, order)
            log(f"bake {quality} order {order}: {(order + 1) ** 2} sky images + overcast")
            result = bake(scene, bake_options, runner)
            log(result.summary())
            atomic.atomic_write(result.directory / f"manifest-o{order}.json",
                                lambda tmp, d=result.directory: shutil.copyfile(
                                    d / "manifest.json", tmp))
            t0 = time.perf_counter()
            bake_ = load_bake(result.directory)
            load_seconds = time.perf_counter() - t0
            images = result.manifest["images"]
            bake_seconds = float(sum(im["seconds"] for im in images))
            log(f"compare {quality} order {order}: "
                f"{len(options.suns) * len(options.skies)} composites")
            c, f, extra = _analyse(options, quality, order, bake_, directs, best)
            cases += c
            fit_cases += f
            per_frame = _time_compose(bake_, bake_.load_basis(), options.frames)
            day_povsky = bake_seconds + load_seconds + options.frames * per_frame
            day_direct = options.frames * direct_seconds
            row = {"order": order, "quality": quality, "images": len(images),
                   "directions": bake_options.direction_set,
                   "bake_render_seconds": bake_seconds,
                   "bake_wall_seconds": float(result.timings["wall_seconds"]),
                   "bake_rendered": result.timings["rendered"],
                   "bake_reused": result.timings["reused"],
                   "basis_load_seconds": load_seconds,
                   "compose_seconds_per_frame": per_frame,
                   "direct_seconds": direct_seconds,
                   "day_frames": options.frames,
                   "day_povsky_seconds": day_povsky,
                   "day_direct_seconds": day_direct,
                   "day_time_ratio": day_povsky / day_direct if day_direct > 0 else None,
                   "day_speedup": day_direct / day_povsky if day_povsky > 0 else None,
                   "cases": len(c)}
            row |= _aggregate(c, _COMPOSITE_SOURCES)
            row |= _aggregate(q_noise, ("noise",))
            for sky_name, _b in options.skies:
                sub = _aggregate([x for x in c if x["sky"] == sky_name], ("total", "sky_fit",
                                                                          "linearity"))
                row |= {f"{sky_name}_{k}": v for k, v in sub.items()
                        if k.endswith(("_rel_rms", "_rel_rms_max", "_psnr_db"))}
            row |= _aggregate(f, ("overcast_fit", "overcast_fit_vs_direct",
                                  "overcast_image_vs_direct"))
            for sky_name, _b in options.skies[1:]:
                sub = [x for x in f if x["sky"] == sky_name]
                row[f"overcast_fit_{sky_name}_rel_rms"] = _mean(
                    [x["overcast_fit_rel_rms"] for x in sub])
                row[f"overcast_fit_vs_direct_{sky_name}_rel_rms"] = _mean(
                    [x["overcast_fit_vs_direct_rel_rms"] for x in sub])
                row[f"overcast_image_vs_direct_{sky_name}_rel_rms"] = _mean(
                    [x["overcast_image_vs_direct_rel_rms"] for x in sub])
            row["overcast_fit_sky_rel_rms"] = extra["overcast_fit_sky_rel_rms"]
            rows.append(row)
            stab = scene_stability(bake_)
            stability_rows.append({"quality": quality, "order": order} | stab)
            bakes_info.append({"quality": quality, "order": order,
                               "directory": str(result.directory),
                               "manifest": f"manifest-o{order}.json",
                               "rendered": result.timings["rendered"],
                               "reused": result.timings["reused"],
                               "wall_seconds": float(result.timings["wall_seconds"])})
            log(f"{quality} order {order}: linearity {row['linearity_rel_rms']:.2e}, sky fit "
                f"{row['sky_fit_rel_rms']:.2e}, total {row['total_rel_rms']:.2e}; "
                f"{per_frame * 1e3:.2f} ms/frame; day speed-up {row['day_speedup']:.3g}x")
            if quality == best:
                path = _side_by_side(options, out, bake_, order, extra["worst_clear_sun"],
                                     directs[best], scene)
                figures[f"side_by_side_o{order}"] = path.name
            del bake_

    plot_rows = [{"label": f"N={r['order']} {r['quality']}", "order": r["order"],
                  "quality": r["quality"], "seconds": r["day_povsky_seconds"],
                  "error": r["total_rel_rms"], "kind": "composite"} for r in rows]
    for quality in options.qualities:
        r = next(x for x in rows if x["quality"] == quality)
        plot_rows.append({"label": f"direct {quality}", "order": None, "quality": quality,
                          "seconds": r["day_direct_seconds"], "error": r["noise_rel_rms"] or 0.0,
                          "kind": "direct"})
    error_vs_time_plot(plot_rows, out / "error_vs_time.png",
                       f"{scene.name} {size[0]}x{size[1]}: a {options.frames}-frame day",
                       error_label=f"total relative RMS error (vs direct {best})")
    figures["error_vs_time"] = "error_vs_time.png"

    renders = {q: directs[q].steps for q in options.qualities}
    rendered_total = (sum(s["rendered"] for q in renders for s in renders[q])
                      + sum(b["rendered"] for b in bakes_info))
    report = {
        "format": 1,
        "date": _now(),
        "machine": _machine(options.base.jobs),
        "scene": str(scene.resolve()),
        "out": str(out),
        "size": list(size),
        "orders": list(options.orders),
        "qualities": list(options.qualities),
        "best_quality": best,
        "suns": [{"azimuth": a, "elevation": e} for a, e in options.suns],
        "skies": [{"sky": n, "b": b} for n, b in options.skies],
        "partly_cloudy_b": options.partly_cloudy,
        "day_frames": options.frames,
        "sky_model": options.base.sky,
        "fit": options.base.fit,
        "bake_layout": "one bake directory per quality: images keyed by light, shared by "
                       "every order and the direct renders; manifest-o<N>.json per order",
        "rows": rows,
        "cases": cases,
        "noise_cases": noise_cases,
        "overcast_fit_cases": fit_cases,
        "scene_stability": stability_rows,
        "renders": {"direct": renders, "bakes": bakes_info, "rendered_total": rendered_total},
        "figures": figures,
        "wall_seconds": time.perf_counter() - start,
    }
    report = _clean(report)
    atomic.write_json(out / "report.json", report)
    _write_csv(out / "report.csv", report["rows"])
    _write_csv(out / "cases.csv", report["cases"] + report["noise_cases"]
               + report["overcast_fit_cases"])
    atomic.write_text(out / "report.md", format_report_md(report))
    log(f"wrote {out / 'report.md'} ({rendered_total} images rendered, "
        f"{report['wall_seconds']:.1f} s)")
    return report


# --------------------------------------------------------------------------------------------
# markdown
# --------------------------------------------------------------------------------------------


def _e(v: object, fmt: str = ".2e") -> str:
    return "–" if v is None else format(float(v), fmt)


def _s(v: object) -> str:
    if v is None:
        return "–"
    v = float(v)
    return f"{v:.3g}" if v < 100 else f"{v:.0f}"


def _worst_sun(row: dict) -> str:
    """``el, az, b`` of the most negative composite, or a note that none is negative."""
    ws = row["worst_sun"]
    if row["negativity"]["n_negative"] == 0:
        return "no negative pixel"
    return "–" if ws is None else f"{ws['elevation']:g}, {ws['azimuth']:g}, {ws['b']:g}"


def _negativity_table(entries: list[dict], detailed: bool) -> list[str]:
    """Markdown table of composite negativity and sky visibility per bake; ``detailed`` adds
    the bake, the noise ratio and the basis level (stability.md)."""
    columns: list[tuple[str, str, Callable[[dict], str]]] = [
        ("order", "---:", lambda s: str(s["order"])),
        ("quality", "---", lambda s: str(s["quality"])),
        ("min relative", "---:", lambda s: _e(s["negativity"]["min_relative"])),
        ("depth / floor", "---:", lambda s: _e(s["min_relative_over_floor"], ".2f")),
        ("pixels below floor", "---:", lambda s: _e(s["negativity"]["share_below_floor"])),
        ("worst sun (el, az, b)", "---", _worst_sun),
        ("sky visibility", "---:", lambda s: _e(s["sky_visibility"], ".3g")),
    ]
    if detailed:
        columns.insert(0, ("bake", "---", lambda s: Path(s["bake"]).name))
        columns.insert(5, ("noise ratio / half eps", "---:",
                           lambda s: _e(s["min_noise_ratio_over_half_eps"], ".2f")))
        columns.append(("basis level", "---:", lambda s: _e(s["basis_level"], ".3g")))
    return ["| " + " | ".join(c[0] for c in columns) + " |",
            "|" + "|".join(c[1] for c in columns) + "|",
            *("| " + " | ".join(c[2](s) for c in columns) + " |" for s in entries)]


def format_report_md(report: dict) -> str:
    """``report.md``: the summary table first, then the details."""
    m = report["machine"]
    w, h = report["size"]
    best = report["best_quality"]
    frames = report["day_frames"]
    pb = report["partly_cloudy_b"]
    suns = ", ".join(f"({s['azimuth']:g}, {s['elevation']:g})" for s in report["suns"])
    lines = [
        f"# povsky report: {Path(report['scene']).name}",
        "",
        f"{w}x{h}, sky {report['sky_model']} (fit {report['fit']}), suns (azimuth, elevation) "
        f"{suns}; skies clear (b = 1), partly cloudy (b = {pb:g}), overcast (b = 0). "
        f"Ground truth: direct renders of the exact sky at **{best}**.",
        "",
        f"Machine: {m['platform']}, {m['cpu_count']} CPUs, {m['jobs']} povray jobs, POV-Ray "
        f"{m['povray_version']}, povsky {m['povsky_version']}. Date: {report['date']}.",
        "",
        "## Summary (mean over suns x skies; relative RMS)",
        "",
        f"| order | quality | images | bake s | linearity | sky fit | noise | total | "
        f"total worst | PSNR dB | ms/frame | direct s | {frames}-frame speed-up |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in report["rows"]:
        noise = "ref" if r["quality"] == best else _e(r["noise_rel_rms"])
        lines.append(
            f"| {r['order']} | {r['quality']} | {r['images']} | {_s(r['bake_render_seconds'])} "
            f"| {_e(r['linearity_rel_rms'])} | {_e(r['sky_fit_rel_rms'])} | {noise} "
            f"| {_e(r['total_rel_rms'])} | {_e(r['total_rel_rms_max'])} "
            f"| {_e(r['total_psnr_db'], '.1f')} | {_e(r['compose_seconds_per_frame'] * 1e3, '.2f')}"
            f" | {_s(r['direct_seconds'])} | {_s(r['day_speedup'])}x |")
    lines += [
        "",
        "* **linearity**: composite vs a direct render of the same polynomial sky (poly:N), "
        "same quality. **sky fit**: direct poly:N vs direct exact sky, same quality. "
        f"**noise**: direct exact sky at the quality vs at {best} (ref = the reference itself): "
        "radiosity noise and bias of the preset (fewer samples and bounces), a lower bound "
        f"since {best} has its own. "
        f"**total**: composite vs direct exact sky at {best}; worst = the largest case.",
        "* **bake s**: sum of the basis images' render seconds (single-threaded povray "
        "processes, run in parallel). **direct s**: mean render seconds of one exact direct "
        f"render. **{frames}-frame speed-up**: ({frames} direct renders) / (bake + basis load + "
        f"{frames} composed frames) at that quality; above 1 the bake wins.",
        "",
        "## By sky (relative RMS, mean over suns)",
        "",
        "| order | quality | clear: sky fit | clear: total | partly: sky fit | partly: total "
        "| overcast: linearity | overcast: total |",
        "|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in report["rows"]:
        lines.append(
            f"| {r['order']} | {r['quality']} | {_e(r['clear_sky_fit_rel_rms'])} "
            f"| {_e(r['clear_total_rel_rms'])} | {_e(r['partly_sky_fit_rel_rms'])} "
            f"| {_e(r['partly_total_rel_rms'])} | {_e(r['overcast_linearity_rel_rms'])} "
            f"| {_e(r['overcast_total_rel_rms'])} |")
    sun_heads = [f"({s['azimuth']:g}, {s['elevation']:g})" for s in report["suns"]]
    lines += [
        "",
        f"## By sun (clear sky, {best}; total relative RMS, sky fit in brackets)",
        "",
        "| order | " + " | ".join(sun_heads) + " |",
        "|---:|" + "---:|" * len(sun_heads),
    ]
    for order in report["orders"]:
        cells = []
        for i in range(len(sun_heads)):
            c = next((x for x in report["cases"] if x["order"] == order and x["sun"] == i
                      and x["quality"] == best and x["sky"] == "clear"), None)
            cells.append("–" if c is None else
                         f"{_e(c['total_rel_rms'])} ({_e(c['sky_fit_rel_rms'])})")
        lines.append(f"| {order} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Overcast: the paper's v0 fit vs the exact overcast image (relative RMS)",
        "",
        "v0 composite (overcast sky fitted inside the steerable basis, section 4.4) against "
        "the composite with the extra overcast image, from the same basis images, and both "
        "against the direct exact render at the same quality.",
        "",
        f"| order | quality | sky misfit of v0 | v0 vs image, b=0 | v0 vs image, b={pb:g} "
        f"| v0 vs direct, b=0 | image vs direct, b=0 | v0 vs direct, b={pb:g} "
        f"| image vs direct, b={pb:g} |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in report["rows"]:
        lines.append(
            f"| {r['order']} | {r['quality']} | {_e(r['overcast_fit_sky_rel_rms'])} "
            f"| {_e(r['overcast_fit_overcast_rel_rms'])} | {_e(r['overcast_fit_partly_rel_rms'])} "
            f"| {_e(r['overcast_fit_vs_direct_overcast_rel_rms'])} "
            f"| {_e(r['overcast_image_vs_direct_overcast_rel_rms'])} "
            f"| {_e(r['overcast_fit_vs_direct_partly_rel_rms'])} "
            f"| {_e(r['overcast_image_vs_direct_partly_rel_rms'])} |")
    lines += [
        "",
        "## Time",
        "",
        f"| order | quality | bake s (renders) | bake wall s (this run) | rendered / reused "
        f"| load s | ms/frame | {frames}-frame povsky s | {frames} direct s |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in report["rows"]:
        lines.append(
            f"| {r['order']} | {r['quality']} | {_s(r['bake_render_seconds'])} "
            f"| {_s(r['bake_wall_seconds']) if r['bake_rendered'] else 'all reused'} "
            f"| {r['bake_rendered']} / {r['bake_reused']} "
            f"| {_e(r['basis_load_seconds'], '.3f')} "
            f"| {_e(r['compose_seconds_per_frame'] * 1e3, '.2f')} "
            f"| {_s(r['day_povsky_seconds'])} | {_s(r['day_direct_seconds'])} |")
    lines += [
        "",
        "## Negative composites and sky visibility (real basis images)",
        "",
        f"Sun sweep: elevations {', '.join(f'{e:g}' for e in SWEEP_ELEVATIONS)} x azimuth "
        f"every {SWEEP_AZIMUTH_STEP:g} deg x b in {{0, 0.5, 1}}. Depth = most negative pixel "
        f"/ frame level, in units of the half-float floor {NOISE_FLOOR:g} (> 1: deeper than "
        "half-float noise).",
        "",
        *_negativity_table(report["scene_stability"], detailed=False),
    ]
    notes = sorted({n for s in report["scene_stability"] for n in s["notes"]})
    lines += [f"* note: {n}" for n in notes]
    rendered = report["renders"]["rendered_total"]
    lines += [
        "",
        "## Files",
        "",
        "`report.json` (every figure; keys `<source>_<metric>`), `report.csv` (this summary), "
        "`cases.csv` (every comparison), `error_vs_time.png`, "
        + ", ".join(f"`{v}`" for k, v in report["figures"].items() if k != "error_vs_time")
        + f". Bakes and direct renders: `bakes/<quality>/` ({report['bake_layout']}). "
        f"This run rendered {rendered} images and took {report['wall_seconds']:.0f} s.",
        "",
    ]
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# --stability
# --------------------------------------------------------------------------------------------


def run_stability(out: Path, orders: Sequence[int] = range(1, 7), scene: Path | None = None,
                  options: ReportOptions | None = None, runner: JobRunner | None = None,
                  log: Log | None = None, poor_order: int = 5) -> dict:
    """``povsky report --stability``: write ``stability.json`` and ``stability.md`` in ``out``.

    Always: :func:`povsky.stability.stability_report` for ``orders`` (table, sun sweeps,
    poor set of order ``poor_order``, nearly invisible sky) and its text
    (:func:`povsky.stability.format_stability`).  With ``scene``: a bake directory (or its
    ``manifest.json``) is used as it is; a ``.pov`` scene is baked (reusing finished images,
    ``options.orders`` x ``options.qualities``, in ``<out>/bakes/<quality>/``), and for every
    bake :func:`scene_stability` (negative composites over the sun sweep, sky visibility).
    """
    out = Path(out).absolute()
    quiet = options.base.quiet if options else False
    log = log or _stderr_log(quiet)
    start = time.perf_counter()
    orders = list(orders)
    log(f"steering stability for orders {','.join(map(str, orders))}")
    steering = stability_report(orders=orders, poor_order=poor_order)
    text = format_stability(steering["table"], steering["sweeps"])
    scene_rows: list[dict] = []
    if scene is not None:
        scene = Path(scene)
        if scene.is_dir() or scene.name == "manifest.json":
            bake_ = load_bake(scene)
            log(f"composite negativity over the sun sweep: {scene}")
            scene_rows.append({"bake": str(bake_.path),
                               "order": bake_.sky.get("order"),
                               "quality": bake_.manifest.get("render", {}).get("quality")}
                              | scene_stability(bake_))
        else:
            options = options or ReportOptions()
            for quality in options.qualities:
                for order in options.orders:
                    bake_options = _quality_options(options, out, quality, order)
                    log(f"bake {quality} order {order}")
                    result = bake(scene, bake_options, runner)
                    log(result.summary())
                    bake_ = load_bake(result.directory)
                    log(f"composite negativity over the sun sweep: {quality} order {order}")
                    scene_rows.append({"bake": str(result.directory), "order": order,
                                       "quality": quality} | scene_stability(bake_))
                    del bake_
    data = _clean({
        "format": 1,
        "date": _now(),
        "machine": _machine(options.base.jobs if options else None),
        "orders": orders,
        "scene": None if scene is None else str(Path(scene).resolve()),
        **steering,
        "scene_stability": scene_rows,
        "text": text,
        "wall_seconds": time.perf_counter() - start,
    })
    atomic.write_json(out / "stability.json", data)
    atomic.write_text(out / "stability.md", format_stability_md(data))
    log(f"wrote {out / 'stability.md'}")
    return data


def format_stability_md(data: dict) -> str:
    """``stability.md``: the steering table and sweeps as text, and the scene's negativity."""
    m = data["machine"]
    lines = [
        "# povsky report --stability",
        "",
        f"Machine: {m['platform']}, {m['cpu_count']} CPUs. Date: {data['date']}.",
        "",
        "```",
        data["text"],
        "```",
        "",
    ]
    poor = data["poor_set"]
    lines += [f"Poor direction sets (order {poor['order']}, {poor['kind']}):", ""]
    for c in poor["cases"]:
        state = ("rank deficient" if c["rank_deficient"] else
                 f"condition {_e(c['condition_number'])}, noise gain above the horizon "
                 f"{_e(c['noise_gain_above_horizon'])}, weights finite: {c['weights_finite']}")
        lines.append(f"* above {c['min_elevation_deg']:g} deg: {state}")
    inv = data["invisible_sky"]
    lines += ["", f"Nearly invisible sky (basis x {inv['scale']:g}): float32 error ratio "
                  f"{inv['float32_error_ratio']:.3g}, detected by level: "
                  f"{inv['detected_by_level']}.", ""]
    if data["scene_stability"]:
        lines += [
            "## The scene's basis images",
            "",
            *_negativity_table(data["scene_stability"], detailed=True),
        ]
        lines += [f"* note: {n}" for s in data["scene_stability"] for n in s["notes"]]
        lines += [
            "",
            f"Depth = -(most negative pixel / frame level) / {NOISE_FLOOR:g} (the half-float "
            f"floor): up to ~1 is half-float noise. Noise ratio = -min(composite / "
            f"sum|w_k||B_k|) / {HALF_EPS:.3g}.",
            "",
        ]
    return "\n".join(lines)
