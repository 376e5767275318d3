"""The files of ``povsky daylight``: the points CSV, the hourly illuminance (``.ill``, every
hour of the year, DAYSIM's layout), the direct sun alone (``direct.ill``, what ASE counts),
the maps, the JSON summary and the report page, all inside the output folder."""

from __future__ import annotations

import datetime as dt
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from povsky.report.daylightfiles import write_ill, write_points_csv, write_summary_json
from povsky.report.daylightmaps import plan_map
from povsky.report.daylightpage import write_report_page

__all__ = ["MAPS", "write_outputs", "year_hours"]

#: The maps: column, file, unit, title, (vmin, vmax) or None, log scale.
MAPS = (
    ("df_percent", "map-daylight-factor.png", "%", "Daylight factor (CIE overcast sky)",
     (0.0, 10.0), False),
    ("da300", "map-da300.png", "%", "Daylight autonomy DA300 (occupied hours)", (0.0, 100.0),
     False),
    ("udi_useful", "map-udi-useful.png", "%", "Useful daylight illuminance (occupied hours)",
     (0.0, 100.0), False),
    ("ase_hours", "map-ase-hours.png", "h", "Direct sun >= 1000 lux (occupied hours; ASE "
     "counts > 250 h)", (0.0, 1000.0), False),
    ("cda300", "map-cda300.png", "%", "Continuous daylight autonomy cDA300", (0.0, 100.0),
     False),
)
_PERCENT = {"da300", "udi_useful", "cda300"}


def year_hours(year: int = 2025) -> np.ndarray:
    """(8760, 3) month, day, hour (mid-hour, standard time) of every hour of a non-leap
    year."""
    first = dt.date(year, 1, 1)
    out = np.empty((8760, 3))
    for h in range(8760):
        d = first + dt.timedelta(days=h // 24)
        out[h] = (d.month, d.day, h % 24 + 0.5)
    return out


def write_outputs(out: Path, sensors, summary: dict, columns: Mapping[str, np.ndarray],
                  e_year: np.ndarray, d_year: np.ndarray) -> list[Path]:
    """Write every file into ``out``; their paths (also listed in the summary's ``files``)."""
    out = Path(out)
    files = [out / "points.csv", out / "illuminance.ill", out / "direct.ill"]
    write_points_csv(files[0], sensors, dict(columns))
    hours = year_hours()
    write_ill(files[1], hours, e_year)
    write_ill(files[2], hours, d_year)
    figures = {}
    for column, name, unit, title, span, log in MAPS:
        if column not in columns:
            continue
        values = np.asarray(columns[column], dtype=float)
        if column in _PERCENT:
            values = 100.0 * values
        lo, hi = span if span is not None else (None, None)
        hi = max(hi, float(np.nanmax(values))) if hi is not None and values.size else hi
        path = out / name
        plan_map(values, sensors, path, unit=unit, title=title, vmin=lo, vmax=hi, log=log)
        figures[column if column != "df_percent" else "daylight_factor"] = path
        files.append(path)
    files += [out / "daylight.json", out / "report.html", out / "report.md"]
    summary["files"] = [p.name for p in files]
    write_summary_json(files[-3], summary)
    write_report_page(out, summary, figures)
    return files
