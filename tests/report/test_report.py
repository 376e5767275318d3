"""``povsky report`` end to end with the real povray on a tiny open scene."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from synthetic import OPEN_SCENE

from povsky.bake.bakedir import load_bake
from povsky.bake.context import BakeOptions
from povsky.cli import main
from povsky.errors import PovskyError
from povsky.metrics import compare
from povsky.pov.quality import get_quality
from povsky.report.markdown import format_report_md
from povsky.report.options import (
    METRICS,
    ReportOptions,
    day_suns,
    negativity_sweep,
    parse_orders,
    parse_qualities,
    parse_suns,
)
from povsky.report.run import run_report
from povsky.report.stability import run_stability, scene_stability
from povsky.sky.diagnostics import basis_report
from povsky.sky.stability import composite_negativity, sky_visibility, stability_table

REPO = Path(__file__).resolve().parents[2]
TINY = (32, 24)
SUNS = ((135.0, 4.0), (250.0, 65.0))


ROW_KEYS = (["order", "quality", "images", "bake_render_seconds", "bake_wall_seconds",
             "bake_rendered", "bake_reused", "compose_seconds_per_frame", "direct_seconds",
             "day_povsky_seconds", "day_direct_seconds", "day_time_ratio",
             "total_rel_rms_max", "overcast_fit_sky_rel_rms", "clear_total_rel_rms",
             "overcast_fit_overcast_rel_rms", "overcast_fit_partly_rel_rms"]
            + [f"{source}_{m}" for source in ("linearity", "sky_fit", "noise", "total",
                                              "same_quality", "overcast_fit") for m in METRICS])


# --------------------------------------------------------------------------------------------
# parsing (no povray)


def test_parse_options():
    assert parse_orders("1,2, 4") == (1, 2, 4)
    assert parse_qualities("draft,final") == ("draft", "final")
    assert parse_suns("135,4; 200,35;") == ((135.0, 4.0), (200.0, 35.0))
    assert parse_suns("-90,10") == ((270.0, 10.0),)
    for bad in ("", "0,1", "1,1", "a"):
        with pytest.raises(PovskyError, match="orders"):
            parse_orders(bad)
    with pytest.raises(PovskyError, match="qualities"):
        parse_qualities("draft,best")
    for bad in ("135", "135,-3", "x,y", ";"):
        with pytest.raises(PovskyError, match="suns"):
            parse_suns(bad)
    with pytest.raises(PovskyError, match="partly"):
        ReportOptions(partly_cloudy=1.0)
    assert ReportOptions(qualities=("medium", "draft")).best_quality == "medium"
    assert day_suns(48).shape == (48, 3) and np.all(day_suns(48)[:, 2] > 0)
    suns, bs, labels = negativity_sweep()
    assert suns.shape == (7 * 24 * 3, 3) and len(labels) == bs.size == suns.shape[0]


# --------------------------------------------------------------------------------------------
# the report with the real povray


@pytest.fixture(scope="module")
def tiny_report(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    scene = tmp / "open.pov"
    scene.write_text(OPEN_SCENE)
    options = ReportOptions(orders=(1, 2), qualities=("draft",), suns=SUNS, frames=6,
                            check_frames=2,
                            base=BakeOptions(size=TINY, quality=get_quality("draft"), quiet=True))
    first = run_report(scene, options)
    return scene, options, first


@pytest.mark.povray
def test_report_writes_every_file_and_field(tiny_report):
    scene, options, report = tiny_report
    out = scene.with_name("open.report")
    assert Path(report["out"]) == out
    for name in ("report.md", "report.json", "report.csv", "cases.csv", "error_vs_time.png",
                 "side_by_side_o1.png", "side_by_side_o2.png"):
        assert (out / name).stat().st_size > 0, name
    assert json.loads((out / "report.json").read_text()) == report
    json.dumps(report, allow_nan=False)
    assert report["best_quality"] == "draft" and report["orders"] == [1, 2]
    assert {"platform", "cpu_count"} <= set(report["machine"]) and report["date"]
    assert len(report["rows"]) == 2
    for row in report["rows"]:
        missing = [k for k in ROW_KEYS if k not in row]
        assert not missing, missing
        assert row["images"] == (row["order"] + 1) ** 2 + 1  # sky images + overcast
        assert row["bake_render_seconds"] > 0 and row["direct_seconds"] > 0
        assert 0 < row["compose_seconds_per_frame"] < row["direct_seconds"]
        assert row["day_time_ratio"] == pytest.approx(
            row["day_povsky_seconds"] / row["day_direct_seconds"])
        # the only quality is the reference: no noise, total == same quality
        assert row["noise_rel_rms"] == 0.0 and row["noise_psnr_db"] is None
        assert row["total_rel_rms"] == pytest.approx(row["same_quality_rel_rms"])
    # sun x sky cases for every order, the overcast fit for b = 0 and b = 0.5
    assert len(report["cases"]) == 2 * len(SUNS) * 3
    assert len(report["overcast_fit_cases"]) == 2 * len(SUNS) * 2
    for case in report["cases"]:
        for source in ("linearity", "sky_fit", "total", "same_quality"):
            assert all(f"{source}_{m}" in case for m in METRICS)
        if case["sky"] == "overcast":  # poly:N at b = 0 is the overcast sky itself
            assert case["sky_fit_rel_rms"] == 0.0
    o1, o2 = report["rows"]
    assert o2["clear_sky_fit_rel_rms"] < o1["clear_sky_fit_rel_rms"]  # order 2 fits better
    assert o2["overcast_fit_overcast_rel_rms"] < o1["overcast_fit_overcast_rel_rms"]
    with open(out / "report.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert [int(r["order"]) for r in rows] == [1, 2]
    assert float(rows[0]["linearity_rel_rms"]) == pytest.approx(o1["linearity_rel_rms"])
    text = (out / "report.md").read_text()
    assert text == format_report_md(report)
    assert "linearity" in text and "6-frame speed-up" in text and "v0" in text
    assert "2 CPUs" in text or f"{report['machine']['cpu_count']} CPUs" in text


@pytest.mark.povray
def test_linearity_of_the_tiny_report(tiny_report):
    _, _, report = tiny_report
    errors = [c["linearity_rel_rms"] for c in report["cases"]]
    assert max(errors) <= 1e-3, errors
    # the figures are compare()'s on the images in the bake directory
    for row in report["rows"]:
        assert row["linearity_rel_rms_max"] == max(
            c["linearity_rel_rms"] for c in report["cases"] if c["order"] == row["order"])


@pytest.mark.povray
def test_rerun_renders_nothing_new(tiny_report):
    scene, options, first = tiny_report
    assert first["renders"]["rendered_total"] > 0
    again = run_report(scene, options)
    assert again["renders"]["rendered_total"] == 0
    assert all(b["rendered"] == 0 for b in again["renders"]["bakes"])
    assert all(s["rendered"] == 0 for steps in again["renders"]["direct"].values()
               for s in steps)
    for a, b in zip(first["rows"], again["rows"], strict=True):
        # everything the first run's bake rendered or reused (basis images, and the bake's
        # other passes such as the escape pass) is reused
        assert b["bake_rendered"] == 0
        assert b["bake_reused"] == a["bake_rendered"] + a["bake_reused"] >= a["images"]
        # the bake's cost comes from the image records: the same on a re-run
        assert b["bake_render_seconds"] == a["bake_render_seconds"]
        assert b["direct_seconds"] == a["direct_seconds"]
        for key in ("linearity_rel_rms", "sky_fit_rel_rms", "total_rel_rms",
                    "overcast_fit_rel_rms"):
            assert b[key] == a[key], key


@pytest.mark.povray
def test_overcast_fit_figure_matches_the_images(tiny_report):
    """Spot check: an overcast-fit figure recomputed from the bake's own images."""
    import dataclasses

    from povsky.bake.execute import bake as run_bake
    from povsky.daylight.frames import compass_to_math
    from povsky.sky.weights import image_weights

    scene, options, report = tiny_report
    # re-baking order 2 into the quality's directory renders nothing and rewrites manifest.json
    result = run_bake(scene, dataclasses.replace(options.base, order=2,
                                                 out=Path(report["out"]) / "bakes" / "draft"))
    assert result.timings["rendered"] == 0
    bake = load_bake(result.directory)
    case = next(c for c in report["overcast_fit_cases"] if c["order"] == 2 and c["b"] == 0.0)
    s = compass_to_math(case["azimuth"], case["elevation"])[None]
    basis = bake.load_basis()
    comp = (bake.weights(s, 0.0, 0.0).astype(np.float32) @ basis).reshape(TINY[1], TINY[0], 3)
    keep = [k for k, kind in enumerate(bake.kinds) if kind != "overcast"]
    spec_v0 = dataclasses.replace(bake.spec, overcast_image=False)
    comp_v0 = (image_weights(spec_v0, s, 0.0, 0.0).astype(np.float32) @ basis[keep]).reshape(
        TINY[1], TINY[0], 3)
    assert compare(comp_v0, comp)["rel_rms"] == pytest.approx(case["overcast_fit_rel_rms"],
                                                               rel=1e-6)


