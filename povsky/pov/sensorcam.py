"""The sensor cameras' SDL: every sensor's hemisphere, and the probe of the sun on each sensor.

Both are a ``mesh_camera`` (POV-Ray 3.7, distribution 0): one pixel per triangle, the ray from
the triangle's centroid along its normal (the order of its vertices sets the normal's side:
0, 240, 120 degrees around the centroid in the plane (e1, e2) with e1 = d x a, e2 = d x e1,
checked on an open sky in ``tests/pov/test_sensorcam.py``).  The mesh must be declared first:
an inline ``mesh2`` inside ``mesh_camera`` does not parse ("No triangles in triangle mesh").

* :func:`hemisphere_camera_sdl`: image row i is sensor i, column j its ray j of
  :func:`povsky.sensors.rays.hemisphere_rays`; the sensor's illuminance is pi times the mean
  luminance of its row (docs/sensors.md).  Its renders are the bake's layers as for a picture.
* :func:`probe_camera_sdl`: a tiny white Lambertian disc at each sensor (facing its normal,
  ``no_shadow no_reflection no_radiosity``) seen by one ray from just above it; radiosity off
  and lit by the sun alone, the pixel is ``cos(theta) * V`` per unit beam, V the sun's
  visibility from the point (1 open, 0 shadowed, a pane's transmittance through glass): the
  direct beam on the sensor, which no hemisphere ray can find (the disc is 6e-5 sr).

**POV-Ray 3.7.0.10's row offset** (measured, ``tests/pov/test_sensorcam.py``): image row y
takes the triangles of row y - 1 (row 0 repeats row 0's), so the last row's triangles are never
rendered in an image of exactly rows x width pixels.  Every sensor image is therefore one row
taller (:mod:`povsky.sensors.layout`: ``hemisphere_size``, ``probe_layout``) and
``sensor_rows`` drops row 0.

Triangles are :data:`TRIANGLE` scene units across, written with 10 significant digits: smaller
ones (1e-5 at 7 digits) gave wrong ray directions.  Ray origins sit :data:`OFFSET` along the
normal, so a sensor on a surface does not see that surface.
"""

from __future__ import annotations

import io

import numpy as np

from povsky.errors import ParameterError
from povsky.sensors.layout import hemisphere_size, probe_layout, probe_values, sensor_rows
from povsky.sensors.rays import hemisphere_rays

__all__ = ["MAX_SIDE_SENSORS", "OFFSET", "TRIANGLE", "hemisphere_camera_sdl",
           "hemisphere_size", "probe_camera_sdl", "probe_layout", "probe_values", "sensor_rows"]

#: A ray's triangle size and its origin's offset from the sensor, scene units.
TRIANGLE = 1e-3
OFFSET = 1e-4
#: The probe's disc radius and how far above it its ray starts.
DISC_RADIUS = 1e-3
PROBE_HEIGHT = 2e-3
#: The most sensors a hemisphere render holds (one image row each; povsky's image limit).
MAX_SIDE_SENSORS = 16384


def _triangles(origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """(R, 3, 3) the vertices of a triangle centred at each origin whose normal is its ray."""
    d = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    helper = np.where(np.abs(d[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]),
                      np.array([[0.0, 1.0, 0.0]]))
    e1 = np.cross(d, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(d, e1)
    out = np.empty((len(d), 3, 3))
    for k, angle in enumerate((0.0, 4.0 * np.pi / 3.0, 2.0 * np.pi / 3.0)):
        out[:, k] = origins + TRIANGLE * (np.cos(angle) * e1 + np.sin(angle) * e2)
    return out


def _mesh_camera(origins: np.ndarray, directions: np.ndarray, name: str) -> str:
    tri = _triangles(origins, directions).reshape(-1, 3)
    buf = io.StringIO()
    buf.write(f"#declare {name} = mesh2 {{\n  vertex_vectors {{ {len(tri)},\n")
    np.savetxt(buf, tri, fmt="<%.10g,%.10g,%.10g>", delimiter="", newline=",\n")
    n = len(tri) // 3
    buf.write(f"  }}\n  face_indices {{ {n},\n")
    idx = np.arange(3 * n).reshape(-1, 3)
    np.savetxt(buf, idx, fmt="<%d,%d,%d>", delimiter="", newline=",\n")
    buf.write(f"  }}\n}}\ncamera {{ mesh_camera {{ 1 0 mesh {{ {name} }} }} }}\n")
    return buf.getvalue()


def _checked(points, normals) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    if len(p) != len(n) or not len(p):
        raise ParameterError("sensors", f"{len(p)} points and {len(n)} normals")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(n))):
        raise ParameterError("sensors", "points and normals must be finite")
    norm = np.linalg.norm(n, axis=1, keepdims=True)
    if np.any(norm == 0):
        raise ParameterError("sensors", "a sensor's normal is zero")
    return p, n / norm


def hemisphere_camera_sdl(points, normals, n_rays: int) -> str:
    """A ``camera`` whose image (``n_rays`` wide, one row per sensor) is every sensor's
    hemisphere of cosine-weighted rays (module docstring)."""
    p, n = _checked(points, normals)
    if len(p) > MAX_SIDE_SENSORS or n_rays > MAX_SIDE_SENSORS:
        raise ParameterError("sensors", f"{len(p)} sensors x {n_rays} rays: at most "
                             f"{MAX_SIDE_SENSORS} of each in one render; split the points")
    dirs = hemisphere_rays(n, n_rays).reshape(-1, 3)
    origins = np.repeat(p + OFFSET * n, n_rays, axis=0)
    return (f"// povsky: {len(p)} sensors x {n_rays} cosine-weighted rays (one row each)\n"
            + _mesh_camera(origins, dirs, "PovskySensorRays"))


def probe_camera_sdl(points, normals) -> str:
    """The discs and the ``camera`` of the sun probe (module docstring); the image is
    :func:`probe_layout` and pixel i (row by row) is sensor i (the last sensor's ray repeats
    after the last sensor)."""
    p, n = _checked(points, normals)
    width, height = probe_layout(len(p))
    pad = width * (height - 1) - len(p)
    disc = p + OFFSET * n
    lines = [f"// povsky: the sun probe of {len(p)} sensors (a white disc each, radiosity off)",
             "#declare PovskySensorDisc = texture { pigment { rgb 1 } finish { ambient 0 "
             "emission 0 diffuse 1 brilliance 1 specular 0 phong 0 reflection 0 } }"]
    for c, m in zip(disc, n, strict=True):
        at = ",".join(f"{v:.10g}" for v in c)
        facing = ",".join(f"{v:.10g}" for v in m)
        lines.append(f"disc {{ <{at}>, <{facing}>, {DISC_RADIUS:g} texture {{ PovskySensorDisc }}"
                     " no_shadow no_reflection no_radiosity }")
    origins = np.vstack([disc + PROBE_HEIGHT * n, np.repeat(disc[-1:] + PROBE_HEIGHT * n[-1:],
                                                            pad, axis=0)])
    dirs = np.vstack([-n, np.repeat(-n[-1:], pad, axis=0)])
    return "\n".join(lines) + "\n" + _mesh_camera(origins, dirs, "PovskyProbeRays")
