"""Tests for povsky.report.daylightfiles: the points CSV, the hourly .ill file and the JSON
summary of ``povsky daylight``: round trips, streaming speed, NaN as null, clear refusals."""

from __future__ import annotations

import datetime as dt
import json
import math
import time

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from povsky.errors import ParameterError, PovskyError
from povsky.report.daylightfiles import (
    read_ill,
    read_points_csv,
    write_ill,
    write_points_csv,
    write_summary_json,
)
from povsky.sensors.points import SensorSet


def _sensors(n: int) -> SensorSet:
    rng = np.random.default_rng(n)
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return SensorSet(rng.uniform(-10, 10, size=(n, 3)), normals, "points.pts")


def _listing(folder) -> set:
    return {p.relative_to(folder) for p in folder.rglob("*")}


def test_points_csv_header_rows_and_round_trip(tmp_path):
    s = _sensors(7)
    cols = {"df_percent": np.linspace(0.5, 8.0, 7), "da300": np.full(7, 55.123456789),
            "ase_hours": np.array([0, 1, 2, 300, 4000, 5, np.nan])}
    path = tmp_path / "points.csv"
    write_points_csv(path, s, cols)
    lines = path.read_text().splitlines()
    assert lines[0] == "index,x,y,z,nx,ny,nz,df_percent,da300,ase_hours"
    assert len(lines) == 8
    assert lines[1].split(",")[0] == "0" and lines[7].split(",")[0] == "6"
    assert lines[1].split(",")[8] == "55.1235"  # 6 significant digits
    assert lines[7].endswith(",")  # NaN: an empty cell
    points, normals, back = read_points_csv(path)
    np.testing.assert_allclose(points, s.points, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(normals, s.normals, rtol=1e-5, atol=1e-5)
    assert list(back) == list(cols)
    for name, v in cols.items():
        np.testing.assert_allclose(back[name], v, rtol=1e-5, equal_nan=True)
    assert _listing(tmp_path) == {path.relative_to(tmp_path)}  # no temp file left


def test_points_csv_refuses_a_column_of_the_wrong_length(tmp_path):
    with pytest.raises(ParameterError, match="3 values for 7 sensors"):
        write_points_csv(tmp_path / "p.csv", _sensors(7), {"da300": np.zeros(3)})
    with pytest.raises(ParameterError, match="column name"):
        write_points_csv(tmp_path / "p.csv", _sensors(2), {"a,b": np.zeros(2)})
    assert not any(tmp_path.iterdir())


@given(E=arrays(np.float64, st.tuples(st.integers(1, 30), st.integers(1, 12)),
                elements=st.floats(0.0, 2e5, allow_nan=False)),
       start=st.integers(0, 8000))
def test_ill_round_trip(tmp_path_factory, E, start):
    folder = tmp_path_factory.mktemp("ill")
    base = dt.datetime(2023, 1, 1, 0, 30) + dt.timedelta(hours=start)
    times = [base + dt.timedelta(hours=h) for h in range(E.shape[0])]
    path = folder / "year.ill"
    write_ill(path, times, E)
    mdh, back = read_ill(path)
    assert back.shape == E.shape
    np.testing.assert_allclose(back, E, rtol=5e-6, atol=0)
    np.testing.assert_array_equal(mdh[:, 0], [t.month for t in times])
    np.testing.assert_array_equal(mdh[:, 1], [t.day for t in times])
    np.testing.assert_allclose(mdh[:, 2], [t.hour + 0.5 for t in times])
    assert _listing(folder) == {path.relative_to(folder)}


def test_ill_lines_are_month_day_decimal_hour_then_values(tmp_path):
    times = np.array(["2023-06-21T08:30", "2023-12-31T17:30"], dtype="datetime64[m]")
    path = tmp_path / "a.ill"
    write_ill(path, times, np.array([[1.5, 300.0, 12345.678], [0.0, 2.0, 3.0]]))
    assert path.read_text().splitlines() == ["6 21 8.5 1.5 300 12345.7", "12 31 17.5 0 2 3"]


def test_ill_also_takes_month_day_hour_rows(tmp_path):
    path = tmp_path / "b.ill"
    write_ill(path, np.array([[3, 1, 9.25]]), np.array([[42.0]]))
    assert path.read_text() == "3 1 9.25 42\n"


@pytest.mark.timeout(120)
def test_a_year_of_4380_hours_by_1000_sensors_writes_in_seconds(tmp_path):
    E = np.random.default_rng(1).uniform(0, 5e4, size=(4380, 1000))
    times = np.datetime64("2023-01-01T08:30") + np.arange(4380) * np.timedelta64(2, "h")
    path = tmp_path / "year.ill"
    t0 = time.perf_counter()
    write_ill(path, times, E)
    seconds = time.perf_counter() - t0
    assert seconds < 30, seconds  # measured 1.5 s to write, 0.6 s to read
    mdh, back = read_ill(path)
    assert back.shape == (4380, 1000)
    np.testing.assert_allclose(back[::97], E[::97], rtol=5e-6)


def test_ill_refusals(tmp_path):
    with pytest.raises(ParameterError, match="3 times for 2 hours"):
        write_ill(tmp_path / "x.ill", np.zeros((3, 3)), np.zeros((2, 4)))
    with pytest.raises(ParameterError, match="NaN"):
        write_ill(tmp_path / "x.ill", np.zeros((1, 3)), np.array([[np.nan]]))
    bad = tmp_path / "bad.ill"
    bad.write_text("1 1 0.5 10 20\n1 1 1.5 ten 20\n")
    with pytest.raises(PovskyError, match="bad.ill: not a .ill file"):
        read_ill(bad)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.ill"]


def test_summary_json_converts_numpy_and_nan_to_null(tmp_path):
    summary = {"scene": "room.pov", "daylight_factor": {"mean": np.float64(2.5),
                                                        "min": np.nan, "max": np.inf},
               "sensors": {"count": np.int64(400), "grid": (20, 20)},
               "per_sensor": np.array([1.0, np.nan]), "outdoor": np.bool_(False),
               "files": [tmp_path / "points.csv"]}
    path = tmp_path / "summary.json"
    write_summary_json(path, summary)
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    data = json.loads(text)
    assert data["daylight_factor"] == {"mean": 2.5, "min": None, "max": None}
    assert data["sensors"] == {"count": 400, "grid": [20, 20]}
    assert data["per_sensor"] == [1.0, None] and data["outdoor"] is False
    assert data["files"] == [str(tmp_path / "points.csv")]
    assert not math.isnan(data["daylight_factor"]["mean"])
