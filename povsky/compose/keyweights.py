"""A key-time bake's weights per frame as a table (JSON-ready dict, CSV, text): ``povsky
weights`` on a bake of ``--basis keytimes``.

A key-time frame (:mod:`povsky.compose.keytimes`) is no single weight per image: it is a
per-pixel mix of the key images.  Per frame, in the sky's units (kcd/m^2; ``still --exr``
stores 1000 x this, cd/m^2), per channel::

    frame(p) = b * sum_k w_k(p) * (total_k(p) - key_beam_k * key_direct_k(p))
               + overcast_weight * overcast(p) + beam_rgb * direct(p) + lamps_gain * lamps(p)

then, at the pixels that see the sky (the escape pass's images, ``exact_sky``), the keys' own
seen skies are replaced by the frame's exact one.  ``w_k(p)`` are the frame's ``key_weights``
(one value per tile and key, per channel in colour) interpolated bilinearly between the tile
centres (``tile_centres``, clamped at the image's edges): along an axis of ``n`` pixels cut
into ``T`` tiles, tile ``t``'s centre is at pixel ``(t + 0.5) n / T - 0.5``.

The table (:func:`keytime_weights_table`)::

    {"basis": "keytimes", "bake", "date", "place", "sunrise", "sunset", "daylight",
     "step_minutes", "sky_colour", "formula", "illuminance": {"model", "units"},
     "key_days": [{"day": 1.., "date", "size": [W, H], "sky", "sky_colour",
                   "keys": [{"index", "azimuth", "elevation", "direction", "total_file",
                             "direct_file", "beam_rgb"}],
                   "tiles": [rows, cols], "tile_rects": rows x cols x [x0, y0, x1, y1]
                   (x1, y1 exclusive: the pixels the tile's weights were fitted on),
                   "tile_centres": rows x cols x [x, y], "overcast_file", "lamps_file",
                   "exact_sky": {"direction_file", "throughput_file"} or null}],
     "frames": [{"time", "azimuth", "elevation", "b", "served", "note", "day", "date",
                 "key_weights": rows x cols x keys (x 3 channels in colour) or null,
                 "direct_file", "beam_rgb", "overcast_weight", "lamps_gain",
                 "sun_normal_klux", "sun_horizontal_klux", "sky_horizontal_klux"}]}

``served``: whether the bake composes the frame as it is (nothing to render); ``note`` says
why not, or what is special (night: the lamps alone; a dark frame: the beam lights nothing the
camera sees).  File names are relative to the bake directory.  No image is read.
"""

from __future__ import annotations

import csv
import io

import numpy as np

from povsky.bake.keyrecord import beam_colours, key_times, pick_day, read_days
from povsky.bake.tileweights import tile_index
from povsky.compose.units import frame_illuminances
from povsky.compose.weights_table import weights_table
from povsky.daylight.frames import math_to_compass
from povsky.daylight.sunpath import find_directions
from povsky.errors import ParameterError
from povsky.sky.colour import check_sky_colour
from povsky.sky.models import parse_sky_model
from povsky.sky.scales import sky_scales

__all__ = ["FORMULA", "is_keytime_table", "keytime_weights_csv", "keytime_weights_table"]

#: Decimals the weights and beams are rounded to.
DECIMALS = 7
#: How the numbers make the frame (said in the table).
FORMULA = ("frame(p) = b * sum_k w_k(p) * (total_k(p) - key_beam_k * key_direct_k(p)) + "
           "overcast_weight * overcast(p) + beam_rgb * direct(p) + lamps_gain * lamps(p), per "
           "channel, in kcd/m^2 (still --exr stores x 1000, cd/m^2); w_k(p): the frame's "
           "key_weights interpolated bilinearly between the tile centres (clamped at the "
           "edges); at the pixels that see the sky (exact_sky) the keys' seen skies are then "
           "replaced by the frame's exact sky")
_OFF_PATH = ("lies off the key times' path of every day in this bake: bake its date into it "
             "(povsky bake SCENE --basis keytimes --date ... --out BAKE), or plan it with the "
             "steerable sky basis (--basis steerable)")


def is_keytime_table(table: dict) -> bool:
    """Whether ``table`` is a key-time bake's (this module's), not a steerable one's."""
    return isinstance(table, dict) and table.get("basis") == "keytimes"


def _round(values) -> list:
    return np.round(np.asarray(values, dtype=float), DECIMALS).tolist()


def _rgb(beam) -> list[float]:
    """A beam (a number, grey, or 3 numbers) as RGB."""
    return _round(np.broadcast_to(np.asarray(beam, dtype=float), (3,)))


def _day_date(section: dict) -> str | None:
    first = (section.get("request") or {}).get("first")
    return first[:10] if isinstance(first, str) else None


