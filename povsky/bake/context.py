"""A bake's context: options, the scene analysed and rewritten, image keys, and the lock.

Every image is keyed by the definition of its light plus everything else that decides its
pixels (scene files, rewritten SDL, frame, quality, size, POV-Ray version), so re-running
renders only what is missing, a killed bake resumes, and a later request reuses every image
already rendered (:mod:`povsky.bake.baker` renders them).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import re
import weakref
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from filelock import FileLock, Timeout

from povsky import atomic, progress
from povsky.atomic import read_limited
from povsky.bake import manifest
from povsky.bake.bakedir import BAKE_FILES, BAKE_FOLDERS, MARKER, light_direction
from povsky.bake.manifest import MANIFEST
from povsky.daylight.frames import SceneFrame, parse_axis
from povsky.errors import ParameterError, PovskyError
from povsky.pov.analysis import SceneAnalysis
from povsky.pov.domes import check_sky_reachable, find_domes
from povsky.pov.filewrites import refusal as write_refusal
from povsky.pov.lights import (
    Light,
    SunStyle,
    basis_light,
    constant_light,
    lamps_light,
    overcast_light,
)
from povsky.pov.quality import Quality, get_quality
from povsky.pov.rewrite import needs_constant_layer, rewrite
from povsky.pov.runner import povray_version
from povsky.pov.scene import analyze
from povsky.pov.scenesun import SunSearch, check_mode, find_scene_suns
from povsky.resources import beside
from povsky.sky.directions import available, get_directions
from povsky.sky.fit import SkyPolynomial, fit_indicatrix
from povsky.sky.models import CieSky, indicatrix, parse_sky_model

#: identifiers whose value differs between a single render and a frame of an animation
_ANIMATION_WORDS = re.compile(rb"\b(frame_number|clock_on|clock_delta|initial_frame|final_frame|"
                              rb"initial_clock|final_clock)\b")
#: Bumped whenever povsky's generated SDL changes meaning; part of every image key.
SDL_REVISION = 2  # 2: one copy per layer, literal edits only


def direction_table(direction_set: str, order: int) -> np.ndarray | None:
    """The stored directions of ``direction_set`` at ``order``, None when it has none there."""
    if order not in available().get(direction_set, ()):
        return None
    return get_directions(direction_set, order)


@dataclass(frozen=True)
class BakeOptions:
    """Options shared by bake, render and the commands built on them."""

    size: tuple[int, int] = (320, 240)
    quality: Quality = field(default_factory=lambda: get_quality("draft"))
    order: int = 2
    directions: str | None = None  # default: "paper" for order 2, else "optimal"
    fit: str = "solid-angle"  # lower image error than the paper's angle fit (docs/results.md)
    sky: str = "cie:12"
    overcast: str = "image"  # "image": exact extra light; "fit": the paper's v0 (section 4.4)
    lights: str = "keep"  # "keep": a lamps layer; "drop": remove the scene's light sources
    #: the scene's own sun (povsky.pov.scenesun): "replace" (povsky's sun takes its design),
    #: "keep" (it stays in the lamps layer) or "drop"
    scene_sun: str = "replace"
    north: str | None = None
    up: str | None = None
    jobs: int | None = None
    library_paths: tuple[Path, ...] = ()
    out: Path | None = None
    quiet: bool = False
    #: a Dask scheduler (``tcp://host:8786``) that runs the povray jobs (povsky.bake.runners);
    #: with ``shared_fs`` its workers see the bake directory at the same path
    scheduler: str | None = None
    shared_fs: bool = False
    #: sky domes (povsky.pov.domes) kept as the scene has them, as FILE:LINE (--keep-dome)
    keep_dome: tuple[str, ...] = ()
    #: bake into a directory that holds a finished bake of another scene (--force)
    force: bool = False
    #: an SDL file whose ``camera`` replaces the scene's in every render (the sensors of
    #: ``povsky daylight``: :mod:`povsky.pov.sensorcam`); it is copied into the bake and keyed
    camera: Path | None = None

    @property
    def direction_set(self) -> str:
        return self.directions or ("paper" if self.order == 2 else "optimal")


#: The largest image povsky renders, each way, supersampling included (``--size`` times
#: ``--supersample``): 16384 x 16384 is 3 GB a float image, more than a machine composes often.
MAX_SIDE = 16384


def parse_size(text: str) -> tuple[int, int]:
    """``WxH`` -> (W, H), a clear error for anything else (naming the limit)."""
    width, sep, height = text.lower().partition("x")
    try:
        size = (int(width), int(height))
    except ValueError:
        size = (0, 0)
    if not sep or min(size) < 1:
        raise ParameterError("size", f"expected WIDTHxHEIGHT such as 320x240; got {text!r}")
    if max(size) > MAX_SIDE:
        raise ParameterError("size", f"{size[0]}x{size[1]} is larger than povsky renders: at most "
                          f"{MAX_SIDE} pixels each way")
    return size


def check_render_size(options: BakeOptions) -> None:
    """PovskyError naming the options when ``--size`` times ``--supersample`` is more than
    :data:`MAX_SIDE` pixels each way (POV-Ray would render for hours, then povsky could not
    hold the image)."""
    width, height = options.size
    factor = options.quality.supersample
    if max(width, height) > MAX_SIDE:
        raise ParameterError("size", f"{width}x{height} is larger than povsky renders: at most "
                          f"{MAX_SIDE} pixels each way")
    if factor > 1 and max(width, height) * factor > MAX_SIDE:
        raise PovskyError(f"--size {width}x{height} with supersample {factor} (--supersample "
                          "or --quality) renders "
                          f"{width * factor}x{height * factor} pixels; povsky renders at most "
                          f"{MAX_SIDE} each way: lower --size or --supersample")


def default_bake_dir(scene: Path) -> Path:
    """``SCENE.povsky/`` beside the scene (in the current folder for a bundled scene of an
    installed povsky)."""
    return beside(scene, ".povsky")


def sha256_file(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def canonical_json(data: object) -> str:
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
    #: the scene's own suns (``analysis`` is as the bake sees it: without a removed sun's
    #: lamp reasons) and the design povsky's sun takes (``--scene-sun replace``), if any
    scene_suns: SunSearch | None = None
    sun_style: SunStyle | None = None
    #: the rewritten copies' names (relative to ``sdl/``) -> the user's files (same lines)
    copies: dict[str, Path] = field(default_factory=dict)
    #: each layer's copy of the main file (povsky.pov.rewrite.LAYERS); "sky" is rewritten_main
    layer_mains: dict[str, Path] = field(default_factory=dict)
    #: this context's hold on the bake directory's lock (shared by its copies; see prepare)
    lock_hold: object | None = field(default=None, repr=False, compare=False)
    #: sha256 of the camera that replaces the scene's (``BakeOptions.camera``), None without
    camera_sha256: str | None = None

    @property
    def sdl_dir(self) -> Path:
        return self.directory / "sdl"

    @property
    def image_dir(self) -> Path:
        return self.directory / "images"

    @functools.cached_property
    def rewritten_sha256(self) -> str:
        """Hash of the rewritten main file (read once, not once per image key)."""
        return sha256_file(self.rewritten_main)

    @functools.cached_property
    def batchable(self) -> bool:
        """False when the scene reads what POV-Ray's animation mode changes (``frame_number``,
        ``clock_on``, ``initial_frame``...): the bake's batches (several renders as frames of
        one animation, :func:`povsky.bake.baker.ensure_images`) would then render another
        scene than a single render does, so each render runs alone."""
        return not any(_ANIMATION_WORDS.search(data) for data in self.analysis.sources.values())

    @property
    def has_constant(self) -> bool:
        """The scene has fog or emitting media: a constant layer (:func:`constant_light`)."""
        return "constant" in self.layer_mains

    def layer_of(self, light: Light) -> str:
        """Which copy of the scene renders ``light`` (:data:`povsky.pov.rewrite.LAYERS`): the
        lamps layer its own, the fog's glow the constant one, a direct render the scene as
        written (with or without its lamps), every other light the sky copy."""
        if light.kind == "lamps":
            return "lamps"
        if light.kind == "constant":
            return "constant"
        if light.kind == "direct":
            if light.lamps and "full" in self.layer_mains:
                return "full"
            return "constant" if self.has_constant else "sky"
        return "sky"

    def camera_include(self, layer: str) -> str:
        """The wrapper's line that replaces the scene's camera (POV-Ray keeps the last camera
        it parses), relative to ``layer``'s folder; empty without ``BakeOptions.camera``."""
        if self.camera_sha256 is None:
            return ""
        name = CAMERA_FILE if layer == "sky" else f"../{CAMERA_FILE}"
        return f'#include "{name}"'

    def layer_dir(self, layer: str) -> Path:
        """Where povray runs for ``layer``: ``sdl/`` for the sky copy, else its own folder."""
        return self.sdl_dir if layer == "sky" else self.sdl_dir / f"povsky_layer_{layer}"

    def styled(self, light: Light) -> Light:
        """``light`` with its sun in the design of the scene's own sun (``--scene-sun
        replace``; :attr:`sun_style`).  Every render of the bake passes here
        (:meth:`key`, :func:`povsky.bake.baker.ensure_images`), so the sun's direct frames,
        its bounced-light keys, the pilots and direct renders with the sun all carry it."""
        sun = light.sun
        if self.sun_style is None or sun is None or sun.tint is not None or sun.area is not None:
            return light
        return light.with_sun_style(self.sun_style)

    def key(self, light: Light) -> str:
        """The image key: a hash of the light and of everything else that sets its pixels."""
        return self.key_of(self.styled(light).to_dict())

    def key_of(self, light: dict) -> str:
        """The key of a light given as its ``to_dict()`` (as an image record keeps it): what
        :func:`existing_record` recomputes to check a record against its own name."""
        width, height = self.options.size
        data = {
            "sdl_revision": SDL_REVISION,
            "light": light,
            "frame": {"up": self.frame.up.tolist(), "north": self.frame.north.tolist(),
                      "east": self.frame.east.tolist()},
            "quality": self.options.quality.as_dict() | {"name": None},
            "size": [width, height],
            "scene": {str(k): v for k, v in sorted(self.analysis.files.items())},
            "rewritten": self.rewritten_sha256,
            "lights": self.options.lights,
            "povray": self.povray_version,
        }
        if self.scene_suns is not None and self.scene_suns.sun is not None:
            data["scene_sun"] = self.options.scene_sun  # scenes without a sun keep their keys
        if self.camera_sha256 is not None:
            data["camera"] = self.camera_sha256  # bakes with the scene's camera keep their keys
        return hashlib.sha256(canonical_json(data).encode()).hexdigest()[:16]

    def image_path(self, key: str) -> Path:
        return self.image_dir / f"{key}.exr"

    def record_path(self, key: str) -> Path:
        return self.image_dir / f"{key}.json"

    def polynomial_for(self, order: int, fit: str) -> SkyPolynomial:
        """The fit of this context's sky indicatrix at another order and weighting."""
        return fit_indicatrix(lambda t: indicatrix(self.sky, t), order, fit)

    def with_order(self, order: int, fit: str, directions: str | None) -> BakeContext:
        """This context for another order and fit (the image keys depend on neither)."""
        options = replace(self.options, order=order, fit=fit, directions=directions)
        table = direction_table(options.direction_set, order)
        return replace(self, options=options, polynomial=self.polynomial_for(order, fit),
                       directions=np.zeros((0, 3)) if table is None else table)


