"""A key-time bake directory composed through the same outputs as a steerable one.

:func:`povsky.compose.outputs.still` and :func:`~povsky.compose.outputs.animate` compose
``weights @ basis`` plus per-frame images (the direct sun, the exact seen sky) and stream
them through tone mapping, exposure, labels, falsecolour, EXR and the video.  A key-time bake
(:mod:`povsky.bake.keyplan`, composed by :class:`povsky.compose.keytimes.KeyTimeComposer`)
has no steerable basis: its frame is a per-pixel mix of the keys.  :class:`KeyTimeBake`
stands in for :class:`povsky.bake.bakedir.Bake` there: its "basis" is one zero row and the
whole frame comes from :class:`KeyTimeLayer` as the per-frame image, so every output of a
steerable bake (exposure ``day``, labels, falsecolour, EXR in cd/m^2, the illuminance plot,
progress per frame) is the same code.

Frames with the sun below the horizon (``keep_night``) are the lamps alone (the key times
hold no night sky).  A sun off the key times' path, or without its direct-sun render, is
refused with one line naming the fix (plan it with ``--basis steerable``).
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np

from povsky.bake.bakedir import _manifest
from povsky.bake.keyrecord import beam_colours
from povsky.compose.compositor import LUMA, sample_pixels
from povsky.compose.keytimes import KeyTimeComposer
from povsky.daylight.frames import math_to_compass
from povsky.errors import ParameterError, PovskyError
from povsky.sky.weights import BasisSpec

__all__ = ["KeyTimeBake", "KeyTimeLayer", "load_keytime_bake"]

_FIX = "plan it with the steerable sky basis and sun keys (--basis steerable)"


class KeyTimeBake:
    """A key-time bake directory (``manifest.json`` with ``"basis": "keytimes"``)."""

    kinds = ["keytimes"]
    planned = False
    sun = None  # no steerable sun pass: the layer is :class:`KeyTimeLayer`
    basis = "keytimes"

    def __init__(self, path: str | Path, manifest: dict, suns=None) -> None:
        """The bake's day that serves ``suns`` (F, 3; None: the newest day baked)."""
        self.path = Path(path)
        self.manifest = manifest
        self.composer = KeyTimeComposer(self.path, suns)
        self.width, self.height = (int(v) for v in self.composer.data["size"])
        sky = manifest.get("sky") or {}
        turbidity = float(sky.get("turbidity",
                                  BasisSpec.__dataclass_fields__["turbidity"].default))
        #: what :func:`povsky.compose.units.frame_illuminances` reads of a bake
        self.spec = SimpleNamespace(sky=self.composer.sky, turbidity=turbidity)
        self.images: list[dict] = []

    @property
    def keytimes(self):
        return self.composer.kt

    def load_basis(self) -> np.ndarray:
        """One zero row: the frames are all :class:`KeyTimeLayer`'s."""
        return np.zeros((1, self.width * self.height * 3), dtype=np.float32)

    def load_escape(self):
        return None  # the key-time compositor puts the exact sky in itself

    def load_constant(self):
        return None  # key times refuse scenes with a constant layer

    def beam_colours(self, suns, b, sky_colour: str = "none", beam=None) -> np.ndarray:
        """(F,) beam colours, or (F, 3) per channel for ``sky_colour`` ``preetham``, as
        :meth:`povsky.bake.bakedir.Bake.beam_colours` (gensky's b E_n; ``beam`` unused)."""
        s = np.asarray(suns, dtype=float).reshape(-1, 3)
        bb = np.broadcast_to(np.asarray(b, dtype=float), s.shape[:1])
        return beam_colours(s, bb, sky_colour, self.spec.sky)

    def uncovered(self, suns) -> str | None:
        """One line about the first sun (F, 3) the key times cannot compose, or None."""
        s = np.asarray(suns, dtype=float).reshape(-1, 3)
        up = s[:, 2] > 0
        bad = np.nonzero(up & ~self.composer.covers(s))[0] if np.any(up) else []
        if len(bad):
            az, el = math_to_compass(s[bad[0]])
            return (f"{self.path}: the sun at az {float(az):.1f}, el {float(el):.1f} lies off "
                    f"the key times' path (this bake's day): {_FIX}")
        return None


def load_keytime_bake(path: str | Path, suns=None) -> KeyTimeBake | None:
    """The directory's :class:`KeyTimeBake` when its manifest says it holds key times: its
    day that serves ``suns`` (F, 3; None: the newest day baked into it)."""
    bdir, manifest = _manifest.read(path)
    if manifest.get("basis") != "keytimes":
        return None
    return KeyTimeBake(bdir, manifest, suns)


