"""``weights`` on a key-time bake renders what its table needs into the bake (the overcast
image of b < 1, the direct sun of times between the day's frames), as ``still`` does;
``render=False`` refuses naming the flag and renders nothing (real povray on the bundled
interior at 48x36 draft: June's key times, a frame each 2 h)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from povsky import api

REPO = Path(__file__).resolve().parents[2]
INTERIOR = REPO / "scenes" / "interior.pov"
PLACE = {"date": "2026-06-21", "lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
#: 10:00 to 14:00 hourly at b = 0.5: 11:00 and 13:00 lie between the bake's frames.
DAY = {**PLACE, "start": "10:00", "end": "14:00", "step": 60, "cloudiness": 0.5}


def _renders(bake: Path) -> int:
    return len(list((bake / "logs").glob("*.log")))


@pytest.mark.povray
@pytest.mark.timeout(400)
def test_weights_of_a_keytime_bake_render_what_the_table_needs(tmp_path):
    shutil.copy(INTERIOR, tmp_path / "interior.pov")
    bake = Path(api.bake(tmp_path / "interior.pov", size="48x36", quality="draft",
                         basis="keytimes", step=120, **PLACE).directory)
    before = _renders(bake)
    with pytest.raises(api.PovskyError) as info:
        api.weights(bake, render=False, **DAY)
    assert re.search(r"render=False", str(info.value)), info.value
    assert _renders(bake) == before
    table = api.weights(bake, **DAY)
    assert len(table["frames"]) == 5
    for frame in table["frames"]:
        assert frame["served"] is True, frame.get("note")
    assert _renders(bake) > before  # the overcast image and the in-between direct suns
    after = _renders(bake)
    again = api.weights(bake, render=False, **DAY)  # stored now: nothing to render
    assert [f["served"] for f in again["frames"]] == [True] * 5
    assert _renders(bake) == after
