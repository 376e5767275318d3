"""Shared by the matrix and extending tests of issue 30 ("one bake serves every request"):
the place and days, the tiny bake settings, a two-day EPW, the view's frame without a browser,
and the relative RMS of a composite against a direct render."""

from __future__ import annotations

import http.client
import json
import re
import shutil
from pathlib import Path

import numpy as np
from weather_files import epw_record, write_epw

from povsky import api
from povsky.images import read_exr

REPO = Path(__file__).resolve().parents[1]
INTERIOR = REPO / "scenes" / "interior.pov"
PLACE = {"lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
JUNE, DECEMBER = "2026-06-21", "2026-12-21"
#: A date no cell of the matrix asks for: what the bakes never hold (the render=False column).
UNHELD = "2026-03-20"
TINY = {"size": "48x36", "quality": "draft"}
#: The still's EXR is in cd/m^2; a direct render is in the bake's units (kcd/m^2).
CD_PER_UNIT = 1000.0
#: The hour a still asks for (local clock; a weather file's is its site's standard time).
NOON = "12:00"


def scene_copy(where: Path) -> Path:
    """The bundled interior copied into ``where`` (its bake directory is made beside it)."""
    where.mkdir(parents=True, exist_ok=True)
    scene = where / "interior.pov"
    shutil.copy(INTERIOR, scene)
    return scene


def _hour(h: int) -> tuple[float, float]:
    """(DNI, DHI) of hour label h (hour ending, standard time): clear 6-15, else night."""
    return (700.0, 110.0) if 6 <= h <= 15 else (0.0, 0.0)


def write_two_day_epw(path: Path) -> Path:
    """An EPW of 21-22 June at 40 N 75 W (EST), clear from 06 to 15 h, with valid DNI/DHI."""
    return write_epw(path, [epw_record(6, d, h, *_hour(h)) for d in (21, 22)
                            for h in range(1, 25)])


def noon_still(bake: Path, out: Path, render: bool = True, **settings) -> dict:
    """``povsky still`` of ``bake`` at 12:00, grey, PNG and EXR beside ``out``."""
    return api.still(bake, output=out.with_suffix(".png"), exr=out.with_suffix(".exr"),
                     time="12:00", sky_colour="none", render=render, **settings)


def renders(bake: Path) -> int:
    """POV-Ray runs so far in a bake directory (one log each)."""
    return len(list((Path(bake) / "logs").glob("*.log")))


def http_get(url: str, path: str, method: str = "GET") -> tuple[int, dict]:
    """(status, JSON body) of GET (or ``method``) ``path`` on the view server at ``url``."""
    m = re.match(r"http://([^:/]+):(\d+)/", url)
    assert m is not None, url
    conn = http.client.HTTPConnection(m.group(1), int(m.group(2)), timeout=120)
    try:
        conn.request(method, path)
        response = conn.getresponse()
        body = response.read()
    finally:
        conn.close()
    try:
        return response.status, json.loads(body)
    except ValueError:
        return response.status, {"error": body.decode(errors="replace")}


def view_frame(bake: Path, *, time: str = NOON, render: bool = True, **day) -> dict:
    """The view API's frame at ``time`` (``/api/frame``, as the page asks for it) of a view
    started on ``bake`` with ``day``; an HTTP error is raised as the PovskyError it says."""
    server = api.view(bake, wait=False, render=render, **day)
    try:
        query = f"/api/frame?time={time}"
        if day.get("date"):
            query += f"&date={day['date']}"
        if "cloudiness" in day:
            query += f"&b={day['cloudiness']}"
        status, body = http_get(server.url, query)
    finally:
        server.close()
    if status != 200:
        raise api.PovskyError(f"view /api/frame: HTTP {status}: {body.get('error', body)}")
    return body


def view_without_renders(bake: Path, *, time: str = NOON, **day) -> str:
    """What a view started with ``render=False`` says of a frame at ``time`` it lacks: the
    view's or the frame's refusal, or (the page shows the best composite it has) the answer
    to the page's request to render that time's sun and extend the bake to the day
    (``POST /api/render``, ``POST /api/extend``), as text."""
    try:
        server = api.view(bake, wait=False, render=False, **day)
    except api.PovskyError as exc:  # refused at the start: nothing to show without renders
        return str(exc)
    try:
        where = f"date={day['date']}&time={time}&b={day.get('cloudiness', 1.0)}"
        status, body = http_get(server.url, f"/api/frame?{where}")
        if status != 200:
            return json.dumps(body)
        answers = [http_get(server.url, f"/api/{route}?{where}", "POST")
                   for route in ("render", "extend")]
    finally:
        server.close()
    return json.dumps([body for _, body in answers])


def relative_rms(composite_exr: Path, direct_exr: Path) -> float:
    """||composite - direct|| / ||direct|| (the still's cd/m^2 against the render's units)."""
    composite = read_exr(composite_exr).astype(np.float64)
    truth = read_exr(direct_exr).astype(np.float64) * CD_PER_UNIT
    return float(np.linalg.norm(composite - truth) / np.linalg.norm(truth))