def _colour_kw(composer: KeyTimeComposer, sky_colour: str) -> dict:
    """The compositor's ``sky_colour``: the bake's own colour, or a clear refusal."""
    if sky_colour != composer.sky_colour:
        raise ParameterError("sky_colour", f"{composer.directory} holds key times baked with "
                             f"sky colour {composer.sky_colour!r}, not {sky_colour!r}: compose "
                             f"them with {{sky_colour}} {composer.sky_colour}, or bake the "
                             f"scene again with {{sky_colour}} {sky_colour}",
                             refs=("sky_colour",))
    return {"sky_colour": sky_colour}


class KeyTimeLayer:
    """Each frame of a key-time bake, whole, as the per-frame image of the outputs."""

    #: Composed frames up to this many bytes in all are kept after their first use (the
    #: exposure pass reads every frame once, the video again).
    MEMORY_BUDGET = 512 * 2**20

    def __init__(self, bake: KeyTimeBake, suns, b, lamps_gain: float = 1.0,
                 exact_sky: bool = True, sky_colour: str = "none") -> None:
        self.bake = bake
        self.composer = bake.composer
        self.suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        self.b = np.broadcast_to(np.asarray(b, dtype=float), self.suns.shape[:1]).copy()
        self.up = self.suns[:, 2] > 0
        if (text := bake.uncovered(self.suns)) is not None:
            raise PovskyError(text)
        self.lamps_gain = float(lamps_gain)
        self.exact_sky = bool(exact_sky)
        self._colour = _colour_kw(self.composer, sky_colour)
        self.colours = bake.beam_colours(self.suns, self.b, sky_colour)
        lit = np.reshape(self.colours, (self.suns.shape[0], -1)).max(axis=1) > 0
        for i in np.nonzero(self.up & lit)[0]:  # every direct sun is there
            try:
                self.composer.direct(self.suns[i])
            except PovskyError:
                az, el = math_to_compass(self.suns[i])
                raise PovskyError(
                    f"{bake.path}: the sun at az {float(az):.1f}, el {float(el):.1f} has no "
                    "direct-sun render in this key-time bake (it is not one of the day's "
                    f"frames): compose a frame of the baked day, or {_FIX}") from None
        self.size = bake.width * bake.height * 3
        self._keep = self.suns.shape[0] * self.size * 4 <= self.MEMORY_BUDGET
        self._cache: dict[int, np.ndarray] = {}

    @property
    def share(self) -> float:
        """The share of pixels whose seen sky is made exact."""
        n = self.composer.index.size if self.exact_sky else 0
        return n / max(1, self.bake.width * self.bake.height)

    def _night(self) -> np.ndarray:
        out = np.zeros(self.size, dtype=np.float32)
        if self.composer.lamps is not None and self.lamps_gain:
            out += np.float32(self.lamps_gain) * self.composer.lamps
        return out

    def extra(self, first: int, m: int) -> np.ndarray:
        """Frames first..first+m (m, P*3) float32."""
        todo = [i for i in range(first, first + m) if i not in self._cache]
        fresh: dict[int, np.ndarray] = {}
        lit = [i for i in todo if self.up[i]]
        if lit:
            frames = self.composer.frames(self.suns[lit], self.b[lit], self.lamps_gain,
                                          self.exact_sky, check=False, **self._colour)
            for i, img in zip(lit, frames, strict=True):
                fresh[i] = np.asarray(img, dtype=np.float32)
        for i in todo:
            if not self.up[i]:
                fresh[i] = self._night()
        if self._keep:
            self._cache.update(fresh)
        return np.stack([self._cache[i] if i in self._cache else fresh[i]
                         for i in range(first, first + m)])

    def frame(self, i: int) -> np.ndarray:
        return self.extra(i, 1)[0]

    def samples(self, n_samples: int = 16384) -> np.ndarray:
        """Luminance of every frame at :func:`sample_pixels`' pixels, (F, S)."""
        n_pix = self.bake.width * self.bake.height
        pix = sample_pixels(n_pix, n_samples)
        out = np.zeros((self.suns.shape[0], pix.size), dtype=np.float32)
        for i in range(self.suns.shape[0]):
            out[i] = self.frame(i).reshape(n_pix, 3)[pix] @ LUMA
        return out