@pytest.mark.povray
def test_stability_json_equals_the_stability_module(tiny_report):
    scene, options, report = tiny_report
    out = Path(report["out"])  # the report's bakes are reused
    data = run_stability(out, orders=(1, 2), scene=scene,
                         options=ReportOptions(orders=(2,), qualities=("draft",), suns=SUNS,
                                               base=options.base),
                         poor_order=2)
    saved = json.loads((out / "stability.json").read_text())
    assert saved == data
    assert (out / "stability.md").read_text().startswith("# povsky report --stability")
    table = stability_table(orders=(1, 2))
    assert len(saved["table"]) == len(table)
    for got, want in zip(saved["table"], table, strict=True):
        assert got == json.loads(json.dumps(want))
        rep = basis_report(want["order"], want["directions"], want["fit"], want["sky"])
        for key in ("condition_number", "noise_gain_above_horizon", "noise_gain_sphere",
                    "polynomial_min", "max_residual"):
            assert got[key] == rep[key], key
    assert saved["sweeps"] and all(sw["all_finite"] for sw in saved["sweeps"])
    # the scene part: negativity of the real draft order-2 basis, as composite_negativity says
    (row,) = saved["scene_stability"]
    assert row["order"] == 2 and row["quality"] == "draft"
    bake = load_bake(Path(row["bake"]))
    suns, bs, _ = negativity_sweep()
    want = composite_negativity(bake.load_basis(), bake.weights(suns, bs, 0.0))
    assert row["negativity"] == json.loads(json.dumps(want))
    assert row["sky_visibility"] == sky_visibility(bake.load_basis(), bake.spec)
    assert row == json.loads(json.dumps({"bake": row["bake"], "order": 2, "quality": "draft"}
                                        | scene_stability(bake)))
    # the same negativity is in report.json
    (in_report,) = [s for s in report["scene_stability"] if s["order"] == 2]
    assert in_report["negativity"] == row["negativity"]


@pytest.mark.povray
def test_cli_report_and_stability(tiny_report, tmp_path):
    scene, _, report = tiny_report
    runner = CliRunner()
    result = runner.invoke(main, ["report", str(scene), "--size", "32x24", "--orders", "1,2",
                                  "--qualities", "draft", "--suns", "135,4;250,65", "--frames",
                                  "6", "--check-frames", "2", "--quiet"])
    assert result.exit_code == 0, result.output
    again = json.loads((Path(report["out"]) / "report.json").read_text())
    assert again["renders"]["rendered_total"] == 0
    result = runner.invoke(main, ["report", "--stability", "--orders", "1", "--out",
                                  str(tmp_path / "s"), "--quiet"])
    assert result.exit_code == 0, result.output
    assert "Steering stability" in result.output
    assert json.loads((tmp_path / "s" / "stability.json").read_text())["orders"] == [1]
    result = runner.invoke(main, ["report", str(scene), "--suns", "1,2,3", "--quiet"])
    assert result.exit_code == 2 and "--suns" in result.output
