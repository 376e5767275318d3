"""``povsky report`` with the sun as an error source, and its ``--no-sun`` baseline, with the
real povray on the bundled interior at 48x36 draft (one order, one sun through the south
window)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from povsky.bake.context import BakeOptions
from povsky.cli import main
from povsky.daylight.frames import compass_to_math
from povsky.daylight.sunpath import interpolation_weights
from povsky.errors import PovskyError
from povsky.metrics import compare
from povsky.pov.quality import get_quality
from povsky.report.markdown import format_report_md
from povsky.report.options import METRICS, ReportOptions
from povsky.report.run import run_report
from povsky.report.sun import SUN_SOURCES, key_suns, lit_suns, sun_skies

REPO = Path(__file__).resolve().parents[2]
INTERIOR = REPO / "scenes" / "interior.pov"
SIZE = (48, 36)
SUN = (200.0, 35.0)  # south-south-west: the beam falls through the south window


def _options(out: Path, **kw) -> ReportOptions:
    return ReportOptions(orders=(1,), qualities=("draft",), suns=(SUN,), out=out,
                         base=BakeOptions(size=SIZE, quality=get_quality("draft"), quiet=True),
                         frames=6, check_frames=2, **kw)


def _sun_keys(report: dict) -> list[str]:
    """Every key of the report that the sun adds (top level, rows, renders)."""
    keys = [k for k in report if "sun" in k and k not in ("suns",)]
    keys += [k for row in report["rows"] for k in row if "sun" in k]
    keys += [k for k in report["renders"] if k == "sun"]
    return keys


# --------------------------------------------------------------------------------------------
# without povray


def test_keys_sit_half_a_spacing_either_side_on_the_elevation_circle():
    for az, el in ((200.0, 35.0), (135.0, 4.0), (250.0, 65.0), (10.0, 0.0)):
        before, after = key_suns((az, el), 15.0)
        assert before[1] == after[1] == el
        # 7.5 deg of arc along the elevation circle either side
        for key, sign in ((before, -1), (after, 1)):
            d = ((key[0] - az + 180.0) % 360.0 - 180.0) * sign
            assert d * math.cos(math.radians(el)) == pytest.approx(7.5)
        keys = np.array([compass_to_math(*before), compass_to_math(*after)])
        w, _ = interpolation_weights(keys, compass_to_math(az, el)[None])
        assert w[0] == pytest.approx([0.5, 0.5])  # the midpoint: the worst place
    # near the zenith the circle is short: the keys stay a quarter turn apart
    before, after = key_suns((0.0, 89.5), 15.0)
    assert (before[0], after[0]) == (270.0, 90.0)


def test_only_suns_and_skies_with_a_beam():
    options = ReportOptions(suns=((100.0, 0.0), (200.0, 35.0)))
    assert lit_suns(options) == [1]  # a sun on the horizon has no beam
    assert [b for _, b in sun_skies(options)] == [1.0, 0.5]  # overcast b = 0: none
    with pytest.raises(PovskyError, match="sun_key_spacing"):
        ReportOptions(sun_key_spacing=0.0)


# --------------------------------------------------------------------------------------------
# with the real povray


@pytest.fixture(scope="module")
def sun_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("sunreport") / "r"
    options = _options(out)
    return out, options, run_report(INTERIOR, options)


@pytest.mark.povray
def test_sun_rows_exist_with_plausible_values(sun_report):
    out, _, report = sun_report
    (row,) = report["rows"]
    for source in SUN_SOURCES + ("sun_noise",):
        assert all(f"{source}_{m}" in row for m in METRICS), source
    assert 0 < row["sun_interp_rel_rms"] < 0.2
    assert row["sun_linearity_rel_rms"] <= 0.05
    # the beam is exact: with the sun the polynomial sky's misfit is a smaller share
    assert 0 < row["sun_sky_fit_rel_rms"] < row["sun_sky_fit_sky_only_rel_rms"]
    assert row["sun_noise_rel_rms"] == 0.0  # one quality: it is its own reference
    assert row["sun_total_rel_rms"] == pytest.approx(row["sun_same_quality_rel_rms"])
    # D at the sun, T and B at two keys and at the sun
    assert row["sun_renders"] == 7 and row["sun_render_seconds"] > 0
    assert row["sun_direct_seconds_per_frame"] > 0
    assert not any(k.startswith("sun_day") for k in row)  # the day is the planned day's
    assert report["sun"]["key_spacing_deg"] == 15.0
    # one case per sky with a beam; the overcast sky (b = 0) has none
    assert sorted(c["b"] for c in report["sun_cases"]) == [0.5, 1.0]
    assert sorted(c["b"] for c in report["sun_noise_cases"]) == [0.5, 1.0]
    assert len(report["cases"]) == 3  # the sky-only cases are all still there
    for case in report["sun_cases"]:
        assert case["key_weights"] == pytest.approx([0.5, 0.5])
        # the sky-only sky fit of the same case, side by side
        sky = next(c for c in report["cases"] if c["b"] == case["b"])
        assert case["sun_sky_fit_sky_only_rel_rms"] == sky["sky_fit_rel_rms"]
    text = (out / "report.md").read_text()
    assert text == format_report_md(report)
    for label in ("## With the sun", "sky fit, with the sun", "sky fit, without the sun",
                  "sun: bounced-light interpolation", "### Time with the sun"):
        assert label in text, label
    assert json.loads((out / "report.json").read_text()) == report


@pytest.mark.povray
def test_sun_figures_are_the_images(sun_report):
    """The clear sky's sun_interp and sun_linearity recomputed from the bake directory."""
    from povsky.bake.bakedir import load_bake
    from povsky.bake.context import prepare
    from povsky.bake.direct import direct_sky_light
    from povsky.daylight.photometry import beam_colour
    from povsky.images import read_exr
    from povsky.pov.lights import sun_light
    from povsky.report.common import quality_options

    out, options, report = sun_report
    bake_options = quality_options(options, out, "draft", 1)
    ctx = prepare(INTERIOR, bake_options)

    def image(light):
        record = json.loads(ctx.record_path(ctx.key(light)).read_text())
        return read_exr(ctx.directory / record["file"])

    def bounce(az, el):
        v = compass_to_math(az, el)
        return image(sun_light(v, kind="sun-total")) - image(sun_light(v, kind="sun-bare"))

    c = float(beam_colour(SUN[1], 1.0))
    at = bounce(*SUN)
    interp = 0.5 * (bounce(*key_suns(SUN, 15.0)[0]) + bounce(*key_suns(SUN, 15.0)[1]))
    truth = image(direct_sky_light(bake_options, "clear", SUN, 1.0, with_sun=True))
    case = next(x for x in report["sun_cases"] if x["b"] == 1.0)
    diff = (c * (interp - at)).astype(float)
    got = np.sqrt(np.mean(diff ** 2) / np.mean(truth.astype(float) ** 2))
    assert got == pytest.approx(case["sun_interp_rel_rms"], rel=1e-4)
    bake = load_bake(out / "bakes" / "draft")
    s = compass_to_math(*SUN)[None]
    sky = (bake.weights(s, 1.0, 0.0).astype(np.float32) @ bake.load_basis()).reshape(
        SIZE[1], SIZE[0], 3)
    poly = image(direct_sky_light(bake_options, "poly:1", SUN, 1.0, with_sun=True))
    comp = sky + c * (image(sun_light(s[0], kind="sun")) + at)
    assert compare(comp, poly)["rel_rms"] == pytest.approx(case["sun_linearity_rel_rms"],
                                                           rel=1e-3, abs=1e-6)


