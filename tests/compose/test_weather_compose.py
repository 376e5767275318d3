"""A weather file's day composed from one bake (povsky.daylight.weathersky, bake.skyplan,
anysky): a small EPW with a clear, an overcast (DNI = 0) and a night hour; each frame's Perez
sky and beam against a direct render of that exact sky and sun."""

from __future__ import annotations

import numpy as np
import pytest
from weather_files import epw_record, write_epw

from povsky import api
from povsky.bake.bakedir import load_bake
from povsky.bake.baker import render_light
from povsky.bake.context import BakeOptions
from povsky.bake.execute import execute_plan
from povsky.bake.plan import make_plan
from povsky.bake.request import Request
from povsky.compose.outputs import SunLayer
from povsky.compose.weathersky import colour_share, weather_day
from povsky.errors import ParameterError
from povsky.images import read_exr
from povsky.pov.lights import direct_light
from povsky.pov.quality import get_quality

SCENE = """#version 3.7;
global_settings { assumed_gamma 1.0 radiosity { count 10 } }
camera { location <0, 1.2, -3> look_at <0, 0.9, 0> angle 70 }
sky_sphere { pigment { rgb <0.3, 0.5, 1> } }
plane { y, 0 pigment { rgb 0.6 } finish { diffuse 0.8 } }
box { <-0.8, 0, -0.2>, <-0.2, 1.1, 0.4> pigment { rgb <0.9, 0.3, 0.2> } }
sphere { <0.5, 0.45, 0>, 0.45 pigment { rgb <0.3, 0.8, 0.4> } }
"""


def _hour(h: int) -> tuple[float, float]:
    """(DNI, DHI) of hour label h (hour ending, EST): clear 6-12, overcast 13-20, else night."""
    if 6 <= h <= 12:
        return 750.0, 90.0
    if 13 <= h <= 20:
        return 0.0, 260.0
    return 0.0, 0.0


