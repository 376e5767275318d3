"""Weights that vary over the image: one fitted mix of the keys per tile, blended smoothly.

A key time's light (:mod:`povsky.bake.keytimes`) holds the sky's and the sun's bounce over the
whole image; where the sun patch moves, the nearby walls' light follows it while the far side
of the room follows the sky.  One mix of the keys for the whole image serves both only with
many keys.  Here the image is cut into ``nx`` x ``ny`` tiles; each tile gets its own
non-negative least-squares mix of the keys' pilot pixels (``scipy.optimize.nnls``), and a
pixel's weights are the tile centres' weights interpolated bilinearly (clamped at the image's
edges), so no seam shows.  One tile is the whole-image fit of :func:`povsky.bake.sunpilot
.fitted_weights`.

Every composite is still a weighted sum of the same images (linear in them), per pixel.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from povsky.bake.keysearch import end_keys, greedy_keys, worst_over

#: Ridge weight pulling a tile's mix towards the whole image's (see :func:`fit_tiles`).
DEFAULT_SHRINK = 0.3

__all__ = ["TileFit", "TileFitRGB", "composite", "composite_rgb", "end_keys", "fit_tiles",
           "fit_tiles_rgb", "greedy_tiles", "tile_axes", "weight_maps"]


def _axis(n_pix: int, n_tiles: int) -> np.ndarray:
    """(n_pix, n_tiles): the linear-interpolation weights of each pixel between the two
    nearest tile centres along one axis (rows sum to 1, edges clamped)."""
    c = np.clip((np.arange(n_pix) + 0.5) / n_pix * n_tiles - 0.5, 0.0, n_tiles - 1.0)
    i0 = np.floor(c).astype(int)
    i1 = np.minimum(i0 + 1, n_tiles - 1)
    f = c - i0
    out = np.zeros((n_pix, n_tiles))
    rows = np.arange(n_pix)
    np.add.at(out, (rows, i0), 1.0 - f)
    np.add.at(out, (rows, i1), f)
    return out


def tile_axes(width: int, height: int, tiles: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """(rows (H, ny), columns (W, nx)) interpolation matrices for ``tiles = (nx, ny)``."""
    nx, ny = tiles
    return _axis(height, ny), _axis(width, nx)


def tile_index(width: int, height: int, tiles: tuple[int, int]) -> np.ndarray:
    """(H*W,) the tile of each pixel (row-major pixels, tile ``x + nx * y``)."""
    nx, ny = tiles
    p = np.arange(width * height)
    return (p % width) * nx // width + nx * ((p // width) * ny // height)


def _parts(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(first tile, second tile, weight of the second) per pixel of an axis matrix."""
    nz = m > 0
    i0 = np.argmax(nz, axis=1)
    i1 = m.shape[1] - 1 - np.argmax(nz[:, ::-1], axis=1)
    f = np.where(i1 > i0, m[np.arange(m.shape[0]), i1], 0.0)
    return i0, i1, f


def weight_maps(w: np.ndarray, axes: tuple[np.ndarray, np.ndarray],
                dtype=np.float64) -> np.ndarray:
    """Per-pixel weights (..., K, H*W) from tile weights ``w`` (..., K, ny, nx), as ``dtype``
    (computed in float64, rounded once on storing).

    Each pixel blends at most 2 x 2 tile centres, gathered directly (no matrix product: a
    BLAS call's threads stall on a loaded machine); along x, each run of columns between
    the same two tile centres is one broadcast product (the same arithmetic per pixel as a
    per-column gather, half the time: this ran once per composed frame)."""
    y0, y1, fy = _parts(axes[0])
    x0, x1, fx = _parts(axes[1])
    w = np.asarray(w, dtype=float)
    rows = w[..., y0, :] * (1.0 - fy)[:, None] + w[..., y1, :] * fy[:, None]  # (..., H, nx)
    width = x0.shape[0]
    maps = np.empty((*rows.shape[:-1], width), dtype=dtype)  # (..., H, W)
    gx = 1.0 - fx
    change = np.flatnonzero((np.diff(x0) != 0) | (np.diff(x1) != 0)) + 1
    for a, b in zip(np.concatenate([[0], change]), np.concatenate([change, [width]]),
                    strict=True):
        i0, i1 = int(x0[a]), int(x1[a])
        maps[..., a:b] = rows[..., i0:i0 + 1] * gx[a:b] + rows[..., i1:i1 + 1] * fx[a:b]
    return maps.reshape(*maps.shape[:-2], -1)