#: The copy of ``BakeOptions.camera`` in the bake's ``sdl/`` folder.
CAMERA_FILE = "povsky_camera.inc"


def _install_camera(options: BakeOptions, sdl_dir: Path) -> str | None:
    """Copy ``options.camera`` into ``sdl_dir`` (atomically); its sha256, None without one."""
    if options.camera is None:
        return None
    source = Path(options.camera)
    try:
        text = source.read_bytes()
    except OSError as exc:
        raise PovskyError(f"{source}: cannot read the camera file ({exc.strerror})") from None
    target = sdl_dir / CAMERA_FILE
    if source.resolve() != target.resolve():
        sdl_dir.mkdir(parents=True, exist_ok=True)
        atomic.write_bytes(target, text)
    return hashlib.sha256(text).hexdigest()


def prepare(scene: Path, options: BakeOptions) -> BakeContext:
    """Analyse and rewrite the scene into its bake directory (the user's files are only read)."""
    scene = Path(scene)
    if scene.is_dir():
        raise PovskyError(f"{scene} is a folder, not a scene file: give the .pov file")
    if not scene.is_file():
        raise PovskyError(f"{scene}: no such scene file")
    check_render_size(options)
    analysis = analyze(scene, options.library_paths)
    refused = write_refusal(analysis)  # before anything is written or rendered
    if refused is not None:
        raise PovskyError(refused)
    up = parse_axis(options.up, "--up") if options.up else np.asarray(analysis.up, dtype=float)
    north = parse_axis(options.north, "--north") if options.north else None
    frame = SceneFrame.make(up, north, analysis.handedness)
    sky = parse_sky_model(options.sky)
    polynomial = fit_indicatrix(lambda t: indicatrix(sky, t), options.order, options.fit)
    directions = get_directions(options.direction_set, options.order)
    # resolved once here (and in acquire_lock): '../BAKE' from a subfolder and the scene's
    # resolved copies must compare as paths under one another
    directory = (Path(options.out) if options.out else default_bake_dir(scene)).resolve()
    mode = check_mode(options.scene_sun)
    # nothing is written into the bake directory before its lock is held: a second bake of
    # another scene into it must not replace the SDL a running bake renders from
    hold = LockHold(directory)
    try:
        check_same_scene(directory, scene, options.force)
    except PovskyError:
        hold.release()
        raise
    # sky domes: povsky's sky takes their place, as it takes the sky_sphere's (domes.py)
    domes = find_domes(analysis, options.keep_dome, up=tuple(float(v) for v in frame.up))
    check_sky_reachable(analysis, domes)
    cuts = domes.cuts()
    suns = find_scene_suns(analysis, cache_dir=directory / "sdl")
    suns.check_unread(options.scene_sun)
    removed = suns.removed(mode)
    rewritten = rewrite(domes.for_bake(analysis), directory / "sdl", options.lights,
                        removed=removed, cuts=cuts)
    layers = {"sky": Path(rewritten.main)}
    wanted = []
    if options.lights == "keep":
        wanted += ["lamps", "full"]
    if needs_constant_layer(analysis):
        wanted.append("constant")
    for layer in wanted:
        copy = rewrite(domes.for_bake(analysis), directory / "sdl" / f"povsky_layer_{layer}",
                       options.lights, removed=removed, layer=layer, cuts=cuts)
        layers[layer] = Path(copy.main)
    camera = _install_camera(options, directory / "sdl")
    return BakeContext(scene=scene, options=options, camera_sha256=camera,
                       analysis=suns.for_bake(domes.for_bake(analysis), mode),
                       frame=frame, directory=directory, rewritten_main=Path(rewritten.main),
                       povray_version=povray_version(), sky=sky, polynomial=polynomial,
                       directions=directions, scene_suns=suns, sun_style=suns.style(mode),
                       copies=dict(rewritten.copies), layer_mains=layers, lock_hold=hold)


