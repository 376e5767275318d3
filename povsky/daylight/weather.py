"""Weather files: EnergyPlus EPW and TMY3/TMY2, read with pvlib's iotools.

:func:`read_weather` returns a :class:`Weather`: the site (latitude, longitude, the file's
UTC offset as a fixed-offset zone, elevation, name) and its hourly records (DNI, DHI, GHI in
W/m^2, dry-bulb and dew-point temperature in deg C where the file has them, and the file line
of each record).  :meth:`Weather.at` interpolates them at any instants.

Hour labelling (docs/weather.md)
--------------------------------
All three formats are hourly, in local **standard** time all year (no daylight saving time),
and label each record with the hour that *ends* it: EPW hour ``h`` (1..24), TMY3 ``HH:MM``
= ``h:00`` (01:00..24:00) and TMY2 hour ``h`` (1..24) hold the mean irradiance over the
hour (h-1, h].  pvlib does not keep one convention: ``read_epw`` and ``read_tmy2`` index a
record by the hour's *start* (``h-1``), ``read_tmy3`` by its end (``h``; 24:00 as the next
day's 00:00, and a 29 February moved to 1 March), and ``read_tmy2`` stamps every record with
the first record's year.  povsky therefore ignores pvlib's index and takes month, day and
hour from the columns pvlib reads from the file as they are (tests check them against the
raw text).

A record is placed in a *typical year*: hours since 1 January 00:00 of its month and day
(the years of a TMY file differ from month to month and are ignored), ``t_end = 24 * day0 +
h`` with ``day0`` the day of the year counted from 0 (a file with a 29 February counts in a
leap year).

Interpolation
-------------
Each record is the mean of its hour, taken as the value at the hour's *centre*, ``t_end -
0:30``; a frame at time ``t`` (in the file's standard time, its position in the typical
year by month, day and clock) interpolates linearly between the two centres around it.  So
a frame at 12:30 LST gets exactly the record labelled 13:00, one at 13:00 the mean of the
records labelled 13:00 and 14:00.  A frame given in civil time with DST (``--tz
America/New_York``) is converted to the file's standard time first (13:30 EDT = 12:30 EST).
A file of a whole year (8760 or 8784 records) wraps around from 31 December to 1 January;
in a shorter file a frame within its first or last record's own hour holds that record's
value, and a frame outside the records is an error.  A 29 February frame in a file without
one uses 28 February's records.

Missing and invalid records (9999 or more, TMY3's -9900, negative irradiance, NaN, an
unparsable line) are a :class:`PovskyError` naming the file, the line and what to do -- when
a frame needs the record (a year's file with one broken record still serves the other days);
a line that cannot be parsed at all is refused when the file is read.  A missing dew point
(EPW 99.9, TMY 9999/-9900) is no error: the Perez efficacies then use W = 2 cm (said in a
note).

Inputs refused or decoded (docs/weather.md, "Files povsky refuses or warns about"): a pipe or
device is refused before it is opened (:func:`povsky.atomic.read_limited`); a header without
records, or a latitude, longitude, time zone or elevation field that is no number in range,
is a PovskyError naming the file, line 1 and the field, before pvlib reads it; a UTF-8, UTF-16
or UTF-32 byte-order mark decodes the file.  Each record keeps its year (``Weather.year``)
for :func:`povsky.daylight.weathercheck.year_note`.
"""

from __future__ import annotations

import codecs
import csv
import datetime as dt
import io
import math
import os
import tempfile
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from povsky.atomic import read_limited
from povsky.errors import PovskyError

__all__ = [
    "EPW_FIELDS",
    "Weather",
    "WeatherSample",
    "WeatherSite",
    "read_weather",
    "sniff_format",
]

