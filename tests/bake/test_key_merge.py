"""The key search's merge (:func:`povsky.bake.tileweights.greedy_tiles`): fewer keys, the same
bounds.  Pure numpy on small synthetic pilots (a bright patch moving over a dim room), no
POV-Ray."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.bake.tileweights import TileFit, TileFitRGB, fit_tiles, fit_tiles_rgb, greedy_tiles

W, H, TILES = 16, 12, (4, 3)


def moving_patch(seed: int, n: int = 12, width: float = (2.5, 4.0)):
    """A pilot: ``n`` candidates and the ``n - 1`` frames midway between them, each a patch
    moving along the image over a dim background; the checks' weights halfway."""
    rng = np.random.default_rng(seed)
    xs = np.linspace(2, W - 3, 2 * n - 1) + rng.normal(0, 0.3, 2 * n - 1)
    speed = rng.uniform(0.5, 2.0)
    yy, xx = np.mgrid[0:H, 0:W]

    def image(i: int) -> np.ndarray:
        y = H / 2 + 2 * np.sin(i * speed * 0.3)
        sigma = rng.uniform(*width)
        patch = np.exp(-((xx - xs[i]) ** 2 + (yy - y) ** 2) / (2 * sigma ** 2))
        room = 0.3 + 0.1 * np.cos(i * 0.2) * (xx / W)
        return np.repeat((patch + room).reshape(-1), 3)

    frames = np.array([image(i) for i in range(2 * n - 1)])
    cand, mid = frames[0::2], frames[1::2]
    near = np.stack([np.arange(n - 1), np.arange(1, n)], axis=1)
    along = np.zeros((n - 1, n))
    along[np.arange(n - 1), near[:, 0]] = 0.5
    along[np.arange(n - 1), near[:, 1]] = 0.5
    checks = (mid, 1 / np.linalg.norm(mid, axis=1), along, near)
    return cand, 1 / np.linalg.norm(cand, axis=1), checks


def worst_over(keys, err, n, cand_tol, tol, near) -> float:
    """The bounds :func:`greedy_tiles` holds: non-key candidates over ``cand_tol``, checks
    with a neighbour no key over ``tol`` (a check between two keys is exempt)."""
    ks = set(keys)
    over = [err[c] / cand_tol for c in range(n) if c not in ks]
    over += [err[n + q] / tol for q in range(len(near))
             if any(int(c) not in ks for c in near[q])]
    return max(over, default=0.0)


def test_the_merge_drops_a_key_the_greedy_kept_and_keeps_the_bounds():
    """A pilot where adding the worst one at a time ends with every candidate a key; the merge
    finds a key to drop, and every candidate and check stays within its bound."""
    cand, scale, checks = moving_patch(63, width=(1.5, 2.5))
    tol, share = 0.08, 0.8
    greedy, g_err, _ = greedy_tiles(cand, scale, tol, W, H, TILES, checks=checks,
                                    in_sample=share, merge=False)
    merged, m_err, m_w = greedy_tiles(cand, scale, tol, W, H, TILES, checks=checks,
                                      in_sample=share)
    assert len(merged) < len(greedy)
    assert merged[0] == 0 and merged[-1] == len(cand) - 1
    assert worst_over(merged, m_err, len(cand), tol * share, tol, checks[3]) <= 1.0
    # the weights returned are the merged keys' fit
    assert m_w.shape[1] == len(merged)
    assert np.array_equal(m_w, fit_tiles(cand, merged, W, H, TILES))


@pytest.mark.timeout(300)
@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), tol=st.sampled_from([0.01, 0.02, 0.04, 0.08]),
       per_channel=st.booleans())
def test_the_merge_never_adds_keys_nor_loosens_the_bounds(seed, tol, per_channel):
    """Whatever the pilot: the merge keeps the end keys, uses no more keys than the greedy, and
    leaves no candidate or check further over its bound than the greedy's own worst (or
    within it)."""
    cand, scale, checks = moving_patch(seed)
    share = 0.8
    greedy, g_err, _ = greedy_tiles(cand, scale, tol, W, H, TILES, checks=checks,
                                    in_sample=share, merge=False, per_channel=per_channel)
    merged, m_err, _ = greedy_tiles(cand, scale, tol, W, H, TILES, checks=checks,
                                    in_sample=share, per_channel=per_channel)
    n = len(cand)
    assert len(merged) <= len(greedy)
    assert merged == sorted(set(merged)) and merged[0] == 0 and merged[-1] == n - 1
    limit = max(1.0, worst_over(greedy, g_err, n, tol * share, tol, checks[3]))
    assert worst_over(merged, m_err, n, tol * share, tol, checks[3]) <= limit + 1e-12


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_fitting_one_candidate_at_a_time_is_fitting_them_all(seed):
    """:class:`TileFit` asked in any order gives :func:`fit_tiles`' weights bit for bit (the
    search stops at a failing candidate, so it must not change what a full fit finds)."""
    cand, _, _ = moving_patch(seed)
    keys = [0, 4, 7, 11]
    order = np.random.default_rng(seed).permutation(len(cand))
    fit, fit_rgb = TileFit(cand, keys, W, H, TILES), TileFitRGB(cand, keys, W, H, TILES)
    whole, whole_rgb = fit_tiles(cand, keys, W, H, TILES), fit_tiles_rgb(cand, keys, W, H, TILES)
    for c in order:
        assert np.array_equal(fit.weights(int(c)), whole[c])
        assert np.array_equal(fit_rgb.weights(int(c)), whole_rgb[c])
