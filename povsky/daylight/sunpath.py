"""Key suns along the sun's path, and interpolation between them, pure numpy.

The light the sun's beam bounces into a scene varies smoothly with the sun's direction
(a sun patch moves, and the room it lights changes gradually), so povsky renders it at a few
*key suns* and interpolates for every other sun.  A day's suns lie on a curve; the keys are
taken along it (:func:`path_keys`) and a sun is interpolated linearly in angle along the arc
between the two consecutive keys it lies closest to (:func:`interpolation_weights`), which is
exact at the keys and piecewise linear along the path.
"""

from __future__ import annotations

import numpy as np

from povsky.errors import PovskyError

__all__ = ["SAME_DIRECTION_RAD", "angle_between", "find_directions", "interpolation_weights",
           "path_keys"]

#: Two sun directions closer than this (rad) are the same sun (JSON round trips are exact;
#: this only absorbs renormalisation).
SAME_DIRECTION_RAD = 1e-9


def _unit_rows(v) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1, 3)
    n = np.linalg.norm(a, axis=1)
    if not np.all(np.isfinite(n)) or np.any(n == 0):
        raise PovskyError("sun directions must be finite, non-zero 3-vectors")
    return a / n[:, None]


def angle_between(a, b) -> np.ndarray:
    """Angle (rad) between unit vectors, row by row (broadcast), accurate near 0 and pi."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    cross = np.linalg.norm(np.cross(a, b), axis=-1)
    return np.arctan2(cross, np.sum(a * b, axis=-1))


def find_directions(known, suns) -> np.ndarray:
    """For each of ``suns`` (F, 3) the index of the same direction among ``known`` (K, 3)
    (within :data:`SAME_DIRECTION_RAD`), or -1."""
    s = _unit_rows(suns)
    k = np.asarray(known, dtype=float).reshape(-1, 3)
    if k.shape[0] == 0:
        return np.full(s.shape[0], -1)
    k = _unit_rows(k)
    nearest = np.argmax(s @ k.T, axis=1)
    close = angle_between(s, k[nearest]) <= SAME_DIRECTION_RAD
    return np.where(close, nearest, -1)


def path_keys(suns, spacing_deg: float) -> np.ndarray:
    """Indices of key suns along a path of ``suns`` (F, 3) (in path order).

    The first and last sun are keys, and the path between consecutive keys is at most
    ``spacing_deg`` long (the length summed along the path, so a path that doubles back is
    still sampled).  Returns sorted frame indices.
    """
    s = _unit_rows(suns)
    if not (0 < spacing_deg <= 180):
        raise PovskyError(f"the key spacing must be in (0, 180] degrees, got {spacing_deg}")
    if s.shape[0] == 1:
        return np.array([0])
    steps = np.degrees(angle_between(s[:-1], s[1:]))
    along = np.concatenate([[0.0], np.cumsum(steps)])
    n_segments = max(1, int(np.ceil(along[-1] / spacing_deg - 1e-9)))
    targets = np.linspace(0.0, along[-1], n_segments + 1)
    keys = sorted({int(np.argmin(np.abs(along - t))) for t in targets} | {0, s.shape[0] - 1})
    return np.array(keys)


def interpolation_weights(keys, suns) -> tuple[np.ndarray, np.ndarray]:
    """Weights (F, K) that interpolate key values at ``keys`` (K, 3, in path order) for
    ``suns`` (F, 3), and each sun's distance (deg) from the interpolated path.

    A sun is projected on every arc between consecutive keys (and onto each key); the
    nearest wins and gets the weights ``(1 - t, t)`` of its position along that arc (1 at a
    key).  Rows sum to 1.  One key: every weight is 1.
    """
    k = _unit_rows(keys)
    s = _unit_rows(suns)
    F, K = s.shape[0], k.shape[0]
    weights = np.zeros((F, K))
    if K == 1:
        weights[:, 0] = 1.0
        return weights, np.degrees(angle_between(s, k[0]))
    best = np.full(F, np.inf)
    for j in range(K - 1):
        a, b = k[j], k[j + 1]
        span = float(angle_between(a, b))
        if span < 1e-12:
            continue
        normal = np.cross(a, b)
        normal /= np.linalg.norm(normal)
        proj = s - (s @ normal)[:, None] * normal[None, :]
        pn = np.linalg.norm(proj, axis=1)
        ok = pn > 1e-12
        proj[ok] /= pn[ok, None]
        # signed angle from a towards b of the projected point
        ang = np.arctan2(proj @ np.cross(normal, a), proj @ a)
        t = np.clip(np.where(ok, ang / span, 0.0), 0.0, 1.0)
        point = np.sin((1 - t)[:, None] * span) * a + np.sin(t[:, None] * span) * b
        point /= np.linalg.norm(point, axis=1, keepdims=True)
        dist = angle_between(s, point)
        better = dist < best - 1e-15
        best[better] = dist[better]
        weights[better] = 0.0
        weights[better, j] = 1.0 - t[better]
        weights[better, j + 1] = t[better]
    if not np.all(np.isfinite(best)):  # every pair of keys coincides
        weights[:] = 0.0
        weights[:, 0] = 1.0
        best = angle_between(s, k[0])
    return weights, np.degrees(best)
