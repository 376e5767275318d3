"""Does the scene have a ground of its own?  (Else ``povsky daylight`` adds a ground glow.)

povsky's sky is black below the horizon.  A scene with a ground of its own needs nothing
more; one without gets the ground glow of :func:`povsky.pov.lights.ground_light` (reflectance
0.2 by default, as Radiance's gensky).  What counts as the scene's ground (read statically
from the tokens of every file ``analyze`` followed, as the sky domes are, with the literal
transforms of the shape and the ``object``/``union``/``merge`` blocks around it):

* a ``plane`` whose normal lies along the up axis (within :data:`LEVEL`), below every
  camera: it hides the whole lower hemisphere;
* a ``box`` or ``disc`` whose top is below every camera and which reaches at least
  :data:`REACH` times the camera's height above it in every horizontal direction from each
  camera: it hides the lower hemisphere to within ``atan(1 / REACH)`` (1.1 degrees) of the
  horizon.  A room's floor slab is not a ground: the windows look past it;
* a top-level ``height_field`` (POV-Ray's unit cube ``<0,0,0> <1,1,1>`` after its literal
  transforms) that is such a box: its highest possible point below every camera.

Shapes with transforms that are not literals, inside ``difference``/``intersection``, or
placed only by a macro's argument, and declared height fields are not counted (the glow is
then added: say ``--ground-reflectance 0`` to leave it out).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from povsky.pov.analysis import SceneAnalysis
from povsky.pov.domes import _cameras, _files, _placements
from povsky.pov.domeshape import affine, fmt_point, read_part
from povsky.pov.tokenizer import TokenKind

__all__ = ["LEVEL", "REACH", "Ground", "find_ground"]

#: |cos| between a ground plane's normal and the up axis, at least.
LEVEL = 0.999
#: A box or disc is a ground when it reaches this many times the camera's height above it.
REACH = 50.0


@dataclass(frozen=True)
class Ground:
    """The scene's own ground (``where`` None: it has none)."""

    where: str | None  # "scene.pov:12"
    shape: str = ""  # "plane <0, 1, 0>, 0"
    why: str = ""  # "0.8 below the camera at <0, 1.7, -4>"
    cameras: str = ""

    @property
    def found(self) -> bool:
        return self.where is not None

    def line(self) -> str:
        """The one line ``inspect`` says."""
        if self.where is None:
            return ("none: povsky daylight adds a ground glow of reflectance 0.2 below the "
                    "horizon (--ground-reflectance)")
        kind = self.shape.split(" ", 1)[0]
        return (f"the {kind} at {self.where} ({self.shape}; {self.why}): povsky daylight adds "
                "no ground glow")

    def to_dict(self) -> dict:
        return {"found": self.found, "where": self.where, "shape": self.shape, "why": self.why,
                "cameras": self.cameras}


def _transform(parts) -> tuple[np.ndarray, np.ndarray] | None:
    transforms = [tr for part in parts for tr in part.transforms]
    got = affine(transforms)
    if got is None:
        return None
    a, t = got
    return np.asarray(a, dtype=float), np.asarray(t, dtype=float)


def _plane(values, a, t, up, cams) -> str | None:
    normal, distance = np.asarray(values[0], dtype=float), float(values[1])
    n2 = float(normal @ normal)
    point = a @ (distance * normal / n2) + t
    n = np.linalg.solve(a.T, normal)  # normals transform by the inverse transpose
    n = n / np.linalg.norm(n)
    if abs(float(n @ up)) < LEVEL:
        return None
    height = float(point @ up)
    below = min(float(c @ up) for c in cams) - height
    return f"{below:.4g} below the camera" if below > 0 else None


def _slab(kind: str, values, a, t, up, cams) -> str | None:
    """A box's or disc's top height and its reach around each camera, horizontally."""
    if kind == "box":
        lo, hi = (np.asarray(v, dtype=float) for v in values)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])]) @ a.T + t
    else:  # disc: centre, normal, radius; level only
        centre, normal, radius = (np.asarray(values[0], dtype=float),
                                  np.asarray(values[1], dtype=float), float(values[2]))
        n = np.linalg.solve(a.T, normal)
        n = n / np.linalg.norm(n)
        if abs(float(n @ up)) < LEVEL or not np.allclose(a, a[0, 0] * np.eye(3)):
            return None
        c = a @ centre + t
        return _disc_reach(c, abs(a[0, 0]) * radius, up, cams)
    heights = corners @ up
    top = float(heights.max())
    flat = corners - np.outer(heights, up)
    # an axis-aligned box (after rotations about up it is a rectangle): its footprint's
    # inscribed reach from the camera, through the footprint's support in each direction
    for cam in cams:
        h = float(cam @ up) - top
        if h <= 0:
            return None
        p = cam - float(cam @ up) * up
        reach = _footprint_reach(flat, p, up)
        if reach < REACH * h:
            return None
    return f"{min(float(c @ up) for c in cams) - top:.4g} below the camera, reaching far"


