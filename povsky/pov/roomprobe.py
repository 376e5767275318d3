"""The room the camera is in, measured by POV-Ray: its floor, ceiling and outline.

``povsky daylight scene.pov --plane 0.8`` puts a work plane 0.8 scene units above the floor of
the camera's room over that room's floor area.  The geometry is the scene's (CSG, includes,
macros), so POV-Ray measures it: distances from two tiny ``mesh_camera`` renders (one pixel per
ray, each triangle's centroid the ray's origin and its normal the ray's direction) of the
scene's light-free copy (:func:`povsky.pov.rewrite.rewrite`, layer ``sky``: every light black,
every ``emission 0``, ``ambient_light 0``, the scene's radiosity and sky removed) under
``background { rgb 1 }`` and ``fog { fog_type 1 distance D color rgb 1 }``.  An unlit black
surface at distance d then reads 1 - exp(-d/D) and a ray that escapes reads 1, so
d = -D ln(1 - value) (docs/roomprobe.md: 16-bit linear PPM output, d to about 1e-5 relative).

1. The camera's location: literal, or evaluated by POV-Ray (:func:`povsky.pov.sunprobe.run_probe`
   with :func:`~povsky.pov.sunprobe.camera_probe_sdl`); no camera statement: POV-Ray's default
   camera at the origin.
2. A fan of rays around straight down and one around straight up: the floor and the ceiling
   are the median drop and rise of the rays that hit (a chair below the camera or a lamp above
   it is a minority); no hit below: no room.
3. Horizontal rays at ``rays`` azimuths from points straight above and below the camera at
   12 heights in three bands (:data:`BANDS`): near the ceiling (88-98.5 % of the room's
   height, above window heads and furniture), then lower.  Each azimuth's wall comes from the
   highest band that hits: the distance of its highest ray that another of its rays agrees
   with (:func:`_band_wall`; glass and open windows let rays through to what stands outside,
   a hanging lamp stops the lower rays only).  Azimuths whose every ray escapes are left out,
   so the outline bridges an opening in a straight line; when more than half escape, there
   is no room.
"""

from __future__ import annotations

import math
import re
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from povsky.errors import PovskyError

if TYPE_CHECKING:
    from povsky.pov.analysis import SceneAnalysis
    from povsky.sensors.points import SensorSet

__all__ = ["Room", "probe_room", "room_sensors"]

#: Heights of the horizontal rays as fractions of the floor-to-ceiling height, in bands
#: tried in order: the first band with a hit at an azimuth gives that azimuth's wall.
BANDS: tuple[tuple[float, ...], ...] = ((0.985, 0.97, 0.95, 0.93, 0.9, 0.88), (0.75, 0.6),
                                         (0.45, 0.3, 0.15, 0.05))
#: A band's wall is the highest height's distance that this many heights (itself included)
#: agree on.
SUPPORT = 2
#: The fans around straight down / up: rings of rays at these angles from the axis (degrees).
FAN_ANGLES = (0.0, 8.0, 16.0, 24.0)
FAN_RING = 8
#: Most azimuths that may escape before the camera is said to have no room around it.
MAX_OPEN = 0.5
_TRIANGLE = 1e-3  # the rays' triangles' size (scene units; 9 significant digits below)
_AXES = "xyz"


@dataclass(frozen=True)
class Room:
    """The camera's room: floor and ceiling along ``up`` and the outline in ``axes``."""

    camera: tuple[float, float, float]  # the camera location, scene coordinates
    floor: float  # coordinate along `up` of the floor below the camera
    ceiling: float | None  # coordinate along `up` of what is above the camera (None: sky)
    outline: np.ndarray  # (K, 2) the room's outline, in the plane axes
    axes: tuple[int, int]  # scene axis indices of the outline's columns (y-up: (0, 2))
    enclosed: bool  # every horizontal probe ray hit something within the limit
    scene: str = ""  # the scene file probed (for messages)
    seconds: float = 0.0  # POV-Ray's wall time for the two renders

    def contains(self, ab: np.ndarray) -> np.ndarray:
        """(P, 2) points in the plane axes -> (P,) bool: inside the outline (even-odd rule)."""
        return _inside(np.asarray(ab, dtype=np.float64).reshape(-1, 2), self.outline)

    def wall_distance(self, ab: np.ndarray) -> np.ndarray:
        """(P, 2) -> (P,) the distance from each point to the nearest outline edge."""
        return _edge_distance(np.asarray(ab, dtype=np.float64).reshape(-1, 2), self.outline)

    def describe(self) -> str:
        """One line: the floor, ceiling and the outline's extent."""
        up_name = _AXES[3 - sum(self.axes)]
        lo, hi = self.outline.min(axis=0), self.outline.max(axis=0)
        a, b = (_AXES[i] for i in self.axes)
        ceiling = "open to the sky" if self.ceiling is None else _num(self.ceiling)
        return (f"floor {up_name} = {_num(self.floor)}, ceiling {ceiling}, outline {a} "
                f"{lo[0]:.3f}..{hi[0]:.3f} by {b} {lo[1]:.3f}..{hi[1]:.3f}"
                f"{'' if self.enclosed else ' (not enclosed: openings bridged)'}")


