"""``povsky daylight``: illuminance where people work, the daylight factor and a climate-based
year (DA, sDA, ASE, UDI, cDA) from one bake of the scene seen from its sensors.

One call, :func:`daylight`: the sensors (a work plane over the camera's room, an explicit
rectangle or a Radiance ``.pts`` file), the weather year (EPW, TMY3, TMY2), then

1. the renders (:mod:`povsky.bake.sensorbake`): the sensors' hemispheres as a steerable sky
   basis, the ground glow when the scene has no ground, the sun's keys over the year's sun, and
   the probe of the beam on every sensor at every sunlit hour;
2. every hour composed (:mod:`povsky.compose.sensorframes`, :mod:`povsky.sensors.annual`);
3. the metrics (:mod:`povsky.sensors.metrics`) and the files (:mod:`povsky.report.daylightrun`).

Nothing is written outside ``out``; the user's scene is only read.
"""

from __future__ import annotations

import datetime as dt
import os
import time as _time
from pathlib import Path

import numpy as np

from povsky import progress as _progress
from povsky.api.checks import checked
from povsky.api.daylightrun import DaylightResult, _say, accuracy_text, plan_year, run_year
from povsky.errors import ParameterError, PovskyError, check
from povsky.progress import Callback

__all__ = ["DaylightResult", "daylight", "year_timeline"]

PathLike = str | os.PathLike

#: The defaults the accuracy statement is measured for (docs/daylight-metrics.md).
DEFAULT_RAYS = 1024
DEFAULT_QUALITY = "medium"
DEFAULT_SPACING = 0.5
DEFAULT_KEYS = (11, 19)


def year_timeline(weather, *, every_minutes: float = 60.0):
    """Every sunlit hour of the weather file's year as one timeline with each hour's Perez sky
    and beam (:func:`povsky.compose.weathersky.weather_sky_timeline`), the hours at their
    middle (hh:30) in the file's standard time."""
    from povsky.compose.weathersky import weather_sky_timeline
    from povsky.daylight.days import build_days_timeline
    from povsky.daylight.weatherframes import weather_frames
    from povsky.sky.perez import perez_sky

    site = weather.site
    year = 2025  # any non-leap year: a typical year's records are read by month, day, hour
    days = [dt.date(year, 1, 1) + dt.timedelta(days=k) for k in range(365)]
    timeline = build_days_timeline(days, site.latitude, site.longitude, site.tz,
                                   start="00:30", end="23:30", step_minutes=every_minutes,
                                   keep_night=False, place=site.name, max_frames=10**6)
    frames = weather_frames(timeline, weather, perez_sky)
    return weather_sky_timeline(timeline, frames, str(getattr(weather, "path", "")))


def _sensors(scene: Path, *, plane, plane_rect, spacing, points, up, options, out: Path):
    """The sensor set, the camera's room (None: a points file, or none around the camera)
    and whether the plane is outdoors (a rectangle where the camera has no room)."""
    from povsky.daylight.frames import SceneFrame, parse_axis
    from povsky.pov.scene import analyze
    from povsky.sensors.points import parse_rect, plane_grid, read_points

    if points is not None:
        if plane is not None or plane_rect is not None:
            raise ParameterError("points", "give a {points} file or a work {plane}, not both",
                                 refs=("points", "plane"))
        return read_points(points), None, False
    if plane is None:
        raise ParameterError("plane", "give the work plane's height ({plane} 0.8, scene "
                             "units above the floor) or a {points} file",
                             refs=("plane", "points"))
    height = float(plane)
    check("plane", np.isfinite(height), "a finite height", plane)
    analysis = analyze(scene, options.library_paths)
    up_vec = parse_axis(up, "--up") if up else np.asarray(analysis.up, dtype=float)
    frame = SceneFrame.make(up_vec, None, analysis.handedness)
    from povsky.pov.roomprobe import probe_room, room_sensors

    if plane_rect is not None:
        try:
            rect = parse_rect(plane_rect) if isinstance(plane_rect, str) else tuple(plane_rect)
        except ParameterError as exc:  # the points module names it "rect"
            raise ParameterError("plane_rect", exc.detail) from None
        try:  # the camera's room, if it has one: the rectangle and height must meet it
            room = probe_room(scene, out / "probe-room", frame.up,
                              library_paths=options.library_paths)
        except PovskyError:  # no room around the camera (outdoors): the rectangle places it
            room = None
        if room is not None:
            _check_in_room(room, height, rect)
        return plane_grid(frame.up, height, rect, spacing,
                          source=f"work plane at {height:g} over {rect}"), room, room is None
    room = probe_room(scene, out / "probe-room", frame.up,
                      library_paths=options.library_paths)
    return room_sensors(room, frame.up, height, spacing), room, False


def _check_in_room(room, height: float, rect) -> None:
    """A ParameterError unless the plane at ``height`` (its coordinate along up) over ``rect``
    meets the camera's room (between its floor and ceiling, overlapping its outline's
    extent): a plane wholly outside it is a typo, not a plan."""
    lo, hi = room.outline.min(axis=0), room.outline.max(axis=0)
    a, b = ("xyz"[i] for i in room.axes)
    extent = (f"the camera's room spans {a} {lo[0]:.3f}..{hi[0]:.3f} by {b} "
              f"{lo[1]:.3f}..{hi[1]:.3f}, floor at {room.floor:.3f}"
              + ("" if room.ceiling is None else f", ceiling at {room.ceiling:.3f}"))
    if height <= room.floor or (room.ceiling is not None and height >= room.ceiling):
        raise ParameterError("plane", f"{height:g} lies outside the camera's room ({extent}); "
                             "give a height between its floor and ceiling",
                             refs=("plane",))
    a0, b0, a1, b1 = rect
    if a1 <= lo[0] or a0 >= hi[0] or b1 <= lo[1] or b0 >= hi[1]:
        raise ParameterError("plane_rect", f"{a0:g},{b0:g},{a1:g},{b1:g} lies entirely outside "
                             f"the camera's room ({extent}); give a rectangle that overlaps "
                             "it, or leave {plane_rect} out to cover the whole room",
                             refs=("plane_rect",))


