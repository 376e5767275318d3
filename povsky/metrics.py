"""Image error metrics for ``povsky report``: a composite (test) against a direct render.

All metrics are computed in float64 over the whole image, vectorised, no loops over pixels.
Inputs are linear (scene-referred) images of shape ``(H, W, C)``, normally ``C = 3``.

Definitions (``t`` = test, ``r`` = reference, ``d = t - r``; means run over all ``H*W*C``
values):

``rel_rms``
    ``sqrt(mean(d^2)) / sqrt(mean(r^2))``. Scale invariant: ``rel_rms(k t, k r) == rel_rms(t, r)``
    for ``k > 0``, and ``t = (1 + e) r`` gives exactly ``e``. For an **all-zero reference** the
    ratio is undefined; it is defined as ``0.0`` if the test is all zero too and ``inf``
    otherwise.
``psnr_db``
    ``20 log10(peak / sqrt(mean(d^2)))``, ``peak = max(r)`` (the largest value of any channel of
    the reference). ``inf`` for identical images; ``-inf`` when the images differ but the
    reference has no positive value (``peak <= 0``, e.g. all black).
``max_abs``
    ``max |d|`` over all pixels and channels.
``share_over_1pct``, ``share_over_5pct``
    Share (0..1) of **pixels** whose relative error exceeds 1 % / 5 % **in any channel**: the
    per-value relative error is ``|d| / max(|r|, floor)`` and a pixel counts when the maximum
    over its channels is strictly above the threshold. Max over channels (rather than
    luminance) is stricter: a colour shift that keeps the luminance still counts. ``floor =
    FLOOR_FRACTION * mean(|r|)`` (``mean_reference`` for non-negative images) keeps black pixels
    from exploding: there a value counts only if ``|d| > threshold * floor``. The comparison is
    done as ``|d| > threshold * max(|r|, floor)``, without dividing, so an all-zero reference
    (``floor = 0``) simply counts every pixel with any non-zero difference.
``mean_reference``
    ``mean(r)``.

:func:`compare_oiio` computes the same keys with ``OpenImageIO.ImageBufAlgo.compare`` as an
independent cross-check; its docstring lists where OpenImageIO's definitions differ.
"""

from __future__ import annotations

import math

import numpy as np

from povsky.errors import PovskyError

__all__ = [
    "FLOOR_FRACTION",
    "KEYS",
    "LUMA",
    "compare",
    "compare_oiio",
    "luminance",
    "relative_error_map",
]

#: Denominator floor for per-pixel relative errors, as a fraction of the reference's mean.
FLOOR_FRACTION = 0.01

#: Rec. 709 / sRGB luminance weights for linear RGB.
LUMA = np.array([0.2126, 0.7152, 0.0722])

#: The keys of the dictionaries returned by :func:`compare` and :func:`compare_oiio`, in order.
KEYS = ("rel_rms", "psnr_db", "max_abs", "share_over_1pct", "share_over_5pct", "mean_reference")