def composite(images: np.ndarray, maps: np.ndarray) -> np.ndarray:
    """sum_k maps[k, p] images[k, p, c]: ``images`` (K, H*W*3), ``maps`` (K, H*W) -> (H*W*3,)."""
    k = images.shape[0]
    imgs = images.reshape(k, maps.shape[1], -1)
    out = np.zeros(imgs.shape[1:], dtype=np.result_type(images, maps))
    for j in range(k):
        out += maps[j][:, None] * imgs[j]
    return out.reshape(-1)


def composite_rgb(planes: np.ndarray, maps: np.ndarray) -> np.ndarray:
    """Per channel: ``sum_k maps[c, k, p] planes[c, k, p]`` with ``planes`` (3, K, H*W) (the
    images' channels apart, contiguous) and ``maps`` (3, K, H*W) -> (H*W*3,) interleaved."""
    out = np.empty((planes.shape[2], 3), dtype=np.result_type(planes, maps))
    for c in range(3):
        acc = out[:, c]
        acc[:] = 0
        for j in range(planes.shape[1]):
            acc += maps[c, j] * planes[c, j]
    return out.reshape(-1)


def channel_planes(images: np.ndarray) -> np.ndarray:
    """(3, N, H*W): the images (N, H*W*3) split into contiguous channel planes."""
    n = images.shape[0]
    return np.ascontiguousarray(np.moveaxis(images.reshape(n, -1, 3), 2, 0))


def fit_tiles_rgb(images: np.ndarray, keys: list[int], width: int, height: int,
                  tiles: tuple[int, int], shrink: float = DEFAULT_SHRINK) -> np.ndarray:
    """(C, 3, K, ny, nx): :func:`fit_tiles` per channel (R, G, B apart, the same keys, the
    same pull): a coloured sky's red and blue light bounce differently, so each channel gets
    its own mix."""
    return TileFitRGB(images, keys, width, height, tiles, shrink).all()


def fit_tiles(images: np.ndarray, keys: list[int], width: int, height: int,
              tiles: tuple[int, int], shrink: float = DEFAULT_SHRINK) -> np.ndarray:
    """(C, K, ny, nx): each candidate's non-negative mix of the keys' images per tile
    (``images`` (C, H*W*3)); a key's own weights are 1 on itself everywhere.

    A tile's mix is pulled towards the whole image's (``shrink``: ridge weight relative to
    the tile's own RMS signal per key), so a dim tile, or one the mask leaves empty, takes
    the whole image's weights instead of whatever fits its few values."""
    return TileFit(images, keys, width, height, tiles, shrink).all()


@lru_cache(maxsize=8)
def _tile_values(width: int, height: int, tiles: tuple[int, int], per_pixel: int
                 ) -> tuple[np.ndarray, ...]:
    """Each tile's value indices into an image of ``per_pixel`` values a pixel (read-only)."""
    tid = np.repeat(tile_index(width, height, tiles), per_pixel)
    out = tuple(np.flatnonzero(tid == t) for t in range(tiles[0] * tiles[1]))
    for sel in out:
        sel.flags.writeable = False
    return out