# --------------------------------------------------------------------------------------------
# geometry


def _up_axis(up: Sequence[float] | np.ndarray) -> tuple[int, float]:
    u = np.asarray(up, dtype=np.float64).reshape(-1)
    if u.shape != (3,) or not np.all(np.isfinite(u)):
        raise PovskyError(f"the scene's up axis must be a 3-vector; got {up!r}")
    k = int(np.argmax(np.abs(u)))
    if abs(u[k]) < 1e-12 or np.linalg.norm(np.delete(u, k)) > 1e-9 * abs(u[k]):
        raise PovskyError(f"the scene's up axis must be +-x, +-y or +-z; got {tuple(u)}")
    return k, float(np.sign(u[k]))


def _inside(p: np.ndarray, poly: np.ndarray) -> np.ndarray:
    x1, y1 = poly[:, 0], poly[:, 1]
    x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
    px, py = p[:, :1], p[:, 1:]
    crosses = (y1 > py) != (y2 > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
    return (np.count_nonzero(crosses & (px < xint), axis=1) % 2) == 1


def _edge_distance(p: np.ndarray, poly: np.ndarray) -> np.ndarray:
    a = poly[None, :, :]
    ab = np.roll(poly, -1, axis=0)[None, :, :] - a
    ap = p[:, None, :] - a
    length2 = np.maximum(np.sum(ab * ab, axis=2), 1e-300)
    s = np.clip(np.sum(ap * ab, axis=2) / length2, 0.0, 1.0)
    d = ap - s[..., None] * ab
    return np.sqrt(np.min(np.sum(d * d, axis=2), axis=1))


def _frames(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit e1, e2 (N, 3) with e1 x e2 = d for unit rows d (the order POV-Ray's mesh_camera
    needs, measured)."""
    helper = np.zeros_like(d)
    near_x = np.abs(d[:, 0]) >= 0.9
    helper[~near_x, 0] = 1.0
    helper[near_x, 1] = 1.0
    e1 = np.cross(helper, d)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return e1, np.cross(d, e1)


def _frame(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    e1, e2 = _frames(np.asarray(d, dtype=np.float64).reshape(1, 3))
    return e1[0], e2[0]


def mesh_sdl(name: str, origins: np.ndarray, directions: np.ndarray) -> str:
    """``#declare name = mesh2 {...}``: one tiny triangle per ray, centred on its origin, its
    normal along its direction (vertices at 0, 240, 120 degrees in the (e1, e2) plane)."""
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    e1, e2 = _frames(d)
    t = np.radians([0.0, 240.0, 120.0])
    verts = (o[:, None, :] + _TRIANGLE * (np.cos(t)[None, :, None] * e1[:, None, :]
                                          + np.sin(t)[None, :, None] * e2[:, None, :]))
    verts = verts.reshape(-1, 3)
    n = len(o)
    vtext = ",\n".join(f"<{x:.9g},{y:.9g},{z:.9g}>" for x, y, z in verts.tolist())
    ftext = ",\n".join(f"<{3 * k},{3 * k + 1},{3 * k + 2}>" for k in range(n))
    return (f"#declare {name} = mesh2 {{\n vertex_vectors {{ {3 * n},\n{vtext} }}\n"
            f" face_indices {{ {n},\n{ftext} }}\n}}\n")


# --------------------------------------------------------------------------------------------
# the camera


def _camera_location(analysis: SceneAnalysis, cache_dir: Path) -> tuple[float, float, float]:
    """The scene's (last) camera's location, literal or evaluated by POV-Ray."""
    from povsky.pov.lightbody import camera_body
    from povsky.pov.sunprobe import ProbeItem, run_probe
    from povsky.pov.tokenizer import match_braces, tokenize

    declared: set[str] = set()
    found: list[ProbeItem] = []
    for path in analysis.files:
        data = analysis.sources[path.resolve()]
        tokens = tokenize(data, path)
        pairs = match_braces(tokens)[0]
        for i in range(len(tokens) - 3):
            if (tokens[i].is_directive("declare", "local") and tokens[i + 2].is_punct("=")
                    and tokens[i + 3].is_ident("camera")):
                declared.add(tokens[i + 1].text)
        for i, tok in enumerate(tokens[:-1]):
            if tok.is_ident("camera") and tokens[i + 1].is_punct("{") and i + 1 in pairs:
                close = pairs[i + 1]
                body = camera_body(tokens, data, i + 1, close, frozenset(declared))
                found.append(ProbeItem(f"C{len(found)}", None, tok.file, tok.line, tokens,
                                       i + 1, close, body))
    if not found:
        return (0.0, 0.0, 0.0)  # POV-Ray's default camera
    main = [c for c in found if c.file.resolve() == analysis.main.resolve()]
    cam = (main or found)[-1]  # the last camera statement is the one POV-Ray uses
    where = f"{analysis.rel(cam.file)}:{cam.line}"
    b = cam.body
    if b.problem is None and b.reference is None and not b.transforms:
        if "location" not in b.items:
            return (0.0, 0.0, 0.0)
        value = b.items["location"][1][0].value
        if isinstance(value, int | float):
            return (float(value),) * 3  # type: ignore[return-value]
        if isinstance(value, tuple) and len(value) >= 3:
            return (float(value[0]), float(value[1]), float(value[2]))
    if b.problem is None and b.reference is None:
        runs, info = run_probe(analysis, [cam], cache_dir, cache_name="room_camera_probe.json")
        if runs.get(cam.id):
            loc = runs[cam.id][-1].get("location")
            if loc is not None:
                return (float(loc[0]), float(loc[1]), float(loc[2]))
    raise PovskyError(f"{where}: povsky cannot evaluate this camera's location to find the "
                      "room around it; give the work plane's rectangle with --plane-rect "
                      "a0,b0,a1,b1 (scene units)")


# --------------------------------------------------------------------------------------------
# the renders


@dataclass
class _Scene:
    out: Path
    main_rel: str
    library_paths: tuple[Path, ...]
    where: str


def _render(scene: _Scene, origins: np.ndarray, directions: np.ndarray, distance: float,
            width: int, name: str, writable: Path) -> tuple[np.ndarray, float]:
    """Hit distances of the rays (inf: escaped); and the render's wall time."""
    import time

    from povsky.pov import confine
    from povsky.pov.runner import povray_binary
    from povsky.pov.safepaths import library_links

    n = len(origins)
    wrapper = scene.out / f"{name}.pov"
    image = scene.out / f"{name}.ppm"
    wrapper.write_text(
        "// povsky: the room probe (povsky.pov.roomprobe): hit distances by fog\n"
        "#version 3.7;\n"
        f'#include "{scene.main_rel}"\n'
        + mesh_sdl("POVSKY_ROOM_RAYS", origins, directions)
        + "camera { mesh_camera { 1 0 mesh { POVSKY_ROOM_RAYS } } }\n"
        "global_settings { ambient_light 0 }\n"
        "background { rgb 1 }\n"
        f"fog {{ fog_type 1 distance {distance:.9g} color rgb 1 }}\n")
    image.unlink(missing_ok=True)
    cmd = [povray_binary(), f"+I{wrapper.name}", f"+O{image.name}", "+FP16", "File_Gamma=1.0",
           f"+W{width}",
           f"+H{n // width + 1}", "-A", "-J", "-D", "-V", "-GA", "+WT1",
           *(f"+L{p}" for p in library_links(scene.out, scene.library_paths))]
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=scene.out, capture_output=True, text=True, errors="replace",
                          check=False, preexec_fn=confine.child_setup([writable]))
    seconds = time.perf_counter() - start
    if proc.returncode != 0 or not image.is_file():
        lines = [ln.strip() for ln in (proc.stderr + proc.stdout).splitlines() if "rror" in ln]
        why = lines[0] if lines else f"POV-Ray exited with status {proc.returncode}"
        raise PovskyError(f"{scene.where}: the room probe's render failed ({why}); give the "
                          "work plane's rectangle with --plane-rect a0,b0,a1,b1 (scene units)")
    # POV-Ray 3.7.0.10's mesh_camera: image row y takes the triangles of row y - 1, so the
    # image has one row more and its first row is dropped (povsky.pov.sensorcam, measured)
    value = _read_ppm(image, scene.where)[1:].reshape(-1, 3)[:n]
    v = np.clip(value.mean(axis=1), 0.0, 1.0)
    with np.errstate(divide="ignore"):
        d = -distance * np.log1p(-v)
    d[v >= 1.0 - 1.5 / 65535.0] = np.inf  # within 1.5 steps of 1 in 16 bits: escaped
    # no fog at all: the ray starts inside a solid (POV-Ray applies fog only to rays outside
    # every non-hollow object, measured), e.g. a probe height inside a wall or a floor slab
    d[v <= 0.0] = np.nan
    return d, seconds


_PPM_FIELD = re.compile(rb"(?:\s|#[^\n]*\n)*(\d+)")


def _read_ppm(path: Path, where: str) -> np.ndarray:
    """POV-Ray's 16-bit binary PPM (``+FP16``, linear with ``File_Gamma=1.0``) as (H, W, 3)
    floats in 0..1 (16-bit linear: 1.5e-5 steps, finer than EXR's half floats)."""
    data = path.read_bytes()
    fields, pos = [], 2
    while data[:2] == b"P6" and len(fields) < 3:
        m = _PPM_FIELD.match(data, pos)
        if m is None:
            break
        fields.append(int(m.group(1)))
        pos = m.end()
    if len(fields) < 3:
        raise PovskyError(f"{where}: the room probe's image {path} is not a PPM file; "
                          "run povsky again")
    width, height, maxval = fields
    dtype = ">u2" if maxval > 255 else "u1"
    count = width * height * 3
    pixels = np.frombuffer(data, dtype=dtype, count=count, offset=pos + 1) \
        if len(data) >= pos + 1 + count * np.dtype(dtype).itemsize else None
    if pixels is None:
        raise PovskyError(f"{where}: the room probe's image {path} is truncated; "
                          "run povsky again")
    return pixels.reshape(height, width, 3).astype(np.float64) / maxval


def _fan(axis: np.ndarray) -> np.ndarray:
    """Unit directions around ``axis``: the axis, then rings at :data:`FAN_ANGLES`."""
    e1, e2 = _frame(axis)
    out = [axis]
    for angle in FAN_ANGLES[1:]:
        t = math.radians(angle)
        for k in range(FAN_RING):
            phi = 2.0 * math.pi * (k + 0.5 * (len(out) % 2)) / FAN_RING
            out.append(math.cos(t) * axis + math.sin(t) * (math.cos(phi) * e1
                                                           + math.sin(phi) * e2))
    return np.array(out)


def _band_wall(part: np.ndarray, slack: float) -> np.ndarray:
    """(heights top first, azimuths) distances (inf: escaped, nan: no reading) -> (azimuths,)
    the band's wall: the distance of the highest height that another height of the band
    agrees with (within 1 % + ``slack``).  Near the ceiling the highest rays pass above a
    window head whose lower neighbours go out to whatever stands outside, and above a hanging
    lamp that the lower ones hit; a thin thing at the highest height alone is outvoted.  No
    agreement: the lower median of the hits; inf when none hits."""
    n = len(part)
    need = min(SUPPORT, n)
    hit = np.isfinite(part)
    d = np.where(hit, part, np.inf)
    with np.errstate(invalid="ignore"):
        close = np.abs(d[:, None, :] - d[None, :, :]) <= 0.01 * d[:, None, :] + slack
    support = np.count_nonzero(close & hit[None, :, :], axis=1)  # itself included
    agreed = hit & (support >= need)
    first = np.argmax(agreed, axis=0)
    top = np.where(agreed.any(axis=0), np.take_along_axis(d, first[None, :], axis=0)[0], np.inf)
    ordered = np.sort(d, axis=0)
    count = np.count_nonzero(hit, axis=0)
    lower = np.take_along_axis(ordered, np.maximum(count - 1, 0)[None, :] // 2, axis=0)[0]
    return np.where(np.isfinite(top), top, np.where(count > 0, lower, np.inf))


def _no_room(where: str, camera: Sequence[float], why: str) -> PovskyError:
    cam = ", ".join(f"{c:g}" for c in camera)
    return PovskyError(
        f"{where}: the scene has no room around its camera at <{cam}> ({why}); to place a "
        "work plane anyway give its rectangle with --plane-rect a0,b0,a1,b1 (scene units) "
        "-- outdoors the daylight factor and sDA then describe an open site, not a room")


def probe_room(scene_main: Path, work_dir: Path, up: np.ndarray, *,
               library_paths: Sequence[Path] = (), height_above_floor: float | None = None,
               rays: int = 720) -> Room:
    """Measure the room around the scene's camera (module docstring); files go under
    ``work_dir/roomprobe``.  ``height_above_floor`` probes the outline at that one height
    instead of the bands; ``rays`` horizontal azimuths.  :class:`PovskyError` when the camera
    has no room around it or the height is outside the room."""
    from povsky.pov.rewrite import rewrite
    from povsky.pov.scene import analyze

    scene_main = Path(scene_main)
    where = str(scene_main)
    if not isinstance(rays, int) or rays < 8 or rays > 20000:
        raise PovskyError(f"the room probe's rays must be a whole number 8..20000; got {rays!r}")
    k, sign = _up_axis(up)
    axes = tuple(i for i in range(3) if i != k)
    work = Path(work_dir).absolute() / "roomprobe"
    work.mkdir(parents=True, exist_ok=True)
    analysis = analyze(scene_main, library_paths)
    camera = _camera_location(analysis, work)
    copy = rewrite(analysis, work / "scene", "drop", layer="sky")
    scene = _Scene(copy.out_dir, copy.main.relative_to(copy.out_dir).as_posix(),
                   copy.library_paths, where)
    cam = np.array(camera, dtype=np.float64)
    upv = np.zeros(3)
    upv[k] = sign
    scale = max(1.0, float(np.max(np.abs(cam))))
    # 1. floor and ceiling
    down, upward = _fan(-upv), _fan(upv)
    dirs = np.vstack([down, upward])
    dist, seconds = _render(scene, np.tile(cam, (len(dirs), 1)), dirs, 10.0 * scale,
                            len(down), "vertical", work)
    cos = np.abs(dirs @ upv)
    drop, rise = (dist * cos)[:len(down)], (dist * cos)[len(down):]
    cam_up = float(cam @ upv)
    if np.isnan(dist).all():
        cam_text = ", ".join(f"{c:g}" for c in camera)
        raise PovskyError(f"{where}: the camera at <{cam_text}> is inside a solid object, "
                          "where POV-Ray's rays cannot measure the room; move the camera into "
                          "the room, or give the work plane's rectangle with --plane-rect "
                          "a0,b0,a1,b1 (scene units)")
    if np.count_nonzero(np.isfinite(drop)) * 2 <= len(drop):
        raise _no_room(where, camera, "nothing below it")
    floor = cam_up - float(np.median(drop[np.isfinite(drop)]))
    hit_up = rise[np.isfinite(rise)]
    ceiling = cam_up + float(np.median(hit_up)) if len(hit_up) * 2 > len(rise) else None
    top = ceiling if ceiling is not None else cam_up + (cam_up - floor)
    room_height = top - floor
    if height_above_floor is not None:
        h = float(height_above_floor)
        if not math.isfinite(h) or h <= 0 or h >= room_height:
            raise _height_error(where, h, floor, ceiling)
        bands: tuple[tuple[float, ...], ...] = ((h / room_height,),)
    else:
        bands = BANDS
    # 2. the walls
    fractions = [f for band in bands for f in band]
    phi = 2.0 * math.pi * (np.arange(rays) + 0.5) / rays
    horiz = np.zeros((rays, 3))
    horiz[:, axes[0]], horiz[:, axes[1]] = np.cos(phi), np.sin(phi)
    origins = np.vstack([np.tile(cam + (floor + f * room_height - cam_up) * upv, (rays, 1))
                         for f in fractions])
    limit = 200.0 * max(scale, room_height)
    dist, more = _render(scene, origins, np.tile(horiz, (len(fractions), 1)), limit / 8.0,
                         rays, "walls", work)
    dist = dist.reshape(len(fractions), rays)
    dist[dist > limit] = np.inf
    wall = np.full(rays, np.inf)
    row = 0
    for band in bands:
        part = dist[row:row + len(band)]
        row += len(band)
        best = _band_wall(part, 1e-3 * room_height)
        todo = ~np.isfinite(wall) & np.isfinite(best)
        wall[todo] = best[todo]
    found = np.isfinite(wall)
    if np.count_nonzero(~found) > MAX_OPEN * rays:
        raise _no_room(where, camera, f"{np.count_nonzero(~found)} of {rays} horizontal rays "
                       f"escape within {limit:g} units")
    centre = cam[list(axes)]
    outline = centre + wall[found, None] * np.column_stack([np.cos(phi[found]),
                                                            np.sin(phi[found])])
    return Room((float(cam[0]), float(cam[1]), float(cam[2])), floor, ceiling, outline,
                axes, bool(found.all()), where, round(seconds + more, 3))  # type: ignore[arg-type]


def _num(value: float) -> str:
    """A measured coordinate for a message: millimetres of a metre scene, no '-0'."""
    return f"{round(value, 3) + 0.0:g}"


def _height_error(where: str, height: float, floor: float, ceiling: float | None) -> PovskyError:
    top = ("it is open to the sky above the camera" if ceiling is None
           else f"its ceiling at {_num(ceiling)}, {_num(ceiling - floor)} above the floor")
    limit = ("a positive height" if ceiling is None
             else f"a height between 0 and {_num(ceiling - floor)}")
    return PovskyError(f"{where}: a work plane {height:g} above the floor is outside the "
                       f"camera's room (its floor at {_num(floor)}, {top}); give --plane "
                       f"{limit}")


# --------------------------------------------------------------------------------------------
# the work plane


def room_sensors(room: Room, up: Sequence[float] | np.ndarray, height: float, spacing: float,
                 inset: float | None = None) -> SensorSet:
    """The work plane ``height`` above the room's floor: the cell centres of the outline's
    bounding grid (:func:`povsky.sensors.points.plane_grid`) that fall inside the outline and
    at least ``inset`` (default: half a cell) from its edges.  When every cell is kept the set
    keeps its ``grid`` and ``plane`` (plan-view maps); otherwise (an L-shaped room) it has
    neither.  :class:`PovskyError` when ``height`` is not inside the room."""
    from povsky.errors import ParameterError
    from povsky.sensors.points import SensorSet, plane_grid

    k, sign = _up_axis(up)
    h = float(height)
    top = None if room.ceiling is None else room.ceiling - room.floor
    if not math.isfinite(h) or h <= 0 or (top is not None and h >= top):
        raise _height_error(room.scene or "the scene", h, room.floor, room.ceiling)
    if not math.isfinite(float(spacing)) or spacing <= 0:
        raise ParameterError("spacing", f"expected a positive finite spacing (scene units); "
                             f"got {spacing!r}")
    lo, hi = room.outline.min(axis=0), room.outline.max(axis=0)
    level = room.floor + h
    name = _AXES[k]
    a, b = (_AXES[i] for i in room.axes)
    full = plane_grid(sign * np.eye(3)[k], level, (lo[0], lo[1], hi[0], hi[1]), spacing)
    ab = full.points[:, list(room.axes)]
    margin = 0.5 * spacing if inset is None else float(inset)
    keep = room.contains(ab)
    if margin > 0:
        # 5 % of a cell of slack: the measured walls are millimetres off a grid that fits them
        keep &= room.wall_distance(ab) >= margin - 0.05 * spacing
    if not keep.any():
        raise PovskyError(f"{room.scene or 'the scene'}: no work-plane point {spacing:g} apart "
                          f"fits inside the camera's room at least {margin:g} from its walls; "
                          "use a smaller spacing or --plane-rect")
    source = (f"work plane {h:g} above the camera's room's floor ({name} = {_num(room.floor)}): "
              f"{int(keep.sum())} points {spacing:g} apart inside its outline {a} "
              f"{lo[0]:.3f}..{hi[0]:.3f} by {b} {lo[1]:.3f}..{hi[1]:.3f}")
    if keep.all():
        return SensorSet(full.points, full.normals, source, full.grid, full.plane)
    return SensorSet(full.points[keep], full.normals[keep], source)
