"""Sensor points: where povsky measures illuminance.

A :class:`SensorSet` is points and unit normals in POV-Ray scene coordinates, either read
from a Radiance-style ``.pts`` file (:func:`read_points`: one sensor ``x y z nx ny nz`` a
line) or laid out as a regular grid of cell centres on a horizontal work plane
(:func:`plane_grid`, its geometry kept as a :class:`PlaneGrid` for plan-view maps).  Every
bad input is a one-line :class:`~povsky.errors.PovskyError` naming the file and line (or the
parameter) and what to do.
"""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from povsky.errors import ParameterError, PovskyError

__all__ = ["MAX_SENSORS", "PlaneGrid", "SensorSet", "parse_rect", "plane_grid",
           "points_text", "read_points"]

#: The most sensors povsky takes.  The sensors' illuminance is one ``mesh_camera`` render
#: holding N hemisphere rays per sensor (one image row each, docs/sensors.md): 100 000
#: sensors at a few hundred rays are already tens of millions of pixels per layer image,
#: kept for every layer of a bake; more is a mistake (a far too fine grid or a wrong file).
MAX_SENSORS = 100_000

#: The longest line a points file may have (a sensor line is well under 200 characters; a
#: longer one is not a points file, and is not read whole).
MAX_LINE_CHARS = 10_000

#: The scene axes' names, by index.
AXES = ("x", "y", "z")

_FIELDS = ("x", "y", "z", "nx", "ny", "nz")
_SPLIT = re.compile(r"\s*,\s*|\s+")
_FORMAT = "one sensor per line: x y z nx ny nz (scene units; '#' starts a comment)"


@dataclass(frozen=True)
class PlaneGrid:
    """A work plane's geometry: the plane ``dot(p, up) == height`` perpendicular to the scene
    axis ``up``, its cells over ``rect = (a0, b0, a1, b1)`` in the two other scene axes
    ``axes`` (in increasing index order), ``shape = (rows along b, cols along a)``."""

    up: tuple[float, float, float]
    height: float
    axes: tuple[int, int]
    rect: tuple[float, float, float, float]
    spacing: float
    shape: tuple[int, int]

    def to_json(self) -> dict[str, Any]:
        """The plane as plain JSON values (for a manifest)."""
        return {"up": list(self.up), "height": self.height, "axes": list(self.axes),
                "rect": list(self.rect), "spacing": self.spacing, "shape": list(self.shape)}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> PlaneGrid:
        """The plane :meth:`to_json` wrote; :class:`PovskyError` for anything else."""
        try:
            up = tuple(float(v) for v in data["up"])
            axes = tuple(int(v) for v in data["axes"])
            rect = tuple(float(v) for v in data["rect"])
            shape = tuple(int(v) for v in data["shape"])
            plane = cls(up, float(data["height"]), axes, rect,  # type: ignore[arg-type]
                        float(data["spacing"]), shape)  # type: ignore[arg-type]
        except (KeyError, TypeError, ValueError) as exc:
            raise _bad_record(f"its work plane is not one povsky wrote ({exc})") from None
        if len(up) != 3 or len(axes) != 2 or len(rect) != 4 or len(shape) != 2:
            raise _bad_record("its work plane is not one povsky wrote")
        return plane


