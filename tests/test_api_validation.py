"""Every public call of :mod:`povsky.api` checks its arguments before it creates or touches
anything: a wrong-typed or out-of-range argument is a ParameterError naming the parameter
(the command line shows its flag), and the folders stay as they were."""

from __future__ import annotations

import ast
import inspect
import math
import re
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import given
from hypothesis import strategies as st

from povsky import api
from povsky.api import jobs
from povsky.cli import main
from povsky.errors import ParameterError, PovskyError

REPO = Path(__file__).resolve().parents[1]
NAN = math.nan

#: Wrong values of every parameter a public call takes (wrong types first, then wrong values).
BAD: dict[str, list] = {
    **dict.fromkeys(("scene", "bake_dir", "scene_or_bake", "bake_or_scene", "target",
                     "output", "exr", "frames_dir", "out", "weather"), [123, ["b"], ""]),
    "library_paths": ["folder", 7], "keep_dome": ["dome", [1]], "progress": [42, "print"],
    "date": [12345, "2026-13-01", ["2026-06-21"]], "date_from": [20260601, "June"],
    "date_to": [20260602], "dates": [12345, [20260621]],
    "start": [1200, 7.5], "end": [1800], "time": [1200], "tz": [5, ["UTC"]],
    "place": [3], "lat": ["north", NAN, [39.95], 91], "lon": ["west", math.inf, 181],
    "step": ["often", 0, -15], "cloudiness": [2, -0.5, True, [1.0]], "keep_night": ["yes", 2],
    "size": [[48], 48, (48.5, 36)], "quality": [3], "radiosity": [1], "fit": [2],
    "sky_model": [12], "overcast": [True], "lights": [0], "scene_sun": [1],
    "north": [[1]], "up": [[0, 1, 0]], "directions": [9], "scheduler": [8786],
    "order": ["two", 2.5, -1, 13], "supersample": [0, "4"], "jobs": [0, 1.5],
    "shared_fs": ["no"], "force": ["yes"],
    "tolerance": ["tight", -0.1, NAN], "key_tolerance": [0, "x"], "max_order": [0, 99],
    "sun_key_spacing": [0, 181], "sun_tolerance": [-1, 5, 0, 1, "x"],
    "sun_fit": [1], "basis": [2], "sky_colour": [0], "full": ["yes"],
    "exposure": ["bright", 100, [1]], "tonemap": [1], "lamps_gain": [-1, "x"],
    "fps": [0, 1000, "x"], "frames_format": [1], "falsecolor_range": [(1, 2)],
    **dict.fromkeys(("exact_sky", "with_sun", "label", "falsecolor", "show_date", "plot",
                     "lamps", "open_browser", "render", "wait", "allow_remote_renders"),
                    ["yes", 3]),
    "sky": [1], "host": [127001], "port": [-1, 70000, "80", 8.5],
    "partly_cloudy": [2, "x"], "frames": [0, 4.5], "check_frames": [0], "suns": [[180, 30]],
    "qualities": [["draft"]], "orders": [[1.5], 3], "table": [3, [], {"frames": 3}],
    "plane": ["desk", NAN], "plane_rect": ["1,2,3", (0, 0, 1, math.inf)], "spacing": [0, -1],
    "points": [7], "rays": [3, 20000, 64.5], "ground_reflectance": [-0.1, 2],
    "sun_keys": ["5x13", (5,)], "udi_high": [2500, True], "hours": [0, 1.5], "plan": ["yes"],
}
#: A sun position (render, still) is "AZ,EL"; the plan's ``sun`` is a flag.
SUN_POSITION = ["north", [180], (180, 100)]
SUN_FLAG = ["yes", 2]

#: Each call's keyword groups beyond its own signature.
GROUPS = {"render": (api.BAKE,), "plan": (api.DAY, api.BAKE, api.PLAN),
          "bake": (api.DAY, api.BAKE, api.PLAN), "weights": (api.DAY,), "still": (api.DAY,),
          "animate": (api.DAY, api.BAKE, api.PLAN), "view": (api.DAY, api.BAKE, api.PLAN),
          "report": (jobs.REPORT, dict.fromkeys(jobs.REPORT_BAKE)),
          "stability": (jobs.REPORT, dict.fromkeys(jobs.REPORT_BAKE))}
CALLS = [n for n in api.__all__ if inspect.isfunction(getattr(api, n))]


def _parameters(call: str) -> list[str]:
    sig = inspect.signature(getattr(api, call))
    own = [n for n, p in sig.parameters.items() if p.kind is not p.VAR_KEYWORD]
    return own + [n for g in GROUPS.get(call, ()) for n in g if n not in own]


