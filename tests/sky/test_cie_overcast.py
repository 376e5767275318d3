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


# --- the CIE overcast types: no beam, the overcast zenith luminance ------------------------------

import math  # noqa: E402

import numpy as np  # noqa: E402
from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from scipy.integrate import quad  # noqa: E402

from povsky.daylight.photometry import beam_colour, beam_normal_illuminance  # noqa: E402
from povsky.sky.illuminance import horizontal_illuminance  # noqa: E402
from povsky.sky.models import (  # noqa: E402
    CIE_SKIES,
    gradation,
    indicatrix,
    zenith_luminance_clear,
    zenith_luminance_overcast,
)
from povsky.sky.scales import sky_scales  # noqa: E402


def _sun(el_deg: float, az_deg: float = 30.0) -> np.ndarray:
    e, a = math.radians(el_deg), math.radians(az_deg)
    return np.array([[math.cos(e) * math.sin(a), math.cos(e) * math.cos(a), math.sin(e)]])


def _zenith(sky, s, b) -> float:
    clear, overcast = sky_scales(sky, s, b)
    own = clear[0] * gradation(sky, 1.0) * indicatrix(sky, s[0, 2])
    return float(own + overcast[0])  # (1 + 2 u_z) / 3 = 1 at the zenith


@given(st.sampled_from([1, 2, 3, 4, 5]), st.floats(0.5, 89.5), st.floats(0.0, 1.0))
def test_an_overcast_type_has_the_overcast_zenith_and_no_beam_whatever_b(kind, el, b):
    sky = CIE_SKIES[kind]
    assert sky.overcast
    assert _zenith(sky, _sun(el), b) == pytest.approx(float(zenith_luminance_overcast(el)),
                                                      rel=1e-9)
    assert float(beam_normal_illuminance(el, b, sky)) == 0.0
    assert float(beam_colour(el, b, sky)) == 0.0


@given(st.integers(6, 15), st.floats(0.5, 84.0), st.floats(0.01, 1.0))
def test_partly_cloudy_and_clear_types_keep_the_clear_zenith_and_the_beam(kind, el, b):
    sky = CIE_SKIES[kind]
    assert not sky.overcast
    want = b * float(zenith_luminance_clear(el)) + (1 - b) * float(zenith_luminance_overcast(el))
    assert _zenith(sky, _sun(el), b) == pytest.approx(want, rel=1e-9)
    assert float(beam_normal_illuminance(el, b, sky)) == pytest.approx(
        float(beam_normal_illuminance(el, b)), rel=1e-12) and float(
        beam_normal_illuminance(el, b)) > 0


def _cie1_horizontal_klux(el: float) -> float:
    """CIE type 1 (a = 4, b = -0.7, uniform in azimuth) over the sky: the overcast zenith
    luminance times 2 pi int phi(Z)/phi(0) cos Z sin Z dZ, by quadrature."""
    phi0 = 1.0 + 4.0 * math.exp(-0.7)
    ratio, _ = quad(lambda z: (1.0 + 4.0 * math.exp(-0.7 / math.cos(z))) / phi0
                    * math.cos(z) * math.sin(z), 0.0, math.pi / 2 - 1e-12)
    return float(zenith_luminance_overcast(el)) * 2.0 * math.pi * ratio


@pytest.mark.parametrize("el", [10.0, 40.0, 70.0])
def test_cie1_at_b1_lights_the_ground_as_the_overcast_sky_alone(el):
    got = float(horizontal_illuminance(CIE_SKIES[1], _sun(el), 1.0)[0])
    assert got == pytest.approx(_cie1_horizontal_klux(el), rel=1e-3)


def test_weights_of_cie1_have_no_beam_and_the_overcast_illuminance(bake_dir):
    from povsky import api

    table = api.weights(bake_dir, sky_model="cie:1", date="2026-06-21", start="09:00",
                        end="15:00", step=120, sky_colour="none")
    frames = table["frames"]
    assert frames
    for frame in frames:
        el = float(frame["elevation"])
        assert frame["sun_normal_klux"] == 0.0
        assert frame["sky_horizontal_klux"] == pytest.approx(_cie1_horizontal_klux(el),
                                                             rel=2e-3, abs=1e-3)
