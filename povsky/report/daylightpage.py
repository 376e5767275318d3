"""The client report of ``povsky daylight``: one self-contained ``report.html`` (its figures
embedded as base64 PNG, so the single file can be emailed) and ``report.md`` with the same
content and relative image links.

The page is built once as a list of sections (paragraphs, tables, figures) from the run's
summary, then written as HTML (all text through :func:`html.escape`) and as Markdown.  A summary
key that is missing is left out of the page; nothing raises a KeyError.  Sections: the scene and
weather, the sensors, the daylight factor, the annual metrics (with a plain-language definition
of each and how blinds are treated), accuracy, timings and the files written.

Units of the summary: daylight factors (``daylight_factor`` mean, median, min, max) in %;
shares (``share_2pct`` or ``share_ge_2``, ``da300_mean``, ``sda300_50``, ``ase1000_250``,
``cda300_mean`` and the ``udi`` bands) as fractions from 0 to 1, as
:mod:`povsky.sensors.metrics` returns them, shown in %; hours in h, ``udi.high`` (the upper
UDI limit, 2000 or 3000) in lux, ``timings`` in seconds.
"""

from __future__ import annotations

import base64
import html
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from povsky.atomic import read_limited, write_text
from povsky.errors import ParameterError

__all__ = ["fmt", "page_sections", "write_report_page"]

#: Figure keys shown in the daylight factor section; the others go to the annual metrics.
_DF_FIGURES = ("daylight_factor", "df", "df_percent")
#: Captions of the figures the daylight command draws (other keys: their name).
CAPTIONS = {
    "daylight_factor": "Daylight factor (%) under the CIE overcast sky",
    "df": "Daylight factor (%) under the CIE overcast sky",
    "df_percent": "Daylight factor (%) under the CIE overcast sky",
    "da300": "Daylight autonomy DA300 (% of occupied hours with at least 300 lux)",
    "cda300": "Continuous daylight autonomy cDA300 (%)",
    "ase_hours": "Hours of direct sunlight above 1000 lux (ASE1000)",
    "ase": "Hours of direct sunlight above 1000 lux (ASE1000)",
    "udi_useful": "Useful daylight illuminance (% of occupied hours)",
    "udi_fell_short": "UDI fell short: below 100 lux (% of occupied hours)",
    "udi_exceeded": "UDI exceeded: above the upper limit (% of occupied hours)",
}


@dataclass
class Section:
    title: str
    paragraphs: list[str] = field(default_factory=list)
    tables: list[tuple[tuple[str, str], list[tuple[str, str]]]] = field(default_factory=list)
    figures: list[tuple[str, Path]] = field(default_factory=list)
    items: list[str] = field(default_factory=list)  # a bulleted list after the tables


def fmt(value: object, unit: str = "") -> str:
    """A number for a client: 3 significant digits below 100, whole numbers above; None or
    NaN as "n/a"; text as it is; ``unit`` appended."""
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    try:
        v = float(value)  # numpy scalars too
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(v):
        return "n/a"
    if unit == "share":
        v, unit = 100.0 * v, "%"
    text = f"{v:.0f}" if abs(v) >= 100 else f"{v:.3g}"
    return f"{text} {unit}".rstrip() if unit and unit != "%" else text + unit


def _get(mapping: object, key: str) -> Any:
    return mapping.get(key) if isinstance(mapping, Mapping) else None


def _rows(mapping: object, spec: list[tuple[str, str, str]]) -> list[tuple[str, str]]:
    """(label, formatted value) for each (key, label, unit) present in ``mapping``."""
    return [(label, fmt(_get(mapping, key), unit)) for key, label, unit in spec
            if _get(mapping, key) is not None]


def _scene_section(summary: Mapping) -> Section:
    s = Section("The scene and the weather")
    rows = []
    if summary.get("scene") is not None:
        rows.append(("scene", str(summary["scene"])))
    weather = summary.get("weather")
    rows += _rows(weather, [("file", "weather file", ""), ("site", "site", ""),
                            ("year_hours", "hours in the year", "h"),
                            ("occupied_hours", "occupied hours (08:00-18:00 standard time)",
                             "h")])
    if summary.get("ground_reflectance") is not None:
        rows.append(("ground reflectance", fmt(summary["ground_reflectance"])))
    if rows:
        s.tables.append((("", ""), rows))
    if summary.get("outdoor"):
        s.paragraphs.append(
            "This scene has no room: the sensors are outdoors. The daylight factor is then the "
            "share of the unobstructed horizontal illuminance that reaches each sensor (100 % "
            "for a point with nothing around it), and DA, sDA, ASE and UDI describe how exposed "
            "the site is, not how well a space is daylit; their thresholds (IES LM-83) were set "
            "for rooms.")
    return s


