"""``povsky report``'s planned day: what ``povsky animate`` runs by default, measured (the real
povray on the bundled interior at 48x36 draft, one order, a day of 8 frames, 3 checked)."""

from __future__ import annotations

import datetime as dt
import json
from pathlib import Path

import numpy as np
import pytest

from povsky import api
from povsky.images import read_exr

REPO = Path(__file__).resolve().parents[2]
INTERIOR = REPO / "scenes" / "interior.pov"
SIZE = "48x36"


def _request(report: dict) -> dict:
    """The report's day as api day settings (start/end back to datetimes)."""
    r = dict(report["day"]["request"])
    r["start"] = dt.datetime.fromisoformat(r["start"])
    r["end"] = dt.datetime.fromisoformat(r["end"])
    return r


@pytest.fixture(scope="module")
def day_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("dayreport") / "r"
    report = api.report(INTERIOR, size=SIZE, orders="2", qualities="draft", suns="200,35",
                        frames=8, check_frames=3, out=str(out))
    return out, report


@pytest.mark.povray
@pytest.mark.timeout(400)
def test_time_table_lists_the_plans_images_and_keys(day_report, tmp_path):
    out, report = day_report
    day = report["day"]
    (v,) = day["variants"]
    assert (v["order"], v["quality"], v["frames"], v["checked_frames"]) == (2, "draft", 8, 3)
    # the same request planned by the API in a fresh directory: what animate would bake
    # (animate's default for a clear day: key times, docs/keytimes.md)
    plan = api.plan(INTERIOR, size=SIZE, quality="draft", order=2, out=str(tmp_path / "p"),
                    **_request(report))
    assert len(plan.request) == 8 and plan.basis == "keytimes" == v["basis"]
    assert v["sky_images"] == 0 and v["sun_keys"] == plan.n_keys > 0
    assert v["radiosity_renders"] == plan.estimate["radiosity_renders"]
    assert v["sun_direct_frames"] == plan.estimate["direct_frames"]
    row = next(line for line in (out / "report.md").read_text().splitlines()
               if line.startswith("| **2** | **draft** |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[2:6] == ["keytimes", "0", str(plan.n_keys), str(plan.estimate["direct_frames"])]
    # measured seconds, and the speed-up from them
    assert v["plan_seconds"] > 0 and v["bake_seconds"] > 0 and v["compose_seconds"] > 0
    assert v["povsky_seconds"] == pytest.approx(v["plan_seconds"] + v["bake_seconds"]
                                                + v["compose_seconds"])
    assert v["direct_seconds"] == pytest.approx(8 * v["direct_seconds_per_frame"])
    assert v["speedup"] == pytest.approx(v["direct_seconds"] / v["povsky_seconds"])
    assert set(v["extrapolated"]) == {"48", "180"}
    assert json.loads((out / "report.json").read_text()) == report


@pytest.mark.povray
def test_default_error_is_the_still_composite_vs_a_direct_render(day_report, tmp_path):
    """The table's error, recomputed: ``povsky still`` of the day's bake (the default
    composite: the sun, the exact seen sky, colour) against ``povsky render --with-sun``."""
    _, report = day_report
    (v,) = report["day"]["variants"]
    assert v["default"]
    cases = [c for c in report["day"]["cases"] if c["order"] == 2]
    assert len(cases) == 3
    errors = []
    for n, case in enumerate(cases):
        sun = f"{case['azimuth']!r},{case['elevation']!r}"
        info = api.still(v["bake_dir"], output=tmp_path / f"c{n}.exr", sun=sun, cloudiness=1.0)
        assert info["sun_render"] is None  # the frame's own direct sun, from the bake
        comp = read_exr(tmp_path / f"c{n}.exr").astype(np.float64)
        api.render(INTERIOR, sun=sun, output=tmp_path / f"d{n}.exr", with_sun=True,
                   size=SIZE, quality="draft", out=str(tmp_path / "direct"))
        direct = read_exr(tmp_path / f"d{n}.exr").astype(np.float64)
        rel = np.sqrt(np.mean((comp - direct) ** 2)) / np.sqrt(np.mean(direct ** 2))
        assert rel == pytest.approx(case["day_rel_rms"], abs=1e-6)
        errors.append(rel)
    assert v["rel_rms"] == pytest.approx(np.mean(errors), abs=1e-6)
    assert v["rel_rms_max"] == pytest.approx(max(errors), abs=1e-6)
    assert 0 < v["rel_rms"] < 0.05  # the exact seen sky: not the polynomial's 0.1+


@pytest.mark.povray
def test_figure_is_drawn_from_the_planned_days(day_report):
    out, report = day_report
    assert (out / "error_vs_time.png").stat().st_size > 0
    assert (out / "error_vs_time_sky.png").stat().st_size > 0
    assert report["figures"]["error_vs_time"] == "error_vs_time.png"
    (v,) = report["day"]["variants"]
    plot = report["day"]["plot"]
    composites = [r for r in plot if r["kind"] == "composite"]
    (marked,) = [r for r in plot if r["default"]]
    assert composites == [marked] and (marked["order"], marked["quality"]) == (2, "draft")
    assert marked["label"] == "key times draft"  # the default plan's day
    assert marked["seconds"] == v["povsky_seconds"]
    assert marked["error"] == v["vs_best_rel_rms"] == v["rel_rms"]  # one quality: its own ref
    (direct,) = [r for r in plot if r["kind"] == "direct"]
    assert direct["seconds"] == v["direct_seconds"] and not direct["default"]
