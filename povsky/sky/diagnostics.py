"""Figures of merit of a steerable sky basis (``povsky basis``).

* ``condition_number``: of the active SH matrix ``Y[(l, m), i] = Y_lm(s_i)`` (section 3).
* noise gain: ``max_s sum_i |alpha_i(s)|``, the factor by which independent per-image noise
  (renderer noise, half-float rounding) can grow in the composed image (eq. (12)); over suns
  above the horizon (the ones that are composed) and over the whole sphere.  Found by a dense
  near-uniform grid and local Nelder-Mead refinement of the best grid points.
* ``max_residual``: ``max |sum_i alpha_i(s) P(u . s_i) - P(u . s)|`` over random pairs (s, u):
  steering is exact, so this is rounding error only.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from povsky.sky.directions import fibonacci_sphere, get_directions
from povsky.sky.fit import fit_indicatrix, fit_rms
from povsky.sky.models import parse_sky_model
from povsky.sky.sh import unit_vectors
from povsky.sky.steering import Steering, make_steering, overcast_fit

__all__ = ["max_noise_gain", "max_residual", "log_abs_det", "basis_report", "format_basis_report"]


def _from_angles(az: np.ndarray, el: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1)


def max_noise_gain(
    steering: Steering, upper: bool = True, n_grid: int = 20000, n_refine: int = 8
) -> tuple[float, np.ndarray]:
    """``max sum_i |alpha_i(s)|`` over suns above the horizon (``upper``) or the sphere.

    Returns the maximum and the sun where it occurs.  A Fibonacci grid of ``n_grid`` points
    (plus 720 points on the horizon when ``upper``) is refined by Nelder-Mead in
    (azimuth, elevation) from the ``n_refine`` best grid points; with ``upper`` the elevation is
    clipped to [0, 90] deg so that maxima on the horizon are found.
    """
    grid = fibonacci_sphere(n_grid, upper=upper)
    if upper:
        ring = np.linspace(0.0, 2 * np.pi, 720, endpoint=False)
        grid = np.vstack([grid, _from_angles(ring, np.zeros_like(ring))])
    gains = steering.noise_gain(grid)
    lo = 0.0 if upper else -np.pi / 2
    step = 2.0 * np.sqrt(4 * np.pi / n_grid)

    def neg_gain(p: np.ndarray) -> float:
        el = np.clip(p[1], lo, np.pi / 2)
        return -float(steering.noise_gain(_from_angles(p[0], el)))

    best = float(gains.max())
    best_s = grid[int(np.argmax(gains))]
    for k in np.argsort(gains)[::-1][:n_refine]:
        s = grid[k]
        p0 = np.array([np.arctan2(s[1], s[0]), np.arcsin(np.clip(s[2], -1.0, 1.0))])
        simplex = np.array([p0, p0 + [step, 0.0], p0 + [0.0, step]])
        res = minimize(
            neg_gain, p0, method="Nelder-Mead",
            options={"xatol": 1e-10, "fatol": 1e-13, "maxiter": 600, "initial_simplex": simplex},
        )
        if -res.fun > best:
            best = -float(res.fun)
            best_s = _from_angles(res.x[0], np.clip(res.x[1], lo, np.pi / 2))
    return best, best_s


def max_residual(steering: Steering, n: int = 10000, seed: int = 0) -> float:
    """Largest steering residual over ``n`` random (sun, u) pairs, uniform on the sphere."""
    rng = np.random.default_rng(seed)
    s = unit_vectors(rng.normal(size=(n, 3)))
    u = unit_vectors(rng.normal(size=(n, 3)))
    return float(np.max(steering.residual(s, u)))


def log_abs_det(steering: Steering) -> float | None:
    """``log |det Y|`` of the active SH matrix when it is square (else None)."""
    sv = steering.singular_values
    if steering.n_active != steering.n_directions:
        return None
    return float(np.sum(np.log(sv)))


def basis_report(
    order: int,
    directions="paper",
    fit: str = "angle",
    sky: str = "cie:12",
    n_random: int = 10000,
    seed: int = 0,
) -> dict:
    """Figures for a basis: JSON-ready dict.

    Keys: ``order``, ``directions`` (list of [x, y, z]), ``polynomial`` (monomial
    coefficients, lowest power first), ``polynomial_min``, ``condition_number``,
    ``noise_gain_above_horizon``, ``noise_gain_sphere``, ``max_residual``; extras:
    ``sky``, ``fit``, ``direction_set``, ``n_images``, ``legendre``, ``constrained``,
    ``polynomial_max``, ``fit_rms``, ``bands``, ``rank``, ``singular_values``, ``log_abs_det``,
    ``noise_gain_above_horizon_sun``, ``noise_gain_sphere_sun``, ``overcast_relative_rms``.

    ``directions`` is a set name (``"paper"``, ``"optimal"``) or an array (K, 3).
    """
    sky_model = parse_sky_model(sky)
    poly = fit_indicatrix(sky_model, order, weighting=fit)
    if isinstance(directions, str):
        name = directions
        dirs = get_directions(directions, order)
    else:
        name = "custom"
        dirs = unit_vectors(directions, "directions")
    st = make_steering(poly, dirs)
    ng_up, s_up = max_noise_gain(st, upper=True)
    ng_all, s_all = max_noise_gain(st, upper=False)
    ov = overcast_fit(st, sky_model)
    return {
        "order": int(poly.order),
        "directions": st.directions.tolist(),
        "polynomial": poly.monomial.tolist(),
        "polynomial_min": poly.minimum(),
        "condition_number": st.condition_number,
        "noise_gain_above_horizon": ng_up,
        "noise_gain_sphere": ng_all,
        "max_residual": max_residual(st, n_random, seed),
        "sky": sky,
        "fit": fit,
        "direction_set": name,
        "n_images": int(st.n_directions),
        "legendre": poly.legendre.tolist(),
        "constrained": bool(poly.constrained),
        "polynomial_max": poly.maximum(),
        "fit_rms": fit_rms(poly, sky_model, fit),
        "bands": list(st.bands),
        "rank": int(st.rank),
        "singular_values": st.singular_values.tolist(),
        "log_abs_det": log_abs_det(st),
        "noise_gain_above_horizon_sun": np.asarray(s_up).tolist(),
        "noise_gain_sphere_sun": np.asarray(s_all).tolist(),
        "overcast_relative_rms": ov.relative_rms,
    }


def _poly_text(coeffs) -> str:
    terms = []
    for k, c in enumerate(coeffs):
        mono = "" if k == 0 else ("t" if k == 1 else f"t^{k}")
        sign = "-" if c < 0 else "+"
        terms.append((sign, f"{abs(c):.4f}{' ' + mono if mono else ''}"))
    text = ("-" if terms[0][0] == "-" else "") + terms[0][1]
    for sign, body in terms[1:]:
        text += f" {sign} {body}"
    return text


def format_basis_report(report: dict) -> str:
    """Human-readable text of a :func:`basis_report` dict."""
    lines = [
        f"sky {report.get('sky', '?')}, order {report['order']}, fit "
        f"{report.get('fit', '?')}, directions {report.get('direction_set', '?')} "
        f"({len(report['directions'])} images)",
        f"  P(t) = {_poly_text(report['polynomial'])}",
        f"  P min on [-1, 1]          {report['polynomial_min']:.4f}"
        + ("  (non-negativity constraint active)" if report.get("constrained") else ""),
    ]
    if "fit_rms" in report:
        lines.append(f"  fit RMS misfit ({report.get('fit', '?')})  {report['fit_rms']:.4f}")
    lines += [
        f"  condition number          {report['condition_number']:.4f}",
        f"  noise gain above horizon  {report['noise_gain_above_horizon']:.4f}",
        f"  noise gain whole sphere   {report['noise_gain_sphere']:.4f}",
        f"  max steering residual     {report['max_residual']:.2e}",
    ]
    if "overcast_relative_rms" in report:
        lines.append(
            f"  overcast-in-basis (v0) relative RMS  {report['overcast_relative_rms']:.4f}"
        )
    lines.append("  directions (x = east, y = north, z = up):")
    for i, d in enumerate(report["directions"]):
        lines.append(f"    {i + 1:3d}  ({d[0]: .4f}, {d[1]: .4f}, {d[2]: .4f})")
    return "\n".join(lines)
