"""Frames: the math frame (x = east, y = north, z = up) and the scene's POV-Ray frame.

POV-Ray is left-handed; with ``up`` and ``north`` given as scene axes, ``east = up x north``
(the cross-product formula), which for the y-up default (north +z) is +x, as in POV-Ray's
``sunpos.inc``. A scene whose camera is mirrored (right-handed, e.g. CAD exports with
``right x`` for a z-up world) shows its world as a right-handed one, so there
``east = north x up``: ``handedness = -1``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from povsky.errors import ParameterError, PovskyError

_AXES = {
    "+x": (1.0, 0.0, 0.0), "x": (1.0, 0.0, 0.0), "-x": (-1.0, 0.0, 0.0),
    "+y": (0.0, 1.0, 0.0), "y": (0.0, 1.0, 0.0), "-y": (0.0, -1.0, 0.0),
    "+z": (0.0, 0.0, 1.0), "z": (0.0, 0.0, 1.0), "-z": (0.0, 0.0, -1.0),
}


def parse_axis(text: str, option: str) -> np.ndarray:
    """Parse ``+x``/``-z``/... or ``X,Y,Z`` into a unit vector; ``option`` names it in errors."""
    key = text.strip().lower()
    if key in _AXES:
        return np.array(_AXES[key])
    try:
        vec = np.array([float(v) for v in key.strip("<>").split(",")])
    except ValueError:
        vec = np.zeros(0)
    if vec.shape != (3,) or not np.all(np.isfinite(vec)) or np.linalg.norm(vec) == 0:
        raise PovskyError(f"{option}: expected an axis like +z, -x or a vector X,Y,Z; got {text!r}")
    return vec / np.linalg.norm(vec)


def compass_to_math(azimuth_deg, elevation_deg) -> np.ndarray:
    """Unit vectors (..., 3) in the math frame for compass azimuth (east of north) and elevation."""
    az = np.radians(np.asarray(azimuth_deg, dtype=float))
    el = np.radians(np.asarray(elevation_deg, dtype=float))
    return np.stack([np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), np.sin(el)], axis=-1)


def math_to_compass(vectors) -> tuple[np.ndarray, np.ndarray]:
    """Compass azimuth in [0, 360) and elevation (degrees) of math-frame vectors (..., 3)."""
    v = np.asarray(vectors, dtype=float)
    norm = np.linalg.norm(v, axis=-1)
    el = np.degrees(np.arcsin(np.clip(v[..., 2] / norm, -1.0, 1.0)))
    az = np.degrees(np.arctan2(v[..., 0], v[..., 1])) % 360.0
    return az, el


@dataclass(frozen=True)
class SceneFrame:
    """The scene's up and north axes (POV-Ray coordinates); east follows from them."""

    up: np.ndarray
    north: np.ndarray
    handedness: int = 1  # +1: POV-Ray's left-handed camera; -1: a mirrored camera

    @classmethod
    def make(cls, up, north=None, handedness: int = 1) -> SceneFrame:
        up = np.asarray(up, dtype=float)
        up = up / np.linalg.norm(up)
        if north is None:
            north = np.array([0.0, 1.0, 0.0]) if abs(up[2]) > 0.9 else np.array([0.0, 0.0, 1.0])
        north = np.asarray(north, dtype=float)
        north = north - np.dot(north, up) * up  # make it horizontal
        if np.linalg.norm(north) < 1e-9:
            raise ParameterError("north", "north must not be parallel to the scene's up axis")
        return cls(up=up, north=north / np.linalg.norm(north),
                   handedness=1 if handedness >= 0 else -1)

    @property
    def east(self) -> np.ndarray:
        return self.handedness * np.cross(self.up, self.north)

    def to_scene(self, math_vectors) -> np.ndarray:
        """Map math-frame vectors (..., 3) = (east, north, up) components to scene axes."""
        m = np.asarray(math_vectors, dtype=float)
        basis = np.stack([self.east, self.north, self.up])  # rows: scene coords of e, n, u
        return m @ basis

    def to_math(self, scene_vectors) -> np.ndarray:
        s = np.asarray(scene_vectors, dtype=float)
        basis = np.stack([self.east, self.north, self.up])
        return s @ basis.T
