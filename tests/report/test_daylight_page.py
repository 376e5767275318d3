"""Tests for povsky.report.daylightpage: report.html (self-contained: figures as base64 PNG)
and report.md hold every metric given, escape all text, leave out what is missing."""

from __future__ import annotations

import base64
import re

import numpy as np
import pytest
from PIL import Image

from povsky.errors import ParameterError
from povsky.report.daylightpage import fmt, write_report_page

EVIL = "<script>alert('x')</script> & room|2.pov"


def _summary() -> dict:
    return {
        "scene": EVIL,
        "weather": {"file": "DEU_Mannheim.epw", "site": "Mannheim", "year_hours": 8760,
                    "occupied_hours": 3650},
        "sensors": {"count": 400, "source": "work plane 0.8 above y=0", "height": 0.8,
                    "spacing": 0.25},
        "ground_reflectance": 0.2,
        "daylight_factor": {"mean": 3.21, "median": 2.87, "min": 0.412, "max": 11.7,
                            "uniformity": 0.128, "share_2pct": 0.615},
        "annual": {"da300_mean": 0.573, "sda300_50": 0.4825, "ase1000_250": 0.135,
                   "ase_hours_max": 611, "cda300_mean": 0.749, "blinds_hours": 188,
                   "udi": {"fell_short": 0.124, "useful": 0.712, "exceeded": 0.164,
                           "supplementary": 0.226, "autonomous": 0.486, "high": 3000}},
        "accuracy": "expected sensor error within 3 % at final quality (measured)",
        "timings": {"bake": 312.4, "compose": 41.06, "total": 371.9},
        "files": ["points.csv", "year.ill", "summary.json"],
    }


def _png(path, colour=(10, 200, 30)) -> None:
    Image.fromarray(np.full((8, 12, 3), colour, dtype=np.uint8)).save(path)


#: The summary's shares (fractions from 0 to 1, shown in %).
SHARES = {"share_2pct", "da300_mean", "sda300_50", "ase1000_250", "cda300_mean", "fell_short",
          "useful", "exceeded", "supplementary", "autonomous"}


def _numbers(summary: dict) -> list[str]:
    """Every number of the summary as the page must show it."""
    out = []
    for key in ("daylight_factor", "annual", "weather", "sensors", "timings"):
        items = list(summary[key].items())
        items += [kv for _, v in items if isinstance(v, dict) for kv in v.items()]
        out += [fmt(v, "share" if k in SHARES else "") for k, v in items
                if isinstance(v, (int, float))]
    return out + [fmt(summary["ground_reflectance"])]


def test_page_holds_every_metric_and_embeds_the_figures(tmp_path):
    summary = _summary()
    _png(tmp_path / "df.png")
    _png(tmp_path / "da300.png", (200, 10, 10))
    page = write_report_page(tmp_path, summary, {"daylight_factor": tmp_path / "df.png",
                                                 "da300": tmp_path / "da300.png"})
    assert page == tmp_path / "report.html"
    text = page.read_text()
    md = (tmp_path / "report.md").read_text()
    for v in _numbers(summary):
        assert v in text and v in md, v
    for value in ("3.21%", "48.2%", "13.5%", "611 h", "71.2%", "61.5%", "3000", "312 s",
                  "41.1 s"):
        assert value in text  # spelled out: fmt's 3 significant digits
    for name in ("DA300", "sDA300/50%", "ASE1000,250h", "UDI", "cDA300", "blinds",
                 "Mannheim", "DEU_Mannheim.epw", summary["accuracy"], "Files written"):
        assert name in text and name in md
    assert "300-3000 lux" in text  # UDI's upper limit as given
    images = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', text)
    assert len(images) == 2
    assert base64.b64decode(images[0]) == (tmp_path / "df.png").read_bytes()
    assert "](df.png)" in md and "](da300.png)" in md  # relative links
    assert "http" not in text.replace("http-equiv", "")  # nothing fetched from elsewhere
    assert sorted(p.name for p in tmp_path.iterdir()) == ["da300.png", "df.png", "report.html",
                                                         "report.md"]


def test_scene_name_is_escaped(tmp_path):
    write_report_page(tmp_path, _summary(), {})
    text = (tmp_path / "report.html").read_text()
    md = (tmp_path / "report.md").read_text()
    assert "<script>" not in text and "<script>" not in md
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt; &amp; room|2.pov" in text
    assert "&lt;script&gt;" in md and "room\\|2.pov" in md  # no table break in Markdown


def test_missing_keys_are_left_out(tmp_path):
    write_report_page(tmp_path, {"scene": "room.pov", "annual": {"sda300_50": 0.4}}, {})
    text = (tmp_path / "report.html").read_text()
    assert "sDA300/50%" in text and "40%" in text
    assert "DA300, mean" not in text and "Timings" not in text and "Accuracy" not in text
    assert "Daylight factor</h2>" not in text
    write_report_page(tmp_path, {}, {})  # nothing at all: still a page
    assert "Daylight report" in (tmp_path / "report.html").read_text()


def test_outdoor_scene_says_what_the_metrics_mean(tmp_path):
    write_report_page(tmp_path, _summary() | {"outdoor": True}, {})
    assert "sensors are outdoors" in (tmp_path / "report.html").read_text()
    write_report_page(tmp_path, _summary(), {})
    assert "sensors are outdoors" not in (tmp_path / "report.html").read_text()


def test_nan_and_none_show_as_not_available(tmp_path):
    summary = _summary()
    summary["daylight_factor"]["uniformity"] = float("nan")
    write_report_page(tmp_path, summary, {})
    assert re.search(r"uniformity \(minimum / mean\)</td><td class=\"v\">n/a",
                     (tmp_path / "report.html").read_text())


def test_bad_figures_and_folders_are_refused(tmp_path):
    (tmp_path / "not.png").write_text("text")
    with pytest.raises(ParameterError, match="not a PNG"):
        write_report_page(tmp_path, {}, {"df": tmp_path / "not.png"})
    with pytest.raises(ParameterError, match="not a folder"):
        write_report_page(tmp_path / "missing", {}, {})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["not.png"]
