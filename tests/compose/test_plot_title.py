"""The illuminance plot's title stays inside the figure (issue 20: the week's title was
clipped on the left)."""

from __future__ import annotations

import datetime as dt

import numpy as np

from povsky.compose.plot import illuminance_figure


def _week():
    zone = dt.timezone(dt.timedelta(hours=-5), "EST")
    times = [dt.datetime(2026, 5, d, h, tzinfo=zone) for d in range(1, 8) for h in range(6, 20)]
    n = len(times)
    x = np.linspace(0, 7 * np.pi, n)
    lux = {"global_horizontal": 9e4 * np.abs(np.sin(x)), "sun_horizontal": 7e4 * np.abs(
        np.sin(x)), "sky_horizontal": 2e4 * np.abs(np.sin(x)), "sun_normal": 8e4 * np.abs(
        np.sin(x))}
    return times, lux


TITLE = ("Greensboro Piedmont Triad Intl (723170TYA.CSV) 2026-05-01 .. 2026-05-07, 06:00-19:00 "
         "every 60 min, 98 frames, Perez skies from DNI and DHI, UTC-05:00")


def test_every_text_of_the_plot_is_inside_the_figure():
    times, lux = _week()
    title = TITLE
    fig = illuminance_figure(times, lux, step_minutes=60.0, title=title, multi_day=True)
    fig.set_dpi(110)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    width, height = fig.bbox.width, fig.bbox.height
    texts = [t for t in fig.findobj(lambda a: hasattr(a, "get_text") and a.get_visible())
             if t.get_text().strip()]
    assert any(title.split()[0] in t.get_text() for t in texts)
    for t in texts:
        box = t.get_window_extent(renderer)
        assert box.x0 >= -0.5 and box.x1 <= width + 0.5, (t.get_text()[:40], box)
        assert box.y0 >= -0.5 and box.y1 <= height + 0.5, (t.get_text()[:40], box)
