"""Daylighting metrics: hand-computed small cases for each, hypothesis properties, and the
refusals of bad input (naming the argument)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from povsky.errors import ParameterError
from povsky.sensors.metrics import (
    annual_sunlight_exposure,
    blinds_hours,
    continuous_daylight_autonomy,
    daylight_autonomy,
    daylight_factor_stats,
    lm83_occupied,
    spatial_daylight_autonomy,
    useful_daylight_illuminance,
)

#: 4 hours x 3 sensors; the last hour is unoccupied (and would change every answer).
E = np.array([[50.0, 300.0, 2500.0],
              [150.0, 299.0, 2000.0],
              [400.0, 1000.0, 3500.0],
              [9e9, 9e9, 9e9]])
OCC = np.array([True, True, True, False])


def test_lm83_occupied_hours():
    hours = np.arange(24) + 0.5
    occ = lm83_occupied(hours)
    assert occ.sum() == 10 and hours[occ].min() == 8.5 and hours[occ].max() == 17.5
    assert lm83_occupied([8.0, 7.99, 17.99, 18.0]).tolist() == [True, False, True, False]


def test_daylight_autonomy_by_hand():
    np.testing.assert_allclose(daylight_autonomy(E, OCC), [1 / 3, 2 / 3, 1.0])
    np.testing.assert_allclose(daylight_autonomy(E, OCC, threshold=1000), [0, 1 / 3, 1])


def test_spatial_daylight_autonomy_by_hand():
    assert spatial_daylight_autonomy([0.2, 0.5, 0.9, 0.49]) == 0.5
    assert spatial_daylight_autonomy(daylight_autonomy(E, OCC)) == pytest.approx(2 / 3)
    assert spatial_daylight_autonomy([0.2, 0.5], target=0.2) == 1.0


def test_annual_sunlight_exposure_by_hand():
    direct = np.zeros((600, 2))
    direct[:251, 0] = 1000.0   # 251 hours: more than 250
    direct[:250, 1] = 5000.0   # exactly 250: not more
    direct[300:, :] = 2000.0   # unoccupied below
    occ = np.zeros(600, bool)
    occ[:300] = True
    share, hours = annual_sunlight_exposure(direct, occ)
    assert share == 0.5 and hours.tolist() == [251, 250] and hours.dtype.kind == "i"
    share, hours = annual_sunlight_exposure(direct, occ, threshold=1001.0, hours=0)
    assert share == 0.5 and hours.tolist() == [0, 250]


def test_useful_daylight_illuminance_by_hand():
    udi = useful_daylight_illuminance(E, OCC)
    np.testing.assert_allclose(udi["fell_short"], [1 / 3, 0, 0])
    np.testing.assert_allclose(udi["useful"], [2 / 3, 1, 1 / 3])
    np.testing.assert_allclose(udi["exceeded"], [0, 0, 2 / 3])
    np.testing.assert_allclose(udi["supplementary"], [1 / 3, 1 / 3, 0])
    np.testing.assert_allclose(udi["autonomous"], [1 / 3, 2 / 3, 1 / 3])
    wide = useful_daylight_illuminance(E, OCC, high=3000.0)
    np.testing.assert_allclose(wide["useful"], [2 / 3, 1, 2 / 3])
    np.testing.assert_allclose(wide["exceeded"], [0, 0, 1 / 3])
    np.testing.assert_allclose(wide["autonomous"], [1 / 3, 2 / 3, 2 / 3])


def test_continuous_daylight_autonomy_by_hand():
    np.testing.assert_allclose(continuous_daylight_autonomy(E, OCC),
                               [(50 / 300 + 150 / 300 + 1) / 3, (1 + 299 / 300 + 1) / 3, 1])
    assert continuous_daylight_autonomy([[-5.0]], [True]).tolist() == [0.0]


def test_blinds_hours_by_hand():
    direct = np.zeros((5, 100))
    direct[0, :2] = 1000.0    # 2 % of the sensors: not more than 2 %
    direct[1, :3] = 1000.0    # 3 %: the blinds close
    direct[2, :50] = 999.0    # below the threshold
    direct[3, :] = 5000.0     # all
    direct[4, :] = 5000.0     # all, but unoccupied
    occ = np.array([True, True, True, True, False])
    assert blinds_hours(direct, occ) == 2
    assert blinds_hours(direct, occ, share=0.0) == 3
    assert blinds_hours(direct, occ, threshold=999.0) == 3


def test_daylight_factor_stats_by_hand():
    stats = daylight_factor_stats([1.0, 2.0, 3.0, 6.0])
    assert stats == {"mean": 3.0, "median": 2.5, "min": 1.0, "max": 6.0,
                     "uniformity": 1 / 3, "share_ge_2": 0.75}
    assert daylight_factor_stats([0.0, 0.0])["uniformity"] == 0.0


# --------------------------------------------------------------------------------------------
# properties

hours_sensors = st.tuples(st.integers(1, 30), st.integers(1, 12))
lux = st.floats(0, 1e5, allow_nan=False)


@st.composite
def year(draw):
    h, s = draw(hours_sensors)
    e = draw(hnp.arrays(np.float64, (h, s), elements=lux))
    occ = draw(hnp.arrays(np.bool_, h))
    occ[draw(st.integers(0, h - 1))] = True
    return e, occ


@settings(max_examples=150, deadline=None)
@given(year(), st.floats(1, 5000), st.floats(1.5, 5))
def test_udi_fractions_sum_to_one(data, low, factor):
    e, occ = data
    udi = useful_daylight_illuminance(e, occ, low=low, high=low * factor)
    np.testing.assert_allclose(udi["fell_short"] + udi["useful"] + udi["exceeded"], 1.0)
    np.testing.assert_allclose(udi["supplementary"] + udi["autonomous"], udi["useful"])
    assert all(np.all((v >= 0) & (v <= 1)) for v in udi.values())


@settings(max_examples=150, deadline=None)
@given(year(), st.floats(1, 5000), st.floats(1, 5000))
def test_da_properties(data, t1, t2):
    e, occ = data
    lo, hi = sorted((t1, t2))
    da_lo, da_hi = daylight_autonomy(e, occ, lo), daylight_autonomy(e, occ, hi)
    assert np.all(da_hi <= da_lo)                                         # monotone
    assert np.all(continuous_daylight_autonomy(e, occ, lo) >= da_lo)      # cDA >= DA
    assert np.all(daylight_autonomy(2 * e, occ, lo) >= da_lo)             # brighter never less
    sda = spatial_daylight_autonomy(da_lo)
    assert 0.0 <= sda <= 1.0
    assert spatial_daylight_autonomy(da_hi) <= sda


@settings(max_examples=100, deadline=None)
@given(year(), st.floats(0, 0.99))
def test_ase_and_blinds_are_counts_of_occupied_hours(data, share):
    d, occ = data
    ase, per_sensor = annual_sunlight_exposure(d, occ, hours=0)
    assert np.all((per_sensor >= 0) & (per_sensor <= occ.sum()))
    assert ase == np.mean(per_sensor > 0)
    assert 0 <= blinds_hours(d, occ, share=share) <= occ.sum()


# --------------------------------------------------------------------------------------------
# bad input


@pytest.mark.parametrize("call, parameter", [
    (lambda: daylight_autonomy(E, OCC[:3]), "occupied"),
    (lambda: daylight_autonomy(E[:, 0], OCC), "E"),
    (lambda: daylight_autonomy(np.zeros((4, 0)), OCC), "E"),
    (lambda: daylight_autonomy(E, np.zeros(4, bool)), "occupied"),
    (lambda: daylight_autonomy(E, [0, 1, 2, 0]), "occupied"),
    (lambda: daylight_autonomy(np.where(E > 1000, np.nan, E), OCC), "E"),
    (lambda: daylight_autonomy(E, OCC, threshold=math.nan), "threshold"),
    (lambda: daylight_autonomy(E, OCC, threshold=0), "threshold"),
    (lambda: annual_sunlight_exposure(np.full((4, 3), np.inf), OCC), "direct"),
    (lambda: annual_sunlight_exposure(E, OCC, hours=2.5), "hours"),
    (lambda: useful_daylight_illuminance(E, OCC, low=2000, high=100), "high"),
    (lambda: useful_daylight_illuminance(E, OCC, low=-1), "low"),
    (lambda: continuous_daylight_autonomy(E, np.zeros(4, bool)), "occupied"),
    (lambda: blinds_hours(E, OCC, share=1.5), "share"),
    (lambda: blinds_hours(E, OCC, share=math.nan), "share"),
    (lambda: spatial_daylight_autonomy([0.5, math.nan]), "da"),
    (lambda: spatial_daylight_autonomy([]), "da"),
    (lambda: spatial_daylight_autonomy([0.5], target=2), "target"),
    (lambda: daylight_factor_stats([1.0, math.nan]), "df_percent"),
    (lambda: daylight_factor_stats(np.zeros((2, 2))), "df_percent"),
    (lambda: lm83_occupied([8.5, math.nan]), "hours_of_day"),
    (lambda: lm83_occupied([25.0]), "hours_of_day"),
])
def test_bad_input_names_the_argument(call, parameter):
    with pytest.raises(ParameterError) as err:
        call()
    assert err.value.parameter == parameter and "\n" not in str(err.value)


def test_a_nan_is_located():
    e = E.copy()
    e[2, 1] = np.nan
    with pytest.raises(ParameterError, match="nan at hour 2, sensor 1"):
        daylight_autonomy(e, OCC)
