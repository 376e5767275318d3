"""The key times' record in a bake directory (``keytimes.json``): no renders.

The file holds every day baked into the directory: ``{"version": 2, "days": [section, ...]}``,
each section one day's keys, weights, direct-sun frames, overcast image... as
:func:`povsky.bake.keytimes.bake_keytimes` writes it.  A new day is appended
(:func:`add_day`, atomically), never replacing another; a day baked again (the same sun path)
takes its old place's direct frames along and moves last.  An old single-day file (one
section, ``"version": 1``) reads as a list of one.  The composer takes the day that serves
its suns (:func:`pick_day`).

Read only through :func:`read_days` (every field's type checked) by the bake, the report and
the compositor (:mod:`povsky.compose.keytimes`), which may not reach POV-Ray
(``tests/test_layout.py``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from povsky.daylight.frames import math_to_compass
from povsky.daylight.photometry import beam_colour
from povsky.errors import PovskyError
from povsky.sky.colour import check_sky_colour, sun_rgb
from povsky.sky.scales import DEFAULT_TURBIDITY

__all__ = ["KEYTIMES_FILE", "KeyTimes", "add_day", "beam_colours", "check_days", "check_record",
           "key_times", "pick_day", "read_days", "read_keytimes", "read_record", "replace_day",
           "times_beam"]

#: The key times' record in the bake directory.
KEYTIMES_FILE = "keytimes.json"


def beam_colours(suns, b=1.0, sky_colour: str = "none", sky=None) -> np.ndarray:
    """The beam's colour ``C`` of each sun (F,) grey, or (F, 3) per channel in colour: the
    gensky beam ``b E_n / pi`` times the sun's own colour of luminance 1 at its zenith angle
    (:func:`povsky.sky.colour.sun_rgb` at the turbidity of the coloured direct renders,
    :func:`povsky.bake.direct.direct_sky_light`).  ``sky``: the bake's CieSky (an overcast
    type 1-5 has no beam)."""
    _, el = math_to_compass(np.asarray(suns, dtype=float).reshape(-1, 3))
    el = np.atleast_1d(el)
    c = np.atleast_1d(beam_colour(el, np.broadcast_to(np.asarray(b, dtype=float), el.shape),
                                  sky))
    if check_sky_colour(sky_colour) == "none":
        return c
    return c[:, None] * sun_rgb(90.0 - el, DEFAULT_TURBIDITY)


def times_beam(direct: np.ndarray, beams: np.ndarray) -> np.ndarray:
    """``C D``: direct-sun images (N, P*3) times their beams (N,) grey or (N, 3) per
    channel."""
    if beams.ndim == 1:
        return beams[:, None] * direct
    n = direct.shape[0]
    return (direct.reshape(n, -1, 3) * beams[:, None, :]).reshape(n, -1)


@dataclass
class KeyTimes:
    """The key times of a request: what to render and how frames mix it."""

    suns: np.ndarray  # (F, 3) the lit frames' suns, path order
    candidate_suns: np.ndarray  # (C, 3)
    key_suns: np.ndarray  # (K, 3) the keys' suns (among the candidates)
    #: fitted weights at the candidates per tile: (C, K, ny, nx) grey, (C, 3, K, ny, nx) per
    #: channel (R, G, B) for a coloured sky
    key_weights: np.ndarray
    reach_deg: float
    tolerance: float
    report: dict = field(default_factory=dict)
    #: (F,) bool: frames whose beam lights nothing the camera sees (no direct-sun render)
    dark: np.ndarray | None = None
    #: the colour model the keys and the pilot were rendered in (``"none"``: grey;
    #: ``"preetham"``: Preetham's sky and the sun's own colour, :mod:`povsky.sky.colour`)
    sky_colour: str = "none"
    #: (F,) each lit frame's direct-sun window ``(x0, y0, x1, y1)`` or None (the whole
    #: image): where its beam can land (:mod:`povsky.bake.beamwindow`); None: every frame whole
    windows: list | None = None

    def format(self) -> str:
        """What the key times render and why, the error budget's split, and the fallback."""
        r = self.report
        b = r.get("budget", {})
        n_dark = int(np.count_nonzero(self.dark)) if self.dark is not None else 0
        return (f"key times: {len(self.key_suns)} radiosity renders of the clear sky and the "
                f"sun{' in colour (Preetham sky, the sun its own colour)' if self.coloured else ''}"
                f" (the pilot's {r.get('candidates')} candidate suns, "
                f"{r.get('candidate_spacing_deg')} deg apart, at {r.get('size')} "
                f"{r.get('quality')}; weights fitted per tile {r.get('tiles')}"
                + (", per channel" if self.coloured else "") + "), "
                + ("+ the overcast image (frames with b < 1), " if r.get("cloudy_frames")
                   else "no overcast image (every frame clear), ")
                + f"+ {len(self.suns) - n_dark} direct-sun frames (radiosity off; {n_dark} "
                f"frames' beam lights nothing seen"
                + (f"; drawn where the beam can land: {r['beam_window_share']:.0%} of the "
                   "image on average" if r.get("beam_window_share", 1.0) < 1.0 else "")
                + "); error budget "
                f"{b.get('total')} per frame: sky {b.get('sky')} (exact in the keys, the seen "
                f"sky exact per frame), key interpolation {b.get('interpolation')} (measured: "
                f"at most {r.get('error_max', 0):.3g} at the candidates), the rest "
                f"{b.get('rest')}; suns farther than {self.reach_deg:.3g} deg from the day's "
                "path fall back to the steerable sky basis and sun keys (povsky plan)")

    def covers(self, suns) -> np.ndarray:
        """(F,) bool: suns within the keys' reach of the candidates' path."""
        from povsky.daylight.sunpath import interpolation_weights

        s = np.asarray(suns, dtype=float).reshape(-1, 3)
        return interpolation_weights(self.candidate_suns, s)[1] <= self.reach_deg + 1e-9

    @property
    def tiles(self) -> tuple[int, int]:
        return int(self.key_weights.shape[-1]), int(self.key_weights.shape[-2])

    @property
    def coloured(self) -> bool:
        """Whether the weights are per channel (a coloured sky)."""
        return self.key_weights.ndim == 5

    def weights(self, suns) -> np.ndarray:
        """Each sun's key weights per tile, (F, K, ny, nx) grey or (F, 3, K, ny, nx) per
        channel (the candidates' fitted weights interpolated along their path)."""
        from povsky.daylight.sunpath import interpolation_weights

        along, _ = interpolation_weights(self.candidate_suns,
                                         np.asarray(suns, dtype=float).reshape(-1, 3))
        return np.einsum("fc,c...->f...", along, self.key_weights)


