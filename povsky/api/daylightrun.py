"""The year behind :func:`povsky.api.daylight.daylight`: render what the sensors need, compose
every sunlit hour, measure, write (the module docstring of :mod:`povsky.api.daylight`)."""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from povsky import progress as _progress
from povsky.errors import PovskyError

__all__ = ["DaylightResult", "accuracy_text", "daylight_factor", "plan_year", "run_year",
           "year_hour_index"]

#: 100 x the unobstructed horizontal illuminance of the overcast sky of zenith luminance 1
#: (eq. 8: the integral of (1 + 2 cos t) / 3 cos t over the hemisphere is 7 pi / 9).
_OVERCAST_HORIZONTAL = 7.0 * np.pi / 9.0
#: A sensor whose daylight factor is below this (%) sees almost no sky: said (inside a sofa?).
DARK_DF = 0.01


def accuracy_text(rays: int, quality: str, keys: tuple[int, int]) -> str:
    """What the sensor values' error is expected to be and what tightens it (measured:
    docs/sensors.md, docs/daylighting.md)."""
    edge = {1024: "within 3 % of the view factor for openings a/h >= 0.5, 10 % at a/h = 0.25",
            4096: "within 0.5 % for a/h >= 0.5 and 2.3 % at a/h = 0.25"}.get(
        rays, f"about +-{100 * np.pi / rays:.1f} % of an opening's light per ray at its edge")
    inter = {"draft": "the interreflected light 16 % low on average against final (one "
                      "bounce; 26 % RMS per sensor in a grey room)",
             "medium": "the interreflected light 4 % low on average against final (two "
                       "bounces; 7 % RMS per sensor in a grey room)",
             "final": "the interreflected light within 0.2 % of a fourth bounce (a grey room)"
             }.get(quality, f"the interreflected light at the {quality} preset")
    return (f"Sensors: {rays} cosine-weighted rays each ({edge}); radiosity {quality}: {inter}; "
            f"the sun's light off the room interpolated between {keys[0]} x {keys[1]} keys "
            "(the direct beam is exact per hour). To tighten: --rays 4096, --quality final, "
            "--sun-keys 13x25.")


def daylight_factor(sky_bake, ground: np.ndarray | None, rho: float) -> np.ndarray:
    """(S,) the daylight factor (%) under the CIE overcast sky (eq. 8): the sensors'
    illuminance from the bake's overcast image (and the ground glow it lights, rho x 7/9 of
    the zenith luminance) over the sky's unobstructed horizontal illuminance."""
    from povsky.compose.sensorframes import image_illuminance

    if "overcast" not in sky_bake.kinds:
        raise PovskyError(f"{sky_bake.path}: the sensor bake has no overcast image; run povsky "
                          "daylight again with a new --out")
    basis = sky_bake.load_basis()
    img = basis[sky_bake.kinds.index("overcast")]
    e = image_illuminance(img, sky_bake.width, sky_bake.height) / 1000.0
    if ground is not None and rho > 0:
        e = e + ground / 1000.0 * rho * _OVERCAST_HORIZONTAL / np.pi
    return 100.0 * e / _OVERCAST_HORIZONTAL


@dataclass
class DaylightResult:
    """What :func:`daylight` wrote and measured."""

    out: Path
    summary: dict
    files: list[Path] = field(default_factory=list)
    illuminance: np.ndarray | None = None  # (hours, sensors) lux, every hour of the year
    direct: np.ndarray | None = None  # (hours, sensors) lux, the beam alone
    df: np.ndarray | None = None  # (sensors,) %
    sensors: object = None  # the SensorSet

    def line(self) -> str:
        s = self.summary
        if "plan" in s:
            p = s["plan"]
            return (f"povsky daylight plan: {p['sensors']} sensors x {p['rays']} rays; "
                    f"{p['radiosity_renders']} radiosity renders of {p['image']} pixels "
                    f"(sky basis, overcast, ground, {p['sun_keys']} sun keys), "
                    f"{p['probe_frames']} probe frames (radiosity off), escape pass; "
                    f"{p['hours']} sunlit hours composed. {s['accuracy']}")
        t = s["timings"]
        a = s["annual"]
        return (f"povsky daylight: {s['sensors']['count']} sensors, "
                f"{s['weather']['sunlit_hours']} sunlit hours: DF mean "
                f"{s['daylight_factor']['mean']:.2f} %, sDA300/50% "
                f"{100 * a['sda300_50']:.0f} %, ASE1000,250h {100 * a['ase1000_250']:.0f} % "
                f"in {t['total_seconds']:.0f} s (renders {t['render_seconds']:.0f} s, "
                f"compose {t['compose_seconds']:.1f} s) -> {self.out}")


