"""Daylighting metrics of an hour-by-sensor illuminance matrix (pure numpy, vectorised).

The inputs are ``E`` (H, S): illuminance in lux for each hour and sensor (sky, sun and
interreflections), ``direct`` (H, S): the direct-sun-only illuminance (the beam, with no
interreflection and no sky), and ``occupied`` (H,): the hours that count.

* Daylight autonomy (DA), spatial daylight autonomy (sDA300/50 %), annual sunlight exposure
  (ASE1000,250h), the occupied hours (08:00-18:00 local standard time) and the blinds rule
  follow IES LM-83-12, *Approved Method: IES Spatial Daylight Autonomy (sDA) and Annual
  Sunlight Exposure (ASE)*, Illuminating Engineering Society, 2012.  povsky does not model
  blinds: sDA here is with blinds open all year, and :func:`blinds_hours` reports how often
  LM-83 would have closed them.
* Useful daylight illuminance (UDI): A. Nabil and J. Mardaljevic, "Useful daylight
  illuminance: a new paradigm for assessing daylight in buildings", *Lighting Research &
  Technology* 37(1), 41-59, 2005 (100 and 2000 lux; the later 3000 lux upper bound and the
  supplementary/autonomous split at 300 lux: J. Mardaljevic et al., "Daylighting metrics:
  is there a relation between useful daylight illuminance and daylight glare
  probability?", IBPSA-England BSO12, 2012).
* Continuous daylight autonomy (cDA): Z. Rogers, *Daylighting Metric Development Using
  Daylight Autonomy Calculations in the Sensor Placement Optimization Tool*, Architectural
  Energy Corporation, 2006.
* Daylight factor statistics: mean, median, min, max, uniformity (min / mean) and the
  share of sensors with a daylight factor of at least 2 %.

Bad input (shapes that disagree, NaN, no occupied hours) is a
:class:`~povsky.errors.ParameterError` naming the argument.
"""

from __future__ import annotations

import numpy as np

from povsky.errors import ParameterError

__all__ = ["annual_sunlight_exposure", "blinds_hours", "continuous_daylight_autonomy",
           "daylight_autonomy", "daylight_factor_stats", "lm83_occupied",
           "spatial_daylight_autonomy", "useful_daylight_illuminance"]

#: LM-83's occupied hours: from 08:00 to 18:00 local standard time.
LM83_START, LM83_END = 8.0, 18.0
#: UDI's split of its useful range: below it daylight needs a supplement, above it is enough.
UDI_AUTONOMOUS = 300.0


def lm83_occupied(hours_of_day: object) -> np.ndarray:
    """Which hours LM-83 counts: ``08:00 <= t < 18:00`` local standard time, ``t`` each
    hour's mid-point as hours of the day (8.5 is 08:00-09:00)."""
    t = np.asarray(hours_of_day, dtype=np.float64)
    if t.ndim != 1:
        raise ParameterError("hours_of_day", f"expected a 1-D array; got shape {t.shape}")
    if not np.all(np.isfinite(t)) or np.any((t < 0) | (t > 24)):
        raise ParameterError("hours_of_day", "expected finite hours of the day from 0 to 24 "
                             "(local standard time)")
    return (t >= LM83_START) & (t < LM83_END)


def daylight_autonomy(E: object, occupied: object, threshold: float = 300.0) -> np.ndarray:
    """DA: per sensor, the fraction of occupied hours with ``E >= threshold`` lux (S,)."""
    e, occ = _hours(E, occupied, "E")
    thr = _positive("threshold", threshold)
    return np.mean(e[occ] >= thr, axis=0)


def spatial_daylight_autonomy(da: object, target: float = 0.5) -> float:
    """sDA: the share of sensors whose DA is at least ``target`` (LM-83's sDA300/50 %:
    DA300 >= 0.5)."""
    d = np.asarray(da, dtype=np.float64)
    if d.ndim != 1 or d.size == 0:
        raise ParameterError("da", f"expected a non-empty 1-D array; got shape {d.shape}")
    if not np.all(np.isfinite(d)) or np.any((d < 0) | (d > 1)):
        raise ParameterError("da", "expected fractions from 0 to 1 (no NaN)")
    t = float(target)
    if not 0.0 <= t <= 1.0:
        raise ParameterError("target", f"expected a fraction from 0 to 1; got {target!r}")
    return float(np.mean(d >= t))


def annual_sunlight_exposure(direct: object, occupied: object, threshold: float = 1000.0,
                             hours: int = 250) -> tuple[float, np.ndarray]:
    """ASE: (the share of sensors with more than ``hours`` occupied hours of direct sun
    ``>= threshold`` lux, those hours per sensor (S,) int).  LM-83's ASE1000,250h counts
    the direct beam only (no interreflection, no sky), blinds open."""
    d, occ = _hours(direct, occupied, "direct")
    thr = _positive("threshold", threshold)
    if int(hours) != hours or hours < 0:
        raise ParameterError("hours", f"expected a whole number of hours >= 0; got {hours!r}")
    per_sensor = np.sum(d[occ] >= thr, axis=0).astype(np.int64)
    return float(np.mean(per_sensor > int(hours))), per_sensor


