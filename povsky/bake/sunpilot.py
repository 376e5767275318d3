"""The sun's pilot: which frames' beam the camera sees, and how few bounced-light keys a day needs.

Two measurements on small renders (keyed into the bake directory like every image, so a
re-plan renders nothing), each turning into something the plan leaves out:

* **Dark frames.**  The direct sun (kind ``sun``: radiosity off, the beam and a disc) at the
  candidate suns below is rendered at 1/:data:`DARK_SCALE` of the size each way, many per
  povray process, with the disc drawn :data:`DARK_DISC_DEG` wide so a sun the camera sees
  directly (or in a mirror) cannot fall between the pilot's pixels.  A candidate whose image
  is black everywhere has a beam that lights nothing the camera sees (a room whose windows
  show no sunlit ground, the sun behind its walls); frames at it and between two such
  consecutive candidates (at most :data:`CANDIDATE_SPACING_DEG` of path apart) get no
  full-size direct-sun render: their direct sun is zero.  (A tiny render of its own per frame
  would cost about what the full-size one it saves does: POV-Ray parses the scene per frame.)
  A sunlit sliver narrower than about DARK_SCALE pixels of the full image, or one that comes
  and goes between two candidates, can be missed; ``--sun-key-spacing`` (no pilot) renders
  every frame.
* **Bounced-light keys by measured error.**  At candidate suns along the day's path
  (:data:`CANDIDATE_SPACING_DEG` of path apart, at most :data:`MAX_CANDIDATES`) the pilot
  renders, at 1/:data:`~povsky.bake.pilot.PILOT_SCALE` of the size and the bake's quality, the
  bounced light ``I_c = T_c - B_c`` (``sun-total - sun-bare``) and the frame's ground truth
  ``G_c`` (the exact sky and the sun, radiosity on).  The error of a key set at candidate c is
  ``||C_c (sum_j w_cj I_j - I_c)|| / ||G_c||`` (``C_c`` the beam colour, ``w`` the linear
  interpolation along the path of :func:`povsky.daylight.sunpath.interpolation_weights`): the
  relative RMS that interpolating the bounced light adds to the whole frame.  Keys are added
  greedily, first and last candidate first, then always the candidate of largest error, until
  every candidate is within the tolerance (:data:`DEFAULT_SUN_TOLERANCE`).  When the bounced
  light itself is within the tolerance at every candidate no key is rendered at all.
* **Fitted weights** (``fit="nnls"``, the default): instead of interpolating linearly between
  the two keys either side, each candidate's weights are the non-negative combination of
  *all* keys' pilot images closest to its own (:func:`fitted_weights`), and a frame's weights
  are its candidates' interpolated along their path (the manifest's ``pilot.key_weights``).
  The pilot sees where a sun patch's bounced light resembles a mix of other keys', so fewer
  keys meet the tolerance: on the bundled interior's June day at 320x240 ``medium``, 10 keys
  instead of 13 at 0.01, the full-size composite then within 0.0113 of direct renders at 12
  checked frames (``bench/bench_sun_composite.py``).
"""

from __future__ import annotations

import time

import numpy as np

from povsky.bake.context import BakeContext
from povsky.bake.direct import direct_sky_light
from povsky.bake.keysearch import CANDIDATE_SPACING_DEG, candidate_suns, greedy_keys, worst_over
from povsky.bake.pilot import PILOT_SCALE, CountedRenders, pilot_context
from povsky.daylight.frames import math_to_compass
from povsky.daylight.photometry import beam_colour
from povsky.daylight.sunpath import angle_between, interpolation_weights
from povsky.errors import ParameterError
from povsky.pov.lights import Light, sun_light
from povsky.pov.runner import JobRunner

__all__ = ["CANDIDATE_SPACING_DEG", "DARK_DISC_DEG", "DARK_SCALE", "DEFAULT_SUN_TOLERANCE",
           "MAX_CANDIDATES", "choose_keys", "dark_frames", "run_sun_pilot"]

#: Relative RMS the bounced light's interpolation may add to a frame (half of the
#: 0.02 budget for the whole composite against a direct render of the same sky and sun).
DEFAULT_SUN_TOLERANCE = 0.01
#: Candidate suns for the bounced-light keys: :data:`CANDIDATE_SPACING_DEG` of path apart
#: (:mod:`povsky.bake.keysearch`) but at most this many (a longer path spaces them wider).
MAX_CANDIDATES = 24
#: The dark-frame check renders at 1/DARK_SCALE of the bake's size each way ...
DARK_SCALE = 4
#: ... with the sun's disc drawn this wide (deg), so a visible sun is never missed.
DARK_DISC_DEG = 4.0
#: A step of the path this many times its median step is a jump (a night between days).
BREAK_FACTOR = 4.0
#: Pilot frames per povray process (radiosity off, on): a tiny render is nearly all start-up.
_FRAMES_PER_PROCESS = 24
_FRAMES_PER_PROCESS_RADIOSITY = 8