def _bad_values(call: str, name: str) -> list:
    if name == "sun":
        return SUN_POSITION if call in ("render", "still") else SUN_FLAG
    return BAD[name]


CASES = [pytest.param(call, name, value, id=f"{call}-{name}-{value!r}")
         for call in CALLS for name in _parameters(call) for value in _bad_values(call, name)]


@pytest.fixture(scope="module")
def scene(tmp_path_factory) -> Path:
    src = tmp_path_factory.mktemp("src")
    shutil.copy(REPO / "scenes" / "interior.pov", src / "interior.pov")
    return src / "interior.pov"


def _base(call: str, scene: Path, tmp: Path) -> dict:
    """Valid arguments of ``call`` (outputs in ``tmp``, which stays empty)."""
    bake_dir = tmp / "bake.povsky"
    return {"inspect": {"scene": scene}, "basis": {},
            "render": {"scene": scene, "sun": "180,30", "output": tmp / "r.exr"},
            "plan": {"scene": scene}, "bake": {"scene": scene},
            "weights": {"bake_dir": bake_dir}, "weights_csv": {"table": {"frames": []}},
            "still": {"bake_dir": bake_dir, "output": tmp / "s.png", "sun": "180,30"},
            "animate": {"scene_or_bake": scene, "output": tmp / "d.mp4"},
            "view": {"bake_or_scene": scene, "wait": False},
            "report": {"scene": scene, "out": tmp / "rep"},
            "stability": {"target": scene, "out": tmp / "st"},
            "daylight": {"scene": scene, "weather": tmp / "none.epw", "plane": 0.8,
                         "out": tmp / "dl"}}[call]


def _call(call: str, arguments: dict):
    sig = inspect.signature(getattr(api, call))
    positional = [arguments.pop(n) for n, p in sig.parameters.items()
                  if p.kind is p.POSITIONAL_OR_KEYWORD and n in arguments]
    return getattr(api, call)(*positional, **arguments)


