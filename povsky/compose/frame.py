"""The frame model: what one composed frame is made of, for any bake (paper eq. 4 / eq. 12).

A frame is ``weights @ images`` plus per-frame images::

    frame_f = sum_k w_fk L_k  (the basis images, the constant layer at weight 1, the sun's
                               bounced light at its keys, joined in that order)
              + C_f D_f       (the frame's direct sun times its beam colour)
              + E_f           (the exact seen sky, :mod:`povsky.compose.exactsky`)

A :class:`FrameSource` answers :meth:`FrameSource.frame_parts` with the :class:`FrameParts`
of a set of frames: a steerable :class:`povsky.bake.bakedir.Bake` through
:class:`SteerableFrames` (:func:`frame_source`), a key-time day through
:class:`povsky.compose.keybake.KeyTimeBake` (no images weighted per frame: each frame whole
is its per-frame image).  What a source cannot compose (the sky alone of a key-time day, a
frame's own sky) it refuses there, in one place.  :func:`composite` is a frame's linear
composite (what ``still`` writes to EXR; ``animate`` streams the same through
:func:`povsky.compose.streams.linear_frames`).

For the view (:mod:`povsky.view.scene`): :func:`layer_roles` names each joined image (the
order of :attr:`FrameParts.weights`' last axis) and :func:`layer_weights` gives the weights
of each frame without reading an image.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from povsky.bake.bakedir import Bake
from povsky.compose.compositor import (
    LUMA,
    channel_matmul,
    channel_samples,
    luminance_samples,
    sample_pixels,
)
from povsky.compose.constant import join_constant
from povsky.compose.exactsky import ExactSkyLayer
from povsky.compose.streams import chunked_weights

__all__ = ["Extras", "FrameParts", "FrameSource", "SteerableFrames", "SunLayer", "composite",
           "frame_beam", "frame_source", "frame_weights", "layer_roles",
           "layer_weights"]


class SunLayer:
    """The sun's part of a set of frames: bounced-light rows (joined to the basis) and each
    frame's direct-sun image (added per frame, read when needed)."""

    #: Direct-sun images up to this many bytes in all are read once and kept.
    MEMORY_BUDGET = 512 * 2**20

    def __init__(self, bake: Bake, suns, b, sky_colour: str = "none", beam=None) -> None:
        suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        self.bake = bake
        #: (F,) beam colours, or (F, 3) per channel for a coloured sun (``beam``: each frame's
        #: direct normal illuminance, klux, e.g. a weather file's; None: gensky's b E_n)
        self.colours = bake.beam_colours(suns, b, sky_colour, beam)
        self.files = bake.direct_sun_files(suns, b, beam)
        self.weights = bake.sun_weights(suns, b, sky_colour, beam)
        self.basis = bake.load_sun_basis()
        frame_bytes = bake.width * bake.height * 3 * 4
        lit = sum(f is not None for f in self.files)
        #: weighted direct-sun images kept after their first read (the exposure samples read
        #: them all once; composing then does not read them again) while they fit the budget
        self._keep = lit * frame_bytes <= self.MEMORY_BUDGET
        self._cache: dict[int, np.ndarray] = {}

    @classmethod
    def make(cls, bake: Bake, suns, b, enabled: bool, sky_colour: str = "none", beam=None
             ) -> SunLayer | None:
        """The layer, or None when ``enabled`` is off or the bake has no sun pass."""
        return cls(bake, suns, b, sky_colour, beam) if enabled and bake.sun is not None \
            else None

    def join(self, basis: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Basis and weights (F, K) or (F, 3, K) with the bounced-light rows and columns
        appended."""
        if self.basis.shape[0] == 0:
            return basis, weights
        return (np.vstack([basis, self.basis]),
                np.concatenate([np.asarray(weights), self.weights], axis=-1))

    def direct(self, i: int) -> np.ndarray | None:
        """Frame i's direct sun, weighted by its beam colour (P,), or None."""
        if i in self._cache:
            return self._cache[i]
        img = self.bake.load_direct_sun(self.files[i])
        colour = self.colours[i]
        if img is None:
            out = None
        elif np.ndim(colour):  # per channel
            out = (img.reshape(-1, 3) * colour.astype(np.float32)).reshape(-1)
        else:
            out = img * np.float32(colour)
        if self._keep and out is not None:
            self._cache[i] = out
        return out

    def extra(self, first: int, m: int) -> np.ndarray | None:
        """Frames first..first+m's direct sun (m, P) for the compositor, None if all dark."""
        rows = [self.direct(i) for i in range(first, first + m)]
        if all(r is None for r in rows):
            return None
        size = next(r.size for r in rows if r is not None)
        return np.stack([r if r is not None else np.zeros(size, np.float32) for r in rows])

    def samples(self, n_samples: int = 16384) -> np.ndarray:
        """Luminance of every frame's direct sun at :func:`luminance_samples`' pixels, (F, S)."""
        n_pix = self.bake.width * self.bake.height
        pix = sample_pixels(n_pix, n_samples)
        out = np.zeros((len(self.files), pix.size), dtype=np.float32)
        for i in range(len(self.files)):
            img = self.direct(i)
            if img is not None:
                out[i] = img.reshape(n_pix, 3)[pix] @ LUMA
        return out


class Extras:
    """The per-frame images added to ``weights @ basis`` (the direct sun, the exact sky, a
    key-time frame whole): any layers with ``extra(first, m)`` and ``samples()``."""

    def __init__(self, *layers) -> None:
        self.layers = [layer for layer in layers if layer is not None]

    def __bool__(self) -> bool:
        return bool(self.layers)

    def extra(self, first: int, m: int) -> np.ndarray | None:
        """Frames first..first+m's per-frame images summed, (m, P*3), or None."""
        out = None
        for layer in self.layers:
            part = layer.extra(first, m)
            if part is not None:
                out = part if out is None else out + part
        return out

    def samples(self) -> np.ndarray | None:
        """Their luminance at the exposure's sample pixels, (F, S), or None."""
        parts = [layer.samples() for layer in self.layers]
        return sum(parts[1:], parts[0]) if parts else None

    def frame(self, i: int) -> np.ndarray | None:
        """Frame i's per-frame images summed (P*3,), or None."""
        part = self.extra(i, 1)
        return None if part is None else part[0]

    @property
    def callback(self):
        """``extra`` for the compositor's streams, None when there is nothing to add."""
        return self.extra if self.layers else None


@dataclass
class FrameParts:
    """A set of frames as the outputs compose them: ``weights @ basis + extras``."""

    #: (K, P*3) float32 images weighted per frame (K may be 0: a key-time day)
    basis: np.ndarray
    #: (F, K) luminance weights, or (F, 3, K) per channel
    weights: np.ndarray
    #: the per-frame images (direct sun, exact seen sky, a key-time frame whole)
    extras: Extras
    #: the sun is in the frames
    sun: bool = False
    #: (F,) or (F, 3) beam colours of the sun (None without it)
    beam_colours: np.ndarray | None = None
    #: the exact seen sky is in the frames, and the share of pixels it is exact at
    exact_sky: bool = False
    exact_sky_pixels: float = 0.0
    #: a coloured sky's fit residual per channel (F, 3), or None
    residual: np.ndarray | None = None
    #: the frames' own sky fit errors (a dict of (F,) arrays), or None
    sky_fit: dict | None = None
    #: what the source adds to a still's summary (e.g. its basis)
    info: dict = field(default_factory=dict)

    def samples(self) -> np.ndarray:
        """The images at the exposure's sample pixels: (K, S), or (3, K, S) per channel."""
        return (channel_samples(self.basis) if np.ndim(self.weights) == 3
                else luminance_samples(self.basis))


@runtime_checkable
class FrameSource(Protocol):
    """A bake that composes frames: a steerable basis or a key-time day."""

    path: Path
    width: int
    height: int
    kinds: list[str]

    @property
    def name(self) -> str:
        """The source's basis, as the summaries say it (``steerable``, ``keytimes``)."""
        ...

    def beam_colours(self, suns, b, sky_colour: str = "none", beam=None) -> np.ndarray:
        """(F,) beam colours, or (F, 3) per channel."""
        ...

    def frame_parts(self, suns, b, *, lamps_gain: float = 1.0, sky_colour: str = "none",
                    skies=None, with_sun: bool = True, exact_sky: bool = True,
                    beam=None) -> FrameParts:
        """The :class:`FrameParts` of frames ``suns`` (F, 3) at cloudiness ``b``."""
        ...


def frame_weights(bake: Bake, suns, b, lamps_gain=1.0, sky_colour: str = "none",
                  skies=None) -> tuple[np.ndarray, np.ndarray | None]:
    """The frames' image weights and, for a coloured sky, each channel's fit residual:
    ``sky_colour="none"``: (F, K) luminance weights (:meth:`Bake.weights`), residual None;
    ``"preetham"``: (F, 3, K) per channel (:meth:`Bake.colour_weights`) and (F, 3).
    ``skies`` (:class:`povsky.sky.anysky.FrameSkies`): each frame's own sky
    (:meth:`Bake.frame_sky_weights`); the residual is then the fit's errors (a dict)."""
    from povsky.sky.colour import check_sky_colour

    if skies is not None:
        return bake.frame_sky_weights(suns, b, skies, lamps_gain,
                                      colour=check_sky_colour(sky_colour) != "none")
    if check_sky_colour(sky_colour) == "none":
        return bake.weights(suns, b, lamps_gain=lamps_gain), None
    suns = np.asarray(suns, dtype=float).reshape(-1, 3)
    if bake.planned:  # the coverage check once, on every frame
        bake.check_coverage(suns, np.broadcast_to(np.asarray(b, dtype=float), suns.shape[:1]))
    # in chunks of frames: the coloured sky's fit holds a quadrature grid per frame
    return chunked_weights(lambda s, bb: bake.colour_weights(s, bb, lamps_gain=lamps_gain,
                                                              check=False), suns, b)


def frame_beam(suns, b, skies, beam):
    """Each frame's direct normal illuminance (klux) when a frame's own CIE sky is an overcast
    type (1-5: no beam, whatever b), else ``beam`` as given (None: gensky's ``b E_n``)."""
    if beam is not None or skies is None or skies.scales is not None \
            or not any(sky.overcast for sky in skies.skies):
        return beam
    from povsky.daylight.frames import math_to_compass
    from povsky.daylight.photometry import beam_normal_illuminance

    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    _, el = math_to_compass(s)
    bb = np.broadcast_to(np.asarray(b, dtype=float), s.shape[:1])
    hidden = np.array([skies.skies[int(k)].overcast for k in skies.index])
    return np.where(hidden, 0.0, beam_normal_illuminance(np.atleast_1d(el), bb))


class SteerableFrames:
    """A steerable :class:`~povsky.bake.bakedir.Bake` as a :class:`FrameSource`: its sky
    basis, constant layer, sun pass and escape pass."""

    name = "steerable"

    def __init__(self, bake: Bake) -> None:
        self.bake = bake
        self.path, self.width, self.height = bake.path, bake.width, bake.height
        self.kinds = bake.kinds

    def beam_colours(self, suns, b, sky_colour: str = "none", beam=None) -> np.ndarray:
        """:meth:`povsky.bake.bakedir.Bake.beam_colours`."""
        return self.bake.beam_colours(suns, b, sky_colour, beam)

    def frame_parts(self, suns, b, *, lamps_gain: float = 1.0, sky_colour: str = "none",
                    skies=None, with_sun: bool = True, exact_sky: bool = True,
                    beam=None) -> FrameParts:
        """The basis (sky images, the constant layer, the sun's bounced light) and weights,
        the direct sun and the exact seen sky of frames ``suns``/``b``."""
        bake = self.bake
        w, residual = frame_weights(bake, suns, b, lamps_gain, sky_colour, skies)
        image_w, sky_fit = w, None
        if skies is not None:
            sky_fit, residual = residual, None
        basis, w = join_constant(bake, bake.load_basis(), w)
        layer = SunLayer.make(bake, suns, b, with_sun, sky_colour,
                              frame_beam(suns, b, skies, beam))
        if layer is not None:
            basis, w = layer.join(basis, w)
        sky_layer = ExactSkyLayer.make(bake, suns, b, exact_sky,
                                       image_w if np.ndim(image_w) == 3 else None, skies,
                                       image_w)
        return FrameParts(
            basis=basis, weights=w, extras=Extras(layer, sky_layer), sun=layer is not None,
            beam_colours=layer.colours if layer is not None else None,
            exact_sky=sky_layer is not None,
            exact_sky_pixels=round(sky_layer.share, 4) if sky_layer is not None else 0.0,
            residual=residual, sky_fit=sky_fit)


def frame_source(bake) -> FrameSource:
    """``bake`` as a :class:`FrameSource`: a key-time day is one; a steerable
    :class:`~povsky.bake.bakedir.Bake` is wrapped in :class:`SteerableFrames`."""
    if isinstance(bake, FrameSource):
        return bake
    return SteerableFrames(bake)


def composite(parts: FrameParts, i: int) -> np.ndarray:
    """Frame i's linear composite (P*3,) float32: ``weights[i] @ basis`` plus its per-frame
    images."""
    w = parts.weights[i:i + 1].astype(np.float32)
    out = np.zeros((1, parts.basis.shape[1]), np.float32)
    img = (channel_matmul(w, parts.basis, out) if parts.basis.shape[0] else out)[0]
    if (more := parts.extras.frame(i)) is not None:
        img = img + more
    return img


def layer_roles(bake: Bake) -> list[str]:
    """The role of each image a steerable frame weighs, in :attr:`FrameParts.weights`' order:
    ``KIND:KEY`` per basis image, ``constant``, then ``sun-total:J`` and ``sun-bare:J`` per
    sun key J (:meth:`~povsky.bake.bakedir.Bake.load_sun_basis`: total renders, then bare)."""
    names = [f"{im['kind']}:{im.get('key', k)}" for k, im in enumerate(bake.images)]
    if bake.constant is not None:
        names.append("constant")
    if bake.sun is not None:
        n_keys = len(bake.sun.get("indirect", []))
        names += [f"sun-total:{j}" for j in range(n_keys)]
        names += [f"sun-bare:{j}" for j in range(n_keys)]
    return names


def layer_weights(bake: Bake, suns, b, *, lamps_gain: float = 1.0, sky_colour: str = "none",
                  with_sun: bool = True, check: bool = True, skies=None, beam=None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``(weights, image weights)`` of frames ``suns``/``b`` without reading an image: the
    weights (F, K) or (F, 3, K) of every image in :func:`layer_roles`' order (the constant
    layer 1, the sun's keys 0 with the sun off, where a still leaves them out) and the sky
    images' alone (the exact sky's colour input).  ``check``: the plan's coverage check
    (the view composes uncovered suns and says so).  ``skies``: each frame's own sky
    (:meth:`~povsky.bake.bakedir.Bake.frame_sky_weights`; an overcast CIE type has no beam,
    :func:`frame_beam`), ``beam``: each frame's direct normal illuminance, as for
    :meth:`FrameSource.frame_parts`."""
    from povsky.sky.colour import check_sky_colour

    suns = np.asarray(suns, dtype=float).reshape(-1, 3)
    rgb = check_sky_colour(sky_colour) != "none"
    if skies is not None:
        w, _ = bake.frame_sky_weights(suns, b, skies, lamps_gain, colour=rgb, check=check)
    elif check:
        w, _ = frame_weights(bake, suns, b, lamps_gain, sky_colour)
    elif rgb:
        w, _ = bake.colour_weights(suns, b, lamps_gain=lamps_gain, check=False)
    else:
        w = bake.weights(suns, b, lamps_gain=lamps_gain, check=False)
    image_w = w
    lead = w.shape[:-1]
    if bake.constant is not None:
        w = np.concatenate([w, np.ones((*lead, 1))], axis=-1)
    if bake.sun is not None and bake.sun.get("indirect"):
        sw = (bake.sun_weights(suns, b, sky_colour, frame_beam(suns, b, skies, beam))
              if with_sun else np.zeros((*lead, 2 * len(bake.sun["indirect"]))))
        w = np.concatenate([w, sw], axis=-1)
    return w, image_w
