"""Basis direction sets: ``paper`` (N = 2, section 5), ``optimal`` and ``fekete`` (N = 1..6).

``paper`` is the paper's nine directions as printed (four digits, normalised here).
The other sets have ``(N + 1)^2`` directions, found once by ``scripts/optimise_directions.py``
and stored with their metrics in ``povsky/sky/data/directions.json`` (see the script's docstring):

* ``fekete``: maximum ``|det Y|`` (Y = the square matrix of the orthonormal real SH of degree
  <= N at the directions: extremal points), rotated for the smallest noise gain above the
  horizon;
* ``optimal`` (the default choice): minimum of ``max G above the horizon + 0.5 max G over the
  sphere``, ``G(s) = sum_i |alpha_i(s)|`` the noise gain, since the suns that are composed are
  above the horizon.  Started from the ``fekete`` set; for N = 2 it has noise gain 2.74 above
  the horizon and 3.28 over the sphere (paper: 2.52 and 5.83, fekete: 3.24 and 3.24).

All vectors are unit vectors in the math frame (x = east, y = north, z = up).
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources

import numpy as np

from povsky.errors import PovskyError

__all__ = [
    "PAPER_DIRECTIONS",
    "get_directions",
    "available",
    "direction_metrics",
    "fibonacci_sphere",
]

#: The paper's nine directions (section 5), as printed.
PAPER_DIRECTIONS = np.array(
    [
        (0.0000, 0.0000, 1.0000),
        (0.9102, 0.0000, 0.4142),
        (0.0000, 0.9102, 0.4142),
        (-0.9102, 0.0000, 0.4142),
        (0.0000, -0.9102, 0.4142),
        (0.6436, 0.6436, -0.4142),
        (-0.6436, 0.6436, -0.4142),
        (-0.6436, -0.6436, -0.4142),
        (0.6436, -0.6436, -0.4142),
    ]
)
PAPER_DIRECTIONS.setflags(write=False)


@lru_cache(maxsize=1)
def _data() -> dict:
    text = resources.files("povsky.sky").joinpath("data/directions.json").read_text("utf-8")
    return json.loads(text)


_STORED = ("optimal", "fekete")


def available() -> dict[str, list[int]]:
    """Direction set names and the orders each is defined for."""
    out = {"paper": [2]}
    for name in _STORED:
        out[name] = sorted(int(k) for k in _data().get(name, {}))
    return out


def _unit(a: np.ndarray) -> np.ndarray:
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def get_directions(name: str, order: int) -> np.ndarray:
    """Unit basis directions (K, 3) of set ``name`` for polynomial order ``order``.

    ``"paper"``: order 2 only (9 directions).  ``"optimal"`` and ``"fekete"``: orders 1..6,
    ``(N+1)^2`` directions.  Other combinations raise PovskyError naming what is available.
    """
    avail = available()
    listing = "; ".join(f"{k}: orders {', '.join(map(str, v))}" for k, v in avail.items())
    if name not in avail:
        raise PovskyError(f"unknown direction set {name!r}; available: {listing}")
    try:
        order_i = int(order)
    except (TypeError, ValueError):
        order_i = None
    if order_i is None or order_i != order or order_i not in avail[name]:
        raise PovskyError(
            f"direction set {name!r} is not defined for order {order!r}; available: {listing}"
        )
    if name == "paper":
        return _unit(np.array(PAPER_DIRECTIONS))
    entry = _data()[name][str(order_i)]
    return _unit(np.array(entry["directions"], dtype=float))


def direction_metrics(name: str, order: int) -> dict:
    """The stored metrics of a set: ``log_det``, ``condition_number``,
    ``noise_gain_above_horizon``, ``noise_gain_sphere``, ``min_separation_deg``,
    ``n_below_horizon`` (as computed by the optimisation script)."""
    get_directions(name, order)
    if name == "paper":
        return dict(_data().get("reference", {}).get("paper", {}).get("2", {}))
    entry = _data()[name][str(int(order))]
    return {k: v for k, v in entry.items() if k != "directions"}


def fibonacci_sphere(n: int, upper: bool = False) -> np.ndarray:
    """``n`` near-uniform unit vectors on the sphere (or the closed upper hemisphere)."""
    i = np.arange(n) + 0.5
    z = 1.0 - i / n if upper else 1.0 - 2.0 * i / n
    phi = i * np.pi * (3.0 - np.sqrt(5.0))
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)
