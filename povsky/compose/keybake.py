"""A key-time day of a bake directory as a frame source of the one frame model.

:mod:`povsky.compose.frame` composes every frame as ``weights @ images`` plus per-frame
images, streamed by :func:`povsky.compose.outputs.still` and
:func:`~povsky.compose.outputs.animate` through tone mapping, exposure, labels, falsecolour,
EXR and the video.  A key-time day (:mod:`povsky.bake.keyplan`, composed by
:class:`povsky.compose.keytimes.KeyTimeComposer`) weighs no image per frame: its frame is a
per-pixel mix of the keys.  :class:`KeyTimeBake` is a
:class:`~povsky.compose.frame.FrameSource` whose parts have no weighted images and each frame
whole as the per-frame image (:class:`KeyTimeLayer`), so every output of a steerable bake
(exposure ``day``, labels, falsecolour, EXR in cd/m^2, the illuminance plot, progress per
frame) is the same code; what the key times cannot compose (the sky alone, a frame's own
sky) :meth:`KeyTimeBake.frame_parts` refuses.

Frames with the sun below the horizon (``keep_night``) are the lamps alone (the key times
hold no night sky).  A sun off the key times' path, or without its direct-sun render, is
refused with one line naming the fix (plan it with ``--basis steerable``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from povsky.bake.bakedir import _manifest, holds, load_bake
from povsky.bake.keyrecord import beam_colours, key_times, read_days
from povsky.compose.compositor import LUMA, sample_pixels
from povsky.compose.frame import Extras, FrameParts
from povsky.compose.keytimes import KeyTimeComposer
from povsky.daylight.frames import math_to_compass
from povsky.errors import ParameterError, PovskyError
from povsky.sky.weights import BasisSpec

__all__ = ["KeyTimeBake", "KeyTimeLayer", "KeyTimeSky", "load_frames", "load_keytime_bake"]

_FIX = "plan it with the steerable sky basis and sun keys (--basis steerable)"


@dataclass(frozen=True)
class KeyTimeSky:
    """A key-time day's sky: its model and turbidity (what
    :func:`povsky.compose.units.frame_illuminances` reads of a bake's ``spec``)."""

    sky: object
    turbidity: float


class KeyTimeBake:
    """A key-time day of a bake directory (``keytimes.json``), a
    :class:`povsky.compose.frame.FrameSource`: each frame whole from its keys."""

    kinds = ["keytimes"]
    #: the basis it composes with (:attr:`povsky.compose.frame.FrameSource.name`)
    name = basis = "keytimes"

    def __init__(self, path: str | Path, manifest: dict, suns=None) -> None:
        """The bake's day that serves ``suns`` (F, 3; None: the newest day baked)."""
        self.path = Path(path)
        self.manifest = manifest
        self.composer = KeyTimeComposer(self.path, suns)
        self.width, self.height = (int(v) for v in self.composer.data["size"])
        sky = manifest.get("sky") or {}
        turbidity = float(sky.get("turbidity",
                                  BasisSpec.__dataclass_fields__["turbidity"].default))
        self.spec = KeyTimeSky(sky=self.composer.sky, turbidity=turbidity)

    @property
    def keytimes(self):
        return self.composer.kt

    def beam_colours(self, suns, b, sky_colour: str = "none", beam=None) -> np.ndarray:
        """(F,) beam colours, or (F, 3) per channel for ``sky_colour`` ``preetham``, as
        :meth:`povsky.bake.bakedir.Bake.beam_colours` (gensky's b E_n; ``beam`` unused)."""
        s = np.asarray(suns, dtype=float).reshape(-1, 3)
        bb = np.broadcast_to(np.asarray(b, dtype=float), s.shape[:1])
        return beam_colours(s, bb, sky_colour, self.spec.sky)

    def weights_table(self, timeline, *, lamps_gain: float = 1.0,
                      sky_colour: str | None = None, sky_model: str | None = None,
                      check_only: bool = False) -> dict | None:
        """Its own weights table, per tile and key
        (:func:`povsky.compose.keyweights.keytime_weights_table`; ``povsky weights``);
        ``check_only``: the request's refusals alone (before rendering for it), None."""
        from povsky.compose.keyweights import keytime_weights_table

        return keytime_weights_table(self, timeline, lamps_gain=lamps_gain,
                                     sky_colour=sky_colour, sky_model=sky_model,
                                     check_only=check_only)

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

    def frame_parts(self, suns, b, *, lamps_gain: float = 1.0, sky_colour: str = "none",
                    skies=None, with_sun: bool = True, exact_sky: bool = True,
                    beam=None) -> FrameParts:
        """Frames ``suns``/``b`` whole as the per-frame images (:class:`KeyTimeLayer`), no
        image weighted per frame; the sky alone and a frame's own sky are refused (the keys
        hold the sun's bounced light of the bake's own sky)."""
        if not with_sun:
            raise ParameterError("with_sun", f"{self.path} holds key times, whose keys hold "
                                 "the sun's bounced light: they cannot compose the sky alone; "
                                 "bake the scene with --basis steerable for that")
        if skies is not None or beam is not None:
            raise ParameterError("sky_model", f"{self.path} holds key times of the bake's own "
                                 "sky: a frame's own sky (--sky-model, a weather file) needs "
                                 "the steerable basis; bake the scene with --basis steerable")
        suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        layer = KeyTimeLayer(self, suns, b, lamps_gain, exact_sky, sky_colour)
        share = layer.share
        return FrameParts(
            basis=np.zeros((0, self.width * self.height * 3), dtype=np.float32),
            weights=np.zeros((suns.shape[0], 0), dtype=np.float32), extras=Extras(layer),
            sun=True, beam_colours=layer.colours, exact_sky=share > 0,
            exact_sky_pixels=round(share, 4), info={"basis": self.name})


def load_keytime_bake(path: str | Path, suns=None) -> KeyTimeBake | None:
    """The directory's :class:`KeyTimeBake` when it holds key-time days (its
    ``keytimes.json``, :func:`povsky.bake.bakedir.holds`, whatever the manifest's ``basis``
    says): its day that serves ``suns`` (F, 3; None: the newest day baked into it).  None
    when it holds no day, or when it also holds a steerable basis and no day's key times
    cover the suns above the horizon (the steerable basis composes them:
    :func:`povsky.bake.bakedir.load_bake`).  An unreadable ``keytimes.json`` of a directory
    with no steerable basis is a PovskyError naming it."""
    bdir, manifest = _manifest.read(path)
    held = holds(bdir)
    if not held["keytime_days"]:
        if held["keytimes_problem"] and not held["steerable"]:
            raise PovskyError(held["keytimes_problem"])
        return None
    if suns is not None and held["steerable"]:
        s = np.asarray(suns, dtype=float).reshape(-1, 3)
        up = s[s[:, 2] > 0]
        if len(up) and not any(np.all(key_times(day).covers(up))
                               for day in read_days(bdir)):
            return None
    return KeyTimeBake(bdir, manifest, suns)


def load_frames(path: str | Path, suns=None, *, keytimes: bool = True):
    """What composes frames ``suns`` (F, 3; None: any) from a bake directory -- the one
    loader of every command: its key-time day serving them (:func:`load_keytime_bake`;
    not looked at with ``keytimes=False``), else its steerable
    :class:`~povsky.bake.bakedir.Bake` (:func:`~povsky.bake.bakedir.load_bake`, which says
    what is wrong with a directory that holds neither)."""
    if keytimes and (found := load_keytime_bake(path, suns)) is not None:
        return found
    return load_bake(path)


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