def _sensor_section(summary: Mapping) -> Section:
    s = Section("The sensors")
    sensors = summary.get("sensors")
    rows = _rows(sensors, [("count", "sensors", ""), ("source", "where", ""),
                           ("height", "work plane height", "scene units"),
                           ("spacing", "grid spacing", "scene units")])
    if rows:
        s.tables.append((("", ""), rows))
    s.paragraphs.append("Each sensor is a point with a facing direction; its illuminance (lux) "
                        "is what a small light meter there, facing that way, would read.")
    return s


_DF_ROWS = [("mean", "mean", "%"), ("median", "median", "%"), ("min", "minimum", "%"),
            ("max", "maximum", "%"), ("uniformity", "uniformity (minimum / mean)", ""),
            ("share_2pct", "share of sensors with DF of 2 % or more", "share"),
            ("share_ge_2", "share of sensors with DF of 2 % or more", "share")]


def _df_section(summary: Mapping, figures: Mapping[str, Path]) -> Section:
    s = Section("Daylight factor")
    s.paragraphs.append(
        "The daylight factor (DF) is the illuminance at a sensor under the CIE standard "
        "overcast sky as a percentage of the illuminance on an unobstructed horizontal plane "
        "outdoors under the same sky. It does not depend on the weather, the orientation to "
        "the sun or the time; 2 % is a common target for a room to feel daylit.")
    rows = _rows(summary.get("daylight_factor"), _DF_ROWS)
    if rows:
        s.tables.append((("daylight factor", "value"), rows))
    s.figures += [(CAPTIONS.get(k, k), Path(p)) for k, p in figures.items() if k in _DF_FIGURES]
    return s


def _annual_section(summary: Mapping, figures: Mapping[str, Path]) -> Section:
    s = Section("Annual climate-based metrics")
    annual = summary.get("annual")
    udi = _get(annual, "udi")
    high = _get(udi, "high")
    top = fmt(high) if isinstance(high, (int, float)) and high > 100 else "2000"
    s.paragraphs.append(
        "From the weather file's sky and sun at every occupied hour (08:00 to 18:00 local "
        "standard time, as IES LM-83 sets it), the illuminance at each sensor:")
    rows = _rows(annual, [
        ("da300_mean", "DA300, mean over the sensors", "share"),
        ("sda300_50", "sDA300/50%", "share"),
        ("ase1000_250", "ASE1000,250h", "share"),
        ("ase_hours_max", "most hours of direct sun above 1000 lux at one sensor", "h"),
        ("cda300_mean", "cDA300, mean over the sensors", "share"),
        ("blinds_hours", "hours LM-83 would close the blinds", "h")])
    rows += _rows(udi, [("fell_short", "UDI fell short (below 100 lux)", "share"),
                        ("useful", f"UDI useful (100-{top} lux)", "share"),
                        ("supplementary", "UDI supplementary (100-300 lux)", "share"),
                        ("autonomous", f"UDI autonomous (300-{top} lux)", "share"),
                        ("exceeded", f"UDI exceeded (above {top} lux)", "share")])
    if isinstance(high, (int, float)) and high > 100:
        rows.append(("UDI upper limit", fmt(high, "lux")))
    if rows:
        s.tables.append((("metric", "value"), rows))
    s.items += [
        "DA300 (daylight autonomy): the share of occupied hours in which a sensor gets at "
        "least 300 lux from daylight alone.",
        "sDA300/50% (spatial daylight autonomy, LM-83): the share of sensors that get at least "
        "300 lux for at least half of the occupied hours.",
        "ASE1000,250h (annual sunlight exposure, LM-83): the share of sensors that get more "
        "than 1000 lux of direct sunlight alone (no sky, no reflections) for more than 250 "
        "occupied hours a year; a sign of glare and overheating.",
        f"UDI (useful daylight illuminance): the share of occupied hours below 100 lux (fell "
        f"short), from 100 to {top} lux (useful; split into 100-300 supplementary, where some "
        f"electric light helps, and 300-{top} autonomous) and above {top} lux (exceeded: too "
        "much, likely glare), as means over the sensors.",
        "cDA300 (continuous daylight autonomy): as DA300, but an hour below 300 lux counts in "
        "part (150 lux counts half), so a nearly daylit hour is not lost.",
        "Blinds: povsky does not model blinds. It computes every metric with the blinds open "
        "and reports the hours in which LM-83 would close them (more than 2 % of the sensors "
        "in direct sunlight above 1000 lux); with blinds drawn in those hours, as LM-83's "
        "sDA asks, DA and sDA would be lower than shown here.",
    ]
    s.figures += [(CAPTIONS.get(k, k.replace("_", " ")), Path(p)) for k, p in figures.items()
                  if k not in _DF_FIGURES]
    return s


def _timings_section(summary: Mapping) -> Section | None:
    timings = summary.get("timings")
    if not isinstance(timings, Mapping) or not timings:
        return None
    rows = [(str(k).replace("_", " "), fmt(v, "s") if isinstance(v, (int, float))
             and not isinstance(v, bool) else fmt(v)) for k, v in timings.items()]
    return Section("Timings", tables=[(("step", "time"), rows)])


