"""Issue 30's matrix: one bake serves every request.

For each bake kind (the full steerable basis, a steerable bake planned for June's request, June's
key times) x each command (the view API's frame, weights, the report of the bake's day, a
three-frame animate, still) x each request (the bake's own day, another date, b = 0.5, the CIE
sky 3, a weather file's hour) the library call gives a result: what the bake holds composes,
what it lacks is rendered into the same bake.  A sample of the stills is compared with a direct
render of the same sky + sun (<= 0.02 relative RMS; a weather hour against its Perez sky +
beam).  With rendering off (``render=False``) every command on a date no bake holds is refused
naming the flag (the view: the page's requests to render), and renders nothing; those run
first, on the bakes as made.

Real POV-Ray on the bundled interior at 48x36 draft; one bake per kind for the whole module,
made at its first use, and shared (cells that extend a bake extend the shared one, so the
cells run in order: kind, then command, then request).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from matrix_fixtures import (
    DECEMBER,
    JUNE,
    NOON,
    PLACE,
    TINY,
    UNHELD,
    relative_rms,
    renders,
    scene_copy,
    view_frame,
    view_without_renders,
    write_two_day_epw,
)

from povsky import api
from povsky.images import read_exr

pytestmark = pytest.mark.povray

KINDS = ("full", "request", "keytimes")
#: The view and weights first: they meet each bake before the stills extend it.
COMMANDS = ("view", "weights", "report", "animate", "still")
REQUESTS = ("own-day", "other-date", "b0.5", "cie3", "weather")
#: The bake kinds' bake calls (the key-time and request-planned bakes: June, a frame each 2 h).
BAKES = {"full": {},
         "request": {"basis": "steerable", "date": JUNE, "step": 120, **PLACE},
         "keytimes": {"basis": "keytimes", "date": JUNE, "step": 120, **PLACE}}
#: A few frames of an animate or weights request: 10:00, 12:00, 14:00 (frames of the bakes).
FEW = {"start": "10:00", "end": "14:00", "step": 120}


@pytest.fixture(scope="module")
def epw(tmp_path_factory) -> Path:
    return write_two_day_epw(tmp_path_factory.mktemp("weather") / "june.epw")


@pytest.fixture(scope="module")
def bakes(tmp_path_factory):
    """``bakes(kind)`` -> (scene, bake directory): each kind baked once, at its first use."""
    root = tmp_path_factory.mktemp("matrix")
    made: dict[str, tuple[Path, Path]] = {}

    def get(kind: str) -> tuple[Path, Path]:
        if kind not in made:
            scene = scene_copy(root / kind)
            made[kind] = scene, Path(api.bake(scene, **TINY, **BAKES[kind]).directory)
        return made[kind]

    return get


def request_of(name: str, epw: Path) -> dict:
    """The request's day settings (a weather hour: the file's site and clock)."""
    return {"own-day": {"date": JUNE, **PLACE},
            "other-date": {"date": DECEMBER, **PLACE},
            "b0.5": {"date": JUNE, "cloudiness": 0.5, **PLACE},
            "cie3": {"date": JUNE, "sky_model": "cie:3", **PLACE},
            "weather": {"date": JUNE, "weather": str(epw)}}[name]


def run(command: str, bake: Path, day: dict, out: Path, **extra) -> dict:
    """One command of the matrix on ``bake`` for the request ``day``; its result."""
    if command == "still":
        return api.still(bake, output=out / "still.png", exr=out / "still.exr", time=NOON,
                         **day, **extra)
    if command == "animate":
        return api.animate(bake, output=out / "day.mp4", plot=False, **FEW, **day, **extra)
    if command == "weights":
        return api.weights(bake, **FEW, **day, **extra)
    if command == "report":  # the report of a bake directory: its day against direct renders
        return api.report(bake, out=str(out / "report"), frames=3, check_frames=1, **day,
                          **extra)
    assert command == "view", command
    return view_frame(bake, **day, **extra)


def _numbers(value) -> list[float]:
    """Every number in a nested list or dict (a weights table's field)."""
    if isinstance(value, dict):
        return [x for v in value.values() for x in _numbers(v)]
    if isinstance(value, (list, tuple)):
        return [x for v in value for x in _numbers(v)]
    return [float(value)] if isinstance(value, (int, float)) else []


def check_result(command: str, result: dict, out: Path, day: dict) -> None:
    """What a result of ``command`` for the request ``day`` must hold: a finite, lit image
    or table (a report: of that request's day and sky)."""
    if command == "still":
        image = read_exr(out / "still.exr")
        assert (out / "still.png").stat().st_size > 0
        assert np.isfinite(image).all() and float(image.max()) > 0
    elif command == "animate":
        assert (out / "day.mp4").stat().st_size > 0
    elif command == "weights":  # a steerable table's weights, or a key-time day's per tile
        assert len(result["frames"]) == 3
        for frame in result["frames"]:
            assert frame.get("served", True) is True, frame.get("note")
            weights = frame["weights"] if "weights" in frame else frame["key_weights"]
            assert np.isfinite(np.asarray(_numbers(weights), dtype=float)).all()
    elif command == "report":
        assert result["kind"] == "bake" and (out / "report" / "report.md").is_file()
        cases = result["day"]["cases"]
        assert cases and all(math.isfinite(c["day_rel_rms"]) for c in cases)
        print(f"report: the day's composite vs direct renders: "
              f"{result['day']['rel_rms_max']:.5f} relative RMS at most")
        text = json.dumps(result["day"])
        if "cloudiness" in day:
            assert result["day"]["request"]["cloudiness"] == day["cloudiness"]
        for given in (day.get("sky_model"), day.get("weather")):
            assert given is None or given in text, given
    else:
        assert math.isfinite(float(result["azimuth"])) and "weights" in result


# --- rendering off (first, on the bakes as made): what a bake lacks is refused naming the flag

FLAG = re.compile(r"--no-render|render=False")


@pytest.mark.timeout(300)
@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("kind", KINDS)
def test_rendering_off_refuses_what_the_bake_lacks(bakes, tmp_path, kind, command):
    """A date no cell asks for (so no cell has rendered it into the shared bake): with
    ``render=False`` the command renders nothing and its error names the flag.  The full
    basis's weights need no render at any date (its sky images serve every day; weights
    compose no sun), so there the table is the result.  The view (a live page) shows the
    best composite it has, and refuses the page's requests to render, naming the flag."""
    _, bake = bakes(kind)
    before = renders(bake)
    day = {"date": UNHELD, **PLACE}
    if command == "weights" and kind == "full":
        check_result(command, run(command, bake, day, tmp_path, render=False), tmp_path, day)
    elif command == "view":  # the page shows its best composite; asked to render: refused
        text = view_without_renders(bake, **day)
        assert FLAG.search(text) and "not a parameter" not in text, text
    else:
        with pytest.raises(api.PovskyError) as info:
            run(command, bake, day, tmp_path, render=False)
        text = str(info.value)
        assert FLAG.search(text) and "not a parameter" not in text, text
    assert renders(bake) == before


# --- the matrix -----------------------------------------------------------------------------

@pytest.mark.timeout(300)
@pytest.mark.parametrize("request_name", REQUESTS)
@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("kind", KINDS)
def test_cell(bakes, epw, tmp_path, kind, command, request_name):
    _, bake = bakes(kind)
    day = request_of(request_name, epw)
    check_result(command, run(command, bake, day, tmp_path), tmp_path, day)


# --- a sample of stills against direct renders ---------------------------------------------

SAMPLES = [("keytimes", "other-date"), ("request", "b0.5"), ("full", "cie3"),
           ("keytimes", "weather"), ("request", "own-day")]
#: The cells' still (a frame of each request; on a key time a key-time composite is the key
#: image itself).
SAMPLE_TIME = NOON


def _direct_weather(scene: Path, day: dict, info: dict, out: Path) -> Path:
    """The direct render of a weather hour (the still's ``info``): the frame's Perez sky and
    beam, exactly as the compositor fits it (``api.render`` draws CIE skies only)."""
    from povsky.api.settings import bake_options, day_timeline
    from povsky.bake.baker import render_light
    from povsky.bake.direct import direct_frame_light
    from povsky.daylight.frames import math_to_compass

    timeline = day_timeline(**day, start=SAMPLE_TIME, end=SAMPLE_TIME, keep_night=True)
    azimuth, elevation = (float(np.ravel(v)[0]) for v in math_to_compass(timeline.suns))
    assert (azimuth, elevation) == pytest.approx((info["azimuth"], info["elevation"]), abs=1e-3)
    light = direct_frame_light(timeline.skies, 0, timeline.suns[0],
                               beam=float(timeline.beam[0]), sky_colour="preetham")
    path, _ = render_light(scene, bake_options(**TINY, out=str(out / "direct")), light,
                           out / "direct.exr")
    return Path(path)


@pytest.mark.timeout(300)
@pytest.mark.parametrize(("kind", "request_name"), SAMPLES)
def test_sampled_still_matches_a_direct_render(bakes, epw, tmp_path, kind, request_name):
    scene, bake = bakes(kind)
    day = request_of(request_name, epw)
    info = api.still(bake, output=tmp_path / "s.png", exr=tmp_path / "s.exr", time=SAMPLE_TIME,
                     **day)  # in colour (preetham), as the bakes are
    if request_name == "weather":
        direct = _direct_weather(scene, day, info, tmp_path)
    else:
        sky = day.get("sky_model", "clear")
        direct = api.render(scene, sun=(info["azimuth"], info["elevation"]),
                            output=tmp_path / "direct.exr", sky=sky, with_sun=True,
                            cloudiness=day.get("cloudiness", 1.0), sky_colour="preetham",
                            out=str(tmp_path / "direct"), **TINY).path
    error = relative_rms(tmp_path / "s.exr", direct)
    print(f"{kind} x {request_name}: still vs direct render {error:.5f} relative RMS")
    assert error <= 0.02, error
