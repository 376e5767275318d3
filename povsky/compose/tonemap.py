"""Tone curves, the sRGB transfer function and a fast lookup-table tone mapper.

Pipeline for a linear, exposed frame ``x`` (scene-linear, 1.0 ~ white): clamp negatives at 0
(steering weights can be negative, so a composite can dip below 0 by noise) -> tone curve
(``linear`` = clip at 1; ``aces`` = Narkowicz's 2015 fit of the ACES RRT+ODT; ``hable`` =
Hable's "Uncharted 2" filmic curve, white point 11.2) -> sRGB encoding (IEC 61966-2-1, the
exact piecewise curve) -> 8 bit (round to nearest).

:class:`ToneMapper` does all of it with one table of 65536 entries indexed by the input
quantised uniformly on ``[0, x_white]``, ``x_white`` being the smallest input that already
gives code 255, several times faster than the direct float32 formulas
(measured: docs/results.md, "Measurements behind design choices"); the table's
quantisation step is < 0.1 of an 8-bit code everywhere (tests check <= 1 code against the
direct path).

Automatic exposure takes its statistic over the *lit* pixels only (:func:`lit_statistic`):
those above :data:`LIT_FRACTION` of the lit part's bright end (the 99th percentile of the
positive luminances).  A groundless scene (an object on black, 75 % of the frame 0) then
exposes its object to mid tones; over all pixels the black pulled the log-average down by
orders of magnitude and every frame came out a white blob.  A frame with no (near) black
keeps the statistic of all its pixels.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from povsky.errors import ParameterError

__all__ = [
    "CURVES",
    "srgb_encode",
    "srgb_decode",
    "tone_curve",
    "to_uint8",
    "tonemap_direct",
    "ToneMapper",
    "white_input",
    "LIT_FRACTION",
    "lit_mask",
    "lit_statistic",
]

#: Pixels darker than this fraction of the lit part's bright end (13 EV below it) are
#: background for the automatic exposure: black, or the composite's noise around black.  The
#: log-average floored such pixels at 1e-4 of the top before, so a normal frame loses none.
LIT_FRACTION = 1e-4
#: The lit part's bright end: this percentile of the positive luminances of a frame.
LIT_REFERENCE = 99.0


def srgb_encode(x) -> np.ndarray:
    """sRGB OETF (IEC 61966-2-1): ``12.92 x`` for ``x <= 0.0031308``, else
    ``1.055 x^(1/2.4) - 0.055``; input clipped to [0, 1]."""
    x = np.clip(np.asarray(x, dtype=np.float32), 0.0, 1.0)
    return np.where(
        x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, np.float32(1 / 2.4)) - 0.055
    ).astype(np.float32)


def srgb_decode(v) -> np.ndarray:
    """Inverse of :func:`srgb_encode` (sRGB values in [0, 1] -> linear)."""
    v = np.clip(np.asarray(v, dtype=np.float64), 0.0, 1.0)
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def _linear(x: np.ndarray) -> np.ndarray:
    return x


def _aces(x: np.ndarray) -> np.ndarray:
    # K. Narkowicz, "ACES Filmic Tone Mapping Curve" (2015)
    return (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)


_HABLE_W = 11.2


def _hable_raw(x):
    a, b, c, d, e, f = 0.15, 0.50, 0.10, 0.20, 0.02, 0.30
    return ((x * (a * x + c * b) + d * e) / (x * (a * x + b) + d * f)) - e / f


def _hable(x: np.ndarray) -> np.ndarray:
    # J. Hable, "Filmic Tonemapping Operators" (2010), exposure bias 2, white point 11.2
    return _hable_raw(2.0 * x) / _hable_raw(_HABLE_W)


CURVES: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "linear": _linear,
    "aces": _aces,
    "hable": _hable,
}


def tone_curve(x, curve: str = "aces") -> np.ndarray:
    """Display-linear values in [0, 1] from exposed scene-linear ``x`` (negatives -> 0)."""
    try:
        fn = CURVES[curve]
    except KeyError:
        raise ParameterError(
            "tonemap", f"unknown tone curve {curve!r}; choose one of {', '.join(CURVES)}"
        ) from None
    x = np.maximum(np.asarray(x, dtype=np.float32), np.float32(0))
    return np.clip(fn(x), 0.0, 1.0).astype(np.float32)


def to_uint8(v) -> np.ndarray:
    """[0, 1] -> uint8, rounding to nearest."""
    return (np.clip(np.asarray(v, dtype=np.float32), 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def tonemap_direct(x, curve: str = "aces", exposure: float = 1.0) -> np.ndarray:
    """Reference path: exposure, curve, sRGB, 8 bit, all in float32 formulas (slow)."""
    return to_uint8(srgb_encode(tone_curve(np.asarray(x, np.float32) * exposure, curve)))


def white_input(curve: str, level: float = 254.5 / 255.0) -> float:
    """Smallest exposed input whose sRGB-encoded tone-mapped value reaches ``level``
    (default: the 8-bit code 255), by bisection (curves are monotone)."""
    return _invert_increasing(
        lambda v: float(srgb_encode(tone_curve(np.float32(v), curve))), level)


def display_input(curve: str, display: float) -> float:
    """Exposed input at which the tone curve's display-linear output equals ``display``."""
    return _invert_increasing(lambda v: float(tone_curve(np.float32(v), curve)), display)


def _invert_increasing(f, target: float) -> float:
    """The smallest input >= 0 (to bisection precision) with ``f(input) >= target``."""
    lo, hi = 0.0, 1.0
    while f(hi) < target:
        hi *= 2.0
        if hi > 1e6:
            return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if f(mid) >= target:
            hi = mid
        else:
            lo = mid
    return hi