def page_sections(summary: Mapping[str, Any], figures: Mapping[str, Path],
                  out_dir: Path) -> list[Section]:
    """The report's sections from ``summary`` (missing keys left out) and ``figures``."""
    sections = [_scene_section(summary), _sensor_section(summary)]
    if summary.get("daylight_factor") is not None or any(k in _DF_FIGURES for k in figures):
        sections.append(_df_section(summary, figures))
    if summary.get("annual") is not None or any(k not in _DF_FIGURES for k in figures):
        sections.append(_annual_section(summary, figures))
    if summary.get("accuracy"):
        sections.append(Section("Accuracy", paragraphs=[str(summary["accuracy"])]))
    timings = _timings_section(summary)
    if timings is not None:
        sections.append(timings)
    files = summary.get("files")
    if files:
        sections.append(Section("Files written", items=[_relative(Path(f), out_dir)
                                                        for f in files]))
    return sections


def _relative(path: Path, out_dir: Path) -> str:
    """``path`` relative to ``out_dir`` when inside it, else as given."""
    try:
        return Path(os.path.relpath(path.resolve(), out_dir.resolve())).as_posix() \
            if path.resolve().is_relative_to(out_dir.resolve()) else str(path)
    except (OSError, ValueError):
        return str(path)


_CSS = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;"
        "color:#222;line-height:1.45}table{border-collapse:collapse;margin:0.6em 0}"
        "td,th{border:1px solid #ccc;padding:0.25em 0.7em;text-align:left}"
        "td.v{text-align:right}figure{margin:1em 0}img{max-width:100%}"
        "figcaption{font-size:0.9em;color:#555}")


def _html(title: str, sections: list[Section], images: Mapping[Path, str]) -> str:
    e = html.escape
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           f"<title>{e(title)}</title><style>{_CSS}</style></head><body>", f"<h1>{e(title)}</h1>"]
    for s in sections:
        out.append(f"<h2>{e(s.title)}</h2>")
        out += [f"<p>{e(p)}</p>" for p in s.paragraphs]
        for head, rows in s.tables:
            out.append("<table>")
            if any(head):
                out.append(f"<tr><th>{e(head[0])}</th><th>{e(head[1])}</th></tr>")
            out += [f'<tr><td>{e(k)}</td><td class="v">{e(v)}</td></tr>' for k, v in rows]
            out.append("</table>")
        if s.items:
            out.append("<ul>" + "".join(f"<li>{e(i)}</li>" for i in s.items) + "</ul>")
        for caption, path in s.figures:
            out.append(f'<figure><img alt="{e(caption)}" src="data:image/png;base64,'
                       f'{images[path]}"><figcaption>{e(caption)}</figcaption></figure>')
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def _md_text(text: str) -> str:
    """Text safe in a Markdown table cell or paragraph: no raw HTML, no table breaks."""
    return html.escape(text, quote=False).replace("|", "\\|").replace("\n", " ")


def _markdown(title: str, sections: list[Section], out_dir: Path) -> str:
    out = [f"# {_md_text(title)}", ""]
    for s in sections:
        out += [f"## {_md_text(s.title)}", ""]
        for p in s.paragraphs:
            out += [_md_text(p), ""]
        for head, rows in s.tables:
            out += [f"| {_md_text(head[0])} | {_md_text(head[1])} |", "|---|---:|"]
            out += [f"| {_md_text(k)} | {_md_text(v)} |" for k, v in rows]
            out.append("")
        if s.items:
            out += [f"- {_md_text(i)}" for i in s.items] + [""]
        for caption, path in s.figures:
            link = _relative(path, out_dir).replace(" ", "%20").replace(")", "%29")
            out += [f"![{_md_text(caption)}]({link})", ""]
    return "\n".join(out).rstrip() + "\n"


def write_report_page(out_dir: str | os.PathLike, summary: Mapping[str, Any],
                      figures: Mapping[str, str | os.PathLike]) -> Path:
    """Write ``out_dir/report.html`` (figures embedded) and ``out_dir/report.md`` (figures
    linked relative to ``out_dir``) from the run's ``summary``; returns the HTML's path."""
    out = Path(out_dir)
    if not out.is_dir():
        raise ParameterError("out_dir", f"{out} is not a folder; create it first")
    figs = {str(k): Path(v) for k, v in figures.items()}
    images = {}
    for key, path in figs.items():
        data = read_limited(path, f"figure {key!r}")
        if not data.startswith(b"\x89PNG\r\n\x1a\n"):
            raise ParameterError("figures", f"{path} ({key}) is not a PNG image")
        images[path] = base64.b64encode(data).decode("ascii")
    scene = summary.get("scene")
    title = f"Daylight report: {scene}" if scene else "Daylight report"
    sections = page_sections(summary, figs, out)
    page = out / "report.html"
    write_text(page, _html(title, sections, images))
    write_text(out / "report.md", _markdown(title, sections, out))
    return page
