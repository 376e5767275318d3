"""Key times: a day with the sun in a handful of radiosity renders.

The default sun pass (:mod:`povsky.bake.sun`) renders the steerable sky basis (6 images at
order 2) *and* bounced-light keys of the sun alone (about 10 a day); each is a radiosity render
costing about one direct frame.  A key time instead is **one** radiosity render with the clear
sky *and* the sun of that time (``G_j``, exactly what a direct render of that frame at b = 1
is).  Its light minus the beam's direct part, ``R_j = G_j - C_j D_j`` (``D_j`` the frame's
radiosity-off direct-sun render, which the sun pass renders anyway, ``C_j`` the beam colour
at b = 1), is everything the clear sky and the sun bounce, plus the sky seen at that time.
It changes smoothly over a day, so a frame's is a fitted mix of the keys'::

    frame_f = b_f sum_j w_fj R_j + overcast_f O + C_f D_f + lamps + exact seen sky

* ``w_fj``: the pilot's non-negative least-squares weights (as :mod:`povsky.bake.sunpilot`
  fits them) at its candidate suns, interpolated along their path for each frame;
* ``O``: the overcast sky's own image, so cloudiness ``b`` stays free (the clear sky and the
  beam both scale with b; :func:`povsky.sky.scales.sky_scales`,
  :func:`povsky.daylight.photometry.beam_colour`);
* ``C_f D_f``: the beam, exact per frame (the cheap radiosity-off pass, many frames per
  povray process), left out for frames whose beam lights nothing the camera sees (the sun
  pilot's dark-frame check, :func:`povsky.bake.sunpilot.dark_frames`, on the candidates);
* the sky the camera sees: exact per frame from the escape pass
  (:mod:`povsky.compose.keytimes`), the keys' own seen skies replaced.

**The pilot measures only what interpolation loses.**  At candidate suns along the day's path
(:func:`candidates`, at most :data:`MAX_CANDIDATES`) it renders, small (1/:data:`PILOT_SCALE`
each way, draft), ``G_c`` and ``D_c``; the error of a key set at a candidate is
``||m (sum_j w_cj R_j - R_c)|| / ||G_c||``, the relative RMS the interpolation adds to that
frame (``m = 1 - t``, the pixels' share that is not sky seen: the composite puts the exact sky
there).
There is no polynomial sky any more, so no key pays for the sky's misfit (the sky's share of
the budget is 0: its light on surfaces is in the keys exactly, the seen sky exact per frame);
the issue's 0.02 per frame splits into ``tolerance`` (default :data:`DEFAULT_KEY_TOLERANCE`)
for the interpolation the pilot measures and the rest (0.005) for what the small draft pilot
does not see (the full-size image's detail and two renders' radiosity noise).  The frames
between candidates, whose weights are interpolated, the pilot measures too (``between``,
default on: one more tiny render per candidate, in the same povray processes).  At 0.015
without them three of eight requests of ``bench/bench_day.py`` had a checked frame at
0.0202-0.0215, at 0.0125 one (0.0202); at 0.015 with them none (at most 0.0196), for as many
keys in all as 0.0125 alone (``docs/keytimes.md``, the margin) -- 12 frames checked a day.
Checking **every** frame of the 48-frame days found two interior requests with frames at
0.0202-0.0233: the greedy stopped at a check between two keys while another check, a key
could still help, was over the tolerance (fixed), and a candidate's own error is an in-sample
residual, 1.5-2.2 times smaller than its full-size frame's (so candidates are held to
:data:`IN_SAMPLE_SHARE` of the tolerance).  Coarser radiosity for
the keys does not fit in that rest: ``count 60`` alone moved a key 0.019 from its ``medium``
render, ``error_bound 1.2`` 0.020, ``pretrace_end 0.04`` 0.019, ``minimum_reuse 0.03`` 0.011
(for 25-40 %, 11 % of its CPU; the interior at 320x240, ``docs/keytimes.md``), so the keys
render at the bake's quality (``key_radiosity`` can coarsen them).

**Coverage and the fallback.**  The keys serve suns within :data:`reach <KeyTimes.reach_deg>`
(the candidates' spacing) of the candidates' path.  A still at an unplanned time (a sun off
that path) is not covered (:meth:`KeyTimes.covers`); it falls back to the steerable sky basis
and the sun keys of :mod:`povsky.bake.sun` (``povsky plan`` / ``still`` plan it as today),
which cover any sun.  ``--full`` bakes are the steerable basis as before.

Everything is keyed into the bake directory like every image (a re-run renders nothing); the
key times' own record is ``keytimes.json`` there (written atomically).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from povsky.bake.baker import (
    RADIOSITY_FRAMES_PER_PROCESS,
    ImageSet,
    add_timings,
    ensure_sets,
)
from povsky.bake.beamwindow import frame_windows, lit_box, window_share
from povsky.bake.context import BakeContext, acquire_lock
from povsky.bake.direct import direct_sky_light
from povsky.bake.escape import escape_lights, escape_section
from povsky.bake.keyrecord import (
    KEYTIMES_FILE,
    KeyTimes,
    add_day,
    beam_colours,
    read_keytimes,
    times_beam,
)
from povsky.bake.keysearch import candidate_suns, end_keys
from povsky.bake.pilot import (
    PILOT_SCALE,
    judge_visibility,
    load_images,
    pilot_context,
    probe_set,
)
from povsky.bake.sunpilot import (
    DARK_SCALE,
    dark_frames,
    frames_between_dark,
    visibility_light,
)
from povsky.bake.tileweights import greedy_tiles
from povsky.daylight.frames import math_to_compass
from povsky.errors import ParameterError, PovskyError
from povsky.images import read_exr
from povsky.pov.lights import Light, lamps_light, overcast_light, sun_light
from povsky.pov.quality import Quality, get_quality
from povsky.pov.runner import JobRunner
from povsky.sky.colour import check_sky_colour
from povsky.sky.scales import DEFAULT_TURBIDITY

__all__ = ["DEFAULT_KEY_TOLERANCE", "KEYTIMES_FILE", "KeyTimes", "bake_keytimes",
           "key_quality", "plan_keytimes", "read_keytimes"]

#: Relative RMS the interpolation of the key times' light may add to a frame at the pilot
#: (with :data:`DEFAULT_BETWEEN`; ``docs/keytimes.md``, the margin).
DEFAULT_KEY_TOLERANCE = 0.015
#: Whether the pilot also measures the frames midway between its candidates (``between``):
#: at 0.015 with them every checked frame of bench_day's eight requests was within 0.02
#: (at most 0.0196, 58 keys in all); at 0.015 without them three were not (0.0202-0.0215),
#: at 0.0125 without them one (0.0202, 58 keys too).
DEFAULT_BETWEEN = True
#: The candidates' own errors are held to this share of the tolerance (in-sample residuals:
#: their weights are fitted to their own pilot images; the frames between, whose weights are
#: interpolated, keep the whole; :func:`povsky.bake.tileweights.greedy_tiles`).
IN_SAMPLE_SHARE = 0.8
#: Direct-sun frames per povray process (radiosity off: mostly start-up).
DIRECT_FRAMES_PER_PROCESS = 24
#: Candidate suns of the pilot along a day's path, at most (one tiny radiosity render each).
MAX_CANDIDATES = 16
#: Tiles (nx, ny) of the per-tile fitted weights (:mod:`povsky.bake.tileweights`).
DEFAULT_TILES = (8, 6)
_RECORD_KEYS = ("key", "file", "sha256", "pixel_sha256", "seconds")


def key_quality(quality: Quality, overrides: str | None) -> Quality:
    """``quality`` with the keys' radiosity ``key=value,...`` overrides (count, error_bound,
    minimum_reuse, pretrace_end, ...; :func:`povsky.pov.quality.get_quality`'s syntax); the
    supersampling stays the bake's, so ``D_j`` (radiosity off) is the same image."""
    if not overrides:
        return quality
    base = quality.name.split("+")[0]
    q = get_quality(base, overrides, quality.supersample)
    merged = dict(quality.radiosity)
    merged.update({k: v for k, v in q.radiosity.items()
                   if k in {i.partition("=")[0].strip() for i in overrides.split(",")}})
    return replace(quality, name=f"{base}+keys", radiosity=merged)


