"""A year hourly (4448 daylight frames) plans without rendering its images and reports its
cost, and its weights are computed, each within a stated memory bound: the peak resident
memory (``ru_maxrss``) of a fresh process stays under :data:`BOUND_MB` (measured: ~180 MB for
the plan, ~190 MB for the weights, of which ~175 MB is importing numpy, scipy and pvlib)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

from povsky import api
from povsky.resources import bundled_scene

pytestmark = pytest.mark.povray

#: The bound (MB) on a fresh process's peak memory for a year's plan and weights at 48x36.
#: Measured 177 MB alone, but once 407 MB for the plan inside the parallel suite (2026-12-17,
#: 4 workers on 2 cores; not reproduced alone, under CPU load or with CI=true): the bound says
#: "a year fits in a small machine's memory", with room for what was seen.
BOUND_MB = 1024
YEAR = {"date_from": "2026-01-01", "date_to": "2026-12-31", "step": 60}

_SCRIPT = r"""
import json, resource, sys
from povsky import api
scene, bake, out = sys.argv[1:4]
year = json.loads(sys.argv[4])
plan = api.plan(scene, size="48x36", out=out, sun=False, **year).to_json()
mid = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
table = api.weights(bake, sky_colour="none", **year)
print(json.dumps({"plan": plan, "plan_mb": mid, "frames": len(table["frames"]),
                  "sky_klux": table["frames"][2000]["sky_horizontal_klux"],
                  "mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


@pytest.fixture(scope="module")
def basis(tmp_path_factory):
    root = tmp_path_factory.mktemp("year")
    scene = root / "interior.pov"
    shutil.copy(bundled_scene("interior.pov"), scene)
    api.bake(scene, size="48x36")  # the complete basis covers every sun
    return scene, root / "interior.povsky"


@pytest.mark.timeout(300)
def test_a_year_plans_and_weighs_in_bounded_memory(basis, tmp_path):
    scene, bake = basis
    proc = subprocess.run([sys.executable, "-c", _SCRIPT, str(scene), str(bake),
                           str(tmp_path / "plan.povsky"), json.dumps(YEAR)],
                          capture_output=True, text=True, timeout=280)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    plan = out["plan"]
    assert plan["request"]["frames"] == 4448 == out["frames"]
    assert plan["request"]["first"].startswith("2026-01-01")
    assert plan["request"]["last"].startswith("2026-12-31")
    est = plan["estimate"]
    assert est["to_render"] == len(plan["images"]) > 0 and est["wall_seconds"] > 0
    assert est["memory"]["fits"]
    # nothing of the plan's images was rendered (only its tiny probes)
    assert not any((tmp_path / "plan.povsky" / "images").glob("sky*.exr"))
    assert out["plan_mb"] < BOUND_MB and out["mb"] < BOUND_MB, out
    assert out["sky_klux"] > 0
