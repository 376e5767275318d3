"""The compositor: weights @ basis (eq. 4/12) in chunks, exposure, the uint8 fast path."""

from __future__ import annotations

import numpy as np
import pytest

from povsky.compose.compositor import (
    LUMA,
    chunk_size,
    compose_chunks,
    compose_frames,
    exposure_scales,
    frame_statistic,
    luminance_samples,
    render_uint8,
)
from povsky.compose.tonemap import ToneMapper, tonemap_direct
from povsky.errors import PovskyError


def _data(K, F, H=5, W=7, seed=0):
    rng = np.random.default_rng(seed)
    basis = rng.uniform(0, 1, size=(K, H * W * 3)).astype(np.float32)
    weights = rng.normal(size=(F, K)).astype(np.float32)
    return basis, weights, H, W


def _naive(basis, weights, H, W):
    """Per-pixel loop of eq. (4): I_f(p) = sum_k w_fk B_k(p)."""
    F, K = weights.shape
    out = np.zeros((F, basis.shape[1]), dtype=np.float64)
    for f in range(F):
        for p in range(basis.shape[1]):
            acc = 0.0
            for k in range(K):
                acc += float(weights[f, k]) * float(basis[k, p])
            out[f, p] = acc
    return out.reshape(F, H, W, 3)


@pytest.mark.parametrize("chunk", [1, 2, 3, 7, 10, 64, None])
def test_compose_equals_naive_loop_for_chunk_sizes(chunk):
    basis, weights, H, W = _data(K=9, F=10, H=3, W=4)
    frames = list(compose_frames(basis, weights, H, W, chunk=chunk))
    assert len(frames) == 10
    assert all(f.shape == (H, W, 3) and f.dtype == np.float32 for f in frames)
    assert np.allclose(np.stack(frames), _naive(basis, weights, H, W), rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("K", range(1, 27))
def test_compose_equals_einsum_for_every_k(K):
    basis, weights, H, W = _data(K=K, F=6, seed=K)
    ref = np.einsum("fk,kp->fp", weights.astype(np.float64), basis.astype(np.float64))
    for chunk in (1, 4, None):
        got = np.stack(list(compose_frames(basis, weights, H, W, chunk=chunk)))
        assert np.allclose(got.reshape(6, -1), ref, rtol=1e-5, atol=1e-5)


def test_reused_chunks_and_budget():
    basis, weights, H, W = _data(K=3, F=11)
    P = basis.shape[1]
    assert chunk_size(P, 11, memory_budget=4 * P * 4) == 4
    assert chunk_size(P, 11, memory_budget=1) == 1
    assert chunk_size(P, 3, memory_budget=10**9) == 3
    starts, ids = [], set()
    ref = weights @ basis
    for i, block in compose_chunks(basis, weights, memory_budget=4 * P * 4):
        starts.append(i)
        ids.add(id(block.base) if block.base is not None else id(block))
        assert block.shape[0] <= 4
        assert np.allclose(block, ref[i:i + block.shape[0]], atol=1e-5)
    assert starts == [0, 4, 8] and len(ids) == 1  # one buffer for all chunks
    with pytest.raises(ValueError):
        list(compose_chunks(basis, weights[:, :2]))
    with pytest.raises(PovskyError, match="NaN"):
        list(compose_chunks(basis, np.full((2, 3), np.nan)))


def test_render_uint8_matches_direct_tonemap_and_counts_negatives():
    basis, weights, H, W = _data(K=5, F=7, H=16, W=12)
    scales = np.linspace(0.5, 2.0, 7)
    linear = np.stack(list(compose_frames(basis, weights, H, W)))
    for curve in ("linear", "aces"):
        tm = ToneMapper(curve)
        got = [(f.copy(), s) for f, s in render_uint8(basis, weights, H, W, scales, tm, chunk=3,
                                                      tile=50)]  # 12 tiles, the last short
        whole = [f.copy() for f, _ in render_uint8(basis, weights, H, W, scales, tm)]
        assert all(np.array_equal(a, b) for (a, _), b in zip(got, whole, strict=True))
        assert [s.index for _, s in got] == list(range(7))
        for f, (img, s) in enumerate(got):
            ref = tonemap_direct(linear[f], curve, scales[f])
            assert img.shape == (H, W, 3) and img.dtype == np.uint8
            assert np.abs(img.astype(int) - ref.astype(int)).max() <= 1
            assert s.negative == int(np.count_nonzero(linear[f] * scales[f] < -1e-3))
            assert s.exposure == pytest.approx(scales[f])
    assert sum(s.negative for _, s in got) > 0  # random normal weights do go negative


def test_luminance_samples_give_exact_frame_statistics():
    basis, weights, H, W = _data(K=4, F=5, H=8, W=8)
    weights = np.abs(weights)
    frames = np.stack(list(compose_frames(basis, weights, H, W)))
    Y = np.maximum(frames.reshape(5, -1, 3) @ LUMA, 0)
    samples = luminance_samples(basis, n_samples=10**6)  # all pixels
    assert samples.shape == (4, 64)
    assert np.allclose(frame_statistic(weights, samples, "mean"), Y.mean(axis=1), rtol=1e-5)
    assert np.allclose(frame_statistic(weights, samples, "p99"),
                       np.percentile(Y, 99, axis=1), rtol=1e-5)
    # the mean is linear: frame mean luminance = weights @ per-image mean luminance
    assert np.allclose(frame_statistic(weights, samples, "mean"),
                       weights @ samples.mean(axis=1), rtol=1e-5)
    logavg = np.exp(np.log(Y + 1e-4 * Y.max(axis=1, keepdims=True)).mean(axis=1))
    assert np.allclose(frame_statistic(weights, samples, "logavg"), logavg, rtol=1e-4)
    sub = luminance_samples(basis, n_samples=16)
    assert sub.shape == (4, 16)
    with pytest.raises(PovskyError):
        frame_statistic(weights, samples, "median-ish")


def test_exposure_modes():
    basis, weights, H, W = _data(K=3, F=6, H=10, W=10)
    weights = np.abs(weights) * np.arange(1, 7)[:, None]  # frames get brighter
    samples = luminance_samples(basis)
    fixed = exposure_scales(weights, samples, 1.0)
    assert np.allclose(fixed, 2.0)
    assert np.allclose(exposure_scales(weights, None, "-1", ev=0.5), 2 ** -0.5)
    day = exposure_scales(weights, samples, "day", "linear")
    assert np.allclose(day, day[0])
    frame = exposure_scales(weights, samples, "frame", "linear")
    key = frame_statistic(weights, samples)  # log-average by default
    assert np.allclose(frame * key, 0.18, rtol=1e-4)  # Reinhard's key
    assert day[0] == pytest.approx(frame[np.argmax(key)])  # the brightest frame sets the day
    assert np.allclose(exposure_scales(weights, samples, "frame", "linear", ev=1), 2 * frame)
    p99 = exposure_scales(weights, samples, "frame", "linear", stat="p99")
    assert np.allclose(p99 * frame_statistic(weights, samples, "p99"), 0.9, rtol=1e-4)
    dark = exposure_scales(np.zeros((2, 3)), samples, "frame")
    assert np.allclose(dark, 1.0)
    with pytest.raises(PovskyError, match="exposure"):
        exposure_scales(weights, samples, "bright")