def year_hour_index(times) -> np.ndarray:
    """Each time's hour of the (non-leap) year, 0..8759, from its standard local time."""
    out = np.empty(len(times), dtype=int)
    for i, t in enumerate(times):
        day = t.timetuple().tm_yday - 1
        out[i] = day * 24 + t.hour
    return out


def _say(text: str) -> None:
    _progress.message(text)


def plan_year(scene: Path, out: Path, sensors, timeline, base, *, rays: int,
              sun_keys: tuple[int, int], hours: int | None, room, outdoor: bool):
    """What :func:`run_year` would render, without rendering (``povsky daylight --plan``)."""
    from povsky.pov.groundcheck import find_ground
    from povsky.pov.scene import analyze
    from povsky.sensors.layout import hemisphere_size

    beam = np.asarray(timeline.beam, dtype=float).reshape(-1)
    chosen = np.arange(len(beam))[:: max(1, int(hours or 1))]
    ground = find_ground(analyze(scene, base.library_paths))
    sky_images = 6 + 1  # order 2, the paper's six directions, and the overcast image
    keys = sun_keys[0] * sun_keys[1]
    w, h = hemisphere_size(len(sensors), rays)
    summary = {"plan": {"sensors": len(sensors), "source": sensors.source, "rays": rays,
                        "image": f"{w}x{h}", "sky_images": sky_images,
                        "ground_glow": not ground.found, "sun_keys": f"{sun_keys[0]}x"
                        f"{sun_keys[1]}", "radiosity_renders": sky_images + keys
                        + int(not ground.found), "probe_frames": int((beam[chosen] > 0).sum()),
                        "hours": int(len(chosen)), "out": str(out)},
               "room": room.describe() if room is not None else None, "outdoor": outdoor,
               "ground": ground.line(),
               "accuracy": accuracy_text(rays, base.quality.name, sun_keys)}
    return DaylightResult(out=out, summary=summary, sensors=sensors)