#: A weather file is at most this big (an EPW year is ~1.6 MB, TMY3 ~1.7 MB).
WEATHER_MAX_BYTES = 64 << 20
#: An EPW record's fields (EnergyPlus Auxiliary Programs, "Weather Converter"), 35.
EPW_FIELDS = 35
#: EPW's header: 8 lines (LOCATION ... DATA PERIODS).
EPW_HEADER_LINES = 8
#: What the formats are called in messages.
FORMATS = {"epw": "EnergyPlus EPW", "tmy3": "TMY3", "tmy2": "TMY2"}
#: Irradiance above this is no measurement (the solar constant is ~1361 W/m^2).
MAX_IRRADIANCE = 1500.0
#: Missing-value codes: >= 9999 in every format, -9900 in TMY3.
_MISSING_AT_LEAST = 9999.0
_TMY3_MISSING = -9900.0


@dataclass(frozen=True)
class WeatherSite:
    """The file's site: degrees north/east, metres, the UTC offset (hours) of its standard
    time and that offset as a fixed zone (``tz``)."""

    name: str
    latitude: float
    longitude: float
    utc_offset: float
    elevation: float

    @property
    def tz(self) -> dt.timezone:
        return dt.timezone(dt.timedelta(hours=self.utc_offset))


@dataclass(frozen=True)
class WeatherSample:
    """Values interpolated at some instants (arrays of length F); ``lines`` the file lines
    of the records each instant used (one or two), ``weights`` their interpolation weights."""

    dni: np.ndarray
    dhi: np.ndarray
    ghi: np.ndarray
    dew_point: np.ndarray  # NaN where the file has none
    temperature: np.ndarray
    lines: list[tuple[int, ...]]
    weights: list[tuple[float, ...]]
    standard_times: list[dt.datetime]
    records: list[tuple[int, ...]] = field(default_factory=list)  # record indices (0-based)