@dataclass(frozen=True, eq=False)
class SensorSet:
    """Sensors: ``points`` (S, 3) and unit ``normals`` (S, 3), float64 scene coordinates;
    ``source`` says where they came from; a work plane's ``grid = (rows, cols)`` (row-major)
    and ``plane`` geometry.  The arrays are made read-only.  Equal sets have equal points,
    normals, grid and plane (``source`` is only a description)."""

    points: np.ndarray
    normals: np.ndarray
    source: str
    grid: tuple[int, int] | None = None
    plane: PlaneGrid | None = None

    def __post_init__(self) -> None:
        points = _array("points", self.points)
        normals = _array("normals", self.normals)
        if len(points) != len(normals):
            raise ParameterError("normals", f"expected one normal per point ({len(points)}); "
                                 f"got {len(normals)}")
        if len(points) == 0:
            raise ParameterError("points", "expected at least one sensor; got none")
        if len(points) > MAX_SENSORS:
            raise ParameterError("points", f"expected at most {MAX_SENSORS:,} sensors; got "
                                 f"{len(points):,}")
        lengths = np.linalg.norm(normals, axis=1)
        if not np.all(np.abs(lengths - 1.0) < 1e-9):
            raise ParameterError("normals", "expected unit vectors (normalise them first)")
        if self.grid is not None:
            rows, cols = (int(v) for v in self.grid)
            if rows < 1 or cols < 1 or rows * cols != len(points):
                raise ParameterError("grid", f"expected (rows, cols) with rows * cols = "
                                     f"{len(points)} sensors; got {tuple(self.grid)}")
            object.__setattr__(self, "grid", (rows, cols))
        if self.plane is not None and not isinstance(self.plane, PlaneGrid):
            raise ParameterError("plane", f"expected a PlaneGrid or None; got "
                                 f"{type(self.plane).__name__}")
        if self.plane is not None and self.grid != tuple(self.plane.shape):
            raise ParameterError("plane", f"expected the plane's shape to be the grid "
                                 f"{self.grid}; got {tuple(self.plane.shape)}")
        for name, arr in (("points", points), ("normals", normals)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def __len__(self) -> int:
        return len(self.points)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SensorSet):
            return NotImplemented
        return (self.sha256() == other.sha256() and self.grid == other.grid
                and self.plane == other.plane)

    def __hash__(self) -> int:
        return hash((self.sha256(), self.grid, self.plane))

    def sha256(self) -> str:
        """The hex SHA-256 of the points' then the normals' float64 bytes."""
        return hashlib.sha256(self.points.tobytes() + self.normals.tobytes()).hexdigest()

    def to_json(self) -> dict[str, Any]:
        """The set as plain JSON values (for a manifest); :meth:`from_json` reads it back
        exactly (JSON keeps every float64 digit)."""
        return {"source": self.source, "count": len(self), "sha256": self.sha256(),
                "points": self.points.tolist(), "normals": self.normals.tolist(),
                "grid": None if self.grid is None else list(self.grid),
                "plane": None if self.plane is None else self.plane.to_json()}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> SensorSet:
        """The set :meth:`to_json` wrote; :class:`PovskyError` if it is damaged (its
        checksum no longer matches) or not one povsky wrote."""
        if not isinstance(data, Mapping):
            raise _bad_record("expected a JSON object")
        try:
            points = np.array(data["points"], dtype=np.float64)
            normals = np.array(data["normals"], dtype=np.float64)
            source = str(data["source"])
            grid = data.get("grid")
            grid = None if grid is None else (int(grid[0]), int(grid[1]))
            plane = data.get("plane")
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise _bad_record(f"not one povsky wrote ({exc})") from None
        plane = None if plane is None else PlaneGrid.from_json(plane)
        try:
            sensors = cls(points, normals, source, grid, plane)
        except ParameterError as exc:
            raise _bad_record(exc.detail) from None
        if "sha256" in data and data["sha256"] != sensors.sha256():
            raise _bad_record("its points no longer match their checksum (the file was "
                              "edited or damaged)")
        return sensors


def _bad_record(detail: str) -> PovskyError:
    return PovskyError(f"the stored sensor set: {detail}; run the daylight command again "
                       "to write it anew")