def remove_copies(ctx: BakeContext) -> None:
    """Delete the copies of the user's files that :func:`prepare` wrote (every layer's), and
    the folders made for them that are left empty: what a scene that does not parse leaves."""
    folders = {ctx.sdl_dir, *(Path(main).parent for main in ctx.layer_mains.values())}
    for folder in folders:
        for rel in ctx.copies:
            copy = folder / rel
            with contextlib.suppress(OSError):
                copy.unlink(missing_ok=True)
            for parent in copy.parents:
                if parent == folder or not parent.is_relative_to(folder):
                    break
                with contextlib.suppress(OSError):
                    parent.rmdir()  # only when empty


def basis_lights(ctx: BakeContext) -> list[Light]:
    """The lights a full bake renders: one per basis direction, overcast, lamps if any."""
    lights = [basis_light(ctx.sky, ctx.polynomial, d) for d in ctx.directions]
    if ctx.options.overcast == "image":
        lights.append(overcast_light())
    if ctx.options.lights == "keep" and ctx.analysis.has_lamps:
        lights.append(lamps_light())
    return lights


def constant_lights(ctx: BakeContext) -> list[Light]:
    """The constant layer's render (fog's and emitting media's glow), if the scene has one."""
    return [constant_light()] if ctx.has_constant else []


