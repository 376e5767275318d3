"""The ``povsky daylight`` command's data files: the points CSV, the hourly ``.ill`` file and the
JSON summary.

- ``points.csv``: one row per sensor, ``index,x,y,z,nx,ny,nz`` then the metric columns
  (``df_percent,da300,...``), 6 significant digits, an empty cell for a missing value (NaN),
  so a spreadsheet reads it as blank.
- ``*.ill``: the hourly illuminance as DAYSIM and Radiance users read it: one line per hour,
  ``month day hour v1 v2 ... vS`` (space separated, lux, the hour as the decimal time of day
  of the local standard time, ``8.5`` for 08:30), no header.  Written row block by row block,
  so a year of 8760 hours x 1000 sensors never sits in memory as text.
- ``summary.json``: numpy scalars and arrays as JSON numbers and lists, NaN and infinities as
  ``null``.

Every file is written atomically (:mod:`povsky.atomic`): a temp file beside the target, then a
rename, so a reader never sees half a file and a failure leaves the old one.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from povsky.atomic import atomic_output, not_a_file, write_text
from povsky.errors import ParameterError, PovskyError

__all__ = ["POINT_COLUMNS", "json_value", "read_ill", "read_points_csv", "write_ill",
           "write_points_csv", "write_summary_json"]

#: The geometry columns every points CSV starts with.
POINT_COLUMNS = ("index", "x", "y", "z", "nx", "ny", "nz")
#: Hours formatted per block written to a ``.ill`` file.
_ILL_BLOCK = 256


class _Sensors(Protocol):
    points: np.ndarray
    normals: np.ndarray

    def __len__(self) -> int: ...


def _g6(v: float) -> str:
    """6 significant digits; empty for NaN (a blank cell)."""
    return "" if not math.isfinite(v) else f"{v:.6g}"


def write_points_csv(path: str | os.PathLike, sensors: _Sensors,
                     columns: Mapping[str, np.ndarray]) -> None:
    """Write ``path``: one row per sensor of ``sensors`` (a SensorSet), its point and normal,
    then one column per entry of ``columns`` (name -> (S,) values), 6 significant digits."""
    points = np.asarray(sensors.points, dtype=np.float64).reshape(-1, 3)
    normals = np.asarray(sensors.normals, dtype=np.float64).reshape(-1, 3)
    count = points.shape[0]
    names = list(columns)
    values = []
    for name in names:
        if not name or any(c in name for c in ',"\n\r') or name in POINT_COLUMNS:
            raise ParameterError("columns", f"a column name must be new, non-empty and "
                                 f"without commas, quotes or line breaks; got {name!r}")
        v = np.asarray(columns[name], dtype=np.float64).ravel()
        if v.shape[0] != count:
            raise ParameterError("columns", f"column {name!r} has {v.shape[0]} values for "
                                 f"{count} sensors; give one value per sensor")
        values.append(v)
    table = np.column_stack([points, normals, *values]) if count else np.empty((0, 6))
    lines = [",".join((*POINT_COLUMNS, *names))]
    for i, row in enumerate(table.tolist()):
        lines.append(",".join((str(i), *(_g6(v) for v in row))))
    write_text(path, "\n".join(lines) + "\n")


def read_points_csv(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, dict]:
    """``(points (S, 3), normals (S, 3), {column: (S,) values})`` of a points CSV written by
    :func:`write_points_csv` (blank cells as NaN)."""
    text = _read_text(path, "points CSV")
    lines = [line for line in text.splitlines() if line.strip()]
    if not lines or tuple(lines[0].split(",")[:7]) != POINT_COLUMNS:
        raise PovskyError(f"{path}: not a povsky points CSV (its first line must start with "
                          f"{','.join(POINT_COLUMNS)}); give the points.csv povsky daylight "
                          "wrote")
    header = lines[0].split(",")
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if len(cells) != len(header):
            raise PovskyError(f"{path}, line {number}: {len(cells)} cells where the header has "
                              f"{len(header)}; give the points.csv povsky daylight wrote")
        try:
            rows.append([float(c) if c.strip() else math.nan for c in cells[1:]])
        except ValueError:
            raise PovskyError(f"{path}, line {number}: a cell is not a number; give the "
                              "points.csv povsky daylight wrote") from None
    table = np.array(rows, dtype=np.float64).reshape(-1, len(header) - 1)
    return (table[:, 0:3].copy(), table[:, 3:6].copy(),
            {name: table[:, 6 + k].copy() for k, name in enumerate(header[7:])})


def _month_day_hour(times: Any) -> np.ndarray:
    """(H, 3) float64 ``month, day, decimal hour`` of ``times``: an (H, 3) array of those,
    numpy ``datetime64`` values, a pandas DatetimeIndex or Python datetimes (each as its
    local time: give the local standard time)."""
    if hasattr(times, "month") and hasattr(times, "day") and not isinstance(times, dt.date):
        hour = (np.asarray(times.hour, dtype=np.float64) + np.asarray(times.minute) / 60.0
                + np.asarray(times.second) / 3600.0)
        return np.column_stack([np.asarray(times.month, dtype=np.float64),
                                np.asarray(times.day, dtype=np.float64), hour])
    arr = np.asarray(times)
    if np.issubdtype(arr.dtype, np.datetime64):
        seconds = arr.astype("datetime64[s]")
        days = seconds.astype("datetime64[D]")
        months = days.astype("datetime64[M]")
        month = months.astype(np.int64) % 12 + 1
        day = (days - months.astype("datetime64[D]")).astype(np.int64) + 1
        hour = (seconds - days.astype("datetime64[s]")).astype(np.int64) / 3600.0
        return np.column_stack([month, day, hour]).astype(np.float64)
    if arr.dtype.kind in "iuf":
        arr = arr.astype(np.float64)
        if arr.ndim != 2 or arr.shape[1] != 3:
            raise ParameterError("times", f"expected datetimes or an (hours, 3) array of "
                                 f"month, day, hour; got an array of shape {arr.shape}")
        return arr
    out = []
    for t in times:
        if not isinstance(t, dt.datetime):
            raise ParameterError("times", f"expected datetimes (local standard time); got "
                                 f"{type(t).__name__} {t!r}")
        out.append((t.month, t.day, t.hour + t.minute / 60.0 + t.second / 3600.0))
    return np.array(out, dtype=np.float64).reshape(-1, 3)


def write_ill(path: str | os.PathLike, times: Any, E: np.ndarray) -> None:
    """Write ``path``: the hourly illuminance ``E`` (hours, sensors) in lux, one line per hour
    ``month day hour v1 ... vS`` (``times``: the hours in local standard time, see
    :func:`_month_day_hour`), 6 significant digits, streamed in blocks of hours."""
    values = np.asarray(E, dtype=np.float64)
    if values.ndim != 2:
        raise ParameterError("E", f"expected an (hours, sensors) array; got shape "
                             f"{values.shape}")
    mdh = _month_day_hour(times)
    if mdh.shape[0] != values.shape[0]:
        raise ParameterError("times", f"{mdh.shape[0]} times for {values.shape[0]} hours of "
                             "illuminance; give one time per hour")
    if not np.isfinite(values).all():
        raise ParameterError("E", "the illuminance holds NaN or infinite values; a .ill file "
                             "holds numbers only")
    row_format = "%d %d %.6g" + " %.6g" * values.shape[1] + "\n"
    with atomic_output(path, make_dirs=True) as tmp, open(tmp, "w", encoding="ascii") as out:
        for start in range(0, values.shape[0], _ILL_BLOCK):
            block = np.column_stack([mdh[start:start + _ILL_BLOCK],
                                     values[start:start + _ILL_BLOCK]])
            out.write("".join(row_format % tuple(row) for row in block.tolist()))


def read_ill(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """``(month_day_hour (H, 3), E (H, S))`` of a ``.ill`` file (:func:`write_ill`'s layout,
    DAYSIM's: ``month day hour v1 ... vS`` per line)."""
    refused = not_a_file(path, "hourly illuminance file")
    if refused is not None:
        raise refused
    try:
        data = np.loadtxt(path, dtype=np.float64, ndmin=2, comments="#")
    except OSError as exc:
        raise PovskyError(f"hourly illuminance file: cannot read {path}: "
                          f"{exc.strerror or exc}") from None
    except ValueError as exc:
        detail = str(exc).splitlines()[0] if str(exc) else "a line is not numbers"
        raise PovskyError(f"{path}: not a .ill file (month day hour then one value per sensor "
                          f"on every line): {detail}") from None
    if data.size == 0:
        return np.empty((0, 3)), np.empty((0, 0))
    if data.shape[1] < 3:
        raise PovskyError(f"{path}: not a .ill file: a line has fewer than 3 numbers (month "
                          "day hour, then one value per sensor)")
    return data[:, :3].copy(), data[:, 3:].copy()


def _read_text(path: str | os.PathLike, what: str) -> str:
    refused = not_a_file(path, what)
    if refused is not None:
        raise refused
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PovskyError(f"{what}: cannot read {path}: "
                          f"{getattr(exc, 'strerror', None) or exc}") from None


def json_value(value: object) -> object:
    """JSON-ready ``value``: numpy scalars and arrays to Python numbers and lists, NaN and
    infinities to None, paths and dates to text, tuples to lists, dataclasses to dicts."""
    if isinstance(value, Mapping):
        return {str(k): json_value(v) for k, v in value.items()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return json_value({f.name: getattr(value, f.name) for f in dataclasses.fields(value)})
    if isinstance(value, np.ndarray):
        return json_value(value.tolist())
    if isinstance(value, (str, bytes)):
        return value if isinstance(value, str) else value.decode("utf-8", "replace")
    if isinstance(value, Sequence | set | frozenset):
        return [json_value(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, (dt.date, dt.time)):
        return value.isoformat()
    if isinstance(value, np.datetime64):
        return str(value)
    return value


def write_summary_json(path: str | os.PathLike, summary: Mapping[str, object]) -> None:
    """Write ``summary`` as indented JSON (:func:`json_value`: NaN as null)."""
    try:
        text = json.dumps(json_value(summary), indent=2, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ParameterError("summary", f"holds a value JSON cannot hold ({exc})") from None
    write_text(path, text + "\n")