@dataclass
class Weather:
    """A weather file's site and hourly records (arrays of length N, in file order)."""

    path: Path
    format: str
    site: WeatherSite
    month: np.ndarray
    day: np.ndarray
    hour: np.ndarray  # the label: the hour that ends the record, 1..24
    dni: np.ndarray
    dhi: np.ndarray
    ghi: np.ndarray
    dew_point: np.ndarray
    temperature: np.ndarray
    line: np.ndarray  # the file line of each record (1-based)
    notes: list[str] = field(default_factory=list)
    year: np.ndarray | None = None  # each record's year as the file gives it

    def __len__(self) -> int:
        return len(self.line)

    @property
    def leap(self) -> bool:
        return bool(np.any((self.month == 2) & (self.day == 29)))

    @property
    def whole_year(self) -> bool:
        return len(self) == (8784 if self.leap else 8760)

    @property
    def period_hours(self) -> int:
        return 8784 if self.leap else 8760

    @property
    def end_hours(self) -> np.ndarray:
        """Each record's end, hours since 1 January 00:00 of the typical year."""
        return _day0(self.month, self.day, self.leap) * 24 + self.hour

    def describe(self) -> str:
        s = self.site
        return (f"{FORMATS[self.format]} file {self.path} ({s.name}, {s.latitude:.2f}, "
                f"{s.longitude:.2f}, UTC{s.utc_offset:+g} standard time, {len(self)} records)")

    def position(self, when: dt.datetime) -> tuple[float, dt.datetime]:
        """An aware instant's position in the typical year (hours) and its standard time."""
        if when.tzinfo is None:
            raise PovskyError("weather: frame times must be aware datetimes")
        std = when.astimezone(self.site.tz)
        month, day = std.month, std.day
        if month == 2 and day == 29 and not self.leap:
            day = 28
        clock = std.hour + std.minute / 60.0 + (std.second + std.microsecond / 1e6) / 3600.0
        return float(_day0(month, day, self.leap) * 24 + clock), std

    def at(self, times: Sequence[dt.datetime]) -> WeatherSample:
        """The records interpolated at ``times`` (aware) by the module's rule; a frame that
        needs a missing or invalid record, or lies outside the file, is a PovskyError."""
        centres = self.end_hours - 0.5
        period = self.period_hours
        n = len(self)
        out_i: list[tuple[int, ...]] = []
        out_w: list[tuple[float, ...]] = []
        stds = []
        for when in times:
            p, std = self.position(when)
            stds.append(std)
            idx, wts = self._bracket(p, centres, period, n, std)
            out_i.append(idx)
            out_w.append(wts)
        for idx in {i for group in out_i for i in group}:
            self._check_record(idx)
        def mix(values: np.ndarray) -> np.ndarray:
            return np.array([sum(w * values[i] for i, w in zip(g, ws, strict=True))
                             for g, ws in zip(out_i, out_w, strict=True)], dtype=float)
        return WeatherSample(
            dni=mix(self.dni), dhi=mix(self.dhi), ghi=mix(self.ghi),
            dew_point=mix(self.dew_point), temperature=mix(self.temperature),
            lines=[tuple(int(self.line[i]) for i in g) for g in out_i],
            weights=out_w, standard_times=stds, records=out_i)

    def _bracket(self, p: float, centres: np.ndarray, period: int, n: int,
                 std: dt.datetime) -> tuple[tuple[int, ...], tuple[float, ...]]:
        if n == 0:  # read_weather refuses such a file; a Weather built by hand may have none
            raise PovskyError(f"weather: {self.path} has no hourly records; give a weather "
                              "file with its hourly records")
        k = int(np.searchsorted(centres, p, side="right")) - 1  # centres[k] <= p
        if 0 <= k < n - 1:
            lo, hi = k, k + 1
            span = centres[hi] - centres[lo]
        elif self.whole_year:
            lo, hi = n - 1, 0
            span = centres[0] + period - centres[n - 1]
            if k < 0:
                p += period
        else:
            first_start, last_end = centres[0] - 0.5, centres[-1] + 0.5
            if first_start - 1e-9 <= p <= centres[0]:
                return (0,), (1.0,)
            if centres[-1] <= p <= last_end + 1e-9:
                return (n - 1,), (1.0,)
            raise PovskyError(
                f"weather: {self.path} has no record for {std:%Y-%m-%d %H:%M} standard time "
                f"(UTC{self.site.utc_offset:+g}): its records run from "
                f"{self._label(0)} to {self._label(n - 1)}; choose dates and times it covers, "
                "or give a weather file of the whole year")
        if abs(span - 1.0) > 1e-9:
            raise PovskyError(
                f"weather: {self.path}:{self.line[hi]}: the record {self._label(hi)} does not "
                f"follow {self._label(lo)} (line {self.line[lo]}) by one hour; a frame at "
                f"{std:%Y-%m-%d %H:%M} standard time falls in the gap; give a file with "
                "hourly records without gaps")
        t = (p - centres[lo]) % period if hi == 0 else p - centres[lo]
        w = float(t / span)
        if w <= 0.0:
            return (lo,), (1.0,)
        if w >= 1.0:
            return (hi,), (1.0,)
        return (lo, hi), (1.0 - w, w)

    def _label(self, i: int) -> str:
        return f"{int(self.month[i]):02d}-{int(self.day[i]):02d} {int(self.hour[i]):02d}:00"

    def _check_record(self, i: int) -> None:
        where = f"weather: {self.path}:{int(self.line[i])}"
        for name, values in (("DNI", self.dni), ("DHI", self.dhi), ("GHI", self.ghi)):
            v = float(values[i])
            what = None
            if not math.isfinite(v):
                what = "is not a number"
            elif v >= _MISSING_AT_LEAST or (self.format == "tmy3" and v == _TMY3_MISSING):
                what = f"is {v:g}, the missing-value code"
            elif v < 0:
                what = f"is {v:g}, negative"
            elif v > MAX_IRRADIANCE:
                what = f"is {v:g} W/m^2, more than the sun gives ({MAX_IRRADIANCE:g})"
            if what:
                raise PovskyError(
                    f"{where}: the record {self._label(i)} has no valid {name}: it {what}; "
                    "fill it in (e.g. from its neighbours or another source) or choose "
                    "times that do not need it")


