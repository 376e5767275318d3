"""The sun pilot on a request over several days (no POV-Ray): its candidates on a year's
path (~1e5 deg long) keep a spacing of at most 180 deg, and its dark check never assumes the
frames across a night dark (path_breaks)."""

from __future__ import annotations

import numpy as np

from povsky.api.settings import day_timeline
from povsky.bake.sunpilot import (
    MAX_CANDIDATES,
    _candidates,
    frames_between_dark,
    path_breaks,
)


def test_a_years_path_gives_candidates():
    year = day_timeline(date_from="2026-01-01", date_to="2026-12-31", step=60)
    cand, spacing = _candidates(year.suns)  # raised "key spacing must be in (0, 180]" before
    assert spacing == 180.0 and cand[0] == 0 and cand[-1] == len(year) - 1
    assert len(cand) > MAX_CANDIDATES  # the days are sampled, not 24 suns for a year
    breaks = path_breaks(year.suns)
    assert int(breaks.sum()) == 364  # one jump per night between 365 days


def test_dark_check_does_not_span_a_night():
    days = day_timeline(dates="2026-06-21,2026-06-22", step=60)
    n = len(days)
    breaks = path_breaks(days.suns)
    first_of_day2 = int(np.nonzero(breaks)[0][0])
    assert days.times[first_of_day2].day == 22 and days.times[first_of_day2 - 1].day == 21
    # candidates: first, last of day 1, first of day 2, last; day 1's evening and day 2's
    # morning candidates dark (a west wall, an east wall): frames between them are not
    cand = np.array([0, first_of_day2 - 1, first_of_day2, n - 1])
    dark = np.array([False, True, True, False])
    out = frames_between_dark(cand, dark, n, breaks)
    assert out.sum() == 2 and out[first_of_day2 - 1] and out[first_of_day2]
    # within one day two dark candidates still mark the frames between them dark
    cand = np.array([0, 3, 7, first_of_day2 - 1])
    out = frames_between_dark(cand, np.array([False, True, True, False]), n, breaks)
    assert out[3:8].all() and out.sum() == 5
