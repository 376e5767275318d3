"""``povsky report BAKE`` in the request's sky: a cloudiness (a number or a CSV of time,b), a
CIE type (``sky_model``) or a weather file's hours, composed from the bake and checked against
direct renders of the same sky + sun, the sky recorded in report.json and report.md (real
povray on the bundled interior at 48x36 draft; a 3-frame day, 1 checked)."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pytest

from povsky import api

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from matrix_fixtures import write_two_day_epw  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
INTERIOR = REPO / "scenes" / "interior.pov"
PLACE = {"lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
DAY = {"date": "2026-06-21", "frames": 3, "check_frames": 1}
#: a composite of the bake's own images against a direct render of the same sky + sun
TOLERANCE = 0.05


@pytest.fixture(scope="module")
def bake(tmp_path_factory) -> Path:
    where = tmp_path_factory.mktemp("skybake")
    shutil.copy(INTERIOR, where / "interior.pov")
    return Path(api.bake(where / "interior.pov", size="48x36", quality="draft").directory)


def _report(bake: Path, out: Path, **sky) -> dict:
    report = api.report(bake, out=str(out), **DAY, **sky)
    saved = json.loads((out / "report.json").read_text())
    assert saved["day"]["sky"] == report["day"]["sky"]
    assert report["day"]["sky"] in (out / "report.md").read_text()
    print(f"{sky}: {report['day']['sky']}: rel RMS max {report['day']['rel_rms_max']:.4f}")
    assert report["day"]["cases"] and report["day"]["rel_rms_max"] <= TOLERANCE, report["day"]
    return report


@pytest.mark.povray
@pytest.mark.timeout(400)
@pytest.mark.parametrize("sky", [{"cloudiness": 0.5}, {"sky_model": "cie:3"},
                                 {"sky_model": "cie:7", "cloudiness": 0.6}])
def test_the_days_sky_is_the_requests(bake, tmp_path, sky):
    report = _report(bake, tmp_path / "r", **PLACE, **sky)
    request = report["day"]["request"]
    assert request.get("cloudiness", 1.0) == sky.get("cloudiness", 1.0)
    assert request.get("sky_model") == sky.get("sky_model")
    if "sky_model" in sky:
        assert sky["sky_model"] in report["day"]["sky"]


@pytest.mark.povray
@pytest.mark.timeout(400)
def test_a_cloudiness_csv_is_the_days_b(bake, tmp_path):
    csv = tmp_path / "b.csv"
    csv.write_text("time,b\n05:00,0.2\n21:00,0.9\n")
    report = _report(bake, tmp_path / "r", **PLACE, cloudiness=str(csv))
    assert report["day"]["request"]["cloudiness"] == str(csv)


@pytest.mark.povray
@pytest.mark.timeout(400)
def test_a_weather_files_hours_are_the_days_skies(bake, tmp_path):
    epw = write_two_day_epw(tmp_path / "june.epw")
    report = _report(bake, tmp_path / "r", weather=str(epw))
    assert report["day"]["request"]["weather"] == str(epw)
    assert "Perez" in report["day"]["sky"]


@pytest.mark.povray
@pytest.mark.parametrize(("sky", "names"), [
    ({"sky_model": "cie:3", "weather": "W"}, ("sky_model", "weather")),
    ({"cloudiness": 0.5, "weather": "W"}, ("cloudiness", "weather"))])
def test_a_sky_with_a_weather_file_is_refused_naming_both(bake, tmp_path, sky, names):
    epw = write_two_day_epw(tmp_path / "june.epw")
    sky = {k: str(epw) if v == "W" else v for k, v in sky.items()}
    with pytest.raises(api.PovskyError) as info:
        api.report(bake, out=str(tmp_path / "r"), **DAY, **sky)
    text = str(info.value)
    assert "\n" not in text and all(n in text for n in names), text


def test_a_scene_report_refuses_the_day_sky_of_a_bake(tmp_path):
    with pytest.raises(api.PovskyError) as info:
        api.report(INTERIOR, out=str(tmp_path / "r"), cloudiness=0.5)
    assert "cloudiness" in str(info.value) and "bake directory" in str(info.value)
