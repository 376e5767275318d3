"""The pilots' key search: candidate suns along a path, and keys added greedily by error.

Both pilots that choose keys by measured error -- the steerable basis's bounced-light keys
(:mod:`povsky.bake.sunpilot`) and the key times (:mod:`povsky.bake.keytimes`, with the
per-tile weights of :mod:`povsky.bake.tileweights`) -- render a small image at each of a few
**candidate suns** along the request's sun path and then pick some candidates as keys.  This
module is what they share, pure (numpy only, no rendering); the pilots' small render setup is
:func:`povsky.bake.pilot.pilot_context`.

* :func:`candidate_suns`: candidates at least ``min_spacing`` degrees of path apart and at
  most ``max_candidates`` of them: the spacing is
  ``s = min(max_spacing, max(min_spacing, L / (max(2, N) - 1)))`` for a path ``L`` degrees
  long, and the candidates are :func:`povsky.daylight.sunpath.path_keys` at ``s`` (first
  and last frame included).
* :func:`greedy_keys`: starting from the first and last candidate (:func:`end_keys`), the
  key set ``K`` is measured (``measure(K)``: the errors ``e_c(K)`` and whatever the caller
  keeps with them, e.g. the weights), ``pick(K, e)`` names the candidate to add, and the
  search stops when it names none or one already a key.  With :func:`worst_over`, the pick of
  both pilots without checks between candidates, the candidate added is
  ``argmax_c e_c(K)`` while ``max_c e_c(K) > tolerance``: the search stops at the first key
  set whose every candidate is within the tolerance.

The error measure is the caller's: the sun pilot's ``||C_c (sum_j w_cj I_j - I_c)|| / ||G_c||``,
the key times' ``||m (sum_j w_cj R_j - R_c)|| / ||G_c||`` with per-tile weights.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numpy as np

from povsky.daylight.sunpath import angle_between, path_keys

__all__ = ["CANDIDATE_SPACING_DEG", "candidate_suns", "end_keys", "greedy_keys", "worst_over"]

#: Candidate suns: at least this many degrees of path apart.
CANDIDATE_SPACING_DEG = 5.0

Extra = TypeVar("Extra")
#: ``measure(keys) -> (errors, extra)``: the errors of a key set (the candidates' first) and
#: what the caller keeps with them.
Measure = Callable[[list[int]], tuple[np.ndarray, Extra]]
#: ``pick(keys, errors) -> candidate to add, or None to stop``.
Pick = Callable[[list[int], np.ndarray], int | None]


def candidate_suns(suns: np.ndarray, max_candidates: int,
                   min_spacing: float = CANDIDATE_SPACING_DEG,
                   max_spacing: float = float("inf")) -> tuple[np.ndarray, float]:
    """Candidate indices into ``suns`` (F, 3, path order) and their spacing (deg).

    The spacing is ``min(max_spacing, max(min_spacing, L / (max(2, max_candidates) - 1)))``
    for a path ``L`` degrees long; a single sun is its own candidate at ``min_spacing``.
    (The sun pilot caps the spacing at 180 deg: a request over many days is a path thousands
    of degrees long, and a spacing stays a spacing, the candidates then sampling the days.)
    """
    suns = np.asarray(suns, dtype=float).reshape(-1, 3)
    if suns.shape[0] == 1:
        return np.array([0]), min_spacing
    length = float(np.degrees(np.sum(angle_between(suns[:-1], suns[1:]))))
    spacing = min(max_spacing, max(min_spacing, length / (max(2, max_candidates) - 1)))
    return path_keys(suns, spacing), spacing


def end_keys(n: int) -> list[int]:
    """The keys every greedy search starts from and keeps: the first and the last candidate."""
    return sorted({0, n - 1})


def worst_over(tolerance: float, n: int | None = None) -> Pick:
    """The pick that adds the candidate of largest error while it exceeds ``tolerance``
    (among the first ``n`` errors, the candidates', when the measure appends others)."""

    def pick(keys: list[int], errors: np.ndarray) -> int | None:
        err = errors if n is None else errors[:n]
        worst = int(np.argmax(err))
        return worst if err[worst] > tolerance else None

    return pick


def greedy_keys(n: int, measure: Measure, pick: Pick) -> tuple[list[int], np.ndarray, Extra]:
    """Keys among ``n`` candidates added greedily: from :func:`end_keys`, measure the set,
    add ``pick``'s candidate, until it names none or a key already.  Returns the keys
    (sorted), and the errors and ``extra`` of their measure."""
    keys = end_keys(n)
    while True:
        errors, extra = measure(keys)
        add = pick(keys, errors)
        if add is None or add in keys:
            return keys, errors, extra
        keys = sorted(set(keys) | {int(add)})
