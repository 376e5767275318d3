"""Where a frame's direct sun can land in the image: its direct-sun render draws only there.

A key-time bake renders every lit frame's direct sun (radiosity off, :mod:`povsky.bake
.keytimes`); in an interior the beam lights a patch of floor and wall, about a seventh of the
image on average (the bundled interior, Philadelphia 21 June, 48 frames: the lit pixels'
bounding box is 14.5 % of the image, at most 44.5 %), yet POV-Ray traces every pixel, so
those frames cost as much as if the sun lit it all.  POV-Ray renders a part of the image on
request (``Start_Column`` .. ``End_Row``, the rest black; :func:`povsky.bake.baker
.window_ini`), and the pixels it renders are the same as in a whole render (each pixel is
traced on its own: no antialiasing, no jitter, no radiosity).

Which part: the pilot's beam check (:func:`povsky.bake.sunpilot.visibility_light`, the beam
and the sun's disc drawn :data:`~povsky.bake.sunpilot.DARK_DISC_DEG` wide, at 1/
:data:`~povsky.bake.sunpilot.DARK_SCALE` size) shows where each candidate sun's light lands.
A frame between candidates ``j`` and ``j + 1`` renders the bounding box of what the
candidates ``j - 1`` .. ``j + 2`` light (:data:`NEIGHBOURS` on each side: the patch moves
between them) and the pilot's direct sun of the frame midway between ``j`` and ``j + 1``
lights (``between``), widened by :data:`MARGIN` pilot pixels, and the whole image when that box is
most of it (:data:`WHOLE_SHARE`) or when none of them lights anything.  The sun's own disc,
seen through a window, is no candidate's light where it is at a frame between them, so the
window also holds every pixel the pilot's escape pass (:mod:`povsky.bake.escape`) shows
seeing the sky within :data:`DISC_REACH_DEG` of any of the interval's suns (widened the same).

The limit is the pilot's: light that falls where none of those four candidates' beams fall,
and narrower than a pilot pixel (:data:`~povsky.bake.sunpilot.DARK_SCALE` image pixels), is
not seen -- as a frame between two dark candidates is taken for dark
(:func:`povsky.bake.sunpilot.frames_between_dark`).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["DISC_REACH_DEG", "MARGIN", "NEIGHBOURS", "WHOLE_SHARE", "frame_windows", "lit_box",
           "sun_seen_box", "window_share"]

#: Pilot pixels added on each side of the lit box.
MARGIN = 2
#: Candidates on each side of a frame's interval whose light its window includes.
NEIGHBOURS = 1
#: A window covering at least this share of the image renders the whole image instead.
WHOLE_SHARE = 0.8
#: Sky seen within this angle (deg) of a frame's sun may show its disc (0.27 deg in radius):
#: the rest is the pilot pixels' own span, a few degrees at 40 pixels across.
DISC_REACH_DEG = 6.0

Box = tuple[int, int, int, int]


def lit_box(image: np.ndarray) -> Box | None:
    """``(x0, y0, x1, y1)`` (half-open) of the pixels of ``image`` (h, w[, 3]) above 0, or
    None when it is black."""
    lit = np.asarray(image)
    if lit.ndim == 3:
        lit = lit.max(axis=2)
    ys, xs = np.nonzero(lit > 0)
    if ys.size == 0:
        return None
    return int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1


def sun_seen_box(direction: np.ndarray, throughput: np.ndarray, suns: np.ndarray,
                 reach_deg: float = DISC_REACH_DEG) -> Box | None:
    """The box of the pixels of the escape pass (``direction``, ``throughput``: (h, w, 3),
    :func:`povsky.pov.lights.escape_light`'s encoding) that see the sky within ``reach_deg``
    of any of ``suns`` (n, 3, math frame): where a sun's disc can show."""
    from povsky.pov.lights import ESCAPE_HALF, ESCAPE_MID

    t = np.asarray(throughput, dtype=float)
    h, w = t.shape[:2]
    seen = np.all(t > 0, axis=2)
    if not np.any(seen) or len(suns) == 0:
        return None
    d = (np.asarray(direction, dtype=float)[seen] / t[seen] - ESCAPE_MID) / ESCAPE_HALF
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    s = s / np.linalg.norm(s, axis=1, keepdims=True)
    near = np.zeros((h, w), dtype=bool)
    near[seen] = (d @ s.T).max(axis=1) >= np.cos(np.radians(reach_deg))
    return lit_box(near)


def _union(boxes: list[Box | None]) -> Box | None:
    found = [b for b in boxes if b is not None]
    if not found:
        return None
    return (min(b[0] for b in found), min(b[1] for b in found),
            max(b[2] for b in found), max(b[3] for b in found))


def _to_image(box: Box, small: tuple[int, int], size: tuple[int, int], margin: int) -> Box:
    """``box`` in the pilot's pixels (``small`` = (w, h)) widened by ``margin`` and scaled out
    to the image's pixels (``size``), rounded outwards."""
    (sw, sh), (w, h) = small, size
    x0, y0, x1, y1 = box
    return (max(0, math.floor((x0 - margin) * w / sw)), max(0, math.floor((y0 - margin) * h / sh)),
            min(w, math.ceil((x1 + margin) * w / sw)), min(h, math.ceil((y1 + margin) * h / sh)))


def frame_windows(candidates: np.ndarray, boxes: list[Box | None], small: tuple[int, int],
                  size: tuple[int, int], suns: np.ndarray, escape: tuple | None = None,
                  margin: int = MARGIN, neighbours: int = NEIGHBOURS,
                  whole: float = WHOLE_SHARE, between: tuple | None = None
                  ) -> list[Box | None]:
    """Each frame's window (None: the whole image) for the frames' ``suns`` (F, 3): the
    candidates' (sorted frame indices, first and last frame among them) lit ``boxes`` at the
    pilot's size ``small`` around the frame's interval, united with where the interval's suns'
    discs can show (``escape``: the pilot's escape pass, ``(direction, throughput)`` images,
    :func:`sun_seen_box`) and with ``between`` (``(boxes, small)``: a lit box per interval,
    or None, at that size), widened and scaled to ``size``.  Frames of one interval share
    their window, so they batch into one povray process.  Measured against whole renders of
    the bundled interior's 48 frames (320x240): without the two neighbours 15 lit pixels
    were lost on Berlin 20 March even with ``between``, 27 without it; with both none."""
    cand = np.asarray(candidates, dtype=int)
    suns = np.asarray(suns, dtype=float).reshape(-1, 3)
    n_frames = suns.shape[0]
    w, h = size
    interval = np.clip(np.searchsorted(cand, np.arange(n_frames), side="right") - 1, 0,
                       max(0, len(cand) - 2))
    per_interval: list[Box | None] = []
    for j in range(max(1, len(cand) - 1)):
        lo, hi = max(0, j - neighbours), min(len(cand), j + 2 + neighbours)
        parts = [_to_image(b, small, size, margin) for b in boxes[lo:hi] if b is not None]
        if between is not None and between[0][j] is not None:
            parts.append(_to_image(between[0][j], between[1], size, margin))
        if not parts:  # nothing lit near: whole (such frames are dark, but for a key's)
            per_interval.append(None)
            continue
        if escape is not None:
            disc = sun_seen_box(*escape, suns[interval == j])
            if disc is not None:
                parts.append(_to_image(disc, escape[1].shape[1::-1], size, margin))
        box = _union(parts)
        if (box[2] - box[0]) * (box[3] - box[1]) >= whole * w * h:
            box = None
        per_interval.append(box)
    return [per_interval[int(i)] for i in interval]


def window_share(windows: list[Box | None], size: tuple[int, int]) -> float:
    """The mean share of the image the frames' windows render (1 for the whole image)."""
    w, h = size
    if not windows:
        return 1.0
    return float(np.mean([1.0 if b is None else (b[2] - b[0]) * (b[3] - b[1]) / (w * h)
                          for b in windows]))
