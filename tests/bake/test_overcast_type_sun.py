"""A bake in an overcast CIE type (1-5: no beam whatever b) plans no sun renders and says
why; the clear sky's plan keeps its sun pass.  (They were planned and weighted 0.)"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from povsky.bake.context import BakeOptions
from povsky.bake.plan import make_plan
from povsky.bake.request import Request
from povsky.bake.sun import plan_sun
from povsky.daylight.frames import compass_to_math
from povsky.daylight.timeline import build_timeline
from povsky.sky.models import parse_sky_model

ROOM = Path(__file__).resolve().parents[1] / "scenes" / "basic" / "room.pov"
SUNS = np.array([compass_to_math(az, el) for az, el in [(120, 20), (180, 55), (250, 10)]])


@pytest.mark.parametrize("model", ["cie:1", "cie:3", "cie:5"])
def test_an_overcast_type_has_no_sun_renders(model):
    plan = plan_sun(SUNS, 1.0, sky=parse_sky_model(model))
    assert not plan.lit.any() and len(plan.key_suns) == 0
    assert any("overcast CIE type" in e["reason"] and e["images"] == 3 for e in plan.left_out)


@pytest.mark.parametrize("model", ["cie:6", "cie:12", None])
def test_other_types_keep_the_sun(model):
    plan = plan_sun(SUNS, 1.0, sky=None if model is None else parse_sky_model(model))
    assert plan.lit.all() and len(plan.key_suns) > 0


@pytest.mark.povray
def test_an_overcast_type_bake_plans_no_sun_pass(tmp_path):
    timeline = build_timeline("2026-06-21", 39.95, -75.19, "America/New_York", "09:00",
                              "15:00", 60, 1.0, False)
    options = BakeOptions(size=(48, 36), out=tmp_path / "b", quiet=True, sky="cie:3")
    plan = make_plan(ROOM, options, Request.from_timeline(timeline), sun=True, probe=False)
    assert plan.sun is not None and not plan.sun.lit.any()
    assert "overcast CIE type" in plan.format()
    assert plan.estimate["sun"]["direct_frames"] == 0 and plan.estimate["sun"]["keys"] == 0
