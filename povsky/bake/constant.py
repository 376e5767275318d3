"""The constant layer: the glow of the scene's fog and emitting media, once per frame.

Fog blends ``fog colour x (1 - T) + object x T`` and emitting media add their glow, so the
sky, sun and lamps layers render with the fog's colour black and media emission 0 (the fog
still attenuates their light: :data:`povsky.pov.rewrite.LAYERS`), and one more image, every
light off and the sky black, holds the glow; the compositor adds it with weight 1 to every
frame (:mod:`povsky.compose.constant`).  It is a radiosity render like the basis images, so
whatever light the glow spreads by radiosity is in it too.  Scenes without fog or emitting
media have none.
"""

from __future__ import annotations

from povsky.bake.baker import ensure_images
from povsky.bake.context import BakeContext, constant_lights
from povsky.pov.runner import JobRunner

__all__ = ["bake_constant"]

_RECORD_KEYS = ("key", "file", "sha256", "pixel_sha256", "seconds")


def bake_constant(ctx: BakeContext, runner: JobRunner | None = None
                  ) -> tuple[dict | None, dict | None]:
    """Render the constant layer if the scene has one and it is missing; return the manifest's
    ``constant`` section (None without fog or emitting media) and the timings."""
    lights = constant_lights(ctx)
    if not lights:
        return None, None
    (record,), timings = ensure_images(ctx, lights, runner, what="constant layer (fog, media)")
    return {k: record[k] for k in _RECORD_KEYS} | {"what": "fog and media glow"}, timings