#: What to do about a record that is not as povsky wrote it.
_REBUILD = ("the file was edited or is damaged: bake the scene again for its day to rebuild "
            "it (povsky bake SCENE --date ...), or into a new --out")


def _bad(path: Path | str, field: str, what: str) -> PovskyError:
    return PovskyError(f"{path}: '{field}' must be {what}; {_REBUILD}")


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and bool(np.isfinite(value))


def _check_vector(path: Path | str, field: str, value: object, n: int = 3) -> None:
    if not (isinstance(value, list) and len(value) == n and all(map(_is_number, value))):
        raise _bad(path, field, f"a list of {n} numbers")


def _check_entry(path: Path | str, field: str, value: object) -> None:
    """An image's record: an object with its ``key`` and ``file`` (texts)."""
    if not (isinstance(value, dict) and isinstance(value.get("key"), str)
            and isinstance(value.get("file"), str) and value["file"].strip()):
        raise _bad(path, field, "an image record (an object with texts 'key' and 'file')")


def _check_list(path: Path | str, field: str, value: object, *, objects: bool = False,
                empty: bool = True) -> list:
    if not isinstance(value, list) or (not empty and not value) or (
            objects and not all(isinstance(v, dict) for v in value)):
        raise _bad(path, field, ("a list of objects" if objects else "a list")
                   + ("" if empty else ", not empty"))
    return value


def _check_whole_pair(path: Path | str, field: str, value: object) -> None:
    if not (isinstance(value, list) and len(value) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in value)):
        raise _bad(path, field, "a list of two whole numbers >= 1")