def _tiles(width: int, height: int, tiles: tuple[int, int]) -> tuple[list, list]:
    """rows x cols of each tile's pixel rectangle [x0, y0, x1, y1] (exclusive ends, the
    pixels :func:`povsky.bake.tileweights.tile_index` gives it) and of its centre [x, y]
    (where :func:`povsky.bake.tileweights.weight_maps` puts its weights)."""
    nx, ny = tiles
    tid = tile_index(width, height, tiles).reshape(height, width)
    rects, centres = [], []
    for r in range(ny):
        rects.append([])
        centres.append([])
        for c in range(nx):
            ys, xs = np.nonzero(tid == c + nx * r)
            rects[-1].append([int(xs.min()), int(ys.min()), int(xs.max()) + 1,
                              int(ys.max()) + 1] if xs.size else None)
            centres[-1].append([(c + 0.5) * width / nx - 0.5,
                                (r + 0.5) * height / ny - 0.5])
    return rects, centres


def _day_entry(number: int, section: dict) -> dict:
    """A day section of ``keytimes.json`` as the table's ``key_days`` entry."""
    width, height = (int(v) for v in section["size"])
    kt = key_times(section)
    rects, centres = _tiles(width, height, kt.tiles)
    keys = []
    for j, key in enumerate(section["keys"]):
        az, el = math_to_compass(np.asarray(key["direction"], dtype=float))
        keys.append({"index": j, "azimuth": round(float(az), 4), "elevation": round(float(el), 4),
                     "direction": [float(v) for v in key["direction"]],
                     "total_file": key["total"]["file"], "direct_file": key["direct"]["file"],
                     "beam_rgb": _rgb(key["beam"])})
    escape = section.get("escape") or {}
    return {"day": number, "date": _day_date(section), "size": [width, height],
            "sky": section["sky"], "sky_colour": kt.sky_colour, "keys": keys,
            "tiles": [kt.tiles[1], kt.tiles[0]], "tile_rects": rects, "tile_centres": centres,
            "overcast_file": (section.get("overcast") or {}).get("file"),
            "lamps_file": (section.get("lamps") or {}).get("file"),
            "exact_sky": ({"direction_file": escape["direction"]["file"],
                           "throughput_file": escape["throughput"]["file"]}
                          if escape.get("sees_sky") else None)}


def _key_weights(w: np.ndarray, coloured: bool) -> list:
    """One frame's weights (K, ny, nx) or (3, K, ny, nx) as rows x cols x K (x 3)."""
    return _round(w.transpose(2, 3, 1, 0) if coloured else np.moveaxis(w, 0, -1))


def _frame_days(days: list[dict], timeline) -> np.ndarray:
    """(F,) the day section (index) serving each frame: one pick per calendar date."""
    suns = np.asarray(timeline.suns, dtype=float).reshape(-1, 3)
    dates = np.array([t.date().toordinal() for t in timeline.times], dtype=int)
    out = np.zeros(len(dates), dtype=int)
    for d in np.unique(dates):
        sel = dates == d
        out[sel] = pick_day(days, suns[sel])
    return out


def _fill(row: dict, day: dict, number: int, sun: np.ndarray, b: float, lamps_gain: float,
          coloured: bool) -> None:
    """One frame's weights from day section ``day`` (``number``: its 1-based index)."""
    kt = key_times(day)
    row.update(day=number, date=_day_date(day), lamps_gain=float(lamps_gain))
    if sun[2] <= 0:
        row["note"] = "night: the lamps alone (the key times hold no night sky)"
        return
    az, el = math_to_compass(sun)
    if not bool(kt.covers(sun[None])[0]):
        row.update(served=False, day=None, date=None,
                   note=f"the sun at az {float(az):.1f}, el {float(el):.1f} {_OFF_PATH}")
        return
    sky = parse_sky_model(str(day["sky"]))
    _, over = sky_scales(sky, sun[None], np.array([b]))
    beam = beam_colours(sun[None], np.array([b]), kt.sky_colour, sky)[0]
    row.update(key_weights=_key_weights(kt.weights(sun[None])[0], coloured),
               overcast_weight=round(float(over[0]), DECIMALS), beam_rgb=_rgb(beam))
    notes = []
    if float(over[0]) > 0 and day.get("overcast") is None:
        row["served"] = False
        notes.append(f"b = {b:g} < 1 needs the overcast image, not rendered yet: povsky still "
                     "on the bake at this --cloudiness renders it once")
    if np.any(np.asarray(beam) > 0):
        direct = np.asarray([e["direction"] for e in day["direct"]], dtype=float).reshape(-1, 3)
        dark = np.asarray(day.get("dark") or [], dtype=float).reshape(-1, 3)
        j = int(find_directions(direct, sun[None])[0]) if direct.size else -1
        if j >= 0:
            row["direct_file"] = day["direct"][j]["file"]
        elif dark.size and find_directions(dark, sun[None])[0] >= 0:
            notes.append("dark frame: the beam lights nothing the camera sees")
        else:
            row["served"] = False
            notes.append("no direct-sun image for this sun yet (not one of the baked day's "
                         "frames): povsky still / animate at this time renders it into the bake")
    row["note"] = "; ".join(notes) or None


