"""Small helpers the report's parts share: logging, JSON-ready values, CSV, machine info,
metrics of a comparison and their means over cases, a composite of one frame."""

from __future__ import annotations

import csv
import dataclasses
import datetime as dt
import io
import math
import os
import platform
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from povsky import __version__, atomic, progress
from povsky.bake.bakedir import Bake
from povsky.bake.context import BakeOptions
from povsky.compose.compositor import compose_frames
from povsky.images import read_exr
from povsky.pov.quality import get_quality
from povsky.pov.runner import povray_version
from povsky.report.options import METRICS, Log, ReportOptions


def step_log(quiet: bool) -> Log:
    """The report's steps as ``"message"`` progress events (stage ``report``; printed by the
    caller's callback, :mod:`povsky.progress`); ``quiet`` sends none."""
    def log(message: str) -> None:
        if not quiet:
            progress.message(message, stage="report")

    return log


def json_ready(value: object) -> object:
    """JSON-ready: numpy scalars to Python, non-finite floats to None, recursively."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, Path):
        return str(value)
    return value


def machine_info(jobs: int | None) -> dict:
    return {"platform": platform.platform(), "machine": platform.machine(),
            "processor": platform.processor() or None, "cpu_count": os.cpu_count(),
            "python": platform.python_version(), "povray_version": povray_version(),
            "povsky_version": __version__, "jobs": jobs or os.cpu_count()}


def now_text() -> str:
    return dt.datetime.now().astimezone().isoformat(timespec="seconds")


def write_csv(path: Path, rows: Sequence[dict]) -> None:
    keys: list[str] = []
    for row in rows:
        keys.extend(k for k in row if k not in keys)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=keys, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in keys})
    atomic.write_text(path, buffer.getvalue())


def quality_options(options: ReportOptions, out: Path, quality: str, order: int) -> BakeOptions:
    return dataclasses.replace(options.base, quality=get_quality(quality), order=order,
                               overcast="image", out=out / "bakes" / quality)


def metrics_of(prefix: str, stats: dict) -> dict:
    """``<prefix>_<metric>`` of a :func:`povsky.metrics.compare` result, for every metric kept."""
    return {f"{prefix}_{m}": float(stats[m]) for m in METRICS}


def mean_finite(values: Sequence[float]) -> float | None:
    """Mean of the finite values (None if there are none)."""
    vals = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    return float(np.mean(vals)) if vals else None


def aggregate(cases: Sequence[dict], prefixes: Sequence[str]) -> dict:
    """Mean over the cases of every ``<prefix>_<metric>``, and ``<prefix>_rel_rms_max``.

    PSNR is averaged over the cases whose images differ (identical images: infinite PSNR).
    """
    out: dict = {}
    for p in prefixes:
        for m in METRICS:
            out[f"{p}_{m}"] = mean_finite([c.get(f"{p}_{m}") for c in cases])
        rel = [c[f"{p}_rel_rms"] for c in cases if c.get(f"{p}_rel_rms") is not None]
        out[f"{p}_rel_rms_max"] = max(rel) if rel else None
    return out


def composite(bake_: Bake, basis: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The first frame of ``weights @ basis`` as an ``(H, W, 3)`` image."""
    return next(compose_frames(basis, weights, bake_.height, bake_.width))


@dataclass
class RenderSet:
    """The report's renders of one quality (direct renders, or the sun's): image paths and
    records by key (a tuple whose first item is the render's role), timings per step."""

    what: str = "render"
    paths: dict[tuple, Path] = field(default_factory=dict)
    records: dict[tuple, dict] = field(default_factory=dict)
    steps: list[dict] = field(default_factory=list)
    _cache: dict[Path, np.ndarray] = field(default_factory=dict)

    def image(self, key: tuple) -> np.ndarray:
        path = self.paths[key]
        if path not in self._cache:
            self._cache[path] = read_exr(path, what=self.what)
        return self._cache[path]

    def add(self, directory: Path, keys: Sequence[tuple], records: Sequence[dict],
            timings: dict, what: str, renders: int) -> None:
        """Record one :func:`~povsky.bake.baker.ensure_images` call's images and timings."""
        for key, rec in zip(keys, records, strict=True):
            self.records[key] = rec
            self.paths[key] = directory / rec["file"]
        self.steps.append({"what": what, "renders": renders, "rendered": timings["rendered"],
                           "reused": timings["reused"],
                           "wall_seconds": float(timings["wall_seconds"])})

    def seconds(self, role: str) -> float:
        """Mean render seconds of the distinct records of one role (e.g. ``exact``)."""
        secs = {r["key"]: r["seconds"] for k, r in self.records.items() if k[0] == role}
        return float(np.mean(list(secs.values()))) if secs else float("nan")

    def unique_records(self, exclude: tuple[str, ...] = ()) -> list[dict]:
        return list({r["key"]: r for k, r in self.records.items()
                     if k[0] not in exclude}.values())
