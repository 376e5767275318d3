"""What ``povsky report`` measures: its options, their parsing, and the suns it sweeps."""

from __future__ import annotations

import datetime as dt
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from povsky.bake.context import BakeOptions
from povsky.bake.sun import DEFAULT_KEY_SPACING
from povsky.daylight.frames import compass_to_math
from povsky.errors import ParameterError
from povsky.pov.quality import PRESETS, get_quality
from povsky.resources import beside
from povsky.sky.stability import SWEEP_ELEVATIONS

#: a mid sun south-south-west, a high sun in the west-south-west, a morning sun in the east.
DEFAULT_SUNS: tuple[tuple[float, float], ...] = ((135.0, 4.0), (200.0, 35.0), (250.0, 65.0),
                                                 (80.0, 20.0))
#: The metrics of :func:`povsky.metrics.compare` that the report keeps, in column order.
METRICS = ("rel_rms", "psnr_db", "max_abs", "share_over_1pct", "share_over_5pct")
#: Error sources of a composite (JSON key prefixes), in column order.
SOURCES = ("linearity", "sky_fit", "noise", "total", "same_quality")
COMPOSITE_SOURCES = ("linearity", "sky_fit", "total", "same_quality")
#: Azimuth step (deg) and cloudiness values of the negativity sweep over the real basis.
SWEEP_AZIMUTH_STEP = 15.0
SWEEP_BS = (0.0, 0.5, 1.0)
_QUALITY_RANK = {name: i for i, name in enumerate(PRESETS)}

Log = Callable[[str], None]


#: The most frames the report's day takes: one a minute (a day with the sun up is shorter).
MAX_FRAMES = 1440


@dataclass(frozen=True)
class ReportDay:
    """Where and when the report's planned day is (:mod:`povsky.report.day`): by default
    Philadelphia on 21 June 2026, the benchmark's day (``bench/bench_sun_composite.py``)."""

    date: str = "2026-06-21"
    lat: float = 39.95
    lon: float = -75.19
    tz: str | dt.tzinfo = "America/New_York"
    place: str | None = "Philadelphia"


@dataclass(frozen=True)
class ReportOptions:
    """What ``povsky report`` measures.

    ``base`` carries the render settings shared by every bake and direct render (size, sky
    model, fit, lights, frame axes, jobs, library paths, quiet); its ``quality``, ``order``,
    ``overcast`` and ``out`` are set by the report (``overcast`` is always ``"image"``: the
    v0 fit is evaluated from the same images by dropping the overcast column).

    ``sun`` adds the sun as an error source (:mod:`povsky.report.sun`); off, the report is the
    paper's sky-only one.  ``sun_key_spacing``: degrees of sun path between the key suns of
    the sun's bounced light, as a bake spaces them (:mod:`povsky.bake.sun`), for the error
    sources with the sun at the report's suns.

    With the sun the report also measures the **planned day** (:mod:`povsky.report.day`):
    ``frames`` frames of ``day`` planned, baked and composed as ``animate`` does (``planner``),
    ``check_frames`` of them compared with direct renders.
    """

    orders: tuple[int, ...] = (1, 2, 3, 4)
    qualities: tuple[str, ...] = ("draft", "medium", "final")
    suns: tuple[tuple[float, float], ...] = DEFAULT_SUNS
    partly_cloudy: float = 0.5
    frames: int = 48
    out: Path | None = None
    base: BakeOptions = field(default_factory=BakeOptions)
    sun: bool = True
    sun_key_spacing: float = DEFAULT_KEY_SPACING
    day: ReportDay = field(default_factory=ReportDay)
    check_frames: int = 12
    #: plans a day as ``animate`` does: ``planner(scene, bake_options, timeline) -> Plan``
    #: (``povsky.api`` passes its own; None: :func:`povsky.report.day.default_planner`)
    planner: Callable | None = None
    #: ``animate``'s default (order, quality): marked in the table and the figure
    default_variant: tuple[int, str] = (2, "draft")

    def __post_init__(self) -> None:
        if not self.orders:
            raise ParameterError("orders", "give at least one order")
        if not self.qualities:
            raise ParameterError("qualities", "give at least one quality preset")
        if not self.suns:
            raise ParameterError("suns", "give at least one sun")
        for q in self.qualities:
            get_quality(q)  # a clear error for an unknown preset
        if not 0.0 < self.partly_cloudy < 1.0:
            raise ParameterError("partly_cloudy", f"b must be strictly between 0 and 1, got "
                              f"{self.partly_cloudy}")
        if not 1 <= self.frames <= MAX_FRAMES:
            raise ParameterError("frames", f"expected a whole number from 1 to {MAX_FRAMES} "
                                 f"(one frame a minute of the report's day: each frame with "
                                 f"the sun up gets its own direct-sun render and image); got "
                                 f"{self.frames}")
        if self.check_frames < 1:
            raise ParameterError("check_frames", "expected a whole number >= 1")
        if not (math.isfinite(self.sun_key_spacing) and 0.0 < self.sun_key_spacing <= 180.0):
            raise ParameterError("sun_key_spacing", f"expected degrees in (0, 180], got "
                              f"{self.sun_key_spacing}")

    @property
    def best_quality(self) -> str:
        """The best preset of the run (``final`` > ``medium`` > ``draft``)."""
        return max(self.qualities, key=lambda q: _QUALITY_RANK.get(q, -1))

    @property
    def skies(self) -> tuple[tuple[str, float], ...]:
        """``(name, b)`` of the three skies compared: clear, partly cloudy, overcast."""
        return (("clear", 1.0), ("partly", float(self.partly_cloudy)), ("overcast", 0.0))