@pytest.mark.parametrize(("call", "name", "value"), CASES)
def test_a_wrong_argument_names_its_parameter_and_creates_nothing(call, name, value, scene,
                                                                  tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")  # a render would fail differently
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    with pytest.raises(ParameterError) as info:
        _call(call, {**_base(call, scene, work), name: value})
    assert info.value.parameter == name, str(info.value)
    assert str(info.value).startswith(f"{name}: ") and "\n" not in str(info.value)
    assert list(work.iterdir()) == [] and [p.name for p in scene.parent.iterdir()] == [
        scene.name]


def test_every_parameter_of_every_call_has_wrong_values():
    from povsky.api.checks import KINDS

    for call in CALLS:
        for name in _parameters(call):
            assert name in BAD or name == "sun", (call, name)
            assert name in KINDS, (call, name)
    assert set(CALLS) == {"animate", "bake", "basis", "daylight", "inspect", "plan", "render",
                          "report", "stability", "still", "view", "weights", "weights_csv"}


@pytest.mark.parametrize("basis", ["keytimes", "steerable", "auto"])
@pytest.mark.parametrize("tolerance", [-1, 0, 1, 5])
def test_sun_tolerance_is_checked_for_both_plan_kinds(basis, tolerance, scene, monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(ParameterError) as info:
        api.plan(scene, date="2026-06-21", basis=basis, sun_tolerance=tolerance)
    assert info.value.parameter == "sun_tolerance" and "(0, 1)" in str(info.value)


def test_a_bad_date_names_date_in_the_library_and_the_flag_on_the_command_line(scene):
    with pytest.raises(ParameterError) as info:
        api.plan(scene, date=12345)
    assert str(info.value).startswith("date: ") and "--date" not in str(info.value)
    with pytest.raises(ParameterError) as info:
        api.plan(scene, date="2026-02-30")
    assert str(info.value).startswith("date: ") and "--date" not in str(info.value)
    result = CliRunner().invoke(main, ["plan", str(scene), "--date", "2026-02-30"])
    assert result.exit_code == 2
    assert "povsky: error: --date: '2026-02-30' is not a valid date" in result.output


def test_a_bad_progress_fails_before_the_bake_directory_is_made(scene):
    with pytest.raises(ParameterError, match="^progress: "):
        api.bake(scene, progress=42, size="48x36")
    assert not (scene.parent / "interior.povsky").exists()


# --- a progress callback that calls povsky again -------------------------------------------


def _partials(bake_dir: Path) -> list[str]:
    return sorted(p.name for p in (bake_dir / "images").iterdir() if ".partial" in p.name)


TINY = {"size": "48x36", "quality": "draft", "order": 1}


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_a_call_on_the_same_bake_from_inside_a_progress_callback_is_refused(tmp_path):
    from synthetic import make_bake

    scene = tmp_path / "interior.pov"
    shutil.copy(REPO / "scenes" / "interior.pov", scene)
    other, _ = make_bake(tmp_path / "other")
    seen: dict[str, object] = {}

    def inner(name: str, call) -> None:
        if name not in seen:
            try:
                seen[name] = call()
            except Exception as exc:  # noqa: BLE001 - recorded, asserted below
                seen[name] = exc

    def callback(event) -> None:
        if event.kind == "update":  # in a render's worker thread, povray running
            inner("bake", lambda: api.bake(scene, **TINY))
        if event.kind == "done":  # between two renders, in the call's own thread
            inner("still", lambda: api.still(tmp_path / "interior.povsky", sun="180,30",
                                             output=tmp_path / "s.png", with_sun=False))
            inner("weights", lambda: api.weights(other, sky_colour="none", date="2026-06-21"))

    job = api.bake(scene, progress=callback, **TINY)
    for name in ("bake", "still"):
        assert isinstance(seen[name], PovskyError), (name, seen[name])
        assert "inside a progress callback of a call on the same bake" in str(seen[name])
        assert str(seen[name]).startswith(str(job.directory))
    assert isinstance(seen["weights"], dict)  # another bake is fine
    assert not (tmp_path / "s.png").exists() and _partials(job.directory) == []
    for image in job.result.manifest["images"]:
        assert (job.directory / image["file"]).is_file()
    again = api.bake(scene, **TINY)  # the outer call's images are whole: all reused
    assert again.result.timings["rendered"] == 0


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_a_callback_that_raises_mid_render_leaves_no_partial_image(tmp_path):
    scene = tmp_path / "interior.pov"
    shutil.copy(REPO / "scenes" / "interior.pov", scene)

    def callback(event) -> None:
        if event.kind == "update":
            raise RuntimeError("the callback's own bug")

    with pytest.raises(RuntimeError, match="the callback's own bug"):
        api.bake(scene, progress=callback, **TINY)
    assert _partials(tmp_path / "interior.povsky") == []


# --- no message names an internal function ----------------------------------------------

#: Names with an underscore a message may say: POV-Ray's own keywords (the scene's words).
SDL_WORDS = {"max_sample", "light_source", "sky_sphere", "global_settings", "area_light",
             "looks_like", "spotlight_radius", "fade_distance", "fade_power"}
_IDENT = re.compile(r"(?<![\w./{-])([A-Za-z]\w*_\w*|_\w+)(?![\w{}]*\.(?:json|exr|csv|md|png))")
_CALLS = re.compile(r"\w+\(\.\.\.|\w+=(?:True|False)\)|\b[a-z]\w*_\w*\(")


def _error_texts():
    """(file:line, text) of every string constant in a PovskyError/ParameterError/check
    call of the package (the message parts an f-string is made of; not a dict's keys)."""
    errors = {"PovskyError", "ParameterError", "RankDeficientError", "NotRenderedError",
              "check"}
    for path in sorted((REPO / "povsky").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.Call):
                continue
            f = node.func
            name = f.id if isinstance(f, ast.Name) else getattr(f, "attr", "")
            if name not in errors:
                continue
            parts = node.args[1:] if name in ("ParameterError", "check") else node.args
            for part in parts:
                keys = {id(c) for sub in ast.walk(part) if isinstance(sub, ast.Subscript)
                        for c in ast.walk(sub.slice)}
                for c in ast.walk(part):
                    if isinstance(c, ast.Constant) and isinstance(c.value, str) \
                            and id(c) not in keys:
                        yield f"{path.relative_to(REPO)}:{node.lineno}", c.value


def test_no_error_message_names_an_internal_function():
    from povsky.api.checks import KINDS

    said = set(KINDS) | set(api.DAY) | set(api.BAKE) | set(api.PLAN) | set(jobs.REPORT)
    found = []
    for where, text in _error_texts():
        names = [n for n in _IDENT.findall(text)
                 if n not in said and n not in SDL_WORDS and not n.isupper()]
        found += [(where, n, text) for n in names + _CALLS.findall(text)]
    assert found == []
    assert any("holds key times only" in t for _, t in _error_texts())  # the scan sees them


@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10)))
def test_a_number_is_accepted_exactly_when_finite_and_in_its_range(x):
    from povsky.api.checks import check_argument

    for name, low, high, open_ends in (("sun_tolerance", 0, 1, True), ("lat", -90, 90, False),
                                       ("partly_cloudy", 0, 1, False)):
        inside = math.isfinite(x) and ((low < x < high) if open_ends else (low <= x <= high))
        try:
            check_argument(name, x)
            accepted = True
        except ParameterError as exc:
            accepted = False
            assert exc.parameter == name
        assert accepted == inside, (name, x)
