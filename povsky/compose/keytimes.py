"""Composing a day from key times (:mod:`povsky.bake.keytimes`): weighted sums, no renders.

Per frame f (sun ``s_f``, cloudiness ``b_f``, in the sky's units; ``w_fj`` per pixel, the
tiles' fitted weights blended, :mod:`povsky.bake.tileweights`)::

    frame_f = b_f sum_j w_fj (G_j - C_j D_j) + overcast_f O + C_f D_f + lamps
              + t(p) L2(d_p) (clear_f L3(d_p . s_f) - b_f sum_j w_fj clear_j L3(d_p . s_j))

the last line at the pixels that see the sky (the escape pass, :mod:`povsky.compose.exactsky`):
each key's own seen sky (the exact CIE sky of its time, b = 1) replaced by the frame's.  The
sun's disc of a key cancels in ``G_j - C_j D_j``; the frame's own is in ``D_f``.  Grey (the
``--sky-colour none`` model): the key images are rendered with the white sky and sun.

In colour (``sky_colour="preetham"``, the plan's choice, read from ``keytimes.json``) the
keys are the coloured direct renders (Preetham's sky, the sun in its own colour), every
product above is per channel: ``w_fjc`` fitted per channel, ``C_j`` and ``C_f`` the beam's
RGB (:func:`povsky.bake.keytimes.beam_colours`), the seen skies ``clear L2 L3 g_c`` in
Preetham's colour of each one's own sun (:func:`povsky.compose.exactsky.clear_sky_seen`, the
colour compose's formula); the overcast image stays neutral (grey).

Streaming: the keys' images are read once (:class:`KeyTimeComposer`); :meth:`frames` on any
chunk of suns reads only those frames' direct-sun images.
"""

from __future__ import annotations

from collections import deque
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from povsky.bake.bakedir import read_checked_image
from povsky.bake.keyrecord import KEYTIMES_FILE, beam_colours, read_keytimes, times_beam
from povsky.bake.tileweights import (
    channel_planes,
    composite,
    composite_rgb,
    tile_axes,
    weight_maps,
)
from povsky.compose.exactsky import clear_sky_seen, decode_escape
from povsky.daylight.frames import math_to_compass
from povsky.daylight.sunpath import find_directions
from povsky.errors import ParameterError, PovskyError
from povsky.sky.colour import check_sky_colour
from povsky.sky.models import gradation, indicatrix, parse_sky_model
from povsky.sky.scales import DEFAULT_TURBIDITY, sky_scales

__all__ = ["COMPOSE_THREADS", "KeyTimeComposer"]

#: Threads composing frames ahead of the one yielded: measured on 2 cores, 48 coloured
#: frames of the interior at 320x240 (see :meth:`KeyTimeComposer.frames`).
COMPOSE_THREADS = 2
#: What to do about a key-time image that is missing or not the one rendered.
_REBAKE = ("bake the key times again (povsky bake / animate SCENE.pov --date ... into the "
           "same --out renders what is missing or changed)")


