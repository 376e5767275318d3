"""Per-channel image weights of a coloured sky, by least squares in a bake's basis, pure numpy.

POV-Ray renders each colour channel independently, so a basis rendered under white lights
composes a coloured sky exactly when every channel has its own weights: a frame's channel c
is ``sum_k W[f, c, k] image_k[..., c]``, no extra renders (rendering is linear per channel).

The coloured sky of a frame (sun ``s``, cloudiness b; :mod:`povsky.sky.colour`) is, per
channel, the luminance the basis composes for it times the sky's colour factor
``g_c(u, s)`` (Preetham et al. 1999's chromaticity as linear sRGB of luminance 1), and the
overcast part stays neutral::

    sky_c(u) = clear_scale(s) L2(u) P(u . s) g_c(u, s) + overcast_scale(s) (1 + 2 u_z) / 3

``g_c`` varies over the sky (bluer at the zenith, whiter at the horizon and around the sun),
(times the sky's colour share, ``1 + w (g_c - 1)``: the overcast CIE types 1-5 stay neutral,
:func:`povsky.sky.colour.cie_colour_share`), so the clear part of a channel is not one of the
basis lights; it is again a gradation times
an indicatrix-like function of ``u`` and ``s``, and its best weights in the basis are the
least-squares fit over the upper hemisphere in solid angle (the metric of the rendered sky,
as the key-sun least squares of :mod:`povsky.sky.keysuns` uses for luminance)::

    G_c(s) = argmin_G  integral_{u_z > 0} (sum_j G_j B_j(u) - L2(u) P(u . s) g_c(u, s))^2 du

over the basis functions ``B_j``: the sky images' lights ``L2(u) P(u . s_j)`` (eq. 10) and,
when the bake has one, the overcast image's ``(1 + 2 u_z) / 3`` (eq. 8).  The frame's weights
are then the luminance weights (:func:`povsky.sky.weights.image_weights`) with their clear
block ``clear_scale alpha(s)`` replaced by ``clear_scale G_c(s)`` per channel.  Because the
Rec. 709 luminance of ``g`` is 1 and the fit is linear, the luminance of the three channels'
weights is the least-squares fit of ``L2 P(u . s)`` itself, i.e. the luminance weights (exactly
for a complete basis; to the key-sun tolerance for a planned one): the colour changes
chromaticity only.  :func:`colour_image_weights` also returns each channel's relative
residual ``||fit - target|| / ||target||`` per frame.

The quadrature is Gauss-Legendre in ``u_z`` times the trapezoid rule in azimuth
(:func:`hemisphere_quadrature`).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre as npleg

from povsky.sky.colour import cie_colour_share, shared_colour, sky_rgb_grid
from povsky.sky.models import gradation
from povsky.sky.scales import as_sun_vectors, sky_scales

__all__ = ["FRAME_CHUNK", "RIDGE", "basis_functions", "clear_colour_weights",
           "colour_image_weights", "hemisphere_quadrature"]

#: Frames fitted at once (bounds the memory of the targets: chunk x quadrature x 3 floats).
FRAME_CHUNK = 256


@lru_cache(maxsize=4)
def hemisphere_quadrature(n_z: int = 48, n_phi: int = 96) -> tuple[np.ndarray, np.ndarray]:
    """Nodes ``u`` (Q, 3) and solid-angle weights (Q,) on the upper hemisphere (sum 2 pi):
    Gauss-Legendre in ``u_z`` on (0, 1), trapezoid in azimuth."""
    x, wz = npleg.leggauss(n_z)
    z = (x + 1.0) / 2.0
    wz = wz / 2.0
    phi = 2.0 * np.pi * (np.arange(n_phi) + 0.5) / n_phi
    r = np.sqrt(1.0 - z * z)
    u = np.stack([r[:, None] * np.cos(phi)[None, :], r[:, None] * np.sin(phi)[None, :],
                  np.broadcast_to(z[:, None], (n_z, n_phi))], axis=-1).reshape(-1, 3)
    w = np.repeat(wz * (2.0 * np.pi / n_phi), n_phi)
    u.setflags(write=False)
    w.setflags(write=False)
    return u, w


def basis_functions(spec, u) -> np.ndarray:
    """The bake's sky basis lights at unit directions ``u`` (Q, 3): (Q, J) with the sky
    images' ``L2(u) P(u . s_j)`` (eq. 10), then ``(1 + 2 u_z) / 3`` if the bake has an
    overcast image (eq. 8); 0 below the horizon."""
    u = np.asarray(u, dtype=float).reshape(-1, 3)
    l2 = gradation(spec.sky, u[:, 2])
    t = np.clip(u @ np.asarray(spec.directions, dtype=float).T, -1.0, 1.0)
    cols = [l2[:, None] * np.polynomial.polynomial.polyval(t, spec.polynomial.monomial)]
    if spec.overcast_image:
        cols.append(np.where(u[:, 2] > 0, (1.0 + 2.0 * u[:, 2]) / 3.0, 0.0)[:, None])
    return np.hstack(cols)


#: Ridge of the fit relative to the basis's largest singular value (see :class:`_Fit`).
RIDGE = 0.01


class _Fit:
    """The regularised least-squares operator of one basis on the quadrature.

    ``G_c = G + R (t_c - A G)`` with ``G`` the luminance (grey) weights and ``R = (A^T A +
    lambda^2 I)^-1 A^T``, ``lambda = RIDGE sigma_max``: the colour's correction of the grey
    weights, damped along directions the basis barely spans (key suns close together:
    without it weights of +-900 appeared, multiplying the images' render noise).  The
    luminance of the three channels is ``G + R (t_lum - A G)``, i.e. ``G`` wherever the grey
    weights represent the luminance (exactly for a complete basis)."""

    def __init__(self, spec) -> None:
        self.u, w = hemisphere_quadrature()
        self.sqrt_w = np.sqrt(w)
        self.a = basis_functions(spec, self.u) * self.sqrt_w[:, None]  # (Q, J)
        if self.a.shape[1]:
            uu, sv, vt = np.linalg.svd(self.a, full_matrices=False)
            lam = RIDGE * sv[0]
            self.pinv = (vt.T * (sv / (sv * sv + lam * lam))) @ uu.T  # (J, Q)
        else:
            self.pinv = self.a.T
        self.l2 = gradation(spec.sky, self.u[:, 2])
        self.monomial = np.asarray(spec.polynomial.monomial, dtype=float)
        self.turbidity = float(spec.turbidity)
        #: the share of Preetham's colour in the bake's sky (0 for the overcast CIE types)
        self.share = cie_colour_share(spec.sky)


def clear_colour_weights(spec, suns, grey=None) -> tuple[np.ndarray, np.ndarray]:
    """Per-channel weights ``G`` (F, 3, J) of each sun's clear sky ``L2(u) P(u . s) g_c(u, s)``
    on :func:`basis_functions` (unit clear scale), and the relative residual (F, 3) of each
    channel's fit (see the module docstring).  ``spec``: a
    :class:`povsky.sky.weights.BasisSpec`; the colour uses its turbidity.  ``grey`` (F, J):
    the luminance weights the fit corrects (:class:`_Fit`; default: the steering weights)."""
    s = as_sun_vectors(suns)
    fit = _Fit(spec)
    n_f, n_j = s.shape[0], fit.a.shape[1]
    if grey is None:
        grey = np.zeros((n_f, n_j))
        if spec.n_sky_images:
            grey[:, :spec.n_sky_images] = spec.steering.weights(s)
    grey = np.asarray(grey, dtype=float)
    out = np.zeros((n_f, 3, n_j))
    res = np.zeros((n_f, 3))
    pinv_t = np.ascontiguousarray(fit.pinv.T)  # (Q, J)
    for i in range(0, n_f, FRAME_CHUNK):
        part = s[i:i + FRAME_CHUNK]
        n = part.shape[0]
        t = np.clip(part @ fit.u.T, -1.0, 1.0)  # (n, Q)
        lum = fit.l2[None, :] * np.polynomial.polynomial.polyval(t, fit.monomial)
        # every frame of the chunk at once: the colour on the fixed grid (sky_rgb_grid), the
        # least squares as one matrix product per chunk (frames x channels, Q) @ (Q, J)
        g = shared_colour(sky_rgb_grid(fit.u, part, fit.turbidity), fit.share)  # (n, Q, 3)
        target = np.transpose(g, (0, 2, 1)) * (lum * fit.sqrt_w[None, :])[:, None, :]
        g0 = grey[i:i + FRAME_CHUNK]  # (n, J)
        start = g0 @ fit.a.T  # (n, Q)
        weights = g0[:, None, :] + ((target - start[:, None, :]).reshape(n * 3, -1)
                                    @ pinv_t).reshape(n, 3, n_j)
        approx = (weights.reshape(n * 3, n_j) @ fit.a.T).reshape(n, 3, -1)  # (n, 3, Q)
        norm = np.linalg.norm(target, axis=2)
        err = np.linalg.norm(approx - target, axis=2)
        out[i:i + FRAME_CHUNK] = weights
        res[i:i + FRAME_CHUNK] = np.where(norm > 0, err / np.where(norm > 0, norm, 1.0), 0.0)
    return out, res


def colour_image_weights(spec, suns, b, lamps_gain=1.0) -> tuple[np.ndarray, np.ndarray]:
    """Weights (F, 3, n_images) of a coloured sky: :func:`povsky.sky.weights.image_weights`
    per channel with the clear block replaced by ``clear_scale G_c(s)``
    (:func:`clear_colour_weights`; the overcast and lamps columns are neutral), and the
    per-channel residual (F, 3) of the clear sky's fit (0 for frames without a clear sky).
    A bake in an overcast CIE type (1-5) has a neutral sky: every channel its grey weights."""
    from povsky.sky.weights import image_weights

    s = as_sun_vectors(suns)
    w = np.asarray(image_weights(spec, s, b, lamps_gain=lamps_gain), dtype=float)
    clear, _ = sky_scales(spec, s, b)
    n_sky = spec.n_sky_images
    out = np.repeat(w[:, None, :], 3, axis=1)
    res = np.zeros((s.shape[0], 3))
    lit = np.nonzero(clear != 0)[0]
    if n_sky == 0 or lit.size == 0 or cie_colour_share(spec.sky) == 0.0:
        return out, res  # no clear sky, or a neutral one (an overcast CIE type): grey
    steer = np.asarray(spec.steering.weights(s[lit]), dtype=float)  # (n, n_sky)
    grey = np.zeros((lit.size, n_sky + int(bool(spec.overcast_image))))
    grey[:, :n_sky] = steer
    g, r = clear_colour_weights(spec, s[lit], grey)
    n_j = g.shape[2]
    out[lit, :, :n_sky] -= (clear[lit, None] * steer)[:, None, :]
    out[lit, :, :n_j] += clear[lit, None, None] * g
    res[lit] = r
    return out, res
