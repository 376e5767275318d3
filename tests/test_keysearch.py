"""The pilots' shared key search (povsky.bake.keysearch): candidate suns and the greedy.

Property tests of the pure greedy (any error measure passed in), of the two measures the
pilots pass it (the sun pilot's fitted bounced light, the key times' per-tile fit), and of
the candidate suns both pilots take.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.bake import keytimes, sunpilot, tileweights
from povsky.bake.keysearch import (
    CANDIDATE_SPACING_DEG,
    candidate_suns,
    end_keys,
    greedy_keys,
    worst_over,
)
from povsky.daylight.frames import compass_to_math
from povsky.daylight.sunpath import angle_between

_positions = st.lists(st.floats(0.0, 100.0, allow_nan=False), min_size=1, max_size=30,
                      unique=True).map(sorted)
_tolerance = st.floats(0.0, 50.0, allow_nan=False)


def _distance_measure(x: np.ndarray, gain: np.ndarray, calls: list):
    """An error that only falls as keys are added: each candidate's distance to its nearest
    key (times a gain >= 0); every call's keys and errors go to ``calls``."""

    def measure(keys: list[int]) -> tuple[np.ndarray, str]:
        err = np.min(np.abs(x[:, None] - x[None, keys]), axis=1) * gain
        calls.append((list(keys), err))
        return err, f"extra {len(calls)}"

    return measure


@settings(max_examples=200, deadline=None)
@given(_positions, _tolerance, st.data())
def test_greedy_keys_stop_at_the_first_key_set_within_the_tolerance(xs, tol, data):
    x = np.asarray(xs)
    n = len(x)
    gain = np.asarray(data.draw(st.lists(st.floats(0.0, 3.0), min_size=n, max_size=n)))
    calls: list = []
    keys, err, extra = greedy_keys(n, _distance_measure(x, gain, calls), worst_over(tol))
    # keys: sorted distinct candidates, the ends among them
    assert keys == sorted(set(keys)) and all(0 <= k < n for k in keys)
    assert set(end_keys(n)) <= set(keys)
    # the returned errors and extra are the last measure's, of the returned keys
    assert calls[-1][0] == keys and err is calls[-1][1] and extra == f"extra {len(calls)}"
    # every set measured before the last was over the tolerance, the last is within it
    assert all(float(e.max()) > tol for _, e in calls[:-1])
    assert float(err.max()) <= tol
    # one key added a step, the worst candidate of the step before, never a key already
    for (k0, e0), (k1, _) in zip(calls, calls[1:], strict=False):
        added = set(k1) - set(k0)
        assert set(k0) < set(k1) and added == {int(np.argmax(e0))}
    # the worst error never grows as keys are added (the measure's errors only fall)
    worst = [float(e.max()) for _, e in calls]
    assert all(b <= a for a, b in zip(worst, worst[1:], strict=False))


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 20), st.data())
def test_greedy_keys_stop_when_the_pick_names_a_key_or_none(n, data):
    """Whatever the pick: the keys stay a subset of the candidates and the search ends."""
    picks = data.draw(st.lists(st.one_of(st.none(), st.integers(0, n - 1)), max_size=25))
    asked: list = []

    def pick(keys: list[int], errors: np.ndarray) -> int | None:
        asked.append(list(keys))
        return picks[len(asked) - 1] if len(asked) <= len(picks) else None

    keys, err, extra = greedy_keys(n, lambda k: (np.zeros(n), len(k)), pick)
    assert set(keys) <= set(range(n)) and keys == sorted(set(keys)) and extra == len(keys)
    stop = picks[len(asked) - 1] if len(asked) <= len(picks) else None
    assert stop is None or stop in keys


def test_worst_over_looks_at_the_candidates_only():
    errors = np.array([0.1, 0.5, 0.2, 9.0])  # the last: a check appended after 3 candidates
    assert worst_over(0.3, 3)([0, 2], errors) == 1
    assert worst_over(0.6, 3)([0, 2], errors) is None
    assert worst_over(0.6)([0, 2], errors) == 3