@checked
def daylight(scene: PathLike, *, weather: PathLike, out: PathLike | None = None,
             plane: float | None = None, plane_rect=None, spacing: float = DEFAULT_SPACING,
             points: PathLike | None = None, rays: int = DEFAULT_RAYS,
             quality: str = DEFAULT_QUALITY, ground_reflectance: float | None = None,
             sun_keys: tuple[int, int] = DEFAULT_KEYS, udi_high: float = 2000.0,
             up: str | None = None, north: str | None = None, jobs: int | None = None,
             library_paths=(), hours: int | None = None, plan: bool = False,
             progress: Callback | None = None) -> DaylightResult:
    """Bake what the weather year needs at the sensors, compose every hour and write the
    daylight factor, the annual metrics, maps, the points CSV, the hourly ``.ill``, a JSON
    summary and a report page into ``out`` (default ``SCENE.daylight/``).

    Sensors: ``plane`` (height above the floor of the camera's room, scene units, over that
    room; or over ``plane_rect`` "a0,b0,a1,b1" in the two scene axes other than up) at
    ``spacing``, or a ``points`` file (``x y z nx ny nz`` a line).  ``rays`` per sensor,
    ``quality`` the radiosity preset, ``ground_reflectance`` the ground glow (default 0.2 when
    the scene has no ground, none when it has), ``sun_keys`` (rows, columns) of the sun's keys,
    ``udi_high`` 2000 or 3000 lux.  ``hours``: only every n-th sunlit hour (a quick look; the
    metrics then describe those hours).  ``plan``: say what would be rendered and the
    expected sensor error, render nothing (the room probe aside)."""
    from povsky.api.settings import bake_options, read_weather_file

    start = _time.perf_counter()
    scene = Path(scene)
    if not scene.is_file():
        what = "is a folder" if scene.is_dir() else "no such scene file"
        raise PovskyError(f"{scene}: {what}; give the scene's .pov file")
    check("rays", isinstance(rays, int) and 16 <= rays <= 16384, "a whole number of rays "
          "per sensor from 16 to 16384", rays)
    check("spacing", isinstance(spacing, (int, float)) and np.isfinite(spacing) and spacing > 0,
          "a positive spacing in scene units", spacing)
    check("udi_high", udi_high in (2000.0, 3000.0, 2000, 3000), "2000 or 3000 (lux)", udi_high)
    rows, cols = (int(v) for v in sun_keys)
    check("sun_keys", 1 <= rows <= 20 and 2 <= cols <= 40, "ROWSxCOLS from 1x2 to 20x40",
          f"{rows}x{cols}")
    out = Path(out) if out is not None else scene.with_suffix(".daylight")
    if out.exists() and not out.is_dir():
        raise ParameterError("out", f"{out} is a file; give a folder")
    wx = read_weather_file(weather)
    _check_irradiance(wx)
    with _progress.reporting(progress):
        base = bake_options(quality=quality, jobs=jobs, up=up, north=north,
                            library_paths=tuple(library_paths), lights="drop", order=2)
        out.mkdir(parents=True, exist_ok=True)
        _say(f"povsky daylight: {scene} with {weather}")
        sensors, room, outdoor = _sensors(scene, plane=plane, plane_rect=plane_rect,
                                          spacing=spacing, points=points, up=up,
                                          options=base, out=out)
        if room is not None:
            _say(f"povsky daylight: the camera's room: {room.describe()}")
        _say(f"povsky daylight: {len(sensors)} sensors ({sensors.source}), {rays} rays each")
        _say(f"povsky daylight: {accuracy_text(rays, base.quality.name, (rows, cols))}")
        timeline = year_timeline(wx)
        if plan:
            return plan_year(scene, out, sensors, timeline, base, rays=rays,
                             sun_keys=(rows, cols), hours=hours, room=room, outdoor=outdoor)
        return run_year(scene, out, sensors, timeline, wx, base, rays=rays,
                        ground_reflectance=ground_reflectance, sun_keys=(rows, cols),
                        udi_high=float(udi_high), hours=hours, room=room, outdoor=outdoor,
                        start=start)


def _check_irradiance(wx) -> None:
    """A ParameterError naming the weather file when none of its records has a valid direct
    normal or diffuse horizontal irradiance (all missing, 9999): there is no year to compose."""
    dni, dhi = (np.asarray(v, dtype=float) for v in (wx.dni, wx.dhi))
    missing = [name for name, v in (("DNI", dni), ("DHI", dhi))
               if not (np.isfinite(v) & (v >= 0) & (v < 9999)).any()]
    if missing:
        raise ParameterError("weather", f"{wx.path}: no record has a valid "
                             f"{' or '.join(missing)} (the irradiance is missing, 9999, in all "
                             f"{len(dni)} records); povsky daylight needs the direct normal and "
                             "diffuse horizontal irradiance of every daylit hour: give a "
                             "weather file that has them")
