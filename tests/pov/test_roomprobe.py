"""The room probe (povsky.pov.roomprobe): the camera's room measured by POV-Ray.

Real renders (two tiny mesh_camera images per probe, ~0.8 s each); each scene is probed once
per module.  Scenes: the bundled interior (5 x 4 x 2.8 m, open windows south and west), the
bundled outdoor scene (no room), and tests/scenes/rooms/: an L-shaped room with a glazed
window, an office block outside it, furniture and an emitting lamp; a z-up room whose camera
location POV-Ray must evaluate.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.errors import PovskyError
from povsky.pov.roomprobe import Room, _band_wall, mesh_sdl, probe_room, room_sensors

ROOT = Path(__file__).resolve().parents[2]
INTERIOR = ROOT / "scenes" / "interior.pov"
OUTDOOR = ROOT / "scenes" / "outdoor.pov"
ROOMS = ROOT / "tests" / "scenes" / "rooms"
Y_UP = np.array([0.0, 1.0, 0.0])
Z_UP = np.array([0.0, 0.0, 1.0])
CM = 0.02  # "within a few cm"


def _area(outline: np.ndarray) -> float:
    x, y = outline[:, 0], outline[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _probe(tmp_path_factory, scene: Path, up: np.ndarray, **kw) -> Room:
    return probe_room(scene, tmp_path_factory.mktemp("room"), up, **kw)


@pytest.fixture(scope="module")
def interior(tmp_path_factory) -> Room:
    return _probe(tmp_path_factory, INTERIOR, Y_UP)


@pytest.fixture(scope="module")
def lroom(tmp_path_factory) -> Room:
    return _probe(tmp_path_factory, ROOMS / "_lroom.pov", Y_UP)


@pytest.fixture(scope="module")
def zup(tmp_path_factory) -> Room:
    return _probe(tmp_path_factory, ROOMS / "_zup.pov", Z_UP)


def _check_rectangle(room: Room, a0: float, b0: float, a1: float, b1: float) -> None:
    lo, hi = room.outline.min(axis=0), room.outline.max(axis=0)
    assert np.allclose(lo, [a0, b0], atol=CM) and np.allclose(hi, [a1, b1], atol=CM)
    assert _area(room.outline) == pytest.approx((a1 - a0) * (b1 - b0), abs=0.1)
    # every outline point lies on one of the four walls (within a few cm)
    x, y = room.outline[:, 0], room.outline[:, 1]
    off = np.min(np.abs(np.stack([x - a0, x - a1, y - b0, y - b1])), axis=0)
    assert off.max() < CM


# --- real renders -----------------------------------------------------------------------------


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_interior_is_its_5_by_4_room_despite_the_open_windows(interior: Room) -> None:
    assert interior.camera == pytest.approx((4.6, 1.55, 0.45))
    assert interior.floor == pytest.approx(0.0, abs=0.005)
    assert interior.ceiling == pytest.approx(2.8, abs=0.005)
    assert interior.axes == (0, 2)
    assert interior.enclosed
    _check_rectangle(interior, 0.0, 0.0, 5.0, 4.0)
    inside = interior.contains(np.array([[2.5, 2.0], [0.1, 3.9], [-0.3, 2.0], [2.5, -0.3]]))
    assert inside.tolist() == [True, True, False, False]


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_interior_work_plane_covers_the_floor(interior: Room) -> None:
    sensors = room_sensors(interior, Y_UP, 0.8, 0.5)
    assert len(sensors) == 80 and sensors.grid == (8, 10)
    assert np.allclose(sensors.points[:, 1], 0.8, atol=0.005)
    assert np.allclose(sensors.normals, [0.0, 1.0, 0.0])
    assert sensors.points[:, 0].min() == pytest.approx(0.25, abs=CM)
    assert sensors.points[:, 2].max() == pytest.approx(3.75, abs=CM)
    assert sensors.plane is not None and sensors.plane.shape == (8, 10)
    # a 0.6 m inset from the walls keeps the cells whose centre is >= 0.6 m inside
    inset = room_sensors(interior, Y_UP, 0.8, 0.5, inset=0.6)
    assert len(inset) == 8 * 6 and inset.grid is None


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_the_rewritten_sky_copy_gives_the_same_room(tmp_path, interior: Room) -> None:
    from povsky.pov.rewrite import rewrite
    from povsky.pov.scene import analyze

    copy = rewrite(analyze(INTERIOR), tmp_path / "copy", "drop", layer="sky")
    room = probe_room(copy.main, tmp_path / "work", Y_UP, library_paths=copy.library_paths)
    assert room.floor == pytest.approx(interior.floor, abs=1e-6)
    assert room.ceiling == pytest.approx(interior.ceiling, abs=1e-6)
    assert np.allclose(room.outline, interior.outline, atol=1e-6)


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_l_shaped_room_with_glass_furniture_and_a_lamp(lroom: Room) -> None:
    assert lroom.floor == pytest.approx(0.0, abs=0.005)
    assert lroom.ceiling == pytest.approx(2.5, abs=0.005)  # the lamp above is a minority
    assert lroom.enclosed
    lo, hi = lroom.outline.min(axis=0), lroom.outline.max(axis=0)
    # the glazed east window (office block at x = 9 behind it) and the sofa against the west
    # wall do not move the walls
    assert np.allclose(lo, [0.0, 0.0], atol=CM) and np.allclose(hi, [6.0, 6.0], atol=CM)
    assert _area(lroom.outline) == pytest.approx(27.0, abs=0.15)
    probe = np.array([[1.5, 1.5], [5.0, 1.0], [1.0, 5.0], [4.5, 4.5], [5.0, 5.0], [9.5, 1.0]])
    assert lroom.contains(probe).tolist() == [True, True, True, False, False, False]
    sensors = room_sensors(lroom, Y_UP, 0.75, 0.5)
    assert len(sensors) == 108  # 27 m2 of 0.5 m cells: none in the missing quarter
    assert sensors.grid is None and sensors.plane is None
    ab = sensors.points[:, [0, 2]]
    assert not np.any((ab[:, 0] > 3.0) & (ab[:, 1] > 3.0))
    assert np.allclose(sensors.points[:, 1], 0.75, atol=0.005)


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_z_up_room_with_a_computed_camera(zup: Room) -> None:
    assert zup.camera == pytest.approx((1.0, 1.0, 1.5), abs=1e-9)  # POV-Ray evaluated it
    assert zup.axes == (0, 1)
    assert zup.floor == pytest.approx(0.0, abs=0.005)
    assert zup.ceiling == pytest.approx(2.6, abs=0.005)
    _check_rectangle(zup, 0.0, 0.0, 4.0, 3.0)
    sensors = room_sensors(zup, Z_UP, 0.8, 1.0)
    assert sensors.grid == (3, 4)
    assert np.allclose(sensors.points[:, 2], 0.8, atol=0.005)
    assert np.allclose(sensors.normals, [0.0, 0.0, 1.0])


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_outdoor_scene_has_no_room(tmp_path) -> None:
    with pytest.raises(PovskyError) as err:
        probe_room(OUTDOOR, tmp_path, Z_UP)
    text = str(err.value)
    assert "outdoor.pov" in text and "no room around its camera" in text
    assert "--plane-rect a0,b0,a1,b1" in text and "open site" in text
    assert "\n" not in text


@pytest.mark.povray
@pytest.mark.timeout(120)
@pytest.mark.parametrize("height", [5.0, -0.5, 0.0, float("nan")])
def test_a_height_outside_the_room_names_floor_and_ceiling(interior: Room, height) -> None:
    with pytest.raises(PovskyError) as err:
        room_sensors(interior, Y_UP, height, 0.5)
    text = str(err.value)
    assert "interior.pov" in text and "floor at" in text and "ceiling at 2.8" in text
    assert "--plane" in text and "between 0 and 2.8" in text


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_probe_height_above_the_ceiling_is_refused(tmp_path) -> None:
    with pytest.raises(PovskyError, match=r"_zup\.pov: a work plane 5 above the floor .*"
                                          r"ceiling at 2\.6"):
        probe_room(ROOMS / "_zup.pov", tmp_path, Z_UP, height_above_floor=5.0)


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_one_probe_height_reads_the_window_as_an_opening(tmp_path) -> None:
    """At 1.5 m the horizontal rays pass the open windows: those azimuths escape or hit the
    window frames outside the wall line (frames at -0.13..-0.07 m), and the outline bridges
    the escapes (the bands near the ceiling are what find the wall line)."""
    room = probe_room(INTERIOR, tmp_path, Y_UP, height_above_floor=1.5, rays=180)
    assert not room.enclosed
    assert len(room.outline) < 180
    lo, hi = room.outline.min(axis=0), room.outline.max(axis=0)
    assert np.all(lo > -0.14) and np.all(hi < [5.02, 4.02])
    assert lo.min() < -0.05  # the frames, not the wall line


# --- pure math --------------------------------------------------------------------------------


def _rect_room(a0: float, b0: float, a1: float, b1: float) -> Room:
    outline = np.array([[a0, b0], [a1, b0], [a1, b1], [a0, b1]])
    return Room((0.0, 0.0, 0.0), 0.0, 3.0, outline, (0, 2), True, "r.pov")


_coord = st.floats(-50, 50, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(_coord, _coord, st.floats(0.1, 20), st.floats(0.1, 20),
       st.lists(st.tuples(_coord, _coord), min_size=1, max_size=20))
def test_contains_and_wall_distance_of_a_rectangle(a0, b0, w, d, pts) -> None:
    room = _rect_room(a0, b0, a0 + w, b0 + d)
    p = np.array(pts)
    dx = np.minimum(p[:, 0] - a0, a0 + w - p[:, 0])
    dy = np.minimum(p[:, 1] - b0, b0 + d - p[:, 1])
    inside = (dx > 1e-9) & (dy > 1e-9)
    clear = (np.abs(dx) > 1e-9) & (np.abs(dy) > 1e-9)  # not on a wall's line
    assert np.array_equal(room.contains(p)[clear], inside[clear])
    dist = room.wall_distance(p)
    expect_in = np.minimum(dx, dy)
    ox, oy = np.maximum(-dx, 0.0), np.maximum(-dy, 0.0)
    expect = np.where(inside, expect_in, np.hypot(ox, oy))
    assert np.allclose(dist[clear], expect[clear], atol=1e-9 * (1 + np.abs(p).max()))


@settings(max_examples=100, deadline=None)
@given(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
    lambda v: np.linalg.norm(v) > 1e-3))
def test_mesh_triangles_point_along_their_rays(direction) -> None:
    """Each ray's triangle: centroid at the origin, (v1 - v0) x (v2 - v0) against the ray:
    the winding POV-Ray's (left-handed) mesh_camera casts along +d (the real-render tests
    would find the floor above the camera with the other one)."""
    import re

    d = np.array(direction) / np.linalg.norm(direction)
    o = np.array([[3.0, -2.0, 7.5]])
    sdl = mesh_sdl("R", o, d[None, :])
    v = np.array([[float(c) for c in m.split(",")]
                  for m in re.findall(r"<([^<>]*,[^<>]*,[^<>]*)>", sdl)[:3]])
    assert np.allclose(v.mean(axis=0), o[0], atol=1e-8)
    n = np.cross(v[1] - v[0], v[2] - v[0])
    assert np.dot(n / np.linalg.norm(n), d) < -(1 - 1e-6)


def test_band_wall_takes_the_highest_agreed_distance() -> None:
    """Heights top first; columns: a plain wall; a window head below the two highest rays
    (the rest go out to a block 5 away); a lamp in front of the four lower rays; a thin
    cable at the highest ray only; every ray escaping; one hit with no agreement; no
    reading at all (inside a solid) but two hits."""
    inf, nan = np.inf, np.nan
    part = np.array([[3.0, 3.0, 3.0, 2.0, inf, 4.0, nan],
                     [3.0, 3.0, 3.0, 3.0, inf, inf, nan],
                     [3.0, 5.0, 1.2, 3.0, inf, inf, nan],
                     [3.0, 5.0, 1.2, 3.0, inf, inf, 2.5],
                     [3.0, 5.0, 1.2, 3.0, inf, inf, 2.5],
                     [3.0, 5.0, 1.2, 3.0, inf, inf, nan]])  # (heights, azimuths)
    got = _band_wall(part, 0.003)
    assert got.tolist() == [3.0, 3.0, 3.0, 3.0, inf, 4.0, 2.5]


def test_room_sensors_refuses_a_bad_spacing() -> None:
    from povsky.errors import ParameterError

    with pytest.raises(ParameterError, match="spacing"):
        room_sensors(_rect_room(0, 0, 5, 4), Y_UP, 0.8, 0.0)


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_a_camera_inside_a_solid_is_refused(tmp_path) -> None:
    with pytest.raises(PovskyError) as err:
        probe_room(ROOMS / "_insolid.pov", tmp_path, Y_UP)
    text = str(err.value)
    assert "_insolid.pov: the camera at <0, 1, 0> is inside a solid object" in text
    assert "--plane-rect" in text


@pytest.mark.povray
@pytest.mark.timeout(120)
def test_no_camera_statement_probes_from_the_origin(tmp_path) -> None:
    room = probe_room(ROOMS / "_nocamera.pov", tmp_path, Y_UP, rays=360)
    assert room.camera == (0.0, 0.0, 0.0)
    assert room.floor == pytest.approx(-1.3, abs=0.005)
    assert room.ceiling == pytest.approx(1.3, abs=0.005)
    _check_rectangle(room, -2.8, -1.8, 2.8, 1.8)