def keytime_weights_table(bake, timeline, *, lamps_gain: float = 1.0,
                          sky_colour: str | None = None, sky_model: str | None = None,
                          check_only: bool = False) -> dict | None:
    """Per frame of ``timeline``, how the key-time ``bake`` (a
    :class:`povsky.compose.keybake.KeyTimeBake`) composes it: the module's JSON form (its
    docstring).  Each calendar date's frames take the bake's day that serves them
    (:func:`povsky.bake.keyrecord.pick_day`); a frame it cannot compose as it is has
    ``served`` false and a ``note`` why.  ``sky_colour``: None for the bake's own; another
    is a ParameterError (the keys' weights were fitted in the bake's colour), as is a frame
    sky of its own (``sky_model``, a weather file's day): the keys hold the bake's sky.
    ``check_only``: only those refusals (before anything is rendered for the table), None."""
    if sky_model is not None:
        raise ParameterError("sky_model", f"{bake.path} holds key times of the bake's own sky: "
                             "a frame's own sky needs the steerable basis; leave {sky_model} "
                             "out, or bake the scene with --basis steerable",
                             refs=("sky_model",))
    days = read_days(bake.path)
    colour = str(days[-1].get("sky_colour", "none"))
    if sky_colour is not None and check_sky_colour(sky_colour) != colour:
        raise ParameterError("sky_colour", f"{bake.path} holds key times baked with sky colour "
                             f"{colour!r}, not {sky_colour!r}: ask with {{sky_colour}} "
                             f"{colour}, or bake the scene again with {{sky_colour}} "
                             f"{sky_colour}", refs=("sky_colour",))
    if getattr(timeline, "weather", None) is not None or \
            getattr(timeline, "skies", None) is not None:
        raise ParameterError("weather", f"{bake.path} holds key times of the bake's own sky: "
                             "a weather file's skies need the steerable basis; bake the scene "
                             "with --basis steerable", refs=("weather",))
    if check_only:
        return None
    suns = np.asarray(timeline.suns, dtype=float).reshape(-1, 3)
    table = weights_table(timeline, np.zeros((len(timeline), 0)), root=bake.path)
    for name in ("images", "columns"):
        table.pop(name, None)
    picked = _frame_days(days, timeline) if len(timeline) else np.zeros(0, dtype=int)
    used = sorted({int(i) for i in picked})
    table.update(basis="keytimes", sky_colour=colour, formula=FORMULA,
                 key_days=[_day_entry(i + 1, days[i]) for i in used])
    if timeline.multi_day:
        table["days"] = [d.isoformat() for d in timeline.days]
    lux = frame_illuminances(bake, suns, timeline.b) if len(timeline) else None
    table["illuminance"] = {"model": "gensky clear sky (CIE sky, eq. 9; gensky sun)",
                            "units": "klux"}
    for i, row in enumerate(table["frames"]):
        row.pop("weights", None)
        row.update(served=True, note=None, day=None, date=None, key_weights=None,
                   direct_file=None, beam_rgb=[0.0, 0.0, 0.0], overcast_weight=0.0,
                   lamps_gain=float(lamps_gain))
        _fill(row, days[int(picked[i])], int(picked[i]) + 1, suns[i], float(timeline.b[i]),
              lamps_gain, colour != "none")
        for name in ("sun_normal", "sun_horizontal", "sky_horizontal"):
            row[f"{name}_klux"] = round(float(lux[name][i]) / 1000.0, 4)
    return table


def _key_labels(table: dict) -> dict[int, list[dict]]:
    return {int(d["day"]): d["keys"] for d in table.get("key_days", [])}


def keytime_weights_csv(table: dict) -> str:
    """:func:`keytime_weights_table` as CSV: one row per frame x tile x key (``weight``, or
    ``weight_r``/``_g``/``_b`` in colour); a frame without weights (night, off the key times'
    path) is one row with its note and the tile and key cells empty."""
    coloured = table.get("sky_colour", "none") != "none"
    keys = _key_labels(table)
    rects = {int(d["day"]): d["tile_rects"] for d in table.get("key_days", [])}
    buf = io.StringIO()
    wr = csv.writer(buf, lineterminator="\n")
    head = ["time", "azimuth", "elevation", "b", "day", "date", "tile_row", "tile_col", "x0",
            "y0", "x1", "y1", "key", "key_azimuth", "key_elevation"]
    wr.writerow(head + (["weight_r", "weight_g", "weight_b"] if coloured else ["weight"])
                + ["direct_file", "overcast_weight", "served", "note"])
    for f in table["frames"]:
        lead = [f["time"], f["azimuth"], f["elevation"], f["b"], f.get("day") or "",
                f.get("date") or ""]
        tail = [f.get("direct_file") or "", f.get("overcast_weight"), f.get("served"),
                f.get("note") or ""]
        w = f.get("key_weights")
        if w is None:
            wr.writerow(lead + [""] * (len(head) - len(lead) + (3 if coloured else 1)) + tail)
            continue
        day = int(f["day"])
        for r, row in enumerate(w):
            for c, cell in enumerate(row):
                rect = rects[day][r][c] or ["", "", "", ""]
                for k, value in enumerate(cell):
                    key = keys[day][k]
                    wr.writerow(lead + [r, c, *rect, k, key["azimuth"], key["elevation"]]
                                + (list(value) if coloured else [value]) + tail)
    return buf.getvalue()