#: The largest image record (``images/<key>.json``) read; real ones are ~2 KB.
RECORD_MAX_BYTES = 1 << 20


def image_file(key: str) -> str:
    """The one file name an image record may name: ``images/<key>.exr``."""
    return f"images/{key}.exr"


def record_problem(ctx: BakeContext, key: str, record: dict) -> str | None:
    """Why ``record`` is not the record of image ``key`` under ``ctx``, or None when it is:
    it must name ``images/<key>.exr`` and nothing else, its key must be the hash of its
    light and this bake's settings (recomputed), its kind and direction must be its light's,
    and the file must be intact and carry the key."""
    from povsky.images import read_exr_header

    if record.get("key") != key:
        return f"its key {record.get('key')!r} is not {key}"
    if record.get("file") != image_file(key):
        return f"it names {record.get('file')!r}, not {image_file(key)}"
    light = record["light"]
    if ctx.key_of(light) != key:
        return "its light and this bake's settings hash to another key"
    if record.get("kind") != light.get("kind"):
        return f"its kind {record.get('kind')!r} is not its light's {light.get('kind')!r}"
    direction = record.get("direction")
    if (None if direction is None else [float(v) for v in direction]) != light_direction(light):
        return "its direction is not its light's"
    path = ctx.directory / image_file(key)
    if path.is_symlink() or not path.is_file():
        return f"{path} is missing"
    if sha256_file(path) != record.get("sha256"):
        return f"{path} is not the file it recorded"
    if read_exr_header(path).metadata.get("povsky:key", key) != key:
        return f"{path} is another image's"
    return None


