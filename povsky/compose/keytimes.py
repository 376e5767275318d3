"""Composing a day from key times (:mod:`povsky.bake.keytimes`): weighted sums, no renders.

Per frame f (sun ``s_f``, cloudiness ``b_f``, in the sky's units; ``w_fj`` per pixel, the
tiles' fitted weights blended, :mod:`povsky.bake.tileweights`)::

    frame_f = b_f sum_j w_fj (G_j - C_j D_j) + overcast_f O + C_f D_f + lamps
              + t(p) L2(d_p) (clear_f L3(d_p . s_f) - b_f sum_j w_fj clear_j L3(d_p . s_j))

the last line at the pixels that see the sky (the escape pass, :mod:`povsky.compose.exactsky`):
each key's own seen sky (the exact CIE sky of its time, b = 1) replaced by the frame's.  The
sun's disc of a key cancels in ``G_j - C_j D_j``; the frame's own is in ``D_f``.  Grey (the
``--sky-colour none`` model): the key images are rendered with the white sky and sun.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from povsky.bake.keyrecord import read_keytimes
from povsky.bake.tileweights import composite, tile_axes, weight_maps
from povsky.compose.exactsky import decode_escape
from povsky.daylight.frames import math_to_compass
from povsky.daylight.photometry import beam_colour
from povsky.daylight.sunpath import find_directions
from povsky.errors import PovskyError
from povsky.images import read_exr
from povsky.sky.models import gradation, indicatrix, parse_sky_model
from povsky.sky.scales import sky_scales

__all__ = ["KeyTimeComposer"]


class KeyTimeComposer:
    """A bake directory's key times, ready to compose frames."""

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self.data, self.kt = read_keytimes(self.directory)
        self.sky = parse_sky_model(str(self.data["sky"]))
        keys = self.data["keys"]
        self.key_beams = np.array([k["beam"] for k in keys], dtype=float)
        self.key_suns = self.kt.key_suns
        # R_j = G_j - C_j D_j, (K, P*3)
        self.bounced = np.stack([self._read(k["total"]) - b * self._read(k["direct"])
                                 for k, b in zip(keys, self.key_beams, strict=True)]
                                ).astype(np.float32)
        self.n_values = self.bounced.shape[1]
        self.overcast = (self._read(self.data["overcast"], np.float32)
                         if self.data.get("overcast") else None)
        self.lamps = self._read(self.data["lamps"], np.float32) if self.data.get("lamps") else None
        self._direct = self.data["direct"]
        esc = self.data.get("escape") or {}
        self.index = np.zeros(0, dtype=int)
        if esc.get("sees_sky"):
            direction = self._read(esc["direction"]).reshape(-1, 3)
            throughput = self._read(esc["throughput"]).reshape(-1, 3)
            self.index, self.d, self.t = decode_escape(direction, throughput)
            self.l2 = gradation(self.sky, self.d[:, 2])
            key_clear, _ = sky_scales(self.sky, self.key_suns, 1.0)
            # (M, K): each key's own seen sky at the sky pixels, per unit throughput
            self.key_seen = (self.l2[:, None] * key_clear[None, :]
                             * indicatrix(self.sky, np.clip(self.d @ self.key_suns.T, -1, 1)))

    def _read(self, entry: dict, dtype=np.float64) -> np.ndarray:
        path = self.directory / entry["file"]
        if not path.is_file():
            raise PovskyError(f"{path}: a key-time image is missing; bake the key times again")
        return read_exr(path).reshape(-1).astype(dtype, copy=False)

    def covers(self, suns) -> np.ndarray:
        """(F,) bool: frames the key times serve (the others fall back to the steerable
        sky basis and the sun keys of a normal plan)."""
        return self.kt.covers(suns)

    def direct(self, sun) -> np.ndarray | None:
        """The frame's radiosity-off direct-sun image (unit beam); None for a dark frame
        (its beam lights nothing the camera sees)."""
        known = [e["direction"] for e in self._direct]
        s = np.asarray(sun, dtype=float).reshape(1, 3)
        j = int(find_directions(known, s)[0])
        if j < 0 and self.data.get("dark") and find_directions(self.data["dark"], s)[0] >= 0:
            return None
        if j < 0:
            raise PovskyError("this sun has no direct-sun render in the key-time bake: bake "
                              "the key times for this request")
        return self._read(self._direct[j], np.float32)

    def frames(self, suns, b=1.0, lamps_gain: float = 1.0, exact_sky: bool = True,
               check: bool = True):
        """Yield each frame (P*3,) float32 for ``suns`` (F, 3) and cloudiness ``b``."""
        suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        bb = np.broadcast_to(np.asarray(b, dtype=float), (suns.shape[0],))
        if check and not np.all(self.covers(suns)):
            bad = int(np.nonzero(~self.covers(suns))[0][0])
            az, el = math_to_compass(suns[bad])
            raise PovskyError(
                f"frame {bad + 1} (sun az {float(az):.1f}, el {float(el):.1f}) lies off the key "
                "times' path: plan it with the steerable sky and sun keys (povsky plan / "
                "still without key times), which cover any sun")
        w = self.kt.weights(suns)  # (F, K, ny, nx)
        width, height = (int(v) for v in self.data["size"])
        axes = tile_axes(width, height, self.kt.tiles)
        clear, over = sky_scales(self.sky, suns, bb)
        _, el = math_to_compass(suns)
        beams = np.atleast_1d(beam_colour(el, bb))
        for i in range(suns.shape[0]):
            maps = weight_maps(w[i], axes).astype(np.float32)  # (K, H*W)
            out = composite(self.bounced, maps)
            out *= np.float32(bb[i])
            if self.overcast is not None:
                out += np.float32(over[i]) * self.overcast
            elif over[i] > 0:
                raise PovskyError(
                    f"frame {i + 1} has b = {bb[i]:g} < 1, but this key-time bake has no "
                    "overcast image (its request was clear): bake the key times with the "
                    "overcast image (bake_keytimes(..., overcast=True)) or compose at b = 1")
            if self.lamps is not None and lamps_gain:
                out += np.float32(lamps_gain) * self.lamps
            if beams[i] > 0 and (d := self.direct(suns[i])) is not None:
                out += np.float32(beams[i]) * d
            if exact_sky and self.index.size:
                cos = np.clip(self.d @ suns[i], -1.0, 1.0)
                want = clear[i] * self.l2 * indicatrix(self.sky, cos)
                have = bb[i] * np.einsum("mk,km->m", self.key_seen, maps[:, self.index])
                img = out.reshape(-1, 3)
                img[self.index] += self.t * (want - have)[:, None]
            yield out
