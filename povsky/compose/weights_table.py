"""A bake's weights per frame as a table (JSON-ready dict, CSV): ``povsky weights``.

Each weight column is labelled from the bake's image entries (manifest ``images``, in
weight-column order): its kind, key, file relative to the bake directory and, for sky images
and the sun pass's bounced-light keys, its direction as azimuth/elevation, so the numbers can
be used without the manifest.
"""

from __future__ import annotations

import csv
import datetime as dt
import io
import json
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from povsky import atomic
from povsky.daylight.frames import math_to_compass
from povsky.daylight.timeline import Timeline

__all__ = ["weight_columns", "weights_csv_text", "weights_table", "write_weights_csv",
           "write_weights_json"]


def _iso(t: dt.datetime | None) -> str | None:
    return None if t is None else t.isoformat(timespec="seconds")


#: Kinds whose ``direction`` is a key sun (the sun pass's bounced-light images), not a sky one.
_SUN_KINDS = ("sun-total", "sun-bare")


def _relative_file(file, root: Path | None) -> str | None:
    """A manifest ``file`` relative to the bake directory ``root`` (POSIX separators)."""
    if file is None:
        return None
    f = Path(str(file))
    if root is not None and f.is_absolute():
        for base in (Path(root), Path(root).resolve()):
            try:
                return f.relative_to(base).as_posix()
            except ValueError:
                continue
    return f.as_posix()


def _column_name(kind: str | None, j: int, nth: int, repeats: bool) -> str:
    if not kind:
        return f"w{j}"
    name = "w_" + str(kind).replace("-", "_")
    return f"{name}{nth}" if kind == "sky" or repeats else name


def weight_columns(images: Sequence[dict | str], root: str | os.PathLike | None = None
                   ) -> list[dict]:
    """A label per weight column, from the bake's image entries (manifest ``images``, in
    weight-column order, or just their kinds).

    Each label: ``index``; ``name`` (the CSV header: ``w_sky0``, ``w_sky1``, ...,
    ``w_overcast``, ``w_lamps``; kinds that repeat are numbered, ``-`` becomes ``_``);
    ``kind``; ``key``; ``file`` relative to the bake directory ``root``; ``direction`` (the
    math-frame unit vector, x = east, y = north, z = up, or None) with ``azimuth`` (deg east of
    north) and ``elevation`` (deg), and ``direction_of``: ``"sky basis"`` for a sky image's
    basis direction, ``"key sun"`` for the sun pass's images (``sun-total``, ``sun-bare``).
    """
    entries = [im if isinstance(im, dict) else {"kind": im} for im in images]
    kinds = [e.get("kind") for e in entries]
    seen: dict = {}
    root_path = None if root is None else Path(root)
    cols: list[dict] = []
    for j, e in enumerate(entries):
        kind = kinds[j]
        nth = seen.get(kind, 0)
        seen[kind] = nth + 1
        d = e.get("direction")
        col = {"index": j, "name": _column_name(kind, j, nth, kinds.count(kind) > 1),
               "kind": kind, "key": e.get("key"), "file": _relative_file(e.get("file"), root_path),
               "direction": None, "azimuth": None, "elevation": None, "direction_of": None}
        if d is not None:
            v = np.asarray(d, dtype=float).reshape(3)
            az, el = math_to_compass(v)
            col.update(direction=[float(x) for x in v], azimuth=round(float(az), 4),
                       elevation=round(float(el), 4),
                       direction_of="key sun" if kind in _SUN_KINDS else "sky basis")
        cols.append(col)
    return cols


def weights_table(
    timeline: Timeline,
    weights: np.ndarray,
    images: Sequence[dict | str] | None = None,
    *,
    root: str | os.PathLike | None = None,
    **extra,
) -> dict:
    """The per-frame weights as a JSON-ready dict.

    ``{"date", "place": {...}, "sunrise", "sunset", "images": [...], "columns": [...],
    "frames": [{"time": ISO 8601 local time with its UTC offset, "azimuth": deg east of north,
    "elevation": apparent deg, "b", "weights": [...]}]}``.  ``images`` (the bake's manifest
    entries in weight-column order) label the weight columns: ``images`` keeps their
    ``kind``/``direction``/``key``/``file``; ``columns`` (:func:`weight_columns`) says per
    column its CSV name, kind, key, file relative to the bake directory ``root`` and direction
    as azimuth/elevation, so the numbers can be used without the manifest (``"bake"``: ``root``).
    """
    w = np.asarray(weights, dtype=float)
    if w.ndim != 2 or w.shape[0] != len(timeline):
        raise ValueError(f"weights must be (F={len(timeline)}, n_images), got {w.shape}")
    cols: list[dict] = []
    if images is not None:
        if len(images) != w.shape[1]:
            raise ValueError(f"{len(images)} images for {w.shape[1]} weight columns")
        for im in images:
            im = im if isinstance(im, dict) else {"kind": im}
            cols.append({k: im.get(k) for k in ("kind", "direction", "key", "file") if k in im})
        columns = weight_columns(images, root)
    else:
        columns = weight_columns([{}] * w.shape[1], root)
    st = timeline.sun_times
    table = {
        "date": timeline.date.isoformat(),
        "place": {
            "name": timeline.place, "latitude": timeline.latitude,
            "longitude": timeline.longitude, "tz": timeline.tz_name,
        },
        "sunrise": _iso(st.sunrise),
        "sunset": _iso(st.sunset),
        "daylight": st.kind,
        "step_minutes": timeline.step_minutes,
        "images": cols,
        "columns": columns,
        "frames": [
            {
                "time": _iso(t),
                "azimuth": round(float(timeline.azimuth[i]), 6),
                "elevation": round(float(timeline.elevation[i]), 6),
                "b": float(timeline.b[i]),
                "weights": [float(v) for v in w[i]],
            }
            for i, t in enumerate(timeline.times)
        ],
    }
    if root is not None:
        table["bake"] = str(root)
    table.update(extra)
    return table


def _column_names(table: dict, n: int) -> list[str]:
    """The CSV headers of the ``n`` weight columns: the ``columns``' names (or, for a table
    without them, names made from ``images``)."""
    columns = table.get("columns") or []
    if len(columns) == n and all(isinstance(c, dict) and c.get("name") for c in columns):
        return [str(c["name"]) for c in columns]
    images = list(table.get("images") or [])[:n]
    images += [{}] * (n - len(images))
    return [c["name"] for c in weight_columns(images)]


def write_weights_json(path: str | os.PathLike, table: dict) -> None:
    """Write :func:`weights_table` output as JSON, atomically."""
    atomic.write_text(path, json.dumps(table, indent=1) + "\n")


def weights_csv_text(table: dict) -> str:
    """The frames of :func:`weights_table` as CSV (time, azimuth, elevation, b, weights)."""
    frames = table["frames"]
    n = len(frames[0]["weights"]) if frames else len(table.get("images", []))
    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(["time", "azimuth", "elevation", "b", *_column_names(table, n)])
    for f in frames:
        wr.writerow([f["time"], f["azimuth"], f["elevation"], f["b"],
                     *(repr(float(v)) for v in f["weights"])])
    return buf.getvalue()


def write_weights_csv(path: str | os.PathLike, table: dict) -> None:
    """Write :func:`weights_csv_text` to ``path``, atomically."""
    atomic.write_text(path, weights_csv_text(table))
