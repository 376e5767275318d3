"""Sensor points: .pts files (every bad input a FILE:LINE message), work-plane grids, and the
SensorSet's checks, checksum and JSON round trip."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.errors import ParameterError, PovskyError
from povsky.sensors.points import (
    MAX_SENSORS,
    PlaneGrid,
    SensorSet,
    parse_rect,
    plane_grid,
    points_text,
    read_points,
)

FORMAT = "x y z nx ny nz"


def write(tmp_path, text, name="s.pts"):
    path = tmp_path / name
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    return path


# --------------------------------------------------------------------------------------------
# points files


def test_a_points_file_with_comments_commas_and_blank_lines(tmp_path):
    path = write(tmp_path, "# sensors\n\n1 2 3 0 2 0\n  4,5,6, 0,0,-3   # desk\r\n7\t8 9 1 1 0")
    s = read_points(path)
    assert len(s) == 3 and s.source == "s.pts" and s.grid is None and s.plane is None
    assert s.points.tolist() == [[1, 2, 3], [4, 5, 6], [7, 8, 9]]
    np.testing.assert_allclose(s.normals, [[0, 1, 0], [0, 0, -1], [2 ** -0.5, 2 ** -0.5, 0]])
    assert s.points.dtype == np.float64 and not s.points.flags.writeable


def test_a_utf8_byte_order_mark_is_skipped(tmp_path):
    assert len(read_points(write(tmp_path, b"\xef\xbb\xbf1 2 3 0 1 0\n"))) == 1


def test_a_huge_finite_normal_is_normalised(tmp_path):
    s = read_points(write(tmp_path, "0 0 0 1e308 1e308 0\n0 0 0 0 5e-324 0\n"))
    np.testing.assert_allclose(s.normals, [[2 ** -0.5, 2 ** -0.5, 0], [0, 1, 0]])


@pytest.mark.parametrize("text, words", [
    ("1 2 3 0 1 0\n1 2 3 0 1\n", "s.pts:2: expected 6 numbers (x y z nx ny nz); got 5"),
    ("1 2 3 0 1 0 7\n", "s.pts:1: expected 6 numbers"),
    ("# c\n1 2 x 0 1 0\n", "s.pts:2: z 'x' is not a number"),
    ("1 2 3 0 1 0\n1 nan 3 0 1 0\n", "s.pts:2: y is NaN"),
    ("1 2 3 NaN 1 0\n", "s.pts:1: nx is NaN"),
    ("1 2 3 0 inf 0\n", "s.pts:1: ny is infinite"),
    ("1e999 2 3 0 1 0\n", "s.pts:1: x is infinite"),
    ("\n\n1 2 3 0 0 0\n", "s.pts:3: the normal (nx ny nz) is zero"),
    ("1,,2,3,0,1\n", "s.pts:1: an empty field"),
    ("1,2,3,0,1,0,\n", "s.pts:1: an empty field"),
    ("", "s.pts: no sensors"),
    ("# only a comment\n\n   \n", "s.pts: no sensors"),
    (b"1 2 3 0 1 0\n\xff\xfe\x00\x01\n", "s.pts:2: binary data"),
    (b"1 2 3 0 1 0\n1 2 3 0 1 0\x00\n", "s.pts:2: binary data"),
    ("1 2 3 0 1 0\n".encode("utf-16"), "s.pts:1: binary data (or UTF-16 text)"),
    ("1 2 3 0 1 0\n" + "1" * 20_000, "s.pts:2: line longer than 10,000 characters"),
])
def test_a_bad_points_file_names_the_file_and_line(tmp_path, text, words):
    with pytest.raises(PovskyError) as err:
        read_points(write(tmp_path, text))
    message = str(err.value)
    assert words in message and "\n" not in message
    assert str(tmp_path) in message


def test_bad_lines_far_into_a_file_are_found_exactly(tmp_path):
    """The batched parser names the exact line beyond its first batch (line 20 001)."""
    good = "0.5 0.8 0.5 0 1 0\n" * 20_000
    for bad, words in (("0.5 0.8 nan 0 1 0\n", "z is NaN"), ("1 2 3 0 0 0\n", "is zero"),
                       ("1 2 3\n", "got 3"), ("1 2 3 a 1 0\n", "nx 'a' is not")):
        with pytest.raises(PovskyError, match=rf"s.pts:20001: .*{words}"):
            read_points(write(tmp_path, good + bad + good))


def test_line_numbers_hold_across_blocks_of_comments_and_blank_lines(tmp_path):
    """3 MB of comments, blank and space-only lines (several 1 MB blocks) before a bad line;
    a line that starts with a no-break space is a sensor line, not a blank one."""
    filler = "# a comment\n\n   \t\n" * 100_000
    text = "\u00a01 2 3 0 1 0\n" + filler + "4 5 6 0 0 1 # desk\n" + filler + "7 8 9 0 1\n"
    with pytest.raises(PovskyError, match=r"s.pts:600003: expected 6 numbers"):
        read_points(write(tmp_path, text))
    s = read_points(write(tmp_path, text.rsplit("7 8 9", 1)[0]))
    assert s.points.tolist() == [[1, 2, 3], [4, 5, 6]]


def test_the_first_bad_line_is_named(tmp_path):
    """Of several bad lines in one batch, or before the sensor limit, the first."""
    text = "1 2 3 0 0 0\n1 2 nan 0 1 0\n1 2 3\n"
    with pytest.raises(PovskyError, match=r"s.pts:1: the normal"):
        read_points(write(tmp_path, text))
    with pytest.raises(PovskyError, match=r"s.pts:2: z is NaN"):
        read_points(write(tmp_path, "1 2 3 0 1 0\n" + text[12:]))
    lines = "1 2 3 0 1 0\n" * 99_990 + "1 2 3 0 1\n" + "1 2 3 0 1 0\n" * 20
    with pytest.raises(PovskyError, match=r"s.pts:99991: expected 6 numbers"):
        read_points(write(tmp_path, lines))


def test_random_bytes_are_refused_as_binary(tmp_path):
    data = np.random.default_rng(31).integers(0, 256, 3000, dtype=np.uint8).tobytes()
    with pytest.raises(PovskyError, match=r"s.pts:\d+: binary data"):
        read_points(write(tmp_path, data))


def test_a_folder_and_a_missing_file(tmp_path):
    with pytest.raises(PovskyError, match="is a folder, not a points file"):
        read_points(tmp_path)
    with pytest.raises(PovskyError, match=r"nope.pts: no such points file"):
        read_points(tmp_path / "nope.pts")


def test_ten_million_lines_are_refused_at_the_first_beyond_the_limit(tmp_path):
    """10^7 sensor lines (180 MB, written as one repeated block): refused naming the file,
    the line just beyond the limit and the limit, without reading the file whole."""
    block = ("0.5 0.8 0.5 0 1 0\n" * 10_000).encode()
    path = tmp_path / "huge.pts"
    with path.open("wb") as f:
        for _ in range(1000):
            f.write(block)
    with pytest.raises(PovskyError) as err:
        read_points(path)
    assert f"huge.pts:{MAX_SENSORS + 1}: more than 100,000 sensors" in str(err.value)


def test_exactly_the_limit_is_taken(tmp_path):
    path = write(tmp_path, "# limit\n" + "1 2 3 0 0 1\n" * MAX_SENSORS)
    assert len(read_points(path)) == MAX_SENSORS


finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
normal = st.tuples(finite, finite, finite).filter(lambda n: max(map(abs, n)) > 1e-3)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(finite, finite, finite, normal), min_size=1, max_size=30),
       st.sampled_from([" ", ",", ", ", "\t", " , "]))
def test_read_points_reads_back_what_a_writer_wrote(tmp_path_factory, rows, sep):
    points = np.array([r[:3] for r in rows])
    normals = np.array([r[3] for r in rows])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    lines = [sep.join(repr(v) for v in (*p, *n))
             for p, n in zip(points.tolist(), normals.tolist(), strict=True)]
    path = write(tmp_path_factory.mktemp("pts"), "# written\n" + "\n".join(lines) + "\n")
    s = read_points(path)
    np.testing.assert_array_equal(s.points, points)
    np.testing.assert_allclose(s.normals, normals, atol=1e-15)
    again = read_points(write(path.parent, points_text(s), "again.pts"))
    assert again == s and again.sha256() == s.sha256()


# --------------------------------------------------------------------------------------------
# work planes


def test_a_y_up_plane_grid_by_hand():
    s = plane_grid((0, 1, 0), 0.8, (0, 0, 2, 1), 0.5)
    assert s.grid == (2, 4) and len(s) == 8
    assert s.points[:5].tolist() == [[0.25, 0.8, 0.25], [0.75, 0.8, 0.25], [1.25, 0.8, 0.25],
                                     [1.75, 0.8, 0.25], [0.25, 0.8, 0.75]]
    assert np.all(s.normals == [0, 1, 0])
    assert s.plane == PlaneGrid((0.0, 1.0, 0.0), 0.8, (0, 2), (0, 0, 2, 1), 0.5, (2, 4))
    assert s.source.startswith("work plane 0.8 above y=0 (8 points")


def test_a_z_up_and_a_down_plane():
    s = plane_grid((0, 0, 1), 2.0, (-1, -1, 1, 1), 1.0)
    assert s.plane.axes == (0, 1) and set(s.points[:, 2]) == {2.0}
    down = plane_grid((0, -1, 0), 0.8, (0, 0, 1, 1), 1.0)
    assert down.points.tolist() == [[0.5, -0.8, 0.5]] and down.normals.tolist() == [[0, -1, 0]]


def test_a_rectangle_smaller_than_the_spacing_is_one_cell():
    s = plane_grid((0, 1, 0), 0.0, (0, 0, 0.1, 0.1), 5.0)
    assert s.grid == (1, 1) and s.points.tolist() == [[0.05, 0.0, 0.05]]


@settings(max_examples=150, deadline=None)
@given(st.sampled_from([(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]),
       st.floats(-100, 100), st.floats(-50, 50), st.floats(-50, 50),
       st.floats(0.01, 30), st.floats(0.01, 30), st.floats(0.2, 5))
def test_grid_points_lie_in_the_rect_on_the_plane(up, height, a0, b0, w, d, spacing):
    rect = (a0, b0, a0 + w, b0 + d)
    w, d = rect[2] - rect[0], rect[3] - rect[1]  # as the rectangle holds them (rounded)
    s = plane_grid(up, height, rect, spacing)
    rows, cols = s.grid
    assert len(s) == rows * cols == s.plane.shape[0] * s.plane.shape[1]
    assert cols == max(1, round(w / spacing)) and rows == max(1, round(d / spacing))
    np.testing.assert_allclose(s.points @ np.array(up, float), height, atol=1e-9)
    ia, ib = s.plane.axes
    assert np.all((s.points[:, ia] > rect[0]) & (s.points[:, ia] < rect[2]))
    assert np.all((s.points[:, ib] > rect[1]) & (s.points[:, ib] < rect[3]))
    assert np.all(s.normals == np.array(up, float))
    # the cells' pitch is the asked spacing to within half a spacing over the cells
    for length, n, axis in ((w, cols, ia), (d, rows, ib)):
        pitch = length / n
        if length >= spacing:
            assert abs(pitch - spacing) <= 0.5 * spacing / n + 1e-12
        if n > 1:
            steps = np.diff(np.unique(s.points[:, axis]))
            np.testing.assert_allclose(steps, pitch, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("up", [(0.6, 0.8, 0), (0, 2, 0), (0, 0, 0), (1, 1, 0), (0, 1)])
def test_a_tilted_up_asks_for_a_points_file(up):
    with pytest.raises(ParameterError, match="axis-aligned up.*points file") as err:
        plane_grid(up, 0.8, (0, 0, 1, 1), 0.5)
    assert err.value.parameter == "plane"


@pytest.mark.parametrize("rect, spacing, parameter, words", [
    ((0, 0, 1, 1), 0.0, "spacing", "positive finite spacing"),
    ((0, 0, 1, 1), -1.0, "spacing", "positive finite spacing"),
    ((0, 0, 1, 1), math.nan, "spacing", "positive finite spacing"),
    ((0, 0, 1, 1), math.inf, "spacing", "positive finite spacing"),
    ((0, 0, 0, 1), 0.5, "rect", "a0 < a1 and b0 < b1"),
    ((2, 0, 1, 1), 0.5, "rect", "a0 < a1 and b0 < b1"),
    ((0, 1, 1, 1), 0.5, "rect", "a0 < a1 and b0 < b1"),
    ((0, 0, math.nan, 1), 0.5, "rect", "finite"),
    ((0, 0, 1), 0.5, "rect", "four finite numbers"),
    ((0, 0, 100, 100), 0.1, "spacing", "1,000 x 1,000 = 1,000,000 points is more than"),
    ((0, 0, 5, 4), 1e-300, "spacing", "makes more points than"),
])
def test_a_bad_plane_is_refused_naming_the_parameter(rect, spacing, parameter, words):
    with pytest.raises(ParameterError) as err:
        plane_grid((0, 1, 0), 0.8, rect, spacing)
    assert err.value.parameter == parameter and words in str(err.value)


def test_too_many_points_suggests_a_spacing_that_fits():
    with pytest.raises(ParameterError, match=r"at least ([\d.]+)\)") as err:
        plane_grid((0, 1, 0), 0.8, (0, 0, 100, 37), 0.05)
    suggested = float(str(err.value).rsplit("at least ", 1)[1].rstrip(")"))
    assert len(plane_grid((0, 1, 0), 0.8, (0, 0, 100, 37), suggested)) <= MAX_SENSORS


def test_a_non_finite_height():
    with pytest.raises(ParameterError, match="finite height"):
        plane_grid((0, 1, 0), math.nan, (0, 0, 1, 1), 0.5)


def test_parse_rect():
    assert parse_rect("0, -1.5,5,4") == (0.0, -1.5, 5.0, 4.0)
    for text in ("", "1,2,3", "1,2,3,4,5", "a,b,c,d", "0,0,nan,1", "0,0,inf,1", "1,0,0,1"):
        with pytest.raises(ParameterError) as err:
            parse_rect(text)
        assert err.value.parameter == "rect" and "\n" not in str(err.value)


# --------------------------------------------------------------------------------------------
# the SensorSet


def test_the_checksum_and_a_json_round_trip():
    s = plane_grid((0, 1, 0), 0.8, (0, 0, 3, 2), 1 / 3)
    import hashlib

    assert s.sha256() == hashlib.sha256(s.points.tobytes() + s.normals.tobytes()).hexdigest()
    back = SensorSet.from_json(json.loads(json.dumps(s.to_json())))
    assert back == s and back.sha256() == s.sha256() and back.plane == s.plane
    assert back.grid == s.grid and back.source == s.source


def test_a_damaged_manifest_record_is_refused():
    record = plane_grid((0, 1, 0), 0.8, (0, 0, 1, 1), 0.5).to_json()
    record["points"][0][0] += 1e-9
    with pytest.raises(PovskyError, match="checksum"):
        SensorSet.from_json(record)
    for bad in ({}, {"points": "x", "normals": [], "source": ""}, []):
        with pytest.raises(PovskyError, match="stored sensor set"):
            SensorSet.from_json(bad)


@pytest.mark.parametrize("points, normals, grid, words", [
    (np.zeros((2, 2)), np.zeros((2, 2)), None, "(S, 3)"),
    (np.zeros((2, 3)), np.array([[0, 1, 0]]), None, "one normal per point"),
    (np.zeros((0, 3)), np.zeros((0, 3)), None, "at least one sensor"),
    (np.zeros((1, 3)), np.array([[0, 2, 0]]), None, "unit vectors"),
    (np.array([[np.nan, 0, 0]]), np.array([[0, 1, 0]]), None, "finite"),
    (np.zeros((2, 3)), np.array([[0, 1, 0]] * 2), (3, 1), "rows * cols"),
])
def test_a_sensor_set_checks_its_arrays(points, normals, grid, words):
    with pytest.raises(ParameterError) as err:
        SensorSet(points, normals, "test", grid)
    assert words in str(err.value)


def test_a_sensor_set_checks_its_plane():
    points, normals = np.zeros((2, 3)), np.array([[0.0, 1.0, 0.0]] * 2)
    plane = PlaneGrid((0.0, 1.0, 0.0), 0.0, (0, 2), (0.0, 0.0, 1.0, 1.0), 1.0, (2, 1))
    assert SensorSet(points, normals, "t", (2, 1), plane).plane == plane
    with pytest.raises(ParameterError, match="the plane's shape to be the grid None"):
        SensorSet(points, normals, "t", None, plane)
    with pytest.raises(ParameterError, match="expected a PlaneGrid or None; got dict"):
        SensorSet(points, normals, "t", (2, 1), plane.to_json())
