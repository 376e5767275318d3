"""The plot beside a video: each frame's sun (beam) and sky illuminance over the request.

``day.mp4`` gets ``day-illuminance.png`` (:func:`plot_path`): horizontal illuminance in lux
of the sun's beam, of the sky (diffuse) and their sum, and the direct normal illuminance,
against the frames' local time (:func:`povsky.compose.units.frame_illuminances`, gensky's
sun and the bake's CIE sky times the cloudiness b).  A request over several days has dates on
its time axis; the lines break across the nights (no line is drawn through a gap of more than
three steps).  Drawn with matplotlib's object API on an Agg canvas (as ``povsky report``'s
figures) and written atomically.
"""

from __future__ import annotations

import datetime as dt
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from povsky.atomic import atomic_write

__all__ = ["TITLE_WIDTH", "illuminance_figure", "illuminance_plot", "plot_path"]


def plot_path(video: str | os.PathLike) -> Path:
    """``out/day.mp4`` -> ``out/day-illuminance.png``."""
    v = Path(video)
    return v.with_name(f"{v.stem}-illuminance.png")


def _with_gaps(times: Sequence[dt.datetime], values: dict[str, np.ndarray], step_minutes: float
               ) -> tuple[list, dict[str, np.ndarray]]:
    """Times and values with a None/NaN inserted where consecutive frames are more than three
    steps apart (so a line does not cross the night)."""
    utc = np.array([t.astimezone(dt.UTC).timestamp() for t in times])
    gap = np.nonzero(np.diff(utc) > 3.0 * step_minutes * 60.0)[0] + 1
    if gap.size == 0:
        return list(times), values
    t_out = list(times)
    for j in reversed(gap.tolist()):
        t_out.insert(j, t_out[j - 1] + (t_out[j] - t_out[j - 1]) / 2)
    out = {k: np.insert(np.asarray(v, dtype=float), gap, np.nan) for k, v in values.items()}
    return t_out, out


#: A title longer than this many characters is wrapped onto further lines.
TITLE_WIDTH = 100


def illuminance_plot(path: str | os.PathLike, times: Sequence[dt.datetime],
                     lux: dict[str, np.ndarray], *, step_minutes: float, title: str = "",
                     multi_day: bool = False) -> Path:
    """Write the illuminance plot of ``times`` (local, aware) and ``lux``
    (:func:`~povsky.compose.units.frame_illuminances`) to ``path`` (PNG); returns it."""
    fig = illuminance_figure(times, lux, step_minutes=step_minutes, title=title,
                             multi_day=multi_day)
    out = Path(path)
    atomic_write(out, lambda tmp: fig.savefig(tmp, format="png", dpi=110), suffix=".png")
    return out


def illuminance_figure(times: Sequence[dt.datetime], lux: dict[str, np.ndarray], *,
                       step_minutes: float, title: str = "", multi_day: bool = False):
    """The matplotlib Figure of :func:`illuminance_plot` (Agg canvas).  The title is the
    figure's (``suptitle``, centred on the figure and inside it: the legend right of the axes
    shifts them left, and a title centred on the axes was clipped at the figure's left
    edge), wrapped at :data:`TITLE_WIDTH` characters."""
    import textwrap

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.dates import AutoDateLocator, ConciseDateFormatter, DateFormatter
    from matplotlib.figure import Figure

    zone = times[0].tzinfo
    keys = ("global_horizontal", "sun_horizontal", "sky_horizontal", "sun_normal")
    t, v = _with_gaps(times, {k: lux[k] for k in keys}, step_minutes)
    # matplotlib plots aware datetimes in the axis' zone: the frames' own clock
    fig = Figure(figsize=(9.5, 3.6), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    styles = {"global_horizontal": ("global horizontal (sun + sky)", "k", "-"),
              "sun_horizontal": ("sun (beam) horizontal", "tab:orange", "-"),
              "sky_horizontal": ("sky (diffuse) horizontal", "tab:blue", "-"),
              "sun_normal": ("sun direct normal", "tab:orange", ":")}
    many = len(times) > 500
    for k in keys:
        label, colour, line = styles[k]
        ax.plot(t, v[k], line, color=colour, label=label, lw=0.6 if many else 1.4)
    ax.set_ylabel("illuminance (lux)")
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    if multi_day:
        locator = AutoDateLocator(tz=zone)
        ax.xaxis.set_major_locator(locator)
        ax.xaxis.set_major_formatter(ConciseDateFormatter(locator, tz=zone))
        ax.set_xlabel(f"local date and time ({times[0].tzname()})")
    else:
        ax.xaxis.set_major_formatter(DateFormatter("%H:%M", tz=zone))
        ax.set_xlabel(f"local time ({times[0]:%Y-%m-%d}, {times[0].tzname()})")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", frameon=False)
    if title:
        fig.suptitle(textwrap.fill(title, TITLE_WIDTH), fontsize="medium")
    return fig