def existing_record(ctx: BakeContext, key: str) -> dict | None:
    """The record of a finished image, if it is this key's own (:func:`record_problem`) and
    its file is there and intact; else None (the image is rendered again)."""
    try:
        record = json.loads(read_limited(ctx.record_path(key), "an image record",
                                         RECORD_MAX_BYTES))
        if record_problem(ctx, key, record) is None:
            return record
    except (OSError, ValueError, KeyError, TypeError, IndexError, AttributeError,
            PovskyError):
        pass
    return None


@contextlib.contextmanager
def locked(directory: Path) -> Iterator[None]:
    """Hold the bake directory's lock: a second bake into it fails clearly instead of mixing."""
    lock = acquire_lock(directory)
    try:
        yield
    finally:
        lock.release()


#: the bake-directory locks this process holds, by directory: a lock is re-entrant within
#: one process (prepare holds it for its context, the bake and its stages nest inside)
_HELD: dict[Path, FileLock] = {}


#: The partial files a killed render leaves in ``images/`` (povsky.bake.baker: a render's
#: ``<key>.partial.exr``, a batch's ``batch_<hash>.partial-<frame>.exr``, POV-Ray's trace
#: state): the clean-up removes these names and nothing else.
_PARTIAL = re.compile(r"(batch_)?[0-9a-f]{16}\.partial(-\d*)?\.(exr|pov-state)")