def candidates(suns: np.ndarray, max_candidates: int = MAX_CANDIDATES
               ) -> tuple[np.ndarray, float]:
    """Candidate indices into ``suns`` (F, 3, path order), at least
    :data:`~povsky.bake.keysearch.CANDIDATE_SPACING_DEG` of path apart and at most
    ``max_candidates``, and their spacing (deg): how far a frame may lie from their path
    (:func:`povsky.bake.keysearch.candidate_suns`)."""
    return candidate_suns(suns, max_candidates)


def _frame_light(options, sun, sky_colour: str = "none") -> Light:
    """``G``: the clear sky (exact CIE) and the sun at b = 1, radiosity on; in colour
    (``sky_colour="preetham"``) exactly the direct render of that frame in colour."""
    az, el = (float(v) for v in math_to_compass(np.asarray(sun, dtype=float)))
    return direct_sky_light(options, "clear", (az, el), 1.0, with_sun=True,
                            sky_colour=sky_colour)


def _beams(suns: np.ndarray, sky_colour: str = "none") -> np.ndarray:
    return beam_colours(suns, 1.0, sky_colour)


def plan_keytimes(ctx: BakeContext, suns, runner: JobRunner | None = None,
                  tolerance: float = DEFAULT_KEY_TOLERANCE, scale: int = PILOT_SCALE,
                  tiles: tuple[int, int] = DEFAULT_TILES,
                  max_candidates: int = MAX_CANDIDATES, b=1.0,
                  sky_colour: str = "none", between: bool | None = None,
                  probe: bool = False, windowed: bool = True, ahead: bool = False
                  ) -> KeyTimes:
    """The pilot: candidate suns along the lit frames ``suns`` (F, 3, path order), their
    ``G_c`` and ``D_c`` rendered small, keys added greedily (ends first, then the worst
    candidate) until every candidate's interpolation error is within ``tolerance``, then
    thinned while every bound still holds (:func:`povsky.bake.tileweights.greedy_tiles`'
    merge).

    ``sky_colour="preetham"``: the candidates (and later the keys) are rendered in the
    frames' colours (Preetham's sky, the sun in its own colour, b = 1), ``R = G - C D`` with
    the beam's colour ``C`` per channel, and the tiles' weights fitted per channel (R, G, B
    apart, the same keys); ``"none"``: grey, as before.

    ``between`` (None: :data:`DEFAULT_BETWEEN`): the pilot also renders the frame midway
    between each two neighbouring candidates and measures it with the candidates' weights
    interpolated, as a composite's frame between them gets them (the error the candidates
    alone do not see); such a check over ``tolerance`` adds a neighbouring candidate.

    ``windowed``: each frame's direct sun is drawn only where its beam can land
    (:mod:`povsky.bake.beamwindow`, from the pilot's beam check); False: the whole image.

    ``probe``: the sky-visibility probe (:func:`povsky.bake.pilot.judge_visibility`) renders
    in the same pass and is judged before the fit (its verdict in ``report["visibility"]``).

    ``ahead`` (for a plan that is baked next, :func:`bake_keytimes` at the bake's quality):
    the bake's renders that do not depend on the pilot's outcome render at full size in the
    pilot's pass, first: the first and last candidates' keys (the greedy keeps both) and
    the escape pass; the bake then finds them done.  The pilot's tiny renders are mostly
    POV-Ray's start-up sleeps (~0.7 s wall, 0.03-0.1 s CPU each) and left a core idle for
    most of the pass.  Measured on the interior (Berlin 03-20, 48 frames, 320x240
    ``medium``, three interleaved runs each, ``docs/keytimes.md``): pilot + bake 41.3 s
    instead of 45.5 s; the first key alone ahead 43.3 s.

    Every render of the pilot runs in one pass over the job slots
    (:func:`povsky.bake.baker.ensure_sets`): the tiny renders are mostly POV-Ray's start-up,
    and one group after another left a core idle for most of it."""
    between = DEFAULT_BETWEEN if between is None else bool(between)
    colour = check_sky_colour(sky_colour)
    if not (np.isfinite(tolerance) and 0 < tolerance < 1):
        raise ParameterError("key_tolerance", f"expected a relative RMS error in (0, 1), e.g. "
                             f"0.01, got {tolerance}")
    if ctx.has_constant:
        raise PovskyError(f"{ctx.scene}: the scene's fog or media glows on its own (a constant "
                          "layer); key times would scale that glow with the keys' weights, so "
                          "plan this scene with the steerable sky and sun keys (povsky plan)")
    start = time.perf_counter()
    suns = np.asarray(suns, dtype=float).reshape(-1, 3)
    if suns.shape[0] == 0 or np.any(suns[:, 2] <= 0):
        raise PovskyError("key times need frames with the sun above the horizon")
    cand, spacing = candidates(suns, max_candidates)
    cs = suns[cand]
    mids = (cand[:-1] + cand[1:]) // 2
    keep = (mids > cand[:-1]) if between else np.zeros(len(mids), dtype=bool)
    mids, near = mids[keep], np.stack([np.arange(len(cand) - 1),
                                       np.arange(1, len(cand))], axis=1)[keep]
    ms = suns[mids]
    pctx = pilot_context(ctx, scale)
    dctx = pilot_context(ctx, DARK_SCALE)  # beams nobody sees: the sun pilot's check
    both = np.concatenate([cs, ms])
    # every render of the pilot in one pass over the job slots, the radiosity ones first
    # ahead: the keys the greedy keeps whatever it finds, at full size, and the escape pass
    sets = [*([ImageSet(ctx, [_frame_light(ctx.options, s, colour)
                              for s in cs[end_keys(len(cs))]], 1),
               ImageSet(ctx, escape_lights(), 2)] if ahead else []),
            *([probe_set(pctx)] if probe else []),
            ImageSet(pctx, [_frame_light(pctx.options, s, colour) for s in both],
                     RADIOSITY_FRAMES_PER_PROCESS * 2),
            ImageSet(pctx, [sun_light(s, kind="sun") for s in both], DIRECT_FRAMES_PER_PROCESS),
            ImageSet(pctx, escape_lights(), 2),
            ImageSet(dctx, [visibility_light(s) for s in cs], DIRECT_FRAMES_PER_PROCESS)]

    def fit(done: list) -> KeyTimes:
        """The key times from the pilot's renders (``done``: its sets' records)."""
        if probe:
            visibility = judge_visibility(pctx, *done[0][0], done[0][1])
            done = done[1:]
        (g_rec, _), (d_rec, _), ((direction, throughput), _), (seen, _) = done
        g = load_images(pctx, g_rec).reshape(len(g_rec), -1)
        d_img = load_images(pctx, d_rec)  # (C + M, h, w, 3)
        d = d_img.reshape(len(d_rec), -1)
        # 1 - t(p) per value: how much of each pilot pixel is *not* sky seen (the composite puts
        # the exact sky there, :mod:`povsky.compose.keytimes`), so the pilot's error leaves the
        # seen sky out: the aureole sweeping over a window's pixels is no interpolation error
        escape = (read_exr(pctx.directory / direction["file"]),
                  read_exr(pctx.directory / throughput["file"]))
        mask = np.repeat(np.clip(1.0 - escape[1].reshape(-1, 3).max(axis=1), 0.0, 1.0), 3)
        cost = {"renders": sum(len(rec) for rec, _ in done),
                "rendered": sum(tm["rendered"] for _, tm in done),
                "render_seconds": sum(sum(tm["render_seconds"]) for _, tm in done)}
        beams = load_images(dctx, seen)  # (C, h, w, 3)
        dark = frames_between_dark(cand, dark_frames(beams.reshape(len(seen), -1)), suns.shape[0])
        n_c = len(cand)
        windows = None
        if windowed:  # the frames midway between candidates: their direct sun, at the pilot size
            mid_boxes: list = [None] * max(1, n_c - 1)
            for m, (j, _) in enumerate(near):
                mid_boxes[int(j)] = lit_box(d_img[n_c + m])
            windows = frame_windows(cand, [lit_box(im) for im in beams], dctx.options.size,
                                    ctx.options.size, suns, escape,
                                    between=(mid_boxes, pctx.options.size))
        r = (g - times_beam(d, _beams(both, colour))) * mask[None, :]
        scale_c = 1.0 / np.maximum(np.linalg.norm(g, axis=1), 1e-30)
        pw, ph = pctx.options.size
        checks = None
        if len(mids):
            from povsky.daylight.sunpath import interpolation_weights

            checks = (r[n_c:], scale_c[n_c:], interpolation_weights(cs, ms)[0], near)
        keys, err, w = greedy_tiles(r[:n_c], scale_c[:n_c], tolerance, pw, ph, tiles,
                                    per_channel=colour != "none", checks=checks,
                                    in_sample=IN_SAMPLE_SHARE if len(mids) else 1.0)
        err, check_err = err[:n_c], err[n_c:]
        report = {
            "tolerance": tolerance, "sky_colour": colour, "size": [pw, ph],
            "quality": pctx.options.quality.name,
            "tiles": list(tiles), "candidates": int(cs.shape[0]),
            "cloudy_frames": int(np.count_nonzero(
                np.broadcast_to(np.asarray(b, dtype=float), (suns.shape[0],)) < 1.0)),
            "dark_frames": int(np.count_nonzero(dark)), "dark_check_size": list(dctx.options.size),
            "beam_window_share": round(window_share(
                [w for w, off in zip(windows or [], dark, strict=False) if not off],
                ctx.options.size), 4),
            "candidate_spacing_deg": round(spacing, 3),
            "keys": [int(cand[k]) for k in keys], "error_max": float(err.max()),
            "errors": [float(e) for e in err],
            **({"between": [int(m) for m in mids],
                "between_errors": [float(e) for e in check_err],
                "between_error_max": float(check_err.max())} if len(mids) else {}),
            **({"visibility": visibility} if probe else {}),
            "renders": cost["renders"], "rendered": cost["rendered"],
            "render_seconds": round(cost["render_seconds"], 2),
            "wall_seconds": round(time.perf_counter() - start, 2),
            "error": ("relative RMS that interpolating the key times' light (clear sky and sun "
                      "bounced, sky seen) adds to a frame (exact sky + sun, radiosity) at the "
                      "pilot's size and quality, the worst candidate"),
            "budget": {"total": 0.02, "sky": 0.0, "interpolation": tolerance,
                       "rest": round(max(0.0, 0.02 - tolerance), 4),
                       "note": "0.02 per frame against a direct render: the sky takes none (its "
                               "light is in the keys exactly, the seen sky is exact per frame), "
                               "the key times' interpolation what the pilot measured, the rest "
                               "what the small draft pilot cannot see"}}
        return KeyTimes(suns, cs, cs[list(keys)], np.asarray(w, dtype=float), float(spacing),
                        float(tolerance), report, dark=dark, sky_colour=colour, windows=windows)

    if not ahead:
        return fit(ensure_sets(sets, runner, what="key-time pilot"))
    # the fit runs as soon as the pilot's own renders are in, while the bake's first keys
    # (queued ahead of them) go on rendering in the same pass
    planned: list[KeyTimes] = []
    ensure_sets(sets, runner, what="key-time pilot",
                early=(2, lambda ready: planned.append(fit(ready))))
    return planned[0]


