"""CIE overcast types (1-5) are overcast skies: no sun beam and the overcast zenith luminance,
whatever the cloudiness b; and a CIE --sky-model beside --weather is refused (the weather
file's Perez sky decides each frame's sky)."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner
from synthetic import make_bake
from weather_files import epw_record, write_epw

from povsky.api import settings
from povsky.cli import main
from povsky.errors import ParameterError


def _run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def _epw(tmp_path: Path) -> Path:
    recs = [epw_record(6, 21, h, dni=500.0, dhi=120.0) for h in range(1, 25)]
    return write_epw(tmp_path / "site.epw", recs)


@pytest.fixture(scope="module")
def bake_dir(tmp_path_factory) -> Path:
    directory, _ = make_bake(tmp_path_factory.mktemp("bake"))
    return directory


# --- --sky-model with --weather ----------------------------------------------------------------


def test_a_cie_sky_model_with_a_weather_file_is_refused_naming_both(bake_dir, tmp_path):
    result = _run("weights", str(bake_dir), "--weather", str(_epw(tmp_path)), "--date",
                  "2026-06-21", "--start", "09:00", "--end", "15:00", "--step", "60",
                  "--sky-model", "cie:3", "--json")
    assert result.exit_code == 2, result.output
    line = result.stderr.strip()
    assert line.startswith("povsky: error: --sky-model:"), line
    assert "--weather" in line and "Perez" in line and "Traceback" not in result.output
    assert len(line.splitlines()) == 1


def test_the_default_sky_model_with_a_weather_file_is_fine():
    settings.check_sky_with_weather("cie:12", "site.epw")
    settings.check_sky_with_weather("clear", "site.epw")
    settings.check_sky_with_weather(None, "site.epw")
    settings.check_sky_with_weather("cie:3", None)


def test_the_library_refuses_a_cie_sky_model_with_weather_for_a_plan(tmp_path):
    from povsky import api

    with pytest.raises(ParameterError) as info:
        api.plan(tmp_path / "scene.pov", weather=str(tmp_path / "site.epw"), sky_model="cie:3")
    assert info.value.parameter == "sky_model"
    assert "weather" in str(info.value)