def useful_daylight_illuminance(E: object, occupied: object, low: float = 100.0,
                                high: float = 2000.0) -> dict[str, np.ndarray]:
    """UDI: per sensor, the fractions of occupied hours that ``fell_short`` (E < low), were
    ``useful`` (low <= E <= high) and ``exceeded`` (E > high); the useful ones split into
    ``supplementary`` (low <= E < 300) and ``autonomous`` (300 <= E <= high).  The three
    first sum to 1, the two last to ``useful``.  ``high=3000`` gives the later UDI bound; a
    range that does not contain 300 lux puts it at the nearer end."""
    e, occ = _hours(E, occupied, "E")
    lo = _positive("low", low, zero=True)
    hi = _positive("high", high)
    if not lo < hi:
        raise ParameterError("high", f"expected more than low ({lo:g} lux); got {hi:g}",
                             refs=("low",))
    e = e[occ]
    split = min(max(UDI_AUTONOMOUS, lo), hi)
    short = e < lo
    over = e > hi
    supplementary = ~short & (e < split)
    return {"fell_short": np.mean(short, axis=0),
            "useful": np.mean(~short & ~over, axis=0),
            "exceeded": np.mean(over, axis=0),
            "supplementary": np.mean(supplementary, axis=0),
            "autonomous": np.mean(~short & ~over & ~supplementary, axis=0)}


def continuous_daylight_autonomy(E: object, occupied: object,
                                 threshold: float = 300.0) -> np.ndarray:
    """cDA: per sensor, the mean over occupied hours of ``min(E / threshold, 1)`` (partial
    credit below the threshold; a slightly negative E of composition noise counts 0)."""
    e, occ = _hours(E, occupied, "E")
    thr = _positive("threshold", threshold)
    return np.mean(np.clip(e[occ] / thr, 0.0, 1.0), axis=0)


def blinds_hours(direct: object, occupied: object, share: float = 0.02,
                 threshold: float = 1000.0) -> int:
    """The occupied hours in which more than ``share`` of the sensors get direct sun
    ``>= threshold`` lux: LM-83's rule for when blinds close.  povsky does not model blinds
    (its DA and sDA are with blinds open); this number says how often they would close."""
    d, occ = _hours(direct, occupied, "direct")
    thr = _positive("threshold", threshold)
    s = float(share)
    if not 0.0 <= s < 1.0:
        raise ParameterError("share", f"expected a fraction from 0 to below 1; got {share!r}")
    lit = np.mean(d[occ] >= thr, axis=1)
    return int(np.sum(lit > s))


def daylight_factor_stats(df_percent: object) -> dict[str, float]:
    """Statistics of per-sensor daylight factors in %: ``mean``, ``median``, ``min``,
    ``max``, ``uniformity`` (min / mean; 0 when the mean is 0) and ``share_ge_2`` (the
    share of sensors with DF >= 2 %)."""
    df = np.asarray(df_percent, dtype=np.float64)
    if df.ndim != 1 or df.size == 0:
        raise ParameterError("df_percent", f"expected a non-empty 1-D array; got shape "
                             f"{df.shape}")
    if not np.all(np.isfinite(df)):
        raise ParameterError("df_percent", "expected finite daylight factors; got NaN or "
                             "infinity")
    mean = float(np.mean(df))
    low = float(np.min(df))
    return {"mean": mean, "median": float(np.median(df)), "min": low,
            "max": float(np.max(df)), "uniformity": low / mean if mean > 0 else 0.0,
            "share_ge_2": float(np.mean(df >= 2.0))}


def _hours(values: object, occupied: object, name: str) -> tuple[np.ndarray, np.ndarray]:
    """``values`` as a finite (H, S) float array and ``occupied`` as an (H,) bool array
    with at least one hour, or the ParameterError naming the argument."""
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] == 0:
        raise ParameterError(name, f"expected an (hours, sensors) array; got shape {v.shape}")
    bad = ~np.isfinite(v)
    if bad.any():
        hour, sensor = (int(i) for i in np.argwhere(bad)[0])
        raise ParameterError(name, f"expected finite illuminances; got {v[hour, sensor]} at "
                             f"hour {hour}, sensor {sensor}")
    occ = np.asarray(occupied)
    if occ.dtype != np.bool_:
        if occ.size and not np.all(np.isin(occ, (0, 1))):
            raise ParameterError("occupied", "expected booleans (True for an occupied hour)")
        occ = occ.astype(bool)
    if occ.shape != (v.shape[0],):
        raise ParameterError("occupied", f"expected one flag per hour of {name} "
                             f"({v.shape[0]}); got shape {occ.shape}")
    if not occ.any():
        raise ParameterError("occupied", "no occupied hours: the metrics count occupied hours "
                             "only (LM-83: 08:00-18:00 local standard time)")
    return v, occ


def _positive(name: str, value: float, zero: bool = False) -> float:
    """``value`` as a finite float > 0 (>= 0 with ``zero``), or the ParameterError."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = float("nan")
    if not np.isfinite(v) or v < 0 or (v == 0 and not zero):
        raise ParameterError(name, f"expected a finite number {'>=' if zero else '>'} 0 "
                             f"(lux); got {value!r}")
    return v