def _array(name: str, value: object) -> np.ndarray:
    """``value`` as a new (S, 3) finite float64 array, or a ParameterError naming ``name``."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(name, "expected an (S, 3) array of numbers") from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ParameterError(name, f"expected an (S, 3) array; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, "expected finite numbers; got NaN or infinity")
    return arr


# --------------------------------------------------------------------------------------------
# points files


def read_points(path: str | Path) -> SensorSet:
    """The sensors of a Radiance ``.pts`` file: one ``x y z nx ny nz`` a line (whitespace
    and/or commas between the numbers), ``#`` comments and blank lines skipped; the normals
    normalised.  The file is read in blocks and refused at the first line beyond
    :data:`MAX_SENSORS` sensors, so a huge file costs neither memory nor much time.

    :class:`PovskyError` naming ``FILE:LINE`` and what to do for a missing file, a folder,
    binary content, a line without six numbers, NaN or infinity, a zero normal, no sensors
    at all, or too many.
    """
    p = Path(path)
    if p.is_dir():
        raise PovskyError(f"{p}: is a folder, not a points file; give a file with {_FORMAT}")
    try:
        handle = p.open("rb")
    except FileNotFoundError:
        raise PovskyError(f"{p}: no such points file") from None
    except OSError as exc:
        raise PovskyError(f"{p}: cannot read it ({exc.strerror or exc}); check the "
                          "path and its permissions") from None
    chunks: list[np.ndarray] = []
    batch: list[tuple[int, str]] = []
    count = 0
    with handle:
        for number, fields in _sensor_lines(p, handle):
            if count == MAX_SENSORS:
                _parse_batch(p, batch)  # a bad line before the limit is named first
                raise PovskyError(f"{p}:{number}: more than {MAX_SENSORS:,} sensors, povsky's "
                                  "limit (each sensor is a row of hemisphere rays in one "
                                  "render); use fewer, coarser points")
            count += 1
            batch.append((number, fields))
            if len(batch) == _BATCH:
                chunks.append(_parse_batch(p, batch))
                batch = []
    if batch:
        chunks.append(_parse_batch(p, batch))
    if not chunks:
        raise PovskyError(f"{p}: no sensors (only blank lines or comments); give {_FORMAT}")
    values = np.concatenate(chunks)
    return SensorSet(values[:, :3], _unit_rows(values[:, 3:]), p.name)


def _unit_rows(n: np.ndarray) -> np.ndarray:
    """Each row of ``n`` (none zero) as a unit vector, scaled by its largest component
    first so that no finite normal overflows; a row already of unit length (to a few
    rounding errors) is kept bit for bit, so a written set reads back with its checksum."""
    unit = n / np.max(np.abs(n), axis=1, keepdims=True)
    unit /= np.linalg.norm(unit, axis=1, keepdims=True)
    with np.errstate(over="ignore"):  # a huge normal's length is inf here: not kept
        keep = np.abs(np.linalg.norm(n, axis=1) - 1.0) <= 4 * np.finfo(np.float64).eps
    unit[keep] = n[keep]
    return unit


#: Bytes read at once, and sensor lines parsed at once.
_BLOCK = 1 << 20
_BATCH = 8192
_EMPTY_FIELD = re.compile(r"^\s*,|,\s*,|,\s*$")
#: A line that is neither blank nor a comment: its text from the first non-space character.
_DATA_LINE = re.compile(r"^[^\S\n]*([^#\s][^\n]*)", re.MULTILINE)


def _sensor_lines(p: Path, handle: BinaryIO) -> Iterator[tuple[int, str]]:
    """(line number, text without comment) of each non-blank line, read a block at a time
    and decoded as UTF-8 (a leading byte-order mark dropped); no line is held longer than
    :data:`MAX_LINE_CHARS`."""
    done = 0  # lines before the block
    tail = b""
    first = True
    while True:
        try:
            block = handle.read(_BLOCK)
        except OSError as exc:
            raise PovskyError(f"{p}: cannot read it ({exc.strerror or exc})") from None
        data = tail + block
        if first and data.startswith(b"\xef\xbb\xbf"):
            data = data[3:]
        first = False
        if block:
            cut = data.rfind(b"\n") + 1
            data, tail = data[:cut], data[cut:]
            if len(tail) > MAX_LINE_CHARS:
                line = done + data.count(b"\n") + 1
                raise PovskyError(f"{p}:{line}: line longer than "
                                  f"{MAX_LINE_CHARS:,} characters: not a points file; give "
                                  f"{_FORMAT}")
        text = _decode(p, done, data)
        number, at = done + 1, 0
        for match in _DATA_LINE.finditer(text):  # blank and comment lines skipped in C
            number += text.count("\n", at, match.start())
            at = match.start()
            fields = match.group(1)
            yield number, (fields.split("#", 1)[0] if "#" in fields else fields).strip()
        done += text.count("\n")
        if not block:
            return


def _decode(p: Path, done: int, data: bytes) -> str:
    """``data`` (whole lines after ``done`` lines) as UTF-8 text without NUL characters,
    or the PovskyError naming the first line that is not text."""
    bad = data.find(b"\x00")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        bad = exc.start if bad < 0 else min(bad, exc.start)
        text = ""
    if bad >= 0:
        line = done + data.count(b"\n", 0, bad) + 1
        raise PovskyError(f"{p}:{line}: binary data (or "
                          "UTF-16 text), not a points file; save it as plain UTF-8 text with "
                          f"{_FORMAT}")
    return text


def _parse_batch(p: Path, batch: list[tuple[int, str]]) -> np.ndarray:
    """The (n, 6) numbers of ``batch``'s sensor lines, parsed at once; if any is bad, the
    PovskyError of the first bad line (:func:`_first_error`)."""
    tokens: list[str] = []
    for _, fields in batch:
        parts = fields.replace(",", " ").split()
        if len(parts) != 6 or ("," in fields and _EMPTY_FIELD.search(fields)):
            raise _first_error(p, batch)
        tokens.extend(parts)
    try:
        values = np.array([float(t) for t in tokens]).reshape(-1, 6)
    except ValueError:
        raise _first_error(p, batch) from None
    if not np.all(np.isfinite(values)) or np.any(np.all(values[:, 3:] == 0.0, axis=1)):
        raise _first_error(p, batch)
    return values


def _first_error(p: Path, batch: list[tuple[int, str]]) -> PovskyError:
    """The PovskyError of the first bad line of ``batch``, checked one line at a time."""
    for number, fields in batch:
        values = _sensor_line(p, number, fields)
        _unit_normal(p, number, values[3:])
    return PovskyError(f"{p}: not a points file; give {_FORMAT}")  # not reached


def _sensor_line(p: Path, number: int, fields: str) -> tuple[float, ...]:
    """The six finite numbers of one sensor line, or the PovskyError naming FILE:LINE."""
    tokens = _SPLIT.split(fields)
    where = f"{p}:{number}"
    if "" in tokens:
        raise PovskyError(f"{where}: an empty field (two commas in a row, or one at the end of "
                          f"the line); give {_FORMAT}")
    if len(tokens) != 6:
        raise PovskyError(f"{where}: expected 6 numbers (x y z nx ny nz); got {len(tokens)}")
    values = []
    for name, token in zip(_FIELDS, tokens, strict=True):
        try:
            value = float(token)
        except ValueError:
            shown = token if len(token) <= 40 else token[:37] + "..."
            raise PovskyError(f"{where}: {name} {shown!r} is not a number; give "
                              f"{_FORMAT}") from None
        if math.isnan(value):
            raise PovskyError(f"{where}: {name} is NaN; give a finite number")
        if math.isinf(value):
            raise PovskyError(f"{where}: {name} is infinite; give a finite number")
        values.append(value)
    return tuple(values)


def _unit_normal(p: Path, number: int, n: tuple[float, ...]) -> tuple[float, ...]:
    """The unit vector along ``n`` (scaled first, so no finite normal overflows)."""
    big = max(abs(v) for v in n)
    if big == 0.0:
        raise PovskyError(f"{p}:{number}: the normal (nx ny nz) is zero; give the direction "
                          "the sensor faces, e.g. 0 1 0 (up in a y-up scene)")
    scaled = [v / big for v in n]
    length = math.sqrt(sum(v * v for v in scaled))
    return tuple(v / length for v in scaled)


def points_text(sensors: SensorSet) -> str:
    """The sensors as a ``.pts`` file's text (every float64 digit kept, so
    :func:`read_points` reads back the same points and normals)."""
    lines = [f"# povsky sensors: {sensors.source}".replace("\n", " ")]
    for p, n in zip(sensors.points.tolist(), sensors.normals.tolist(), strict=True):
        lines.append(" ".join(repr(v) for v in (*p, *n)))
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# work planes


def plane_grid(up: Sequence[float], height: float, rect: Sequence[float], spacing: float,
               source: str = "") -> SensorSet:
    """Sensors at the cell centres of a regular grid on the work plane ``dot(p, up) ==
    height`` (``up`` a scene axis: +-x, +-y or +-z), over ``rect = (a0, b0, a1, b1)`` in the
    two other scene axes in increasing index order (y up: x then z; z up: x then y).

    ``cols = max(1, round((a1 - a0) / spacing))``, ``rows`` likewise along b; the cells
    split the rectangle evenly, row-major (rows along b); every normal is ``up``.
    :class:`ParameterError` on ``plane`` / ``rect`` / ``spacing`` for a tilted up, a
    non-finite height, an empty or inverted rectangle, a bad spacing, or more than
    :data:`MAX_SENSORS` points.
    """
    axis, sign = _up_axis(up)
    if not _finite(height):
        raise ParameterError("plane", f"expected a finite height; got {height!r}")
    a0, b0, a1, b1 = _check_rect(rect)
    if not _finite(spacing) or spacing <= 0:
        raise ParameterError("spacing", f"expected a positive finite spacing (scene units); "
                             f"got {spacing!r}")
    width, depth = a1 - a0, b1 - b0
    cols, rows = _cells(width, spacing), _cells(depth, spacing)
    if rows * cols > MAX_SENSORS:
        count = (f"{rows:,} x {cols:,} = {rows * cols:,} points is more"
                 if max(rows, cols) <= MAX_SENSORS
                 else f"{spacing:g} over {width:g} x {depth:g} makes more points")
        raise ParameterError("spacing", f"{count} than povsky's limit of {MAX_SENSORS:,} "
                             f"sensors; use a larger spacing (at least "
                             f"{_spacing_for(width, depth):g})")
    axes = tuple(i for i in range(3) if i != axis)
    a = a0 + (np.arange(cols) + 0.5) * (width / cols)
    b = b0 + (np.arange(rows) + 0.5) * (depth / rows)
    points = np.empty((rows * cols, 3))
    points[:, axis] = sign * float(height)
    points[:, axes[0]] = np.tile(a, rows)
    points[:, axes[1]] = np.repeat(b, cols)
    normal = np.zeros(3)
    normal[axis] = sign
    plane = PlaneGrid(tuple(normal.tolist()), float(height), axes,  # type: ignore[arg-type]
                      (a0, b0, a1, b1), float(spacing), (rows, cols))
    if not source:
        name = AXES[axis]
        along = "" if sign > 0 else f" along -{name}"
        source = (f"work plane {height:g} above {name}=0{along} ({rows * cols} points: {cols} "
                  f"along {AXES[axes[0]]} {a0:g}..{a1:g} by {rows} along {AXES[axes[1]]} "
                  f"{b0:g}..{b1:g}, cells {width / cols:g} x {depth / rows:g})")
    return SensorSet(points, np.tile(normal, (rows * cols, 1)), source, (rows, cols), plane)


def parse_rect(text: str) -> tuple[float, float, float, float]:
    """``"a0,b0,a1,b1"`` (the command line's rectangle) as four floats with a0 < a1 and
    b0 < b1; :class:`ParameterError` on ``rect`` otherwise."""
    what = ("expected four finite numbers A0,B0,A1,B1 (two opposite corners in the plane's "
            "two scene axes, e.g. 0,0,5,4)")
    parts = [part.strip() for part in str(text).split(",")]
    try:
        values = [float(part) for part in parts]
    except ValueError:
        raise ParameterError("rect", f"{what}; got {text!r}") from None
    if len(values) != 4 or not all(math.isfinite(v) for v in values):
        raise ParameterError("rect", f"{what}; got {text!r}")
    return _check_rect(values)


def _check_rect(rect: Sequence[float]) -> tuple[float, float, float, float]:
    try:
        values = tuple(float(v) for v in rect)
    except (TypeError, ValueError):
        raise ParameterError("rect", f"expected four numbers (a0, b0, a1, b1); got "
                             f"{rect!r}") from None
    if len(values) != 4 or not all(math.isfinite(v) for v in values):
        raise ParameterError("rect", f"expected four finite numbers (a0, b0, a1, b1); got "
                             f"{rect!r}")
    a0, b0, a1, b1 = values
    if not (a1 > a0 and b1 > b0):
        raise ParameterError("rect", f"expected a0 < a1 and b0 < b1 (a rectangle with an "
                             f"area); got {a0:g},{b0:g},{a1:g},{b1:g}")
    if not math.isfinite(a1 - a0) or not math.isfinite(b1 - b0):
        raise ParameterError("rect", "expected a rectangle of finite size")
    return a0, b0, a1, b1


def _up_axis(up: Sequence[float]) -> tuple[int, float]:
    """(axis index, sign) of an axis-aligned unit ``up``, else the ParameterError."""
    try:
        v = [float(c) for c in up]
    except (TypeError, ValueError):
        v = []
    hits = [i for i, c in enumerate(v) if c != 0.0]
    if len(v) == 3 and len(hits) == 1 and abs(abs(v[hits[0]]) - 1.0) < 1e-9:
        return hits[0], math.copysign(1.0, v[hits[0]])
    shown = "(" + ", ".join(f"{c:g}" for c in v) + ")" if len(v) == 3 else repr(up)
    raise ParameterError("plane", f"the work plane needs an axis-aligned up (+x, -x, +y, -y, "
                         f"+z or -z); the scene's up is {shown}: give the sensors as a points "
                         "file (x y z nx ny nz per line) instead")


def _finite(value: object) -> bool:
    try:
        return math.isfinite(float(value))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False


def _cells(length: float, spacing: float) -> int:
    """``max(1, round(length / spacing))``, capped just above the sensor limit (a tiny
    spacing would otherwise make an overflowing count)."""
    ratio = length / spacing
    if not math.isfinite(ratio) or ratio > MAX_SENSORS + 1:
        return MAX_SENSORS + 1
    return max(1, round(ratio))


def _spacing_for(width: float, depth: float) -> float:
    """A spacing of three significant digits whose grid over width x depth has at most
    :data:`MAX_SENSORS` points."""
    spacing = max(math.sqrt(width * depth / MAX_SENSORS), width / MAX_SENSORS,
                  depth / MAX_SENSORS)
    for _ in range(400):
        shown = float(f"{spacing:.3g}")
        if shown > 0 and _cells(width, shown) * _cells(depth, shown) <= MAX_SENSORS:
            return shown
        spacing *= 1.005
    return spacing