def _bake_dir_problem(directory: Path) -> str | None:
    """Why povsky must not bake into ``directory`` (None: it may).  It may when the folder is
    new or empty, or povsky's own: its marker, a povsky manifest, or (a bake killed before
    markers) a lock and only povsky's names.  Its own folders must be real folders."""
    if not directory.exists():
        return None
    if not directory.is_dir():
        return f"{directory} is a file, not a folder: choose another --out"
    for name in BAKE_FOLDERS:
        path = directory / name
        if path.is_symlink():
            return (f"{path} is a symbolic link (to {os.readlink(path)}); povsky writes its "
                    "bake only into real folders of the bake directory: remove the link or "
                    "choose another --out")
        if path.exists() and not path.is_dir():
            return (f"{path} is a file, not the folder povsky keeps its {name} in: move it "
                    "away or choose another --out")
    for name in BAKE_FILES:
        path = directory / name
        if path.is_symlink() or (path.exists() and not path.is_file()):
            return (f"{path} is not a plain file as povsky writes it: move it away or choose "
                    "another --out")
    names = sorted(p.name for p in directory.iterdir())
    if not names or MARKER in names:
        return None
    if _povsky_manifest(directory / "manifest.json"):
        return None
    if "lock" in names and set(names) <= {*BAKE_FOLDERS, *BAKE_FILES}:
        return None
    foreign = [n + ("/" if (directory / n).is_dir() else "") for n in names]
    listed = ", ".join(foreign[:4]) + (f" and {len(foreign) - 4} more" if len(foreign) > 4
                                       else "")
    return (f"{directory} is not a povsky bake directory: it holds {listed} and no povsky "
            "manifest; povsky bakes only into a new or empty folder or its own bake "
            "directory (it would overwrite or delete files there): choose another --out")


def _povsky_manifest(path: Path) -> bool:
    """True when ``path`` is a manifest povsky wrote (a valid one, with a povsky version)."""
    data = manifest.read_if_valid(path.parent) if path.name == MANIFEST else None
    return data is not None and "povsky_version" in data


def check_same_scene(directory: Path, scene: Path, force: bool = False) -> None:
    """PovskyError unless ``force`` when ``directory`` holds a finished bake of a scene other
    than ``scene``: baking there would silently replace that bake."""
    try:
        baked = str((manifest.section(directory, "scene") or {})["path"])
    except (KeyError, TypeError):
        return
    if force or Path(baked) == Path(scene).resolve():
        return
    raise ParameterError("out", f"{directory} holds a finished bake of {baked}, not of "
                      f"{Path(scene).resolve()}; baking this scene there replaces it: give "
                      "--force to do so, or choose another --out")


def check_bake_dir(directory: Path) -> None:
    """PovskyError (naming the folder and what to do) unless povsky may bake into it."""
    problem = _bake_dir_problem(Path(directory))
    if problem is not None:
        raise ParameterError("out", f"{problem}")