def _windows(kt: KeyTimes, lit: np.ndarray) -> list:
    """The direct-sun windows of the frames ``lit`` (None each: the whole image)."""
    if kt.windows is None:
        return [None] * int(np.count_nonzero(lit))
    return [None if w is None else tuple(int(v) for v in w)
            for w, on in zip(kt.windows, lit, strict=True) if on]


def _entry(record: dict) -> dict:
    return {k: record[k] for k in _RECORD_KEYS if k in record}


def bake_keytimes(ctx: BakeContext, kt: KeyTimes, runner: JobRunner | None = None, *,
                  overcast: bool | None = None, key_radiosity: str | None = None,
                  sky_colour: str | None = None, request: dict | None = None) -> dict:
    """Render the key times ``kt`` at full size into ``ctx``'s bake directory: each key's
    ``G_j`` (radiosity, at ``key_radiosity``-coarsened settings if given; in the plan's
    colour), every lit frame's direct sun ``D_f`` (white: its colour is the frame's beam's,
    applied when composing), the overcast image (``overcast``; None: when a frame of the
    request has b < 1, else it is left out; grey), the lamps image (a scene with lights),
    the escape pass; add the day to ``keytimes.json`` (:func:`povsky.bake.keyrecord.add_day`:
    the days baked before stay).  ``sky_colour``: None for the plan's (a different one is
    refused: the weights were fitted in the plan's).  ``request``: the request's summary,
    kept with the day.  Returns timings."""
    colour = kt.sky_colour if sky_colour is None else check_sky_colour(sky_colour)
    if colour != kt.sky_colour:
        raise ParameterError("sky_colour", f"the key times were planned with sky colour "
                             f"{kt.sky_colour!r}, not {colour!r}: plan them again with "
                             f"{{sky_colour}} {colour}", refs=("sky_colour",))
    if overcast is None:
        overcast = bool(kt.report.get("cloudy_frames", 1))
    kctx = replace(ctx, options=replace(ctx.options,
                                        quality=key_quality(ctx.options.quality,
                                                            key_radiosity)))
    lock = acquire_lock(ctx.directory)
    try:
        # every frame's direct sun but the dark ones' (a key's own is always rendered: its
        # beam is subtracted from its render)
        is_key = np.zeros(len(kt.suns), dtype=bool)
        is_key[[int(np.argmax(kt.suns @ k)) for k in kt.key_suns]] = True
        dark = kt.dark if kt.dark is not None else np.zeros(len(kt.suns), dtype=bool)
        lit = is_key | ~dark
        others = ([overcast_light()] if overcast else []) + (
            [lamps_light()] if ctx.options.lights == "keep" and ctx.analysis.has_lamps else [])
        # one pass over the job slots, the longest runs first: the radiosity renders, the
        # escape pass (two whole radiosity-off frames), then the direct-sun frames fill the
        # cores the keys leave idle
        (g_rec, g_t), (o_rec, o_t), (escape_rec, e_t), (d_rec, d_t) = ensure_sets(
            [ImageSet(kctx, [_frame_light(kctx.options, s, colour) for s in kt.key_suns],
                      RADIOSITY_FRAMES_PER_PROCESS),
             ImageSet(ctx, others, RADIOSITY_FRAMES_PER_PROCESS),
             ImageSet(ctx, escape_lights(), 2),
             ImageSet(ctx, [replace(sun_light(s, kind="sun"), window=w)
                            for s, w in zip(kt.suns[lit], _windows(kt, lit), strict=True)],
                      DIRECT_FRAMES_PER_PROCESS)], runner,
            what="key times (sky and sun), escape pass, direct sun frames")
        escape = escape_section(ctx, escape_rec)
        keyed = {tuple(np.round(s, 12)): i for i, s in enumerate(kt.suns[lit])}
        keys = []
        for s, g in zip(kt.key_suns, g_rec, strict=True):
            j = keyed[tuple(np.round(s, 12))]
            beam = _beams(s, colour)[0]
            keys.append({"direction": [float(v) for v in s],
                         "beam": beam.tolist() if beam.ndim else float(beam),
                         "total": _entry(g), "direct": _entry(d_rec[j])})
        data = {
            "version": 1, "size": list(ctx.options.size),
            "quality": ctx.options.quality.as_dict(),
            "key_quality": kctx.options.quality.as_dict(),
            "sky": ctx.options.sky,
            **({"sky_colour": colour, "turbidity": DEFAULT_TURBIDITY} if colour != "none"
               else {}),
            "tolerance": kt.tolerance, "reach_deg": kt.reach_deg,
            "candidate_suns": [[float(v) for v in c] for c in kt.candidate_suns],
            "tiles": list(kt.tiles),
            "key_weights": np.asarray(kt.key_weights, dtype=float).round(12).tolist(),
            "keys": keys,
            "direct": [{"direction": [float(v) for v in s], **_entry(r)}
                       for s, r in zip(kt.suns[lit], d_rec, strict=True)],
            "dark": [[float(v) for v in s] for s in kt.suns[~lit]],
            "overcast": _entry(o_rec[0]) if overcast else None,
            "lamps": _entry(o_rec[-1]) if len(others) > int(overcast) else None,
            "escape": escape, "pilot": kt.report,
            **({"request": request} if request is not None else {}),
        }
        add_day(ctx.directory, data)
    finally:
        lock.release()
    # the pass's wall once (each set's is the pass's); the direct-sun frames' share of it
    # is the job-slot seconds they took (:func:`povsky.bake.baker.ensure_sets`)
    return add_timings(d_t, g_t, o_t, e_t) | {"wall_seconds": d_t["wall_seconds"],
                                              "direct_seconds": d_t["render_seconds"],
                                              "direct_wall_seconds": d_t["slot_seconds"],
                                              "key_seconds": g_t["render_seconds"]}
