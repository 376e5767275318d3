"""The escape pass: where camera rays reach the sky, so the composite can show the exact sky.

The steerable basis lights the scene with the polynomial sky (eq. 11), whose smoothing of the
CIE sky's circumsolar peak is plainest where the camera sees the sky itself: through windows,
in mirrors, through glass.  There a pixel is just the sky function at the ray's escape
direction times the path's throughput, so two radiosity-off renders per bake hold all the
compositor needs to put the *exact* sky there for any sun (:mod:`povsky.compose.exactsky`):

* ``throughput``: a white sky, no lights, no ambient: each pixel holds the throughput of its
  escaping paths (1 for open sky, a mirror's or glass's colour, 0 on every surface);
* ``direction``: the sky's colour encodes the direction, ``t_c (0.5 + 0.45 d_c)`` per channel
  (:func:`povsky.pov.lights.escape_light`), so ``d_c = (direction_c / t_c - 0.5) / 0.45``.

Both render in one povray process (animation frames), about one second in all.  A scene
whose camera sees no sky at all (every throughput pixel 0) records ``"sees_sky": false`` and
the compositor leaves the correction out.
"""

from __future__ import annotations

import numpy as np

from povsky.bake.baker import ensure_images
from povsky.bake.context import BakeContext
from povsky.images import read_exr
from povsky.pov.lights import escape_light
from povsky.pov.runner import JobRunner

__all__ = ["bake_escape", "escape_lights", "escape_section"]

_RECORD_KEYS = ("key", "file", "sha256", "pixel_sha256", "seconds")


def escape_lights() -> list:
    """The two escape renders: direction, throughput."""
    return [escape_light("direction"), escape_light("throughput")]


def bake_escape(ctx: BakeContext, runner: JobRunner | None = None) -> tuple[dict, dict]:
    """Render the escape pass if missing; return the manifest's ``escape`` section, timings."""
    records, timings = ensure_images(ctx, escape_lights(), runner,
                                     what="escape pass (sky seen directly)",
                                     frames_per_process=2)
    return escape_section(ctx, records), timings


def escape_section(ctx: BakeContext, records: list[dict]) -> dict:
    """The manifest's ``escape`` section from the pass's rendered records (direction,
    throughput)."""
    direction, throughput = records
    t = read_exr(ctx.directory / throughput["file"])
    seen = t.max(axis=-1) > 0
    return {
        "encoding": {"mid": 0.5, "half": 0.45, "frame": "math (east, north, up)"},
        "direction": {k: direction[k] for k in _RECORD_KEYS},
        "throughput": {k: throughput[k] for k in _RECORD_KEYS},
        "sees_sky": bool(np.any(seen)),
        "sky_pixel_share": float(np.mean(seen)),
    }