@pytest.mark.povray
def test_second_run_renders_nothing(sun_report):
    _, options, first = sun_report
    assert first["renders"]["rendered_total"] > 0
    again = run_report(INTERIOR, options)
    assert again["renders"]["rendered_total"] == 0
    assert all(s["rendered"] == 0 for steps in again["renders"]["sun"].values()
               for s in steps)
    for key in ("sun_interp_rel_rms", "sun_linearity_rel_rms", "sun_total_rel_rms",
                "sun_render_seconds", "sun_direct_seconds_per_frame"):
        assert again["rows"][0][key] == first["rows"][0][key], key
    # the planned day's measured seconds are reused with its images
    for v, w in zip(again["day"]["variants"], first["day"]["variants"], strict=True):
        assert v["timings_reused"] and not w["timings_reused"]
        for key in ("plan_seconds", "bake_seconds", "direct_seconds", "rel_rms"):
            assert v[key] == w[key], key


@pytest.mark.povray
def test_no_sun_is_the_sky_only_report(sun_report):
    out, options, with_sun = sun_report
    import dataclasses

    report = run_report(INTERIOR, dataclasses.replace(options, sun=False))
    assert report["renders"]["rendered_total"] == 0  # the sky's images are all there
    assert _sun_keys(report) == []
    assert "With the sun" not in (out / "report.md").read_text()
    header = (out / "cases.csv").read_text().splitlines()[0].split(",")
    assert [k for k in header if "sun" in k] == ["sun"]  # the sun's index of a case only
    (row,), (row_sun,) = report["rows"], with_sun["rows"]
    assert set(row) == {k for k in row_sun if "sun" not in k}
    for key in ("linearity_rel_rms", "sky_fit_rel_rms", "total_rel_rms",
                "overcast_fit_rel_rms", "bake_render_seconds"):
        assert row[key] == row_sun[key], key
    assert report["cases"] == with_sun["cases"]


@pytest.mark.povray
def test_cli_sun_key_spacing(sun_report):
    """A wider key spacing renders only its keys and interpolates worse at the midpoint."""
    out, _, first = sun_report
    result = CliRunner().invoke(main, [
        "report", str(INTERIOR), "--size", "48x36", "--orders", "1", "--qualities", "draft",
        "--suns", f"{SUN[0]:g},{SUN[1]:g}", "--sun-key-spacing", "90", "--out", str(out),
        "--frames", "6", "--check-frames", "2", "--quiet"])
    assert result.exit_code == 0, result.output
    report = json.loads((out / "report.json").read_text())
    assert report["sun"]["key_spacing_deg"] == 90.0
    assert report["renders"]["rendered_total"] == 4  # T and B at the two new keys
    # (at draft the 15 deg keys' error is partly the radiosity renders' own noise)
    assert (report["rows"][0]["sun_interp_rel_rms"]
            > 1.5 * first["rows"][0]["sun_interp_rel_rms"])
    result = CliRunner().invoke(main, [
        "report", str(INTERIOR), "--size", "48x36", "--orders", "1", "--qualities", "draft",
        "--suns", f"{SUN[0]:g},{SUN[1]:g}", "--no-sun", "--out", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    assert _sun_keys(json.loads((out / "report.json").read_text())) == []