def run_year(scene: Path, out: Path, sensors, timeline, weather, base, *, rays: int,
             ground_reflectance: float | None, sun_keys: tuple[int, int], udi_high: float,
             hours: int | None, room, outdoor: bool, start: float):
    """Render, compose, measure and write; the :class:`~povsky.api.daylight.DaylightResult`."""
    from povsky.bake.bakedir import load_bake
    from povsky.bake.sensorbake import (
        bake_sky,
        render_hemisphere_layers,
        render_probes,
        sensor_bakes,
    )
    from povsky.compose.sensorframes import LUX_PER_KCD, sky_illuminance
    from povsky.pov.groundcheck import find_ground
    from povsky.pov.scene import analyze
    from povsky.report.daylightrun import write_outputs
    from povsky.sensors import metrics as m
    from povsky.sensors.annual import annual_illuminance, interpolate_keys, key_grid
    from povsky.sky.groundglow import check_reflectance, ground_weight

    count = len(sensors)
    suns = np.asarray(timeline.suns, dtype=float).reshape(-1, 3)
    beam = np.asarray(timeline.beam, dtype=float).reshape(-1)
    chosen = np.arange(len(suns))
    if hours:
        chosen = chosen[:: max(1, int(hours))]
    suns, beam = suns[chosen], beam[chosen]
    times = [timeline.times[i] for i in chosen]
    skies = timeline.skies.subset(chosen)
    diffuse = np.array([timeline.weather.frames[i].sky.diffuse_illuminance for i in chosen])
    sunny = beam > 0
    t_render = _time.perf_counter()
    bakes = sensor_bakes(base, sensors, rays, out)
    _say(f"povsky daylight: the sky basis at the sensors ({bakes.hemisphere_dir})")
    bake_sky(scene, bakes)
    sky_bake = load_bake(bakes.hemisphere_dir)
    analysis = analyze(scene, base.library_paths)
    ground = find_ground(analysis)
    if ground_reflectance is None:
        rho = 0.0 if ground.found else 0.2
    else:
        rho = check_reflectance(ground_reflectance)
    _say(f"povsky daylight: {ground.line()}" + (f"; ground glow {rho:g}" if rho else ""))
    grid = key_grid(suns[sunny], timeline.latitude, *sun_keys) if sunny.any() else None
    key_suns = grid.suns.reshape(-1, 3) if grid is not None else np.zeros((0, 3))
    if grid is not None:
        _say(f"povsky daylight: {grid.shape[0]} x {grid.shape[1]} sun keys")
    ground_rows, key_rows = render_hemisphere_layers(scene, bakes, key_suns, rho > 0)
    # lux per kcd/m^2 of ground radiance: pi x 1000 x the row's luminance
    ground_unit = None if ground_rows is None else LUX_PER_KCD * ground_rows
    # lux per klux of beam: pi x 1000 x the row's luminance per unit sun, over pi
    key_values = None if grid is None else 1000.0 * key_rows.reshape(*grid.shape, count)
    probe = np.zeros((len(suns), count))
    if sunny.any():
        _say(f"povsky daylight: the sun on every sensor at {int(sunny.sum())} sunlit hours")
        probe[sunny] = render_probes(scene, bakes, suns[sunny], count)
    render_seconds = _time.perf_counter() - t_render
    t_compose = _time.perf_counter()
    _say(f"povsky daylight: composing {len(suns)} hours")
    e_sky = sky_illuminance(sky_bake, suns, skies, normals=sensors.normals)
    bounced = np.zeros((len(suns), count))
    if grid is not None:
        bounced[sunny] = interpolate_keys(grid, key_values, suns[sunny])
    g_w = ground_weight(diffuse, beam, suns, rho) if rho > 0 else None
    e, e_direct = annual_illuminance(e_sky, beam, probe, bounced, ground_unit, g_w)
    df = daylight_factor(sky_bake, ground_unit, rho)
    dark = np.nonzero(df < DARK_DF)[0]
    if dark.size:
        where = ", ".join("({:.2f}, {:.2f}, {:.2f})".format(*sensors.points[k]) for k in dark[:3])
        _say(f"povsky daylight: note: {dark.size} of {count} sensors see almost no sky (DF "
             f"below {DARK_DF:g} %), e.g. at {where}: inside or under furniture? They count "
             "in the metrics as they are")
    # the year's hours (8760): night hours are dark; LM-83's occupied hours 08-18 standard
    index = year_hour_index(times)
    e_year = np.zeros((8760, count))
    d_year = np.zeros((8760, count))
    e_year[index], d_year[index] = e, e_direct
    hour_of_day = np.arange(8760) % 24 + 0.5
    occupied = m.lm83_occupied(hour_of_day)
    if hours:  # a quick look: only the composed hours count (night hours stay)
        composed = np.zeros(8760, bool)
        composed[index] = True
        night = ~np.isin(np.arange(8760), year_hour_index(timeline.times))
        occupied &= composed | night
    compose_seconds = _time.perf_counter() - t_compose
    da = m.daylight_autonomy(e_year, occupied)
    ase_share, ase_hours = m.annual_sunlight_exposure(d_year, occupied)
    udi = m.useful_daylight_illuminance(e_year, occupied, high=udi_high)
    cda = m.continuous_daylight_autonomy(e_year, occupied)
    summary = {
        "scene": str(scene),
        "weather": {"file": str(weather.path) if hasattr(weather, "path") else "",
                    "site": getattr(weather.site, "name", ""),
                    "latitude": timeline.latitude, "longitude": timeline.longitude,
                    "sunlit_hours": int(len(suns)), "occupied_hours": int(occupied.sum()),
                    "year_hours": 8760},
        "sensors": {"count": count, "source": sensors.source, "rays": rays,
                    "dark": int(dark.size),
                    "spacing": getattr(sensors.plane, "spacing", None),
                    "height": getattr(sensors.plane, "height", None)},
        "room": room.describe() if room is not None else None,
        "outdoor": bool(outdoor),
        "ground_reflectance": rho,
        "ground": ground.line(),
        "daylight_factor": m.daylight_factor_stats(df),
        "annual": {"da300_mean": float(da.mean()),
                   "sda300_50": m.spatial_daylight_autonomy(da),
                   "ase1000_250": float(ase_share), "ase_hours_max": float(ase_hours.max()),
                   "udi": {k: float(np.mean(v)) for k, v in udi.items()} | {"high": udi_high},
                   "cda300_mean": float(cda.mean()),
                   "blinds_hours": int(m.blinds_hours(d_year, occupied))},
        "accuracy": accuracy_text(rays, base.quality.name, sun_keys),
        "keys": grid.to_json() if grid is not None else None,
        "timings": {"render_seconds": round(render_seconds, 1),
                    "compose_seconds": round(compose_seconds, 2)},
    }
    columns = {"df_percent": df, "da300": da, "cda300": cda, "ase_hours": ase_hours,
               **{f"udi_{k}": v for k, v in udi.items()}}
    summary["timings"]["total_seconds"] = round(_time.perf_counter() - start, 1)
    files = write_outputs(out, sensors, summary, columns, e_year, d_year)
    return DaylightResult(out=out, summary=summary, files=files, illuminance=e_year,
                          direct=d_year, df=df, sensors=sensors)

