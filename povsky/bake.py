"""Bake: render the basis images of a scene (and direct renders) into a bake directory.

Every image is keyed by the definition of its light plus everything else that decides its
pixels (scene files, rewritten SDL, frame, quality, size, POV-Ray version), so re-running
renders only what is missing, a killed bake resumes, and a later request reuses every image
already rendered. ``manifest.json`` is written (atomically) only when every basis image of the
bake is complete, so it never points at a missing or partial image.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import math
import shutil
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from filelock import FileLock, Timeout

from povsky import __version__, atomic, images
from povsky.directions import get_directions
from povsky.errors import PovskyError
from povsky.fit import SkyPolynomial, fit_indicatrix
from povsky.frames import SceneFrame, parse_axis
from povsky.lights import Light, basis_light, lamps_light, overcast_light
from povsky.pov.quality import Quality, get_quality
from povsky.pov.rewrite import rewrite
from povsky.pov.runner import JobRunner, LocalRunner, RenderJob, RenderResult, povray_version
from povsky.pov.scene import SceneAnalysis, analyze
from povsky.pov.skysdl import light_include_sdl
from povsky.pov.templates import fill
from povsky.progress import RenderProgress
from povsky.sky import CieSky, indicatrix, parse_sky_model

MANIFEST = "manifest.json"
MANIFEST_FORMAT = 1
#: Bumped whenever povsky's generated SDL changes meaning; part of every image key.
SDL_REVISION = 1


@dataclass(frozen=True)
class BakeOptions:
    """Options shared by bake, render and the commands built on them."""

    size: tuple[int, int] = (320, 240)
    quality: Quality = field(default_factory=lambda: get_quality("draft"))
    order: int = 2
    directions: str | None = None  # default: "paper" for order 2, else "optimal"
    fit: str = "solid-angle"  # lower image error than the paper's angle fit (README)
    sky: str = "cie:12"
    overcast: str = "image"  # "image": exact extra light; "fit": the paper's v0 (section 4.4)
    lights: str = "keep"  # "keep": a lamps layer; "drop": remove the scene's light sources
    north: str | None = None
    up: str | None = None
    jobs: int | None = None
    library_paths: tuple[Path, ...] = ()
    out: Path | None = None
    quiet: bool = False

    @property
    def direction_set(self) -> str:
        return self.directions or ("paper" if self.order == 2 else "optimal")


def parse_size(text: str) -> tuple[int, int]:
    """``WxH`` -> (W, H), a clear error for anything else."""
    width, sep, height = text.lower().partition("x")
    try:
        size = (int(width), int(height))
    except ValueError:
        size = (0, 0)
    if not sep or min(size) < 1 or max(size) > 16384:
        raise PovskyError(f"--size: expected WIDTHxHEIGHT such as 320x240; got {text!r}")
    return size


def default_bake_dir(scene: Path) -> Path:
    return scene.with_name(scene.stem + ".povsky")


def _sha256_file(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _canonical(data: object) -> str:
    return json.dumps(data, sort_keys=True, separators=(",", ":"))


@dataclass
class BakeContext:
    """A scene prepared for rendering: analysed, rewritten, with its frame and settings."""

    scene: Path
    options: BakeOptions
    analysis: SceneAnalysis
    frame: SceneFrame
    directory: Path
    rewritten_main: Path
    povray_version: str
    sky: CieSky
    polynomial: SkyPolynomial
    directions: np.ndarray

    @property
    def sdl_dir(self) -> Path:
        return self.directory / "sdl"

    @property
    def image_dir(self) -> Path:
        return self.directory / "images"

    @functools.cached_property
    def rewritten_sha256(self) -> str:
        """Hash of the rewritten main file (read once, not once per image key)."""
        return _sha256_file(self.rewritten_main)

    def key(self, light: Light) -> str:
        """The image key: a hash of the light and of everything else that sets its pixels."""
        width, height = self.options.size
        data = {
            "sdl_revision": SDL_REVISION,
            "light": light.to_dict(),
            "frame": {"up": self.frame.up.tolist(), "north": self.frame.north.tolist(),
                      "east": self.frame.east.tolist()},
            "quality": self.options.quality.as_dict() | {"name": None},
            "size": [width, height],
            "scene": {str(k): v for k, v in sorted(self.analysis.files.items())},
            "rewritten": self.rewritten_sha256,
            "lights": self.options.lights,
            "povray": self.povray_version,
        }
        return hashlib.sha256(_canonical(data).encode()).hexdigest()[:16]

    def image_path(self, key: str) -> Path:
        return self.image_dir / f"{key}.exr"

    def record_path(self, key: str) -> Path:
        return self.image_dir / f"{key}.json"


def prepare(scene: Path, options: BakeOptions) -> BakeContext:
    """Analyse and rewrite the scene into its bake directory (the user's files are only read)."""
    scene = Path(scene)
    if not scene.is_file():
        raise PovskyError(f"{scene}: no such scene file")
    analysis = analyze(scene, options.library_paths)
    up = parse_axis(options.up, "--up") if options.up else np.asarray(analysis.up, dtype=float)
    north = parse_axis(options.north, "--north") if options.north else None
    frame = SceneFrame.make(up, north, analysis.handedness)
    sky = parse_sky_model(options.sky)
    polynomial = fit_indicatrix(lambda t: indicatrix(sky, t), options.order, options.fit)
    directions = get_directions(options.direction_set, options.order)
    directory = (Path(options.out) if options.out else default_bake_dir(scene)).absolute()
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PovskyError(f"--out: cannot create {directory}: {exc.strerror}") from None
    rewritten = rewrite(analysis, directory / "sdl", options.lights)
    return BakeContext(scene=scene, options=options, analysis=analysis, frame=frame,
                       directory=directory, rewritten_main=Path(rewritten.main),
                       povray_version=povray_version(), sky=sky, polynomial=polynomial,
                       directions=directions)


def basis_lights(ctx: BakeContext) -> list[Light]:
    """The lights a full bake renders: one per basis direction, overcast, lamps if any."""
    lights = [basis_light(ctx.sky, ctx.polynomial, d) for d in ctx.directions]
    if ctx.options.overcast == "image":
        lights.append(overcast_light())
    if ctx.options.lights == "keep" and ctx.analysis.has_lamps:
        lights.append(lamps_light())
    return lights


def _pretrace_passes(quality: Quality) -> int:
    start = quality.radiosity.get("pretrace_start", 0.08)
    end = quality.radiosity.get("pretrace_end", 0.04)
    return int(math.floor(math.log2(max(start / end, 1.0)) + 1e-9)) + 1


def _job(ctx: BakeContext, light: Light, key: str) -> RenderJob:
    width, height = ctx.options.size
    factor = ctx.options.quality.supersample
    sdl = ctx.sdl_dir
    light_file = sdl / f"light_{key}.inc"
    wrapper = sdl / f"render_{key}.pov"
    ini = sdl / f"render_{key}.ini"
    partial = ctx.image_dir / f"{key}.partial.exr"
    atomic.write_text(light_file, light_include_sdl(light, ctx.frame, ctx.options.quality, key))
    scene_ref = ctx.rewritten_main.relative_to(sdl).as_posix()
    atomic.write_text(wrapper, fill("wrapper.pov", description=light.label or light.kind,
                                    lamps=int(light.lamps), scene=scene_ref,
                                    light=light_file.name))
    library = [ctx.scene.resolve().parent, *map(Path.resolve, map(Path, ctx.options.library_paths))]
    atomic.write_text(ini, fill(
        "render.ini", description=light.label or light.kind, input=wrapper.name,
        output=partial, width=width * factor, height=height * factor,
        library_paths="\n".join(f'Library_Path="{p}"' for p in library)))
    ctx.image_dir.mkdir(parents=True, exist_ok=True)
    partial.unlink(missing_ok=True)
    return RenderJob(key=key, label=light.label or light.kind, ini=ini, cwd=sdl, output=partial,
                     log=ctx.directory / "logs" / f"{key}.log",
                     passes=_pretrace_passes(ctx.options.quality) + 1)


def _finish_image(ctx: BakeContext, light: Light, result: RenderResult) -> dict:
    """Downsample the raw render, store it atomically, and write its record."""
    raw = images.read_exr(result.job.output)
    factor = ctx.options.quality.supersample
    if factor > 1:
        h, w = raw.shape[0] // factor, raw.shape[1] // factor
        raw = raw[: h * factor, : w * factor].reshape(h, factor, w, factor, 3).mean(axis=(1, 3))
    if not np.all(np.isfinite(raw)):
        raise PovskyError(f"{result.job.output}: POV-Ray wrote non-finite pixels "
                          f"(see {result.job.log})")
    key = result.job.key
    path = ctx.image_path(key)
    pixels = np.ascontiguousarray(raw, dtype=np.float32)
    images.write_exr(path, pixels, {"povsky:key": key,
                                    "povsky:light": _canonical(light.to_dict())}, half=False)
    result.job.output.unlink(missing_ok=True)
    record = {"kind": light.kind, "direction": light.direction, "key": key,
              "file": path.relative_to(ctx.directory).as_posix(), "sha256": _sha256_file(path),
              "pixel_sha256": hashlib.sha256(pixels.tobytes()).hexdigest(),
              "seconds": round(result.seconds, 3), "label": light.label,
              "light": light.to_dict(), "size": list(ctx.options.size),
              "quality": ctx.options.quality.as_dict()}
    atomic.write_json(ctx.record_path(key), record)
    return record


def _existing_record(ctx: BakeContext, key: str) -> dict | None:
    """The record of a finished image, if its file is there and intact."""
    try:
        record = json.loads(ctx.record_path(key).read_text())
        path = ctx.directory / record["file"]
        if path.is_file() and _sha256_file(path) == record["sha256"]:
            return record
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return None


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


def ensure_images(ctx: BakeContext, lights: Sequence[Light], runner: JobRunner | None = None,
                  what: str = "basis images") -> tuple[list[dict], dict]:
    """Render the lights whose images are missing; return records (in order) and timings.

    A render that fails at POV-Ray's start-up (:data:`TRANSIENT_RETRIES`) is run again.
    """
    start = time.perf_counter()
    keys = [ctx.key(light) for light in lights]
    records: dict[str, dict] = {}
    for key in keys:
        if (record := _existing_record(ctx, key)) is not None:
            records[key] = record
    missing = [(light, key) for light, key in zip(lights, keys, strict=True)
               if key not in records]
    missing = list({key: (light, key) for light, key in missing}.values())
    rendered: list[float] = []
    if missing:
        runner = runner or LocalRunner(ctx.options.jobs)
        jobs = {key: (_job(ctx, light, key), light) for light, key in missing}
        progress = RenderProgress(len(jobs), what, quiet=ctx.options.quiet)
        try:
            pending = [job for job, _ in jobs.values()]
            for attempt in range(1 + TRANSIENT_RETRIES):
                retry = []
                for result in runner.run(pending, progress.update):
                    if not result.ok:
                        if attempt < TRANSIENT_RETRIES and _transient_failure(result):
                            retry.append(result.job.key)
                            continue
                        raise PovskyError(f"rendering {result.job.label} failed: "
                                          f"{result.message}\n  full POV-Ray log: "
                                          f"{result.job.log}")
                    records[result.job.key] = _finish_image(ctx, jobs[result.job.key][1],
                                                            result)
                    rendered.append(result.seconds)
                    progress.finished(result.job, result.seconds)
                if not retry:
                    break
                pending = [_job(ctx, jobs[key][1], key) for key in retry]
        finally:
            progress.close()
    timings = {"rendered": len(rendered), "reused": len(set(keys)) - len(rendered),
               "render_seconds": rendered, "wall_seconds": time.perf_counter() - start}
    return [records[key] for key in keys], timings


@contextlib.contextmanager
def locked(directory: Path) -> Iterator[None]:
    """Hold the bake directory's lock: a second bake into it fails clearly instead of mixing."""
    lock = _lock(directory)
    try:
        yield
    finally:
        lock.release()


def _lock(directory: Path) -> FileLock:
    Path(directory).mkdir(parents=True, exist_ok=True)
    lock = FileLock(str(directory / "lock"), timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise PovskyError(f"{directory}: another povsky bake is running in this directory; "
                          f"wait for it to finish (lock: {directory / 'lock'})") from None
    return lock


def manifest_data(ctx: BakeContext, records: list[dict], *, sky: dict | None = None,
                  extra: dict | None = None) -> dict:
    """The manifest of a finished bake: ``records`` in basis order.

    ``sky`` updates the ``sky`` section (a planned bake records ``"directions": "key-suns"``,
    ``"steering": "least-squares"``, its tolerance and metric); ``extra`` adds top-level
    sections (e.g. ``"plan"``).
    """
    width, height = ctx.options.size
    data = {
        "format": MANIFEST_FORMAT,
        "complete": True,
        "povsky_version": __version__,
        "povray_version": ctx.povray_version,
        "scene": {"path": str(ctx.scene.resolve()),
                  "sha256": ctx.analysis.files.get(ctx.scene.resolve(),
                                                   _sha256_file(ctx.scene)),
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
        return (f"baked {len(self.manifest['images'])} images into {self.directory} "
                f"({t['rendered']} rendered, {t['reused']} reused) in "
                f"{t['wall_seconds']:.1f} s{mean}")


def bake(scene: Path, options: BakeOptions, runner: JobRunner | None = None) -> BakeResult:
    """``povsky bake``: render every missing basis image and write the manifest."""
    ctx = prepare(scene, options)
    lock = _lock(ctx.directory)
    try:
        records, timings = ensure_images(ctx, basis_lights(ctx), runner)
        manifest = manifest_data(ctx, records)
        atomic.write_json(ctx.directory / MANIFEST, manifest)
    finally:
        lock.release()
    return BakeResult(ctx.directory, manifest, timings)


def render_light(scene: Path, options: BakeOptions, light: Light, output: Path | None = None,
                 runner: JobRunner | None = None) -> tuple[Path, dict]:
    """``povsky render``: one image with the bake's settings; cached like basis images."""
    ctx = prepare(scene, options)
    lock = _lock(ctx.directory)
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


def print_summary(text: str) -> None:
    print(text, file=sys.stderr)
