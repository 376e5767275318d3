"""A year of sensor illuminance from the sensor renders (pure numpy).

Each hour f, at every sensor (lux)::

    E_f = E_sky,f                       the sky basis composed for the hour's sky (eq. 4)
        + g_f G                         the ground glow: G the ground image's illuminance per
                                        kcd/m^2, g_f = rho_g E_h,f / pi (sky.groundglow)
        + B_f K(sun_f)                  the sun's light off the scene: K the keys' response per
                                        klux of beam, interpolated at the hour's sun
        + B_f P_f                       the beam on the sensor itself: P_f the probe's
                                        cos(theta) x visibility, exact for the hour

``B_f`` is the hour's direct normal illuminance (klux).  ``E_direct = B_f P_f`` alone is what
IES LM-83's ASE counts (direct sun, no interreflection, no sky).

The keys (:func:`key_grid`) sit on a regular grid over the year's sun: the solar declination
delta (rows) and the hour angle H as a share u = H / H0(delta) of the half-day (columns,
H0 the sunset hour angle), so every key is above the horizon and a day's path runs along a
row.  :func:`interpolate_keys` is bilinear on that grid, clamped at its edges.  The keys'
response changes slowly with the sun (each sensor integrates the whole sunlit scene it sees);
the beam, which does not, is the probe's per hour.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from povsky.errors import ParameterError

__all__ = ["KeyGrid", "annual_illuminance", "declination_hour_angle", "interpolate_keys",
           "key_grid", "sun_from_declination"]

#: Keys nearer the horizon than this share of the half-day stay this far in (the sun at
#: H0 itself is on the horizon, where the beam is zero anyway).
EDGE = 0.96
#: The lowest key elevation (deg): a key below it is lifted to it along its row.
MIN_KEY_ELEVATION = 1.0


def declination_hour_angle(suns: np.ndarray, latitude: float) -> tuple[np.ndarray, np.ndarray]:
    """(delta, H) in radians of math-frame suns (F, 3) (x east, y north, z up) at
    ``latitude`` (deg): sin delta = y cos phi + z sin phi, H = atan2(-x, z cos phi - y sin phi)
    (H > 0 in the afternoon)."""
    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    phi = np.radians(latitude)
    sin_d = np.clip(s[:, 1] * np.cos(phi) + s[:, 2] * np.sin(phi), -1.0, 1.0)
    h = np.arctan2(-s[:, 0], s[:, 2] * np.cos(phi) - s[:, 1] * np.sin(phi))
    return np.arcsin(sin_d), h


def sun_from_declination(delta: np.ndarray, h: np.ndarray, latitude: float) -> np.ndarray:
    """Math-frame suns (..., 3) of declination ``delta`` and hour angle ``h`` (radians)."""
    phi = np.radians(latitude)
    d, h = np.broadcast_arrays(np.asarray(delta, float), np.asarray(h, float))
    x = -np.cos(d) * np.sin(h)
    y = np.sin(d) * np.cos(phi) - np.cos(d) * np.cos(h) * np.sin(phi)
    z = np.sin(phi) * np.sin(d) + np.cos(phi) * np.cos(d) * np.cos(h)
    return np.stack([x, y, z], axis=-1)


def _half_day(delta: np.ndarray, latitude: float) -> np.ndarray:
    """H0(delta), the sunset hour angle (rad): pi for a sun that never sets, 0 for one that
    never rises."""
    phi = np.radians(latitude)
    c = -np.tan(phi) * np.tan(np.asarray(delta, float))
    return np.arccos(np.clip(c, -1.0, 1.0))


@dataclass(frozen=True)
class KeyGrid:
    """The sun keys: ``deltas`` (rows, rad) x ``shares`` (columns, u = H / H0), their suns
    (rows, cols, 3) in the math frame, at ``latitude``."""

    latitude: float
    deltas: np.ndarray
    shares: np.ndarray
    suns: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.deltas), len(self.shares)

    def coordinates(self, suns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(delta, u) of frames' suns (F, 3): where they sit on the grid."""
        delta, h = declination_hour_angle(suns, self.latitude)
        h0 = _half_day(delta, self.latitude)
        u = np.where(h0 > 0, h / np.where(h0 > 0, h0, 1.0), 0.0)
        return delta, u

    def to_json(self) -> dict:
        return {"latitude": self.latitude, "deltas_deg": np.degrees(self.deltas).tolist(),
                "shares": self.shares.tolist()}