def default_report_dir(scene: Path) -> Path:
    """``SCENE.report/`` beside the scene (in the current folder for a bundled scene of an
    installed povsky)."""
    return beside(scene, ".report")


def parse_orders(text: str) -> tuple[int, ...]:
    """``"1,2,3,4"`` -> (1, 2, 3, 4); orders 1..6, no duplicates."""
    try:
        orders = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise ParameterError("orders", f"expected whole numbers such as 1,2,3,4; got {text!r}"
                          ) from None
    if not orders or any(not 1 <= o <= 6 for o in orders) or len(set(orders)) != len(orders):
        raise ParameterError("orders", f"expected distinct orders from 1 to 6; got {text!r}")
    return orders


def parse_qualities(text: str) -> tuple[str, ...]:
    """``"draft,medium"`` -> ("draft", "medium"), each a known preset, no duplicates."""
    names = tuple(v.strip() for v in text.split(",") if v.strip())
    bad = [n for n in names if n not in PRESETS]
    if not names or bad or len(set(names)) != len(names):
        raise ParameterError("qualities", f"expected distinct presets from {', '.join(PRESETS)}; "
                          f"got {text!r}")
    return names


def parse_suns(text: str) -> tuple[tuple[float, float], ...]:
    """``"135,4;200,35"`` -> ((135, 4), (200, 35)): azimuth east of north, elevation 0..90."""
    suns = []
    for item in (v.strip() for v in text.split(";")):
        if not item:
            continue
        try:
            az, el = (float(v) for v in item.split(","))
        except ValueError:
            raise ParameterError("suns", f"expected AZ,EL;AZ,EL... in degrees, e.g. "
                              f"135,4;250,65; got {item!r}") from None
        if not (math.isfinite(az) and math.isfinite(el)):
            raise ParameterError("suns", f"{item!r} is not two finite numbers AZ,EL in degrees")
        if not 0.0 <= el <= 90.0:
            raise ParameterError("suns", f"elevation {el} is outside [0, 90] (a sun below the "
                              f"horizon has a black sky to compare)")
        suns.append((az % 360.0, el))
    if not suns:
        raise ParameterError("suns", f"no sun in {text!r}")
    return tuple(suns)


def day_suns(frames: int) -> np.ndarray:
    """A synthetic day of ``frames`` suns (math frame): azimuth 60 -> 300 deg, elevation
    ``2 + 63 sin(pi t)`` deg; used to time the compositor."""
    t = (np.arange(frames) + 0.5) / frames
    return compass_to_math(60.0 + 240.0 * t, 2.0 + 63.0 * np.sin(np.pi * t))


def negativity_sweep(elevations: Sequence[float] = SWEEP_ELEVATIONS,
                     azimuth_step: float = SWEEP_AZIMUTH_STEP,
                     bs: Sequence[float] = SWEEP_BS) -> tuple[np.ndarray, np.ndarray, list]:
    """Suns (F, 3), b (F,) and ``(elevation, azimuth, b)`` per frame of the negativity sweep:
    every elevation x every azimuth step x every b (b outermost)."""
    azimuths = np.arange(0.0, 360.0, float(azimuth_step))
    labels = [(float(el), float(az), float(b)) for b in bs for el in elevations
              for az in azimuths]
    el = np.array([x[0] for x in labels])
    az = np.array([x[1] for x in labels])
    return compass_to_math(az, el), np.array([x[2] for x in labels]), labels