def _arc(n: int, top: float = 80.0) -> np.ndarray:
    return np.array([compass_to_math(90.0 + e, e) for e in np.linspace(1.0, top, n)])


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 60), st.integers(1, 30), st.floats(5.0, 89.0))
def test_candidate_suns_span_the_path_within_the_spacing(frames, most, top):
    suns = _arc(frames, top)
    cand, spacing = candidate_suns(suns, most)
    assert cand[0] == 0 and cand[-1] == frames - 1 and np.all(np.diff(cand) > 0)
    assert spacing >= CANDIDATE_SPACING_DEG
    assert len(cand) <= max(2, most)
    if frames > 1:  # no two candidates further apart along the path than the spacing allows
        step = np.degrees(angle_between(suns[:-1], suns[1:]))
        along = np.concatenate([[0.0], np.cumsum(step)])
        assert np.all(np.diff(along[cand]) <= spacing + 2 * step.max() + 1e-9)


@pytest.mark.parametrize("frames", [1, 2, 9, 48, 200])
def test_both_pilots_take_their_candidates_from_the_one_search(frames):
    suns = _arc(frames)
    for got, want in ((sunpilot._candidates(suns),
                       candidate_suns(suns, sunpilot.MAX_CANDIDATES, max_spacing=180.0)),
                      (keytimes.candidates(suns, 16), candidate_suns(suns, 16))):
        assert got[1] == want[1] and got[0].tolist() == want[0].tolist()


def test_the_sun_pilots_spacing_is_capped_at_half_a_turn():
    days = np.concatenate([_arc(40)] * 30)  # thirty days: a path far over 24 x 180 deg
    _, spacing = candidate_suns(days, 24, max_spacing=180.0)
    assert spacing == 180.0


@settings(max_examples=60, deadline=None)
@given(st.integers(3, 12), st.integers(2, 8), st.integers(0, 2**31 - 1))
def test_a_fitted_candidates_error_never_grows_as_keys_are_added(n, pixels, seed):
    """The sun pilot's fit (non-negative least squares over all keys' images): a key set's
    best mix is at least as close as any subset's, so along the greedy each candidate's error
    falls or stays."""
    rng = np.random.default_rng(seed)
    bounced = rng.uniform(0.0, 1.0, (n, pixels))
    calls: list = []

    def measure(keys):
        w = sunpilot.fitted_weights(bounced, keys)
        err = np.linalg.norm(w @ bounced[keys] - bounced, axis=1)
        calls.append(err)
        return err, w

    keys, err, _ = greedy_keys(n, measure, worst_over(0.0))
    assert np.all(err[keys] <= 1e-12)
    for e0, e1 in zip(calls, calls[1:], strict=False):
        assert np.all(e1 <= e0 + 1e-9 * (1.0 + e0))


@settings(max_examples=25, deadline=None)
@given(st.integers(3, 9), st.floats(1e-3, 0.2), st.booleans(), st.integers(0, 2**31 - 1))
def test_the_tile_search_keys_are_candidates_and_meet_the_tolerance(n, tol, rgb, seed):
    """The key times' search (per-tile weights, no checks, no merge) through the one greedy:
    its keys are candidates, the ends among them, and every candidate meets the tolerance or
    is a key."""
    rng = np.random.default_rng(seed)
    width, height = 8, 6
    base = rng.uniform(0.0, 1.0, (3, width * height * 3))
    mix = rng.uniform(0.0, 1.0, (n, 3)) ** 3
    images = mix @ base + rng.uniform(0.0, 0.05, (n, width * height * 3))
    scale = 1.0 / np.linalg.norm(images, axis=1)
    keys, err, w = tileweights.greedy_tiles(images, scale, tol, width, height, (2, 2),
                                            per_channel=rgb, merge=False)
    assert keys == sorted(set(keys)) and set(end_keys(n)) <= set(keys) <= set(range(n))
    assert all(err[c] <= tol or c in keys for c in range(n))
    assert w.shape[0] == n and w.shape[-3] == len(keys)