def key_grid(suns: np.ndarray, latitude: float, rows: int = 5, cols: int = 13) -> KeyGrid:
    """The key grid over frames' suns (F, 3): ``rows`` declinations evenly over their range,
    ``cols`` shares of the half-day evenly over [-EDGE, EDGE]; keys below
    :data:`MIN_KEY_ELEVATION` are moved up their row's path to it."""
    if rows < 1 or cols < 2:
        raise ParameterError("sun_keys", f"at least 1 x 2 keys; got {rows} x {cols}")
    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    if not len(s):
        raise ParameterError("sun_keys", "no frame with the sun up: nothing to key")
    delta, _ = declination_hour_angle(s, latitude)
    lo, hi = float(delta.min()), float(delta.max())
    deltas = np.array([0.5 * (lo + hi)]) if rows == 1 or hi - lo < 1e-6 else \
        np.linspace(lo, hi, rows)
    shares = np.linspace(-EDGE, EDGE, cols)
    h0 = _half_day(deltas, latitude)[:, None]
    grid = sun_from_declination(deltas[:, None], shares[None, :] * h0, latitude)
    low = grid[..., 2] < np.sin(np.radians(MIN_KEY_ELEVATION))
    if np.any(low):  # lift along the row: the hour angle where the elevation is the minimum
        phi = np.radians(latitude)
        d = np.broadcast_to(deltas[:, None], grid.shape[:2])
        c = (np.sin(np.radians(MIN_KEY_ELEVATION)) - np.sin(phi) * np.sin(d)) / \
            np.maximum(np.cos(phi) * np.cos(d), 1e-9)
        h_min = np.arccos(np.clip(c, -1.0, 1.0)) * np.sign(shares)[None, :]
        grid = np.where(low[..., None], sun_from_declination(d, h_min, latitude), grid)
    grid /= np.linalg.norm(grid, axis=-1, keepdims=True)
    return KeyGrid(float(latitude), deltas, shares, grid)


def interpolate_keys(grid: KeyGrid, values: np.ndarray, suns: np.ndarray) -> np.ndarray:
    """Bilinear interpolation of per-key values (rows, cols, S) at frames' suns (F, 3) ->
    (F, S), clamped to the grid's edges."""
    v = np.asarray(values, dtype=float)
    rows, cols = grid.shape
    if v.shape[:2] != (rows, cols):
        raise ParameterError("keys", f"expected {rows} x {cols} key values; got {v.shape[:2]}")
    delta, u = grid.coordinates(suns)

    def position(x, axis):
        if len(axis) == 1:
            return np.zeros(len(x), int), np.zeros(len(x))
        x = np.clip(x, axis[0], axis[-1])
        i = np.clip(np.searchsorted(axis, x) - 1, 0, len(axis) - 2)
        return i, (x - axis[i]) / (axis[i + 1] - axis[i])

    i, a = position(delta, grid.deltas)
    j, b = position(u, grid.shares)
    i1 = np.minimum(i + 1, rows - 1)
    a, b = a[:, None], b[:, None]
    return ((1 - a) * (1 - b) * v[i, j] + (1 - a) * b * v[i, j + 1]
            + a * (1 - b) * v[i1, j] + a * b * v[i1, j + 1])


def annual_illuminance(sky: np.ndarray, beam: np.ndarray, probe: np.ndarray,
                       bounced: np.ndarray, ground: np.ndarray | None = None,
                       ground_weight: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(E, E_direct) (F, S) in lux (module docstring).

    ``sky`` (F, S) lux; ``beam`` (F,) klux; ``probe`` (F, S) cos x visibility; ``bounced``
    (F, S) the keys' response per klux, already interpolated (lux per klux);
    ``ground`` (S,) lux per kcd/m^2 of ground radiance and ``ground_weight`` (F,) kcd/m^2."""
    sky = np.asarray(sky, dtype=float)
    b = np.asarray(beam, dtype=float).reshape(-1, 1)
    if sky.shape != np.shape(probe) or sky.shape != np.shape(bounced) or len(b) != len(sky):
        raise ParameterError("frames", f"sky {sky.shape}, probe {np.shape(probe)}, bounced "
                             f"{np.shape(bounced)} and beam {b.shape} disagree")
    direct = 1000.0 * b * np.asarray(probe, dtype=float)
    total = sky + b * np.asarray(bounced, dtype=float) + direct
    if ground is not None and ground_weight is not None:
        total = total + np.asarray(ground_weight, float).reshape(-1, 1) * \
            np.asarray(ground, float).reshape(1, -1)
    return total, direct