def _validate(test: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both images as float64 arrays of the same ``(H, W, C)`` shape, finite; else PovskyError."""
    t = np.asarray(test, dtype=np.float64)
    r = np.asarray(reference, dtype=np.float64)
    for name, a in (("test", t), ("reference", r)):
        if a.ndim != 3 or a.size == 0:
            raise PovskyError(f"compare: the {name} image must be a non-empty (H, W, C) array, "
                              f"got shape {a.shape}")
    if t.shape != r.shape:
        raise PovskyError(f"compare: image shapes differ: test {t.shape} vs reference {r.shape}; "
                          f"render both at the same resolution")
    for name, a in (("test", t), ("reference", r)):
        bad = ~np.isfinite(a)
        if bad.any():
            y, x, c = np.argwhere(bad)[0]
            raise PovskyError(f"compare: the {name} image has {int(bad.sum())} non-finite "
                              f"(NaN or inf) values, first at pixel x={x}, y={y}, channel {c}")
    return t, r


def _rel_rms(rms_diff: float, rms_ref: float) -> float:
    if rms_ref == 0.0:
        return 0.0 if rms_diff == 0.0 else math.inf
    return rms_diff / rms_ref


def _psnr(rms_diff: float, peak: float) -> float:
    if rms_diff == 0.0:
        return math.inf
    if peak <= 0.0:
        return -math.inf
    return 20.0 * math.log10(peak / rms_diff)


def compare(test: np.ndarray, reference: np.ndarray, *,
            floor_fraction: float = FLOOR_FRACTION) -> dict[str, float]:
    """Error metrics of ``test`` against ``reference`` (both linear ``(H, W, C)``).

    Returns a dict with exactly the keys :data:`KEYS`, defined in the module docstring.
    ``floor_fraction`` sets the relative-error floor (``floor_fraction * mean(|reference|)``).
    Raises :class:`PovskyError` for a shape mismatch, a non-3-D or empty array, or NaN/inf.
    """
    t, r = _validate(test, reference)
    d = np.abs(t - r)
    rms_diff = float(np.sqrt(np.mean(np.square(d))))
    rms_ref = float(np.sqrt(np.mean(np.square(r))))
    abs_r = np.abs(r)
    floor = floor_fraction * float(np.mean(abs_r))
    denom = np.maximum(abs_r, floor)
    n_pixels = r.shape[0] * r.shape[1]
    return {
        "rel_rms": _rel_rms(rms_diff, rms_ref),
        "psnr_db": _psnr(rms_diff, float(np.max(r))),
        "max_abs": float(np.max(d)),
        "share_over_1pct": float(np.count_nonzero((d > 0.01 * denom).any(axis=-1)) / n_pixels),
        "share_over_5pct": float(np.count_nonzero((d > 0.05 * denom).any(axis=-1)) / n_pixels),
        "mean_reference": float(np.mean(r)),
    }


def compare_oiio(test: np.ndarray, reference: np.ndarray, fail: float = 0.05, warn: float = 0.01,
                 *, floor_fraction: float = FLOOR_FRACTION) -> dict[str, float]:
    """The keys of :func:`compare`, computed with ``OpenImageIO.ImageBufAlgo.compare``.

    A cross-check of :func:`compare` by an independent implementation. ``fail`` and ``warn``
    are relative thresholds; ``share_over_5pct`` is the share of OIIO's failing pixels
    (``nfail / (H*W)``) and ``share_over_1pct`` of its warning pixels, so the key names are
    right for the defaults ``fail=0.05, warn=0.01`` (other thresholds change what they count).

    How OpenImageIO's definitions differ, and how they are mapped:

    * **PSNR**: OIIO reports ``20 log10(max(1, max|A|, max|B|) / rms)``, i.e. its peak is at
      least 1 and is taken over *both* images. ``psnr_db`` here is recomputed from OIIO's
      ``rms_error`` with the peak of :func:`compare` (``max`` of the reference, from
      ``computePixelStats``), so both functions agree; the two PSNRs coincide only when that
      maximum is ``>= 1`` and at least the test's maximum.
    * **Relative error**: OIIO counts a value as failing when ``|d| > failthresh`` *and*
      ``|d| / mean(|a|, |b|) > failrelative`` (symmetric, relative to the mean of both images).
      It is called with ``failthresh = fail * floor`` and ``failrelative = fail`` (likewise for
      ``warn``), which is :func:`compare`'s ``|d| > fail * max(|r|, floor)`` except that the
      denominator is ``(|t| + |r|) / 2`` instead of ``|r|``. The shares therefore agree unless a
      pixel's relative error ``e`` lies within about ``e^2 / 2`` of a threshold.
    * ``rel_rms``: OIIO's ``rms_error`` divided by the reference's RMS, itself OIIO's
      ``rms_error`` of the reference against a black image. ``max_abs`` is OIIO's ``maxerror``;
      ``mean_reference`` the channel average of ``computePixelStats(reference).avg``.
    * **Precision**: OIIO forms the per-value differences and the pixel statistics in single
      precision, so its differences carry absolute errors of ~``1e-7`` of the images'
      magnitude. The results agree with :func:`compare` to that, not to float64 rounding; for
      tiny differences (``rel_rms`` below ~``1e-5``, PSNR above ~100 dB) the relative metrics
      can therefore differ visibly, and values below the single-precision range (~``1e-38``)
      count as 0.
    """
    # imported here so that :func:`compare` stays pure numpy
    import OpenImageIO as oiio  # noqa: N813 - the library's usual alias

    t, r = _validate(test, reference)
    if not (fail > 0 and warn > 0):
        raise PovskyError(f"comparing images: thresholds must be positive, got fail={fail}, "
                          f"warn={warn}")
    A = oiio.ImageBuf(np.ascontiguousarray(t))
    B = oiio.ImageBuf(np.ascontiguousarray(r))
    black = oiio.ImageBuf(np.zeros_like(r))
    abs_b = oiio.ImageBufAlgo.abs(B)

    stats = oiio.ImageBufAlgo.computePixelStats(B)
    mean_reference = float(np.mean(stats.avg))
    peak = float(np.max(stats.max))
    floor = floor_fraction * float(np.mean(oiio.ImageBufAlgo.computePixelStats(abs_b).avg))

    res = oiio.ImageBufAlgo.compare(A, B, fail * floor, warn * floor, fail, warn)
    rms_ref = oiio.ImageBufAlgo.compare(B, black, 1.0, 1.0).rms_error
    n_pixels = r.shape[0] * r.shape[1]
    return {
        "rel_rms": _rel_rms(float(res.rms_error), float(rms_ref)),
        "psnr_db": _psnr(float(res.rms_error), peak),
        "max_abs": float(res.maxerror),
        "share_over_1pct": int(res.nwarn) / n_pixels,
        "share_over_5pct": int(res.nfail) / n_pixels,
        "mean_reference": mean_reference,
    }


def luminance(rgb: np.ndarray) -> np.ndarray:
    """Rec. 709 luminance ``(H, W)`` of a linear RGB image ``(H, W, 3)`` (float64)."""
    a = np.asarray(rgb, dtype=np.float64)
    if a.ndim != 3 or a.shape[-1] != 3:
        raise PovskyError(f"luminance: expected an (H, W, 3) RGB image, got shape {a.shape}")
    return a @ LUMA


def relative_error_map(test: np.ndarray, reference: np.ndarray, *,
                       floor_fraction: float = FLOOR_FRACTION) -> np.ndarray:
    """Per-pixel relative luminance error ``|Y_t - Y_r| / max(|Y_r|, floor)``, shape ``(H, W)``.

    ``floor = floor_fraction * mean(|Y_r|)``; for an all-black reference (``floor = 0``) the
    error is 0 where the test is black too and ``inf`` elsewhere. Used for difference maps.
    """
    t, r = _validate(test, reference)
    yt, yr = luminance(t), luminance(r)
    diff = np.abs(yt - yr)
    denom = np.maximum(np.abs(yr), floor_fraction * float(np.mean(np.abs(yr))))
    out = np.zeros_like(diff)
    np.divide(diff, denom, out=out, where=denom > 0)
    out[(denom == 0) & (diff > 0)] = math.inf
    return out
