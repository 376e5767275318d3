"""Small EPW files for the weather tests (an EPW has 8 header lines, then 35-column
records; EnergyPlus Auxiliary Programs, Weather Converter)."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

EST = dt.timezone(dt.timedelta(hours=-5))

EPW_HEADER = [
    "LOCATION,Testville,ST,USA,TMY3,999999,40.00,-75.00,-5.0,100.0",
    "DESIGN CONDITIONS,0",
    "TYPICAL/EXTREME PERIODS,0",
    "GROUND TEMPERATURES,0",
    "HOLIDAYS/DAYLIGHT SAVINGS,No,0,0,0",
    "COMMENTS 1,written by povsky's tests",
    "COMMENTS 2,",
    "DATA PERIODS,1,1,Data,Sunday, 6/21,6/22",
]


def epw_record(month: int, day: int, hour: int, dni: float, dhi: float, ghi: float | None = None,
               temp: float = 20.0, dew: float = 10.0, year: int = 1999) -> str:
    """A 35-field EPW record; only the fields povsky reads carry meaning."""
    ghi = dhi + dni * 0.5 if ghi is None else ghi
    fields = [year, month, day, hour, 60, "?9?9?9?9E0?9?9?9?9?9?9?9?9?9?9?9?9?9?9?9*9*9?9?9?9",
              temp, dew, 50, 101325, 0, 1415, 300, ghi, dni, dhi, 0, 0, 0, 0, 180, 2.0, 5, 5,
              16.0, 77777, 9, 999999999, 10, 0.1, 0, 88, 0.2, 0, 1.0]
    assert len(fields) == 35
    return ",".join(str(f) for f in fields)


def write_epw(path: Path, records: list[str]) -> Path:
    path.write_text("\n".join(EPW_HEADER + records) + "\n")
    return path