@pytest.fixture(scope="module")
def epw(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("weather")
    recs = [epw_record(6, d, h, *_hour(h)) for d in (21, 22) for h in range(1, 25)]
    return write_epw(tmp / "day.epw", recs)


def _day(epw):
    # 10:00 clear, 16:00 overcast, 22:00 night (standard time of the file's site, 40 N 75 W)
    return weather_day(epw, "2026-06-21", "10:00", "22:00", 360.0, keep_night=True)


def test_weather_day_has_a_sky_and_a_beam_per_frame(epw):
    day = _day(epw)
    assert len(day) == 3
    assert day.beam[0] > 50 and day.beam[1] == 0 and day.beam[2] == 0  # klux; DNI = 0: none
    assert list(day.b) == [1.0, 0.0, 0.0]  # b only switches the sun pass
    s = day.skies
    assert s.scales[0, 0] > 0 and s.scales[1, 0] > 0 and s.scales[2, 0] == 0  # night: no sky
    assert np.all(s.scales[:, 1] == 0)
    assert s.colour[0] > s.colour[1] and s.colour[1] == pytest.approx(0.0, abs=0.05)
    np.testing.assert_allclose(colour_share([1.0, 6.2, 12.0]), [0.0, 1.0, 1.0])
    # the frame's sky is the Perez luminance, absolute (kcd/m^2), at the zenith
    f = day.weather[0]
    from povsky.sky.anysky import frame_targets

    t, _, _ = frame_targets(s.subset(slice(0, 1)), day.suns[:1], 1.0, np.array([[0, 0, 1.0]]))
    assert t[0, 0] == pytest.approx(f.sky.zenith_luminance, rel=1e-9)


def test_cloudiness_with_a_weather_file_is_refused(epw, tmp_path):
    scene = tmp_path / "open.pov"
    scene.write_text(SCENE)
    with pytest.raises(ParameterError) as info:  # before anything renders
        api.plan(scene, weather=str(epw), cloudiness=0.5, date="2026-06-21")
    assert info.value.parameter == "cloudiness"
    with pytest.raises(ParameterError) as info:
        api.plan(scene, weather=str(tmp_path / "none.epw"), date="2026-06-21")
    assert info.value.parameter == "weather"


@pytest.fixture(scope="module")
def bake(epw, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("weatherbake")
    scene = tmp / "open.pov"
    scene.write_text(SCENE)
    day = _day(epw)
    options = BakeOptions(size=(48, 36), quality=get_quality("draft"), out=tmp / "bake",
                          quiet=True, jobs=2)
    plan = make_plan(scene, options, Request.from_timeline(day), probe=False, sun=True,
                     sun_key_spacing=15.0)
    return scene, options, day, plan, load_bake(execute_plan(plan).directory)


@pytest.mark.povray
@pytest.mark.timeout(600)
def test_a_clear_an_overcast_and_a_night_hour_compose_like_direct_renders(bake):
    scene, options, day, plan, bake_ = bake
    assert plan.frame_skies is not None and plan.frame_skies["frames_outside"] == 0
    assert plan.sun.n_direct == 1  # DNI = 0 and the night: no direct-sun image
    w, errors = bake_.frame_sky_weights(day.suns, day.b, day.skies)
    assert errors["illuminance"][:2].max() <= 0.02
    assert np.all(w[2] == 0)  # the night frame: nothing
    layer = SunLayer(bake_, day.suns, day.b, "none", day.beam)
    assert layer.files[0] is not None and layer.files[1] is None and layer.files[2] is None
    basis, wj = layer.join(bake_.load_basis(), w)
    from povsky.compose.exactsky import ExactSkyLayer

    sky_layer = ExactSkyLayer.make(bake_, day.suns, day.b, True, skies=day.skies, weights=w)
    for i in (0, 1):
        img = wj[i].astype(np.float32) @ basis
        for part in (layer.direct(i), sky_layer.image(i) if sky_layer else None):
            if part is not None:
                img = img + part
        cie = day.skies.sky(i)
        light = direct_light(cie, None, day.suns[i], float(day.skies.scales[i, 0]), 0.0,
                             beam_colour=float(day.beam[i]) / np.pi)
        path, _ = render_light(scene, options, light)
        exact = read_exr(path).reshape(-1)
        rel = np.linalg.norm(img - exact) / np.linalg.norm(exact)
        assert rel < 0.03, (i, rel)


@pytest.mark.povray
def test_a_clear_and_an_overcast_hour_compose_in_colour_like_coloured_direct_renders(bake):
    """The frames' colour (Preetham times the colour share, the coloured beam) drawn by a
    direct render (``direct_frame_light``) as the compositor claims it: the clear hour's sky
    at a partial share, the overcast hour's about neutral."""
    from povsky.bake.direct import direct_frame_light
    from povsky.compose.exactsky import ExactSkyLayer
    from povsky.sky.anysky import FrameSkies

    scene, options, day, plan, bake_ = bake
    own = day.skies.shares()
    assert own[0] == 1.0 and own[1] < 0.05  # clear: the full colour; overcast: about neutral
    # the clear hour at a partial share (as a hazier hour's), to draw 1 + w (g - 1)
    shares = np.array([0.6, own[1], own[2]])
    skies = FrameSkies(day.skies.skies, day.skies.index, day.skies.scales, shares)
    w, errors = bake_.frame_sky_weights(day.suns, day.b, skies, colour=True)
    assert w.shape[1] == 3 and errors["illuminance"][:2].max() <= 0.02
    layer = SunLayer(bake_, day.suns, day.b, "preetham", day.beam)
    basis, wj = layer.join(bake_.load_basis(), w)
    sky_layer = ExactSkyLayer.make(bake_, day.suns, day.b, True, skies=skies, weights=w)
    for i in (0, 1):
        img = np.stack([wj[i, c].astype(np.float32) @ basis.reshape(basis.shape[0], -1, 3)[
            :, :, c] for c in range(3)], axis=-1).reshape(-1)
        for part in (layer.direct(i), sky_layer.image(i) if sky_layer else None):
            if part is not None:
                img = img + part
        light = direct_frame_light(skies, i, day.suns[i], beam=float(day.beam[i]),
                                   sky_colour="preetham", turbidity=bake_.spec.turbidity)
        if i == 0:
            assert light.to_dict()["sky_colour"]["share"] == pytest.approx(0.6)
        path, _ = render_light(scene, options, light)
        exact = read_exr(path).reshape(-1)
        rel = np.linalg.norm(img - exact) / np.linalg.norm(exact)
        assert rel < 0.03, (i, rel)
        # and in colour: the composite's blue/red balance is the direct render's
        ratio = img.reshape(-1, 3).sum(0) / exact.reshape(-1, 3).sum(0)
        np.testing.assert_allclose(ratio, ratio.mean(), rtol=0.02)
        # where the camera sees only sky the composite is the exact sky, whatever the weights
        pure = sky_layer.index[sky_layer.pure]
        a, e = img.reshape(-1, 3)[pure], exact.reshape(-1, 3)[pure]
        sky_rel = np.linalg.norm(a - e) / np.linalg.norm(e)
        assert pure.size > 100 and sky_rel < 1e-3, (i, sky_rel)


@pytest.mark.povray
def test_still_and_weights_of_a_weather_hour(bake, epw, tmp_path):
    """``still --weather --time`` and ``weights --weather`` use the file's sky and beam."""
    scene, options, day, plan, bake_ = bake
    where = dict(weather=str(epw), date="2026-06-21")
    info = api.still(bake_.path, output=tmp_path / "clear.exr", time="10:00",
                     sky_colour="none", **where)
    assert info["sky_model"] == "perez" and info["sun"]
    assert info["sun_normal_klux"] == pytest.approx(float(day.beam[0]), rel=1e-6)
    assert info["sky_fit_error"]["illuminance"] <= 0.02
    dark = api.still(bake_.path, output=tmp_path / "grey.exr", time="16:00", **where)
    assert dark["sky_model"] == "perez" and dark["sun_normal_klux"] == 0.0
    table = api.weights(bake_.path, start="10:00", end="16:00", step=360, sky_colour="none",
                        **where)
    assert table["sky_model"] == "perez" and "Perez" in table["illuminance"]["model"]
    first, second = table["frames"]
    assert first["sun_normal_klux"] == pytest.approx(float(day.beam[0]), rel=1e-4)
    assert second["sun_normal_klux"] == 0.0 and second["sky_horizontal_klux"] > 0
    assert first["sky_fit_error"]["illuminance"] <= 0.02
    with pytest.raises(ParameterError) as err:
        api.still(bake_.path, output=tmp_path / "x.exr", time="10:00", sky_model="cie:3",
                  **where)
    assert err.value.parameter == "sky_model"