def _footprint_reach(flat: np.ndarray, p: np.ndarray, up: np.ndarray) -> float:
    """The smallest distance from ``p`` to the edge of the convex footprint ``flat`` (its
    support function minus p's, over 64 horizontal directions; < 0 outside)."""
    e1 = np.cross(up, [1.0, 0.0, 0.0])
    if np.linalg.norm(e1) < 1e-6:
        e1 = np.cross(up, [0.0, 1.0, 0.0])
    e1 = e1 / np.linalg.norm(e1)
    e2 = np.cross(up, e1)
    ang = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
    dirs = np.cos(ang)[:, None] * e1 + np.sin(ang)[:, None] * e2
    support = (flat @ dirs.T).max(axis=0)
    return float((support - dirs @ p).min())


def _disc_reach(c: np.ndarray, radius: float, up: np.ndarray, cams) -> str | None:
    for cam in cams:
        h = float((cam - c) @ up)
        flat = (cam - c) - h * up
        if h <= 0 or radius - float(np.linalg.norm(flat)) < REACH * h:
            return None
    return f"{min(float((cam - c) @ up) for cam in cams):.4g} below the camera, reaching far"


def _describe(kind: str, values) -> str:
    if kind == "plane":
        return f"plane {fmt_point(np.asarray(values[0], dtype=float))}, {values[1]:g}"
    if kind == "box":
        return (f"box {fmt_point(np.asarray(values[0], dtype=float))}, "
                f"{fmt_point(np.asarray(values[1], dtype=float))}")
    return f"disc of radius {values[2]:g}"


def _height_fields(files) -> list[tuple]:
    """(file, line, transforms) of every top-level ``height_field { }`` (not declared)."""
    out = []
    for f in files:
        depth = 0
        for i, tok in enumerate(f.t):
            if tok.kind is TokenKind.PUNCT and tok.text in "{}":
                depth += 1 if tok.text == "{" else -1
            elif (depth == 0 and tok.kind is TokenKind.IDENT and tok.text == "height_field"
                  and i + 1 in f.pairs and f.declared(i) is None):
                part = read_part(f.t, f.pairs, i + 1, f.pairs[i + 1])
                out.append((f.path, tok.line, part.transforms))
    return out


def _height_field_ground(files, up, points) -> tuple[str, int, str] | None:
    unit = ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    for path, line, transforms in _height_fields(files):
        got = affine(transforms)
        if got is None or abs(float(np.linalg.det(got[0]))) < 1e-12:
            continue
        why = _slab("box", unit, np.asarray(got[0], float), np.asarray(got[1], float), up,
                    points)
        if why is not None:
            return path, line, why
    return None


def find_ground(analysis: SceneAnalysis, up=None) -> Ground:
    """The first of the scene's shapes (in scene order) that is a ground (module docstring),
    or ``Ground(None)``.  ``up``: the scene's up axis (default ``analysis.up``)."""
    files = _files(analysis)
    cams = _cameras(analysis, files)
    points = [np.asarray(p, dtype=float) for p in cams.points]
    axis = np.asarray(up if up is not None else analysis.up, dtype=float)
    axis = axis / np.linalg.norm(axis)
    order = {f: k for k, f in enumerate(analysis.files)}
    for pl in sorted(_placements(analysis, files),
                     key=lambda p: (order.get(p.where[0], len(order)), p.where[1])):
        if pl.shape.kind not in ("plane", "box", "disc"):
            continue
        got = _transform(pl.parts)
        if got is None:
            continue
        a, t = got
        if abs(float(np.linalg.det(a))) < 1e-12:
            continue
        if pl.shape.kind == "plane":
            why = _plane(pl.shape.values, a, t, axis, points)
        else:
            why = _slab(pl.shape.kind, pl.shape.values, a, t, axis, points)
        if why is not None:
            file, line = pl.where
            return Ground(f"{analysis.rel(file)}:{line}", _describe(pl.shape.kind,
                                                                    pl.shape.values),
                          why.replace("the camera", cams.text), cams.text)
    field = _height_field_ground(files, axis, points)
    if field is not None:
        file, line, why = field
        return Ground(f"{analysis.rel(file)}:{line}", "height_field",
                      why.replace("the camera", cams.text), cams.text)
    return Ground(None, cameras=cams.text)