def visibility_light(direction) -> Light:
    """The dark-frame check's light: the unit beam and a :data:`DARK_DISC_DEG` wide disc."""
    return sun_light(direction, kind="sun", disc_deg=DARK_DISC_DEG, label="sun visibility")


def dark_frames(images: np.ndarray) -> np.ndarray:
    """True for each image (F, P) that is black everywhere."""
    return ~np.any(np.asarray(images) > 0, axis=1)


def path_breaks(suns: np.ndarray) -> np.ndarray:
    """(F,) bool: True at frame i when the path jumps between frames i - 1 and i (a night
    between two days of a multi-day request): a step over :data:`BREAK_FACTOR` times the
    median step and over :data:`CANDIDATE_SPACING_DEG`."""
    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    out = np.zeros(s.shape[0], dtype=bool)
    if s.shape[0] < 3:
        return out
    steps = np.degrees(angle_between(s[:-1], s[1:]))
    limit = max(BREAK_FACTOR * float(np.median(steps)), CANDIDATE_SPACING_DEG)
    out[1:] = steps > limit
    return out


def frames_between_dark(candidates: np.ndarray, dark: np.ndarray, n_frames: int,
                        breaks: np.ndarray | None = None) -> np.ndarray:
    """(n_frames,) bool: frames at a dark candidate, or between two consecutive dark ones
    on one unbroken stretch of the path (``candidates``: sorted frame indices, first and last
    frame included; ``breaks``: :func:`path_breaks`; a frame across a break is never
    assumed dark, so it is rendered)."""
    out = np.zeros(n_frames, dtype=bool)
    cand = np.asarray(candidates, dtype=int)
    out[cand[dark]] = True
    for j in range(len(cand) - 1):
        if dark[j] and dark[j + 1] and (
                breaks is None or not np.any(breaks[cand[j] + 1:cand[j + 1] + 1])):
            out[cand[j]:cand[j + 1] + 1] = True
    return out


def _greedy_keys(bounced: np.ndarray, scale: np.ndarray, tolerance: float,
                 weights_for) -> tuple[list[int], np.ndarray, np.ndarray]:
    """Keys added greedily (:func:`povsky.bake.keysearch.greedy_keys`: ends first, then the
    candidate of largest error) until every candidate's error
    ``||w @ I_keys - I_c|| * scale_c`` is within ``tolerance``; ``weights_for(keys)`` gives
    the (C, K) weights.  No key when the bounced light alone is within it.  Returns keys,
    errors, weights."""
    n = bounced.shape[0]
    alone = np.linalg.norm(bounced, axis=1) * scale
    if n == 0 or float(alone.max()) <= tolerance:
        return [], alone, np.zeros((n, 0))

    def measure(keys: list[int]) -> tuple[np.ndarray, np.ndarray]:
        w = weights_for(keys)
        return np.linalg.norm(w @ bounced[keys] - bounced, axis=1) * scale, w

    return greedy_keys(n, measure, worst_over(tolerance))


def _error_scale(truth_norm: np.ndarray, colours: np.ndarray) -> np.ndarray:
    return np.asarray(colours) / np.maximum(truth_norm, 1e-30)


def choose_keys(bounced: np.ndarray, truth_norm: np.ndarray, colours: np.ndarray,
                suns: np.ndarray, tolerance: float) -> tuple[list[int], np.ndarray]:
    """Greedy key choice among candidates with linear interpolation along the path.

    ``bounced`` (C, P): each candidate's bounced light for a unit sun; ``truth_norm`` (C,) the
    norm of its frame's ground truth; ``colours`` (C,) the beam colour; ``suns`` (C, 3) in path
    order.  Returns the chosen candidate indices (sorted) and every candidate's error.
    """
    keys, err, _ = _greedy_keys(bounced, _error_scale(truth_norm, colours), tolerance,
                                lambda k: interpolation_weights(suns[k], suns)[0])
    return keys, err


def fitted_weights(bounced: np.ndarray, keys: list[int]) -> np.ndarray:
    """(C, K): for each candidate the non-negative combination of the keys' bounced light
    closest to its own (least squares over the pilot's pixels, ``scipy.optimize.nnls``)."""
    from scipy.optimize import nnls

    basis = bounced[keys].T  # (P, K)
    out = np.zeros((bounced.shape[0], len(keys)))
    for c in range(bounced.shape[0]):
        if c in keys:
            out[c, keys.index(c)] = 1.0
        else:
            out[c], _ = nnls(basis, bounced[c])
    return out


