"""Numerical stability of a steerable sky basis (``povsky report --stability``), pure numpy.

What can go wrong when a frame is composed as ``sum_i w_i B_i`` (paper eqs. (4), (12), (13))
and how large it gets:

* **Conditioning of the steering** (section 3).  ``alpha(s) = Y^+ y(s)`` with ``Y`` the SH
  matrix of the basis directions.  Its condition number and the noise gain
  ``G = max_s sum_i |alpha_i(s)|`` (suns above the horizon and over the sphere) bound how much
  independent per-image noise (render noise, half-float rounding, 5e-4 relative,
  ``docs/pov-facts.md``) grows in a composite.  :func:`stability_table` lists them per direction
  set and order, with the numbers of :func:`povsky.sky.diagnostics.basis_report` (reused, not
  recomputed) and the largest single weight ``max_s max_i |alpha_i(s)|``.
* **Suns anywhere** (:func:`sun_sweep`): every elevation (zenith, horizon, below it), every
  azimuth step and cloudiness ``b``; weights must be finite and
  ``sum_i |alpha_i| <= G``; the image weights of :func:`povsky.sky.weights.image_weights` carry
  the sky scales ``clear = b Lz_clear L1(s)`` and ``overcast = (1 - b) Lz_overcast``, so their
  sky columns obey ``sum_i |w_i| <= clear * G + overcast * sum_i |beta_i|``.
* **Negative composites** (:func:`composite_negativity`): the exact composite is a render of a
  non-negative sky, so negative pixels are noise that the signed weights failed to cancel.
* **Stiff cases by nature**:

  - a poor direction set (:func:`poor_directions`, :func:`poor_set_case`): (N + 1)^2 points
    crowded into a cap of the sky.  Polynomials cannot vanish on an open set, so ``Y`` keeps
    full rank in exact arithmetic, but it is nearly singular: for N = 5 and a Fibonacci cap
    above 30 deg the condition number is ~9e5 and the noise gain ~2e4 above the horizon,
    ~1e6 over the sphere.  Rank detection (``rcond = 1e-10`` in
    :func:`povsky.sky.steering.make_steering`) then still returns **finite** weights (residual
    ~2e-9): only condition numbers beyond ~1e10 (here: a cap above 75 deg) raise a
    :class:`~povsky.errors.RankDeficientError`.  Finite is not usable: half-float noise times
    2e4 is 10x the signal.  The table therefore flags a set as *stiff* when its condition
    number exceeds :data:`STIFF_CONDITION` or its noise gain above the horizon exceeds
    :data:`STIFF_NOISE_GAIN`;
  - a sun exactly at a basis direction: benign, not stiff.  For a square system
    (K = (N + 1)^2 directions, all bands active) ``alpha(s_j) = e_j``, the composite is one
    basis image and nothing cancels; :func:`sun_sweep` checks the deviation (~1e-15);
  - a scene that barely sees the sky (:func:`nearly_invisible_sky_case`,
    :func:`sky_visibility`): float32 arithmetic is relative, so scaling every basis image by
    1e-6 leaves the composite's relative error unchanged.  Such a scene is detected by its
    level, not by numerical breakdown.  The one real limit is the half-float EXR file: below
    ``2^-14`` (6.1e-5) half floats are subnormal and lose relative precision.

All results are JSON-ready (plain floats, ints, bools, lists, None; no NaN).  Frame: math
frame (x = east, y = north, z = up).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

import numpy as np

from povsky.errors import PovskyError, RankDeficientError
from povsky.sky.diagnostics import basis_report, max_noise_gain
from povsky.sky.directions import available, fibonacci_sphere, get_directions
from povsky.sky.fit import fit_indicatrix
from povsky.sky.models import gradation, parse_sky_model
from povsky.sky.sh import unit_vectors
from povsky.sky.steering import Steering, make_steering
from povsky.sky.visibility import VISIBILITY_WARN, basis_light_level, sky_visibility
from povsky.sky.weights import BasisSpec, basis_spec, image_weights, sky_scales

__all__ = [
    "STIFF_CONDITION",
    "STIFF_NOISE_GAIN",
    "HALF_EPS",
    "HALF_MIN_NORMAL",
    "NOISE_FLOOR",
    "VISIBILITY_WARN",
    "SWEEP_ELEVATIONS",
    "max_abs_weight",
    "min_weight",
    "stability_row",
    "stability_table",
    "poor_directions",
    "poor_set_case",
    "sun_sweep",
    "composite_negativity",
    "basis_light_level",
    "sky_visibility",
    "nearly_invisible_sky_case",
    "stability_report",
]

#: A basis is *stiff* above this condition number of its SH matrix (the stored sets: <= 2.5).
STIFF_CONDITION = 100.0
#: ... or above this noise gain over suns above the horizon (stored sets: <= 6.9): half-float
#: noise (5e-4) times 20 is 1 % of the signal, the paper's "negligible" RMS error (0.008).
STIFF_NOISE_GAIN = 20.0
#: Half-float unit roundoff ``2^-11`` (4.9e-4): the relative precision of an EXR basis image.
HALF_EPS = 2.0**-11
#: Smallest normal half float ``2^-14`` (6.1e-5); below it precision is absolute (6e-8).
HALF_MIN_NORMAL = 2.0**-14
#: Default relative floor for negative composite pixels (half-float precision, docs/pov-facts.md).
NOISE_FLOOR = 5e-4
#: The sun elevations (deg) that :func:`sun_sweep` visits by default.
SWEEP_ELEVATIONS = (90.0, 45.0, 10.0, 2.0, 0.5, 0.0, -5.0)

#: Relative slack for "within the bound": the bound (noise gain) is itself a numerical maximum
#: (grid + local search, converged to ~1e-9), and the sweeps visit its maximisers (the zenith,
#: the horizon).
_REL_TOL = 1e-6


def _from_angles(az: np.ndarray, el: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(el) * np.cos(az), np.sin(az) * np.cos(el), np.sin(el)], axis=-1)


# --------------------------------------------------------------------------------------------
# largest single weight
# --------------------------------------------------------------------------------------------


def _refined_max(
    steering: Steering,
    score: Callable[[np.ndarray], np.ndarray],
    upper: bool,
    n_grid: int,
    n_refine: int,
) -> tuple[float, np.ndarray]:
    """Maximise ``score(alpha(s))`` over suns: Fibonacci grid (+ horizon ring when ``upper``),
    then a compass search in (azimuth, elevation) from the ``n_refine`` best grid points."""
    grid = fibonacci_sphere(n_grid, upper=upper)
    if upper:
        ring = np.linspace(0.0, 2 * np.pi, 720, endpoint=False)
        grid = np.vstack([grid, _from_angles(ring, np.zeros_like(ring))])
    vals = score(steering.weights(grid))
    lo = 0.0 if upper else -np.pi / 2
    top = np.argsort(vals)[::-1][:n_refine]
    p = np.stack([np.arctan2(grid[top, 1], grid[top, 0]),
                  np.arcsin(np.clip(grid[top, 2], -1.0, 1.0))], axis=-1)
    cur = vals[top].copy()
    h = np.full(top.size, 2.0 * np.sqrt(4 * np.pi / n_grid))
    moves = np.array([(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)],
                     dtype=float)
    for _ in range(400):
        active = h > 1e-10
        if not np.any(active):
            break
        cand = p[:, None, :] + h[:, None, None] * moves[None, :, :]
        cand[..., 1] = np.clip(cand[..., 1], lo, np.pi / 2)
        cv = score(steering.weights(_from_angles(cand[..., 0], cand[..., 1])))
        k = np.argmax(cv, axis=1)
        best = cv[np.arange(top.size), k]
        better = active & (best > cur)
        p[better] = cand[better, k[better]]
        cur[better] = best[better]
        h[active & ~better] *= 0.5
    j = int(np.argmax(cur))  # cur starts at the grid values, so it is >= the grid maximum
    return float(cur[j]), _from_angles(p[j, 0], p[j, 1])


def max_abs_weight(
    steering: Steering, upper: bool = True, n_grid: int = 20000, n_refine: int = 8
) -> tuple[float, np.ndarray]:
    """``max_s max_i |alpha_i(s)|`` over suns above the horizon (``upper``) or the sphere.

    The largest single steering weight (always <= the noise gain ``max_s sum_i |alpha_i|``).
    Same search as :func:`povsky.sky.diagnostics.max_noise_gain` (grid + local refinement, the
    elevation clipped to [0, 90] deg with ``upper``).  Returns the maximum and the sun.
    """
    return _refined_max(steering, lambda a: np.max(np.abs(a), axis=-1), upper, n_grid, n_refine)


def min_weight(
    steering: Steering, upper: bool = True, n_grid: int = 20000, n_refine: int = 8
) -> tuple[float, np.ndarray]:
    """``min_s min_i alpha_i(s)``: the most negative steering weight, and the sun."""
    val, s = _refined_max(steering, lambda a: -np.min(a, axis=-1), upper, n_grid, n_refine)
    return -val, s


# --------------------------------------------------------------------------------------------
# the table
# --------------------------------------------------------------------------------------------

_NUMERIC_KEYS = ("condition_number", "noise_gain_above_horizon", "noise_gain_sphere",
                 "polynomial_min", "max_weight", "max_weight_above_horizon",
                 "max_weight_sphere", "min_weight_above_horizon", "max_residual")


def _stiff_reasons(cond: float, gain_up: float) -> list[str]:
    out = []
    if cond > STIFF_CONDITION:
        out.append(f"condition number {cond:.3g} > {STIFF_CONDITION:g}")
    if gain_up > STIFF_NOISE_GAIN:
        out.append(f"noise gain above the horizon {gain_up:.3g} > {STIFF_NOISE_GAIN:g}: "
                   f"half-float noise (5e-4) grows to {gain_up * NOISE_FLOOR:.2g} of the signal")
    return out


def stability_row(
    order: int,
    directions: str | np.ndarray,
    fit: str = "angle",
    sky: str = "cie:12",
    label: str | None = None,
    n_random: int = 10000,
) -> dict:
    """One row of :func:`stability_table` for a direction set name or an array (K, 3).

    The condition number, noise gains, polynomial minimum and residual are those of
    :func:`povsky.sky.diagnostics.basis_report` (same call); the weight extremes are searched on the
    same steering.  A direction array that cannot steer the polynomial gives a row with
    ``error`` (the RankDeficientError message), the figures None and ``stiff`` True.
    """
    name = label if label is not None else (directions if isinstance(directions, str)
                                            else "custom")
    dirs = (get_directions(directions, order) if isinstance(directions, str)
            else unit_vectors(directions, "directions"))
    row: dict = {"directions": name, "order": int(order), "n_images": int(dirs.shape[0]),
                 "sky": sky, "fit": fit}
    try:
        # the set's name when given, so that the figures are basis_report's to the last bit
        rep = basis_report(order, directions, fit, sky, n_random=n_random)
    except RankDeficientError as exc:
        row.update({k: None for k in _NUMERIC_KEYS})
        row.update({"rank": None, "constrained": None, "stiff": True,
                    "stiff_reasons": [f"rank deficient: {exc}"], "error": str(exc)})
        return row
    poly = fit_indicatrix(parse_sky_model(sky), order, weighting=fit)
    st = make_steering(poly, dirs)
    w_up, _ = max_abs_weight(st, upper=True)
    w_all, _ = max_abs_weight(st, upper=False)
    w_min, _ = min_weight(st, upper=True)
    cond, g_up = rep["condition_number"], rep["noise_gain_above_horizon"]
    reasons = _stiff_reasons(cond, g_up)
    row.update({
        "n_images": rep["n_images"],
        "condition_number": cond,
        "noise_gain_above_horizon": g_up,
        "noise_gain_sphere": rep["noise_gain_sphere"],
        "polynomial_min": rep["polynomial_min"],
        "max_weight": w_up,
        "max_weight_above_horizon": w_up,
        "max_weight_sphere": w_all,
        "min_weight_above_horizon": w_min,
        "max_residual": rep["max_residual"],
        "rank": rep["rank"],
        "constrained": rep["constrained"],
        "stiff": bool(reasons),
        "stiff_reasons": reasons,
        "error": None,
    })
    return row


DirectionSet = str | tuple[str, Callable[[int], np.ndarray]]


def _set_orders(entry: DirectionSet, orders: Iterable[int]) -> list[tuple[str, int, object]]:
    if isinstance(entry, tuple):
        label, make = entry
        return [(label, int(o), make(int(o))) for o in orders]
    if entry == "poor":
        return [("poor", int(o), poor_directions(int(o))) for o in orders]
    avail = available()
    if entry not in avail:
        get_directions(entry, 1)  # raises PovskyError listing the sets
    return [(entry, int(o), entry) for o in orders if int(o) in avail[entry]]


def stability_table(
    orders: Iterable[int] = range(1, 7),
    direction_sets: Sequence[DirectionSet] = ("paper", "optimal", "fekete"),
    fit: str = "angle",
    sky: str = "cie:12",
) -> list[dict]:
    """One row per defined (direction set, order).

    ``direction_sets`` holds names of :func:`povsky.sky.directions.get_directions` (rows only for
    the orders a set defines: ``paper`` is order 2 only), ``"poor"`` (:func:`poor_directions`,
    every order) or ``(label, order -> directions (K, 3))`` pairs.

    Row keys: ``directions`` (the set's label), ``order``, ``n_images``, ``condition_number``,
    ``noise_gain_above_horizon``, ``noise_gain_sphere``, ``polynomial_min``, ``max_weight``
    (= ``max_weight_above_horizon``: the largest ``|alpha_i(s)|`` over suns above the horizon),
    ``max_weight_sphere``, ``min_weight_above_horizon`` (the most negative weight),
    ``max_residual``; extras ``sky``, ``fit``, ``rank``, ``constrained``, ``stiff``,
    ``stiff_reasons``, ``error`` (see :func:`stability_row`).
    """
    orders = list(orders)
    rows = []
    for entry in direction_sets:
        for label, order, dirs in _set_orders(entry, orders):
            rows.append(stability_row(order, dirs, fit, sky, label=label))
    return rows


# --------------------------------------------------------------------------------------------
# a deliberately poor set
# --------------------------------------------------------------------------------------------


def poor_directions(
    order: int = 5, min_elevation_deg: float = 30.0, kind: str = "cap", seed: int = 0
) -> np.ndarray:
    """``(order + 1)^2`` directions crowded above ``min_elevation_deg`` (a poor set).

    ``kind="cap"``: a Fibonacci lattice uniform in area on the spherical cap;
    ``kind="random"``: uniform random points on the cap (``seed``).  Unit vectors (K, 3).
    """
    n = (int(order) + 1) ** 2
    zmin = float(np.sin(np.radians(min_elevation_deg)))
    if not -1.0 <= zmin < 1.0:
        raise PovskyError(f"the lowest elevation must be in [-90, 90) degrees, got "
                          f"{min_elevation_deg}")
    if kind == "cap":
        i = np.arange(n) + 0.5
        z = 1.0 - (1.0 - zmin) * i / n
        phi = i * np.pi * (3.0 - np.sqrt(5.0))
    elif kind == "random":
        rng = np.random.default_rng(seed)
        z = rng.uniform(zmin, 1.0, n)
        phi = rng.uniform(0.0, 2 * np.pi, n)
    else:
        raise PovskyError(f"kind must be 'cap' or 'random', got {kind!r}")
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)


def poor_set_case(
    order: int = 5,
    min_elevations_deg: Sequence[float] = (30.0, 60.0, 75.0),
    kind: str = "cap",
    fit: str = "angle",
    sky: str = "cie:12",
    n_check: int = 4000,
) -> dict:
    """The stiff case: ``order`` with directions crowded into caps above each elevation.

    Returns ``{"order", "kind", "reference": the optimal set's row, "cases": [...]}``; each case
    is a :func:`stability_row` plus ``min_elevation_deg``, ``rank_deficient`` (a
    RankDeficientError was raised: ``error`` has its message) and ``weights_finite`` (the
    weights at ``n_check`` suns over the sphere are all finite; None when rank deficient).

    Measured (N = 5, CIE 12, angle fit, Fibonacci caps): above 30 deg condition 8.6e5, noise
    gain 2.3e4 above the horizon and 1.2e6 over the sphere, finite weights; above 60 deg
    condition 2e9, gain 4e7, still finite; above 75 deg RankDeficientError (rank 33 of 36).
    """
    poly = fit_indicatrix(parse_sky_model(sky), order, weighting=fit)
    suns = fibonacci_sphere(n_check)
    cases = []
    for el in min_elevations_deg:
        dirs = poor_directions(order, el, kind)
        row = stability_row(order, dirs, fit, sky, label=f"poor-{kind}-{el:g}deg")
        row["min_elevation_deg"] = float(el)
        row["rank_deficient"] = row["error"] is not None
        if row["error"] is None:
            w = make_steering(poly, dirs).weights(suns)
            row["weights_finite"] = bool(np.all(np.isfinite(w)))
        else:
            row["weights_finite"] = None
        cases.append(row)
    ref = None
    if order in available()["optimal"]:
        ref = stability_row(order, "optimal", fit, sky)
    return {"order": int(order), "kind": kind, "reference": ref, "cases": cases}


# --------------------------------------------------------------------------------------------
# sun sweeps
# --------------------------------------------------------------------------------------------


def _sweep_suns(el_deg: float, azimuth_step: float) -> np.ndarray:
    az = np.radians(np.arange(0.0, 360.0, float(azimuth_step)))
    return _from_angles(az, np.full_like(az, np.radians(el_deg)))


def _basis_direction_check(spec: BasisSpec) -> dict:
    st = spec.steering
    dirs = spec.directions
    alpha = st.weights(dirs)  # (K, K): row j = weights for a sun at basis direction j
    dev = np.max(np.abs(alpha - np.eye(dirs.shape[0])), axis=1)
    return {
        "square": bool(st.n_active == st.n_directions),
        "max_deviation": float(np.max(dev)),
        "deviations": dev.tolist(),
        "elevations_deg": np.degrees(np.arcsin(np.clip(dirs[:, 2], -1, 1))).tolist(),
        "all_finite": bool(np.all(np.isfinite(alpha))),
    }


def sun_sweep(
    spec: BasisSpec,
    elevations: Sequence[float] = SWEEP_ELEVATIONS,
    azimuth_step: float = 15.0,
    bs: Sequence[float] = (0.0, 0.5, 1.0),
    noise_gains: tuple[float, float] | None = None,
    label: str | None = None,
) -> dict:
    """Steering and image weights for suns at each elevation, every azimuth step, each ``b``.

    ``noise_gains`` = (above horizon, sphere) of the table; computed with
    :func:`povsky.sky.diagnostics.max_noise_gain` when None.  The bound for a sun at elevation
    >= 0 is the gain above the horizon, below it the gain over the sphere ("within" allows a
    relative slack of 1e-6, the accuracy of that numerical maximum).

    Returns ``{"label", "order", "n_images", "n_sky_images", "overcast_image",
    "noise_gain_above_horizon", "noise_gain_sphere", "overcast_beta_l1", "rows",
    "basis_direction_suns", "all_finite", "alpha_within_bound", "weights_within_bound",
    "max_abs_weight_below_horizon"}``.  One row per (elevation, b):

    * steering part (independent of b): ``alpha_max_sum_abs`` (max noise gain of the suns),
      ``alpha_max_abs``, ``alpha_min``, ``alpha_bound``, ``alpha_within_bound``;
    * image weights (:func:`povsky.sky.weights.image_weights`, sky columns only: the overcast
      column is ``overcast_scale`` >= 0 and the lamps column is the lamps gain):
      ``clear_scale_max``, ``overcast_scale_max``, ``weight_max_sum_abs``, ``weight_max_abs``,
      ``weight_min``, ``weight_bound`` (max over the suns of ``clear * G + overcast *
      sum|beta|``, the last term only without an overcast image), ``weight_bound_ratio``
      (max of ``sum|w| / bound`` per sun, <= 1), ``weight_within_bound``;
    * ``all_finite`` (alpha and every image weight), ``n_suns``.

    ``basis_direction_suns``: suns exactly at each basis direction; for a square system the
    weights are the unit vector ``e_j`` (``max_deviation`` from it; ~1e-15).
    """
    st = spec.steering
    if noise_gains is None:
        noise_gains = (max_noise_gain(st, upper=True)[0], max_noise_gain(st, upper=False)[0])
    g_up, g_all = (float(noise_gains[0]), float(noise_gains[1]))
    K = spec.n_sky_images
    beta_l1 = None if spec.overcast_beta is None else float(np.sum(np.abs(spec.overcast_beta)))
    rows = []
    for el in elevations:
        suns = _sweep_suns(float(el), azimuth_step)
        alpha = st.weights(suns)
        gain = np.sum(np.abs(alpha), axis=-1)
        g = g_up if suns[0, 2] >= 0 else g_all
        a_fin = bool(np.all(np.isfinite(alpha)))
        for b in bs:
            w = image_weights(spec, suns, b)
            clear, over = sky_scales(spec, suns, b)
            ws = w[:, :K]
            bound = clear * g + (over * beta_l1 if beta_l1 is not None else 0.0)
            wsum = np.sum(np.abs(ws), axis=-1)
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(bound > 0, wsum / np.where(bound > 0, bound, 1.0), 0.0)
            w_ok = bool(np.all(wsum <= bound * (1 + _REL_TOL) + 1e-300))
            rows.append({
                "elevation": float(el),
                "b": float(b),
                "n_suns": int(suns.shape[0]),
                "all_finite": a_fin and bool(np.all(np.isfinite(w))),
                "alpha_max_sum_abs": float(gain.max()),
                "alpha_max_abs": float(np.max(np.abs(alpha))),
                "alpha_min": float(np.min(alpha)),
                "alpha_bound": g,
                "alpha_within_bound": bool(gain.max() <= g * (1 + _REL_TOL)),
                "clear_scale_max": float(clear.max()),
                "overcast_scale_max": float(over.max()),
                "weight_max_sum_abs": float(wsum.max()),
                "weight_max_abs": float(np.max(np.abs(ws))),
                "weight_min": float(np.min(ws)),
                "weight_bound": float(bound.max()),
                "weight_bound_ratio": float(ratio.max()),
                "weight_within_bound": w_ok,
            })
    below = [r["weight_max_abs"] for r in rows if r["elevation"] < 0]
    return {
        "label": label,
        "order": int(spec.polynomial.order),
        "n_images": int(spec.n_images),
        "n_sky_images": int(K),
        "overcast_image": bool(spec.overcast_image),
        "noise_gain_above_horizon": g_up,
        "noise_gain_sphere": g_all,
        "overcast_beta_l1": beta_l1,
        "rows": rows,
        "basis_direction_suns": _basis_direction_check(spec),
        "all_finite": all(r["all_finite"] for r in rows),
        "alpha_within_bound": all(r["alpha_within_bound"] for r in rows),
        "weights_within_bound": all(r["weight_within_bound"] for r in rows),
        "max_abs_weight_below_horizon": max(below) if below else None,
    }


# --------------------------------------------------------------------------------------------
# negative composites
# --------------------------------------------------------------------------------------------


def composite_negativity(
    basis: np.ndarray, weights: np.ndarray, floor: float = NOISE_FLOOR, chunk: int = 64
) -> dict:
    """How negative the composites ``weights @ basis`` get, relative to each frame's level.

    ``basis`` (K, P) float32 (P = pixels x channels, flatten RGB), ``weights`` (F, K) or (K,).
    Composed in float32 like :mod:`povsky.compose.compositor`, ``chunk`` frames at a time.  A
    frame's level is its mean absolute value; frames with level 0 are skipped.

    Why composites can go negative.  The exact sky ``L2(u) P(u . s)`` is non-negative (the
    gradation is, and the fitted polynomial is constrained to be on [-1, 1]), and rendering is
    linear, so in exact arithmetic ``sum_i w_i B_i`` *is* a render of a non-negative sky and
    is >= 0.  But the steering weights are signed (``min_weight_above_horizon`` of the table),
    and each stored ``B_i`` carries its own error ``n_i``: radiosity noise and half-float
    rounding (relative precision ``2^-11`` ~ 5e-4; ``docs/pov-facts.md`` measured 2.4e-4
    relative RMS for the linearity of single-threaded renders).  ``sum_i w_i n_i`` does not
    cancel: it is bounded by ``sum_i |w_i| |n_i|``, up to noise gain x 5e-4 x the basis images'
    level.  Where the true composite is ~0 (shadows, below-horizon parts of the sky images)
    while the weighted images are bright, the pixel can come out slightly negative.

    What the floor means: ``floor`` (default 5e-4 = half-float precision) times the frame's
    level is the noise one has to expect and clamp; pixels below ``-floor * level`` are
    counted.  Much deeper values (``min_noise_ratio`` well below ``-HALF_EPS * few``) mean the
    basis images are inconsistent (e.g. multi-threaded radiosity, ``docs/pov-facts.md``) or not
    linear.

    Returns ``min_relative`` (min over frames and pixels of composite / level; 0.0 when every
    frame is 0), ``share_below_floor`` and ``n_below_floor`` (pixels < -floor * level),
    ``n_negative`` (pixels < 0), ``most_negative`` (the most negative value, 0.0 if none),
    ``worst_frame`` / ``worst_pixel`` (where ``min_relative`` occurs), ``min_noise_ratio``
    (min of composite / ``sum_k |w_k| |B_k|`` per pixel: -1 at worst; noise explains values
    down to about ``-HALF_EPS``), ``n_frames``, ``n_pixels``, ``floor``.
    """
    B = np.asarray(basis)
    if B.ndim != 2:
        raise PovskyError(f"basis must be (K, P), got shape {B.shape}")
    B = np.ascontiguousarray(B, dtype=np.float32)
    W = np.asarray(weights, dtype=np.float64)
    if W.ndim == 1:
        W = W[None, :]
    if W.ndim != 2 or W.shape[1] != B.shape[0]:
        raise PovskyError(f"weights {W.shape} do not match basis {B.shape} (need (F, K))")
    if not np.all(np.isfinite(W)) or not np.all(np.isfinite(B)):
        raise PovskyError("basis and weights must be finite")
    W32 = W.astype(np.float32)
    absB = np.abs(B)
    F, P = W.shape[0], B.shape[1]
    min_rel, worst_f, worst_p = np.inf, -1, -1
    n_below, n_neg, most_neg, min_noise = 0, 0, 0.0, np.inf
    for i in range(0, F, max(1, int(chunk))):
        c = W32[i:i + chunk] @ B  # (m, P) float32, the compositor's arithmetic
        level = np.mean(np.abs(c), axis=1, dtype=np.float64)
        ok = level > 0
        n_neg += int(np.count_nonzero(c < 0))
        most_neg = min(most_neg, float(c.min()) if c.size else 0.0)
        if np.any(ok):
            rel = c[ok].astype(np.float64) / level[ok, None]
            n_below += int(np.count_nonzero(rel < -floor))
            k = int(np.argmin(rel))
            r, p = divmod(k, P)
            if rel[r, p] < min_rel:
                min_rel = float(rel[r, p])
                worst_f, worst_p = i + int(np.nonzero(ok)[0][r]), p
        scale = np.abs(W32[i:i + chunk]) @ absB
        pos = scale > 0
        if np.any(pos):
            min_noise = min(min_noise, float(np.min(c[pos] / scale[pos])))
    return {
        "min_relative": 0.0 if not np.isfinite(min_rel) else min_rel,
        "share_below_floor": n_below / (F * P) if F * P else 0.0,
        "n_below_floor": n_below,
        "n_negative": n_neg,
        "most_negative": most_neg,
        "worst_frame": worst_f,
        "worst_pixel": worst_p,
        "min_noise_ratio": 0.0 if not np.isfinite(min_noise) else min_noise,
        "n_frames": int(F),
        "n_pixels": int(P),
        "floor": float(floor),
    }


# --------------------------------------------------------------------------------------------
# a scene that barely sees the sky
# --------------------------------------------------------------------------------------------


def _synthetic_basis(spec: BasisSpec, n_pixels: int, seed: int) -> np.ndarray:
    """A camera seeing the sky: pixel p looks at ``u_p`` (upper hemisphere) with a factor
    ``a_p`` in [0.05, 1]: ``B_i(p) = a_p L2(u_p) P(u_p . s_i)`` (float64, K x P)."""
    rng = np.random.default_rng(seed)
    u = unit_vectors(rng.normal(size=(n_pixels, 3)))
    u[:, 2] = np.abs(u[:, 2]) + 1e-3
    u = unit_vectors(u)
    a = rng.uniform(0.05, 1.0, n_pixels)
    return (a * gradation(spec.sky, u[:, 2]))[None, :] * spec.steering.basis_values(u).T


def _rel_err(approx: np.ndarray, exact: np.ndarray) -> float:
    return float(np.linalg.norm(approx - exact) / np.linalg.norm(exact))


def nearly_invisible_sky_case(
    spec: BasisSpec | None = None,
    scale: float = 1e-6,
    n_pixels: int = 4096,
    n_suns: int = 48,
    seed: int = 0,
) -> dict:
    """A basis scaled by ``scale`` (a closed room that barely sees the sky) versus scale 1.

    Synthetic basis (:func:`_synthetic_basis`: a camera looking at the sky), suns on the upper
    hemisphere, steering weights ``alpha(s)``.  For both scales: the float32 composite's
    relative error against the exact (float64) weighted sum of the same stored float32
    images (``float32_relative_error_*``: unchanged by the scale, float32 being relative down
    to 1e-38), the level and :func:`sky_visibility`, and the same for half-float storage
    (``half_relative_error_*``, against the exact sky): there the scale does matter once the
    values drop below ``HALF_MIN_NORMAL`` (``half_subnormal_share_*``).  ``detected_by_level``:
    the scaled visibility is below :data:`VISIBILITY_WARN` while the float32 error ratio
    (scaled / unit) stays within [0.5, 2].  ``spec`` defaults to the paper's basis.
    """
    if spec is None:
        spec = basis_spec("cie:12", 2, "angle", "paper", overcast_image=True)
    exact_unit = _synthetic_basis(spec, n_pixels, seed)
    suns = fibonacci_sphere(n_suns, upper=True)
    alpha = spec.steering.weights(suns)
    out: dict = {"scale": float(scale), "n_pixels": int(n_pixels), "n_suns": int(n_suns)}
    for key, sc in (("unit", 1.0), ("scaled", float(scale))):
        exact = exact_unit * sc
        b32 = exact.astype(np.float32)
        comp32 = alpha.astype(np.float32) @ b32
        ref = alpha @ b32.astype(np.float64)
        b16 = exact.astype(np.float16)
        comp16 = alpha.astype(np.float32) @ b16.astype(np.float32)
        truth = alpha @ exact
        nz = exact != 0
        out[f"level_{key}"] = sky_visibility(b32)
        out[f"visibility_{key}"] = sky_visibility(b32, spec)
        out[f"float32_relative_error_{key}"] = _rel_err(comp32.astype(np.float64), ref)
        out[f"float32_vs_sky_relative_error_{key}"] = _rel_err(comp32.astype(np.float64), truth)
        out[f"half_relative_error_{key}"] = _rel_err(comp16.astype(np.float64), truth)
        out[f"half_subnormal_share_{key}"] = float(
            np.mean(np.abs(exact[nz]) < HALF_MIN_NORMAL)) if np.any(nz) else 0.0
        out[f"composite_min_{key}"] = float(comp32.min())
    ratio = out["float32_relative_error_scaled"] / out["float32_relative_error_unit"]
    out["float32_error_ratio"] = ratio
    out["detected_by_level"] = bool(out["visibility_scaled"] < VISIBILITY_WARN
                                    and 0.5 <= ratio <= 2.0)
    return out


# --------------------------------------------------------------------------------------------
# everything, and text
# --------------------------------------------------------------------------------------------


def stability_report(
    orders: Iterable[int] = range(1, 7),
    direction_sets: Sequence[DirectionSet] = ("paper", "optimal", "fekete"),
    fit: str = "angle",
    sky: str = "cie:12",
    sweep_sets: Sequence[str] = ("paper", "optimal"),
    overcast_image: bool = True,
    poor_order: int = 5,
) -> dict:
    """JSON-ready ``{"table", "sweeps", "poor_set", "invisible_sky"}`` for the report.

    Sweeps (:func:`sun_sweep`, default elevations, 15 deg azimuth steps, b in {0, 0.5, 1})
    for every table row whose set is in ``sweep_sets``, reusing the row's noise gains.
    """
    table = stability_table(orders, direction_sets, fit, sky)
    sweeps = []
    for row in table:
        if row["directions"] in sweep_sets and row["error"] is None:
            spec = basis_spec(sky, row["order"], fit, row["directions"], overcast_image)
            sweeps.append(sun_sweep(
                spec, noise_gains=(row["noise_gain_above_horizon"], row["noise_gain_sphere"]),
                label=f"{row['directions']} N={row['order']}"))
    return {
        "table": table,
        "sweeps": sweeps,
        "poor_set": poor_set_case(poor_order, fit=fit, sky=sky),
        "invisible_sky": nearly_invisible_sky_case(),
    }
