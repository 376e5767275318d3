"""Render the images a bake needs into its bake directory, and the manifest's content.

Images are keyed (:meth:`povsky.bake.context.BakeContext.key`): a re-run renders only what is
missing (:func:`ensure_images`).  :func:`manifest_data` builds the manifest from the image
records; :mod:`povsky.bake.manifest` writes it (from :mod:`povsky.bake.execute` and
:mod:`povsky.bake.sun`) atomically only when every image it lists is complete, so it never
points at a missing or partial image.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from povsky import __version__, atomic, images
from povsky.bake.bakedir import refuse_own_file
from povsky.bake.context import (
    BakeContext,
    BakeOptions,
    acquire_lock,
    canonical_json,
    existing_record,
    options_record,
    prepare,
    remove_copies,
    sha256_file,
)
from povsky.bake.manifest import FORMAT as MANIFEST_FORMAT
from povsky.bake.progress import RenderProgress
from povsky.bake.runners import default_runner
from povsky.errors import PovskyError
from povsky.pov.filewrites import write_failure
from povsky.pov.lights import Light
from povsky.pov.parsecheck import original_parse_error, to_user_paths
from povsky.pov.quality import Quality
from povsky.pov.runner import JobRunner, LocalRunner, RenderJob, RenderResult
from povsky.pov.safepaths import library_links, relative_name
from povsky.pov.skysdl import light_include_sdl, warm_colour_bounds
from povsky.pov.templates import fill

#: Radiosity-off batches run this many povray processes per job slot: POV-Ray idles between
#: animation frames, so more processes than cores finish a batch sooner.  Radiosity frames
#: are CPU-bound, so they are not oversubscribed
#: (measured: docs/results.md, "Measurements behind design choices").
OFF_OVERSUBSCRIBE = 4
#: Radiosity renders per povray process in a batch (each frame is seconds of CPU, so a few per
#: process hide most of the start-up while a killed run loses little).
RADIOSITY_FRAMES_PER_PROCESS = 4


def _pretrace_passes(quality: Quality) -> int:
    start = quality.radiosity.get("pretrace_start", 0.08)
    end = quality.radiosity.get("pretrace_end", 0.04)
    return int(math.floor(math.log2(max(start / end, 1.0)) + 1e-9)) + 1


def _write_light(ctx: BakeContext, light: Light, key: str) -> Path:
    light_file = ctx.layer_dir(ctx.layer_of(light)) / f"light_{key}.inc"
    atomic.write_text(light_file, light_include_sdl(light, ctx.frame, ctx.options.quality, key))
    return light_file


def window_ini(window: tuple[int, int, int, int] | None, size: tuple[int, int],
               factor: int) -> str:
    """POV-Ray's ini lines rendering only ``window`` (x0, y0, x1, y1: the bake's pixels,
    half-open) of an image of ``size`` supersampled ``factor`` times; POV-Ray counts from 1,
    inclusive, and reads 1 (or less) as a fraction of the image, so an edge of the image is
    left to its default rather than written."""
    if window is None:
        return ""
    width, height = size
    x0, y0, x1, y1 = (int(v) for v in window)
    if not (0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height):
        raise PovskyError(f"internal: window {window} outside the image {width}x{height}")
    lines = []
    for name, lo, hi, full in (("Column", x0, x1, width), ("Row", y0, y1, height)):
        if lo > 0:
            lines.append(f"Start_{name}={lo * factor + 1}")
        if hi < full and hi * factor > 1:  # (an end at 1 reads as the whole: left out)
            lines.append(f"End_{name}={hi * factor}")
    return "\n".join(lines)


def _render_files(ctx: BakeContext, name: str, label: str, layer: str, light_ref: str,
                  output: Path, animation: str = "",
                  window: tuple[int, int, int, int] | None = None) -> Path:
    """Write the wrapper and the ini of one povray run of ``layer``'s copy; return the ini
    (``window``: only that part of the image, :func:`window_ini`)."""
    sdl = ctx.layer_dir(layer)
    width, height = ctx.options.size
    factor = ctx.options.quality.supersample
    wrapper = sdl / f"render_{name}.pov"
    ini = sdl / f"render_{name}.ini"
    scene_ref = ctx.layer_mains.get(layer, ctx.rewritten_main).relative_to(sdl).as_posix()
    atomic.write_text(wrapper, fill("wrapper.pov", description=label, layer=layer,
                                    scene=scene_ref, light=light_ref,
                                    camera=ctx.camera_include(layer)))
    # povray runs in the layer's folder with relative, ASCII-safe names only (safepaths)
    library = library_links(sdl, [ctx.scene.resolve().parent,
                                  *map(Path.resolve, map(Path, ctx.options.library_paths))])
    atomic.write_text(ini, fill(
        "render.ini", description=label, input=wrapper.name,
        output=relative_name(output, sdl), width=width * factor, height=height * factor,
        library_paths="\n".join(f'Library_Path="{p}"' for p in library),
        animation="\n".join(filter(None, [animation, window_ini(window, ctx.options.size,
                                                                 factor)]))))
    ctx.image_dir.mkdir(parents=True, exist_ok=True)
    return ini


def _job(ctx: BakeContext, light: Light, key: str) -> RenderJob:
    light_file = _write_light(ctx, light, key)
    partial = ctx.image_dir / f"{key}.partial.exr"
    label = light.label or light.kind
    layer = ctx.layer_of(light)
    ini = _render_files(ctx, key, label, layer, light_file.name, partial, window=light.window)
    partial.unlink(missing_ok=True)
    passes = _pretrace_passes(ctx.options.quality) + 1 if light.radiosity else 1
    return RenderJob(key=key, label=label, ini=Path(ini.name), cwd=ctx.layer_dir(layer),
                     output=partial, log=ctx.directory / "logs" / f"{key}.log", passes=passes)


def frame_outputs(base: Path, n: int) -> list[Path]:
    """The files POV-Ray's animation mode writes for ``base`` (``x.exr``) and frames 1..n:
    ``x1.exr`` .. ``xN.exr``, the number zero-padded to the digits of ``n``."""
    digits = len(str(n))
    return [base.with_name(f"{base.stem}{i:0{digits}d}{base.suffix}") for i in range(1, n + 1)]


def _batch_outputs(ctx: BakeContext, name: str, n: int) -> list[Path]:
    """The raw frame files of batch ``name`` of ``n`` renders."""
    return frame_outputs(ctx.image_dir / f"{name}.partial-.exr", n)


def add_timings(*parts: dict) -> dict:
    """The timings of several :func:`ensure_images` calls added up (counts, seconds)."""
    out = dict(parts[0])
    for key in ("rendered", "reused", "render_seconds", "wall_seconds"):
        out[key] = parts[0][key]
        for part in parts[1:]:
            out[key] = out[key] + part[key]
    return out


def _batch_job(ctx: BakeContext, group: Sequence[tuple[Light, str]]) -> RenderJob:
    """One povray process rendering every light of ``group`` as an animation frame.

    The frame number selects the light (``#switch (frame_number)``); the clock stays 0, as in
    a single render, so a scene that animates with ``clock`` renders as it does alone.
    Radiosity frames come out bit-identical to single renders (measured: POV-Ray 3.7 starts
    every frame's radiosity afresh); the lamps render always runs alone.
    """
    keys = [key for _, key in group]
    name = "batch_" + hashlib.sha256(",".join(keys).encode()).hexdigest()[:16]
    cases = []
    layer = ctx.layer_of(group[0][0])
    for i, (light, key) in enumerate(group, start=1):
        if light.lamps or ctx.layer_of(light) != layer or light.window != group[0][0].window:
            raise PovskyError("internal: only renders of one layer and one window, without "
                              "lamps, are batched")
        cases.append(f'#case ({i})\n#include "{_write_light(ctx, light, key).name}"\n#break')
    include = ctx.layer_dir(layer) / f"light_{name}.inc"
    atomic.write_text(include, f"// povsky: {len(group)} renders, one per animation frame\n"
                      "#switch (frame_number)\n" + "\n".join(cases) + "\n#end\n")
    outputs = _batch_outputs(ctx, name, len(group))
    for path in outputs:
        path.unlink(missing_ok=True)
    label = f"{group[0][0].kind} x {len(group)} frames"
    animation = (f"Initial_Frame=1\nFinal_Frame={len(group)}\n"
                 "Initial_Clock=0\nFinal_Clock=0")
    ini = _render_files(ctx, name, label, layer, include.name,
                        ctx.image_dir / f"{name}.partial-.exr", animation, group[0][0].window)
    passes = sum(_pretrace_passes(ctx.options.quality) + 1 if light.radiosity else 1
                 for light, _ in group)
    return RenderJob(key=name, label=label, ini=Path(ini.name), cwd=ctx.layer_dir(layer),
                     output=outputs[-1], log=ctx.directory / "logs" / f"{name}.log",
                     passes=passes)


def downsample(raw: np.ndarray, factor: int) -> np.ndarray:
    """``raw`` (H, W, 3) box-filtered by ``factor`` each way (the supersampling), float32.

    The same values as ``reshape(h, f, w, f, 3).mean(axis=(1, 3))``, bit for bit (the f x f
    samples added in that order in float32, then divided by f^2), five times faster: that
    mean was a quarter of a radiosity-off direct-sun frame's CPU at 320x240 ``medium``."""
    if factor <= 1:
        return raw
    h, w = raw.shape[0] // factor, raw.shape[1] // factor
    r = raw[: h * factor, : w * factor].reshape(h, factor, w, factor, raw.shape[2])
    acc = r[:, 0, :, 0, :].copy()
    for i in range(factor):
        for j in range(factor):
            if i or j:
                acc += r[:, i, :, j, :]
    return acc / acc.dtype.type(factor * factor)


def _store_image(ctx: BakeContext, light: Light, key: str, raw_path: Path, seconds: float,
                 log: Path) -> dict:
    """Downsample a raw render, store it atomically, and write its record."""
    raw = downsample(images.read_exr(raw_path), ctx.options.quality.supersample)
    if light.scale != 1.0:
        raw = raw * np.float32(light.scale)
    if not np.all(np.isfinite(raw)):
        suspects = _light_from_nothing(ctx)
        where = (f"{suspects[0]}: " if suspects else f"{ctx.scene}: ")
        more = f" (also {', '.join(suspects[1:4])})" if len(suspects) > 1 else ""
        raise PovskyError(
            f"{where}POV-Ray rendered non-finite pixels for {light.label or light.kind}{more}: "
            "usually a texture that makes light from nothing (a transmit or filter outside "
            "0..1, reflection above 1), which radiosity multiplies without bound; keep those "
            f"within 0..1 for the bake. POV-Ray's log: {log}")
    path = ctx.image_path(key)
    pixels = np.ascontiguousarray(raw, dtype=np.float32)
    images.write_exr(path, pixels, {"povsky:key": key,
                                    "povsky:light": canonical_json(light.to_dict())}, half=False)
    raw_path.unlink(missing_ok=True)
    record = {"kind": light.kind, "direction": light.direction, "key": key,
              "file": path.relative_to(ctx.directory).as_posix(), "sha256": sha256_file(path),
              "pixel_sha256": hashlib.sha256(pixels.tobytes()).hexdigest(),
              "seconds": round(seconds, 3), "label": light.label,
              "light": light.to_dict(), "size": list(ctx.options.size),
              "quality": ctx.options.quality.as_dict()}
    atomic.write_json(ctx.record_path(key), record)
    return record


_OUT_OF_RANGE = re.compile(rb"\b(transmit|filter|reflection)\s+(-?\d*\.?\d+(?:[eE][-+]?\d+)?)")


def _light_from_nothing(ctx: BakeContext) -> list[str]:
    """``file:line: transmit 2`` for each literal transmit, filter or reflection outside 0..1
    in the scene's files: what makes radiosity renders blow up to non-finite pixels."""
    found = []
    for path, data in ctx.analysis.sources.items():
        for m in _OUT_OF_RANGE.finditer(data):
            value = float(m.group(2))
            if not 0.0 <= value <= 1.0:
                line = data.count(b"\n", 0, m.start()) + 1
                found.append(f"{path}:{line}: {m.group(1).decode()} {m.group(2).decode()}")
    return found


#: POV-Ray 3.7 on a loaded machine sometimes gives up before it renders ("Timed out waiting
#: for worker thread startup", exit status 1; seen with 8 tiny pilot renders on 2 cores):
#: such a job is run again, this many times.
TRANSIENT_RETRIES = 2
_TRANSIENT_MARKERS = ("Timed out waiting for worker thread startup",)


def _transient_failure(result: RenderResult) -> bool:
    """True when a failed render's log shows a start-up hiccup rather than a scene error."""
    try:
        text = result.job.log.read_text(errors="replace")
    except OSError:
        return False
    return any(marker in text for marker in _TRANSIENT_MARKERS)


def _remove_partials(ctx: BakeContext, job: RenderJob, group: Sequence) -> None:
    """Delete what a failed povray run left in ``images/`` (its partial frames)."""
    outputs = [job.output] if len(group) == 1 else _batch_outputs(ctx, job.key, len(group))
    for path in outputs:
        path.unlink(missing_ok=True)
        path.with_suffix(".pov-state").unlink(missing_ok=True)  # POV-Ray's trace state


#: What POV-Ray 3.7 says when it cannot write its output (on a full disk: "Cannot access
#: data in file", then "Frontend halted render").
_WRITE_FAILURES = ("Cannot access data in file", "No space left on device",
                   "Cannot write", "Frontend halted render")


def _disk_full_failure(ctx: BakeContext, log: str) -> bool:
    """True when a failed render failed writing its image because the disk is full: POV-Ray
    says it could not write, and the bake's disk has less room than such an image needs."""
    if not any(marker in log for marker in _WRITE_FAILURES):
        return False
    width, height = ctx.options.size
    factor = ctx.options.quality.supersample
    return atomic.disk_full(ctx.image_dir, max(1 << 20, 2 * 16 * width * height * factor ** 2))


def render_failure(ctx: BakeContext, result: RenderResult) -> str:
    """The message for a failed render, naming the user's files and lines, not the copies.

    A parse error is checked against the user's untouched scene (:mod:`povsky.pov.parsecheck`):
    if plain POV-Ray stops there too, it is the user's error at their file:line; if not,
    povsky's rewrite broke the scene, and the message says so."""
    library = [ctx.scene.resolve().parent, *map(Path.resolve, map(Path, ctx.options.library_paths))]
    message = to_user_paths(result.message, ctx.copies, library)
    try:
        log = result.job.log.read_text(errors="replace")
    except OSError:
        log = ""
    where = f"\n  full POV-Ray log: {result.job.log}"
    if _disk_full_failure(ctx, log or result.message):
        return str(atomic.full_disk_error(
            result.job.output, f"POV-Ray stopped: {result.job.label} could not be written"))
    if "Parse Error" not in log and "parse error" not in message:
        return f"rendering {result.job.label} failed: {message}{where}"
    refused = write_failure(log)
    if refused is not None:  # povray is confined to the bake directory (povsky.pov.confine)
        at = message.split(": POV-Ray parse error", 1)[0]
        return (f"{at}: the scene writes {refused}, outside the bake directory: povsky runs "
                "the scene many times and lets it write files only into the folder its "
                "povray runs in (the bake's sdl/): give #fopen a bare file name such as "
                "\"log.txt\", or remove the #fopen/#write")
    own = original_parse_error(ctx.scene, ctx.options.library_paths)
    if own is not None:
        remove_copies(ctx)  # a scene that does not parse leaves no copy of its files
        return (f"{own}\n  the scene does not parse in POV-Ray itself (povsky's copy stops at "
                "the same place): fix it there and run povsky again")
    return (f"rendering {result.job.label} failed: povsky's rewritten copy of the scene does "
            f"not parse, though the scene itself does: {message}\n  this is a povsky bug; "
            "please report it with the scene (`povsky inspect SCENE` lists what the rewrite "
            f"changes; --lights drop changes less){where}")


def ensure_images(ctx: BakeContext, lights: Sequence[Light], runner: JobRunner | None = None,
                  what: str = "basis images", frames_per_process: int = 1
                  ) -> tuple[list[dict], dict]:
    """Render the lights whose images are missing; return records (in order) and timings.

    ``frames_per_process`` > 1 renders up to that many lights per povray process (animation
    frames; the lamps render always alone), spread evenly over the job slots, which hides
    POV-Ray's start-up time (``docs/pov-facts.md``).  A render that fails at POV-Ray's
    start-up (:data:`TRANSIENT_RETRIES`) is run again.
    """
    ((records, timings),) = ensure_sets([ImageSet(ctx, lights, frames_per_process)], runner,
                                        what)
    return records, timings


@dataclass(frozen=True)
class ImageSet:
    """Lights to render into ``ctx``'s bake directory, up to ``frames_per_process`` to a
    povray process: one :func:`ensure_images` call's worth, for :func:`ensure_sets`."""

    ctx: BakeContext
    lights: Sequence[Light]
    frames_per_process: int = 1


def _set_jobs(ctx: BakeContext, missing: list[tuple[Light, str]], frames_per_process: int,
              slots: int) -> list[list[tuple[Light, str]]]:
    """The povray runs of one set's missing renders: the lamps alone, the rest in batches of
    one layer and one window each, at most ``frames_per_process`` a run, spread evenly over
    ``slots``."""
    n = max(1, int(frames_per_process)) if ctx.batchable else 1
    alone = [m for m in missing if m[0].lamps or n == 1]
    batched = [m for m in missing if not (m[0].lamps or n == 1)]
    if batched:
        n = max(1, min(n, math.ceil(len(batched) / slots)))
    groups = [[m] for m in alone]
    for part in dict.fromkeys((ctx.layer_of(m[0]), m[0].window) for m in batched):
        same = [m for m in batched if (ctx.layer_of(m[0]), m[0].window) == part]
        groups[:0] = [same[i:i + n] for i in range(0, len(same), n)]
    return groups


def ensure_sets(sets: Sequence[ImageSet], runner: JobRunner | None = None,
                what: str = "images", *,
                early: tuple[int, Callable[[list[tuple[list[dict], dict]]], None]] | None = None
                ) -> list[tuple[list[dict], dict]]:
    """:func:`ensure_images` of several sets in **one** pass over the job slots: their povray
    runs are queued together, in the sets' order (give the longest first), so a core one set
    leaves idle renders the next set's, instead of every set waiting for the one before.

    Without a ``runner`` (and no ``--scheduler``) the runs go to local processes, a
    radiosity render to a core and a batch of radiosity-off frames a quarter of one
    (:data:`OFF_OVERSUBSCRIBE`: POV-Ray idles between such frames); a given runner runs its
    own number at a time.  Returns each set's records (in order) and timings: ``wall_seconds``
    is the whole pass's, ``slot_seconds`` the job-slot seconds the set's own runs took (the
    wall they would take alone on the same slots).

    ``early=(first, ready)``: ``ready`` is called, once, with the records and timings of
    ``sets[first:]`` as soon as every image of those is stored, while the runs of
    ``sets[:first]`` go on (e.g. the key-time pilot fits its tiny renders while the bake's
    first keys, queued ahead of them, still render); its exception ends the pass."""
    start = time.perf_counter()
    if not sets:
        return []
    options = sets[0].ctx.options
    slots = max(1, options.jobs or os.cpu_count() or 1)
    own_local = runner is None and not options.scheduler
    runner = runner or (LocalRunner(slots) if own_local else default_runner(options))
    slots = max(slots, int(getattr(runner, "jobs", 1)))  # e.g. a pilot's runner
    # one record map for the whole pass: an image two sets ask for is rendered once
    keys_of, records, jobs = [], {}, {}
    scheduled: set[str] = set()

    def make(index: int, group: Sequence[tuple[Light, str]], weight: float) -> RenderJob:
        ctx = sets[index].ctx
        job = _job(ctx, *group[0]) if len(group) == 1 else _batch_job(ctx, group)
        return replace(job, weight=weight)

    for index, item in enumerate(sets):
        ctx = item.ctx
        lights = [ctx.styled(light) for light in item.lights]  # the scene's sun (scenesun)
        keys = [ctx.key(light) for light in lights]
        for key in keys:
            if key not in records and (record := existing_record(ctx, key)) is not None:
                records[key] = record
        missing = list({key: (light, key) for light, key in zip(lights, keys, strict=True)
                        if key not in records and key not in scheduled}.values())
        scheduled.update(key for _, key in missing)
        off = own_local and not any(light.radiosity for light, _ in missing)
        weight = 1.0 / OFF_OVERSUBSCRIBE if off else 1.0
        warm_colour_bounds([light for light, _ in missing], min(slots, 2))
        for group in _set_jobs(ctx, missing, item.frames_per_process,
                               slots * OFF_OVERSUBSCRIBE if off else slots):
            job = make(index, group, weight)
            jobs[job.key] = (job, group, index)
        keys_of.append(keys)
    rendered: list[list[float]] = [[] for _ in sets]
    busy = [0.0 for _ in sets]

    def results(indices: range) -> list[tuple[list[dict], dict]]:
        wall = time.perf_counter() - start
        return [([records[key] for key in keys_of[i]],
                 {"rendered": len(rendered[i]),
                  "reused": len(set(keys_of[i])) - len(rendered[i]),
                  "render_seconds": rendered[i], "wall_seconds": wall,
                  "slot_seconds": busy[i] / slots})
                for i in indices]

    def check_early() -> None:
        nonlocal early
        if early and all(key in records for i in range(early[0], len(sets))
                         for key in keys_of[i]):
            (first, ready), early = early, None
            ready(results(range(first, len(sets))))

    check_early()
    if jobs:
        progress = RenderProgress(len(jobs), what)
        try:
            pending = [job for job, _, _ in jobs.values()]
            for attempt in range(1 + TRANSIENT_RETRIES):
                retry = []
                for result in runner.run(pending, progress.update):
                    job, group, index = jobs[result.job.key]
                    ctx = sets[index].ctx
                    if not result.ok:
                        if attempt < TRANSIENT_RETRIES and _transient_failure(result):
                            retry.append(result.job.key)
                            continue
                        message = render_failure(ctx, result)  # before the partials go
                        _remove_partials(ctx, result.job, group)
                        raise PovskyError(message)
                    outputs = ([result.job.output] if len(group) == 1 else
                               _batch_outputs(ctx, result.job.key, len(group)))
                    each = result.seconds / len(group)
                    for (light, key), raw in zip(group, outputs, strict=True):
                        records[key] = _store_image(ctx, light, key, raw, each,
                                                    result.job.log)
                        rendered[index].append(each)
                    busy[index] += result.seconds * job.weight
                    progress.finished(result.job, result.seconds, result.worker)
                    check_early()
                if not retry:
                    break
                pending = [make(jobs[key][2], jobs[key][1], jobs[key][0].weight)
                           for key in retry]
        finally:
            progress.close()
    return results(range(len(sets)))


def manifest_data(ctx: BakeContext, records: list[dict], *, sky: dict | None = None,
                  extra: dict | None = None) -> dict:
    """The manifest of a finished bake: ``records`` in basis order.

    ``sky`` updates the ``sky`` section (a planned bake records ``"directions": "key-suns"``,
    ``"steering": "least-squares"``, its tolerance and metric); ``extra`` adds top-level
    sections (e.g. ``"plan"``: this request's; :func:`povsky.bake.manifest.merge` then keeps
    what the directory held of the other kind and makes ``plan`` the list of every request).
    """
    width, height = ctx.options.size
    data = {
        "format": MANIFEST_FORMAT,
        "complete": True,
        "povsky_version": __version__,
        "povray_version": ctx.povray_version,
        "scene": {"path": str(ctx.scene.resolve()),
                  "sha256": ctx.analysis.files.get(ctx.scene.resolve(),
                                                   sha256_file(ctx.scene)),
                  "includes": {str(k): v for k, v in ctx.analysis.files.items()
                               if Path(k).resolve() != ctx.scene.resolve()}},
        "frame": {"up": ctx.frame.up.tolist(), "north": ctx.frame.north.tolist(),
                  "east": ctx.frame.east.tolist()},
        "sky": {"model": ctx.options.sky, "order": ctx.options.order, "fit": ctx.options.fit,
                "directions": ctx.options.direction_set,
                "legendre": [float(c) for c in ctx.polynomial.legendre],
                "polynomial": [float(c) for c in ctx.polynomial.monomial],
                "overcast": ctx.options.overcast},
        "render": {"width": width, "height": height, "quality": ctx.options.quality.name,
                   "settings": ctx.options.quality.as_dict(), "lights": ctx.options.lights},
        "options": options_record(ctx),
        "images": [{k: r[k] for k in ("kind", "direction", "key", "file", "sha256",
                               "pixel_sha256", "seconds")}
                   for r in records],
    }
    if sky:
        data["sky"].update(sky)
    if extra:
        data.update(extra)
    return data


@dataclass
class BakeResult:
    directory: Path
    manifest: dict
    timings: dict

    def summary(self) -> str:
        t = self.timings
        per = t["render_seconds"]
        mean = f", {sum(per) / len(per):.1f} s per image" if per else ""
        sun = self.manifest.get("sun")
        sun_text = (f" + sun: {len(sun['direct'])} direct frames, {len(sun['indirect'])} "
                    "bounced-light keys" if sun else "")
        return (f"baked {len(self.manifest['images'])} images{sun_text} into {self.directory} "
                f"({t['rendered']} rendered, {t['reused']} reused) in "
                f"{t['wall_seconds']:.1f} s{mean}")


def render_light(scene: Path, options: BakeOptions, light: Light, output: Path | None = None,
                 runner: JobRunner | None = None) -> tuple[Path, dict]:
    """``povsky render``: one image with the bake's settings; cached like basis images."""
    ctx = prepare(scene, options)
    if output is not None:
        refuse_own_file(ctx.directory, output)
    lock = acquire_lock(ctx.directory)
    try:
        (record,), timings = ensure_images(ctx, [light], runner, what="direct render")
    finally:
        lock.release()
    path = ctx.directory / record["file"]
    if output is not None:
        output = Path(output)
        if output.suffix.lower() == ".exr":
            atomic.atomic_write(output, lambda tmp: shutil.copyfile(path, tmp))
        else:
            raise PovskyError(f"{output}: direct renders are written as linear EXR (.exr)")
        path = output
    return path, timings | {"record": record}
