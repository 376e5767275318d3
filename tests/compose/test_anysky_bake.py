"""A frame of another CIE sky composed from a real bake (its own sky images), against a
direct render of that exact sky (povsky.sky.anysky, Bake.frame_sky_weights, exactsky)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from povsky import api
from povsky.bake.bakedir import load_bake
from povsky.bake.baker import render_light
from povsky.bake.context import BakeOptions
from povsky.bake.direct import direct_sky_light
from povsky.bake.execute import execute_plan
from povsky.bake.plan import make_plan
from povsky.bake.request import Request
from povsky.compose.exactsky import ExactSkyLayer
from povsky.daylight.frames import compass_to_math
from povsky.errors import ParameterError
from povsky.images import read_exr
from povsky.pov.quality import get_quality
from povsky.sky.anysky import parse_frame_skies

REPO = Path(__file__).resolve().parents[2]
SUNS = ((120, 25), (200, 50))


@pytest.fixture(scope="module")
def bake(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("anysky")
    suns = np.array([compass_to_math(a, e) for a, e in SUNS])
    options = BakeOptions(size=(48, 36), quality=get_quality("draft"), out=tmp / "bake",
                          quiet=True, jobs=2)
    result = execute_plan(make_plan(REPO / "scenes" / "outdoor.pov", options,
                                    Request(suns, 1.0), probe=False, sun=False, full=True))
    return suns, options, load_bake(result.directory)


def _composite(bake_, suns, model):
    skies = parse_frame_skies(model, len(suns))
    w, errors = bake_.frame_sky_weights(suns, 1.0, skies)
    img = w.astype(np.float32) @ bake_.load_basis()
    layer = ExactSkyLayer.make(bake_, suns, np.ones(len(suns)), True, skies=skies, weights=w)
    return [img[i] + (layer.image(i) if layer.image(i) is not None else 0)
            for i in range(len(suns))], errors


@pytest.mark.povray
@pytest.mark.timeout(600)
def test_a_cie_3_and_a_cie_15_frame_compose_from_a_cie_12_bake(bake):
    suns, options, bake_ = bake
    assert bake_.spec.sky.name.startswith("CIE 12")
    for model, limit in (("cie:3", 0.03), ("cie:15", 0.05)):
        frames, errors = _composite(bake_, suns, model)
        assert errors["illuminance"].max() < 0.025
        for i, (az, el) in enumerate(SUNS):
            path, _ = render_light(REPO / "scenes" / "outdoor.pov", options,
                                   direct_sky_light(options, model, (az, el), 1.0))
            exact = read_exr(path).reshape(-1)
            rel = np.linalg.norm(frames[i] - exact) / np.linalg.norm(exact)
            # the bake's own sky composes as before: a CIE 3 frame is not the CIE 12 one
            own = bake_.weights(suns[i:i + 1], 1.0).astype(np.float32) @ bake_.load_basis()
            assert np.linalg.norm(own[0] - exact) / np.linalg.norm(exact) > 2 * rel or \
                model == "cie:15"
            assert rel < limit, (model, i, rel)


def test_bad_sky_model_names_the_parameter(tmp_path):
    with pytest.raises(ParameterError) as info:
        api.still(tmp_path / "nowhere", output=tmp_path / "x.png", sun="180,40",
                  sky_model="cie:99")
    assert info.value.parameter == "sky_model"
    with pytest.raises(ParameterError) as info:
        api.weights(tmp_path / "nowhere", sky_model="perez")
    assert info.value.parameter == "sky_model"
