"""The public library (:mod:`povsky.api`): one call per job, progress through a callback,
errors naming parameters; the command line shows the same defaults and maps names to flags."""

from __future__ import annotations

import shutil
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from povsky import api
from povsky.cli import main
from povsky.cli.options import flag_of
from povsky.errors import ParameterError
from povsky.resources import bundled_scene

PLACE = {"date": "2026-06-21", "lat": 39.95, "lon": -75.19, "tz": "America/New_York"}


def test_an_unknown_parameter_is_named():
    with pytest.raises(ParameterError) as info:
        api.plan(bundled_scene(), sizee="32x24", **PLACE)
    assert info.value.parameter == "sizee" and "size" in info.value.detail


@pytest.mark.parametrize(("call", "parameter"), [
    (lambda: api.plan(bundled_scene(), order=2, tolerance=0.1, **PLACE), "tolerance"),
    (lambda: api.animate(bundled_scene(), fps=0, **PLACE), "fps"),
    (lambda: api.animate(bundled_scene(), exposure="bright", **PLACE), "exposure"),
    (lambda: api.render(bundled_scene(), sun="north", output="x.exr"), "sun"),
    (lambda: api.bake(bundled_scene(), order=99), "order"),
    (lambda: api.bake(bundled_scene(), library_paths=["/no/such/folder"]), "library_paths"),
    (lambda: api.basis(2, fit="cubic"), "fit"),
])
def test_bad_values_raise_parameter_errors_before_any_render(call, parameter, monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")  # a render would fail differently
    with pytest.raises(ParameterError) as info:
        call()
    assert info.value.parameter == parameter
    assert str(info.value).startswith(parameter + ": ")


def test_a_message_naming_two_parameters_shows_both_flags():
    err = ParameterError("tolerance", "give {order} N or {tolerance} T, not both",
                         refs=("order", "tolerance"))
    assert str(err) == "tolerance: give order N or tolerance T, not both"
    assert err.text(flag_of) == "--tolerance: give --order N or --tolerance T, not both"
    assert flag_of("library_paths") == "-L" and flag_of("sun_tolerance") == "--sun-tolerance"
    literal = ParameterError("quality", "unknown preset '{order}'")  # user text, not a name
    assert literal.text(flag_of) == "--quality: unknown preset '{order}'"


def _defaults(command: click.Command) -> dict:
    ctx = click.Context(command)
    out = {}
    for p in command.params:
        if isinstance(p, click.Option):
            value = p.get_default(ctx)
            out[p.name] = () if p.multiple and not isinstance(value, (list, tuple)) else value
    return out


@pytest.mark.parametrize("name", ["bake", "plan", "animate"])
def test_the_command_line_shows_the_library_defaults(name):
    """The CLI passes only what the user gave; the defaults its --help shows must be the
    library's, or the help would lie."""
    shown = _defaults(main.commands[name])
    renamed = {"out_dir": "out", "no_sun": "sun"}
    for group in (api.DAY, api.BAKE, api.PLAN):
        for key, default in group.items():
            cli_key = next((k for k, v in renamed.items() if v == key), key)
            if cli_key not in shown:
                continue
            value = shown[cli_key]
            if cli_key == "no_sun":
                value = not value
            if isinstance(default, tuple):
                value = tuple(value or ())
            if key == "cloudiness":
                value = float(value)
            assert value == default, f"{name} --{cli_key.replace('_', '-')}"


@pytest.mark.povray
@pytest.mark.timeout(600)
def test_one_call_bakes_and_composes_and_reports_progress(tmp_path, capsys):
    scene = tmp_path / "interior.pov"
    shutil.copy(bundled_scene(), scene)
    events: list[api.Event] = []
    day = api.animate(scene, size="32x24", step=180, output=tmp_path / "day.mp4",
                      progress=events.append, **PLACE)
    assert Path(day["out"]).stat().st_size > 0 and day["frames"] >= 4
    assert day["plan"] is not None and day["bake_seconds"] > 0
    kinds = {e.kind for e in events}
    assert {"start", "done", "close", "frame", "message"} <= kinds
    done = [e for e in events if e.kind == "done"]
    assert all(e.seconds is not None and 1 <= e.done <= e.total for e in done)
    frames = [e.done for e in events if e.kind == "frame"]
    assert frames == list(range(1, day["frames"] + 1))
    still = api.still(tmp_path / "interior.povsky", time="16:00", output=tmp_path / "s.png",
                      **PLACE)
    assert (tmp_path / "s.png").stat().st_size > 0 and 200 < still["azimuth"] < 300
    assert day["basis"] == "keytimes" == day["plan"].basis  # the default for one clear day
    table = api.weights(tmp_path / "interior.povsky", step=240, **PLACE)  # per key and tile
    assert table["basis"] == "keytimes" and table["key_days"] and table["frames"]
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""  # the library itself prints nothing
    # the command line draws the same job's events
    result = CliRunner().invoke(main, ["still", str(tmp_path / "interior.povsky"),
                                       "--time", "16:00", "-o", str(tmp_path / "c.png"),
                                       *[f"--{k}={v}" for k, v in PLACE.items()]])
    assert result.exit_code == 0, result.output
    assert "s.png" not in result.output and "c.png: sun az" in result.output
