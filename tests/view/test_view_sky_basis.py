"""The view's extension of a day asks for the steerable basis: a date whose key-time day is
stored (which composes its own frames only, not the page's any time on the GPU) gets the
steerable sky basis rendered for it, and the page's day is then served (it used to stay
approximate: the extension found the key-time day, said the date served and rendered
nothing)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from povsky import api
from povsky.bake.manifest import holds
from povsky.resources import bundled_scene

PLACE = {"lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
JUNE, DECEMBER = "2026-06-21", "2026-12-21"


def _get(server, path: str, method: str = "GET"):
    status, _, body = server.route(method, path, "127.0.0.1", "127.0.0.1")
    return status, json.loads(body)


@pytest.mark.povray
@pytest.mark.timeout(600)
def test_a_date_with_a_stored_key_time_day_gets_the_steerable_basis(tmp_path):
    if shutil.which("povray") is None:
        pytest.skip("POV-Ray is not installed (make setup installs it)")
    scene = tmp_path / "interior.pov"
    shutil.copy(bundled_scene(), scene)
    for date in (JUNE, DECEMBER):  # two key-time days in one directory
        bake = Path(api.bake(scene, size="48x36", quality="draft", step=60,
                             basis="keytimes", date=date, **PLACE).directory)
    assert holds(bake)["keytime_days"] == [JUNE, DECEMBER]
    server = api.view(bake, wait=False, date=JUNE, **PLACE)  # June's steerable basis added
    try:
        _, day = _get(server, f"/api/day?date={DECEMBER}&b=1")
        assert day["served"] is False  # the steerable basis is June's
        status, st = _get(server, f"/api/extend?date={DECEMBER}&b=1", "POST")
        assert status == 200 and st["state"] in ("waiting", "rendering"), st
        done = server.extensions.wait(st["key"], 400)
        assert done["state"] == "done", done
        _, day = _get(server, f"/api/day?date={DECEMBER}&b=1")
        assert day["served"] is True, day.get("error_estimate")
    finally:
        server.close()
    assert holds(bake)["keytime_days"] == [JUNE, DECEMBER]  # kept
