"""povsky.bake.plan: leave out what a request and a scene do not need (real POV-Ray, tiny sizes)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from records import finished_records

from povsky.bake.bakedir import load_bake
from povsky.bake.baker import render_light
from povsky.bake.context import BakeOptions
from povsky.bake.direct import direct_sky_light
from povsky.bake.execute import execute_plan, plan_and_bake
from povsky.bake.pilot import pilot_size
from povsky.bake.plan import make_plan
from povsky.bake.request import Request
from povsky.cli import main
from povsky.daylight.frames import math_to_compass
from povsky.daylight.timeline import build_timeline
from povsky.errors import PovskyError
from povsky.images import read_exr
from povsky.pov.quality import get_quality
from povsky.sky.fit import fit_indicatrix
from povsky.sky.keysuns import KeySunBasis, select_key_suns
from povsky.sky.models import CLEAR
from povsky.sky.scales import sky_scales
from povsky.sky.weights import BasisSpec, image_weights

REPO = Path(__file__).resolve().parents[2]
INTERIOR = REPO / "scenes" / "interior.pov"
TINY = (48, 36)
PLACE = dict(lat=39.95, lon=-75.19, tz="America/New_York")

OPEN_SCENE = """#version 3.7;
global_settings { assumed_gamma 1.0 radiosity { count 10 } }
camera { location <0, 1.2, -3> look_at <0, 0.6, 0> angle 70 }
sky_sphere { pigment { rgb <0.3, 0.5, 1> } }
plane { y, 0 pigment { rgb 0.6 } finish { diffuse 0.8 } }
box { <-0.8, 0, -0.2>, <-0.2, 1.1, 0.4> pigment { rgb <0.9, 0.3, 0.2> } }
sphere { <0.5, 0.45, 0>, 0.45 pigment { rgb <0.3, 0.8, 0.4> } }
"""
LAMP = 'light_source { <2, 4, -3> rgb 1 }\n'
CLOSED_ROOM = """#version 3.7;
global_settings { assumed_gamma 1.0 }
camera { location <0, 1.2, -1> look_at <0, 1, 1> angle 70 }
sky_sphere { pigment { rgb 1 } }
difference {
  box { <-3.2, -0.2, -3.2>, <3.2, 3.2, 3.2> }
  box { <-3, 0, -3>, <3, 3, 3> }
  pigment { rgb 0.8 } finish { diffuse 0.8 }
}
sphere { <0, 0.5, 1.5>, 0.5 pigment { rgb <0.8, 0.3, 0.2> } }
"""


def tiny(out: Path, **changes) -> BakeOptions:
    base = dict(size=TINY, quality=get_quality("draft"), out=out, quiet=True)
    base.update(changes)
    return BakeOptions(**base)


def day(date: str, b=1.0, step: float = 15.0, **kw) -> Request:
    return Request.from_timeline(build_timeline(date, step_minutes=step, cloudiness=b,
                                                **PLACE, **kw))


def rel_rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b**2)))


@pytest.fixture(scope="module")
def open_scene(tmp_path_factory) -> Path:
    scene = tmp_path_factory.mktemp("scenes") / "open.pov"
    scene.write_text(OPEN_SCENE)
    return scene


@pytest.fixture(scope="module")
def june(tmp_path_factory):
    """The interior planned and baked for one June day at order 2 (key suns, b = 1)."""
    out = tmp_path_factory.mktemp("june") / "interior.povsky"
    options = tiny(out)
    request = day("2026-06-21")
    plan, result = plan_and_bake(INTERIOR, options, request)
    return plan, result, options, request


# --------------------------------------------------------------------------------------------
# pure: the least-squares BasisSpec


def _oracle_weights(kb, suns, b, lamps_gain=1.0, overcast_image=True, lamps_image=True):
    """The weights of a key-sun bake written out from eq. (12) and section 4.4: the clear
    sky's scale times the key suns' least squares, then the overcast scale, then the lamps."""
    clear, overcast = sky_scales(CLEAR, suns, b)
    cols = [clear[:, None] * kb.weights(suns)]
    if overcast_image:
        cols.append(overcast[:, None])
    if lamps_image:
        cols.append(np.full((len(clear), 1), lamps_gain))
    return np.hstack(cols)


def test_least_squares_spec_reproduces_key_sun_weights():
    poly = fit_indicatrix(CLEAR, 3)
    request = day("2026-06-21", b=0.4)
    kb = select_key_suns(poly, request.suns, 1e-3, sky=CLEAR)
    spec = BasisSpec(CLEAR, poly, kb.directions, True, True, steering_mode="least-squares",
                     tolerance=1e-3)
    assert isinstance(spec.steering, KeySunBasis)
    got = image_weights(spec, request.suns, request.b, lamps_gain=0.5)
    want = _oracle_weights(kb, request.suns, request.b, lamps_gain=0.5)
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)
    assert spec.steering.residual(request.suns).max() <= 1e-3
    clear_only = BasisSpec(CLEAR, poly, kb.directions, False, False,
                           steering_mode="least-squares")
    assert clear_only.overcast_key_residual > 0.05  # a day's key suns miss the overcast sky
    empty = BasisSpec(CLEAR, poly, np.zeros((0, 3)), True, False, steering_mode="least-squares")
    w = image_weights(empty, request.suns, 0.0)
    assert w.shape == (len(request), 1)
    assert np.all(empty.steering.residual(request.suns) == 1.0)
    with pytest.raises(PovskyError, match="steering mode"):
        BasisSpec(CLEAR, poly, kb.directions, True, False, steering_mode="magic")


def test_pilot_size():
    assert pilot_size((320, 240)) == (40, 30)
    assert pilot_size((48, 36)) == (16, 12)
    assert pilot_size((12, 9)) == (12, 9)


# --------------------------------------------------------------------------------------------
# sky terms the request never uses


@pytest.mark.povray
def test_overcast_request_bakes_one_overcast_image(open_scene, tmp_path):
    options = tiny(tmp_path / "b0")
    plan = make_plan(open_scene, options, day("2026-06-21", b=0.0))
    assert [im.kind for im in plan.images] == ["overcast"]
    assert plan.mode == "overcast-only" and plan.key_basis is None
    assert {item["what"] for item in plan.left_out} == {"sky basis", "lamps"}
    result = execute_plan(plan)
    assert result.timings["rendered"] == 1
    bake = load_bake(result.directory)
    assert bake.kinds == ["overcast"] and bake.manifest["sky"]["directions"] == "key-suns"
    w = bake.weights(plan.request.suns, plan.request.b)
    assert w.shape == (len(plan.request), 1) and np.all(w[:, 0] > 0)
    with pytest.raises(PovskyError, match="outside this bake's key-sun basis.*--full"):
        bake.weights(plan.request.suns[:3], 1.0)  # a clear sky: nothing to steer it with


@pytest.mark.povray
def test_clear_request_leaves_out_overcast_and_lampless_scene_the_lamps(open_scene, tmp_path):
    plan = make_plan(open_scene, tiny(tmp_path / "b1"), day("2026-06-21"))
    kinds = [im.kind for im in plan.images]
    assert "overcast" not in kinds and "lamps" not in kinds and set(kinds) == {"sky"}
    reasons = {item["what"]: item["reason"] for item in plan.left_out}
    assert "b = 1" in reasons["overcast"]
    assert "no light_source" in reasons["lamps"]
    assert plan.sky["overcast"] == "none"
    cloudy = make_plan(open_scene, tiny(tmp_path / "b1"), day("2026-06-21", b=0.5))
    assert [im.kind for im in cloudy.images][-1] == "overcast"
    assert "cannot stand in" in cloudy.images[-1].reason


@pytest.mark.povray
def test_scene_with_a_lamp_gets_a_lamps_layer(open_scene, tmp_path):
    scene = tmp_path / "lamp.pov"
    scene.write_text(OPEN_SCENE + LAMP)
    plan = make_plan(scene, tiny(tmp_path / "lamp"), day("2026-06-21"))
    assert plan.images[-1].kind == "lamps" and "light_source" in plan.images[-1].reason
    dropped = make_plan(scene, tiny(tmp_path / "lamp", lights="drop"), day("2026-06-21"))
    assert "lamps" not in [im.kind for im in dropped.images]


# --------------------------------------------------------------------------------------------
# directions the sun never takes


@pytest.mark.povray
@pytest.mark.parametrize("date", ["2026-06-21", "2026-12-21", "2026-03-20"])
def test_a_day_needs_2n_plus_1_to_2n_plus_3_key_suns(open_scene, tmp_path, date):
    request = day(date)
    # order 1: 2N+1..2N+3 reaches the complete (N+1)^2 = 4, and then the complete set is used
    first = make_plan(open_scene, tiny(tmp_path / "day", order=1), request)
    assert sum(im.kind == "sky" for im in first.images) <= 4
    assert first.mode in ("key-suns", "table")
    for N in (2, 3, 4):
        plan = make_plan(open_scene, tiny(tmp_path / "day", order=N), request)
        assert plan.mode == "key-suns"
        n_sky = sum(im.kind == "sky" for im in plan.images)
        # a day's suns lie on a circle: 2N+1 dimensions, + up to 2 for refraction and the
        # drift of the declination; shorter arcs (equinox, winter) are within 1e-3 with fewer
        assert plan.residual["rank"] <= n_sky <= 2 * N + 3, (N, n_sky)
        if date == "2026-06-21":
            assert n_sky >= 2 * N + 1, (N, n_sky)
        assert plan.residual["max"] <= 1e-3
        # every key sun is a requested sun, above the horizon like the request
        for im in plan.images:
            np.testing.assert_allclose(im.light.direction, request.suns[im.frame], atol=1e-12)
            assert im.light.direction[2] > 0
        gone = next(item for item in plan.left_out if item["what"] == "sky basis directions")
        assert gone["images"] == (N + 1) ** 2 - n_sky


@pytest.mark.povray
def test_key_sun_composite_equals_direct_polynomial_render(june):
    """Real key-sun basis images, least-squares weights: a requested sun's composite equals a
    direct render of its poly:2 sky (eq. 11) to <= 1e-3 relative RMS."""
    plan, result, options, request = june
    bake = load_bake(result.directory)
    assert bake.manifest["sky"]["steering"] == "least-squares"
    assert bake.manifest["sky"]["tolerance"] == 1e-3 and bake.manifest["sky"]["metric"] == "sky"
    # the manifest's spec gives the plan's weights for every requested frame
    w = bake.weights(request.suns, request.b)
    np.testing.assert_allclose(
        w, _oracle_weights(plan.key_basis, request.suns, request.b,
                           overcast_image=bake.spec.overcast_image,
                           lamps_image=bake.spec.lamps_image),
        rtol=1e-9, atol=1e-12)
    keys = {im.frame for im in plan.images}
    res = plan.key_basis.residual(request.suns)
    others = [i for i in np.argsort(res)[::-1] if i not in keys]
    basis = bake.load_basis().astype(np.float64)
    errors = []
    for i in (others[len(others) // 2], others[0]):  # a typical frame, the worst-represented
        composite = (w[i] @ basis).reshape(bake.height, bake.width, 3)
        az, el = math_to_compass(request.suns[i])
        light = direct_sky_light(options, "poly:2", (float(az), float(el)), 1.0)
        path, _ = render_light(INTERIOR, options, light)
        errors.append(rel_rms(composite, read_exr(path)))
    assert errors[0] <= 1e-3, errors
    # The residual is the sky's error over the whole hemisphere, not this room's: the worst
    # frame (09:00 here, sky residual 7.7e-4) measured 1.24e-3 in the image, which includes
    # the ~3e-4 linearity floor of half-float renders (docs/pov-facts.md).
    assert errors[1] <= 2.0 * res[others[0]] + 5e-4, (errors, res[others[0]])


@pytest.mark.povray
def test_a_later_request_reuses_every_image(june, tmp_path):
    plan, result, options, _ = june
    directory = tmp_path / "interior.povsky"
    shutil.copytree(result.directory, directory)
    opts = tiny(directory)
    december = day("2026-12-21")
    later = make_plan(INTERIOR, opts, december)
    n_june = len(plan.images)
    assert all(im.cached for im in later.images[:n_june])
    assert [im.key for im in later.images[:n_june]] == [im.key for im in plan.images]
    new = later.images[n_june:]
    assert new and not any(im.cached for im in new)
    assert all("new key sun" in im.reason for im in new)
    baked = execute_plan(later)
    # the June images and the escape pass's two are reused
    assert baked.timings["rendered"] == len(new) and baked.timings["reused"] == n_june + 2
    bake = load_bake(directory)
    both = np.vstack([plan.request.suns, december.suns])
    assert np.all(bake.coverage(both, 1.0)["ok"])  # the bake now covers June and December
    again = make_plan(INTERIOR, opts, plan.request)  # June again: nothing new
    assert all(im.cached for im in again.images) and len(again.images) == len(later.images)


@pytest.mark.povray
def test_compose_refuses_frames_outside_the_planned_basis(june):
    _, result, _, _ = june
    bake = load_bake(result.directory)
    december = day("2026-12-21")
    cov = bake.coverage(december.suns, 1.0)
    assert not np.all(cov["ok"]) and cov["residual"].max() > 1e-2
    with pytest.raises(PovskyError) as info:
        bake.weights(december.suns, 1.0)
    text = str(info.value)
    assert "outside this bake's key-sun basis" in text and "reuses every image" in text


# --------------------------------------------------------------------------------------------
# orders the scene does not need, a sky it cannot see


@pytest.mark.povray
def test_pilot_picks_the_lowest_order_meeting_the_tolerance(open_scene, tmp_path):
    options = tiny(tmp_path / "pilot")
    request = day("2026-06-21", step=30)
    plan = make_plan(open_scene, options, request, tolerance=0.3, max_order=6)
    pilot = plan.pilot
    chosen = pilot["chosen"]
    assert chosen["error"] <= 0.3 and plan.order == chosen["order"] and plan.fit == chosen["fit"]
    for row in pilot["orders"]:
        if row["order"] < chosen["order"]:
            assert row["error"] > 0.3  # every lower order misses the tolerance
    assert {r["fit"] for r in pilot["orders"]} == {"angle", "solid-angle"}
    assert len(pilot["references"]) == 12 and pilot["renders"] > 0
    assert pilot["size"] == [16, 12]
    assert any(item["what"] == "higher orders" for item in plan.left_out)
    # the pilot's images are in the bake directory, keyed: planning again renders nothing
    again = make_plan(open_scene, options, request, tolerance=0.3, max_order=6)
    assert again.pilot["rendered"] == 0 and again.pilot["chosen"] == chosen
    # a later request keeps the bake's order when that meets the tolerance and extending the
    # bake renders no more than a fresh bake at the lowest order would
    execute_plan(again)
    december = day("2026-12-21", step=30)
    later = make_plan(open_scene, options, december, tolerance=0.3, max_order=6)
    shutil.copytree(options.out, tmp_path / "fresh")
    (tmp_path / "fresh" / "manifest.json").unlink()
    fresh = make_plan(open_scene, tiny(tmp_path / "fresh"), december, tolerance=0.3,
                      max_order=6)
    assert len(later.to_render) <= len(fresh.to_render)
    if later.order != fresh.order:
        assert later.order == plan.order and any("extending it" in n for n in later.notes)
    with pytest.raises(PovskyError, match="no order up to 1 meets --tolerance"):
        make_plan(open_scene, options, request, tolerance=1e-4, max_order=1)
    with pytest.raises(PovskyError, match="one or the other"):
        make_plan(open_scene, options, request, tolerance=0.1, full=True)


@pytest.mark.povray
def test_closed_room_stops_before_any_full_size_render(tmp_path):
    scene = tmp_path / "closed.pov"
    scene.write_text(CLOSED_ROOM)
    out = tmp_path / "closed.povsky"
    with pytest.raises(PovskyError, match="cannot see the sky at all"):
        make_plan(scene, tiny(out), day("2026-06-21"))
    sizes = {tuple(json.loads(p.read_text())["size"]) for p in finished_records(out)}
    assert sizes == {pilot_size(TINY)}  # only the probe was rendered
    assert not (out / "manifest.json").exists()


@pytest.mark.povray
def test_a_render_that_fails_at_povray_start_up_is_run_again(open_scene, tmp_path):
    from povsky.bake.baker import ensure_images
    from povsky.bake.context import prepare
    from povsky.pov.lights import overcast_light
    from povsky.pov.runner import LocalRunner, RenderResult

    class Flaky:
        """Fails the first job as POV-Ray does on a loaded machine, then runs for real."""

        def __init__(self):
            self.calls = 0
            self.real = LocalRunner(1)

        def run(self, jobs, progress=None):
            self.calls += 1
            if self.calls == 1:
                job = jobs[0]
                job.log.parent.mkdir(parents=True, exist_ok=True)
                job.log.write_text("Timed out waiting for worker thread startup\n")
                yield RenderResult(job, False, 0.1, "POV-Ray exited with status 1")
                return
            yield from self.real.run(jobs, progress)

    ctx = prepare(open_scene, tiny(tmp_path / "flaky"))
    runner = Flaky()
    (record,), timings = ensure_images(ctx, [overcast_light()], runner)
    assert runner.calls == 2 and timings["rendered"] == 1
    assert read_exr(ctx.directory / record["file"]).shape == (TINY[1], TINY[0], 3)


# --------------------------------------------------------------------------------------------
# the command line


def run(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


DAY_ARGS = ["--date", "2026-06-21", "--lat", "39.95", "--lon", "-75.19",
            "--tz", "America/New_York"]


@pytest.mark.povray
def test_plan_json_lists_every_image_with_its_reason(open_scene, tmp_path):
    scene = tmp_path / "lamp.pov"
    scene.write_text(OPEN_SCENE + LAMP)
    out = tmp_path / "cli.povsky"
    steerable = ("--basis", "steerable")  # key times are the default (tests/bake/test_keyplan)
    result = run("plan", str(scene), *DAY_ARGS, "--cloudiness", "0.5", "--size", "48x36",
                 "--out", str(out), "--quiet", "--json", *steerable)
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    kinds = [im["kind"] for im in data["images"]]
    assert kinds[-2:] == ["overcast", "lamps"] and 5 <= kinds.count("sky") <= 7
    for im in data["images"]:
        assert im["reason"] and im["kind"] in ("sky", "overcast", "lamps")
        assert (im["sun"] is None) == (im["kind"] != "sky")
        assert im["cached"] is False
    assert any(item["what"] == "sky basis directions" for item in data["left_out"])
    assert data["estimate"]["to_render"] == len(kinds)
    assert data["estimate"]["seconds_per_image"] > 0 and data["estimate"]["source"]
    assert data["sky"]["directions"] == "key-suns" and data["residual"]["max"] <= 1e-3
    assert data["basis"]["chosen"] == "steerable" and "asked for" in data["basis"]["why"]
    assert not (out / "manifest.json").exists()  # plan bakes nothing
    text = run("plan", str(scene), *DAY_ARGS, "--size", "48x36", "--out", str(out), "--quiet",
               *steerable)
    assert text.exit_code == 0 and "left out:" in text.output and "key sun 1 of" in text.output
    both = run("plan", str(scene), *DAY_ARGS, "--order", "3", "--tolerance", "0.1",
               "--out", str(out), "--quiet")
    assert both.exit_code == 2 and "not both" in both.output


@pytest.mark.povray
def test_bake_and_animate_use_the_plan(open_scene, tmp_path):
    out = tmp_path / "open.povsky"
    baked = run("bake", str(open_scene), *DAY_ARGS, "--cloudiness", "0", "--size", "48x36",
                "--out", str(out), "--quiet")
    assert baked.exit_code == 0, baked.output
    assert "overcast-only" in baked.output and "1 rendered" in baked.output
    video = tmp_path / "day.mp4"
    anim = run("animate", str(open_scene), *DAY_ARGS, "--start", "11:00", "--end", "13:00",
               "--step", "30", "--size", "48x36", "--out", str(out), "--quiet",
               "-o", str(video), "--basis", "steerable")
    assert anim.exit_code == 0, anim.output
    assert video.stat().st_size > 0 and "plan (key-suns" in anim.output
    assert len(load_bake(out).directions) <= 5  # 5 frames of one day: at most 5 key suns
    full = run("bake", str(open_scene), "--size", "48x36", "--out", str(out), "--quiet")
    assert full.exit_code == 0 and "baked 10 images" in full.output  # plain bake: the paper's
