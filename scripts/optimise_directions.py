"""Find the ``optimal`` basis direction sets (orders 1..6); write povsky/sky/data/directions.json.

Run once from the repository root (about three minutes on 2 cores)::

    PYTHONPATH=. .venv/bin/python scripts/optimise_directions.py
    PYTHONPATH=. .venv/bin/python scripts/optimise_directions.py --orders 2 --out /tmp/d.json

(``--out`` defaults to the package file, which is rewritten with only the orders given.)

The objective (documented choice)
---------------------------------
Order N needs K = (N+1)^2 directions; ``Y[(l, m), i] = Y_lm(s_i)`` is the square matrix of the
orthonormal real SH of degree <= N, ``alpha(s) = Y^-1 y(s)`` the steering weights and
``G(s) = sum_i |alpha_i(s)|`` the noise gain (how much independent per-image noise can grow).

1. **Maximum determinant** (``fekete`` sets).  Maximise ``log |det Y|`` (extremal, "Fekete"
   points): by Cramer's rule ``|alpha_i(s)| <= 1`` for all suns at a global maximum, so
   ``G <= K`` everywhere; these sets are well conditioned and sky-independent.  L-BFGS-B from
   ``--starts`` random starts with an exact (column-wise central-difference) gradient.  The
   determinant is invariant under rotating the set, so the rotation is chosen to minimise
   ``G`` above the horizon (the hemisphere maximum depends only on the hemisphere's pole;
   4000 candidate poles, the best five re-checked exactly).

2. **Noise gain where suns are** (``optimal`` sets).  Max-det sets spread ``G`` evenly over the
   sphere (N = 2: 3.24 above the horizon *and* below), while the suns that are composed are
   above the horizon (the paper's own set has 2.52 above, 5.83 below).  So the shipped sets
   minimise ``max_{s_z >= 0} G(s) + 0.5 max_{all s} G(s)``: the weight 0.5 keeps twilight and
   below-horizon suns (still composed, with small zenith luminance) under control and the
   condition number modest; weight 0 (hemisphere only) gives N = 2: 2.34 above but 10.4 over
   the sphere with condition number 4.7.  The max is replaced by a power mean of ``G`` (with
   ``|a| ~ sqrt(a^2 + 1e-6)``) on a fixed grid (3000 + 240 horizon points above, 4000 on the
   sphere) with continuation p = 8, 32, 128, solved by L-BFGS-B with an analytic gradient
   (``d alpha = -Y^-1 dY alpha``), started from the max-det set and from random sets; the best
   by the exact figures (:func:`povsky.sky.diagnostics.max_noise_gain`) is kept and spun about
   the zenith (the objective is invariant to that) so that its highest direction points north.
   For N = 1, 4, 5, 6 the result beats the max-det set on both noise gains.

Metrics stored per set: ``log_det``, ``condition_number``, ``noise_gain_above_horizon``,
``noise_gain_sphere``, ``min_separation_deg``, ``n_below_horizon``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from povsky.sky.diagnostics import log_abs_det, max_noise_gain
from povsky.sky.directions import PAPER_DIRECTIONS, fibonacci_sphere
from povsky.sky.sh import real_sh
from povsky.sky.steering import make_steering

_H = 1e-6
SPHERE_WEIGHT = 0.5


def _unit(p: np.ndarray) -> np.ndarray:
    p = p.reshape(-1, 3)
    return p / np.linalg.norm(p, axis=1, keepdims=True)


def _d_y(N: int, p: np.ndarray, k: int) -> np.ndarray:
    """d Y / d p[:, k] column by column (each direction only moves its own column)."""
    dp = np.zeros(3)
    dp[k] = _H
    return (real_sh(N, p + dp).T - real_sh(N, p - dp).T) / (2 * _H)


def neg_logdet_and_grad(flat: np.ndarray, N: int) -> tuple[float, np.ndarray]:
    p = flat.reshape(-1, 3)
    Y = real_sh(N, p).T
    sign, logdet = np.linalg.slogdet(Y)
    if sign == 0 or not np.isfinite(logdet):
        return 1e6, np.zeros_like(flat)
    Yinv_T = np.linalg.inv(Y).T  # d logdet / dY
    grad = np.stack([np.sum(Yinv_T * _d_y(N, p, k), axis=0) for k in range(3)], axis=1)
    return -float(logdet), -grad.reshape(-1)


def max_det_set(N: int, starts: int, rng: np.random.Generator) -> np.ndarray:
    K = (N + 1) ** 2
    best, best_val = None, np.inf
    for _ in range(starts):
        p0 = _unit(rng.normal(size=(K, 3)))
        res = minimize(
            neg_logdet_and_grad, p0.ravel(), args=(N,), jac=True, method="L-BFGS-B",
            options={"maxiter": 5000, "ftol": 1e-15, "gtol": 1e-10},
        )
        p = _unit(res.x)
        val = neg_logdet_and_grad(p.ravel(), N)[0]
        if val < best_val:
            best, best_val = p, val
    return best


def _rotation_to_zenith(c: np.ndarray) -> Rotation:
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(c, z)
    sin, cos = np.linalg.norm(axis), float(np.dot(c, z))
    if sin < 1e-12:
        return Rotation.identity() if cos > 0 else Rotation.from_rotvec([np.pi, 0.0, 0.0])
    return Rotation.from_rotvec(axis / sin * np.arctan2(sin, cos))


def best_rotation(dirs: np.ndarray, N: int) -> np.ndarray:
    """Rotate a set so that its noise gain above the horizon is smallest."""
    legendre = np.ones(N + 1)
    st = make_steering(legendre, dirs)
    grid = fibonacci_sphere(40000)
    gains = st.noise_gain(grid)
    poles = fibonacci_sphere(4000)
    hemi_max = np.empty(len(poles))
    for i in range(0, len(poles), 200):
        inside = poles[i : i + 200] @ grid.T >= 0
        hemi_max[i : i + 200] = np.max(np.where(inside, gains[None, :], -np.inf), axis=1)
    best, best_val = dirs, np.inf
    for k in np.argsort(hemi_max)[:5]:
        cand = _rotation_to_zenith(poles[k]).apply(dirs)
        val = max_noise_gain(make_steering(legendre, cand), upper=True)[0]
        if val < best_val:
            best, best_val = cand, val
    return best


def spin_north(dirs: np.ndarray) -> np.ndarray:
    """Spin about the zenith so the highest non-zenith direction points north; sort."""
    order = np.argsort(-dirs[:, 2])
    top = next((dirs[i] for i in order if np.hypot(dirs[i, 0], dirs[i, 1]) > 1e-6), dirs[0])
    az = np.arctan2(top[1], top[0])
    out = Rotation.from_rotvec([0.0, 0.0, np.pi / 2 - az]).apply(dirs)
    compass = np.arctan2(out[:, 0], out[:, 1]) % (2 * np.pi)
    return out[np.lexsort((compass, -np.round(out[:, 2], 9)))]


def _grids() -> tuple[np.ndarray, np.ndarray]:
    ring = np.linspace(0, 2 * np.pi, 240, endpoint=False)
    upper = np.vstack(
        [fibonacci_sphere(3000, upper=True), np.stack([np.cos(ring), np.sin(ring), 0 * ring], -1)]
    )
    return upper, fibonacci_sphere(4000)


def gain_objective(N: int, p_mean: float, eps: float = 1e-3):
    """Power-mean surrogate of ``max_up G + SPHERE_WEIGHT max_all G`` and its gradient."""
    grids = [(real_sh(N, g), w) for g, w in zip(_grids(), (1.0, SPHERE_WEIGHT), strict=True)]

    def f(flat: np.ndarray) -> tuple[float, np.ndarray]:
        p = flat.reshape(-1, 3)
        Y = real_sh(N, p).T
        try:
            Yinv = np.linalg.inv(Y)
        except np.linalg.LinAlgError:
            return 1e6, np.zeros_like(flat)
        total, Hm = 0.0, np.zeros_like(Y)
        for Yg, wt in grids:
            al = Yg @ Yinv.T  # (S, K)
            sq = np.sqrt(al * al + eps * eps)
            gain = sq.sum(axis=1)
            m = gain.max()
            r = (gain / m) ** p_mean
            S = r.mean()
            total += wt * m * S ** (1 / p_mean)
            dgain = S ** (1 / p_mean - 1) * (gain / m) ** (p_mean - 1) / gain.size
            dal = dgain[:, None] * al / sq  # d F / d alpha
            Hm += wt * (Yinv.T @ (dal.T @ al))  # d F / d Y = -Y^-T (dF/dalpha)^T alpha
        grad = np.stack([-np.sum(Hm * _d_y(N, p, k), axis=0) for k in range(3)], axis=1)
        return float(total), grad.reshape(-1)

    return f


def exact_objective(dirs: np.ndarray, N: int) -> tuple[float, float, float]:
    st = make_steering(np.ones(N + 1), dirs)
    up = max_noise_gain(st, upper=True)[0]
    sphere = max_noise_gain(st, upper=False)[0]
    return up + SPHERE_WEIGHT * sphere, up, sphere


def min_gain_set(N: int, starts: list[np.ndarray]) -> np.ndarray:
    best, best_val = None, np.inf
    for p0 in starts:
        x = _unit(p0).ravel()
        for p_mean in (8.0, 32.0, 128.0):
            res = minimize(
                gain_objective(N, p_mean), x, jac=True, method="L-BFGS-B",
                options={"maxiter": 1500},
            )
            x = _unit(res.x).ravel()
        cand = _unit(x)
        val = exact_objective(cand, N)[0]
        if val < best_val:
            best, best_val = cand, val
    return best


def metrics(dirs: np.ndarray, N: int) -> dict:
    st = make_steering(np.ones(N + 1), dirs)
    cos = np.clip(dirs @ dirs.T, -1, 1)
    np.fill_diagonal(cos, -1)
    return {
        "log_det": log_abs_det(st),
        "condition_number": st.condition_number,
        "noise_gain_above_horizon": max_noise_gain(st, upper=True, n_grid=40000)[0],
        "noise_gain_sphere": max_noise_gain(st, upper=False, n_grid=40000)[0],
        "min_separation_deg": float(np.degrees(np.arccos(cos.max()))),
        "n_below_horizon": int(np.sum(dirs[:, 2] < 0)),
    }


def _fmt(m: dict) -> str:
    return " ".join(f"{k}={v:.4g}" for k, v in m.items())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--orders", default="1-6", help="e.g. 1-6 or 2")
    ap.add_argument("--starts", type=int, default=8, help="random starts for the max-det stage")
    ap.add_argument("--gain-starts", type=int, default=2, help="extra random starts, stage 2")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(Path(__file__).parents[1]
                                         / "povsky/sky/data/directions.json"))
    args = ap.parse_args()
    lo, _, hi = args.orders.partition("-")
    orders = range(int(lo), int(hi or lo) + 1)
    rng = np.random.default_rng(args.seed)
    paper = _unit(np.array(PAPER_DIRECTIONS))
    data = {
        "format": 1,
        "description": (
            "Basis sun directions (math frame x=east, y=north, z=up), unit vectors. "
            "fekete: maximum |det| of the real-SH matrix (degree <= N), rotated for the "
            "smallest noise gain above the horizon. optimal: minimum of max noise gain above "
            "the horizon + 0.5 x max noise gain over the sphere. "
            "Written by scripts/optimise_directions.py."
        ),
        "generator": {
            "starts": args.starts, "gain_starts": args.gain_starts, "seed": args.seed,
            "sphere_weight": SPHERE_WEIGHT,
        },
        "reference": {"paper": {"2": metrics(paper, 2)}},
        "fekete": {},
        "optimal": {},
    }
    print("paper N=2 " + _fmt(data["reference"]["paper"]["2"]), flush=True)
    for N in orders:
        t0 = time.time()
        fek = spin_north(best_rotation(max_det_set(N, args.starts, rng), N))
        m_fek = metrics(fek, N)
        data["fekete"][str(N)] = {"directions": fek.tolist(), **m_fek}
        print(f"fekete  N={N} K={len(fek)} " + _fmt(m_fek), flush=True)
        K = (N + 1) ** 2
        starts = [fek] + [rng.normal(size=(K, 3)) for _ in range(args.gain_starts)]
        if N == 2:
            starts.append(paper)
        opt = spin_north(min_gain_set(N, starts))
        m_opt = metrics(opt, N)
        m_opt["seconds"] = round(time.time() - t0, 1)
        data["optimal"][str(N)] = {"directions": opt.tolist(), **m_opt}
        print(f"optimal N={N} K={len(opt)} " + _fmt(m_opt), flush=True)
    Path(args.out).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
