"""A scene report re-run into the same ``out`` on another date, then on the first again: each
run re-measures its day in the report's own day directories, which stay povsky's (real povray
on the bundled interior at 48x36 draft, one order, one sun, a 3-frame day, 1 checked)."""

from __future__ import annotations

from pathlib import Path

import pytest

from povsky import api
from povsky.bake.bakedir import MARKER

REPO = Path(__file__).resolve().parents[2]
INTERIOR = REPO / "scenes" / "interior.pov"
TINY = {"size": "48x36", "orders": "2", "qualities": "draft", "suns": "200,35", "frames": 3,
        "check_frames": 1}


@pytest.mark.povray
@pytest.mark.timeout(400)
def test_a_repeated_date_into_the_same_out_reports_again(tmp_path):
    """June, December, June into one ``out``: the third used to fail "days/draft/direct is
    not a povsky bake directory" (the day's direct renders were wiped for December while
    this process still held their directory's lock, so its marker was not written again)."""
    out = tmp_path / "r"
    firsts = []
    for date in ("2026-06-21", "2026-12-21", "2026-06-21"):
        report = api.report(INTERIOR, date=date, out=str(out), **TINY)
        assert report["day"]["request"]["date"] == date
        firsts.append(report["day"]["first"])
        for sub in ("direct", "o2"):  # each wiped and re-made directory is povsky's again
            assert (out / "days" / "draft" / sub / MARKER).is_file(), (date, sub)
    assert firsts[0] == firsts[2] != firsts[1]