def _bright_end(ys: np.ndarray) -> np.ndarray:
    """Per row of sorted luminances (F, S): :data:`LIT_REFERENCE` percentile of the positive
    ones (0 for a row with none), as :func:`numpy.percentile` (linear) would give it."""
    F, S = ys.shape
    npos = np.count_nonzero(ys > 0, axis=1)
    return _suffix_percentile(ys, npos, LIT_REFERENCE)


def _suffix_percentile(ys: np.ndarray, n: np.ndarray, q: float) -> np.ndarray:
    """Per row of sorted values (F, S): the ``q`` percentile of its ``n`` largest values
    (linear interpolation, :func:`numpy.percentile`'s default); 0 where ``n`` is 0."""
    F, S = ys.shape
    pos = (S - np.maximum(n, 1)) + q / 100.0 * (np.maximum(n, 1) - 1)
    lo = np.floor(pos).astype(np.intp)
    hi = np.minimum(lo + 1, S - 1)
    rows = np.arange(F)
    frac = pos - lo
    v = ys[rows, lo].astype(np.float64) * (1.0 - frac) + ys[rows, hi].astype(np.float64) * frac
    return np.where(n > 0, v, 0.0)


def _rows(y) -> np.ndarray:
    """``y`` as 2-D rows of floats (float32 kept, anything else float64)."""
    a = np.atleast_2d(np.asarray(y))
    return a if a.dtype in (np.float32, np.float64) else a.astype(np.float64)


def lit_mask(y) -> np.ndarray:
    """Per row of luminances (F, S) (or one row (S,)): the lit pixels, those above
    :data:`LIT_FRACTION` of the row's bright end (:data:`LIT_REFERENCE` percentile of its
    positive values), as booleans (F, S); a row with no positive value has none."""
    y = _rows(y)
    ref = _bright_end(np.sort(y, axis=1))
    return (y > LIT_FRACTION * ref[:, None]) & (ref[:, None] > 0)


def lit_statistic(y, stat: str = "logavg") -> np.ndarray:
    """The exposure statistic of each row of luminances (F, S) over its lit pixels
    (:func:`lit_mask`), (F,): ``logavg`` (log-average, Reinhard et al. 2002, with the
    ``1e-4`` of the row's top as before), ``mean``, or ``pNN`` (percentile).  0 for a row
    with nothing lit."""
    y = np.maximum(_rows(y), 0)
    ys = np.sort(y, axis=1)  # in float32 when given float32: faster than float64
    ref = _bright_end(ys)
    mask = (y > LIT_FRACTION * ref[:, None]) & (ref[:, None] > 0)
    n = np.count_nonzero(mask, axis=1)
    safe = np.maximum(n, 1)
    if stat == "mean":
        return np.where(n > 0, np.where(mask, y, 0.0).sum(axis=1, dtype=np.float64) / safe,
                        0.0)
    if stat == "logavg":
        top = ys[:, -1:]
        eps = (1e-4 * np.maximum(top, 1e-30)).astype(y.dtype)  # as over all pixels before
        logs = np.log(np.where(mask, y, eps) + eps)  # in y's precision, summed in float64
        logs[~mask] = 0
        return np.where(n > 0, np.exp(logs.sum(axis=1, dtype=np.float64) / safe), 0.0)
    if stat.startswith("p"):
        try:
            q = float(stat[1:])
        except ValueError:
            q = -1.0
        if 0 < q <= 100:
            return _suffix_percentile(ys, n, q)  # the lit pixels are the sorted suffix
    raise ParameterError("exposure_stat", f"unknown statistic {stat!r}; use p99, mean or logavg")


class ToneMapper:
    """Curve + sRGB + 8 bit through a 65536-entry table on ``[0, x_white]``.

    ``index_scale`` converts exposed linear values to table indices; the compositor folds it
    (and the exposure) into the weights, so its matmul output is already in index units and
    :meth:`map_indices` is all that is left per frame.
    """

    N = 65536

    def __init__(self, curve: str = "aces") -> None:
        tone_curve(np.zeros(1), curve)  # validates the name
        self.curve = curve
        self.x_white = white_input(curve)
        self.step = self.x_white / (self.N - 1)
        self.index_scale = 1.0 / self.step
        # entry j covers inputs [j, j+1) * step (truncating cast): use its midpoint
        mids = (np.arange(self.N, dtype=np.float64) + 0.5) * self.step
        self.lut = tonemap_direct(mids.astype(np.float32), curve)
        self.lut[-1] = 255
        self._idx: np.ndarray | None = None

    def map_indices(
        self, values: np.ndarray, out: np.ndarray | None = None, negative_below: float | None = None
    ) -> tuple[np.ndarray, int]:
        """Map a flat float32 array already in index units (exposed value * ``index_scale``)
        to uint8, **in place** on ``values`` (it is clipped).  Returns (uint8 array, count of
        values below ``-negative_below`` index units before clamping, 0 if None)."""
        neg = 0
        if negative_below is not None:
            neg = int(np.count_nonzero(values < -negative_below))
        np.clip(values, 0.0, self.N - 1, out=values)
        if self._idx is None or self._idx.shape != values.shape:
            self._idx = np.empty(values.shape, dtype=np.uint16)
        np.copyto(self._idx, values, casting="unsafe")
        if out is None:
            out = np.empty(values.shape, dtype=np.uint8)
        np.take(self.lut, self._idx, out=out)
        return out, neg

    def __call__(self, x: np.ndarray, exposure: float = 1.0) -> np.ndarray:
        """Tone map an exposed-linear array of any shape (not modified) -> uint8."""
        a = np.asarray(x, dtype=np.float32)
        v = (a * np.float32(exposure * self.index_scale)).reshape(-1)
        out, _ = self.map_indices(v)
        return out.reshape(a.shape)
