"""Any CIE-form sky from one bake: per-frame least squares in the bake's basis, pure numpy.

A bake renders the basis lights ``B_j(u)``: the sky images' ``L2(u) P(u . s_j)`` (eq. 10, the
bake's gradation ``L2`` times the steerable polynomial lobe) and the overcast image's
``(1 + 2 u_z) / 3`` (eq. 8) (:func:`povsky.sky.colourfit.basis_functions`).  A frame whose sky
is another CIE-form sky ``phi(u_z; a, b) f(gamma; c, d, e)`` (any of the 15 CIE general skies,
hour-by-hour Perez skies) is composed from the same images with the weights of the
least-squares fit of its luminance (per channel for a coloured sky) on those functions::

    T_f(u) = clear_f phi_f(u_z) f_f(u . s_f) [1 + w_f (g_c(u, s_f) - 1)]
             + overcast_f (1 + 2 u_z) / 3
    W_f    = argmin_W  || M (sum_j W_j B_j - T_f) ||^2

``clear_f, overcast_f`` are :func:`povsky.sky.scales.sky_scales` of the frame's own sky (its
L1 and the clear zenith luminance of gensky, as a direct render of that sky uses them), ``g_c``
the Preetham colour factor of a coloured sky (:mod:`povsky.sky.colour`) and ``w_f`` the frame's
colour share (:meth:`FrameSkies.shares`: a weather frame's clearness; 0 for the overcast CIE
types 1-5, which stay neutral, :func:`povsky.sky.colour.cie_colour_share`).

**The metric M** is what a scene sees of the sky, not the sky's luminance pointwise: the rows
of M are the illuminance ``E(n) = integral L(u) max(0, n . u) du`` of a surface of normal
``n`` for :data:`N_NORMALS` normals over the whole sphere (the light a diffuse surface
receives: the camera sees the sky itself exact anyway, per pixel through the escape pass,
:mod:`povsky.compose.exactsky`), plus :data:`MU` times the pointwise luminance in solid
angle (which keeps the weights small where the illuminance does not constrain them: without
it weights of +-10 appear, multiplying the images' render noise).  Both parts are scaled by
the overcast sky's norm in them, so ``MU`` is a relative share.

**Why no new gradation images are needed for the CIE family** (measured, ``docs/anysky.md``):
the sampled gradations ``1 + a exp(b / u_z)`` over ``a`` in [-1, 4], ``b`` in [-1, -0.1] have
singular values 1, 0.11, 0.05, 0.012, 0.003 in solid angle: a few functions span them.  The
bake already holds two gradations (its own ``L2`` times every lobe, and the overcast
``(1 + 2 u_z)/3``), and a surface's illuminance is a low-pass view of the sky, so the 10
images of the paper's order-2 bake compose every CIE general sky at every sun elevation to
0.020 relative RMS illuminance at most (CIE 15; the bake's own CIE 12 sky: 0.012), the
horizontal illuminance to 0.001.  An extra gradation times the lobes (:func:`extra_gradations`
picks non-negative ones: members of the family, greedy) lowers the worst to 0.016 for 9 more
images; the rest is the indicatrix's order (the circumsolar peak), not the gradation.

Errors (:func:`fit_errors`): the relative RMS of the illuminance over the normals
(``illuminance``), of the luminance averaged over sky windows (cones of
:data:`WINDOW_DEG` half-angle around :data:`N_WINDOWS` directions of the upper hemisphere,
what a room sees through a window: ``window``), of the luminance pointwise in solid angle
(``luminance``) and the horizontal illuminance's relative error (``horizontal``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from povsky.errors import PovskyError
from povsky.sky.colourfit import hemisphere_quadrature
from povsky.sky.directions import fibonacci_sphere
from povsky.sky.models import CIE_SKIES, CieSky, gradation, indicatrix, parse_sky_model
from povsky.sky.scales import as_brightness, as_sun_vectors, sky_scales

__all__ = ["MU", "N_NORMALS", "N_WINDOWS", "WINDOW_DEG", "FrameSkies", "SkyMetric",
           "extra_gradations", "fit_errors", "frame_targets", "frame_sky_weights",
           "gradation_family", "gradation_singular_values", "parse_frame_skies"]

#: Normals of the illuminance rows of the metric (a Fibonacci sphere).
N_NORMALS = 400
#: Relative share of the pointwise (solid-angle) luminance in the metric.
MU = 0.05
#: Sky windows of the ``window`` error: cones of this half-angle (degrees) ...
WINDOW_DEG = 25.0
#: ... around this many directions of the upper hemisphere.
N_WINDOWS = 300
#: Frames fitted at once (memory: chunk x quadrature x 3 floats).
FRAME_CHUNK = 128


@lru_cache(maxsize=2)
def _operators(n_z: int = 48, n_phi: int = 96):
    u, w = hemisphere_quadrature(n_z, n_phi)
    normals = fibonacci_sphere(N_NORMALS)
    k = np.maximum(normals @ u.T, 0.0) * w[None, :]  # (N, Q) illuminance of normal n
    centres = fibonacci_sphere(N_WINDOWS, upper=True)
    win = (centres @ u.T >= np.cos(np.radians(WINDOW_DEG))) * w[None, :]
    ov = (1.0 + 2.0 * u[:, 2]) / 3.0
    s_irr = float(np.linalg.norm(k @ ov))
    sqrt_w = np.sqrt(w)
    s_pt = float(np.linalg.norm(sqrt_w * ov))
    m = (k / s_irr, np.sqrt(MU) * sqrt_w / s_pt)  # the metric: illuminance rows, diagonal
    for a in (k, win, *m):
        a.setflags(write=False)
    return u, w, k, win, m


class SkyMetric:
    """The least-squares operator of a basis (Q, J), values at the hemisphere quadrature's
    nodes :func:`hemisphere_quadrature`: ``weights(T)`` fits targets (Q, ...) in the metric
    of the module docstring, by an SVD with a ridge of ``ridge`` times the largest singular
    value (a basis of nearly dependent functions then cannot give huge weights)."""

    def __init__(self, basis: np.ndarray, ridge: float = 1e-4) -> None:
        self.u, self.w, self.k, self.win, m = _operators()
        basis = np.asarray(basis, dtype=float)
        if basis.ndim != 2 or basis.shape[0] != self.u.shape[0]:
            raise PovskyError(f"basis must be (Q={self.u.shape[0]}, J), got {basis.shape}")
        if not np.all(np.isfinite(basis)):
            raise PovskyError("basis functions must be finite")
        self.basis = basis
        rows, diag = m
        if basis.shape[1] == 0:
            self.pinv = np.zeros((0, basis.shape[0]))
            return
        a = np.vstack([rows @ basis, diag[:, None] * basis])  # (N + Q, J)
        uu, sv, vt = np.linalg.svd(a, full_matrices=False)
        lam = ridge * sv[0] if sv[0] > 0 else 0.0
        inv = np.where(sv > 0, sv / (sv * sv + lam * lam), 0.0)
        r = (vt.T * inv) @ uu.T  # (J, N + Q)
        n = rows.shape[0]
        self.pinv = r[:, :n] @ rows + r[:, n:] * diag[None, :]  # (J, Q): weights = pinv @ T

    def weights(self, targets: np.ndarray) -> np.ndarray:
        """Weights (J, ...) of targets (Q, ...)."""
        t = np.asarray(targets, dtype=float)
        return np.tensordot(self.pinv, t, axes=(1, 0))


def fit_errors(basis: np.ndarray, weights: np.ndarray, targets: np.ndarray) -> dict:
    """Relative errors of ``basis @ weights`` against targets (Q, M): each (M,) array of
    ``illuminance``, ``window``, ``luminance`` and ``horizontal`` (module docstring); 0 where
    a target is 0 everywhere."""
    u, w, k, win, _ = _operators()
    t = np.asarray(targets, dtype=float).reshape(u.shape[0], -1)
    basis = np.asarray(basis, dtype=float)
    wt = np.asarray(weights, dtype=float).reshape(basis.shape[1], -1)
    d = basis @ wt - t

    def rel(num: np.ndarray, den: np.ndarray) -> np.ndarray:
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)

    # the rows' products with the fit through the (few) basis columns: k (B W - T) as
    # (k B) W - k T, one product with the targets per operator instead of two
    kt, wint = k @ t, win @ t
    kd, wind = (k @ basis) @ wt - kt, (win @ basis) @ wt - wint
    uz = u[:, 2]
    return {"illuminance": rel(np.linalg.norm(kd, axis=0), np.linalg.norm(kt, axis=0)),
            "window": rel(np.linalg.norm(wind, axis=0), np.linalg.norm(wint, axis=0)),
            "luminance": rel(np.sqrt(w @ (d * d)), np.sqrt(w @ (t * t))),
            "horizontal": rel(np.abs((uz * w) @ d), np.abs((uz * w) @ t))}


@dataclass(frozen=True)
class FrameSkies:
    """Each frame's own sky: ``skies`` (distinct CieSky) and ``index`` (F,) into them.

    ``scales`` (F, 2), optional: each frame's absolute ``(clear, overcast)`` scales in kcd/m^2
    (a Perez sky of a weather file: ``clear = Lz L1(s)`` with ``Lz`` its zenith luminance from
    DHI x diffuse efficacy, overcast 0), replacing :func:`povsky.sky.scales.sky_scales` of the
    type and the frame's b (which such frames then ignore).  ``colour`` (F,), optional: the
    share of Preetham's colour in each frame's clear part (``1 + share (g - 1)``; None: 1)."""

    skies: tuple[CieSky, ...]
    index: np.ndarray
    scales: np.ndarray | None = None
    colour: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.index.shape[0])

    def subset(self, rows) -> FrameSkies:
        """The frames ``rows`` (an index array or slice) only."""
        return FrameSkies(self.skies, self.index[rows],
                          None if self.scales is None else self.scales[rows],
                          None if self.colour is None else self.colour[rows])

    def is_own(self, own: CieSky) -> np.ndarray:
        """(F,) bool: frames whose sky is ``own`` in gensky's scaling (the bake's own sky:
        today's weights hold for them)."""
        if self.scales is not None:
            return np.zeros(len(self), dtype=bool)
        return np.array([s == own for s in self.skies], dtype=bool)[self.index] \
            if len(self) else np.zeros(0, dtype=bool)

    def shares(self) -> np.ndarray:
        """(F,) each frame's share of Preetham's colour: ``colour`` when given (a weather
        frame's, from its clearness), else its CIE type's
        (:func:`povsky.sky.colour.cie_colour_share`: overcast types 1-5 neutral)."""
        if self.colour is not None:
            return np.asarray(self.colour, dtype=float)
        from povsky.sky.colour import cie_colour_share

        per_sky = np.array([cie_colour_share(s) for s in self.skies], dtype=float)
        return per_sky[self.index] if len(self) else np.zeros(0)

    def sky(self, i: int) -> CieSky:
        return self.skies[int(self.index[i])]

    @classmethod
    def uniform(cls, sky: CieSky, n: int) -> FrameSkies:
        return cls((sky,), np.zeros(n, dtype=int))