def _day0(month, day, leap: bool) -> np.ndarray:
    """Day of the year counted from 0 for month/day arrays (leap or common calendar)."""
    cum = np.cumsum([0, 31, 29 if leap else 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31])
    m = np.asarray(month, dtype=int)
    return cum[m - 1] + np.asarray(day, dtype=int) - 1


def sniff_format(text: str) -> str | None:
    """``"epw"``, ``"tmy3"``, ``"tmy2"`` or ``None`` from a file's first lines."""
    lines = text.splitlines()
    if not lines:
        return None
    first = lines[0].lstrip("\ufeff")
    if first.upper().startswith("LOCATION,"):
        return "epw"
    if len(lines) > 1 and lines[1].startswith("Date (MM/DD/YYYY)") and first.count(",") >= 6:
        return "tmy3"
    head = first.split()
    if (len(head) >= 9 and head[0].isdigit() and len(lines) > 1
            and lines[1][1:9].strip().isdigit() and len(lines[1]) >= 60):
        return "tmy2"
    return None


def _bad(path: Path, line: int | None, detail: str) -> PovskyError:
    where = f"{path}:{line}" if line is not None else f"{path}"
    return PovskyError(f"weather: {where}: {detail}")


def _record_lines(lines: list[str], header: int) -> list[int]:
    """1-based line numbers of the non-blank lines after ``header`` lines."""
    return [i + 1 for i in range(header, len(lines)) if lines[i].strip()]


