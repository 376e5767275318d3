"""The renders behind ``povsky daylight``: the scene seen from its sensors.

Two bakes of the scene, each with its camera replaced (``BakeOptions.camera``):

* the **hemisphere bake** (``OUT/bake``): the sensors' hemispheres (one image row per sensor,
  :mod:`povsky.pov.sensorcam`) as a complete steerable sky basis (sky images, overcast, escape
  pass, constant layer), the ground glow (one image, :func:`povsky.pov.lights.ground_light`)
  and the sun's keys (``sun-total``: radiosity on, no disc: the sun's light off every surface
  the sensors see, per unit beam) on the key grid of :mod:`povsky.sensors.annual`;
* the **probe bake** (``OUT/probe``): a white disc per sensor, radiosity off, lit by each hour's
  sun alone (``sun-bare``): the beam on the sensor, exact per hour, batched as animation
  frames.

Both are rendered through the bake's one renderer (:func:`povsky.bake.baker.ensure_images`):
keyed, recorded, reused by a later run, progress per image, any runner (a Dask farm).
Electric light is not daylight: the scene's lamps are dropped (``--lights drop``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from povsky import atomic, images
from povsky.bake.baker import ensure_images
from povsky.bake.context import BakeOptions, prepare
from povsky.bake.execute import bake
from povsky.pov.lights import Light, ground_light, sun_light
from povsky.pov.runner import JobRunner
from povsky.pov.sensorcam import hemisphere_camera_sdl, probe_camera_sdl
from povsky.sensors.layout import (
    LUMA,
    hemisphere_size,
    probe_layout,
    probe_values,
    row_luminance,
)
from povsky.sensors.points import SensorSet

__all__ = ["SensorBakes", "hemisphere_options", "probe_options", "render_ground",
           "render_hemisphere_layers",
           "render_probes", "render_sun_keys", "sensor_bakes"]


@dataclass(frozen=True)
class SensorBakes:
    """The two bake directories and their options."""

    hemisphere: BakeOptions
    probe: BakeOptions

    @property
    def hemisphere_dir(self) -> Path:
        return Path(self.hemisphere.out)

    @property
    def probe_dir(self) -> Path:
        return Path(self.probe.out)


def _camera(directory: Path, sdl: str) -> Path:
    """The camera file beside the bake directory (``NAME.camera.inc``, written only when it
    changed; :func:`~povsky.bake.context.prepare` copies it into the bake)."""
    path = directory.with_name(f"{directory.name}.camera.inc")
    if not (path.is_file() and path.read_text(encoding="utf-8") == sdl):
        atomic.write_text(path, sdl)
    return path


def hemisphere_options(base: BakeOptions, sensors: SensorSet, rays: int, directory: Path
                       ) -> BakeOptions:
    """The hemisphere bake's options: the sensors' camera, one row per sensor, no
    supersampling (one pixel is one ray), the lamps dropped."""
    camera = _camera(directory, hemisphere_camera_sdl(sensors.points, sensors.normals, rays))
    return replace(base, size=hemisphere_size(len(sensors), rays), camera=camera,
                   quality=replace(base.quality, supersample=1), lights="drop",
                   out=directory)


def probe_options(base: BakeOptions, sensors: SensorSet, directory: Path) -> BakeOptions:
    """The probe bake's options: a disc per sensor seen by one ray each."""
    camera = _camera(directory, probe_camera_sdl(sensors.points, sensors.normals))
    return replace(base, size=probe_layout(len(sensors)), camera=camera,
                   quality=replace(base.quality, supersample=1), lights="drop",
                   out=directory)


def sensor_bakes(base: BakeOptions, sensors: SensorSet, rays: int, out: Path) -> SensorBakes:
    """Both bakes' options under ``out`` (``bake/`` and ``probe/``)."""
    out = Path(out).resolve()
    return SensorBakes(hemisphere_options(base, sensors, rays, out / "bake"),
                       probe_options(base, sensors, out / "probe"))


def _render(scene: Path, options: BakeOptions, lights: Sequence[Light], runner, what: str,
            frames_per_process: int = 1) -> list[dict]:
    ctx = prepare(scene, options)
    try:
        records, _ = ensure_images(ctx, list(lights), runner, what, frames_per_process)
    finally:
        if ctx.lock_hold is not None:
            ctx.lock_hold.release()
    return records


def _read(directory: Path, record: dict) -> np.ndarray:
    return images.read_exr(directory / record["file"])


def bake_sky(scene: Path, bakes: SensorBakes, runner: JobRunner | None = None):
    """The hemisphere bake's complete sky basis (:func:`povsky.bake.execute.bake`)."""
    return bake(scene, bakes.hemisphere, runner)


def render_hemisphere_layers(scene: Path, bakes: SensorBakes, suns: np.ndarray,
                             ground: bool, runner: JobRunner | None = None
                             ) -> tuple[np.ndarray | None, np.ndarray]:
    """The ground glow (radiance 1 below the horizon, when ``ground``) and the sun-total
    renders (radiosity on, no disc, unit beam) at each key sun (K, 3, math frame) of the
    hemisphere bake, in one preparation of the scene and one pass over the job slots; each
    sensor's mean luminance in each: ((S,) or None, (K, S)).  The images are read one at a time
    and reduced to their rows (175 keys of 500 sensors x 1024 rays are 1.1 GB as images)."""
    keys = [sun_light(s, kind="sun-total", label="sun key") for s in
            np.asarray(suns, dtype=float).reshape(-1, 3)]
    if not keys and not ground:
        return None, np.zeros((0, bakes.hemisphere.size[1] - 1))
    records = _render(scene, bakes.hemisphere, [ground_light()] * bool(ground) + keys, runner,
                      "ground glow and sun keys" if ground else "sun keys")
    width, height = bakes.hemisphere.size
    rows = [row_luminance(_read(bakes.hemisphere_dir, r).reshape(1, -1), width, height)[0]
            for r in records]
    key_rows = np.stack(rows[int(bool(ground)):]) if keys else np.zeros((0, height - 1))
    return (rows[0] if ground else None), key_rows


def render_ground(scene: Path, bakes: SensorBakes, runner: JobRunner | None = None
                  ) -> np.ndarray:
    """The ground glow's image (radiance 1 below the horizon), (H, W, 3)."""
    (record,) = _render(scene, bakes.hemisphere, [ground_light()], runner, "ground glow")
    return _read(bakes.hemisphere_dir, record)


def render_sun_keys(scene: Path, bakes: SensorBakes, suns: np.ndarray,
                    runner: JobRunner | None = None) -> np.ndarray:
    """(K, S) each sensor's mean luminance in the sun-total render at each key sun
    (:func:`render_hemisphere_layers` without the ground)."""
    return render_hemisphere_layers(scene, bakes, suns, False, runner)[1]


def render_probes(scene: Path, bakes: SensorBakes, suns: np.ndarray, count: int,
                  runner: JobRunner | None = None, frames_per_process: int = 200
                  ) -> np.ndarray:
    """(F, count) the probe's luminance (cos x visibility per unit beam) at each sun (F, 3)."""
    suns = np.asarray(suns, dtype=float).reshape(-1, 3)
    if not len(suns):
        return np.zeros((0, count))
    lights = [sun_light(s, kind="sun-bare") for s in suns]
    records = _render(scene, bakes.probe, lights, runner, "sun probes", frames_per_process)
    return np.stack([probe_values(_read(bakes.probe_dir, r), count) @ LUMA for r in records])