def parse_frame_skies(value, n: int) -> FrameSkies:
    """A per-frame sky: ``"cie:N"`` (every frame), a CieSky, or a sequence of them (one per
    frame), or a FrameSkies of ``n`` frames.  PovskyError naming the valid models otherwise."""
    if isinstance(value, FrameSkies):
        if len(value) != n:
            raise PovskyError(f"{len(value)} frame skies for {n} frames")
        return value
    if isinstance(value, (str, CieSky)):
        value = [value]
    try:
        items = list(value)
    except TypeError:
        raise PovskyError(f"a sky model must be 'cie:N' or one per frame, got {value!r}") from None
    if len(items) not in (1, n):
        raise PovskyError(f"{len(items)} sky models for {n} frames (give one, or one per frame)")
    skies: list[CieSky] = []
    index = []
    for item in items:
        sky = item if isinstance(item, CieSky) else parse_sky_model(item)
        if sky not in skies:
            skies.append(sky)
        index.append(skies.index(sky))
    idx = np.broadcast_to(np.asarray(index, dtype=int), (n,)).copy()
    return FrameSkies(tuple(skies), idx)


def frame_targets(skies: FrameSkies, suns, b, u, turbidity: float = 2.45,
                  colour: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each frame's sky at directions ``u`` (Q, 3): ``(targets (F, Q) or (F, Q, 3) with
    colour, clear (F,), overcast (F,))`` in kcd/m^2 (module docstring; 0 below the horizon)."""
    s = as_sun_vectors(suns)
    n = s.shape[0]
    bb = as_brightness(b, n)
    if len(skies) != n:
        raise PovskyError(f"{len(skies)} frame skies for {n} suns")
    u = np.asarray(u, dtype=float).reshape(-1, 3)
    clear = np.zeros(n)
    overcast = np.zeros(n)
    out = np.zeros((n, u.shape[0], 3) if colour else (n, u.shape[0]))
    ov = np.where(u[:, 2] > 0, (1.0 + 2.0 * u[:, 2]) / 3.0, 0.0)
    if colour:
        from povsky.sky.colour import shared_colour, sky_rgb_grid

        # a share of the colour: a weather frame's clearness, or its CIE type's (overcast
        # types neutral, :func:`povsky.sky.colour.cie_colour_share`); every frame at once
        shares = skies.shares()
    for k in np.unique(skies.index):  # per distinct sky (a weather file's: per frame)
        sky = skies.skies[int(k)]
        rows = np.nonzero(skies.index == k)[0]
        if skies.scales is None:
            c, o = sky_scales(sky, s[rows], bb[rows], turbidity=turbidity)
        else:
            c, o = skies.scales[rows, 0], skies.scales[rows, 1]
        clear[rows], overcast[rows] = c, o
        phi = gradation(sky, u[:, 2])
        shape = phi[None, :] * indicatrix(sky, s[rows] @ u.T)  # (r, Q)
        if colour:
            out[rows] = c[:, None, None] * shape[:, :, None]
        else:
            out[rows] = c[:, None] * shape + o[:, None] * ov[None, :]
    if colour and n:
        out *= shared_colour(sky_rgb_grid(u, s, turbidity), shares[:, None])  # (F, Q, 3)
        out += (overcast[:, None] * ov[None, :])[:, :, None]
    return out, clear, overcast


def frame_sky_weights(basis_fn, skies: FrameSkies, suns, b, turbidity: float = 2.45,
                      colour: bool = False) -> tuple[np.ndarray, dict]:
    """Weights (F, J) (or (F, 3, J) with colour) of each frame's own sky on the basis
    ``basis_fn(u) -> (Q, J)`` (e.g. ``lambda u: colourfit.basis_functions(spec, u)``), and the
    per-frame errors :func:`fit_errors` (F,) (the worst channel with colour)."""
    u = hemisphere_quadrature()[0]
    basis = np.asarray(basis_fn(u), dtype=float)
    fit = SkyMetric(basis)
    s = as_sun_vectors(suns)
    n, n_j = s.shape[0], basis.shape[1]
    bb = as_brightness(b, n)
    out = np.zeros((n, 3, n_j) if colour else (n, n_j))
    errs = {k: np.zeros(n) for k in ("illuminance", "window", "luminance", "horizontal")}
    for i in range(0, n, FRAME_CHUNK):
        part = slice(i, min(n, i + FRAME_CHUNK))
        sub = skies.subset(part)
        t, _, _ = frame_targets(sub, s[part], bb[part], u, turbidity, colour)
        tq = np.moveaxis(t, 1, 0)  # (Q, r[, 3])
        wq = fit.weights(tq)  # (J, r[, 3])
        if colour:
            out[part] = np.transpose(wq, (1, 2, 0))
            e = fit_errors(basis, wq.reshape(n_j, -1), tq.reshape(tq.shape[0], -1))
            for key in errs:
                errs[key][part] = e[key].reshape(-1, 3).max(axis=1)
        else:
            out[part] = wq.T
            e = fit_errors(basis, wq, tq)
            for key in errs:
                errs[key][part] = e[key]
    return out, errs


# --------------------------------------------------------------------------------------------
# the gradation family and extra gradation images

#: The family's sampled range: CIE's a in [-1, 4], b in [-1, -0.1] (Perez's a, b fall inside
#: for all but the brightest bins).
FAMILY_A = np.linspace(-1.0, 4.0, 21)
FAMILY_B = np.linspace(-1.0, -0.1, 19)


def gradation_family() -> tuple[np.ndarray, list[tuple[float, float]]]:
    """Sampled gradations (Q, M) at the quadrature's ``u_z`` and their (a, b): every member
    non-negative on the upper hemisphere (``1 + a exp(b) >= 0``)."""
    uz = hemisphere_quadrature()[0][:, 2]
    params = [(float(a), float(bv)) for a in FAMILY_A for bv in FAMILY_B
              if 1.0 + a * np.exp(bv) >= 0]
    sky = [CieSky(a, bv, 0.0, -1.0, 0.0) for a, bv in params]
    return np.stack([gradation(s, uz) for s in sky], axis=1), params


def gradation_singular_values() -> np.ndarray:
    """The family's singular values in solid angle, relative to the largest."""
    g, _ = gradation_family()
    w = hemisphere_quadrature()[1]
    sv = np.linalg.svd(g * np.sqrt(w)[:, None], compute_uv=False)
    return sv / sv[0]


