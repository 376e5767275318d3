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

import numpy as np

#: Ridge weight pulling a tile's mix towards the whole image's (see :func:`fit_tiles`).
DEFAULT_SHRINK = 0.3

__all__ = ["composite", "composite_rgb", "end_keys", "fit_tiles", "fit_tiles_rgb",
           "greedy_tiles", "tile_axes", "weight_maps"]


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
    planes = channel_planes(images)
    return np.stack([fit_tiles(planes[c], keys, width, height, tiles, shrink)
                     for c in range(3)], axis=1)


def fit_tiles(images: np.ndarray, keys: list[int], width: int, height: int,
              tiles: tuple[int, int], shrink: float = DEFAULT_SHRINK) -> np.ndarray:
    """(C, K, ny, nx): each candidate's non-negative mix of the keys' images per tile
    (``images`` (C, H*W*3)); a key's own weights are 1 on itself everywhere.

    A tile's mix is pulled towards the whole image's (``shrink``: ridge weight relative to
    the tile's own RMS signal per key), so a dim tile, or one the mask leaves empty, takes
    the whole image's weights instead of whatever fits its few values."""
    from scipy.optimize import nnls

    nx, ny = tiles
    c_n, k_n = images.shape[0], len(keys)
    tid = np.repeat(tile_index(width, height, tiles), images.shape[1] // (width * height))
    out = np.zeros((c_n, k_n, ny * nx))
    whole = np.zeros((c_n, k_n))
    full = images[keys].T
    for c in range(c_n):
        if c in keys:
            whole[c, keys.index(c)] = 1.0
        else:
            whole[c], _ = nnls(full, images[c])
    keyed = images[keys]
    for t in range(nx * ny):
        sel = np.flatnonzero(tid == t)
        basis = keyed[:, sel].T  # (n, K)
        lam = shrink * float(np.sqrt(np.mean(basis ** 2) * max(1, basis.shape[0]))) \
            if basis.size else 0.0
        a = np.vstack([basis, lam * np.eye(k_n)])  # the same for every candidate
        values = images[:, sel]
        for c in range(c_n):
            if c in keys or lam == 0.0:
                out[c, :, t] = whole[c]
                continue
            out[c, :, t], _ = nnls(a, np.concatenate([values[c], lam * whole[c]]))
    return out.reshape(c_n, k_n, ny, nx)


def end_keys(n: int) -> list[int]:
    """The candidates :func:`greedy_tiles` keeps whatever it finds: the first and the last."""
    return sorted({0, n - 1})


def greedy_tiles(images: np.ndarray, scale: np.ndarray, tolerance: float, width: int,
                 height: int, tiles: tuple[int, int], shrink: float = DEFAULT_SHRINK,
                 per_channel: bool = False, checks: tuple | None = None,
                 in_sample: float = 1.0) -> tuple[list[int], np.ndarray, np.ndarray]:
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
    smaller than the error of the full-size frame (measured 1.5-2.2 times it on the bundled
    interior); the checks' weights are interpolated, as a frame's are, and keep
    ``tolerance``."""
    n = images.shape[0]
    cand_tol = tolerance * in_sample
    axes = tile_axes(width, height, tiles)
    keys = end_keys(n)
    planes = channel_planes(images) if per_channel else None

    def errors(w: np.ndarray, targets: np.ndarray, sc: np.ndarray) -> np.ndarray:
        maps = weight_maps(w, axes)  # (R, [3,] K, P)
        if per_channel:
            got = [composite_rgb(planes[:, keys], m) for m in maps]
        else:
            got = [composite(images[keys], m) for m in maps]
        return np.array([np.linalg.norm(g - t) for g, t in zip(got, targets, strict=True)]
                        ) * sc

    while True:
        if per_channel:
            w = fit_tiles_rgb(images, keys, width, height, tiles, shrink)
        else:
            w = fit_tiles(images, keys, width, height, tiles, shrink)
        err = errors(w, images, scale)
        worst = int(np.argmax(err))
        if checks is None:
            if err[worst] <= cand_tol or worst in keys:
                return keys, err, w
            keys = sorted(set(keys) | {worst})
            continue
        c_img, c_scale, along, near = checks
        c_err = errors(np.einsum("qc,c...->q...", along, w), c_img, c_scale)
        # the worst check a key can still help (one of its neighbours no key yet): a check
        # between two keys already is as good as the keys make it, and must not stop the
        # others being fixed
        open_ = [q for q in range(len(c_err)) if any(int(c) not in keys for c in near[q])]
        q = max(open_, key=lambda i: c_err[i]) if open_ else int(np.argmax(c_err))
        free = [int(c) for c in near[q] if int(c) not in keys]
        over_c, over_q = err[worst] / cand_tol, c_err[q] / tolerance
        if over_q > 1 and free and not (over_c > over_q and worst not in keys):
            add = max(free, key=lambda c: err[c])
        elif over_c > 1 and worst not in keys:
            add = worst
        else:
            return keys, np.concatenate([err, c_err]), w
        keys = sorted(set(keys) | {add})