def choose_keys_fitted(bounced: np.ndarray, truth_norm: np.ndarray, colours: np.ndarray,
                       tolerance: float) -> tuple[list[int], np.ndarray, np.ndarray]:
    """Like :func:`choose_keys`, but each candidate's weights are fitted to its own pilot
    image (:func:`fitted_weights`) instead of interpolated along the path.  Returns keys,
    errors and the (C, K) weights."""
    return _greedy_keys(bounced, _error_scale(truth_norm, colours), tolerance,
                        lambda k: fitted_weights(bounced, k))


def _candidates(suns: np.ndarray) -> tuple[np.ndarray, float]:
    """Candidate indices into ``suns`` (F, 3, path order) and their spacing (deg): at most
    :data:`MAX_CANDIDATES`, the spacing at most 180 deg (a request over many days is a path
    thousands of degrees long: the candidates then sample the days, and
    :func:`path_breaks` keeps the dark check from spanning the nights between them)."""
    return candidate_suns(suns, MAX_CANDIDATES, max_spacing=180.0)


def run_sun_pilot(ctx: BakeContext, suns: np.ndarray, b: np.ndarray, runner: JobRunner | None,
                  tolerance: float = DEFAULT_SUN_TOLERANCE, scale: int = PILOT_SCALE,
                  fit: str = "nnls") -> dict:
    """Measure the lit frames ``suns`` (F, 3, path order) / ``b``: which are dark, and the
    bounced-light keys.  Returns ``{"dark": (F,) bool, "keys": (K, 3), "reach_deg",
    "report"}``."""
    if not (np.isfinite(tolerance) and 0 < tolerance < 1):
        raise ParameterError("sun_tolerance", f"expected a relative RMS error in (0, 1), e.g. "
                          f"0.01, got {tolerance}")
    start = time.perf_counter()
    suns = np.asarray(suns, dtype=float).reshape(-1, 3)
    b = np.broadcast_to(np.asarray(b, dtype=float), (suns.shape[0],))
    render = CountedRenders(runner)
    cost = render.cost

    pctx = pilot_context(ctx, scale)
    cand, spacing = _candidates(suns)
    cs = suns[cand]
    dctx = pilot_context(ctx, DARK_SCALE)
    seen = render(dctx, [visibility_light(s) for s in cs], "sun pilot: is the beam seen",
                  _FRAMES_PER_PROCESS)
    dark = frames_between_dark(cand, dark_frames(seen), suns.shape[0], path_breaks(suns))
    total = render(pctx, [sun_light(s, kind="sun-total") for s in cs],
                   "sun pilot: bounced light", _FRAMES_PER_PROCESS_RADIOSITY)
    bare = render(pctx, [sun_light(s, kind="sun-bare") for s in cs],
                  "sun pilot: bounced light (direct part)", _FRAMES_PER_PROCESS)
    truth_lights = []
    for s, bb in zip(cs, b[cand], strict=True):
        az, el = (float(v) for v in math_to_compass(s))
        truth_lights.append(direct_sky_light(pctx.options, "clear", (az, el), float(bb),
                                             with_sun=True))
    truth = render(pctx, truth_lights, "sun pilot: sky and sun references",
                   _FRAMES_PER_PROCESS_RADIOSITY)
    _, el = math_to_compass(cs)
    colours = beam_colour(el, b[cand])
    bounced = total - bare
    truth_norm = np.linalg.norm(truth, axis=1)
    weights = None
    if fit == "nnls":
        keys, err, weights = choose_keys_fitted(bounced, truth_norm, colours, tolerance)
    else:
        keys, err = choose_keys(bounced, truth_norm, colours, cs, tolerance)
    share = np.linalg.norm(bounced, axis=1) * _error_scale(truth_norm, colours)
    pw, ph = pctx.options.size
    dw, dh = dctx.options.size
    report = {
        "tolerance": tolerance, "size": [pw, ph], "quality": pctx.options.quality.name,
        "dark_check": {"size": [dw, dh], "disc_deg": DARK_DISC_DEG,
                       "frames": int(suns.shape[0]), "dark": int(np.count_nonzero(dark)),
                       "dark_candidates": int(np.count_nonzero(dark[cand]))},
        "fit": fit,
        "candidates": int(cs.shape[0]), "candidate_spacing_deg": round(spacing, 3),
        "candidate_suns": [[float(v) for v in c] for c in cs],
        "keys": [int(cand[k]) for k in keys],
        "bounced_share_max": float(share.max()) if share.size else 0.0,
        "error_max": float(err.max()) if err.size else 0.0,
        "renders": cost["renders"], "rendered": cost["rendered"],
        "render_seconds": round(cost["render_seconds"], 2),
        "wall_seconds": round(time.perf_counter() - start, 2),
        "error": ("relative RMS that interpolating the bounced light adds to a frame (exact "
                  "sky + sun, radiosity), the worst candidate"),
    }
    if weights is not None and keys:
        report["key_weights"] = [[float(v) for v in row] for row in weights]
    return {"dark": dark, "keys": cs[keys] if keys else np.zeros((0, 3)),
            "reach_deg": spacing, "report": report}