def acquire_lock(directory: Path, *, wait: bool = True, quiet: bool = False) -> FileLock:
    """Take the bake directory's lock, waiting while another process holds it (saying so
    unless ``quiet``; without ``wait``, PovskyError instead) and, when this process did not
    hold it yet, remove the partial images a killed run left behind.

    Every command waits, bakes and renders as composing commands do: a second ``povsky
    render`` or ``bake`` of the same scene starts when the first is done, and then finds
    what it rendered (the lock is an OS file lock: a killed holder frees it at once).

    The directory must be povsky's (:func:`check_bake_dir`: new, empty or a bake); it gets
    its marker.  The lock is re-entrant within a process: each ``acquire_lock`` is matched by
    one ``release()`` of the returned lock, and the lock is free when the last one is released.
    """
    directory = Path(directory).resolve()
    held = _HELD.get(directory)
    if held is None or not held.is_locked:
        check_bake_dir(directory)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError("out", f"cannot create {directory}: {exc.strerror}") from None
    lock = _HELD.setdefault(directory, FileLock(str(directory / "lock"), timeout=0))
    first = not lock.is_locked
    try:
        try:
            lock.acquire()
        except Timeout:
            if not wait:
                raise
            if not quiet:
                progress.message(f"povsky: waiting for another povsky working in {directory} "
                                 f"(its lock {directory / 'lock'}) to finish; Ctrl-C to stop")
            lock.acquire(timeout=-1, poll_interval=0.1)
    except Timeout:
        raise PovskyError(f"{directory}: another povsky bake is running in this directory; "
                          f"wait for it to finish (lock: {directory / 'lock'})") from None
    except RuntimeError as exc:  # filelock: this very thread holds it through another object
        raise PovskyError(f"{directory}: this program already holds the bake's lock "
                          f"({directory / 'lock'}) through another lock object, so waiting "
                          f"for it would never end ({exc})") from None
    except OSError as exc:
        raise PovskyError(f"{directory}: cannot take the bake's lock "
                          f"({directory / 'lock'}: {exc.strerror or exc})") from None
    if first:  # partial renders of a run that was killed (nothing else writes here now)
        if not (directory / MARKER).exists():
            try:
                atomic.write_text(directory / MARKER, "povsky bake directory\n")
            except PovskyError:
                lock.release()
                raise
        images = directory / "images"
        stale = [e for e in os.scandir(images) if _PARTIAL.fullmatch(e.name)] \
            if images.is_dir() else []
        for entry in stale:
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
    return lock


class LockHold:
    """One hold on a bake directory's lock, released when the last reference goes (a
    :class:`BakeContext` and its ``dataclasses.replace`` copies share one) or on
    :meth:`release`."""

    def __init__(self, directory: Path):
        self.lock = acquire_lock(directory)
        self._finalizer = weakref.finalize(self, self.lock.release)

    def release(self) -> None:
        self._finalizer()


def options_record(ctx: BakeContext) -> dict:
    """What :func:`options_from_record` needs to prepare this bake again (manifest
    ``options``): a later sun render for a still must key and render exactly like the bake."""
    o = ctx.options
    return {"size": list(o.size), "quality": o.quality.as_dict(), "order": o.order,
            "directions": o.directions, "fit": o.fit, "sky": o.sky, "overcast": o.overcast,
            "lights": o.lights, "scene_sun": o.scene_sun, "up": ctx.frame.up.tolist(),
            "north": ctx.frame.north.tolist(),
            "library_paths": [str(p) for p in o.library_paths],
            "keep_dome": list(o.keep_dome)} | (
                {"camera": CAMERA_FILE} if ctx.camera_sha256 is not None else {})


def options_from_record(record: dict, directory: Path, **overrides) -> BakeOptions:
    """:class:`BakeOptions` of a bake from its manifest's ``options`` (PovskyError if absent)."""
    try:
        q = record["quality"]
        quality = Quality(str(q["name"]), dict(q["radiosity"]), int(q["supersample"]))
        fields = {"size": tuple(int(v) for v in record["size"]), "quality": quality,
                  "order": int(record["order"]), "directions": record["directions"],
                  "fit": str(record["fit"]), "sky": str(record["sky"]),
                  "overcast": str(record["overcast"]), "lights": str(record["lights"]),
                  # bakes from before --scene-sun left the scene's sun in the lamps layer
                  "scene_sun": str(record.get("scene_sun", "keep")),
                  "up": ",".join(repr(float(v)) for v in record["up"]),
                  "north": ",".join(repr(float(v)) for v in record["north"]),
                  "library_paths": tuple(Path(p) for p in record["library_paths"]),
                  "keep_dome": tuple(str(v) for v in record.get("keep_dome", ()))}
        if record.get("camera"):  # the bake's own copy (BakeOptions.camera)
            fields["camera"] = directory / "sdl" / str(record["camera"])
    except (KeyError, TypeError, ValueError):
        raise PovskyError(f"{directory / MANIFEST}: no usable 'options' section (a bake from "
                          "an older povsky); bake the scene again to render sun images for "
                          "it") from None
    return replace(BakeOptions(**fields), out=directory, **overrides)
