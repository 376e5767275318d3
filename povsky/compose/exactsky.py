"""The exact sky where the camera sees it: a per-frame correction of the composite.

The basis renders the scene under the polynomial sky ``L2(u) P(u . s)`` (eq. 11).  Where a
camera ray (or its mirror reflection, or its path through glass) escapes to the sky, the
pixel is that sky at the escape direction times the path's throughput, so replacing the
polynomial by the exact CIE sky (eq. 9) there is a sum over those pixels::

    correction_f(p) = t(p) * clear_f * L2(d_p) * (L3(d_p . s_f) - P(d_p . s_f))

with ``d_p`` and ``t(p)`` (per channel) decoded from the bake's escape pass
(:mod:`povsky.bake.escape`) and ``clear_f`` the frame's clear-sky scale
(:func:`povsky.sky.scales.sky_scales`; 0 for an overcast frame, whose overcast image is exact
already).  Light the sky sends onto surfaces stays the polynomial's (that is what the basis
images hold); only the sky the camera sees becomes exact.  Pure numpy, no renders.

Where a frame's weights are known (a coloured sky, a frame's own sky), a pixel that sees
nothing but sky (throughput ~1, :data:`PURE_THROUGHPUT`) is corrected against the rendered
sky images' values there rather than the basis functions', so that it becomes the exact sky
whatever the weights (large weights would multiply the images' half-float rounding).
"""

from __future__ import annotations

import numpy as np

from povsky.bake.bakedir import Bake
from povsky.compose.compositor import LUMA, sample_pixels
from povsky.sky.colour import cie_colour_share, shared_colour, sky_rgb
from povsky.sky.colourfit import basis_functions
from povsky.sky.models import gradation, indicatrix
from povsky.sky.scales import sky_scales

__all__ = ["MIN_THROUGHPUT", "PURE_THROUGHPUT", "ExactSkyLayer", "clear_sky_seen",
           "decode_escape"]

#: A sky pixel whose throughput is at least this in every channel sees only sky: its
#: correction is computed from the rendered sky images there (:meth:`ExactSkyLayer._minus_fit`).
PURE_THROUGHPUT = 0.999

#: Pixels whose escaping throughput is below this in any channel are left to the polynomial
#: (a direction cannot be decoded from a channel that carries no light).
MIN_THROUGHPUT = 1e-3