def check_record(data: object, path: Path | str) -> dict:
    """``data`` (a parsed ``keytimes.json``) if every field has the type and shape
    :func:`povsky.bake.keytimes.bake_keytimes` writes; else a PovskyError naming the file and
    the field."""
    if not isinstance(data, dict):
        raise PovskyError(f"{path}: must hold one JSON object (it holds a "
                          f"{type(data).__name__}); {_REBUILD}")
    for name in ("size", "tiles"):
        _check_whole_pair(path, name, data.get(name))
    if not isinstance(data.get("sky"), str):
        raise _bad(path, "sky", "a sky model's text such as 'cie:12'")
    if not isinstance(data.get("sky_colour", "none"), str):
        raise _bad(path, "sky_colour", "a text ('none' or 'preetham')")
    for name in ("tolerance", "reach_deg"):
        if not _is_number(data.get(name)):
            raise _bad(path, name, "a number")
    if "turbidity" in data and not _is_number(data["turbidity"]):
        raise _bad(path, "turbidity", "a number")
    for i, sun in enumerate(_check_list(path, "candidate_suns", data.get("candidate_suns"),
                                        empty=False)):
        _check_vector(path, f"candidate_suns[{i}]", sun)
    for i, key in enumerate(_check_list(path, "keys", data.get("keys"), objects=True,
                                        empty=False)):
        _check_vector(path, f"keys[{i}].direction", key.get("direction"))
        beam = key.get("beam")
        if not _is_number(beam):
            _check_vector(path, f"keys[{i}].beam", beam)
        for part in ("total", "direct"):
            _check_entry(path, f"keys[{i}].{part}", key.get(part))
    for i, entry in enumerate(_check_list(path, "direct", data.get("direct"), objects=True)):
        _check_vector(path, f"direct[{i}].direction", entry.get("direction"))
        _check_entry(path, f"direct[{i}]", entry)
    for i, sun in enumerate(_check_list(path, "dark", data.get("dark", []))):
        _check_vector(path, f"dark[{i}]", sun)
    for name in ("overcast", "lamps"):
        if data.get(name) is not None:
            _check_entry(path, name, data[name])
    escape = data.get("escape")
    if escape is not None:
        if not isinstance(escape, dict):
            raise _bad(path, "escape", "an object (the escape pass's record) or null")
        if escape.get("sees_sky"):
            for part in ("direction", "throughput"):
                _check_entry(path, f"escape.{part}", escape.get(part))
    if not isinstance(data.get("pilot", {}), dict):
        raise _bad(path, "pilot", "an object (the pilot's report)")
    channels = 3 if data.get("sky_colour", "none") != "none" else 1
    shape = (len(data["candidate_suns"]), *((3,) if channels == 3 else ()), len(data["keys"]),
             data["tiles"][1], data["tiles"][0])
    try:
        weights = np.asarray(data.get("key_weights"), dtype=float)
    except (TypeError, ValueError):
        raise _bad(path, "key_weights", "nested lists of numbers") from None
    if weights.size != int(np.prod(shape)) or not np.all(np.isfinite(weights)):
        raise _bad(path, "key_weights", f"{int(np.prod(shape))} finite numbers (candidates x "
                   + ("3 channels x " if channels == 3 else "") + "keys x tiles)")
    return data


def check_days(data: object, path: Path) -> list[dict]:
    """The day sections of a parsed ``keytimes.json``, each checked (:func:`check_record`;
    a message names the file and, in a file of several days, ``day N``): ``{"days": [...]}``,
    or one section (a bake from before several days were kept) as a list of one."""
    if isinstance(data, dict) and "days" in data:
        days = data["days"]
        if not (isinstance(days, list) and days):
            raise _bad(path, "days", "a list of day sections, not empty")
        if len(days) == 1:
            return [check_record(days[0], path)]
        return [check_record(day, f"{path}: day {i + 1}") for i, day in enumerate(days)]
    return [check_record(data, path)]


