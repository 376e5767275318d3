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

The keys (:func:`key_grid`) sit on rows of the solar declination delta, each row a day's
path from the morning's low sun through noon to the evening's, placed by the hour angle H as a
share u = H / H0(delta) of the half-day (H0 the sunset hour angle) and crowded where the sun
is low (even steps of log elevation).  :func:`interpolate_keys` is linear along the two rows
around a frame's declination, then between them, clamped at the grid's edges.  The keys'
response changes slowly with a high sun (each sensor integrates the whole sunlit room it
sees) and fast with a low one (a patch of sun through a window moves as 1 / sin^2 of the
elevation); the beam, which changes fastest, is the probe's per hour.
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
    """The sun keys: ``deltas`` (rows, rad) and, per row, ``shares`` (rows, cols) of the
    half-day u = H / H0 (increasing along a row), their suns (rows, cols, 3) in the math frame,
    at ``latitude``."""

    latitude: float
    deltas: np.ndarray
    shares: np.ndarray
    suns: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.shares.shape

    def coordinates(self, suns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(delta, u) of frames' suns (F, 3): where they sit on the grid."""
        delta, h = declination_hour_angle(suns, self.latitude)
        h0 = _half_day(delta, self.latitude)
        u = np.where(h0 > 0, h / np.where(h0 > 0, h0, 1.0), 0.0)
        return delta, u

    def to_json(self) -> dict:
        return {"latitude": self.latitude, "deltas_deg": np.degrees(self.deltas).tolist(),
                "shares": self.shares.tolist(),
                "elevations_deg": np.degrees(np.arcsin(np.clip(self.suns[..., 2], -1, 1))
                                             ).round(2).tolist()}


def _elevation(delta, h, latitude: float) -> np.ndarray:
    phi = np.radians(latitude)
    return np.arcsin(np.clip(np.sin(phi) * np.sin(delta)
                             + np.cos(phi) * np.cos(delta) * np.cos(h), -1.0, 1.0))


def _row_shares(delta: float, latitude: float, cols: int) -> np.ndarray:
    """The half-day shares of one row's keys: from the sun at u = -EDGE through noon to
    u = +EDGE, their elevations in even steps of log(elevation), so the keys crowd where the
    sun is low.  A patch of sun through a window moves as 1 / sin^2(elevation) while the beam
    grows about as the elevation: the bounced light's error between keys goes as their
    elevation step over the elevation (measured on the bundled interior: keys even in hour
    angle missed a low sun's patch on the wall beside the sensors; docs/daylight-metrics.md)."""
    h0 = float(_half_day(np.array(delta), latitude))
    if h0 <= 0:
        return np.linspace(-EDGE, EDGE, cols)
    phi = np.radians(latitude)
    top = float(_elevation(delta, 0.0, latitude))
    low = max(float(_elevation(delta, EDGE * h0, latitude)), np.radians(MIN_KEY_ELEVATION))
    low = max(min(low, 0.5 * top), np.radians(MIN_KEY_ELEVATION))  # no key to lift
    t = np.linspace(-1.0, 1.0, cols)
    e = np.exp(np.log(low) + (np.log(max(top, low)) - np.log(low)) * (1.0 - np.abs(t)))
    c = (np.sin(e) - np.sin(phi) * np.sin(delta)) / max(np.cos(phi) * np.cos(delta), 1e-9)
    u = np.sign(t) * np.arccos(np.clip(c, -1.0, 1.0)) / h0
    return np.maximum.accumulate(np.clip(u, -EDGE, EDGE))


def key_grid(suns: np.ndarray, latitude: float, rows: int = 5, cols: int = 13) -> KeyGrid:
    """The key grid over frames' suns (F, 3): ``rows`` declinations evenly over their range,
    ``cols`` keys a row from the low sun of the morning (u = -EDGE) through noon to the
    evening's, crowded at low elevations (:func:`_row_shares`); a key below
    :data:`MIN_KEY_ELEVATION` is moved up its row's path to it."""
    if rows < 1 or cols < 2:
        raise ParameterError("sun_keys", f"at least 1 x 2 keys; got {rows} x {cols}")
    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    if not len(s):
        raise ParameterError("sun_keys", "no frame with the sun up: nothing to key")
    delta, _ = declination_hour_angle(s, latitude)
    lo, hi = float(delta.min()), float(delta.max())
    deltas = np.array([0.5 * (lo + hi)]) if rows == 1 or hi - lo < 1e-6 else \
        np.linspace(lo, hi, rows)
    shares = np.stack([_row_shares(d, latitude, cols) for d in deltas])
    h0 = _half_day(deltas, latitude)[:, None]
    grid = sun_from_declination(deltas[:, None], shares * h0, latitude)
    low = grid[..., 2] < np.sin(np.radians(MIN_KEY_ELEVATION)) - 1e-12
    if np.any(low):  # lift along the row: the hour angle where the elevation is the minimum
        phi = np.radians(latitude)
        d = np.broadcast_to(deltas[:, None], grid.shape[:2])
        c = (np.sin(np.radians(MIN_KEY_ELEVATION)) - np.sin(phi) * np.sin(d)) / \
            np.maximum(np.cos(phi) * np.cos(d), 1e-9)
        h_min = np.arccos(np.clip(c, -1.0, 1.0)) * np.sign(shares)
        grid = np.where(low[..., None], sun_from_declination(d, h_min, latitude), grid)
    grid /= np.linalg.norm(grid, axis=-1, keepdims=True)
    return KeyGrid(float(latitude), deltas, shares, grid)


def _along_rows(grid: KeyGrid, v: np.ndarray, row: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Each frame's value on row ``row[f]`` at share ``u[f]``: linear between the row's two
    keys around it, clamped at its ends, (F, S)."""
    out = np.empty((len(u), v.shape[-1]))
    for r in np.unique(row):
        pick = np.nonzero(row == r)[0]
        axis = grid.shares[r]
        x = np.clip(u[pick], axis[0], axis[-1])
        j = np.clip(np.searchsorted(axis, x) - 1, 0, len(axis) - 2)
        span = axis[j + 1] - axis[j]
        b = np.where(span > 0, (x - axis[j]) / np.where(span > 0, span, 1.0), 0.0)[:, None]
        out[pick] = (1 - b) * v[r, j] + b * v[r, j + 1]
    return out


def interpolate_keys(grid: KeyGrid, values: np.ndarray, suns: np.ndarray) -> np.ndarray:
    """Per-key values (rows, cols, S) at frames' suns (F, 3) -> (F, S): linear along the two
    rows around the frame's declination (each at the frame's share of its half-day), then
    linear between them; clamped to the grid's edges."""
    v = np.asarray(values, dtype=float)
    rows, cols = grid.shape
    if v.shape[:2] != (rows, cols):
        raise ParameterError("keys", f"expected {rows} x {cols} key values; got {v.shape[:2]}")
    delta, u = grid.coordinates(suns)
    if rows == 1:
        return _along_rows(grid, v, np.zeros(len(u), int), u)
    d = np.clip(delta, grid.deltas[0], grid.deltas[-1])
    i = np.clip(np.searchsorted(grid.deltas, d) - 1, 0, rows - 2)
    a = ((d - grid.deltas[i]) / (grid.deltas[i + 1] - grid.deltas[i]))[:, None]
    return (1 - a) * _along_rows(grid, v, i, u) + a * _along_rows(grid, v, i + 1, u)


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