class KeyTimeComposer:
    """A bake directory's key times, ready to compose frames (grey or in the colour they
    were planned in)."""

    def __init__(self, directory: str | Path, suns=None) -> None:
        """The key times of the directory's day that serves ``suns`` (F, 3; None: the newest
        day baked, :func:`povsky.bake.keyrecord.pick_day`)."""
        self.directory = Path(directory)
        self.data, self.kt = read_keytimes(self.directory, suns)
        self.sky = parse_sky_model(str(self.data["sky"]))
        self.sky_colour = self.kt.sky_colour
        self.coloured = self.sky_colour != "none"
        self.turbidity = (float(self.data.get("turbidity", DEFAULT_TURBIDITY))
                          if self.coloured else None)
        keys = self.data["keys"]
        self.key_beams = np.array([k["beam"] for k in keys], dtype=float)  # (K,) or (K, 3)
        self.key_suns = self.kt.key_suns
        # R_j = G_j - C_j D_j, (K, P*3)
        total = np.stack([self._read(k["total"]) for k in keys])
        direct = np.stack([self._read(k["direct"]) for k in keys])
        bounced = (total - times_beam(direct, self.key_beams)).astype(np.float32)
        self.n_values = bounced.shape[1]
        # grey: (K, P*3); colour: contiguous channel planes (3, K, P)
        self.bounced = channel_planes(bounced) if self.coloured else bounced
        self.overcast = (self._read(self.data["overcast"], np.float32)
                         if self.data.get("overcast") else None)
        self.lamps = self._read(self.data["lamps"], np.float32) if self.data.get("lamps") else None
        self._direct = self.data["direct"]
        self._direct_suns = np.asarray([e["direction"] for e in self._direct],
                                       dtype=float).reshape(-1, 3)
        self._dark_suns = np.asarray(self.data.get("dark") or [], dtype=float).reshape(-1, 3)
        width, height = (int(v) for v in self.data["size"])
        self.axes = tile_axes(width, height, self.kt.tiles)
        esc = self.data.get("escape") or {}
        self.index = np.zeros(0, dtype=int)
        if esc.get("sees_sky"):
            direction = self._read(esc["direction"]).reshape(-1, 3)
            throughput = self._read(esc["throughput"]).reshape(-1, 3)
            self.index, self.d, self.t = decode_escape(direction, throughput)
            self.l2 = gradation(self.sky, self.d[:, 2])
            key_clear, _ = sky_scales(self.sky, self.key_suns, 1.0)
            # each key's own seen sky at the sky pixels, per unit throughput: (M, K) grey,
            # (M, K, 3) in its own Preetham colour
            if self.coloured:
                self.key_seen = np.stack(
                    [clear_sky_seen(self.sky, self.d, self.l2, s, float(c), self.turbidity)
                     for s, c in zip(self.key_suns, key_clear, strict=True)], axis=1)
            else:
                self.key_seen = (self.l2[:, None] * key_clear[None, :] * indicatrix(
                    self.sky, np.clip(self.d @ self.key_suns.T, -1, 1)))

    def _read(self, entry: dict, dtype=np.float64) -> np.ndarray:
        """A key-time image, through the steerable images' hash-checked reader (its recorded
        ``pixel_sha256``, this day's size, finite pixels)."""
        path = self.directory / entry["file"]
        if not path.is_file():
            raise PovskyError(f"{path}: a key-time image is missing; {_REBAKE}")
        width, height = (int(v) for v in self.data["size"])
        img = read_checked_image(path, label="key-time image", what="key-time image",
                                 pixel_sha256=entry.get("pixel_sha256"),
                                 size=(width, height),
                                 record=self.directory / KEYTIMES_FILE, fix=_REBAKE)
        return img.astype(dtype, copy=False)

    def covers(self, suns) -> np.ndarray:
        """(F,) bool: frames the key times serve (the others fall back to the steerable
        sky basis and the sun keys of a normal plan)."""
        return self.kt.covers(suns)

    def direct(self, sun) -> np.ndarray | None:
        """The frame's radiosity-off direct-sun image (unit white beam); None for a dark
        frame (its beam lights nothing the camera sees)."""
        s = np.asarray(sun, dtype=float).reshape(1, 3)
        j = int(find_directions(self._direct_suns, s)[0])
        if j < 0 and self._dark_suns.size and find_directions(self._dark_suns, s)[0] >= 0:
            return None
        if j < 0:
            raise PovskyError("this sun has no direct-sun render in the key-time bake: bake "
                              "the key times for this request")
        return self._read(self._direct[j], np.float32)

    def frames(self, suns, b=1.0, lamps_gain: float = 1.0, exact_sky: bool = True,
               sky_colour: str | None = None, check: bool = True):
        """Yield each frame (P*3,) float32, linear RGB, for ``suns`` (F, 3) and cloudiness
        ``b`` (a number or (F,)); any chunk of a day's suns, in any order.

        ``sky_colour``: None for the bake's (``keytimes.json``); another is refused (the
        keys and weights are the plan's colour)."""
        if sky_colour is not None and check_sky_colour(sky_colour) != self.sky_colour:
            raise ParameterError("sky_colour", f"these key times were baked with sky colour "
                                 f"{self.sky_colour!r}, not {sky_colour!r}: plan and bake them "
                                 f"with {{sky_colour}} {sky_colour}", refs=("sky_colour",))
        suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        bb = np.broadcast_to(np.asarray(b, dtype=float), (suns.shape[0],))
        if check and not np.all(covered := self.covers(suns)):
            bad = int(np.nonzero(~covered)[0][0])
            az, el = math_to_compass(suns[bad])
            raise PovskyError(
                f"frame {bad + 1} (sun az {float(az):.1f}, el {float(el):.1f}) lies off the key "
                "times' path: plan it with the steerable sky and sun keys (povsky plan / "
                "still without key times), which cover any sun")
        w = self.kt.weights(suns)  # (F, K, ny, nx) or (F, 3, K, ny, nx)
        clear, over = sky_scales(self.sky, suns, bb)
        beams = beam_colours(suns, bb, self.sky_colour, self.sky)  # (F,) or (F, 3)

        def frame(i: int) -> np.ndarray:
            return self._frame(w[i], suns[i], float(bb[i]), float(clear[i]), float(over[i]),
                               beams[i], i, lamps_gain, exact_sky)

        if suns.shape[0] < 2 or COMPOSE_THREADS < 2:
            for i in range(suns.shape[0]):
                yield frame(i)
            return
        # frames composed ahead in threads (numpy lets go of the GIL in its loops), at most
        # COMPOSE_THREADS + 1 in memory, yielded in order
        with ThreadPoolExecutor(COMPOSE_THREADS, thread_name_prefix="compose") as pool:
            ahead: deque = deque()
            try:
                for i in range(suns.shape[0]):
                    ahead.append(pool.submit(frame, i))
                    if len(ahead) > COMPOSE_THREADS:
                        yield ahead.popleft().result()
                while ahead:
                    yield ahead.popleft().result()
            finally:
                for future in ahead:
                    future.cancel()

    def _frame(self, w, sun, b: float, clear: float, over: float, beam, i: int,
               lamps_gain: float, exact_sky: bool) -> np.ndarray:
        """One frame (P*3,) float32: the keys' bounce at weights ``w``, the overcast image,
        the lamps, the beam, the exact seen sky (``i``: its index, for messages)."""
        maps = weight_maps(w, self.axes, np.float32)  # ([3,] K, H*W)
        add = composite_rgb if self.coloured else composite
        out = add(self.bounced, maps)
        out *= np.float32(b)
        if self.overcast is not None:
            out += np.float32(over) * self.overcast
        elif over > 0:
            raise PovskyError(
                f"frame {i + 1} has b = {b:g} < 1, but {self.directory} has no overcast "
                "image yet (its day was baked clear): povsky still / animate on it with "
                "--cloudiness below 1 and the sun renders it into the bake once, or "
                "compose at --cloudiness 1")
        if self.lamps is not None and lamps_gain:
            out += np.float32(lamps_gain) * self.lamps
        if np.any(beam > 0) and (d := self.direct(sun)) is not None:
            if self.coloured:
                out.reshape(-1, 3)[:] += beam.astype(np.float32) * d.reshape(-1, 3)
            else:
                out += np.float32(beam) * d
        if exact_sky and self.index.size:
            want = clear_sky_seen(self.sky, self.d, self.l2, sun, clear, self.turbidity)
            img = out.reshape(-1, 3)
            if self.coloured:
                have = b * np.einsum("mkc,ckm->mc", self.key_seen, maps[:, :, self.index])
                img[self.index] += self.t * (want - have)
            else:
                have = b * np.einsum("mk,km->m", self.key_seen, maps[:, self.index])
                img[self.index] += self.t * (want - have)[:, None]
        return out