def decode_escape(direction: np.ndarray, throughput: np.ndarray, mid: float = 0.5,
                  half: float = 0.45) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixels that see the sky, their unit escape directions and throughputs.

    ``direction`` and ``throughput`` are the escape pass's images (P, 3).  Returns
    ``(index (M,), d (M, 3) math frame, t (M, 3))`` for the pixels with every channel's
    throughput at least :data:`MIN_THROUGHPUT`.
    """
    direction = np.asarray(direction, dtype=np.float64).reshape(-1, 3)
    throughput = np.asarray(throughput, dtype=np.float64).reshape(-1, 3)
    index = np.nonzero(np.all(throughput >= MIN_THROUGHPUT, axis=1))[0]
    t = throughput[index]
    d = (direction[index] / t - mid) / half
    norm = np.linalg.norm(d, axis=1)
    ok = norm > 1e-6
    index, d, t = index[ok], d[ok] / norm[ok, None], t[ok]
    return index, d, t


def clear_sky_seen(sky, d: np.ndarray, l2: np.ndarray, sun, clear: float,
                   turbidity: float | None = None) -> np.ndarray:
    """The exact clear sky seen in the escape directions ``d`` (M, 3) for ``sun`` (3,):
    ``clear L2(d) L3(d . s)`` (M,) grey, or per channel (M, 3) times Preetham's colour factor
    (:func:`povsky.sky.colour.sky_rgb`) at ``turbidity``, by the sky's colour share
    (:func:`povsky.sky.colour.cie_colour_share`: overcast CIE types neutral) (eq. 9; ``l2`` is
    ``gradation(sky, d_z)``, passed in because it does not change with the sun)."""
    s = np.asarray(sun, dtype=float)
    grey = clear * l2 * indicatrix(sky, np.clip(d @ s, -1.0, 1.0))
    if turbidity is None:
        return grey
    return grey[:, None] * shared_colour(sky_rgb(d, s[None, :], turbidity),
                                         cie_colour_share(sky))


class ExactSkyLayer:
    """Each frame's exact-sky correction (see the module docstring), ``extra`` images for the
    compositor like :class:`povsky.compose.outputs.SunLayer`'s.

    With per-channel ``colour_weights`` (F, 3, K) (the coloured sky,
    :mod:`povsky.sky.colourfit`) the correction is per channel::

        correction_fc(p) = t_c(p) (sky_c(d_p) - sum_j W[f, c, j] B_j(d_p))

    the exact coloured sky ``clear L2 L3 g_c + overcast (1 + 2 u_z) / 3`` minus what the
    frame's basis weights put there (:func:`povsky.sky.colourfit.basis_functions`).

    With ``skies`` (:class:`povsky.sky.anysky.FrameSkies`, each frame's own CIE-form sky) and
    the frame's ``weights`` (F, K) or (F, 3, K) from
    :meth:`povsky.bake.bakedir.Bake.frame_sky_weights`, a frame whose sky is not the bake's
    gets the same correction with its own sky as the exact one
    (:func:`povsky.sky.anysky.frame_targets`, coloured when the weights are per channel)."""

    def __init__(self, bake: Bake, suns, b, escape: tuple[np.ndarray, np.ndarray],
                 colour_weights: np.ndarray | None = None, skies=None,
                 weights: np.ndarray | None = None) -> None:
        direction, throughput = escape
        self.n_pixels = bake.width * bake.height
        self.index, self.d, self.t = decode_escape(direction, throughput)
        #: the sky pixels that see nothing but sky (every channel's throughput ~1)
        self.pure = np.all(self.t >= PURE_THROUGHPUT, axis=1)
        self.bake = bake
        self._rendered: np.ndarray | None = None
        spec = bake.spec
        self.spec = spec
        self.sky = spec.sky
        self.monomial = np.asarray(spec.polynomial.monomial, dtype=float)
        self.suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        self.clear, self.overcast = sky_scales(spec.sky, self.suns, b)
        self.l2 = gradation(self.sky, self.d[:, 2])  # 0 below the horizon
        self.colour_weights = None
        if colour_weights is not None:
            self.colour_weights = np.asarray(colour_weights, dtype=float)
            self.basis_at = basis_functions(spec, self.d)  # (M, J)
            self.overcast_at = np.where(self.d[:, 2] > 0, (1.0 + 2.0 * self.d[:, 2]) / 3.0, 0.0)
        self.b = np.broadcast_to(np.asarray(b, dtype=float), (self.suns.shape[0],))
        self.skies = skies
        self.frame_weights = None
        self._own = None if skies is None else skies.is_own(self.sky)
        if skies is not None and weights is not None:
            self.frame_weights = np.asarray(weights, dtype=float)
            if not hasattr(self, "basis_at"):
                self.basis_at = basis_functions(spec, self.d)

    @classmethod
    def make(cls, bake: Bake, suns, b, enabled: bool,
             colour_weights: np.ndarray | None = None, skies=None,
             weights: np.ndarray | None = None) -> ExactSkyLayer | None:
        """The layer, or None when off, without an escape pass, or when no pixel sees sky."""
        escape = bake.load_escape() if enabled else None
        if escape is None:
            return None
        layer = cls(bake, suns, b, escape, colour_weights, skies, weights)
        return layer if layer.index.size else None

    @property
    def share(self) -> float:
        """The share of pixels the correction touches."""
        return self.index.size / max(1, self.n_pixels)

    def delta(self, i: int) -> np.ndarray | None:
        """Frame i's correction at the sky pixels, (M, 3), or None for no clear sky."""
        if self.frame_weights is not None and not self._own[i]:
            return self._own_sky_delta(i)
        if self.colour_weights is not None:
            return self._colour_delta(i)
        c = float(self.clear[i])
        if c == 0.0:
            return None
        cosine = np.clip(self.d @ self.suns[i], -1.0, 1.0)
        diff = indicatrix(self.sky, cosine) - np.polynomial.polynomial.polyval(cosine,
                                                                               self.monomial)
        return self.t * (c * self.l2 * diff)[:, None]

    def _colour_delta(self, i: int) -> np.ndarray | None:
        c = float(self.clear[i])
        if c == 0.0 and (self.spec.overcast_image or float(self.overcast[i]) == 0.0):
            return None  # overcast (neutral) and exact in its own image, or no sky at all
        exact = clear_sky_seen(self.sky, self.d, self.l2, self.suns[i], c,
                               self.spec.turbidity) + (
            float(self.overcast[i]) * self.overcast_at)[:, None]
        n_j = self.basis_at.shape[1]
        return self._minus_fit(exact, self.colour_weights[i, :, :n_j])

    def _own_sky_delta(self, i: int) -> np.ndarray | None:
        """Frame i's own sky (not the bake's) exact at the sky pixels minus its fit."""
        from povsky.sky.anysky import frame_targets

        one = self.skies.subset(slice(i, i + 1))
        w = self.frame_weights[i]
        colour = w.ndim == 2
        exact, clear, over = frame_targets(one, self.suns[i:i + 1], self.b[i:i + 1], self.d,
                                           self.spec.turbidity, colour)
        if float(clear[0]) == 0.0 and (self.spec.overcast_image or float(over[0]) == 0.0):
            return None
        n_j = self.basis_at.shape[1]
        e = exact[0] if colour else np.repeat(exact[0][:, None], 3, axis=1)
        return self._minus_fit(e, w[:, :n_j] if colour else np.repeat(w[None, :n_j], 3, axis=0))

    def _minus_fit(self, exact: np.ndarray, w: np.ndarray) -> np.ndarray:
        """``t exact - (what the weights w (3, J) put at the sky pixels)``, (M, 3): the fit's
        analytic value ``t sum_j w_j B_j(d)`` at pixels partly seen through (mirrors, glass,
        edges), and at the pixels that see only sky (:data:`PURE_THROUGHPUT`) the rendered
        sky images' own values ``sum_j w_j image_j(p)``, so that such a pixel becomes the
        exact sky exactly: with weights of +-100 (a planned basis composing a sky far from
        its own) the images' half-float rounding (2^-12 relative), multiplied by ``sum |w_j
        B_j|`` (up to ~370 times the sky), was 87-92 % of the squared error of the outdoor
        scene's CIE 8 and 15 frames under a 67.8 deg sun (docs/anysky.md)."""
        fitted = self.t * (self.basis_at @ w.T)  # (M, 3)
        rendered = self._rendered_sky(w.shape[1])
        if rendered is not None:
            fitted[self.pure] = np.einsum("mcj,cj->mc", rendered, w)
        return self.t * exact - fitted

    def _rendered_sky(self, n_j: int) -> np.ndarray | None:
        """The first ``n_j`` basis images (the sky and overcast images) at the pure-sky
        pixels, (Mp, 3, n_j) float64 (read once), or None when there is none."""
        if not np.any(self.pure):
            return None
        if self._rendered is None or self._rendered.shape[2] != n_j:
            basis = self.bake.load_basis()[:n_j].reshape(n_j, -1, 3)
            self._rendered = np.ascontiguousarray(
                np.transpose(basis[:, self.index[self.pure], :], (1, 2, 0)), dtype=np.float64)
        return self._rendered

    def image(self, i: int) -> np.ndarray | None:
        """Frame i's correction as a whole image (P*3,) float32, or None."""
        delta = self.delta(i)
        if delta is None:
            return None
        out = np.zeros((self.n_pixels, 3), dtype=np.float32)
        out[self.index] = delta
        return out.reshape(-1)

    def extra(self, first: int, m: int) -> np.ndarray | None:
        rows = [self.image(i) for i in range(first, first + m)]
        if all(r is None for r in rows):
            return None
        zero = np.zeros(self.n_pixels * 3, np.float32)
        return np.stack([r if r is not None else zero for r in rows])

    def samples(self, n_samples: int = 16384) -> np.ndarray:
        """Luminance of each frame's correction at :func:`sample_pixels`' pixels, (F, S)."""
        pix = sample_pixels(self.n_pixels, n_samples)
        where = np.full(self.n_pixels, -1)
        where[self.index] = np.arange(self.index.size)
        hit = where[pix]
        out = np.zeros((self.suns.shape[0], pix.size), dtype=np.float32)
        for i in range(self.suns.shape[0]):
            delta = self.delta(i)
            if delta is not None:
                ok = hit >= 0
                out[i, ok] = delta[hit[ok]] @ LUMA
        return out