def extra_gradations(present: list[CieSky], n: int) -> list[tuple[float, float]]:
    """``n`` gradations (a, b) of the family to add to the ``present`` ones (and the overcast
    ``(1 + 2 u_z)/3``), picked greedily: each the family member worst represented by the span
    of those before it (solid angle).  Members of the family are non-negative, so each can
    be rendered as a POV-Ray light (a light cannot be negative; ``docs/pov-facts.md``)."""
    g, params = gradation_family()
    u, w = hemisphere_quadrature()
    sw = np.sqrt(w)
    cols = [gradation(s, u[:, 2]) for s in present] + [(1.0 + 2.0 * u[:, 2]) / 3.0]
    chosen: list[tuple[float, float]] = []
    fam = g * sw[:, None]
    for _ in range(int(n)):
        q, _ = np.linalg.qr(np.stack(cols, axis=1) * sw[:, None])
        resid = fam - q @ (q.T @ fam)
        score = np.linalg.norm(resid, axis=0) / np.linalg.norm(fam, axis=0)
        j = int(np.argmax(score))
        chosen.append(params[j])
        cols.append(g[:, j])
    return chosen


def cie_types() -> dict[int, CieSky]:
    """The 15 CIE general skies (for tables and tests)."""
    return dict(CIE_SKIES)