def _load_json(path: Path) -> object:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise PovskyError(f"{path}: no key times in this bake directory; bake the scene with "
                          "--basis keytimes for its day, or compose with the steerable sky "
                          "basis (--basis steerable)") from None
    except OSError as exc:
        raise PovskyError(f"{path}: cannot read the key-time record "
                          f"({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise PovskyError(f"{path}: not UTF-8 text; {_REBUILD}") from None
    try:
        return json.loads(text)
    except ValueError as exc:
        where = f" (line {exc.lineno}: {exc.msg})" if isinstance(exc, json.JSONDecodeError) \
            else ""
        raise PovskyError(f"{path}: not valid JSON{where}; {_REBUILD}") from None


def read_days(directory: str | Path) -> list[dict]:
    """Every day section of the bake directory's ``keytimes.json``, checked, oldest first:
    the one reader of the file; a missing, unreadable or edited record is a PovskyError
    naming it."""
    path = Path(directory) / KEYTIMES_FILE
    return check_days(_load_json(path), path)


def read_record(directory: str | Path) -> dict:
    """The newest day section of the bake directory's ``keytimes.json`` (:func:`read_days`)."""
    return read_days(directory)[-1]


def key_times(data: dict) -> KeyTimes:
    """A checked day section's :class:`KeyTimes`."""
    colour = str(data.get("sky_colour", "none"))
    channels = (3,) if colour != "none" else ()
    return KeyTimes(np.asarray([e["direction"] for e in data["direct"]]
                               + list(data.get("dark", [])), dtype=float).reshape(-1, 3),
                    np.asarray(data["candidate_suns"], dtype=float).reshape(-1, 3),
                    np.asarray([k["direction"] for k in data["keys"]],
                               dtype=float).reshape(-1, 3),
                    np.asarray(data["key_weights"], dtype=float).reshape(
                        len(data["candidate_suns"]), *channels, len(data["keys"]),
                        int(data["tiles"][1]), int(data["tiles"][0])),
                    float(data["reach_deg"]), float(data["tolerance"]), data.get("pilot", {}),
                    sky_colour=colour)


def _rendered(data: dict, suns: np.ndarray) -> int:
    """How many of ``suns`` have a direct-sun render (or are dark) in the day section."""
    from povsky.daylight.sunpath import find_directions

    known = [e["direction"] for e in data["direct"]] + list(data.get("dark", []))
    if not known or not len(suns):
        return 0
    return int(np.count_nonzero(find_directions(known, suns) >= 0))


def pick_day(days: list[dict], suns=None) -> int:
    """The index of the day section that serves ``suns`` (F, 3): among the days whose key
    times cover every sun above the horizon, the one with the most of them already rendered
    (their direct sun), the newest on a tie; None suns, or none covering: the newest (the
    compositor then says which sun is off its path)."""
    if suns is None or len(days) == 1:
        return len(days) - 1
    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    s = s[s[:, 2] > 0]
    if not len(s):
        return len(days) - 1
    best, score = len(days) - 1, -1
    for i, day in enumerate(days):
        if np.all(key_times(day).covers(s)) and (n := _rendered(day, s)) >= score:
            best, score = i, n
    return best


def read_keytimes(directory: str | Path, suns=None) -> tuple[dict, KeyTimes]:
    """The day section of the bake directory's ``keytimes.json`` that serves ``suns``
    (:func:`pick_day`; None: the newest) and its :class:`KeyTimes`."""
    days = read_days(directory)
    data = days[pick_day(days, suns)]
    return data, key_times(data)


def _same_path(a: dict, b: dict) -> bool:
    """Whether two day sections key the same sun path (a day baked again)."""
    ca, cb = (np.asarray(d["candidate_suns"], dtype=float) for d in (a, b))
    return (ca.shape == cb.shape and list(a["size"]) == list(b["size"])
            and a.get("sky") == b.get("sky") and a.get("sky_colour") == b.get("sky_colour")
            and bool(np.allclose(ca, cb, rtol=0, atol=1e-9)))


def _write(directory: Path, days: list[dict]) -> None:
    from povsky.atomic import write_json

    write_json(directory / KEYTIMES_FILE, {"version": 2, "days": days})


def _old_days(directory: Path) -> list[dict]:
    """The days already in the directory's record; none when there is no record, or when it
    is damaged (baking a day again rebuilds it, as its message says)."""
    if not (directory / KEYTIMES_FILE).exists():
        return []
    try:
        return read_days(directory)
    except PovskyError:
        return []


def add_day(directory: str | Path, section: dict) -> list[dict]:
    """Append the day ``section`` to the directory's ``keytimes.json`` (atomically; the
    caller holds the bake's lock): every other day stays.  A day of the same sun path
    (baked again) is taken out first, its direct-sun frames the new one lacks kept (stills
    between the frames rendered since).  Returns the days written."""
    from povsky.daylight.sunpath import find_directions

    directory = Path(directory)
    days = []
    for old in _old_days(directory):
        if not _same_path(old, section):
            days.append(old)
            continue
        have = [e["direction"] for e in section["direct"]] + list(section.get("dark", []))
        extra = [e for e in old["direct"]
                 if not have or find_directions(have, np.asarray([e["direction"]]))[0] < 0]
        section = {**section, "direct": list(section["direct"]) + extra}
        if section.get("overcast") is None and old.get("overcast") is not None:
            section["overcast"] = old["overcast"]
    days.append(section)
    _write(directory, days)
    return days


def replace_day(directory: str | Path, index: int, section: dict) -> None:
    """Write ``section`` as day ``index`` of the directory's ``keytimes.json`` (atomically;
    the caller holds the lock and read the days under it): the other days as they are."""
    days = read_days(directory)
    days[index] = section
    _write(Path(directory), days)