class TileFit:
    """:func:`fit_tiles` one candidate at a time: the keys' per-tile systems are built once,
    each candidate's weights fitted when first asked for (the same values as
    :func:`fit_tiles`), so a search over key sets can stop at the first candidate a set
    fails."""

    def __init__(self, images: np.ndarray, keys: list[int], width: int, height: int,
                 tiles: tuple[int, int], shrink: float = DEFAULT_SHRINK):
        nx, ny = tiles
        self.images, self.keys, self.tiles = images, list(keys), (nx, ny)
        self._full = images[self.keys].T
        keyed = images[self.keys]
        k_n = len(self.keys)
        self._systems = []
        for sel in _tile_values(width, height, tiles, images.shape[1] // (width * height)):
            basis = keyed[:, sel].T  # (n, K)
            lam = shrink * float(np.sqrt(np.mean(basis ** 2) * max(1, basis.shape[0]))) \
                if basis.size else 0.0
            self._systems.append((sel, np.vstack([basis, lam * np.eye(k_n)]), lam))
        self._done: dict[int, np.ndarray] = {}

    def weights(self, c: int) -> np.ndarray:
        """(K, ny, nx): candidate ``c``'s mix of the keys per tile."""
        if c not in self._done:
            self._done[c] = self._fit(c)
        return self._done[c]

    def all(self) -> np.ndarray:
        """(C, K, ny, nx): every candidate's weights (:func:`fit_tiles`)."""
        return np.stack([self.weights(c) for c in range(self.images.shape[0])])

    def _fit(self, c: int) -> np.ndarray:
        from scipy.optimize import nnls

        nx, ny = self.tiles
        k_n = len(self.keys)
        if c in self.keys:
            whole = np.zeros(k_n)
            whole[self.keys.index(c)] = 1.0
        else:
            whole, _ = nnls(self._full, self.images[c])
        out = np.zeros((k_n, ny * nx))
        for t, (sel, a, lam) in enumerate(self._systems):
            if c in self.keys or lam == 0.0:
                out[:, t] = whole
            else:
                out[:, t], _ = nnls(a, np.concatenate([self.images[c, sel], lam * whole]))
        return out.reshape(k_n, ny, nx)


class TileFitRGB:
    """:class:`TileFit` per channel (:func:`fit_tiles_rgb`): ``weights(c)`` is (3, K, ny, nx)."""

    def __init__(self, images: np.ndarray, keys: list[int], width: int, height: int,
                 tiles: tuple[int, int], shrink: float = DEFAULT_SHRINK,
                 planes: np.ndarray | None = None):
        planes = channel_planes(images) if planes is None else planes
        self._fits = [TileFit(planes[ch], keys, width, height, tiles, shrink)
                      for ch in range(3)]

    def weights(self, c: int) -> np.ndarray:
        return np.stack([fit.weights(c) for fit in self._fits])

    def all(self) -> np.ndarray:
        """(C, 3, K, ny, nx): every candidate's weights (:func:`fit_tiles_rgb`)."""
        return np.stack([self.weights(c) for c in range(self._fits[0].images.shape[0])])


def greedy_tiles(images: np.ndarray, scale: np.ndarray, tolerance: float, width: int,
                 height: int, tiles: tuple[int, int], shrink: float = DEFAULT_SHRINK,
                 per_channel: bool = False, checks: tuple | None = None,
                 in_sample: float = 1.0, merge: bool = True
                 ) -> tuple[list[int], np.ndarray, np.ndarray]:
    """Keys added greedily (first and last candidate, then the worst) until every
    candidate's error ``||composite - image_c|| * scale_c`` (the smooth per-pixel weights of
    :func:`weight_maps`; over all three channels) is within ``tolerance``.  Returns keys,
    errors (C,) (and the checks' after them), weights (C, K, ny, nx), or (C, 3, K, ny, nx)
    with ``per_channel`` (one mix per channel, :func:`fit_tiles_rgb`; the keys shared).

    ``checks``: ``(images (Q, P*3), scale (Q,), along (Q, C), neighbours (Q, 2))``, frames
    between the candidates whose weights are the candidates' interpolated (``along``, as a
    composite's frame gets them): they are measured too, and a check over ``tolerance``
    (worse than every candidate) adds the worse of its two neighbouring candidates that is
    no key yet.

    ``in_sample``: the candidates' errors are held to ``in_sample * tolerance``: a candidate's
    weights are fitted to its own pilot image, so its error there is an in-sample residual,
    smaller than the error of the full-size frame (docs/results.md, "Measurements behind
    design choices"); the checks' weights are interpolated, as a frame's are, and keep
    ``tolerance``.

    ``merge``: the greedy's keys are then thinned (:class:`_KeySearch`): a key dropped, or
    two neighbouring keys replaced by one between their neighbours, while the set still
    passes what the greedy's passed.  Adding the worst one at a time can leave two keys
    where one placed between them does (the bundled interior, Berlin 03-20, 48 frames: 9
    keys, 8 after the merge, every candidate and check within the same bounds)."""
    search = _KeySearch(images, scale, tolerance * in_sample, tolerance, width, height,
                        tiles, shrink, per_channel, checks)
    keys, err, w = search.greedy()
    thinned = search.merge(keys, err) if merge else keys
    if thinned != keys:
        keys, w = thinned, search.fit(thinned).all()
        err = search.errors(keys, w)
    return keys, err, w


class _KeySearch:
    """The key choice of :func:`greedy_tiles`: its errors, the greedy and the merge."""

    def __init__(self, images, scale, cand_tol, tolerance, width, height, tiles, shrink,
                 per_channel, checks):
        self.images, self.scale, self.checks = images, scale, checks
        self.cand_tol, self.tolerance = cand_tol, tolerance
        self.size, self.tiles, self.shrink = (width, height), tiles, shrink
        self.per_channel = per_channel
        self.axes = tile_axes(width, height, tiles)
        self.planes = channel_planes(images) if per_channel else None
        self.n = images.shape[0]

    def fit(self, keys: list[int]) -> TileFit | TileFitRGB:
        width, height = self.size
        if self.per_channel:
            return TileFitRGB(self.images, keys, width, height, self.tiles, self.shrink,
                              planes=self.planes)
        return TileFit(self.images, keys, width, height, self.tiles, self.shrink)

    def error(self, keys: list[int], w: np.ndarray, target: np.ndarray, sc: float) -> float:
        """One frame's error with weights ``w`` ([3,] K, ny, nx) over ``keys``."""
        maps = weight_maps(w[None], self.axes)[0]
        if self.per_channel:
            got = composite_rgb(self.planes[:, keys], maps)
        else:
            got = composite(self.images[keys], maps)
        return float(np.linalg.norm(got - target)) * float(sc)

    def errors(self, keys: list[int], w: np.ndarray) -> np.ndarray:
        """Every candidate's error (and every check's after them) with weights ``w``."""
        err = [self.error(keys, w[c], self.images[c], self.scale[c]) for c in range(self.n)]
        if self.checks is not None:
            c_img, c_scale, along, _ = self.checks
            wq = np.einsum("qc,c...->q...", along, w)
            err += [self.error(keys, wq[q], c_img[q], c_scale[q]) for q in range(len(c_img))]
        return np.array(err)

    def measure(self, keys: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """The errors of ``keys`` (every candidate's, then every check's) and their weights."""
        w = self.fit(keys).all()
        return self.errors(keys, w), w

    def greedy(self) -> tuple[list[int], np.ndarray, np.ndarray]:
        """The greedy's keys (:func:`povsky.bake.keysearch.greedy_keys`), with the errors and
        weights of its last fit."""
        pick = worst_over(self.cand_tol, self.n) if self.checks is None else self.pick
        return greedy_keys(self.n, self.measure, pick)

    def pick(self, keys: list[int], all_err: np.ndarray) -> int | None:
        """With checks: the candidate to add, or None when the set passes (or no key left
        can help).  The worst check a key can still help (one of its neighbours no key yet)
        adds the worse of its free neighbours, unless a candidate is further over its own
        bound; else the worst candidate over its bound."""
        err = all_err[:self.n]
        worst = int(np.argmax(err))
        near = self.checks[3]
        c_err = all_err[self.n:]
        # the worst check a key can still help (one of its neighbours no key yet): a check
        # between two keys already is as good as the keys make it, and must not stop the
        # others being fixed
        open_ = [q for q in range(len(c_err)) if any(int(c) not in keys for c in near[q])]
        q = max(open_, key=lambda i: c_err[i]) if open_ else int(np.argmax(c_err))
        free = [int(c) for c in near[q] if int(c) not in keys]
        over_c, over_q = err[worst] / self.cand_tol, c_err[q] / self.tolerance
        if over_q > 1 and free and not (over_c > over_q and worst not in keys):
            return max(free, key=lambda c: err[c])
        if over_c > 1 and worst not in keys:
            return worst
        return None

    def bounded(self, keys: list[int]) -> list[tuple[int, int, float]]:
        """What a key set must keep within bounds, as ``(kind, index, bound)``: every candidate
        that is no key (kind 0, ``cand_tol``) and every check with a neighbour no key (kind 1,
        ``tolerance``; a check between two keys is as good as they make it)."""
        ks = set(keys)
        items = [(0, c, self.cand_tol) for c in range(self.n) if c not in ks]
        if self.checks is not None:
            items += [(1, q, self.tolerance) for q, pair in enumerate(self.checks[3])
                      if any(int(c) not in ks for c in pair)]
        return items

    def over(self, keys: list[int], limit: float = np.inf, near_to: tuple = ()) -> float:
        """How far ``keys`` are from passing: the worst error over its bound of
        :meth:`bounded`'s items; stops once past ``limit``, trying first the candidates and
        checks nearest ``near_to`` (where a changed set fails first)."""
        fitted = self.fit(keys)

        def distance(kind: int, i: int) -> float:
            at = float(i) if kind == 0 else float(self.checks[3][i].mean())
            return min((abs(at - k) for k in near_to), default=0.0)

        worst = 0.0
        for kind, i, bound in sorted(self.bounded(keys), key=lambda b: (distance(*b[:2]), b)):
            if kind == 0:
                e = self.error(keys, fitted.weights(i), self.images[i], self.scale[i])
            else:
                c_img, c_scale, along, _ = self.checks
                w = sum(along[i, c] * fitted.weights(int(c)) for c in np.flatnonzero(along[i]))
                e = self.error(keys, w, c_img[i], c_scale[i])
            worst = max(worst, e / bound)
            if worst > limit:
                break
        return worst

    def merge(self, keys: list[int], err: np.ndarray) -> list[int]:
        """Fewer keys that pass what ``keys`` pass (``err``: their errors, as
        :meth:`errors` gives them): repeatedly, the first of (a key dropped; two neighbouring
        keys replaced by one candidate between their neighbours) whose set is no further from
        passing than ``keys`` (or passes)."""
        limit = max([1.0] + [err[i if kind == 0 else self.n + i] / bound
                             for kind, i, bound in self.bounded(keys)])
        while True:
            trials = [([k for k in keys if k != d], (d,)) for d in keys[1:-1]]
            for i in range(1, len(keys) - 2):
                pair = (keys[i], keys[i + 1])
                rest = [k for k in keys if k not in pair]
                trials += [(sorted([*rest, c]), pair)  # (keeping one of the pair is a drop)
                           for c in range(keys[i - 1] + 1, keys[i + 2]) if c not in pair]
            for trial, changed in trials:
                if self.over(trial, limit, changed) <= limit:
                    keys = trial
                    break
            else:
                return keys