def _number(path: Path, lineno: int, text: str, what: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise _bad(path, lineno, f"{what} {text.strip()!r} is not a number; fix the line "
                   "or give an unaltered weather file") from None


def _header_number(path: Path, text: str, field_name: str, expected: str,
                   low: float, high: float) -> float:
    """A header field as a number in [low, high], else a PovskyError naming line 1 and it."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and low <= value <= high):
        raise _bad(path, 1, f"the header's {field_name} is {text.strip()!r}; expected "
                   f"{expected}; fix line 1 or give an unaltered weather file")
    return value


#: Header fields checked before pvlib reads them: what is expected, range.
_SITE_FIELDS = {
    "latitude": ("degrees north, -90 to 90", -90.0, 90.0),
    "longitude": ("degrees east, -180 to 180", -180.0, 180.0),
    "time zone": ("the site's standard time as hours from UTC, -12 to +14 (e.g. -5.0 for "
                  "New York, 9.0 for Tokyo)", -12.0, 14.0),
    "elevation": ("metres above sea level, -500 to 9000", -500.0, 9000.0),
}


def _check_site_fields(path: Path, cells: list[str], first: int, names: tuple[str, ...],
                       what: str) -> None:
    """The site fields ``names`` at ``cells[first:]`` of the header line ``what`` describes
    ("field 9" in messages, counting from 1)."""
    if len(cells) < first + len(names):
        raise _bad(path, 1, f"the header line ({what}) has {len(cells)} comma-separated "
                   f"fields, not {first + len(names)}; give an unaltered weather file")
    for k, name in enumerate(names):
        expected, low, high = _SITE_FIELDS[name]
        _header_number(path, cells[first + k], f"{name} (field {first + k + 1})", expected,
                       low, high)


def _prescan_epw(path: Path, lines: list[str]) -> list[int]:
    rec = _record_lines(lines, EPW_HEADER_LINES)
    if len(lines) <= EPW_HEADER_LINES or not rec:
        raise _bad(path, None, f"has no hourly records: an EPW file has {EPW_HEADER_LINES} "
                   "header lines (LOCATION ... DATA PERIODS) and then one record per hour; "
                   "give the whole file")
    _check_site_fields(path, lines[0].split(","), 6,
                       ("latitude", "longitude", "time zone", "elevation"),
                       "LOCATION,city,state,country,source,WMO,latitude,longitude,time zone,"
                       "elevation")
    for n in rec:
        cells = lines[n - 1].split(",")
        if len(cells) != EPW_FIELDS:
            raise _bad(path, n, f"an EPW record has {EPW_FIELDS} comma-separated fields, this "
                       f"line has {len(cells)}; fix the line or give an unaltered EPW file")
        for col, what in ((1, "month"), (2, "day"), (3, "hour")):
            v = _number(path, n, cells[col], what)
            if not v.is_integer():
                raise _bad(path, n, f"{what} {cells[col]!r} is not a whole number")
        for col, what in ((6, "dry-bulb temperature"), (7, "dew point"), (13, "GHI"),
                          (14, "DNI"), (15, "DHI")):
            _number(path, n, cells[col], what)
    return rec


def _prescan_tmy3(path: Path, lines: list[str]) -> list[int]:
    rec = _record_lines(lines, 2)
    if not rec:
        raise _bad(path, None, "has no hourly records: a TMY3 file has 2 header lines and "
                   "then one record per hour; give the whole file")
    _check_site_fields(path, next(csv.reader([lines[0]])), 3,
                       ("time zone", "latitude", "longitude", "elevation"),
                       "USAF,name,state,time zone,latitude,longitude,elevation")
    width = lines[1].count(",") + 1
    for n in rec:
        cells = lines[n - 1].split(",")
        if len(cells) != width:
            raise _bad(path, n, f"a TMY3 record has {width} comma-separated fields (as the "
                       f"header line 2), this line has {len(cells)}; fix the line or give an "
                       "unaltered TMY3 file")
        try:
            dt.datetime.strptime(cells[0], "%m/%d/%Y")
            hh, mm = cells[1].split(":")
            ok = 1 <= int(hh) <= 24 and int(mm) == 0
        except ValueError:
            ok = False
        if not ok:
            raise _bad(path, n, f"date and time {cells[0]!r} {cells[1]!r} are not MM/DD/YYYY "
                       "and an hour HH:00 from 01:00 to 24:00")
        for col, what in ((4, "GHI"), (7, "DNI"), (10, "DHI"), (31, "dry-bulb temperature"),
                          (34, "dew point")):
            _number(path, n, cells[col], what)
    return rec


#: TMY2 fields used: (start, end) in the line (0-based slices) -> name.
_TMY2_FIELDS = {"year": (1, 3), "month": (3, 5), "day": (5, 7), "hour": (7, 9),
                "GHI": (17, 21), "DNI": (23, 27), "DHI": (29, 33),
                "dry-bulb temperature": (67, 71), "dew point": (73, 77)}


def _prescan_tmy2(path: Path, lines: list[str]) -> list[int]:
    rec = _record_lines(lines, 1)
    if not rec:
        raise _bad(path, None, "has no hourly records: a TMY2 file has 1 header line and "
                   "then one record per hour; give the whole file")
    _header_number(path, lines[0][33:36], "time zone (columns 34-36)",
                   *_SITE_FIELDS["time zone"])
    width = len(lines[rec[0] - 1].rstrip("\r\n"))
    for n in rec:
        line = lines[n - 1].rstrip("\r\n")
        if len(line) != width:
            raise _bad(path, n, f"a TMY2 record is a fixed-width line of {width} characters "
                       f"(as the first record), this one has {len(line)}; fix the line or "
                       "give an unaltered TMY2 file")
        for what, (a, b) in _TMY2_FIELDS.items():
            _number(path, n, line[a:b], what)
    return rec


def _as_float(values) -> np.ndarray:
    return np.asarray(values, dtype=float)


def _missing_to_nan(values: np.ndarray, codes: tuple[float, ...], at_least: float) -> np.ndarray:
    out = values.copy()
    bad = ~np.isfinite(out) | (out >= at_least)
    for code in codes:
        bad |= out == code
    out[bad] = np.nan
    return out


def _parse(fmt: str, path: Path, text: str, as_is: bool):
    """pvlib's reader for ``fmt`` -> (data frame, metadata).  pvlib reads a TMY2 file only
    by name: one that was not ``as_is`` (decoded from UTF-16) is read from a plain copy."""
    import pvlib.iotools as iot

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if fmt == "epw":
            return iot.read_epw(io.StringIO(text))
        if fmt == "tmy3":
            return iot.read_tmy3(io.StringIO(text), map_variables=True)
        if as_is:
            return iot.read_tmy2(str(path))
        with tempfile.TemporaryDirectory(prefix="povsky-tmy2-") as folder:
            copy = Path(folder) / path.name
            copy.write_text(text, encoding="latin-1", errors="replace")
            return iot.read_tmy2(str(copy))


#: Byte-order marks and their codecs (a UTF-32 mark starts like a UTF-16 one: first).
_BOMS = ((codecs.BOM_UTF32_LE, "utf-32"), (codecs.BOM_UTF32_BE, "utf-32"),
         (codecs.BOM_UTF8, "utf-8-sig"), (codecs.BOM_UTF16_LE, "utf-16"),
         (codecs.BOM_UTF16_BE, "utf-16"))


def decode_weather(path: Path, raw: bytes) -> tuple[str, bool]:
    """A weather file's text, decoded by its byte-order mark (UTF-8, UTF-16 or UTF-32, as a
    spreadsheet may save it), else as UTF-8, else Latin-1 (accented place names); and
    whether the bytes are the text as is (no UTF-16/32 decoding)."""
    for bom, codec in _BOMS:
        if raw.startswith(bom):
            try:
                return raw.decode(codec), codec == "utf-8-sig"
            except UnicodeDecodeError as exc:
                if codec == "utf-8-sig":  # a UTF-8 mark on Latin-1 text
                    return raw[len(bom):].decode("latin-1"), True
                raise _bad(path, None, f"starts with a {codec.upper()} byte-order mark but "
                           f"byte {exc.start} is no {codec.upper()} text; save it again as "
                           "UTF-8 (or give an unaltered weather file)") from None
    try:
        return raw.decode("utf-8"), True
    except UnicodeDecodeError:
        return raw.decode("latin-1"), True


def read_weather(path: str | os.PathLike) -> Weather:
    """Read an EPW, TMY3 or TMY2 file (the format from its first lines).

    :class:`PovskyError` (naming the file, and the line where there is one) for a file that
    cannot be read, is none of the three formats, or has a line that cannot be parsed.
    """
    p = Path(path)
    raw = read_limited(p, "weather", WEATHER_MAX_BYTES)
    text, as_is = decode_weather(p, raw)
    text = text.replace("\r\n", "\n")
    fmt = sniff_format(text)
    if fmt is None:
        raise _bad(p, None, "not a weather file: expected an EnergyPlus EPW file (first "
                   "line LOCATION,...), a TMY3 file (.csv, second line 'Date (MM/DD/YYYY),"
                   "...') or a TMY2 file (.tm2)")
    lines = text.split("\n")
    rec = {"epw": _prescan_epw, "tmy3": _prescan_tmy3, "tmy2": _prescan_tmy2}[fmt](p, lines)
    try:
        data, meta = _parse(fmt, p, text, as_is)
    except Exception as exc:  # pvlib/pandas on a malformed file: say which file
        raise _bad(p, None, f"pvlib could not read this {FORMATS[fmt]} file ({exc}); give an "
                   "unaltered weather file") from None
    if len(data) != len(rec):
        raise _bad(p, None, f"pvlib read {len(data)} records but the file has {len(rec)} "
                   "record lines; give an unaltered weather file")
    try:
        site = WeatherSite(
            name=str(meta.get("city") or meta.get("Name") or meta.get("City") or p.stem
                     ).strip().strip('"'),
            latitude=float(meta["latitude"]), longitude=float(meta["longitude"]),
            utc_offset=float(meta["TZ"]), elevation=float(meta["altitude"]))
    except (KeyError, TypeError, ValueError):
        raise _bad(p, 1, "the header has no valid latitude, longitude, time zone and "
                   "elevation") from None
    if not (-90 <= site.latitude <= 90 and -180 <= site.longitude <= 180
            and -12 <= site.utc_offset <= 14 and math.isfinite(site.elevation)):
        raise _bad(p, 1, f"the site {site.latitude}, {site.longitude}, UTC"
                   f"{site.utc_offset:+g} is not a place on Earth; fix the header")
    if fmt == "epw":
        month, day, hour = (_as_float(data[c]) for c in ("month", "day", "hour"))
        dni, dhi, ghi = (_as_float(data[c]) for c in ("dni", "dhi", "ghi"))
        year = _as_float(data["year"])
        temp = _missing_to_nan(_as_float(data["temp_air"]), (), 99.9)
        dew = _missing_to_nan(_as_float(data["temp_dew"]), (), 99.9)
    elif fmt == "tmy3":
        dates = [str(s) for s in data["Date (MM/DD/YYYY)"]]
        month = _as_float([int(s[:2]) for s in dates])
        day = _as_float([int(s[3:5]) for s in dates])
        year = _as_float([int(s[6:10]) for s in dates])
        hour = _as_float([int(str(s).split(":")[0]) for s in data["Time (HH:MM)"]])
        dni, dhi, ghi = (_as_float(data[c]) for c in ("dni", "dhi", "ghi"))
        temp = _missing_to_nan(_as_float(data["temp_air"]), (_TMY3_MISSING,), _MISSING_AT_LEAST)
        dew = _missing_to_nan(_as_float(data["temp_dew"]), (_TMY3_MISSING,), _MISSING_AT_LEAST)
    else:
        month, day, hour = (_as_float(data[c]) for c in ("month", "day", "hour"))
        dni, dhi, ghi = (_as_float(data[c]) for c in ("DNI", "DHI", "GHI"))
        yy = _as_float(data["year"]) % 100  # two digits (TMY2: 1961-1990)
        year = np.where(yy >= 50, 1900 + yy, 2000 + yy)
        # TMY2 temperatures are tenths of a degree C
        temp = _missing_to_nan(_as_float(data["DryBulb"]), (), _MISSING_AT_LEAST) / 10.0
        dew = _missing_to_nan(_as_float(data["DewPoint"]), (), _MISSING_AT_LEAST) / 10.0
    lines_arr = np.asarray(rec, dtype=int)
    weather = Weather(path=p, format=fmt, site=site, month=month.astype(int),
                      day=day.astype(int), hour=hour.astype(int), dni=dni, dhi=dhi, ghi=ghi,
                      dew_point=dew, temperature=temp, line=lines_arr,
                      year=year.astype(int))
    _check_calendar(weather)
    return weather


def _check_calendar(w: Weather) -> None:
    """Months, days and hours valid, and the records in order, one hour apart."""
    for i in range(len(w)):
        m, d, h = int(w.month[i]), int(w.day[i]), int(w.hour[i])
        try:
            dt.date(2000, m, d)
            ok = 1 <= h <= 24
        except ValueError:
            ok = False
        if not ok:
            raise _bad(w.path, int(w.line[i]), f"month {m}, day {d}, hour {h} is no hour of "
                       "the year (hours are 1..24, the hour ending at h:00)")
    ends = w.end_hours
    steps = np.diff(ends)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise _bad(w.path, int(w.line[i]), f"the record {w._label(i)} does not come after "
                   f"{w._label(i - 1)} (line {int(w.line[i - 1])}); the records must be in "
                   "time order, one per hour (sub-hourly files are not supported)")
    if np.any(~np.isfinite(w.dew_point)):
        w.notes.append(f"{w.path}: some records have no dew point; the Perez luminous "
                       "efficacies use 2 cm of precipitable water there")
